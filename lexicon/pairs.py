"""The training-pair store: (utterance, confirmed meaning) pairs that lexicon learning reads.

Every dialog that ends with a confirmed or executed request yields one
:class:`TrainingPair`: the user's first utterance and the logical form of the
request, with a reference to the transcript it came from. Pairs live in
``WORKSPACE/pairs/pairs.jsonl``, one JSON object a line::

    {"id": "3f1c...", "meaning": "(delivery:<it,<pe,ta>> coffee:it bob:pe)",
     "source": "dialog", "time": "2026-12-13T21:50:00Z",
     "transcript": "transcripts/20261213T215000Z-seed0.jsonl", "utterance": "fetch java for bob", "v": 1}

Appending rewrites the file with :func:`grammars.atomic_write` under
:func:`grammars.file_lock`, so a crash leaves the old store or the new one and
concurrent writers never lose each other's pairs. Reading never fails on a bad
line: :meth:`PairStore.load` returns the good pairs and one
:class:`PairProblem` (``path:line: message``) per line it skipped.

>>> import tempfile
>>> store = PairStore(tempfile.mkdtemp())
>>> p = store.append("Fetch java for Bob", "(delivery:<it,<pe,ta>> coffee:it bob:pe)", transcript="t.jsonl")
>>> [str(q.meaning) for q in store.load().pairs]
['(delivery:<it,<pe,ta>> coffee:it bob:pe)']
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from ccgparse.errors import CCGParseError
from ccgparse.logic import (
    Application,
    Conjunction,
    Constant,
    Lambda,
    Term,
    TypeHierarchy,
    Variable,
    normalize,
    parse_term,
    type_of,
)
from grammars import atomic_write, default_workspace, file_lock
from lexicon.errors import LexiconError

__all__ = [
    "MAX_UTTERANCE_CHARS",
    "PAIRS_FILE",
    "PairLoad",
    "PairProblem",
    "PairStore",
    "PairStoreError",
    "TrainingPair",
    "pair_id",
]

#: The store's file name inside ``WORKSPACE/pairs/``.
PAIRS_FILE = "pairs.jsonl"
#: Longest utterance a pair may hold (longer ones are refused on append and skipped on load).
MAX_UTTERANCE_CHARS = 400
_VERSION = 1
_TERMS = (Constant, Variable, Lambda, Application, Conjunction)


class PairStoreError(LexiconError, ValueError):
    """A pair that cannot be stored (empty or over-long utterance, a meaning that does not parse)."""


def pair_id(utterance: str, meaning: Term | str, transcript: str | None) -> str:
    """A short stable id of a pair: the first 12 hex digits of a SHA-1 of its three fields.

    :meth:`PairStore.append` gives a pair whose id the store holds already (the same line
    confirmed again) the id of ``transcript`` + ``#2``, ``#3`` ..., so each dialog has its own id.
    """
    text = f"{utterance}\x1f{meaning}\x1f{transcript or ''}"
    return hashlib.sha1(text.encode("utf-8")).hexdigest()[:12]


@dataclass(frozen=True, slots=True)
class TrainingPair:
    """One training pair.

    Attributes:
        utterance: what the user said first, as typed.
        meaning: the confirmed request's logical form (normalised).
        transcript: where the dialog's transcript is (relative to the workspace when inside it), or ``None``.
        source: who made the pair: ``"dialog"``, ``"cli"``, ``"experiment"`` ...
        time: UTC time of storing, ISO 8601.
        id: :func:`pair_id` of the pair.
        line: the line of the store it was read from (0 when not read from a file); not compared.
    """

    utterance: str
    meaning: Term
    transcript: str | None = None
    source: str = "dialog"
    time: str = ""
    id: str = ""
    line: int = field(default=0, compare=False)

    def to_json(self) -> str:
        """The pair as one JSON line (without the line break)."""
        record = {
            "v": _VERSION,
            "id": self.id or pair_id(self.utterance, self.meaning, self.transcript),
            "utterance": self.utterance,
            "meaning": str(self.meaning),
            "transcript": self.transcript,
            "source": self.source,
            "time": self.time,
        }
        return json.dumps(record, ensure_ascii=False, sort_keys=True)


@dataclass(frozen=True, slots=True)
class PairProblem:
    """A line of the store that was skipped: ``path:line: message``."""

    path: str
    line: int
    message: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.message}"


@dataclass(frozen=True, slots=True)
class PairLoad:
    """What :meth:`PairStore.load` found: the good pairs in file order and the skipped lines."""

    pairs: tuple[TrainingPair, ...]
    problems: tuple[PairProblem, ...] = ()


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _check_utterance(utterance: object) -> str:
    if not isinstance(utterance, str) or not utterance.strip():
        raise PairStoreError(f"expected a non-empty utterance, found {utterance!r}")
    if len(utterance) > MAX_UTTERANCE_CHARS:
        raise PairStoreError(f"expected an utterance of at most {MAX_UTTERANCE_CHARS} characters, found {len(utterance)}")
    if "\x00" in utterance:
        raise PairStoreError("expected an utterance without NUL characters")
    return utterance


def _check_meaning(meaning: object, hierarchy: TypeHierarchy | None) -> Term:
    if isinstance(meaning, str):
        try:
            term = parse_term(meaning)
        except CCGParseError as exc:
            raise PairStoreError(f"meaning does not parse: {exc.message}") from None
    elif isinstance(meaning, _TERMS):
        term = meaning
    else:
        raise PairStoreError(f"expected a logical form, found {meaning!r}")
    try:
        term = normalize(term)  # type: ignore[arg-type]
        if hierarchy is not None:
            type_of(term, hierarchy)
    except CCGParseError as exc:
        raise PairStoreError(f"meaning does not type-check: {exc.message}") from None
    except (TypeError, AttributeError):
        raise PairStoreError(f"expected a logical form, found {meaning!r}") from None
    return term


class PairStore:
    """The pair store of a workspace (``WORKSPACE/pairs/``); mutable, a thin handle on the file.

    Args:
        workspace: the robot's workspace (default :func:`grammars.default_workspace`).
    """

    def __init__(self, workspace: str | os.PathLike[str] | None = None) -> None:
        self.workspace = Path(workspace) if workspace is not None else default_workspace()
        self.directory = self.workspace / "pairs"
        self.path = self.directory / PAIRS_FILE

    def _transcript_ref(self, transcript: str | os.PathLike[str] | None) -> str | None:
        if transcript is None:
            return None
        p = Path(transcript)
        try:
            return p.resolve().relative_to(self.workspace.resolve()).as_posix()
        except ValueError:
            return str(transcript)

    def append(
        self,
        utterance: str,
        meaning: Term | str,
        *,
        transcript: str | os.PathLike[str] | None = None,
        source: str = "dialog",
        hierarchy: TypeHierarchy | None = None,
    ) -> TrainingPair:
        """Store a pair and return it (the file is rewritten atomically under the store's lock).

        Args:
            utterance: the user's first utterance.
            meaning: the confirmed request's logical form (a term or its text).
            transcript: the transcript file (made relative to the workspace when inside it).
            source: a short tag of where the pair came from.
            hierarchy: when given, the meaning must type-check under it.

        Raises:
            PairStoreError: an empty or over-long utterance, a meaning that does not parse or type-check.
        """
        text = _check_utterance(utterance)
        term = _check_meaning(meaning, hierarchy)
        ref = self._transcript_ref(transcript)
        with file_lock(self.directory / ".lock"):
            old = self.path.read_bytes().decode("utf-8", errors="replace") if self.path.exists() else ""
            # Each stored pair is one dialog: the same line confirmed again (without a transcript
            # to tell the two apart) gets its own id, so evidence can count distinct dialogs.
            taken = set(re.findall(r'"id":\s*"([^"]*)"', old))
            ident, n = pair_id(text, term, ref), 1
            while ident in taken:
                n += 1
                ident = pair_id(text, term, f"{ref or ''}#{n}")
            pair = TrainingPair(text, term, ref, str(source), _now(), ident)
            if old and not old.endswith("\n"):
                old += "\n"
            atomic_write(self.path, old + pair.to_json() + "\n")
        return pair

    def load(self, hierarchy: TypeHierarchy | None = None) -> PairLoad:
        """Read every pair; lines that are not a valid pair are skipped and reported.

        Args:
            hierarchy: when given, pairs whose meaning does not type-check under it are skipped too.

        Returns:
            a :class:`PairLoad` (an empty one when the store does not exist yet).
        """
        if not self.path.exists():
            return PairLoad(())
        raw = self.path.read_bytes().decode("utf-8", errors="replace")
        shown = str(self.path)
        pairs: list[TrainingPair] = []
        problems: list[PairProblem] = []
        for number, line in enumerate(raw.splitlines(), start=1):
            if not line.strip():
                continue
            try:
                record = json.loads(line)
            except json.JSONDecodeError as exc:
                problems.append(PairProblem(shown, number, f"not JSON ({exc.msg} at column {exc.colno}); line skipped"))
                continue
            if not isinstance(record, dict):
                problems.append(PairProblem(shown, number, "expected a JSON object; line skipped"))
                continue
            try:
                utterance = _check_utterance(record.get("utterance"))
                term = _check_meaning(record.get("meaning"), hierarchy)
            except PairStoreError as exc:
                problems.append(PairProblem(shown, number, f"{exc.message}; line skipped"))
                continue
            transcript = record.get("transcript")
            pairs.append(
                TrainingPair(
                    utterance,
                    term,
                    transcript if isinstance(transcript, str) else None,
                    str(record.get("source") or "dialog"),
                    str(record.get("time") or ""),
                    str(record.get("id") or pair_id(utterance, term, transcript if isinstance(transcript, str) else None)),
                    line=number,
                )
            )
        return PairLoad(tuple(pairs), tuple(problems))

    def __len__(self) -> int:
        return len(self.load().pairs)
