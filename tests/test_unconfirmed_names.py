"""A name one dialog learned and its person has not confirmed is invisible to every other dialog.

On a shared workspace the learner writes the name to the KB and the lexicon at once (its own parser
and models need it), and the learning journal records it until the dialog ends. Another dialog that
starts meanwhile reads the journal: the names running dialogs hold unconfirmed are left out of its
grammar and its models, so it neither parses nor lists nor models them, and asks for such a name as
for any person it does not know. Once the learner's person confirms, the journal lets go of the name
and the next dialog knows it. A dialog that dies is no longer running: its journal hides nothing, and
the next start takes its names back (tests/test_learning_journal.py).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("httpx")

from fastapi.testclient import TestClient  # noqa: E402

from dialog.web._script import ScriptedPerson  # noqa: E402
from dialog.web.app import create_app  # noqa: E402
from grammars import FINISH, Journal, Undo, unconfirmed_keys  # noqa: E402
from kb import KnowledgeBase  # noqa: E402
from lexicon.grammar import Grammar  # noqa: E402

FAST = {"policy": "report", "learn_words": False}
REQUEST = "bring a coffee to nate"


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _agent(client: TestClient, session: str) -> Any:
    return client.app.state.pool._live[session].agent


def _learn_without_confirming(client: TestClient, person: ScriptedPerson) -> tuple[str, str]:
    """Open a dialog and answer as ``person`` until a reply learned a name; the robot's next move
    (its report, "Is that right?") is left unanswered. Returns the session and that move."""
    opened = client.post("/api/sessions").json()
    session, action = opened["session"], opened["action"]
    for _ in range(12):
        data = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
        action = data["action"]
        if data["learned"]:
            return session, action
    raise AssertionError("no name learned")


def _answer_to_the_end(client: TestClient, session: str, action: str, person: ScriptedPerson) -> dict[str, Any]:
    for _ in range(12):
        data = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
        if data["done"]:
            return data
        action = data["action"]
    raise AssertionError("the dialog did not end")


def _first_reply(client: TestClient, text: str) -> tuple[str, dict[str, Any]]:
    opened = client.post("/api/sessions").json()
    reply = client.post(f"/api/sessions/{opened['session']}/turns", json={"text": text}).json()
    return opened["session"], reply


def test_an_unconfirmed_name_is_unknown_to_another_session_until_its_learner_confirms(tmp_path: Path) -> None:
    """A learns Nate and has not answered "Is that right?": B's robot does not know Nate (B's first
    reply is the one a robot that never heard of Nate gives, a workspace of its own as the control;
    Nate is not in B's grammar, model or people list, though in the KB file). A confirms: a new
    session C understands "nate" (its reply names him), and models him."""
    with TestClient(create_app(tmp_path / "control", admin_token="t", agent_params=FAST)) as control:
        _, expected = _first_reply(control, REQUEST)
    assert expected["action"] == "augment-recipient"  # a robot that never heard of Nate asks his name

    workspace = tmp_path / "w"
    with TestClient(create_app(workspace, admin_token="t", agent_params=FAST)) as client:
        nate = ScriptedPerson("delivery", "coffee", "Nate")
        a, a_action = _learn_without_confirming(client, nate)
        assert "nate" in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
        assert "nate" in _agent(client, a).manager.dialog.slot_values["recipient"]  # the learner knows him

        b, reply = _first_reply(client, REQUEST)
        assert (reply["action"], reply["text"]) == (expected["action"], expected["text"])
        agent = _agent(client, b)
        # B is a clone of the workspace's prototype: one built before Nate was learned (no Nate in its KB
        # snapshot) or since (Nate there but hidden); either way B's robot knows no Nate
        assert "nate" not in {e.identifier for e in agent.kb.entities()} - agent.hidden
        assert agent.grammar.parse(REQUEST, n=1).unknown_words == ("nate",)
        assert "nate" not in agent.manager.dialog.slot_values["recipient"]
        assert "nate" not in {c["id"] for c in client.get("/api/study").json()["cards"]["people"]}

        last = _answer_to_the_end(client, a, a_action, nate)
        assert last["confirmed"] and last["request"]["recipient"] == "nate"

        c, reply = _first_reply(client, REQUEST)
        assert not reply["action"].startswith("augment") and "Nate" in reply["text"]
        seen = _agent(client, c)
        assert seen.hidden == frozenset() and "nate" in seen.manager.dialog.slot_values["recipient"]
        assert seen.grammar.parse(REQUEST, n=1).unknown_words == ()


def test_a_session_that_teaches_the_hidden_name_itself_takes_it_over_and_knows_it(tmp_path: Path) -> None:
    """B's person answers the robot's question with Nate's name: B takes the KB's entity over (one
    entity, no second "nate"), and from then B parses and models Nate; both dialogs confirm."""
    workspace = tmp_path / "w"
    with TestClient(create_app(workspace, admin_token="t", agent_params=FAST)) as client:
        nate = ScriptedPerson("delivery", "coffee", "Nate")
        a, a_action = _learn_without_confirming(client, nate)
        b, b_action = _learn_without_confirming(client, nate)
        agent = _agent(client, b)
        assert [x.identifier for x in agent.learned] == ["nate"] and "nate" not in agent.hidden
        assert "nate" in agent.manager.dialog.slot_values["recipient"]
        assert agent.grammar.parse(REQUEST, n=1).unknown_words == ()
        assert [p.identifier for p in KnowledgeBase(workspace).entities("recipient") if p.identifier.startswith("nate")] == ["nate"]
        assert _answer_to_the_end(client, b, b_action, nate)["confirmed"]
        assert _answer_to_the_end(client, a, a_action, nate)["confirmed"]


def test_unconfirmed_keys_are_the_running_other_dialogs_names(tmp_path: Path) -> None:
    """Pending and held names of running dialogs count; this dialog's own journal, a dead process's
    journal, a command's unit of changes and a settled name do not."""
    ws = tmp_path / "ws"
    step = [Undo("kb/domain.lp", "kb/.lock", line="recipient(x).")]
    writer, holder, own, dead, command = (Journal(ws) for _ in range(5))
    writer.pending("recipient:nate", step)
    writer.pending("recipient:zoe", step)
    writer.settle("recipient:zoe")
    holder.hold("item:pop")
    own.pending("recipient:priya", step)
    command.pending(f"{FINISH}remove nate", step)
    dead.pending("recipient:old", step)
    data = json.loads(dead.path.read_text(encoding="utf-8"))
    data["owner"].update(pid=_dead_pid(), start=None)
    dead.path.write_text(json.dumps(data), encoding="utf-8")
    assert unconfirmed_keys(ws, excluding=own) == {"recipient:nate", "item:pop"}
    assert unconfirmed_keys(ws) == {"recipient:nate", "item:pop", "recipient:priya"}
    assert unconfirmed_keys(tmp_path / "nowhere") == frozenset()


def test_a_grammar_without_a_constant_reads_its_words_as_unknown_and_keeps_every_other() -> None:
    """Every entry a hidden lexeme's templates made goes (both person templates here); other lexemes'
    entries and plain entries stay, and the hidden lexeme leaves the grammar's files too."""
    text = ("template np(pe) :- NP : (lambda $0:pe $0)\ntemplate n(pe) :- N : (lambda $0:pe $0)\n"
            "nate :: nate:pe\nbob :: bob:pe\nto :- PP/NP : (lambda $0:pe $0)\n")
    grammar = Grammar.from_texts([(None, text)], "th\npe < th")
    hidden = grammar.without_constants({"nate"})
    assert len(grammar.entries) == 2 + 2 + 1 and len(hidden.entries) == 2 + 1
    assert {e.tokens for e in hidden.entries} == {("bob",), ("to",)}
    assert [lx.words for lx in hidden.lexemes] == [("bob",)]
    assert hidden.parse("to nate").unknown_words == ("nate",) and grammar.parse("to nate").unknown_words == ()
    assert grammar.without_constants({"nate"}) is hidden  # made once


def test_hiding_a_name_of_the_shipped_grammar_equals_compiling_it_without_that_lexeme(tmp_path: Path) -> None:
    """The entries left are exactly those the lexicon files without Bob's lexeme compile to (the
    grammar drops entries instead of compiling again), and "bob" is then an unknown word."""
    from lexicon.format import compile_entries
    from lexicon.grammar import workspace_lexicon

    grammar = workspace_lexicon(tmp_path / "w")
    hidden = grammar.without_constants({"bob"})
    assert set(hidden.entries) == set(compile_entries(hidden.files, grammar.hierarchy))
    assert len(hidden.entries) < len(grammar.entries)
    assert not any(lx.words == ("bob",) for lx in hidden.lexemes)
    assert hidden.parse("bring coffee to bob", n=1).unknown_words == ("bob",)
    assert hidden.parse("bring coffee to alice", n=1).unknown_words == ()
