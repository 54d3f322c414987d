"""Audit regressions for the parser: hostile input gets a clear error, never a deep traceback."""

from __future__ import annotations

import math

import pytest

from ccgparse import LexicalEntry, Parser, ParserConfig, ParserConfigError, parse_category, parse_term, parse_type
from ccgparse.errors import CategorySyntaxError, LogicSyntaxError, ParserInputError


@pytest.mark.parametrize(
    ("parse", "text", "column"),
    [
        (parse_term, "(" * 3000 + "alice:pe" + ")" * 3000, 101),
        (parse_type, "<e," * 3000 + "t" + ">" * 3000, 301),
        (parse_category, "(" * 3000 + "NP" + ")" * 3000, 101),
        (parse_category, "N/" * 3000 + "N", 202),
    ],
)
def test_deep_nesting_is_a_syntax_error_at_its_position(parse, text, column):
    """Thousands of nested brackets raise the package's syntax error pointing at the first
    bracket beyond the limit of 100, not a RecursionError."""
    with pytest.raises((LogicSyntaxError, CategorySyntaxError)) as info:
        parse(text)
    assert info.value.column == column
    assert "100" in info.value.message


def test_nesting_at_the_limit_still_parses():
    """Exactly 100 nested lambdas are still a term (the limit refuses only deeper ones)."""
    text = "".join(f"(lambda $x{k}:e " for k in range(100)) + "$x0" + ")" * 100
    term = parse_term(text)
    assert parse_term(str(term)) == term


@pytest.mark.parametrize("cost", [math.nan, math.inf, -math.inf, "x", None, True])
def test_skip_cost_must_be_a_finite_number(cost):
    """A NaN, infinite or non-numeric skip cost is refused instead of making every score NaN."""
    with pytest.raises(ParserConfigError):
        ParserConfig(skip_cost=cost)


@pytest.mark.parametrize("seconds", ["1", None, math.nan])
def test_budget_must_be_a_number(seconds):
    """A budget that is not a positive number is a ParserConfigError, not a TypeError from a comparison."""
    with pytest.raises(ParserConfigError):
        ParserConfig(max_seconds=seconds)


def test_rule_weight_must_be_finite():
    """A NaN rule weight is refused."""
    with pytest.raises(ParserConfigError):
        ParserConfig(rule_weights={">": math.nan})


@pytest.mark.parametrize(
    ("args", "fragment"),
    [((None,), "iterable"), (("alice",), "iterable"), (([], "pe < th"), "TypeHierarchy"), (([], None, "fast"), "ParserConfig")],
)
def test_parser_arguments_of_the_wrong_type(args, fragment):
    """Parser() with the wrong kind of argument says what it expected."""
    with pytest.raises(ParserInputError, match=fragment):
        Parser(*args)


def test_cli_refuses_a_nan_skip_cost(capsys):
    """`ccgparse TEXT --skip-cost nan` exits 1 with a message naming skip_cost."""
    from lexicon.cli import main

    assert main(["bring coffee", "--skip-cost", "nan"]) == 1
    assert "skip_cost" in capsys.readouterr().err


def test_numpy_numbers_are_accepted():
    """numpy scalars are real numbers too (weights learned with numpy keep working)."""
    np = pytest.importorskip("numpy")
    assert ParserConfig(skip_cost=np.int64(-2), max_seconds=np.float32(0.5)).skip_cost == -2.0
    lex = [LexicalEntry(("alice",), parse_category("NP"), parse_term("alice:pe"))]
    assert Parser(lex).parse("alice").best is not None
