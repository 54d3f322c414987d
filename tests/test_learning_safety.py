"""Safety of learning: only well-typed entries are written, and the lexicon stays valid after any learn/forget."""

from __future__ import annotations

import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ccgparse.category import parse_category
from ccgparse.logic import parse_term, type_of
from lexicon.format import Entry, parse_lexicon, read_lexicon
from lexicon.grammar import load
from lexicon.learn import LEARNED_FILE, LearnedLexicon, LearnedStatement, LearnError, forget, learn, read_learned, write_learned
from lexicon.pairs import TrainingPair

TYPES = "th < e\npe < th\nsp < pe\nob < th\nit < ob\nta < e\n"
LEXICON = """\
template item_n(it) :- N : (lambda $0:it $0)
template item_np(it) :- NP : (lambda $0:it $0) @ -0.1
template person_np(pe) :- NP : (lambda $0:pe $0)
coffee :: coffee:it
coke :: coke:it
alice :: alice:pe
bob :: bob:pe
bring :- (S/PP)/NP : (lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1))) @ 0.2
bring :- (S/NP)/NP : (lambda $0:pe (lambda $1:it (delivery:<it,<pe,ta>> $1 $0))) @ 0.2
take :- (S/PP)/NP : (lambda $0:sp (lambda $1:th (guidance:<th,ta> $1)))
the :- NP/N : (lambda $0:th $0)
a :- NP/N : (lambda $0:th $0)
to :- PP/NP : (lambda $0:th $0)
for :- PP/NP : (lambda $0:pe $0)
me :- NP : me:sp
"""
D = "(delivery:<it,<pe,ta>> {}:it {}:pe)"


def _lexdir(root: Path) -> Path:
    d = root / "lexicon"
    d.mkdir(parents=True)
    (d / "types.txt").write_text(TYPES, encoding="utf-8")
    (d / "mini.ccg").write_text(LEXICON, encoding="utf-8")
    return d


def test_write_refuses_an_ill_typed_entry_and_keeps_the_old_file(tmp_path: Path) -> None:
    """A learned entry whose meaning puts a person where an item belongs is refused; learned.ccg is unchanged."""
    d = _lexdir(tmp_path)
    learn(d, [TrainingPair("bring java to bob", parse_term(D.format("coffee", "bob")), id="p0")])
    before = (d / LEARNED_FILE).read_bytes()
    bad = Entry(("zap",), parse_category("S"), parse_term("(delivery:<it,<pe,ta>> bob:pe coffee:it)"), -0.5)
    with pytest.raises(LearnError, match="would not load"):
        write_learned(d, LearnedLexicon((LearnedStatement(bad, 1),)))
    assert (d / LEARNED_FILE).read_bytes() == before


def test_an_ill_typed_confirmed_meaning_teaches_nothing(tmp_path: Path) -> None:
    """A pair whose meaning does not type-check (no parse can reach it) writes no entry."""
    d = _lexdir(tmp_path)
    swapped = parse_term("(delivery:<it,<pe,ta>> bob:pe coffee:it)")
    report = learn(d, [TrainingPair("bring java to bob", swapped)])
    assert report.learned == () and read_learned(d).statements == ()


_WORD = st.text(st.characters(categories=("Ll", "Lu", "Lo", "Nd"), include_characters="'-_\"#:@"), min_size=1, max_size=8)
_OP = st.one_of(
    st.tuples(st.just("learn"), st.sampled_from(["bring {} to bob", "{} coffee to alice", "bring coffee to the {}", "{} me a coke"]), _WORD,
              st.sampled_from([("coffee", "bob"), ("coke", "alice"), ("coffee", "alice")])),
    st.tuples(st.just("forget"), _WORD),
    st.tuples(st.just("relearn")),
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_OP, min_size=1, max_size=6))
def test_the_lexicon_stays_valid_after_any_sequence_of_learn_and_forget(ops: list[tuple[object, ...]]) -> None:
    """Whatever words users say and whatever is forgotten, the directory loads, every learned meaning
    type-checks, and no forgotten phrase has a learned statement."""
    with tempfile.TemporaryDirectory() as tmp:
        d = _lexdir(Path(tmp))
        pairs: list[TrainingPair] = []
        for op in ops:
            if op[0] == "learn":
                _, template, word, (item, person) = op
                pair = TrainingPair(str(template).format(word), parse_term(D.format(item, person)), id=f"p{len(pairs)}")
                pairs.append(pair)
                learn(d, pairs, new=[pair])
            elif op[0] == "forget":
                try:
                    forget(d, str(op[1]))
                except LearnError:
                    pass  # a "word" without any letter or digit is refused
            else:
                learn(d, pairs, reset=True)
            grammar = load(d)
            learned = read_learned(d)
            for s in learned.statements:
                assert s.words not in learned.forgotten
            if (d / LEARNED_FILE).exists():
                read_lexicon(d / LEARNED_FILE)
            for e in grammar.entries:
                type_of(e.semantics, grammar.hierarchy)


def test_a_broken_line_of_the_tentative_file_is_reported_and_skipped(tmp_path: Path) -> None:
    """tentative.jsonl with a line that is no record: read_learned skips it with path:line in
    problems, keeps the good records (which round-trip through their JSON), and learning goes on."""
    from lexicon.learn import TENTATIVE_FILE

    d = _lexdir(tmp_path)
    good = LearnedStatement(parse_lexicon("soda :: coke:it @ -0.5\n").lexemes[0], 1, ("p9",), status="tentative")
    (d / TENTATIVE_FILE).write_text(good.to_json() + "\n{broken\n", encoding="utf-8")
    learned = read_learned(d)
    assert [(str(s), s.pairs, s.status) for s in learned.tentative] == [("soda :: coke:it @ -0.5", ("p9",), "tentative")]
    (problem,) = learned.problems
    assert problem.startswith(f"{d / TENTATIVE_FILE}:2: ") and problem.endswith("line skipped")
    report = learn(d, [TrainingPair("bring java to bob", parse_term("(delivery:<it,<pe,ta>> coffee:it bob:pe)"), id="p1")])
    assert report.problems == learned.problems and [s.words for s in report.tentative] == [("java",)]
    assert {s.words for s in read_learned(d).tentative} == {("soda",), ("java",)} and read_learned(d).problems == ()
