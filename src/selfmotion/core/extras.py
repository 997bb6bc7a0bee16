"""What an optional extra provides, checked without importing it.

A command that needs an extra the install lacks is refused before it imports
anything heavy or starts any work (issue 19: "refused within a second"):
:func:`missing_extra` asks the import system whether a module can be found,
which costs microseconds, where importing it (or the simulation) costs seconds.
"""

from __future__ import annotations

import importlib.util
from importlib import metadata
from pathlib import Path

from selfmotion.core.errors import SelfmotionError

__all__ = ["ENGINE_PACKAGES", "check_engine_extra", "check_robot_extra", "missing_extra"]

ENGINE_PACKAGES = {"dask": ("distributed", "distributed"), "ray": ("ray", "ray")}
"""engine -> (module to import, what to pip install)."""


def missing_extra(module: str) -> bool:
    """True when ``module`` cannot be imported (it is not installed)."""
    try:
        return importlib.util.find_spec(module) is None
    except (ImportError, ValueError):
        return True


def check_engine_extra(engine: str) -> None:
    """Refuse ``--engine dask|ray`` when its package is missing."""
    if engine in ENGINE_PACKAGES:
        module, package = ENGINE_PACKAGES[engine]
        if missing_extra(module):
            raise SelfmotionError(
                f"the {engine} engine needs the {package!r} package: pip install {package}"
            )


def check_robot_extra(robot: str | None) -> None:
    """Refuse a packaged arm name (anything but ``wam`` that is not a file) when
    ``example-robot-data``, which ships those descriptions, is missing."""
    if robot is None or robot == "wam" or Path(robot).suffix or Path(robot).exists():
        return
    try:  # a data package: it installs no module to look for, only files
        metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise SelfmotionError(
            f"the arm {robot!r} comes from the 'example-robot-data' package, which is not "
            "installed (pip install 'selfmotion[arms]')"
        ) from None
