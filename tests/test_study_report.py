"""The study report: Table 1, turns and success per condition, and the significance tests.

Every expected number below is worked out by hand in the test's docstring, and every p-value is
also recomputed here independently of scipy: the rank tests by enumerating all sign assignments
(Wilcoxon) or all splits of the pooled values (Mann-Whitney), Fisher's test by the hypergeometric
probabilities, McNemar's by the binomial.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dialog.web.report import CSV_COLUMNS, EXACT_LIMIT, session_success, study_report
from dialog.web.study import PRESETS

WITHIN = PRESETS["paper-robot"]
BETWEEN = PRESETS["paper-mturk"]


# --------------------------------------------------------------------------- independent p-values


def _midranks(values: list[float]) -> list[float]:
    """Rank 1 for the smallest value; tied values share the mean of their ranks."""
    order = sorted(values)
    return [sum(1 for u in order if u < v) + (sum(1 for u in order if u == v) + 1) / 2 for v in values]


def wilcoxon_exact(pairs: list[tuple[float, float]]) -> tuple[float, Fraction]:
    """(W+, two-sided p) of the signed-rank test: drop zero differences, mid-rank |d|, and count all 2^m
    sign assignments whose W+ is at most / at least the observed one; p = 2 min(...) capped at 1."""
    d = [x - y for x, y in pairs if x != y]
    ranks = _midranks([abs(v) for v in d])
    observed = sum(r for r, v in zip(ranks, d) if v > 0)
    low = high = 0
    for signs in itertools.product((False, True), repeat=len(d)):
        w = sum(r for r, positive in zip(ranks, signs) if positive)
        low += w <= observed
        high += w >= observed
    return observed, min(Fraction(1), 2 * Fraction(min(low, high), 2 ** len(d)))


def mann_whitney_exact(xs: list[float], ys: list[float]) -> tuple[float, Fraction]:
    """(U of xs, two-sided p): mid-ranks of the pooled values, all C(n, len(xs)) ways to pick xs's ranks."""
    pooled = xs + ys
    ranks = _midranks(pooled)
    base = len(xs) * (len(xs) + 1) / 2
    observed = sum(ranks[: len(xs)]) - base
    low = high = total = 0
    for chosen in itertools.combinations(range(len(pooled)), len(xs)):
        u = sum(ranks[i] for i in chosen) - base
        low += u <= observed
        high += u >= observed
        total += 1
    return observed, min(Fraction(1), 2 * Fraction(min(low, high), total))


def fisher_exact_p(a: int, b: int, c: int, d: int) -> Fraction:
    """Two-sided Fisher p of [[a, b], [c, d]]: the hypergeometric tables (same margins) at most as likely."""
    row, col, n = a + b, a + c, a + b + c + d

    def prob(k: int) -> Fraction:
        return Fraction(math.comb(col, k) * math.comb(n - col, row - k), math.comb(n, row))

    observed = prob(a)
    return sum((prob(k) for k in range(max(0, row - (n - col)), min(row, col) + 1) if prob(k) <= observed), Fraction(0))


def mcnemar_exact_p(only_a: int, only_b: int) -> Fraction:
    """Two-sided exact binomial p of only_a among the discordant pairs at 1/2."""
    n = only_a + only_b
    k = min(only_a, only_b)
    return min(Fraction(1), 2 * Fraction(sum(math.comb(n, i) for i in range(k + 1)), 2**n))


# --------------------------------------------------------------------------- hand-made data sets


def _session(sid: str, agent: str, participant: str | None, trial: int | None, *, turns: int, confirmed: bool = True,
             item: str | None = "coffee", recipient: str = "alice", done: bool = True) -> dict[str, Any]:
    request = {"task": "delivery", "item": item, "recipient": recipient} if confirmed else None
    return {"id": sid, "participant": participant, "trial": trial, "agent": agent, "created": sid, "finished": sid,
            "done": done, "confirmed": confirmed, "request": request, "learned": [], "turns": turns}


def _survey(sid: str, q: tuple[int, int, int, int], item: str | None = None, recipient: str | None = None) -> dict[str, Any]:
    return {"session": sid, "at": sid, "q1": q[0], "q2": q[1], "q3": q[2], "q4": q[3],
            "intended_item": item, "intended_recipient": recipient}


#: Within-subject: (participant, dual-track answers, static answers, dual turns, static turns,
#: dual success, static success). Success is made by hand below: static fails P2, P3, P5 (unconfirmed),
#: dual fails P4 (the survey says the person meant a latte, the robot confirmed coffee).
WITHIN_ROWS = [
    ("p1", (4, 3, 1, 3), (4, 2, 2, 2), 4, 8),
    ("p2", (3, 2, 1, 2), (3, 2, 3, 1), 6, 6),
    ("p3", (4, 3, 0, 3), (3, 1, 2, 2), 3, 9),
    ("p4", (3, 2, 2, 2), (4, 2, 2, 2), 5, 5),
    ("p5", (4, 3, 1, 3), (3, 2, 3, 1), 4, 10),
    ("p6", (3, 2, 2, 2), (3, 2, 1, 2), 7, 7),
]


def within_rows() -> dict[str, list[dict[str, Any]]]:
    sessions, surveys, participants = [], [], []
    for k, (p, qd, qs, td, ts) in enumerate(WITHIN_ROWS):
        order = ["dual-track", "static"] if k % 2 == 0 else ["static", "dual-track"]
        participants.append({"id": p, "created": p, "conditions": order})
        d, s = f"{p}-d", f"{p}-s"
        sessions.append(_session(d, "dual-track", p, order.index("dual-track") + 1, turns=td,
                                 recipient="nate" if p == "p4" else "alice"))
        sessions.append(_session(s, "static", p, order.index("static") + 1, turns=ts, confirmed=p not in ("p2", "p3", "p5")))
        surveys.append(_survey(d, qd, item="latte" if p == "p4" else "coffee"))
        surveys.append(_survey(s, qs))
    # an experimenter trying the page: no participant, so a study report leaves it out
    sessions.append(_session("try", "dual-track", None, None, turns=2))
    surveys.append(_survey("try", (0, 0, 4, 0)))
    return {"sessions": sessions, "surveys": surveys, "participants": participants}


def between_rows() -> dict[str, list[dict[str, Any]]]:
    """Dual track: Q1 4 4 3 4 3, turns 4 5 3 6 4, all 5 succeed; fixed-8: Q1 2 3 1 2 2, turns 9 8 10 7 9,
    2 of 5 succeed (the others unconfirmed). Other questions all 2."""
    sessions, surveys, participants = [], [], []
    dual = [(4, 4), (4, 5), (3, 3), (4, 6), (3, 4)]
    fixed = [(2, 9), (3, 8), (1, 10), (2, 7), (2, 9)]
    for agent, rows in (("dual-track", dual), ("fixed-8", fixed)):
        for k, (q1, turns) in enumerate(rows):
            p = f"{agent}-{k}"
            participants.append({"id": p, "created": p, "conditions": [agent]})
            sessions.append(_session(p, agent, p, 1, turns=turns, confirmed=agent == "dual-track" or k < 2))
            surveys.append(_survey(p, (q1, 2, 2, 2)))
    return {"sessions": sessions, "surveys": surveys, "participants": participants}


# --------------------------------------------------------------------------- Table 1, turns, success


def test_table1_means_per_condition_and_question() -> None:
    """Table 1 on the within data set, by hand. Dual track: Q1 (4+3+4+3+4+3)/6 = 3.5, Q2 15/6 = 2.5,
    Q3 (1+1+0+2+1+2)/6 = 7/6, Q4 15/6 = 2.5; static: Q1 20/6, Q2 11/6, Q3 13/6, Q4 10/6; n = 6 each
    (the experimenter's session without a participant is left out)."""
    report = study_report(within_rows(), WITHIN)
    expected = {"dual-track": (21 / 6, 15 / 6, 7 / 6, 15 / 6), "static": (20 / 6, 11 / 6, 13 / 6, 10 / 6)}
    for condition, means in expected.items():
        summary = report.summary(condition)
        assert [r.n for r in summary.ratings] == [6, 6, 6, 6]
        assert [r.mean for r in summary.ratings] == pytest.approx(list(means))
    assert report.summary("static").ratings[2].counts == (0, 1, 3, 2, 0)  # Q3 static: 2 2 3 2 3 1
    assert (report.dialogs, report.surveys, report.participants, report.left_out) == (12, 12, 6, 1)
    assert report.labels == ("Dual track", "Static KB")


def test_turns_and_success_per_condition() -> None:
    """Turns: dual 4 6 3 5 4 7 (mean 29/6, median (4+5)/2 = 4.5), static 8 6 9 5 10 7 (mean 45/6, median 7.5).
    Success: dual 5 of 6 (p4 meant a latte, got coffee), static 3 of 6 (p2, p3, p5 unconfirmed)."""
    report = study_report(within_rows(), WITHIN)
    dual, static = report.summary("dual-track"), report.summary("static")
    assert (dual.turns_mean, dual.turns_median) == (pytest.approx(29 / 6), 4.5)
    assert (static.turns_mean, static.turns_median) == (pytest.approx(45 / 6), 7.5)
    assert (dual.successes, dual.dialogs, dual.success_rate) == (5, 6, pytest.approx(5 / 6))
    assert (static.successes, static.dialogs, static.success_rate) == (3, 6, pytest.approx(0.5))


SUCCESS_CASES = [
    # (session fields, survey or None, success?, why)
    ({"confirmed": True, "request": {"item": "coffee", "recipient": "nate"}}, None, True, "confirmed, no survey"),
    ({"confirmed": False, "request": {"item": "coffee", "recipient": "nate"}}, None, False, "not confirmed"),
    ({"confirmed": True, "request": None}, None, False, "confirmed but no request"),
    ({"confirmed": 1, "request": '{"task": "delivery", "item": "latte", "recipient": "nate"}'},
     {"intended_item": "latte", "intended_recipient": "nate"}, True, "request stored as JSON text, both match"),
    ({"confirmed": True, "request": {"item": "coffee", "recipient": "nate"}},
     {"intended_item": "latte", "intended_recipient": "nate"}, False, "item differs from the intended one"),
    ({"confirmed": True, "request": {"item": "coffee", "recipient": "bob"}},
     {"intended_item": "coffee", "intended_recipient": "nate"}, False, "recipient differs"),
    ({"confirmed": True, "request": {"item": "coffee", "recipient": "bob"}},
     {"intended_item": None, "intended_recipient": ""}, True, "the survey names nothing: not checked"),
    ({"confirmed": True, "request": {"item": None, "recipient": "bob"}},
     {"intended_item": None, "intended_recipient": "bob"}, True, "only the recipient named"),
]


@pytest.mark.parametrize(("session", "survey", "expected", "why"), SUCCESS_CASES, ids=[c[3] for c in SUCCESS_CASES])
def test_success_rule(session: dict[str, Any], survey: dict[str, Any] | None, expected: bool, why: str) -> None:
    """A dialog succeeds when its request was confirmed and matches what the survey says was meant."""
    assert session_success(session, survey) is expected


# --------------------------------------------------------------------------- the tests


def test_wilcoxon_q3_exact_by_hand() -> None:
    """Q3, dual minus static: -1 -2 -2 0 -2 +1. The zero is dropped (m = 5); |d| 1 1 2 2 2 get mid-ranks
    1.5 1.5 4 4 4, so W+ = 1.5 (the +1). Of the 32 sign assignments, W+ <= 1.5 for {} and each single
    1.5: 3; p = 2 * 3/32 = 0.1875, not significant at 0.1."""
    report = study_report(within_rows(), WITHIN)
    t = report.test("q3")
    pairs = [(float(qd[2]), float(qs[2])) for _, qd, qs, _, _ in WITHIN_ROWS]
    w, p = wilcoxon_exact(pairs)
    assert (w, p) == (1.5, Fraction(3, 16))
    assert (t.test, t.method, t.n, t.statistic) == ("Wilcoxon signed-rank", "exact", 6, 1.5)
    assert t.p_value == pytest.approx(float(p))
    assert not t.significant and "1 equal pair dropped" in t.note


def test_wilcoxon_q4_says_when_p_cannot_reach_the_level() -> None:
    """Q4: +1 +1 +1 0 +2 0: m = 4, all positive, W+ = 2+2+2+4 = 10, the largest of 16: p = 2/16 = 0.125,
    the smallest p four pairs allow, which the note says."""
    t = study_report(within_rows(), WITHIN).test("q4")
    assert wilcoxon_exact([(float(qd[3]), float(qs[3])) for _, qd, qs, _, _ in WITHIN_ROWS]) == (10, Fraction(1, 8))
    assert t.p_value == pytest.approx(0.125) and t.statistic == 10
    assert "4 untied pairs: p cannot fall below 0.125" in t.note


def test_wilcoxon_turns_and_every_question_match_the_enumeration() -> None:
    """Turns: -4 0 -6 0 -6 0 -> m = 3, ranks 1 2.5 2.5, W+ = 0: p = 2 * 1/8 = 0.25; and each question's
    p-value equals the enumeration's."""
    report = study_report(within_rows(), WITHIN)
    turns = [(float(td), float(ts)) for _, _, _, td, ts in WITHIN_ROWS]
    assert wilcoxon_exact(turns) == (0, Fraction(1, 4))
    assert report.test("turns").p_value == pytest.approx(0.25)
    for q in range(4):
        pairs = [(float(qd[q]), float(qs[q])) for _, qd, qs, _, _ in WITHIN_ROWS]
        assert report.test(f"q{q + 1}").p_value == pytest.approx(float(wilcoxon_exact(pairs)[1]))


def test_mcnemar_on_the_participants_success_pairs() -> None:
    """Pairs (dual, static): p1 (T, T), p2 (T, F), p3 (T, F), p4 (F, T), p5 (T, F), p6 (T, T): only dual 3,
    only static 1; two-sided binomial P(X <= 1 of 4) * 2 = 2 * 5/16 = 0.625."""
    t = study_report(within_rows(), WITHIN).test("success")
    assert mcnemar_exact_p(3, 1) == Fraction(5, 8)
    assert (t.test, t.n, t.statistic) == ("McNemar", 6, 3.0)
    assert t.p_value == pytest.approx(0.625)


def test_mann_whitney_between_subjects_by_hand() -> None:
    """Q1 dual 4 4 3 4 3 vs fixed 2 3 1 2 2. Pooled mid-ranks: 1 -> 1, 2s -> 3, 3s -> 6, 4s -> 9; dual's rank
    sum 9+9+9+6+6 = 39, U = 39 - 15 = 24 (of 25). Only the 3 ways to pick two of the three 3s with the
    three 4s reach 39, of C(10, 5) = 252 splits: p = 2 * 3/252 = 1/42 ~ 0.024, significant at 0.1."""
    report = study_report(between_rows(), BETWEEN)
    assert report.design == "between"
    t = report.test("q1")
    assert mann_whitney_exact([4, 4, 3, 4, 3], [2, 3, 1, 2, 2]) == (24, Fraction(1, 42))
    assert (t.test, t.method, t.n, t.statistic) == ("Mann-Whitney U", "exact", 10, 24)
    assert t.p_value == pytest.approx(1 / 42) and t.significant
    assert report.summary("dual-track").ratings[0].mean == pytest.approx(3.6)
    assert report.summary("fixed-8").ratings[0].mean == pytest.approx(2.0)


def test_mann_whitney_turns_and_all_equal_answers() -> None:
    """Turns dual 4 5 3 6 4 all below fixed 9 8 10 7 9: U = 0, one split of 252 as extreme: p = 2/252.
    Q2-Q4 are all 2 in both groups: no p-value, with the reason."""
    report = study_report(between_rows(), BETWEEN)
    assert mann_whitney_exact([4, 5, 3, 6, 4], [9, 8, 10, 7, 9]) == (0, Fraction(2, 252))
    assert report.test("turns").p_value == pytest.approx(2 / 252) and report.test("turns").statistic == 0
    t = report.test("q2")
    assert t.p_value is None and "all 10 values are equal" in t.note and not t.significant


def test_fisher_exact_between_subjects_success() -> None:
    """Success dual 5/5, fixed 2/5: [[5, 0], [2, 3]]. With 7 successes among 10 and 5 dialogs per agent,
    P(k dual successes) = C(7,k) C(3,5-k) / 252: k = 5: 21, 4: 105, 3: 105, 2: 21 (/252). The observed
    21/252 and the equally likely k = 2: p = 42/252 = 1/6."""
    t = study_report(between_rows(), BETWEEN).test("success")
    assert fisher_exact_p(5, 0, 2, 3) == Fraction(1, 6)
    assert t.test == "Fisher exact" and t.p_value == pytest.approx(1 / 6)


def test_large_samples_use_the_normal_approximation() -> None:
    """With 10 + 10 answers the C(20, 10) = 184756 splits exceed the exact limit: U's normal approximation
    with tie correction and continuity: mu = 50, sigma^2 = 100/12 * (21 - sum(t^3 - t)/(20*19)), z = (|U - mu|
    - 0.5)/sigma, p = erfc(z / sqrt 2)."""
    xs = [4, 4, 3, 4, 3, 4, 2, 3, 4, 4]
    ys = [2, 3, 1, 2, 2, 3, 1, 2, 4, 2]
    rows: dict[str, list[dict[str, Any]]] = {"sessions": [], "surveys": [], "participants": []}
    for agent, values in (("dual-track", xs), ("fixed-8", ys)):
        for k, v in enumerate(values):
            sid = f"{agent}{k}"
            rows["participants"].append({"id": sid, "conditions": [agent]})
            rows["sessions"].append(_session(sid, agent, sid, 1, turns=5))
            rows["surveys"].append(_survey(sid, (v, 2, 2, 2)))
    t = study_report(rows, BETWEEN).test("q1")
    assert math.comb(20, 10) > EXACT_LIMIT and t.method == "normal approximation"
    ranks = _midranks([float(v) for v in xs + ys])
    u = sum(ranks[:10]) - 55
    ties = [sum(1 for v in xs + ys if v == value) for value in set(xs + ys)]
    sigma = math.sqrt(100 / 12 * (21 - sum(c**3 - c for c in ties) / (20 * 19)))
    z = (abs(u - 50) - 0.5) / sigma
    assert t.statistic == u
    assert t.p_value == pytest.approx(math.erfc(z / math.sqrt(2)), rel=1e-9)


def test_too_few_pairs_give_no_p_value() -> None:
    """One participant who rated only the dual track: no pair, so every within test has p None and says why."""
    rows = {"participants": [{"id": "p", "conditions": ["dual-track", "static"]}],
            "sessions": [_session("s", "dual-track", "p", 1, turns=3)], "surveys": [_survey("s", (4, 4, 0, 4))]}
    report = study_report(rows, WITHIN)
    for t in report.tests:
        assert t.p_value is None and t.note and not t.significant
    assert report.summary("dual-track").ratings[0].mean == 4.0 and report.summary("static").ratings[0].n == 0


def test_without_a_config_every_session_counts_and_the_design_is_inferred() -> None:
    """Plain serve mode: no study config, so the experimenter's session counts too (7 dual-track dialogs)
    and the design is within-subject because participants met both agents."""
    report = study_report(within_rows())
    assert report.preset is None and report.design == "within"
    assert report.conditions == ("dual-track", "static")
    assert (report.summary("dual-track").dialogs, report.left_out) == (7, 0)


# --------------------------------------------------------------------------- an empty store and the files


def test_empty_store_reports_zeros_and_says_so(tmp_path: Path) -> None:
    """No sessions: zero dialogs, means None, p-values None, "no ... surveys yet"; JSON, CSV, PNG still made."""
    from dialog.web.store import StudyStore

    with StudyStore(tmp_path / "s.sqlite3") as store:
        report = study_report(store, WITHIN)
    assert (report.dialogs, report.surveys, report.participants) == (0, 0, 0)
    assert "no surveys yet" in report.note
    assert all(r.mean is None and r.n == 0 for s in report.summaries for r in s.ratings)
    assert all(s.success_rate is None and s.turns_mean is None for s in report.summaries)
    assert all(t.p_value is None for t in report.tests)
    data = json.loads(json.dumps(report.to_json()))
    assert data["table"]["dual-track"]["q1"] == {"n": 0, "mean": None, "median": None, "counts": [0, 0, 0, 0, 0]}
    assert "no surveys yet" in report.table()
    png = report.likert_png(tmp_path / "empty.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 2000


def test_csv_has_one_row_per_condition_and_measure(tmp_path: Path) -> None:
    """2 conditions x 6 measures = 12 rows with the documented columns; the static rows carry the tests."""
    report = study_report(within_rows(), WITHIN)
    path = report.to_csv(tmp_path / "out" / "report.csv")
    with path.open(encoding="utf-8", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert tuple(rows[0]) == CSV_COLUMNS and len(rows) == 12
    q3 = next(r for r in rows if r["condition"] == "static" and r["measure"] == "q3")
    assert (q3["n"], q3["mean"], q3["compared_with"], q3["test"]) == ("6", f"{13 / 6:.4f}", "dual-track", "Wilcoxon signed-rank")
    assert float(q3["p_value"]) == pytest.approx(0.1875) and q3["significant"] == "false"
    first = next(r for r in rows if r["condition"] == "dual-track" and r["measure"] == "success")
    assert first["test"] == "" and first["mean"] == f"{5 / 6:.4f}"


def test_likert_png_with_answers(tmp_path: Path) -> None:
    """A chart of 4 questions x 2 conditions is a PNG bigger than the empty one."""
    report = study_report(within_rows(), WITHIN)
    path = report.likert_png(tmp_path / "likert.png")
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_table_text_shows_table1_and_the_tests() -> None:
    """The human table lists both conditions' Q1-Q4 means, turns, success and each test's p-value."""
    text = study_report(within_rows(), WITHIN).table()
    assert "Dual track (n=6)" in text and "3.50" in text and "1.17" in text
    assert "Wilcoxon signed-rank" in text and "p = 0.188" in text and "McNemar" in text and "p = 0.625" in text


def test_report_from_the_store_matches_the_rows(tmp_path: Path) -> None:
    """The same data put through StudyStore gives the same Table 1 and tests as the plain rows."""
    from dialog.web.store import StudyStore

    rows = within_rows()
    with StudyStore(tmp_path / "s.sqlite3") as store:
        for p in rows["participants"]:
            store.add_participant(p["id"], p["conditions"])
        for s in rows["sessions"]:
            store.add_session(s["id"], s["agent"], s["participant"], s["trial"])
            store.finish_session(s["id"], done=s["done"], confirmed=s["confirmed"], request=s["request"],
                                 learned=s["learned"], turns=s["turns"])
        for v in rows["surveys"]:
            store.add_survey(v["session"], v["q1"], v["q2"], v["q3"], v["q4"], v["intended_item"], v["intended_recipient"])
        from_store = study_report(store, WITHIN)
    plain = study_report(rows, WITHIN)
    assert from_store.summaries == plain.summaries and from_store.tests == plain.tests


@pytest.mark.parametrize(("design", "xs", "ys", "fragment"), [
    ("within", [3.0], [1.0], "only 1 pair so far; the test needs at least 2"),
    ("between", [3.0], [1.0, 2.0], "only 1 value for dual-track so far"),
    ("between", [3.0, 4.0], [1.0], "only 1 value for other so far"),
])
def test_a_single_pair_or_value_is_too_few(design: str, xs: list[float], ys: list[float], fragment: str) -> None:
    """One pair, or one value in a group, gives no p-value and says why (scipy's permutation test would refuse)."""
    from dialog.web.report import _mann_whitney, _wilcoxon

    t = (_wilcoxon("q1", "dual-track", "other", list(zip(xs, ys))) if design == "within"
         else _mann_whitney("q1", "dual-track", "other", xs, ys))
    assert t.p_value is None and fragment in t.note and not t.significant


_answers = st.tuples(*[st.integers(0, 4)] * 4)
_dialog = st.tuples(st.sampled_from(["dual-track", "static", "fixed-8"]), st.booleans(), st.booleans(),
                    st.integers(0, 30), st.one_of(st.none(), _answers))


@settings(max_examples=60, deadline=None)
@given(people=st.lists(st.lists(_dialog, min_size=0, max_size=3), max_size=6), design=st.sampled_from(["within", "between"]))
def test_any_small_data_set_gives_a_report(people: list[list[tuple[str, bool, bool, int, Any]]], design: str) -> None:
    """Whatever was stored (any agents, unfinished dialogs, missing surveys), the report is made: answer
    counts add up to n, means lie in 0..4, p-values are None or in [0, 1], and it renders as text and JSON."""
    rows: dict[str, list[dict[str, Any]]] = {"participants": [], "sessions": [], "surveys": []}
    for k, dialogs in enumerate(people):
        p = f"p{k}"
        rows["participants"].append({"id": p, "conditions": [d[0] for d in dialogs]})
        for j, (agent, done, confirmed, turns, answers) in enumerate(dialogs):
            sid = f"{p}-{j}"
            rows["sessions"].append(_session(sid, agent, p, j + 1, turns=turns, confirmed=confirmed, done=done))
            if answers is not None:
                rows["surveys"].append(_survey(sid, answers))
    config = WITHIN if design == "within" else BETWEEN
    report = study_report(rows, config)
    for s in report.summaries:
        for r in s.ratings:
            assert sum(r.counts) == r.n and (r.mean is None) == (r.n == 0)
            assert r.mean is None or 0 <= r.mean <= 4
    for t in report.tests:
        assert t.p_value is None or 0.0 <= t.p_value <= 1.0
        assert t.p_value is not None or t.note
    json.dumps(report.to_json())
    assert "Table 1" in report.table()
