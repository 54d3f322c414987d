"""The ``kb`` command as the dialog layer registers it, and the words of roles.

A role ("lab supervisor" is Bob: ``role(bob, lab_supervisor).``) is a fact of
the knowledge base and a word of the lexicon: the lexeme
``lab supervisor :: bob:pe``, which every ``pe`` template turns into entries,
so "bring coffee to the lab supervisor" reads as a delivery to Bob. The kb
package knows no lexicon (imports run one way), so the lexicon half lives here,
in the layer that knows both, the way a learned person's name does
(:meth:`dialog.agent.Agent.learn` writes the KB entity first, then the word, and
takes the entity back if the word is refused):

* :func:`add_role` — the Python route: KB role, then lexeme; nothing is kept if
  either refuses.
* :func:`register` — ``ccgdialog kb`` with :func:`kb.cli.register`'s
  ``role_words`` hook, so ``ccgdialog kb add role bob "lab supervisor"`` writes
  both.
* :func:`give_words_to_roles` — a role the KB has but no word names (added with
  :meth:`kb.KnowledgeBase.add_role`, or a crash between the two writes) gets its
  word, as the agent's start-up gives names to wordless entities.

A role phrase is data. The KB refuses anything but letters, spaces and inner
hyphens (:func:`kb.names.normalize_role_phrase`); here the phrase is also
refused when it starts or ends with a function word of the lexicon ("the",
"to", "please", "bring": a word no entry uses to name an item, person or room;
"the lab supervisor" is read through the grammar's own "the") or when the whole
phrase already names another entity ("kitchen"). A function word inside the
phrase is fine ("chief of staff").
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ccgparse.logic import AtomicType, constants
from dialog._agent_backends import ENTITY_TYPES, add_word, load_grammar, tokenize
from kb import KnowledgeBase, Role, UnsafeNameError
from kb import cli as kb_cli

__all__ = ["add_role", "give_words_to_roles", "register", "role_phrase_problem", "write_role_word"]

#: The KB kinds whose words are content words (they may be part of a role phrase).
_NAMED_KINDS = ("item", "recipient", "room")


def _entity_words(grammar: Any, entities: dict[str, str]) -> tuple[set[str], dict[tuple[str, ...], set[str]]]:
    """(words some entry uses to name an entity, {tokens of an entry: the entities it names})."""
    content: set[str] = set()
    named: dict[tuple[str, ...], set[str]] = {}
    for entry in grammar.entries:
        names = {c.name for c in constants(entry.semantics) if isinstance(c.type, AtomicType) and c.name in entities}
        if names:
            content.update(entry.tokens)
            named.setdefault(tuple(entry.tokens), set()).update(names)
    return content, named


def role_phrase_problem(grammar: Any, kb: KnowledgeBase, person: str, phrase: str) -> str | None:
    """Why ``phrase`` cannot be a word for ``person`` in ``grammar``; ``None`` when it can.

    Refused: a phrase that starts or ends with a function word of the grammar (a word it knows,
    but never as a name of an item, person or room: "the", "to", "me", "bring"), and a phrase
    that already names another entity as a whole ("kitchen", "alice").
    """
    tokens = tuple(tokenize(phrase))
    if not tokens:
        return f"the role phrase {phrase!r} has no word"
    entities = {e.identifier: e.kind for kind in _NAMED_KINDS for e in kb.entities(kind)}
    content, named = _entity_words(grammar, entities)
    known = grammar.words()
    function = [t for t in (tokens[0], tokens[-1]) if t in known and t not in content]
    if function:
        return (
            f"the role phrase {phrase!r} starts or ends with the function word {function[0]!r}; "
            "a role is named by words of its own (without an article: \"lab supervisor\")"
        )
    others = sorted(named.get(tokens, set()) - {person})
    if others:
        return f"the role phrase {phrase!r} already names {others[0]}"
    return None


def write_role_word(workspace: str | Path, kb: KnowledgeBase, role: Role, grammar: Any = None) -> bool:
    """Write ``role``'s phrase into the workspace lexicon as a word for its person; return whether it changed.

    Raises:
        UnsafeNameError: the phrase is refused (:func:`role_phrase_problem`), or the person is no
            person of ``kb``.
        LexiconWriteError: the lexicon writer refuses the lexeme; nothing is written.
    """
    if role.person not in kb.recipients():
        raise UnsafeNameError(f"`{role.person}` is not a person of the knowledge base")
    grammar = grammar if grammar is not None else load_grammar(Path(workspace))
    problem = role_phrase_problem(grammar, kb, role.person, role.phrase)
    if problem is not None:
        raise UnsafeNameError(problem)
    return add_word(Path(workspace), tuple(tokenize(role.phrase)), role.person, ENTITY_TYPES["recipient"])


def add_role(workspace: str | Path, person: str, phrase: str, kb: KnowledgeBase | None = None) -> Role:
    """Give ``person`` the role ``phrase`` in the workspace's KB and its lexicon; return the role.

    The KB fact is written first, then the lexeme; if the lexicon refuses the phrase, the role is
    taken back, so KB and lexicon grow together or not at all. A role the person already has
    only gets its word written if it lacks one.

    Raises:
        UnsafeNameError: the phrase is no role phrase, has a function word, or names something else.
        UnknownEntityError: ``person`` is no person of the KB.
        LexiconWriteError: the lexicon writer refuses the lexeme.
    """
    kb = kb if kb is not None else KnowledgeBase(workspace)
    had = set(kb.roles(person))
    role = kb.add_role(person, phrase)
    try:
        write_role_word(workspace, kb, role)
    except Exception:
        if role not in had:
            kb.remove_role(role.person, role.identifier)
        raise
    return role


def give_words_to_roles(workspace: str | Path, kb: KnowledgeBase, grammar: Any = None) -> tuple[Role, ...]:
    """Write the word of every role of ``kb`` that the workspace lexicon does not have yet.

    For roles added to the KB alone (:meth:`kb.KnowledgeBase.add_role`, ``kb add role`` without
    the lexicon hook, a user .lp file) or left wordless by a crash between the two writes.
    A phrase the lexicon refuses is left wordless (it never stops the caller). Returns the
    roles whose words were written.
    """
    grammar = grammar if grammar is not None else load_grammar(Path(workspace))
    people = set(kb.recipients())
    have = {(tuple(lx.words), c.name) for lx in grammar.lexemes for c in lx.constants}
    written = []
    for role in kb.roles():
        if role.person not in people or (tuple(tokenize(role.phrase)), role.person) in have:
            continue
        try:
            if write_role_word(workspace, kb, role, grammar):
                written.append(role)
        except Exception:  # an odd phrase must not stop the robot; the role stays wordless
            continue
    return tuple(written)


def _role_words(kb: KnowledgeBase, role: Role) -> str:
    workspace = kb.workspace
    if workspace is None:
        return "no lexicon word written: the knowledge base has no workspace"
    changed = write_role_word(workspace, kb, role)
    words = " ".join(tokenize(role.phrase))
    return f"the lexicon reads {words!r} as {role.person}" + ("" if changed else " (it already did)")


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``ccgdialog kb`` (see :mod:`kb.cli`) with roles written into the workspace lexicon too."""
    kb_cli.register(subparsers, role_words=_role_words)
