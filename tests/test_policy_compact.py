"""The compact form of a symmetric solve's policy: canonical vectors and the renamings that unfold them.

The policy cache and the shipped files write it instead of the unfolded vectors. The policy read back
must be the same policy: the same value (within 1e-12) and the same action at every belief, checked
here on random beliefs of several concentrations and on beliefs of simulated dialogs, at a small and a
medium domain. Files of the older plain layout are still read; a file of an unknown format is solved
again, never an error. The SARSOP ``.policy`` XML still holds the explicit vectors and reads back.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from dialog.model import build_dialog_model, synthetic_requests
from dialog.pomdp.belief import update
from dialog.pomdp.cache import cached_policy, get_or_solve, policy_path, ship_policy, shipped_policy, store_policy
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.policyfile import read_policy
from dialog.pomdp.solver import solve


@pytest.fixture(scope="module", params=[(3, 8), (5, 12)], ids=["3x3", "5x5"])
def solved(request):
    """A counted solve (as the agent's) of an n x n dialog domain: (pomdp, policy)."""
    n, iterations = request.param
    pomdp = build_dialog_model(synthetic_requests(n, n)).pomdp
    return pomdp, solve(pomdp, max_iterations=iterations).policy


def _reachable(pomdp, policy: AlphaVectorPolicy, runs: int = 40, steps: int = 12, seed: int = 3) -> np.ndarray:
    """Beliefs of seeded simulated dialogs that follow ``policy`` from the start belief."""
    rng = np.random.default_rng(seed)
    start = np.asarray(pomdp.start, dtype=np.float64)
    out = []
    for _ in range(runs):
        b, s = start.copy(), int(rng.choice(pomdp.n_states, p=start))
        for _ in range(steps):
            out.append(b)
            a = policy.action(b)
            row = np.asarray(pomdp.transitions[a][[s]].todense()).ravel()
            if row.sum() <= 0:
                break
            s = int(rng.choice(pomdp.n_states, p=row / row.sum()))
            o = pomdp.observation_probs[a, s]
            z = int(rng.choice(o.size, p=o / o.sum()))
            try:
                b = update(pomdp, b, a, z)
            except ValueError:  # a run that reached a terminal state
                break
    return np.array(out)


def _random(n_states: int, seed: int = 5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.vstack([rng.dirichlet(np.full(n_states, c), size=300) for c in (0.05, 0.3, 1.0, 5.0)])


def _assert_same_policy(pomdp, ours: AlphaVectorPolicy, reference: AlphaVectorPolicy) -> None:
    beliefs = np.vstack([_random(pomdp.n_states), _reachable(pomdp, reference)])
    assert beliefs.shape[0] > 1200
    for b in beliefs:
        assert abs(ours.value(b) - reference.value(b)) <= 1e-12
        assert ours.action(b) == reference.action(b)


def test_a_symmetric_solve_has_a_compact_form_that_expands_bit_for_bit(solved) -> None:
    """The solver's compact form expands to exactly its unfolded vectors, from far fewer base vectors."""
    _, policy = solved
    rv = policy.renamed
    assert rv is not None
    assert np.array_equal(rv.expand(), policy.vectors)
    assert rv.base.shape[0] < policy.vectors.shape[0] / 3
    assert np.unique(rv.base_index).size == rv.base.shape[0]  # only base vectors that are used


def test_the_cached_policy_acts_and_values_as_the_solved_one(solved, tmp_path: Path) -> None:
    """Stored compactly and read back, the policy has the same value and action at random and reachable beliefs."""
    pomdp, policy = solved
    path = store_policy(pomdp, policy, tmp_path)
    with np.load(path.with_suffix(".npz")) as data:
        assert int(data["format"]) == 2 and "vectors" not in data
        assert data["base"].shape[0] == policy.renamed.base.shape[0]
    back = cached_policy(pomdp, tmp_path)
    assert back is not None and back.renamed is not None
    assert np.array_equal(back.actions, policy.actions)
    _assert_same_policy(pomdp, back, policy)


def test_the_compact_file_is_smaller_than_the_plain_one(solved, tmp_path: Path) -> None:
    """The compact .npz is smaller than the plain layout of the same vectors (8 bytes per entry)."""
    pomdp, policy = solved
    path = store_policy(pomdp, policy, tmp_path)
    assert path.with_suffix(".npz").stat().st_size < policy.vectors.nbytes / 4


def test_the_policy_xml_still_holds_every_vector_and_reads_back(solved, tmp_path: Path) -> None:
    """The cache's SARSOP .policy file has the explicit unfolded vectors; read back it acts the same."""
    pomdp, policy = solved
    path = store_policy(pomdp, policy, tmp_path)
    xml = read_policy(path, pomdp=pomdp)
    assert xml.vectors.shape == policy.vectors.shape
    assert np.array_equal(xml.actions, policy.actions)
    _assert_same_policy(pomdp, xml, policy)


def test_a_plain_npz_of_the_older_layout_is_still_read(solved, tmp_path: Path) -> None:
    """An .npz with ``vectors`` and ``actions`` (the layout before the compact form) loads as before."""
    pomdp, policy = solved
    path = store_policy(pomdp, policy, tmp_path)
    np.savez(path.with_suffix(".npz"), vectors=policy.vectors, actions=policy.actions)
    back = cached_policy(pomdp, tmp_path)
    assert back is not None and back.renamed is None
    assert np.array_equal(back.vectors, policy.vectors) and np.array_equal(back.actions, policy.actions)


def test_a_policy_without_a_compact_form_is_stored_plain(solved, tmp_path: Path) -> None:
    """A policy that has no compact form (e.g. read from a .policy file) is written in the plain layout."""
    pomdp, policy = solved
    plain = dataclasses.replace(policy, renamed=None)
    path = store_policy(pomdp, plain, tmp_path)
    with np.load(path.with_suffix(".npz")) as data:
        assert "vectors" in data and "format" not in data
    assert np.array_equal(cached_policy(pomdp, tmp_path).vectors, policy.vectors)


def test_an_npz_of_an_unknown_format_is_solved_again(solved, tmp_path: Path) -> None:
    """A cached .npz of a format this version does not know is never an error: with its XML gone, the
    model is solved again and the file replaced."""
    pomdp, policy = solved
    path = store_policy(pomdp, policy, tmp_path)
    np.savez(path.with_suffix(".npz"), format=np.asarray(99), base=policy.vectors)
    assert np.array_equal(cached_policy(pomdp, tmp_path).vectors, policy.vectors)  # the XML stands in
    path.unlink()
    calls = []

    def solve_fn(p, warm_start=None):
        calls.append(1)
        return policy

    got = get_or_solve(pomdp, tmp_path, solve_fn)
    assert calls == [1] and got.origin.startswith("solved")
    assert cached_policy(pomdp, tmp_path) is not None


def test_a_broken_compact_file_is_not_used(solved, tmp_path: Path) -> None:
    """A compact .npz whose indices point outside its tables is ignored (the XML is read instead)."""
    pomdp, policy = solved
    path = store_policy(pomdp, policy, tmp_path)
    with np.load(path.with_suffix(".npz")) as data:
        arrays = dict(data)
    arrays["base_index"] = arrays["base_index"] + arrays["base"].shape[0]
    np.savez(path.with_suffix(".npz"), **arrays)
    back = cached_policy(pomdp, tmp_path)
    assert back is not None and back.renamed is None  # read from the XML
    assert np.array_equal(back.vectors, policy.vectors)


def test_shipped_compact_and_plain_files_read_back_exactly(solved, tmp_path: Path) -> None:
    """ship_policy writes the compact form when there is one and the older layout otherwise; both read back."""
    pomdp, policy = solved
    ship_policy(pomdp, policy, tmp_path / "compact", "r")
    ship_policy(pomdp, dataclasses.replace(policy, renamed=None), tmp_path / "plain", "r")
    for where in ("compact", "plain"):
        back = shipped_policy(pomdp, tmp_path / where, "r")
        assert back is not None, where
        assert np.array_equal(back.vectors, policy.vectors) and np.array_equal(back.actions, policy.actions)
    assert shipped_policy(pomdp, tmp_path / "compact", "other recipe") is None
    compact = (tmp_path / "compact" / f"{pomdp.fingerprint()}.npz").stat().st_size
    plain = (tmp_path / "plain" / f"{pomdp.fingerprint()}.npz").stat().st_size
    assert compact < plain


def test_a_timed_solve_at_6x6_reads_back_the_same(tmp_path: Path) -> None:
    """A timed solve (thousands of unfolded vectors) goes through the cache to the same policy."""
    pomdp = build_dialog_model(synthetic_requests(6, 6)).pomdp
    policy = solve(pomdp, time_limit=2.0).policy
    assert policy.renamed is not None
    store_policy(pomdp, policy, tmp_path)
    back = cached_policy(pomdp, tmp_path)
    assert np.array_equal(back.vectors, policy.vectors) and np.array_equal(back.actions, policy.actions)
    _assert_same_policy(pomdp, back, policy)
    assert policy_path(pomdp, tmp_path).with_suffix(".npz").stat().st_size < policy.vectors.nbytes / 4


def test_a_solve_without_symmetry_has_no_compact_form() -> None:
    """Without the symmetry there is nothing to unfold: the policy's vectors are written as they are."""
    pomdp = build_dialog_model(synthetic_requests(2, 2)).pomdp
    assert solve(pomdp, max_iterations=3, symmetry=None).policy.renamed is None


def test_a_compact_file_with_a_renaming_out_of_range_is_not_used(solved, tmp_path: Path) -> None:
    """A renaming that names a value the slot does not have makes the .npz unusable (the XML is read)."""
    pomdp, policy = solved
    path = store_policy(pomdp, policy, tmp_path)
    with np.load(path.with_suffix(".npz")) as data:
        arrays = dict(data)
    arrays["renamings"] = arrays["renamings"].copy()
    arrays["renamings"][0, 0] = -1
    np.savez(path.with_suffix(".npz"), **arrays)
    back = cached_policy(pomdp, tmp_path)
    assert back is not None and back.renamed is None
    assert np.array_equal(back.vectors, policy.vectors)
