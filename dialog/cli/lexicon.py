"""``ccgdialog lexicon``: the lexicon package's command (:mod:`lexicon._cli_lexicon`), checked against the KB.

``ccgdialog lexicon add WORDS CONSTANT TYPE`` refuses a word for a person, item or room the
workspace's knowledge base does not have (``lexicon add ghost ghost pe``), a word the KB
refuses as a name (``lexicon add to bob pe``) and, unless ``--ambiguous``, a word that already
names another of its kind (``lexicon add dave bob pe``); ``lexicon check`` also reports drift between
the lexicon and the KB (:func:`dialog.growth.find_drift`); ``lexicon list`` marks the words of names a
running dialog learned and nobody confirmed yet (:func:`kb.unconfirmed_entities`).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from lexicon import _cli_lexicon

__all__ = ["register"]


def _kb_errors(run: object) -> object:
    """``run()``, a KB error reported as the lexicon command reports its own (one line, exit 1)."""
    from kb.errors import KBError
    from lexicon.errors import LexiconError

    try:
        return run()  # type: ignore[operator]
    except KBError as exc:
        raise LexiconError(f"the knowledge base: {exc}") from exc


def _word_problem(workspace: Path, words: str, constant: str, type_name: str, ambiguous: bool = False) -> str | None:
    from dialog.growth import word_problem
    from kb import KnowledgeBase

    return _kb_errors(  # type: ignore[return-value]
        lambda: word_problem(KnowledgeBase(workspace), words, constant, type_name, ambiguous=ambiguous)
    )


def _drift(workspace: Path) -> list[tuple[str, str]]:
    from dialog.growth import find_drift

    return [(d.severity, d.message) for d in _kb_errors(lambda: find_drift(workspace))]  # type: ignore[attr-defined]


def _unconfirmed(workspace: Path) -> frozenset[str]:
    """The identifiers of the entities running dialogs learned and nobody confirmed yet (:func:`kb.unconfirmed_entities`)."""
    from grammars import unconfirmed_keys
    from kb import KnowledgeBase, unconfirmed_entities

    if not unconfirmed_keys(workspace):  # no running dialog holds a name: no need to read the KB
        return frozenset()
    kb = _kb_errors(lambda: KnowledgeBase(workspace))
    return frozenset(e.identifier for e in unconfirmed_entities(kb.entities(), workspace))  # type: ignore[attr-defined]


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``ccgdialog lexicon`` (see :mod:`lexicon._cli_lexicon`) with its words checked against the workspace KB,
    and the words of names no one has confirmed yet marked in ``lexicon list``."""
    _cli_lexicon.register(subparsers, word_problem=_word_problem, drift=_drift, unconfirmed=_unconfirmed)
