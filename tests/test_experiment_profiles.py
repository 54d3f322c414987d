"""Experiment profiles: every agent of a run shares the profile's model and belief rules; the paper's
setting is its authors' simulator's numbers; Baseline I augments under both profiles."""

from __future__ import annotations

import pytest

from dialog.experiments.agents import get_agent
from dialog.experiments.profiles import PROFILES, differences, get_profile
from dialog.experiments.runner import ExperimentConfig, ModelCache, run_experiment
from dialog.manager import ManagerParams


def test_paper_printed_profile_is_the_authors_public_model() -> None:
    """paper-printed: rewards +-100, -1.5 / -1 per question, discount 0.999, p(n) = 1/n^0.3, yes/no 0.8, a known
    value never a yes for an unknown entity, 50 turns, and Algorithm 1's own rules (ManagerParams())."""
    paper = get_profile("paper-printed")
    p = paper.model_params()
    assert (p.reward_correct_report, p.reward_wrong_report, p.reward_wh, p.reward_confirm) == (100.0, -100.0, -1.5, -1.0)
    assert (p.discount, p.yes_no_accuracy, p.confirm_yes_when_unknown) == (0.999, 0.8, 0.0)
    assert p.wh_accuracy_for(5) == pytest.approx(5 ** -0.3)
    assert paper.manager == ManagerParams() and paper.max_turns == 50
    assert not paper.manager.update_plus_on_wh and paper.manager.tau_b is None and paper.manager.ef_threshold is None
    assert paper.cycle == "algorithm1"


def test_differences_from_the_paper() -> None:
    """tuned differs from paper in its model numbers, three manager settings, the turn cap and the cycle;
    paper-printed in its rewards, its confirmations and the cycle; overrides count."""
    diffs = {d.parameter: (d.paper, d.value) for d in differences("tuned")}
    assert diffs["discount"] == ("0.999", "0.99")
    assert diffs["reward_correct_report"] == ("40", "30")
    assert diffs["cycle"] == ("authors", "algorithm1")
    printed = {d.parameter: (d.paper, d.value) for d in differences("paper-printed")}
    assert printed == {"reward_correct_report": ("40", "100"), "reward_wrong_report": ("-40", "-100"),
                       "confirm_yes_when_unknown": ("0.2", "0"), "cycle": ("authors", "algorithm1")}
    assert diffs["wh_accuracy_exponent"] == ("0.3", "–")
    assert diffs["tau_b"] == ("formula of |KB|", "0.8")
    assert diffs["update_plus_on_wh"] == ("False", "True")
    assert diffs["entropy_threshold"] == ("formula of |items|", "0.5")
    assert diffs["max_turns"] == ("50", "30")
    assert "reward_wh" not in diffs and "yes_no_accuracy" not in diffs
    assert differences("paper") == ()
    assert [d.parameter for d in differences("paper", {"discount": 0.95}, 40)] == ["discount", "max_turns"]
    with pytest.raises(KeyError):
        get_profile("nobody")


def test_built_in_agents_take_the_profile_rules() -> None:
    """Only the trigger tells the built-in agents apart: none brings manager parameters of its own."""
    for name in ("dual-track", "baseline-1", "baseline-2", "static", "fixed-8"):
        assert get_agent(name).params is None
    assert set(PROFILES) == {"paper", "paper-printed", "tuned", "fitted"}


@pytest.fixture(scope="module")
def policy_dir(tmp_path_factory: pytest.TempPathFactory) -> str:
    """The 2x2 policies (and one more item or recipient) of both profiles, solved once (10 search
    trials: the claim is about the trigger, which holds with a shorter solve)."""
    root = tmp_path_factory.mktemp("profile-policies")
    for profile in (name for name, p in PROFILES.items() if p.cycle == "algorithm1"):
        cache = ModelCache(root, 0.5, profile=profile, solve_iterations=10)
        for shape in ((2, 2), (3, 2), (2, 3)):
            cache.policy(*shape)
    return str(root)


@pytest.mark.parametrize("profile", ["paper-printed", "tuned"])
def test_baseline_one_augments_under_both_profiles(policy_dir: str, profile: str) -> None:
    """Baseline I (the unknown marginal of b+ reaching tau_b) adds entities under both profiles, and
    adds the right one in most dialogs that need it; the static agent on the same trials never does."""
    config = ExperimentConfig(trials=20, sizes=((2, 2),), batches=2, agents=("baseline-1", "static"),
                              policy_dir=policy_dir, solve_seconds=0.5, profile=profile, seed=2)
    records = run_experiment(config, jobs=1, progress=False).records
    base = [r for r in records if r.agent == "baseline-1"]
    static = [r for r in records if r.agent == "static"]
    needed = [r for r in base if r.needed]
    assert needed, "the goal mix has goals with an unknown entity"
    right = [r for r in needed if (r.unknown_kind, r.unknown_name) in r.added]
    assert len(right) >= len(needed) // 2, (profile, len(right), len(needed))
    assert not any(r.decisions for r in static)
    # the profile's turn cap is in force
    assert max(r.turns for r in records) <= get_profile(profile).max_turns
