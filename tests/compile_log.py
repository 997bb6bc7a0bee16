"""Which test compiles what, and for how long (opt-in: ``SELFMOTION_COMPILE_LOG=FILE``).

A cold suite spends most of its time in numba's compiler; this plugin writes one
JSON line per compiled function (the test that triggered it, the function, its
exclusive compile time in s), so the precompilation of ``tests/precompile.py``
can be checked against what the suite actually compiles.
"""

from __future__ import annotations

import json
import os
import time
from typing import Any

__all__ = ["install", "set_test"]


def install(path: str) -> None:
    """Record every numba compile of this process into ``path`` (appended)."""
    from numba.core import event as ev

    state: dict[str, Any] = {"test": "", "stack": []}

    class _Listener(ev.Listener):
        def on_start(self, event: Any) -> None:
            state["stack"].append([time.perf_counter(), 0.0])

        def on_end(self, event: Any) -> None:
            start, inner = state["stack"].pop()
            spent = time.perf_counter() - start
            if state["stack"]:
                state["stack"][-1][1] += spent
            dispatcher = event.data.get("dispatcher")
            name = getattr(getattr(dispatcher, "py_func", None), "__qualname__", "?")
            module = getattr(getattr(dispatcher, "py_func", None), "__module__", "?")
            with open(path, "a") as fh:
                fh.write(json.dumps({
                    "test": state["test"], "function": f"{module}.{name}",
                    "exclusive_s": round(spent - inner, 3), "inclusive_s": round(spent, 3),
                    "pid": os.getpid(), "args": str(event.data.get("args", "")),
                }) + "\n")  # fmt: skip

    ev.register("numba:compile", _Listener())
    state_ref.append(state)


state_ref: list[dict[str, Any]] = []


def set_test(nodeid: str) -> None:
    for state in state_ref:
        state["test"] = nodeid
