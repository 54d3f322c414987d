"""Belief update, entropy, entropy fluctuation and the one-step lookahead."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dialog.pomdp.belief import BeliefError, entropy, entropy_fluctuation, lookahead_action, marginal, uniform, update
from dialog.model import build_dialog_model, synthetic_requests
from dialog.pomdp.policy import AlphaVectorPolicy
from kb import Request

M22 = build_dialog_model(synthetic_requests(2, 2))


def test_update_after_wh_answer():
    """Uniform 2x2, ask item, hear item1: 0.8*0.25 vs 0.2*0.25 per state -> 0.4, 0.4, 0.1, 0.1, 0."""
    b = update(M22.pomdp, M22.uniform_belief(), M22.ask("item"), M22.value_observation("item", "item1"))
    assert b.tolist() == pytest.approx([0.4, 0.4, 0.1, 0.1, 0.0])


def test_update_after_two_confirmations():
    """Two yes to person1 from uniform: person1 states get 0.64/(2*0.64+2*0.04) each."""
    p = M22.pomdp
    a = M22.confirm("recipient", "person1")
    b = update(p, update(p, M22.uniform_belief(), a, M22.yes), a, M22.yes)
    expected = 0.64 / (2 * 0.64 + 2 * 0.04)
    assert b[M22.state_index(Request("delivery", "item2", "person1"))] == pytest.approx(expected)


def test_report_moves_belief_to_terminal():
    """After a report, all mass is on the terminal state."""
    b = update(M22.pomdp, M22.uniform_belief(), M22.report(Request("delivery", "item1", "person1")), M22.none)
    assert b.tolist() == [0.0, 0.0, 0.0, 0.0, 1.0]


def test_zero_likelihood_raises():
    """A yes after a report cannot happen: BeliefError (a ValueError), not a zero belief."""
    with pytest.raises(BeliefError, match="zero likelihood"):
        update(M22.pomdp, M22.uniform_belief(), M22.report(Request("delivery", "item1", "person1")), M22.yes)
    assert issubclass(BeliefError, ValueError)


def test_update_does_not_change_its_argument():
    """The input belief stays as it was."""
    b = M22.uniform_belief()
    update(M22.pomdp, b, M22.ask("item"), M22.value_observation("item", "item1"))
    assert b.tolist() == [0.25, 0.25, 0.25, 0.25, 0.0]


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0.0, 1.0), min_size=5, max_size=5).filter(lambda w: sum(w[:4]) > 1e-3),
    st.integers(0, 9),
    st.integers(0, 7),
)
def test_updated_belief_is_a_distribution(weights, action, observation):
    """Any successful update gives a non-negative vector summing to one."""
    b = np.array(weights) / sum(weights)
    try:
        out = update(M22.pomdp, b, action, observation)
    except BeliefError:
        return
    assert out.min() >= 0.0
    assert out.sum() == pytest.approx(1.0)


def test_entropy_values():
    """H(uniform(4)) = ln 4, H(point) = 0, H(0.5, 0.5, 0) = ln 2."""
    assert entropy(uniform(4)) == pytest.approx(math.log(4))
    assert entropy(np.array([0.0, 1.0])) == 0.0
    assert entropy(np.array([0.5, 0.5, 0.0])) == pytest.approx(math.log(2))


@pytest.mark.parametrize(
    ("h", "expected"),
    [
        ((1.0, 2.0, 1.5), True),  # middle highest
        ((2.0, 1.0, 1.5), True),  # middle lowest
        ((1.0, 1.5, 2.0), False),  # rising
        ((2.0, 1.5, 1.0), False),  # falling
        ((1.0, 1.0, 2.0), False),  # flat then rising: a zero difference is no turn
        ((1.0, 2.0, 2.0), False),  # rising then flat
    ],
)
def test_entropy_fluctuation_table(h, expected):
    """f is true exactly when the middle entropy is strictly the highest or lowest."""
    assert entropy_fluctuation(*h) is expected


def test_marginal_sums_by_label():
    """Labels -1 are left out; other labels collect their states' mass."""
    out = marginal(np.array([0.1, 0.2, 0.3, 0.4]), np.array([0, 1, 0, -1]), 3)
    assert out.tolist() == pytest.approx([0.4, 0.2, 0.0])


def test_model_marginal():
    """After hearing item1 the item marginal is 0.8 / 0.2."""
    b = update(M22.pomdp, M22.uniform_belief(), M22.ask("item"), M22.value_observation("item", "item1"))
    assert M22.marginal(b, "item") == pytest.approx({"item1": 0.8, "item2": 0.2})


def test_lookahead_reports_when_certain():
    """With a zero value function and certainty, the report of the true request (+30) beats every question."""
    policy = AlphaVectorPolicy(np.zeros((1, 5)), np.array([0]), M22.pomdp.n_actions)
    req = Request("delivery", "item2", "person2")
    b = np.zeros(5)
    b[M22.state_index(req)] = 1.0
    assert lookahead_action(M22.pomdp, policy, b) == M22.report(req)


def test_lookahead_asks_when_values_reward_information():
    """If the future value is +30 in every state, a cheap question (-1 now) beats a -30 expected report at uniform."""
    policy = AlphaVectorPolicy(np.array([[30.0, 30.0, 30.0, 30.0, 0.0]]), np.array([0]), M22.pomdp.n_actions)
    a = lookahead_action(M22.pomdp, policy, M22.uniform_belief())
    assert M22.action_info[a].kind == "confirm"
