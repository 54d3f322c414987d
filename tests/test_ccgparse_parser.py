"""The parser on tiny hand-written lexicons: combinators, normal form, pruning, n-best,
skipping, unknown words, budget. Expected meanings are derived by hand; sets of meanings
are compared, never chart order."""

from __future__ import annotations

import json
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ccgparse import (
    LexicalEntry,
    Parser,
    ParserConfig,
    ParserConfigError,
    ParserInputError,
    TypeHierarchy,
    normalize,
    parse_category,
    parse_term,
    result_json,
)
from ccgparse.combinators import raising_candidates
from ccgparse.logic import Term, parse_type


def E(words: str, cat: str, sem: str, weight: float = 0.0) -> LexicalEntry:
    """A lexical entry from its three printed parts."""
    return LexicalEntry(tuple(words.split()), parse_category(cat), parse_term(sem), weight, f"test:{words}")


def T(text: str) -> Term:
    """A normalised term (expected values are written by hand)."""
    return normalize(parse_term(text))


H = TypeHierarchy.from_text("pe < th\nit < th\nfo < it\n")

BASE = [
    E("alice", "NP", "alice:pe"),
    E("bob", "NP", "bob:pe"),
    E("coffee", "NP", "coffee:it"),
    E("bread", "NP", "bread:fo"),
    E("sleeps", "S\\NP", "(lambda $0:pe (sleep:<pe,t> $0))"),
    E("likes", "(S\\NP)/NP", "(lambda $0:th (lambda $1:pe (like:<th,<pe,t>> $0 $1)))"),
    E("hates", "(S\\NP)/NP", "(lambda $0:th (lambda $1:pe (hate:<th,<pe,t>> $0 $1)))"),
    E("eats", "(S\\NP)/NP", "(lambda $0:fo (lambda $1:pe (eat:<fo,<pe,t>> $0 $1)))"),
    E("and", "conj", "and:t"),
    E("bring", "(S/PP)/NP", "(lambda $0:it (lambda $1:pe (deliver:<it,<pe,t>> $0 $1)))"),
    E("to", "PP/NP", "(lambda $0:pe $0)"),
    E("the", "NP/N", "(lambda $0:th $0)"),
    E("conference room", "N", "conference_room:th"),
]

FULL = ParserConfig(skipping="never")


def full_meanings(parser: Parser, text: str) -> set[Term]:
    """The meanings of readings that use every word (skipping off)."""
    return set(parser.with_config(FULL if parser.config == ParserConfig() else parser.config).parse(text).meanings)


def parser(**kw: object) -> Parser:
    """A parser over BASE with skipping off and the given switches."""
    return Parser(BASE, H, ParserConfig(skipping="never", **kw))  # type: ignore[arg-type]


# --------------------------------------------------------------------------- combinators


def test_forward_and_backward_application() -> None:
    """'alice likes coffee' = (like coffee alice) by > then <."""
    r = parser().parse("alice likes coffee")
    assert set(r.meanings) == {T("(like:<th,<pe,t>> coffee:it alice:pe)")}
    assert set(r.best.derivation.rules()) == {">", "<"}


def test_type_raising_and_composition_build_a_non_constituent() -> None:
    """'alice likes' is S/NP (lambda y. like y alice) only via >T and >B."""
    p = Parser(BASE, H)
    r = p.parse("alice likes")
    expected = T("(lambda $0:th (like:<th,<pe,t>> $0 alice:pe))")
    assert expected in set(r.meanings)
    assert ">T" in next(x for x in r.readings if x.semantics == expected).derivation.rules()
    no_tr = Parser(BASE, H, ParserConfig(type_raising=False)).parse("alice likes")
    assert expected not in set(no_tr.meanings)
    no_comp = Parser(BASE, H, ParserConfig(composition=False)).parse("alice likes")
    assert expected not in set(no_comp.meanings)


def test_right_node_raising_coordination() -> None:
    """'alice likes and bob hates coffee' = (and (like coffee alice) (hate coffee bob)),
    which needs type raising, composition and coordination of S/NP."""
    want = {T("(and (like:<th,<pe,t>> coffee:it alice:pe) (hate:<th,<pe,t>> coffee:it bob:pe))")}
    assert set(parser().parse("alice likes and bob hates coffee").meanings) == want
    assert parser(type_raising=False).parse("alice likes and bob hates coffee").readings == ()
    assert parser(coordination=False).parse("alice likes and bob hates coffee").readings == ()


def test_sentence_coordination() -> None:
    """'alice sleeps and bob sleeps' = (and (sleep alice) (sleep bob))."""
    want = {T("(and (sleep:<pe,t> alice:pe) (sleep:<pe,t> bob:pe))")}
    assert set(parser().parse("alice sleeps and bob sleeps").meanings) == want


def test_noun_phrase_coordination_groups_entities() -> None:
    """'bring coffee to alice and bob' delivers coffee to the group (and alice bob)."""
    want = {T("(deliver:<it,<pe,t>> coffee:it (and alice:pe bob:pe))")}
    assert set(parser().parse("bring coffee to alice and bob").meanings) == want


CROSSED = [
    E("alice", "NP", "alice:pe"),
    E("car", "NP", "car:it"),
    E("bought", "(S\\NP)/NP", "(lambda $0:it (lambda $1:pe (buy:<it,<pe,t>> $0 $1)))"),
    E("yesterday", "(S\\NP)\\(S\\NP)", "(lambda $0:<pe,t> (lambda $1:pe (past:<t,t> ($0 $1))))"),
]


def test_crossed_composition_is_off_by_default_and_works_when_on() -> None:
    """'alice bought yesterday car' needs <Bx: off by default (no full parse), on it gives
    (past (buy car alice))."""
    off = Parser(CROSSED, H, ParserConfig(skipping="never")).parse("alice bought yesterday car")
    assert off.readings == ()
    on = Parser(CROSSED, H, ParserConfig(skipping="never", crossed_composition=True)).parse("alice bought yesterday car")
    assert set(on.meanings) == {T("(past:<t,t> (buy:<it,<pe,t>> car:it alice:pe))")}
    assert "<Bx" in on.best.derivation.rules()


def test_type_raising_is_restricted_to_lexical_arguments() -> None:
    """(S\\NP)/NP licenses exactly NP => S/(S\\NP) and NP => (S\\NP)\\((S\\NP)/NP); nothing raises to PP."""
    got = raising_candidates([(parse_category("(S\\NP)/NP"), parse_type("<th,<pe,t>>"))])
    assert {(r.rule, str(r.argument), str(r.target)) for r in got} == {(">T", "NP", "S"), ("<T", "NP", "S\\NP")}
    p = Parser(BASE[:3] + BASE[4:5], H)
    assert {(r.rule, str(r.argument), str(r.target)) for r in p.type_raisings} == {(">T", "NP", "S")}


def test_raised_edges_are_not_readings() -> None:
    """A bare NP reads as its entity, never as its type-raised function."""
    r = Parser(BASE, H).parse("alice")
    assert set(r.meanings) == {T("alice:pe")}


def test_normal_form_cuts_derivations_but_keeps_meanings() -> None:
    """'alice likes coffee': without normal form 5 derivations (<, > over raised alice, each
    with 'likes coffee' built by > or by < over raised coffee, plus (alice >B likes) > coffee);
    with it exactly 1; the meaning set is the same."""
    nf = parser().parse("alice likes coffee")
    free = parser(normal_form=False).parse("alice likes coffee")
    assert set(nf.meanings) == set(free.meanings)
    assert nf.chart.count_derivations() == 1
    assert free.chart.count_derivations() == 5


def test_normal_form_keeps_meanings_on_longer_sentences() -> None:
    """On coordinated and prepositional sentences the meaning sets agree with and without normal form."""
    for text in ["alice likes and bob hates coffee", "bring the conference room to alice", "alice sleeps and bob sleeps"]:
        a, b = parser().parse(text), parser(normal_form=False).parse(text)
        assert set(a.meanings) == set(b.meanings), text
        assert a.chart.count_derivations() <= b.chart.count_derivations()


def test_ill_typed_combinations_are_pruned() -> None:
    """'alice eats bob' would feed a person to eat:<fo,...>: pruned, no full reading;
    'alice eats bread' parses, and bread:fo is accepted where th is expected (fo < it < th)."""
    bad = parser().parse("alice eats bob")
    assert bad.readings == ()
    assert bad.chart.pruned_ill_typed > 0
    assert set(parser().parse("alice eats bread").meanings) == {T("(eat:<fo,<pe,t>> bread:fo alice:pe)")}
    assert set(parser().parse("alice likes bread").meanings) == {T("(like:<th,<pe,t>> bread:fo alice:pe)")}


def test_feature_variables_unify_during_parsing() -> None:
    """S[X]/S[X] over S[dcl] yields S[dcl]; S[q]\\NP does not satisfy S[dcl]/S[dcl]... by features."""
    lex = [
        E("alice", "NP", "alice:pe"),
        E("sleeps", "S[dcl]\\NP", "(lambda $0:pe (sleep:<pe,t> $0))"),
        E("please", "S[X]/S[X]", "(lambda $0:t (polite:<t,t> $0))"),
        E("surely", "S[q]/S[q]", "(lambda $0:t (sure:<t,t> $0))"),
    ]
    p = Parser(lex, H, ParserConfig(skipping="never"))
    r = p.parse("please alice sleeps")
    assert {str(x.category) for x in r.readings} == {"S[dcl]"}
    assert p.parse("surely alice sleeps").readings == ()


def test_multi_word_entries_match_consecutive_tokens() -> None:
    """'the conference room' is one N over two tokens."""
    r = parser().parse("the conference room")
    assert set(r.meanings) == {T("conference_room:th")}
    leaves = [d for d in r.best.derivation.leaves()]
    assert [d.words for d in leaves] == [("the",), ("conference", "room")]


# --------------------------------------------------------------------------- n-best


AMBIG = [
    E("alice", "NP", "alice:pe"),
    E("saw", "(S\\NP)/NP", "(lambda $0:th (lambda $1:pe (see:<th,<pe,t>> $0 $1)))"),
    E("bank", "NP", "river_bank:th", 0.5),
    E("bank", "NP", "money_bank:th", 1.0),
    E("bank", "NP", "money_bank:th", 0.2),
]


def test_n_best_meanings_are_distinct_and_ordered_by_score() -> None:
    """'alice saw bank': two meanings (the duplicate entry merges), money bank first (1.0 > 0.5)."""
    r = Parser(AMBIG, H, ParserConfig(skipping="never")).parse("alice saw bank")
    assert [x.semantics for x in r.readings] == [
        T("(see:<th,<pe,t>> money_bank:th alice:pe)"),
        T("(see:<th,<pe,t>> river_bank:th alice:pe)"),
    ]
    assert [x.score for x in r.readings] == [1.0, 0.5]
    assert len(set(r.meanings)) == len(r.meanings)


def test_n_limits_the_number_of_readings() -> None:
    """parse(..., n=1) returns only the best meaning."""
    r = Parser(AMBIG, H).parse("alice saw bank", n=1)
    assert len(r.readings) == 1


def test_rule_weights_enter_the_score() -> None:
    """A weight of -0.25 on '<' lowers 'alice sleeps' (one '<') to -0.25."""
    p = Parser(BASE, H, ParserConfig(rule_weights={"<": -0.25}))
    assert p.parse("alice sleeps").best.score == pytest.approx(-0.25)


# --------------------------------------------------------------------------- skipping, unknown words


def test_unknown_words_are_reported_and_skipped() -> None:
    """'alice sleeps right now': right, now unknown; best is (sleep alice) at 2 x skip cost."""
    r = Parser(BASE, H).parse("alice sleeps right now")
    assert r.best.semantics == T("(sleep:<pe,t> alice:pe)")
    assert r.unknown_words == ("right", "now")
    assert r.skipped_words == ("right", "now")
    assert r.best.skipped == (2, 3)
    assert r.best.score == pytest.approx(-2.0)
    assert "right" in r.diagnosis and "now" in r.diagnosis


def test_known_word_is_skipped_inside_at_its_cost() -> None:
    """'alice the sleeps': 'the' cannot combine, so it is skipped at cost 0.5."""
    r = Parser(BASE, H, ParserConfig(skip_cost=-0.5)).parse("alice the sleeps")
    assert r.best.semantics == T("(sleep:<pe,t> alice:pe)")
    assert r.skipped_words == ("the",)
    assert r.unknown_words == ()
    assert r.best.score == pytest.approx(-0.5)
    assert "+skip" in {d.rule for d in r.best.derivation.nodes()}


def test_best_parse_uses_as_many_words_as_it_can() -> None:
    """'bring pop to alice': with 'pop' unknown the best reading is the fragment 'to alice'
    or 'bring' alone (one more skip), never a single word when two combine."""
    r = Parser(BASE, H).parse("bring pop to alice")
    assert r.unknown_words == ("pop",)
    assert r.best.semantics == T("alice:pe")
    assert r.best.skipped == (0, 1)
    assert r.best.score == pytest.approx(-2.0)


def test_no_parse_diagnosis_names_words_and_spans() -> None:
    """'alice bob' has no spanning edge; with skipping off there is no reading and the
    diagnosis names the spans that do have edges."""
    r = parser().parse("alice bob")
    assert r.readings == ()
    assert "no edge spans all known words" in r.diagnosis
    assert "[0,1) 'alice' as NP" in r.diagnosis and "[1,2) 'bob' as NP" in r.diagnosis


def test_all_unknown_input_gives_empty_readings_and_diagnosis() -> None:
    """Only unknown words: no readings, every word listed as unknown and named in the diagnosis."""
    r = Parser(BASE, H).parse("xyzzy plugh")
    assert r.readings == () and r.best is None
    assert r.unknown_words == ("xyzzy", "plugh")
    assert "xyzzy" in r.diagnosis and "chart is empty" in r.diagnosis


# --------------------------------------------------------------------------- budget and bad input

EXPLODE = [
    E("a", "N", "a:e"),
    E("a", "N/N", "(lambda $0:e (f:<e,e> $0))"),
    E("a", "N\\N", "(lambda $0:e (g:<e,e> $0))"),
    E("a", "N/N", "(lambda $0:e (h:<e,e> $0))"),
]


def test_budget_truncates_a_pathological_sentence() -> None:
    """80 maximally ambiguous words stop at the time budget with truncated=True and some readings."""
    p = Parser(EXPLODE, H, ParserConfig(max_seconds=0.3))
    t0 = time.thread_time()
    r = p.parse("a " * 80)
    spent = time.thread_time() - t0  # the budget is processor time: a busy machine takes longer, not more
    assert r.truncated
    assert r.readings
    assert spent < 3.0
    assert "budget ran out" in r.diagnosis


def test_the_time_budget_is_on_the_budget_clock(monkeypatch: pytest.MonkeyPatch) -> None:
    """The deadline is on Budget.clock (the thread's processor time), not the wall clock: a clock that
    jumps a second per reading truncates even three words; one that stands still never runs out, so
    the 80 ambiguous words above stop only at the edge budget."""
    import itertools

    import ccgparse.chart as chart

    ticks = itertools.count()
    monkeypatch.setattr(chart.Budget, "clock", staticmethod(lambda: float(next(ticks))))
    assert Parser(EXPLODE, H, ParserConfig(max_seconds=0.5)).parse("a a a").truncated
    monkeypatch.setattr(chart.Budget, "clock", staticmethod(lambda: 0.0))
    r = Parser(EXPLODE, H, ParserConfig(max_seconds=0.001, max_edges=2_000)).parse("a " * 80)
    assert r.truncated and r.readings


def test_edge_budget_truncates() -> None:
    """A budget of 50 edges stops the chart early and says so."""
    r = Parser(EXPLODE, H, ParserConfig(max_edges=50)).parse("a a a a a a a a")
    assert r.truncated
    assert len(r.chart) <= 50 + 20


BAD_INPUTS = [
    ("", "no words to parse"),
    ("   \t\n ", "no words to parse"),
    ("?!... ,,;", "no words to parse"),
    ("\x00\x07\x1b", "no words to parse"),
    ("alice\x00sleeps", None),
    ("ALICE SLEEPS!!!", None),
    ("ａｌｉｃｅ ｓｌｅｅｐｓ", None),
    ("alice schläft 東京", "unknown words"),
    ("x" * 5000, "unknown words"),
]


@pytest.mark.parametrize("text,fragment", BAD_INPUTS)
def test_bad_input_gets_a_clear_result(text: str, fragment: str | None) -> None:
    """Empty, punctuation-only, control-character, non-ASCII and huge-token inputs return a
    result (empty readings + diagnosis, or a parse); never a traceback."""
    r = Parser(BASE, H).parse(text)
    if fragment is None:
        assert r.best is not None and r.best.semantics == T("(sleep:<pe,t> alice:pe)")
        assert r.diagnosis is None
    else:
        assert fragment in (r.diagnosis or "")
    json.dumps(result_json(r))


def test_ten_thousand_words_return_quickly() -> None:
    """10,000 words come back within the budget (about a second), with readings."""
    p = Parser(BASE, H)
    t0 = time.perf_counter()
    r = p.parse("alice likes coffee and bob hates bread " * 1429)
    assert time.perf_counter() - t0 < 5.0
    assert len(r.tokens) >= 10_000
    assert r.readings


def test_non_string_input_raises_parser_input_error() -> None:
    """parse(None) raises ParserInputError, a ValueError."""
    with pytest.raises(ParserInputError):
        Parser(BASE, H).parse(None)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kw,fragment",
    [
        ({"rule_weights": {">Q": 1.0}}, "expected a rule name"),
        ({"skipping": "sometimes"}, "expected skipping"),
        ({"n_best": 0}, "expected n_best"),
        ({"max_seconds": 0}, "expected a positive budget"),
        ({"max_composition_degree": 3}, "expected max_composition_degree"),
    ],
)
def test_bad_config_values_raise(kw: dict[str, object], fragment: str) -> None:
    """Out-of-range ParserConfig values raise ParserConfigError saying what was expected."""
    with pytest.raises(ParserConfigError, match=fragment):
        ParserConfig(**kw)  # type: ignore[arg-type]


def test_ill_typed_entry_is_rejected_with_its_origin() -> None:
    """An entry whose own meaning is ill-typed is refused at construction, naming its origin."""
    from ccgparse import LogicTypeError

    with pytest.raises(LogicTypeError, match="test:oops"):
        Parser([E("oops", "NP", "(sleep:<pe,t> coffee:it)")], H)


_ = full_meanings


def test_inner_skip_runs_are_bounded_by_max_skip_run() -> None:
    """'alice the the the the sleeps': four unusable words in a row; with max_skip_run=4 the
    best is (sleep alice) at -4, with the default 3 it is out of reach and the best fragment
    costs 5 skips."""
    text = "alice the the the the sleeps"
    four = Parser(BASE, H, ParserConfig(max_skip_run=4)).parse(text)
    assert four.best.semantics == T("(sleep:<pe,t> alice:pe)")
    assert four.best.score == pytest.approx(-4.0)
    three = Parser(BASE, H).parse(text)
    assert T("(sleep:<pe,t> alice:pe)") not in set(three.meanings)
    assert three.best.score == pytest.approx(-5.0)


def test_argument_dropped_by_a_vacuous_lambda_is_still_type_checked() -> None:
    """(lambda $0:pe done:t) applied to coffee:it reduces to a well-typed done:t, but the
    application itself is ill-typed, so it is pruned; with alice:pe it stands."""
    lex = [
        E("forget", "S/NP", "(lambda $0:pe done:t)"),
        E("coffee", "NP", "coffee:it"),
        E("alice", "NP", "alice:pe"),
    ]
    p = Parser(lex, H, ParserConfig(skipping="never"))
    assert p.parse("forget coffee").readings == ()
    assert set(p.parse("forget alice").meanings) == {T("done:t")}


def test_normal_form_drops_raised_secondary_functors_by_design() -> None:
    """With type raising on, the normal form also forbids a raised category as the secondary
    functor of composition (speed: it re-derives raised forms). The one kind of meaning this
    loses is an argument cluster with no verb, e.g. 'coffee to alice' alone as
    lambda V. V coffee alice (coffee <T, 'to alice' <T, <B); sentences keep their meanings."""
    cluster = T("(lambda $0:<it,<pe,t>> ($0 coffee:it alice:pe))")
    assert set(parser(normal_form=False).parse("coffee to alice").meanings) == {cluster}
    assert set(parser().parse("coffee to alice").meanings) == set()
    sentence = T("(deliver:<it,<pe,t>> coffee:it alice:pe)")
    assert set(parser().parse("bring coffee to alice").meanings) == {sentence}


WORDS = ["alice", "bob", "coffee", "bread", "sleeps", "likes", "hates", "eats", "and", "bring", "to", "the", "conference room"]


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(WORDS), min_size=1, max_size=6), st.booleans())
def test_normal_form_never_changes_the_meaning_set(words: list[str], crossed: bool) -> None:
    """Without type raising (Eisner's setting) the full-span meanings with and without normal
    form agree on random word sequences."""
    text = " ".join(words)
    a = parser(crossed_composition=crossed, type_raising=False).parse(text)
    b = parser(crossed_composition=crossed, type_raising=False, normal_form=False).parse(text)
    assert set(a.meanings) == set(b.meanings)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.sampled_from(WORDS), min_size=1, max_size=6), st.booleans())
def test_normal_form_never_invents_a_meaning(words: list[str], crossed: bool) -> None:
    """With type raising, every normal-form meaning is a meaning without the normal form, and
    every full-span meaning of category S is kept (only verbless argument clusters may go)."""
    text = " ".join(words)
    a = parser(crossed_composition=crossed).parse(text)
    b = parser(crossed_composition=crossed, normal_form=False).parse(text)
    assert set(a.meanings) <= set(b.meanings)
    sentences = {r.semantics for r in b.readings if str(r.category) == "S"}
    assert sentences <= set(a.meanings)


@settings(max_examples=100, deadline=None)
@given(st.lists(st.sampled_from(WORDS + ["xyzzy"]), min_size=0, max_size=7))
def test_readings_are_distinct_and_best_first(words: list[str]) -> None:
    """Readings never repeat a meaning and come in non-increasing score order; skipped
    indices are exactly the tokens the derivation does not use."""
    r = Parser(BASE, H).parse(" ".join(words))
    assert len(set(r.meanings)) == len(r.meanings)
    assert all(x.score >= y.score for x, y in zip(r.readings, r.readings[1:]))
    for x in r.readings:
        used = set(x.derivation.used_tokens())
        assert set(x.skipped) == set(range(len(r.tokens))) - used


def test_k_best_derivations_enumerate_every_packed_tree_best_first() -> None:
    """Without normal form 'alice likes coffee' packs 5 derivations of one edge; k_best
    lists them all, distinct, scores non-increasing, the first being the Viterbi one."""
    p = Parser(BASE, H, ParserConfig(skipping="never", normal_form=False, rule_weights={">T": -0.5, "<T": -0.25}))
    r = p.parse("alice likes coffee")
    e = r.best.edge
    total = r.chart.count_derivations(e)
    got = r.chart.k_best(e, 10)
    assert total == 5 and len(got) == 5
    assert len({str(d.rules()) + str([x.span for x in d.nodes()]) for _, d in got}) == 5
    assert all(a[0] >= b[0] for a, b in zip(got, got[1:]))
    assert got[0][0] == pytest.approx(r.best.score) and got[0][1].rules() == r.best.derivation.rules()
    # hand-derived scores: the plain derivation 0; one raising of coffee (<T, -0.25) or of
    # alice (>T, -0.5); both raised -0.75; alice raised and composed -0.5
    assert sorted(round(s, 2) for s, _ in got) == [-0.75, -0.5, -0.5, -0.25, 0.0]


def test_always_skipping_finds_the_same_best_reading() -> None:
    """skipping='always' searches inner skips even when a full parse exists; the best
    reading of a fully parseable sentence is unchanged and skips nothing."""
    text = "bring coffee to alice"
    auto = Parser(BASE, H).parse(text)
    always = Parser(BASE, H, ParserConfig(skipping="always")).parse(text)
    assert always.best.semantics == auto.best.semantics == T("(deliver:<it,<pe,t>> coffee:it alice:pe)")
    assert always.best.skipped == () and always.chart.skip_inside
