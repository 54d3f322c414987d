"""Experiments on office-building shapes (issue 15): --shapes, --policy, and the summary policy's trials."""

from __future__ import annotations

import dataclasses
import json

import pytest

from dialog.experiments.metrics import success
from dialog.experiments.runner import ExperimentConfig, ModelCache, run_experiment, run_trial
from dialog.experiments.simulate import Domain


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    return str(tmp_path_factory.mktemp("scale-policies"))


def test_domains_past_the_name_pools_get_numbered_names():
    """20 x 50 has 20 items and 50 people, the pools' names first, none of them an unknown entity's name."""
    from dialog.experiments.simulate import UNKNOWN_ITEMS, UNKNOWN_RECIPIENTS

    d = Domain.of_size(20, 50)
    assert len(set(d.items)) == 20 and len(set(d.recipients)) == 50
    assert d.items[0] == "coffee" and d.recipients[-1] == "person50"
    assert not set(d.items) & set(UNKNOWN_ITEMS) and not set(d.recipients) & set(UNKNOWN_RECIPIENTS)
    assert d.kb_size == 1001


def test_policy_kind_by_shape_and_option():
    """auto gives the flat policy up to 10 x 10 and the summary policy above, at either level; an unknown
    policy name is refused with the names it takes."""
    config = ExperimentConfig(trials=1, sizes=((10, 10), (20, 50)), batches=1, agents=("dual-track",))
    assert config.policy_for(10, 10) == "flat" and config.policy_for(11, 10) == "summary"
    assert dataclasses.replace(config, policy="summary").policy_for(4, 4) == "summary"
    assert dataclasses.replace(config, policy="flat").policy_for(50, 200) == "flat"
    assert dataclasses.replace(config, level="language").policy_for(20, 50) == "summary"
    with pytest.raises(ValueError, match="'auto', 'flat' or 'summary', found 'factored'"):
        ExperimentConfig(trials=1, sizes=((4, 4),), batches=1, agents=("dual-track",), policy="factored")


def test_the_cache_gives_implicit_models_and_the_bound_summary_policy(policies):
    """For the summary kind both tracks are implicit (no dense arrays, whatever the size) and the policy is the
    summary policy bound to the domain's own dialog model; the flat kind keeps dense models and the solved
    policy; another kind is refused."""
    from dialog.model import ImplicitDialogPOMDP
    from dialog.summary import BoundSummaryPolicy

    cache = ModelCache(policies, 0.5, solve_iterations=None)
    domain = Domain.of_size(3, 4)
    dialog, knowledge, policy = cache.models(domain, "summary")
    assert isinstance(dialog.pomdp, ImplicitDialogPOMDP) and isinstance(knowledge.pomdp, ImplicitDialogPOMDP)
    assert isinstance(policy, BoundSummaryPolicy) and policy.model is dialog
    assert (policy.n_states, policy.n_actions) == (3 * 4 + 1, dialog.pomdp.n_actions)
    assert cache.models(domain, "summary")[0] is dialog  # kept
    flat_dialog, _, flat_policy = cache.models(domain)
    assert not isinstance(flat_dialog.pomdp, ImplicitDialogPOMDP) and hasattr(flat_policy, "vectors")
    with pytest.raises(ValueError, match="'flat' or 'summary'"):
        cache.models(domain, "factored")


@pytest.mark.parametrize("both", [False, True])
def test_an_implicit_models_draws_are_the_dense_models(both):
    """The simulated user's draw from O+(. | a, s) is the same on the implicit model (which leaves out the
    observations an action never gives) as on the dense one, and as the full-row draw the user made before,
    for every action and state of a 2 x 3 knowledge track, from the same seeded generator."""
    import numpy as np

    from dialog.experiments.simulate import draw_observation
    from dialog.model import build_knowledge_model, synthetic_requests

    reqs = synthetic_requests(2, 3)
    dense = build_knowledge_model(reqs, both_unknown=both, implicit=False).pomdp
    implicit = build_knowledge_model(reqs, both_unknown=both, implicit=True).pomdp
    for a in range(dense.n_actions):
        for s in range(dense.n_states):
            rows = [np.random.default_rng(a * 100 + s) for _ in range(3)]
            row = dense.observation_probs[a, s]
            full = [int(rows[0].choice(row.size, p=row / row.sum())) for _ in range(5)]
            assert [draw_observation(dense, a, s, rows[1]) for _ in range(5)] == full
            assert [draw_observation(implicit, a, s, rows[2]) for _ in range(5)] == full


def test_language_level_with_the_summary_policy_at_20x50(policies):
    """At 20 x 50 the language-level user's sentences are parsed with the domain's grammar and interpreted
    on implicit models: the dialogs run, report, and add the entities the robot lacks."""
    config = ExperimentConfig(trials=6, sizes=((20, 50),), batches=2, agents=("dual-track",), policy_dir=policies,
                              level="language")
    result = run_experiment(config, jobs=1, progress=False)
    assert all(r.level == "language" for r in result.records)
    assert sum(success(r) for r in result.records) >= 4
    assert any(r.added for r in result.records)


def test_seeded_trials_at_20x50_mostly_succeed(policies):
    """At 20 x 50 (1,000 requests), half the goals naming an entity the robot lacks, the dual track with the
    summary policy succeeds in most of 30 seeded trials (the issue's target is 0.9 over many), and a
    second run of the same configuration gives the same dialogs."""
    config = ExperimentConfig(trials=30, sizes=((20, 50),), batches=3, agents=("dual-track",), policy_dir=policies)
    first = run_experiment(config, jobs=1, progress=False)
    assert {origin for _, origin, _ in first.solves} == {"summary"}
    rate = sum(success(r) for r in first.records) / len(first.records)
    assert rate >= 0.8
    assert any(r.added for r in first.records)  # the knowledge track added entities
    again = run_experiment(config, jobs=1, progress=False)
    strip = lambda r: dataclasses.replace(r, seconds=0.0)  # noqa: E731
    assert [strip(r) for r in first.records] == [strip(r) for r in again.records]


def test_summary_trial_meets_the_flat_trials_goal(policies):
    """At 4 x 4 with --policy summary a trial draws the same goal as the flat runner's trial of the same seed
    (both paths share the seeding), so the two policies are compared on the same dialogs."""
    flat = ExperimentConfig(trials=3, sizes=((2, 2),), batches=1, agents=("static",), policy_dir=policies,
                            solve_iterations=None, solve_seconds=0.5, policy="flat")
    summary = dataclasses.replace(flat, policy="summary")
    cache = ModelCache(policies, 0.5, solve_iterations=None)
    for t in range(3):
        a = run_trial(flat, "static", 2, 2, t, cache)
        b = run_trial(summary, "static", 2, 2, t, cache)
        assert a.goal == b.goal and a.unknown_kind == b.unknown_kind


def test_cli_experiment_with_shapes(policies, tmp_path, capsys):
    """`ccgdialog experiment --shapes 20x50` writes the usual files and says which policy each shape had;
    a malformed shape is refused with exit status 2 and a message naming it."""
    from dialog.cli import main

    out = tmp_path / "run"
    code = main(["experiment", "--shapes", "20x50", "--trials", "4", "--batches", "2", "--agents", "dual-track",
                 "--jobs", "1", "--out", str(out), "--policies", policies, "--no-progress"])
    assert code == 0
    assert {"results.json", "results.csv", "summary.md"} <= {p.name for p in out.iterdir()}
    data = json.loads((out / "results.json").read_text())
    assert data["config"]["sizes"] == [[20, 50]] and data["config"]["policy"] == "auto"
    assert len(data["trials"]) == 4
    assert "summary-space policy" in (out / "summary.md").read_text()
    capsys.readouterr()
    assert main(["experiment", "--shapes", "20by50", "--out", str(out)]) == 2
    assert "bad shape '20by50'" in capsys.readouterr().err
    assert main(["simulate", "--kb-size", "20x50", "--trials", "1", "--policies", policies, "--policy", "summary"]) == 0
    text = capsys.readouterr().out
    assert "|KB| 1001" in text and "robot: reword" in text and "success" in text


def test_bench_scale_runs_on_tiny_shapes(policies, capsys):
    """benchmarks/bench_scale.py runs end to end (flat where allowed, summary, POUCT when pomdp-py is
    installed, the agent table) and prints one JSON object with a row per shape and policy."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_scale.py"
    spec = importlib.util.spec_from_file_location("bench_scale", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    code = bench.main(["--shapes", "2x2,3x40", "--trials", "20", "--flat-max-requests", "4", "--flat-iterations", "3",
                       "--pouct-trials", "1", "--pouct-seconds", "0.02", "--agent-shapes", "3x40", "--agent-trials", "5",
                       "--policies", policies, "--json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    kinds = {(r["shape"], r["policy"]) for r in data["policies"]}
    assert {("2x2", "flat"), ("2x2", "summary"), ("3x40", "summary")} <= kinds
    assert ("3x40", "flat") not in kinds and any("3x40: flat solver skipped" in n for n in data["notes"])
    assert [r["shape"] for r in data["agent"]] == ["3x40"]
    agent = data["agent"][0]
    # the manager's share of a turn is part of the whole trial's time per turn; both augmentations were timed
    assert 0 < agent["manager_ms_per_turn"] <= agent["trial_ms_per_turn"]
    assert agent["augment_hit_s"] > 0 and agent["augment_miss_s"] > 0


# --------------------------------------------------------------------------- a policy alone (dialog.experiments.scale)


def _always(kind):
    from dialog.model import build_dialog_model, synthetic_requests

    m = build_dialog_model(synthetic_requests(2, 2), implicit=True)
    first = next(a for a, info in enumerate(m.action_info) if info.kind == kind)
    return m, (lambda belief: first)


def test_a_policy_that_only_asks_runs_into_the_turn_cap():
    """Asking forever costs 30 wh-questions and the wrong-report penalty of the cap: 30 * r_wh + r- a dialog,
    no success, 30 turns."""
    from dialog.experiments.scale import evaluate_policy

    m, choose = _always("ask")
    stats = evaluate_policy(m, choose, "ask", trials=4, max_turns=30)
    p = m.params
    assert stats.rewards == (30 * p.reward_wh + p.reward_wrong_report,) * 4
    assert (stats.success, stats.turns) == (0.0, 30.0)


def test_a_policy_that_reports_at_once_is_right_when_the_goal_is_its_request():
    """Reporting the first request at once is right exactly for the trials whose goal is state 0: trial t's
    goal is drawn from SeedSequence(seed, spawn_key=(2, 2, t, 0)) uniformly over the 4 requests."""
    import numpy as np

    from dialog.experiments.scale import evaluate_policy

    m, choose = _always("report")
    stats = evaluate_policy(m, choose, "report", trials=40, seed=5)
    hits = [int(np.random.default_rng(np.random.SeedSequence(5, spawn_key=(2, 2, t, 0))).integers(4)) == 0
            for t in range(40)]
    p = m.params
    assert stats.success == sum(hits) / 40 and stats.turns == 0.0
    assert stats.rewards == tuple(p.reward_correct_report if h else p.reward_wrong_report for h in hits)


def test_a_flat_policy_of_another_shape_is_refused():
    """flat_chooser checks that the alpha-vector policy has the model's states and actions."""
    from dialog.experiments.scale import flat_chooser
    from dialog.manager import report_policy
    from dialog.model import build_dialog_model, synthetic_requests

    small = build_dialog_model(synthetic_requests(2, 2))
    with pytest.raises(ValueError, match="does not fit the model"):
        flat_chooser(build_dialog_model(synthetic_requests(2, 3)), report_policy(small))
