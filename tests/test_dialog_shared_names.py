"""Dialogs sharing one workspace (the web service's plain mode): a name two dialogs learn at once,
and a dialog that ends unconfirmed never takes back what another dialog confirmed or still uses."""

from __future__ import annotations

from pathlib import Path

from dialog.agent import Agent
from dialog.experiments.demo import ScriptedUser
from kb import KnowledgeBase

FAST = {"policy": "report", "transcript": False, "learn_words": False}


def _agent(workspace: Path, **kwargs: object) -> Agent:
    agent = Agent(workspace, seed=0, params=FAST, **kwargs)  # type: ignore[arg-type]
    agent.start()
    return agent


def _until_learned(agent: Agent, user: ScriptedUser, limit: int = 8) -> None:
    """Answer until the agent has learned a name (the scripted request names an unknown person)."""
    for _ in range(limit):
        agent.respond(user.answer(agent.pending))
        if agent.learned:
            return
    raise AssertionError(f"no name learned; last note: {agent.turns[-1].get('note')}")


def _finish(agent: Agent, user: ScriptedUser, limit: int = 10) -> None:
    for _ in range(limit):
        if agent.respond(user.answer(agent.pending)).done:
            return
    raise AssertionError("the dialog did not end")


def _recipients(workspace: Path) -> set[str]:
    return {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}


def _parses_nate(workspace: Path) -> bool:
    from lexicon.grammar import workspace_lexicon

    result = workspace_lexicon(workspace).parse("bring coffee to nate", n=3)
    return not result.unknown_words and any("nate" in str(r.semantics) for r in result.readings)


def test_second_dialog_takes_over_a_name_the_first_just_learned(tmp_path: Path) -> None:
    """B read the KB before A learned Nate; when B's person names Nate too, B takes A's entity (no error,
    no second entity) and its dialog goes on to the right report."""
    user = ScriptedUser(recipient="Nate")
    a, b = _agent(tmp_path), _agent(tmp_path)
    _until_learned(a, user)
    _until_learned(b, user)
    assert [x.identifier for x in b.learned] == ["nate"]
    assert sorted(e.identifier for e in KnowledgeBase(tmp_path).entities("recipient") if "nate" in e.identifier) == ["nate"]
    _finish(b, user)
    assert b.confirmed and str(b._request) == "<delivery, coffee, nate>"


def test_unconfirmed_dialog_leaves_a_name_it_took_over(tmp_path: Path) -> None:
    """A learns and confirms Nate; B took Nate over and its person says bye: Nate stays in KB and lexicon."""
    user = ScriptedUser(recipient="Nate")
    a, b = _agent(tmp_path), _agent(tmp_path)
    _until_learned(a, user)
    _until_learned(b, user)
    _finish(a, user)
    assert a.confirmed
    b.respond("bye")
    assert b.done and not b.confirmed
    assert "nate" in _recipients(tmp_path)
    assert _parses_nate(tmp_path)


def test_keep_learned_decides_what_an_unconfirmed_dialog_removes(tmp_path: Path) -> None:
    """The keep_learned hook is asked for each learned entity of an unconfirmed dialog: True keeps it."""
    asked: list[str] = []

    def keep(learned: object) -> bool:
        asked.append(learned.identifier)  # type: ignore[attr-defined]
        return True

    user = ScriptedUser(recipient="Nate")
    a = _agent(tmp_path, keep_learned=keep)
    _until_learned(a, user)
    a.respond("bye")
    assert asked == ["nate"] and "nate" in _recipients(tmp_path)

    other = tmp_path / "other"
    b = _agent(other, keep_learned=lambda learned: False)
    _until_learned(b, user)
    b.respond("bye")
    assert [x.identifier for x in b.undone] == ["nate"]
    assert "nate" not in _recipients(other) and not _parses_nate(other)


def test_confirmed_dialog_puts_back_a_name_another_took_back(tmp_path: Path) -> None:
    """B took Nate over from A; A's person left (bye) and A, asked by a hook that knows nothing of B,
    removed Nate; B's person then confirms: Nate is back in the KB and the lexicon."""
    user = ScriptedUser(recipient="Nate")
    a = _agent(tmp_path, keep_learned=lambda learned: False)
    b = _agent(tmp_path)
    _until_learned(a, user)
    _until_learned(b, user)
    a.respond("bye")
    assert "nate" not in _recipients(tmp_path)
    _finish(b, user)
    assert b.confirmed
    assert "nate" in _recipients(tmp_path)
    assert _parses_nate(tmp_path)
