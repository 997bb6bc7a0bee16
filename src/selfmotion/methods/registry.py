"""One registry for every redundancy-resolution method: name -> factory(scenario) -> Resolver.

Built-in entries (see docs/baselines.md for equations and parameters):

========================  ==================================================
conventional              APF, W = I (the paper's (26))
proposed                  fuzzy weighted APF, g as printed in (45)
proposed_sec51            fuzzy weighted APF, g as written in Section 5.1
gradient_projection       Liegeois 1977
wln                       Chan and Dubey 1995
wln_nullspace             WLN + weighted null-space term (manipulability)
dls                       damped least squares, variable damping
task_priority             Chiaverini 1997, APF subtasks as secondary task
qp                        QP differential IK (pink/mink formulation)
safe_qp                   the QP with the safe box (margin, braking, rate)
sns                       Saturation in the Null Space, task scaling
safe_wln                  WLN inside the safety layer
safe_proposed             proposed (eq45) inside the safety layer
lookahead                 receding-horizon plan (IPOPT, 10 Hz) tracked in the safe box
fuzzy_limits              APF with fuzzy W from the limit distance and its rate (uDEAS-tuned)
pink                      pink's solve_ik (frame + posture task, limits, daqp); ``peers`` extra
mink                      mink's solve_ik on the arm's MJCF, the same tasks; ``peers`` extra
torque_qp                 safe_qp + the torque law's effort (current) limits as rows
torque_lookahead          lookahead, its plans and tracking inside the torque limits
========================  ==================================================

A user adds a method with :func:`register`::

    from selfmotion.methods import registry
    registry.register("mine", lambda scenario: MyResolver(scenario.robot), "my method")

Every method is run inside the same :class:`TaskSpaceController` (torque law
(41)) with the paper's subtasks (62), (63) evaluated and logged, so beta_i
and the success criteria mean the same thing for all of them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray
from selfmotion.methods.apf import apf_resolver
from selfmotion.methods.base import Resolver
from selfmotion.methods.dls import DlsResolver, DlsSettings
from selfmotion.methods.fuzzy_limits import FuzzyLimitsResolver, FuzzyLimitsSettings
from selfmotion.methods.gradient_projection import (
    GradientProjectionResolver,
    GradientProjectionSettings,
)
from selfmotion.methods.options import ControllerOptions, Kind
from selfmotion.methods.peer_common import PeerSettings
from selfmotion.methods.qp import QpResolver, QpSettings
from selfmotion.methods.safe_qp import SafeQpResolver, SafeQpSettings
from selfmotion.methods.safety_layer import SafeResolver
from selfmotion.methods.sns import SnsResolver, SnsSettings
from selfmotion.methods.task_priority import TaskPriorityResolver, TaskPrioritySettings
from selfmotion.methods.torque_qp import TorqueQpResolver, TorqueQpSettings
from selfmotion.methods.wln import WlnResolver, WlnSettings
from selfmotion.methods.wln_nullspace import WlnNullspaceResolver, WlnNullspaceSettings
from selfmotion.robot.limits import arm_limits, velocity_limits
from selfmotion.scenarios.paper import Scenario
from selfmotion.subtasks.apf import Projection

__all__ = [
    "Entry",
    "OptionsFactory",
    "ResolverFactory",
    "build_resolver",
    "entry",
    "names",
    "peer_factory",
    "register",
    "unregister",
]

ResolverFactory = Callable[[Scenario], Resolver]
OptionsFactory = Callable[[Scenario, ControllerOptions], Resolver]


@dataclass(frozen=True)
class Entry:
    """A registered method: its factory and a one-line description.

    ``factory(scenario)`` builds a fresh resolver; a built-in whose resolver
    reads the :class:`ControllerOptions` (the APF methods: projection, fuzzy
    engine) also has ``options_factory(scenario, options)``, which
    :func:`build_resolver` prefers (``factory`` is it with the default options).
    """

    name: str
    factory: ResolverFactory
    description: str
    options_factory: OptionsFactory | None = None


_REGISTRY: dict[str, Entry] = {}


def register(
    name: str, factory: ResolverFactory, description: str = "", replace: bool = False
) -> None:
    """Add a method under ``name`` (letters, digits, '_' and '-')."""
    if not name or not all(c.isalnum() or c in "_-" for c in name):
        raise SelfmotionError(f"invalid method name {name!r}: use letters, digits, '_' or '-'")
    if name in _REGISTRY and not replace:
        raise SelfmotionError(f"a method named {name!r} is already registered")
    _REGISTRY[name] = Entry(name, factory, description)


def _register_with_options(name: str, factory: OptionsFactory, description: str) -> None:
    def with_defaults(s: Scenario) -> Resolver:
        return factory(s, ControllerOptions())

    _REGISTRY[name] = Entry(name, with_defaults, description, options_factory=factory)


def unregister(name: str) -> None:
    """Remove a method (KeyError-free: unknown names raise SelfmotionError)."""
    entry(name)
    del _REGISTRY[name]


def names() -> list[str]:
    """Registered method names, in registration order."""
    return list(_REGISTRY)


def entry(name: str) -> Entry:
    try:
        return _REGISTRY[name]
    except KeyError:
        raise SelfmotionError(
            f"unknown controller {name!r}; known: {', '.join(_REGISTRY)}"
        ) from None


def build_resolver(
    name: str, scenario: Scenario, options: ControllerOptions | None = None
) -> Resolver:
    """A fresh resolver of method ``name`` for ``scenario`` (``options`` for the methods
    that read them, the APF ones; validated by the caller)."""
    e = entry(name)
    if e.options_factory is not None:
        resolver = e.options_factory(scenario, options or ControllerOptions())
    else:
        resolver = e.factory(scenario)
    resolver.name = name
    return resolver


# ----------------------------------------------------------------- built-ins
def _alpha(s: Scenario) -> tuple[float, ...]:
    return tuple(float(a) for a in s.alpha)


def _apf(kind: Kind, projection: Projection | None) -> OptionsFactory:
    """An APF method; ``projection`` fixes the projection of (45) the name stands for
    (proposed_sec51), None takes the options' (conventional, proposed)."""

    def factory(s: Scenario, options: ControllerOptions) -> Resolver:
        if projection is not None:
            options = replace(options, projection=projection)
        return apf_resolver(s, kind, options)

    return factory


def _vmax(s: Scenario) -> FloatArray:
    return velocity_limits(s.robot.model.velocityLimit)


def _safe(inner: ResolverFactory) -> ResolverFactory:
    def factory(s: Scenario) -> Resolver:
        return SafeResolver(inner(s), s.robot.lower, s.robot.upper, velocity_limit=_vmax(s))

    return factory


def _wln(s: Scenario) -> Resolver:
    return WlnResolver(s.robot.lower, s.robot.upper, WlnSettings(alpha=_alpha(s)))


def _register_builtins() -> None:
    _register_with_options("conventional", _apf("conventional", None), "APF, W = I (26)")
    _register_with_options(
        "proposed", _apf("proposed", None), "fuzzy weighted APF, (45) as printed"
    )
    _register_with_options(
        "proposed_sec51", _apf("proposed", "sec51"), "fuzzy weighted APF, g of Section 5.1"
    )
    register(
        "gradient_projection",
        lambda s: GradientProjectionResolver(
            s.robot.lower, s.robot.upper, GradientProjectionSettings(alpha=_alpha(s))
        ),
        "Liegeois gradient projection, joint-range criterion",
    )
    register("wln", _wln, "Chan-Dubey weighted least-norm")
    register(
        "wln_nullspace",
        lambda s: WlnNullspaceResolver(
            s.robot.lower, s.robot.upper, WlnNullspaceSettings(alpha=_alpha(s))
        ),
        "WLN + weighted null-space term (manipulability)",
    )
    register("dls", lambda s: DlsResolver(DlsSettings(alpha=_alpha(s))), "variable-damping DLS")
    register(
        "task_priority",
        lambda s: TaskPriorityResolver(TaskPrioritySettings(alpha=_alpha(s), ks=s.ks)),
        "Chiaverini SR task priority, APF subtasks secondary",
    )
    register(
        "qp",
        lambda s: QpResolver(
            s.robot.lower,
            s.robot.upper,
            velocity_limits(s.robot.model.velocityLimit),
            QpSettings(alpha=_alpha(s)),
        ),
        "QP differential IK, hard position/velocity limits (pink/mink)",
    )
    register(
        "safe_qp",
        lambda s: SafeQpResolver(
            s.robot.lower, s.robot.upper, _vmax(s), SafeQpSettings(alpha=_alpha(s))
        ),
        "QP with margin, braking-distance, one-step, velocity and rate bounds",
    )
    register(
        "sns",
        lambda s: SnsResolver(s.robot.lower, s.robot.upper, _vmax(s), SnsSettings(alpha=_alpha(s))),
        "Saturation in the Null Space with task scaling (Flacco et al.)",
    )
    register("safe_wln", _safe(_wln), "WLN inside the safety layer")
    register(
        "safe_proposed",
        _safe(lambda s: apf_resolver(s, "proposed", ControllerOptions())),
        "fuzzy weighted APF (45) inside the safety layer",
    )
    register(
        "fuzzy_limits",
        _fuzzy_limits,
        "APF, fuzzy W from the limit distance and its rate (uDEAS-tuned z)",
    )
    register("lookahead", _lookahead, "receding-horizon IPOPT plan on x_d(t), safe-box tracking")
    register(
        "pink", peer_factory("pink"),
        "pink's solve_ik: frame + posture task, limits, daqp (peers extra)",
    )  # fmt: skip
    register(
        "mink", peer_factory("mink"),
        "mink's solve_ik on the arm's MJCF, same tasks (peers extra)",
    )  # fmt: skip
    register(
        "torque_qp",
        _torque_qp,
        "safe_qp + the torque law's effort/current limits as rows (dynamic mode)",
    )
    register(
        "torque_lookahead",
        _torque_lookahead,
        "lookahead planning and tracking inside the torque/current limits (dynamic mode)",
    )


def _torque_qp(s: Scenario) -> Resolver:
    settings = TorqueQpSettings(qp=SafeQpSettings(alpha=_alpha(s)))
    return TorqueQpResolver(s.robot.lower, s.robot.upper, _vmax(s), arm_limits(s.robot), settings)


def _fuzzy_limits(s: Scenario) -> Resolver:
    settings = FuzzyLimitsSettings(alpha=_alpha(s), ks=s.ks)
    return FuzzyLimitsResolver(s.robot.lower, s.robot.upper, settings)


def _lookahead(s: Scenario) -> Resolver:
    # Imported here: the planner needs casadi (the 'feasibility' extra), the rest does not.
    from selfmotion.methods.lookahead import LookaheadResolver, LookaheadSettings

    settings = LookaheadSettings(alpha=_alpha(s))
    return LookaheadResolver(
        s.robot, s.trajectory, s.t_final, _vmax(s), settings, label=s.name, task=s.task
    )


def _torque_lookahead(s: Scenario) -> Resolver:
    from selfmotion.methods.lookahead import LookaheadResolver, LookaheadSettings

    settings = LookaheadSettings(alpha=_alpha(s), torque_limits=True)
    return LookaheadResolver(
        s.robot, s.trajectory, s.t_final, _vmax(s), settings, label=s.name,
        name="torque_lookahead", limits=arm_limits(s.robot), task=s.task,
    )  # fmt: skip


def peer_factory(peer: str, settings: PeerSettings | None = None) -> ResolverFactory:
    """The factory of the registered ``pink`` or ``mink`` with ``settings`` (None: the
    defaults the registry uses): the velocity limit and task every method gets."""

    def build(s: Scenario) -> Resolver:
        # Imported here: pink and mink are optional dependencies (the 'peers' extra).
        if peer == "pink":
            from selfmotion.methods.pink_ik import PinkResolver

            return PinkResolver(s.robot, s.q0, _vmax(s), settings, task=s.task)
        if peer == "mink":
            from selfmotion.methods.mink_ik import MinkResolver

            return MinkResolver(s.robot, s.q0, _vmax(s), settings, task=s.task)
        raise SelfmotionError(f"peer must be one of pink, mink, got {peer!r}")

    return build


_register_builtins()
