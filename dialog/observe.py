"""From parses to observations: what the user's answer tells the dialog track.

Given the question just asked (a :class:`~dialog.manager.Decision`) and the
readings of the answer, the best *applicable* reading becomes one or more
:class:`~dialog.manager.Observation` values, each tied to the dialog-track
action whose answer it is.

What a reading says is observed; what it leaves open is not:

* a full request ("bring coffee to nate") gives the task, item and recipient
  observations in a row, each with the wh-question of its slot — the paper's
  "sequence of three observations". A slot the reading leaves open gets **no**
  dialog-track observation (the robot asks for it next, instead of believing a
  random name); a missing task is inferred when the given slots allow only one
  task; the item of a task without items is observed as ``none``;
* an answer to a wh-question ("coffee", "it is for bob") gives that slot's value;
  an answer that names another slot's known value ("bob" to "What item should I
  bring?") is an observation for *that* slot, and the asked slot gets none;
* yes / no to a confirming question gives ``z+`` / ``z−``; "no, it is for bob"
  gives ``z−`` and then bob for the recipient (a lower-ranked reading that says the
  same as the best one and more refines it); a bare value ("bob") to "is this for
  ellen?" gives the implied no (or yes) and the value; a value of another slot
  ("bob" to "Do you want coffee?") is observed for that slot, with no yes or no;
* yes / no to a wh-question ("Who should I bring the item to?" — "yes") confirms
  or denies the current top value of the asked slot: it is the answer ``z+`` / ``z−``
  to the confirming question of that value (``confirm-recipient-alice`` when alice
  tops the recipient marginal of ``b``), so the caller passes ``top_values``
  (:meth:`~dialog.manager.DialogManager.top_values`); with no single top value
  (a tie, or no ``top_values``) the answer does not fit the question;
* a reading for the speaker ("get me a coffee": ``Meaning.speaker``) with no
  recipient is a request for the person talking: with ``speaker`` (the session's
  known speaker) it observes that person as the recipient; without one the
  recipient is left open and :attr:`Interpretation.needs_speaker` says the robot
  should ask who is talking — it never invents a recipient;
* a reading that skipped an unknown word while it still waits for a person or an
  item ("it is for nate" read as ``(lambda $0:pe $0)``; :attr:`SlotValues.wants`)
  names an unknown value of that slot: ``ẑ`` of that slot for ``b+`` (below), no
  random value for the asked slot, and to a confirming question of that slot the
  implied no;
* words that carry no information ("i don't know", "no idea", "whatever":
  :data:`NO_INFORMATION`) give no observation at all (:func:`utterance_act`
  recognises them, and "help" / "bye", by their tokens before any parsing);
* only input with no applicable reading — no reading, or none that fits the
  question (a yes to "How can I help you?", a name the model does not know) —
  gets the paper's random observation for the asked slot, drawn from the caller's
  seeded :class:`numpy.random.Generator`; the result says so (``random_slots``).

**Unknown words and the knowledge track.** Algorithm 1 needs unknown-entity
evidence in ``b+`` to decide that the KB lacks an entity; it does not need the
dialog track to believe a random known name (the paper's random observation only
stirs ``b`` so the dialog moves on). So a slot the reading leaves open while the
input had unknown words ("bring coffee to nate": recipient open, "nate" unknown)
gets an observation of weight 0 for ``b`` — ``b`` is unchanged — carrying the
knowledge track's unknown-entity observation ``ẑ^I`` / ``ẑ^R`` in
:attr:`~dialog.manager.Observation.plus_observation` (given the knowledge
model); the manager applies it to ``b+`` with ``update_plus_on_unknown`` (on in
the chat agent, off in the paper). The same holds for "no, it is for nate" to a
confirming question (``z−``, then ``ẑ^R``), and the random observation made for an
unparseable answer to a wh-question with unknown words carries ``ẑ`` as before.
Gibberish with no applicable reading to a full request carries no such evidence.
The recipient of a speaker reading gets no ``ẑ``: the speaker is a person, not an
unknown word.

**Weaker evidence.** A reading that reads a typed word through a typo correction
(``Reading.corrections``: "coffe" as coffee) or that leaves out a word the lexicon
knows and that names an entity (``Reading.skipped``: "give alice a coffee" read as
coffee, "alice" skipped) is weaker evidence for the slots it names: those
observations get weight :data:`WEAK_WEIGHT` (the manager tempers the likelihood,
``b'(s) ∝ b(s)·O(s, z)^w``, and confirms such a value before reporting it). A
correction weakens the slots of the words it was read as (from the derivation's
leaves; all the reading's slots when the derivation is not at hand). Skipping an
unknown word or a word that names no entity ("to", "please") does not weaken a
reading: the unknown word is reported on its own.

Meanings are read with ``lexicon.reading.read_meaning`` when a parse result is
given; :func:`interpret_meanings` takes :class:`SlotValues` directly.
"""

from __future__ import annotations

import dataclasses
import functools
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from ccgparse import tokenize
from ccgparse.logic import AtomicType, Lambda, TypeHierarchy
from dialog.manager import Ask, Decision, Observation, Reword
from dialog.model import SLOTS, UNKNOWN, DialogModel, DialogObservation
from kb.names import is_refused_name, stands_for_nothing
from lexicon.learn import DETERMINERS, NEGATIONS

__all__ = [
    "ANSWER_WORDS",
    "DECLINE_OPENINGS",
    "DEFAULT_TYPE_SLOTS",
    "DONT_KNOW_OPENINGS",
    "FRAME_WORDS",
    "GREETINGS",
    "HELP",
    "Interpretation",
    "NO_INFORMATION",
    "QUESTION_OPENINGS",
    "QUIT",
    "SlotValues",
    "UtteranceAct",
    "VERY_COMMON_ZIPF",
    "WEAK_WEIGHT",
    "could_be_name",
    "interpret",
    "interpret_meanings",
    "name_problem",
    "opens_with_decline",
    "opens_with_dont_know",
    "opens_with_question",
    "slot_values_of",
    "utterance_act",
]

#: Words that say yes / no outright; a yes/no reading that skipped an unknown word is kept only
#: when the answer has such a word ("no, it is for nate" keeps its no; "it is for nate" is no yes).
ANSWER_WORDS: Mapping[bool, frozenset[str]] = {
    True: frozenset({"yes", "yeah", "yep", "yup", "sure", "correct", "right", "ok", "okay", "exactly"}),
    False: frozenset({"no", "nope", "not", "wrong", "nah"}),
}

#: Which slot a constant of each semantic type fills.
DEFAULT_TYPE_SLOTS: Mapping[str, str] = {"pe": "recipient", "it": "item", "ta": "task", "task": "task"}

#: Negations (the learner's one list, less the answer words "no", "nope", "nah"): a reading that
#: leaves one out says its values only as weaker evidence ("do not bring coffee to bob" is no plain
#: request for coffee), while "no, bring a coke" is an answer and a correction.
_NEGATIONS = NEGATIONS - {"no", "nope", "nah"}
#: The evidence weight of a value read through a typo correction or from a partial reading.
WEAK_WEIGHT = 0.5


def _phrases(*texts: str) -> frozenset[tuple[str, ...]]:
    # Tokenised with the parser's own tokenizer, so "I don't know." matches however it is typed.
    return frozenset(tokenize(t) for t in texts)


#: Whole answers that carry no information about the request: no observation, no belief update.
NO_INFORMATION: frozenset[tuple[str, ...]] = _phrases(
    "i don't know", "i do not know", "i dont know", "don't know", "dont know", "i really don't know",
    "dunno", "i dunno", "idk", "not sure", "i'm not sure", "i am not sure", "no idea", "i have no idea",
    "no clue", "i have no clue", "whatever", "anything", "anything is fine", "any", "doesn't matter",
    "it doesn't matter", "does not matter", "it does not matter", "doesnt matter", "no preference",
    "i don't care", "don't care", "i do not care", "up to you", "you choose", "you decide",
    "i forgot", "i don't remember", "i can't remember", "can't remember", "no matter",
    # the person cannot name who or what they mean ("the new intern": "i don't know his name")
    "i don't know his name", "i don't know her name", "i don't know their name", "i don't know the name",
    "i don't know its name", "don't know his name", "don't know her name", "i forgot his name",
    "i forgot her name", "i forgot the name", "i don't remember his name", "i don't remember her name",
    "no idea what his name is", "no idea what her name is", "no idea what it is called", "i don't know what it is called",
    "i don't know what it's called", "i don't know who", "no idea who", "who knows", "god knows",
    "nobody knows", "no one knows",
)

#: How an answer that does not know (a name, its spelling) starts: "i don't know how to spell it",
#: "not sure how you write that" (:func:`opens_with_dont_know`).
DONT_KNOW_OPENINGS: frozenset[tuple[str, ...]] = _phrases(
    "i don't know", "i do not know", "i dont know", "don't know", "dont know", "i really don't know",
    "dunno", "i dunno", "idk", "not sure", "i'm not sure", "im not sure", "i am not sure", "no idea",
    "i have no idea", "no clue", "i have no clue", "i forgot", "i don't remember", "i can't remember",
    "can't remember", "i can't spell", "i cannot spell", "i cant spell",
)


#: How an answer that will not give a name starts: "not telling", "i'd rather not say", "none of
#: your business" (:func:`opens_with_decline`). The person knows the name and keeps it: the robot
#: goes on without it at once instead of asking again.
DECLINE_OPENINGS: frozenset[tuple[str, ...]] = _phrases(
    "not telling", "not saying", "i'm not telling", "im not telling", "i am not telling", "i won't tell",
    "i wont tell", "i will not tell", "i won't say", "i wont say", "i will not say", "i'm not saying",
    "i am not saying", "i'd rather not", "id rather not", "i would rather not", "rather not",
    "i prefer not", "i'd prefer not", "i would prefer not", "prefer not", "none of your business",
    "not your business", "mind your own business", "that's private", "that is private", "it's private",
    "it is private", "private", "that's a secret", "it's a secret", "it is a secret", "secret",
    "no comment", "i can't tell you", "i cannot tell you", "i can't say", "i cannot say", "can't say",
    "i'm not allowed to say", "i am not allowed to say", "i don't want to say", "i do not want to say",
    "i don't want to tell you", "i do not want to tell you",
)

#: The words that open a question ("why do you want to know", "who is asking?"): an answer that
#: asks back is no name (:func:`opens_with_question`).
QUESTION_OPENINGS: frozenset[str] = frozenset({"why", "who", "whom", "whose", "what", "which", "how", "when", "where", "wtf"})


def _after_frame_words(tokens: Sequence[str]) -> list[str]:
    words = list(tokens)
    while words and words[0] in FRAME_WORDS:
        words.pop(0)
    return words


def opens_with_decline(tokens: Sequence[str]) -> bool:
    """The answer starts by refusing to give the name (:data:`DECLINE_OPENINGS`), after words such
    as "sorry" or "um".

    >>> from ccgparse import tokenize
    >>> opens_with_decline(tokenize("Sorry, I'd rather not say.")), opens_with_decline(tokenize("nate"))
    (True, False)
    """
    words = _after_frame_words(tokens)
    return any(tuple(words[: len(p)]) == p for p in DECLINE_OPENINGS)


def opens_with_question(tokens: Sequence[str]) -> bool:
    """The answer asks back: it starts with a question word (:data:`QUESTION_OPENINGS`), after words
    such as "um" ("why do you want to know", "who's asking?", "what?"). "Nate?" is no question.

    >>> from ccgparse import tokenize
    >>> opens_with_question(tokenize("um, why do you want to know?")), opens_with_question(tokenize("nate?"))
    (True, False)
    """
    words = _after_frame_words(tokens)
    return bool(words) and words[0] in QUESTION_OPENINGS


def opens_with_dont_know(tokens: Sequence[str]) -> bool:
    """The answer starts by saying the person does not know (:data:`DONT_KNOW_OPENINGS`), after
    words such as "sorry" or "um".

    >>> from ccgparse import tokenize
    >>> opens_with_dont_know(tokenize("sorry, i don't know how to spell it")), opens_with_dont_know(tokenize("Takeshi"))
    (True, False)
    """
    words = list(tokens)
    while words and words[0] in FRAME_WORDS:
        words.pop(0)
    return any(tuple(words[: len(p)]) == p for p in DONT_KNOW_OPENINGS)


#: Whole answers that ask what the robot can do.
HELP: frozenset[tuple[str, ...]] = _phrases(
    "help", "help me", "what can you do", "what do you do", "what can i say", "what can i ask",
    "what do you know", "how does this work", "what are my options", "options",
)

#: Whole answers that end the dialog.
QUIT: frozenset[tuple[str, ...]] = _phrases(
    "quit", "bye", "bye bye", "goodbye", "good bye", "cancel", "stop", "never mind", "nevermind",
    "exit", "forget it", "that's all", "see you", "abort",
)

#: Whole answers that greet.
GREETINGS: frozenset[tuple[str, ...]] = _phrases(
    "hi", "hello", "hey", "hi there", "hello there", "hey there", "good morning", "good afternoon",
    "good evening", "greetings", "howdy", "hiya", "yo",
)

#: Words around a phrase that do not change it ("sorry, i don't know", "help please", "ok bye").
FRAME_WORDS: frozenset[str] = frozenset(tokenize("um uh erm hmm well oh sorry ok okay so please then thanks thank you"))

UtteranceAct = Literal["no_information", "help", "quit", "greeting"]


def utterance_act(text: str) -> UtteranceAct | None:
    """What a whole line does when it is not a request or an answer: ``"no_information"``
    (:data:`NO_INFORMATION`), ``"help"`` (:data:`HELP`, or only question marks), ``"quit"``
    (:data:`QUIT`), ``"greeting"`` (:data:`GREETINGS`), else ``None``.

    The line's tokens (:func:`ccgparse.tokenize`) must be one of the phrases, possibly framed
    by words such as "sorry", "please", "ok" that do not change it.

    >>> utterance_act("I don't know."), utterance_act("help please"), utterance_act("?"), utterance_act("Never mind!")
    ('no_information', 'help', 'help', 'quit')
    >>> utterance_act("bring coffee to alice") is None, utterance_act("ok") is None
    (True, True)
    """
    text = text if isinstance(text, str) else ""
    stripped = text.strip()
    if stripped and set(stripped) <= {"?", " "}:
        return "help"
    tokens = tokenize(text)
    candidates = [tokens]
    lo, hi = 0, len(tokens)
    while lo < hi and tokens[lo] in FRAME_WORDS:
        lo += 1
    while hi > lo and tokens[hi - 1] in FRAME_WORDS:
        hi -= 1
    if lo < hi and (lo, hi) != (0, len(tokens)):
        candidates.append(tokens[lo:hi])
    for words in candidates:
        if words in NO_INFORMATION:
            return "no_information"
        if words in HELP:
            return "help"
        if words in QUIT:
            return "quit"
        if words in GREETINGS:
            return "greeting"
    return None


def name_problem(words: Sequence[str], vocabulary: frozenset[str] | None = None) -> str | None:
    """Why ``words`` (parser tokens) cannot be learned as a new name, or ``None`` if they can.

    Refused: "i don't know" and the like, "help", a farewell, a greeting (:func:`utterance_act`),
    what the one list of never-names refuses (:func:`kb.names.is_refused_name`: a yes or no, a
    filler, a lone letter, "somethin"), and, with the grammar's ``vocabulary``, only words the
    grammar already has ("to", "the", "bring"). Known entities are the caller's to find first
    (their words are in the vocabulary too).

    >>> name_problem(("priya",)), name_problem(("yes",))
    (None, "'yes' is a yes or no, not a name")
    >>> name_problem(("flat",), frozenset({"flat"}))
    "'flat' is a word I use in requests, not a name"
    """
    words = tuple(words)
    if not words:
        return "there is no name in it"
    phrase = " ".join(words)
    act = utterance_act(phrase)
    if act == "no_information":
        return "you do not know the name"
    if act == "greeting":
        return f"'{phrase}' is a greeting, not a name"
    if act is not None:
        return f"'{phrase}' is something people say to a robot, not a name"
    # the one list of words that are never names (a yes or no, a filler, "d" of "i'd", "somethin")
    refused = is_refused_name(phrase)
    if refused is not None:
        return refused
    if vocabulary is not None and all(w in vocabulary for w in words):
        return f"'{phrase}' {'is a word' if len(words) == 1 else 'are words'} I use in requests, not a name"
    return None


@dataclass(frozen=True, slots=True)
class SlotValues:
    """What one reading says: a value per slot (ASP identifiers) and a yes/no answer.

    ``item`` is the empty string for "no item" (a task without one); ``None`` means not said.
    ``speaker`` says the reading is for the person talking ("get me a coffee"). ``weak`` names
    the slots (and ``"answer"``) the reading says only as weaker evidence (a typo correction, a
    skipped word that names an entity). ``wants`` names the slots the reading still waits for as
    arguments where it skipped an unknown word ("it is for nate" as ``(lambda $0:pe $0)``): the
    unknown word is most likely that slot's value.
    """

    task: str | None = None
    item: str | None = None
    recipient: str | None = None
    answer: bool | None = None
    speaker: bool = False
    weak: frozenset[str] = frozenset()
    wants: frozenset[str] = frozenset()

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
        needs_speaker: the reading is for the speaker, and no speaker is known: ask who is talking.
        weak_slots: the slots observed as weaker evidence (weight below 1).
        no_information: the answer says nothing about the request ("i don't know").
    """

    observations: tuple[Observation, ...]
    reading: str | None
    values: SlotValues | None
    unknown_words: tuple[str, ...]
    random_slots: tuple[str, ...]
    note: str
    needs_speaker: bool = False
    weak_slots: tuple[str, ...] = ()
    no_information: bool = False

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
    """Turn a meaning (task, item, recipient, answer, entity, room, speaker) into :class:`SlotValues`.

    A bare entity fills the slot of its type (``pe`` -> recipient, ``it`` -> item), or,
    without a type, the one slot of ``model`` that has that value. A room fills the recipient
    slot when the model has it as a recipient value (a delivery to a room). An answer of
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
    room = ident(getattr(meaning, "room", None))
    if room is not None and values.get("recipient") is None and room in model.slot_values.get("recipient", ()):
        values["recipient"] = room
    raw = getattr(meaning, "answer", None)
    answer: bool | None
    if isinstance(raw, bool) or raw is None:
        answer = raw
    else:
        answer = {"yes": True, "no": False}.get(str(raw).lower())
    speaker = bool(getattr(meaning, "speaker", False))
    return SlotValues(values["task"], values["item"], values["recipient"], answer, speaker)


def _known(model: DialogModel, slot: str, value: str) -> bool:
    return value != UNKNOWN and value in model.slot_values.get(slot, ())


def _known_slots(model: DialogModel, values: SlotValues) -> dict[str, str]:
    return {s: v for s, v in values.slots().items() if v == "" or _known(model, s, v)}


def _random(model: DialogModel, slot: str, rng: np.random.Generator, plus: int | None = None) -> Observation | None:
    action = model.ask(slot)
    if action is None:
        return None
    values = [v for v in model.slot_values[slot] if v != UNKNOWN]
    value = values[int(rng.integers(len(values)))]
    return Observation(action, model.value_observation(slot, value), random=True, plus_observation=plus)


def _plus_only(model: DialogModel, slot: str, plus: int | None) -> Observation | None:
    """Knowledge-track evidence ``plus`` for ``slot`` that leaves ``b`` as it is (weight 0)."""
    action = model.ask(slot)
    if action is None or plus is None:
        return None
    return Observation(action, model.none, plus_observation=plus, weight=0.0)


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
    wanted: Sequence[str],
    open_plus: Callable[[str], int | None],
    weak_weight: float,
    full_weight: float = 1.0,
) -> list[Observation]:
    """Observations for every slot ``values`` names (known values); a ``wanted`` slot it leaves
    open gets only ``open_plus(slot)`` for ``b+`` (weight 0), if that is not ``None``."""
    out: list[Observation] = []
    given = dict(values.slots())
    weak = set(values.weak)
    if "task" not in given and "task" in wanted:
        tasks = _tasks_consistent(model, values)
        if len(tasks) == 1 and (values.item is not None or values.recipient is not None):
            given["task"] = tasks[0]
            if weak & {"item", "recipient"}:
                weak.add("task")  # inferred from weaker evidence, so no stronger than it
    for slot in SLOTS:
        action = model.ask(slot)
        if action is None:
            continue
        value = given.get(slot)
        weight = weak_weight if slot in weak else full_weight
        if slot == "item" and value is None and given.get("task") and not _task_has_items(model, given["task"]):
            value = ""
        if value == "":
            out.append(Observation(action, model.none, weight=weight))
        elif value is not None and _known(model, slot, value):
            out.append(Observation(action, model.value_observation(slot, value), weight=weight))
        elif value is None and slot in wanted:
            obs = _plus_only(model, slot, open_plus(slot))
            if obs is not None:
                out.append(obs)
    return out


def _fits(question: Decision, values: SlotValues, model: DialogModel, top_values: Mapping[str, str]) -> bool:
    """Whether a reading is an answer to ``question`` at all (see the module docstring)."""
    known = _known_slots(model, values)
    if values.wants:
        return True  # it names an entity the robot does not know, for a slot it can tell
    if isinstance(question, Reword):
        return bool(known)
    if isinstance(question, Ask) and question.kind == "ask":
        if known:
            return True
        if values.speaker and question.slot == "recipient":
            return True
        return values.answer is not None and question.slot in top_values
    if isinstance(question, Ask) and question.kind == "confirm":
        return values.answer is not None or bool(known)
    return False


def _refines(more: SlotValues, base: SlotValues) -> bool:
    """True if ``more`` says everything ``base`` says and something else."""
    a, b = more.slots(), base.slots()
    if any(a.get(k) != v for k, v in b.items()):
        return False
    if base.answer is not None and more.answer != base.answer:
        return False
    return len(a) > len(b) or (base.answer is None and more.answer is not None)


def _for_speaker(values: SlotValues, model: DialogModel, speaker: str | None) -> SlotValues:
    """A speaker reading with no recipient names the session's speaker, when one is known."""
    if values.speaker and values.recipient is None and speaker is not None and _known(model, "recipient", speaker):
        return dataclasses.replace(values, recipient=speaker)
    return values


def interpret_meanings(
    question: Decision,
    readings: Sequence[tuple[str, SlotValues]],
    model: DialogModel,
    rng: np.random.Generator,
    unknown_words: Sequence[str] = (),
    knowledge: DialogModel | None = None,
    *,
    top_values: Mapping[str, str] | None = None,
    speaker: str | None = None,
    weak_weight: float = WEAK_WEIGHT,
    full_weight: float = 1.0,
) -> Interpretation:
    """The observations for ``question`` from ``readings`` (text, values), best first.

    The first reading that fits the question is used (see the module docstring); with none,
    the asked slot gets a random observation (all three slots for a full request; yes or no
    for a confirming question).

    Args:
        question: the decision the user answers (an :class:`Ask` or a :class:`Reword`).
        readings: ``(text, values)`` of each reading, best first.
        model: the dialog-track model.
        rng: draws the random observations.
        unknown_words: the parser's unknown words.
        knowledge: the knowledge-track model; with it and unknown words, a slot left open
            carries ``ẑ`` for ``b+``.
        top_values: ``{slot: most likely value}`` under the current belief (a slot with a tied
            top left out), for a yes or no to a wh-question.
        speaker: the identifier of the person talking, if known, for speaker readings.
        weak_weight: the weight of weaker evidence (corrections, partial readings).
        full_weight: the weight of the rest (1: the model's own observation accuracy; above 1:
            typed words trusted more than the model's noise, a tempered update b'(s) ∝
            b(s)·O(s,a,z)^w). Random observations always have weight 1.

    Raises:
        ValueError: if ``question`` is not something a user answers (Ask or Reword).
    """
    if not isinstance(question, (Ask, Reword)):
        raise ValueError(f"no answer is expected to {question!r}")
    unknown = tuple(unknown_words)
    tops = dict(top_values or {})
    wanted: tuple[str, ...] = SLOTS if isinstance(question, Reword) else (question.slot,)

    def unknown_plus(slot: str) -> int | None:
        return _unknown_observation(knowledge, slot) if unknown and slot in ("item", "recipient") else None

    resolved = [(text, _for_speaker(values, model, speaker)) for text, values in readings]
    fitting = [(text, values) for text, values in resolved if _fits(question, values, model, tops)]
    for index, (text, values) in enumerate(fitting):
        # A lower-ranked reading that says the same and more refines the best one
        # ("no, it is for bob": no:yn, then (and no:yn bob:pe)).
        for text2, values2 in fitting[index + 1 :]:
            if _refines(values2, values):
                text, values = text2, values2
                break
        known = _known_slots(model, values)
        needs_speaker = values.speaker and values.recipient is None

        def open_plus(slot: str, values: SlotValues = values, needs_speaker: bool = needs_speaker) -> int | None:
            if values.wants:
                # The reading says where the unknown word goes ("it is for nate": the recipient).
                if (len(values.wants) > 1 and isinstance(question, Ask) and question.kind == "ask"
                        and question.slot in values.wants):
                    # "to nate" to "Who should I bring the item to?" reads as a delivery still
                    # wanting an item and a recipient: the unknown word answers what was asked.
                    return unknown_plus(slot) if slot == question.slot else None
                return unknown_plus(slot) if slot in values.wants else None
            # The speaker is a person, not an unknown word: no ẑ for their slot.
            return None if (slot == "recipient" and needs_speaker) else unknown_plus(slot)

        answer_weight = weak_weight if "answer" in values.weak else full_weight
        observations: list[Observation] = []
        what = "reading"
        if isinstance(question, Ask) and question.kind == "confirm":
            answer = values.answer
            stated = known.get(question.slot)
            if answer is None and stated is not None:
                answer = stated == question.value
                answer_weight = weak_weight if question.slot in values.weak else full_weight
            elif answer is None and question.slot in values.wants:
                answer = False  # "it is for nate" to "is it for ellen?": an unknown name is not ellen
            if answer is not None:
                observations.append(Observation(question.action, model.yes if answer else model.no, weight=answer_weight))
            others = tuple(s for s in values.wants if s != question.slot)
            observations += _slot_observations(model, values, others, open_plus, weak_weight, full_weight)
            if answer is False and question.slot not in values.slots():
                # "no, it is for nate": the correction names something unknown, which is the
                # knowledge track's ẑ; the dialog track has heard only the no.
                obs = _plus_only(model, question.slot, open_plus(question.slot))
                if obs is not None:
                    observations.append(obs)
        elif isinstance(question, Ask) and not known and values.answer is not None and question.slot in tops:
            # "yes" to "Who should I bring the item to?": the answer to "is it <the top value>?"
            top = tops[question.slot]
            observations.append(
                Observation(model.confirm(question.slot, top), model.yes if values.answer else model.no, weight=answer_weight)
            )
            if not values.answer:
                obs = _plus_only(model, question.slot, open_plus(question.slot))
                if obs is not None:
                    observations.append(obs)
            what = f"{'yes' if values.answer else 'no'} to the top {question.slot} {top}: reading"
        else:
            observations = _slot_observations(model, values, (*wanted, *values.wants), open_plus, weak_weight, full_weight)
        weak_slots = tuple(dict.fromkeys(s for s in (*SLOTS, "answer") if s in values.weak and (s in known or s == "answer")))
        note = f"{what} {text}"
        if isinstance(question, Ask) and question.kind == "ask" and question.slot not in known and known:
            note += f"; it names {', '.join(known)}, not the {question.slot}"
        if needs_speaker:
            note += "; for the speaker, who is not known"
        if values.wants:
            note += f"; the unknown words name the {' and the '.join(s for s in SLOTS if s in values.wants)}"
        if weak_slots:
            note += f"; weaker evidence for {', '.join(weak_slots)}"
        if unknown:
            note += f"; unknown words: {' '.join(unknown)}"
        return Interpretation(
            tuple(observations), text, values, unknown, (), note, needs_speaker=needs_speaker, weak_slots=weak_slots
        )
    # "yes" to "What item should I bring?" (no single top value to say yes to), to "How can I
    # help you?" or to "Who are you?": a yes or no names nothing. A random observation (the
    # paper's rule for answers that do not parse) would make the robot believe a value nobody
    # said, so nothing is observed and the question is asked again.
    wh_question = isinstance(question, Reword) or question.kind == "ask"
    if wh_question and not unknown and any(v.answer is not None and not v.slots() and not v.wants for _, v in resolved):
        return Interpretation((), None, None, unknown, (), "a yes or no does not answer a wh-question: nothing observed",
                              no_information=True)
    # Nothing applicable: a random observation for what was asked (the paper's rule).
    observations = []
    random_slots = []
    if isinstance(question, Ask) and question.kind == "confirm" and unknown:
        # "priya" to "Is this delivery for Alice?": an unknown word is never a random yes or no
        # (which would drift b to a known value); it is only the knowledge track's ẑ of the slot.
        obs = _plus_only(model, question.slot, unknown_plus(question.slot))
        if obs is not None:
            observations.append(obs)
        note = f"no reading fits the question: unknown words {' '.join(unknown)} (ẑ of the {question.slot} for b+ only)"
        return Interpretation(tuple(observations), None, None, unknown, (), note)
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


def _leaf_slots(reading: Any, start: int, end: int, read: Callable[[Any], Any], model: DialogModel, type_slots: Mapping[str, str]) -> set[str] | None:
    """The slots named by the derivation leaves of ``reading`` over tokens ``[start, end)``
    (``None``: the derivation is not at hand)."""
    try:
        leaves = reading.derivation.leaves()
    except Exception:  # no chart, or a reading built by hand
        return None
    slots: set[str] = set()
    for leaf in leaves:
        span = getattr(leaf, "span", None)
        semantics = getattr(leaf, "semantics", None)
        if span is None or semantics is None or span[1] <= start or span[0] >= end:
            continue
        try:
            values = slot_values_of(read(semantics), model, type_slots)
        except Exception:
            continue
        slots.update(values.slots())
        if values.answer is not None:
            slots.add("answer")
        if values.speaker:
            slots.add("recipient")
    return slots


def _names_something(result: Any, position: int, read: Callable[[Any], Any], model: DialogModel, type_slots: Mapping[str, str]) -> bool:
    """Whether the known token at ``position`` names an item, a recipient or the speaker on its own
    (by its lexical entries in the chart; True when the chart cannot say). A word that only
    implies a task ("to" as in "coffee to bob") names no entity."""
    chart = getattr(result, "chart", None)
    if chart is None:
        return True
    try:
        edges = chart.edges((position, position + 1))
    except Exception:
        return True
    for edge in edges:
        if getattr(getattr(edge, "best", None), "rule", None) != "lex":
            continue
        try:
            values = slot_values_of(read(edge.semantics), model, type_slots)
        except Exception:
            continue
        if values.item is not None or values.recipient is not None or values.speaker:
            return True
    return False


def _weak_slots(
    result: Any, reading: Any, best: bool, values: SlotValues, tokens: tuple[str, ...], unknown: tuple[str, ...],
    read: Callable[[Any], Any], model: DialogModel, type_slots: Mapping[str, str],
) -> frozenset[str]:
    """The slots a reading says only as weaker evidence (see the module docstring)."""
    named = set(values.slots()) | ({"answer"} if values.answer is not None else set())
    if values.speaker:
        named.add("recipient")
    weak: set[str] = set()
    corrections = getattr(reading, "corrections", None)
    if corrections is None and best:
        # A parser without per-reading corrections: the result's are the best reading's.
        corrections = getattr(result, "corrections", None)
    for correction in corrections or ():
        start, end = getattr(correction, "start", None), getattr(correction, "end", None)
        slots = None if start is None or end is None else _leaf_slots(reading, start, end, read, model, type_slots)
        weak |= named if slots is None else (slots & named)
    skipped = getattr(reading, "skipped", None)
    if skipped is None:
        partial = bool(getattr(reading, "partial", False))
    else:
        partial = any(
            0 <= i < len(tokens) and tokens[i] not in unknown and _names_something(result, i, read, model, type_slots)
            for i in skipped
        )
    if partial or (skipped and any(0 <= i < len(tokens) and tokens[i] in _NEGATIONS for i in skipped)):
        # a negation the reading leaves out ("do not bring coffee to bob") may turn it around
        weak |= named
    return frozenset(weak)


@functools.lru_cache(maxsize=1)
def _shipped_hierarchy() -> TypeHierarchy | None:
    from grammars import domain_file

    try:
        return TypeHierarchy.from_text(domain_file("types.txt"), path="types.txt")
    except Exception:  # without types every argument slot is left unknown
        return None


def _argument_slots(term: Any, hierarchy: TypeHierarchy | None, type_slots: Mapping[str, str]) -> frozenset[str]:
    """The item / recipient slots a meaning still waits for as arguments (its outer lambdas).

    A variable's slot is the one entity slot whose type it can hold (``$0:pe`` and ``$0:de``
    -> recipient, ``$0:it`` -> item); a variable that could be either (``$0:th``) names none.
    """
    if hierarchy is None:
        return frozenset()
    entity_types = [(AtomicType(t), slot) for t, slot in type_slots.items() if slot in ("item", "recipient")]
    slots: set[str] = set()
    while isinstance(term, Lambda):
        kind = term.var.type
        if isinstance(kind, AtomicType):
            fitting = {
                slot for t, slot in entity_types
                if hierarchy.is_subtype(kind, t) or hierarchy.is_subtype(t, kind)
            }
            if len(fitting) == 1:
                slots |= fitting
        term = term.body
    return frozenset(slots)


def interpret(
    question: Decision,
    result: Any,
    model: DialogModel,
    rng: np.random.Generator,
    *,
    read_meaning: Callable[[Any], Any] | None = None,
    type_slots: Mapping[str, str] = DEFAULT_TYPE_SLOTS,
    knowledge: DialogModel | None = None,
    top_values: Mapping[str, str] | None = None,
    speaker: str | None = None,
    weak_weight: float = WEAK_WEIGHT,
    hierarchy: TypeHierarchy | None = None,
    full_weight: float = 1.0,
) -> Interpretation:
    """The observations for ``question`` from a ``ccgparse.ParseResult`` (or ``None`` for no parse).

    Each reading's semantics is read with ``read_meaning`` (default
    ``lexicon.reading.read_meaning``); a reading it cannot read counts as not applicable.
    An answer whose text is one of :data:`NO_INFORMATION` (or a help / quit phrase, which a
    chat handles before parsing) gives no observation. A reading's typo corrections
    (``corrections``) and skipped words that name an entity make its values weaker evidence;
    both are read with ``getattr`` so parse results with or without them work. A reading that
    skipped an unknown word while it still waits for an item or a person (``(lambda $0:pe $0)``
    for "it is for nate") says that slot's value is unknown (:attr:`SlotValues.wants`), with
    ``hierarchy`` (the grammar's types; default the shipped ``types.txt``) telling which slot a
    variable's type is. The other keyword arguments are those of :func:`interpret_meanings`.
    """
    if read_meaning is None:
        from lexicon.reading import read_meaning as _read

        read_meaning = _read
    text = getattr(result, "text", None)
    if isinstance(text, str) and utterance_act(text) is not None:
        unknown_words = tuple(getattr(result, "unknown_words", ()) or ())
        return Interpretation((), None, None, unknown_words, (), f"no information: {text!r}", no_information=True)
    readings: list[tuple[str, SlotValues]] = []
    unknown: tuple[str, ...] = ()
    tokens: tuple[str, ...] = ()
    if result is not None:
        # A word that is never a name is no evidence of an unknown entity: the "d" of "i'd", the
        # "ll" of "we'll", "hiya", "somethin" (the one list, kb.names)
        unknown = tuple(w for w in getattr(result, "unknown_words", ()) or () if not stands_for_nothing(w))
        tokens = tuple(getattr(result, "tokens", ()) or ())
        for rank, reading in enumerate(getattr(result, "readings", ()) or ()):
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
            weak = _weak_slots(result, reading, rank == 0, values, tokens, unknown, read_meaning, model, type_slots)
            if weak:
                values = dataclasses.replace(values, weak=weak)
            if skipped & set(unknown):
                wants = _argument_slots(reading.semantics, hierarchy or _shipped_hierarchy(), type_slots)
                wants = frozenset(s for s in wants if getattr(values, s) is None)
                if wants:
                    values = dataclasses.replace(values, wants=wants)
            readings.append((str(reading.semantics), values))
    found = interpret_meanings(
        question, readings, model, rng, unknown, knowledge, top_values=top_values, speaker=speaker, weak_weight=weak_weight,
        full_weight=full_weight,
    )
    return _weigh_unknown(found, knowledge, tokens, text if isinstance(text, str) else "", weak_weight)


def could_be_name(word: str, slot: str, tokens: Sequence[str] = (), text: str = "") -> bool:
    """Whether the unknown ``word`` (a parser token of ``tokens``, typed in ``text``) can be the name
    of a new entity of ``slot``: what makes an unknown word strong evidence that the robot lacks
    someone or something (``ẑ`` at full weight).

    Not when it is a description or a refusal ("intern", "somebody": :func:`kb.names.is_refused_name`).
    For a person, not after an article or a possessive ("the new guy", "my colleague"), and not an
    English noun, verb, adjective or adverb unless it was typed with a capital ("Rose", not "rose";
    "everyone" and "whoever" are nouns to the word tables; names are in none of them) or stands
    where the request names its person, right after "to" or "for" ("bring a coffee to wade"). An
    item's name is a noun ("a kombucha", "some latte"): only the first rule holds for it.

    >>> could_be_name("nate", "recipient"), could_be_name("everyone", "recipient")
    (True, False)
    >>> could_be_name("colleague", "recipient", ("bring", "my", "colleague")), could_be_name("latte", "item")
    (False, True)
    >>> could_be_name("rose", "recipient", ("to", "rose"), "to Rose"), could_be_name("rose", "recipient", ("to", "rose"), "to rose")
    (True, True)
    >>> could_be_name("rose", "recipient", ("a", "rose", "for", "bob"), "a rose for bob")
    False
    """
    if is_refused_name(word) is not None:
        return False
    from ccgparse.correction import word_zipf

    if word_zipf(word) >= VERY_COMMON_ZIPF:
        return False  # "does", "help", "thing": words too common to name someone or something new
    capital = any(w[:1].isupper() and w.casefold() == word for w in re.findall(r"[^\W\d_]+", text))
    if _verb_position(word, tokens) and not capital:
        # "scoot over to bob", "please usher me to bob": the first word of a command is its verb
        return False
    if slot != "recipient":
        return True
    positions = [i for i, t in enumerate(tokens) if t == word]
    if positions and all(i > 0 and tokens[i - 1] in DETERMINERS for i in positions):
        return False
    from ccgparse.correction import typed_classes

    if typed_classes(word) == frozenset({"function"}):
        return True
    # "bring a coffee to wade": where "to" or "for" leads to the person, a word the grammar does not
    # know is a name asked for like any other, English word or not (the person writes it, then confirms)
    return capital or any(i > 0 and tokens[i - 1] in _RECIPIENT_LEADS for i in positions)


#: The words after which a request names the person it is for ("to wade", "for wade").
_RECIPIENT_LEADS = frozenset({"to", "for"})


#: An unknown word at least this frequent in English (Zipf: "does" 5.7, "help" 5.8, "water" 5.5,
#: "tea" 4.7) is no name of a new person or item.
VERY_COMMON_ZIPF = 5.6

#: Words before a command's verb that say nothing about the request ("hey robot, could you please ...").
_LEAD_FILLERS = frozenset("please pls plz hey hi hello robot could can would will you u kindly ok okay so now just".split())


#: Words after a sentence's first word that make that word its subject ("dennis wants a coke").
_SUBJECT_NEXT = frozenset("wants want needs need would will could can should likes like is has asked wanted needed "
                          "says said wanna might may must".split())


def _verb_position(word: str, tokens: Sequence[str]) -> bool:
    """Whether ``word`` is the first word of ``tokens`` after lead fillers, with more after it: where an
    imperative's verb goes ("scoot over to bob"), not a bare answer ("kombucha", "kombucha please") nor
    a subject ("dennis wants a coke", "nate needs coffee")."""
    content = [t for t in tokens if t not in _LEAD_FILLERS]
    return len(content) > 1 and content[0] == word and content[1] not in _SUBJECT_NEXT


def _weigh_unknown(found: Interpretation, knowledge: DialogModel | None, tokens: Sequence[str], text: str,
                   weak_weight: float) -> Interpretation:
    """``found`` with the knowledge-track weight of each unknown-entity observation ``ẑ`` set: 1 when
    an unknown word of the answer can be a name of that slot (:func:`could_be_name`) and is no slip
    in a known one (within the corrections' edit distance of a value of the slot), else
    ``weak_weight``."""
    if knowledge is None or not found.unknown_words:
        return found
    from ccgparse.correction import edit_distance, max_distance

    def near_known(word: str, slot: str) -> bool:
        # a slip in a known name the corrections did not dare to read ("sandwih" when "sandwich" is known)
        names = {part for v in knowledge.slot_values.get(slot, ()) if v != UNKNOWN for part in (v, *v.split("_"))}
        limit = max(1, max_distance(word))
        return any(edit_distance(word, name, limit) <= limit for name in names if len(name) >= 3)

    changed = False
    out = []
    for obs in found.observations:
        plus = obs.plus_observation
        if plus is not None:
            z = knowledge.observation_info[plus]
            if z.kind == "value" and z.value == UNKNOWN and z.slot is not None and not any(
                    could_be_name(w, z.slot, tokens, text) and not near_known(w, z.slot) for w in found.unknown_words):
                obs = dataclasses.replace(obs, plus_weight=weak_weight)
                changed = True
        out.append(obs)
    return dataclasses.replace(found, observations=tuple(out)) if changed else found
