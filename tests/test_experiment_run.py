"""The experiment runner, the agent registry and the CLI on a tiny domain (2 x 2, |KB| = 5)."""

from __future__ import annotations

import json

import pytest

from dialog.experiments.agents import AgentSpec, fixed_turns, get_agent, register_agent, resolve_agents
from dialog.experiments.runner import ExperimentConfig, ModelCache, parse_kb_sizes, run_experiment, run_trial, summary_markdown, write_outputs
from dialog.manager import TriggerState


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    """One policy cache for the module: the 2x2, 3x2 and 2x3 shapes solved once (0.5 s each)."""
    root = tmp_path_factory.mktemp("policies")
    cache = ModelCache(root, 0.5)
    for shape in ((2, 2), (3, 2), (2, 3)):
        cache.policy(*shape)
    return str(root)


def tiny(policies, **kw):
    base = dict(trials=12, sizes=((2, 2),), batches=3, agents=("dual-track", "baseline-2", "static", "fixed-8"),
                policy_dir=policies, solve_seconds=0.5)
    base.update(kw)
    return ExperimentConfig(**base)


def test_kb_sizes_parse():
    """17,26,37 are 4x4, 5x5, 6x6; shapes pass through; 18 is refused."""
    assert parse_kb_sizes("17,26,37") == ((4, 4), (5, 5), (6, 6))
    assert parse_kb_sizes("4x5") == ((4, 5),)
    with pytest.raises(ValueError):
        parse_kb_sizes("18")


def test_registry_resolves_all_and_refuses_unknown():
    """'all' is the five agents of the issue; an unknown name raises KeyError."""
    assert [a.name for a in resolve_agents("all")] == ["dual-track", "baseline-1", "baseline-2", "static", "fixed-8"]
    with pytest.raises(KeyError):
        get_agent("nobody")


def test_fixed_turns_fires_once_at_turn_n():
    """fixed_turns(8) adds the more likely kind at turn 8 only, and only before any augmentation."""
    trig = fixed_turns(8)

    def state(turn, aug=0, item=0.1, rec=0.3):
        return TriggerState(item, rec, 0, 0.7, 4, turn, aug)

    assert trig(state(7)) is None
    assert trig(state(8)).kind == "recipient"
    assert trig(state(8, item=0.5)).kind == "item"
    assert trig(state(8, aug=1)) is None and trig(state(9)) is None


def test_same_seed_same_records(policies):
    """Two runs with the same seed give identical records; another seed gives others."""
    a = run_experiment(tiny(policies), jobs=1, progress=False).records
    b = run_experiment(tiny(policies), jobs=1, progress=False).records
    c = run_experiment(tiny(policies, seed=1), jobs=1, progress=False).records
    strip = lambda rs: [r.to_json() | {"seconds": 0} for r in rs]  # noqa: E731
    assert strip(a) == strip(b)
    assert strip(a) != strip(c)


def test_jobs_do_not_change_records(policies):
    """One process and two processes give the same records in the same order."""
    cfg = tiny(policies, trials=10, batches=2, agents=("dual-track", "static"))
    one = run_experiment(cfg, jobs=1, progress=False, chunk=3).records
    two = run_experiment(cfg, jobs=2, progress=False, chunk=3).records
    strip = lambda rs: [r.to_json() | {"seconds": 0} for r in rs]  # noqa: E731
    assert strip(one) == strip(two)


def test_agents_meet_the_same_goals(policies):
    """Trial t has the same goal for every agent (common random numbers)."""
    records = run_experiment(tiny(policies), jobs=1, progress=False).records
    goals = {}
    for r in records:
        goals.setdefault(r.trial, set()).add(r.goal)
    assert all(len(g) == 1 for g in goals.values())


def test_static_agent_never_adds_and_fails_when_needed(policies):
    """The static KB never asks to add, so a goal with an unknown entity is never a success."""
    from dialog.experiments.metrics import success

    records = run_experiment(tiny(policies, trials=20, agents=("static",)), jobs=1, progress=False).records
    assert all(not r.decisions and not r.added for r in records)
    needed = [r for r in records if r.needed]
    assert 0 < len(needed) < len(records)  # the goal mix has goals of both sorts (unknown share 0.5)
    assert not any(success(r) for r in needed)


def test_turn_cap_ends_with_penalty(policies):
    """With a cap of one turn every dialog stops after its first answer (no policy reports from the
    uniform start belief), without a report, at the cost of the question plus the wrong-report penalty."""
    cfg = tiny(policies, max_turns=1, agents=("static",))
    cache = ModelCache(policies, 0.5)
    for t in range(6):
        r = run_trial(cfg, "static", 2, 2, t, cache)
        assert (r.turns, r.stopped, r.report, r.report_correct) == (1, True, None, False)
        assert r.qa_cost > 0
        assert r.reward == pytest.approx(-r.qa_cost - 30.0)


def test_custom_agent_runs(policies):
    """A user-registered agent runs through the same interface."""
    register_agent(AgentSpec("eager-test", "adds at turn 1", lambda: fixed_turns(1)), replace=True)
    records = run_experiment(tiny(policies, agents=("eager-test",), trials=6, batches=2), jobs=1, progress=False).records
    assert len(records) == 6 and all(r.agent == "eager-test" and r.turns >= 1 for r in records)
    # fixed_turns(1) asks to add exactly once, at the first turn, in every dialog
    assert all(len(r.decisions) == 1 and r.decisions[0][0] == 1 for r in records)


def test_language_level_runs_the_parser(policies):
    """At the language level the user's words go through the parser: the transcript shows them, and
    the dual track reports each goal (known entities, and one it learns by name) before the cap."""
    cfg = tiny(policies, level="language")
    cache = ModelCache(policies, 0.5)
    lines: list[str] = []
    r = run_trial(cfg, "dual-track", 2, 2, 0, cache, lines)
    assert any(line.startswith("user: '") for line in lines)
    assert (r.report, r.report_correct, r.stopped) == (r.goal, True, False)
    learned = run_trial(cfg, "dual-track", 2, 2, 1, cache)
    assert learned.unknown_kind is not None and learned.added and learned.added[0][0] == learned.unknown_kind
    assert (learned.report, learned.report_correct, learned.stopped) == (learned.goal, True, False)


def test_outputs_written(policies, tmp_path):
    """write_outputs writes JSON, a CSV row per trial, the Markdown summary and two PNGs."""
    result = run_experiment(tiny(policies), jobs=1, progress=False)
    paths = write_outputs(result, tmp_path / "out")
    data = json.loads(paths["json"].read_text())
    assert len(data["trials"]) == 12 * 4
    assert len(paths["csv"].read_text().splitlines()) == 12 * 4 + 1
    text = paths["summary"].read_text()
    assert "Table 3" in text and "Dual track" in text and "profile tuned" in text
    assert "| discount | 0.999 | 0.99 |" in text and "| tau_b | formula of |KB| | 0.8 |" in text
    assert "## Paired comparisons with the dual track" in text and "| 5 | Static KB |" in text
    assert "## Why: confirmations and the knowledge belief" in text
    for key in ("fig6", "fig8"):
        assert paths[key].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_experiment_and_simulate(policies, tmp_path, capsys):
    """`ccgdialog experiment` writes its files; `ccgdialog simulate` prints a transcript."""
    from dialog.cli import main

    out = tmp_path / "cli"
    code = main(["experiment", "--trials", "4", "--kb-sizes", "2x2", "--batches", "2", "--agents", "dual-track,static",
                 "--jobs", "1", "--out", str(out), "--policies", policies, "--no-progress", "--solve-seconds", "0.5"])
    assert code == 0
    assert {p.name for p in out.iterdir()} >= {"results.json", "results.csv", "summary.md", "fig6_accuracy_turn.png",
                                                "fig8_cost_success_reward.png"}
    capsys.readouterr()
    assert main(["simulate", "--kb-size", "2x2", "--trials", "2", "--policies", policies, "--solve-seconds", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "== trial 0" in text and "== trial 1" in text and "goal <delivery" in text
    assert main(["experiment", "--kb-sizes", "18", "--out", str(out)]) == 2


def test_summary_says_which_policies_the_time_cap_stopped(tmp_path, monkeypatch):
    """A counted solve stopped by its time cap (not by its trial count) is named in the summary, since
    its numbers may differ on another machine; policies from the cache are counted as such."""
    import dialog.experiments.runner as runner

    monkeypatch.setattr(runner, "COUNTED_CAP_SECONDS", 0.0)
    config = tiny(str(tmp_path), trials=4, batches=2, agents=("static",), solve_seconds=0.0005)
    result = run_experiment(config, jobs=1, progress=False)
    assert result.solves and all("cap" in origin for _, origin, _ in result.solves)
    assert "**Stopped by the time cap: 2x2, 3x2, 2x3**" in summary_markdown(result)
    monkeypatch.setattr(runner, "_WORKER_CACHES", {})
    again = run_experiment(config, jobs=1, progress=False)
    text = summary_markdown(again)
    assert "0 solved by this run" in text and "Stopped by the time cap" not in text
