"""Weight learning, evidence, pruning, forgetting and the learned.ccg file, on a hand-built lexicon directory."""

from __future__ import annotations

from pathlib import Path

from ccgparse.logic import parse_term
from lexicon.format import parse_lexicon
from lexicon.grammar import load
from lexicon.learn import (
    LEARNED_FILE,
    LearnedStatement,
    LearningContext,
    LearnParams,
    confirm,
    forget,
    learn,
    read_learned,
    refuse,
    train,
)
from lexicon.pairs import PairStore, TrainingPair

TYPES = "th < e\npe < th\nsp < pe\nob < th\nit < ob\nta < e\n"
LEXICON = """\
# a small lexicon
template item_n(it) :- N : (lambda $0:it $0)
template item_np(it) :- NP : (lambda $0:it $0) @ -0.1
template person_np(pe) :- NP : (lambda $0:pe $0)
coffee :: coffee:it
coke :: coke:it
alice :: alice:pe
bob :: bob:pe
bring :- (S/PP)/NP : (lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1))) @ 0.2
the :- NP/N : (lambda $0:th $0)
a :- NP/N : (lambda $0:th $0)
to :- PP/NP : (lambda $0:th $0)
for :- PP/NP : (lambda $0:pe $0)
"""


def _d(item: str, person: str) -> str:
    return f"(delivery:<it,<pe,ta>> {item}:it {person}:pe)"


def _lexdir(tmp_path: Path) -> Path:
    d = tmp_path / "lexicon"
    d.mkdir(parents=True)
    (d / "types.txt").write_text(TYPES, encoding="utf-8")
    (d / "mini.ccg").write_text(LEXICON, encoding="utf-8")
    return d


def _pair(utterance: str, meaning: str, i: int) -> TrainingPair:
    return TrainingPair(utterance, parse_term(meaning), id=f"p{i}")


def _words(d: Path) -> dict[str, str]:
    return {" ".join(s.words): str(s.statement.constants[0]) if hasattr(s.statement, "constants") else str(s.statement) for s in read_learned(d).statements}


def test_one_mistaken_dialog_never_reaches_the_parser(tmp_path: Path) -> None:
    """java confirmed as coke once, then as coffee three times: the coke reading stays tentative with
    its one pair (p0) and is never parsed; and since the phrase was shown with two meanings, coffee is
    not trusted either (three pairs, still tentative) until a person says which one it is."""
    d = _lexdir(tmp_path)
    pairs = [_pair("bring java to bob", _d("coke", "bob"), 0)]
    learn(d, pairs, new=pairs[-1:])
    assert _words(d) == {}
    assert [(str(s), s.pairs, s.status) for s in read_learned(d).tentative] == [("java :: coke:it @ -0.5", ("p0",), "tentative")]
    for i, person in enumerate(["alice", "bob", "alice"], start=1):
        pairs.append(_pair(f"bring java to {person}", _d("coffee", person), i))
        learn(d, pairs, new=pairs[-1:])
    assert read_learned(d).statements == () and _words(d) == {}
    waiting = {str(s): (s.pairs, s.status) for s in read_learned(d).tentative}
    assert waiting == {"java :: coke:it @ -0.5": (("p0",), "tentative"),
                       "java :: coffee:it @ -0.5": (("p1", "p2", "p3"), "tentative")}
    coffee = next(s for s in read_learned(d).tentative if "coffee" in str(s))
    confirm(d, coffee)
    (only,) = read_learned(d).statements
    assert str(only.statement.constants[0]) == "coffee:it" and only.confirmed  # type: ignore[union-attr]


def test_two_dialogs_keep_a_word_and_one_leaves_it_tentative(tmp_path: Path) -> None:
    """Two pairs align 'java', one aligns 'soda': java is kept with evidence 2 (and parses both of its
    pairs), soda stays tentative with evidence 1 (its pair does not parse yet)."""
    d = _lexdir(tmp_path)
    pairs = [
        _pair("bring java to bob", _d("coffee", "bob"), 0),
        _pair("bring a soda to alice", _d("coke", "alice"), 1),
        _pair("bring java to alice", _d("coffee", "alice"), 2),
    ]
    report = learn(d, pairs)
    assert {" ".join(s.words): s.evidence for s in report.learned} == {"java": 2}
    assert {" ".join(s.words): (s.evidence, s.pairs) for s in report.tentative} == {"soda": (1, ("p1",))}
    assert (report.parsed_before, report.parsed_after) == (0, 2)


def test_a_statement_that_never_helps_is_pruned(tmp_path: Path) -> None:
    """A learned word that no stored pair uses does not survive training."""
    d = _lexdir(tmp_path)
    ctx = LearningContext.from_directory(d)
    useless = LearnedStatement(parse_lexicon("soda :: coke:it @ -0.5\n").lexemes[0], 4)
    kept, right = train([_pair("bring coffee to bob", _d("coffee", "bob"), 0)], ctx, [useless])
    assert kept == () and right == 1


def test_learned_weights_stay_in_their_range(tmp_path: Path) -> None:
    """However many pairs push, a learned weight stays within [min_weight, max_weight]."""
    d = _lexdir(tmp_path)
    params = LearnParams(epochs=10, learning_rate=1.0, max_weight=0.3, min_weight=-1.0)
    pairs = [_pair("bring java to bob", _d("coffee", "bob"), i) for i in range(6)]
    report = learn(d, pairs, params=params)
    assert report.learned and all(-1.0 <= s.weight <= 0.3 for s in report.learned)


def test_the_base_lexicon_is_never_changed(tmp_path: Path) -> None:
    """Learning writes learned.ccg only; the other lexicon file stays byte for byte."""
    d = _lexdir(tmp_path)
    learn(d, [_pair("bring java to bob", _d("coffee", "bob"), 0)])
    assert (d / "mini.ccg").read_text(encoding="utf-8") == LEXICON
    assert (d / LEARNED_FILE).is_file()


def test_learned_statements_are_marked_in_the_file_and_load_with_the_lexicon(tmp_path: Path) -> None:
    """Each kept line ends in '# learned evidence=N pairs=...', and the directory's grammar parses the new word."""
    d = _lexdir(tmp_path)
    learn(d, [_pair("bring java to bob", _d("coffee", "bob"), 0), _pair("bring java to alice", _d("coffee", "alice"), 1)])
    lines = [x for x in (d / LEARNED_FILE).read_text(encoding="utf-8").splitlines() if x and not x.startswith("#")]
    assert lines and all("# learned evidence=2 pairs=p0,p1" in x for x in lines)
    best = load(d).parse("bring java to alice").best
    assert best is not None and str(best.semantics) == _d("coffee", "alice")


def test_forget_removes_the_word_and_it_is_not_learned_again(tmp_path: Path) -> None:
    """After 'forget java', re-learning from the same pairs leaves java out but keeps soda."""
    d = _lexdir(tmp_path)
    pairs = [_pair(f"bring {w} to {who}", _d(item, who), i) for i, (w, item, who) in enumerate(
        [("java", "coffee", "bob"), ("a soda", "coke", "bob"), ("java", "coffee", "alice"), ("a soda", "coke", "alice")])]
    learn(d, pairs)
    assert sorted(" ".join(s.words) for s in read_learned(d).statements) == ["java", "soda"]
    removed = forget(d, "Java")
    assert [" ".join(s.words) for s in removed] == ["java"]
    learn(d, pairs, reset=True)
    assert sorted(" ".join(s.words) for s in read_learned(d).statements) == ["soda"]
    assert read_learned(d).forgotten == (("java",),)


def test_relearning_from_all_pairs_gives_what_learning_one_by_one_gave(tmp_path: Path) -> None:
    """`lexicon learn` (reset, all pairs) ends with the same learned statements as the agent's one-pair steps."""
    d1, d2 = _lexdir(tmp_path / "a"), _lexdir(tmp_path / "b")
    pairs = [
        _pair("bring java to bob", _d("coffee", "bob"), 0),
        _pair("bring a soda to the big boss", _d("coke", "alice"), 1),
        _pair("bring java to the big boss", _d("coffee", "alice"), 2),
    ]
    for i in range(len(pairs)):
        learn(d1, pairs[: i + 1], new=pairs[i : i + 1])
    learn(d2, pairs, reset=True)
    assert {s.key for s in read_learned(d1).statements} == {s.key for s in read_learned(d2).statements}
    assert {(s.key, s.pairs) for s in read_learned(d1).tentative} == {(s.key, s.pairs) for s in read_learned(d2).tentative}
    assert read_learned(d1).statements  # java: two dialogs


def test_lines_without_the_learned_mark_are_kept(tmp_path: Path) -> None:
    """A statement someone else put into learned.ccg survives a learning step unchanged."""
    d = _lexdir(tmp_path)
    (d / LEARNED_FILE).write_text("nate :: nate:pe\n", encoding="utf-8")
    learn(d, [_pair("bring java to bob", _d("coffee", "bob"), 0), _pair("bring java to alice", _d("coffee", "alice"), 1)])
    text = (d / LEARNED_FILE).read_text(encoding="utf-8")
    assert "\nnate :: nate:pe\n" in text and "java :: coffee:it" in text


def test_pairs_from_the_store_feed_learning(tmp_path: Path) -> None:
    """Pairs appended to a workspace store and loaded back teach the same words as in-memory pairs: the
    same line stored twice (two dialogs, no transcripts) is two pairs, so java is kept."""
    d = _lexdir(tmp_path)
    store = PairStore(tmp_path)
    store.append("bring java to bob", _d("coffee", "bob"))
    store.append("bring java to bob", _d("coffee", "bob"))
    report = learn(d, store.load().pairs)
    assert [" ".join(s.words) for s in report.learned] == ["java"]


def test_forget_takes_back_a_tentative_statement_too(tmp_path: Path) -> None:
    """A phrase only one dialog aligned (tentative) is removed by 'forget' and not proposed again."""
    d = _lexdir(tmp_path)
    pairs = [_pair("bring java to bob", _d("coffee", "bob"), 0)]
    learn(d, pairs)
    assert [str(s) for s in forget(d, "java")] == ["java :: coffee:it @ -0.5"]
    pairs.append(_pair("bring java to alice", _d("coffee", "alice"), 1))
    report = learn(d, pairs, new=pairs[-1:])
    assert report.tentative == () and report.learned == () and read_learned(d).tentative == ()


def test_a_confirmed_statement_is_kept_at_once_and_a_refused_one_never_again(tmp_path: Path) -> None:
    """confirm() keeps a one-dialog statement as confirmed by a person (marked in learned.ccg);
    refuse() drops one and the same line does not propose it again."""
    d = _lexdir(tmp_path)
    pairs = [_pair("bring java to bob", _d("coffee", "bob"), 0), _pair("bring a soda to bob", _d("coke", "bob"), 1)]
    learn(d, pairs)
    java, soda = sorted(read_learned(d).tentative, key=lambda s: s.words)
    (kept,) = confirm(d, java)
    assert kept.confirmed and kept.status == "kept" and kept.pairs == ("p0",)
    assert "java :: coffee:it @ -0.5  # learned evidence=1 pairs=p0 confirmed" in (d / LEARNED_FILE).read_text(encoding="utf-8")
    assert [s.words for s in refuse(d, soda)] == [("soda",)]
    pairs.append(_pair("bring a soda to alice", _d("coke", "alice"), 2))
    report = learn(d, pairs, new=pairs[-1:])
    after = read_learned(d)
    assert report.tentative == () and [s.words for s in after.refused] == [("soda",)]
    assert [(s.words, s.confirmed) for s in after.statements] == [(("java",), True)]
