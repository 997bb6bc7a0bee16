"""``selfmotion view PATH --export FILE.html``: one self-contained page that replays a run.

The 3-D scene is viser's own static playback: the scene is built on a
throw-away server, a scene serializer records one pose update per frame with
a sleep of 1/rate between frames, and ``StateSerializer.as_html()`` inlines
the recording (base64) into viser's single-file client build. That playback
shows scene nodes only (viser leaves GUI messages out of serialized scenes),
so the state panel is added by a small script of ours: the per-frame panel
HTML is embedded as JSON and shown for the time of viser's playback slider
(read from its ``aria-valuenow``). docs/viewer.md says why it is done so.
"""

from __future__ import annotations

import json
from pathlib import Path

from selfmotion.viewer.app import quiet_server, stop_quietly
from selfmotion.viewer.loader import BenchmarkSource
from selfmotion.viewer.panels import panel_html
from selfmotion.viewer.recording import Recording
from selfmotion.viewer.scene import SceneView

__all__ = ["export_html", "recording_html"]

_OVERLAY = """
<div id="sm-overlay" style="position:fixed;top:8px;left:8px;z-index:1000;width:330px;
max-height:calc(100vh - 80px);overflow:auto;background:rgba(255,255,255,0.92);
border-radius:6px;padding:6px 8px;box-shadow:0 1px 4px rgba(0,0,0,.25)">
<div style="font:600 13px system-ui">__TITLE__</div><div id="sm-panel"></div></div>
<script>
(function () {
  var panels = __PANELS__, rate = __RATE__, shown = -1;
  window.__SM_FRAMES_SHOWN__ = 0;
  function tick() {
    var el = document.querySelector('[role="slider"]');
    var t = el ? parseFloat(el.getAttribute("aria-valuenow") || "0") : 0;
    var f = Math.max(0, Math.min(panels.length - 1, Math.round(t * rate)));
    if (f !== shown) {
      document.getElementById("sm-panel").innerHTML = panels[f];
      shown = f;
      window.__SM_FRAMES_SHOWN__ += 1;
    }
    requestAnimationFrame(tick);
  }
  window.addEventListener("load", function () { requestAnimationFrame(tick); });
})();
</script>
"""


def recording_html(rec: Recording) -> str:
    """The page for ``rec`` (the first two tracks), as a string."""
    server = quiet_server("127.0.0.1", 0)
    try:
        view = SceneView(server, rec)
        view.show(0)
        serializer = server.get_scene_serializer()
        step = 1.0 / rec.rate
        for f in range(1, rec.frames):
            serializer.insert_sleep(step)
            view.show(f)
        serializer.insert_sleep(step)
        page = serializer.as_html()
    finally:
        stop_quietly(server)
    panels = [panel_html(rec, f, view.tracks) for f in range(rec.frames)]
    overlay = (
        _OVERLAY.replace("__PANELS__", json.dumps(panels).replace("</", "<\\/"))
        .replace("__RATE__", repr(float(rec.rate)))
        .replace("__TITLE__", rec.title.replace("<", "&lt;"))
    )
    end = page.rindex("</body>")
    return page[:end] + overlay + page[end:]


def export_html(source: Recording | BenchmarkSource, out: Path) -> Path:
    """Write the page of ``source`` (a benchmark: its first failing scenario, the
    failing method and the next one) to ``out``."""
    if isinstance(source, BenchmarkSource):
        scenario, methods = source.first_choice()
        rec = source.recording(scenario, methods)
    else:
        rec = source
    page = recording_html(rec)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(page, encoding="utf-8")
    return out
