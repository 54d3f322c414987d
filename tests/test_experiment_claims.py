"""The claims docs/experiments.md makes about the two profiles, on seeded runs small enough for the suite.

* ``tuned`` at |KB| 17: the dual track reaches F1 and success of 0.9; it beats Baseline II
  significantly, and Baseline I's F1 is as high or a few hundredths higher (the marginal test does
  the work, the EF test only adds requests).
* ``paper`` (the authors' model and Algorithm 1's own rules): the EF test fires before ``b+``'s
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


def _run(policy_dir: str, profile: str, shape: tuple[int, int], trials: int, seed: int):
    config = ExperimentConfig(trials=trials, sizes=(shape,), batches=3, agents=AGENTS, policy_dir=policy_dir,
                              profile=profile, seed=seed)
    return run_experiment(config, jobs=1, progress=False).records


def test_tuned_profile_claims(policy_dir: str) -> None:
    """tuned, |KB| 17, 150 seeded trials: F1 and success >= 0.9 for the dual track; above Baseline II
    (paired bootstrap interval above 0); Baseline I's F1 as high or at most 0.05 higher."""
    records = _run(policy_dir, "tuned", (4, 4), 150, seed=5)
    dual = summarize([r for r in records if r.agent == "dual-track"])
    assert dual["f1"] >= 0.9 and dual["success"] >= 0.9, dual
    versus_two = compare_agents(records, "dual-track", "baseline-2")
    assert versus_two.f1.low > 0.0 and versus_two.success_a > versus_two.success_b
    versus_one = compare_agents(records, "dual-track", "baseline-1")
    # the EF test only adds requests to the marginal test's: Baseline I's F1 is as high or higher
    assert -0.05 <= versus_one.f1.difference <= 0.0


def test_paper_profile_claims(policy_dir: str) -> None:
    """paper, 3 x 3, 90 seeded trials: the dual track decides as Baseline II in every dialog, and
    Baseline I's F1 is above both (the paper's ordering does not hold under its own rules)."""
    records = _run(policy_dir, "paper", (3, 3), 90, seed=5)
    by = {a: {r.trial: r for r in records if r.agent == a} for a in AGENTS}
    assert all((by["dual-track"][t].decisions, by["dual-track"][t].added) == (by["baseline-2"][t].decisions, by["baseline-2"][t].added)
               for t in by["dual-track"])
    versus_one = compare_agents(records, "dual-track", "baseline-1")
    assert versus_one.f1.high < 0.0
