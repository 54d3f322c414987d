"""The lines of a lexicon directory that name a constant: found, taken out, or given another constant.

A knowledge-base entity is named in the lexicon by the statements whose meaning holds its
constant: its own word (``ellen :: ellen:pe``), the words learned for it (``the boss ::
alice:pe  # learned ...`` in ``learned.ccg``, or waiting for evidence in ``tentative.jsonl``),
the words of its roles (``lab supervisor :: bob:pe``) and any plain entry whose meaning names
it. When the entity goes or changes its identifier, those lines must go or change with it, or
the parser reads a word as a thing the KB no longer has.

:func:`naming_lines` lists those lines exactly as the files hold them (one statement per line,
see :mod:`lexicon.format`), so the caller can remove or rewrite each one as a single,
idempotent line edit (the learning journal's :class:`grammars.Undo` does this: a crash between
two edits is finished by the next start). :func:`renamed_line` is the same line with the
constant replaced in the meaning only: the words stay (``zoe :: zoe:pe`` becomes ``zoe ::
zoey:pe``).

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "types.txt").write_text("pe < e\\n")
>>> _ = (d / "people.ccg").write_text("template np(pe) :- NP : (lambda $0:pe $0)\\nzoe :: zoe:pe\\nbob :: bob:pe\\n")
>>> [(n.file, n.text) for n in naming_lines(d, "zoe")]
[('people.ccg', 'zoe :: zoe:pe')]
>>> renamed_line("zoe :: zoe:pe", "zoe", "zoey")
'zoe :: zoey:pe'
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ccgparse.logic import AtomicType, constants
from lexicon.errors import LexiconError
from lexicon.format import Entry, Lexeme, parse_lexicon

__all__ = ["NamingLine", "TENTATIVE_FILE", "naming_lines", "renamed_line", "statement_constants"]

#: The JSON-lines file of statements learning has not kept yet (see :mod:`lexicon.learn`).
TENTATIVE_FILE = "tentative.jsonl"


@dataclass(frozen=True, slots=True)
class NamingLine:
    """One line of a lexicon directory whose statement names a constant.

    Attributes:
        file: the file's name inside the lexicon directory (``lexicon.ccg``, ``learned.ccg``,
            ``tentative.jsonl``).
        number: its 1-based line number.
        text: the line exactly as the file holds it, without the line break.
        words: the words of the statement.
        constants: ``(name, type)`` of every entity constant of its meaning.
    """

    file: str
    number: int
    text: str
    words: tuple[str, ...]
    constants: tuple[tuple[str, str], ...]


def statement_constants(statement: Lexeme | Entry) -> tuple[tuple[str, str], ...]:
    """``(name, type)`` of the constants of atomic type a lexeme or an entry means, in order, once each.

    >>> from lexicon.format import parse_lexicon
    >>> statement_constants(parse_lexicon("boss :: alice:pe").statements[0])
    (('alice', 'pe'),)
    """
    found: dict[tuple[str, str], None] = {}
    terms = statement.constants if isinstance(statement, Lexeme) else constants(statement.semantics)
    for constant in terms:
        if isinstance(constant.type, AtomicType):
            found[(constant.name, constant.type.name)] = None
    return tuple(found)


def _prime(directory: Path, paths: list[Path]) -> None:
    """Let :func:`parse_lexicon` find the directory's files parsed: the compile cache holds the parse
    the last load or change wrote, which spares a lark parse of each file in a fresh process."""
    from lexicon.format import _is_parsed, _remember
    from lexicon.grammar import _cached_files

    types_path = directory / "types.txt"
    try:
        texts = {q: q.read_text(encoding="utf-8") for q in paths}
        types_text = types_path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return  # the parse below reports what is wrong with a file
    if all(_is_parsed(text, str(q)) for q, text in texts.items()):
        return
    known = _cached_files(tuple((str(q), text) for q, text in texts.items()), (str(types_path), types_text))
    for file in known or ():
        _remember((file.source, file.path), file)


def _statements(path: Path) -> list[tuple[int, str, Lexeme | Entry]]:
    """``(line number, line text, statement)`` of every lexeme and entry of a ``.ccg`` file."""
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    parsed = parse_lexicon(text, path=str(path))
    out = []
    for statement in parsed.statements:
        if isinstance(statement, (Lexeme, Entry)) and 0 < statement.line <= len(lines):
            out.append((statement.line, lines[statement.line - 1], statement))
    return out


def _tentative(path: Path) -> list[tuple[int, str, Lexeme | Entry]]:
    """The same for ``tentative.jsonl``: lines that do not read are skipped (learning reports them)."""
    out = []
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        try:
            record = json.loads(line)
            statement = parse_lexicon(str(record["statement"])).statements[0]
        except (ValueError, KeyError, IndexError, TypeError, LexiconError):
            continue
        if isinstance(statement, (Lexeme, Entry)):
            out.append((number, line, statement))
    return out


def naming_lines(directory: str | os.PathLike[str], constant: str | None = None) -> tuple[NamingLine, ...]:
    """Every line of the lexicon directory whose statement names ``constant`` (every naming line if ``None``).

    The ``.ccg`` files in name order, then ``tentative.jsonl``; a statement naming no constant of
    atomic type (a verb's frame names its task too: ``delivery:<it,<pe,ta>>`` is no entity) is left
    out.

    Raises:
        LexiconSyntaxError: a ``.ccg`` file does not parse (nothing can be said about its lines).
    """
    d = Path(directory)
    found: list[NamingLine] = []
    ccg = [p for p in sorted(d.glob("*.ccg")) if p.is_file()]
    _prime(d, ccg)
    sources: list[tuple[Path, Any]] = [(p, _statements) for p in ccg]
    if (d / TENTATIVE_FILE).is_file():
        sources.append((d / TENTATIVE_FILE, _tentative))
    for path, read in sources:
        for number, text, statement in read(path):
            named = statement_constants(statement)
            if not named or (constant is not None and all(name != constant for name, _ in named)):
                continue
            found.append(NamingLine(path.name, number, text, statement.words, named))
    return tuple(found)


def renamed_line(text: str, old: str, new: str) -> str:
    """``text`` (a lexeme or entry line, or a ``tentative.jsonl`` line) with the constant ``old`` written ``new``.

    Only the meaning changes: the words before ``::`` or ``:-`` stay, so the word "zoe" of
    ``zoe :: zoe:pe`` is still "zoe". A constant is a name right before its ``:type``.

    >>> renamed_line("big zoe :- NP : zoe:pe @ -0.5  # learned evidence=2", "zoe", "zoey")
    'big zoe :- NP : zoey:pe @ -0.5  # learned evidence=2'
    """
    pattern = re.compile(rf"(?<![\w$']){re.escape(old)}(?=\s*:(?![:-]))")
    if text.lstrip().startswith("{"):  # a tentative.jsonl record: the meaning is inside its statement
        record = json.loads(text)
        record["statement"] = renamed_line(str(record["statement"]), old, new)
        return json.dumps(record, ensure_ascii=False, sort_keys=True)
    start = _meaning_start(text)
    return text[:start] + pattern.sub(new, text[start:])


def _meaning_start(text: str) -> int:
    """Where the meaning of a statement line starts: after its first ``::`` or ``:-`` outside quotes."""
    quoted = escaped = False
    for index, char in enumerate(text):
        if quoted:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                quoted = False
        elif char == '"':
            quoted = True
        elif char == ":" and text[index + 1 : index + 2] in (":", "-"):
            return index + 2
    return len(text)
