"""The agent learns new ways to refer to known things from its own dialogs (issue 7 in the agent)."""

from __future__ import annotations

from pathlib import Path

import pytest

from dialog import Agent
from dialog.agent import Response, WordCheck
from kb import Request
from lexicon import workspace_lexicon
from lexicon.grammar import workspace_lexicon_dir
from lexicon.learn import read_learned
from lexicon.reading import read_meaning

PARAMS = {"policy": "report"}


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """A fresh workspace."""
    return tmp_path / "ws"


def _talk(agent: Agent, answers: dict[str, str], first: str, max_turns: int = 20) -> Response:
    """Answer each question by the kind of action asked, until the dialog ends."""
    agent.start()
    response = agent.respond(first)
    for _ in range(max_turns):
        if response.done:
            return response
        kind = response.action.split("-")[0]
        slot = response.action.split("-")[1] if "-" in response.action else ""
        if kind == "report":
            line = "yes"  # "I will bring the coffee to bob. Is that right?"
        elif kind == "ask" and slot == "alias":
            line = "no"  # "Is 'java' another word for coffee?": left to what the dialog teaches
        elif kind == "ask":
            line = answers[slot]
        elif kind == "confirm":
            value = response.action.split("-", 2)[2]
            line = "yes" if value in answers.values() or value == answers.get("task") else "no"
        else:
            # asked to reword, the user says it again; asked for a name, the thing they meant
            line = answers.get(slot, first)
        response = agent.respond(line)
    raise AssertionError("the dialog did not end")


ANSWERS = {"task": "bring it", "item": "coffee", "recipient": "bob"}


def _until_word_check(agent: Agent, first: str) -> Response:
    """Talk as in :func:`_talk` until the robot asks about a word (or the dialog ends)."""
    agent.start()
    response = agent.respond(first)
    for _ in range(20):
        if response.done or isinstance(agent.pending, WordCheck):
            return response
        kind, _, rest = response.action.partition("-")
        if kind == "report":
            line = "yes"
        elif kind == "ask":
            line = ANSWERS[rest]
        elif kind == "confirm":
            line = "yes" if rest.split("-", 1)[1] in ANSWERS.values() or rest.split("-", 1)[1] == "delivery" else "no"
        elif kind == "reword":
            line = "please bring a coffee to bob"  # the request again, in words the robot knows
        else:
            raise AssertionError(f"unexpected question {response.action}: {response.text}")
        response = agent.respond(line)
    raise AssertionError("the dialog did not end")


def _meaning(workspace: Path, text: str) -> tuple[str | None, str | None, str | None]:
    result = workspace_lexicon(workspace).parse(text)
    assert result.best is not None
    m = read_meaning(result.best.semantics)
    return m.task, m.item, m.recipient


def test_a_confirmed_dialog_asks_about_its_new_word_and_a_yes_keeps_it(workspace: Path) -> None:
    """"ferry bob a coffee" (ferry unknown) is confirmed as <delivery, coffee, bob>; the robot then asks
    "I did not know 'ferry'. Does it mean bring?" (nlg.yaml word_check with the delivery gloss);
    the yes ends the dialog with the same request and ferry parses from then on."""
    assert workspace_lexicon(workspace).parse("ferry bob a coffee").unknown_words == ("ferry",)
    agent = Agent(workspace, params=PARAMS)
    asked = _until_word_check(agent, "ferry bob a coffee")
    assert agent.pending == WordCheck(("ferry",), "task", "delivery", Request("delivery", "coffee", "bob"))
    assert asked.text.endswith("I did not know 'ferry'. Does it mean bring?")
    assert not asked.done and asked.request is None and asked.action == "word-check"
    response = agent.respond("yes")
    assert response.done and response.confirmed and response.request == Request("delivery", "coffee", "bob")
    assert any(w.startswith("ferry :- ") for w in response.words_learned)
    kept = read_learned(workspace_lexicon_dir(workspace)).statements
    assert kept and all(s.words == ("ferry",) and s.confirmed for s in kept)
    assert workspace_lexicon(workspace).parse("ferry alice a coke").unknown_words == ()
    assert _meaning(workspace, "ferry alice a coke") == ("delivery", "coke", "alice")


def test_a_no_to_the_word_question_refuses_the_word_for_good(workspace: Path) -> None:
    """A no drops the statement and lists it as refused; the same dialog again teaches nothing
    and asks nothing (it ends at "Great, I will do that.")."""
    agent = Agent(workspace, params=PARAMS)
    _until_word_check(agent, "ferry bob a coffee")
    response = agent.respond("no")
    assert response.done and response.confirmed and response.request == Request("delivery", "coffee", "bob")
    learned = read_learned(workspace_lexicon_dir(workspace))
    assert learned.statements == () and learned.tentative == ()
    assert learned.refused and all(s.words == ("ferry",) for s in learned.refused)
    again = Agent(workspace, params=PARAMS)
    final = _until_word_check(again, "ferry bob a coffee")
    assert final.done and not isinstance(again.pending, WordCheck)
    assert again.learning.tentative == () and again.learning.added == ()


@pytest.mark.parametrize("end", ["bye", "what do you mean", "abandon"])
def test_ending_at_the_word_question_keeps_the_request_and_the_word_tentative(workspace: Path, end: str) -> None:
    """A bye, an answer that is no yes or no, or the input ending (abandon, as the chat does on EOF or
    Ctrl-C) while the word question is pending: the dialog ends with its request confirmed as it
    was, the learned entities kept, and the word still tentative (not parsed)."""
    agent = Agent(workspace, params=PARAMS)
    _until_word_check(agent, "ferry bob a coffee")
    response = agent.abandon() if end == "abandon" else agent.respond(end)
    assert response is not None and response.done and response.confirmed
    assert response.request == Request("delivery", "coffee", "bob") and agent.confirmed
    learned = read_learned(workspace_lexicon_dir(workspace))
    assert learned.statements == () and [s.words for s in learned.tentative] == [("ferry",)] * len(learned.tentative)
    assert learned.tentative and workspace_lexicon(workspace).parse("ferry bob a coffee").unknown_words == ("ferry",)
    assert agent.turns[-1]["request"] == "<delivery, coffee, bob>"


def test_the_word_question_can_be_switched_off(workspace: Path) -> None:
    """With ask_new_words false the dialog ends at the confirmation and the word stays tentative;
    a second such dialog keeps it (two dialogs are evidence enough)."""
    for dialog in range(2):
        agent = Agent(workspace, params={**PARAMS, "ask_new_words": False})
        response = _until_word_check(agent, "ferry bob a coffee")
        assert response.done and response.request == Request("delivery", "coffee", "bob")
    kept = read_learned(workspace_lexicon_dir(workspace)).statements
    assert kept and all(s.words == ("ferry",) and not s.confirmed and s.evidence == 2 for s in kept)


def test_learning_can_be_switched_off(workspace: Path) -> None:
    """With learn_words false the lexicon and the pair store stay as they were."""
    agent = Agent(workspace, params={**PARAMS, "learn_words": False})
    response = _talk(agent, {"task": "bring it", "item": "coffee", "recipient": "bob"}, "ferry java for bob")
    assert response.done and response.words_learned == ()
    assert set(workspace_lexicon(workspace).parse("ferry java for bob").unknown_words) == {"ferry", "java"}
    assert not (workspace / "pairs").exists() or not any((workspace / "pairs").iterdir())


def test_an_entity_the_kb_knows_without_a_word_gets_its_word(workspace: Path) -> None:
    """A KB entity with no lexicon word (a crash between the two writes, or `kb add`) is named on start."""
    from kb import KnowledgeBase

    KnowledgeBase(workspace).add_entity("recipient", "Mary Ann")
    assert set(workspace_lexicon(workspace).parse("bring coffee to mary ann").unknown_words) == {"mary", "ann"}
    agent = Agent(workspace, params=PARAMS)
    assert agent.repaired == ("mary_ann",)
    result = workspace_lexicon(workspace).parse("bring coffee to mary ann")
    assert result.unknown_words == ()
    meaning = read_meaning(result.best.semantics)
    assert (meaning.task, meaning.item, meaning.recipient) == ("delivery", "coffee", "mary_ann")
    assert Agent(workspace, params=PARAMS).repaired == ()


def test_chat_input_ending_at_the_word_question_keeps_the_confirmed_request(tmp_path) -> None:
    """Input that ends while "Does it mean go?" waits: the request was confirmed before the question,
    so the chat prints it as confirmed and exits 0; the word stays tentative (nobody said yes)."""
    import io

    from dialog.cli.chat import run_chat
    from lexicon.grammar import workspace_lexicon_dir
    from lexicon.learn import read_learned

    out, err = io.StringIO(), io.StringIO()
    lines = "scoot to the lab\nno item, just go to the lab\nyes\n"
    status = run_chat(workspace=tmp_path / "ws", stdin=io.StringIO(lines), stdout=out, stderr=err,
                      params={"policy": "report"}, progress="none")
    text = out.getvalue()
    assert "Does it mean go?" in text
    assert status == 0 and "request: <navigation, -, lab>" in text and "confirmed: yes" in text
    learned = read_learned(workspace_lexicon_dir(tmp_path / "ws"))
    assert learned.statements == () and {s.statement.words for s in learned.tentative} == {("scoot",)}
