"""Reading a request, a yes/no or a single entity off a logical form, by constant types.

The default domain's meanings are built so that every KB entity is a typed
constant: ``alice:pe`` (a person, so a recipient), ``coffee:it`` (an item),
``kitchen:ro`` (a room), ``yes:yn``/``no:yn`` (an answer), and the task is the
action constant whose result type is a task, ``delivery:<it,<de,ta>>`` or
``guidance:<th,ta>``. :func:`read_meaning` walks the constants of any term —
a full request, a partial one still waiting for arguments (a lambda), a bare
entity, a conjunction such as ``(and no:yn bob:pe)`` — and fills the slots it
finds; it never raises on a well-formed term. A self-correction inside the
request, ``(instead:<ta,<th,ta>> REQUEST THING)`` ("bring coffee to bob, i mean
alice"), replaces the value of THING's kind; ``(instead:<ta,<ta,ta>> REQUEST
AGAIN)`` ("go to the lab, no wait, go to the kitchen") replaces the request.

>>> from ccgparse.logic import parse_term
>>> m = read_meaning(parse_term("(delivery:<it,<de,ta>> coffee:it alice:pe)"))
>>> (m.task, m.item, m.recipient), str(m)
(('delivery', 'coffee', 'alice'), '<delivery, coffee, alice>')
>>> read_meaning(parse_term("(and no:yn bob:pe)")).answer
'no'
>>> str(read_meaning(parse_term("(instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it bob:pe) alice:pe)")))
'<delivery, coffee, alice>'
"""

from __future__ import annotations

from dataclasses import dataclass, replace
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

__all__ = ["ANAPHOR_TYPES", "CORRECTION", "Meaning", "OPEN_TYPES", "ROLE_TYPES", "read_meaning"]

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
        # An action constant: a task when its result is a task (delivery:<it,<de,ta>>).
        # A constant that takes a task is no task itself (mention:<ta,<th,ta>> wraps one).
        result = _final_result(t)
        ta = AtomicType("ta")
        if any(h.is_subtype(p, ta) for p in _param_types(t)):
            return None
        return "task" if isinstance(result, AtomicType) and h.is_subtype(result, ta) else None
    for name, role in ROLE_TYPES:
        if h.is_subtype(t, AtomicType(name)):
            return role
    return None


def _strip_lambdas(term: Term) -> Term:
    while isinstance(term, Lambda):
        term = term.body
    return term


#: Types whose constants stand for something the utterance names elsewhere (``her``, ``it``),
#: with the role of what they stand for.
ANAPHOR_TYPES: tuple[tuple[str, str], ...] = (("ap", "recipient"), ("ai", "item"))
#: Types whose constants leave a slot open (``someone``, ``something``, a destination not
#: said, a place that is no KB room): they fill nothing.
OPEN_TYPES: tuple[str, ...] = ("up", "ui", "ud", "lo")


def _is(t: Type, name: str, h: TypeHierarchy) -> bool:
    return h.is_subtype(t, AtomicType(name))


def _special(c: Constant, h: TypeHierarchy) -> str | None:
    """``"anaphor-<role>"`` or ``"open"`` for the placeholders of the domain, else ``None``."""
    if isinstance(c.type, FunctionType):
        return None
    for name, role in ANAPHOR_TYPES:
        if _is(c.type, name, h):
            return "anaphor-" + role
    if any(_is(c.type, name, h) for name in OPEN_TYPES):
        return "open"
    return None


#: The name of the self-correction constant: ``(instead:<ta,<th,ta>> REQUEST THING)`` says THING
#: replaces the value of its kind in REQUEST ("bring coffee to bob, i mean alice");
#: ``(instead:<ta,<ta,ta>> REQUEST AGAIN)`` says the request AGAIN replaces REQUEST.
CORRECTION = "instead"
#: The name of the introduction constant: ``(speaker_is:<ta,<pe,ta>> REQUEST PERSON)`` says the
#: speaker is PERSON ("i'm alice, bring me a coffee"), so a request for the speaker is for PERSON;
#: a request for someone else keeps its destination ("i'm alice, bring bob a coke").
INTRODUCTION = "speaker_is"


def _correction(t: Term, h: TypeHierarchy) -> tuple[Term, Term, bool] | None:
    """``(request, replacement, replacement_is_a_request)`` when ``t`` applies the correction
    constant to its two arguments, else ``None``."""
    if not (isinstance(t, Application) and isinstance(t.function, Constant) and t.function.name == CORRECTION):
        return None
    params = _param_types(t.function.type)
    if len(t.args) != 2 or len(params) != 2:
        return None
    return t.args[0], t.args[1], _is(params[1], "ta", h)


def _introduction(t: Term) -> tuple[Term, Term] | None:
    """``(request, person)`` when ``t`` applies the introduction constant to its two arguments."""
    if not (isinstance(t, Application) and isinstance(t.function, Constant) and t.function.name == INTRODUCTION):
        return None
    return (t.args[0], t.args[1]) if len(t.args) == 2 else None


def _read_task(term: Term, found: dict[str, Constant], h: TypeHierarchy) -> Meaning | None:
    """The request ``term`` states, its self-corrections applied, or ``None`` without a task.

    The request is the first (outermost, then left to right) application of a task
    constant, or the bare task constant itself; a correction met on the way applies to the
    request in its first argument, the inner one first, so the last said wins."""
    stack = [term]
    while stack:
        t = stack.pop()
        said_by = _introduction(_strip_lambdas(t))
        if said_by is not None:
            request, person = said_by
            meaning = _read_task(request, found, h)
            head = _head(_strip_lambdas(person))
            if meaning is None:
                continue
            if meaning.speaker and head is not None and _role(head, h) == "recipient" and _special(head, h) is None:
                return replace(meaning, recipient=head.name, speaker=False)
            return meaning
        fix = _correction(_strip_lambdas(t), h)
        if fix is not None:
            request, replacement, again = fix
            meaning = _read_task(request, found, h)
            if again:
                # the request said again: its own values, with "it" / "her" still standing for
                # what the whole utterance names
                said: dict[str, Constant] = {}
                for c in constants(replacement):
                    role = _role(c, h)
                    if role is not None and _special(c, h) is None:
                        said.setdefault(role, c)
                for role in ("item", "recipient"):
                    if role in found:
                        said.setdefault(role, found[role])
                return _read_task(replacement, said, h) or meaning
            if meaning is None:
                continue  # a correction of no request ("i mean alice" alone) corrects nothing
            return _replaced(meaning, replacement, found, h)
        if isinstance(t, Lambda):
            stack.append(t.body)
        elif isinstance(t, Application):
            f = t.function
            if isinstance(f, Constant) and _role(f, h) == "task":
                return _read_request((f, t.args), found, h)
            stack.extend(reversed((t.function, *t.args)))
        elif isinstance(t, Conjunction):
            stack.extend(reversed(t.args))
        elif isinstance(t, Constant) and _role(t, h) == "task":
            return _read_request((t, ()), found, h)
    return None


def _replaced(meaning: Meaning, replacement: Term, found: dict[str, Constant], h: TypeHierarchy) -> Meaning:
    """``meaning`` with the value of ``replacement``'s kind replaced by it: an item the item, a
    person or a room the destination (a room also the room), the speaker the destination."""
    head = _head(_strip_lambdas(replacement))
    if head is None:
        return meaning
    special = _special(head, h)
    if special is not None and special.startswith("anaphor-"):
        head = found.get(special.removeprefix("anaphor-"))
        if head is None:
            return meaning
    elif special is not None:
        return meaning  # "i mean someone" says nothing new
    role = _role(head, h)
    # the room the request named goes with the destination it replaces
    room = None if meaning.room is not None and meaning.room == meaning.recipient else meaning.room
    if role == "item":
        return replace(meaning, item=head.name)
    if role == "speaker":
        return replace(meaning, recipient=None, room=room, speaker=True)
    if role == "recipient":
        return replace(meaning, recipient=head.name, room=room, speaker=False)
    if role == "room":
        return replace(meaning, recipient=head.name, room=head.name, speaker=False)
    return meaning


def _head(term: Term) -> Constant | None:
    """The entity a noun phrase's meaning is about: the constant itself, or, for a modifier
    applied to it (a function constant whose result has the type of its first argument,
    ``(from:<it,<ro,it>> coffee:it kitchen:ro)``), the head of that first argument."""
    while True:
        if isinstance(term, Constant):
            return None if isinstance(term.type, FunctionType) else term
        if isinstance(term, Application) and isinstance(term.function, Constant) and term.args:
            ftype = term.function.type
            if isinstance(ftype, FunctionType) and _final_result(ftype) == ftype.arg:
                term = term.args[0]
                continue
        return None


def _param_types(t: Type) -> list[Type]:
    out = []
    while isinstance(t, FunctionType):
        out.append(t.arg)
        t = t.result
    return out


def read_meaning(term: Term, hierarchy: TypeHierarchy | None = None) -> Meaning:
    """Read task, item, recipient, answer and entity off ``term`` by the types of its constants.

    A request is read off its task's arguments: an argument of an item type is the
    item, any other the destination (``recipient``: a person or a room; ``room`` too
    when it is a room; ``speaker`` when it is ``me:sp``). An argument that stands for
    something named elsewhere (``her``: ``that_person:ap``, ``it``: ``that_item:ai``) is
    what the rest of the utterance names of that kind, e.g. ``alice`` in
    ``(mention:<ta,<th,ta>> (delivery:<it,<th,ta>> sandwich:it that_person:ap) alice:pe)``
    ("alice is hungry, bring her a sandwich"); with nothing to stand for, it fills
    nothing. Placeholders that leave a slot open (``someone``, ``something``, a
    destination not said, ``the table``) fill nothing either.

    Args:
        term: any logical form (normalised or not).
        hierarchy: the type hierarchy that says which types are persons, items ...
            (default: the shipped domain's ``types.txt``), so a learned type such as
            ``drink < it`` still reads as an item.

    A self-correction (:data:`CORRECTION`) replaces the value of its kind, the last said
    winning: ``(instead:<ta,<th,ta>> (delivery:<it,<de,ta>> coffee:it alice:pe) coke:it)``
    ("bring alice a coffee, no wait, a coke") reads as coke for alice.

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
        if _special(c, h) is not None:
            continue
        role = _role(c, h)
        if role is None:
            continue
        if role == "speaker":
            speaker = True
            continue
        found.setdefault(role, c)
        if role in ("recipient", "item", "room"):
            entities.append(c)
    request = _read_task(term, found, h)
    if request is not None:
        return request
    entity: Constant | None = None
    head = _head(_strip_lambdas(term))
    if head is not None and _role(head, h) in ("recipient", "item", "room") and _special(head, h) is None:
        # an answer that names one thing, however described: "alice's coffee" is the coffee
        entity = head
        found = {k: v for k, v in found.items() if k not in ("recipient", "item", "room")}
        found[_role(head, h) or ""] = head
    elif len(entities) == 1:
        entity = entities[0]
    if "recipient" not in found and "room" in found:
        found["recipient"] = found["room"]  # a room answers "where to?" as a person does
    return Meaning(
        task=None,
        item=found["item"].name if "item" in found else None,
        recipient=found["recipient"].name if "recipient" in found else None,
        answer=found["answer"].name if "answer" in found else None,
        entity=entity,
        room=found["room"].name if "room" in found else None,
        speaker=speaker,
    )


def _read_request(call: tuple[Constant, tuple[Term, ...]], found: dict[str, Constant], h: TypeHierarchy) -> Meaning:
    task, args = call
    item: str | None = None
    destination: str | None = None
    room: str | None = None
    speaker = False
    for ptype, arg in zip(_param_types(task.type), args):
        head = _head(arg)
        if head is None:
            continue
        special = _special(head, h)
        if special is not None and special.startswith("anaphor-"):
            # "her", "it": what the rest of the utterance names of that kind, if anything
            head = found.get(special.removeprefix("anaphor-"))
            if head is None:
                continue
        elif special is not None:
            continue
        role = _role(head, h)
        if _is(ptype, "it", h) or role == "item":
            if role == "item" and item is None:
                item = head.name
        elif role == "speaker":
            speaker = True
        elif role in ("recipient", "room") and destination is None:
            destination = head.name
            if role == "room":
                room = head.name
    if room is None and "room" in found:
        room = found["room"].name
    if item is None and "item" in found and not any(_is(t, "it", h) for t in _param_types(task.type)):
        # A task without an item that the utterance mentions an item with ("take a coffee to my friend",
        # read as a navigation): the item is said all the same, and says the task may be another one.
        item = found["item"].name
    return Meaning(
        task=task.name,
        item=item,
        recipient=destination,
        answer=found["answer"].name if "answer" in found else None,
        entity=None,
        room=room,
        speaker=speaker,
    )
