"""The table of bad command lines that tests/test_cli_bad_input.py runs and
tests/bad_input_table.py prints (docs/usage.md, "Bad input").

Each case is a command line (``{tmp}`` is a scratch folder holding the files
:func:`make_files` writes, ``{out}`` the output folder that must not appear),
the text the one stderr line must contain (the field), and optionally the
environment it runs in. Every case must exit with 2, print exactly one line on
stderr and nothing else, and write no file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

WAM_Q0 = "-2,-1,-2,2.5,-3,0,0.5"

_GOOD_TOML = """\
t_final = 2.0
[robot]
name = "wam"
[start]
q0 = [-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5]
[trajectory]
type = "lissajous"
centre = [-0.1, 0.3, 0.3]
amplitude = [0.1, 0.0, 0.2]
omega = [0.2, 0.0, 0.1]
"""


def _toml(replace: str = "", by: str = "", extra: str = "") -> str:
    text = _GOOD_TOML.replace(replace, by) if replace else _GOOD_TOML
    return text + extra


FILES: dict[str, str | bytes] = {
    "good.toml": _GOOD_TOML,
    "syntax.toml": "t_final = = 2\n",
    "binary.toml": bytes(range(128, 256)),
    "nan_q0.toml": _toml("q0 = [-2.0,", "q0 = [nan,"),
    "q0_out.toml": _toml("q0 = [-2.0,", "q0 = [-3.0,"),
    "short_q0.toml": _toml("q0 = [-2.0, -1.0,", "q0 = [-1.0,"),
    "unknown_key.toml": _toml(extra="speed = 3\n"),
    "robot_name.toml": _toml('name = "wam"', 'name = "ur6"'),
    "fast_omega.toml": _toml("omega = [0.2, 0.0, 0.1]", "omega = [1e300, 0.0, 0.1]"),
    "fast_qd0.toml": _toml("q0 = [-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5]",
                           "q0 = [-2.0, -1.0, -2.0, 2.5, -3.0, 0.0, 0.5]\nqd0 = [1e300, 0, 0, 0, 0, 0, 0]"),  # noqa: E501
    "long_horizon.toml": _toml("t_final = 2.0", "t_final = 1e5\ndt = 1e-6"),
    "big_dt.toml": _toml("t_final = 2.0", "t_final = 2.0\ndt = 1.0"),
    "z_nan.toml": _toml(extra="[gains]\nz = [nan, 0.1, 8.0, 0.15, 0.31, 0.6]\n"),
    "z_short.toml": _toml(extra="[gains]\nz = [1.8, 0.1, 8.0]\n"),
    "z.json": "[1.8959, 0.1002, 8.0866, 0.1508, 0.3145]",
    "z_nan.json": "[NaN, 0.1002, 8.0866, 0.1508, 0.3145, 0.6014]",
    "z_text.json": '{"best_z": "fast"}',
    "z_syntax.json": "[1, 2,",
    "binary.json": bytes(range(128, 256)),
    "quat_norm.toml": _toml(extra='[orientation]\ntype = "constant"\n'
                            'quaternion = [2.0, 0, 0, 0]\n'),
    "orient_key.toml": _toml(extra='[orientation]\ntype = "constant"\nangle = 1.0\n'),
    "orient_deg.toml": _toml(extra='[orientation]\ntype = "constant"\nrpy = [0, 90, 0]\n'),
    "orient_type.toml": _toml(extra='[orientation]\ntype = "spin"\n'),
    "task_no_orient.toml": _toml(extra='[task]\nkind = "pose"\n'),
    "orient_rate.toml": _toml(extra='[orientation]\ntype = "axis"\nstart = [1, 0, 0, 0]\n'
                              'axis = [0, 0, 1]\nrate = 90.0\n'),
    "garbage.urdf": "this is not XML",
    "branch.urdf": (Path(__file__).parent / "robot" / "data" / "two_branch.urdf").read_text(),
    "blocker": "",
    # an earlier run's folder of another command (the rerun policy refuses it)
    "tune_run/manifest.json": json.dumps(
        {"tool": "selfmotion", "format": 1, "command": "tune", "status": "complete", "files": []}
    ),
    "tune_run/tuning.json": "{}",
}


@dataclass(frozen=True)
class Case:
    """One bad command line: what it is, its arguments, the field its message names."""

    what: str
    argv: tuple[str, ...]
    field: str
    env: dict[str, str] = field(default_factory=dict)
    slow: bool = False
    """Over ~1 s in-process (imports a heavy optional package first)."""

    @property
    def command(self) -> str:
        return self.argv[0]

    def args(self, tmp: Path) -> list[str]:
        """The arguments with {tmp} and {out} filled in; --out added unless given."""
        out = str(tmp / "out")
        argv = [a.replace("{tmp}", str(tmp)).replace("{out}", out) for a in self.argv]
        if "--out" not in self.argv and self.command != "view":  # view writes no folder
            argv += ["--out", out]
        return argv


def _c(what: str, line: str, field: str, slow: bool = False, **env: str) -> Case:
    return Case(what, tuple(line.split()), field, env, slow)


# Fast in-process cases: every command and flag family.
CASES: tuple[Case, ...] = (
    # ---------------------------------------------------------------- reproduce
    _c("NaN time step", "reproduce --dt nan", "--dt"),
    _c("infinite time step", "reproduce --dt inf", "--dt"),
    _c("negative time step", "reproduce --dt -0.001", "--dt"),
    _c("zero time step", "reproduce --dt 0", "--dt"),
    _c("time step too large (was C = 0)", "reproduce --dt 1.0", "--dt"),
    _c("time step too small", "reproduce --dt 1e-9", "--dt"),
    _c("time step not a number", "reproduce --dt fast", "--dt"),
    _c("unknown mode", "reproduce --mode fast", "--mode"),
    _c("unknown projection", "reproduce --projection eq46", "--projection"),
    _c("unknown membership", "reproduce --membership trapezoid", "--membership"),
    _c("unknown hold", "reproduce --hold foh", "--hold"),
    _c("unknown loop", "reproduce --loop gpu", "--loop"),
    _c("zero W iterations", "reproduce --w-iterations 0", "--w-iterations"),
    _c("huge W iterations", "reproduce --w-iterations 100000000", "--w-iterations"),
    _c("fractional W iterations", "reproduce --w-iterations 1.5", "--w-iterations"),
    _c("negative fuzzy input scale", "reproduce --fuzzy-input-scale -1", "--fuzzy-input-scale"),
    _c("NaN fuzzy input scale", "reproduce --fuzzy-input-scale nan", "--fuzzy-input-scale"),
    _c("huge fuzzy input scale", "reproduce --fuzzy-input-scale 1e300", "--fuzzy-input-scale"),
    _c("NaN in q0", "reproduce --q0=nan,-1,-2,2.5,-3,0,0.5", "q0[1]"),
    _c("q0 too short", "reproduce --q0=-2,-1,-2", "q0"),
    _c("q0 outside the limits", "reproduce --q0=-3,-1,-2,2.5,-3,0,0.5", "q0[1]"),
    _c("q0 overflowing", "reproduce --q0=1e400,-1,-2,2.5,-3,0,0.5", "q0[1]"),
    _c("q0 not numbers", "reproduce --q0=a,b", "--q0"),
    _c("empty q0 (ran the default q0)", "reproduce --q0=", "--q0"),
    _c("empty item in q0", "reproduce --q0=-2,,-2,2.5,-3,0,0.5", "--q0"),
    _c("empty torque limit", "reproduce --torque-limit=", "--torque-limit"),
    _c("torque limit too short", "reproduce --torque-limit 1,2", "--torque-limit"),
    _c("NaN torque limit", "reproduce --torque-limit nan,1,1,1,1,1,1", "--torque-limit[1]"),
    _c("negative torque limit", "reproduce --torque-limit=-1,1,1,1,1,1,1", "--torque-limit[1]"),
    _c("torque limit in kinematic mode",
       "reproduce --mode kinematic --torque-limit 9,9,9,9,9,9,9", "--torque-limit"),
    _c("missing scenario file", "reproduce --scenario {tmp}/none.toml", "scenario file"),
    _c("scenario file is a folder", "reproduce --scenario {tmp}", "scenario file"),
    _c("binary scenario file", "reproduce --scenario {tmp}/binary.toml", "scenario file"),
    _c("bad TOML syntax", "reproduce --scenario {tmp}/syntax.toml", "not valid TOML"),
    _c("NaN in start.q0", "reproduce --scenario {tmp}/nan_q0.toml", "start.q0[1]"),
    _c("start.q0 outside the limits", "reproduce --scenario {tmp}/q0_out.toml", "start.q0[1]"),
    _c("start.q0 too short", "reproduce --scenario {tmp}/short_q0.toml", "start.q0"),
    _c("unknown TOML key", "reproduce --scenario {tmp}/unknown_key.toml", "'speed'"),
    _c("unknown robot in TOML", "reproduce --scenario {tmp}/robot_name.toml", "robot.name"),
    _c("overflowing omega", "reproduce --scenario {tmp}/fast_omega.toml", "trajectory.omega[1]"),
    _c("non-unit orientation quaternion", "reproduce --scenario {tmp}/quat_norm.toml",
       "orientation.quaternion"),
    _c("unknown orientation key", "reproduce --scenario {tmp}/orient_key.toml", "'angle'"),
    _c("orientation rpy in degrees", "reproduce --scenario {tmp}/orient_deg.toml",
       "rpy is in rad"),
    _c("unknown orientation type", "reproduce --scenario {tmp}/orient_type.toml",
       "orientation.type"),
    _c("pose task without an orientation", "reproduce --scenario {tmp}/task_no_orient.toml",
       "[orientation]"),
    _c("orientation rate in deg/s", "reproduce --scenario {tmp}/orient_rate.toml",
       "orientation.rate"),
    _c("overflowing qd0", "reproduce --scenario {tmp}/fast_qd0.toml", "start.qd0[1]"),
    _c("horizon beyond memory", "reproduce --scenario {tmp}/long_horizon.toml", "t_final"),
    _c("TOML dt too large", "reproduce --scenario {tmp}/big_dt.toml", "dt"),
    _c("NaN z in TOML", "reproduce --scenario {tmp}/z_nan.toml", "gains.z"),
    _c("short z in TOML", "reproduce --scenario {tmp}/z_short.toml", "gains.z"),
    _c("missing z file", "reproduce --z {tmp}/none.json", "z file"),
    _c("binary z file", "reproduce --z {tmp}/binary.json", "z file"),
    _c("z file not JSON", "reproduce --z {tmp}/z_syntax.json", "z file"),
    _c("z of 5 numbers", "reproduce --z {tmp}/z.json", "z"),
    _c("NaN z", "reproduce --z {tmp}/z_nan.json", "z"),
    _c("z not numbers", "reproduce --z {tmp}/z_text.json", "z in"),
    _c("unwritable --out", "reproduce --out {tmp}/blocker/out", "output folder"),
    _c("--out holding another command's results", "reproduce --out {tmp}/tune_run",
       "selfmotion tune"),
    _c("--force does not skip the checks", "reproduce --force --dt nan", "--dt"),
    _c("unknown flag", "reproduce --speed 3", "--speed"),
    # -------------------------------------------------------------- sensitivity
    _c("unwritable --out", "sensitivity --out {tmp}/blocker/out", "output folder"),
    _c("flag it does not take", "sensitivity --dt 0.001", "--dt"),
    # ---------------------------------------------------------------- benchmark
    _c("zero scenarios", "benchmark --scenarios 0", "--scenarios"),
    _c("scenarios not a whole number", "benchmark --scenarios 2.5", "--scenarios"),
    _c("huge scenario count", "benchmark --scenarios 1000000000", "--scenarios"),
    _c("negative seed", "benchmark --seed -1", "--seed"),
    _c("zero workers", "benchmark --workers 0", "--workers"),
    _c("huge worker count", "benchmark --workers 100000", "--workers"),
    _c("infinite horizon", "benchmark --t-final inf", "--t-final"),
    _c("horizon beyond memory", "benchmark --t-final 100000 --dt 1e-6", "--t-final"),
    _c("time step above the horizon", "benchmark --t-final 0.01 --dt 0.02", "--dt"),
    _c("NaN tolerance", "benchmark --tolerance nan", "--tolerance"),
    _c("NaN orientation tolerance", "benchmark --orientation-tolerance nan",
       "--orientation-tolerance"),
    _c("unknown task", "benchmark --task twist", "--task"),
    _c("pose task on a position family", "benchmark --task pose --family figure8",
       "--family figure8"),
    _c("unknown robot", "benchmark --robot ur6", "--robot"),
    _c("empty robot", "benchmark --robot=", "--robot"),
    _c("empty task frame", "benchmark --robot {tmp}/branch.urdf --ee-frame=", "--ee-frame"),
    _c("unknown task frame", "benchmark --robot {tmp}/branch.urdf --ee-frame hand", "'hand'"),
    _c("base frame not an ancestor of the task frame",
       "benchmark --robot {tmp}/branch.urdf --ee-frame tool --base-frame head1", "'head1'"),
    _c("unknown base frame",
       "feasibility --robot {tmp}/branch.urdf --ee-frame tool --base-frame nope", "'nope'"),
    _c("base frame for a built-in arm", "benchmark --robot ur5 --base-frame base", "--base-frame"),
    _c("missing MJCF", "benchmark --robot {tmp}/arm.xml", "arm.xml"),
    _c("unknown flag", "robots --nope", "--nope"),
    _c("missing URDF", "benchmark --robot {tmp}/arm.urdf", "arm.urdf"),
    _c("URDF that is not one", "benchmark --robot {tmp}/garbage.urdf", "garbage.urdf"),
    _c("task frame for a built-in arm", "benchmark --robot wam --ee-frame hand", "--ee-frame"),
    _c("unknown controller", "benchmark --controllers proposed nope", "nope"),
    _c("unknown mode", "benchmark --mode fast", "--mode"),
    _c("unknown engine", "benchmark --engine mpi", "--engine"),
    _c("--address with the local engine", "benchmark --address 127.0.0.1:1", "--address"),
    _c("unknown success criterion", "benchmark --limits torque", "--limits"),
    _c("negative velocity limit", "benchmark --velocity-limit=-1", "--velocity-limit"),
    _c("NaN effort limit", "benchmark --effort-limit nan", "--effort-limit"),
    _c("effort limits of the wrong count", "benchmark --scenarios 1 --effort-limit 1,2",
       "--effort-limit"),
    _c("cache folder is a file", "benchmark --feasibility-cache {tmp}/blocker",
       "--feasibility-cache"),
    _c("unwritable --out", "benchmark --scenarios 1 --out {tmp}/blocker/out", "output folder"),
    _c("--resume with no earlier run", "benchmark --resume --scenarios 1", "nothing to resume"),
    _c("--resume into another command's folder",
       "benchmark --resume --scenarios 1 --out {tmp}/tune_run", "selfmotion tune"),
    _c("--resume with other settings",
       "benchmark --resume --scenarios 1 --controllers proposed --out {tmp}/bench_run",
       "seed 7 there, 0 here"),
    # --------------------------------------------------------------------- tune
    _c("zero restarts", "tune --restarts 0", "--restarts"),
    _c("string length beyond 52 bits", "tune --max-length 60", "--max-length"),
    _c("max length below initial", "tune --initial-length 8 --max-length 4", "length"),
    _c("zero budget", "tune --budget 0", "--budget"),
    _c("history depth at the initial length", "tune --history-depth 2", "history"),
    _c("infinite time step", "tune --dt inf", "--dt"),
    _c("horizon beyond memory", "tune --t-final 100000 --dt 1e-6", "t_final"),
    _c("NaN error tolerance", "tune --error-tolerance nan", "--error-tolerance"),
    _c("negative penalty base", "tune --penalty-base -1", "--penalty-base"),
    _c("zero average starts", "tune --average-starts 0", "--average-starts"),
    _c("NaN start sigma", "tune --average-sigma nan", "--average-sigma"),
    _c("one robustness run", "tune --robustness-runs 1", "--robustness-runs"),
    _c("zero robustness perturbation", "tune --robustness-perturbation 0",
       "--robustness-perturbation"),
    _c("negative seed", "tune --seed -3", "--seed"),
    _c("zero workers", "tune --workers 0", "--workers"),
    _c("--address with the local engine", "tune --address 127.0.0.1:1", "--address"),
    _c("NaN fuzzy input scale", "tune --fuzzy-input-scale nan", "--fuzzy-input-scale"),
    _c("bad TOML syntax", "tune --scenario {tmp}/syntax.toml", "not valid TOML"),
    _c("missing scenario file", "tune --scenario {tmp}/none.toml", "scenario file"),
    _c("unwritable --out", "tune --out {tmp}/blocker/out", "output folder"),
    _c("--out a folder of other files", "tune --out {tmp}", "not empty"),
    _c("--resume (benchmark only)", "tune --resume", "--resume"),
    # -------------------------------------------------------------- feasibility
    _c("NaN margin", "feasibility --margin nan", "--margin"),
    _c("one knot", "feasibility --knots 1", "--knots"),
    _c("zero scenarios", "feasibility --scenarios 0", "--scenarios"),
    _c("zero workers", "feasibility --workers 0", "--workers"),
    _c("zero tolerance", "feasibility --tolerance 0", "--tolerance"),
    _c("negative horizon", "feasibility --t-final -1", "--t-final"),
    _c("time step too large", "feasibility --dt 1", "--dt"),
    _c("unknown robot", "feasibility --robot ur6", "--robot", slow=True),  # imports casadi
    _c("unknown task", "feasibility --task twist", "--task"),
    _c("obstacle family to the oracle", "feasibility --family obstacle", "--family"),
    _c("pose task on a position family", "feasibility --task pose --family line",
       "--family line"),
    _c("zero orientation tolerance", "feasibility --task pose --orientation-tolerance 0",
       "--orientation-tolerance"),
    _c("NaN orientation tolerance", "feasibility --orientation-tolerance nan",
       "--orientation-tolerance"),
    _c("cache folder is a file", "feasibility --cache-dir {tmp}/blocker/c", "--cache-dir"),
    _c("unwritable --out", "feasibility --scenarios 1 --out {tmp}/blocker/out", "output folder"),
    # --------------------------------------------------------------- experiment
    _c("NaN payload", "experiment --payload nan", "--payload"),
    _c("huge payload", "experiment --payload 1e6", "--payload"),
    _c("Coulomb fraction above 1", "experiment --coulomb-fraction 2", "--coulomb-fraction"),
    _c("negative fault filter", "experiment --fault-filter -1", "--fault-filter"),
    _c("zero gain cap", "experiment --gain-cap 0", "--gain-cap"),
    _c("infinite coast", "experiment --coast inf", "--coast"),
    _c("zero substeps", "experiment --substeps 0", "--substeps"),
    _c("time step too large", "experiment --dt 1", "--dt"),
    _c("zero horizon", "experiment --t-final 0", "--t-final"),
    _c("unknown velocity loop", "experiment --velocity-loop fast", "--velocity-loop"),
    _c("z of 5 numbers", "experiment --z {tmp}/z.json", "z"),
    _c("NaN fuzzy input scale", "experiment --fuzzy-input-scale nan", "--fuzzy-input-scale"),
    _c("bad rendering backend", "experiment", "MUJOCO_GL", MUJOCO_GL="nonsense"),
    _c("unwritable --out", "experiment --out {tmp}/blocker/out", "output folder"),
    # --------------------------------------------------------------------- view
    _c("missing run", "view {tmp}/none", "does not exist"),
    _c("negative port", "view {tmp} --port -1", "--port"),
    _c("NaN port", "view {tmp} --port nan", "--port"),
    # ------------------------------------------------------------------- tables
    _c("no action", "tables", "ACTION"),
    _c("unknown action", "tables figures", "ACTION"),
    _c("unwritable --out", "tables results --set L {tmp} --out {tmp}/blocker/out",
       "output folder"),
    _c("no set", "tables results", "no set"),
    _c("missing result folder", "tables results --set L {tmp}/none", "result folder"),
    _c("folder without summary.json", "tables results --set L {tmp}", "summary.json"),
    _c("missing --committed root", "tables results --committed {tmp}/none", "--committed"),
    _c("one wall time for two folders", "tables obstacle {tmp} {tmp} --wall-time 1",
       "--wall-time"),
    _c("NaN wall time", "tables obstacle {tmp} --wall-time nan", "--wall-time"),
    _c("obstacle folder missing", "tables obstacle {tmp}/none", "benchmark folder"),
    _c("fuzzy-limits folder without summary.json", "tables fuzzy-limits L={tmp}",
       "summary.json"),
    _c("fuzzy_limits_hand on Ray", "tables fuzzy-limits-benchmark --engine ray",
       "--engine local"),
    _c("NaN k_clear", "tables obstacle-gain --gains nan", "--gains"),
    _c("negative k_clear", "tables obstacle-gain --gains=-1", "--gains"),
    _c("gain chosen on the test seed", "tables obstacle-gain --seed 0", "seed 0"),
    _c("method without k_clear", "tables obstacle-gain --methods qp", "--methods"),
    _c("zero experiment workers", "tables experiment --workers 0", "--workers"),
    _c("missing earlier runs", "tables lookahead-recheck --old {tmp}/none.csv",
       "earlier runs file"),
    _c("zero recheck horizon", "tables lookahead-recheck --t-final 0", "--t-final"),
    _c("missing event log", "tables events {tmp}/none.jsonl", "lookahead event file"),
    _c("event log not JSON", "tables events {tmp}/syntax.toml", "lookahead event file"),
    _c("zero peer gain", "tables peer-gain --gains 0", "--gains"),
    _c("unknown peer", "tables peer-gain --peer drake", "--peer"),
    # ------------------------------------------------------------------ no command
    _c("unknown command", "fly", "fly"),
)


def _interrupted_benchmark() -> str:
    """The manifest of an interrupted ``benchmark --scenarios 1 --controllers
    proposed --seed 7`` (what ``--resume`` compares its settings with)."""
    from selfmotion.bench.config import BenchmarkConfig
    from selfmotion.commands.benchmark import identity
    from selfmotion.scenarios.generate import GeneratorSettings

    config = BenchmarkConfig(
        scenarios=1, seed=7, controllers=("proposed",),
        generator=GeneratorSettings(t_final=4.0, dt=1e-3),
    )
    return json.dumps({
        "tool": "selfmotion", "format": 1, "command": "benchmark", "status": "interrupted",
        "files": [], "benchmark": identity(config),
    })


def make_files(tmp: Path) -> None:
    """Write the files the cases refer to into ``tmp``."""
    files: dict[str, str | bytes] = {
        **FILES, "bench_run/manifest.json": _interrupted_benchmark()
    }
    for name, content in files.items():
        path = tmp / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content)
