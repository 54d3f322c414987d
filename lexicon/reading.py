"""Reading a request, a yes/no or a single entity off a logical form, by constant types.

The default domain's meanings are built so that every KB entity is a typed
constant: ``alice:pe`` (a person, so a recipient), ``coffee:it`` (an item),
``kitchen:ro`` (a room), ``yes:yn``/``no:yn`` (an answer), and the task is the
action constant whose result type is a task, ``delivery:<it,<pe,ta>>`` or
``guidance:<th,ta>``. :func:`read_meaning` walks the constants of any term —
a full request, a partial one still waiting for arguments (a lambda), a bare
entity, a conjunction such as ``(and no:yn bob:pe)`` — and fills the slots it
finds; it never raises on a well-formed term.

>>> from ccgparse.logic import parse_term
>>> m = read_meaning(parse_term("(delivery:<it,<pe,ta>> coffee:it alice:pe)"))
>>> (m.task, m.item, m.recipient), str(m)
(('delivery', 'coffee', 'alice'), '<delivery, coffee, alice>')
>>> read_meaning(parse_term("(and no:yn bob:pe)")).answer
'no'
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from ccgparse.logic import (
    Application,
    AtomicType,
    Conjunction,
    Constant,
    FunctionType,
    Lambda,
    Term,
    Type,
    TypeHierarchy,
    Variable,
    constants,
)

__all__ = ["Meaning", "ROLE_TYPES", "read_meaning"]

#: Which field a constant fills, by the type it is a subtype of (checked in this order).
ROLE_TYPES: tuple[tuple[str, str], ...] = (
    ("sp", "speaker"),
    ("pe", "recipient"),
    ("it", "item"),
    ("ro", "room"),
    ("yn", "answer"),
    ("ta", "task"),
)


@dataclass(frozen=True, slots=True)
class Meaning:
    """What a logical form says, in KB identifiers.

    Attributes:
        task: the task (``delivery``, ``guidance``) or ``None``.
        item: the item (``coffee``) or ``None`` (always ``None`` for guidance).
        recipient: the person (``alice``) or ``None``.
        answer: ``"yes"``, ``"no"`` or ``None``.
        entity: the one entity of a short answer (``bob:pe`` for "it is for bob",
            ``coffee:it`` for "a coffee"), as a typed :class:`ccgparse.Constant`, else ``None``.
        room: a room the meaning names (``kitchen`` in "take me to the kitchen"), else ``None``.
        speaker: the meaning names the speaker ("get me a coffee"); the speaker is no KB
            person, so it does not fill ``recipient``.
    """

    task: str | None = None
    item: str | None = None
    recipient: str | None = None
    answer: str | None = None
    entity: Constant | None = None
    room: str | None = None
    speaker: bool = False

    @property
    def empty(self) -> bool:
        """True when the meaning names no task, item, recipient, room, answer or entity."""
        return not (self.task or self.item or self.recipient or self.room or self.answer or self.entity)

    @property
    def is_request(self) -> bool:
        """True when the meaning names a task."""
        return self.task is not None

    def triple(self) -> tuple[str | None, str | None, str | None]:
        """``(task, item, recipient)``."""
        return (self.task, self.item, self.recipient)

    def __str__(self) -> str:
        parts = []
        if self.task or self.item or self.recipient:
            parts.append(f"<{self.task or '-'}, {self.item or '-'}, {self.recipient or '-'}>")
        if self.answer:
            parts.append(self.answer)
        if self.room and not parts:
            parts.append(f"room {self.room}")
        elif self.room:
            parts.append(f"(room {self.room})")
        if self.speaker:
            parts.append("(for the speaker)")
        return " ".join(parts) if parts else "-"


_FALLBACK = TypeHierarchy.from_text(
    "th < e\npe < th\nsp < pe\nro < th\nob < th\nit < ob\nta < e\nyn < e\nad < e\nrf < e\n"
)


@lru_cache(maxsize=1)
def _default_hierarchy() -> TypeHierarchy:
    from grammars import domain_file

    try:
        return TypeHierarchy.from_text(domain_file("types.txt"), path="types.txt")
    except (FileNotFoundError, ValueError):  # pragma: no cover - the shipped file is tested
        return _FALLBACK


def _final_result(t: Type) -> Type:
    while isinstance(t, FunctionType):
        t = t.result
    return t


def _role(c: Constant, h: TypeHierarchy) -> str | None:
    t = c.type
    if isinstance(t, FunctionType):
        # An action constant: a task when its result is a task (delivery:<it,<pe,ta>>).
        result = _final_result(t)
        return "task" if isinstance(result, AtomicType) and h.is_subtype(result, AtomicType("ta")) else None
    for name, role in ROLE_TYPES:
        if h.is_subtype(t, AtomicType(name)):
            return role
    return None


def _strip_lambdas(term: Term) -> Term:
    while isinstance(term, Lambda):
        term = term.body
    return term


def read_meaning(term: Term, hierarchy: TypeHierarchy | None = None) -> Meaning:
    """Read task, item, recipient, answer and entity off ``term`` by the types of its constants.

    Args:
        term: any logical form (normalised or not).
        hierarchy: the type hierarchy that says which types are persons, items ...
            (default: the shipped domain's ``types.txt``), so a learned type such as
            ``drink < it`` still reads as an item.

    Returns:
        the :class:`Meaning`; when a role is filled twice (a coordination) the first
        constant, left to right, wins. Variables (arguments not given yet) fill nothing:
        ``bring`` alone reads as task ``delivery`` with no item and no recipient.

    Raises:
        TypeError: if ``term`` is not a term.
    """
    if not isinstance(term, (Constant, Variable, Lambda, Application, Conjunction)):
        raise TypeError(f"expected a logical term, found {type(term).__name__}")
    h = hierarchy or _default_hierarchy()
    found: dict[str, Constant] = {}
    speaker = False
    entities: list[Constant] = []
    for c in constants(term):
        role = _role(c, h)
        if role is None:
            continue
        if role == "speaker":
            speaker = True
            continue
        found.setdefault(role, c)
        if role in ("recipient", "item", "room"):
            entities.append(c)
    task = found.get("task")
    entity: Constant | None = None
    core = _strip_lambdas(term)
    if task is None:
        if isinstance(core, Constant) and _role(core, h) in ("recipient", "item", "room"):
            entity = core
        elif len(entities) == 1:
            entity = entities[0]
    return Meaning(
        task=task.name if task else None,
        item=found["item"].name if "item" in found else None,
        recipient=found["recipient"].name if "recipient" in found else None,
        answer=found["answer"].name if "answer" in found else None,
        entity=entity,
        room=found["room"].name if "room" in found else None,
        speaker=speaker,
    )
