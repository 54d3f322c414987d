"""Reading lexicon files with the lark grammar (``format.lark``): the parse tree to frozen statements.

Kept apart from :mod:`lexicon.format` so that lark is imported only when a lexicon text is
really parsed, not when a compiled lexicon comes from the cache (:mod:`lexicon._cache`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterable
from functools import lru_cache
from importlib import resources
from typing import TypeVar

from lark import Lark, Token, Transformer
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from ccgparse.category import Category, parse_category
from ccgparse.errors import CCGParseError
from ccgparse.logic import AtomicType, Constant, FunctionType, Term, Type, parse_term
from ccgparse.tokenizer import split_clitics
from lexicon.errors import LexiconSyntaxError
from lexicon.format import Entry, Lexeme, Statement, Template, _line_of, normalize_word

__all__ = ["read_statements"]

_T = TypeVar("_T")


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
        self._lines = text.splitlines()  # once: every category and meaning carries its source line

    def _source_line(self, line: int) -> str | None:
        return self._lines[line - 1] if 0 < line <= len(self._lines) else None

    # -- helpers
    def _error(self, exc: CCGParseError, line: int, column: int) -> LexiconSyntaxError:
        # ccgparse was given the file position, so its line/column are the file's.
        err_line = exc.line if exc.line is not None else line
        err_col = exc.column if exc.column is not None else column
        return LexiconSyntaxError(
            exc.message, path=self._path, line=err_line, column=err_col, source_line=self._source_line(err_line)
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
                source_line=self._source_line(token.line or 0),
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
                        source_line=self._source_line(w.line or 0),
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
                source_line=self._source_line(token.line or 0),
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


def read_statements(text: str, path: str | None) -> tuple[Statement, ...]:
    """The statements of lexicon ``text`` (``path`` names it in errors).

    Raises:
        LexiconSyntaxError: at the first line that does not parse.
    """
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
    return tuple(statements)
