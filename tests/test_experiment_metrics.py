"""Metric definitions of dialog.experiments.metrics on hand-made trial records (expected values worked out by hand)."""

from __future__ import annotations

import doctest
import math

import pytest

from dialog.experiments.metrics import TrialRecord, accurate, f1_score, summarize, success, update_counts, update_turn


def record(**kw):
    base = dict(agent="a", level="observation", kb_size=17, n_items=4, n_recipients=4, trial=0, batch=0,
                goal="<delivery, coffee, nate>", unknown_kind=None, unknown_name=None, decisions=(), added=(),
                report="<delivery, coffee, alice>", report_correct=True, stopped=False, turns=4, qa_cost=5.0, reward=25.0)
    base.update(kw)
    return TrialRecord(**base)


NEEDED = dict(unknown_kind="recipient", unknown_name="nate")


@pytest.mark.parametrize(
    "kw, counts",
    [
        (dict(), (0, 0, 0)),  # nothing missing, nothing asked: a true negative
        (dict(decisions=((3, "item"),)), (0, 1, 0)),  # asked to add though nothing was missing
        (dict(**NEEDED, decisions=((2, "recipient"),), added=(("recipient", "nate"),)), (1, 0, 0)),
        (dict(**NEEDED), (0, 0, 1)),  # missing and never added
        (dict(**NEEDED, decisions=((2, "item"),)), (0, 1, 1)),  # wrong kind only
        (dict(**NEEDED, decisions=((1, "item"), (4, "recipient")), added=(("recipient", "nate"),)), (1, 1, 0)),
        (dict(**NEEDED, decisions=((2, "recipient"),), added=(("recipient", "dennis"),)), (0, 1, 1)),  # wrong name
    ],
)
def test_update_counts_per_trial(kw, counts):
    """TP / FP / FN of one trial follow the README's definition case by case."""
    assert update_counts(record(**kw)) == counts


def test_accuracy_is_about_the_first_decision():
    """Accurate: no request to add when nothing is missing, else the first request is for the missing kind."""
    assert accurate(record())
    assert not accurate(record(decisions=((3, "item"),)))
    assert accurate(record(**NEEDED, decisions=((2, "recipient"), (5, "item"))))
    assert not accurate(record(**NEEDED, decisions=((1, "item"), (4, "recipient"))))
    assert not accurate(record(**NEEDED))


def test_update_turn_is_the_first_decision_turn():
    """The update turn is the turn of the first request to add; None without one."""
    assert update_turn(record()) is None
    assert update_turn(record(**NEEDED, decisions=((2, "item"), (6, "recipient")))) == 2


def test_success_needs_right_report_and_clean_kb():
    """Success: right report, not stopped, and no wrong entity in the KB."""
    assert success(record())
    assert not success(record(report_correct=False))
    assert not success(record(stopped=True, report=None, report_correct=False))
    assert success(record(**NEEDED, added=(("recipient", "nate"),)))
    assert not success(record(added=(("item", "pop"),)))
    # a wrong request to add that the user turned down leaves the KB clean
    assert success(record(decisions=((2, "item"),)))


def test_f1_score_by_hand():
    """precision = 2/3, recall = 2/4, F1 = 2·(2/3)(1/2)/((2/3)+(1/2)) = 4/7; 0/0 gives 0."""
    p, r, f = f1_score(2, 1, 2)
    assert p == pytest.approx(2 / 3) and r == pytest.approx(0.5) and f == pytest.approx(4 / 7)
    assert f1_score(0, 0, 0) == (0.0, 0.0, 0.0)


def test_summarize_sums_counts_over_trials():
    """Four trials: TP 2, FP 1, FN 1 -> precision 2/3, recall 2/3, F1 2/3; means of the rest by hand."""
    rs = [
        record(**NEEDED, decisions=((2, "recipient"),), added=(("recipient", "nate"),), turns=4, qa_cost=6.0, reward=24.0),
        record(**NEEDED, decisions=((3, "recipient"),), added=(("recipient", "nate"),), turns=6, qa_cost=8.0, reward=22.0),
        record(**NEEDED, report_correct=False, turns=8, qa_cost=10.0, reward=-40.0),
        record(decisions=((1, "item"),), turns=2, qa_cost=2.0, reward=28.0),
    ]
    m = summarize(rs)
    assert m["precision"] == pytest.approx(2 / 3)
    assert m["recall"] == pytest.approx(2 / 3)
    assert m["f1"] == pytest.approx(2 / 3)
    assert m["accuracy"] == pytest.approx(0.5)  # the first two
    assert m["success"] == pytest.approx(0.75)  # all but the third
    assert m["qa_cost"] == pytest.approx(6.5)
    assert m["reward"] == pytest.approx(8.5)
    assert m["turns"] == pytest.approx(5.0)
    assert m["update_turn"] == pytest.approx(2.0)  # (2 + 3 + 1) / 3
    assert m["trials"] == 4


def test_summarize_without_updates_has_nan_update_turn():
    """No trial asked to add anything: the update turn is NaN, F1 is 0."""
    m = summarize([record(), record()])
    assert math.isnan(m["update_turn"]) and m["f1"] == 0.0


def test_record_json_round_trip():
    """to_json / from_json give back an equal record."""
    r = record(**NEEDED, decisions=((2, "recipient"),), added=(("recipient", "nate"),))
    assert TrialRecord.from_json(r.to_json()) == r


def test_doctests() -> None:
    """The examples in dialog.experiments.metrics run as written."""
    import dialog.experiments.metrics as metrics

    result = doctest.testmod(metrics)
    assert result.attempted > 0 and result.failed == 0
