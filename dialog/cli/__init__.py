"""The ``ccgdialog`` command: each subcommand in its own module, wired by :mod:`dialog.cli.app`.

Subcommands: ``chat`` (:mod:`dialog.cli.chat`), ``kb`` (:mod:`dialog.cli.kb`), ``lexicon``
(the lexicon layer's own command), ``pomdp`` (:mod:`dialog.cli.pomdp`), ``simulate`` and
``experiment`` (:mod:`dialog.cli.experiment`).
"""

from __future__ import annotations

from dialog.cli.app import build_parser, describe_error, main

__all__ = ["build_parser", "describe_error", "main"]
