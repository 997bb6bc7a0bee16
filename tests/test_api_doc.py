"""docs/api.md is generated from the code: every public name the README and docs/ use,
with its signature and the first line of its docstring.

    python -m tests.test_api_doc --write     # regenerate docs/api.md
"""

from __future__ import annotations

import argparse
import enum
import importlib
import inspect
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "api.md"

# (module, names): the public surface, by layer from the top
API: list[tuple[str, list[str]]] = [
    ("selfmotion", []),  # the flat API: its __all__
    ("selfmotion.studies.reproduction", ["ReproductionSettings", "reproduce"]),
    ("selfmotion.studies.sensitivity", ["sensitivity"]),
    ("selfmotion.studies.tuning", ["TuningSettings", "tune_z"]),
    ("selfmotion.studies.experiment", ["ExperimentSettings", "experiment"]),
    ("selfmotion.report.reproduction", ["write_reproduction"]),
    ("selfmotion.sim.run", ["run_scenario"]),
    ("selfmotion.sim.loop", ["simulate", "simulate_scenario", "RunResult"]),
    ("selfmotion.sim.plant", ["RigidBodyPlant", "KinematicPlant"]),
    ("selfmotion.sim.safety", ["SafetyMonitor", "CollisionMonitor", "StopEvent"]),
    ("selfmotion.sim.log", ["RunLog"]),
    ("selfmotion.control.realtime", ["RealtimeController"]),
    ("selfmotion.control.build", ["build_controller", "paper_subtasks"]),
    ("selfmotion.control.torque", ["TaskSpaceController", "TorqueGains"]),
    ("selfmotion.methods.registry", ["register", "unregister", "names", "build_resolver"]),
    ("selfmotion.methods.options", ["ControllerOptions"]),
    (
        "selfmotion.methods.base",
        ["Resolver", "ResolverInput", "Resolution", "StepStatus", "TorqueMap"],
    ),
    ("selfmotion.methods.kernel", ["KernelSpec"]),
    ("selfmotion.scenarios.paper", ["Scenario", "paper_scenario"]),
    ("selfmotion.scenarios.files", ["load_scenario"]),
    ("selfmotion.scenarios.generate", ["GeneratorSettings", "generate_scenario"]),
    ("selfmotion.subtasks.base", ["Subtask", "SubtaskValues"]),
    ("selfmotion.subtasks.joint_limits", ["JointLimitSubtask"]),
    ("selfmotion.subtasks.manipulability", ["ManipulabilitySubtask"]),
    ("selfmotion.subtasks.obstacles", ["ObstacleSubtask", "SelfCollisionSubtask"]),
    ("selfmotion.geometry.scene", ["Scene", "Obstacle"]),
    ("selfmotion.robot.catalogue", ["load_arm"]),
    ("selfmotion.robot.model", ["RobotModel"]),
    ("selfmotion.methods.safe_qp", ["SafeQpResolver", "SafeQpSettings"]),
    ("selfmotion.methods.torque_qp", ["TorqueQpResolver", "TorqueQpSettings"]),
    ("selfmotion.methods.safety_layer", ["SafeResolver", "SafetyLayerSettings"]),
    ("selfmotion.methods.sns", ["SnsResolver", "SnsSettings"]),
    ("selfmotion.core.qp_dense", ["qp_dense", "max_iterations", "qp_dense_scratch"]),
    ("selfmotion.core.errors", ["SelfmotionError"]),
    ("selfmotion.core.status", ["Status"]),
]


def _line(obj: object) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.split("\n\n", 1)[0].replace("\n", " ").strip()


def _signature(name: str, obj: object) -> str:
    if inspect.isclass(obj) and issubclass(obj, (enum.Enum, Exception)):
        members = ", ".join(m.name for m in obj) if issubclass(obj, enum.Enum) else ""
        return f"class {name}" + (f" ({members})" if members else "")
    try:
        sig = str(inspect.signature(obj))  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return name
    if inspect.isclass(obj):
        return f"class {name}{sig}"
    return f"{name}{sig}"


def render() -> str:
    out = [
        "# Public API",
        "",
        "Generated from the code by `python -m tests.test_api_doc --write`; "
        "`tests/test_api_doc.py` fails when it is stale. `import selfmotion as sm` gives",
        "the flat names; everything else is imported from its module. Layers and where",
        "things live: docs/architecture.md.",
        "",
    ]
    for module_name, names in API:
        module = importlib.import_module(module_name)
        shown = names or [n for n in module.__all__ if n != "SelfmotionError"]
        out += [f"## `{module_name}`", ""]
        for name in shown:
            obj = getattr(module, name)
            out.append(f"- `{_signature(name, obj)}`: {_line(obj)}")
        out.append("")
    return "\n".join(out)


def test_api_doc_is_current() -> None:
    assert DOC.read_text() == render(), "docs/api.md is stale: python -m tests.test_api_doc --write"


def test_every_listed_name_is_in_its_module_all() -> None:
    for module_name, names in API:
        module = importlib.import_module(module_name)
        missing = [n for n in names if n not in getattr(module, "__all__", [])]
        assert not missing, (module_name, missing)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true")
    if parser.parse_args().write:
        DOC.write_text(render())
    else:
        print(render())
