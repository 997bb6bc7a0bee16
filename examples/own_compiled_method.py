"""Your own method on the compiled path: a numba kernel, registered, run in the compiled
loop and in the real-time step.

``compiled_centering`` is the method of ``own_method.py`` written as a kernel
that follows the contract of ``selfmotion.methods.kernel``:

    qd_ref = J^+ v + (I - J^+ J) k (q_mid - q),   v = xd_d + alpha e  (m/s),

with p = [k (1/s), q_mid (n, rad)]. Because the resolver has
``kernel_spec``, ``simulate`` runs it on the compiled loop (the kernel is
passed to the loop as a function, nothing else is compiled again) and
``RealtimeController`` runs it in the compiled real-time step. The kernel
must be defined at the top level of a module numba can import again by name.

    python examples/own_compiled_method.py [--t-final S]
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import numpy as np
from numba import njit

import selfmotion as sm
from selfmotion.methods import registry
from selfmotion.methods.base import Resolution, ResolverInput, StepStatus
from selfmotion.methods.common import call_kernel
from selfmotion.methods.kernel import KernelSpec

OK, SINGULAR = 0, 1  # selfmotion.core.status codes the kernel returns


@njit(cache=True, error_model="numpy")
def resolve_centering(p, mem, ws, q, qd, jac, axes, beta, grad, v, dt, qd_ref, w, e_n):  # type: ignore[no-untyped-def]
    """The methods.kernel contract; allocates (np.linalg.pinv) for brevity."""
    n = q.size
    for x in jac.flat:
        if not np.isfinite(x):
            return SINGULAR
    pinv = np.linalg.pinv(jac)
    k = p[0]
    for i in range(n):
        w[i] = 1.0
        e_n[i] = 0.0
    for i in range(n):
        task = 0.0
        for r in range(jac.shape[0]):
            task += pinv[i, r] * v[r]
        null = 0.0
        for j in range(n):
            pj = 0.0
            for r in range(jac.shape[0]):
                pj += pinv[i, r] * jac[r, j]
            nij = (1.0 if i == j else 0.0) - pj
            null += nij * k * (p[1 + j] - q[j])
        qd_ref[i] = task + null
    return OK


@dataclass(frozen=True)
class CenteringSettings:
    alpha: tuple[float, ...] = (2.0, 2.0, 2.0)  # 1/s, the task gain of v
    k: float = 2.0  # 1/s, the null-space gain


class CompiledCentering:
    """Pseudo-inverse tracking plus a pull towards mid-range, as a compiled kernel."""

    name = "compiled_centering"

    def __init__(self, lower: np.ndarray, upper: np.ndarray, settings: CenteringSettings) -> None:
        self.settings = settings
        self.memory = np.zeros(0)
        self._params = np.concatenate([[settings.k], 0.5 * (lower + upper)])

    def kernel_spec(self, n: int) -> KernelSpec:
        return KernelSpec(resolve_centering, self._params, 0)

    def reset(self) -> None:
        """No memory between steps."""

    def resolve(self, inp: ResolverInput) -> Resolution:
        v = inp.xd_d + np.asarray(self.settings.alpha) * inp.e
        code, qd_ref, w, e_n = call_kernel(resolve_centering, self._params, self.memory, inp, v)
        status = StepStatus.OK if code == OK else StepStatus.SINGULAR
        return Resolution(qd_ref=qd_ref, w=w, e_n=e_n, status=status)


def factory(scenario: sm.Scenario) -> CompiledCentering:
    settings = CenteringSettings(alpha=tuple(float(a) for a in scenario.alpha))
    return CompiledCentering(scenario.robot.lower, scenario.robot.upper, settings)


def main(t_final: float | None = None) -> None:
    if "compiled_centering" not in registry.names():
        registry.register("compiled_centering", factory, "pseudo-inverse + centering (numba)")
    scenario = sm.paper_scenario()
    if t_final is not None:
        scenario = scenario.with_(t_final=t_final)
    for loop in ("compiled", "python"):
        result = sm.run_scenario(
            scenario, "compiled_centering", options=sm.ControllerOptions(loop=loop)
        )
        stop = result.stop
        outcome = "completed" if stop is None else f"{stop.reason} at {stop.time:.4f} s"
        error = np.linalg.norm(result.log.e[-1]) * 1e3
        print(f"{loop:>8} loop: {outcome}, final |e| = {error:.2f} mm")
    rc = sm.RealtimeController(scenario, "compiled_centering")
    rc.reset(scenario.q0)
    x_d, xd_d = scenario.trajectory(0.0)
    tau = rc.step(0.0, scenario.q0.copy(), np.zeros(scenario.robot.n), x_d, xd_d)
    print(f"real-time step: status {rc.status.name}, |tau| = {np.linalg.norm(tau):.2f} N m")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--t-final", type=float, help="run length in s (default: the paper's 10)")
    main(parser.parse_args().t_final)
