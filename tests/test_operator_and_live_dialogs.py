"""The operator's workspace commands (``kb remove``, ``kb rename``, ``kb add``, ``kb list``, ``lexicon list``)
while a dialog is running that has learned a name nobody has confirmed yet.

Each test is one defect a stranger found, and fails on the code before the change: Jin removed by the
operator came back when the dialog confirmed; a removal then an add again by the operator was undone
by the dialog's unconfirmed end; a rename under a dialog made it ask "I did not know 'kai'. Does it
mean Kai?"; ``kb add`` took four-word names the name prompt refuses; ``kb list`` and ``lexicon list``
showed unconfirmed names as if they were known for good. The expected lines are written out by hand.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from dialog.agent import Agent
from dialog.cli import main as ccgdialog
from dialog.experiments.demo import ScriptedUser
from kb import KnowledgeBase
from lexicon.constants import naming_lines

FAST = {"policy": "report", "transcript": False, "learn_words": False}
#: The agent as ``ccgdialog chat`` runs it, words learned from a confirmed dialog and asked about.
LEARNING = {"policy": "report", "transcript": False}


@pytest.fixture()
def ws(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    """A fresh workspace (the shipped domain: alice, bob, carol, dave, ellen)."""
    where = tmp_path / "ws"
    assert ccgdialog(["kb", "list", "--workspace", str(where)]) == 0
    capsys.readouterr()
    return where


def _run(ws: Path, capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = ccgdialog([*argv, "--workspace", str(ws)])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def _lines(ws: Path, constant: str) -> list[str]:
    return sorted(line.text for line in naming_lines(ws / "lexicon", constant))


def _live(ws: Path, name: str, params: dict[str, Any] = FAST, **options: Any) -> tuple[Agent, ScriptedUser]:
    """A dialog (in this process) that has learned the person ``name`` and asks "Is that right?"."""
    agent = Agent(ws, seed=0, params=params, **options)
    agent.start()
    user = ScriptedUser(recipient=name)
    for _ in range(8):
        agent.respond(user.answer(agent.pending))
        if agent.learned:
            assert agent.pending is not None and type(agent.pending).__name__ == "ReportCheck"
            return agent, user
    raise AssertionError("no name learned")


def _to_the_end(agent: Agent, user: ScriptedUser) -> Any:
    response = None
    for _ in range(8):
        if agent.done:
            return response
        response = agent.respond(user.answer(agent.pending))
    raise AssertionError("the dialog did not end")


HELD = "a running dialog had learned it and nobody had confirmed it yet: it stays removed, whatever that dialog's end"


# ------------------------------------------------------------------ 1. the operator's kb remove wins


def test_kb_remove_wins_over_the_dialogs_confirmation(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb remove jin` while a dialog held Jin unconfirmed was undone when the person said yes
    (Jin and "jin :: jin:pe" came back). Now the yes confirms the request, but Jin stays removed, no
    word for jin is kept or learned, and the dialog says why in its note and its check of the request."""
    agent, _ = _live(ws, "Jin", LEARNING)
    status, out, _ = _run(ws, capsys, "kb", "remove", "jin")
    assert status == 0
    assert out == f"removed recipient jin (Jin); 1 word(s) removed from the lexicon; {HELD}\n"
    response = agent.respond("yes")
    assert agent.done and response.confirmed
    assert response.learned == () and response.words_learned == ()
    assert "removed from the knowledge base during the dialog, so neither kept nor learned from: jin" in response.note
    assert agent.validation is not None and "unknown recipient or room `jin`" in agent.validation
    assert "jin" not in KnowledgeBase(ws).recipients()
    assert _lines(ws, "jin") == []
    status, out, _ = _run(ws, capsys, "check")
    assert (status, out) == (0, f"ok: the knowledge base and the lexicon of {ws} agree\n")


def test_kb_remove_after_kb_add_still_wins(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The operator kept Jin (`kb add`), then removed him: the later decision stands at the dialog's yes."""
    agent, _ = _live(ws, "Jin")
    assert _run(ws, capsys, "kb", "add", "recipient", "Jin")[0] == 0
    status, out, _ = _run(ws, capsys, "kb", "remove", "jin")
    # kept by the operator, so no running dialog holds it unconfirmed: the plain note
    assert (status, out) == (0, "removed recipient jin (Jin); 1 word(s) removed from the lexicon\n")
    assert agent.respond("yes").confirmed
    assert "jin" not in KnowledgeBase(ws).recipients() and _lines(ws, "jin") == []


def test_the_dialogs_unconfirmed_end_leaves_what_the_operator_added_again(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: removed by the operator, then added again by the operator, Jin was taken away when the
    dialog that had learned him first ended without a yes (its undo found the operator's Jin). Now the
    name is the operator's since the removal: the dialog takes nothing back."""
    agent, _ = _live(ws, "Jin")
    assert _run(ws, capsys, "kb", "remove", "jin")[0] == 0
    assert _run(ws, capsys, "kb", "add", "recipient", "Jin")[1] == "added recipient jin (Jin); the lexicon knows its name\n"
    response = agent.respond("bye")
    assert agent.done and not agent.confirmed and response.undone == ()
    assert "jin" in KnowledgeBase(ws).recipients()
    assert _lines(ws, "jin") == ["jin :: jin:pe"]


def test_recovery_of_a_killed_dialog_leaves_what_the_operator_added_again(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The same for a dialog that dies (its record left for the next start): recovery leaves Jin."""
    from grammars import recover_workspace

    _live(ws, "Jin")
    assert _run(ws, capsys, "kb", "remove", "jin")[0] == 0
    assert _run(ws, capsys, "kb", "add", "recipient", "Jin")[0] == 0
    (record,) = [p for p in (ws / ".journal").glob("*-*.json")]
    data = json.loads(record.read_text(encoding="utf-8"))
    data["owner"]["pid"] = 2**22 + 1  # above Linux's pid limit: a process that is gone
    record.write_text(json.dumps(data), encoding="utf-8")
    found = recover_workspace(ws)
    assert found.undone == () and found.left == ("recipient:jin",)
    assert "jin" in KnowledgeBase(ws).recipients() and _lines(ws, "jin") == ["jin :: jin:pe"]
    assert list((ws / ".journal").glob("*.json")) == []  # the record gone, the marks trimmed


def test_kb_remove_wins_over_a_served_session(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A served session (the web service's agents say which names they keep) that learned Jin, then the
    operator's `kb remove jin`, then the visitor's yes: Jin stays removed, and the reply says so."""
    pytest.importorskip("fastapi")
    pytest.importorskip("httpx")
    from fastapi.testclient import TestClient

    from dialog.web._script import ScriptedPerson
    from dialog.web.app import create_app

    person = ScriptedPerson("delivery", "coffee", "Jin")
    with TestClient(create_app(ws, agent_params={"policy": "report"}), raise_server_exceptions=False) as client:
        opened = client.post("/api/sessions").json()
        session, action = opened["session"], opened["action"]
        for _ in range(8):
            data = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
            action = data["action"]
            if data["learned"]:
                break
        assert data["learned"] == [{"kind": "recipient", "identifier": "jin", "surface": "Jin"}]
        assert _run(ws, capsys, "kb", "remove", "jin")[1] == f"removed recipient jin (Jin); 1 word(s) removed from the lexicon; {HELD}\n"
        last = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
    assert last["done"] and last["learned"] == []
    assert "jin" not in KnowledgeBase(ws).recipients() and _lines(ws, "jin") == []


# ------------------------------------------------------------------ 2. kb rename under a live dialog


RENAME_REFUSED = (
    "ccgdialog kb: error: `kai` ('Kai') was learned by a running dialog that has not ended: it reads and says the name "
    "as it learned it, and keeps it or takes it back at its end, so a rename now would pull the name from under it; "
    "rename it once that dialog has ended\n"
)


def test_kb_rename_of_a_name_a_live_dialog_holds_waits_for_its_end(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb rename kai Kailani` under a dialog pending on Kai made it ask, after the yes, "I did not
    know 'kai'. Does it mean Kai?" (the rename had replaced the word it had just learned). Now the rename
    is refused, nothing changes, the dialog ends as any other, and the same rename works after it."""
    agent, user = _live(ws, "Kai", LEARNING)
    domain = (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    status, out, err = _run(ws, capsys, "kb", "rename", "kai", "Kailani")
    assert (status, out, err) == (1, "", RENAME_REFUSED)
    assert _run(ws, capsys, "kb", "rename", "kai", "--identifier", "kai_k")[2] == RENAME_REFUSED
    assert (ws / "kb" / "domain.lp").read_text(encoding="utf-8") == domain and _lines(ws, "kai") == ["kai :: kai:pe"]
    response = agent.respond(user.answer(agent.pending))
    assert agent.done and response.confirmed and response.text == "Great, I will do that."
    status, out, _ = _run(ws, capsys, "kb", "rename", "kai", "Kailani")
    assert (status, out) == (0, "renamed kai to kai (Kailani); 1 lexicon line(s) rewritten; the lexicon now reads 'kailani'\n")
    assert _lines(ws, "kai") == ["kailani :: kai:pe"]


def test_kb_rename_waits_even_after_the_operator_kept_the_name(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`kb add` makes the name the operator's, but the running dialog still reads and says it as it
    learned it: the rename waits for the dialog's end all the same; after "bye" it is done."""
    agent, _ = _live(ws, "Kai")
    assert _run(ws, capsys, "kb", "add", "recipient", "Kai")[0] == 0
    assert _run(ws, capsys, "kb", "rename", "kai", "Kailani")[2] == RENAME_REFUSED
    agent.respond("bye")
    assert _run(ws, capsys, "kb", "rename", "kai", "Kailani")[0] == 0
    assert KnowledgeBase(ws).entity("kai").surface == "Kailani"


# ------------------------------------------------------------------ 3. one limit of words for a name


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (("kb", "add", "recipient", "Mary Jane Watson Parker"), "the name 'Mary Jane Watson Parker' has 4 words"),
        (("kb", "add", "item", "big green tea latte"), "the name 'big green tea latte' has 4 words"),
        (("kb", "add", "room", "main conference room east"), "the name 'main conference room east' has 4 words"),
        (("kb", "rename", "dave", "Dave Van Der Berg"), "the name 'Dave Van Der Berg' has 4 words"),
        (("kb", "add", "recipient", "Jean-Luc Anne Marie Picard"), "the name 'Jean-Luc Anne Marie Picard' has 4 words"),
    ],
)
def test_a_name_of_more_words_than_the_name_prompt_takes_is_refused(
    ws: Path, capsys: pytest.CaptureFixture[str], argv: tuple[str, ...], message: str
) -> None:
    """Defect: `kb add` took four-word names that the chat's name prompt (at most 3 words) refuses. One
    rule now, one error line; nothing is written."""
    domain = (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    status, out, err = _run(ws, capsys, *argv)
    assert (status, out) == (1, "")
    assert err == (f"ccgdialog kb: error: {message}; a name has at most 3 (max_name_words of agent.yaml, "
                   "the limit of the dialog's name prompt)\n")
    assert (ws / "kb" / "domain.lp").read_text(encoding="utf-8") == domain


def test_names_of_up_to_three_words_and_tasks_are_taken(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Three words are a name ("Jean-Luc" is one word, as the prompt reads it); a task is no word people
    say as a name, so it has no such limit."""
    assert _run(ws, capsys, "kb", "add", "recipient", "Mary Jane Watson")[0] == 0
    assert _run(ws, capsys, "kb", "add", "recipient", "Jean-Luc Anne Picard")[0] == 0
    assert _run(ws, capsys, "kb", "rename", "dave", "Dave Van Berg")[0] == 0
    assert _run(ws, capsys, "kb", "add", "task", "fetch the big parcel")[0] == 0


def test_the_kb_limit_and_the_name_prompt_are_one_rule(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A workspace whose agent.yaml allows 4 words gets 4-word names through `kb add` and through the
    dialog's name prompt alike; with the shipped 3 the prompt refuses what `kb add` refuses."""
    from dialog.agent import load_agent_params
    from dialog.names import read_name_answer
    from lexicon.grammar import workspace_lexicon

    grammar = workspace_lexicon(ws)
    shipped = load_agent_params(workspace=ws).max_name_words
    assert read_name_answer("Mary Jane Watson Parker", grammar, kind="recipient", max_words=shipped).kind == "refused"
    assert _run(ws, capsys, "kb", "add", "recipient", "Mary Jane Watson Parker")[0] == 1
    (ws / "agent.yaml").write_text("agent:\n  max_name_words: 4\n", encoding="utf-8")
    wider = load_agent_params(workspace=ws).max_name_words
    assert wider == 4
    assert read_name_answer("Mary Jane Watson Parker", grammar, kind="recipient", max_words=wider).surface == "Mary Jane Watson Parker"
    assert _run(ws, capsys, "kb", "add", "recipient", "Mary Jane Watson Parker")[0] == 0
    assert _lines(ws, "mary_jane_watson_parker") == ["mary jane watson parker :: mary_jane_watson_parker:pe"]


def test_a_broken_agent_yaml_is_one_line(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The limit is read from agent.yaml: a broken one is said in one line, as every kb error is."""
    (ws / "agent.yaml").write_text("agent: [\n", encoding="utf-8")
    status, _, err = _run(ws, capsys, "kb", "add", "recipient", "Ann")
    assert status == 1 and len(err.splitlines()) == 1
    assert err.startswith("ccgdialog kb: error: the agent's parameters (where the longest name is set): ")
    assert "agent.yaml" in err


# ------------------------------------------------------------------ 4. kb list and lexicon list mark unconfirmed names


def test_kb_list_marks_a_name_nobody_confirmed(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb list` showed Jin, learned by a running dialog and not confirmed, like Alice. Marked
    now (the table and --json); once the dialog is confirmed, no more."""
    agent, user = _live(ws, "Jin")
    status, out, _ = _run(ws, capsys, "kb", "list", "recipient")
    assert status == 0
    assert out.splitlines()[-2:] == ["recipient  ellen                    Ellen",
                                     "recipient  jin                      Jin  (unconfirmed)"]
    rows = json.loads(_run(ws, capsys, "kb", "list", "recipient", "--json")[1])
    assert [(r["identifier"], r["unconfirmed"]) for r in rows] == [
        ("alice", False), ("bob", False), ("carol", False), ("dave", False), ("ellen", False), ("jin", True)]
    _to_the_end(agent, user)
    assert agent.confirmed
    assert "(unconfirmed)" not in _run(ws, capsys, "kb", "list")[1]


def test_lexicon_list_marks_the_words_of_a_name_nobody_confirmed(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`lexicon list` marks "jin" with a comment (the line still reads as a lexicon line) and --json with a
    field; an operator's `kb add` keeps the name and takes the mark away."""
    from lexicon.format import parse_lexicon

    _live(ws, "Jin")
    out = _run(ws, capsys, "lexicon", "list", "--type", "pe")[1]
    marked = [line for line in out.splitlines() if "unconfirmed" in line]
    assert marked == ["jin :: jin:pe  # unconfirmed: a running dialog learned it"]
    assert [str(s) for s in parse_lexicon(marked[0]).statements] == ["jin :: jin:pe"]
    rows = json.loads(_run(ws, capsys, "lexicon", "list", "--type", "pe", "--json")[1])
    assert [r["words"] for r in rows if r["unconfirmed"]] == [["jin"]]
    assert sum(not r["unconfirmed"] for r in rows) == len(rows) - 1
    assert _run(ws, capsys, "kb", "add", "recipient", "Jin")[0] == 0
    assert "unconfirmed" not in _run(ws, capsys, "lexicon", "list")[1]
    assert "(unconfirmed)" not in _run(ws, capsys, "kb", "list")[1]


# ------------------------------------------------------------------ 5. one way to take a name back


def test_an_unconfirmed_end_takes_every_word_of_the_name(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A word an operator gave an unconfirmed name ("jinny") goes with it when the dialog ends without a
    yes (before: the dialog took out only the line it had written, and "jinny" named a person the KB
    no longer had): the check says the workspace is whole."""
    agent, _ = _live(ws, "Jin")
    assert _run(ws, capsys, "lexicon", "add", "jinny", "jin", "pe")[0] == 0
    assert [lr.identifier for lr in agent.respond("bye").undone] == ["jin"]
    assert _lines(ws, "jin") == [] and "jin" not in KnowledgeBase(ws).recipients()
    status, out, _ = _run(ws, capsys, "check")
    assert (status, out) == (0, f"ok: the knowledge base and the lexicon of {ws} agree\n")


def test_an_unconfirmed_end_takes_the_word_of_a_name_the_kb_lost(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Jin taken out of the KB alone (a plain KnowledgeBase, not `kb remove`): the dialog's end still takes
    his word, as it did, so no word names a person the KB lacks."""
    agent, _ = _live(ws, "Jin")
    KnowledgeBase(ws).remove_entity("jin")
    agent.respond("bye")
    assert _lines(ws, "jin") == []
    assert _run(ws, capsys, "check")[0] == 0
