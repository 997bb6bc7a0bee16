"""The configurations of docs/experiment.md's tables: one :class:`Case` per flag set of
``selfmotion experiment`` that a table row or the doc's text quotes.

Every row is the code path of ``selfmotion experiment --no-render``: the
experiment study, :func:`selfmotion.studies.experiment.experiment`, on the
:class:`ExperimentSettings` of :func:`settings` (the paper's scenario, t in
[0, 10] s, on the MuJoCo arm; the Python simulation loop: the compiled loop
has no MuJoCo plant). :mod:`selfmotion.studies.experiment_table` runs them.

What the rows are (CLI flags of ``selfmotion experiment``; all others at their
defaults: ``eq45``, 0.3 kg tool, 3 % Coulomb friction, 50 ms fault filter,
analogue velocity loop, dt = 2 ms, 4 physics steps per period):

* "paper beside ours": defaults, ``--projection sec51``, ``--projection sec51
  --payload 0``, both controllers.
* fault-filter sweep: ``--projection sec51 --payload 0 --fault-filter F`` for
  F = 0, 0.002, 0.005, 0.01, 0.02, 0.05 s, both controllers.
* sensitivity: one row per flag set listed in its first column; the payload
  and Coulomb sweeps run the proposed controller only.
* step sizes: ``--dt 1e-3`` and ``--substeps 8`` with and without the payload.
* joint-stop stiffness: ``--no-joint-limit-stop`` with MuJoCo's joint-limit
  time constant (``jnt_solref[:, 0]``, default 20 ms) set to 5, 2 and 1 ms.
  This is not a CLI flag: ``ExperimentSettings.joint_stop_timeconst``.
* start-up currents and the digital loop: figures quoted in the doc's text
  (first-step command, instantaneous currents, time above 3.91 A).
* ideal reference (skipped with ``--no-ideal``): ``selfmotion reproduce``'s
  rigid-body runs (dt = 1 ms), quoted in the doc for comparison.

Metrics: the stop (rule, time, joint or motor) as the safety system logged
it; min beta over the run and its index; the smallest joint-limit margin of
the measured q (rad) and its joint; |e| at the last sample (m); "past the
limit" = the largest overshoot of a limit (rad) and the time spent beyond it;
the peak instantaneous |I| after the start-up transient (t >= 0.1 s) and in
0.45 to 0.8 s (A, per control step the largest magnitude over its physics
steps, as the safety system records them).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.mujoco.plant import VelocityLoop
from selfmotion.studies.experiment import ExperimentSettings
from selfmotion.subtasks.apf import Projection

__all__ = ["KINDS", "Case", "cases", "settings"]

KINDS: tuple[Kind, ...] = ("conventional", "proposed")


@dataclass(frozen=True)
class Case:
    """One flag set of ``selfmotion experiment`` (see the module docstring).

    ``payload`` kg, ``coulomb`` fraction, ``fault_filter`` s, ``dt`` s,
    ``stop_timeconst`` s (None: MuJoCo's default joint-limit solref).
    """

    key: str
    flags: str
    kinds: tuple[Kind, ...] = KINDS
    projection: Projection = "eq45"
    hold: str = "midpoint"
    payload: float = 0.3
    coulomb: float = 0.03
    fault_filter: float = 0.05
    velocity_loop: VelocityLoop = "analog"
    gain_cap: float | None = None
    dt: float = 2e-3
    substeps: int = 4
    current_fault: bool = True
    joint_limit_stop: bool = True
    stop_timeconst: float | None = None
    t_final: float = 10.0


def cases() -> list[Case]:
    """Every configuration the doc's tables and text quote."""
    base = Case("defaults", "defaults (`eq45`, 0.3 kg, 3 % Coulomb)")
    s51 = replace(base, projection="sec51")
    s51p0 = replace(s51, payload=0.0)
    cap = replace(base, velocity_loop="digital", gain_cap=1.0)
    proposed: tuple[Kind, ...] = ("proposed",)
    out = [
        base,
        replace(base, key="payload0", flags="`--payload 0`", payload=0.0),
        replace(s51, key="sec51", flags="`--projection sec51`"),
        replace(s51p0, key="sec51_p0", flags="`sec51 --payload 0`"),
    ]
    out += [
        replace(
            s51, key=f"sec51_m{m:g}", flags=f"`sec51 --payload {m:g}`", kinds=proposed, payload=m
        )
        for m in (0.05, 0.1, 0.2, 0.5)
    ]
    out += [
        replace(
            s51p0,
            key=f"sec51_p0_c{c:g}",
            kinds=proposed,
            coulomb=c,
            flags=f"`sec51 --payload 0 --coulomb-fraction {c:g}`",
        )
        for c in (0.0, 0.06, 0.10)
    ]
    out += [
        replace(s51p0, key="sec51_p0_zoh", flags="`sec51 --payload 0 --hold zoh`", hold="zoh"),
        replace(s51p0, key="sec51_p0_dt1", flags="`sec51 --payload 0 --dt 1e-3`", dt=1e-3),
        replace(base, key="ff0", flags="`--fault-filter 0`", fault_filter=0.0),
        replace(
            s51,
            key="sec51_digital",
            flags="`sec51 --velocity-loop digital`",
            velocity_loop="digital",
        ),
        replace(cap, key="cap", flags="`--velocity-loop digital --gain-cap 1`"),
        replace(cap, key="cap_sec51", flags="same, `--projection sec51`", projection="sec51"),
        replace(
            cap,
            key="cap_sec51_p0",
            flags="same, `--projection sec51 --payload 0`",
            projection="sec51",
            payload=0.0,
        ),
        replace(base, key="nolimit", flags="`--no-joint-limit-stop`", joint_limit_stop=False),
        replace(
            s51, key="sec51_nolimit", flags="`sec51 --no-joint-limit-stop`", joint_limit_stop=False
        ),
    ]
    out += [
        replace(
            s51p0,
            key=f"sec51_p0_ff{f:g}",
            fault_filter=f,
            flags=f"`sec51 --payload 0 --fault-filter {f:g}`",
        )
        for f in (0.0, 0.002, 0.005, 0.01, 0.02)
    ]
    out += [
        replace(base, key="dt1", flags="`--dt 1e-3`", dt=1e-3),
        replace(s51, key="sec51_dt1", flags="`sec51 --dt 1e-3`", dt=1e-3),
        replace(base, key="sub8", flags="`--substeps 8`", substeps=8),
        replace(s51p0, key="sec51_p0_sub8", flags="`sec51 --payload 0 --substeps 8`", substeps=8),
        replace(
            cap,
            key="cap_ff0",
            flags="`--velocity-loop digital --gain-cap 1 --fault-filter 0`",
            fault_filter=0.0,
        ),
        replace(
            s51,
            key="sec51_digital_free",
            flags="`sec51 --velocity-loop digital --no-current-fault --no-joint-limit-stop`",
            velocity_loop="digital",
            current_fault=False,
            joint_limit_stop=False,
        ),
    ]
    out += [
        replace(
            base,
            key=f"nolimit_stop{tc * 1e3:g}ms",
            kinds=("conventional",),
            flags=f"`--no-joint-limit-stop`, joint-stop time constant {tc * 1e3:g} ms",
            joint_limit_stop=False,
            stop_timeconst=tc,
        )
        for tc in (0.005, 0.002, 0.001)
    ]
    return out


def settings(case: Case, kind: Kind) -> ExperimentSettings:
    """The experiment study's settings for one controller on one configuration."""
    return ExperimentSettings(
        options=ControllerOptions(projection=case.projection, reference_hold=case.hold),
        dt=case.dt,
        t_final=case.t_final,
        substeps=case.substeps,
        velocity_loop=case.velocity_loop,
        gain_cap=case.gain_cap,
        payload=case.payload,
        coulomb_fraction=case.coulomb,
        fault_filter=case.fault_filter,
        current_fault=case.current_fault,
        joint_limit_stop=case.joint_limit_stop,
        coast=0.0,
        joint_stop_timeconst=case.stop_timeconst,
        kinds=(kind,),
    )
