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

__all__ = ["build_parser", "main"]

# (module, attribute) of each subcommand's register function, in help order.
# A module that is not there yet is simply left out.
_SUBCOMMANDS: tuple[str, ...] = (
    "dialog._cli_chat",
    "dialog._cli_kb",
    "lexicon._cli_lexicon",
    "dialog._cli_pomdp",
    "dialog._cli_experiment",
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


if __name__ == "__main__":
    raise SystemExit(main())
