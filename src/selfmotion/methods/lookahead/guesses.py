"""Where a window's solve starts (selfmotion.methods.lookahead): the previous
solution shifted by whole knots, with its multipliers (a warm start); that
solution resampled at another problem's knots; or cold: the global plan over the
window, else a kinematic DLS rollout from the start state,

    qd = J^#_lambda (xd_d + 5 (x_d - x)) + k (I - J^# J) g,   g_i = -(q_i - mid_i) / half_i^2

(lambda = 0.05 m; k = ``centring``, a null-space pull toward the middle of the
box, 0 for the plain rollout), clipped to the velocity bound and the box."""

from __future__ import annotations

import numpy as np

from selfmotion.core.validation import FloatArray
from selfmotion.feasibility.transcription import first_guess
from selfmotion.methods.common import damped_inverse
from selfmotion.methods.lookahead.settings import _EPS_T
from selfmotion.methods.lookahead.state import ResolverState
from selfmotion.methods.lookahead.window_problem import WindowProblem
from selfmotion.tasks.so3 import log3, quaternion_to_matrix

__all__ = ["InitialGuesses"]


def _shift_columns(a: FloatArray, s: int, tail: str) -> FloatArray:
    """a (rows, cols) moved s columns to the left; the freed columns repeat the last
    one (tail "hold") or are zero (tail "zero")."""
    out = np.empty_like(a)
    cols = a.shape[1]
    s = min(s, cols - 1)
    out[:, : cols - s] = a[:, s:]
    out[:, cols - s :] = a[:, -1:] if tail == "hold" else 0.0
    return out


class InitialGuesses(ResolverState):
    """The starting points of the window's and the global plan's solves."""

    def cold_guess(
        self, start: float, q0: FloatArray, qd0: FloatArray, pb: WindowProblem
    ) -> FloatArray:
        """The global plan over the window when there is one (resampled at its knots),
        else a kinematic DLS rollout (lambda 0.05 m, gain 5 1/s), clipped to the box."""
        if self.global_ is not None:
            states = [self.global_.at(start + j * pb.h)[0] for j in range(pb.knots + 1)]
            q = np.clip(np.array(states).T, pb.box[0][:, None], pb.box[1][:, None])
            q[:, 0] = q0
            return pb.pack(*first_guess(q, pb.h, qd0, self.v_max, self.a_max))
        return pb.pack(*self.rollout(start, q0, qd0, pb.knots, pb.h, pb.box))

    def rollout(
        self,
        start: float,
        q0: FloatArray,
        qd0: FloatArray,
        big_n: int,
        h: float,
        box: tuple[FloatArray, FloatArray],
        centring: float = 0.0,
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(q, qd, u) knots of a kinematic DLS rollout (lambda 0.05 m, gain 5 1/s) from
        ``start``, ``big_n`` intervals of h, clipped to the velocity bound and the box.
        ``centring`` k (rad^2/s) adds k (I - J# J) g, g_i = -(q_i - mid_i) / half_i^2,
        a null-space pull toward the middle of the box (0: plain DLS)."""
        robot = self.robot
        lo, hi = box
        mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        q = np.clip(q0, lo, hi)
        knots = np.empty((robot.n, big_n + 1))
        knots[:, 0] = q0
        sub = 4
        for j in range(1, big_n + 1):
            for i in range(sub):
                t = start + (j - 1 + i / sub) * h
                if self.t_final is not None:
                    t = min(t, self.t_final)
                jac, v = self._rollout_rows(float(t), q)
                jp = damped_inverse(jac, 0.05)
                qd = jp @ v
                if centring > 0.0:
                    g = -(q - mid) / half**2
                    qd = qd + centring * (g - jp @ (jac @ g))
                q = np.clip(q + (h / sub) * np.clip(qd, -self.v_max, self.v_max), lo, hi)
            knots[:, j] = q
        return first_guess(knots, h, qd0, self.v_max, self.a_max)

    def _rollout_rows(self, t: float, q: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(J, v) of the rollout at (t, q): J (3, n) and v = xd_d + 5 (x_d - x); on a pose
        task six rows, J = [J_p ; L J_w] and v = [v_d + 5 (p_d - p) ; L (w_d + 5
        log3(R_d R^T))], as the pose oracle's first guess (feasibility.pose_targets)."""
        x_d, xd_d = self.trajectory(t)
        kin = self.robot.kinematics(q)
        if self.length is None:
            return kin.jacobian, np.asarray(xd_d) + 5.0 * (np.asarray(x_d) - kin.x)
        assert kin.rotation is not None and kin.angular is not None
        x_d, xd_d = np.asarray(x_d, dtype=float), np.asarray(xd_d, dtype=float)
        length = self.length
        e_o = log3(quaternion_to_matrix(x_d[3:7], "x_d's quaternion") @ kin.rotation.T)
        jac = np.vstack([kin.jacobian, length * kin.angular])
        v = np.concatenate(
            [xd_d[:3] + 5.0 * (x_d[:3] - kin.x), length * (xd_d[3:6] + 5.0 * e_o)]
        )
        return jac, v

    def resampled_guess(self, start: float, pb: WindowProblem) -> FloatArray:
        """The last solution evaluated at ``pb``'s knots from ``start`` (held at its end)."""
        prev = self.last_solution
        assert prev is not None
        states = [prev.at(start + j * pb.h) for j in range(pb.knots + 1)]
        q = np.clip(np.array([a for a, _ in states]).T, pb.box[0][:, None], pb.box[1][:, None])
        qd0 = states[0][1]
        return pb.pack(*first_guess(q, pb.h, qd0, self.v_max, self.a_max))

    def warm_guess(
        self, start: float, pb: WindowProblem
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray] | None]:
        """The last solution shifted to ``start`` (whole knots), with its multipliers."""
        prev = self.last_solution
        assert prev is not None
        shift = round((start - prev.start) / pb.h)
        q = _shift_columns(prev.q, shift, "hold")
        qd = _shift_columns(prev.qd, shift, "zero")
        u = _shift_columns(prev.u, shift, "zero")
        if shift > 0 and self.global_ is not None:
            # The knots past the previous window's end: the global plan's.
            k = pb.knots
            for j in range(k + 1 - shift, k + 1):
                q[:, j], qd[:, j] = self.global_.at(start + j * pb.h)
            u[:, k - shift :] = np.clip(
                np.diff(qd[:, k - shift :], axis=1) / pb.h,
                -self.a_max[:, None],
                self.a_max[:, None],
            )
        if shift > 0:
            q[:, -shift:] = np.clip(q[:, -shift:], pb.box[0][:, None], pb.box[1][:, None])
        z0 = pb.pack(q, qd, u)
        lx_q, lx_v, lx_u = pb.unpack(prev.lam_x)
        lam_x = pb.pack(
            _shift_columns(lx_q, shift, "zero"),
            _shift_columns(lx_v, shift, "zero"),
            _shift_columns(lx_u, shift, "zero"),
        )
        # lam_g: three blocks (q dynamics, qd dynamics, midpoints), each (n, N) in F order,
        # then with torque rows three (k, N) blocks (interval starts, midpoints, ends).
        n, k = pb.n, pb.knots
        shapes = [n] * 3 + [pb.n_rows] * (3 if pb.n_rows else 0)
        blocks, at = [], 0
        for rows in shapes:
            block = prev.lam_g[at : at + rows * k].reshape((rows, k), order="F")
            blocks.append(_shift_columns(block, shift, "zero").ravel(order="F"))
            at += rows * k
        lam_g = np.concatenate(blocks)
        return z0, (lam_x, lam_g)

    def guess(
        self, start: float, q0: FloatArray, qd0: FloatArray, pb: WindowProblem
    ) -> tuple[FloatArray, tuple[FloatArray, FloatArray] | None, bool]:
        """(z0, multipliers or None, warm): the last solution shifted by whole knots
        (same problem) with its multipliers, or resampled at ``pb``'s knots (another
        problem), or the cold DLS rollout."""
        s, prev = self.settings, self.last_solution
        if not s.warm_start or prev is None or start - prev.start < -_EPS_T:
            return self.cold_guess(start, q0, qd0, pb), None, False
        shift = (start - prev.start) / pb.h
        whole = abs(shift - round(shift)) < 1e-6 and 0 < round(shift) < pb.knots
        if prev.problem is pb and whole:
            z0, mult = self.warm_guess(start, pb)
        else:
            z0, mult = self.resampled_guess(start, pb), None
        z0[: pb.n] = q0  # the first knot is fixed by the bounds anyway
        z0[pb.n * (pb.knots + 1) : pb.n * (pb.knots + 2)] = qd0
        return z0, mult, True
