"""The knowledge base and the lexicon grow together, whichever door a name comes in by.

An item, person or room is a fact of the knowledge base (``recipient(zoe).
name(zoe, "Zoe").``) and a word of the lexicon (the lexeme ``zoe :: zoe:pe``, which
every ``pe`` template turns into entries). The kb package knows no lexicon (imports
run one way), so the lexicon half lives here, in the layer that knows both:

* :func:`open_kb` — a :class:`kb.KnowledgeBase` whose :meth:`~kb.KnowledgeBase.add_entity`
  also writes the entity's word (the KB's ``on_added`` hook); :func:`add_entity` is the
  one-call form. ``ccgdialog kb add recipient Zoe`` goes this way.
* :func:`give_words_to_entities` — an entity the KB has but no word names (added with a
  plain KnowledgeBase, a user ``.lp`` file, or a crash between the two writes) gets its
  word; the agent's start-up runs it.
* Roles ("lab supervisor" is Bob: ``role(bob, lab_supervisor).`` and the lexeme
  ``lab supervisor :: bob:pe``): :func:`add_role` (KB role, then lexeme; nothing is kept
  if either refuses), :func:`write_role_word`, :func:`give_words_to_roles`.

A name is data. The KB refuses what is no name (:func:`kb.is_refused_name`) and
anything that could inject a rule (:mod:`kb.names`); the lexicon writer refuses what
could inject an entry. A role phrase is also refused when it starts or ends with a
function word of the lexicon ("the", "to", "please", "bring": a word no entry uses to
name an item, person or room; "the lab supervisor" is read through the grammar's own
"the") or when the whole phrase already names another entity ("kitchen"). A function
word inside the phrase is fine ("chief of staff").
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ccgparse.logic import AtomicType, constants
from dialog._agent_backends import ENTITY_TYPES, add_word, load_grammar, tokenize
from kb import Entity, KnowledgeBase, Role, UnsafeNameError, is_refused_name

__all__ = [
    "add_entity",
    "add_role",
    "give_words_to_entities",
    "give_words_to_roles",
    "open_kb",
    "role_phrase_problem",
    "write_entity_word",
    "write_role_word",
]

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


#: The lexicon type of a new entity of each kind (rooms too, unlike the agent's learning).
_WORD_TYPES = {**ENTITY_TYPES, "room": "ro"}


def write_entity_word(workspace: str | Path, entity: Entity) -> bool:
    """Write ``entity``'s name into the workspace lexicon as a word for it; return whether it changed.

    Tasks and kinds without a lexicon type get no word (``False``).

    Raises:
        LexiconWriteError: the lexicon writer refuses the lexeme; nothing is written.
    """
    type_name = _WORD_TYPES.get(entity.kind)
    if type_name is None:
        return False
    return add_word(Path(workspace), tuple(tokenize(entity.surface)), entity.identifier, type_name)


def open_kb(workspace: str | Path | None = None, **options: Any) -> KnowledgeBase:
    """The workspace's knowledge base, whose ``add_entity`` writes the new entity's word too.

    ``options`` go to :class:`kb.KnowledgeBase`. If the lexicon refuses the word, the entity is
    taken back and the lexicon's error raised, so KB and lexicon never disagree.
    """
    from grammars import default_workspace

    where = Path(workspace) if workspace is not None else default_workspace()

    def grow(kb: KnowledgeBase, entity: Entity) -> None:
        write_entity_word(where, entity)

    return KnowledgeBase(where, on_added=grow, **options)


def add_entity(workspace: str | Path | None, kind: str, name: str, *, another: bool = False) -> Entity:
    """Add ``kind`` named ``name`` to the workspace's KB and its word to the lexicon; return the entity.

    Raises what :meth:`kb.KnowledgeBase.add_entity` raises, and the lexicon writer's error (the
    entity is then not kept).
    """
    return open_kb(workspace).add_entity(kind, name, another=another)


def give_words_to_entities(workspace: str | Path, kb: KnowledgeBase, grammar: Any = None) -> tuple[str, ...]:
    """Write the word of every item, person and room of ``kb`` that no entry of the lexicon names.

    For entities added to the KB alone or left wordless by a crash between the two writes; a
    name the KB would refuse today (``to``, ``bring``) never becomes a word, and a name the lexicon
    refuses is left wordless (it never stops the caller). Returns the identifiers given words.
    """
    grammar = grammar if grammar is not None else load_grammar(Path(workspace))
    # every lexeme becomes entries through its templates, so the entries name every constant
    named = {c.name for e in grammar.entries for c in constants(e.semantics)}
    given = []
    for kind in _WORD_TYPES:
        for entity in kb.entities(kind):
            if entity.identifier in named or is_refused_name(entity.surface, kind) is not None:
                continue
            try:
                if write_entity_word(workspace, entity):
                    given.append(entity.identifier)
            except Exception:  # an odd stored name must not stop the robot; it stays wordless
                continue
    return tuple(given)
