"""NLTK as an independent oracle: the exported lexicon gives NLTK's CCG parser the same meanings as ours."""

from __future__ import annotations

import pytest
from nltk.ccg import chart as nltk_chart

from ccgparse.category import AtomicCategory
from ccgparse.logic import normalize, parse_term
from ccgparse.parser import ParserConfig
from lexicon import load_default
from lexicon.nltk_export import from_nltk, nltk_category, nltk_semantics, nltk_variants, to_nltk

try:  # `python -m pytest` from the repository root
    from tests.test_lexicon_devset import DEVSET
except ImportError:  # plain `pytest`, which puts tests/ itself on sys.path
    from test_lexicon_devset import DEVSET  # type: ignore[no-redef]

GRAMMAR = load_default()
APPLICATION_ONLY = ParserConfig(
    composition=False, type_raising=False, coordination=False, skipping="never", n_best=500
)
OURS = GRAMMAR.parser(APPLICATION_ONLY)
# Every primitive category a whole sentence may have (NLTK parses for one start category at a time).
STARTS = ("S", "NP", "N", "PP")

# Sentences made only of known words (NLTK has no word skipping), plus a few beyond the dev set.
SENTENCES = [row[0] for row in DEVSET if not row[5]] + [
    "no it is for bob",
    "get me a coffee",
    "take me to the conference room",
    "yes it is",
    "it is coffee",
]


def _nltk_meanings(text: str) -> set[str]:
    tokens = list(OURS.parse(text).tokens)
    found: set[str] = set()
    for variant in nltk_variants(GRAMMAR.entries, words=tokens):
        words = variant.tokens(tokens)
        if not all(variant.lexicon().categories(w) for w in words):
            continue
        for start in STARTS:
            lex = variant.with_start(start)
            parser = nltk_chart.CCGChartParser(lex.lexicon(), nltk_chart.ApplicationRuleSet)
            for tree in parser.parse(words):
                typed = lex.typed_meaning(tree, GRAMMAR.hierarchy)
                if typed is None:  # NLTK keeps ill-typed derivations; we prune them
                    continue
                own = tree.label()[0].semantics()
                # NLTK's own semantics, typed back, must agree with the replay on our terms
                assert from_nltk(own, lex.constants) == typed, (text, str(own), str(typed))
                found.add(str(typed))
    return found


def _our_meanings(text: str) -> set[str]:
    result = OURS.parse(text)
    assert not result.truncated
    # NLTK's start category is atomic, so only readings of an atomic category are comparable
    return {str(r.semantics) for r in result.readings if not r.skipped and isinstance(r.category, AtomicCategory)}


@pytest.mark.parametrize("text", SENTENCES)
def test_same_meaning_sets_as_nltk(text: str) -> None:
    """Application only, every start category: NLTK and ours find the same set of well-typed meanings."""
    ours = _our_meanings(text)
    assert ours, f"no full parse of {text!r}"
    assert _nltk_meanings(text) == ours


def test_nltk_keeps_what_type_checking_prunes() -> None:
    """On 'take the coke to dave' NLTK derives guidance too (its semantics are untyped); the replay drops it."""
    lexicons = nltk_variants(GRAMMAR.entries, words="take the coke to dave".split())
    raw = set()
    for lex in lexicons:
        parser = nltk_chart.CCGChartParser(lex.lexicon(), nltk_chart.ApplicationRuleSet)
        raw |= {str(t.label()[0].semantics()) for t in parser.parse("take the coke to dave".split())}
    assert raw == {"delivery(coke,dave)", "guidance(dave)"}
    assert _nltk_meanings("take the coke to dave") == {"(delivery:<it,<de,ta>> coke:it dave:pe)"}


@pytest.mark.parametrize(
    "term, text",
    [
        ("(lambda $0:it (lambda $1:de (delivery:<it,<de,ta>> $0 $1)))", r"(\x0.(\x1.delivery(x0,x1)))"),
        ("(and no:yn bob:pe)", "(no & bob)"),
        ("(lambda $0:<rf,th> ($0 pronoun:rf))", r"(\F0.F0(pronoun))"),
        ("x:e", "c_x"),
        ("not:e", "c_not"),
    ],
)
def test_semantics_export(term: str, text: str) -> None:
    """Our terms print in NLTK's lambda syntax; names NLTK would read as variables or operators are prefixed."""
    assert nltk_semantics(parse_term(term)) == text


def test_category_export_is_fully_parenthesised() -> None:
    """Complex categories are parenthesised so NLTK's reader sees our structure."""
    cat = next(e.category for e in GRAMMAR.entries if e.tokens == ("want",) and "S[to]" in str(e.category))
    assert nltk_category(cat) == r"(((S\NP)/S[to])/NP)"


def test_from_nltk_round_trip_of_a_closed_term() -> None:
    """An exported closed meaning read by NLTK's logic parser converts back to the same term."""
    from nltk.sem.logic import Expression

    term = parse_term("(and (delivery:<it,<de,ta>> coffee:it alice:pe) (guidance:<th,ta> bob:pe))")
    lex = to_nltk(GRAMMAR.entries)
    lex.constants.setdefault("delivery", parse_term("delivery:<it,<de,ta>>"))  # type: ignore[arg-type]
    back = from_nltk(Expression.fromstring(nltk_semantics(term)), lex.constants)
    assert back == normalize(term)
