"""The policy cache: a known model is loaded, not solved again."""

from __future__ import annotations

import time

import numpy as np

from dialog.pomdp.cache import cached_policy, get_or_solve, policy_path
from dialog.model import build_dialog_model, synthetic_requests
from dialog.pomdp.policy import AlphaVectorPolicy


class CountingSolver:
    """A stub solve function that returns a fixed policy and counts its calls."""

    def __init__(self) -> None:
        self.calls = 0
        self.warm = []

    def __call__(self, pomdp, warm_start=None):
        self.calls += 1
        self.warm.append(warm_start)
        vectors = np.arange(pomdp.n_states * 2, dtype=float).reshape(2, pomdp.n_states)
        return AlphaVectorPolicy(vectors, np.array([0, 1]), pomdp.n_actions)


def test_second_call_loads_from_cache(tmp_path):
    """The first call solves and stores; the second loads the same vectors without solving."""
    pomdp = build_dialog_model(synthetic_requests(3, 3)).pomdp
    solver = CountingSolver()
    first = get_or_solve(pomdp, tmp_path, solver)
    t0 = time.perf_counter()
    second = get_or_solve(pomdp, tmp_path, solver)
    elapsed = time.perf_counter() - t0
    assert solver.calls == 1
    assert not first.from_cache and second.from_cache
    assert np.array_equal(second.policy.vectors, first.policy.vectors)
    assert second.path == tmp_path / "policies" / f"{pomdp.fingerprint()}.policy"
    assert elapsed < 1.0  # generous: loading is milliseconds; a solve would be the stub anyway


def test_different_model_is_a_miss(tmp_path):
    """A model with other parameters has another fingerprint and is solved on its own."""
    solver = CountingSolver()
    get_or_solve(build_dialog_model(synthetic_requests(2, 2)).pomdp, tmp_path, solver)
    get_or_solve(build_dialog_model(synthetic_requests(2, 2), {"discount": 0.9}).pomdp, tmp_path, solver)
    assert solver.calls == 2


def test_warm_start_passed_on_miss(tmp_path):
    """The warm start reaches the solve function on a miss."""
    pomdp = build_dialog_model(synthetic_requests(2, 2)).pomdp
    warm = AlphaVectorPolicy(np.zeros((1, pomdp.n_states)), np.array([0]), pomdp.n_actions)
    solver = CountingSolver()
    get_or_solve(pomdp, tmp_path, solver, warm_start=warm)
    assert solver.warm == [warm]


def test_corrupt_cache_file_is_solved_again(tmp_path):
    """A broken cached file is ignored, solved again and replaced by a readable one."""
    pomdp = build_dialog_model(synthetic_requests(2, 2)).pomdp
    path = policy_path(pomdp, tmp_path)
    path.parent.mkdir(parents=True)
    path.write_text("<Policy><AlphaVector")
    solver = CountingSolver()
    out = get_or_solve(pomdp, tmp_path, solver)
    assert solver.calls == 1 and not out.from_cache
    assert cached_policy(pomdp, tmp_path) is not None


def test_default_workspace_used(tmp_path, monkeypatch):
    """Without a workspace argument the cache lives in the default workspace."""
    monkeypatch.setenv("CCGDIALOG_WORKSPACE", str(tmp_path / "ws"))
    pomdp = build_dialog_model(synthetic_requests(2, 2)).pomdp
    out = get_or_solve(pomdp, solve_fn=CountingSolver())
    assert out.path.parent == tmp_path / "ws" / "policies"


def test_binary_copy_used_and_xml_fallback(tmp_path):
    """The .npz copy is read when present; without it the XML policy gives the same vectors."""
    pomdp = build_dialog_model(synthetic_requests(2, 2)).pomdp
    first = get_or_solve(pomdp, tmp_path, CountingSolver())
    npz = first.path.with_suffix(".npz")
    assert npz.is_file()
    npz.unlink()
    solver = CountingSolver()
    again = get_or_solve(pomdp, tmp_path, solver)
    assert again.from_cache and solver.calls == 0
    assert np.array_equal(again.policy.vectors, first.policy.vectors)


def test_broken_binary_copy_falls_back_to_xml(tmp_path):
    """A damaged .npz is ignored and the XML policy is read instead."""
    pomdp = build_dialog_model(synthetic_requests(2, 2)).pomdp
    first = get_or_solve(pomdp, tmp_path, CountingSolver())
    first.path.with_suffix(".npz").write_bytes(b"not a zip file")
    again = get_or_solve(pomdp, tmp_path, CountingSolver())
    assert again.from_cache
    assert np.array_equal(again.policy.vectors, first.policy.vectors)


def test_truncated_binary_copy_falls_back_to_xml(tmp_path):
    """A .npz cut short by a crash (zip magic, no content) is ignored too."""
    pomdp = build_dialog_model(synthetic_requests(2, 2)).pomdp
    first = get_or_solve(pomdp, tmp_path, CountingSolver())
    npz = first.path.with_suffix(".npz")
    npz.write_bytes(npz.read_bytes()[:40])
    again = get_or_solve(pomdp, tmp_path, CountingSolver())
    assert again.from_cache and np.array_equal(again.policy.vectors, first.policy.vectors)
