"""Answers as people give them: open slots, off-question answers, "i don't know", help, bye,
weaker evidence (typos, partial readings) and requests for the speaker.

The hand-worked numbers use the synthetic 4 x 4 domain (one task, items ``item1..4``, recipients
``person1..4``) and the shipped model parameters: a wh-answer names the true value with
``p = 0.8`` (4 values) and each other value with ``(1 − 0.8) / 3 = 1/15``; yes/no is right with
0.8. From the uniform belief one item answer gives the named item the marginal
``0.8 / (0.8 + 3 · 1/15) = 0.8``.
"""

from __future__ import annotations

import io
import math
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.sparse as sp

from dialog.pomdp import belief as belief_mod
from dialog.cli.chat import run_chat
from dialog.experiments.demo import ScriptedUser
from dialog.agent import Agent, AgentError, ReportCheck, SpeakerQuestion
from dialog.errors import BeliefError
from dialog.manager import Ask, Augment, DialogManager, ManagerParams, Observation, Report, Reword, never, report_policy
from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
from dialog.observe import HELP, NO_INFORMATION, QUIT, SlotValues, interpret, interpret_meanings, utterance_act
from dialog.pomdp import POMDP
from kb import KnowledgeBase
from kb.request import Request

PARAMS = {"policy": "report"}

# --------------------------------------------------------------------------- models

ITEMS = ("coffee", "coke", "hamburger", "sandwich", "apple")
PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
REQUESTS = [Request("delivery", i, p) for i in ITEMS for p in PEOPLE] + [Request("guidance", None, p) for p in PEOPLE]
MODEL = build_dialog_model(REQUESTS)
KNOWLEDGE = build_knowledge_model(REQUESTS)

SMALL = synthetic_requests(4, 4)
D4 = build_dialog_model(SMALL)
K4 = build_knowledge_model(SMALL)


def names(interpretation, model=MODEL) -> list[tuple[str, str]]:
    """(action name, observation name) of each observation."""
    return [(model.pomdp.actions[o.action], model.pomdp.observations[o.observation]) for o in interpretation.observations]


def ask(slot: str, model=MODEL) -> Ask:
    a = model.ask(slot)
    assert a is not None
    return Ask(a, "ask", slot)


def confirm(slot: str, value: str, model=MODEL) -> Ask:
    return Ask(model.confirm(slot, value), "confirm", slot, value)


def z(slot: str, value: str, model=MODEL) -> str:
    return model.pomdp.observations[model.value_observation(slot, value)]


ASK_T, ASK_I, ASK_R = (MODEL.pomdp.actions[MODEL.ask(s)] for s in ("task", "item", "recipient"))  # type: ignore[index]


def manager(params: ManagerParams | None = None) -> DialogManager:
    """A manager on the 4 x 4 domain with the instant report policy and no augmentation."""
    return DialogManager(D4, K4, report_policy(D4), params or ManagerParams(lookahead=True, entropy_threshold=100.0), never)


# --------------------------------------------------------------------------- 1. open slots


OPEN_SLOT_CASES = [
    # "bring coffee": the recipient is left open, so it gets nothing (no random person)
    (Reword(True), SlotValues(None, "coffee", None), [(ASK_T, z("task", "delivery")), (ASK_I, z("item", "coffee"))]),
    # "bring it to bob": the item is left open
    (Reword(True), SlotValues("delivery", None, "bob"), [(ASK_T, z("task", "delivery")), (ASK_R, z("recipient", "bob"))]),
    # "bring something": only the task
    (Reword(True), SlotValues("delivery", None, None), [(ASK_T, z("task", "delivery"))]),
]


@pytest.mark.parametrize(("question", "values", "expected"), OPEN_SLOT_CASES)
def test_open_slot_of_a_real_reading_gets_no_observation(question, values, expected) -> None:
    """A reading that names some slot values observes those and nothing for the slots it leaves
    open: no random draw (random_slots is empty)."""
    result = interpret_meanings(question, [("r", values)], MODEL, np.random.default_rng(0))
    assert names(result) == expected
    assert result.random_slots == () and not any(o.random for o in result.observations)


def test_unparseable_input_still_gets_the_papers_random_observation() -> None:
    """No reading at all to "Who should I bring the item to?": one random recipient, as in the paper."""
    result = interpret_meanings(ask("recipient"), [], MODEL, np.random.default_rng(0))
    assert result.random_slots == ("recipient",)
    assert len(result.observations) == 1 and result.observations[0].random


def test_open_slot_with_unknown_words_carries_only_knowledge_evidence() -> None:
    """"bring coffee to nate" on the 4 x 4 domain: the open recipient gets weight 0 for b and ẑ^R
    for b+. b is unchanged; b+ follows Bayes with O(ẑ^R | ask-recipient): in S+ the recipient has
    5 values (4 people and UNKNOWN), so p(5) = 0.8 − 0.02 = 0.78 for the unknown-recipient states
    and (1 − 0.78) / 4 = 0.055 for the 20 others (16 known requests, 4 with an unknown item).
    From the uniform b+ over 24 states the unknown-recipient marginal becomes
    4·0.78 / (4·0.78 + 20·0.055) = 3.12 / 4.22 = 0.73934."""
    result = interpret_meanings(
        Reword(True), [("r", SlotValues(None, "item1", None))], D4, np.random.default_rng(0), ("nate",), K4
    )
    (open_obs,) = [o for o in result.observations if o.action == D4.ask("recipient")]
    assert open_obs.weight == 0.0 and open_obs.plus_observation == K4.value_observation("recipient", "UNKNOWN")
    m = manager(ManagerParams(update_plus_on_unknown=True, entropy_threshold=100.0))
    before = m.belief.copy()
    m.observe([open_obs])
    assert np.array_equal(m.belief, before)
    assert K4.unknown_recipient_marginal(m.belief_plus) == pytest.approx(3.12 / 4.22)


def test_speaker_recipient_gets_no_unknown_evidence() -> None:
    """"get me a blorp": the item is open with an unknown word (ẑ^I), the recipient is the speaker:
    no ẑ^R, since the speaker is a person, not an unknown word."""
    result = interpret_meanings(
        Reword(True), [("r", SlotValues("delivery", None, None, speaker=True))], MODEL, np.random.default_rng(0),
        ("blorp",), KNOWLEDGE,
    )
    plus = {MODEL.pomdp.actions[o.action] for o in result.observations if o.plus_observation is not None}
    assert plus == {ASK_I}


# --------------------------------------------------------------------------- 2. answers off the question


OFF_QUESTION_CASES = [
    # "bob" to "What item should I bring?": bob for the recipient, nothing for the item
    (ask("item"), SlotValues(recipient="bob"), [(ASK_R, z("recipient", "bob"))]),
    # "coffee" to "Who should I bring the item to?"
    (ask("recipient"), SlotValues(item="coffee"), [(ASK_I, z("item", "coffee"))]),
    # "bob" to "Do you want me to deliver coffee?": bob for the recipient, no yes or no
    (confirm("item", "coffee"), SlotValues(recipient="bob"), [(ASK_R, z("recipient", "bob"))]),
]


@pytest.mark.parametrize(("question", "values", "expected"), OFF_QUESTION_CASES)
def test_known_value_of_another_slot_is_observed_for_that_slot(question, values, expected) -> None:
    """An answer naming another slot's known value observes that slot; the asked slot gets none."""
    result = interpret_meanings(question, [("r", values)], MODEL, np.random.default_rng(0))
    assert names(result) == expected
    assert not result.random


YES_NO_CASES = [
    (True, "yes"),
    (False, "no"),
]


@pytest.mark.parametrize(("answer", "observed"), YES_NO_CASES)
def test_yes_or_no_to_a_wh_question_answers_the_top_value(answer: bool, observed: str) -> None:
    """"yes" / "no" to "Who should I bring the item to?" while alice tops the recipient marginal is
    z+ / z− for the confirming question confirm-recipient-alice."""
    result = interpret_meanings(
        ask("recipient"), [("r", SlotValues(answer=answer))], MODEL, np.random.default_rng(0),
        top_values={"recipient": "alice", "item": "coffee"},
    )
    assert names(result) == [("confirm-recipient-alice", observed)]
    assert not result.random


@pytest.mark.parametrize("answer", [True, False])
def test_yes_to_a_wh_question_without_a_single_top_value_observes_nothing(answer: bool) -> None:
    """With the recipient marginal tied at the top (no top value given) a yes or no cannot say whom
    it means. It names nothing, so nothing is observed (a random observation would make the robot
    believe a person nobody said) and the answer counts as no information."""
    result = interpret_meanings(ask("recipient"), [("r", SlotValues(answer=answer))], MODEL, np.random.default_rng(0), top_values={})
    assert result.observations == ()
    assert result.random_slots == ()
    assert result.no_information


def test_yes_to_how_can_i_help_observes_nothing() -> None:
    """ "yes" to "How can I help you?" (a Reword) names no task, item or person: no observation,
    where gibberish gets the paper's three random observations."""
    result = interpret_meanings(Reword(True), [("r", SlotValues(answer=True))], MODEL, np.random.default_rng(0))
    assert result.observations == () and result.no_information
    gibberish = interpret_meanings(Reword(True), [], MODEL, np.random.default_rng(0))
    assert len(gibberish.random_slots) == 3


def test_yes_with_an_unknown_word_to_a_wh_question_is_not_silenced() -> None:
    """ "yes, nate" to "Who should I bring the item to?" with a tied top carries an unknown word:
    the knowledge track must still hear it (ẑ for b+), so the no-information rule does not apply."""
    result = interpret_meanings(
        ask("recipient"), [("r", SlotValues(answer=True))], MODEL, np.random.default_rng(0), unknown_words=("nate",), top_values={}
    )
    assert not result.no_information


def test_top_values_leave_out_tied_slots() -> None:
    """After one item1 answer on the 4 x 4 domain the item marginal is 0.8 for item1 (a single top);
    the recipient marginal is still 1/4 each (tied), so it has no top; the task has one value."""
    m = manager()
    m.observe([Observation(D4.ask("item"), D4.value_observation("item", "item1"))])  # type: ignore[arg-type]
    assert D4.marginal(m.belief, "item")["item1"] == pytest.approx(0.8)
    assert m.top_values() == {"task": "delivery", "item": "item1"}


def test_bring_coffee_to_alice_then_yes_confirms_alice(tmp_path: Path) -> None:
    """The real parser and the default domain: "bring coffee to alice", then "yes" to "Who should I
    bring the item to?" is z+ for confirm-recipient-alice (alice tops the recipient marginal after
    the first answer), not a belief spread over every person."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    m, d = agent.manager, agent.manager.dialog
    first = interpret(Reword(True), agent.grammar.parse("bring coffee to alice", n=5), d, agent.rng)
    m.observe(first.observations)
    assert m.top_values()["recipient"] == "alice"
    answer = interpret(ask("recipient", d), agent.grammar.parse("yes", n=5), d, agent.rng, top_values=m.top_values())
    assert names(answer, d) == [("confirm-recipient-alice", "yes")]
    before = d.marginal(m.belief, "recipient")["alice"]
    m.observe(answer.observations)
    assert d.marginal(m.belief, "recipient")["alice"] > before


def test_agent_passes_the_top_values(tmp_path: Path) -> None:
    """In the chat agent a "yes" to a wh-question is the yes to the confirmation of that slot's top value.
    (Typed answers at the guessed model's own weight, so the robot still has a wh-question to ask.)"""
    agent = Agent(tmp_path / "ws", params={**PARAMS, "typed_weight": 1.0, "noise_model": "tuned"})
    user = ScriptedUser("delivery", "coffee", "alice")
    agent.start()
    agent.respond("bring coffee to alice")
    for _ in range(6):  # answer truthfully until the robot asks a wh-question
        pending = agent.pending
        if agent.done or (isinstance(pending, Ask) and pending.kind == "ask"):
            break
        agent.respond(user.answer(pending))  # type: ignore[arg-type]
    assert isinstance(pending, Ask) and pending.kind == "ask"
    top = agent.manager.top_values()[pending.slot]
    response = agent.respond("yes")
    assert response.observations == ((f"confirm-{pending.slot}-{top}", "yes"),)


def test_bob_to_the_item_question_in_the_agent(tmp_path: Path) -> None:
    """"bob" (a real parse) to "What item should I bring?" is bob for the recipient and nothing for the item."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    d = agent.manager.dialog
    result = interpret(ask("item", d), agent.grammar.parse("bob", n=5), d, agent.rng)
    assert names(result, d) == [("ask-recipient", "recipient-bob")]


def test_unknown_name_for_another_slot_gives_that_slots_evidence(tmp_path: Path) -> None:
    """"it is for nate" (a real parse: (lambda $0:pe $0), "nate" skipped) to "What item should I
    bring?": the reading waits for a person, so "nate" is unknown-recipient evidence (ẑ^R for b+
    only), and the item gets nothing: no random item, no ẑ^I. To "Is this delivery for alice?"
    it is the implied no, then ẑ^R."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    d, k = agent.manager.dialog, agent.manager.knowledge
    z_hat = k.value_observation("recipient", "UNKNOWN")
    result = agent.grammar.parse("it is for nate", n=5)
    to_item = interpret(ask("item", d), result, d, agent.rng, knowledge=k)
    assert [(d.pomdp.actions[o.action], o.weight, o.plus_observation) for o in to_item.observations] == [
        ("ask-recipient", 0.0, z_hat)]
    assert not to_item.random
    to_confirm = interpret(confirm("recipient", "alice", d), result, d, agent.rng, knowledge=k)
    assert [(d.pomdp.actions[o.action], o.observation, o.plus_observation) for o in to_confirm.observations] == [
        ("confirm-recipient-alice", d.no, None), ("ask-recipient", d.none, z_hat)]


# --------------------------------------------------------------------------- 3. no information


@pytest.mark.parametrize(
    ("text", "act"),
    [
        ("i don't know", "no_information"),
        ("I don't know.", "no_information"),
        ("not sure", "no_information"),
        ("dunno", "no_information"),
        ("whatever", "no_information"),
        ("anything", "no_information"),
        ("no idea", "no_information"),
        ("doesn't matter", "no_information"),
        ("sorry, i don't know", "no_information"),
        ("help", "help"),
        ("What can you do?", "help"),
        ("?", "help"),
        (" ?? ", "help"),
        ("quit", "quit"),
        ("bye", "quit"),
        ("Goodbye!", "quit"),
        ("cancel", "quit"),
        ("stop", "quit"),
        ("never mind", "quit"),
        ("exit", "quit"),
        ("ok bye", "quit"),
        ("bring coffee to alice", None),
        ("no", None),
        ("yes", None),
        ("ok", None),
        ("alice", None),
        ("i don't know alice", None),
        ("", None),
    ],
)
def test_utterance_act(text: str, act) -> None:
    """Whole lines are recognised by their tokens; a request, a yes/no or a name is none of them."""
    assert utterance_act(text) == act


def test_phrase_sets_are_disjoint_and_frozen() -> None:
    """No phrase is both "no information", help and quit; the sets cannot be changed."""
    assert not (NO_INFORMATION & HELP or NO_INFORMATION & QUIT or HELP & QUIT)
    assert all(isinstance(s, frozenset) for s in (NO_INFORMATION, HELP, QUIT))


def test_interpret_gives_no_observation_for_no_information() -> None:
    """interpret() on a parse of "i don't know" (the parser reads "i" as the speaker) observes nothing."""
    result = SimpleNamespace(text="i don't know", tokens=("i", "don't", "know"), unknown_words=("don't", "know"),
                             readings=(SimpleNamespace(semantics="me", skipped=(1, 2)),))
    out = interpret(ask("item"), result, MODEL, np.random.default_rng(0),
                    read_meaning=lambda t: SimpleNamespace(task=None, item=None, recipient=None, answer=None, entity=None, speaker=True))
    assert out.observations == () and out.no_information and not out.random


def test_i_dont_know_changes_no_belief_and_moves_on(tmp_path: Path) -> None:
    """"i don't know" to a question: b and b+ are unchanged, the turn is counted, and the robot
    does not ask the identical question again (another question, or the same one reworded)."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    first = agent.respond("bring coffee")
    asked = agent.pending
    b, b_plus, turn = agent.manager.belief.copy(), agent.manager.belief_plus.copy(), agent.manager.turn
    response = agent.respond("i don't know")
    assert np.array_equal(agent.manager.belief, b) and np.array_equal(agent.manager.belief_plus, b_plus)
    assert agent.manager.turn == turn + 1
    assert response.observations == () and response.text.startswith("No problem.")
    assert agent.pending != asked or response.text.removeprefix("No problem. ") != first.text


def test_manager_asks_another_question_after_no_answer() -> None:
    """observe([], answered=False): the policy's choice from the unchanged belief is the same
    question, so the manager takes the best other question instead (never a report); with
    answered=True the same question comes again."""
    m = manager()
    a1 = m.decide()
    assert isinstance(a1, Ask)
    m.observe([])
    assert m.decide() == a1  # nothing was heard: the same belief, the same question
    m.observe([], answered=False)
    a3 = m.decide()
    assert isinstance(a3, Ask) and a3 != a1


def test_i_dont_know_to_the_opening_rewords_it(tmp_path: Path) -> None:
    """"i don't know" to "How can I help you?": the request is asked for again in other words."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    response = agent.respond("i don't know")
    assert isinstance(agent.pending, Reword)
    assert response.text == "No problem. Tell me in one sentence what you need, for example: bring coffee to alice."
    again = agent.respond("no idea")
    assert again.text == response.text


def _at_name_prompt(workspace: Path, **params) -> Agent:
    agent = Agent(workspace, params={**PARAMS, **params})
    user = ScriptedUser()
    agent.start()
    while not isinstance(agent.pending, Augment):
        agent.respond(user.answer(agent.pending))
    return agent


def _people(workspace: Path) -> set[str]:
    return {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}


def test_words_that_are_not_names_are_never_learned(tmp_path: Path) -> None:
    """At "please write their name": "yes?", "no", "to", "please", "nope" are refused (the robot asks
    again); the KB keeps its people. (So is a plain "yes": tests/test_first_mention.py.)"""
    ws = tmp_path / "ws"
    agent = _at_name_prompt(ws, max_name_attempts=100)
    people = _people(ws)
    for text in ["yes?", "no", "to", "please", "nope"]:
        response = agent.respond(text)
        assert isinstance(agent.pending, Augment), text
        assert response.text.startswith("Sorry"), text
        assert not response.learned and _people(ws) == people, text


def test_i_dont_know_at_the_name_prompt_goes_on_without_learning(tmp_path: Path) -> None:
    """"i don't know" when asked for the name: the robot asks once more (the name may come to
    mind); a second "i don't know": nothing is added, the robot says what it can do instead and
    asks on."""
    ws = tmp_path / "ws"
    agent = _at_name_prompt(ws)
    people = _people(ws)
    response = agent.respond("i don't know")
    assert isinstance(agent.pending, Augment) and "name" in response.text and not response.learned
    response = agent.respond("i don't know")
    assert response.text.startswith("I can't take it to someone I don't know")
    assert not response.learned and _people(ws) == people
    assert not isinstance(agent.pending, Augment) or agent.done


def test_bye_at_the_name_prompt_ends_without_learning(tmp_path: Path) -> None:
    """"bye" when asked for the name ends the dialog: goodbye, no report, nothing learned."""
    ws = tmp_path / "ws"
    agent = _at_name_prompt(ws)
    people = _people(ws)
    response = agent.respond("bye")
    assert response.done and response.action == "quit" and response.request is None
    assert not response.learned and _people(ws) == people


def test_help_at_the_name_prompt_asks_for_the_name_again(tmp_path: Path) -> None:
    """"help" when asked for the name: the help line, then the name prompt again; nothing learned."""
    ws = tmp_path / "ws"
    agent = _at_name_prompt(ws)
    response = agent.respond("help")
    assert response.text.startswith("I can do these tasks:")
    assert response.text.endswith("Please write their name so I can learn it.")
    assert isinstance(agent.pending, Augment) and not response.learned


@pytest.mark.parametrize("words", [("bye",), ("help",), ("yes",), ("no",), ("to",), ("please",), ("i", "don't", "know")])
def test_learn_refuses_words_that_are_not_names(tmp_path: Path, words) -> None:
    """Agent.learn itself refuses a control word, a yes/no, a function word or "i don't know"."""
    ws = tmp_path / "ws"
    agent = Agent(ws, params=PARAMS)
    people = _people(ws)
    with pytest.raises(AgentError):
        agent.learn("recipient", " ".join(words), words)
    assert _people(ws) == people


# --------------------------------------------------------------------------- 4. help and bye


def test_help_lists_tasks_items_people_and_asks_again(tmp_path: Path) -> None:
    """"help" at the opening: tasks, items and people the robot knows, then "How can I help you?";
    no turn is spent and nothing is observed."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    response = agent.respond("help")
    assert response.text.startswith("I can do these tasks: ")
    for word in ("delivery", "coffee", "sandwich", "Alice", "Ellen"):
        assert word in response.text
    assert response.text.endswith("How can I help you?")
    assert agent.manager.turn == 0 and response.observations == () and not response.done


@pytest.mark.parametrize("text", ["quit", "bye", "goodbye", "cancel", "stop", "never mind", "exit"])
def test_quit_words_end_the_dialog_politely(tmp_path: Path, text: str) -> None:
    """Each quit word ends the dialog: the goodbye line, no report, nothing learned, no pair stored."""
    ws = tmp_path / "ws"
    agent = Agent(ws, params=PARAMS)
    agent.start()
    agent.respond("bring coffee to alice")
    response = agent.respond(text)
    assert response.done and response.action == "quit"
    assert response.request is None and response.words_learned == () and not response.learned
    assert "Goodbye" in response.text
    assert not (ws / "pairs").exists() or not any((ws / "pairs").iterdir())


def test_chat_ends_on_bye(tmp_path: Path) -> None:
    """`ccgdialog chat`: "bye" ends the chat with exit 0, a goodbye and no report."""
    out, err = io.StringIO(), io.StringIO()
    status = run_chat(workspace=tmp_path / "ws", stdin=io.StringIO("bring coffee to alice\nbye\n"), stdout=out, stderr=err, params=PARAMS)
    text = out.getvalue()
    assert status == 0
    assert "Goodbye" in text and "request: none (you ended the dialog)" in text and "learned:" not in text


# --------------------------------------------------------------------------- 5. weaker evidence


def test_tempered_update_by_hand() -> None:
    """Two states, O(z0) = 0.8 / 0.2, uniform prior: the plain update gives 0.8 / 0.2; at w = 0.5 the
    likelihoods become √0.8 : √0.2 = 2 : 1, so 2/3 and 1/3; at w = 2 they are 0.64 : 0.04 = 16 : 1,
    so 16/17 and 1/17 (two plain answers); at w = 0 the prior stays; above 4 is refused."""
    m = POMDP(("s0", "s1"), ("a",), ("z0", "z1"), (sp.csr_array(np.eye(2)),),
              np.array([[[0.8, 0.2], [0.2, 0.8]]]), np.zeros((1, 2)), 0.95, np.array([0.5, 0.5]))
    prior = np.array([0.5, 0.5])
    assert belief_mod.update(m, prior, 0, 0).tolist() == pytest.approx([0.8, 0.2])
    assert belief_mod.update(m, prior, 0, 0, weight=0.5).tolist() == pytest.approx([2 / 3, 1 / 3])
    assert belief_mod.update(m, prior, 0, 0, weight=2.0).tolist() == pytest.approx([16 / 17, 1 / 17])
    twice = belief_mod.update(m, belief_mod.update(m, prior, 0, 0), 0, 0)
    assert belief_mod.update(m, prior, 0, 0, weight=2.0).tolist() == pytest.approx(twice.tolist())
    assert belief_mod.update(m, prior, 0, 0, weight=0.0).tolist() == pytest.approx([0.5, 0.5])
    with pytest.raises(BeliefError):
        belief_mod.update(m, prior, 0, 0, weight=4.5)


def test_weak_observation_moves_the_belief_less() -> None:
    """An item1 answer at w = 0.5 from the uniform 4 x 4 belief: the likelihood ratio 0.8 : 1/15 = 12
    becomes √12, so P(item1) = √12 / (√12 + 3) = 0.53590 (plain: 12 / 15 = 0.8); two such answers
    are worth one plain one (√12² = 12)."""
    item1 = Observation(D4.ask("item"), D4.value_observation("item", "item1"), weight=0.5)  # type: ignore[arg-type]
    m = manager()
    m.observe([item1])
    assert D4.marginal(m.belief, "item")["item1"] == pytest.approx(math.sqrt(12) / (math.sqrt(12) + 3))
    m.observe([item1])
    assert D4.marginal(m.belief, "item")["item1"] == pytest.approx(0.8)


def test_bad_weight_is_refused() -> None:
    """An observation's weight must be in [0, 4]."""
    with pytest.raises(ValueError):
        Observation(0, 0, weight=4.5)
    with pytest.raises(ValueError):
        Observation(0, 0, weight=-0.1)
    with pytest.raises(ValueError):
        Observation(0, 0, weight=float("nan"))


def _evidence(weak: bool) -> list[Observation]:
    """Item1 and person1 heard so that each marginal reaches 12³ / (12³ + 3) = 0.99827: three plain
    answers each, or, for the item, six answers at w = 0.5 (√12⁶ = 12³). The report of
    <delivery, item1, person1> (probability 0.99827² = 0.99654) is then worth −30 + 60 · 0.99654 =
    29.79 under the report policy, more than any question can be (at most −1 + 0.99 · 30 = 28.7)."""
    ask_i, ask_r = D4.ask("item"), D4.ask("recipient")
    assert ask_i is not None and ask_r is not None
    items = [Observation(ask_i, D4.value_observation("item", "item1"), weight=0.5)] * 6 if weak else [
        Observation(ask_i, D4.value_observation("item", "item1"))] * 3
    return items + [Observation(ask_r, D4.value_observation("recipient", "person1"))] * 3


def test_value_heard_only_through_a_correction_is_confirmed_before_the_report() -> None:
    """The same belief, once from plain answers and once with the item only from weaker ones: the
    first reports, the second asks "Do you want me to deliver item1?" first; after a plain yes it
    reports."""
    plain = manager()
    plain.observe(_evidence(weak=False))
    weak = manager()
    weak.observe(_evidence(weak=True))
    assert np.allclose(plain.belief, weak.belief)
    assert D4.marginal(weak.belief, "item")["item1"] == pytest.approx(12**3 / (12**3 + 3))
    assert isinstance(plain.decide(), Report)
    assert weak.unconfirmed == frozenset({("item", "item1")})
    question = weak.decide()
    assert question == Ask(D4.confirm("item", "item1"), "confirm", "item", "item1")
    weak.observe([Observation(question.action, D4.yes)])
    assert weak.unconfirmed == frozenset()
    assert weak.decide() == Report(D4.report(Request("delivery", "item1", "person1")), Request("delivery", "item1", "person1"))


def test_correction_makes_its_slot_weaker_evidence() -> None:
    """A reading with a correction over the item word ("coffe" read as coffee, no derivation at
    hand): every slot of that reading is weaker (weight 0.5); the same reading without it is plain."""

    def parse(corrections):
        reading = SimpleNamespace(semantics="r", skipped=(), corrections=corrections)
        return SimpleNamespace(text="bring coffe to alice", tokens=("bring", "coffe", "to", "alice"),
                               unknown_words=("coffe",) if corrections else (), readings=(reading,))

    def reader(term):
        return SimpleNamespace(task="delivery", item="coffee", recipient="alice", answer=None, entity=None)

    fix = (SimpleNamespace(start=1, end=2, typed="coffe", read_as="coffee", cost=-0.4),)
    weak = interpret(Reword(True), parse(fix), MODEL, np.random.default_rng(0), read_meaning=reader)
    plain = interpret(Reword(True), parse(()), MODEL, np.random.default_rng(0), read_meaning=reader)
    assert [o.weight for o in weak.observations] == [0.5, 0.5, 0.5]
    assert [o.weight for o in plain.observations] == [1.0, 1.0, 1.0]
    assert "weaker evidence" in weak.note


def test_real_correction_weakens_only_the_corrected_slot(tmp_path: Path) -> None:
    """The parser reads "bring coffe to alice" as coffee through a correction: the item observation
    has weight 0.5 (its derivation leaf is the corrected word), task and recipient weight 1."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    result = agent.grammar.parse("bring coffe to alice", n=5)
    if not getattr(result.readings[0], "corrections", ()):
        pytest.skip("this parser does not correct typos")
    d = agent.manager.dialog
    out = interpret(Reword(True), result, d, agent.rng)
    weights = {d.pomdp.observations[o.observation]: o.weight for o in out.observations}
    assert weights == {"task-delivery": 1.0, "item-coffee": 0.5, "recipient-alice": 1.0}


def test_partial_reading_that_skipped_a_name_is_weaker() -> None:
    """"give alice a coffee" read as coffee with the known word "alice" skipped (no chart to say what
    "alice" names: taken as a word that names an entity): the item observation, and the task
    inferred from it, have weight 0.5."""
    result = SimpleNamespace(text="give alice a coffee", tokens=("give", "alice", "a", "coffee"), unknown_words=("give",),
                             readings=(SimpleNamespace(semantics="coffee", skipped=(0, 1)),))
    out = interpret(Reword(True), result, MODEL, np.random.default_rng(0),
                    read_meaning=lambda t: SimpleNamespace(task=None, item="coffee", recipient=None, answer=None, entity=None))
    assert [(MODEL.pomdp.observations[o.observation], o.weight) for o in out.observations] == [
        ("task-delivery", 0.5), ("item-coffee", 0.5)]


def test_skipping_only_unknown_and_empty_words_is_not_weaker(tmp_path: Path) -> None:
    """"bring coffee to nate": the best reading skips "to" (a word that names no entity) and the unknown
    "nate"; task and item are plain evidence."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    d = agent.manager.dialog
    out = interpret(Reword(True), agent.grammar.parse("bring coffee to nate", n=5), d, agent.rng)
    assert {o.weight for o in out.observations if o.plus_observation is None} == {1.0}
    assert out.weak_slots == ()


# --------------------------------------------------------------------------- 6. the speaker


def test_speaker_reading_names_the_known_speaker() -> None:
    """"get me a coffee" with the session's speaker alice: alice is observed as the recipient."""
    values = SlotValues("delivery", "coffee", None, speaker=True)
    result = interpret_meanings(Reword(True), [("r", values)], MODEL, np.random.default_rng(0), speaker="alice")
    assert (ASK_R, z("recipient", "alice")) in names(result)
    assert not result.needs_speaker


def test_speaker_reading_without_a_speaker_invents_no_recipient() -> None:
    """Without a known speaker the recipient is left open (no random person) and the result asks for the speaker."""
    values = SlotValues("delivery", "coffee", None, speaker=True)
    result = interpret_meanings(Reword(True), [("r", values)], MODEL, np.random.default_rng(0))
    assert names(result) == [(ASK_T, z("task", "delivery")), (ASK_I, z("item", "coffee"))]
    assert result.needs_speaker and not result.random


def test_agent_with_a_speaker_delivers_to_them(tmp_path: Path) -> None:
    """Agent(speaker="Alice"): "get me a coffee" observes alice as the recipient."""
    agent = Agent(tmp_path / "ws", params=PARAMS, speaker="Alice")
    assert agent.speaker == "alice"
    agent.start()
    response = agent.respond("get me a coffee")
    assert ("ask-recipient", "recipient-alice") in response.observations


def test_agent_without_a_speaker_asks_who_is_talking(tmp_path: Path) -> None:
    """Agent(): "get me a coffee" gets "Who are you?"; the answer "alice" is the recipient and the speaker."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    response = agent.respond("get me a coffee")
    assert response.text == "Who are you?" and response.action == "ask-speaker"
    assert isinstance(agent.pending, SpeakerQuestion)
    assert not any(a == "ask-recipient" for a, _ in response.observations)
    answer = agent.respond("alice")
    assert ("ask-recipient", "recipient-alice") in answer.observations
    assert agent.speaker == "alice"


@pytest.mark.parametrize("line", ["i am alice", "I'm Alice", "im alice", "my name is alice", "this is alice", "it's me, alice", "call me alice"])
def test_a_self_introduction_names_the_speaker(tmp_path: Path, line: str) -> None:
    """The usual ways to say who one is, answering "Who are you?", make alice the speaker and the
    recipient of "get me a coffee" (at full weight: the introduction words are grammar, not noise)."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    agent.respond("get me a coffee")
    answer = agent.respond(line)
    assert agent.speaker == "alice"
    assert ("ask-recipient", "recipient-alice") in answer.observations
    assert "weaker" not in answer.note and "unknown words" not in answer.note


def test_yes_to_who_are_you_asks_again_and_observes_nothing(tmp_path: Path) -> None:
    """ "yes" to "Who are you?" names nobody: the robot asks again, saying it needs a name, and the
    recipient marginal is unchanged (no random person). A second yes goes on with the dialog."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    agent.respond("get me a coffee")
    d = agent.manager.dialog
    before = d.marginal(agent.manager.belief, "recipient")
    answer = agent.respond("yes")
    assert answer.text == "Sorry, I need your name. Who are you?"
    assert answer.observations == ()
    assert isinstance(agent.pending, SpeakerQuestion)
    assert d.marginal(agent.manager.belief, "recipient") == pytest.approx(before)
    again = agent.respond("yes")
    assert not isinstance(agent.pending, SpeakerQuestion) and again.observations == ()


def test_yes_to_how_can_i_help_asks_for_the_request_again(tmp_path: Path) -> None:
    """ "yes" to "How can I help you?": nothing is observed and the robot asks for the request in
    other words, saying a yes does not tell it."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    before = agent.manager.belief.copy()
    answer = agent.respond("yes")
    assert answer.observations == ()
    assert answer.text.startswith("Sorry, a yes or no does not tell me that.")
    assert "for example" in answer.text
    assert np.allclose(agent.manager.belief, before)


@pytest.mark.parametrize("speaker", ["zed", "kitchen"])
def test_unknown_speaker_is_refused(tmp_path: Path, speaker: str) -> None:
    """A speaker the KB does not know as a person (a stranger, a room) is an error that names the
    known people and no room."""
    with pytest.raises(AgentError, match="alice") as caught:
        Agent(tmp_path / "ws", params=PARAMS, speaker=speaker)
    assert "kitchen" not in str(caught.value).split("known people:")[1]


def test_chat_speaker_option(tmp_path: Path) -> None:
    """`ccgdialog chat --speaker alice`: "get me a coffee" needs no "Who are you?"; an unknown speaker exits 2."""
    out, err = io.StringIO(), io.StringIO()
    run_chat(workspace=tmp_path / "ws", stdin=io.StringIO("get me a coffee\nbye\n"), stdout=out, stderr=err,
             params=PARAMS, speaker="alice")
    assert "Who are you?" not in out.getvalue()
    status = run_chat(workspace=tmp_path / "ws", stdin=io.StringIO(""), stdout=io.StringIO(), stderr=err, params=PARAMS, speaker="zed")
    assert status == 2 and "unknown speaker" in err.getvalue()


def test_scripted_user_says_who_they_are() -> None:
    """The demo user answers "Who are you?" with their name."""
    assert ScriptedUser(speaker="Bob").answer(SpeakerQuestion()) == "I am Bob."


def test_the_same_wh_question_twice_in_a_row_is_put_another_way(tmp_path) -> None:
    """When the robot asks the same wh-question again right after it was answered, it says it in other
    words (the nlg.yaml ask_again line) instead of repeating itself word for word."""
    from dialog.agent import Agent
    from dialog.manager import Ask

    agent = Agent(tmp_path / "ws", params={"policy": "report"})
    agent.start()
    ask_item = next(a for a in agent.manager.dialog.action_info if a.kind == "ask" and a.slot == "item")
    agent._pending = Ask(agent.manager.dialog.pomdp.actions.index(ask_item.name), "ask", "item", None)
    agent.manager.decide = lambda: agent._pending  # type: ignore[method-assign]
    text = agent._next()
    assert text == agent.templates.data["ask_again"]["item"]


@pytest.mark.parametrize("line", ["get a croissant for hiroshi", "could u get a croissant for hiroshi", "bring a latte to priya"])
def test_a_request_with_two_unknown_names_keeps_both(tmp_path: Path, line: str) -> None:
    """A delivery whose item and person are both unknown is read as a delivery whose unknown words
    name the item and the recipient ("get ... for" is no navigation: that is "get to"), so both
    unknown marginals of b+ rise."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    k = agent.manager.knowledge
    def unknown() -> tuple[float, float]:
        return k.unknown_item_marginal(agent.manager.belief_plus), k.unknown_recipient_marginal(agent.manager.belief_plus)

    before = unknown()
    response = agent.respond(line)
    assert "navigation" not in response.note
    assert "the unknown words name the item and the recipient" in response.note
    after = unknown()
    assert after[0] > before[0] + 0.3 and after[1] > before[1] + 0.3


@pytest.mark.parametrize("weight", [2.0, 3.0])
def test_typed_weight_is_a_power_of_the_likelihood(tmp_path: Path, weight: float) -> None:
    """typed_weight w: "bring coffee to alice" read in full moves the odds of coffee against apple
    (two items of the same tasks, equal under the uniform prior) to the w-th power of their odds
    at w = 1, as if the answer had been heard w times; a typo-corrected word stays weaker evidence."""
    def odds(w: float, line: str) -> float:
        # without the belief mix, whose uniform share after each update is no power of anything
        agent = Agent(tmp_path / f"ws{w}", params={**PARAMS, "typed_weight": w, "manager": {"belief_mix": 0.0}})
        agent.start()
        agent.respond(line)
        items = agent.manager.dialog.marginal(agent.manager.belief, "item")
        return items["coffee"] / items["apple"]

    plain = odds(1.0, "bring coffee to alice")
    assert plain > 1.5
    assert odds(weight, "bring coffee to alice") == pytest.approx(plain**weight, rel=1e-9)
    # "cofee" is corrected: weaker evidence (w = 0.5) whatever typed_weight says
    assert odds(weight, "bring cofee to alice") == pytest.approx(plain**0.5, rel=1e-9)


# --------------------------------------------------------------------------- 7. questions that say what was heard


def test_a_wh_question_names_the_value_heard() -> None:
    """ask_heard: the item question names the item heard ("Should I bring the coke, or another
    item?"); a room heard as the destination of a delivery gets the room line; without a heard
    value the plain question is asked."""
    from dialog.nlg import Templates

    t = Templates.load(kinds={"kitchen": "room", "coke": "item", "delivery": "task"})
    item = Ask(0, "ask", "item", None)
    recipient = Ask(1, "ask", "recipient", None)
    assert t.question(item, "delivery", heard="coke") == "Should I bring the coke, or another item?"
    assert t.question(recipient, "delivery", heard="kitchen") == "Should I bring it to the kitchen, or somewhere else?"
    assert t.question(item, "delivery") == "What item should I bring?"


def test_the_agent_names_a_value_only_once_it_is_likely(tmp_path: Path) -> None:
    """The agent's heard value is the slot's top value when it holds at least ask_heard_min of the
    belief: coffee after one plain "coffee" answer on the default domain (well above 0.5), nothing
    at the uniform start or with ask_heard_min above 1."""
    agent = Agent(tmp_path / "ws", params={**PARAMS, "typed_weight": 1.0})
    d = agent.manager.dialog
    ask_item = Ask(d.ask("item"), "ask", "item", None)  # type: ignore[arg-type]
    assert agent._heard(ask_item) is None
    agent.manager.observe([Observation(d.ask("item"), d.value_observation("item", "coffee"))])  # type: ignore[arg-type]
    assert d.marginal(agent.manager.belief, "item")["coffee"] > 0.5
    assert agent._heard(ask_item) == "coffee"
    never = Agent(tmp_path / "ws2", params={**PARAMS, "typed_weight": 1.0, "ask_heard_min": 1.01})
    never.manager.observe([Observation(d.ask("item"), d.value_observation("item", "coffee"))])  # type: ignore[arg-type]
    assert never._heard(ask_item) is None


# --------------------------------------------------------------------------- 8. answers to "Is that right?"


def test_restating_the_request_at_the_report_check_is_no_yes(tmp_path: Path) -> None:
    """ "bring coffee to alice" again to "I will bring the coffee to Alice. Is that right?" is no yes
    (only a yes word is): the robot asks for a yes or no, and a yes then confirms."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    agent.respond("bring coffee to alice")
    assert isinstance(agent.pending, ReportCheck)
    response = agent.respond("bring coffee to alice")
    assert not response.done and not agent.confirmed and isinstance(agent.pending, ReportCheck)
    response = agent.respond("yes")
    assert response.done and response.confirmed and response.request == Request("delivery", "coffee", "alice")


def test_another_request_at_the_report_check_is_a_no_with_a_correction(tmp_path: Path) -> None:
    """ "bring coffee to bob" to the report of coffee for alice: not confirmed, the dialog goes on
    with bob heard as the recipient."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    agent.respond("bring coffee to alice")
    assert isinstance(agent.pending, ReportCheck)
    response = agent.respond("bring coffee to bob")
    assert not response.done and not agent.confirmed
    assert ("ask-recipient", "recipient-bob") in response.observations


def test_no_yes_or_no_at_the_report_check_ends_the_dialog_unconfirmed(tmp_path: Path) -> None:
    """Answers that are no yes or no to "Is that right?" get "Please just say yes or no." and, after
    max_name_attempts of them in a row, the dialog ends with nothing done and nothing kept (it used
    to ask forever)."""
    agent = Agent(tmp_path / "ws", params={**PARAMS, "max_name_attempts": 3})
    agent.start()
    agent.respond("bring coffee to alice")
    texts = [agent.respond("hmm blorp").text for _ in range(3)]
    assert texts[0].startswith("Please just say yes or no.") and texts[1].startswith("Please just say yes or no.")
    assert agent.done and not agent.confirmed
    assert texts[2] == "I am not sure that is what you want, so I will not do it. Goodbye."


# --------------------------------------------------------------------------- 9. names in longer answers


@pytest.mark.parametrize(
    ("answer", "name"),
    [
        ("i don't know how you spell it, croissant", "croissant"),
        ("croissant, a french pastry with lots of butter", "croissant"),
        ("Priya, I think", "Priya"),
        ("priya, with a y", "priya"),
        ("priya i guess", "priya"),
        ("her name is Priya", "Priya"),
    ],
)
def test_a_name_is_found_in_a_longer_answer(answer: str, name: str) -> None:
    """The name prompt takes the name from an answer with a comma (the first part, else the last;
    never a lone letter: "with a y") and without hedges ("i think", "i guess"), when the answer as
    a whole is no name."""
    from dialog.agent import extract_name, load_agent_params

    p = load_agent_params()
    vocabulary = frozenset(Agent(tempfile.mkdtemp(), params=PARAMS).grammar.words())
    found = extract_name(answer, p.name_fillers, p.name_trailers, p.max_name_words, vocabulary)
    assert found is not None and found[0] == name


def _at_the_name_prompt(workspace: Path, first: str, item: str, person: str) -> Agent:
    """An agent after ``first`` and truthful answers, stopped at its first name prompt."""
    agent = Agent(workspace, params=PARAMS)
    user = ScriptedUser("delivery", item, person)
    agent.start()
    agent.respond(first)
    for _ in range(10):
        if isinstance(agent.pending, Augment):
            break
        agent.respond(user.answer(agent.pending))  # type: ignore[arg-type]
    assert isinstance(agent.pending, Augment)
    return agent


def test_a_person_named_in_lower_case_is_kept_capitalised(tmp_path: Path) -> None:
    """ "nate" at the person prompt is learned as Nate (identifier nate); an item keeps the
    spelling it was given ("latte")."""
    agent = _at_the_name_prompt(tmp_path / "ws", "bring coffee to nate", "coffee", "nate")
    assert agent.pending.kind == "recipient"  # type: ignore[union-attr]
    response = agent.respond("nate")
    assert response.text.startswith("Thank you, now I know Nate.")
    assert [(l.identifier, l.surface) for l in agent.learned] == [("nate", "Nate")]
    other = _at_the_name_prompt(tmp_path / "ws2", "bring a latte to bob", "latte", "bob")
    assert other.pending.kind == "item"  # type: ignore[union-attr]
    other.respond("latte")
    assert [(l.identifier, l.surface) for l in other.learned] == [("latte", "latte")]
