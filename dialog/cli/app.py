"""The ``ccgdialog`` command: chat, kb, lexicon, pomdp, simulate, experiment.

Each subcommand lives in the module of the layer it serves and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a handler
``handler(args) -> int``. This module only wires them together.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from ccgparse.errors import PositionedError
from dialog.errors import DialogError
from dialog.pomdp.errors import POMDPError
from grammars import FileLockError, FileLockTimeout
from kb.errors import KBError

__all__ = ["build_parser", "describe_error", "main"]

#: The errors a command reports in one message instead of a traceback: the packages' own error
#: bases (a broken workspace file, a refused name, a model that will not fit, a bad .pomdp file) and the operating
#: system's (a --workspace that is a file, a file that cannot be read or written).
_REPORTED: tuple[type[BaseException], ...] = (PositionedError, KBError, DialogError, POMDPError, FileLockTimeout, FileLockError, OSError)

# (module, attribute) of each subcommand's register function, in help order.
# A module that is not there yet is simply left out.
_SUBCOMMANDS: tuple[str, ...] = (
    "dialog.cli.chat",
    "dialog.cli.kb",
    "lexicon._cli_lexicon",
    "dialog.cli.pomdp",
    "dialog.cli.experiment",
)


def build_parser() -> argparse.ArgumentParser:
    """Build the ``ccgdialog`` argument parser with every available subcommand."""
    parser = argparse.ArgumentParser(
        prog="ccgdialog",
        description="Dual-track POMDP dialog with a CCG parser and a clingo knowledge base.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output on stderr")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _SUBCOMMANDS:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name == name:
                continue
            raise
        module.register(subparsers)
    return parser


def describe_error(exc: BaseException) -> str:
    """The message ``ccgdialog`` prints for ``exc``: the error's own rendering (``path:line:col: message``
    with the source line and a caret, for a file), an OS error as ``path: reason``."""
    if isinstance(exc, (FileExistsError, NotADirectoryError)) and exc.filename is not None:
        # mkdir of WORKSPACE/kb when WORKSPACE is a file: name the file that is in the way
        path = Path(os.fsdecode(exc.filename))
        for place in (path, *path.parents):
            if place.exists() and not place.is_dir():
                return f"{place}: expected a directory (a workspace), found a file"
    if isinstance(exc, OSError) and not isinstance(exc, FileLockError) and exc.strerror:
        where = os.fsdecode(exc.filename) if exc.filename is not None else ""
        return f"{where}: {exc.strerror}" if where else str(exc.strerror)
    return str(exc) or type(exc).__name__


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ccgdialog`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        return int(args.func(args))
    except BrokenPipeError:
        # The reader went away (``ccgdialog kb list | head``): stop quietly, and keep Python from
        # complaining again when it flushes stdout at exit.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except _REPORTED as exc:
        # A broken workspace (a user .lp with a syntax error, a bad lexicon line, a bad dialog.yaml,
        # an unsatisfiable rule, --workspace naming a file) is the user's to fix: say where, once.
        print(f"ccgdialog: {describe_error(exc)}", file=sys.stderr)
        return 1
    except MemoryError:
        print("ccgdialog: out of memory (the model or knowledge base is too large for this machine)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
