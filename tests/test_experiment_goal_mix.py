"""The goal mix: shares of goals lacking an item, a recipient or both; presets; metrics of two missing entities."""

from __future__ import annotations

import numpy as np
import pytest

from dialog.experiments.metrics import TrialRecord, accurate, success, update_counts
from dialog.experiments.runner import ExperimentConfig, ModelCache, run_experiment
from dialog.experiments.simulate import Domain, GoalMix, goal_mix, sample_goal


def test_presets_by_hand() -> None:
    """paper on 4x4: half known, the other half uniform over 4 + 4 + 1 unknown states; human study:
    2 of 7 items and 2 of 7 people unknown, independently (10/49, 10/49, 4/49)."""
    s = goal_mix("paper", 4, 4).shares()
    assert s["known"] == pytest.approx(0.5)
    assert (s["item"], s["recipient"], s["both"]) == pytest.approx((0.5 * 4 / 9, 0.5 * 4 / 9, 0.5 / 9))
    s = goal_mix("paper", 3, 5).shares()  # 5 states lack the item (one per recipient), 3 the recipient
    assert (s["item"], s["recipient"], s["both"]) == pytest.approx((0.5 * 5 / 9, 0.5 * 3 / 9, 0.5 / 9))
    s = goal_mix("human-study", 7, 7).shares()
    assert (s["known"], s["item"], s["recipient"], s["both"]) == pytest.approx((25 / 49, 10 / 49, 10 / 49, 4 / 49))
    assert goal_mix("single", 4, 4).shares() == pytest.approx({"known": 0.5, "item": 0.25, "recipient": 0.25, "both": 0.0})
    with pytest.raises(ValueError):
        goal_mix("nobody", 4, 4)
    with pytest.raises(ValueError):
        GoalMix(0.5, 0.5, 1.5)


def test_sampled_goals_follow_the_mix() -> None:
    """4,000 goals from the paper mix on 4x4 land within 4 standard errors of each share."""
    mix = goal_mix("paper", 4, 4)
    rng = np.random.default_rng(11)
    domain = Domain.of_size(4, 4)
    counts = {"known": 0, "item": 0, "recipient": 0, "both": 0}
    n = 4000
    for _ in range(n):
        g = sample_goal(domain, rng, mix.unknown, mix.item, mix.both)
        counts[g.unknown_kind or "known"] += 1
        if g.unknown_kind == "both":
            assert not domain.knows("item", g.request.item) and not domain.knows("recipient", g.request.recipient)
            assert g.unknown_kinds == ("item", "recipient") and g.unknown_name == f"{g.request.item}+{g.request.recipient}"
    for kind, share in mix.shares().items():
        se = (share * (1 - share) / n) ** 0.5
        assert abs(counts[kind] / n - share) <= 4 * se + 1e-9, (kind, counts[kind], share)


def test_no_both_share_keeps_the_one_unknown_draws() -> None:
    """With both_share 0 the sampler makes the same draws as with the one-unknown defaults."""
    domain = Domain.of_size(4, 4)
    a = [sample_goal(domain, np.random.default_rng(s)) for s in range(50)]
    b = [sample_goal(domain, np.random.default_rng(s), 0.5, 0.5, 0.0) for s in range(50)]
    assert a == b and not any(g.unknown_kind == "both" for g in a)


def _both(added: tuple[tuple[str, str], ...], decisions: tuple[tuple[int, str], ...], correct: bool) -> TrialRecord:
    return TrialRecord(
        agent="a", level="observation", kb_size=17, n_items=4, n_recipients=4, trial=0, batch=0,
        goal="<delivery, pop, nate>", unknown_kind="both", unknown_name="pop+nate", decisions=decisions, added=added,
        report="<delivery, pop, nate>" if correct else None, report_correct=correct, stopped=not correct, turns=6,
        qa_cost=6.0, reward=0.0,
    )


def test_metrics_of_a_goal_lacking_both() -> None:
    """Both added: TP 2; one added: TP 1, FN 1; a third, wrong addition is FP; the first request for
    either kind is accurate; success needs the report and no entity that is not the goal's."""
    full = _both((("recipient", "nate"), ("item", "pop")), ((2, "recipient"), (4, "item")), True)
    assert full.missing == frozenset({("item", "pop"), ("recipient", "nate")})
    assert update_counts(full) == (2, 0, 0) and accurate(full) and success(full)
    half = _both((("recipient", "nate"),), ((2, "recipient"),), False)
    assert update_counts(half) == (1, 0, 1) and accurate(half) and not success(half)
    wrong = _both((("recipient", "nate"), ("item", "pop"), ("item", "juice")), ((2, "recipient"), (3, "item"), (5, "item")), True)
    assert update_counts(wrong) == (2, 1, 0) and not success(wrong)


def test_both_unknown_goals_run_and_can_add_both(tmp_path) -> None:
    """Every goal lacking both: the knowledge track has the both-unknown state, and some dialogs of
    the dual track add the item and the recipient."""
    config = ExperimentConfig(trials=16, sizes=((2, 2),), batches=2, agents=("dual-track",), policy_dir=str(tmp_path),
                              solve_seconds=0.5, unknown_share=1.0, both_share=1.0, seed=4)
    assert config.both_unknown
    cache = ModelCache(tmp_path, 0.5, both_unknown=True)
    _, knowledge, _ = cache.models(Domain.of_size(2, 2))
    assert any(r.item == "UNKNOWN" and r.recipient == "UNKNOWN" for r in knowledge.requests)
    records = run_experiment(config, jobs=1, progress=False).records
    assert all(r.unknown_kind == "both" for r in records)
    assert any(update_counts(r)[0] == 2 for r in records)
