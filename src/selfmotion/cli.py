"""The ``selfmotion`` command line.

Sub-commands live in :mod:`selfmotion.commands`, one module each. Exit codes:

* 0: done; 130: interrupted (Ctrl-C);
* 2: bad input: a :class:`SelfmotionError` (a flag, a file, the environment),
  an argument argparse refuses, a file-system error on a named file (a folder
  that cannot be written, a full disk) or running out of memory; one line on
  stderr, ``selfmotion: error: ...``;
* 1: an internal error (any other exception, a bug of ours): one line on
  stderr naming the exception and the file the full traceback was written to
  (in the ``--out`` folder if it exists, else the temporary folder).
"""

from __future__ import annotations

import argparse
import datetime
import errno
import importlib
import os
import pkgutil
import platform
import signal
import sys
import tempfile
import traceback
from collections.abc import Sequence
from pathlib import Path

from selfmotion import __version__, commands
from selfmotion.core.errors import SelfmotionError

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_INTERNAL",
    "build_parser",
    "main",
    "run",
]

EXIT_BAD_INPUT = 2
EXIT_INTERNAL = 1

# errno values that mean "the file system refused", an environment problem, not a bug.
_FILE_SYSTEM_ERRORS = {
    errno.EACCES, errno.EPERM, errno.EROFS, errno.ENOSPC, errno.EDQUOT, errno.ENOENT,
    errno.EISDIR, errno.ENOTDIR, errno.EEXIST, errno.ENAMETOOLONG, errno.EMFILE, errno.EFBIG,
}  # fmt: skip


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(EXIT_BAD_INPUT, f"selfmotion: error: {_one_line(message)}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="selfmotion",
        description="Redundancy resolution for robot manipulators (Yoo et al., Robotica 2014).",
    )
    parser.add_argument("--version", action="version", version=f"selfmotion {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for info in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        module = importlib.import_module(f"{commands.__name__}.{info.name}")
        if not hasattr(module, "NAME"):
            continue
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _one_line(message: str) -> str:
    """A message on one line (a user sees exactly one line per error)."""
    return " ".join(message.split())


def _write_report(exc: BaseException, argv: Sequence[str] | None, out: object) -> Path | None:
    """The traceback of an internal error in a file: in ``out`` if it is an existing
    folder, else in the temporary folder; None if neither can be written."""
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    name = f"selfmotion-error-{stamp}-{os.getpid()}.txt"
    text = (
        f"selfmotion {__version__} internal error\n"
        f"command: selfmotion {' '.join(sys.argv[1:] if argv is None else argv)}\n"
        f"python {platform.python_version()} on {platform.platform()}\n\n"
        + "".join(traceback.format_exception(exc))
    )
    folders = [Path(tempfile.gettempdir())]
    if isinstance(out, str) and Path(out).is_dir():
        folders.insert(0, Path(out))
    for folder in folders:
        path = folder / name
        try:
            path.write_text(text)
        except OSError:
            continue
        return path
    return None


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # bad arguments (2), --help or --version (0)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    args._argv = list(sys.argv[1:] if argv is None else argv)  # for the run manifest
    if not hasattr(args, "_run"):
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return int(args._run(args))
    except SelfmotionError as exc:
        print(f"selfmotion: error: {_one_line(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("selfmotion: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of our output went away (e.g. `| head`): not an error of ours.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:
        if exc.errno not in _FILE_SYSTEM_ERRORS or exc.filename is None:
            return _internal_error(exc, argv, args)
        print(
            f"selfmotion: error: file system: {exc.strerror}: {exc.filename}", file=sys.stderr
        )
        return EXIT_BAD_INPUT
    except MemoryError as exc:
        print(
            f"selfmotion: error: out of memory ({_one_line(str(exc)) or 'MemoryError'}): "
            "use a shorter horizon, a larger --dt or fewer --workers",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    except Exception as exc:
        return _internal_error(exc, argv, args)


def _internal_error(exc: BaseException, argv: Sequence[str] | None, args: object) -> int:
    """One line naming the exception and the report file; exit code 1."""
    path = _write_report(exc, argv, getattr(args, "out", None))
    where = f"full report written to {path}" if path else "no report could be written"
    msg = _one_line(str(exc))
    if len(msg) > 300:
        msg = msg[:297] + "..."
    print(f"selfmotion: internal error: {type(exc).__name__}: {msg}; {where}", file=sys.stderr)
    return EXIT_INTERNAL


def run() -> None:
    """The console entry point (``selfmotion``, ``python -m selfmotion.cli``): main(), then
    exit with its code.

    Once main() has returned, the command's files are whole and its manifest is
    final, so a Ctrl-C arriving while the interpreter shuts down is ignored:
    otherwise it surfaces as a KeyboardInterrupt printed from a finaliser
    (matplotlib's) or, after Python restores the default handler, kills the
    process with SIGINT (exit -2) although the run completed. (Not in main():
    tests call it in-process.)
    """
    lost: list[bool] = []
    previous_hook = sys.unraisablehook

    def finaliser_interrupt(unraisable: sys.UnraisableHookArgs) -> None:
        # A SIGINT whose KeyboardInterrupt is raised inside a finaliser (a weakref
        # callback, __del__) cannot propagate: CPython prints a traceback and
        # goes on. Say so in one line instead; re-sending it from here runs the
        # handler inside this hook, where it is lost again.
        if unraisable.exc_type is not None and issubclass(unraisable.exc_type, KeyboardInterrupt):
            lost.append(True)
            return
        previous_hook(unraisable)

    sys.unraisablehook = finaliser_interrupt
    try:
        code = main()
    except KeyboardInterrupt:  # between main's own handler and here
        code = 130
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if lost and code == 0:
        print(
            "selfmotion: a Ctrl-C arrived inside a Python finaliser, where it cannot be"
            " acted on; the command ran to its end and its files are complete",
            file=sys.stderr,
        )
    sys.exit(code)


if __name__ == "__main__":
    run()
