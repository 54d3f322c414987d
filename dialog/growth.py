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

* Removing and renaming (:func:`remove_entity`, :func:`rename_entity`): the entity goes or
  changes with every line of the lexicon that names it (its word, learned words, role words),
  as one unit: every line edit is recorded in the learning journal before the first one is made,
  so a crash between the KB write and the lexicon writes is finished by the next start
  (:func:`grammars.recover_workspace`); a new surface form teaches its word. A dialog takes back a
  name it learned unconfirmed the same way (:func:`take_back_entity`).
* The operator's commands win over what a running dialog learned and nobody confirmed yet:
  :func:`add_named_entity` keeps such a name, :func:`remove_named_entity` removes it for good (the
  dialog's confirmation does not bring it back), and :func:`rename_entity` of a name a running
  dialog holds is refused until that dialog has ended. Names an operator adds or renames to have at
  most as many words as the dialog's name prompt takes (:func:`name_words_problem`).
* :func:`word_problem`: why a word may not be written for a constant (``ccgdialog lexicon add
  ghost ghost pe``, ``lexicon add to bob pe``).
* Drift, where the two disagree anyway (a plain :class:`kb.KnowledgeBase`, a hand-edited file, an
  older version of this program): :func:`find_drift` lists each disagreement as a :class:`Drift`,
  :func:`repair_drift` fixes what can be fixed, one line per fix:

  - ``wordless`` (warning): an item, person or room no word of the lexicon names; the robot
    cannot understand it. Repair: its name becomes its word.
  - ``orphan`` (error): a word whose meaning is a person, item or room (types ``pe``, ``it``,
    ``ro``) the KB does not have: it parses to a thing the robot cannot act on, and the name can
    never be learned again. Repair: the line is removed.
  - ``refused`` (error): a word for a person, item or room that the KB refuses as a name ("to",
    "yes": :func:`kb.is_refused_name`; a description such as "the boss" may name a person).
    Repair: the line is removed.
  - ``unspoken`` (warning): an entity's words do not include its own name (renamed "David" while
    only "dave" is a word for it). Repair: its name becomes a word too.
  - ``same-name`` (error): two entities whose names are one name (:func:`kb.name_key`: "Alice"
    and "Alice.") and whose words do not tell them apart, so "alice" is ambiguous (a second Alice
    added on purpose, ``kb add --another``, has a numbered word of its own, "alice 2", and is no
    drift). Not repaired (which one is meant is the user's to
    say); the message says how (``ccgdialog kb rename`` or ``kb remove``).

  ``ccgdialog kb check``, ``ccgdialog lexicon check`` and ``ccgdialog check [--repair]`` report it.

A name is data. The KB refuses what is no name (:func:`kb.is_refused_name`) and
anything that could inject a rule (:mod:`kb.names`); the lexicon writer refuses what
could inject an entry. A role phrase is also refused when it starts or ends with a
function word of the lexicon ("the", "to", "please", "bring": a word no entry uses to
name an item, person or room; "the lab supervisor" is read through the grammar's own
"the") or when the whole phrase already names another entity ("kitchen"). A function
word inside the phrase is fine ("chief of staff").
"""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ccgparse.logic import AtomicType, Constant, constants
from dialog._agent_backends import ENTITY_TYPES, add_word, load_grammar, tokenize
from kb import Entity, KnowledgeBase, Role, UnsafeNameError, entity_key, is_refused_name, name_key, normalize_surface

__all__ = [
    "DRIFT_KINDS",
    "Drift",
    "NameChange",
    "WORD_TYPES",
    "add_entity",
    "add_named_entity",
    "add_role",
    "ambiguity",
    "entity_word",
    "find_drift",
    "give_words_to_entities",
    "give_words_to_roles",
    "learned_key",
    "name_words_problem",
    "open_kb",
    "remove_entity",
    "remove_named_entity",
    "rename_entity",
    "repair_drift",
    "role_phrase_problem",
    "same_named",
    "take_back_entity",
    "word_problem",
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


#: The lexicon type of the entities of each kind (rooms too, unlike the agent's learning): a constant
#: of one of these types is a KB entity of that kind, and nothing else.
WORD_TYPES: dict[str, str] = {**ENTITY_TYPES, "room": "ro"}
_WORD_TYPES = WORD_TYPES


#: The number a second entity of one name gets in its identifier (``alice_2``), see :func:`kb.make_identifier`.
_NUMBERED = re.compile(r"_([2-9]|[1-9][0-9]+)\Z")


def same_named(kb: KnowledgeBase, entity: Entity) -> tuple[Entity, ...]:
    """The other items, people and rooms of ``kb`` whose name is ``entity``'s (:func:`kb.name_key`)."""
    key = name_key(entity.surface)
    return tuple(
        e for kind in WORD_TYPES for e in kb.entities(kind) if e.identifier != entity.identifier and name_key(e.surface) == key
    )


def entity_word(entity: Entity, kb: KnowledgeBase | None = None) -> str:
    """The text of ``entity``'s own word: its name, or, for a second entity of a name another item,
    person or room of ``kb`` already has (``kb add recipient Alice --another`` makes ``alice_2``),
    its name and its number: "Alice 2", so that the word reads as this one alone and "alice" stays
    the first one's.

    >>> entity_word(Entity("recipient", "alice_2", "Alice"))
    'Alice'
    """
    number = _NUMBERED.search(entity.identifier)
    if kb is None or number is None or entity.kind not in WORD_TYPES or not same_named(kb, entity):
        return entity.surface
    return f"{entity.surface} {number.group(1)}"


def write_entity_word(workspace: str | Path, entity: Entity, kb: KnowledgeBase | None = None) -> bool:
    """Write ``entity``'s name into the workspace lexicon as a word for it; return whether it changed.

    Tasks and kinds without a lexicon type get no word (``False``). With ``kb``, a second entity of
    one name gets its numbered word (:func:`entity_word`).

    Raises:
        LexiconWriteError: the lexicon writer refuses the lexeme; nothing is written.
    """
    type_name = _WORD_TYPES.get(entity.kind)
    if type_name is None:
        return False
    # the surface as given, not its tokens: the writer refuses a name holding lexicon syntax (":: bad")
    return add_word(Path(workspace), (entity_word(entity, kb),), entity.identifier, type_name)


def open_kb(workspace: str | Path | None = None, **options: Any) -> KnowledgeBase:
    """The workspace's knowledge base, whose ``add_entity`` writes the new entity's word too.

    ``options`` go to :class:`kb.KnowledgeBase`. If the lexicon refuses the word, the entity is
    taken back and the lexicon's error raised, so KB and lexicon never disagree. A second entity of
    one name (``another=True``) gets a numbered word (:func:`entity_word`).
    """
    from grammars import default_workspace

    where = Path(workspace) if workspace is not None else default_workspace()

    def grow(kb: KnowledgeBase, entity: Entity) -> None:
        write_entity_word(where, entity, kb)

    return KnowledgeBase(where, on_added=grow, **options)


def add_entity(workspace: str | Path | None, kind: str, name: str, *, another: bool = False) -> Entity:
    """Add ``kind`` named ``name`` to the workspace's KB and its word to the lexicon; return the entity.

    Raises what :meth:`kb.KnowledgeBase.add_entity` raises, and the lexicon writer's error (the
    entity is then not kept).
    """
    return open_kb(workspace).add_entity(kind, name, another=another)


def learned_key(entity: Entity) -> str:
    """The learning journal's key of a name a dialog learned as ``entity`` (``recipient:nate``, :func:`kb.entity_key`)."""
    return entity_key(entity.kind, entity.surface)


def name_words_problem(kind: str, name: str, max_words: int | None) -> str | None:
    """Why ``name`` is too long a name of ``kind`` for people to say; ``None`` when it is not.

    A person, item or room is named by at most ``max_words`` words, as the parser reads them (the
    words its lexeme gets): the limit of the dialog's name prompt (``max_name_words`` of
    ``agent.yaml``), so that a name an operator adds is one a person could have taught the robot.
    Tasks and ``max_words`` ``None`` have no such limit.

    >>> name_words_problem("recipient", "Mary Jane Watson Parker", 3)
    "the name 'Mary Jane Watson Parker' has 4 words; a name has at most 3 (max_name_words of agent.yaml, the limit of the dialog's name prompt)"
    >>> name_words_problem("recipient", "Jean-Luc Picard", 3) is None
    True
    """
    if max_words is None or kind not in WORD_TYPES:
        return None
    try:
        surface = normalize_surface(name)
    except UnsafeNameError:
        return None  # the KB says why it is no name
    words = tokenize(surface)
    if len(words) <= max_words:
        return None
    return (f"the name {surface!r} has {len(words)} words; a name has at most {max_words} "
            "(max_name_words of agent.yaml, the limit of the dialog's name prompt)")


def add_named_entity(
    workspace: str | Path, kind: str, name: str, *, another: bool = False, kb: KnowledgeBase | None = None,
    max_words: int | None = None,
) -> tuple[Entity, str]:
    """The operator's add (``ccgdialog kb add``): ``kind`` named ``name`` with its word; return the entity
    and one line saying what the lexicon got.

    A name a running dialog learned and nobody has confirmed yet is in the KB for now, but would go
    when that dialog ends unconfirmed: the operator's add wins, so the name is marked kept
    (:func:`grammars.keep_name`) and neither the dialog's end nor a recovery takes it away. A second
    entity of one name (``another``) gets a numbered word ("alice 2", :func:`entity_word`). A name of
    more than ``max_words`` words is refused (:func:`name_words_problem`).

    Raises:
        UnsafeNameError: the name has more than ``max_words`` words (nothing is changed).
        what :meth:`kb.KnowledgeBase.add_entity` raises (a name known for good stays refused), and the
        lexicon writer's error (the entity is then not kept).
    """
    from grammars import keep_name, pending_keys
    from kb import DuplicateNameError

    problem = name_words_problem(kind, name, max_words)
    if problem is not None:
        raise UnsafeNameError(problem)
    where = Path(workspace)
    kb = kb if kb is not None else open_kb(where)
    try:
        entity = kb.add_entity(kind, name, another=another)
    except DuplicateNameError as exc:
        held = next((e for e in kb.entities(kind) if e.identifier == exc.existing), None)
        if held is None or learned_key(held) not in pending_keys(where):
            raise
        keep_name(where, learned_key(held))
        return held, "a running dialog had learned it and nobody had confirmed it yet: it is kept now, whatever that dialog's end"
    if entity.kind not in WORD_TYPES:
        return entity, ""
    word = entity_word(entity, kb)
    if word == entity.surface:
        return entity, "the lexicon knows its name"
    firsts = ", ".join(f"the {_NOUNS[e.kind]} `{e.identifier}`" for e in same_named(kb, entity) if entity_word(e, kb) == e.surface)
    return entity, (f"the lexicon knows it as {' '.join(tokenize(word))!r} ({' '.join(tokenize(entity.surface))!r} "
                    f"stays the word of {firsts})")


def give_words_to_entities(
    workspace: str | Path, kb: KnowledgeBase, grammar: Any = None, *, only: Any = None
) -> tuple[str, ...]:
    """Write the word of every item, person and room of ``kb`` that no entry of the lexicon names
    (of those in ``only``, a collection of identifiers, when given).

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
            if only is not None and entity.identifier not in only:
                continue
            if entity.identifier in named or is_refused_name(entity.surface, kind) is not None:
                continue
            try:
                if write_entity_word(workspace, entity, kb):
                    given.append(entity.identifier)
            except Exception:  # an odd stored name must not stop the robot; it stays wordless
                continue
    return tuple(given)


# --------------------------------------------------------------------------- removing and renaming


@dataclass(frozen=True, slots=True)
class NameChange:
    """What :func:`remove_entity` or :func:`rename_entity` did.

    Attributes:
        entity: the entity removed, or the entity as it is after the rename.
        removed: the lexicon lines taken out (``file: line``).
        rewritten: the lexicon lines changed, as ``(file, old line, new line)``.
        taught: the words taught for the new surface form (``()``: none was needed).
        unchanged: the words of a new surface form that are the entity's words already (a rename
            of "Bob" to "BOB" or to fullwidth "Ｂｏｂ": the lexicon reads them as before).
    """

    entity: Entity
    removed: tuple[str, ...] = ()
    rewritten: tuple[tuple[str, str, str], ...] = ()
    taught: tuple[str, ...] = ()
    unchanged: tuple[str, ...] = ()

    def note(self) -> str:
        """One line saying what changed in the lexicon."""
        parts = []
        if self.removed:
            parts.append(f"{len(self.removed)} word(s) removed from the lexicon")
        if self.rewritten:
            parts.append(f"{len(self.rewritten)} lexicon line(s) rewritten")
        if self.taught:
            parts.append("the lexicon now reads " + ", ".join(repr(w) for w in self.taught))
        if self.unchanged and not parts:
            parts.append("the lexicon reads " + ", ".join(repr(w) for w in self.unchanged) + " as before")
        if not parts and self.entity.kind == "task":
            return "the words that ask for it stay in the lexicon (a task's words are its verbs)"
        return "; ".join(parts) if parts else "the lexicon had no word for it"


def _lexicon_dir(workspace: Path) -> Path:
    from lexicon.grammar import workspace_lexicon_dir

    return workspace_lexicon_dir(workspace)


def _kb_pattern(kind: str, identifier: str) -> str:
    return rf"{re.escape(kind)}\(\s*{re.escape(identifier)}\s*\)\s*\..*"


def _role_pattern(person: str, role: str) -> str:
    return rf"role\(\s*{re.escape(person)}\s*,\s*{re.escape(role)}\s*\)\s*\..*"


def _run_unit(workspace: Path, label: str, key: str, steps: list[Any], kb_change: Any) -> None:
    """Record ``steps`` (the KB's line edits first, then the lexicon's) in the journal, make the KB
    change through the KB (checked by clingo), apply the lexicon steps, and clear the record.

    A crash after the record is written leaves it to the next start, which applies every step
    (each is idempotent: a step already done finds no line to change). A KB change that fails
    clears the record and changes nothing.
    """
    from grammars import FINISH, Journal, crash_point

    journal = Journal(workspace, label=label)
    journal.pending(FINISH + key, steps)
    try:
        crash_point("names:recorded")
        kb_change()
    except BaseException as exc:
        if not isinstance(exc, Exception):
            raise  # killed or interrupted: the record stays for the next start to finish
        journal.close()
        raise
    crash_point("names:kb-written")
    for step in steps:
        if step.file.startswith("lexicon/"):
            step.apply(workspace)
    journal.close()


def remove_entity(workspace: str | Path, identifier: str, kb: KnowledgeBase | None = None) -> NameChange:
    """Remove the entity ``identifier`` from the workspace's KB and every lexicon line that names it.

    Its word, the words learned for it (kept and tentative) and its roles' words go with it, so
    no word is left that parses to a thing the KB no longer has (and the name can be learned
    again). The KB and the lexicon change as one unit (see :func:`_run_unit`).

    Raises:
        UnknownEntityError, NotEditableError: as :meth:`kb.KnowledgeBase.remove_entity` (nothing is changed).
        LexiconSyntaxError: a lexicon file does not parse (nothing is changed).
    """
    where = Path(workspace)
    kb = kb if kb is not None else KnowledgeBase(where)
    return _remove(where, kb, kb.managed_entity(identifier), "ccgdialog kb remove", in_kb=True)


def take_back_entity(workspace: str | Path, entity: Entity, kb: KnowledgeBase | None = None, *, label: str = "dialog") -> NameChange:
    """A dialog's undo of the name it learned as ``entity`` (its own, or one it took over from another
    dialog): the entity and every lexicon line that names it, as one unit, as :func:`remove_entity`
    does (``label`` names the dialog in the journal's record of the unit).

    An entity the KB no longer has (removed from the KB alone, a hand edit) loses its words all the
    same, so no word is left that reads as a thing the KB lacks. An operator's ``kb remove`` marks the
    name (:func:`remove_named_entity`), and the dialog then takes nothing back at all.

    Raises:
        NotEditableError: the entity comes from a user's own file (nothing is changed).
        LexiconSyntaxError: a lexicon file does not parse (nothing is changed).
    """
    from kb import UnknownEntityError

    where = Path(workspace)
    kb = kb if kb is not None else KnowledgeBase(where)
    try:
        present: Entity | None = kb.managed_entity(entity.identifier)
    except UnknownEntityError:
        present = None
    return _remove(where, kb, present or entity, label, in_kb=present is not None)


def _remove(where: Path, kb: KnowledgeBase, entity: Entity, label: str, *, in_kb: bool) -> NameChange:
    """Remove ``entity`` (from the KB too when ``in_kb``) and every lexicon line naming it, as one unit."""
    from grammars import Undo
    from lexicon.constants import naming_lines

    identifier = entity.identifier
    lines = naming_lines(_lexicon_dir(where), identifier)
    steps: list[Any] = []
    if in_kb:
        steps.append(Undo("kb/domain.lp", "kb/.lock", pattern=_kb_pattern(entity.kind, identifier)))
        steps += [Undo("kb/domain.lp", "kb/.lock", pattern=_role_pattern(identifier, r.identifier)) for r in kb.roles(identifier)]
    steps += [Undo(f"lexicon/{line.file}", "lexicon/.lock", line=line.text) for line in lines]
    if steps:
        _run_unit(where, label, f"remove {identifier}", steps, (lambda: kb.remove_entity(identifier)) if in_kb else (lambda: None))
    return NameChange(entity, removed=tuple(f"{line.file}: {line.text}" for line in lines))


def remove_named_entity(workspace: str | Path, identifier: str, kb: KnowledgeBase | None = None) -> tuple[NameChange, str]:
    """The operator's remove (``ccgdialog kb remove``): :func:`remove_entity`, the name marked removed in the
    learning journal first (:func:`grammars.remove_name`); return what changed and one line more to say
    (``""``: nothing more).

    A name a running dialog learned and has not confirmed yet would come back when that dialog
    confirms (it makes sure what it confirms is there), or, if the operator added the name again
    meanwhile, be taken away when it ends unconfirmed: the operator's removal wins over both, and
    the line says so. The mark is written only when a running dialog holds the name
    (:func:`grammars.held_keys`), and before the removal, so a dialog that confirms in between finds
    the name there or marked; a removal refused puts the old mark back.

    Raises:
        what :func:`remove_entity` raises (nothing is changed).
    """
    from grammars import held_keys, remove_name, restore_removed, unconfirmed_keys

    where = Path(workspace)
    kb = kb if kb is not None else KnowledgeBase(where)
    entity = kb.managed_entity(identifier)  # the KB's own error for what it does not have, before any mark
    key = learned_key(entity)
    if key not in held_keys(where):  # no running dialog knows the name: nothing to tell one
        return remove_entity(where, identifier, kb), ""
    unconfirmed = key in unconfirmed_keys(where)
    previous = remove_name(where, key)
    try:
        change = remove_entity(where, identifier, kb)
    except Exception:
        restore_removed(where, key, previous)
        raise
    note = "a running dialog had learned it and nobody had confirmed it yet: it stays removed, whatever that dialog's end"
    return change, note if unconfirmed else ""


def _word_line(text: str, words: tuple[str, ...], constant: str) -> str:
    """The lexeme line ``text`` with other words and the constant ``constant``, weight kept."""
    from lexicon.format import Lexeme, parse_lexicon

    (statement,) = parse_lexicon(text).statements
    assert isinstance(statement, Lexeme)
    renamed = tuple(Constant(constant, c.type) for c in statement.constants)
    return str(dataclasses.replace(statement, words=words, constants=renamed))


def rename_entity(
    workspace: str | Path,
    identifier: str,
    new_surface: str | None = None,
    *,
    new_identifier: str | None = None,
    keep_word: bool = False,
    kb: KnowledgeBase | None = None,
    max_words: int | None = None,
) -> NameChange:
    """Rename ``identifier`` in the workspace's KB and keep the lexicon in step; return what changed.

    A new identifier rewrites the constant of every lexicon line that names the entity (its word,
    learned words, role words): ``zoe :: zoe:pe`` becomes ``zoe :: zoey:pe``. A new surface form
    teaches its word: by default the entity's own word is *replaced* (``dave :: dave:pe`` becomes
    ``david :: dave:pe``), since a rename mostly corrects a name or follows a changed one, and an
    old word kept would still read as this entity a name the KB no longer gives it (which a new
    person of that name could then never get). ``keep_word`` keeps the old word beside the new
    one, for a nickname that stays in use. Words learned for the entity always stay.

    The constant rewrites and the word replacement are one unit with the KB change (a crash is
    finished by the next start). The word of ``keep_word`` (or of an entity that had none) is
    written first, for the old identifier, and rewritten with the others: a crash leaves at most
    an extra word for the entity, never a word for a thing the KB lacks.

    A name a running dialog learned (or took over) is that dialog's until it ends: its parser, its
    questions and its confirmation or undo know the name as it learned it, so the rename is refused
    until the dialog has ended (:func:`grammars.held_keys`; a ``kb add`` that kept the name does not
    change that). A new name of more than ``max_words`` words is refused (:func:`name_words_problem`).

    Raises:
        what :meth:`kb.KnowledgeBase.rename_entity` raises (nothing is changed),
        NotEditableError: a running dialog holds the name (nothing is changed),
        UnsafeNameError: the new name has more than ``max_words`` words (nothing is changed), and
        LexiconWriteError: the new name cannot be a word (nothing is changed).
    """
    from grammars import Undo
    from lexicon.constants import naming_lines, renamed_line
    from lexicon.writer import plan_lexeme

    where = Path(workspace)
    kb = kb if kb is not None else KnowledgeBase(where)
    old = kb.managed_entity(identifier)
    if new_surface is None and new_identifier is None:
        kb.rename_entity(identifier)  # raises the KB's own error
    target = new_identifier if new_identifier is not None else identifier
    type_name = WORD_TYPES.get(old.kind)
    directory = _lexicon_dir(where)
    old_words = tuple(tokenize(old.surface))
    if target == identifier and new_surface is not None and normalize_surface(new_surface) == old.surface:
        # the name it has in another spelling (fullwidth "Ｂｏｂ" is "Bob" once normalised): nothing to do
        return NameChange(old, unchanged=(" ".join(old_words),) if type_name is not None and old_words else ())
    _refuse_held_rename(where, old)
    if new_surface is not None:
        problem = name_words_problem(old.kind, new_surface, max_words)
        if problem is not None:
            raise UnsafeNameError(problem)
    new_words: tuple[str, ...] = ()
    unchanged: tuple[str, ...] = ()
    if new_surface is not None and type_name is not None:
        new_words = tuple(tokenize(normalize_surface(new_surface)))
        if new_words == old_words:
            new_words, unchanged = (), (" ".join(old_words),)
        elif new_words:
            plan_lexeme(directory, list(new_words), identifier, type_name)  # refuses a word that cannot be written
    lines = naming_lines(directory, identifier)
    own = next(
        (
            line
            for line in lines
            if line.file.endswith(".ccg") and line.file != "learned.ccg" and line.words == old_words
            and line.constants == ((identifier, type_name),) and " :: " in line.text
        ),
        None,
    )
    if new_words and (keep_word or own is None):
        add_word(where, new_words, identifier, type_name)  # type: ignore[arg-type]
        lines = naming_lines(directory, identifier)
    steps: list[Any] = []
    rewritten: list[tuple[str, str, str]] = []
    if target != identifier:
        steps.append(
            Undo("kb/domain.lp", "kb/.lock", pattern=_kb_pattern(old.kind, identifier),
                 replace=Entity(old.kind, target, old.surface if new_surface is None else normalize_surface(new_surface)).facts())
        )
        for role in kb.roles(identifier):
            steps.append(Undo("kb/domain.lp", "kb/.lock", pattern=_role_pattern(identifier, role.identifier),
                              replace=Role(target, role.identifier, role.phrase).facts()))
    for line in lines:
        if new_words and not keep_word and own is not None and line == own:
            new_text = _word_line(line.text, new_words, target)
        elif target != identifier:
            new_text = renamed_line(line.text, identifier, target)
        else:
            continue
        if new_text != line.text:
            steps.append(Undo(f"lexicon/{line.file}", "lexicon/.lock", line=line.text, replace=new_text))
            rewritten.append((line.file, line.text, new_text))
    what = f"rename {identifier}" + (f" to {target}" if target != identifier else "") + (f" ({new_surface!r})" if new_surface else "")
    changed: list[Entity] = []

    def kb_change() -> None:
        changed.append(kb.rename_entity(identifier, new_surface, new_identifier=new_identifier))

    _run_unit(where, "ccgdialog kb rename", what, steps, kb_change)
    return NameChange(changed[0], rewritten=tuple(rewritten), taught=(" ".join(new_words),) if new_words else (),
                      unchanged=unchanged)


def _refuse_held_rename(workspace: Path, entity: Entity) -> None:
    """Raise NotEditableError when a running dialog learned ``entity``'s name (or took it over) and has not ended."""
    from grammars import held_keys
    from kb import NotEditableError

    if learned_key(entity) not in held_keys(workspace):
        return
    raise NotEditableError(
        f"`{entity.identifier}` ({entity.surface!r}) was learned by a running dialog that has not ended: it reads and "
        f"says the name as it learned it, and keeps it or takes it back at its end, so a rename now would pull the "
        f"name from under it; rename it once that dialog has ended"
    )


def word_problem(kb: KnowledgeBase, words: str, constant: str, type_name: str, *, ambiguous: bool = False) -> str | None:
    """Why ``words :: constant:type_name`` may not be written into the lexicon of ``kb``'s workspace; ``None``: it may.

    A constant of an entity type (:data:`WORD_TYPES`: ``pe`` people, ``it`` items, ``ro`` rooms)
    must be an entity of that kind in the KB (else the word would read as a thing the robot
    cannot act on), and the words must be a name the KB would accept
    (:func:`kb.is_refused_name`: "to", "yes", "i don't know" are no names; a description such
    as "the boss" may be a word for a person, as it may be a role). Words that already name
    another entity of the kind (``lexicon add dave bob pe``: "dave" is Dave's word) are refused
    unless ``ambiguous`` says one word for two of them is meant (:func:`ambiguity`).
    """
    kinds = {t: k for k, t in WORD_TYPES.items()}
    kind = kinds.get(type_name)
    if kind is None:
        return None
    nouns = {"recipient": "person", "item": "item", "room": "room"}
    if constant not in {e.identifier for e in kb.entities(kind)}:
        other = next((e for e in kb.entities() if e.identifier == constant), None)
        if other is not None:
            article = "an" if nouns[kind][0] in "aeiou" else "a"
            return f"`{constant}` is the {other.kind} {other.surface!r} of the knowledge base, not {article} {nouns[kind]} (type {type_name})"
        return (
            f"the knowledge base has no {nouns[kind]} `{constant}`: a word of type {type_name} names one; "
            f"add it first (ccgdialog kb add {kind} NAME), which writes its word too"
        )
    # a description ("the boss") may be a word for a person, as a role is
    refused = is_refused_name(words, "role" if kind == "recipient" else kind, message="{text} is {reason}, not a name the knowledge base would accept")
    if refused is not None or ambiguous or kb.workspace is None:
        return refused
    return ambiguity(kb.workspace, kb, words, constant, kind)


def ambiguity(workspace: str | Path, kb: KnowledgeBase, words: str, constant: str, kind: str) -> str | None:
    """Why ``words`` as a word for ``constant`` (an entity of ``kind``) would be ambiguous; ``None``: it would not.

    It would when a word of the lexicon (a ``.ccg`` line: its own word, a role's, a learned one) or
    the name of a wordless entity already gives those words to another entity of ``kind``: the
    parser would read one word as two people, and the dialog could not tell which is meant.
    """
    from lexicon.constants import naming_lines

    tokens = tuple(tokenize(words))
    type_name = WORD_TYPES[kind]
    others: dict[str, None] = {}
    for line in naming_lines(_lexicon_dir(Path(workspace))):
        if line.file.endswith(".ccg") and line.words == tokens:
            others.update((c, None) for c, t in line.constants if t == type_name and c != constant)
    others.update((e.identifier, None) for e in kb.entities(kind) if e.identifier != constant and tuple(tokenize(e.surface)) == tokens)
    if not others:
        return None
    noun = _NOUNS[kind]
    known = {e.identifier: e for e in kb.entities(kind)}
    shown = ", ".join(f"`{o}`" + (f" ({known[o].surface!r})" if o in known else "") for o in others)
    return (
        f"{' '.join(tokens)!r} is already a word for the {noun} {shown}; one word for two {_PLURALS[kind]} is ambiguous "
        "(the robot could not tell which one is meant): give a word of its own, or add --ambiguous if one word "
        "for both is meant"
    )


# --------------------------------------------------------------------------- drift

#: The kinds of drift, in report order.
DRIFT_KINDS = ("same-name", "orphan", "refused", "wordless", "unspoken")
_NOUNS = {"recipient": "person", "item": "item", "room": "room"}
_PLURALS = {"recipient": "people", "item": "items", "room": "rooms"}


def _a(noun: str) -> str:
    return f"{'an' if noun[:1] in 'aeiou' else 'a'} {noun}"


@dataclass(frozen=True, slots=True)
class Drift:
    """One disagreement between the KB and the lexicon.

    Attributes:
        kind: one of :data:`DRIFT_KINDS`.
        severity: ``"error"`` or ``"warning"``.
        message: one line, ``path:line: message`` when a lexicon line is at fault, else ``path: message``.
        constant: the KB identifier concerned.
        file: the lexicon file (name inside the lexicon directory) of the line at fault, if any.
        text: that line, exactly as the file holds it.
    """

    kind: str
    severity: str
    message: str
    constant: str
    file: str | None = None
    text: str | None = None

    def __str__(self) -> str:
        return f"{self.severity}: {self.message}"

    def to_json(self) -> dict[str, Any]:
        """The drift as a JSON object."""
        return {"kind": self.kind, "severity": self.severity, "message": self.message, "constant": self.constant,
                "file": self.file, "line": self.text}

    @property
    def repairable(self) -> bool:
        """Whether :func:`repair_drift` fixes it."""
        return self.kind != "same-name"


def find_drift(workspace: str | Path, kb: KnowledgeBase | None = None) -> tuple[Drift, ...]:
    """Every disagreement between the workspace's KB and its lexicon, in :data:`DRIFT_KINDS` order.

    Raises what opening the KB or reading the lexicon raises (a broken file is reported as such,
    not as drift).
    """
    from lexicon.constants import naming_lines
    from lexicon.grammar import workspace_lexicon_dir

    where = Path(workspace)
    kb = kb if kb is not None else KnowledgeBase(where)
    directory = workspace_lexicon_dir(where)
    lines = naming_lines(directory)
    kinds_of_type = {t: k for k, t in WORD_TYPES.items()}
    have = {kind: {e.identifier for e in kb.entities(kind)} for kind in WORD_TYPES}
    found: list[Drift] = []
    entity_file = where / "kb" / "domain.lp"

    named = [e for kind in WORD_TYPES for e in kb.entities(kind)]
    by_key: dict[str, list[Any]] = {}
    for entity in named:
        by_key.setdefault(name_key(entity.surface), []).append(entity)
    worded: dict[str, set[tuple[str, ...]]] = {}
    for line in lines:
        where_line = f"{directory / line.file}:{line.number}"
        words = " ".join(line.words)
        for constant, type_name in line.constants:
            kind = kinds_of_type.get(type_name)
            if kind is None:
                continue
            if constant not in have[kind]:
                other = next((e for e in kb.entities() if e.identifier == constant), None)
                what = f"the {other.kind} `{constant}`, not {_a(_NOUNS[kind])}" if other else f"the {_NOUNS[kind]} `{constant}`, which the knowledge base does not have"
                found.append(Drift("orphan", "error", f"{where_line}: the word {words!r} names {what}", constant, line.file, line.text))
                break
            reason = is_refused_name(words, "role" if kind == "recipient" else kind, message="{text} is {reason}")
            if reason is not None:
                found.append(Drift("refused", "error", f"{where_line}: {reason}, not a name of the {_NOUNS[kind]} `{constant}`",
                                   constant, line.file, line.text))
                break
            if line.file.endswith(".ccg"):
                worded.setdefault(constant, set()).add(tuple(line.words))
    shared: set[str] = set()
    for key, same in sorted(by_key.items()):
        if len(same) < 2 or not key:
            continue
        shared.update(e.identifier for e in same)
        # Two entities of one name are fine when each has a word of its own (a second Alice made with
        # kb add --another is "alice 2"); the same word for both is what makes the name ambiguous.
        own = [worded.get(e.identifier, set()) - set().union(*(worded.get(o.identifier, set()) for o in same if o is not e))
               for e in same]
        if all(own):
            continue
        shown = " and ".join(f"the {e.kind} `{e.identifier}` ({e.surface!r})" for e in same)
        found.append(Drift(
            "same-name", "error",
            f"{entity_file}: {shown} have one name: {same[0].surface!r} is ambiguous; rename one "
            f"(ccgdialog kb rename {same[-1].identifier} NEW) or remove it",
            same[-1].identifier,
        ))
    for entity in named:
        said = worded.get(entity.identifier)
        if said is None:
            found.append(Drift(
                "wordless", "warning",
                f"{entity_file}: no word of the lexicon names the {_NOUNS[entity.kind]} `{entity.identifier}` ({entity.surface!r})",
                entity.identifier,
            ))
        elif (tuple(tokenize(entity.surface)) not in said and is_refused_name(entity.surface, entity.kind) is None
              and entity.identifier not in shared):  # a name two have is no one's word alone (see same-name)
            known = ", ".join(repr(" ".join(w)) for w in sorted(said))
            found.append(Drift(
                "unspoken", "warning",
                f"{entity_file}: the name {entity.surface!r} of the {_NOUNS[entity.kind]} `{entity.identifier}` is no word of "
                f"the lexicon (it knows {known})",
                entity.identifier,
            ))
    order = {k: i for i, k in enumerate(DRIFT_KINDS)}
    return tuple(sorted(found, key=lambda d: order[d.kind]))


def repair_drift(workspace: str | Path, drift: tuple[Drift, ...] | None = None, kb: KnowledgeBase | None = None) -> tuple[str, ...]:
    """Fix the repairable ``drift`` (default: :func:`find_drift`); return one line per fix.

    Orphan and refused words are removed (each line under the lexicon's lock, so a crash leaves
    each file whole); wordless entities get their name as their word (a name the lexicon refuses
    stays wordless, and is said so; so does an entity whose name another has). Same-name
    entities are left for the user.
    """
    from grammars import Undo

    where = Path(workspace)
    kb = kb if kb is not None else KnowledgeBase(where)
    drift = find_drift(where, kb) if drift is None else drift
    done: list[str] = []
    removed: set[tuple[str | None, str | None]] = set()
    for item in drift:
        if item.kind in ("orphan", "refused") and item.file and item.text and (item.file, item.text) not in removed:
            if Undo(f"lexicon/{item.file}", "lexicon/.lock", line=item.text).apply(where):
                removed.add((item.file, item.text))
                why = "a word for a thing the knowledge base lacks" if item.kind == "orphan" else "a word that is no name"
                done.append(f"removed {item.file}: {item.text}  ({why})")
    for item in drift:
        if item.kind == "unspoken":
            entity = kb.entity(item.constant)
            try:
                write_entity_word(where, entity)
            except Exception as exc:  # the lexicon refuses it: say so, leave the rest to run
                done.append(f"could not teach {entity.surface!r} for `{entity.identifier}`: {exc}")
                continue
            done.append(f"taught the word {' '.join(tokenize(entity.surface))!r} for the {_NOUNS[entity.kind]} `{entity.identifier}`")
    wordless = {d.constant for d in drift if d.kind == "wordless"}
    keys: dict[str, int] = {}
    for kind in WORD_TYPES:
        for entity in kb.entities(kind):
            keys[name_key(entity.surface)] = keys.get(name_key(entity.surface), 0) + 1
    shared = {i for i in wordless if keys.get(name_key(kb.entity(i).surface), 0) > 1}
    wordless -= shared  # its same-name finding stays: which one is meant is the user's to say
    if wordless:
        given = set(give_words_to_entities(where, kb, only=wordless))
        for identifier in sorted(wordless):
            entity = kb.entity(identifier)
            if identifier in given:
                done.append(f"gave the {_NOUNS.get(entity.kind, entity.kind)} `{identifier}` its word {' '.join(tokenize(entity.surface))!r}")
            else:
                done.append(
                    f"could not give `{identifier}` a word: {entity.surface!r} cannot be one (rename it: ccgdialog kb rename {identifier} NEW)"
                )
    return tuple(done)
