"""Obstacle and self-collision avoidance subtasks (issue 12).

One beta per monitored pair of *bodies* (a link of the arm and an obstacle,
or two non-adjacent links):

    beta_k(q) = (d_k(q) - d_safe) / length_scale,   d_k = min over the geometry
    pairs (g1 on body 1, g2 on body 2) of d(g1, g2),

positive while the bodies are more than d_safe apart. We take the minimum per
body pair rather than one beta per geometry pair: the number of betas (and of
columns in the logs) stays at links x obstacles whatever the geometry, and a
body pair's beta is the quantity the safety rule cares about; the minimum
switches between geometries of one body only where two of them are equally
close (a non-smooth point like a witness-feature switch).

Gradient: d beta_k / dq = n^T (J_p2 - J_p1) / length_scale at the minimising
geometry pair (selfmotion.geometry.distance), with n the unit normal from
body 1 (the link) to body 2 (the obstacle, whose J_p2 = 0, or the other link).

``length_scale`` (m, default 1) only rescales beta for the APF's
y = exp(-k_s beta) (22): with 1 m, beta is the clearance in metres.

Evaluation: when the geometry is made of primitives the distance kernels take
(geometry.distance, backend "kernel": the WAM, any scene), ``evaluate`` runs
``geometry.block.distance_block_into`` on the packed block ``block`` with
Pinocchio's joint frames; the compiled step runs the same kernel on the same
block with the chain's frames (control.step.subtasks_stage). Otherwise
(meshes: the Panda's URDF) it takes coal's distances and runs on the Python
loop only.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.jit import njit
from selfmotion.core.validation import FloatArray, check_positive
from selfmotion.geometry import block as gb
from selfmotion.geometry import pairs as gp
from selfmotion.geometry.collision import CollisionModel
from selfmotion.geometry.distance import PairDistances, PairResult
from selfmotion.geometry.scene import Scene
from selfmotion.robot.model import Kinematics
from selfmotion.subtasks.base import SubtaskValues

__all__ = ["IntArray", "ObstacleSubtask", "SelfCollisionSubtask"]

IntArray = NDArray[np.int64]


class _BodyPairSubtask:
    """beta per body pair from the minimum over its geometry pairs."""

    name = "distance"

    def __init__(
        self,
        collision: CollisionModel,
        scene: Scene | None,
        pairs: Sequence[tuple[int, int]],
        d_safe: float,
        length_scale: float,
        backend: str = "auto",
    ) -> None:
        if not np.isfinite(d_safe) or d_safe < 0.0 or d_safe > 1.0:
            raise SelfmotionError(f"d_safe must be in [0, 1] m, got {d_safe!r}")
        self.d_safe = float(d_safe)
        self.length_scale = check_positive(length_scale, "length_scale (m)")
        probe = PairDistances(collision, scene, pairs, backend)
        keys = [probe.pair_label(i) for i in range(probe.k)]
        groups: list[tuple[str, str]] = []
        for key in keys:
            if key not in groups:
                groups.append(key)
        group_of = np.array([groups.index(key) for key in keys], dtype=np.int64)
        order = np.argsort(group_of, kind="stable")
        self.distances = PairDistances(collision, scene, [probe.pairs[i] for i in order], backend)
        self.group = group_of[order]
        self._starts = np.searchsorted(self.group, np.arange(len(groups) + 1)).astype(np.int64)
        self.groups = groups
        self.size = len(groups)
        self.last: PairResult | None = None
        self.last_pair = np.zeros(self.size, dtype=np.int64)
        if self.size == 0:
            raise SelfmotionError(f"{self.name}: no pairs to monitor")
        d = self.distances
        # the packed block the kernel (and the compiled step) evaluates; None on coal
        self.block: np.ndarray | None = None
        if d.backend == "kernel":
            self.block = d.pack_block(self._starts, self.d_safe, self.length_scale)
            ng = d.table.shape[0]  # type: ignore[union-attr]
            self._ws = np.zeros(gb.block_scratch_size(ng, d.k, self.size))
            self._res_at = gp.WORLD_STRIDE * ng
            self._best_at = self._res_at + gp.PAIR_STRIDE * d.k

    @property
    def compiled_reason(self) -> str | None:
        """Why this block has no compiled form (None if it has one)."""
        return None if self.block is not None else self.distances.kernel_reason

    def body_distances(self, q: FloatArray) -> tuple[FloatArray, IntArray]:
        """(d_k, index of the minimising geometry pair) for every body pair at q."""
        dist = self.distances.distances(np.asarray(q, dtype=float))
        best = _group_argmin(dist, self._starts)
        self.last_pair = best
        return dist[best], best

    def evaluate(self, q: FloatArray, kin: Kinematics) -> SubtaskValues:
        """beta_k = (d_k - d_safe)/length_scale and its gradient (module docstring).

        ``last`` keeps the witness data of the minimising pairs (row k: body pair k).
        """
        if self.block is not None:
            frames, jac6 = self.distances.frames(np.asarray(q, dtype=float))
            beta = np.empty(self.size)
            grad = np.empty((self.size, self.distances.robot.n))
            ws = self._ws
            gb.distance_block_into(self.block, 0, frames, 0, jac6, 0, beta, grad, 0, ws, 0)
            k = self.distances.k
            res = ws[self._res_at : self._res_at + gp.PAIR_STRIDE * k].reshape(k, gp.PAIR_STRIDE)
            best = ws[self._best_at : self._best_at + self.size].astype(np.int64)
            self.last_pair = best
            rb = res[best]
            self.last = PairResult(res[:, 0].copy(), best, rb[:, 1:4], rb[:, 4:7], rb[:, 7:10])
            return SubtaskValues(beta=beta, gradient=grad)
        d, best = self.body_distances(q)
        res_c = self.distances.witnesses(best)
        self.last = res_c
        grad = self.distances.gradient(res_c)
        return SubtaskValues(
            beta=(d - self.d_safe) / self.length_scale, gradient=grad / self.length_scale
        )

    def labels(self) -> list[str]:
        return [f"d({a},{b})" for a, b in self.groups]


class ObstacleSubtask(_BodyPairSubtask):
    """beta_k = d(link, obstacle) - d_safe for every moving link with geometry and
    every obstacle of the scene (links x obstacles betas, link-major).

    ``links``: the bodies to monitor (names as in ``collision.links``; default
    every body on a joint other than the world). ``backend``: "auto" (the
    distance kernels when the geometry is made of their primitives) or "coal".
    """

    name = "obstacles"

    def __init__(
        self,
        collision: CollisionModel,
        scene: Scene,
        d_safe: float = 0.05,
        links: Sequence[str] | None = None,
        length_scale: float = 1.0,
        backend: str = "auto",
    ) -> None:
        if len(scene) == 0:
            raise SelfmotionError("ObstacleSubtask needs a scene with at least one obstacle")
        known = collision.link_names()
        chosen = list(links) if links is not None else known
        for name in chosen:
            if name not in known:
                raise SelfmotionError(f"unknown link {name!r}; links: {', '.join(known)}")
        n_arm = len(collision.links)
        pairs = [
            (g, n_arm + o)
            for g in range(n_arm)
            if collision.links[g] in chosen and collision.joint_of(g) > 0
            for o in range(len(scene))
        ]
        super().__init__(collision, scene, pairs, d_safe, length_scale, backend)


class SelfCollisionSubtask(_BodyPairSubtask):
    """beta_k = d(link a, link b) - d_safe for the body pairs of
    ``collision.self_pairs`` (non-adjacent links, see
    :func:`selfmotion.geometry.collision.self_collision_pairs`)."""

    name = "self_collision"

    def __init__(
        self,
        collision: CollisionModel,
        d_safe: float = 0.02,
        length_scale: float = 1.0,
        backend: str = "auto",
    ) -> None:
        super().__init__(collision, None, collision.self_pairs, d_safe, length_scale, backend)


@njit(cache=True, error_model="numpy")
def _group_argmin(dist: np.ndarray, starts: np.ndarray) -> np.ndarray:
    """Index of the smallest entry of each contiguous group [starts[g], starts[g+1])."""
    out = np.empty(starts.size - 1, dtype=np.int64)
    for g in range(starts.size - 1):
        best = starts[g]
        for i in range(starts[g] + 1, starts[g + 1]):
            if dist[i] < dist[best]:
                best = i
        out[g] = best
    return out
