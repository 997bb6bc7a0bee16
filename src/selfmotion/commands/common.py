"""Helpers shared by the sub-commands (output folders, z files, option flags)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.extras import check_engine_extra
from selfmotion.core.manifest import RunOutput
from selfmotion.core.validation import (
    FUZZY_INPUT_SCALE,
    W_ITERATIONS,
    FloatArray,
    cli_number,
    read_text,
)
from selfmotion.fuzzy.membership import check_z
from selfmotion.methods.options import ControllerOptions

__all__ = [
    "add_controller_options",
    "add_force_argument",
    "add_robot_arguments",
    "check_engine_flags",
    "controller_options",
    "load_z",
    "open_run",
    "parse_vector",
    "prepare_output_dir",
]


def prepare_output_dir(path: str | Path) -> Path:
    """Create ``path`` if needed and check that files can be written in it."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".selfmotion-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise SelfmotionError(
            f"cannot write to output folder {out}: {exc.strerror or exc}"
        ) from None
    return out


def load_z(path: str | Path) -> FloatArray:
    """z1..z6 from a JSON file: a list of 6 numbers, or an object with "z" or "best_z"."""
    p = Path(path)
    try:
        data = json.loads(read_text(p, "z file"))
    except json.JSONDecodeError as exc:
        raise SelfmotionError(f"z file {p} is not valid JSON: {exc}") from None
    if isinstance(data, dict):
        if "status" in data and "evaluations" in data and (
            "best_z" not in data or data.get("runs") == 0
        ):
            # a tuning.json whose search was interrupted before any run finished:
            # no best_z (or, from before issue 11, the unevaluated box middle)
            raise SelfmotionError(
                f"z file {p} is a tuning that evaluated no z (status "
                f"{data.get('status')!r}, {data.get('runs', 0)} runs): it has no best_z; "
                "tune again or give a z file"
            )
        for key in ("best_z", "z"):
            if key in data:
                data = data[key]
                break
        else:
            raise SelfmotionError(f"z file {p} has neither a 'z' nor a 'best_z' entry")
    if not isinstance(data, list) or not all(
        isinstance(v, int | float) and not isinstance(v, bool) for v in data
    ):
        raise SelfmotionError(f"z in {p} must be a list of 6 numbers, got {data!r:.80}")
    try:
        return check_z(np.asarray(data, dtype=float))
    except SelfmotionError as exc:
        raise SelfmotionError(f"z in {p}: {exc}") from None


def parse_vector(text: str, name: str, size: int | None = None) -> FloatArray:
    """A comma-separated list of numbers ("nan" is parsed, then rejected downstream).

    An empty value (``--q0=``), an empty item (``1,,2``, a trailing comma) and,
    with ``size``, a list of another length are refused: a vector flag given
    is never silently the default.
    """
    items = text.split(",")
    if not text.strip() or any(not v.strip() for v in items):
        raise SelfmotionError(
            f"{name} must be comma-separated numbers, got {text!r}"
            + (" (an empty value)" if not text.strip() else " (an empty item)")
        )
    try:
        values = np.array([float(v) for v in items], dtype=float)
    except ValueError:
        raise SelfmotionError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if size is not None and values.size != size:
        raise SelfmotionError(
            f"{name} must have {size} comma-separated numbers (one per joint), got {values.size}"
        )
    return values


def add_robot_arguments(parser: argparse.ArgumentParser) -> None:
    """--robot, --ee-frame, --base-frame (selfmotion.robot.catalogue.load_arm)."""
    parser.add_argument(
        "--robot",
        default="wam",
        type=_non_empty("--robot"),
        help="wam (default), a catalogue name (selfmotion robots), a URDF file or a "
        "MuJoCo .xml file (with --ee-frame, --base-frame)",
    )
    parser.add_argument(
        "--ee-frame",
        type=_non_empty("--ee-frame"),
        help="task frame of a URDF / MJCF arm (default: its last frame)",
    )
    parser.add_argument(
        "--base-frame",
        type=_non_empty("--base-frame"),
        help="frame the chain of a URDF / MJCF arm starts from (default: its root); the "
        "joints off the chain from it to --ee-frame are locked",
    )


def _non_empty(flag: str):  # type: ignore[no-untyped-def]
    def check(text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"{flag} must not be empty")
        return text

    return check


def check_engine_flags(engine: str, address: str | None) -> None:
    """--address goes with --engine dask or ray only (checked before any work)."""
    if address is not None and engine not in ("dask", "ray"):
        raise SelfmotionError(
            f"--address is only for --engine dask or ray, not --engine {engine}"
        )
    if address is not None and not address.strip():
        raise SelfmotionError("--address must not be empty")
    check_engine_extra(engine)


def add_controller_options(parser: argparse.ArgumentParser) -> None:
    """Flags for the choices the paper leaves open (docs/discrete_time.md, docs/fuzzy.md)."""
    g = parser.add_argument_group("controller choices the paper leaves open")
    g.add_argument(
        "--projection",
        choices=["eq45", "sec51"],
        default="eq45",
        help="g = -ks N^T JJ^T y as in (45) (default) or -ks N JJ^T y as in Sec. 5.1",
    )
    g.add_argument(
        "--membership",
        choices=["triangular", "gaussian"],
        default="triangular",
        help="membership family for Fig. 2 (default triangular)",
    )
    g.add_argument(
        "--w-iterations",
        type=cli_number(W_ITERATIONS),
        default=1,
        help="passes of the W <-> e_N fixed point per step (default 1)",
    )
    g.add_argument(
        "--hold",
        choices=["midpoint", "zoh"],
        default="midpoint",
        help="velocity command held over a control period: reference extrapolated to the "
        "middle of the period (default) or plain zero-order hold",
    )
    g.add_argument(
        "--fuzzy-input-scale",
        type=cli_number(FUZZY_INPUT_SCALE),
        default=1.0,
        help="multiply |e_N| by this before the fuzzy rules (1 = rad/s; 57.29578 = deg/s)",
    )
    g.add_argument("--no-feedforward", action="store_true", help="drop M qdd_ref from Y phi (41)")
    parser.add_argument(
        "--loop",
        choices=["auto", "python", "compiled"],
        default="auto",
        help="simulation loop: the compiled one where it applies (default), or force one; "
        "both give the same run to round-off (docs/simulation.md)",
    )


def controller_options(args: argparse.Namespace) -> ControllerOptions:
    """The controller choices of the flags, checked (SelfmotionError otherwise)."""
    return ControllerOptions(
        projection=args.projection,
        membership=args.membership,
        w_iterations=args.w_iterations,
        feedforward_acceleration=not args.no_feedforward,
        reference_hold=args.hold,
        fuzzy_input_scale=args.fuzzy_input_scale,
        loop=getattr(args, "loop", "auto"),
    ).validated()


def add_force_argument(parser: argparse.ArgumentParser) -> None:
    """``--force``: write into a folder the rerun policy would refuse
    (docs/usage.md, "Outputs, reruns and interruptions")."""
    parser.add_argument(
        "--force",
        action="store_true",
        help="write into --out even if it holds files selfmotion did not write, or another "
        "command's results (which are then replaced)",
    )


def _options(args: argparse.Namespace) -> dict[str, Any]:
    """The parsed options as JSON-able values, for the manifest."""
    out: dict[str, Any] = {}
    for k, v in vars(args).items():
        if k.startswith("_") or callable(v):
            continue
        out[k] = v if v is None or isinstance(v, bool | int | float | str | list) else str(v)
    return out


def open_run(
    args: argparse.Namespace, command: str, *, resume: bool = False,
    extra: dict[str, Any] | None = None,
) -> RunOutput:
    """The output folder ``args.out`` checked, as a :class:`RunOutput` to enter
    (it writes manifest.json and applies the rerun policy)."""
    out = prepare_output_dir(args.out)
    return RunOutput(
        out,
        command,
        getattr(args, "_argv", None),
        _options(args),
        force=bool(getattr(args, "force", False)),
        resume=resume,
        extra=extra,
    )
