"""Parameter sweeps on the local backend: the sweep file, its points, resuming, the outputs and the CLI.

The domain is the tiny 2 x 2 one (|KB| = 5) with 12 trials a point; the Ray backend's sweeps are
compared with these in ``tests/test_experiment_ray.py``.
"""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

import pytest

from dialog.cli import main
from dialog.experiments.metrics import TrialRecord, update_counts
from dialog.experiments.runner import ExperimentConfig, ModelCache, run_experiment
from dialog.experiments.sweep import SweepError, load_sweep, run_sweep, sweep_spec, write_sweep

BASE = {"kb_sizes": "5", "trials": 12, "batches": 3, "agents": ["dual-track", "baseline-1"], "solve_seconds": 0.5,
        "solve_iterations": 8}
GRID = {"base": BASE, "grid": {"manager.tau_b": [0.3, 1.01], "manager.ef_threshold": [1, 100]},
        "reference": {"manager.tau_b": 0.3, "manager.ef_threshold": 100}}


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    """A policy cache with the 2x2, 3x2 and 2x3 shapes solved once for the module."""
    root = tmp_path_factory.mktemp("sweep-policies")
    cache = ModelCache(root, 0.5, solve_iterations=8)
    for shape in ((2, 2), (3, 2), (2, 3)):
        cache.policy(*shape)
    return root


def _out(policies: Path, tmp_path: Path) -> Path:
    """A sweep directory whose policy cache starts as a copy of the module's."""
    out = tmp_path / "sweep"
    shutil.copytree(policies / "policies", out / "policies")
    return out


#: (sweep file contents, a fragment of the message it must give).
BAD_SPECS = [
    ({"base": BASE, "grids": {}}, "unknown key 'grids'"),
    ({"base": {"trials": 0}}, "need 1 <= batches <= trials"),
    ({"base": {**BASE, "colour": "red"}}, "unknown parameter 'colour'"),
    ({"base": {**BASE, "policy_dir": "x"}}, "unknown parameter 'policy_dir'"),
    ({"base": BASE, "grid": {"manager.tau": [0.5]}}, "unknown manager parameter 'tau'"),
    ({"base": BASE, "grid": {"model.discount_rate": [0.9]}}, "discount_rate"),
    ({"base": BASE, "grid": {"noise.loud": [0.1]}}, "unknown noise parameter 'loud'"),
    ({"base": BASE, "grid": {"manager.tau_b": []}}, "expected a non-empty list"),
    ({"base": BASE, "grid": {"manager.tau_b": 0.5}}, "expected a non-empty list"),
    ({"base": {**BASE, "kb_sizes": "18"}}, "18 is not n*n + 1"),
    ({"base": {**BASE, "agents": ["nobody"]}}, "nobody"),
    ({"base": BASE, "metric": "joy"}, "unknown metric 'joy'"),
    ({"base": BASE, "points": [{"name": "a"}, {"name": "a", "seed": 2}]}, "two points are called 'a'"),
    ({"base": BASE, "points": "all"}, "points: expected a list"),
    ({**GRID, "reference": {"manager.tau_b": 0.5}}, "no point has exactly the parameters"),
    ({**GRID, "reference": "best"}, "no point is called 'best'"),
    (["base"], "expected a mapping"),
]


@pytest.mark.parametrize(("data", "fragment"), BAD_SPECS, ids=[f for _, f in BAD_SPECS])
def test_bad_sweep_files_say_where_and_why(data, fragment):
    """Each mistake of the table gives a SweepError naming the file and saying what is wrong."""
    with pytest.raises(SweepError) as caught:
        sweep_spec(data, "bad.yaml")
    assert str(caught.value).startswith("bad.yaml: ")
    assert fragment in str(caught.value)


def test_a_yaml_syntax_error_names_the_line(tmp_path):
    """A sweep file that is no YAML is refused with its path and the line of the problem."""
    path = tmp_path / "broken.yaml"
    path.write_text("base:\n  trials: [1, 2\n", encoding="utf-8")
    with pytest.raises(SweepError, match=r"broken\.yaml:\d+:\d+: not YAML"):
        load_sweep(path)


def test_a_grid_is_every_combination_in_order():
    """A 2 x 2 grid is four points, the first parameter slowest, each with its overrides; points of a
    list follow the grid's; the reference is the point of the given parameters."""
    spec = sweep_spec({**GRID, "points": [{"name": "paper-goals", "goal_mix": "paper"}]}, "s.yaml", "out")
    assert [p.params for p in spec.points] == [
        (("manager.tau_b", 0.3), ("manager.ef_threshold", 1)),
        (("manager.tau_b", 0.3), ("manager.ef_threshold", 100)),
        (("manager.tau_b", 1.01), ("manager.ef_threshold", 1)),
        (("manager.tau_b", 1.01), ("manager.ef_threshold", 100)),
        (("goal_mix", "paper"),),
    ]
    assert spec.points[2].config.manager_overrides == (("tau_b", 1.01), ("ef_threshold", 1))
    assert spec.points[4].name == "paper-goals" and spec.points[4].config.goal_mix == "paper"
    assert spec.reference == "manager.tau_b=0.3,manager.ef_threshold=100"
    assert spec.axes == ("manager.tau_b", "manager.ef_threshold")
    assert all(p.config.policy_dir == "out" and p.config.sizes == ((2, 2),) for p in spec.points)


def test_manager_overrides_change_the_trigger(policies):
    """Baseline I adds only when the unknown marginal of b+ passes tau_b: a marginal is at most 1, so
    with tau_b = 1.01 it never asks to add; with tau_b = 0 the marginal passes before the first
    question, so every dialog asks to add at turn 0."""
    never = ExperimentConfig(trials=12, sizes=((2, 2),), batches=3, agents=("baseline-1",), policy_dir=str(policies),
                             solve_seconds=0.5, solve_iterations=8, manager_overrides=(("tau_b", 1.01),))
    at_once = ExperimentConfig(trials=12, sizes=((2, 2),), batches=3, agents=("baseline-1",), policy_dir=str(policies),
                               solve_seconds=0.5, solve_iterations=8, manager_overrides=(("tau_b", 0.0),))
    assert all(not r.decisions for r in run_experiment(never, progress=False).records)
    assert all(r.decisions and r.decisions[0][0] == 0 for r in run_experiment(at_once, progress=False).records)


def test_a_sweep_writes_its_points_table_and_pictures(policies, tmp_path):
    """Four points each get their own results.json; sweep.csv has a row per point and agent whose F1 is
    the mean over batches of ΣTP / (ΣTP + (ΣFP + ΣFN) / 2) recomputed here from the point's trials;
    sweep.md marks the reference; the heat map and the line plot are PNG files."""
    out = _out(policies, tmp_path)
    spec = sweep_spec(GRID, "s.yaml", str(out))
    results = run_sweep(spec, out, progress=False)
    paths = write_sweep(spec, results, out)
    rows = list(csv.DictReader((out / "sweep.csv").open(encoding="utf-8")))
    assert len(rows) == 4 * 2
    for point in spec.points:
        data = json.loads((out / "points" / point.name / "results.json").read_text(encoding="utf-8"))
        assert data["config"]["manager_overrides"] == dict(point.config.manager_overrides)
        for agent in ("dual-track", "baseline-1"):
            trials = [t for t in data["trials"] if t["agent"] == agent]
            assert len(trials) == 12
            per_batch = []
            for b in range(3):
                tp = fp = fn = 0
                for t in trials:
                    if t["batch"] == b:
                        x, y, z = update_counts(TrialRecord.from_json(t))
                        tp, fp, fn = tp + x, fp + y, fn + z
                per_batch.append(2 * tp / (2 * tp + fp + fn) if tp else 0.0)
            (row,) = [r for r in rows if r["point"] == point.name and r["agent"] == agent]
            assert float(row["f1"]) == pytest.approx(sum(per_batch) / 3)
            assert row["manager.tau_b"] == str(dict(point.params)["manager.tau_b"])
    text = (out / "sweep.md").read_text(encoding="utf-8")
    assert f"`{spec.reference}` (reference)" in text and "McNemar" in text
    for kind in ("heatmap", "line"):
        (key,) = [k for k in paths if k.startswith(f"{kind}:5:dual-track")]
        assert paths[key].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_interrupted_sweep_reruns_only_missing_points(policies, tmp_path):
    """With one point's directory gone (and one changed by hand to another setting), a second run
    reruns exactly those two and gives the same records as the first."""
    out = _out(policies, tmp_path)
    spec = sweep_spec(GRID, "s.yaml", str(out))
    first = run_sweep(spec, out, progress=False)
    gone, changed = spec.points[1].name, spec.points[3].name
    shutil.rmtree(out / "points" / gone)
    path = out / "points" / changed / "results.json"
    data = json.loads(path.read_text(encoding="utf-8"))
    data["config"]["trials"] = 13
    path.write_text(json.dumps(data), encoding="utf-8")
    seen: list[tuple[str, bool]] = []
    second = run_sweep(spec, out, progress=False, on_point=lambda p, r, reused: seen.append((p.name, reused)))
    assert sorted(name for name, reused in seen if not reused) == sorted([gone, changed])
    assert len(seen) == 4
    for name in first:
        assert [r.to_json() | {"seconds": 0} for r in first[name].records] == \
               [r.to_json() | {"seconds": 0} for r in second[name].records]


def test_cli_sweep_prints_rows_as_json(policies, tmp_path, capsys):
    """``ccgdialog experiment sweep SPEC --json`` runs the points and prints the files and the rows."""
    import yaml

    out = _out(policies, tmp_path)
    spec_file = tmp_path / "sweep.yaml"
    spec_file.write_text(yaml.safe_dump({"base": {**BASE, "agents": ["dual-track"]},
                                         "grid": {"manager.tau_b": [0.3, 1.01]}}), encoding="utf-8")
    assert main(["experiment", "sweep", str(spec_file), "--out", str(out), "--jobs", "1", "--progress", "none", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["manager.tau_b"] for r in data["rows"]] == [0.3, 1.01]
    assert Path(data["files"]["csv"]).is_file() and "heatmap:5:dual-track" not in data["files"]
    assert Path(data["files"]["line:5:dual-track"]).is_file()


def test_cli_ray_backend_without_ray_says_how_to_install(monkeypatch, tmp_path, capsys):
    """Without the ray package, ``--backend ray`` exits 2 with one line naming the extra to install."""
    import dialog.experiments.cluster as cluster

    monkeypatch.setattr(cluster, "ray_available", lambda: False)
    code = main(["experiment", "--trials", "2", "--batches", "1", "--kb-sizes", "5", "--backend", "ray",
                 "--out", str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and "pip install 'ccgdialog[ray]'" in err
    assert not (tmp_path / "x").exists()


def test_cli_ray_address_needs_the_ray_backend(tmp_path, capsys):
    """``--ray-address`` with the local backend is refused (it would be silently ignored)."""
    assert main(["experiment", "--trials", "2", "--batches", "1", "--kb-sizes", "5", "--ray-address", "auto",
                 "--out", str(tmp_path / "x")]) == 2
    assert "--ray-address is for --backend ray" in capsys.readouterr().err


def test_the_sweeps_of_the_docs_are_valid():
    """The example sweep file is the 3 x 3 grid tau_b x Delta at |KB| 26 (5 x 5) with 100 trials a point
    and the profile's own setting (tau_b 0.8, Delta = floor(sqrt(26)) = 5) as reference; the sweep file
    shown in docs/experiments.md is a valid sweep too (9 grid points and 2 listed ones)."""
    import re

    import yaml

    root = Path(__file__).resolve().parents[1]
    spec = load_sweep(root / "docs" / "examples" / "sweep" / "tau-delta-26.yaml")
    assert len(spec.points) == 9 and spec.axes == ("manager.tau_b", "manager.ef_threshold")
    assert all(p.config.sizes == ((5, 5),) and p.config.trials == 100 for p in spec.points)
    assert dict(spec.point(spec.reference).params) == {"manager.tau_b": 0.8, "manager.ef_threshold": 5}
    text = (root / "docs" / "experiments.md").read_text(encoding="utf-8")
    (block,) = re.findall(r"```yaml\n(.*?)```", text, re.S)
    assert len(sweep_spec(yaml.safe_load(block), "docs").points) == 9 + 2
