"""The lexicon file format: entries, lexemes and templates, read with a lark grammar.

A lexicon file holds one statement per line; ``#`` starts a comment::

    # an entry: words :- category : meaning [@ weight]
    coffee :- N : coffee:it
    conference room :- N : conference_room:ro @ -0.5
    # a lexeme: words :: constant:type, ...
    nate :: nate:pe
    # a template: the meaning is a function of the lexeme's constants
    template person_np(pe) :- NP : (lambda $0:pe $0)

A lexeme becomes one lexical entry through every template whose parameter
types its constants fit (by the type hierarchy), so a new person is one line
``nate :: nate:pe``. Words are case-folded; a word that is not plain letters,
digits, inner ``'``, ``-`` and ``_`` (or that is the keyword ``template``) is
written in double quotes with ``\\"`` and ``\\\\`` escapes.

:func:`parse_lexicon` checks syntax only and returns frozen statements that
keep their line and column (ignored by equality, so a printed lexicon parses
back equal). :func:`compile_entries` type-checks them against a
:class:`ccgparse.TypeHierarchy` and expands lexemes through templates into
:class:`ccgparse.LexicalEntry` values.
"""

from __future__ import annotations

import dataclasses
import re
import unicodedata
from collections import OrderedDict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from ccgparse._state import quick_pickle
from ccgparse.category import Category, ComplexCategory
from ccgparse.errors import CCGParseError
from ccgparse.lexentry import LexicalEntry
from ccgparse.tokenizer import split_clitics
from ccgparse.logic import (
    Application,
    AtomicType,
    Conjunction,
    Constant,
    FunctionType,
    Lambda,
    Term,
    Type,
    TypeHierarchy,
    Variable,
    normalize,
    type_of,
)
from lexicon.errors import LexiconSyntaxError, LexiconTypeError

__all__ = [
    "Entry",
    "Lexeme",
    "LexiconFile",
    "Statement",
    "Template",
    "compile_entries",
    "format_word",
    "format_words",
    "normalize_word",
    "parse_lexicon",
    "parse_types",
    "read_lexicon",
    "read_types",
]

_WORD_RE = re.compile(r"[^\W_](?:[\w'\-]*\w)?")
_KEYWORDS = frozenset({"template"})


def normalize_word(word: str) -> str:
    """Return ``word`` as the parser's tokenizer leaves it: NFKC-normalised and case-folded."""
    return unicodedata.normalize("NFKC", word).casefold()


def format_word(word: str) -> str:
    """Write one word so that it reads back as itself: bare when plain, else double-quoted.

    >>> format_word("coffee"), format_word("o'brien"), format_word('a:b"c')
    ('coffee', "o'brien", '"a:b\\\\"c"')
    """
    if _WORD_RE.fullmatch(word) and word not in _KEYWORDS and split_clitics(word) == (word,):
        return word
    if "\n" in word or "\r" in word:
        raise ValueError(f"a word cannot contain a line break: {word!r}")
    return '"' + word.replace("\\", "\\\\").replace('"', '\\"') + '"'


def format_words(words: Sequence[str]) -> str:
    """Write a phrase (several words) with :func:`format_word`, separated by single spaces."""
    return " ".join(format_word(w) for w in words)


def _format_weight(weight: float) -> str:
    return "" if weight == 0.0 else f" @ {weight!r}"


@quick_pickle
@dataclass(frozen=True, slots=True)
class Entry:
    """A plain entry ``words :- category : meaning [@ weight]``.

    ``line``, ``category_column`` and ``semantics_column`` locate it in its file
    and take no part in equality.
    """

    words: tuple[str, ...]
    category: Category
    semantics: Term
    weight: float = 0.0
    line: int = field(default=0, compare=False)
    category_column: int = field(default=0, compare=False)
    semantics_column: int = field(default=0, compare=False)

    def __str__(self) -> str:
        return f"{format_words(self.words)} :- {self.category} : {self.semantics}{_format_weight(self.weight)}"


@quick_pickle
@dataclass(frozen=True, slots=True)
class Lexeme:
    """A lexeme ``words :: constant:type, ... [@ weight]`` that templates turn into entries."""

    words: tuple[str, ...]
    constants: tuple[Constant, ...]
    weight: float = 0.0
    line: int = field(default=0, compare=False)
    constants_column: int = field(default=0, compare=False)

    @property
    def types(self) -> tuple[Type, ...]:
        """The types of the lexeme's constants, in order."""
        return tuple(c.type for c in self.constants)

    def __str__(self) -> str:
        consts = ", ".join(str(c) for c in self.constants)
        return f"{format_words(self.words)} :: {consts}{_format_weight(self.weight)}"


@quick_pickle
@dataclass(frozen=True, slots=True)
class Template:
    """A template ``template name(type, ...) :- category : meaning [@ weight]``.

    ``semantics`` is a function of the lexeme's constants, one lambda per
    parameter type, e.g. ``(lambda $0:pe $0)`` for ``template person_np(pe)``.
    """

    name: str
    types: tuple[Type, ...]
    category: Category
    semantics: Term
    weight: float = 0.0
    line: int = field(default=0, compare=False)
    category_column: int = field(default=0, compare=False)
    semantics_column: int = field(default=0, compare=False)

    def __str__(self) -> str:
        params = ", ".join(str(t) for t in self.types)
        return (
            f"template {self.name}({params}) :- {self.category} : {self.semantics}"
            f"{_format_weight(self.weight)}"
        )


Statement = Entry | Lexeme | Template


@quick_pickle
@dataclass(frozen=True, slots=True)
class LexiconFile:
    """The statements of one lexicon file, in file order (comments are not kept; the writer keeps them)."""

    statements: tuple[Statement, ...]
    path: str | None = field(default=None, compare=False)
    source: str = field(default="", compare=False, repr=False)

    @property
    def entries(self) -> tuple[Entry, ...]:
        """The plain entries."""
        return tuple(s for s in self.statements if isinstance(s, Entry))

    @property
    def lexemes(self) -> tuple[Lexeme, ...]:
        """The lexemes."""
        return tuple(s for s in self.statements if isinstance(s, Lexeme))

    @property
    def templates(self) -> tuple[Template, ...]:
        """The templates."""
        return tuple(s for s in self.statements if isinstance(s, Template))

    def source_line(self, line: int) -> str | None:
        """The text of 1-based ``line`` of the source, if known."""
        lines = self.source.splitlines()
        return lines[line - 1] if 0 < line <= len(lines) else None

    def __str__(self) -> str:
        return "".join(f"{s}\n" for s in self.statements)


# --------------------------------------------------------------------------- parsing

def _line_of(text: str, line: int) -> str | None:
    lines = text.splitlines()
    return lines[line - 1] if 0 < line <= len(lines) else None


def parse_lexicon(text: str, path: str | None = None) -> LexiconFile:
    """Parse the text of a lexicon file (syntax, categories and meanings; no type checking).

    Args:
        text: the file's content.
        path: the file name used in error messages (``None`` shows ``<string>``).

    Returns:
        the file's statements in order.

    Raises:
        LexiconSyntaxError: at the first line that does not parse, with its
            position, the line and a caret, and what was expected.
    """
    return _parse_lexicon(text, path)


#: Parsed files by ``(text, path)``, newest last. A parsed file is frozen, so one parse of a text
#: serves every later read of the same text (a workspace's lexicon is read many times per dialog;
#: a lark parse of a lexicon of 250 names takes over 100 ms). Errors are not kept: raised anew each time.
_PARSED: OrderedDict[tuple[str, str | None], LexiconFile] = OrderedDict()
_PARSED_MAX = 64


def _remember(key: tuple[str, str | None], file: LexiconFile) -> LexiconFile:
    _PARSED[key] = file
    _PARSED.move_to_end(key)
    while len(_PARSED) > _PARSED_MAX:
        _PARSED.popitem(last=False)
    return file


def _is_parsed(text: str, path: str | None) -> bool:
    """Whether the parse cache holds ``parse_lexicon(text, path)``."""
    return (text, path) in _PARSED


def _parse_lexicon(text: str, path: str | None) -> LexiconFile:
    key = (text, path)
    hit = _PARSED.get(key)
    if hit is not None:
        _PARSED.move_to_end(key)
        return hit
    return _remember(key, _parse_text(text, path))


# Line ends other than \n and \r\n: str.splitlines (the writer's view of lines) counts them, the
# lark grammar (the parser's view) does not, so a text holding one is always parsed whole.
_ODD_LINE_END = re.compile("\r(?!\n)|[\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029\x00]")


def _parse_inserted(old: LexiconFile, after: int, line: str, text: str) -> LexiconFile:
    """``parse_lexicon(text, old.path)``, where ``text`` is ``old.source`` with ``line`` inserted after
    its line ``after`` (0: at the top), parsing only the new line.

    The format is one statement per line, so the statements of ``text`` are those of ``old``,
    the ones below the insertion one line further down, and the new line's. Whenever that
    reasoning does not plainly hold (odd line ends, a new line that is not exactly one
    statement, a syntax error whose position must be the whole file's), the text is parsed
    whole, so the result and any error are always those of :func:`parse_lexicon`.
    """
    key = (text, old.path)
    hit = _PARSED.get(key)
    if hit is not None:
        _PARSED.move_to_end(key)
        return hit
    source = old.source
    lines = source.splitlines()
    position = min(max(after, 0), len(lines))
    fast = (
        not _ODD_LINE_END.search(source)
        and not _ODD_LINE_END.search(text)
        and not _ODD_LINE_END.search(line)
        and "\n" not in line
        and text.splitlines() == lines[:position] + [line] + lines[position:]
    )
    if fast:
        plain = _plain_lexeme(line)
        if plain is not None:
            new: tuple[Statement, ...] = (plain,)
        else:
            from lexicon._reader import read_statements

            try:
                new = read_statements(line, old.path)
            except LexiconSyntaxError:
                new = ()
        fast = len(new) == 1
    if not fast:
        return _parse_lexicon(text, old.path)
    inserted: Statement | None = dataclasses.replace(new[0], line=position + 1)
    statements: list[Statement] = []
    for statement in old.statements:
        if statement.line > position:
            if inserted is not None:
                statements.append(inserted)
                inserted = None
            statement = dataclasses.replace(statement, line=statement.line + 1)
        statements.append(statement)
    if inserted is not None:
        statements.append(inserted)
    return _remember(key, LexiconFile(tuple(statements), path=old.path, source=text))


_PLAIN_WORD = r"[^\W_](?:[\w'\-]*\w)?"  # the lark grammar's WORD
_PLAIN_LEXEME_LINE = re.compile(
    rf"(?P<words>{_PLAIN_WORD}(?: {_PLAIN_WORD})*) :: (?P<name>[A-Za-z_][A-Za-z0-9_]*):(?P<type>[A-Za-z_][A-Za-z0-9_]*)"
)


def _plain_lexeme(line: str) -> Lexeme | None:
    """The statement of a line such as ``person 137 :: person_137:pe`` (what the writer adds for a name),
    read without lark; ``None`` for any other line.

    Only a line whose every word reads back as itself (bare, already normalised, no clitic, not the
    keyword ``template``), one constant of an atomic type and no weight, comment or extra space is
    taken, which is where the lark grammar's reading is plain to see: the words as written, the
    constant as written, its column just after ``" :: "``.
    """
    match = _PLAIN_LEXEME_LINE.fullmatch(line)
    if match is None:
        return None
    words = tuple(match["words"].split(" "))
    if any(w in _KEYWORDS or normalize_word(w) != w or split_clitics(w) != (w,) for w in words):
        return None
    try:
        constant = Constant(match["name"], AtomicType(match["type"]))
    except CCGParseError:
        return None
    return Lexeme(words, (constant,), 0.0, line=1, constants_column=match.start("name") + 1)


def _parse_text(text: str, path: str | None) -> LexiconFile:
    if "\x00" in text:
        pos = text.index("\x00")
        line = text.count("\n", 0, pos) + 1
        column = pos - (text.rfind("\n", 0, pos) + 1) + 1
        raise LexiconSyntaxError(
            "expected text, found a NUL byte", path=path, line=line, column=column, source_line=_line_of(text, line)
        )
    from lexicon._reader import read_statements  # lark is loaded only when a file is really parsed

    return LexiconFile(read_statements(text, path), path=path, source=text)


def _read_utf8(path: Path) -> str:
    """The text of ``path`` with line ends kept; a byte that is not UTF-8 raises
    :class:`LexiconSyntaxError` at its line and column instead of a bare ``UnicodeDecodeError``."""
    raw = path.read_bytes()
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        good = raw[: exc.start].decode("utf-8")
        line = good.count("\n") + 1
        column = len(good) - (good.rfind("\n") + 1) + 1  # in characters, as the caret needs
        start = raw.rfind(b"\n", 0, exc.start) + 1
        end = raw.find(b"\n", exc.start)
        shown = raw[start : end if end >= 0 else len(raw)].decode("utf-8", errors="replace")
        # one character for one: keep the caret in place, but never echo control bytes to a terminal
        shown = "".join(c if c == "\t" or c.isprintable() else "\ufffd" for c in shown)
        # a binary file's "line" can be thousands of bytes: then the position says enough
        source: str | None = shown if len(shown) <= 200 else None
        raise LexiconSyntaxError(
            f"expected UTF-8 text, found the byte 0x{raw[exc.start]:02x} (is this a binary file?)",
            path=str(path),
            line=line,
            column=column,
            source_line=source,
        ) from None


def read_lexicon(path: str | Path) -> LexiconFile:
    """Read and parse the lexicon file at ``path`` (see :func:`parse_lexicon`).

    Raises :class:`LexiconSyntaxError` (also for bytes that are not UTF-8) or ``OSError``.
    """
    p = Path(path)
    return parse_lexicon(_read_utf8(p), path=str(p))  # line ends kept so the writer can keep CRLF


def parse_types(text: str, path: str | None = None) -> TypeHierarchy:
    """Parse a types file (``pe < th`` lines) into a :class:`ccgparse.TypeHierarchy`.

    Raises:
        LexiconSyntaxError: for a malformed line or a cycle, with its position.
    """
    try:
        return TypeHierarchy.from_text(text, path=path)
    except CCGParseError as exc:
        raise LexiconSyntaxError(
            exc.message,
            path=exc.path if exc.path is not None else path,
            line=exc.line,
            column=exc.column,
            source_line=exc.source_line if exc.source_line is not None else _line_of(text, exc.line or 0),
        ) from exc


def read_types(path: str | Path) -> TypeHierarchy:
    """Read and parse the types file at ``path`` (see :func:`parse_types`)."""
    p = Path(path)
    return parse_types(_read_utf8(p), path=str(p))


# --------------------------------------------------------------------------- type checking


def _type_error(
    message: str, file: LexiconFile, line: int, column: int
) -> LexiconTypeError:
    return LexiconTypeError(message, path=file.path, line=line, column=column, source_line=file.source_line(line))


def _atomic_names(t: Type, out: set[str]) -> None:
    if isinstance(t, FunctionType):
        _atomic_names(t.arg, out)
        _atomic_names(t.result, out)
    else:
        out.add(t.name)


def _term_types(term: Term, out: set[str]) -> None:
    if isinstance(term, (Constant, Variable)):
        _atomic_names(term.type, out)
    elif isinstance(term, Lambda):
        _atomic_names(term.var.type, out)
        _term_types(term.body, out)
    elif isinstance(term, Application):
        _term_types(term.function, out)
        for a in term.args:
            _term_types(a, out)
    elif isinstance(term, Conjunction):
        for a in term.args:
            _term_types(a, out)


def _unknown_types(types: Iterable[Type], hierarchy: TypeHierarchy) -> list[str]:
    names: set[str] = set()
    for t in types:
        _atomic_names(t, names)
    known = set(hierarchy.declared()) | {"e", "t"}
    return sorted(names - known)


def _check_known(names: list[str], hierarchy: TypeHierarchy, file: LexiconFile, line: int, column: int) -> None:
    if names:
        known = ", ".join(n for n in hierarchy.declared() if n not in ("e", "t"))
        raise _type_error(
            f"unknown type {', '.join(names)}; expected e, t or a type of the types file ({known})",
            file,
            line,
            column,
        )


#: Types of meanings that passed :func:`_check`, by (hierarchy, meaning): a lexicon is compiled again
#: after every word added, and all but the new word's meanings are the ones checked before.
_CHECKED: dict[tuple[TypeHierarchy, Term], Type] = {}
_CHECKED_MAX = 100_000
#: The checked and normalised meaning of a lexeme's constants through a template's meaning, by
#: (hierarchy, template meaning, constants): what :func:`_expand` computes, which depends on nothing else.
_MEANINGS: dict[tuple[TypeHierarchy, Term, tuple[Constant, ...]], Term] = {}


def _check(term: Term, hierarchy: TypeHierarchy, file: LexiconFile, line: int, column: int) -> Type:
    key = (hierarchy, term)
    hit = _CHECKED.get(key)
    if hit is not None:
        return hit
    found: set[str] = set()
    _term_types(term, found)
    _check_known(sorted(found - set(hierarchy.declared()) - {"e", "t"}), hierarchy, file, line, column)
    try:
        result = type_of(term, hierarchy)
    except CCGParseError as exc:
        raise _type_error(f"meaning does not type-check: {exc.message}", file, line, column) from exc
    if len(_CHECKED) >= _CHECKED_MAX:
        _CHECKED.clear()
    _CHECKED[key] = result
    return result


def _check_arity(category: Category, sem_type: Type, file: LexiconFile, line: int, column: int) -> None:
    """A category taking k arguments needs a meaning that is a function of at least k arguments:
    otherwise no combinator can ever use the entry (its every application is ill-typed)."""
    wanted, cat = 0, category
    while isinstance(cat, ComplexCategory):
        wanted, cat = wanted + 1, cat.result
    have, ty = 0, sem_type
    while isinstance(ty, FunctionType) and have < wanted:
        have, ty = have + 1, ty.result
    if have < wanted:
        raise _type_error(
            f"category {category} takes {wanted} argument(s), expected a meaning that is a function of "
            f"{wanted} argument(s), found one of type {sem_type}",
            file,
            line,
            column,
        )


def _origin(file: LexiconFile, line: int) -> str:
    return f"{_file_name(file.path)}:{line}"


@lru_cache(maxsize=256)
def _file_name(path: str | None) -> str:
    return Path(path).name if path else "<string>"


def compile_entries(files: Sequence[LexiconFile], hierarchy: TypeHierarchy) -> tuple[LexicalEntry, ...]:
    """Type-check the statements of ``files`` and build the lexical entries.

    Plain entries become one entry each; every lexeme becomes one entry per
    template (from any of the files) whose parameter types its constants fit,
    the template's meaning applied to the lexeme's constants and normalised;
    weights add. Entries come in file order, lexeme by lexeme, templates in
    order; exact duplicates are dropped.

    Raises:
        LexiconTypeError: a meaning that does not type-check, a template whose
            meaning does not take its parameter types, or a lexeme that no
            template fits — at the position of the offending statement.
    """
    # The writer compiles a lexicon to check a change and the loader compiles the same parsed files
    # right after (both get them from the parse cache): the second gets the first's entries.
    files = tuple(files)
    key = (tuple(id(f) for f in files), hierarchy)
    hit = _COMPILED.get(key)
    if hit is not None and all(a is b for a, b in zip(hit[0], files)):
        return hit[1]
    entries = _compile(files, hierarchy)
    _COMPILED[key] = (files, entries)  # holding the files keeps their ids from being reused
    while len(_COMPILED) > 4:
        _COMPILED.pop(next(iter(_COMPILED)))
    return entries


#: The last few compilations, by the identity of their parsed files and the hierarchy.
_COMPILED: dict[tuple[tuple[int, ...], TypeHierarchy], tuple[tuple[LexiconFile, ...], tuple[LexicalEntry, ...]]] = {}


def _compile(files: tuple[LexiconFile, ...], hierarchy: TypeHierarchy) -> tuple[LexicalEntry, ...]:
    templates: list[tuple[Template, LexiconFile]] = []
    for file in files:
        for t in file.templates:
            _check_template(t, hierarchy, file)
            templates.append((t, file))
    out: dict[tuple[object, ...], LexicalEntry] = {}

    def add(entry: LexicalEntry) -> None:
        key = (entry.tokens, entry.category, entry.semantics)
        if key not in out:
            out[key] = entry

    for file in files:
        for stmt in file.statements:
            if isinstance(stmt, Entry):
                sem_type = _check(stmt.semantics, hierarchy, file, stmt.line, stmt.semantics_column)
                _check_arity(stmt.category, sem_type, file, stmt.line, stmt.category_column)
                add(
                    LexicalEntry(
                        stmt.words, stmt.category, normalize(stmt.semantics), stmt.weight, _origin(file, stmt.line)
                    )
                )
            elif isinstance(stmt, Lexeme):
                for entry in _expand(stmt, file, templates, hierarchy):
                    add(entry)
    return tuple(out.values())


def _check_template(t: Template, hierarchy: TypeHierarchy, file: LexiconFile) -> None:
    _check_known(_unknown_types(t.types, hierarchy), hierarchy, file, t.line, t.semantics_column)
    sem_type = _check(t.semantics, hierarchy, file, t.line, t.semantics_column)
    for param in t.types:
        if not isinstance(sem_type, FunctionType):
            raise _type_error(
                f"template {t.name} has {len(t.types)} parameter(s) but its meaning is not a function of "
                f"{len(t.types)} argument(s) (its type is {type_of(t.semantics, hierarchy)})",
                file,
                t.line,
                t.semantics_column,
            )
        if not hierarchy.is_subtype(param, sem_type.arg):
            raise _type_error(
                f"template {t.name}: parameter type {param} does not fit the meaning's argument type {sem_type.arg}",
                file,
                t.line,
                t.semantics_column,
            )
        sem_type = sem_type.result
    _check_arity(t.category, sem_type, file, t.line, t.category_column)
    dummies = tuple(Constant(f"_{i}", p) for i, p in enumerate(t.types))
    _check(Application(t.semantics, dummies), hierarchy, file, t.line, t.semantics_column)


def _fits(lexeme: Lexeme, t: Template, hierarchy: TypeHierarchy) -> bool:
    return len(lexeme.constants) == len(t.types) and all(
        hierarchy.is_subtype(c.type, p) for c, p in zip(lexeme.constants, t.types)
    )


def _expand(
    lexeme: Lexeme,
    file: LexiconFile,
    templates: Sequence[tuple[Template, LexiconFile]],
    hierarchy: TypeHierarchy,
) -> list[LexicalEntry]:
    _check_known(_unknown_types(lexeme.types, hierarchy), hierarchy, file, lexeme.line, lexeme.constants_column)
    out = []
    for t, tfile in templates:
        if not _fits(lexeme, t, hierarchy):
            continue
        key = (hierarchy, t.semantics, lexeme.constants)
        meaning = _MEANINGS.get(key)
        if meaning is None:
            sem = Application(t.semantics, lexeme.constants)
            _check(sem, hierarchy, file, lexeme.line, lexeme.constants_column)
            meaning = normalize(sem)
            if len(_MEANINGS) >= _CHECKED_MAX:
                _MEANINGS.clear()
            _MEANINGS[key] = meaning
        origin = f"{_origin(file, lexeme.line)} via template {t.name} ({_origin(tfile, t.line)})"
        out.append(LexicalEntry(lexeme.words, t.category, meaning, lexeme.weight + t.weight, origin))
    if not out:
        sig = ", ".join(str(c.type) for c in lexeme.constants)
        raise _type_error(
            f"no template takes a lexeme of type(s) ({sig}); expected a 'template name({sig}) :- ...' line",
            file,
            lexeme.line,
            lexeme.constants_column,
        )
    return out
