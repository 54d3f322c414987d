"""The Ray backend gives the local backend's records, trial by trial, for an experiment and for a sweep.

A local Ray of 2 CPUs is started once for the module. The tests need the ``ray`` package (the ray
extra); without it they are skipped saying so, except when ``CCGDIALOG_REQUIRE_RAY=1`` (``.ci/run``
sets it), when they fail. The domain is the tiny 2 x 2 one (|KB| = 5).
"""

from __future__ import annotations

import json
import os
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


def test_an_experiment_has_the_same_records_on_both_backends(ray, tmp_path):
    """The same config run locally and on Ray, each solving its policies in a cache of its own (the
    workers share no directory with the driver), gives the same records trial by trial and the same
    results.json but for the timings; the driver keeps the policies Ray solved in its cache."""
    local = run_experiment(_config(tmp_path / "local"), jobs=1, progress=False)
    remote = run_experiment(_config(tmp_path / "ray", backend="ray"), jobs=2, progress=False)
    assert len(remote.records) == 2 * 8
    assert _trials(remote) == _trials(local)
    write_outputs(local, tmp_path / "out-local", figures=False)
    write_outputs(remote, tmp_path / "out-ray", figures=False)
    assert _without_timings(tmp_path / "out-ray" / "results.json") == _without_timings(tmp_path / "out-local" / "results.json")
    assert json.loads((tmp_path / "out-ray" / "results.json").read_text())["backend"] == "ray"
    kept = sorted(p.name for p in (tmp_path / "ray" / "policies").glob("*.npz"))
    assert kept == sorted(p.name for p in (tmp_path / "local" / "policies").glob("*.npz")) and len(kept) == 3
    assert [origin.startswith("solved") for _, origin, _ in remote.solves] == [True, True, True]


def test_a_second_run_takes_the_policies_from_the_drivers_cache(ray, tmp_path):
    """Run again with the same policy directory, Ray solves nothing and the records stay the same."""
    first = run_experiment(_config(tmp_path, backend="ray"), jobs=2, progress=False)
    second = run_experiment(_config(tmp_path, backend="ray"), jobs=2, progress=False)
    assert [origin for _, origin, _ in second.solves] == ["cache"] * 3
    assert _trials(second) == _trials(first)


def test_points_of_one_model_share_one_solve(ray, tmp_path):
    """Two experiments whose models are the same (they differ in a manager threshold only) get each
    shape's policy from one solve task: the same log entry, seconds included."""
    from dialog.experiments.cluster import run_on_ray

    # solve_seconds of no other test: the workers have solved nothing for this setting yet
    a = _config(tmp_path, solve_seconds=0.7, manager_overrides=(("tau_b", 0.5),))
    b = _config(tmp_path, solve_seconds=0.7, manager_overrides=(("tau_b", 0.9),))
    ra, rb = run_on_ray([a, b], progress=False)
    assert ra.solves == rb.solves
    assert all(origin.startswith("solved") for _, origin, _ in ra.solves)
    assert ra.config == a and rb.config == b


def test_a_sweep_has_the_same_records_and_table_on_both_backends(ray, tmp_path):
    """A 4-point sweep (tau_b x Delta) run locally and on Ray: every point's records agree trial by trial,
    and sweep.csv is the same file."""
    grid = {"base": {"kb_sizes": "5", "trials": 8, "batches": 2, "agents": ["dual-track"], "solve_seconds": 0.5,
                     "solve_iterations": 8},
            "grid": {"manager.tau_b": [0.3, 0.9], "manager.ef_threshold": [1, 3]}}
    out = {}
    for backend in ("local", "ray"):
        root = tmp_path / backend
        spec = sweep_spec(grid, "s.yaml", str(root))
        out[backend] = (spec, run_sweep(spec, root, backend=backend, jobs=2 if backend == "ray" else 1, progress=False))
        write_sweep(spec, out[backend][1], root)
    (spec, local), (_, remote) = out["local"], out["ray"]
    assert len(spec.points) == 4
    for point in spec.points:
        assert _trials(remote[point.name]) == _trials(local[point.name])
    assert (tmp_path / "ray" / "sweep.csv").read_text() == (tmp_path / "local" / "sweep.csv").read_text()
