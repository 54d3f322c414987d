"""``ccgdialog kb``: the kb package's command (:mod:`kb.cli`), with the lexicon kept in step.

``ccgdialog kb add recipient Zoe`` writes the KB entity and the word ``zoe`` (a second Alice,
``--another``, the word ``alice 2``; a name a running dialog learned unconfirmed is kept, the
operator's add winning: :func:`dialog.growth.add_named_entity`);
``ccgdialog kb add role bob "lab supervisor"`` the role and its phrase;
``kb remove`` and ``kb rename`` take or rewrite the entity's words with it
(:mod:`dialog.growth`); ``kb check`` reports drift (:func:`dialog.growth.find_drift`).

What an operator does wins over what a running dialog learned and nobody confirmed yet: ``kb add``
keeps such a name, ``kb remove`` removes it for good (the dialog's confirmation does not bring it
back, :func:`dialog.growth.remove_named_entity`), and ``kb rename`` of it is refused with the way
out (the dialog still reads and says the old name). ``kb add`` and ``kb rename`` take names of at
most as many words as the dialog's name prompt (``max_name_words`` of ``agent.yaml``).
"""

from __future__ import annotations

import argparse
from typing import Any

from kb import cli as kb_cli
from kb.errors import KBError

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


def _workspace(kb: Any) -> Any:
    if kb.workspace is None:
        raise KBError("the knowledge base has no workspace, so it has no lexicon to keep in step")
    return kb.workspace


def _lexicon_errors(run: Any) -> Any:
    """``run()``, a lexicon error reported as the kb command reports its own (one line, exit 1)."""
    from lexicon.errors import LexiconError

    try:
        return run()
    except LexiconError as exc:
        raise KBError(f"the lexicon: {exc}") from exc


def _max_name_words(workspace: Any) -> int:
    """The longest name in words: the dialog's name prompt's limit (``max_name_words`` of the workspace's
    ``agent.yaml``, else the shipped one), so that ``kb add`` and ``kb rename`` keep the rule it keeps."""
    from dialog.agent import AgentError, load_agent_params

    try:
        return load_agent_params(workspace=workspace).max_name_words
    except AgentError as exc:  # the limit is read there: say so in one line, as the kb command does
        raise KBError(f"the agent's parameters (where the longest name is set): {exc}") from exc


def _remove(kb: Any, identifier: str) -> tuple[Any, str]:
    from dialog.growth import remove_named_entity

    change, held = _lexicon_errors(lambda: remove_named_entity(_workspace(kb), identifier, kb))
    return change.entity, "; ".join(filter(None, (change.note(), held)))


def _rename(kb: Any, identifier: str, new: str | None, new_identifier: str | None, keep_word: bool) -> tuple[Any, str]:
    from dialog.growth import rename_entity

    workspace = _workspace(kb)
    limit = _max_name_words(workspace)
    change = _lexicon_errors(
        lambda: rename_entity(workspace, identifier, new, new_identifier=new_identifier, keep_word=keep_word, kb=kb,
                              max_words=limit)
    )
    return change.entity, change.note()


def _add(kb: Any, kind: str, name: str, another: bool) -> tuple[Any, str]:
    from dialog.growth import add_named_entity

    workspace = _workspace(kb)
    limit = _max_name_words(workspace)
    return _lexicon_errors(  # type: ignore[no-any-return]
        lambda: add_named_entity(workspace, kind, name, another=another, kb=kb, max_words=limit))


def _drift(kb: Any) -> list[tuple[str, str]]:
    from dialog.growth import find_drift

    if kb.workspace is None:
        return []
    return [(d.severity, d.message) for d in _lexicon_errors(lambda: find_drift(kb.workspace, kb))]


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``ccgdialog kb`` (see :mod:`kb.cli`) with entities and roles written into the workspace lexicon too,
    removed and renamed with their words, and ``kb check`` reporting drift (:func:`dialog.growth.find_drift`)."""
    kb_cli.register(subparsers, role_words=_role_words, open_kb=_open, names=kb_cli.NameHooks(_remove, _rename, _drift, _add))
