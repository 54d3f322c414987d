"""The lexicon writer: add lexemes and entries to a lexicon file, keeping its comments and order.

Changes are text-level: the new line goes after the last lexeme of the same
type (or the last entry of the same category), every other line — comments,
blank lines, layout — stays byte for byte. The new file is checked to load
(syntax and types, together with the other files of its directory) before it
replaces the old one with :func:`grammars.atomic_write`, under
:func:`grammars.file_lock`, so a crash leaves the old file or the new one.

A name is data, never code: words are tokenised as the parser tokenises
utterances and written bare only when they are plain words, else quoted, so no
word can add a statement; words holding the lexicon's own syntax (``::``, ``:-``,
a ``:`` of ``name:type``, a ``#`` comment, a ``@`` weight, a ``$`` variable, a ``\\``
lambda: :data:`LEXICON_SYNTAX`) are refused rather than stripped, since
``lexicon add ":: bad" dave pe`` means a lexicon line, not the word "bad"; constant
names must be ASP identifiers, not one of :data:`RESERVED_CONSTANTS` (``not``, the knowledge base's ``none``), and types must
be declared in ``types.txt``. A constant has one type: a constant the lexicon
already has with another type (``nate:pe`` and then ``nate:it``) is refused,
since the parser would read the one name as two things the KB cannot tell apart.
Anything else is refused with :class:`~lexicon.errors.LexiconWriteError`.

>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> _ = (d / "types.txt").write_text("pe < e\\n")
>>> _ = (d / "people.ccg").write_text("template np(pe) :- NP : (lambda $0:pe $0)\\nalice :: alice:pe\\n")
>>> add_lexeme(d, "Nate", "nate", "pe")
True
>>> print((d / "people.ccg").read_text(), end="")
template np(pe) :- NP : (lambda $0:pe $0)
alice :: alice:pe
nate :: nate:pe
"""

from __future__ import annotations

import os
import re
import unicodedata
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ccgparse.category import Category, parse_category
from ccgparse.errors import CCGParseError
from ccgparse.tokenizer import tokenize
from ccgparse.logic import AtomicType, Constant, Term, TypeHierarchy, constants, parse_term
from grammars import atomic_write, file_lock
from lexicon.errors import LexiconError, LexiconWriteError
from lexicon.format import (
    Entry,
    Lexeme,
    LexiconFile,
    _is_parsed,
    _parse_inserted,
    _read_utf8,
    _remember,
    compile_entries,
    parse_lexicon,
    parse_types,
    read_lexicon,
)

__all__ = [
    "Insertion",
    "LEXICON_SYNTAX",
    "MAX_WORDS",
    "MAX_WORD_LENGTH",
    "RESERVED_CONSTANTS",
    "add_entry",
    "add_lexeme",
    "plan_lexeme",
]

#: Longest phrase (in words) and longest word the writer accepts.
MAX_WORDS = 8
MAX_WORD_LENGTH = 64

#: Constants no lexeme or entry may name: ``not`` is the one lower-case keyword of ASP (clingo's
#: other keywords start with ``#``), ``none`` the knowledge base's no-item marker.
RESERVED_CONSTANTS: frozenset[str] = frozenset({"not", "none"})

#: What marks the lexicon's syntax inside words given to the writer: a lexeme's ``::``, an entry's
#: ``:-``, the ``:`` of ``name:type``, a comment's ``#``, a weight's ``@``, a variable's ``$`` and the
#: ``\`` of a lambda. The tokenizer would drop each silently (``:: bad`` is the word ``bad``).
LEXICON_SYNTAX = re.compile(r"::|:-|[:#@$\\]")

_ASP_IDENT = re.compile(r"[a-z][a-z0-9_]{0,63}")
_TYPES_FILE = "types.txt"
_SUFFIX = ".ccg"


@dataclass(frozen=True, slots=True)
class Insertion:
    """A planned change: ``statement`` written as ``text`` after line ``after`` (0 = at the top) of ``path``."""

    path: Path
    statement: Lexeme | Entry
    text: str
    after: int


def _tokens(words: str | Sequence[str]) -> tuple[str, ...]:
    if isinstance(words, str):
        raw = words
    elif isinstance(words, (list, tuple)) and all(isinstance(w, str) for w in words):
        raw = " ".join(words)
    else:
        raise LexiconWriteError(f"expected words as a string or a sequence of strings, found {words!r:.60}")
    bad = [c for c in raw if unicodedata.category(c) in ("Cc", "Cf", "Zl", "Zp") and c != " "]
    if bad:
        raise LexiconWriteError(f"refusing words with control characters or line breaks: {raw!r}")
    tokens = tuple(tokenize(raw))
    syntax = LEXICON_SYNTAX.search(unicodedata.normalize("NFKC", raw))
    if syntax is not None:
        hint = f"; give the words alone, e.g. {' '.join(tokens)!r}" if tokens else ""
        raise LexiconWriteError(
            f"refusing {raw!r}: {syntax.group(0)!r} is lexicon syntax, and a word is what people say, "
            f"never a piece of a lexicon line{hint}"
        )
    if not tokens:
        raise LexiconWriteError(f"refusing words without any word in them: {raw!r}")
    if len(tokens) > MAX_WORDS:
        raise LexiconWriteError(f"refusing a phrase of {len(tokens)} words (at most {MAX_WORDS}): {raw!r}")
    long = [t for t in tokens if len(t) > MAX_WORD_LENGTH]
    if long:
        raise LexiconWriteError(f"refusing a word longer than {MAX_WORD_LENGTH} characters: {long[0][:20]!r}...")
    return tokens


def _target(path: str | os.PathLike[str]) -> tuple[Path, Path]:
    """(directory, types file) of a lexicon file or directory."""
    p = Path(path)
    directory = p if p.is_dir() else p.parent
    return directory, directory / _TYPES_FILE


def _files(directory: Path) -> list[Path]:
    return sorted(q for q in directory.iterdir() if q.is_file() and q.name.endswith(_SUFFIX))


def _load_all(directory: Path, target: Path | None) -> tuple[TypeHierarchy, dict[Path, LexiconFile]]:
    types_path = directory / _TYPES_FILE
    if not types_path.is_file():
        raise LexiconWriteError(f"{types_path}: no types file beside the lexicon")
    types_text = _read_utf8(types_path)
    hierarchy = parse_types(types_text, path=str(types_path))
    paths = _files(directory)
    texts = {q: _read_utf8(q) for q in paths}
    if not all(_is_parsed(text, str(q)) for q, text in texts.items()):
        # A process that has not read these files yet (``ccgdialog kb add``): the compile cache may
        # hold their parse, written by the last change or load, which spares a lark parse of each.
        from lexicon.grammar import _cached_files

        known = _cached_files(tuple((str(q), text) for q, text in texts.items()), (str(types_path), types_text))
        for file in known or ():
            _remember((file.source, file.path), file)
    if target is not None and target not in paths:
        paths.append(target)
    parsed = {q: parse_lexicon(texts[q], path=str(q)) if q in texts else read_lexicon(q) if q.exists() else parse_lexicon("", path=str(q)) for q in paths}
    return hierarchy, parsed


def _choose_file(path: Path, parsed: dict[Path, LexiconFile], fits: object) -> Path:
    if not path.is_dir():
        return path
    candidates = [q for q, f in parsed.items() if any(fits(s) for s in f.statements)]  # type: ignore[operator]
    if candidates:
        return candidates[-1]
    with_lexemes = [q for q, f in parsed.items() if f.lexemes]
    if with_lexemes:
        return with_lexemes[-1]
    return next(iter(parsed), path / "lexicon.ccg")


def _insert(text: str, after: int, line: str) -> str:
    newline = "\r\n" if "\r\n" in text else "\n"
    lines = text.splitlines(keepends=True)
    if lines and not lines[-1].endswith(("\n", "\r")):
        lines[-1] += newline
    lines.insert(after, line + newline)
    return "".join(lines)


def _check_constants(new: Sequence[Constant], parsed: dict[Path, LexiconFile]) -> None:
    """Refuse reserved constants, and a constant the lexicon already has with another type."""
    for constant in new:
        if constant.name in RESERVED_CONSTANTS:
            raise LexiconWriteError(
                f"refusing constant name {constant.name!r}: it is reserved "
                f"({', '.join(sorted(RESERVED_CONSTANTS))} mean something else to the knowledge base)"
            )
    wanted = {c.name: c for c in new}
    for path, file in parsed.items():
        for statement in file.statements:
            if isinstance(statement, Lexeme):
                have: tuple[Constant, ...] = statement.constants
            elif isinstance(statement, Entry):
                have = constants(statement.semantics)
            else:
                continue
            for old in have:
                mine = wanted.get(old.name)
                if mine is not None and old.type != mine.type:
                    raise LexiconWriteError(
                        f"refusing {mine.name}:{mine.type}: the lexicon already has {old.name}:{old.type} "
                        f"({path.name}:{statement.line}); a constant has one type"
                    )


def _commit(
    directory: Path,
    target: Path,
    new_text: str,
    parsed: dict[Path, LexiconFile],
    hierarchy: TypeHierarchy,
    inserted: tuple[int, str] | None = None,
) -> None:
    """Check that the lexicon loads with ``target`` changed to ``new_text``, then write it atomically.

    ``inserted`` is ``(after, line)`` when ``new_text`` is the parsed file with one line inserted:
    then only that line is parsed (the result is the whole text's parse; see
    :func:`lexicon.format._parse_inserted`), which keeps a word's insertion from costing a parse
    of the whole lexicon.
    """
    try:
        old = parsed.get(target)
        if inserted is not None and old is not None:
            new_file = _parse_inserted(old, inserted[0], inserted[1], new_text)
        else:
            new_file = parse_lexicon(new_text, path=str(target))
        files = [new_file if q == target else f for q, f in parsed.items()]
        entries = compile_entries(files, hierarchy)
    except LexiconError as exc:
        raise LexiconWriteError(f"refusing a change after which the lexicon would not load: {exc}") from exc
    atomic_write(target, new_text)
    if target in parsed and list(parsed) == _files(directory):
        # The next load of this lexicon, in this process or another, finds it compiled.
        from lexicon.grammar import _store_compiled

        types_path = directory / _TYPES_FILE
        types_text = _read_utf8(types_path)
        if parse_types(types_text, path=str(types_path)) == hierarchy:  # not edited since it was read
            _store_compiled(files, (str(types_path), types_text), entries, hierarchy, str(directory))


def plan_lexeme(
    path: str | os.PathLike[str], words: str | Sequence[str], constant_name: str, type_name: str, *, weight: float = 0.0
) -> Insertion | None:
    """Work out where :func:`add_lexeme` would put the lexeme, without writing (``None``: already there)."""
    directory, _ = _target(path)
    hierarchy, parsed = _load_all(directory, None if Path(path).is_dir() else Path(path))
    return _plan_lexeme(Path(path), words, constant_name, type_name, weight, hierarchy, parsed)


def _plan_lexeme(
    path: Path,
    words: str | Sequence[str],
    constant_name: str,
    type_name: str,
    weight: float,
    hierarchy: TypeHierarchy,
    parsed: dict[Path, LexiconFile],
) -> Insertion | None:
    tokens = _tokens(words)
    if not isinstance(constant_name, str) or not _ASP_IDENT.fullmatch(constant_name):
        raise LexiconWriteError(
            f"refusing constant name {constant_name!r}: expected an ASP identifier "
            "(a lower-case letter, then lower-case letters, digits or _; at most 64)"
        )
    declared = [n for n in hierarchy.declared() if n not in ("e", "t")]
    if not isinstance(type_name, str) or type_name not in declared:
        raise LexiconWriteError(f"refusing type {type_name!r}: expected one of the types file's types ({', '.join(declared)})")
    if not isinstance(weight, (int, float)) or weight != weight or weight in (float("inf"), float("-inf")):
        raise LexiconWriteError(f"refusing weight {weight!r}: expected a finite number")
    ty = AtomicType(type_name)
    lexeme = Lexeme(tokens, (Constant(constant_name, ty),), float(weight))
    _check_constants(lexeme.constants, parsed)
    for f in parsed.values():
        for lx in f.lexemes:
            if lx.words == lexeme.words and lx.constants == lexeme.constants:
                return None

    def same_type(s: object) -> bool:
        return isinstance(s, Lexeme) and s.types == (ty,)

    target = _choose_file(path, parsed, same_type)
    file = parsed.get(target) or parse_lexicon("", path=str(target))
    same = [s.line for s in file.lexemes if same_type(s)]
    related = [s.line for s in file.lexemes if len(s.types) == 1 and hierarchy.is_subtype(s.types[0], ty)]
    any_lexeme = [s.line for s in file.lexemes]
    after = (same or related or any_lexeme or [len(file.source.splitlines())])[-1]
    return Insertion(target, lexeme, str(lexeme), after)


def add_lexeme(
    path: str | os.PathLike[str], words: str | Sequence[str], constant_name: str, type_name: str, *, weight: float = 0.0
) -> bool:
    """Add the lexeme ``words :: constant_name:type_name`` to a lexicon file or directory.

    Args:
        path: a lexicon file, or a lexicon directory (the new line goes to the file
            that already has lexemes of that type).
        words: what people say, e.g. ``"Nate"`` or ``"conference room"``; tokenised like an
            utterance (lower-cased, punctuation split off), so the entry matches what the
            parser will see.
        constant_name: the KB's ASP identifier, e.g. ``nate``.
        type_name: a declared type such as ``pe`` or ``it``.
        weight: the lexeme's weight (added to every entry it yields).

    Returns:
        ``True`` if the file changed, ``False`` if the same lexeme was already there.

    Raises:
        LexiconWriteError: for unsafe or invalid words, names or types, a reserved constant
            (``not``), a constant the lexicon already has with another type, or a change
            after which the lexicon would not load; nothing is written then.
    """
    directory, _ = _target(path)
    with file_lock(directory / ".lock"):
        hierarchy, parsed = _load_all(directory, None if Path(path).is_dir() else Path(path))
        plan = _plan_lexeme(Path(path), words, constant_name, type_name, weight, hierarchy, parsed)
        if plan is None:
            return False
        old = parsed[plan.path].source if plan.path in parsed else ""
        _commit(directory, plan.path, _insert(old, plan.after, plan.text), parsed, hierarchy, (plan.after, plan.text))
        return True


def add_entry(
    path: str | os.PathLike[str],
    words: str | Sequence[str],
    category: Category | str,
    semantics: Term | str,
    *,
    weight: float = 0.0,
) -> bool:
    """Add a plain entry ``words :- category : semantics`` after the last entry of the same category.

    Returns ``True`` if the file changed, ``False`` if the entry was already there.

    Raises:
        LexiconWriteError: for unsafe words, a category or meaning that does not parse, a
            meaning that does not type-check, a reserved constant (``not``), or a constant the
            lexicon already has with another type; nothing is written then.
    """
    tokens = _tokens(words)
    try:
        cat = parse_category(category) if isinstance(category, str) else category
        sem = parse_term(semantics) if isinstance(semantics, str) else semantics
    except CCGParseError as exc:
        raise LexiconWriteError(f"refusing an entry that does not parse: {exc.message}") from exc
    if not isinstance(weight, (int, float)) or weight != weight or weight in (float("inf"), float("-inf")):
        raise LexiconWriteError(f"refusing weight {weight!r}: expected a finite number")
    entry = Entry(tokens, cat, sem, float(weight))
    directory, _ = _target(path)
    with file_lock(directory / ".lock"):
        hierarchy, parsed = _load_all(directory, None if Path(path).is_dir() else Path(path))
        _check_constants(constants(sem), parsed)
        for f in parsed.values():
            for e in f.entries:
                if e.words == entry.words and e.category == entry.category and e.semantics == entry.semantics:
                    return False

        def same_category(s: object) -> bool:
            return isinstance(s, Entry) and s.category == cat

        target = _choose_file(Path(path), parsed, same_category)
        file = parsed.get(target) or parse_lexicon("", path=str(target))
        lines = [s.line for s in file.entries if same_category(s)] or [len(file.source.splitlines())]
        _commit(directory, target, _insert(file.source, lines[-1], str(entry)), parsed, hierarchy, (lines[-1], str(entry)))
        return True
