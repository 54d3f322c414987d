"""A counted solve (max_iterations) gives the same policy every time, so experiments repeat exactly."""

from __future__ import annotations

import numpy as np

from dialog.experiments.runner import ExperimentConfig, run_experiment
from dialog.model import build_dialog_model, synthetic_requests
from dialog.model import dialog_symmetry
from dialog.pomdp.solver import solve


def test_counted_solve_is_repeatable() -> None:
    """Two solves of a 3 x 3 dialog model with the same trial count return identical vectors and actions."""
    model = build_dialog_model(synthetic_requests(3, 3))
    first, second = (
        solve(model.pomdp, time_limit=120, max_iterations=8, symmetry=dialog_symmetry(model)) for _ in range(2)
    )
    assert first.iterations == second.iterations == 8
    assert np.array_equal(first.policy.vectors, second.policy.vectors)
    assert np.array_equal(first.policy.actions, second.policy.actions)
    assert first.lower <= first.upper


def test_experiment_repeats_with_fresh_policy_caches(tmp_path) -> None:
    """The same command in two fresh output directories (each solving its own policies) gives the same trials."""
    runs = []
    for name in ("a", "b"):
        config = ExperimentConfig(trials=6, sizes=((2, 2),), batches=2, agents=("dual-track",),
                                  policy_dir=str(tmp_path / name), solve_iterations=6, seed=3)
        records = run_experiment(config, jobs=1, progress=False).records
        # everything but the wall-clock time a trial took
        runs.append([{k: v for k, v in r.to_json().items() if k != "seconds"} for r in records])
    assert runs[0] == runs[1]
