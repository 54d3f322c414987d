"""Package-data access and crash-safe file writes shared by every layer."""

from __future__ import annotations

import contextlib
import errno
import fcntl
import os
import stat
import tempfile
import time
from collections.abc import Iterator
from importlib import resources
from pathlib import Path
from typing import NamedTuple

__all__ = [
    "FileLockError",
    "FileLockTimeout",
    "ResolvedWorkspace",
    "WORKSPACE_ENV",
    "atomic_write",
    "default_workspace",
    "domain_file",
    "domain_files",
    "file_lock",
    "resolve_workspace",
]


class FileLockTimeout(TimeoutError):
    """Raised when a workspace lock cannot be taken in time."""


class FileLockError(OSError):
    """Raised when a lock file cannot be used at all, e.g. it is a symbolic link (planted to redirect writes)."""

    def __str__(self) -> str:  # the message alone, without OSError's "[Errno N]" prefix
        return str(self.strerror)


def domain_file(name: str, domain: str = "default") -> str:
    """Return the text of one shipped domain file, e.g. ``domain_file("lexicon.ccg")``.

    Raises:
        FileNotFoundError: if the domain has no such file.
    """
    ref = resources.files("grammars").joinpath(domain, name)
    if not ref.is_file():
        raise FileNotFoundError(f"shipped domain {domain!r} has no file {name!r}")
    return ref.read_text(encoding="utf-8")


def domain_files(suffix: str = "", domain: str = "default") -> dict[str, str]:
    """Return ``{name: text}`` of the shipped domain files whose name ends with ``suffix``, sorted by name."""
    root = resources.files("grammars").joinpath(domain)
    names = sorted(p.name for p in root.iterdir() if p.is_file() and p.name.endswith(suffix))
    return {name: root.joinpath(name).read_text(encoding="utf-8") for name in names}


#: The environment variable that names the workspace when no ``--workspace`` option is given.
WORKSPACE_ENV = "CCGDIALOG_WORKSPACE"


class ResolvedWorkspace(NamedTuple):
    """A workspace directory and what chose it: ``"--workspace"``, ``"CCGDIALOG_WORKSPACE"`` or ``"default"``."""

    path: Path
    source: str

    def describe(self) -> str:
        """``workspace: PATH (from SOURCE)``, the line the commands print with ``-v``."""
        return f"workspace: {self.path} (from {self.source})"


def resolve_workspace(option: str | os.PathLike[str] | None = None) -> ResolvedWorkspace:
    """The one workspace rule of every command: the ``--workspace`` option, then ``$CCGDIALOG_WORKSPACE``,
    then the default (``$XDG_DATA_HOME/ccgdialog``, else ``~/.local/share/ccgdialog``).

    Nothing is created; the directory may not exist yet.

    Raises:
        FileNotFoundError: for an empty ``option`` (an empty path would mean the current directory).
    """
    if option is not None:
        if os.fspath(option) == "":
            raise FileNotFoundError("expected a workspace directory, found an empty path")
        return ResolvedWorkspace(Path(option), "--workspace")
    env = os.environ.get(WORKSPACE_ENV)
    if env:
        return ResolvedWorkspace(Path(env), WORKSPACE_ENV)
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(Path.home(), ".local", "share")
    return ResolvedWorkspace(Path(base) / "ccgdialog", "default")


def default_workspace() -> Path:
    """The workspace when none is given: ``$CCGDIALOG_WORKSPACE``, else the default (see :func:`resolve_workspace`)."""
    return resolve_workspace().path


def _fsync_dir(directory: Path) -> None:
    fd = os.open(directory, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _umask() -> int:
    # os.umask can only be read by setting it; set it back at once.
    current = os.umask(0o022)
    os.umask(current)
    return current


def atomic_write(path: str | os.PathLike[str], text: str | bytes) -> None:
    """Replace ``path`` with ``text`` so that readers see the old or the new content, never a mix.

    Writes a temporary file in the same directory, fsyncs it, renames it over
    ``path`` and fsyncs the directory, so the change survives a crash or power
    loss at any point. Creates the parent directory when missing.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    data = text.encode("utf-8") if isinstance(text, str) else text
    # ".NAME.PID.RANDOM.tmp": the writer's pid tells a recovery (grammars.recover_workspace) that a
    # temporary file left behind is a dead writer's
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp")
    try:
        # fdopen first: from here on the handle owns the descriptor, so it is closed on every path
        # (an fchmod that fails must not leak it).
        with os.fdopen(fd, "wb") as handle:
            # mkstemp makes the file private (0600); keep the mode of the file it replaces, or the
            # mode a plain open() would give (0666 less the umask).
            try:
                mode = os.stat(target).st_mode & 0o7777
            except FileNotFoundError:
                mode = 0o666 & ~_umask()
            os.fchmod(handle.fileno(), mode)
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException as exc:
        # any failure (a full disk, an interrupt, a target that is a directory) leaves no temporary file
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if isinstance(exc, IsADirectoryError):  # name the file asked for, not the temporary one
            raise IsADirectoryError(errno.EISDIR, "expected a file, found a directory", str(target)) from None
        raise
    _fsync_dir(target.parent)


@contextlib.contextmanager
def file_lock(path: str | os.PathLike[str], timeout: float = 30.0) -> Iterator[None]:
    """Hold an exclusive advisory lock on ``path`` (created if missing) for the ``with`` block.

    Processes that write one workspace take the same lock file, so concurrent
    writers serialise instead of losing each other's changes.

    The lock file is opened without following a symbolic link (``O_NOFOLLOW``): a link planted
    as the lock would otherwise make every writer create or open the file it points to.

    Raises:
        FileLockTimeout: if the lock is not free within ``timeout`` seconds.
        FileLockError: if ``path`` is a symbolic link or not a regular file.
    """
    lock_path = Path(path)
    lock_path.parent.mkdir(parents=True, exist_ok=True)
    flags = os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(lock_path, flags, 0o644)
    except OSError as exc:
        if exc.errno == errno.ELOOP or lock_path.is_symlink():
            raise FileLockError(
                exc.errno or errno.ELOOP, f"{lock_path}: the lock file is a symbolic link; remove it (a lock is never a link)"
            ) from None
        raise
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise FileLockError(errno.EINVAL, f"{lock_path}: the lock file is not a regular file; remove it")
    deadline = time.monotonic() + timeout
    try:
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except OSError as exc:
                if exc.errno not in (errno.EAGAIN, errno.EACCES):
                    raise
                if time.monotonic() >= deadline:
                    raise FileLockTimeout(f"could not lock {lock_path} within {timeout} s") from None
                time.sleep(0.01)
        yield
    finally:
        with contextlib.suppress(OSError):
            fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
