"""uDEAS: the univariate dynamic encoding algorithm for searches (Kim & Kim 2007).

A bounded, derivative-free minimiser on binary strings, as the paper's
Section 5.1 uses to find z1..z6 (its refs. 28-30). Our reading (docs/tuning.md):

* Encoding: row i of an n x m binary matrix is the integer N_i of m bits; it
  decodes to x_i = lb_i + (ub_i - lb_i) N_i / (2^m - 1), so the all-0 row is
  lb_i, the all-1 row is ub_i, and appending a 0 (1) bit lowers (raises) x_i.
* Session m -> m+1, rows one at a time in index order, the others held:
  BSS evaluates the children 2 N_i and 2 N_i + 1 (length m+1), keeps the
  better (ties to the '0' child) even if it is worse than the parent, and
  takes its side as the direction d_i = +-1; UDS then tries N_i + d_i at the
  same length while the cost strictly decreases, stopping at the first
  failure or at the all-0 / all-1 row.
* A restart starts from a random n x m0 matrix and runs sessions up to m_max;
  the answer is the best point evaluated over all restarts.
* Optional history check: a restart whose matrix, on reaching the check
  depth m_hc, equals the one an earlier restart had there stops early.

Every candidate is keyed by its exact rational value per row (N_i / (2^m - 1)
reduced), so the same point reached at two string lengths is evaluated once.
Restarts run concurrently in lock-step rounds: in each round every active
restart asks for its next candidates (1 or 2), the unique new ones are
evaluated together (one batch, so in parallel), and the restarts resume in
index order. A restart's path depends only on its own seed and costs, so the
result depends on ``seed`` and the settings, not on the number of workers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from selfmotion.core.errors import SelfmotionError
from selfmotion.core.validation import FloatArray

__all__ = [
    "BatchObjective",
    "HistoryPoint",
    "Key",
    "Matrix",
    "RestartRecord",
    "RestartStatus",
    "RunStatus",
    "UdeasResult",
    "UdeasSettings",
    "bits",
    "candidate_key",
    "decode",
    "minimize",
]

Matrix = tuple[tuple[int, ...], tuple[int, ...]]
"""(N_1..N_n, m_1..m_n): row integers and their string lengths."""

Key = tuple[tuple[int, int], ...]
"""Exact value of a candidate: per row the reduced fraction N_i / (2^m_i - 1)."""

BatchObjective = Callable[[Sequence[FloatArray]], list[float]]
"""Costs of a batch of points (evaluated in any order, returned in input order)."""

RunStatus = Literal["completed", "budget", "interrupted"]
RestartStatus = Literal["completed", "history", "budget", "interrupted", "not_started"]


@dataclass(frozen=True)
class UdeasSettings:
    """Parameters of a uDEAS run.

    initial_length m0 and max_length m_max are row lengths in bits; restarts is
    the number of multistarts; budget caps the number of distinct cost
    evaluations (None: no cap); history_depth m_hc enables the history check
    (None: off); concurrent_restarts caps how many restarts run at once
    (None: all of them).
    """

    initial_length: int = 2
    max_length: int = 16
    restarts: int = 10
    budget: int | None = None
    seed: int = 0
    history_depth: int | None = None
    concurrent_restarts: int | None = None

    def validated(self) -> UdeasSettings:
        if self.initial_length < 1:
            raise SelfmotionError(f"initial string length must be >= 1, got {self.initial_length}")
        if self.max_length < self.initial_length:
            raise SelfmotionError(
                f"maximum string length {self.max_length} is below the initial length "
                f"{self.initial_length}"
            )
        if self.max_length > 52:
            raise SelfmotionError(
                f"maximum string length {self.max_length} exceeds 52 bits (float resolution)"
            )
        if self.restarts < 1:
            raise SelfmotionError(f"restarts must be >= 1, got {self.restarts}")
        if self.budget is not None and self.budget < 1:
            raise SelfmotionError(f"evaluation budget must be >= 1, got {self.budget}")
        if self.seed < 0:
            raise SelfmotionError(f"seed must be >= 0, got {self.seed}")
        if self.history_depth is not None and not (
            self.initial_length < self.history_depth <= self.max_length
        ):
            raise SelfmotionError(
                f"history check depth must lie in ({self.initial_length}, {self.max_length}], "
                f"got {self.history_depth}"
            )
        if self.concurrent_restarts is not None and self.concurrent_restarts < 1:
            raise SelfmotionError(
                f"concurrent restarts must be >= 1, got {self.concurrent_restarts}"
            )
        return self


@dataclass(frozen=True)
class RestartRecord:
    """How one restart went: its best point, cost, and why it ended.

    Its random stream is ``SeedSequence(seed).spawn(...)[index]`` (spawn_key).

    evaluations counts the candidates it asked for (cache hits included);
    final_length is the longest row it reached (bits).
    """

    index: int
    seed: int
    spawn_key: tuple[int, ...]
    status: RestartStatus
    best_x: FloatArray | None
    best_f: float
    evaluations: int
    final_length: int


@dataclass(frozen=True)
class HistoryPoint:
    """The best cost after ``evaluations`` distinct cost evaluations."""

    evaluations: int
    best_f: float


@dataclass
class UdeasResult:
    """Outcome of a uDEAS run: best point x, its cost f, distinct evaluations,
    requests (including cache hits), status, restarts, best-cost history, wall time (s)."""

    x: FloatArray
    f: float
    evaluations: int
    requests: int
    status: RunStatus
    restarts: list[RestartRecord]
    history: list[HistoryPoint]
    wall_time: float
    settings: UdeasSettings = field(default_factory=UdeasSettings)


def decode(matrix: Matrix, lower: FloatArray, upper: FloatArray) -> FloatArray:
    """x_i = lb_i + (ub_i - lb_i) N_i / (2^m_i - 1) (algorithms.md §1.2)."""
    rows, lengths = matrix
    u = np.array([n / ((1 << m) - 1) for n, m in zip(rows, lengths, strict=True)])
    return np.asarray(lower + (upper - lower) * u, dtype=float)


def candidate_key(matrix: Matrix) -> Key:
    """The exact value of every row as a reduced fraction N / (2^m - 1)."""
    out = []
    for n, m in zip(*matrix, strict=True):
        den = (1 << m) - 1
        g = math.gcd(n, den) or 1
        out.append((n // g, den // g))
    return tuple(out)


def _restart_search(
    rows: list[int],
    initial_length: int,
    max_length: int,
    history_depth: int | None,
    history: set[tuple[int, ...]],
) -> Generator[list[Matrix], list[float], RestartStatus]:
    """One restart as a coroutine: yields candidate matrices, receives their costs."""
    n = len(rows)
    N = list(rows)
    m = [initial_length] * n
    (f_cur,) = yield [(tuple(N), tuple(m))]
    for depth in range(initial_length, max_length):
        if history_depth is not None and depth == history_depth:
            key = tuple(N)
            if key in history:
                return "history"
            history.add(key)
        for i in range(n):
            m[i] += 1
            low, high = list(N), list(N)
            low[i], high[i] = 2 * N[i], 2 * N[i] + 1
            f_low, f_high = yield [(tuple(low), tuple(m)), (tuple(high), tuple(m))]
            if f_high < f_low:
                N, f_cur, d = high, f_high, 1
            else:
                N, f_cur, d = low, f_low, -1
            top = (1 << m[i]) - 1
            while 0 <= N[i] + d <= top:
                trial = list(N)
                trial[i] += d
                (f_trial,) = yield [(tuple(trial), tuple(m))]
                if not f_trial < f_cur:
                    break
                N, f_cur = trial, f_trial
    if history_depth is not None and history_depth == max_length:
        history.add(tuple(N))
    return "completed"


@dataclass
class _Active:
    index: int
    gen: Generator[list[Matrix], list[float], RestartStatus]
    request: list[Matrix]
    best_f: float = math.inf
    best_matrix: Matrix | None = None
    requests: int = 0
    final_length: int = 0


def minimize(
    objective: BatchObjective,
    lower: FloatArray,
    upper: FloatArray,
    settings: UdeasSettings | None = None,
    on_round: Callable[[int, float], None] | None = None,
) -> UdeasResult:
    """Minimise ``objective`` over the box [lower, upper] with uDEAS.

    ``objective`` receives batches of points and returns their costs (lower is
    better; NaN is treated as +inf). ``on_round(evaluations, best_f)`` is called
    after each round. Ctrl-C (KeyboardInterrupt) inside the objective ends the
    run with status "interrupted" and the best point of the completed rounds.
    """
    s = (settings or UdeasSettings()).validated()
    lb = np.asarray(lower, dtype=float).reshape(-1)
    ub = np.asarray(upper, dtype=float).reshape(-1)
    if lb.shape != ub.shape or lb.size == 0:
        raise SelfmotionError("lower and upper bounds must be non-empty vectors of equal size")
    if not (np.all(np.isfinite(lb)) and np.all(np.isfinite(ub)) and np.all(ub > lb)):
        raise SelfmotionError(f"bounds must be finite with upper > lower: {lb} / {ub}")
    n = lb.size
    start = time.perf_counter()
    seeds = np.random.SeedSequence(s.seed).spawn(s.restarts)  # one stream per restart
    history: set[tuple[int, ...]] = set()
    memo: dict[Key, float] = {}
    records: dict[int, RestartRecord] = {}
    trace: list[HistoryPoint] = []
    best_f, best_matrix = math.inf, None
    evaluations = requests = 0
    status: RunStatus = "completed"
    concurrency = s.concurrent_restarts or s.restarts
    next_restart = 0
    active: dict[int, _Active] = {}

    def record(a: _Active, how: RestartStatus) -> None:
        x = None if a.best_matrix is None else decode(a.best_matrix, lb, ub)
        seq = seeds[a.index]
        records[a.index] = RestartRecord(
            index=a.index,
            seed=s.seed,
            spawn_key=tuple(seq.spawn_key),
            status=how,
            best_x=x,
            best_f=a.best_f,
            evaluations=a.requests,
            final_length=a.final_length,
        )

    def launch() -> None:
        nonlocal next_restart
        while len(active) < concurrency and next_restart < s.restarts:
            r = next_restart
            next_restart += 1
            rng = np.random.default_rng(seeds[r])
            rows = [int(v) for v in rng.integers(0, 1 << s.initial_length, size=n)]
            gen = _restart_search(rows, s.initial_length, s.max_length, s.history_depth, history)
            active[r] = _Active(r, gen, next(gen))

    launch()
    while active:
        wanted: list[Key] = []
        mats: list[Matrix] = []
        points: list[FloatArray] = []
        seen: set[Key] = set()
        for r in sorted(active):
            for mat in active[r].request:
                key = candidate_key(mat)
                if key not in memo and key not in seen:
                    seen.add(key)
                    wanted.append(key)
                    mats.append(mat)
                    points.append(decode(mat, lb, ub))
        if s.budget is not None and evaluations + len(wanted) > s.budget:
            keep = s.budget - evaluations
            wanted, mats, points = wanted[:keep], mats[:keep], points[:keep]
            status = "budget"
        if points:
            try:
                costs = objective(points)
            except KeyboardInterrupt:
                status = "interrupted"
                for a in active.values():
                    a.gen.close()
                    record(a, "interrupted")
                active.clear()
                break
            if len(costs) != len(points):
                raise SelfmotionError(
                    f"objective returned {len(costs)} costs for {len(points)} points"
                )
            for key, mat, c in zip(wanted, mats, costs, strict=True):
                v = float(c)
                memo[key] = math.inf if math.isnan(v) else v
                evaluations += 1
                if memo[key] < best_f or best_matrix is None:
                    best_f, best_matrix = memo[key], mat
                    trace.append(HistoryPoint(evaluations, best_f))
        for r in sorted(active):
            a = active[r]
            keys = [candidate_key(mat) for mat in a.request]
            if not all(k in memo for k in keys):
                a.gen.close()
                record(a, "budget")
                del active[r]
                continue
            values = [memo[k] for k in keys]
            a.requests += len(values)
            for mat, v in zip(a.request, values, strict=True):
                a.final_length = max(a.final_length, *mat[1])
                if v < a.best_f or a.best_matrix is None:
                    a.best_f, a.best_matrix = v, mat
            requests += len(values)
            try:
                a.request = a.gen.send(values)
            except StopIteration as stop:
                record(a, stop.value)
                del active[r]
        if status != "budget":
            launch()
        if on_round is not None:
            on_round(evaluations, best_f)
    for r in range(next_restart, s.restarts):
        seq = seeds[r]
        records[r] = RestartRecord(r, s.seed, tuple(seq.spawn_key), "not_started", None,
                                   math.inf, 0, 0)
    x = decode(best_matrix, lb, ub) if best_matrix is not None else (lb + ub) / 2.0
    return UdeasResult(
        x=x,
        f=best_f,
        evaluations=evaluations,
        requests=requests,
        status=status,
        restarts=[records[r] for r in sorted(records)],
        history=trace,
        wall_time=time.perf_counter() - start,
        settings=s,
    )


def bits(matrix: Matrix) -> list[str]:
    """The rows of a matrix as bit strings (MSB first), for logs and docs."""
    return [format(n, f"0{m}b") for n, m in zip(*matrix, strict=True)]
