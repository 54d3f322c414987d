"""Bound invariants of the solver on random POMDPs, warm starts and policy extension."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from dialog import AlphaVectorPolicy, POMDP
from dialog.pomdp.evaluate import simulate
from dialog.pomdp.solver import SolverError, extend_policy, solve


def random_pomdp(seed: int, n_s: int = 4, n_a: int = 3, n_z: int = 3, discount: float = 0.9) -> POMDP:
    """A dense random POMDP (rows drawn from a Dirichlet), rewards uniform in [-1, 1]."""
    rng = np.random.default_rng(seed)
    trans = tuple(sp.csr_array(rng.dirichlet(np.ones(n_s), size=n_s)) for _ in range(n_a))
    obs = rng.dirichlet(np.ones(n_z), size=(n_a, n_s))
    rew = rng.uniform(-1, 1, size=(n_a, n_s))
    start = rng.dirichlet(np.ones(n_s))
    return POMDP(tuple(f"s{i}" for i in range(n_s)), tuple(f"a{i}" for i in range(n_a)),
                 tuple(f"z{i}" for i in range(n_z)), trans, obs, rew, discount, start)


def mdp_value(model: POMDP, sweeps: int = 2000) -> np.ndarray:
    """Value iteration on the fully observable MDP (an upper bound on the POMDP value)."""
    v = np.zeros(model.n_states)
    for _ in range(sweeps):
        v = np.max(model.rewards + model.discount * np.stack([t @ v for t in model.transitions]), axis=0)
    return v


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bounds_ordered_and_monotone_over_trials(seed: int) -> None:
    """lower <= upper at every snapshot; lower never falls and upper never rises between snapshots."""
    result = solve(random_pomdp(seed), time_limit=2.0, precision=1e-4)
    lows = np.array([h.lower for h in result.history])
    ups = np.array([h.upper for h in result.history])
    assert len(result.history) >= 2
    assert np.all(lows <= ups + 1e-9)
    assert np.all(np.diff(lows) >= -1e-9)
    assert np.all(np.diff(ups) <= 1e-9)


@pytest.mark.parametrize("seed", [3, 4])
def test_upper_bound_below_mdp_value_and_above_simulated_return(seed: int) -> None:
    """MDP value at the start >= upper bound >= lower bound ~ what the policy earns in simulation."""
    model = random_pomdp(seed)
    result = solve(model, time_limit=2.0, precision=1e-3)
    assert result.upper <= float(mdp_value(model) @ model.start) + 1e-6
    ev = simulate(model, result.policy, sims=4000, seed=seed)
    assert ev.high >= result.lower  # the policy achieves its lower bound (in expectation)
    assert ev.low <= result.upper


def test_discount_one_is_refused() -> None:
    """A discount of 1 has no blind-policy bound; solve says so instead of looping."""
    model = random_pomdp(0, discount=1.0)
    with pytest.raises(SolverError, match="discount"):
        solve(model, time_limit=0.5)


def test_warm_start_from_own_policy_keeps_the_lower_bound() -> None:
    """Re-evaluating a solved policy exactly, with no search at all, gives back its lower bound."""
    model = random_pomdp(5)
    first = solve(model, time_limit=2.0, precision=1e-3)
    again = solve(model, time_limit=20.0, warm_start=first.policy, max_iterations=0)
    assert again.iterations == 0
    assert again.lower >= first.lower - 1e-3


def test_warm_start_with_wrong_vectors_still_gives_a_valid_bound() -> None:
    """Absurd warm-start vectors (+1000 everywhere) are re-evaluated, never trusted: the lower bound
    stays below the MDP value, i.e. below anything achievable."""
    model = random_pomdp(6)
    bogus = AlphaVectorPolicy(np.full((3, model.n_states), 1000.0), np.array([0, 1, 2]), model.n_actions)
    result = solve(model, time_limit=1.0, warm_start=bogus, max_iterations=0)
    assert result.lower <= float(mdp_value(model) @ model.start) + 1e-6


def test_warm_start_on_other_state_space_is_refused() -> None:
    """A warm start with the wrong number of states must go through extend_policy first."""
    model = random_pomdp(7)
    other = AlphaVectorPolicy(np.zeros((1, model.n_states + 1)), np.array([0]), model.n_actions)
    with pytest.raises(SolverError, match="extend_policy"):
        solve(model, warm_start=other)


def test_extend_policy_maps_states_and_actions() -> None:
    """Old state i goes to state_map[i], old action j to action_map[j]; new states get the fill."""
    old = AlphaVectorPolicy(np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([0, 1]), 2)
    new = extend_policy(old, [2, 0], 3, action_map=[1, 3], n_actions=4, fill=-5.0)
    np.testing.assert_array_equal(new.vectors, [[2.0, -5.0, 1.0], [4.0, -5.0, 3.0]])
    np.testing.assert_array_equal(new.actions, [1, 3])
    assert new.n_actions == 4


def test_extend_policy_drops_vectors_of_removed_actions() -> None:
    """A vector whose action no longer exists (-1 in action_map) is left out."""
    old = AlphaVectorPolicy(np.array([[1.0], [2.0]]), np.array([0, 1]), 2)
    new = extend_policy(old, [0], 1, action_map=[-1, 0], n_actions=1)
    np.testing.assert_array_equal(new.vectors, [[2.0]])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_iterative_bounds_stay_on_their_side_at_any_stop(seed: int) -> None:
    """The bounds used when an exact solve would not fit in the time: blind values by iteration stay below
    the exact (LU) blind values, MDP values by iteration stay above policy iteration's exact ones, after
    one sweep and after many; with time enough they meet."""
    import time

    from dialog.pomdp._bounds import blind_by_iteration, mdp_by_iteration
    from dialog.pomdp._compiled import SolverModel, blind_lower_bound, mdp_values

    model = SolverModel(random_pomdp(seed, n_s=6, n_a=3, n_z=2))
    exact_blind, exact_q = blind_lower_bound(model), mdp_values(model)
    for deadline in (time.perf_counter() - 1.0, time.perf_counter() + 5.0):  # stop at once / run to the end
        assert np.all(blind_by_iteration(model, deadline) <= exact_blind + 1e-9)
        assert np.all(mdp_by_iteration(model, deadline) >= exact_q - 1e-9)
    np.testing.assert_allclose(blind_by_iteration(model, time.perf_counter() + 5.0), exact_blind, atol=1e-6)
    np.testing.assert_allclose(mdp_by_iteration(model, time.perf_counter() + 5.0), exact_q, atol=1e-6)


def test_memory_limit_refuses_before_building() -> None:
    """A memory limit below the model's estimate raises SolverTooLargeError naming the sizes."""
    from dialog.pomdp.solver import SolverTooLargeError

    with pytest.raises(SolverTooLargeError, match="4 states, 3 actions, 3 observations"):
        solve(random_pomdp(0), time_limit=1.0, memory_limit=100)
