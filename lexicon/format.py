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

import math
import re
import unicodedata
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import TypeVar

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from ccgparse.category import Category, ComplexCategory, parse_category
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
    parse_term,
    type_of,
)
from lexicon.errors import LexiconSyntaxError, LexiconTypeError

_T = TypeVar("_T")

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

# What each terminal is, for "expected ..." messages.
_DESCRIPTIONS = {
    "WORD": "a word",
    "STRING": 'a quoted word ("...")',
    "NAME": "a name",
    "NUMBER": "a number",
    "CATEGORY": r"a category such as N or (S\NP)/PP",
    "TERM": "a meaning such as coffee:it",
    "TEMPLATE": "'template'",
    "ENTRY_SEP": "':-'",
    "LEXEME_SEP": "'::'",
    "COLON": "':'",
    "COMMA": "','",
    "LPAR": "'('",
    "RPAR": "')'",
    "LANGLE": "'<'",
    "RANGLE": "'>'",
    "AT": "'@' and a weight",
    "_NL": "the end of the line",
    "$END": "the end of the file",
}
_ORDER = list(_DESCRIPTIONS)


def _describe(expected: Iterable[str]) -> str:
    names = sorted(set(expected), key=lambda n: (_ORDER.index(n) if n in _ORDER else len(_ORDER), n))
    texts = list(dict.fromkeys(_DESCRIPTIONS.get(n, n) for n in names))
    if not texts:
        return "nothing more"
    if len(texts) == 1:
        return texts[0]
    return ", ".join(texts[:-1]) + " or " + texts[-1]


@lru_cache(maxsize=1)
def _lark() -> Lark:
    grammar = resources.files("lexicon").joinpath("format.lark").read_text(encoding="utf-8")
    return Lark(grammar, parser="lalr", lexer="contextual", propagate_positions=True, maybe_placeholders=False)


def _line_of(text: str, line: int) -> str | None:
    lines = text.splitlines()
    return lines[line - 1] if 0 < line <= len(lines) else None


def _found(text: str, pos: int) -> str:
    if pos >= len(text):
        return "the end of the file"
    ch = text[pos]
    if ch in "\r\n":
        return "the end of the line"
    if text.startswith((":-", "::"), pos):
        return repr(text[pos : pos + 2])
    m = re.compile(r"\w[\w'\-]*").match(text, pos)
    if m:
        return repr(m.group(0)[:30])
    return repr(ch)


def _convert_lark_error(exc: UnexpectedInput, text: str, path: str | None) -> LexiconSyntaxError:
    line = getattr(exc, "line", None)
    column = getattr(exc, "column", None)
    if isinstance(exc, UnexpectedCharacters):
        pos = exc.pos_in_stream or 0
        expected = set(exc.allowed or ())
    elif isinstance(exc, UnexpectedToken):
        token = exc.token
        # `accepts` is exact for this parser state; `expected` may include lookaheads of merged states.
        expected = set(getattr(exc, "accepts", None) or exc.expected or ())
        if token.type == "$END":
            pos = len(text)
            line, column = _end_position(text)
        else:
            pos = token.start_pos or 0
    elif isinstance(exc, UnexpectedEOF):
        expected = set(exc.expected or ())
        pos = len(text)
        line, column = _end_position(text)
    else:  # pragma: no cover - lark has no other kinds
        raise exc
    message = f"expected {_describe(expected)}, found {_found(text, pos)}"
    hint = _hint(text, pos, expected)
    if hint:
        message += f" ({hint})"
    return LexiconSyntaxError(
        message, path=path, line=line, column=column, source_line=_line_of(text, line or 0)
    )


def _hint(text: str, pos: int, expected: set[str]) -> str | None:
    if pos >= len(text) or text[pos] in "\r\n":
        return None
    after_word = pos > 0 and (text[pos - 1].isalnum() or text[pos - 1] in "'-_")
    if "WORD" in expected and after_word and not text.startswith((":-", "::"), pos):
        return "a word with punctuation or spaces inside must be quoted"
    if "ENTRY_SEP" in expected and "LEXEME_SEP" in expected and text[pos] == ":":
        return "write 'words :- category : meaning' or 'words :: constant:type'"
    return None


def _end_position(text: str) -> tuple[int, int]:
    lines = text.splitlines() or [""]
    return len(lines), len(lines[-1]) + 1


class _Build(Transformer[Token, list[Statement]]):
    """Turns the parse tree into frozen statements, parsing categories and meanings with ccgparse."""

    def __init__(self, text: str, path: str | None) -> None:
        super().__init__()
        self._text = text
        self._path = path

    # -- helpers
    def _error(self, exc: CCGParseError, line: int, column: int) -> LexiconSyntaxError:
        # ccgparse was given the file position, so its line/column are the file's.
        err_line = exc.line if exc.line is not None else line
        err_col = exc.column if exc.column is not None else column
        return LexiconSyntaxError(
            exc.message, path=self._path, line=err_line, column=err_col, source_line=_line_of(self._text, err_line)
        )

    def _category(self, token: Token) -> Category:
        return self._piece(token, parse_category)

    def _term(self, token: Token) -> Term:
        return self._piece(token, parse_term)

    def _piece(self, token: Token, parse: Callable[..., _T]) -> _T:
        """Parse a category or meaning token with ccgparse, positions taken from the file."""
        try:
            return parse(
                str(token).rstrip(),
                path=self._path,
                line=token.line or 1,
                column=token.column or 1,
                source_line=_line_of(self._text, token.line or 0),
            )
        except CCGParseError as exc:
            raise self._error(exc, token.line or 0, token.column or 0) from exc

    # -- rules
    def start(self, children: list[Statement | Token]) -> list[Statement]:
        return [c for c in children if not isinstance(c, Token)]

    def phrase(self, words: list[Token]) -> tuple[str, ...]:
        out = []
        for w in words:
            value = str(w)
            if w.type == "STRING":
                value = re.sub(r"\\(.)", r"\1", value[1:-1])
                if not value:
                    raise LexiconSyntaxError(
                        "expected a word, found an empty quoted word",
                        path=self._path,
                        line=w.line,
                        column=w.column,
                        source_line=_line_of(self._text, w.line or 0),
                    )
                out.append(normalize_word(value))  # a quoted word is taken as it is
            else:
                # a clitic is its own token, as the tokenizer makes it: "it's" is the phrase "it s"
                out.extend(split_clitics(normalize_word(value)))
        return tuple(out)

    def atomic_type(self, children: list[Token]) -> Type:
        return AtomicType(str(children[0]))

    def function_type(self, children: list[Token | Type]) -> Type:
        types = [c for c in children if not isinstance(c, Token)]
        return FunctionType(types[0], types[1])  # type: ignore[arg-type]

    def constant(self, children: list[Token | Type]) -> tuple[Constant, Token]:
        name = children[0]
        assert isinstance(name, Token)
        return Constant(str(name), children[2]), name  # type: ignore[arg-type]

    def weight(self, children: list[Token]) -> float:
        token = children[1]
        value = float(str(token))
        if not math.isfinite(value):
            raise LexiconSyntaxError(
                f"expected a finite weight, found {str(token)!r}",
                path=self._path,
                line=token.line,
                column=token.column,
                source_line=_line_of(self._text, token.line or 0),
            )
        return value

    def entry(self, children: list[object]) -> Entry:
        words = children[0]
        first = self._first_token(children)
        cat_tok, term_tok = children[2], children[4]
        assert isinstance(cat_tok, Token) and isinstance(term_tok, Token)
        weight = children[5] if len(children) > 5 else 0.0
        return Entry(
            words,  # type: ignore[arg-type]
            self._category(cat_tok),
            self._term(term_tok),
            float(weight),  # type: ignore[arg-type]
            line=first.line or 0,
            category_column=cat_tok.column or 0,
            semantics_column=term_tok.column or 0,
        )

    def lexeme(self, children: list[object]) -> Lexeme:
        words = children[0]
        first = self._first_token(children)
        consts = [c for c in children if isinstance(c, tuple) and len(c) == 2 and isinstance(c[0], Constant)]
        weight = children[-1] if isinstance(children[-1], float) else 0.0
        return Lexeme(
            words,  # type: ignore[arg-type]
            tuple(c for c, _ in consts),
            float(weight),
            line=first.line or 0,
            constants_column=consts[0][1].column or 0,
        )

    def template(self, children: list[object]) -> Template:
        name = children[1]
        assert isinstance(name, Token)
        types = tuple(c for c in children if isinstance(c, (AtomicType, FunctionType)))
        tokens = [c for c in children if isinstance(c, Token)]
        cat_tok = next(t for t in tokens if t.type == "CATEGORY")
        term_tok = next(t for t in tokens if t.type == "TERM")
        weight = children[-1] if isinstance(children[-1], float) else 0.0
        return Template(
            str(name),
            types,
            self._category(cat_tok),
            self._term(term_tok),
            float(weight),
            line=name.line or 0,
            category_column=cat_tok.column or 0,
            semantics_column=term_tok.column or 0,
        )

    def _first_token(self, children: list[object]) -> Token:
        for c in children:
            if isinstance(c, Token):
                return c
        raise AssertionError("a statement without tokens")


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


@lru_cache(maxsize=64)
def _parse_lexicon(text: str, path: str | None) -> LexiconFile:
    # The parsed file is frozen, so one parse of a text serves every later read of the same
    # text (a workspace's lexicon is read many times per dialog; a lark parse of the shipped
    # file takes a few hundred milliseconds). An error is raised anew each time.
    if "\x00" in text:
        pos = text.index("\x00")
        line = text.count("\n", 0, pos) + 1
        column = pos - (text.rfind("\n", 0, pos) + 1) + 1
        raise LexiconSyntaxError(
            "expected text, found a NUL byte", path=path, line=line, column=column, source_line=_line_of(text, line)
        )
    body = text if text.endswith("\n") else text + "\n"
    try:
        tree = _lark().parse(body)
    except UnexpectedInput as exc:
        raise _convert_lark_error(exc, text, path) from None
    try:
        statements = _Build(text, path).transform(tree)
    except VisitError as exc:
        if isinstance(exc.orig_exc, LexiconSyntaxError):
            raise exc.orig_exc from None
        raise
    return LexiconFile(tuple(statements), path=path, source=text)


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


def _check(term: Term, hierarchy: TypeHierarchy, file: LexiconFile, line: int, column: int) -> Type:
    found: set[str] = set()
    _term_types(term, found)
    _check_known(sorted(found - set(hierarchy.declared()) - {"e", "t"}), hierarchy, file, line, column)
    try:
        return type_of(term, hierarchy)
    except CCGParseError as exc:
        raise _type_error(f"meaning does not type-check: {exc.message}", file, line, column) from exc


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
    name = Path(file.path).name if file.path else "<string>"
    return f"{name}:{line}"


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
        sem = Application(t.semantics, lexeme.constants)
        _check(sem, hierarchy, file, lexeme.line, lexeme.constants_column)
        origin = f"{_origin(file, lexeme.line)} via template {t.name} ({_origin(tfile, t.line)})"
        out.append(LexicalEntry(lexeme.words, t.category, normalize(sem), lexeme.weight + t.weight, origin))
    if not out:
        sig = ", ".join(str(c.type) for c in lexeme.constants)
        raise _type_error(
            f"no template takes a lexeme of type(s) ({sig}); expected a 'template name({sig}) :- ...' line",
            file,
            lexeme.line,
            lexeme.constants_column,
        )
    return out
