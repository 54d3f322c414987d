"""The web service's HTTP contract, with FastAPI's test client (and once with the real server).

The agents run with the report policy (no policy solves), so a whole dialog takes well under a
second; the dialogs themselves are the agent's, tested elsewhere.
"""

from __future__ import annotations

import json
import os
import re
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("httpx")

from fastapi.testclient import TestClient  # noqa: E402

from dialog.web._script import ScriptedPerson  # noqa: E402
from dialog.web.app import create_app  # noqa: E402
from dialog.web.sessions import Limits  # noqa: E402
from kb import KnowledgeBase  # noqa: E402

FAST = {"policy": "report", "learn_words": False}
TOKEN = "test-admin-token"


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    return tmp_path / "w"


@pytest.fixture
def client(workspace: Path) -> TestClient:
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST)
    with TestClient(app) as c:
        yield c


@pytest.fixture(scope="module")
def shared(tmp_path_factory: pytest.TempPathFactory) -> TestClient:
    """One service for the tests that only send requests (garbage, odd lines, bad ids): fast."""
    app = create_app(tmp_path_factory.mktemp("shared") / "w", admin_token=TOKEN, agent_params=FAST,
                     limits=Limits(opens_per_minute=10_000, max_sessions_per_client=200))  # one test client opens many
    with TestClient(app) as c:
        yield c


@pytest.fixture(scope="module")
def ended(shared: TestClient) -> str:
    """A session of the shared service whose dialog has ended and has no survey (bad surveys keep it so)."""
    return converse(shared, ScriptedPerson("delivery", "coffee", "Bob"))[0]


def converse(client: Any, person: ScriptedPerson, body: dict[str, Any] | None = None, limit: int = 20) -> tuple[str, dict[str, Any]]:
    """A whole dialog over the API, answering each move as ``person``; returns the session id and the last reply."""
    opened = client.post("/api/sessions", json=body)
    assert opened.status_code == 201, opened.text
    session, action = opened.json()["session"], opened.json()["action"]
    for _ in range(limit):
        reply = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)})
        assert reply.status_code == 200, reply.text
        data = reply.json()
        if data["done"]:
            return session, data
        action = data["action"]
    raise AssertionError(f"the dialog did not end in {limit} turns")


def parses_to(workspace: Path, text: str, constant: str) -> bool:
    """Whether the workspace lexicon parses ``text`` with no unknown word, to a meaning naming ``constant``."""
    from lexicon.grammar import workspace_lexicon

    result = workspace_lexicon(workspace).parse(text, n=5)
    return not result.unknown_words and any(constant in str(r.semantics) for r in result.readings)


# ------------------------------------------------------------------------- the "done when"


def test_scripted_client_gets_coffee_for_unknown_nate(client: TestClient, workspace: Path) -> None:
    """Coffee for Nate, whom the robot does not know: the dialog learns him, the request is confirmed,
    Nate is in the KB and the lexicon, the survey is stored and the report counts it."""
    assert not parses_to(workspace, "bring coffee to nate", "nate")  # unknown before
    session, last = converse(client, ScriptedPerson("delivery", "coffee", "Nate"))
    assert last["request"] == {"task": "delivery", "item": "coffee", "recipient": "nate"}
    assert last["confirmed"] is True
    assert last["learned"] == [{"kind": "recipient", "identifier": "nate", "surface": "Nate"}]
    assert "nate" in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
    assert parses_to(workspace, "bring coffee to nate", "nate")
    answered = client.post(f"/api/sessions/{session}/survey",
                           json={"q1": 4, "q2": 3, "q3": 0, "q4": 4, "intended_item": "coffee", "intended_recipient": "nate"})
    assert answered.status_code == 201 and answered.json() == {"ok": True}
    stored = client.app.state.store.survey(session)
    assert (stored["q1"], stored["q2"], stored["q3"], stored["q4"], stored["intended_recipient"]) == (4, 3, 0, 4, "nate")
    row = client.app.state.store.session(session)
    assert row["done"] and row["confirmed"] and row["request"]["recipient"] == "nate"
    report = client.get("/api/admin/report", headers={"Authorization": f"Bearer {TOKEN}"})
    if report.status_code != 501:  # the report module is the study's
        assert report.status_code == 200 and report.json()["surveys"] == 1


def test_nate_with_the_solved_policy(tmp_path: Path) -> None:
    """The same dialog with the agent's own policy (shipped, then re-solved for the grown KB with a short
    time cap instead of the report policy): Nate learned, the delivery confirmed."""
    workspace = tmp_path / "w"
    params = {"learn_words": False, "augment_solve_seconds": 0.5, "knowledge_solve_seconds": 0}
    with TestClient(create_app(workspace, admin_token=TOKEN, agent_params=params)) as c:
        _, last = converse(c, ScriptedPerson("delivery", "coffee", "Nate"))
    assert last["confirmed"] and last["request"] == {"task": "delivery", "item": "coffee", "recipient": "nate"}
    assert "nate" in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}


def test_warm_up_puts_the_shipped_policy_in_the_workspace_cache(tmp_path: Path) -> None:
    """serve's warm-up builds one agent from the shipped policies and writes them to the workspace's
    cache, so the agents of the sessions read the cache ('cache', not the compressed shipped file)."""
    workspace = tmp_path / "w"
    app = create_app(workspace, admin_token=TOKEN, agent_params={"learn_words": False})
    assert app.state.pool.warm() == "shipped"
    assert list((workspace / "policies").glob("*.npz"))
    app.state.pool.open()
    [live] = app.state.pool._live.values()
    assert live.agent.policy_origin == "cache"


def test_transcript_has_every_turn(client: TestClient, workspace: Path) -> None:
    """GET /api/sessions/{id}: the robot's first line (user null), then each user line with its reply;
    the store has the turns, so the agents write no JSON-lines transcripts of their own."""
    session, last = converse(client, ScriptedPerson("delivery", "coffee", "Bob"))
    data = client.get(f"/api/sessions/{session}").json()
    assert data["session"] == session and data["done"] is True
    assert data["turns"][0] == {"user": None, "robot": "How can I help you?"}
    assert data["turns"][-1]["robot"] == last["text"]
    assert all(t["user"] for t in data["turns"][1:])
    assert data["request"] == {"task": "delivery", "item": "coffee", "recipient": "bob"} == last["request"]
    assert client.app.state.store.session(session)["turns"] == len(data["turns"]) - 1
    assert not (workspace / "transcripts").exists()


# ------------------------------------------------------------------------- states and errors


def test_ids_are_unguessable_and_distinct(client: TestClient) -> None:
    """Session ids are 22 URL-safe characters (128 random bits), different every time."""
    ids = {client.post("/api/sessions").json()["session"] for _ in range(3)}
    assert len(ids) == 3 and all(re.fullmatch(r"[A-Za-z0-9_-]{22}", i) for i in ids)


def test_session_states_give_404_and_409(client: TestClient) -> None:
    """Unknown id: 404 everywhere; survey before the end: 409; turn after the end: 409; second survey: 409."""
    for method, path, body in [("post", "/api/sessions/nope/turns", {"text": "hi"}), ("get", "/api/sessions/nope", None),
                               ("post", "/api/sessions/nope/survey", {"q1": 1, "q2": 1, "q3": 1, "q4": 1})]:
        r = client.request(method.upper(), path, json=body)
        assert r.status_code == 404 and "nope" in r.json()["error"]
    opened = client.post("/api/sessions").json()["session"]
    early = client.post(f"/api/sessions/{opened}/survey", json={"q1": 1, "q2": 1, "q3": 1, "q4": 1})
    assert early.status_code == 409 and "finish the dialog" in early.json()["error"]
    session, _ = converse(client, ScriptedPerson("delivery", "coffee", "Bob"))
    after = client.post(f"/api/sessions/{session}/turns", json={"text": "and a coke"})
    assert after.status_code == 409 and "ended" in after.json()["error"]
    assert client.post(f"/api/sessions/{session}/survey", json={"q1": 0, "q2": 1, "q3": 2, "q4": 3}).status_code == 201
    twice = client.post(f"/api/sessions/{session}/survey", json={"q1": 4, "q2": 4, "q3": 4, "q4": 4})
    assert twice.status_code == 409 and "already" in twice.json()["error"]
    assert client.app.state.store.survey(session)["q1"] == 0  # the first survey stands


@pytest.mark.parametrize("q", [-1, 5, 2.5, "3", True, None])
def test_survey_answers_out_of_range_are_422(shared: TestClient, ended: str, q: Any) -> None:
    """Each answer is an integer 0..4; anything else is a 422 naming the field."""
    r = shared.post(f"/api/sessions/{ended}/survey", json={"q1": 1, "q2": q, "q3": 1, "q4": 1})
    assert r.status_code == 422 and "q2" in r.json()["error"]
    assert shared.app.state.store.survey(ended) is None


def test_agents_can_be_chosen_and_unknown_ones_are_refused(client: TestClient) -> None:
    """A registered agent is used (and stored); an unknown one is a 422 listing the known."""
    r = client.post("/api/sessions", json={"agent": "static"})
    assert r.status_code == 201
    assert client.app.state.store.session(r.json()["session"])["agent"] == "static"
    bad = client.post("/api/sessions", json={"agent": "hal-9000"})
    assert bad.status_code == 422 and "dual-track" in bad.json()["error"]


def test_too_many_sessions_is_503(workspace: Path) -> None:
    """With max_sessions=2 the third live dialog is refused with 503 and Retry-After; an ended one frees a place."""
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST, limits=Limits(max_sessions=2))
    with TestClient(app) as c:
        first = c.post("/api/sessions").json()["session"]
        assert c.post("/api/sessions").status_code == 201
        full = c.post("/api/sessions")
        assert full.status_code == 503 and full.headers["retry-after"] and "try again" in full.json()["error"]
        assert c.post(f"/api/sessions/{first}/turns", json={"text": "bye"}).json()["done"] is True
        assert c.post("/api/sessions").status_code == 201


def test_idle_session_expires_and_its_name_is_undone(workspace: Path) -> None:
    """A dialog idle past idle_seconds ends like a "bye": its turns are 404 and the name it learned
    unconfirmed is taken out of the KB again."""
    now = [0.0]
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST, limits=Limits(idle_seconds=60))
    pool = app.state.pool
    pool._clock = lambda: now[0]
    with TestClient(app) as c:
        opened = c.post("/api/sessions").json()
        session, action = opened["session"], opened["action"]
        person = ScriptedPerson("delivery", "coffee", "Nate")
        while True:
            data = c.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
            action = data["action"]
            if data["learned"]:
                break
        assert "nate" in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
        now[0] = 61.0
        assert pool.expire() == 1 and pool.live_count() == 0
        gone = c.post(f"/api/sessions/{session}/turns", json={"text": "yes"})
        assert gone.status_code == 404 and "expired" in gone.json()["error"]
        assert "nate" not in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}


# ------------------------------------------------------------------------- bad input, never a 500

GARBAGE: list[tuple[str, bytes | None, str]] = [
    ("not json", b"hello robot", "application/json"),
    ("broken json", b'{"text": "hi"', "application/json"),
    ("json array", b'["hi"]', "application/json"),
    ("json null", b"null", "application/json"),
    ("json string", b'"hi"', "application/json"),
    ("number text", b'{"text": 42}', "application/json"),
    ("list text", b'{"text": ["a"]}', "application/json"),
    ("null text", b'{"text": null}', "application/json"),
    ("empty text", b'{"text": ""}', "application/json"),
    ("missing text", b"{}", "application/json"),
    ("extra field", b'{"text": "hi", "admin": true}', "application/json"),
    ("deep nesting", b"[" * 5000 + b"]" * 5000, "application/json"),
    ("text/plain body", b'{"text": "hi"}', "text/plain"),
    ("form body", b"text=hi", "application/x-www-form-urlencoded"),
    ("bad utf-8", b'{"text": "\xff\xfe"}', "application/json"),
    ("no body", None, "application/json"),
    ("too long text", json.dumps({"text": "a" * 5000}).encode(), "application/json"),
]

ODD_LINES = ["\u0000", "   ", "\u202e\u0645\u0631\u062d\u0628\u0627", "🙂" * 100, "'; DROP TABLE sessions; --",
             "a :: b:pe", "name(x, \"y\").", "\\n\\r", "ｂｒｉｎｇ ｃｏｆｆｅｅ", "x" * 400, "bring coffee to " + "nate " * 60]


@pytest.mark.parametrize(("label", "body", "kind"), GARBAGE, ids=[g[0] for g in GARBAGE])
def test_garbage_turn_bodies_are_4xx_json(shared: TestClient, label: str, body: bytes | None, kind: str) -> None:
    """Every malformed turn body is a 4xx with a JSON error, and the session goes on afterwards."""
    session = shared.post("/api/sessions").json()["session"]
    r = shared.post(f"/api/sessions/{session}/turns", content=body, headers={"content-type": kind})
    assert 400 <= r.status_code < 500, (label, r.status_code, r.text)
    assert isinstance(r.json()["error"], str) and r.json()["error"]
    assert shared.post(f"/api/sessions/{session}/turns", json={"text": "bring coffee to bob"}).status_code == 200


@pytest.mark.parametrize(("label", "body", "kind"), GARBAGE[:12], ids=[g[0] for g in GARBAGE[:12]])
def test_garbage_session_and_survey_bodies_are_4xx_json(shared: TestClient, ended: str, label: str, body: bytes | None,
                                                       kind: str) -> None:
    """The same garbage to the other endpoints with a body: 4xx JSON (an empty object starts a session)."""
    r = shared.post("/api/sessions", content=body, headers={"content-type": kind})
    assert r.status_code == 201 or 400 <= r.status_code < 500, (label, r.text)
    s = shared.post(f"/api/sessions/{ended}/survey", content=body, headers={"content-type": kind})
    assert 400 <= s.status_code < 500 and s.json()["error"], (label, s.text)
    assert shared.app.state.store.survey(ended) is None


def test_odd_lines_get_a_reply(shared: TestClient) -> None:
    """Control characters, right-to-left text, emoji, ASP and lexicon syntax, full-width letters:
    each is a line the robot answers (200), none is a 500 or learned as syntax."""
    for line in ODD_LINES:
        session = shared.post("/api/sessions").json()["session"]
        r = shared.post(f"/api/sessions/{session}/turns", json={"text": line})
        assert r.status_code == 200, (line[:20], r.text)
        assert isinstance(r.json()["text"], str)


@pytest.mark.parametrize("session", ["..", "..%2F..%2Fetc", "a/b", "%00", "x" * 300, "😀", "study.sqlite3"])
def test_ids_with_path_characters_are_404(shared: TestClient, session: str) -> None:
    """An id that is no session (path characters, NUL, huge, unicode) is a 404 JSON, on every route."""
    for method, suffix, body in [("POST", "/turns", {"text": "hi"}), ("GET", "", None), ("POST", "/survey", {"q1": 1, "q2": 1, "q3": 1, "q4": 1})]:
        r = shared.request(method, f"/api/sessions/{session}{suffix}", json=body)
        assert r.status_code in (404, 405), (session, suffix, r.status_code)
        assert r.json()["error"]


def test_big_bodies_are_413(client: TestClient) -> None:
    """A body over the limit is a 413 JSON, by its Content-Length or streamed without one."""
    session = client.post("/api/sessions").json()["session"]
    big = json.dumps({"text": "a" * 20_000}).encode()
    r = client.post(f"/api/sessions/{session}/turns", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413 and "limit" in r.json()["error"]

    def chunks():
        for _ in range(40):
            yield b"a" * 1024

    streamed = client.post(f"/api/sessions/{session}/turns", content=chunks(), headers={"content-type": "application/json"})
    assert streamed.status_code == 413


def test_unknown_routes_and_methods_are_json(client: TestClient) -> None:
    """404 and 405 from routing are JSON errors too."""
    r = client.get("/api/nothing")
    assert r.status_code == 404 and "no such endpoint" in r.json()["error"]
    m = client.delete("/api/sessions")
    assert m.status_code == 405 and "not allowed" in m.json()["error"]


def test_internal_error_is_a_json_500(workspace: Path) -> None:
    """A genuine bug (here: the pool raising) is a 500 with the same JSON shape, naming no internals."""
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST)

    def broken(*args: Any, **kwargs: Any) -> None:
        raise RuntimeError("secret internals")

    app.state.pool.transcript = broken
    with TestClient(app, raise_server_exceptions=False) as c:
        r = c.get("/api/sessions/anything")
    assert r.status_code == 500
    assert "internal error" in r.json()["error"] and "secret" not in r.text


@pytest.mark.parametrize(
    ("field", "value"),
    [("max_sessions", 0), ("max_sessions", 1.5), ("max_body_bytes", -1), ("idle_seconds", 0), ("max_input_chars", 0),
     ("max_input_chars", True)],
)
def test_limits_out_of_range_name_the_field(field: str, value: Any) -> None:
    """Limits refuses a value out of range with a ValueError naming the field."""
    with pytest.raises(ValueError, match=f"Limits.{field}"):
        Limits(**{field: value})


def test_line_limit_follows_the_limits(workspace: Path) -> None:
    """Limits(max_input_chars=10): an 11-character line is a 422 that says the limit; 10 characters are answered."""
    with TestClient(create_app(workspace, admin_token=TOKEN, agent_params=FAST, limits=Limits(max_input_chars=10))) as c:
        session = c.post("/api/sessions").json()["session"]
        too_long = c.post(f"/api/sessions/{session}/turns", json={"text": "a" * 11})
        assert too_long.status_code == 422 and "at most 10 characters" in too_long.json()["error"]
        assert c.post(f"/api/sessions/{session}/turns", json={"text": "a" * 10}).status_code == 200


# ------------------------------------------------------------------------- admin


def test_admin_endpoints_need_the_token(client: TestClient) -> None:
    """Without or with a wrong token: 401; with it (header or query): the export and the session list."""
    converse(client, ScriptedPerson("delivery", "coffee", "Bob"))
    for path in ("/api/admin/export", "/api/admin/sessions", "/api/admin/report"):
        assert client.get(path).status_code == 401
        assert client.get(path, headers={"Authorization": "Bearer wrong"}).status_code == 401
        assert client.get(path + "?token=wrong").status_code == 401
    export = client.get("/api/admin/export", headers={"Authorization": f"Bearer {TOKEN}"})
    assert export.status_code == 200
    assert set(export.json()) == {"meta", "participants", "sessions", "turns", "surveys"}
    listing = client.get(f"/api/admin/sessions?token={TOKEN}").json()
    assert len(listing["sessions"]) == 1 and listing["sessions"][0]["done"] is True


def test_admin_off_without_a_token(workspace: Path) -> None:
    """A service made without an admin token refuses the admin endpoints (401), whatever is sent."""
    with TestClient(create_app(workspace, admin_token=None, agent_params=FAST)) as c:
        assert c.get("/api/admin/export", headers={"Authorization": "Bearer "}).status_code == 401
        assert "no admin token" in c.get("/api/admin/export?token=x").json()["error"]


def test_report_without_the_report_module_is_501(client: TestClient, monkeypatch: pytest.MonkeyPatch) -> None:
    """If the study report cannot be imported the endpoint says so with a 501 JSON."""
    monkeypatch.setitem(sys.modules, "dialog.web.report", None)
    r = client.get(f"/api/admin/report?token={TOKEN}")
    assert r.status_code == 501 and "not installed" in r.json()["error"]


# ------------------------------------------------------------------------- participants and studies


def test_participants_without_a_study_get_one_dialog(client: TestClient) -> None:
    """Plain mode: a participant has one dialog with the default agent; a second is 409; an agent with a
    participant is 422; an unknown participant is 404; /join redirects with a fresh id."""
    made = client.post("/api/participants")
    assert made.status_code == 201 and made.json()["trials"] == 1
    participant = made.json()["participant"]
    assert "conditions" not in made.json()
    session, _ = converse(client, ScriptedPerson("delivery", "coffee", "Bob"), body={"participant": participant})
    row = client.app.state.store.session(session)
    assert (row["participant"], row["trial"], row["agent"]) == (participant, 1, "dual-track")
    again = client.post("/api/sessions", json={"participant": participant})
    assert again.status_code == 409 and "all 1 dialog" in again.json()["error"]
    both = client.post("/api/sessions", json={"participant": participant, "agent": "static"})
    assert both.status_code == 422
    assert client.post("/api/sessions", json={"participant": "ghost"}).status_code == 404
    join = client.get("/join", follow_redirects=False)
    assert join.status_code == 303 and re.fullmatch(r"/\?participant=[A-Za-z0-9_-]{22}", join.headers["location"])


def test_study_mode_runs_each_trial_on_its_own_copy(tmp_path: Path) -> None:
    """With a paper-robot study (per-session KB): a participant's two trials use the two conditions of
    their stored order; a name learned in a trial is not in the workspace's KB or in the next trial's."""
    study = pytest.importorskip("dialog.web.study")
    workspace = tmp_path / "w"
    study.init_study(workspace, "paper-robot", warm_up=False)
    with TestClient(create_app(workspace, admin_token=TOKEN, agent_params=FAST)) as c:
        info = c.get("/api/study").json()
        assert info["preset"] == "paper-robot" and len(info["questions"]) == 4
        assert "Nate" in {card["name"] for card in info["cards"]["people"]}
        participant = c.post("/api/participants").json()["participant"]
        conditions = c.app.state.store.participant(participant)["conditions"]
        assert sorted(conditions) == ["dual-track", "static"]
        agents = []
        for trial in (1, 2):
            opened = c.post("/api/sessions", json={"participant": participant}).json()
            assert (opened["trial"], opened["trials"]) == (trial, 2)
            agents.append(c.app.state.store.session(opened["session"])["agent"])
            c.post(f"/api/sessions/{opened['session']}/turns", json={"text": "bye"})
        assert agents == conditions
        assert c.post("/api/sessions", json={"participant": participant}).status_code == 409
        assert c.get("/api/health").json()["study"] == "paper-robot"
        # the admin report is the study's, as `ccgdialog study report` gives it: its preset and design
        report = c.get("/api/admin/report", headers={"Authorization": f"Bearer {TOKEN}"}).json()
        assert (report["preset"], report["design"]) == ("paper-robot", "within")
        assert report["conditions"] == ["dual-track", "static"]


# ------------------------------------------------------------------------- page, assets, docs


def test_page_and_assets_are_served_from_package_data(client: TestClient) -> None:
    """GET / is the page (HTML), its assets come with their content types; nothing outside the folder."""
    page = client.get("/")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert "<html" in page.text.lower()
    from importlib import resources

    shipped = {p.name for p in resources.files("dialog.web").joinpath("static").iterdir() if p.is_file()}
    expected = {".js": "text/javascript", ".css": "text/css", ".html": "text/html"}
    for name in sorted(shipped):
        suffix = os.path.splitext(name)[1]
        if suffix in expected:
            r = client.get(f"/static/{name}")
            assert r.status_code == 200 and r.headers["content-type"].startswith(expected[suffix]), name
    for bad in ("../app.py", "..%2Fapp.py", ".hidden", "missing.js", "app.py", "%2e%2e%2fstore.py"):
        r = client.get(f"/static/{bad}")
        assert r.status_code == 404 and r.json()["error"], bad


def test_docs_page_is_ours_and_lists_every_endpoint(client: TestClient) -> None:
    """/docs is a self-contained page (no script, no CDN) naming every path of /openapi.json."""
    schema = client.get("/openapi.json").json()
    assert "/api/sessions/{session}/turns" in schema["paths"]
    page = client.get("/docs")
    assert page.status_code == 200 and page.headers["content-type"].startswith("text/html")
    assert "<script" not in page.text and not re.search(r"""(src|href)=["']?(https?:)?//""", page.text)
    for path in schema["paths"]:
        assert path.replace("{", "&#x7b;") in page.text or path in page.text


def test_study_without_a_study_lists_the_kb(client: TestClient, workspace: Path) -> None:
    """Plain mode: /api/study has no preset and the KB's items and people as cards, the four questions."""
    info = client.get("/api/study").json()
    kb = KnowledgeBase(workspace)
    assert info["preset"] is None and len(info["questions"]) == 4 and len(info["scale"]) == 5
    assert [c["id"] for c in info["cards"]["items"]] == [e.identifier for e in kb.entities("item")]
    assert [c["id"] for c in info["cards"]["people"]] == [e.identifier for e in kb.entities("recipient")]
    assert client.get("/api/health").json() == {"ok": True, "study": None, "live": 0}


# ------------------------------------------------------------------------- the real server


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _call(url: str, body: dict[str, Any] | None = None, method: str | None = None) -> tuple[int, dict[str, Any]]:
    data = None if body is None else json.dumps(body).encode()
    request = urllib.request.Request(url, data=data, method=method or ("POST" if data is not None else "GET"),
                                     headers={"content-type": "application/json"})
    try:
        with urllib.request.urlopen(request, timeout=30) as response:
            return response.status, json.loads(response.read())
    except urllib.error.HTTPError as exc:
        return exc.code, json.loads(exc.read())


def test_bind_socket_says_what_to_do() -> None:
    """A port that is taken and an address that is not this machine's each give an OSError saying what to do."""
    from dialog.cli.serve import bind_socket

    taken = bind_socket("127.0.0.1", 0)
    try:
        with pytest.raises(OSError, match="already in use; stop the other server or pick another with --port"):
            bind_socket("127.0.0.1", taken.getsockname()[1])
    finally:
        taken.close()
    with pytest.raises(OSError, match="not an address of this machine"):
        bind_socket("203.0.113.7", 0)  # TEST-NET-3: never a local address


def test_ccgdialog_serve_answers_on_loopback(tmp_path: Path) -> None:
    """`ccgdialog serve` in a subprocess: it prints the URL and token, answers on 127.0.0.1, runs a whole
    dialog that teaches Nate, refuses a second server on the same port and stops on SIGINT; Nate is in
    the KB and the lexicon, and `ccgdialog study report --json` counts the survey."""
    workspace = tmp_path / "w"
    workspace.mkdir()
    (workspace / "agent.yaml").write_text("agent:\n  policy: report\n  learn_words: false\n", encoding="utf-8")
    port = _free_port()
    env = {**os.environ, "CCGDIALOG_ADMIN_TOKEN": "from-env"}
    command = [sys.executable, "-m", "dialog.cli", "serve", "--workspace", str(workspace), "--port", str(port)]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    try:
        lines = [server.stdout.readline() for _ in range(3)]
        assert lines[0].startswith("serving") and f"http://127.0.0.1:{port}/" in lines[0], lines
        assert lines[2].strip() == "admin token: from-env"
        base = f"http://127.0.0.1:{port}"
        assert _call(f"{base}/api/health")[1]["ok"] is True
        status, opened = _call(f"{base}/api/sessions", {})
        assert status == 201
        person, action = ScriptedPerson("delivery", "coffee", "Nate"), opened["action"]
        for _ in range(20):
            status, reply = _call(f"{base}/api/sessions/{opened['session']}/turns", {"text": person.answer(action)})
            assert status == 200
            action = reply["action"]
            if reply["done"]:
                break
        assert reply["request"] == {"task": "delivery", "item": "coffee", "recipient": "nate"} and reply["confirmed"]
        assert _call(f"{base}/api/sessions/{opened['session']}/survey", {"q1": 3, "q2": 3, "q3": 1, "q4": 3})[0] == 201
        assert _call(f"{base}/api/sessions/unknown")[0] == 404
        second = subprocess.run(command, capture_output=True, text=True, timeout=60)
        assert second.returncode == 1 and "already in use" in second.stderr
    finally:
        server.send_signal(2)
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
    assert server.returncode == 0, server.stderr.read()
    assert "nate" in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
    assert parses_to(workspace, "bring coffee to nate", "nate")
    report = subprocess.run([sys.executable, "-m", "dialog.cli", "study", "report", "--workspace", str(workspace), "--json"],
                            capture_output=True, text=True, timeout=120)
    if "invalid choice" not in report.stderr:  # `study report` is the study's command
        assert report.returncode == 0, report.stderr
        assert json.loads(report.stdout)["surveys"] == 1
