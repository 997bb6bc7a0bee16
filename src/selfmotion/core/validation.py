"""The one input-validation layer: every check on user input, so each message is written once.

The CLI (``selfmotion.commands``) and the library's public entry points
(``Scenario.validated``, ``run_scenario``, ``RobotModel``, ``RealtimeController``,
the TOML reader) call these functions; a failed check raises
:class:`~selfmotion.core.errors.SelfmotionError` whose message names the field, the
value and what is allowed. The allowed ranges of scalars are the :class:`Bound`
constants below (docs/usage.md, "Bad input", says why each range is what it
is); the CLI turns the same bounds into argparse types (:func:`cli_number`), so
a flag is checked while the command line is parsed, before any work starts.

Indices in messages count from 1 (joint 1 is the base joint, as the paper's
q_1..q_7 and a stop's ``joint``), for CLI flags and TOML entries alike.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import platform
import sys
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from selfmotion.core.errors import SelfmotionError

__all__ = [
    "AVERAGE_STARTS",
    "BITS",
    "BUDGET",
    "COAST",
    "DT",
    "FILTER_TIME",
    "FRACTION",
    "FUZZY_INPUT_SCALE",
    "GAIN",
    "GAIN_CAP",
    "JOINT_SPEED",
    "KNOTS",
    "MARGIN",
    "PAYLOAD",
    "PENALTY_BASE",
    "RESTARTS",
    "ROBUSTNESS_RUNS",
    "SCENARIOS",
    "SEED",
    "START_SIGMA",
    "SUBSTEPS",
    "TASK_SPEED_MAX",
    "TOLERANCE",
    "TORQUE_LIMIT",
    "T_FINAL",
    "WORKERS",
    "W_ITERATIONS",
    "Bound",
    "FloatArray",
    "as_vector",
    "available_memory",
    "check_choice",
    "check_entries",
    "check_folder_path",
    "check_horizon",
    "check_number",
    "check_positive",
    "check_render_environment",
    "check_task_speed",
    "cli_number",
    "mujoco_gl_values",
    "read_text",
    "silenced_stderr",
]

FloatArray = NDArray[np.float64]


# ---------------------------------------------------------------------- vectors
def as_vector(value: ArrayLike, size: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float vector of length ``size`` or raise.

    Accepts any sequence or array of real numbers with ``size`` entries (a
    (size, 1) column too: it is flattened); strings, booleans-as-a-whole,
    complex numbers and ragged lists are refused.
    """
    if isinstance(value, str | bytes | dict | set):
        raise SelfmotionError(
            f"{name} must be a vector of {size} numbers, got {type(value).__name__} {value!r:.60}"
        )
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError) as exc:
        raise SelfmotionError(f"{name} must be a vector of {size} numbers: {exc}") from None
    if arr.shape != (size,):
        raise SelfmotionError(f"{name} must have {size} entries, got {arr.size}")
    finite = np.isfinite(arr)
    if not finite.all():
        i = int(np.flatnonzero(~finite)[0])
        raise SelfmotionError(
            f"{name} contains NaN or infinite entries ({name}[{i + 1}] = {arr[i]}): "
            f"{arr.tolist()}"
        )
    return arr


def check_positive(value: float, name: str) -> float:
    """Return ``value`` as a float if it is finite and > 0, else raise."""
    v = _real(value, name)
    if not math.isfinite(v) or v <= 0.0:
        raise SelfmotionError(f"{name} must be a positive finite number, got {value!r}")
    return v


def _real(value: object, name: str) -> float:
    """``value`` as a float, refusing booleans, strings and non-numbers with a message."""
    if isinstance(value, bool | str | bytes) or value is None:
        raise SelfmotionError(f"{name} must be a number, got {value!r}")
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise SelfmotionError(f"{name} must be a number, got {value!r:.60}") from None


# ----------------------------------------------------------------------- bounds
@dataclass(frozen=True)
class Bound:
    """The allowed range of one scalar: ``low`` <= v <= ``high`` (ends excluded when
    ``low_open`` / ``high_open``), in ``unit``; ``integer``: whole numbers only."""

    low: float
    high: float
    unit: str = ""
    low_open: bool = False
    high_open: bool = False
    integer: bool = False

    def describe(self) -> str:
        """E.g. 'a number in (0, 0.05] s' or 'a whole number in [1, 1024]'."""
        kind = "a whole number" if self.integer else "a number"
        lo = "(" if self.low_open else "["
        hi = ")" if self.high_open else "]"
        unit = f" {self.unit}" if self.unit else ""
        low, high = (
            (str(int(self.low)), str(int(self.high)))
            if self.integer
            else (_fmt(self.low), _fmt(self.high))
        )
        return f"{kind} in {lo}{low}, {high}{hi}{unit}"

    def contains(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        above = v > self.low if self.low_open else v >= self.low
        below = v < self.high if self.high_open else v <= self.high
        return above and below and (not self.integer or v == int(v))

    def check(self, value: object, name: str) -> float:
        """``value`` as a float inside the bound, else SelfmotionError naming ``name``."""
        if self.integer and isinstance(value, float) and not value.is_integer():
            raise SelfmotionError(f"{name} must be {self.describe()}, got {value!r}")
        v = _real(value, name)
        if not self.contains(v):
            raise SelfmotionError(f"{name} must be {self.describe()}, got {value!r}")
        return v

    def check_int(self, value: object, name: str) -> int:
        """``value`` as an int inside the (integer) bound."""
        return int(self.check(value, name))


def _fmt(v: float) -> str:
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return f"{v:g}"


def check_number(value: object, name: str, bound: Bound) -> float:
    """``bound.check(value, name)``: a finite number inside ``bound``."""
    return bound.check(value, name)


def check_entries(value: ArrayLike, size: int, name: str, bound: Bound) -> FloatArray:
    """A vector of ``size`` finite numbers each inside ``bound`` (entries named from 1)."""
    arr = as_vector(value, size, name)
    for i, v in enumerate(arr.tolist()):
        if not bound.contains(v):
            raise SelfmotionError(f"{name}[{i + 1}] must be {bound.describe()}, got {v!r}")
    return arr


def check_choice(value: object, name: str, choices: Sequence[str]) -> str:
    """``value`` if it is one of ``choices``, else a message listing them."""
    if not isinstance(value, str) or value not in choices:
        raise SelfmotionError(
            f"unknown {name} {value!r}: use " + ", ".join(f"'{c}'" for c in choices)
        )
    return value


# The ranges. Each is wide enough for any real arm and loop, narrow enough that
# a value outside it is a typo or a unit mix-up (docs/usage.md, "Bad input").
DT = Bound(1e-6, 0.05, "s")
"""Control period. Below 1 us no controller runs (and the log of a 10 s run
would need gigabytes); above 50 ms (20 Hz) the discrete step stops
approximating the continuous laws (39)-(41) the methods are designed from
(``--dt 1.0`` used to run 10 steps and report C = 0)."""
T_FINAL = Bound(0.0, 1e5, "s", low_open=True)
"""Horizon of a run (besides the memory check of :func:`check_horizon`)."""
JOINT_SPEED = Bound(-100.0, 100.0, "rad/s")
"""A joint velocity (qd0): 100 rad/s is about 1000 rpm at the joint, beyond any arm."""
TASK_SPEED_MAX = 10.0
"""Largest desired end-effector speed |xd_d| (m/s) a trajectory may ask for."""
TORQUE_LIMIT = Bound(0.0, 1e6, "N m", low_open=True)
"""One joint's torque limit of ``--torque-limit`` / ``run_scenario(torque_limit=...)``."""
GAIN = Bound(0.0, 1e6, low_open=True)
"""A positive gain (alpha in 1/s, k_s, K in N m s/rad)."""
TOLERANCE = Bound(0.0, 10.0, "m", low_open=True)
"""A task-space error tolerance."""
FUZZY_INPUT_SCALE = Bound(0.0, 1e4, low_open=True)
"""Factor on |e_N| before the fuzzy rules (1 = rad/s, 57.29578 = deg/s)."""
W_ITERATIONS = Bound(1, 100, integer=True)
"""Passes of the W <-> e_N fixed point per step (each pass costs a full resolve)."""
WORKERS = Bound(1, 1024, integer=True)
SCENARIOS = Bound(1, 100_000, integer=True)
SEED = Bound(0, 2**63 - 1, integer=True)
SUBSTEPS = Bound(1, 1000, integer=True)
"""Plant (or MuJoCo physics) steps per control period."""
RESTARTS = Bound(1, 10_000, integer=True)
BITS = Bound(1, 52, integer=True)
"""uDEAS string lengths (52 bits: the resolution of a float in the box)."""
BUDGET = Bound(1, 10**9, integer=True)
AVERAGE_STARTS = Bound(1, 1000, integer=True)
ROBUSTNESS_RUNS = Bound(0, 10_000, integer=True)
START_SIGMA = Bound(0.0, 0.1, "rad", low_open=True)
"""Std of a perturbation of q0 (tune's start averaging and robustness re-runs)."""
PENALTY_BASE = Bound(0.0, 1e15, low_open=True)
MARGIN = Bound(0.0, 1.0, "rad")
"""Feasibility oracle's joint-limit margin."""
KNOTS = Bound(2, 10_000, integer=True)
PAYLOAD = Bound(0.0, 50.0, "kg")
"""Unmodelled tool mass of the MuJoCo experiment (the WAM carries about 4 kg)."""
FRACTION = Bound(0.0, 1.0)
FILTER_TIME = Bound(0.0, 10.0, "s")
GAIN_CAP = Bound(0.0, 100.0, low_open=True)
"""F of the experiment's cap K_i <= F M_ii(q0) / dt (F < 2 keeps a held K stable)."""
COAST = Bound(0.0, 60.0, "s")


def check_horizon(
    t_final: float, dt: float, n: int, t_name: str = "t_final", dt_name: str = "dt"
) -> int:
    """The number of control steps of a run of ``t_final`` s at period ``dt`` s on an
    ``n``-joint arm; raises if dt > t_final or the run's log would not fit in memory.

    The log holds about 8 (8 n + 17) bytes per step (t, q, qd, qd_ref, tau, w,
    e_N, beta, x, x_d, e, and the sampled trajectory of the compiled loop); a
    run may use at most half of the memory available now.
    """
    t = T_FINAL.check(t_final, t_name)
    h = DT.check(dt, dt_name)
    if h > t:
        raise SelfmotionError(f"{dt_name} = {dt:g} s must not exceed {t_name} = {t_final:g} s")
    steps = round(t / h)
    need = (steps + 2) * 8.0 * (8 * n + 17)
    avail = available_memory()
    if avail is not None and need > avail / 2:
        raise SelfmotionError(
            f"{t_name} = {t_final:g} s at {dt_name} = {dt:g} s is {steps:.3g} steps, whose log "
            f"needs about {need / 1e9:.3g} GB; at most half of the {avail / 1e9:.3g} GB "
            f"available may be used: shorten {t_name} or enlarge {dt_name}"
        )
    return steps


def available_memory() -> int | None:
    """Bytes of memory available now (Linux MemAvailable, else physical memory), or None."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (AttributeError, ValueError, OSError):
        return None


def check_task_speed(speed: float, name: str) -> float:
    """A desired end-effector speed (m/s) below :data:`TASK_SPEED_MAX`."""
    if not (math.isfinite(speed) and speed <= TASK_SPEED_MAX):
        raise SelfmotionError(
            f"{name} asks for an end-effector speed of {speed:.3g} m/s; at most "
            f"{TASK_SPEED_MAX:g} m/s is allowed (is a length in mm or a frequency in Hz?)"
        )
    return speed


# ------------------------------------------------------------------------ files
def read_text(path: str | Path, what: str) -> str:
    """The text of the file ``path`` (UTF-8), or a SelfmotionError saying why it
    cannot be read (missing, a folder, no permission, not text)."""
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise SelfmotionError(
            f"cannot read {what} {p}: not a UTF-8 text file (byte {exc.start})"
        ) from None
    except OSError as exc:
        raise SelfmotionError(f"cannot read {what} {p}: {exc.strerror or exc}") from None


def check_folder_path(path: str | Path, what: str) -> Path:
    """A folder that exists or could be made: no path component is an existing file."""
    p = Path(path)
    for part in (p, *p.parents):
        if part.exists():
            if not part.is_dir():
                raise SelfmotionError(f"{what} {p}: {part} is a file, not a folder")
            break
    return p


@contextlib.contextmanager
def silenced_stderr() -> Iterator[None]:
    """Discard what C/C++ libraries write on file descriptor 2 while the block runs.

    Pinocchio's URDF parser prints its own error lines before raising; the
    exception is reworded into one SelfmotionError line, so those lines would
    make a second, raw message.
    """
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


# ------------------------------------------------------------------ environment
def mujoco_gl_values() -> tuple[str, ...]:
    """The values MuJoCo accepts for the MUJOCO_GL environment variable on this system."""
    values = ("", "glfw", "disable", "disabled", "off", "false", "0", "enable", "enabled", "on",
              "true", "1")  # fmt: skip
    system = platform.system()
    if system == "Linux":
        return (*values, "egl", "osmesa", "glx")
    if system == "Windows":
        return (*values, "wgl")
    if system == "Darwin":
        return (*values, "cgl")
    return values


def check_render_environment(environ: dict[str, str] | None = None) -> None:
    """Raise if MUJOCO_GL holds a value MuJoCo would refuse: ``import mujoco`` itself
    fails then (with or without rendering), so this runs before anything imports it."""
    env = os.environ if environ is None else environ
    value = env.get("MUJOCO_GL")
    if value is None:
        return
    if value.lower().strip() not in mujoco_gl_values():
        raise SelfmotionError(
            f"environment variable MUJOCO_GL={value!r} is not a MuJoCo rendering backend: "
            "use egl or osmesa (off-screen) or glfw (a display), or unset it"
        )


# --------------------------------------------------------------------- the CLI
def cli_number(bound: Bound) -> Callable[[str], float]:
    """An argparse ``type=`` that parses a flag's text and checks it against ``bound``.

    argparse prefixes the message with the flag ("argument --dt: ..."), so
    the message here says only what is allowed and what was given.
    """

    def parse(text: str) -> float:
        try:
            v = int(text) if bound.integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be {bound.describe()}, got {text!r}"
            ) from None
        if not bound.contains(float(v)):
            raise argparse.ArgumentTypeError(f"must be {bound.describe()}, got {text!r}")
        return v

    parse.__name__ = "integer" if bound.integer else "number"
    return parse
