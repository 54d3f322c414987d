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
    """auto gives the flat policy up to 10 x 10 and the summary policy above; the summary policy refuses the
    language level (its beliefs take observations, not parses)."""
    config = ExperimentConfig(trials=1, sizes=((10, 10), (20, 50)), batches=1, agents=("dual-track",))
    assert config.policy_for(10, 10) == "flat" and config.policy_for(11, 10) == "summary"
    assert dataclasses.replace(config, policy="summary").policy_for(4, 4) == "summary"
    assert dataclasses.replace(config, policy="flat").policy_for(50, 200) == "flat"
    with pytest.raises(ValueError, match="observation level only"):
        ExperimentConfig(trials=1, sizes=((20, 50),), batches=1, agents=("dual-track",), level="language")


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
