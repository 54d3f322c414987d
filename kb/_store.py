"""Where a knowledge base keeps its files: a workspace directory, or memory.

The entity file ``domain.lp`` is written by the knowledge base alone, one entity
per line (``recipient(nate). name(nate, "Nate").``) and one role per line
(``role(bob, lab_supervisor). name(lab_supervisor, "lab supervisor").``), so it
can be read back exactly and rewritten whole on each change. Every other ``.lp``
file of the directory is the user's and is only read.
"""

from __future__ import annotations

import contextlib
import os
import re
import stat
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path

import grammars
from kb.entity import KINDS, Entity
from kb.errors import KBEncodingError, KBError, KBLockTimeout, KBSyntaxError, UnsafeNameError
from kb.names import normalize_role_phrase, normalize_surface, quote_string, unquote_string
from kb.role import Role

__all__ = ["ENTITY_FILE", "FileStore", "MemoryStore", "entity_key", "entity_undo", "parse_entities", "parse_managed",
           "render_entities", "unconfirmed_entities"]

#: The file of entity facts the knowledge base writes.
ENTITY_FILE = "domain.lp"

_HEADER = (
    '% Entities of the knowledge base, one per line: KIND(IDENTIFIER). name(IDENTIFIER, "SURFACE FORM").\n'
    '% and roles, one per line: role(PERSON, ROLE). name(ROLE, "PHRASE").\n'
    "% The kb package rewrites this file on every change; put rules and facts of your own in other .lp files.\n"
)
_KIND = "|".join(KINDS)
_ENTITY_LINE = re.compile(
    rf'\s*(?P<kind>{_KIND})\(\s*(?P<id>[a-z][A-Za-z0-9_\']*)\s*\)\s*\.'
    rf'(?:\s*name\(\s*(?P<id2>[a-z][A-Za-z0-9_\']*)\s*,\s*(?P<str>"(?:[^"\\\n]|\\.)*")\s*\)\s*\.)?'
    r"\s*(?:%.*)?\Z"
)
_ROLE_LINE = re.compile(
    r'\s*role\(\s*(?P<person>[a-z][A-Za-z0-9_\']*)\s*,\s*(?P<id>[a-z][A-Za-z0-9_\']*)\s*\)\s*\.'
    r'(?:\s*name\(\s*(?P<id2>[a-z][A-Za-z0-9_\']*)\s*,\s*(?P<str>"(?:[^"\\\n]|\\.)*")\s*\)\s*\.)?'
    r"\s*(?:%.*)?\Z"
)


def entity_undo(kind: str, surface: str) -> grammars.Undo:
    """How the learning journal takes back the entity ``kind`` named ``surface`` that
    ``KnowledgeBase.add_entity`` is about to write: remove its line from the entity file, whatever
    identifier it gets (the surface form, compared as stored, tells it apart: a name is stored once)."""
    name = re.escape(quote_string(normalize_surface(surface)))
    pattern = rf"{re.escape(kind)}\((?P<id>[a-z][A-Za-z0-9_']*)\)\.\s*name\((?P=id),\s*{name}\)\.(?:\s*%.*)?"
    return grammars.Undo(f"kb/{ENTITY_FILE}", "kb/.lock", pattern=pattern)


def entity_key(kind: str, surface: str) -> str:
    """The learning journal's key of the entity ``kind`` named ``surface``: what a dialog that learns the
    name records, and what an operator's add or remove marks (:func:`grammars.keep_name`,
    :func:`grammars.remove_name`). The surface form as stored, case-folded.

    >>> entity_key("recipient", " Nate ")
    'recipient:nate'
    """
    return f"{kind}:{normalize_surface(surface).casefold()}"


def unconfirmed_entities(entities: Iterable[Entity], workspace: str | os.PathLike[str] | None) -> tuple[Entity, ...]:
    """Those of ``entities`` that running dialogs on ``workspace`` learned (or took over) and nobody has
    confirmed yet (:func:`grammars.unconfirmed_keys`): in the files for now, gone again if that dialog
    ends unconfirmed. ``()`` for a knowledge base without a workspace."""
    if workspace is None:
        return ()
    keys = grammars.unconfirmed_keys(workspace)
    return tuple(e for e in entities if keys and entity_key(e.kind, e.surface) in keys)


def render_entities(entities: tuple[Entity, ...], roles: tuple[Role, ...] = ()) -> str:
    """The text of the entity file holding ``entities`` and then ``roles``, each in this order."""
    return _HEADER + "".join(entity.facts() + "\n" for entity in entities) + "".join(role.facts() + "\n" for role in roles)


def parse_entities(text: str, path: str) -> tuple[Entity, ...]:
    """The entities of the entity file (see :func:`parse_managed`)."""
    return parse_managed(text, path)[0]


def parse_managed(text: str, path: str) -> tuple[tuple[Entity, ...], tuple[Role, ...]]:
    """Read the entity file back: its entities and its roles, each in file order.

    A role line without ``name/2`` has the phrase of its identifier (``lab_supervisor``:
    "lab supervisor").

    Raises:
        KBSyntaxError: a line that is not a comment, blank, one entity or one role; an identifier
            defined twice; a role phrase that is not one (:func:`kb.names.normalize_role_phrase`),
            a role given two phrases, or a role identifier that is also an entity's.
    """
    entities: list[Entity] = []
    roles: list[Role] = []
    seen: dict[str, int] = {}
    role_lines: dict[tuple[str, str], int] = {}
    phrases: dict[str, tuple[str, int]] = {}
    first_role_line: dict[str, tuple[int, int, str]] = {}
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("%"):
            continue
        column = len(line) - len(line.lstrip()) + 1
        match = _ENTITY_LINE.match(line)
        if not match:
            role = _ROLE_LINE.match(line)
            if role:
                roles.append(_parse_role(role, line, number, path, role_lines, phrases))
                first_role_line.setdefault(role["id"], (number, role.start("id") + 1, line))
                continue
            raise KBSyntaxError(
                path,
                number,
                column,
                f'expected one entity per line, `KIND(ID). name(ID, "SURFACE").` with KIND one of {", ".join(KINDS)}, '
                'or one role, `role(PERSON, ROLE). name(ROLE, "PHRASE").`; '
                "this file is written by the knowledge base, put rules of your own in another .lp file",
                line,
            )
        identifier = match["id"]
        if match["id2"] is not None and match["id2"] != identifier:
            raise KBSyntaxError(path, number, match.start("id2") + 1, f"name/2 names `{match['id2']}`, expected `{identifier}`", line)
        if identifier in seen:
            raise KBSyntaxError(path, number, match.start("id") + 1, f"`{identifier}` is already defined on line {seen[identifier]}", line)
        seen[identifier] = number
        surface = unquote_string(match["str"]) if match["str"] is not None else identifier
        entities.append(Entity(match["kind"], identifier, surface))
    for identifier, (number, column, line) in first_role_line.items():
        if identifier in seen:
            raise KBSyntaxError(
                path, number, column, f"the role `{identifier}` is also an entity (line {seen[identifier]}); a role needs an identifier of its own", line
            )
    return tuple(entities), tuple(roles)


def _parse_role(
    match: re.Match[str],
    line: str,
    number: int,
    path: str,
    role_lines: dict[tuple[str, str], int],
    phrases: dict[str, tuple[str, int]],
) -> Role:
    person, identifier = match["person"], match["id"]
    if match["id2"] is not None and match["id2"] != identifier:
        raise KBSyntaxError(path, number, match.start("id2") + 1, f"name/2 names `{match['id2']}`, expected the role `{identifier}`", line)
    key = (person, identifier)
    if key in role_lines:
        raise KBSyntaxError(path, number, match.start() + 1, f"role({person}, {identifier}) is already given on line {role_lines[key]}", line)
    role_lines[key] = number
    raw = unquote_string(match["str"]) if match["str"] is not None else identifier.replace("_", " ")
    try:
        phrase = normalize_role_phrase(raw)
    except UnsafeNameError as exc:
        at = match.start("str") + 1 if match["str"] is not None else match.start("id") + 1
        raise KBSyntaxError(path, number, at, f"not a role phrase: {exc}", line) from None
    known = phrases.get(identifier)
    if known is not None and known[0] != phrase:
        raise KBSyntaxError(
            path, number, match.start("str") + 1 if match["str"] else 1, f"the role `{identifier}` is {known[0]!r} on line {known[1]}, not {phrase!r}", line
        )
    phrases.setdefault(identifier, (phrase, number))
    return Role(person, identifier, phrase)


def _decode(raw: bytes, path: str) -> str:
    """``raw`` as UTF-8; a byte that is not UTF-8 raises :class:`KBEncodingError` (one line, with its line and column)."""
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line, column = grammars.utf8_error_position(raw, exc)
        raise KBEncodingError(path, line, column, raw[exc.start]) from None


def _read_regular(path: Path) -> bytes:
    """The bytes of ``path``, refusing anything but a regular file (a FIFO named ``x.lp`` would block every read)."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            what = "a directory" if stat.S_ISDIR(mode) else "a pipe or device"
            raise KBError(f"{path}: expected a program file, found {what}; move it out of the kb directory")
        chunks = []
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
        return b"".join(chunks)
    finally:
        os.close(fd)


class MemoryStore:
    """Files held in memory: nothing ever touches the disk."""

    persistent = False

    def __init__(self, texts: Mapping[str, str]) -> None:
        self._texts = dict(sorted(texts.items()))

    def label(self, name: str) -> str:
        return f"<memory>/{name}"

    def read(self) -> dict[str, str]:
        return dict(self._texts)

    def write(self, name: str, text: str) -> None:
        self._texts[name] = text
        self._texts = dict(sorted(self._texts.items()))

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        yield

    def __repr__(self) -> str:
        return "MemoryStore()"


class FileStore:
    """The ``kb/`` directory of a workspace, written with ``grammars.atomic_write`` under ``grammars.file_lock``."""

    persistent = True

    def __init__(self, workspace: str | os.PathLike[str], lock_timeout: float = 30.0) -> None:
        if not isinstance(workspace, (str, os.PathLike)):
            raise KBError(f"expected a workspace directory path, found {type(workspace).__name__}")
        if os.fspath(workspace) == "":
            # Path("") is the current directory: never scatter a KB there by accident
            raise KBError("expected a workspace directory, found an empty path")
        self.workspace = Path(workspace)
        self.directory = self.workspace / "kb"
        self.lock_timeout = lock_timeout
        for place in (self.workspace, self.directory):
            if place.exists() and not place.is_dir():
                raise KBError(f"{place}: expected a directory for the knowledge base, found a file")

    def label(self, name: str) -> str:
        return str(self.directory / name)

    @contextlib.contextmanager
    def lock(self) -> Iterator[None]:
        try:
            with grammars.file_lock(self.directory / ".lock", timeout=self.lock_timeout):
                yield
        except grammars.FileLockTimeout as exc:
            raise KBLockTimeout(str(exc)) from None
        except grammars.FileLockError as exc:
            raise KBError(str(exc)) from None

    def initialised(self) -> bool:
        entities = self.directory / ENTITY_FILE
        if entities.is_dir():  # never copy the shipped domain "over" it, nor name a temporary file
            raise KBError(f"{entities}: expected a program file, found a directory; move it out of the kb directory")
        _refuse_dangling(entities)  # else the shipped domain would replace the link, and the KB be lost
        return entities.is_file()

    def initialise(self, texts: Mapping[str, str] | None = None) -> None:
        """Copy the shipped default domain (or ``texts``) into the directory unless it holds a KB already.

        The entity file is written last: it marks a finished initialisation, so a
        crash half-way leaves a directory that is initialised again next time.
        """
        if self.initialised():
            return
        with self.lock():
            if self.initialised():
                return
            files = dict(texts) if texts is not None else grammars.domain_files(".lp")
            for name, text in files.items():
                if name != ENTITY_FILE and not os.path.lexists(self.directory / name):
                    grammars.atomic_write(self.directory / name, text)
            grammars.atomic_write(self.directory / ENTITY_FILE, files.get(ENTITY_FILE, render_entities(())))

    def read(self) -> dict[str, str]:
        """``{name: text}`` of the directory's ``.lp`` files (hidden and temporary files left out), sorted."""
        texts: dict[str, str] = {}
        try:
            names = sorted(p.name for p in self.directory.iterdir() if p.name.endswith(".lp") and not p.name.startswith("."))
        except FileNotFoundError:
            return texts
        for name in names:
            path = self.directory / name
            if grammars.link_out_of_workspace(path, self.workspace):  # never read (nor quote) what it points to
                raise KBError(f"{path}: a symbolic link out of the workspace; refused")
            try:
                raw = _read_regular(path)
            except FileNotFoundError:
                _refuse_dangling(path)  # a link to nothing is no missing file: its program would be lost
                continue
            except OSError as exc:
                raise KBError(f"{path}: cannot read: {exc.strerror or exc}") from None
            texts[name] = _decode(raw, str(path))
        return texts

    def write(self, name: str, text: str) -> None:
        """Replace ``name`` atomically; call with the lock held.

        Also removes temporary files that a writer killed mid-write left behind:
        with the lock held no other writer can be half-way through one.
        """
        grammars.atomic_write(self.directory / name, text)
        for stale in self.directory.glob(f".{name}.*.tmp"):
            with contextlib.suppress(OSError):
                stale.unlink()

    def __repr__(self) -> str:
        return f"FileStore({str(self.workspace)!r})"


def _refuse_dangling(path: Path) -> None:
    """Raise :class:`KBError` when ``path`` is a symbolic link to nothing (its target is never named)."""
    if os.path.islink(path) and not os.path.exists(path):
        raise KBError(f"{path}: a symbolic link to a file that does not exist; restore that file or replace the link"
                      " with the program file")
