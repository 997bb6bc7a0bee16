"""Run a scenario file that has a [scene] with a method that ignores the
obstacles and one that avoids them, and draw the pictures:

    MUJOCO_GL=egl python examples/obstacle_scene.py examples/obstacle_scene.toml --out pics

writes fig8.png (pose sequences with the obstacles, one panel per method),
motion.gif and clearance.png (link-obstacle distances over time). Every method
gets the benchmark's obstacle subtask and collision monitor
(selfmotion.sim.scene_setup.add_scene); ``dls`` ignores the subtask, the
conventional APF acts on it. The MuJoCo pictures need the WAM (the MJCF
generator builds the WAM from its DH table).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from selfmotion.control.build import build_controller
from selfmotion.mujoco import render
from selfmotion.mujoco.mjcf import PlantDifferences, build_wam7_model
from selfmotion.report.figures import clearance_over_time
from selfmotion.scenarios.files import load_scenario
from selfmotion.sim.loop import simulate_scenario
from selfmotion.sim.plant import RigidBodyPlant
from selfmotion.sim.scene_setup import D_SAFE, add_scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(Path(__file__).with_suffix(".toml")))
    parser.add_argument("--out", default="obstacle_pictures")
    parser.add_argument("--methods", nargs="+", default=["dls", "conventional"])
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sc = load_scenario(args.scenario)
    if sc.scene is None:
        raise SystemExit(f"{args.scenario} has no [scene]")
    logs = {}
    rows = None
    for name in args.methods:
        ctrl = build_controller(sc, name)
        monitor, rows = add_scene(ctrl, sc)
        result = simulate_scenario(sc, ctrl, RigidBodyPlant(sc.robot), monitor, "dynamic")
        logs[name] = result.log
        d = rows.distances(result.log.beta).min()
        end = "completed" if result.stop is None else result.stop.detail
        print(f"{name}: {end}; min clearance {d:.4f} m")
    assert rows is not None
    clearance_over_time(
        logs, rows.columns, list(rows.labels), out / "clearance.png",
        f"{sc.name}: link-obstacle distances", D_SAFE, rows.length_scale,
    )
    model = build_wam7_model(PlantDifferences.none(), scene=sc.scene)
    view = render.View(lookat=(0.35, 0.15, 0.25), distance=1.5, azimuth=150.0, elevation=-20.0)
    arm = render.ArmScene(model, 480, 400, view)
    try:
        render.write_fig8(arm, logs, sc.t_final, out / "fig8.png")
        render.write_motion_gif(arm, logs, sc.t_final, out / "motion.gif", fps=10.0)
    finally:
        arm.close()
    print(f"wrote {out / 'fig8.png'}, {out / 'motion.gif'}, {out / 'clearance.png'}")


if __name__ == "__main__":
    main()
