"""The ``ccgdialog`` command: chat, kb, check, lexicon, pomdp, model, simulate, experiment, serve, study, transcribe.

Each subcommand lives in the module of the layer it serves and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a handler
``handler(args) -> int``. This module only wires them together, and resolves the
workspace of every command that has one by the one rule
(:func:`grammars.resolve_workspace`).

Building the parser imports no numpy, scipy, matplotlib, clingo or solver: the
subcommand modules import what their handlers need inside the handlers, and the
error classes below are imported only when an error is to be reported.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from grammars import FileLockError, resolve_workspace

__all__ = ["DESCRIPTION", "build_parser", "describe_error", "main"]

#: What ``ccgdialog --help`` says first.
DESCRIPTION = (
    "A service robot's dialog agent: it parses what you say with a CCG parser, asks until it is sure "
    "of your request (a dual-track POMDP) and learns people, items and words it did not know, kept in "
    "a workspace (--workspace, else $CCGDIALOG_WORKSPACE, else the default workspace)."
)


def _reported() -> tuple[type[BaseException], ...]:
    """The errors a command reports in one message instead of a traceback: the packages' own error
    bases (a broken workspace file, a refused name, a model that will not fit, a bad .pomdp file) and
    the operating system's (a --workspace that is a file, a file that cannot be read or written).
    Imported only when something went wrong, so that start-up pays for none of them."""
    from ccgparse.errors import PositionedError
    from dialog.errors import DialogError
    from dialog.pomdp.errors import POMDPError
    from grammars import FileLockTimeout
    from kb.errors import KBError

    return (PositionedError, KBError, DialogError, POMDPError, FileLockTimeout, FileLockError, OSError)

# (module, attribute) of each subcommand's register function, in help order.
# A module that is not there yet is simply left out.
_SUBCOMMANDS: tuple[str, ...] = (
    "dialog.cli.chat",
    "dialog.cli.kb",
    "dialog.cli.check",
    "dialog.cli.lexicon",
    "dialog.cli.pomdp",
    "dialog.cli.model",
    "dialog.cli.experiment",
    "dialog.cli.serve",
    "dialog.cli.study",
    "dialog.cli.transcribe",
)


def build_parser() -> argparse.ArgumentParser:
    """Build the ``ccgdialog`` argument parser with every available subcommand."""
    from lexicon.cli import VersionAction

    parser = argparse.ArgumentParser(
        prog="ccgdialog",
        description=DESCRIPTION,
        epilog="Run 'ccgdialog COMMAND --help' for the options of a command.",
    )
    parser.add_argument("--version", action=VersionAction)
    parser.add_argument(
        "-v", "--verbose", action="count", default=0, help="say which workspace is used; more log output on stderr"
    )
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


def _resolve_workspace(args: argparse.Namespace) -> None:
    """Replace ``args.workspace`` (the option, or ``None``) by the directory the one rule gives, note what
    chose it in ``args.workspace_from`` and say it on stderr with ``-v``; leave commands that use no
    workspace alone (``lexicon --lexicon PATH``, ``chat --demo`` without --workspace, which makes a
    temporary one, ``pomdp export`` of a synthetic domain)."""
    if not hasattr(args, "workspace"):
        if getattr(args, "command", None) == "simulate" and not getattr(args, "policies", None):
            # simulate keeps its solved policies in the workspace unless --policies names a directory
            chosen = resolve_workspace()
            args.policies = str(chosen.path)
            _say(args, chosen.describe())
        return
    if getattr(args, "lexicon", None):
        return
    if getattr(args, "demo", False) and args.workspace is None:
        return
    if getattr(args, "items", None) is not None or getattr(args, "recipients", None) is not None:
        return
    chosen = resolve_workspace(args.workspace)
    args.workspace = chosen.path
    args.workspace_from = chosen.source
    _say(args, chosen.describe())


def _recover(args: argparse.Namespace) -> None:
    """Take back what dialogs that died before a confirmation had learned in the workspace, and say so.

    What was found is kept in ``args.recovered``: a command that starts a dialog hands it to the agent,
    which then does not recover the workspace a second time."""
    workspace = getattr(args, "workspace", None)
    if not isinstance(workspace, Path):
        return
    from grammars import recover_workspace

    args.recovered = recover_workspace(workspace)
    for line in args.recovered.lines():
        print(f"ccgdialog: {line}", file=sys.stderr)


def _say(args: argparse.Namespace, text: str) -> None:
    if getattr(args, "verbose", 0):
        print(f"ccgdialog: {text}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ccgdialog`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    if arguments == ["--version"]:  # the answer needs none of the subcommands
        from lexicon.cli import distribution_version

        print(f"ccgdialog {distribution_version()}")
        return 0
    parser = build_parser()
    args = parser.parse_args(arguments)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2),
        format="%(levelname)s %(name)s: %(message)s",
        stream=sys.stderr,
    )
    if not getattr(args, "func", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        _resolve_workspace(args)
        _recover(args)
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
    except MemoryError:
        print("ccgdialog: out of memory (the model or knowledge base is too large for this machine)", file=sys.stderr)
        return 1
    except Exception as exc:
        if not isinstance(exc, _reported()):
            raise
        # A broken workspace (a user .lp with a syntax error, a bad lexicon line, a bad dialog.yaml,
        # an unsatisfiable rule, --workspace naming a file) is the user's to fix: say where, once.
        print(f"ccgdialog: {describe_error(exc)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
