"""The Ray backend gives the local backend's records, trial by trial, for an experiment and for a sweep.

A local Ray of 2 CPUs is started once for the module. The tests need the ``ray`` package (the ray
extra); without it they are skipped saying so, except when ``CCGDIALOG_REQUIRE_RAY=1`` (``.ci/run``
sets it), when they fail. The domain is the tiny 2 x 2 one (|KB| = 5).
"""

from __future__ import annotations

import json
import os
import shutil
import sys
from pathlib import Path

import pytest

from dialog.experiments.runner import ExperimentConfig, run_experiment, write_outputs
from dialog.experiments.sweep import run_sweep, sweep_spec, write_sweep

#: What may differ between two runs of one experiment: the clocks and where it ran.
TIMINGS = ("seconds", "solve_seconds", "jobs", "backend", "command")


def _need_ray() -> None:
    from dialog.experiments.cluster import ray_available

    if not ray_available():
        reason = "the Python package ray is not installed (pip install '.[ray]')"
        if os.environ.get("CCGDIALOG_REQUIRE_RAY") == "1":
            pytest.fail(f"CCGDIALOG_REQUIRE_RAY=1 but {reason}")
        pytest.skip(reason)


@pytest.fixture(scope="module")
def ray():
    """A local Ray of 2 CPUs for the module's tests."""
    _need_ray()
    import ray as ray_module

    ray_module.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray_module
    ray_module.shutdown()


def _config(policy_dir: Path, **kw) -> ExperimentConfig:
    base = dict(trials=8, sizes=((2, 2),), batches=2, agents=("dual-track", "baseline-2"), policy_dir=str(policy_dir),
                solve_seconds=0.5, solve_iterations=8)
    base.update(kw)
    return ExperimentConfig(**base)


def _trials(result) -> list[dict]:
    return [r.to_json() | {"seconds": 0.0} for r in result.records]


def _without_timings(path: Path) -> dict:
    data = json.loads(path.read_text(encoding="utf-8"))
    for key in TIMINGS:
        data.pop(key, None)
    data["config"].pop("policy_dir")  # each run has a cache of its own here
    for trial in data["trials"]:
        trial["seconds"] = 0.0
    return data


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The tiny experiment on the local backend, in one process, with its policies solved in a cache of its own."""
    root = tmp_path_factory.mktemp("local-policies")
    return root, run_experiment(_config(root), jobs=1, progress=False)


def test_an_experiment_has_the_same_records_on_both_backends(ray, local, tmp_path):
    """The same config run on Ray, whose workers solve the policies in directories of their own (they
    share none with the driver), gives the local backend's records trial by trial and its results.json
    but for the timings; the driver keeps the policies Ray solved in its cache."""
    root, here = local
    remote = run_experiment(_config(tmp_path / "ray", backend="ray"), jobs=2, progress=False)
    assert len(remote.records) == 2 * 8
    assert _trials(remote) == _trials(here)
    write_outputs(here, tmp_path / "out-local", figures=False)
    write_outputs(remote, tmp_path / "out-ray", figures=False)
    assert _without_timings(tmp_path / "out-ray" / "results.json") == _without_timings(tmp_path / "out-local" / "results.json")
    assert json.loads((tmp_path / "out-ray" / "results.json").read_text())["backend"] == "ray"
    kept = sorted(p.name for p in (tmp_path / "ray" / "policies").glob("*.npz"))
    assert kept == sorted(p.name for p in (root / "policies").glob("*.npz")) and len(kept) == 3
    assert [origin.startswith("solved") for _, origin, _ in remote.solves] == [True, True, True]


def test_policies_in_the_drivers_cache_are_not_solved_again(ray, local):
    """With the local run's policy directory, Ray takes every policy from the driver's cache, solves
    nothing, and the records stay the same."""
    root, here = local
    again = run_experiment(_config(root, backend="ray"), jobs=2, progress=False)
    assert [origin for _, origin, _ in again.solves] == ["cache"] * 3
    assert _trials(again) == _trials(here)


def _dying_chunk(job, shapes, *policies):
    """The chunk task, except that the first to run kills its worker process (a machine lost mid-run)."""
    from dialog.experiments import cluster

    marker = Path(job[0].policy_dir) / "a-worker-died"
    if not marker.exists():
        marker.write_text("died\n", encoding="utf-8")
        os._exit(1)
    return cluster._chunk_task(job, shapes, *policies)


def test_a_dead_workers_trials_are_rerun_with_the_same_records(ray, local, tmp_path, monkeypatch):
    """The first chunk's worker dies (its process exits): Ray reruns the chunk on another worker and
    the records are those of the local backend."""
    from dialog.experiments import cluster

    root, here = local
    shutil.copytree(root / "policies", tmp_path / "policies")
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # the workers cannot import this test module
    monkeypatch.setattr(cluster, "_chunk_task", _dying_chunk)
    remote = run_experiment(_config(tmp_path, backend="ray"), jobs=2, progress=False, chunk=4)
    assert (tmp_path / "a-worker-died").is_file()
    assert _trials(remote) == _trials(here)


def test_a_sweep_has_the_same_records_and_table_on_both_backends(ray, tmp_path):
    """A 4-point sweep (tau_b x Delta) run locally and on Ray: every point's records agree trial by trial
    (each point's results.json says which backend ran it), sweep.csv is the same file, and on Ray the four points (one model: only manager thresholds differ)
    share each shape's one solve (the same log entry, its seconds included)."""
    # solve_seconds of no other test: the workers have solved nothing for this setting yet
    grid = {"base": {"kb_sizes": "5", "trials": 8, "batches": 2, "agents": ["dual-track"], "solve_seconds": 0.7,
                     "solve_iterations": 8},
            "grid": {"manager.tau_b": [0.3, 0.9], "manager.ef_threshold": [1, 3]}}
    out = {}
    for backend in ("local", "ray"):
        root = tmp_path / backend
        spec = sweep_spec(grid, "s.yaml", str(root))
        out[backend] = (spec, run_sweep(spec, root, backend=backend, jobs=2 if backend == "ray" else 1, progress=False))
        write_sweep(spec, out[backend][1], root)
    (spec, here), (_, remote) = out["local"], out["ray"]
    assert len(spec.points) == 4
    for point in spec.points:
        assert _trials(remote[point.name]) == _trials(here[point.name])
        written = json.loads((tmp_path / "ray" / "points" / point.name / "results.json").read_text(encoding="utf-8"))
        assert written["backend"] == "ray"
    assert (tmp_path / "ray" / "sweep.csv").read_text() == (tmp_path / "local" / "sweep.csv").read_text()
    solves = {remote[p.name].solves for p in spec.points}
    assert len(solves) == 1 and all(origin.startswith("solved") for _, origin, _ in solves.pop())
