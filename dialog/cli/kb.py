"""``ccgdialog kb``: the kb package's command (:mod:`kb.cli`), with the lexicon kept in step.

``ccgdialog kb add recipient Zoe`` writes the KB entity and the word ``zoe``;
``ccgdialog kb add role bob "lab supervisor"`` the role and its phrase
(:mod:`dialog.growth`).
"""

from __future__ import annotations

import argparse
from typing import Any

from kb import cli as kb_cli

__all__ = ["register"]


def _role_words(kb: Any, role: Any) -> str:
    from dialog.growth import write_role_word
    from dialog._agent_backends import tokenize

    workspace = kb.workspace
    if workspace is None:
        return "no lexicon word written: the knowledge base has no workspace"
    changed = write_role_word(workspace, kb, role)
    words = " ".join(tokenize(role.phrase))
    return f"the lexicon reads {words!r} as {role.person}" + ("" if changed else " (it already did)")


def _open(workspace: Any, **options: Any) -> Any:
    from dialog.growth import open_kb

    return open_kb(workspace, **options)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``ccgdialog kb`` (see :mod:`kb.cli`) with entities and roles written into the workspace lexicon too."""
    kb_cli.register(subparsers, role_words=_role_words, open_kb=_open)
