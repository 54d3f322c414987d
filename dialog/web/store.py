"""The study store: participants, sessions, turns and surveys in one SQLite file.

:class:`StudyStore` keeps everything a study produces in ``WORKSPACE/study/study.sqlite3``
(``StudyStore.open(workspace)``), or in any file given by path::

    store = StudyStore(path)
    store.add_session("s1", "dual-track")
    store.add_turn("s1", 0, None, "How can I help you?", "reword")
    store.finish_session("s1", done=True, confirmed=True, request={"task": "delivery",
                         "item": "coffee", "recipient": "nate"}, learned=[], turns=4)
    store.add_survey("s1", 4, 3, 0, 4)

The file is in write-ahead-log mode (readers never wait for a writer), with foreign keys on;
each write is one ``BEGIN IMMEDIATE`` transaction, so a write is all there or not at all. Every
method is thread-safe. The writes of one process go one at a time through one connection, in
the order they arrive (a lock of this process): a thread never waits in SQLite's busy loop,
which polls and lets the luckiest of many waiters through, so under load one could wait out
the busy timeout and fail while others wrote. Another process writing the same file (a
command of ``ccgdialog study``) is waited for: SQLite's busy timeout, then further tries with
a growing pause, up to :data:`WRITE_PATIENCE` seconds (then :class:`~dialog.web.errors.StoreBusy`).
Reads use a connection per thread. Rows come back as plain dicts with the tables' column
names, JSON columns decoded.

The tables (``schema_version`` 1)::

    meta(key, value)
    participants(id, created, conditions)              conditions: JSON list, in trial order
    sessions(id, participant, trial, agent, created, finished, done, confirmed,
             request, learned, turns)                  request: JSON {task, item, recipient} or NULL
    turns(session, n, at, user, robot, action)         n = 0 is the robot's first line (user NULL)
    surveys(session, at, q1, q2, q3, q4, intended_item, intended_recipient)
"""

from __future__ import annotations

import datetime as _dt
import errno
import json
import os
import sqlite3
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from dialog.web.errors import (
    ParticipantExists,
    SessionExists,
    StorageFull,
    StoreBusy,
    StoreError,
    SurveyExists,
    UnknownParticipant,
    UnknownSession,
)

__all__ = ["SCHEMA_VERSION", "STORE_FILE", "StudyStore", "WRITE_PATIENCE", "storage_full", "utc_now"]

#: The version of the tables below, kept in ``meta``; a store of another version is refused.
SCHEMA_VERSION = 1

#: Where a workspace keeps its store.
STORE_FILE = Path("study") / "study.sqlite3"

#: How long a write waits for another process's write lock in all, in seconds (SQLite's busy
#: timeout per try, and a growing pause between tries).
WRITE_PATIENCE = 120.0

#: The answers of a survey question: 0 = strongly disagree .. 4 = strongly agree.
_SCALE = range(0, 5)

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS participants (
    id TEXT PRIMARY KEY,
    created TEXT NOT NULL,
    conditions TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS sessions (
    id TEXT PRIMARY KEY,
    participant TEXT NULL REFERENCES participants(id),
    trial INTEGER NULL,
    agent TEXT NOT NULL,
    created TEXT NOT NULL,
    finished TEXT NULL,
    done INTEGER NOT NULL DEFAULT 0,
    confirmed INTEGER NOT NULL DEFAULT 0,
    request TEXT NULL,
    learned TEXT NOT NULL DEFAULT '[]',
    turns INTEGER NOT NULL DEFAULT 0
);
CREATE TABLE IF NOT EXISTS turns (
    session TEXT REFERENCES sessions(id),
    n INTEGER,
    at TEXT,
    user TEXT NULL,
    robot TEXT NOT NULL,
    action TEXT,
    PRIMARY KEY (session, n)
);
CREATE TABLE IF NOT EXISTS surveys (
    session TEXT PRIMARY KEY REFERENCES sessions(id),
    at TEXT,
    q1 INT, q2 INT, q3 INT, q4 INT,
    intended_item TEXT NULL,
    intended_recipient TEXT NULL
);
CREATE INDEX IF NOT EXISTS sessions_by_participant ON sessions(participant);
"""

_JSON_COLUMNS = {"conditions", "request", "learned"}
_BOOL_COLUMNS = {"done", "confirmed"}
_UPDATABLE = ("done", "confirmed", "request", "learned", "turns", "finished")


#: The errnos of a full disk or quota.
_FULL_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT})


def storage_full(exc: BaseException) -> bool:
    """Whether ``exc`` says the disk or the quota is full (an ``OSError`` of ``ENOSPC`` / ``EDQUOT``,
    or SQLite's ``SQLITE_FULL``)."""
    if isinstance(exc, StorageFull):
        return True
    if isinstance(exc, sqlite3.Error):
        return getattr(exc, "sqlite_errorcode", None) == sqlite3.SQLITE_FULL or "disk is full" in str(exc)
    return isinstance(exc, OSError) and exc.errno in _FULL_ERRNOS


def utc_now() -> str:
    """The current time as an ISO 8601 UTC string with microseconds (sorts as text)."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="microseconds")


def _busy(exc: sqlite3.OperationalError) -> bool:
    """Whether ``exc`` says another connection holds the lock (``SQLITE_BUSY`` / ``SQLITE_LOCKED``)."""
    code = getattr(exc, "sqlite_errorcode", None)
    if code is not None:
        return code & 0xFF in (sqlite3.SQLITE_BUSY, sqlite3.SQLITE_LOCKED)
    return "locked" in str(exc) or "busy" in str(exc)


def _row(cursor: sqlite3.Cursor, values: tuple[Any, ...]) -> dict[str, Any]:
    row: dict[str, Any] = {}
    for (name, *_), value in zip(cursor.description, values):
        if name in _JSON_COLUMNS and isinstance(value, str):
            value = json.loads(value)
        elif name in _BOOL_COLUMNS and value is not None:
            value = bool(value)
        row[name] = value
    return row


def _json(value: Any, what: str) -> str:
    try:
        return json.dumps(value, ensure_ascii=False, sort_keys=True)
    except (TypeError, ValueError) as exc:
        raise StoreError(f"{what} must be JSON data (lists, dicts, strings, numbers): {exc}") from None


def _text(value: Any, what: str, *, optional: bool = False) -> str | None:
    if value is None and optional:
        return None
    if not isinstance(value, str) or not value:
        raise StoreError(f"{what} must be a non-empty string, found {value!r}")
    return value


class StudyStore:
    """The SQLite store of a study (see the module docstring).

    Args:
        path: the database file; its folder is created if missing.
        busy_seconds: SQLite's busy timeout: how long one try of a write waits for another
            process's write lock (the writes of this process never wait there).
        patience: how long a write waits for another process in all (default :data:`WRITE_PATIENCE`).

    Raises:
        StoreError: the file is not a store of this schema version (or not SQLite at all).
    """

    def __init__(self, path: str | os.PathLike[str], *, busy_seconds: float = 10.0, patience: float = WRITE_PATIENCE) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._busy_seconds = float(busy_seconds)
        self._patience = float(patience)
        self._local = threading.local()
        self._connections: list[sqlite3.Connection] = []
        self._guard = threading.Lock()
        self._writing = threading.Lock()  # one write of this process at a time, on self._writer
        self._writer: sqlite3.Connection | None = None
        self._closed = False
        try:
            with self._write() as conn:
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        conn.execute(statement)
                conn.execute("INSERT OR IGNORE INTO meta(key, value) VALUES ('schema_version', ?)", (str(SCHEMA_VERSION),))
                found = conn.execute("SELECT value FROM meta WHERE key = 'schema_version'").fetchone()[0]
        except sqlite3.DatabaseError as exc:
            raise StoreError(f"{self.path}: not a study store ({exc})") from None
        if found != str(SCHEMA_VERSION):
            raise StoreError(f"{self.path}: a study store of schema version {found}; this program reads version {SCHEMA_VERSION}")

    @classmethod
    def open(cls, workspace: str | os.PathLike[str]) -> StudyStore:
        """The store of ``workspace`` (``WORKSPACE/study/study.sqlite3``, created if missing)."""
        return cls(Path(workspace) / STORE_FILE)

    def __repr__(self) -> str:
        return f"StudyStore({str(self.path)!r})"

    def __enter__(self) -> StudyStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ----------------------------------------------------------------- connections

    def _connect(self) -> sqlite3.Connection:
        """A new connection to the file (kept, so :meth:`close` closes it)."""
        # Autocommit mode: transactions are opened explicitly (BEGIN IMMEDIATE) by _write.
        conn = sqlite3.connect(self.path, timeout=self._busy_seconds, isolation_level=None, check_same_thread=False)
        conn.execute("PRAGMA journal_mode=WAL")
        conn.execute("PRAGMA foreign_keys=ON")
        conn.execute(f"PRAGMA busy_timeout={int(1000 * self._busy_seconds)}")
        conn.execute("PRAGMA synchronous=NORMAL")  # durable at every checkpoint; WAL keeps it consistent
        with self._guard:
            self._connections.append(conn)
        return conn

    def _connection(self) -> sqlite3.Connection:
        """This thread's connection, for reads."""
        if self._closed:
            raise StoreError(f"{self.path}: the store is closed")
        conn = getattr(self._local, "conn", None)
        if conn is None:
            conn = self._local.conn = self._connect()
        return conn

    def _write_connection(self) -> sqlite3.Connection:
        """The connection of this process's writes (call with ``_writing`` held)."""
        if self._closed:
            raise StoreError(f"{self.path}: the store is closed")
        if self._writer is None:
            self._writer = self._connect()
        return self._writer

    def _begin(self, conn: sqlite3.Connection) -> None:
        """``BEGIN IMMEDIATE``, tried again with a growing pause while another process holds the
        write lock, for :attr:`_patience` seconds in all.

        Raises:
            StoreBusy: the lock was still held at the end.
        """
        deadline = time.monotonic() + self._patience
        pause = 0.05
        while True:
            try:
                conn.execute("BEGIN IMMEDIATE")
                return
            except sqlite3.OperationalError as exc:
                if not _busy(exc):
                    raise
                left = deadline - time.monotonic()
                if left <= 0:
                    raise StoreBusy(f"{self.path}: another process has held the store's write lock for over "
                                    f"{self._patience:g} s; nothing was stored, please try again") from None
                time.sleep(min(pause, left))
                pause = min(2 * pause, 2.0)

    @contextmanager
    def _write(self) -> Iterator[sqlite3.Connection]:
        """One write transaction: taken at once (``IMMEDIATE``), committed whole or rolled back; the
        writes of this process one at a time (see the module docstring)."""
        with self._writing:
            with self._write_transaction() as conn:
                yield conn

    @contextmanager
    def _write_transaction(self) -> Iterator[sqlite3.Connection]:
        conn = self._write_connection()
        try:
            self._begin(conn)
            try:
                yield conn
            except BaseException:
                try:
                    conn.execute("ROLLBACK")
                except sqlite3.OperationalError:  # SQLite rolled back itself (a full disk does that)
                    pass
                raise
            conn.execute("COMMIT")
        except (OSError, sqlite3.Error) as exc:
            if not storage_full(exc) or isinstance(exc, StorageFull):
                raise
            if conn.in_transaction:  # a COMMIT that failed leaves the transaction open
                try:
                    conn.execute("ROLLBACK")
                except sqlite3.OperationalError:
                    pass
            raise StorageFull(f"{self.path}: the disk is full; nothing of this change was stored") from None

    def _query(self, sql: str, args: Sequence[Any] = ()) -> list[dict[str, Any]]:
        cursor = self._connection().execute(sql, tuple(args))
        return [_row(cursor, values) for values in cursor.fetchall()]

    def checkpoint(self) -> None:
        """Write the write-ahead log into the database file and empty it (``wal_checkpoint(TRUNCATE)``), so
        the ``.sqlite3`` file alone holds everything (a copy without its ``-wal`` file is whole).

        Raises:
            StoreError: the store is closed.
        """
        with self._writing:  # not beside a write of this process
            try:
                self._write_connection().execute("PRAGMA wal_checkpoint(TRUNCATE)").fetchall()
            except sqlite3.OperationalError:  # busy readers: SQLite checkpoints what it can, later
                pass

    def backup(self, target: str | os.PathLike[str]) -> Path:
        """A consistent copy of the store in ``target`` (SQLite's online backup: the tables as one
        transaction saw them, whatever writers do meanwhile), written next to it and renamed into place.

        Returns the path written.

        Raises:
            StoreError: the store is closed, or the copy cannot be written (with the reason).
        """
        target = Path(target)
        partial = target.with_name(f".{target.name}.{os.getpid()}.partial")
        try:
            partial.unlink(missing_ok=True)
            copy = sqlite3.connect(partial)
            try:
                self._connection().backup(copy)
                copy.execute("PRAGMA journal_mode=DELETE")  # one self-contained file, no -wal beside it
            finally:
                copy.close()
            os.replace(partial, target)
        except (OSError, sqlite3.Error) as exc:
            partial.unlink(missing_ok=True)
            if storage_full(exc):
                raise StorageFull(f"{target}: the disk is full; no backup was written") from None
            raise StoreError(f"{target}: cannot write the backup ({exc})") from None
        return target

    def close(self) -> None:
        """Checkpoint the write-ahead log (:meth:`checkpoint`) and close every connection of the store (any
        thread's); later calls raise :class:`StoreError`."""
        if not self._closed:
            try:
                self.checkpoint()
            except (StoreError, sqlite3.Error):
                pass
        with self._writing, self._guard:
            self._closed = True
            connections, self._connections = self._connections, []
            self._writer = None
        for conn in connections:
            try:
                conn.close()
            except sqlite3.Error:
                pass

    # ----------------------------------------------------------------- participants

    def add_participant(self, id: str, conditions: Sequence[str]) -> None:
        """Store a participant and their condition order (agent names, one per trial).

        Raises:
            ParticipantExists: the id is taken.
            StoreError: an empty id or conditions that are not strings.
        """
        _text(id, "a participant id")
        if isinstance(conditions, str) or not all(isinstance(c, str) and c for c in conditions):
            raise StoreError(f"conditions must be a list of agent names, found {conditions!r}")
        try:
            with self._write() as conn:
                conn.execute(
                    "INSERT INTO participants(id, created, conditions) VALUES (?, ?, ?)",
                    (id, utc_now(), _json(list(conditions), "conditions")),
                )
        except sqlite3.IntegrityError:
            raise ParticipantExists(f"participant {id!r} is already stored") from None

    def participant(self, id: str) -> dict[str, Any] | None:
        """The participant ``id`` (``{"id", "created", "conditions"}``), or ``None``."""
        rows = self._query("SELECT * FROM participants WHERE id = ?", (id,))
        return rows[0] if rows else None

    def participants(self) -> list[dict[str, Any]]:
        """Every participant, oldest first."""
        return self._query("SELECT * FROM participants ORDER BY created, id")

    def participant_count(self) -> int:
        """How many participants are stored (the next one's index for the assignment)."""
        return int(self._connection().execute("SELECT COUNT(*) FROM participants").fetchone()[0])

    # ----------------------------------------------------------------- sessions

    def add_session(self, id: str, agent: str, participant: str | None = None, trial: int | None = None) -> None:
        """Store a new session (a dialog) with the agent it talks to, and its participant and trial.

        Raises:
            SessionExists: the id is taken.
            UnknownParticipant: ``participant`` is not stored.
            StoreError: an empty id or agent, or a trial that is not an integer.
        """
        _text(id, "a session id")
        _text(agent, "an agent name")
        _text(participant, "a participant id", optional=True)
        if trial is not None and (not isinstance(trial, int) or isinstance(trial, bool)):
            raise StoreError(f"a trial must be an integer, found {trial!r}")
        try:
            with self._write() as conn:
                conn.execute(
                    "INSERT INTO sessions(id, participant, trial, agent, created) VALUES (?, ?, ?, ?, ?)",
                    (id, participant, trial, agent, utc_now()),
                )
        except sqlite3.IntegrityError as exc:
            if "FOREIGN KEY" in str(exc):
                raise UnknownParticipant(f"no participant {participant!r} is stored") from None
            raise SessionExists(f"session {id!r} is already stored") from None

    def add_turn(self, session: str, n: int, user: str | None, robot: str, action: str | None = None) -> None:
        """Store turn ``n`` of ``session`` (``n = 0``: the robot's first line, ``user`` None).

        The session's ``turns`` count becomes at least ``n`` in the same transaction.

        Raises:
            UnknownSession: no such session.
            StoreError: turn ``n`` is already stored, or a value of the wrong type.
        """
        if not isinstance(n, int) or isinstance(n, bool) or n < 0:
            raise StoreError(f"a turn number must be an integer >= 0, found {n!r}")
        if user is not None and not isinstance(user, str):
            raise StoreError(f"the user's line must be a string or None, found {user!r}")
        if not isinstance(robot, str):
            raise StoreError(f"the robot's line must be a string, found {robot!r}")
        try:
            with self._write() as conn:
                conn.execute(
                    "INSERT INTO turns(session, n, at, user, robot, action) VALUES (?, ?, ?, ?, ?, ?)",
                    (session, n, utc_now(), user, robot, action),
                )
                conn.execute("UPDATE sessions SET turns = MAX(turns, ?) WHERE id = ?", (n, session))
        except sqlite3.IntegrityError as exc:
            if "FOREIGN KEY" in str(exc):
                raise UnknownSession(f"no session {session!r} is stored") from None
            raise StoreError(f"turn {n} of session {session!r} is already stored") from None

    def update_session(self, session: str, **fields: Any) -> None:
        """Set some of a session's columns: ``done``, ``confirmed``, ``request``, ``learned``, ``turns``, ``finished``.

        Raises:
            UnknownSession: no such session.
            StoreError: a column that cannot be set.
        """
        unknown = sorted(set(fields) - set(_UPDATABLE))
        if unknown:
            raise StoreError(f"cannot set {', '.join(unknown)} of a session (settable: {', '.join(_UPDATABLE)})")
        if not fields:
            return
        values: list[Any] = []
        for name, value in fields.items():
            if name in ("request", "learned"):
                value = None if value is None and name == "request" else _json(value if value is not None else [], name)
            elif name in _BOOL_COLUMNS:
                value = int(bool(value))
            values.append(value)
        assignments = ", ".join(f"{name} = ?" for name in fields)
        with self._write() as conn:
            changed = conn.execute(f"UPDATE sessions SET {assignments} WHERE id = ?", (*values, session)).rowcount
        if not changed:
            raise UnknownSession(f"no session {session!r} is stored")

    def finish_session(
        self,
        session: str,
        *,
        done: bool,
        confirmed: bool,
        request: Mapping[str, Any] | None,
        learned: Sequence[Mapping[str, Any]],
        turns: int,
    ) -> None:
        """Store a session's outcome and the time it ended (one transaction).

        Raises:
            UnknownSession: no such session.
        """
        self.update_session(
            session, done=done, confirmed=confirmed, request=None if request is None else dict(request),
            learned=[dict(x) for x in learned], turns=turns, finished=utc_now(),
        )

    def session(self, id: str) -> dict[str, Any] | None:
        """The session ``id`` as a dict of its columns, or ``None``."""
        rows = self._query("SELECT * FROM sessions WHERE id = ?", (id,))
        return rows[0] if rows else None

    def sessions(self, participant: str | None = None) -> list[dict[str, Any]]:
        """Every session (or a participant's), oldest first."""
        if participant is None:
            return self._query("SELECT * FROM sessions ORDER BY created, id")
        return self._query("SELECT * FROM sessions WHERE participant = ? ORDER BY created, id", (participant,))

    def turns(self, session: str) -> list[dict[str, Any]]:
        """The turns of ``session`` in order (``n`` = 0, 1, ...)."""
        return self._query("SELECT * FROM turns WHERE session = ? ORDER BY n", (session,))

    # ----------------------------------------------------------------- surveys

    def add_survey(
        self,
        session: str,
        q1: int,
        q2: int,
        q3: int,
        q4: int,
        intended_item: str | None = None,
        intended_recipient: str | None = None,
    ) -> None:
        """Store the survey after ``session``: four answers 0 (strongly disagree) .. 4 (strongly agree).

        ``intended_item`` / ``intended_recipient``: what the person says they asked for (card ids).

        Raises:
            SurveyExists: the session has a survey already.
            UnknownSession: no such session.
            StoreError: an answer that is not an integer 0..4, or an intended value that is not a string.
        """
        answers = (q1, q2, q3, q4)
        for index, value in enumerate(answers, start=1):
            if not isinstance(value, int) or isinstance(value, bool) or value not in _SCALE:
                raise StoreError(f"q{index} must be an integer 0..4, found {value!r}")
        _text(intended_item, "intended_item", optional=True)
        _text(intended_recipient, "intended_recipient", optional=True)
        try:
            with self._write() as conn:
                conn.execute(
                    "INSERT INTO surveys(session, at, q1, q2, q3, q4, intended_item, intended_recipient) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                    (session, utc_now(), *answers, intended_item, intended_recipient),
                )
        except sqlite3.IntegrityError as exc:
            if "FOREIGN KEY" in str(exc):
                raise UnknownSession(f"no session {session!r} is stored") from None
            raise SurveyExists(f"session {session!r} has a survey already") from None

    def survey(self, session: str) -> dict[str, Any] | None:
        """The survey of ``session``, or ``None``."""
        rows = self._query("SELECT * FROM surveys WHERE session = ?", (session,))
        return rows[0] if rows else None

    def surveys(self) -> list[dict[str, Any]]:
        """Every survey, oldest first."""
        return self._query("SELECT * FROM surveys ORDER BY at, session")

    # ----------------------------------------------------------------- everything

    def export(self) -> dict[str, Any]:
        """Every table as a list of row dicts (``meta`` as a dict), read in one snapshot."""
        conn = self._connection()
        conn.execute("BEGIN")  # one read transaction: the tables agree with each other
        try:
            meta = {row["key"]: row["value"] for row in self._query("SELECT key, value FROM meta ORDER BY key")}
            return {
                "meta": meta,
                "participants": self.participants(),
                "sessions": self.sessions(),
                "turns": self._query("SELECT * FROM turns ORDER BY session, n"),
                "surveys": self.surveys(),
            }
        finally:
            conn.execute("COMMIT")
