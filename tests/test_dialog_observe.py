"""From readings to observations (dialog/observe.py), table-driven on the default domain's model."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from dialog.manager import Ask, Report, Reword
from dialog.model import build_dialog_model
from dialog.observe import SlotValues, interpret, interpret_meanings, slot_values_of
from kb.request import Request

ITEMS = ("coffee", "coke", "hamburger", "sandwich", "apple")
PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
REQUESTS = [Request("delivery", i, p) for i in ITEMS for p in PEOPLE] + [Request("guidance", None, p) for p in PEOPLE]
MODEL = build_dialog_model(REQUESTS)


def names(interpretation) -> list[tuple[str, str]]:
    """(action name, observation name) of each observation."""
    return [(MODEL.pomdp.actions[o.action], MODEL.pomdp.observations[o.observation]) for o in interpretation.observations]


def ask(slot: str) -> Ask:
    return Ask(MODEL.ask(slot), "ask", slot)


def confirm(slot: str, value: str) -> Ask:
    return Ask(MODEL.confirm(slot, value), "confirm", slot, value)


def obs_name(slot: str, value: str) -> str:
    return MODEL.pomdp.observations[MODEL.value_observation(slot, value)]


YES = MODEL.pomdp.observations[MODEL.yes]
NO = MODEL.pomdp.observations[MODEL.no]
NONE = MODEL.pomdp.observations[MODEL.none]
ASK_T, ASK_I, ASK_R = (MODEL.pomdp.actions[MODEL.ask(s)] for s in ("task", "item", "recipient"))


CASES = [
    # (question, reading values, expected (action, observation) names)
    (Reword(True), SlotValues("delivery", "coffee", "bob"),
     [(ASK_T, obs_name("task", "delivery")), (ASK_I, obs_name("item", "coffee")), (ASK_R, obs_name("recipient", "bob"))]),
    # the task is inferred: only delivery has items
    (Reword(True), SlotValues(None, "coffee", "bob"),
     [(ASK_T, obs_name("task", "delivery")), (ASK_I, obs_name("item", "coffee")), (ASK_R, obs_name("recipient", "bob"))]),
    # guidance has no item: the item slot is observed as none
    (Reword(True), SlotValues("guidance", None, "carol"),
     [(ASK_T, obs_name("task", "guidance")), (ASK_I, NONE), (ASK_R, obs_name("recipient", "carol"))]),
    (ask("item"), SlotValues(item="coke"), [(ASK_I, obs_name("item", "coke"))]),
    (ask("recipient"), SlotValues(recipient="dave"), [(ASK_R, obs_name("recipient", "dave"))]),
    # a whole request as an answer to a wh-question: all its slots
    (ask("recipient"), SlotValues("delivery", "coffee", "dave"),
     [(ASK_T, obs_name("task", "delivery")), (ASK_I, obs_name("item", "coffee")), (ASK_R, obs_name("recipient", "dave"))]),
    (confirm("recipient", "ellen"), SlotValues(answer=True), [(MODEL.pomdp.actions[MODEL.confirm("recipient", "ellen")], YES)]),
    (confirm("item", "apple"), SlotValues(answer=False), [(MODEL.pomdp.actions[MODEL.confirm("item", "apple")], NO)]),
    # "no, it is for bob"
    (confirm("recipient", "ellen"), SlotValues(recipient="bob", answer=False),
     [(MODEL.pomdp.actions[MODEL.confirm("recipient", "ellen")], NO), (ASK_R, obs_name("recipient", "bob"))]),
    # a bare value to a confirmation implies the answer
    (confirm("recipient", "ellen"), SlotValues(recipient="ellen"),
     [(MODEL.pomdp.actions[MODEL.confirm("recipient", "ellen")], YES), (ASK_R, obs_name("recipient", "ellen"))]),
]


@pytest.mark.parametrize(("question", "values", "expected"), CASES)
def test_reading_to_observations(question, values, expected) -> None:
    """Each applicable reading gives exactly the expected (action, observation) sequence, none random."""
    result = interpret_meanings(question, [("r", values)], MODEL, np.random.default_rng(0))
    assert names(result) == expected
    assert not result.random
    assert result.reading == "r"


def test_missing_slot_of_full_request_gets_no_observation() -> None:
    """"bring coffee" (no recipient): task and item observed, the recipient left open (no random draw)."""
    result = interpret_meanings(Reword(True), [("r", SlotValues(None, "coffee", None))], MODEL, np.random.default_rng(1))
    assert names(result) == [(ASK_T, obs_name("task", "delivery")), (ASK_I, obs_name("item", "coffee"))]
    assert result.random_slots == ()
    assert not any(o.random for o in result.observations)


@pytest.mark.parametrize(
    ("question", "values"),
    [
        (ask("recipient"), SlotValues(recipient="nate")),  # a value the model does not know
        (confirm("item", "coffee"), SlotValues(recipient="nate")),
    ],
)
def test_reading_that_does_not_fit_gives_random_for_asked_slot(question, values) -> None:
    """A reading that answers nothing the model knows counts as none: one random observation of the
    asked slot (a known value of another slot is observed for that slot instead: test_dialog_answers)."""
    result = interpret_meanings(question, [("r", values)], MODEL, np.random.default_rng(2))
    assert result.random_slots == (question.slot,)
    assert len(result.observations) == 1
    action, observation = names(result)[0]
    assert action == MODEL.pomdp.actions[question.action] or question.kind == "confirm"
    if question.kind == "confirm":
        assert observation in {YES, NO}
    else:
        values = ITEMS if question.slot == "item" else PEOPLE
        assert observation in {obs_name(question.slot, v) for v in values}
    assert "fits" in result.note


def test_best_applicable_reading_wins() -> None:
    """The first reading that fits is used even when a better-scored one does not fit."""
    readings = [("first", SlotValues(answer=True)), ("second", SlotValues(item="apple"))]
    result = interpret_meanings(ask("item"), readings, MODEL, np.random.default_rng(0))
    assert result.reading == "second"
    assert names(result) == [(ASK_I, obs_name("item", "apple"))]


def test_no_reading_full_request_random_for_every_slot() -> None:
    """Gibberish to "How can I help you?": three random observations, unknown words reported."""
    result = interpret_meanings(Reword(True), [], MODEL, np.random.default_rng(3), unknown_words=("blorp",))
    assert result.random_slots == ("task", "item", "recipient")
    assert [a for a, _ in names(result)] == [ASK_T, ASK_I, ASK_R]
    assert result.unknown_words == ("blorp",)
    assert "blorp" in result.note


def test_random_observations_are_seeded() -> None:
    """The same seed gives the same random observations; they vary over seeds."""
    runs = {tuple(names(interpret_meanings(ask("recipient"), [], MODEL, np.random.default_rng(s)))) for s in range(20)}
    again = names(interpret_meanings(ask("recipient"), [], MODEL, np.random.default_rng(5)))
    assert names(interpret_meanings(ask("recipient"), [], MODEL, np.random.default_rng(5))) == again
    assert len(runs) > 1


def test_report_is_not_answered() -> None:
    """Nobody answers a report."""
    with pytest.raises(ValueError):
        interpret_meanings(Report(0, REQUESTS[0]), [], MODEL, np.random.default_rng(0))


def test_meaning_with_bare_entity() -> None:
    """A bare entity ("bob" as bob:pe) fills its type's slot; without a type the one slot that has it."""
    typed = slot_values_of(SimpleNamespace(task=None, item=None, recipient=None, answer=None, entity=SimpleNamespace(name="bob", type="pe")), MODEL)
    untyped = slot_values_of(SimpleNamespace(task=None, item=None, recipient=None, answer="yes", entity="coffee"), MODEL)
    assert typed == SlotValues(recipient="bob")
    assert untyped == SlotValues(item="coffee", answer=True)


def test_interpret_reads_parse_result_with_reader() -> None:
    """interpret() reads each reading's semantics with the given reader and passes unknown words on."""
    result = SimpleNamespace(
        readings=(SimpleNamespace(semantics="bad"), SimpleNamespace(semantics="good")),
        unknown_words=("nate",),
    )

    def reader(term):
        if term == "bad":
            raise ValueError("cannot read")
        return SimpleNamespace(task="delivery", item="coffee", recipient=None, answer=None, entity=None)

    out = interpret(Reword(True), result, MODEL, np.random.default_rng(0), read_meaning=reader)
    assert out.reading == "good"
    assert out.unknown_words == ("nate",)
    assert out.random_slots == ()
    assert [a for a, _ in names(out)] == [ASK_T, ASK_I]


KNOWLEDGE = __import__("dialog.model", fromlist=["build_knowledge_model"]).build_knowledge_model(REQUESTS)


def test_unknown_word_carries_knowledge_evidence() -> None:
    """"bring coffee to nate": the open recipient gets an observation of weight 0 for b (no random
    value) carrying ẑ^R for b+; an unparseable answer to "who?" still gets the paper's random
    observation with ẑ^R; gibberish with no applicable reading to a full request carries none."""
    z_hat = KNOWLEDGE.value_observation("recipient", "UNKNOWN")
    result = interpret_meanings(
        Reword(True), [("r", SlotValues(None, "coffee", None))], MODEL, np.random.default_rng(0), ("nate",), KNOWLEDGE
    )
    recipient = [o for o in result.observations if o.action == MODEL.ask("recipient")]
    assert len(recipient) == 1
    assert not recipient[0].random and recipient[0].weight == 0.0 and recipient[0].plus_observation == z_hat
    assert result.random_slots == ()
    assert all(o.plus_observation is None for o in result.observations if o.action != MODEL.ask("recipient"))
    gibberish = interpret_meanings(Reword(True), [], MODEL, np.random.default_rng(0), ("blorp",), KNOWLEDGE)
    assert all(o.plus_observation is None for o in gibberish.observations)
    to_wh = interpret_meanings(ask("recipient"), [], MODEL, np.random.default_rng(0), ("nate",), KNOWLEDGE)
    assert to_wh.observations[0].plus_observation == z_hat and to_wh.observations[0].random


def test_yes_from_skipped_unknown_word_is_not_used() -> None:
    """"it is for nate" to "Is this delivery for ellen?": the parser's "yes" reading that skipped
    "nate" is dropped; the unknown word is then no random yes/no either (only ẑ for b+, and
    without a knowledge model nothing at all)."""
    result = SimpleNamespace(
        tokens=("it", "is", "for", "nate"),
        unknown_words=("nate",),
        readings=(SimpleNamespace(semantics="yes", skipped=(2, 3)),),
    )

    def reader(term):
        return SimpleNamespace(task=None, item=None, recipient=None, answer="yes", entity=None)

    out = interpret(confirm("recipient", "ellen"), result, MODEL, np.random.default_rng(0), read_meaning=reader)
    assert out.reading is None and out.random_slots == () and out.observations == ()


def test_lower_reading_refines_best() -> None:
    """"no, it is for bob": best reading no:yn, a lower one (and no:yn bob:pe) says more and wins."""
    readings = [("no:yn", SlotValues(answer=False)), ("(and no:yn bob:pe)", SlotValues(recipient="bob", answer=False))]
    result = interpret_meanings(confirm("recipient", "ellen"), readings, MODEL, np.random.default_rng(0))
    assert result.reading == "(and no:yn bob:pe)"
    assert names(result)[1] == (ASK_R, obs_name("recipient", "bob"))


def test_no_with_unknown_name_keeps_no_and_adds_evidence() -> None:
    """"no, it is for nate" to "Is this delivery for ellen?": the no stays (it is said outright) and the
    recipient also gets ẑ^R for b+, in an observation of weight 0 for b (no random recipient)."""
    result = SimpleNamespace(
        tokens=("no", "it", "is", "for", "nate"),
        unknown_words=("nate",),
        readings=(SimpleNamespace(semantics="no", skipped=(4,)),),
    )

    def reader(term):
        return SimpleNamespace(task=None, item=None, recipient=None, answer="no", entity=None)

    question = confirm("recipient", "ellen")
    out = interpret(question, result, MODEL, np.random.default_rng(0), read_meaning=reader, knowledge=KNOWLEDGE)
    assert names(out)[0] == (MODEL.pomdp.actions[question.action], NO)
    assert out.observations[1].action == MODEL.ask("recipient") and not out.observations[1].random
    assert out.observations[1].weight == 0.0
    assert out.observations[1].plus_observation == KNOWLEDGE.value_observation("recipient", "UNKNOWN")
    assert out.random_slots == ()


def test_an_unknown_word_answering_a_wh_question_goes_to_the_asked_slot() -> None:
    """"to nate" to "Who should I bring the item to?" reads as a delivery still wanting an item and a
    recipient (wants both): the unknown word answers the question, so only the recipient carries ẑ^R;
    the item gets nothing. To a full request the same reading leaves both open: ẑ for each."""
    z_item, z_recipient = (KNOWLEDGE.value_observation(slot, "UNKNOWN") for slot in ("item", "recipient"))
    reading = SlotValues("delivery", None, None, wants=frozenset({"item", "recipient"}))
    answer = interpret_meanings(ask("recipient"), [("r", reading)], MODEL, np.random.default_rng(0), ("nate",), KNOWLEDGE)
    plus = {MODEL.pomdp.actions[o.action]: o.plus_observation for o in answer.observations if o.plus_observation is not None}
    assert plus == {ASK_R: z_recipient}
    request = interpret_meanings(Reword(True), [("r", reading)], MODEL, np.random.default_rng(0), ("nate",), KNOWLEDGE)
    plus = {MODEL.pomdp.actions[o.action]: o.plus_observation for o in request.observations if o.plus_observation is not None}
    assert plus == {ASK_I: z_item, ASK_R: z_recipient}
