"""Live mode: a control loop pushes its state; a viewer process shows it.

    viewer = LiveViewer("wam", desired=points)     # starts the viewer, prints nothing
    print(viewer.url)
    for k in range(steps):
        tau = rc.step(t, q, qd, x_d, xd_d)
        viewer.push(t, q, x_d=x_d, tau=tau, w=rc.w, beta=rc.beta, e=rc.e)  # never blocks
    viewer.close()

Why a process and a shared-memory slot, not a thread: a display thread in the
control loop's interpreter competes with it for the GIL (and viser's encoder
runs Python code too), and CPython hands the GIL over only every 5 ms; a
1 kHz loop would see those as deadline misses. Here the viewer is another
process: ``push`` copies the state into one shared-memory block under a
sequence counter (a seqlock: odd while writing), and only at the display rate
(``rate``, default 30 Hz); between those, ``push`` is one clock read and a
comparison. The viewer process polls the block at the display rate and shows
the latest complete state. docs/viewer.md has the measured cost.

On a machine whose cores the loop shares with the viewer (and a browser), keep
them apart: ``cpus`` pins the viewer process to those cores, and
:func:`pin_this_process` pins the loop to its own (``examples/realtime_mujoco.py
--cpu N`` does both). A controller PC would also keep every other process off the
loop's core (``isolcpus`` or a cpuset); docs/viewer.md has the figures with and
without pinning.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from collections.abc import Collection
from multiprocessing import shared_memory
from typing import Any

import numpy as np

from selfmotion.viewer.sources import FloatArray, SelfmotionError

__all__ = ["LiveViewer", "Slot", "allowed_cpus", "check_cpus", "pin_this_process"]


def allowed_cpus() -> set[int]:
    """The cores this process may run on (Linux), or an empty set where the system
    does not say (then nothing can be pinned)."""
    getter = getattr(os, "sched_getaffinity", None)
    return set(getter(0)) if getter is not None else set()


def check_cpus(cpus: Collection[int], what: str) -> set[int]:
    """``cpus`` as a set, refused with one line unless it is a non-empty subset of
    :func:`allowed_cpus`."""
    allowed = allowed_cpus()
    if not allowed:
        raise SelfmotionError(
            f"{what}: this system cannot pin a process to cores "
            "(os.sched_setaffinity is Linux-only)"
        )
    chosen = set()
    for c in cpus:
        if isinstance(c, bool) or not isinstance(c, int | np.integer):
            raise SelfmotionError(f"{what}: core {c!r} is not an integer")
        chosen.add(int(c))
    if not chosen:
        raise SelfmotionError(f"{what}: no core given")
    outside = sorted(chosen - allowed)
    if outside:
        raise SelfmotionError(
            f"{what}: core(s) {outside} not available to this process "
            f"(available: {sorted(allowed)})"
        )
    return chosen


def pin_this_process(cpus: Collection[int]) -> set[int]:
    """Run the calling thread (the control loop) only on ``cpus`` from now on; returns
    the cores it had before. On Linux the mask is per thread: threads the caller
    starts afterwards inherit it, threads already running keep theirs. Refused with
    one line if a core is not available."""
    chosen = check_cpus(cpus, "pin the loop")
    before = allowed_cpus()
    os.sched_setaffinity(0, chosen)
    return before


class Slot:
    """The shared latest-state block: [seq, t, q(n), x(3), x_d(3), tau(n), w(n), e(3),
    beta(nb)] as float64; ``seq`` is odd while a write is under way."""

    def __init__(self, n: int, n_beta: int, name: str | None = None) -> None:
        self.n, self.n_beta = n, n_beta
        widths = (("t", 1), ("q", n), ("x", 3), ("x_d", 3), ("tau", n), ("w", n), ("e", 3),
                  ("beta", n_beta))  # fmt: skip
        self.fields: dict[str, slice] = {}
        at = 1
        for key, w in widths:
            self.fields[key] = slice(at, at + w)
            at += w
        self.size = at
        self.shm = shared_memory.SharedMemory(name=name, create=name is None, size=8 * at)
        self.buf: FloatArray = np.ndarray((at,), dtype=np.float64, buffer=self.shm.buf)
        if name is None:
            self.buf[:] = np.nan
            self.buf[0] = 0.0

    def write(self, values: dict[str, Any]) -> None:
        buf = self.buf
        buf[0] += 1.0  # odd: writing
        for key, value in values.items():
            if value is not None:
                buf[self.fields[key]] = value
        buf[0] += 1.0  # even: complete

    def read(self) -> tuple[float, dict[str, FloatArray]] | None:
        """The latest complete state and its sequence number; None while none is."""
        for _ in range(100):
            seq = float(self.buf[0])
            if seq % 2.0 == 1.0:
                continue
            copy = self.buf.copy()
            if float(self.buf[0]) == seq:
                if seq == 0.0:
                    return None
                return seq, {k: copy[s] for k, s in self.fields.items()}
        return None

    def close(self, unlink: bool = False) -> None:
        del self.buf
        self.shm.close()
        if unlink:
            self.shm.unlink()


def _viewer_main(spec: str, slot_name: str, n: int, n_beta: int, host: str, port: int,
                 rate: float, desired: FloatArray | None, conn: Any) -> None:  # fmt: skip
    """The viewer process: a viser server that shows the slot's state at ``rate``."""
    try:
        from selfmotion.viewer.app import check_port, quiet_server
        from selfmotion.viewer.arm_mesh import add_arm
        from selfmotion.viewer.geometry import arm_shapes
        from selfmotion.viewer.live_panel import live_panel_html
        from selfmotion.viewer.scene import ARM_COLOURS, DESIRED, add_grid, add_paths
        from selfmotion.viewer.sources import arm_urdf, load_arm

        robot = load_arm(spec)
        arm = arm_shapes(robot, arm_urdf(spec))
        check_port(host, port)
        server = quiet_server(host, port)
        add_grid(server)
        nodes = add_arm(server, arm, "/arm0", ARM_COLOURS[0])
        if desired is not None and len(desired) > 1:
            add_paths(server, "/desired", [(np.asarray(desired, dtype=float), DESIRED)])
        # subdivisions 2, not viser's 3: a quarter of the triangles (docs/viewer.md)
        hand = server.scene.add_icosphere("/hand0", radius=0.015, subdivisions=2,
                                          color=ARM_COLOURS[0])  # fmt: skip
        target = server.scene.add_icosphere("/target", radius=0.012, subdivisions=2,
                                            color=DESIRED)  # fmt: skip
        server.gui.add_markdown(f"**live: {robot.name}** ({arm.source})")
        panel = server.gui.add_html("<p>waiting for the first state ...</p>")
        slot = Slot(n, n_beta, slot_name)
    except Exception as exc:  # reported to the parent as one line
        conn.send(("error", str(exc) or type(exc).__name__))
        return
    conn.send(("ok", server.get_port()))
    last_seq = 0.0
    frames = 0
    try:
        while not conn.poll(1.0 / rate):
            got = slot.read()
            if got is None or got[0] == last_seq:
                continue
            last_seq, s = got
            poses = arm.poses(s["q"])
            with server.atomic():
                nodes.set(poses)
                if np.isfinite(s["x"]).all():
                    hand.position = s["x"]
                if np.isfinite(s["x_d"]).all():
                    target.position = s["x_d"]
            frames += 1
            panel.content = live_panel_html(robot, s, frames)
    finally:
        slot.close()
        from selfmotion.viewer.app import stop_quietly

        stop_quietly(server)


class LiveViewer:
    """A live view of a control loop on arm ``spec`` ("wam", "panda" or a URDF path).

    ``push`` never blocks and copies only at ``rate`` Hz; the viewer runs in a
    separate process (module docstring). ``desired``: (k, 3) points of the
    desired path to draw (m). ``n_beta``: the number of subtask functions pushed.
    ``cpus``: the cores the viewer process may run on (default: those of this
    process), so that it leaves the loop's core alone.
    """

    def __init__(
        self,
        spec: str = "wam",
        n: int = 7,
        n_beta: int = 8,
        host: str = "127.0.0.1",
        port: int = 8080,
        rate: float = 30.0,
        desired: FloatArray | None = None,
        timeout: float = 60.0,
        cpus: Collection[int] | None = None,
    ) -> None:
        chosen = None if cpus is None else check_cpus(cpus, "LiveViewer cpus")
        self.slot = Slot(n, n_beta)
        self.period = 1.0 / rate
        self._next = 0.0
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(
            target=_viewer_main,
            args=(spec, self.slot.shm.name, n, n_beta, host, port, rate, desired, child),
            daemon=True,
            name="selfmotion-live-viewer",
        )
        self._proc.start()
        if chosen is not None and self._proc.pid is not None:
            # set from here, before the child has imported anything heavy; its
            # threads (viser's server, the encoder) inherit the mask
            os.sched_setaffinity(self._proc.pid, chosen)
        self.cpus = allowed_cpus() if chosen is None else chosen
        if not self._conn.poll(timeout):
            self.close()
            raise SelfmotionError(f"the live viewer did not start within {timeout:g} s")
        kind, value = self._conn.recv()
        if kind != "ok":
            self.close()
            raise SelfmotionError(f"the live viewer could not start: {value}")
        shown = host if host not in ("0.0.0.0", "::") else "127.0.0.1"
        self.url = f"http://{shown}:{value}"

    def push(
        self,
        t: float,
        q: FloatArray,
        x: FloatArray | None = None,
        x_d: FloatArray | None = None,
        tau: FloatArray | None = None,
        w: FloatArray | None = None,
        e: FloatArray | None = None,
        beta: FloatArray | None = None,
    ) -> bool:
        """Offer the state at time t (s); True if it was copied (at most ``rate``
        times per second of wall time), False if it was skipped."""
        now = time.perf_counter()
        if now < self._next:
            return False
        self._next = now + self.period
        self.slot.write({"t": t, "q": q, "x": x, "x_d": x_d, "tau": tau, "w": w, "e": e,
                         "beta": beta})  # fmt: skip
        return True

    def close(self) -> None:
        """Stop the viewer process and free the shared block."""
        if self._proc.is_alive():
            try:
                self._conn.send("stop")
            except (BrokenPipeError, OSError):
                pass
            self._proc.join(timeout=5.0)
            if self._proc.is_alive():
                self._proc.terminate()
                self._proc.join(timeout=2.0)
        self.slot.close(unlink=True)

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
