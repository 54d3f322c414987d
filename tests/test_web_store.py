"""The study store: its schema, round trips of every table, refused writes, concurrency and reopening."""

from __future__ import annotations

import sqlite3
import threading
from pathlib import Path

import pytest

from dialog.errors import DialogError
from dialog.web.errors import ParticipantExists, SessionExists, StoreError, SurveyExists, UnknownParticipant, UnknownSession
from dialog.web.store import SCHEMA_VERSION, StudyStore

REQUEST = {"task": "delivery", "item": "coffee", "recipient": "nate"}
LEARNED = [{"kind": "recipient", "identifier": "nate", "surface": "Nate"}]


@pytest.fixture
def store(tmp_path: Path) -> StudyStore:
    s = StudyStore(tmp_path / "study" / "study.sqlite3")
    yield s
    s.close()


def _columns(path: Path, table: str) -> list[str]:
    with sqlite3.connect(path) as conn:
        return [row[1] for row in conn.execute(f"PRAGMA table_info({table})")]


def test_schema_has_the_designed_tables_and_columns(store: StudyStore) -> None:
    """The tables and columns are the shared design's, so the report and other tools can read the file."""
    assert _columns(store.path, "meta") == ["key", "value"]
    assert _columns(store.path, "participants") == ["id", "created", "conditions"]
    assert _columns(store.path, "sessions") == [
        "id", "participant", "trial", "agent", "created", "finished", "done", "confirmed", "request", "learned", "turns",
    ]
    assert _columns(store.path, "turns") == ["session", "n", "at", "user", "robot", "action"]
    assert _columns(store.path, "surveys") == [
        "session", "at", "q1", "q2", "q3", "q4", "intended_item", "intended_recipient",
    ]
    assert store.export()["meta"] == {"schema_version": str(SCHEMA_VERSION)}


def test_file_is_in_wal_mode_with_foreign_keys(store: StudyStore) -> None:
    """The store is in write-ahead-log mode; a turn of an unknown session is refused (foreign keys on)."""
    with sqlite3.connect(store.path) as conn:
        assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    with pytest.raises(UnknownSession):
        store.add_turn("nobody", 0, None, "hello")


def test_open_puts_the_store_in_the_workspace(tmp_path: Path) -> None:
    """StudyStore.open(W) is W/study/study.sqlite3."""
    with StudyStore.open(tmp_path) as s:
        assert s.path == tmp_path / "study" / "study.sqlite3"
        assert s.path.is_file()


def test_session_round_trip_decodes_json_columns(store: StudyStore) -> None:
    """A finished session reads back with its request and learned list as JSON values, flags as booleans."""
    store.add_participant("p1", ["dual-track", "static"])
    store.add_session("s1", "dual-track", participant="p1", trial=1)
    fresh = store.session("s1")
    assert fresh is not None
    assert (fresh["done"], fresh["confirmed"], fresh["request"], fresh["learned"], fresh["finished"]) == (False, False, None, [], None)
    store.finish_session("s1", done=True, confirmed=True, request=REQUEST, learned=LEARNED, turns=4)
    row = store.session("s1")
    assert row is not None
    assert row["request"] == REQUEST
    assert row["learned"] == LEARNED
    assert (row["done"], row["confirmed"], row["turns"], row["participant"], row["trial"]) == (True, True, 4, "p1", 1)
    assert row["finished"] is not None and row["finished"] >= row["created"]
    assert store.participant("p1")["conditions"] == ["dual-track", "static"]
    assert store.sessions(participant="p1") == [row]
    assert store.session("s2") is None and store.participant("p2") is None


def test_request_with_no_item_round_trips(store: StudyStore) -> None:
    """A guidance request has item None (JSON null), kept as None."""
    store.add_session("g", "static")
    store.finish_session("g", done=True, confirmed=False, request={"task": "guidance", "item": None, "recipient": "bob"},
                         learned=[], turns=2)
    assert store.session("g")["request"] == {"task": "guidance", "item": None, "recipient": "bob"}


def test_turns_round_trip_in_order_and_count(store: StudyStore) -> None:
    """Turns come back by n; the robot's first line has user None; the session's turn count follows."""
    store.add_session("s", "dual-track")
    lines = [(0, None, "How can I help you?", "reword"), (2, "yes", "Great.", "report"), (1, "coffee to nate", "Who?", "ask-recipient")]
    for n, user, robot, action in lines:
        store.add_turn("s", n, user, robot, action)
    got = [(t["n"], t["user"], t["robot"], t["action"]) for t in store.turns("s")]
    assert got == sorted(lines)
    assert store.session("s")["turns"] == 2
    with pytest.raises(StoreError, match="already stored"):
        store.add_turn("s", 1, "again", "again")


def test_unicode_survives(store: StudyStore) -> None:
    """Text in any script is stored as written."""
    store.add_session("u", "dual-track")
    store.add_turn("u", 1, "bring café to Zoë 🙂", "Ich bringe es.", None)
    assert store.turns("u")[0]["user"] == "bring café to Zoë 🙂"


def test_second_survey_is_refused(store: StudyStore) -> None:
    """A session has one survey; the second raises SurveyExists and the first stays."""
    store.add_session("s", "dual-track")
    store.add_survey("s", 4, 3, 0, 4, intended_item="coffee", intended_recipient="nate")
    with pytest.raises(SurveyExists):
        store.add_survey("s", 0, 0, 0, 0)
    [survey] = store.surveys()
    assert {k: survey[k] for k in ("session", "q1", "q2", "q3", "q4", "intended_item", "intended_recipient")} == {
        "session": "s", "q1": 4, "q2": 3, "q3": 0, "q4": 4, "intended_item": "coffee", "intended_recipient": "nate",
    }
    assert store.survey("s") == survey


@pytest.mark.parametrize(
    ("answers", "fragment"),
    [((5, 0, 0, 0), "q1 must be an integer 0..4"), ((0, -1, 0, 0), "q2"), ((0, 0, 1.5, 0), "q3"),
     ((0, 0, 0, True), "q4"), ((0, 0, 0, "3"), "q4")],
)
def test_bad_survey_answers_are_refused(store: StudyStore, answers: tuple, fragment: str) -> None:
    """Each answer must be an integer 0..4 (not a bool, float or string); nothing is stored otherwise."""
    store.add_session("s", "dual-track")
    with pytest.raises(StoreError, match=fragment):
        store.add_survey("s", *answers)
    assert store.surveys() == []


def test_refused_writes_name_the_problem(store: StudyStore) -> None:
    """Duplicate ids, unknown references and bad columns raise errors of the web hierarchy."""
    store.add_participant("p", ["dual-track"])
    store.add_session("s", "dual-track")
    with pytest.raises(ParticipantExists):
        store.add_participant("p", ["static"])
    with pytest.raises(SessionExists):
        store.add_session("s", "static")
    with pytest.raises(UnknownParticipant):
        store.add_session("t", "static", participant="ghost")
    with pytest.raises(UnknownSession):
        store.add_survey("ghost", 1, 1, 1, 1)
    with pytest.raises(UnknownSession):
        store.finish_session("ghost", done=True, confirmed=False, request=None, learned=[], turns=0)
    with pytest.raises(StoreError, match="cannot set agent"):
        store.update_session("s", agent="static")
    with pytest.raises(StoreError, match="list of agent names"):
        store.add_participant("q", "dual-track")
    assert issubclass(SurveyExists, DialogError) and issubclass(UnknownSession, LookupError)


def test_twenty_threads_writing_at_once_lose_nothing(store: StudyStore) -> None:
    """20 threads each store a session, 10 turns, an outcome and a survey at the same time: all rows are there."""
    errors: list[BaseException] = []
    start = threading.Barrier(20)

    def participant(k: int) -> None:
        try:
            start.wait()
            sid = f"s{k}"
            store.add_session(sid, "dual-track")
            for n in range(11):
                store.add_turn(sid, n, None if n == 0 else f"line {n}", f"robot {n}", "ask")
            store.finish_session(sid, done=True, confirmed=k % 2 == 0, request=REQUEST, learned=[], turns=10)
            store.add_survey(sid, k % 5, 1, 2, 3)
        except BaseException as exc:  # collected: pytest sees only the main thread's exceptions
            errors.append(exc)

    threads = [threading.Thread(target=participant, args=(k,)) for k in range(20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == []
    data = store.export()
    assert len(data["sessions"]) == 20 and len(data["surveys"]) == 20
    assert len(data["turns"]) == 20 * 11
    assert sorted(s["confirmed"] for s in data["sessions"]) == [False] * 10 + [True] * 10
    assert all(s["turns"] == 10 and s["done"] for s in data["sessions"])


def test_reopen_after_close_sees_everything(tmp_path: Path) -> None:
    """A store closed and opened again (as after a restart) has every row; a closed store refuses calls."""
    path = tmp_path / "s.sqlite3"
    first = StudyStore(path)
    first.add_participant("p", ["dual-track", "static"])
    first.add_session("s", "dual-track", participant="p", trial=1)
    first.add_turn("s", 0, None, "How can I help you?")
    first.finish_session("s", done=True, confirmed=True, request=REQUEST, learned=LEARNED, turns=3)
    first.add_survey("s", 1, 2, 3, 4)
    before = first.export()
    first.close()
    with pytest.raises(StoreError, match="closed"):
        first.sessions()
    again = StudyStore(path)
    assert again.export() == before
    assert again.participant_count() == 1
    again.close()


def test_a_file_that_is_not_a_store_is_refused(tmp_path: Path) -> None:
    """A file that is not SQLite, or a store of another schema version, is refused with its path."""
    junk = tmp_path / "junk.sqlite3"
    junk.write_bytes(b"this is not a database" * 100)
    with pytest.raises(StoreError, match="not a study store"):
        StudyStore(junk)
    other = tmp_path / "other.sqlite3"
    StudyStore(other).close()
    with sqlite3.connect(other) as conn:
        conn.execute("UPDATE meta SET value = '99' WHERE key = 'schema_version'")
    with pytest.raises(StoreError, match="schema version 99"):
        StudyStore(other)


# --------------------------------------------------------------------------- writes under load


def test_many_threads_writing_at_once_all_succeed(tmp_path: Path) -> None:
    """Defect: under load (200 dialogs at once) a write could fail with SQLite's 'database is locked'
    (an HTTP 500): each thread's connection waited in SQLite's busy loop, which polls, so the
    luckiest waiters wrote again and again while one waited out the busy timeout. The writes of
    one process now queue on a lock of their own. With a busy timeout of 1 ms, which any write
    waiting in SQLite's loop would run out of at once, 24 threads each write a session, 40 turns
    (reading the session after each) and the outcome; none fails, and every row is there:
    24 sessions, 24 x 40 = 960 turns, each session's count 39 (the last turn's n)."""
    store = StudyStore(tmp_path / "s.sqlite3", busy_seconds=0.001)
    threads, turns = 24, 40
    errors: list[str] = []
    start = threading.Barrier(threads)

    def write(k: int) -> None:
        try:
            start.wait()
            store.add_session(f"s{k}", "dual-track")
            for n in range(turns):
                store.add_turn(f"s{k}", n, None if n == 0 else "bring coffee to bob", "How can I help you?", "reword")
                assert store.session(f"s{k}")["turns"] == n
            store.finish_session(f"s{k}", done=True, confirmed=True, request=REQUEST, learned=[], turns=turns - 1)
        except Exception as exc:  # every failure is counted, whatever its kind
            errors.append(f"{type(exc).__name__}: {exc}")

    workers = [threading.Thread(target=write, args=(k,)) for k in range(threads)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    assert errors == []
    sessions = store.sessions()
    assert len(sessions) == threads and {s["turns"] for s in sessions} == {turns - 1}
    assert all(s["done"] and s["confirmed"] for s in sessions)
    assert len(store.export()["turns"]) == threads * turns
    store.close()


def test_a_write_waits_for_another_process_holding_the_lock(tmp_path: Path) -> None:
    """Another process's write lock (a connection of its own holding BEGIN IMMEDIATE) is waited for
    past SQLite's busy timeout: the store tries again with a growing pause, and the write lands
    once the other commits."""
    path = tmp_path / "s.sqlite3"
    store = StudyStore(path, busy_seconds=0.01, patience=30.0)
    other = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
    other.execute("BEGIN IMMEDIATE")
    released = threading.Timer(0.4, lambda: other.execute("COMMIT"))
    released.start()
    store.add_session("s1", "dual-track")  # 40 busy timeouts' worth of waiting
    released.join()
    assert [s["id"] for s in store.sessions()] == ["s1"]
    other.close()
    store.close()


def test_a_lock_held_past_the_patience_is_a_clear_error(tmp_path: Path) -> None:
    """A write lock another process holds for longer than the store's patience: StoreBusy (the HTTP
    layer's 503), saying so, and nothing is stored."""
    from dialog.web.errors import StoreBusy

    path = tmp_path / "s.sqlite3"
    store = StudyStore(path, busy_seconds=0.01, patience=0.2)
    other = sqlite3.connect(path, isolation_level=None)
    other.execute("BEGIN IMMEDIATE")
    with pytest.raises(StoreBusy, match="held the store's write lock for over 0.2 s"):
        store.add_session("s1", "dual-track")
    other.execute("COMMIT")
    other.close()
    assert store.sessions() == []
    store.close()
