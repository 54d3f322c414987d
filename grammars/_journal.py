"""The learning journal: what a live dialog wrote to a workspace that nobody confirmed yet.

A dialog that learns a name writes it to the KB and to the lexicon at once (the parser and the
models need it for the rest of the dialog), but the name is kept only if the person confirms the
request at the end. A process killed before that end (SIGKILL, a power cut, a closed laptop) cannot
take the name back itself. So before it writes, the dialog records in the workspace how to undo the
write — ``WORKSPACE/.journal/OWNER.json``, one file per dialog, written atomically and fsync'd — and
clears the record when the dialog ends (kept when confirmed, undone when not). The next command that
opens the workspace calls :func:`recover_workspace`, which undoes the records of dialogs whose
process is gone, and removes temporary files that interrupted atomic writes left behind.

The journal knows files and lines only, not what they mean: an :class:`Undo` removes one line (an
exact text, or the first line matching a regular expression) from one workspace file under that
file's lock. The layer that wrote the line says how to take it back (the KB its entity line, the
lexicon its lexeme line), so the journal sits below every layer that writes a workspace.

Several dialogs may use the same name: one learned it, another met it in the KB and took it over.
The second records a *hold* on the name (:meth:`Journal.hold`) and a dialog that confirms a name
marks it kept (:meth:`Journal.keep`); a dead dialog's change is undone only when no live dialog
holds its name and nobody confirmed the name after the change was recorded. An operator who adds
a name a running dialog learned unconfirmed marks it kept too (:func:`keep_name`): the dialog's own
undo at an unconfirmed end asks :meth:`Journal.kept_since` and leaves it. An operator who removes
a name marks it removed (:func:`remove_name`): a dialog that learned it before neither brings it
back when it confirms nor takes anything away when it ends (:meth:`Journal.removed_since`; the
name may be the operator's again by then), and recovery leaves it. Either mark is the operator's
decision about the name, and a dialog's change recorded before it is no longer the dialog's.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import socket
import time
import uuid
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from grammars._files import atomic_write, file_lock

__all__ = [
    "FINISH",
    "JOURNAL_DIR",
    "Journal",
    "MARK_FILES",
    "Recovery",
    "Undo",
    "crash_point",
    "held_keys",
    "keep_name",
    "pending_keys",
    "recover_workspace",
    "remove_name",
    "restore_removed",
    "unconfirmed_keys",
]

#: The journal's directory inside a workspace.
JOURNAL_DIR = ".journal"
_KEPT_FILE = "kept.json"
_REMOVED_FILE = "removed.json"
#: The files of the journal's directory that hold marks on names (key: time), not a dialog's record.
MARK_FILES = (_KEPT_FILE, _REMOVED_FILE)
_LOCK = ".lock"
_VERSION = 1
#: Workspace folders whose writers hold a lock (``DIR/.lock``) while they write.
_LOCKED_DIRS = ("kb", "lexicon")
#: Other folders' temporary files are removed once they are this old (their writers take no lock).
_STALE_SECONDS = 3600.0
#: The key prefix of a change that the next start finishes rather than takes back: a command that
#: edits several files as one unit (``kb remove`` takes an entity and its words) records every step
#: before the first, and a crash between two steps is completed by recovery (every step is
#: idempotent). Its steps are the edits to *do*, not to undo.
FINISH = "finish:"
#: The temporary file of an interrupted atomic_write: ".NAME.PID.RANDOM.tmp".
_WRITER = re.compile(r"\..+\.(\d+)\.[A-Za-z0-9_]+\.tmp")
#: The environment variable naming a :func:`crash_point` at which the process kills itself (tests).
CRASH_ENV = "CCGDIALOG_CRASH_AT"


def crash_point(name: str) -> None:
    """Kill this process with SIGKILL here when ``$CCGDIALOG_CRASH_AT`` is ``name``.

    A fault-injection point for the tests that kill a dialog at each phase of learning a name; it
    does nothing unless that variable names this very point.
    """
    if os.environ.get(CRASH_ENV) == name:
        os.kill(os.getpid(), signal.SIGKILL)


@dataclass(frozen=True, slots=True)
class Undo:
    """Remove one line from ``file`` (relative to the workspace) under the lock ``lock``.

    The line is the first whose text (stripped) equals ``line``, or, with ``pattern`` instead, the
    first that the regular expression matches in full (stripped). Nothing happens when no line is.
    With ``replace`` the line is not removed but replaced by that text (which must not match
    again, so that a step done twice changes nothing the second time).
    """

    file: str
    lock: str
    line: str | None = None
    pattern: str | None = None
    replace: str | None = None

    def __post_init__(self) -> None:
        if (self.line is None) == (self.pattern is None):
            raise ValueError("an Undo takes exactly one of line and pattern")
        if self.replace is not None and ("\n" in self.replace or "\r" in self.replace or self.matches(self.replace)):
            raise ValueError(f"an Undo replaces a line by one other line, found {self.replace!r}")
        for value in (self.file, self.lock):
            if Path(value).is_absolute() or ".." in Path(value).parts:
                raise ValueError(f"an Undo names a file inside the workspace, found {value!r}")

    def to_json(self) -> dict[str, str]:
        out = {"file": self.file, "lock": self.lock}
        if self.line is not None:
            out["line"] = self.line
        if self.pattern is not None:
            out["pattern"] = self.pattern
        if self.replace is not None:
            out["replace"] = self.replace
        return out

    @classmethod
    def from_json(cls, data: Any) -> Undo:
        if not isinstance(data, dict):
            raise ValueError("an undo record is an object")
        return cls(str(data["file"]), str(data["lock"]), data.get("line"), data.get("pattern"), data.get("replace"))

    def matches(self, text: str) -> bool:
        stripped = text.strip()
        if self.line is not None:
            return stripped == self.line.strip()
        assert self.pattern is not None
        return re.fullmatch(self.pattern, stripped) is not None

    def apply(self, workspace: Path) -> bool:
        """Remove (or replace) the line; return whether one was changed."""
        path = workspace / self.file
        with file_lock(workspace / self.lock):
            try:
                if path.is_symlink() or not path.is_file():
                    return False
                lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
            except (OSError, UnicodeDecodeError):
                return False
            for i, text in enumerate(lines):
                if self.matches(text):
                    if self.replace is None:
                        kept = lines[:i] + lines[i + 1 :]
                    else:
                        ending = text[len(text.rstrip("\r\n")) :]
                        kept = lines[:i] + [self.replace + ending] + lines[i + 1 :]
                    atomic_write(path, "".join(kept))
                    return True
        return False


def _boot_id() -> str | None:
    try:
        return Path("/proc/sys/kernel/random/boot_id").read_text(encoding="ascii").strip() or None
    except OSError:
        return None


def _start_time(pid: int) -> str | None:
    """The process's start time in clock ticks since boot (Linux), which tells a reused pid apart."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text(encoding="ascii", errors="replace")
    except OSError:
        return None
    # The command name (field 2) is in parentheses and may hold spaces: count from its end.
    fields = stat[stat.rfind(")") + 2 :].split()
    return fields[19] if len(fields) > 19 else None


def _owner() -> dict[str, Any]:
    pid = os.getpid()
    return {"pid": pid, "start": _start_time(pid), "boot": _boot_id(), "host": socket.gethostname()}


def _running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # another user's process runs under that pid
    except (OverflowError, ValueError):
        return False
    return True


def _alive(owner: Any) -> bool:
    """Whether the process that wrote a journal file still runs. A file written on another machine
    (a workspace on a shared disk) counts as alive: this machine cannot tell."""
    if not isinstance(owner, dict) or not isinstance(owner.get("pid"), int):
        return False
    if owner.get("host") != socket.gethostname():
        return True
    boot = _boot_id()
    if owner.get("boot") and boot and owner["boot"] != boot:
        return False
    pid = owner["pid"]
    if not _running(pid):
        return False
    start = owner.get("start")
    return start is None or _start_time(pid) in (None, start)


class Journal:
    """The journal file of one dialog: its pending changes and the names it holds.

    Each change has a ``key`` (what it is about, e.g. ``"recipient:nate"``) and the undo steps
    that take it back. The file is rewritten atomically on every change and removed when the
    dialog holds nothing more (:meth:`close`).

    >>> import tempfile
    >>> ws = Path(tempfile.mkdtemp())
    >>> journal = Journal(ws, label="example")
    >>> journal.pending("recipient:nate", [Undo("kb/domain.lp", "kb/.lock", line="recipient(nate).")])
    >>> sorted(p.name for p in (ws / JOURNAL_DIR).glob("*.json")) == [journal.path.name]
    True
    >>> journal.settle("recipient:nate"); journal.close()
    >>> journal.path.exists()
    False
    """

    def __init__(self, workspace: str | os.PathLike[str], *, label: str = "dialog") -> None:
        self.workspace = Path(workspace)
        self.label = label
        self._path: Path | None = None
        self._changes: dict[str, dict[str, Any]] = {}

    @property
    def path(self) -> Path:
        """The journal file, named by the process that first writes it (a dialog forked before it
        learned anything writes its own file)."""
        if self._path is None:
            self._path = self.workspace / JOURNAL_DIR / f"{os.getpid()}-{uuid.uuid4().hex[:12]}.json"
        return self._path

    def _write(self) -> None:
        if not self._changes:
            self.close()
            return
        folder = self.workspace / JOURNAL_DIR
        if folder.is_symlink():  # a planted link would send the journal's writes out of the workspace
            raise OSError(f"{folder}: the learning journal is a symbolic link; remove it (it is never a link)")
        record = {"version": _VERSION, "owner": _owner(), "label": self.label,
                  "changes": [{"key": key, **change} for key, change in self._changes.items()]}
        atomic_write(self.path, json.dumps(record, indent=1, sort_keys=True) + "\n")

    def pending(self, key: str, undo: Sequence[Undo]) -> None:
        """Record (or replace) the change ``key`` and how to undo it; durable when this returns."""
        self._changes[key] = {"hold": False, "time": time.time(), "undo": [u.to_json() for u in undo]}
        self._write()

    def hold(self, key: str) -> None:
        """Record that this dialog uses the name ``key`` another dialog wrote (nothing to undo of its own;
        replaces a change of its own to ``key`` it recorded before it found the name taken)."""
        self._changes[key] = {"hold": True, "time": time.time(), "undo": []}
        self._write()

    def settle(self, key: str) -> None:
        """Forget the change ``key``: it was undone, or the name was kept."""
        if self._changes.pop(key, None) is not None:
            self._write()

    def keep(self, key: str) -> None:
        """The name ``key`` was confirmed: no dead dialog's earlier change to it is undone, and this
        dialog forgets its own change to it."""
        _mark(self.workspace / JOURNAL_DIR, _KEPT_FILE, key, time.time())
        self.settle(key)

    def kept_since(self, key: str | None) -> bool:
        """Whether someone marked the name ``key`` kept (:meth:`keep`, :func:`keep_name`) after this dialog
        recorded its change to it: then the change is no longer this dialog's to take back."""
        return self._marked_since(_KEPT_FILE, key)

    def removed_since(self, key: str | None) -> bool:
        """Whether an operator removed the name ``key`` (:func:`remove_name`) after this dialog recorded its
        change to it: then the dialog must not bring the name back when it confirms, nor take away what
        is there under that name when it ends (the operator may have added it again since)."""
        return self._marked_since(_REMOVED_FILE, key)

    def _marked_since(self, file: str, key: str | None) -> bool:
        change = self._changes.get(key) if key is not None else None
        if key is None or change is None:
            return False
        return _read_marks(self.workspace / JOURNAL_DIR, file).get(key, -1.0) >= float(change.get("time", 0.0))

    @property
    def keys(self) -> tuple[str, ...]:
        """The keys of the changes and holds this dialog has recorded and not settled."""
        return tuple(self._changes)

    def close(self) -> None:
        """Remove the journal file (what it recorded is settled, or left for recovery on purpose)."""
        self._changes.clear()
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()


def pending_keys(workspace: str | os.PathLike[str]) -> frozenset[str]:
    """The keys of the changes recorded in the workspace's journal and not settled (of running dialogs,
    once :func:`recover_workspace` has taken back what dead ones left), holds left out."""
    folder = Path(workspace) / JOURNAL_DIR
    if not folder.is_dir() or folder.is_symlink():
        return frozenset()
    return frozenset(
        str(change.get("key"))
        for _, data in _records(folder)
        if data is not None
        for change in data["changes"]
        if isinstance(change, dict) and not change.get("hold")
    )


def keep_name(workspace: str | os.PathLike[str], key: str) -> None:
    """Mark the name ``key`` kept, as a confirming dialog does (:meth:`Journal.keep`): the unconfirmed
    change a running dialog recorded to it is not taken back when that dialog ends, nor by recovery.
    ``ccgdialog kb add`` of a name such a dialog learned does this: the operator's add wins."""
    Journal(workspace, label="keep").keep(key)


def remove_name(workspace: str | os.PathLike[str], key: str) -> float | None:
    """Mark the name ``key`` removed by an operator (``ccgdialog kb remove``), before the removal: a running
    dialog that learned it unconfirmed does not bring it back when it confirms, nor take anything
    away when it ends, and recovery leaves it. Returns the mark this one replaced (``None``: none),
    for :func:`restore_removed` when the removal is refused."""
    folder = Path(workspace) / JOURNAL_DIR
    if folder.is_symlink():  # a planted link would send the mark's write out of the workspace
        raise OSError(f"{folder}: the learning journal is a symbolic link; remove it (it is never a link)")
    folder.mkdir(parents=True, exist_ok=True)
    return _mark(folder, _REMOVED_FILE, key, time.time())


def restore_removed(workspace: str | os.PathLike[str], key: str, previous: float | None) -> None:
    """Put back the removed mark of ``key`` that :func:`remove_name` replaced (a removal that did not happen)."""
    _mark(Path(workspace) / JOURNAL_DIR, _REMOVED_FILE, key, previous)


def _mark(folder: Path, file: str, key: str, value: float | None) -> float | None:
    """Set (``None``: clear) the mark ``key`` of the mark file ``file`` under the journal's lock; return the old one."""
    with file_lock(folder / _LOCK):
        marks = _read_marks(folder, file)
        old = marks.pop(key, None)
        if value is not None:
            marks[key] = value
        if marks:
            atomic_write(folder / file, json.dumps(marks, indent=1, sort_keys=True) + "\n")
        else:
            (folder / file).unlink(missing_ok=True)
    return old


def _read_marks(folder: Path, file: str) -> dict[str, float]:
    try:
        data = json.loads((folder / file).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return {str(k): float(v) for k, v in data.items() if isinstance(v, (int, float))} if isinstance(data, dict) else {}


def _decided(folder: Path) -> dict[str, float]:
    """The latest operator's (or confirming dialog's) mark per key: kept or removed, a change recorded
    before it is no longer its dialog's to take back."""
    out = _read_marks(folder, _KEPT_FILE)
    for key, when in _read_marks(folder, _REMOVED_FILE).items():
        out[key] = max(when, out.get(key, -1.0))
    return out


@dataclass(frozen=True, slots=True)
class Recovery:
    """What :func:`recover_workspace` did: the keys undone per dead dialog (``label``, pid), the keys
    left because a live dialog holds them or someone confirmed them, the journal files it could not
    read (removed), and the stale temporary files it removed."""

    undone: tuple[tuple[str, int, str], ...] = ()
    left: tuple[str, ...] = ()
    unreadable: tuple[str, ...] = ()
    temporary: tuple[str, ...] = ()

    def lines(self) -> tuple[str, ...]:
        """One plain line per dialog whose unconfirmed names were taken back, and per other finding."""
        out: list[str] = []
        by_dialog: dict[tuple[str, int], list[str]] = {}
        finished: dict[tuple[str, int], list[str]] = {}
        for label, pid, key in self.undone:
            # a command's unit of changes is finished, not undone (see FINISH)
            into = finished if key.startswith(FINISH) else by_dialog
            into.setdefault((label, pid), []).append(key.partition(":")[2] or key)
        for (label, pid), names in by_dialog.items():
            out.append(f"a {label} (pid {pid}) ended without a confirmation: took back {', '.join(names)}")
        for (label, pid), names in finished.items():
            out.append(f"`{label}` (pid {pid}) was interrupted: finished {'; '.join(names)}")
        if self.unreadable:
            out.append(f"removed {len(self.unreadable)} unreadable journal file(s)")
        if self.temporary:
            out.append(f"removed {len(self.temporary)} temporary file(s) of interrupted writes")
        return tuple(out)


def _records(folder: Path) -> Iterator[tuple[Path, dict[str, Any] | None]]:
    for path in sorted(folder.glob("*.json")):
        if path.name in MARK_FILES or path.is_symlink():
            continue
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            yield path, None
            continue
        yield path, data if isinstance(data, dict) and isinstance(data.get("changes"), list) else None


def unconfirmed_keys(workspace: str | os.PathLike[str], *, excluding: Journal | None = None) -> frozenset[str]:
    """The keys (``"recipient:nate"``) that running dialogs other than ``excluding`` wrote or hold and have
    not settled: names in the workspace's files that nobody confirmed yet, which other dialogs should
    neither read nor list (a dialog that confirms a name settles its key; one that dies is ignored
    here, and the next :func:`recover_workspace` takes its names back).

    Reads the journal without its lock (every record is written atomically); a record that cannot be
    read counts as nothing. Holds count too: a name one dialog took over from another that left
    unconfirmed is still unconfirmed. A command's unit of changes (:data:`FINISH`) names no name. A
    name an operator kept or removed after the dialog recorded it (:func:`keep_name`,
    :func:`remove_name`) is no longer unconfirmed.
    """
    return _live_keys(Path(workspace), excluding, marks=True)


def held_keys(workspace: str | os.PathLike[str]) -> frozenset[str]:
    """The keys of the names running dialogs have learned or taken over and not settled, whatever an
    operator marked since: names a live dialog still reads and says as it learned them (``kb rename``
    of one waits until that dialog has ended)."""
    return _live_keys(Path(workspace), None, marks=False)


def _live_keys(workspace: Path, excluding: Journal | None, *, marks: bool) -> frozenset[str]:
    folder = workspace / JOURNAL_DIR
    if not folder.is_dir() or folder.is_symlink():
        return frozenset()
    own = None if excluding is None or excluding._path is None else excluding._path.name
    decided = _decided(folder) if marks else {}
    keys: set[str] = set()
    for path, data in _records(folder):
        if data is None or path.name == own or not _alive(data.get("owner")):
            continue
        keys.update(str(c.get("key")) for c in data["changes"]
                    if isinstance(c, dict) and not str(c.get("key")).startswith(FINISH)
                    and decided.get(str(c.get("key")), -1.0) < float(c.get("time", 0.0)))
    return frozenset(keys)


def _stale_temporaries(workspace: Path) -> list[str]:
    """Remove the temporary files interrupted writes left in the workspace's folders.

    ``atomic_write`` names its temporary file ``.NAME.PID.RANDOM.tmp``: it is stale once that
    process is gone; any temporary file is stale once it is an hour old (a pid reused meanwhile, or a
    writer of another kind). The KB's and the lexicon's folders are swept under their lock.
    """
    removed: list[str] = []
    now = time.time()

    def sweep(folder: Path) -> None:
        for tmp in folder.glob(".*.tmp"):
            m = _WRITER.fullmatch(tmp.name)
            with contextlib.suppress(OSError):
                if (m is not None and not _running(int(m.group(1)))) or now - tmp.lstat().st_mtime > _STALE_SECONDS:
                    tmp.unlink()
                    removed.append(str(tmp.relative_to(workspace)))

    for name in _LOCKED_DIRS:
        folder = workspace / name
        if folder.is_dir() and not folder.is_symlink():
            with file_lock(folder / _LOCK):
                sweep(folder)
    for folder in (workspace, workspace / JOURNAL_DIR, workspace / "policies", workspace / "transcripts", workspace / "pairs"):
        if folder.is_dir() and not folder.is_symlink():
            sweep(folder)
    return removed


def recover_workspace(workspace: str | os.PathLike[str]) -> Recovery:
    """Undo what dialogs that are no longer running wrote and nobody confirmed; remove stale temporary files.

    Safe to call at any time and from any number of processes (the journal's lock serialises
    recoveries; every undo step is idempotent). A workspace that does not exist has nothing to recover.
    """
    root = Path(workspace)
    folder = root / JOURNAL_DIR
    if not root.is_dir():
        return Recovery()
    undone: list[tuple[str, int, str]] = []
    left: list[str] = []
    unreadable: list[str] = []
    if folder.is_dir() and not folder.is_symlink():
        with file_lock(folder / _LOCK):
            records = list(_records(folder))
            live_keys = {
                str(change.get("key"))
                for _, data in records
                if data is not None and _alive(data.get("owner"))
                for change in data["changes"]
                if isinstance(change, dict)
            }
            kept = _decided(folder)  # kept or removed since: the change is no longer its dialog's
            for path, data in records:
                if data is None:
                    unreadable.append(path.name)
                    path.unlink(missing_ok=True)
                    continue
                if _alive(data.get("owner")):
                    continue
                owner = data.get("owner") or {}
                remaining = []
                for change in data["changes"]:
                    if not isinstance(change, dict):
                        continue
                    key = str(change.get("key"))
                    if change.get("hold"):
                        continue
                    if key in live_keys:
                        remaining.append(change)  # a live dialog uses the name: decide when it has ended
                        left.append(key)
                        continue
                    if kept.get(key, -1.0) >= float(change.get("time", 0.0)):
                        left.append(key)
                        continue
                    try:
                        steps = [Undo.from_json(u) for u in change.get("undo", [])]
                    except (KeyError, ValueError):
                        continue
                    if key.startswith(FINISH):
                        ordered = steps  # a command's unit: do what is left, in its order
                    else:
                        ordered = list(reversed(steps))  # the lexicon line before the KB line: newest write first
                    for step in ordered:
                        step.apply(root)
                    undone.append((str(data.get("label", "dialog")), int(owner.get("pid", 0) or 0), key))
                if remaining:
                    atomic_write(path, json.dumps({**data, "changes": remaining}, indent=1, sort_keys=True) + "\n")
                else:
                    path.unlink(missing_ok=True)
            pending = {str(c.get("key")) for p, d in _records(folder) if d is not None for c in d["changes"] if isinstance(c, dict)}
            for file in MARK_FILES:  # a mark no record needs any more goes
                marks = _read_marks(folder, file)
                if set(marks) - pending:
                    trimmed = {k: v for k, v in marks.items() if k in pending}
                    if trimmed:
                        atomic_write(folder / file, json.dumps(trimmed, indent=1, sort_keys=True) + "\n")
                    else:
                        (folder / file).unlink(missing_ok=True)
    temporary = _stale_temporaries(root)
    return Recovery(tuple(undone), tuple(left), tuple(unreadable), tuple(temporary))
