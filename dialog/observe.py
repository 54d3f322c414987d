"""From parses to observations: what the user's answer tells the dialog track.

Given the question just asked (a :class:`~dialog.manager.Decision`) and the
readings of the answer, the best *applicable* reading becomes one or more
:class:`~dialog.manager.Observation` values, each tied to the dialog-track
action whose answer it is:

* a full request ("bring coffee to nate") gives the task, item and recipient
  observations in a row, each with the wh-question of its slot — the paper's
  "sequence of three observations"; a slot the reading leaves open gets a random
  observation of that slot (the paper: "a random observation ... for the unknown
  part of the request"); a missing task is inferred when the given slots allow
  only one task; the item of a task without items is observed as ``none``;
* an answer to a wh-question ("coffee", "it is for bob") gives that slot's value
  (and any other slot the answer also names);
* yes / no to a confirming question gives ``z+`` / ``z−``; "no, it is for bob"
  gives ``z−`` and then bob for the recipient (a lower-ranked reading that says
  the same as the best one and more refines it); a bare yes/no reading that only
  came about by skipping an unknown word ("it is for nate" as "it is") is not used
  unless the answer says yes or no outright (:data:`ANSWER_WORDS`); a "no" with an
  unknown word ("no, it is for nate") also gives the confirmed slot a random
  observation, as an unknown answer to its wh-question would; a bare value ("bob") to "is this for
  ellen?" gives the implied no (or yes) and the value;
* anything else — no reading, a reading that does not fit the question, a word
  the parser does not know — gives a random observation for the asked slot from
  the caller's seeded :class:`numpy.random.Generator`, and the result says so.

Unknown words are listed in the result and, for the dialog track, change nothing:
like the paper, the robot makes a random observation for the slot it could not
fill. Given the knowledge model, a random observation made for a slot the answer
left open *while it had unknown words* also carries the knowledge track's
unknown-entity observation (``ẑ^I`` / ``ẑ^R``) in
:attr:`~dialog.manager.Observation.plus_observation`; the manager uses it only with
``update_plus_on_unknown`` (off in the paper, on in the chat agent). Gibberish with
no applicable reading to a full request carries no such evidence.

Meanings are read with ``lexicon.reading.read_meaning`` when a parse result is
given; :func:`interpret_meanings` takes meanings directly (anything with ``task``,
``item``, ``recipient``, ``answer`` and ``entity`` attributes).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dialog.manager import Ask, Decision, Observation, Reword
from dialog.model import SLOTS, UNKNOWN, DialogModel, DialogObservation

__all__ = [
    "ANSWER_WORDS",
    "DEFAULT_TYPE_SLOTS",
    "Interpretation",
    "SlotValues",
    "interpret",
    "interpret_meanings",
    "slot_values_of",
]

#: Words that say yes / no outright; a yes/no reading that skipped an unknown word is kept only
#: when the answer has such a word ("no, it is for nate" keeps its no; "it is for nate" is no yes).
ANSWER_WORDS: Mapping[bool, frozenset[str]] = {
    True: frozenset({"yes", "yeah", "yep", "yup", "sure", "correct", "right", "ok", "okay", "exactly"}),
    False: frozenset({"no", "nope", "not", "wrong", "nah"}),
}

#: Which slot a constant of each semantic type fills.
DEFAULT_TYPE_SLOTS: Mapping[str, str] = {"pe": "recipient", "it": "item", "ta": "task", "task": "task"}


@dataclass(frozen=True, slots=True)
class SlotValues:
    """What one reading says: a value per slot (ASP identifiers) and a yes/no answer.

    ``item`` is the empty string for "no item" (a task without one); ``None`` means not said.
    """

    task: str | None = None
    item: str | None = None
    recipient: str | None = None
    answer: bool | None = None

    def slots(self) -> dict[str, str]:
        """``{slot: value}`` of the slots it names."""
        return {s: v for s in SLOTS if (v := getattr(self, s)) is not None}

    @property
    def empty(self) -> bool:
        """True when the reading names no slot and no answer."""
        return self.answer is None and not self.slots()


@dataclass(frozen=True, slots=True)
class Interpretation:
    """The observations made from one answer, and why.

    Attributes:
        observations: in the order to apply them.
        reading: the text of the reading used (``None``: none was applicable).
        values: what that reading said.
        unknown_words: the parser's unknown words.
        random_slots: the slots whose observation was drawn at random.
        note: a one-line explanation for the transcript.
    """

    observations: tuple[Observation, ...]
    reading: str | None
    values: SlotValues | None
    unknown_words: tuple[str, ...]
    random_slots: tuple[str, ...]
    note: str

    @property
    def random(self) -> bool:
        """True if any observation was drawn at random."""
        return bool(self.random_slots)


def _entity_parts(entity: Any) -> tuple[str, str | None] | None:
    if entity is None:
        return None
    name = getattr(entity, "name", None)
    if isinstance(name, str):
        kind = getattr(entity, "type", None)
        return name, (None if kind is None else str(kind))
    if isinstance(entity, tuple) and len(entity) == 2:
        return str(entity[0]), (None if entity[1] is None else str(entity[1]))
    text = str(entity)
    if ":" in text:
        name, _, kind = text.partition(":")
        return name, kind
    return text, None


def slot_values_of(meaning: Any, model: DialogModel, type_slots: Mapping[str, str] = DEFAULT_TYPE_SLOTS) -> SlotValues:
    """Turn a meaning (task, item, recipient, answer, entity) into :class:`SlotValues`.

    A bare entity fills the slot of its type (``pe`` -> recipient, ``it`` -> item), or,
    without a type, the one slot of ``model`` that has that value. An answer of
    ``"yes"``/``True`` or ``"no"``/``False`` becomes the boolean.
    """

    def ident(value: Any) -> str | None:
        if value is None:
            return None
        parts = _entity_parts(value)
        return parts[0] if parts else None

    values = {s: ident(getattr(meaning, s, None)) for s in SLOTS}
    parts = _entity_parts(getattr(meaning, "entity", None))
    if parts is not None:
        name, kind = parts
        slot = type_slots.get(kind) if kind else None
        if slot is None:
            owners = [s for s in SLOTS if name in model.slot_values.get(s, ())]
            slot = owners[0] if len(owners) == 1 else None
        if slot is not None and values.get(slot) is None:
            values[slot] = name
    raw = getattr(meaning, "answer", None)
    answer: bool | None
    if isinstance(raw, bool) or raw is None:
        answer = raw
    else:
        answer = {"yes": True, "no": False}.get(str(raw).lower())
    return SlotValues(values["task"], values["item"], values["recipient"], answer)


def _known(model: DialogModel, slot: str, value: str) -> bool:
    return value != UNKNOWN and value in model.slot_values.get(slot, ())


def _random(model: DialogModel, slot: str, rng: np.random.Generator, plus: int | None = None) -> Observation | None:
    action = model.ask(slot)
    if action is None:
        return None
    values = [v for v in model.slot_values[slot] if v != UNKNOWN]
    value = values[int(rng.integers(len(values)))]
    return Observation(action, model.value_observation(slot, value), random=True, plus_observation=plus)


def _unknown_observation(knowledge: DialogModel | None, slot: str) -> int | None:
    if knowledge is None:
        return None
    return knowledge._observation_index.get(DialogObservation("value", slot, UNKNOWN))


def _tasks_consistent(model: DialogModel, values: SlotValues) -> list[str]:
    tasks = []
    for task in model.slot_values.get("task", ()):
        for r in model.requests:
            if r.task != task:
                continue
            if values.item is not None and values.item != "" and r.item != values.item:
                continue
            if values.item == "" and r.item is not None:
                continue
            if values.recipient is not None and r.recipient != values.recipient:
                continue
            tasks.append(task)
            break
    return tasks


def _task_has_items(model: DialogModel, task: str) -> bool:
    return any(r.task == task and r.item is not None for r in model.requests)


def _slot_observations(
    model: DialogModel,
    values: SlotValues,
    rng: np.random.Generator,
    wanted: Sequence[str],
    unknown_plus: Callable[[str], int | None] = lambda slot: None,
) -> tuple[list[Observation], list[str]]:
    """Observations for every slot ``values`` names (known values), random ones for the ``wanted`` slots it leaves open."""
    out: list[Observation] = []
    random_slots: list[str] = []
    given = dict(values.slots())
    if "task" not in given and "task" in wanted:
        tasks = _tasks_consistent(model, values)
        if len(tasks) == 1 and (values.item is not None or values.recipient is not None):
            given["task"] = tasks[0]
    for slot in SLOTS:
        action = model.ask(slot)
        if action is None:
            continue
        value = given.get(slot)
        if slot == "item" and value is None and given.get("task") and not _task_has_items(model, given["task"]):
            value = ""
        if value == "":
            out.append(Observation(action, model.none))
        elif value is not None and _known(model, slot, value):
            out.append(Observation(action, model.value_observation(slot, value)))
        elif slot in wanted:
            obs = _random(model, slot, rng, unknown_plus(slot))
            if obs is not None:
                out.append(obs)
                random_slots.append(slot)
    return out, random_slots


def _fits(question: Decision, values: SlotValues, model: DialogModel) -> bool:
    known = {s: v for s, v in values.slots().items() if v == "" or _known(model, s, v)}
    if isinstance(question, Reword):
        return bool(known)
    if isinstance(question, Ask) and question.kind == "ask":
        return question.slot in known
    if isinstance(question, Ask) and question.kind == "confirm":
        return values.answer is not None or question.slot in known
    return False


def _refines(more: SlotValues, base: SlotValues) -> bool:
    """True if ``more`` says everything ``base`` says and something else."""
    a, b = more.slots(), base.slots()
    if any(a.get(k) != v for k, v in b.items()):
        return False
    if base.answer is not None and more.answer != base.answer:
        return False
    return len(a) > len(b) or (base.answer is None and more.answer is not None)


def interpret_meanings(
    question: Decision,
    readings: Sequence[tuple[str, SlotValues]],
    model: DialogModel,
    rng: np.random.Generator,
    unknown_words: Sequence[str] = (),
    knowledge: DialogModel | None = None,
) -> Interpretation:
    """The observations for ``question`` from ``readings`` (text, values), best first.

    The first reading that fits the question is used (see the module docstring); with none,
    the asked slot gets a random observation (all three slots for a full request; yes or no
    for a confirming question). With ``knowledge`` (the knowledge-track model) and unknown
    words, random observations of open item / recipient slots carry ``ẑ`` for ``b+``.

    Raises:
        ValueError: if ``question`` is not something a user answers (Ask or Reword).
    """
    if not isinstance(question, (Ask, Reword)):
        raise ValueError(f"no answer is expected to {question!r}")
    unknown = tuple(unknown_words)
    wanted: tuple[str, ...] = SLOTS if isinstance(question, Reword) else (question.slot,)

    def unknown_plus(slot: str) -> int | None:
        return _unknown_observation(knowledge, slot) if unknown else None

    fitting = [(text, values) for text, values in readings if _fits(question, values, model)]
    for index, (text, values) in enumerate(fitting):
        # A lower-ranked reading that says the same and more refines the best one
        # ("no, it is for bob": no:yn, then (and no:yn bob:pe)).
        for text2, values2 in fitting[index + 1 :]:
            if _refines(values2, values):
                text, values = text2, values2
                break
        observations: list[Observation] = []
        random_slots: list[str] = []
        if isinstance(question, Ask) and question.kind == "confirm":
            answer = values.answer
            stated = values.slots().get(question.slot)
            if answer is None and stated is not None:
                answer = stated == question.value
            observations.append(Observation(question.action, model.yes if answer else model.no))
            more, _ = _slot_observations(model, values, rng, wanted=())
            observations += more
            if not answer and unknown and question.slot in ("item", "recipient") and question.slot not in values.slots():
                # "no, it is for nate": the correction names something unknown, which is what an
                # unknown answer to the wh-question would be: a random observation (and ẑ for b+).
                obs = _random(model, question.slot, rng, unknown_plus(question.slot))
                if obs is not None:
                    observations.append(obs)
                    random_slots.append(question.slot)
        else:
            observations, random_slots = _slot_observations(model, values, rng, wanted, unknown_plus)
        note = f"reading {text}"
        if random_slots:
            note += f"; random observation for {', '.join(random_slots)} (not in the reading)"
        if unknown:
            note += f"; unknown words: {' '.join(unknown)}"
        return Interpretation(tuple(observations), text, values, unknown, tuple(random_slots), note)
    # Nothing applicable: a random observation for what was asked.
    observations = []
    random_slots = []
    if isinstance(question, Ask) and question.kind == "confirm":
        z = model.yes if rng.random() < 0.5 else model.no
        observations.append(Observation(question.action, z, random=True))
        random_slots.append(question.slot)
    else:
        for slot in wanted:
            # Gibberish to a full request is no evidence that some entity is unknown.
            plus = unknown_plus(slot) if isinstance(question, Ask) else None
            obs = _random(model, slot, rng, plus)
            if obs is not None:
                observations.append(obs)
                random_slots.append(slot)
    why = "no reading" if not readings else "no reading fits the question"
    note = f"{why}: random observation for {', '.join(random_slots) or 'nothing'}"
    if unknown:
        note += f"; unknown words: {' '.join(unknown)}"
    return Interpretation(tuple(observations), None, None, unknown, tuple(random_slots), note)


def interpret(
    question: Decision,
    result: Any,
    model: DialogModel,
    rng: np.random.Generator,
    *,
    read_meaning: Callable[[Any], Any] | None = None,
    type_slots: Mapping[str, str] = DEFAULT_TYPE_SLOTS,
    knowledge: DialogModel | None = None,
) -> Interpretation:
    """The observations for ``question`` from a ``ccgparse.ParseResult`` (or ``None`` for no parse).

    Each reading's semantics is read with ``read_meaning`` (default
    ``lexicon.reading.read_meaning``); a reading it cannot read counts as not applicable.
    """
    if read_meaning is None:
        from lexicon.reading import read_meaning as _read

        read_meaning = _read
    readings: list[tuple[str, SlotValues]] = []
    unknown: tuple[str, ...] = ()
    if result is not None:
        unknown = tuple(getattr(result, "unknown_words", ()) or ())
        tokens = tuple(getattr(result, "tokens", ()) or ())
        for reading in getattr(result, "readings", ()) or ():
            try:
                meaning = read_meaning(reading.semantics)
            except Exception:  # a reading the domain cannot read is just not applicable
                continue
            if meaning is None:
                continue
            values = slot_values_of(meaning, model, type_slots)
            skipped = {tokens[i] for i in getattr(reading, "skipped", ()) if 0 <= i < len(tokens)}
            if values.answer is not None and not values.slots() and skipped & set(unknown):
                # "it is for nate" must not read as "yes" just because "nate" was skipped.
                if not ANSWER_WORDS[values.answer] & set(tokens):
                    continue
            readings.append((str(reading.semantics), values))
    return interpret_meanings(question, readings, model, rng, unknown, knowledge)
