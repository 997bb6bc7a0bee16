"""The recorded-run viewer: a viser server with a time slider, play / pause /
speed, the state panel, and for a benchmark the scenario x method picker.

Playback runs in a display thread at the recording's frame rate (50 frames per
second of run time at speed 1); the slider, the scene and the panel all follow
one clock ``t`` (s of run time).
"""

from __future__ import annotations

import contextlib
import html
import io
import socket
import threading
import time
from typing import Any

from selfmotion.viewer.loader import BenchmarkSource
from selfmotion.viewer.panels import panel_html
from selfmotion.viewer.recording import Recording
from selfmotion.viewer.scene import SceneView
from selfmotion.viewer.sources import SelfmotionError

__all__ = ["SPEEDS", "ViewerApp", "check_port", "is_loopback", "quiet_server", "stop_quietly"]

SPEEDS = ("0.1", "0.25", "0.5", "1", "2", "4")
NONE = "(none)"


def is_loopback(host: str) -> bool:
    """Whether ``host`` is a loopback address or name (no one else can connect)."""
    if host == "localhost":
        return True
    try:
        import ipaddress

        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def quiet_server(host: str, port: int) -> Any:
    """A ``viser.ViserServer`` without its start-up banner on stdout (our command
    prints its own URL line), looking at the arm from the front and above."""
    import viser

    with contextlib.redirect_stdout(io.StringIO()):
        server = viser.ViserServer(host=host, port=port, verbose=False)
    # no shadows: in a software-rendered browser (no GPU) they halve the frame rate
    server.scene.configure_default_lights(enabled=True, cast_shadow=False)
    server.scene.configure_environment_map(None)  # image-based lighting costs the most
    server.initial_camera.position = (1.6, -1.4, 1.1)
    server.initial_camera.look_at = (0.0, 0.0, 0.35)
    return server


def stop_quietly(server: Any) -> None:
    """Stop a viser server without its "Server stopped" line."""
    with contextlib.redirect_stdout(io.StringIO()):
        server.stop()


def check_port(host: str, port: int) -> None:
    """SelfmotionError if ``port`` cannot be bound on ``host`` (in use, or not allowed).

    viser would silently move to the next free port; a user who asked for a port
    should hear that it is taken instead."""
    if port == 0:
        return
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as exc:
            raise SelfmotionError(f"cannot serve on {host}:{port}: {exc.strerror or exc}") from None


def _table_html(source: BenchmarkSource, chosen: tuple[str, list[str]]) -> str:
    t = source.table
    head = "".join(f"<th>{html.escape(m)}</th>" for m in t.methods)
    rows = []
    for s in t.scenarios:
        cells = []
        for m in t.methods:
            row = t.cells.get((s, m))
            if row is None:
                cells.append("<td>-</td>")
                continue
            ok = bool(row.get("success"))
            mark = "ok" if ok else html.escape(str(row.get("stop_reason") or "failed"))
            pick = s == chosen[0] and m in chosen[1]
            style = "background:#d3f9d8" if ok else "background:#ffe3e3"
            style += ";outline:2px solid #1c7ed6" if pick else ""
            cells.append(f'<td style="{style}" data-scenario="{html.escape(s)}" '
                         f'data-method="{html.escape(m)}">{mark}</td>')  # fmt: skip
        rows.append(f"<tr><td>{html.escape(s)}</td>{''.join(cells)}</tr>")
    return (
        '<table class="sm-table" style="font:11px system-ui;border-collapse:collapse" '
        'border="1" cellpadding="2"><tr><th>scenario</th>' + head + "</tr>" + "".join(rows)
        + "</table>"
    )


class ViewerApp:
    """A viser server showing a :class:`Recording` (or a benchmark folder)."""

    def __init__(
        self, source: Recording | BenchmarkSource, host: str = "127.0.0.1", port: int = 8080
    ) -> None:
        check_port(host, port)
        self.source = source
        self.bench = source if isinstance(source, BenchmarkSource) else None
        if self.bench is not None:
            self.choice = self.bench.first_choice()
            rec = self.bench.recording(self.choice[0], self.choice[1])
        else:
            assert isinstance(source, Recording)
            rec = source
        self.server = quiet_server(host, port)
        if port != 0 and self.server.get_port() != port:
            stop_quietly(self.server)
            raise SelfmotionError(f"cannot serve on {host}:{port}: the port is in use")
        self.host = host
        self.t = 0.0
        self.playing = False
        self.speed = 1.0
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self.rec = rec
        self.view: SceneView | None = None
        self._gui: dict[str, Any] = {}
        self._build_gui()
        self._set_recording(rec)
        self._thread = threading.Thread(target=self._play_loop, name="viewer-play", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        host = self.host if self.host not in ("0.0.0.0", "::") else "127.0.0.1"
        return f"http://{host}:{self.server.get_port()}"

    # ------------------------------------------------------------------ GUI
    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(control_width="large")
        gui.main_panel.dock_right()
        self._gui["title"] = gui.add_markdown("")
        if self.bench is not None:
            t = self.bench.table
            first, methods = self.choice
            self._gui["scenario"] = gui.add_dropdown(
                "scenario", tuple(t.scenarios), initial_value=first
            )
            self._gui["method"] = gui.add_dropdown(
                "method", tuple(t.methods), initial_value=methods[0]
            )
            other = (NONE, *t.methods)
            self._gui["second"] = gui.add_dropdown(
                "compare with", other, initial_value=methods[1] if len(methods) > 1 else NONE
            )
            for key in ("scenario", "method", "second"):
                self._gui[key].on_update(lambda _e: self._pick())
            self._gui["table"] = gui.add_html("")
        self._gui["play"] = gui.add_button("Play")
        self._gui["play"].on_click(lambda _e: self.toggle())
        self._gui["speed"] = gui.add_dropdown("speed", SPEEDS, initial_value="1")
        self._gui["speed"].on_update(lambda _e: self._set_speed())
        self._gui["slider"] = None
        self._gui["panel"] = None

    def _set_speed(self) -> None:
        self.speed = float(self._gui["speed"].value)

    def toggle(self) -> None:
        with self._lock:
            self.playing = not self.playing
            if self.playing and self.t >= self.rec.duration - 1e-9:
                self.t = 0.0
            self._gui["play"].label = "Pause" if self.playing else "Play"

    def _set_recording(self, rec: Recording) -> None:
        with self._lock:
            self.rec = rec
            self.server.scene.reset()
            self.view = SceneView(self.server, rec)
            gui = self.server.gui
            for key in ("slider", "panel"):
                if self._gui.get(key) is not None:
                    self._gui[key].remove()
            marks: list[float | tuple[float, str]] = [0.0, round(rec.duration, 3)]
            for tr in rec.tracks[:2]:
                if tr.stop is not None:
                    marks.append((round(float(tr.stop["time"]), 3), f"stop ({tr.label})"))
            step = 1.0 / rec.rate
            self.t = min(self.t, rec.duration)
            slider = gui.add_slider("t (s)", 0.0, max(rec.duration, step), step, self.t,
                                    marks=tuple(marks), order=50.0)  # fmt: skip
            slider.on_update(self._on_slider)
            self._gui["slider"] = slider
            self._gui["panel"] = gui.add_html("", order=60.0)
            notes = "".join(f"\n\n*{n}*" for n in rec.notes)
            self._gui["title"].content = (
                f"**{rec.title}**\n\narm: {rec.arm.robot.name} ({rec.arm.source}){notes}"
            )
            if self.bench is not None:
                self._gui["table"].content = _table_html(self.bench, self.choice)
            self._render(rec.frame_at(self.t))

    def _pick(self) -> None:
        assert self.bench is not None
        scen, first = self._gui["scenario"].value, self._gui["method"].value
        second = self._gui["second"].value
        methods = [first] + ([second] if second not in (NONE, first) else [])
        if (scen, methods) == self.choice:
            return
        self._gui["panel"].content = f"<p>running {html.escape(', '.join(methods))} ...</p>"
        self.choice = (scen, methods)
        self._set_recording(self.bench.recording(scen, methods))

    def _on_slider(self, event: Any) -> None:
        value = float(self._gui["slider"].value)
        with self._lock:
            if event.client is not None:  # a person moved it
                self.t = value
            self._render(self.rec.frame_at(value))

    def _render(self, frame: int) -> None:
        assert self.view is not None
        self.view.show(frame)
        self._gui["panel"].content = panel_html(self.rec, frame, self.view.tracks)

    # ------------------------------------------------------------- playback
    def _play_loop(self) -> None:
        period = 1.0 / self.rec.rate
        last = time.perf_counter()
        while not self._stop.wait(period):
            now = time.perf_counter()
            elapsed, last = now - last, now
            with self._lock:
                if not self.playing:
                    continue
                self.t = min(self.t + elapsed * self.speed, self.rec.duration)
                if self.t >= self.rec.duration:
                    self.playing = False
                    self._gui["play"].label = "Play"
                self._gui["slider"].value = round(self.t * self.rec.rate) / self.rec.rate

    def stop(self) -> None:
        """Stop playback and the server."""
        self._stop.set()
        self._thread.join(timeout=2.0)
        stop_quietly(self.server)

    def serve_forever(self) -> None:
        """Block until Ctrl-C (KeyboardInterrupt propagates, after the server stopped)."""
        try:
            while True:
                time.sleep(0.25)
        finally:
            self.stop()
