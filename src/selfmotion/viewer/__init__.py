"""A browser viewer for runs, benchmarks and live control loops (docs/viewer.md).

* :func:`load_path` + :func:`serve`: ``selfmotion view PATH`` (a viser server);
* :func:`export_html`: ``selfmotion view PATH --export FILE.html``;
* :class:`LiveViewer`: stream states from your own control loop.

Everything here needs the ``view`` extra (viser). Imports from the rest of
selfmotion go through :mod:`selfmotion.viewer.sources` only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from selfmotion.viewer.loader import BenchmarkSource
    from selfmotion.viewer.recording import Recording

__all__ = ["LiveViewer", "export_html", "load_path", "serve"]


def load_path(*args: Any, **kwargs: Any) -> Recording | BenchmarkSource:
    """:func:`selfmotion.viewer.loader.load_path`."""
    from selfmotion.viewer.loader import load_path as _load

    return _load(*args, **kwargs)


def export_html(*args: Any, **kwargs: Any) -> Any:
    """:func:`selfmotion.viewer.export.export_html`."""
    from selfmotion.viewer.export import export_html as _export

    return _export(*args, **kwargs)


def serve(source: Recording | BenchmarkSource, host: str = "127.0.0.1", port: int = 8080) -> None:
    """Serve ``source`` until Ctrl-C (printing the URL first)."""
    from selfmotion.viewer.app import ViewerApp

    app = ViewerApp(source, host, port)
    print(f"selfmotion view: open {app.url} (Ctrl-C to stop)", flush=True)
    app.serve_forever()


def __getattr__(name: str) -> Any:
    if name == "LiveViewer":
        from selfmotion.viewer.live import LiveViewer

        return LiveViewer
    raise AttributeError(name)
