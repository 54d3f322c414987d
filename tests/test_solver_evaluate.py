"""Monte-Carlo evaluation of policies: exact cases, seeding, intervals."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
import scipy.sparse as sp

from dialog import AlphaVectorPolicy, POMDP
from dialog.pomdp.evaluate import simulate
from test_solver_tiger import exact_tiger_value, tiger


def one_state(reward: float = 1.0, discount: float = 0.9) -> POMDP:
    """One state, one action, one observation, a fixed reward per step."""
    return POMDP(("s",), ("a",), ("z",), (sp.csr_array(np.eye(1)),), np.ones((1, 1, 1)),
                 np.array([[reward]]), discount, np.array([1.0]))


def coin_report() -> POMDP:
    """Two equally likely states and one action: report 'heads' (+1 if heads, -1 if tails), then end."""
    end = np.zeros((3, 3))
    end[:, 2] = 1.0
    return POMDP(("heads", "tails", "end"), ("report-heads",), ("none",), (sp.csr_array(end),),
                 np.ones((1, 3, 1)), np.array([[1.0, -1.0, 0.0]]), 0.95, np.array([0.5, 0.5, 0.0]),
                 terminal=(2,))


def constant_policy(model: POMDP, action: int) -> AlphaVectorPolicy:
    return AlphaVectorPolicy(np.zeros((1, model.n_states)), np.array([action]), model.n_actions)


def test_constant_reward_gives_the_geometric_sum_exactly() -> None:
    """Reward 1 per step for 10 steps at discount 0.9: (1 - 0.9^10) / 0.1, no spread, 10 turns."""
    model = one_state()
    ev = simulate(model, constant_policy(model, 0), sims=50, seed=0, max_steps=10)
    assert ev.mean == pytest.approx((1 - 0.9**10) / 0.1)
    assert ev.std == pytest.approx(0.0, abs=1e-12)
    assert ev.mean_turns == 10
    assert ev.success_rate is None
    assert ev.mean_undiscounted == pytest.approx(10.0)


def test_report_ends_the_run_and_success_is_the_share_of_right_reports() -> None:
    """A blind report ends after one turn; it is right half the time (binomial 3-sigma band)."""
    model = coin_report()
    n = 4000
    ev = simulate(model, constant_policy(model, 0), sims=n, seed=3)
    assert ev.mean_turns == 1
    assert ev.success_rate is not None and abs(ev.success_rate - 0.5) < 3 * np.sqrt(0.25 / n)
    assert ev.low <= 0.0 <= ev.high or abs(ev.mean) < 4 * ev.std / np.sqrt(n)


def test_equal_seeds_give_equal_results_and_other_seeds_differ() -> None:
    """Runs draw only from the seeded generator."""
    model = coin_report()
    policy = constant_policy(model, 0)
    assert simulate(model, policy, sims=500, seed=7) == simulate(model, policy, sims=500, seed=7)
    assert simulate(model, policy, sims=500, seed=7).mean != simulate(model, policy, sims=500, seed=8).mean


def test_listening_for_ever_on_tiger_costs_the_geometric_sum() -> None:
    """Tiger, always listen, 50 steps: -(1 - 0.95^50) / 0.05 in every run."""
    model = tiger()
    ev = simulate(model, constant_policy(model, 0), sims=20, seed=0, max_steps=50)
    assert ev.mean == pytest.approx(-(1 - 0.95**50) / 0.05)


@lru_cache(maxsize=None)
def _optimal_tiger_policy() -> AlphaVectorPolicy:
    from dialog.pomdp.solver import solve

    return solve(tiger(), time_limit=30.0, precision=1e-3).policy


@pytest.mark.parametrize("lookahead", [False, True])
def test_optimal_tiger_policy_simulates_to_the_exact_value(lookahead: bool) -> None:
    """The simulated mean of the optimal policy is within 4 standard errors of the exact 19.37."""
    model = tiger()
    sims = 3000 if not lookahead else 1000
    ev = simulate(model, _optimal_tiger_policy(), sims=sims, seed=11, max_steps=150, lookahead=lookahead)
    exact = exact_tiger_value(0.95, tol=1e-8)
    assert abs(ev.mean - exact) < 4 * ev.std / np.sqrt(sims)
    assert ev.low < ev.mean < ev.high


def test_ending_on_positive_reward_stops_at_the_first_reward() -> None:
    """With end_on_positive_reward a +1-per-step run ends after one turn and counts as a success."""
    model = one_state()
    ev = simulate(model, constant_policy(model, 0), sims=10, seed=0, max_steps=10, end_on_positive_reward=True)
    assert ev.mean == pytest.approx(1.0)
    assert ev.mean_turns == 1
    assert ev.success_rate == 1.0


def test_policy_for_another_model_is_refused() -> None:
    """A policy over 3 states cannot run on a 1-state model."""
    model = one_state()
    with pytest.raises(ValueError, match="states"):
        simulate(model, constant_policy(coin_report(), 0), sims=10, seed=0)
