"""Many people at once on one workspace (plain serve mode): nothing a dialog confirmed is lost.

20 participants talk to the service at the same time, each teaching the robot a different person
and filling the survey; afterwards every confirmed name is in the workspace's KB and lexicon and
every survey is stored. Two dialogs teaching the same name at once both succeed with one entity,
and a dialog that leaves never takes back a name another dialog confirmed or still uses.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("httpx")

from fastapi.testclient import TestClient  # noqa: E402

from dialog.web._script import ScriptedPerson  # noqa: E402
from dialog.web.app import create_app  # noqa: E402
from kb import KnowledgeBase  # noqa: E402

FAST = {"policy": "report", "learn_words": False}
NAMES = ("Nate", "Priya", "Quentin", "Rosa", "Soren", "Tamsin", "Ulla", "Viggo", "Wanda", "Xavi",
         "Yusuf", "Zelda", "Omar", "Petra", "Ines", "Hugo", "Greta", "Felix", "Elke", "Dorian")
ITEMS = ("coffee", "coke", "apple", "sandwich", "hamburger")


def _people(workspace: Path) -> set[str]:
    return {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}


def _unknown_words(workspace: Path, names: list[str]) -> dict[str, tuple[str, ...]]:
    """The unknown words of "bring coffee to NAME" for each name, on the workspace's lexicon as it is now."""
    from lexicon.grammar import workspace_lexicon

    grammar = workspace_lexicon(workspace)
    return {name: tuple(grammar.parse(f"bring coffee to {name.lower()}", n=1).unknown_words) for name in names}


def _dialog(client: TestClient, person: ScriptedPerson, start: threading.Barrier | None = None,
            pause: threading.Event | None = None) -> dict[str, Any]:
    """One participant: a dialog as ``person``, then the survey; returns what happened."""
    if start is not None:
        start.wait(timeout=60)
    opened = client.post("/api/sessions")
    assert opened.status_code == 201, opened.text
    session, action = opened.json()["session"], opened.json()["action"]
    reply: dict[str, Any] = {}
    for _ in range(20):
        r = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)})
        assert r.status_code == 200, r.text
        reply = r.json()
        if reply["done"]:
            break
        action = reply["action"]
        if pause is not None and reply["learned"]:
            pause.wait(timeout=60)
            pause = None
    survey = client.post(f"/api/sessions/{session}/survey", json={"q1": 3, "q2": 3, "q3": 1, "q4": 3})
    return {"session": session, "reply": reply, "survey": survey.status_code}


def _run_all(targets: list[Any]) -> list[Any]:
    results: list[Any] = [None] * len(targets)
    errors: list[BaseException] = []

    def run(k: int) -> None:
        try:
            results[k] = targets[k]()
        except BaseException as exc:  # collected: pytest sees only the main thread's exceptions
            errors.append(exc)

    threads = [threading.Thread(target=run, args=(k,)) for k in range(len(targets))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=300)
    assert not errors, errors[0]
    return results


def test_twenty_participants_at_once_lose_no_name_and_no_survey(tmp_path: Path) -> None:
    """20 threads, each a participant teaching a different unknown person: every dialog is confirmed
    with its own person, every confirmed name is in the KB and parses in the lexicon, 20 surveys stored."""
    workspace = tmp_path / "w"
    with TestClient(create_app(workspace, admin_token="t", agent_params=FAST)) as client:
        assert all(_unknown_words(workspace, list(NAMES)).values())  # none of them known before
        start = threading.Barrier(len(NAMES))
        people = [ScriptedPerson("delivery", ITEMS[k % len(ITEMS)], name) for k, name in enumerate(NAMES)]
        results = _run_all([lambda p=p: _dialog(client, p, start) for p in people])
        store = client.app.state.store
        confirmed = set()
        for person, result in zip(people, results):
            reply = result["reply"]
            assert reply["done"] and reply["confirmed"], (person.recipient, reply)
            assert reply["request"] == {"task": "delivery", "item": person.item, "recipient": person.recipient.lower()}
            confirmed.update(x["identifier"] for x in reply["learned"])
            assert result["survey"] == 201
        assert confirmed == {name.lower() for name in NAMES}
        assert confirmed <= _people(workspace)
        assert not any(_unknown_words(workspace, list(NAMES)).values())  # every name parses now
        assert len(store.surveys()) == 20 and len({s["session"] for s in store.surveys()}) == 20
        assert sum(1 for s in store.sessions() if s["confirmed"]) == 20
        assert client.app.state.pool.live_count() == 0


def test_two_dialogs_teaching_the_same_name_at_once_both_succeed(tmp_path: Path) -> None:
    """Two people teach "Nate" at the same time: both dialogs are confirmed for nate and the KB has one
    entity of that name (the second dialog takes over the first's)."""
    workspace = tmp_path / "w"
    with TestClient(create_app(workspace, admin_token="t", agent_params=FAST)) as client:
        start = threading.Barrier(2)
        person = ScriptedPerson("delivery", "coffee", "Nate")
        results = _run_all([lambda: _dialog(client, person, start), lambda: _dialog(client, person, start)])
        for result in results:
            assert result["reply"]["confirmed"] and result["reply"]["request"]["recipient"] == "nate"
            assert result["survey"] == 201
        assert sorted(p for p in _people(workspace) if p.startswith("nate")) == ["nate"]


def _answer_until_learned(client: TestClient, session: str, action: str, person: ScriptedPerson) -> tuple[dict, str]:
    """Answer ``session`` as ``person`` (at most 10 lines) until a reply has learned a name; return
    the last reply and the robot's next move."""
    reply: dict = {}
    for _ in range(10):
        reply = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
        action = reply["action"]
        if reply["learned"]:
            break
    return reply, action


def _teach_then(client: TestClient, person: ScriptedPerson) -> tuple[str, str]:
    """Open a dialog and answer until it has learned the person's name; return the session and next move."""
    opened = client.post("/api/sessions").json()
    reply, action = _answer_until_learned(client, opened["session"], opened["action"], person)
    if not reply.get("learned"):
        raise AssertionError("no name learned")
    return opened["session"], action


def test_leaving_never_takes_back_a_name_another_dialog_uses_or_confirmed(tmp_path: Path) -> None:
    """A learns Nate, B (opened before) takes Nate over. A leaves: Nate stays, B still uses it. B
    confirms: Nate stays for good. In a second round C learns Priya, D takes it over, both leave: Priya
    is taken back (nobody confirmed it)."""
    workspace = tmp_path / "w"
    with TestClient(create_app(workspace, admin_token="t", agent_params=FAST)) as client:
        nate = ScriptedPerson("delivery", "coffee", "Nate")
        b_open = client.post("/api/sessions").json()
        a, _ = _teach_then(client, nate)
        b = b_open["session"]
        reply, b_action = _answer_until_learned(client, b, b_open["action"], nate)
        assert [x["identifier"] for x in reply["learned"]] == ["nate"]
        assert client.post(f"/api/sessions/{a}/turns", json={"text": "bye"}).json()["done"]
        assert "nate" in _people(workspace)
        for _ in range(6):  # the person answers on until the report is confirmed
            last = client.post(f"/api/sessions/{b}/turns", json={"text": nate.answer(b_action)}).json()
            b_action = last["action"]
            if last["done"]:
                break
        assert last["done"] and last["confirmed"]
        assert "nate" in _people(workspace)

        priya = ScriptedPerson("delivery", "coffee", "Priya")
        d_open = client.post("/api/sessions").json()
        c, _ = _teach_then(client, priya)
        d = d_open["session"]
        _answer_until_learned(client, d, d_open["action"], priya)
        assert client.post(f"/api/sessions/{c}/turns", json={"text": "bye"}).json()["done"]
        assert "priya" in _people(workspace)  # D still uses it
        assert client.post(f"/api/sessions/{d}/turns", json={"text": "bye"}).json()["done"]
        assert "priya" not in _people(workspace)
        assert "nate" in _people(workspace)
