"""Drift between the knowledge base and the lexicon: found, and repaired.

The KB is the one source of truth for what exists; the lexicon says which words name it. They
drift apart when one is edited without the other (a plain :class:`kb.KnowledgeBase`, a hand-edited
file, an older version of this program). :func:`find_drift` lists each disagreement as a
:class:`Drift`:

* ``wordless`` (warning): an item, person or room of the KB that no word of the lexicon names;
  the robot cannot understand it. Repair: its name becomes its word.
* ``orphan`` (error): a word whose meaning is a person, item or room (types ``pe``, ``it``,
  ``ro``) the KB does not have: it parses to a thing the robot cannot act on, and the name can
  never be learned again. Repair: the line is removed.
* ``refused`` (error): a word for a person, item or room that the KB refuses as a name ("to",
  "yes": :func:`kb.is_refused_name`; a description such as "the boss" may name a person).
  Repair: the line is removed.
* ``same-name`` (error): two entities whose names are one name (:func:`kb.name_key`: "Alice" and
  "Alice."); "alice" is ambiguous. Not repaired (which one is meant is the user's to say): the
  message says how (``ccgdialog kb rename`` or ``kb remove``).

:func:`repair_drift` fixes what can be fixed and returns one line per fix. ``ccgdialog kb
check``, ``ccgdialog lexicon check`` and ``ccgdialog check [--repair]`` report it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dialog._agent_backends import tokenize
from dialog.growth import WORD_TYPES, give_words_to_entities
from kb import KnowledgeBase, is_refused_name, name_key

__all__ = ["DRIFT_KINDS", "Drift", "find_drift", "repair_drift"]

#: The kinds of drift, in report order.
DRIFT_KINDS = ("same-name", "orphan", "refused", "wordless")
_NOUNS = {"recipient": "person", "item": "item", "room": "room"}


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
    for key, same in sorted(by_key.items()):
        if len(same) > 1 and key:
            shown = " and ".join(f"the {e.kind} `{e.identifier}` ({e.surface!r})" for e in same)
            found.append(Drift(
                "same-name", "error",
                f"{entity_file}: {shown} have one name: {same[0].surface!r} is ambiguous; rename one "
                f"(ccgdialog kb rename {same[-1].identifier} NEW) or remove it",
                same[-1].identifier,
            ))
    worded: set[str] = set()
    for line in lines:
        where_line = f"{directory / line.file}:{line.number}"
        words = " ".join(line.words)
        for constant, type_name in line.constants:
            kind = kinds_of_type.get(type_name)
            if kind is None:
                continue
            if constant not in have[kind]:
                other = next((e for e in kb.entities() if e.identifier == constant), None)
                what = f"the {other.kind} `{constant}`, not a {_NOUNS[kind]}" if other else f"the {_NOUNS[kind]} `{constant}`, which the knowledge base does not have"
                found.append(Drift("orphan", "error", f"{where_line}: the word {words!r} names {what}", constant, line.file, line.text))
                break
            reason = is_refused_name(words, "role" if kind == "recipient" else kind, message="{text} is {reason}")
            if reason is not None:
                found.append(Drift("refused", "error", f"{where_line}: {reason}, not a name of the {_NOUNS[kind]} `{constant}`",
                                   constant, line.file, line.text))
                break
            if line.file.endswith(".ccg"):
                worded.add(constant)
    for entity in named:
        if entity.identifier not in worded:
            found.append(Drift(
                "wordless", "warning",
                f"{entity_file}: no word of the lexicon names the {_NOUNS[entity.kind]} `{entity.identifier}` ({entity.surface!r})",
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
