"""Paired statistics of experiment results, against values computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dialog.experiments.metrics import TrialRecord
from dialog.experiments.stats import bootstrap_f1_difference, compare_agents, mcnemar, mean_interval


def test_mcnemar_exact_p_by_hand() -> None:
    """10 pairs only A won, 2 only B: p = 2 * P(X <= 2 | n = 12, 1/2) = 2 * (1 + 12 + 66) / 4096."""
    a = [True] * 10 + [False] * 2 + [True] * 30 + [False] * 7
    b = [False] * 10 + [True] * 2 + [True] * 30 + [False] * 7
    t = mcnemar(a, b)
    assert (t.only_a, t.only_b) == (10, 2)
    assert t.p_value == pytest.approx(2 * (1 + 12 + 66) / 4096)


def test_mcnemar_symmetric_and_no_discordance() -> None:
    """Swapping the agents swaps the counts, not p; concordant pairs alone give p = 1."""
    a, b = [True, False, True, True], [False, True, False, True]
    assert mcnemar(a, b).p_value == mcnemar(b, a).p_value
    assert (mcnemar(b, a).only_a, mcnemar(b, a).only_b) == (1, 2)
    assert mcnemar([True, False], [True, False]).p_value == 1.0
    with pytest.raises(ValueError):
        mcnemar([True], [True, False])


def test_t_interval_by_hand() -> None:
    """[1, 2, 3]: mean 2, s = 1, t(0.975, 2) = 4.302653 -> half width 4.302653 / sqrt(3)."""
    mean, half = mean_interval([1.0, 2.0, 3.0])
    assert mean == 2.0
    assert half == pytest.approx(4.302653 / math.sqrt(3), rel=1e-6)
    assert math.isnan(mean_interval([5.0])[1]) and mean_interval([5.0])[0] == 5.0


def test_bootstrap_of_equal_and_opposite_agents() -> None:
    """The same counts differ by exactly 0; a perfect agent against one that misses every update
    differs by exactly 1 in every resample."""
    counts = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 0, 0]] * 5)
    same = bootstrap_f1_difference(counts, counts, resamples=200)
    assert (same.difference, same.low, same.high, same.significant) == (0.0, 0.0, 0.0, False)
    perfect = np.array([[1, 0, 0]] * 20)
    missing = np.array([[0, 0, 1]] * 20)
    d = bootstrap_f1_difference(perfect, missing, resamples=200)
    assert (d.difference, d.low, d.high, d.significant) == (1.0, 1.0, 1.0, True)


def test_bootstrap_is_seeded_and_brackets_the_difference() -> None:
    """Same seed, same interval; the interval holds the full-sample difference."""
    rng = np.random.default_rng(3)
    a = rng.integers(0, 2, size=(200, 3))
    b = rng.integers(0, 2, size=(200, 3))
    one = bootstrap_f1_difference(a, b, seed=4)
    assert one == bootstrap_f1_difference(a, b, seed=4)
    assert one.low <= one.difference <= one.high
    assert one != bootstrap_f1_difference(a, b, seed=5)


def _record(agent: str, trial: int, ok: bool, needed: bool) -> TrialRecord:
    return TrialRecord(
        agent=agent, level="observation", kb_size=5, n_items=2, n_recipients=2, trial=trial, batch=0,
        goal="<delivery, coke, bob>", unknown_kind="item" if needed else None, unknown_name="pop" if needed else None,
        decisions=((2, "item"),) if ok and needed else (), added=(("item", "pop"),) if ok and needed else (),
        report="<delivery, coke, bob>" if ok else None, report_correct=ok, stopped=not ok, turns=3, qa_cost=3.0,
        reward=0.0,
    )


def test_compare_agents_pairs_by_trial() -> None:
    """A wins 6 trials B loses, B none: McNemar p = 2 / 2**6; A's F1 is 1, B's 0 on the needed trials."""
    records = [_record("a", t, True, True) for t in range(6)] + [_record("b", t, False, True) for t in range(6)]
    records += [_record("a", t, True, False) for t in range(6, 10)] + [_record("b", t, True, False) for t in range(6, 10)]
    records.append(_record("a", 99, True, False))  # a trial b did not run is left out
    c = compare_agents(records, "a", "b", resamples=100)
    assert c.trials == 10
    assert (c.success_a, c.success_b) == (1.0, 0.4)
    assert (c.success_test.only_a, c.success_test.only_b) == (6, 0)
    assert c.success_test.p_value == pytest.approx(2 / 2**6)
    assert c.f1.difference == 1.0
    with pytest.raises(ValueError):
        compare_agents(records, "a", "nobody")


def test_ordering_verdict_says_whether_the_paper_ordering_holds() -> None:
    """Dual track right on every needed trial, both baselines wrong: holds; the reverse: does not hold."""
    from dialog.experiments.report import ordering_verdict

    def run(dual_ok: bool) -> list[TrialRecord]:
        out = []
        for t in range(30):
            out.append(_record("dual-track", t, dual_ok, True))
            out.append(_record("baseline-1", t, not dual_ok, True))
            out.append(_record("baseline-2", t, not dual_ok, True))
        return out

    assert "holds at every |KB|, each gap significant" in ordering_verdict(run(True), [5])
    assert "does **not** hold" in ordering_verdict(run(False), [5])
    assert ordering_verdict([r for r in run(True) if r.agent != "baseline-2"], [5]) == ""
