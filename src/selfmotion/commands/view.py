"""``selfmotion view``: a run, an output folder or a scenario in the browser
(docs/viewer.md). Needs the ``view`` extra (``pip install 'selfmotion[view]'``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from selfmotion.core.errors import SelfmotionError

__all__ = [
    "HELP",
    "NAME",
    "add_arguments",
    "run",
]

NAME = "view"
HELP = "Open a run log, a reproduce/experiment/benchmark folder or a scenario file in the browser."


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", metavar="PATH", help="run log (.npz), output folder or .toml file")
    parser.add_argument(
        "--host", default="127.0.0.1",
        help="address to serve on (default 127.0.0.1: this machine only)",
    )  # fmt: skip
    parser.add_argument("--port", type=int, default=8080, help="port (default 8080; 0 = any free)")
    parser.add_argument(
        "--robot", help="the arm of a bare run log: wam (default for 7 joints), panda or a URDF"
    )
    parser.add_argument(
        "--methods", nargs="+", metavar="NAME",
        help="methods to run on a scenario file (default: proposed)",
    )  # fmt: skip
    parser.add_argument(
        "--export", metavar="FILE.html",
        help="write a self-contained page that replays the run, instead of serving",
    )  # fmt: skip


def run(args: argparse.Namespace) -> int:
    if not 0 <= args.port <= 65535:
        raise SelfmotionError(f"--port must be 0..65535, got {args.port}")
    try:
        import viser  # noqa: F401
    except ImportError:
        raise SelfmotionError(
            "selfmotion view needs viser: pip install 'selfmotion[view]'"
        ) from None
    from selfmotion.viewer import export_html, load_path, serve

    source = load_path(Path(args.path), robot=args.robot, methods=args.methods)
    if args.export:
        out = export_html(source, Path(args.export))
        print(f"wrote {out}")
        return 0
    from selfmotion.viewer.app import is_loopback

    if not is_loopback(args.host):
        print(
            f"selfmotion: warning: serving on {args.host}: anyone who can reach this machine "
            "on that address can open the viewer",
            file=sys.stderr,
        )
    serve(source, args.host, args.port)
    return 0
