"""The lexicon file format: statements, templates, errors with positions, round trip."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ccgparse.category import AtomicCategory, ComplexCategory, parse_category
from ccgparse.logic import Application, AtomicType, Constant, FunctionType, Lambda, Variable, parse_term
from lexicon.errors import LexiconError, LexiconSyntaxError, LexiconTypeError
from lexicon.format import (
    Entry,
    Lexeme,
    LexiconFile,
    Template,
    compile_entries,
    format_word,
    parse_lexicon,
    parse_types,
)

TYPES = parse_types("th < e\npe < th\nsp < pe\nit < th\nro < th\nta < e\n", path="types.txt")

PE = AtomicType("pe")
IT = AtomicType("it")

# (bad line, message fragment, column). Every row is one line of a file named bad.ccg;
# the error must name bad.ccg:1:column, show the line and a caret under that column.
BAD_LINES: list[tuple[str, str, int]] = [
    ("coffee :- N", "expected ':'", 12),
    ("coffee :- ", "expected a category", 11),
    ("coffee N : coffee:it", "expected a word", 10),
    ("co:ffee :- N : coffee:it", "must be quoted", 3),
    ("coffee :- N : (coffee:it", "expected ')'", 25),
    ("coffee :- (N : coffee:it", "expected ')' or a slash", 13),
    ("coffee :- N/ : coffee:it", "expected a category", 13),
    ("coffee :- N[ : coffee:it", "expected a feature", 13),
    ("coffee :- N : coffee", "expected", 21),
    ("coffee :- N : coffee:it junk", "expected end of term", 25),
    ("coffee :- N : coffee:it @", "expected a number", 26),
    ("coffee :- N : coffee:it @ heavy", "expected a number", 27),
    ("coffee :- N : coffee:it @ 1e400", "finite weight", 27),
    (":- N : coffee:it", "expected a word", 1),
    ('"coffee :- N : coffee:it', "expected a word", 1),
    ('"" :- N : coffee:it', "empty quoted word", 1),
    ("nate ::", "expected a name", 8),
    ("nate :: nate", "expected ':'", 13),
    ("nate :: nate:pe,", "expected a name", 17),
    ("nate :: nate:pe bob:pe", "expected ','", 17),
    ("nate :: nate:<pe", "expected ','", 17),
    ("template :- N : coffee:it", "expected a name", 10),
    ("template np pe :- NP : (lambda $0:pe $0)", "expected '('", 13),
    ("template np(pe :- NP : (lambda $0:pe $0)", "expected ',' or ')'", 16),
    ("template np() :- NP : (lambda $0:pe $0)", "expected a name", 13),
    ("template np(pe) NP : (lambda $0:pe $0)", "expected ':-'", 17),
    # type errors (need the hierarchy)
    ("coffee :- N : coffee:itt", "unknown type itt", 15),
    ("bring :- S/NP : (lambda $0:it (deliver:<pe,ta> $0))", "expected an argument of type pe", 17),
    ("x :- S : (coffee:it alice:pe)", "expected a function", 10),
    ("nate :: nate:zz", "unknown type zz", 9),
    ("nate :: nate:ta", "no template takes a lexeme of type(s) (ta)", 9),
    ("template np(pe) :- NP : (lambda $0:it $0)", "does not fit the meaning's argument type it", 25),
    ("template np(pe) :- NP : alice:pe", "not a function", 25),
    ("template np(qq) :- NP : (lambda $0:pe $0)", "unknown type qq", 25),
    ("template np(pe, pe) :- NP : (lambda $0:pe $0)", "not a function", 29),
]

# Every bad line is checked together with this template, so lexemes of type pe are fine.
_PRELUDE = "template np(pe) :- NP : (lambda $0:pe $0)\n"


@pytest.mark.parametrize("line, fragment, column", BAD_LINES, ids=[row[0] for row in BAD_LINES])
def test_bad_line_reports_position_caret_and_expectation(line: str, fragment: str, column: int) -> None:
    """Each bad line raises a LexiconError at bad.ccg:2:col with the line, a caret and the expected thing."""
    text = _PRELUDE + line + "\n"
    with pytest.raises(LexiconError) as info:
        compile_entries([parse_lexicon(text, path="bad.ccg")], TYPES)
    err = info.value
    rendered = str(err)
    assert fragment in err.message, rendered
    assert (err.path, err.line, err.column) == ("bad.ccg", 2, column), rendered
    first, shown, caret = rendered.split("\n")
    assert first.startswith(f"bad.ccg:2:{column}: ")
    assert shown.strip() == line.strip()
    assert caret.index("^") - 4 == column - 1


def test_syntax_and_type_errors_are_distinct_builtins() -> None:
    """Syntax errors are ValueErrors, type errors TypeErrors, both LexiconErrors."""
    with pytest.raises(LexiconSyntaxError) as syn:
        parse_lexicon("coffee :- N\n")
    assert isinstance(syn.value, ValueError)
    with pytest.raises(LexiconTypeError) as typ:
        compile_entries([parse_lexicon("x :- N : (coffee:it alice:pe)\n")], TYPES)
    assert isinstance(typ.value, TypeError)


def test_error_line_counts_comments_and_blank_lines() -> None:
    """The reported line is the file's line, counting comments and blank lines."""
    text = "# header\n\ncoffee :- N : coffee:it   # fine\n\n# more\ntea :- N : (tea:it\n"
    with pytest.raises(LexiconSyntaxError) as info:
        parse_lexicon(text, path="f.ccg")
    assert (info.value.line, info.value.column) == (6, 19)


def test_statements_parse_with_comments_weights_and_multiword_tokens() -> None:
    """Entries, lexemes and templates parse into the expected frozen values."""
    text = (
        "# a comment line\n"
        "conference room :- N : conference_room:ro @ -0.5  # trailing comment\n"
        "Nate :: nate:pe\n"
        "template np(pe) :- NP : (lambda $0:pe $0) @ 2\n"
    )
    f = parse_lexicon(text)
    entry, lexeme, template = f.statements
    assert entry == Entry(("conference", "room"), AtomicCategory("N"), Constant("conference_room", AtomicType("ro")), -0.5)
    assert lexeme == Lexeme(("nate",), (Constant("nate", PE),))
    assert template == Template("np", (PE,), AtomicCategory("NP"), Lambda(Variable("0", PE), Variable("0", PE)), 2.0)
    assert (entry.line, lexeme.line, template.line) == (2, 3, 4)


def test_function_types_in_lexemes_and_templates() -> None:
    """Lexeme constants and template parameters may have function types such as <it,<pe,ta>>."""
    f = parse_lexicon(
        "template tv(<it,<pe,ta>>) :- (S/PP)/NP : (lambda $0:<it,<pe,ta>> (lambda $1:it (lambda $2:pe ($0 $1 $2))))\n"
        "fetch :: delivery:<it,<pe,ta>>\n"
    )
    (entry,) = compile_entries([f], TYPES)
    assert entry.tokens == ("fetch",)
    assert str(entry.semantics) == "(lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))"


def test_lexeme_goes_through_every_fitting_template() -> None:
    """A lexeme yields one entry per template whose types it fits, supertype templates included."""
    f = parse_lexicon(
        "template np(pe) :- NP : (lambda $0:pe $0) @ 0.5\n"
        "template n(th) :- N : (lambda $0:th $0)\n"
        "template item(it) :- N : (lambda $0:it $0)\n"
        "nate :: nate:pe @ 0.25\n"
    )
    entries = compile_entries([f], TYPES)
    got = {(str(e.category), str(e.semantics), e.weight) for e in entries}
    assert got == {("NP", "nate:pe", 0.75), ("N", "nate:pe", 0.25)}
    assert all(e.origin and "template" in e.origin for e in entries)


def test_two_constant_lexeme_fills_two_parameter_template() -> None:
    """A lexeme with two constants is applied to a template with two parameters, in order."""
    f = parse_lexicon(
        "template pair(it, pe) :- S : (lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))\n"
        "the usual :: coffee:it, alice:pe\n"
    )
    (entry,) = compile_entries([f], TYPES)
    assert entry.tokens == ("the", "usual")
    assert str(entry.semantics) == "(delivery:<it,<pe,ta>> coffee:it alice:pe)"


def test_templates_in_one_file_apply_to_lexemes_in_another() -> None:
    """compile_entries takes templates from every file given."""
    t = parse_lexicon("template np(pe) :- NP : (lambda $0:pe $0)\n", path="t.ccg")
    lx = parse_lexicon("nate :: nate:pe\n", path="people.ccg")
    (entry,) = compile_entries([lx, t], TYPES)
    assert entry.origin == "people.ccg:1 via template np (t.ccg:1)"


def test_quoted_words_read_back_as_themselves() -> None:
    """A quoted word may hold punctuation; escapes give back quotes and backslashes."""
    f = parse_lexicon('"c:\\\\x\\"y" :- N : coffee:it\n"template" :- N : coffee:it\n')
    assert [e.words for e in f.entries] == [('c:\\x"y',), ("template",)]


@pytest.mark.parametrize(
    "word, written",
    [("coffee", "coffee"), ("o'brien", "o'brien"), ("7up", "7up"), ("a::b", '"a::b"'), ("#x", '"#x"'), ("template", '"template"'), ('q"', '"q\\""')],
)
def test_format_word_quotes_only_when_needed(word: str, written: str) -> None:
    """Plain words are written bare, anything else quoted."""
    assert format_word(word) == written


# --------------------------------------------------------------------------- round trip

_words = st.lists(
    st.text(alphabet=st.sampled_from("abcxyz019'-_:#@\"\\ ()"), min_size=1, max_size=6).filter(lambda w: w.strip() == w and w),
    min_size=1,
    max_size=3,
).map(tuple)
_atoms = st.sampled_from(["pe", "it", "ro", "th", "ta", "e", "t"]).map(AtomicType)
_types = st.recursive(_atoms, lambda inner: st.builds(FunctionType, inner, inner), max_leaves=3)
_names = st.sampled_from(["coffee", "alice", "delivery", "conference_room", "x1"])
_cat_atoms = st.builds(
    AtomicCategory, st.sampled_from(["S", "NP", "N", "PP"]), st.sampled_from([(), ("dcl",), ("X",), ("to", "sg")])
)
_categories = st.recursive(
    _cat_atoms, lambda inner: st.builds(ComplexCategory, inner, st.sampled_from(["/", "\\"]), inner), max_leaves=4
)


@st.composite
def _terms(draw: st.DrawFn, depth: int = 0) -> object:
    kind = draw(st.sampled_from(["const", "const", "lambda", "app"] if depth < 3 else ["const"]))
    if kind == "const":
        return Constant(draw(_names), draw(_types))
    if kind == "lambda":
        var = Variable(str(draw(st.integers(0, 3))), draw(_types))
        return Lambda(var, draw(st.one_of(st.just(var), _terms(depth + 1))))
    return Application(Constant(draw(_names), draw(_types)), tuple(draw(st.lists(_terms(depth + 1), min_size=1, max_size=2))))


_weights = st.one_of(st.just(0.0), st.floats(allow_nan=False, allow_infinity=False, width=64))
_entries = st.builds(Entry, _words, _categories, _terms(), _weights)
_lexemes = st.builds(
    Lexeme, _words, st.lists(st.builds(Constant, _names, _types), min_size=1, max_size=2).map(tuple), _weights
)
_templates = st.builds(
    Template,
    st.sampled_from(["np", "item_n", "t2"]),
    st.lists(_types, min_size=1, max_size=2).map(tuple),
    _categories,
    _terms(),
    _weights,
)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.one_of(_entries, _lexemes, _templates), max_size=6).map(tuple))
def test_printed_lexicon_parses_back_equal(statements: tuple[object, ...]) -> None:
    """str() of any lexicon file parses back to an equal LexiconFile (words with punctuation included)."""
    f = LexiconFile(statements)  # type: ignore[arg-type]
    assert parse_lexicon(str(f)) == f


def test_shipped_lexicon_round_trips() -> None:
    """The shipped default lexicon prints and parses back to the same statements."""
    from grammars import domain_file

    f = parse_lexicon(domain_file("lexicon.ccg"), path="lexicon.ccg")
    assert parse_lexicon(str(f)) == f
    assert parse_category("(S/PP)/NP") in {e.category for e in f.entries}
    assert parse_term("yes:yn") in {e.semantics for e in f.entries}


# (types file text, message fragment, line, column) — the types file reports positions too.
BAD_TYPES: list[tuple[str, str, int, int]] = [
    ("pe < th\nit <\n", "expected a supertype name", 2, 5),
    ("pe < th\nit ob\n", "expected '<'", 2, 4),
    ("pe < pe\n", "cannot be its own supertype", 1, 6),
    ("# ok\npe < th\nth < pe\n", "cycle", 2, 1),
    ("p-e < th\n", "expected a type name", 1, 1),
]


@pytest.mark.parametrize("text, fragment, line, column", BAD_TYPES, ids=[r[1] for r in BAD_TYPES])
def test_bad_types_file_reports_position(text: str, fragment: str, line: int, column: int) -> None:
    """Types-file errors are LexiconSyntaxErrors at types.txt:line:col with the line shown."""
    with pytest.raises(LexiconSyntaxError) as info:
        parse_types(text, path="types.txt")
    err = info.value
    assert fragment in err.message
    assert (err.path, err.line, err.column) == ("types.txt", line, column), str(err)
    assert str(err).split("\n")[1].strip() == text.splitlines()[line - 1].strip()
