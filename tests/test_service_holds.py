"""The web service under faults, bad input and load: no 500, strict JSON, limits that hold.

Each test names the defect it covers (the service's list: a full disk gave 500, one static
session made the admin report a permanent 500, a long asset name gave 500, ...). The agents run
with the report policy (no policy solves), as in ``test_web_api.py``.
"""

from __future__ import annotations

import errno
import io
import json
import sqlite3
from contextlib import redirect_stdout
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("fastapi")
pytest.importorskip("httpx")

from fastapi.testclient import TestClient  # noqa: E402

from dialog.web._json import dumps, finite  # noqa: E402
from dialog.web._script import ScriptedPerson  # noqa: E402
from dialog.web.app import create_app  # noqa: E402
from dialog.web.errors import StorageFull  # noqa: E402
from dialog.web.sessions import Limits  # noqa: E402
from dialog.web.store import StudyStore  # noqa: E402
from test_web_api import converse  # noqa: E402  (one whole dialog over the API, shared with the API tests)

FAST = {"policy": "report", "learn_words": False}
TOKEN = "test-admin-token"


def _strict(text: str) -> Any:
    """``json.loads`` that refuses ``Infinity``, ``-Infinity`` and ``NaN`` (as browsers' JSON.parse does)."""

    def refuse(name: str) -> Any:
        raise ValueError(f"{name} is not JSON")

    return json.loads(text, parse_constant=refuse)


def _no_space(*args: Any, **kwargs: Any) -> None:
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    return tmp_path / "w"


@pytest.fixture
def app(workspace: Path) -> Any:
    return create_app(workspace, admin_token=TOKEN, agent_params=FAST)


@pytest.fixture
def client(app: Any) -> TestClient:
    with TestClient(app, raise_server_exceptions=False) as c:
        yield c


# --------------------------------------------------------------------------- a full disk


def test_full_disk_on_a_turn_is_507_and_the_dialog_goes_on(client: TestClient, app: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    """Defect: a full disk gave HTTP 500. Now the turn is 507 with a plain message and Retry-After; the
    agent heard the line once, and the same line sent again (room again) gets the reply it made then,
    stored once, after which the dialog ends as any other."""
    pool = app.state.pool
    opened = client.post("/api/sessions").json()
    session = opened["session"]
    monkeypatch.setattr(StudyStore, "add_turn", _no_space)
    refused = client.post(f"/api/sessions/{session}/turns", json={"text": "bring coffee to bob"})
    assert refused.status_code == 507, refused.text
    assert "disk is full" in refused.json()["error"] and "send it again" in refused.json()["error"]
    assert refused.headers["retry-after"] == "60"
    monkeypatch.undo()
    agent = pool._live[session].agent
    heard = len(agent.turns)
    again = client.post(f"/api/sessions/{session}/turns", json={"text": "bring coffee to bob"})
    assert again.status_code == 200, again.text
    assert len(agent.turns) == heard  # answered from what was kept, not asked a second time
    stored = client.get(f"/api/sessions/{session}").json()["turns"]
    assert [t["user"] for t in stored] == [None, "bring coffee to bob"]
    assert stored[1]["robot"] == again.json()["text"]
    person = ScriptedPerson("delivery", "coffee", "Bob")
    action = again.json()["action"]
    for _ in range(10):
        data = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
        if data["done"]:
            break
        action = data["action"]
    assert data["request"] == {"task": "delivery", "item": "coffee", "recipient": "bob"}


def test_full_disk_at_the_end_keeps_the_outcome_for_the_next_try(client: TestClient, app: Any,
                                                                monkeypatch: pytest.MonkeyPatch) -> None:
    """Defect: a full disk gave HTTP 500. The last turn (the outcome's write) refused with 507 leaves the
    session live; sent again, the line gets the same ending and the store then says done."""
    session = client.post("/api/sessions").json()["session"]
    monkeypatch.setattr(StudyStore, "finish_session", _no_space)
    refused = client.post(f"/api/sessions/{session}/turns", json={"text": "bye"})
    assert refused.status_code == 507
    assert app.state.pool.live_count() == 1
    monkeypatch.undo()
    again = client.post(f"/api/sessions/{session}/turns", json={"text": "bye"})
    assert again.status_code == 200 and again.json()["done"] is True
    assert client.get(f"/api/sessions/{session}").json()["done"] is True
    assert app.state.pool.live_count() == 0


def test_full_disk_on_open_and_survey_is_507(client: TestClient, app: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    """Defect: a full disk gave HTTP 500. Opening a dialog is 507 and leaves nothing live; a survey is 507
    and can be sent again."""
    with monkeypatch.context() as m:
        m.setattr(StudyStore, "add_session", _no_space)
        refused = client.post("/api/sessions")
    assert refused.status_code == 507 and "disk is full" in refused.json()["error"]
    assert app.state.pool.live_count() == 0
    session = client.post("/api/sessions").json()["session"]
    assert client.post(f"/api/sessions/{session}/turns", json={"text": "bye"}).json()["done"]
    answers = {"q1": 4, "q2": 3, "q3": 0, "q4": 4}
    with monkeypatch.context() as m:
        m.setattr(StudyStore, "add_survey", _no_space)
        assert client.post(f"/api/sessions/{session}/survey", json=answers).status_code == 507
    assert client.post(f"/api/sessions/{session}/survey", json=answers).status_code == 201


class _FullConnection:
    """A SQLite connection whose inserts fail as on a full disk (SQLITE_FULL)."""

    def __init__(self, conn: sqlite3.Connection) -> None:
        self._conn = conn

    def execute(self, sql: str, *args: Any) -> Any:
        if sql.lstrip().upper().startswith("INSERT"):
            raise sqlite3.OperationalError("database or disk is full")
        return self._conn.execute(sql, *args)

    def __getattr__(self, name: str) -> Any:
        return getattr(self._conn, name)


def test_sqlite_full_is_storage_full_and_rolls_back(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Defect: a full disk gave HTTP 500. SQLite's "database or disk is full" in a store write is
    :class:`StorageFull` (an ``OSError``), and the transaction is rolled back: nothing half-written."""
    store = StudyStore(tmp_path / "s.sqlite3")
    real = store._write_connection()  # the connection of the store's writes
    monkeypatch.setattr(store, "_write_connection", lambda: _FullConnection(real))
    with pytest.raises(StorageFull, match="disk is full"):
        store.add_session("s1", "dual-track")
    assert not real.in_transaction
    monkeypatch.undo()
    assert store.sessions() == []
    store.add_session("s1", "dual-track")
    assert [s["id"] for s in store.sessions()] == ["s1"]


# --------------------------------------------------------------------------- strict JSON


def test_finite_and_dumps_replace_non_finite_floats() -> None:
    """Defect: ``Infinity`` is not JSON. Every non-finite float becomes null, at any depth."""
    value = {"a": float("inf"), "b": [1.0, float("-inf"), (float("nan"), 2)], "c": "inf"}
    assert finite(value) == {"a": None, "b": [1.0, None, [None, 2]], "c": "inf"}
    assert _strict(dumps(value)) == {"a": None, "b": [1.0, None, [None, 2]], "c": "inf"}


def _two_conditions(client: TestClient) -> None:
    """A dual-track dialog that succeeds and a static one that ends with "bye": Fisher's table [[1, 0], [0, 1]]."""
    converse(client, ScriptedPerson("delivery", "coffee", "Bob"))
    session = client.post("/api/sessions", json={"agent": "static"}).json()["session"]
    assert client.post(f"/api/sessions/{session}/turns", json={"text": "bye"}).json()["done"]


def test_admin_report_is_strict_json_after_a_static_session(client: TestClient) -> None:
    """Defect: one ``{"agent": "static"}`` session made /api/admin/report a permanent 500 (the odds ratio of
    [[1, 0], [0, 1]] is 1*1 / (0*0) = inf). Now it is 200, the odds ratio null; Fisher's two-sided p of
    that table is 1 (both tables with these margins have probability 1/2)."""
    _two_conditions(client)
    report = client.get("/api/admin/report", params={"token": TOKEN})
    assert report.status_code == 200, report.text
    data = _strict(report.text)
    success = next(t for t in data["tests"] if t["measure"] == "success")
    assert success["statistic"] is None
    assert success["p_value"] == pytest.approx(1.0)


def test_study_report_json_is_strict(client: TestClient, workspace: Path) -> None:
    """Defect: ``study report --json`` printed ``Infinity``. Now it prints JSON a strict reader takes."""
    from dialog.cli.app import main

    _two_conditions(client)
    out = io.StringIO()
    with redirect_stdout(out):
        assert main(["study", "report", "--workspace", str(workspace), "--json"]) == 0
    assert "Infinity" not in out.getvalue()
    data = _strict(out.getvalue())
    assert next(t for t in data["tests"] if t["measure"] == "success")["statistic"] is None


# --------------------------------------------------------------------------- odd asset names


@pytest.mark.parametrize("name", ["a" * 5000 + ".js", "a" * 300 + ".css", "b" * 120 + ".js", "app.js" + "x" * 4000])
def test_long_asset_names_are_404(client: TestClient, name: str) -> None:
    """Defect: a 5,000-character static file name gave 500 (the file system's "File name too long").
    Every such name is a JSON 404."""
    response = client.get(f"/static/{name}")
    assert response.status_code == 404
    assert "no asset" in response.json()["error"]
    assert len(response.text) < 500  # the name is not echoed back whole


# --------------------------------------------------------------------------- idle dialogs


def _wait_for(condition: Any, seconds: float = 20.0) -> bool:
    """Poll ``condition`` until it holds or ``seconds`` pass (a bound, not a timing assertion)."""
    import time

    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.02)
    return bool(condition())


def test_idle_dialogs_end_on_a_timer(workspace: Path) -> None:
    """Defect: idle sessions expired only when another session opened. With nobody opening one, the
    idle dialog ends on the sweep's timer: no longer live, its turns refused, its row finished."""
    limits = Limits(idle_seconds=0.2, sweep_seconds=0.05)
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST, limits=limits)
    with TestClient(app, raise_server_exceptions=False) as c:
        session = c.post("/api/sessions").json()["session"]
        assert _wait_for(lambda: app.state.pool.live_count() == 0)
        assert app.state.store.session(session)["finished"] is not None
        assert c.post(f"/api/sessions/{session}/turns", json={"text": "bye"}).status_code == 404


@pytest.mark.parametrize("field, value", [("sweep_seconds", 0), ("sweep_seconds", float("nan")),
                                          ("idle_seconds", float("inf")), ("idle_seconds", float("nan"))])
def test_sweep_and_idle_limits_must_be_finite_and_positive(field: str, value: float) -> None:
    """Defect: ``serve --idle-minutes nan`` was taken. A non-finite or non-positive time is refused, naming the field."""
    with pytest.raises(ValueError, match=f"Limits.{field}"):
        Limits(**{field: value})


def test_serve_refuses_idle_minutes_nan(capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: ``serve --idle-minutes nan`` started a server whose dialogs never expire. Now it is a clear option error, exit 2."""
    from dialog.cli.app import main

    with pytest.raises(SystemExit) as stopped:  # an argparse option error
        main(["serve", "--idle-minutes", "nan", "--port", "0"])
    assert stopped.value.code == 2
    assert "--idle-minutes" in capsys.readouterr().err


# --------------------------------------------------------------------------- the Host header


@pytest.mark.parametrize("host, status", [
    ("127.0.0.1:8000", 200), ("localhost", 200), ("LOCALHOST:80", 200), ("[::1]:8000", 200), ("localhost.", 200),
    ("evil.example", 400), ("127.0.0.1.evil.example", 400), ("localhost.evil.example:8000", 400), ("", 400),
    ("robot.lab", 200),
])
def test_host_header_allow_list(workspace: Path, host: str, status: int) -> None:
    """Defect: no Host-header check (DNS rebinding could drive a local server). Loopback names and the
    server's own names are answered; any other name is a JSON 400 that says why."""
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST, allowed_hosts=("robot.lab",))
    with TestClient(app, base_url="http://127.0.0.1") as c:
        response = c.get("/api/health", headers={"host": host})
        assert response.status_code == status
        if status == 400:
            assert "host name" in response.json()["error"]
            assert c.post("/api/sessions", headers={"host": host}).status_code == 400
            assert app.state.pool.live_count() == 0


def test_served_names_are_the_host_and_extra_names() -> None:
    """The serve command answers to its --host and --allow-host names; for a wildcard address to this machine's name."""
    import socket

    from dialog.cli.serve import served_names

    assert served_names("10.1.2.3", ["robot.lab"]) == ("robot.lab", "10.1.2.3")
    assert socket.gethostname() in served_names("0.0.0.0")


# --------------------------------------------------------------------------- per-client limits


def test_opens_per_minute_per_client_are_limited(workspace: Path) -> None:
    """Defect: unauthenticated opens had no limit (200 opens: 3 GB, then 503 for everyone). With 3 opens a
    minute the 4th from one address is 429 with a Retry-After of the seconds left in its window (60 at a
    frozen clock), and a participant id counts the same; another address is not held back."""
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST, limits=Limits(opens_per_minute=3))
    with TestClient(app, raise_server_exceptions=False) as c:
        for _ in range(2):
            assert c.post("/api/sessions").status_code == 201
        assert c.post("/api/participants").status_code == 201
        refused = c.post("/api/sessions")
        assert refused.status_code == 429
        assert 1 <= int(refused.headers["retry-after"]) <= 60
        assert "too many dialogs" in refused.json()["error"]
        assert c.get("/join", follow_redirects=False).status_code == 429
        assert app.state.pool.live_count() == 2
        other = TestClient(app, base_url="http://127.0.0.1", client=("10.0.0.7", 5000))  # the lifespan is c's
        assert other.post("/api/sessions").status_code == 201


def test_open_rate_window_slides() -> None:
    """The window is the last 60 s: an open leaves it 60 s after it was made (worked by hand below)."""
    from dialog.web.ratelimit import OpenRate

    now = [0.0]
    rate = OpenRate(2, clock=lambda: now[0])
    assert rate.take("a") == 0.0          # t = 0
    now[0] = 10.0
    assert rate.take("a") == 0.0          # t = 10: window [0, 10] full
    now[0] = 20.0
    assert rate.take("a") == pytest.approx(40.0)   # the open at 0 leaves at 60
    now[0] = 60.0
    assert rate.take("a") == 0.0          # it has left; now [10, 60]
    assert rate.take("a") == pytest.approx(10.0)   # the open at 10 leaves at 70
    now[0] = 200.0
    assert rate.take("b") == 0.0
    assert rate.clients() == 1            # "a" had nothing left in its window: forgotten


def test_live_dialogs_per_client_are_capped(workspace: Path) -> None:
    """Defect: one client could hold every place of the pool. With 2 per client the 3rd live dialog of
    one address is 429; ending one frees its place."""
    limits = Limits(max_sessions_per_client=2, opens_per_minute=100)
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST, limits=limits)
    with TestClient(app, raise_server_exceptions=False) as c:
        first = c.post("/api/sessions").json()["session"]
        assert c.post("/api/sessions").status_code == 201
        refused = c.post("/api/sessions")
        assert refused.status_code == 429 and "under way" in refused.json()["error"]
        assert c.post(f"/api/sessions/{first}/turns", json={"text": "bye"}).json()["done"]
        assert c.post("/api/sessions").status_code == 201


def test_too_many_live_dialogs_is_a_clear_503(workspace: Path) -> None:
    """The cap on live dialogs of the whole service: one more is a 503 that says to try again, with Retry-After."""
    limits = Limits(max_sessions=1)
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST, limits=limits)
    with TestClient(app, raise_server_exceptions=False) as c:
        assert c.post("/api/sessions").status_code == 201
        other = TestClient(app, base_url="http://127.0.0.1", client=("10.0.0.8", 1))
        full = other.post("/api/sessions")
        assert full.status_code == 503 and "try again" in full.json()["error"] and full.headers["retry-after"] == "60"


# --------------------------------------------------------------------------- lines over the limit

TOO_LONG_400 = "That is too long for me: at most 400 characters, please say it in fewer words."


def test_a_long_line_is_refused_in_plain_words_and_not_heard(client: TestClient, app: Any) -> None:
    """Defect: the page got the raw "String should have at most 400 characters". A 401-character line is
    a 422 whose error is the robot's plain sentence; the agent did not hear it and the store has no turn
    for it; the dialog goes on."""
    session = client.post("/api/sessions").json()["session"]
    agent = app.state.pool._live[session].agent
    heard = len(agent.turns)
    refused = client.post(f"/api/sessions/{session}/turns", json={"text": "coffee " * 57 + "xx"})  # 401 characters
    assert refused.status_code == 422
    assert refused.json()["error"] == TOO_LONG_400
    assert "String should" not in refused.text
    assert len(agent.turns) == heard
    assert [t["user"] for t in client.get(f"/api/sessions/{session}").json()["turns"]] == [None]
    assert client.post(f"/api/sessions/{session}/turns", json={"text": "x" * 400}).status_code == 200
    assert client.get("/api/study").json()["max_input_chars"] == 400


def test_chat_refuses_a_long_line_the_same_way(tmp_path: Path) -> None:
    """Defect: chat cut a line over 400 characters silently (and acted on the cut words). Now the robot
    says the page's sentence, the agent does not hear the line, and the dialog goes on to its end."""
    from dialog.cli.chat import run_chat

    long_line = "bring the coffee to " + "bob and " * 60  # 500 characters
    out, err = io.StringIO(), io.StringIO()
    code = run_chat(tmp_path / "w", stdin=io.StringIO(long_line + "\nbye\n"), stdout=out, stderr=err,
                    params=FAST, transcript=False)
    assert code == 0
    lines = out.getvalue().splitlines()
    refusal = lines.index(f"robot: {TOO_LONG_400}")
    assert lines[refusal - 1].startswith("you:   bring the coffee to bob and")
    assert "request: none (you ended the dialog)" in lines


def test_too_long_says_the_limit() -> None:
    """The refusal names the limit it was given and is ``None`` at or under it."""
    from dialog.nlg import too_long

    assert too_long("a" * 10, 10) is None
    assert too_long("a" * 11, 10) == "That is too long for me: at most 10 characters, please say it in fewer words."


# --------------------------------------------------------------------------- what a participant sees


def _no_hint(text: str) -> None:
    assert "known" not in text.lower(), "a known/unknown hint in the API"


def test_study_cards_have_no_known_hint_and_show_rooms(tmp_path: Path) -> None:
    """Defects: /api/study sent ``"known": false`` for each card the robot lacks (a participant could see
    which names to expect questions about), and rooms were missing from the cards. Now each card is
    ``{"id", "name"}`` sorted by name (Nate and Priya among the people), and the rooms are the study
    domain's rooms."""
    from dialog.web.study import base_workspace, init_study
    from kb import KnowledgeBase

    workspace = tmp_path / "w"
    init_study(workspace, "paper-robot", warm_up=False)
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST)
    with TestClient(app) as c:
        response = c.get("/api/study")
    _no_hint(response.text)
    cards = response.json()["cards"]
    assert {"Nate", "Priya"} <= {card["name"] for card in cards["people"]}
    for kind in ("items", "people", "rooms"):
        assert all(set(card) == {"id", "name"} for card in cards[kind])
        names = [card["name"] for card in cards[kind]]
        assert names == sorted(names, key=str.casefold)
    rooms = KnowledgeBase(base_workspace(workspace)).entities("room")
    assert sorted(card["id"] for card in cards["rooms"]) == sorted(e.identifier for e in rooms)
    assert len(cards["rooms"]) == 4  # the shipped domain's conference room, kitchen, lab and office


def test_plain_cards_have_no_hint_and_show_rooms(client: TestClient) -> None:
    """Defect: plain mode's cards carried ``"known": true``. Now no hint, and the shipped domain's four rooms."""
    response = client.get("/api/study")
    _no_hint(response.text)
    assert [c["name"] for c in response.json()["cards"]["rooms"]] == ["conference room", "kitchen", "lab", "office"]


def test_a_name_learned_unconfirmed_is_not_on_other_visitors_cards(client: TestClient, workspace: Path) -> None:
    """Defect: in the plain service a name one dialog learned, before its person confirmed, showed in
    other visitors' people list. Now it is hidden while unconfirmed (though in the KB), and shown once
    the dialog that learned it is confirmed."""
    from kb import KnowledgeBase

    opened = client.post("/api/sessions").json()
    session, action = opened["session"], opened["action"]
    person = ScriptedPerson("delivery", "coffee", "Nate")
    for _ in range(12):
        data = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
        action = data["action"]
        if data["learned"]:
            break
    assert "nate" in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
    people = {c["id"] for c in client.get("/api/study").json()["cards"]["people"]}
    assert "nate" not in people and "bob" in people
    for _ in range(12):
        if data["done"]:
            break
        data = client.post(f"/api/sessions/{session}/turns", json={"text": person.answer(action)}).json()
        action = data["action"]
    assert data["confirmed"] is True
    assert "nate" in {c["id"] for c in client.get("/api/study").json()["cards"]["people"]}


def test_likert_colours_follow_each_questions_good_direction() -> None:
    """Defect: the Likert plot coloured Q3's good answer ("frustrated": strongly disagree) red. RdYlGn runs
    red (low) to green (high): for Q1, Q2, Q4 answer 0 is red and 4 green; for Q3 the other way round."""
    from dialog.web.report import study_report

    report = study_report({"sessions": [], "surveys": [], "participants": []}, None)

    def red(rgba: tuple[float, ...]) -> bool:
        return rgba[0] > rgba[1]

    for q in (0, 1, 3):
        colors = report.answer_colors(q)
        assert red(colors[0]) and not red(colors[4])
    q3 = report.answer_colors(2)
    assert not red(q3[0]) and red(q3[4])
    assert report.questions[2] == "The robot frustrated me"


# --------------------------------------------------------------------------- the store on disk and study runs


def _tables_of_file_alone(path: Path, scratch: Path) -> list[str]:
    """The tables a copy of ``path`` alone (no -wal, no -shm beside it) holds."""
    import shutil

    scratch.mkdir()
    copy = scratch / "copy.sqlite3"
    shutil.copyfile(path, copy)
    conn = sqlite3.connect(copy)
    try:
        return sorted(r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'"))
    finally:
        conn.close()


def test_shutdown_checkpoints_the_wal(workspace: Path, tmp_path: Path) -> None:
    """Defect: a backup that copied study.sqlite3 without its -wal file held no tables. After the service
    stops, the log is written into the file: a copy of the file alone has the tables and the sessions."""
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST)
    with TestClient(app) as c:
        converse(c, ScriptedPerson("delivery", "coffee", "Bob"))
    path = app.state.store.path
    wal = path.with_name(path.name + "-wal")
    assert not wal.exists() or wal.stat().st_size == 0
    assert {"meta", "participants", "sessions", "surveys", "turns"} <= set(_tables_of_file_alone(path, tmp_path / "copy"))
    conn = sqlite3.connect(tmp_path / "copy" / "copy.sqlite3")
    assert conn.execute("SELECT COUNT(*) FROM sessions").fetchone()[0] == 1
    conn.close()


def test_study_backup_is_a_consistent_copy_while_a_writer_holds_the_log(workspace: Path, tmp_path: Path) -> None:
    """``ccgdialog study backup OUT`` copies with SQLite's backup API: while the store's log is not yet
    checkpointed (a server running), the copy holds every table and row, in one file of its own."""
    from dialog.cli.app import main

    store = StudyStore.open(workspace)
    for k in range(3):
        store.add_session(f"s{k}", "dual-track")
        store.add_turn(f"s{k}", 0, None, "How can I help you?", "reword")
    out = tmp_path / "backup.sqlite3"
    printed = io.StringIO()
    with redirect_stdout(printed):
        assert main(["study", "backup", str(out), "--workspace", str(workspace)]) == 0
    assert "3 sessions" in printed.getvalue()
    assert not out.with_name(out.name + "-wal").exists()
    copy = StudyStore(out)
    assert [s["id"] for s in copy.sessions()] == ["s0", "s1", "s2"]
    assert len(copy.turns("s2")) == 1
    copy.close()
    store.close()


def test_study_backup_refuses_what_it_should_in_one_line(workspace: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A missing store, an existing OUT without --force: one line saying why, exit 1, never a traceback."""
    from dialog.cli.app import main

    assert main(["study", "backup", str(tmp_path / "b.sqlite3"), "--workspace", str(tmp_path / "none")]) == 1
    assert "no study store" in capsys.readouterr().err
    StudyStore.open(workspace).close()
    (tmp_path / "taken.sqlite3").write_text("x")
    assert main(["study", "backup", str(tmp_path / "taken.sqlite3"), "--workspace", str(workspace)]) == 1
    err = capsys.readouterr().err
    assert "exists already" in err and "Traceback" not in err


def test_study_runs_of_ended_dialogs_are_pruned(tmp_path: Path) -> None:
    """Defect: in study mode 300 open+bye requests left 300 run directories, never cleaned. With
    keep_runs=2, after 5 ended dialogs and 1 live one there are 3 copies: the 2 newest ended and the live one."""
    from dialog.web.study import init_study

    workspace = tmp_path / "w"
    init_study(workspace, "paper-mturk", warm_up=False)
    app = create_app(workspace, admin_token=TOKEN, agent_params=FAST, limits=Limits(keep_runs=2))
    runs = workspace / "study" / "runs"
    with TestClient(app) as c:
        ended = []
        for _ in range(5):
            participant = c.post("/api/participants").json()["participant"]
            session = c.post("/api/sessions", json={"participant": participant}).json()["session"]
            assert c.post(f"/api/sessions/{session}/turns", json={"text": "bye"}).json()["done"]
            ended.append(session)
        participant = c.post("/api/participants").json()["participant"]
        live = c.post("/api/sessions", json={"participant": participant}).json()["session"]
        left = sorted(p.name for p in runs.iterdir() if not p.name.startswith("."))
        assert live in left and len(left) == 3
        assert set(left) - {live} <= set(ended[-3:])
        assert c.post(f"/api/sessions/{live}/turns", json={"text": "bye"}).status_code == 200


# --------------------------------------------------------------------------- session memory


def test_sessions_of_one_domain_share_models_and_policies(tmp_path: Path) -> None:
    """Defect: each live session held its own models and policy (8.6-15 MB a session). Two sessions on
    one domain now hold the very same model and policy objects (and the policy's arrays are read-only,
    so neither can change them under the other); each keeps its own belief."""
    from dialog.web.sessions import SessionPool

    workspace = tmp_path / "w"
    workspace.mkdir()
    store = StudyStore.open(workspace)
    pool = SessionPool(workspace, store, agent_params={"learn_words": False})
    pool.warm()
    a, b = (pool._live[pool.open().session].agent for _ in range(2))
    assert a.manager.dialog is b.manager.dialog
    assert a.manager.knowledge is b.manager.knowledge
    assert a.manager.policy is b.manager.policy
    assert not a.manager.policy.vectors.flags.writeable
    import numpy as np

    uniform = b.manager.dialog.uniform_belief()
    a.respond("bring coffee to bob")
    assert np.allclose(b.manager.belief, uniform)  # b's belief is its own: a's turn did not move it
    assert not np.allclose(a.manager.belief, uniform)
    pool.close()
    store.close()


def test_a_new_session_borrows_a_running_solve_instead_of_waiting(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Defect: with learners present, opening a session waited behind their policy solves (p50 118 s).
    An agent whose model another dialog's background solve is solving (the same name learned on the
    shared workspace) now starts with that dialog's ready policy, never waiting for the solve; once the
    solve has ended and cached its policy, the next turn takes the cached one."""
    import threading

    from dialog import _agent_backends as backends
    from dialog.agent import Agent, _models
    from dialog.pomdp.cache import store_policy
    from dialog.ready import BackgroundSolve
    from kb import KnowledgeBase

    monkeypatch.setenv("CCGDIALOG_NO_SHIPPED_POLICIES", "1")  # nothing cached, nothing shipped: a solve would be needed
    workspace = tmp_path / "w"
    KnowledgeBase(workspace)
    from dialog.agent import load_agent_params

    params = {"transcript": False, "policy": "solve", "learn_words": False}
    noise = load_agent_params(params, workspace=workspace).noise_model
    dialog, _, _ = _models(backends.kb_requests(backends.open_kb(workspace)), workspace, "solve", noise)
    from dialog.agent import report_policy as ready_values

    lent = ready_values(dialog)
    release = threading.Event()

    def work(checkpoint: Any) -> Any:
        release.wait(60)
        return None

    job = BackgroundSolve(work, dialog, workspace=workspace)
    job.ready = lent
    job.start()

    def no_waiting(self: Any, timeout: float | None = None) -> bool:
        raise AssertionError("the new agent waited for another dialog's solve")

    monkeypatch.setattr(BackgroundSolve, "wait", no_waiting)
    agent = Agent(workspace, params=params)
    assert agent.manager.policy is lent
    assert "another dialog" in agent.policy_origin
    monkeypatch.undo()
    store_policy(dialog.pomdp, lent, workspace)  # what the finished solve would have cached
    release.set()
    job.wait(30)
    agent.start()
    agent.respond("bring coffee to bob")
    assert agent.policy_origin.startswith("cache")
    assert agent.manager.policy is not lent


def test_every_endpoint_answers_strict_json(client: TestClient, app: Any, monkeypatch: pytest.MonkeyPatch) -> None:
    """Defect: a non-finite number made a response ``Infinity`` (not JSON) or a 500. Every route's JSON goes
    through the strict encoder: a non-finite value anywhere is ``null``, and the answer is 200."""
    monkeypatch.setattr(app.state.pool, "live_count", lambda: float("inf"))
    response = client.get("/api/health")
    assert response.status_code == 200
    assert _strict(response.text)["live"] is None
