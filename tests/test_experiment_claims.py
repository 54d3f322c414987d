"""The claims docs/experiments.md makes about the two profiles, on seeded runs small enough for the suite.

* ``tuned`` at |KB| 17: the dual track reaches F1 and success of 0.9; it beats Baseline II
  and Baseline I in F1 (paired bootstrap intervals above 0) and in success (the report check finds
  what the marginal test missed, the gated EF test adds no name nobody lacks).
* ``tuned``, goals lacking both the item and the recipient: the dual track succeeds in at least 0.88
  (the second unknown name is not forgotten when the first is learned).
* ``fitted`` at |KB| 17: the dual track's F1 and success are above Baseline II's (a paired
  bootstrap interval above 0) and never below Baseline I's.
* ``paper-printed`` (the authors' public model and Algorithm 1's rules as printed): the EF test fires before ``b+``'s
  unknown marginal reaches τ_b, so the dual track makes the same decisions as Baseline II in every
  dialog, and Baseline I — slower, but with the marginal alone — has the higher F1: the paper's
  ordering does not hold.
"""

from __future__ import annotations

import pytest

from dialog.experiments.metrics import summarize
from dialog.experiments.runner import ExperimentConfig, run_experiment
from dialog.experiments.stats import compare_agents

AGENTS = ("dual-track", "baseline-1", "baseline-2")


@pytest.fixture(scope="module")
def policy_dir(tmp_path_factory: pytest.TempPathFactory) -> str:
    return str(tmp_path_factory.mktemp("claims-policies"))


def _run(policy_dir: str, profile: str, shape: tuple[int, int], trials: int, seed: int, solve_iterations: int = 40):
    config = ExperimentConfig(trials=trials, sizes=(shape,), batches=3, agents=AGENTS, policy_dir=policy_dir,
                              profile=profile, seed=seed, solve_iterations=solve_iterations)
    return run_experiment(config, jobs=1, progress=False).records


def test_tuned_profile_claims(policy_dir: str) -> None:
    """tuned, |KB| 17, 150 seeded trials: F1 and success >= 0.9 for the dual track; above both
    baselines in F1 (paired bootstrap intervals above 0) and in success."""
    records = _run(policy_dir, "tuned", (4, 4), 150, seed=5)
    dual = summarize([r for r in records if r.agent == "dual-track"])
    assert dual["f1"] >= 0.9 and dual["success"] >= 0.9, dual
    versus_two = compare_agents(records, "dual-track", "baseline-2")
    assert versus_two.f1.low > 0.0 and versus_two.success_a > versus_two.success_b
    versus_one = compare_agents(records, "dual-track", "baseline-1")
    assert versus_one.f1.low > 0.0 and versus_one.success_a > versus_one.success_b, versus_one


def test_tuned_both_unknown_goals_succeed(policy_dir: str) -> None:
    """tuned, |KB| 17, 80 seeded goals that lack both the item and the recipient: the dual track
    adds both and reports right in at least 0.88 of them (0.73 when learning the first name dropped
    the second's unknown-word evidence)."""
    config = ExperimentConfig(trials=80, sizes=((4, 4),), batches=1, agents=("dual-track",), policy_dir=policy_dir,
                              profile="tuned", seed=5, unknown_share=1.0, both_share=1.0)
    records = run_experiment(config, jobs=1, progress=False).records
    assert summarize(records)["success"] >= 0.88


def test_fitted_profile_claims(policy_dir: str) -> None:
    """fitted, |KB| 17, 150 seeded trials: the dual track above Baseline II in F1 (paired bootstrap
    interval above 0) and in success, with F1 and success of at least 0.95; never behind Baseline I
    (the fitted noise is so accurate that Baseline I misses almost nothing: at 1,000 trials the gap is
    +0.006 [+0.002, +0.011], docs/experiments.md; in these 150 the two agents decide alike)."""
    records = _run(policy_dir, "fitted", (4, 4), 150, seed=5)
    dual = summarize([r for r in records if r.agent == "dual-track"])
    assert dual["f1"] >= 0.95 and dual["success"] >= 0.95, dual
    versus_two = compare_agents(records, "dual-track", "baseline-2")
    assert versus_two.f1.low > 0.0 and versus_two.success_a > versus_two.success_b, versus_two
    versus_one = compare_agents(records, "dual-track", "baseline-1")
    assert versus_one.f1.difference >= 0.0 and versus_one.success_a >= versus_one.success_b, versus_one


def test_paper_profile_claims(policy_dir: str) -> None:
    """paper-printed, 3 x 3, 90 seeded trials: the dual track decides as Baseline II in every dialog, and
    Baseline I's F1 is above both (the paper's ordering does not hold under its rules as printed)."""
    # a shorter counted solve (10 search trials, not 40): the claim is about the rules, and holds
    # with either policy; the solve is nearly all of this test's time
    records = _run(policy_dir, "paper-printed", (3, 3), 90, seed=5, solve_iterations=10)
    by = {a: {r.trial: r for r in records if r.agent == a} for a in AGENTS}
    assert all((by["dual-track"][t].decisions, by["dual-track"][t].added) == (by["baseline-2"][t].decisions, by["baseline-2"][t].added)
               for t in by["dual-track"])
    versus_one = compare_agents(records, "dual-track", "baseline-1")
    assert versus_one.f1.high < 0.0
