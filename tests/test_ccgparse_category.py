"""Syntactic categories: parsing, printing, unification."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ccgparse.category import (
    AtomicCategory,
    Category,
    ComplexCategory,
    parse_category,
    substitute,
    unify,
)
from ccgparse.errors import CategorySyntaxError

atoms = st.builds(
    AtomicCategory,
    st.sampled_from(["S", "NP", "N", "PP", "conj"]),
    st.lists(st.sampled_from(["dcl", "sg", "pl", "X", "Y", "3"]), max_size=2).map(tuple),
)
categories: st.SearchStrategy[Category] = st.recursive(
    atoms, lambda inner: st.builds(ComplexCategory, inner, st.sampled_from(["/", "\\"]), inner), max_leaves=6
)


@settings(max_examples=300, deadline=None)
@given(categories)
def test_printed_categories_parse_back_equal(cat: Category) -> None:
    """Every printed category parses back to an equal category."""
    assert parse_category(str(cat)) == cat


def test_slashes_associate_left() -> None:
    """S/NP/NP is (S/NP)/NP, and S/(S\\NP) keeps its parentheses."""
    assert parse_category("S/NP/NP") == parse_category("(S/NP)/NP")
    c = parse_category("S/(S\\NP)")
    assert isinstance(c, ComplexCategory) and isinstance(c.argument, ComplexCategory)
    assert c.arity == 1 and parse_category("(S\\NP)/NP").arity == 2


def test_feature_variable_binds_to_value() -> None:
    """S[X] unifies with S[dcl] binding X to dcl, and substitution fills the result."""
    s = unify(parse_category("S[X]"), parse_category("S[dcl]"))
    assert s == {"X": "dcl"}
    assert substitute(parse_category("S[X]\\NP"), s) == parse_category("S[dcl]\\NP")


def test_unspecified_features_match_any() -> None:
    """NP matches NP[sg]; NP[sg] does not match NP[pl]; S does not match NP."""
    assert unify(parse_category("NP"), parse_category("NP[sg]")) == {}
    assert unify(parse_category("NP[sg]"), parse_category("NP[pl]")) is None
    assert unify(parse_category("S"), parse_category("NP")) is None


def test_slash_direction_must_match() -> None:
    """S/NP does not unify with S\\NP."""
    assert unify(parse_category("S/NP"), parse_category("S\\NP")) is None


BAD_CATEGORIES = [
    ("", "expected a category"),
    ("(S/NP", "expected ')' or a slash, found end of input"),
    ("S/", "expected a category"),
    ("S[dcl", "expected ',' or ']' in a feature list"),
    ("S[]", "expected a feature"),
    ("S NP", "expected a slash or end of category, found 'N'"),
    ("1S", "expected a category"),
    ("S|NP", "expected a slash or end of category, found '|'"),
]


@pytest.mark.parametrize("text,fragment", BAD_CATEGORIES)
def test_bad_categories_report_what_was_expected(text: str, fragment: str) -> None:
    """Each malformed category raises CategorySyntaxError (a ValueError) naming what was expected."""
    with pytest.raises(CategorySyntaxError) as info:
        parse_category(text, path="lex.ccg", line=4, column=7)
    assert isinstance(info.value, ValueError)
    assert fragment in info.value.message
    assert str(info.value).startswith("lex.ccg:4:")
