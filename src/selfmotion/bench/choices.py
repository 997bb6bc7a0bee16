"""The benchmark's fixed choices (modes, loops, engines), importable without the
benchmark itself, so the command line can offer them at no import cost."""

from __future__ import annotations

__all__ = ["ENGINES", "LOOPS", "MODES"]

MODES = ("dynamic", "kinematic")
LOOPS = ("auto", "python", "compiled")
ENGINES = ("local", "dask", "ray")
