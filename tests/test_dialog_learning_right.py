"""Knowledge that grows right: two unknowns in one request, evidence that outlives an augmentation,
names at the name prompt, learning only from confirmed outcomes, reproducible dialogs."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dialog.experiments.demo import ScriptedUser
from dialog.agent import Agent, ReportCheck
from dialog.manager import Augment
from kb import KnowledgeBase
from kb.request import Request
from lexicon.grammar import workspace_lexicon
from lexicon.reading import read_meaning

#: The instant report policy (no solving): these tests are about the agent, not the solver.
PARAMS = {"policy": "report"}
LATTE_FOR_PRIYA = Request("delivery", "latte", "priya")


def play(agent: Agent, user: ScriptedUser, limit: int = 40) -> list:
    """Run a whole dialog with ``user``; return the responses."""
    agent.start()
    responses = []
    while not agent.done and len(responses) < limit:
        assert agent.pending is not None
        responses.append(agent.respond(user.answer(agent.pending)))
    return responses


def until(agent: Agent, user: ScriptedUser, wanted: type, limit: int = 40) -> None:
    """Answer as ``user`` until the agent waits for an answer to a ``wanted`` (e.g. Augment)."""
    if not agent.turns:
        agent.start()
    for _ in range(limit):
        if isinstance(agent.pending, wanted):
            return
        assert not agent.done, "the dialog ended first"
        agent.respond(user.answer(agent.pending))
    raise AssertionError(f"never asked a {wanted.__name__}")


def entities(workspace: Path, kind: str) -> set[str]:
    return {e.identifier for e in KnowledgeBase(workspace).entities(kind)}


def meaning_of(workspace: Path, text: str) -> Request | None:
    result = workspace_lexicon(workspace).parse(text)
    if result.unknown_words or result.best is None:
        return None
    m = read_meaning(result.best.semantics)
    return Request(m.task, m.item, m.recipient)


# --------------------------------------------------------------------------- 1. two unknowns


@pytest.mark.parametrize("seed", range(10))
def test_latte_for_priya_both_unknown(tmp_path: Path, seed: int) -> None:
    """"bring a latte to priya" with neither known: the robot learns both names in one dialog, reports
    <delivery, latte, priya>, the yes keeps them, and a later agent parses the request whole."""
    ws = tmp_path / "ws"
    responses = play(Agent(ws, seed=seed, params=PARAMS), ScriptedUser("delivery", "latte", "Priya"))
    last = responses[-1]
    assert last.done and last.confirmed and last.request == LATTE_FOR_PRIYA
    assert {(lr.kind, lr.identifier) for lr in last.learned} == {("recipient", "priya"), ("item", "latte")}
    assert {"augment-recipient", "augment-item"} <= {r.action for r in responses}
    assert "priya" in entities(ws, "recipient") and "latte" in entities(ws, "item")
    assert meaning_of(ws, "bring a latte to priya") == LATTE_FOR_PRIYA


def test_the_both_unknown_state_is_where_the_first_request_goes(tmp_path: Path) -> None:
    """After "bring a latte to priya" b+ gives the (delivery, UNKNOWN, UNKNOWN) state more mass than
    any other state (ẑ^I and ẑ^R both point at it)."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    agent.respond("bring a latte to priya")
    k = agent.manager.knowledge
    best = int(agent.manager.belief_plus.argmax())
    assert k.request_of(best) == Request("delivery", "UNKNOWN", "UNKNOWN")


# --------------------------------------------------------------------------- 2. evidence, not random draws


def test_a_random_draw_does_not_outlive_the_augmentation(tmp_path: Path) -> None:
    """"a latte" to "What item should I bring?" (no reading: the paper's random item) stirs b; once latte
    is learned, b is rebuilt from the real answers only: no known item keeps the random draw's mass,
    and latte, the name just learned from the unknown word of those answers, is the top item."""
    ws = tmp_path / "ws"
    # typed answers at the model's own weight: the dialog then reaches the random draw this test is about
    agent = Agent(ws, seed=1, params={**PARAMS, "typed_weight": 1.0})
    user = ScriptedUser("delivery", "latte", "Bob")
    until(agent, user, Augment)
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "item"
    drawn = [o for o in agent.manager.evidence
             if o.weight > 0.0 and o.observation.slot == "item" and o.observation.value not in (None, "UNKNOWN")]
    assert not drawn  # a random draw is kept only for the unknown word it carried, at weight 0 for b
    agent.respond("It is latte.")
    d = agent.manager.dialog
    items = d.marginal(agent.manager.belief, "item")
    assert max(items, key=items.get) == "latte"
    others = sorted(v for k, v in items.items() if k != "latte")
    assert others[-1] - others[0] < 1e-9  # the known items are where the evidence leaves them: all alike


def test_unknown_word_to_a_confirming_question_is_only_knowledge_evidence(tmp_path: Path) -> None:
    """"priya" to "Is this delivery for Alice?" changes no dialog belief (no random yes or no), only b+.
    (Typed answers at the model's own weight, so the robot asks a confirming question at all.)"""
    agent = Agent(tmp_path / "ws", params={**PARAMS, "typed_weight": 1.0})
    agent.start()
    agent.respond("bring coffee to alice")
    for _ in range(20):
        if agent.pending is not None and getattr(agent.pending, "kind", None) == "confirm":
            break
        assert not agent.done
        agent.respond("bring coffee to alice")
    assert getattr(agent.pending, "kind", None) == "confirm"
    before = agent.manager.belief.copy()
    plus_before = agent.manager.trigger_state().unknown_recipient
    response = agent.respond("priya")
    assert (agent.manager.belief == before).all()
    assert all("(b+ only)" in z for _, z in response.observations)
    if agent.pending is not None and getattr(agent.pending, "slot", None) == "recipient":
        assert agent.manager.trigger_state().unknown_recipient > plus_before


def test_no_drift_after_i_dont_know_at_the_name_prompt(tmp_path: Path) -> None:
    """The reported story: "i don't know" (twice) at the person prompt, then "priya" to every confirming
    question: the robot never reports alice (or anyone) without a yes; it asks for the name again.
    (Typed answers at the model's own weight: the story's path.)"""
    ws = tmp_path / "ws"
    agent = Agent(ws, params={**PARAMS, "typed_weight": 1.0})
    agent.start()
    agent.respond("bring a latte to priya")
    for _ in range(30):
        if agent.done:
            break
        pending = agent.pending
        if isinstance(pending, Augment) and pending.kind == "recipient" and not any(
            t.get("note", "").startswith("not a name: you do not know") for t in agent.turns
        ):
            agent.respond("i don't know")
            agent.respond("i don't know")
            continue
        if isinstance(pending, Augment):
            agent.respond("It is latte." if pending.kind == "item" else "her name is Priya")
            continue
        if isinstance(pending, ReportCheck):
            assert pending.request == LATTE_FOR_PRIYA
            agent.respond("yes")
            continue
        agent.respond("priya" if getattr(pending, "slot", None) == "recipient" else "a latte")
    assert agent.done and agent.confirmed and agent.turns[-1]["request"] == str(LATTE_FOR_PRIYA)


# --------------------------------------------------------------------------- 3. names at the prompt

NAMES = [
    # (answer at "Please write their name", the identifier learned)
    ("Priya", "priya"),
    ("her name is Priya", "priya"),
    ("His name is Priya.", "priya"),
    ("oh ok, his name is Priya", "priya"),
    ("yes, her name is Priya", "priya"),
    ("it is called Priya", "priya"),
    ("it's Priya", "priya"),
    ("Priya please", "priya"),
    ("call her Priya", "priya"),
]

REFUSED = [
    # (answer, fragment of the robot's reason); nothing is learned and the name is asked again
    ("the", "I use in requests"),
    ("to", "I use in requests"),
    ("yes?", "yes or no"),  # a plain "yes" too (tests/test_first_mention.py)
    ("nope", "yes or no"),
    ("um", "not a name"),
    ("hello", "greeting"),
    ("good morning", "greeting"),
    ("coffee", "coffee is an item I know, not a person"),
    ("no idea", "If you can, please write the person's name"),
    ("i don't know", "If you can, please write the person's name"),
]


def at_person_prompt(workspace: Path) -> Agent:
    agent = Agent(workspace, params={**PARAMS, "max_name_attempts": 5})
    until(agent, ScriptedUser("delivery", "coffee", "Priya"), Augment)
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "recipient"
    return agent


@pytest.mark.parametrize(("answer", "identifier"), NAMES)
def test_names_at_the_prompt(tmp_path: Path, answer: str, identifier: str) -> None:
    """The name in the answers people give at the name prompt is learned, fillers stripped."""
    ws = tmp_path / "ws"
    agent = at_person_prompt(ws)
    response = agent.respond(answer)
    assert [(lr.kind, lr.identifier) for lr in response.learned] == [("recipient", identifier)]


@pytest.mark.parametrize(("answer", "fragment"), REFUSED)
def test_not_names_at_the_prompt(tmp_path: Path, answer: str, fragment: str) -> None:
    """Function and grammar words, yes/no, fillers, greetings, refusals and a known item are refused with
    the reason; the name is asked again and the KB keeps its people."""
    ws = tmp_path / "ws"
    agent = at_person_prompt(ws)
    people = entities(ws, "recipient")
    response = agent.respond(answer)
    assert fragment in response.text, response.text
    assert isinstance(agent.pending, Augment) and not response.learned
    assert entities(ws, "recipient") == people


def test_a_known_person_at_the_person_prompt_is_the_answer(tmp_path: Path) -> None:
    """"bob" at the person prompt for the unknown "priya": the robot already knows him, so it asks
    whether 'priya' is another word for Bob; "no": nothing is learned, bob is observed as the answer."""
    ws = tmp_path / "ws"
    agent = at_person_prompt(ws)
    people = entities(ws, "recipient")
    asked = agent.respond("his name is Bob")
    assert asked.text == "Is 'priya' another word for Bob?"
    response = agent.respond("no")
    assert response.text.startswith("All right, Bob then.")
    assert not response.learned and entities(ws, "recipient") == people
    assert ("ask-recipient", "recipient-bob") in response.observations


def test_a_person_at_the_item_prompt_is_not_learned_as_an_item(tmp_path: Path) -> None:
    """"alice" when the item's name is asked: she is a person the robot knows; it says so and asks again."""
    ws = tmp_path / "ws"
    agent = Agent(ws, params=PARAMS)
    until(agent, ScriptedUser("delivery", "latte", "Bob"), Augment)
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "item"
    items = entities(ws, "item")
    response = agent.respond("alice")
    assert "Alice is a person I know, not an item" in response.text
    assert isinstance(agent.pending, Augment) and entities(ws, "item") == items


def test_giving_up_politely_after_the_attempts(tmp_path: Path) -> None:
    """After max_name_attempts unusable answers the robot goes on without the name."""
    ws = tmp_path / "ws"
    agent = Agent(ws, params={**PARAMS, "max_name_attempts": 2})
    until(agent, ScriptedUser("delivery", "coffee", "Priya"), Augment)
    agent.respond("no")
    response = agent.respond("the")
    assert response.text.startswith("No problem, let us go on without it.")
    assert not isinstance(agent.pending, Augment) and not response.learned


# --------------------------------------------------------------------------- 4. confirmed outcomes


def test_the_report_asks_is_that_right(tmp_path: Path) -> None:
    """The report ends with "Is that right?" and the dialog is not over; "yes" ends it confirmed."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    until(agent, ScriptedUser("delivery", "coffee", "Bob"), ReportCheck)
    said = agent.turns[-1]["robot"]
    assert said.endswith("I will bring the coffee to Bob. Is that right?") and not agent.done
    response = agent.respond("yes")
    assert response.done and response.confirmed and response.request == Request("delivery", "coffee", "bob")
    assert agent.turns[-1]["confirmed"] is True


def test_no_reopens_the_dialog(tmp_path: Path) -> None:
    """"no" to "Is that right?": the dialog goes on (a question, not an end); the reported request has
    lost belief and its values must be confirmed before they are reported again."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    until(agent, ScriptedUser("delivery", "coffee", "Bob"), ReportCheck)
    check = agent.pending
    assert isinstance(check, ReportCheck)
    m = agent.manager
    s = m.dialog.state_index(check.request)
    before = float(m.belief[s])
    response = agent.respond("no")
    assert not response.done and not agent.done and not m.done
    assert float(m.belief[s]) < before
    assert not isinstance(agent.pending, ReportCheck)
    assert {("item", "coffee"), ("recipient", "bob")} <= m.unconfirmed | m.confirmed


def test_no_with_a_correction_is_heard(tmp_path: Path) -> None:
    """"no, it is for alice" to "Is that right?" reopens the dialog and observes alice."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    until(agent, ScriptedUser("delivery", "coffee", "Bob"), ReportCheck)
    response = agent.respond("no, it is for alice")
    assert not response.done
    assert ("ask-recipient", "recipient-alice") in response.observations


def test_nothing_is_kept_from_an_unconfirmed_dialog(tmp_path: Path) -> None:
    """Priya and latte are learned mid-dialog; the user says "no" to the report and then "bye": both
    are removed from the KB and the lexicon again, no pair is stored, and the chat output says so."""
    ws = tmp_path / "ws"
    agent = Agent(ws, params=PARAMS)
    user = ScriptedUser("delivery", "latte", "Priya")
    until(agent, user, ReportCheck)
    assert {lr.identifier for lr in agent.learned} == {"priya", "latte"}
    agent.respond("no")
    response = agent.respond("bye")
    assert response.done and not response.confirmed
    assert {lr.identifier for lr in response.undone} == {"priya", "latte"} and not response.learned
    assert "priya" not in entities(ws, "recipient") and "latte" not in entities(ws, "item")
    assert set(workspace_lexicon(ws).parse("bring a latte to priya").unknown_words) == {"latte", "priya"}
    assert not (ws / "pairs").exists() or not any(p.stat().st_size for p in (ws / "pairs").iterdir() if p.is_file())
    final = json.loads(agent.transcript_path.read_text().splitlines()[-1])
    assert final["confirmed"] is False and set(final["undone"]) == {"priya", "latte"}
    # and the next agent starts from the KB as it was
    assert meaning_of(ws, "bring a latte to priya") is None


def test_without_the_check_only_a_dialog_confirmed_slot_by_slot_is_kept(tmp_path: Path) -> None:
    """confirm_report off: the report ends the dialog; Nate, learned in it, is kept only when every slot
    was confirmed with a yes. Here the report comes without a yes to each slot: Nate is removed."""
    ws = tmp_path / "ws"
    agent = Agent(ws, params={**PARAMS, "confirm_report": False})
    responses = play(agent, ScriptedUser("delivery", "coffee", "Nate"))
    last = responses[-1]
    assert last.done and last.request == Request("delivery", "coffee", "nate")
    confirmed = agent.manager.confirmed
    every = all((slot, getattr(last.request, slot)) in confirmed for slot in ("task", "item", "recipient"))
    assert last.confirmed == every
    if every:
        assert "nate" in entities(ws, "recipient")
    else:
        assert [lr.identifier for lr in last.undone] == ["nate"] and "nate" not in entities(ws, "recipient")


def test_confirm_report_is_a_parameter(tmp_path: Path) -> None:
    """The shipped agent.yaml turns the check on; AgentParams can turn it off."""
    from dialog.agent import load_agent_params

    assert load_agent_params().confirm_report is True
    assert load_agent_params({"confirm_report": False}).confirm_report is False


# --------------------------------------------------------------------------- 5. reproducible dialogs


def _transcript(workspace: Path, seed: int) -> list[tuple[str, str, tuple]]:
    agent = Agent(workspace, seed=seed, params={"solve_iterations": 2, "augment_solve_iterations": 2})
    responses = play(agent, ScriptedUser("delivery", "coffee", "Nate"))
    return [(t.get("user", ""), t["robot"], tuple(map(tuple, t.get("observations", [])))) for t in agent.turns] + [
        ("", str(responses[-1].request), ())
    ]


def test_counted_solves_give_the_same_dialog_twice(tmp_path: Path) -> None:
    """Two fresh workspaces, the same seed and answers, counted solves (initial and after learning
    Nate): the same dialog, line for line and observation for observation."""
    first = _transcript(tmp_path / "a", seed=3)
    second = _transcript(tmp_path / "b", seed=3)
    assert first == second


def test_counted_solving_is_the_default() -> None:
    """The shipped parameters solve by counted trials; the time limits are only caps."""
    from dialog.agent import load_agent_params

    p = load_agent_params()
    assert p.solve_iterations is not None and p.solve_iterations > 0
    assert p.manager.augment_belief == "evidence" and p.manager.confirm_random


def test_help_at_is_that_right_asks_it_again(tmp_path: Path) -> None:
    """"help" at "Is that right?": the help line, then the report and the question again."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    until(agent, ScriptedUser("delivery", "coffee", "Bob"), ReportCheck)
    response = agent.respond("help")
    assert response.text.endswith("I will bring the coffee to Bob. Is that right?") and not response.done
    assert isinstance(agent.pending, ReportCheck)
    assert agent.respond("yes").confirmed


def test_a_greeting_is_greeted_back(tmp_path: Path) -> None:
    """"hello" to "How can I help you?" is no request: a greeting back and the question again, no belief change."""
    agent = Agent(tmp_path / "ws", params=PARAMS)
    agent.start()
    before = agent.manager.belief.copy()
    response = agent.respond("hello")
    assert response.text == "Hello! How can I help you?" and not response.observations
    assert (agent.manager.belief == before).all()


def test_a_solve_stopped_by_the_safety_cap_says_so(tmp_path: Path) -> None:
    """Counted solving with a cap too short for the trials: the policy's origin names the cap."""
    agent = Agent(tmp_path / "ws", params={"solve_iterations": 10_000, "solve_seconds": 0.5, "knowledge_solve_seconds": 0})
    assert "safety cap" in agent.policy_origin and "of 10000 trials" in agent.policy_origin


def test_a_name_the_confirmed_request_does_not_hold_is_taken_back(tmp_path: Path) -> None:
    """"bring coffee to nate", "Priya" at the name prompt (learned), then "no, it is for bob" and the
    report for Bob confirmed: nobody confirmed Priya, so she leaves the KB and the lexicon again, and
    "nate" is not learned as a word for Bob."""
    from lexicon.grammar import workspace_lexicon

    ws = tmp_path / "ws"
    agent = Agent(ws, seed=0, params={"transcript": False, "policy": "report"})
    agent.start()
    agent.respond("bring coffee to nate")
    assert agent.respond("Priya").text.startswith("Thank you, now I know Priya.")
    assert "priya" in entities(ws, "recipient")
    assert agent.respond("no, it is for bob").text == "I will bring the coffee to Bob. Is that right?"
    final = agent.respond("yes")
    assert final.done and final.confirmed and final.request == Request("delivery", "coffee", "bob")
    assert [lr.identifier for lr in final.undone] == ["priya"] and final.learned == ()
    assert "priya" not in entities(ws, "recipient")
    assert workspace_lexicon(ws).parse("bring coffee to priya").unknown_words == ("priya",)
    assert workspace_lexicon(ws).parse("bring coffee to nate").unknown_words == ("nate",)


@pytest.mark.parametrize("answer", ["i refuse", "someone else", "forget it", "help"])
def test_refusals_at_the_name_prompt_are_no_names(tmp_path: Path, answer: str) -> None:
    """No name is learned from a refusal; "forget it" ends the dialog, "help" lists what the robot knows."""
    agent = Agent(tmp_path / "ws", seed=0, params={"transcript": False, "policy": "report"})
    agent.start()
    agent.respond("bring coffee to nate")
    reply = agent.respond(answer)
    expected = {"forget it": "All right, I will not do anything.", "help": "I can do these tasks"}
    assert reply.text.startswith(expected.get(answer, "Sorry, I cannot learn that as a name")), reply.text
    assert not agent.learned


def test_a_request_naming_a_known_person_at_the_name_prompt_is_that_person(tmp_path: Path) -> None:
    """"forget it, bring it to carol instead": no 'Forget' is learned; the robot asks about the word it
    did not know and, told no, takes Carol."""
    agent = Agent(tmp_path / "ws", seed=0, params={"transcript": False, "policy": "report"})
    agent.start()
    agent.respond("bring coffee to nate")
    assert agent.respond("forget it, bring it to carol instead").text == "Is 'nate' another word for Carol?"
    reply = agent.respond("no")
    assert reply.text == "All right, Carol then. I will bring the coffee to Carol. Is that right?"
    assert not agent.learned


def test_a_name_said_back_is_in_letters_and_no_known_possessive(tmp_path: Path) -> None:
    """"pls take me 2 ellens office": the robot does not say "2 Ellens" back, so a plain yes teaches nothing."""
    agent = Agent(tmp_path / "ws", seed=0, params={"transcript": False, "policy": "report"})
    agent.start()
    reply = agent.respond("pls take me 2 ellens office")
    assert "2 Ellens" not in reply.text
    if reply.action.startswith("augment"):
        assert agent.respond("yes").text.startswith("Sorry, I cannot learn that as a name")
    assert not agent.learned
