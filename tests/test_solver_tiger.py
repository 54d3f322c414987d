"""The solver on Tiger against exact value iteration written here (2 states: lines over [0, 1])."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
import scipy.sparse as sp

from dialog import POMDP
from dialog.pomdp.solver import solve


def tiger(discount: float = 0.95) -> POMDP:
    """Kaelbling, Littman & Cassandra's Tiger: listen (-1, 85% right) or open a door (+10 / -100)."""
    keep = sp.csr_array(np.eye(2))
    reset = sp.csr_array(np.full((2, 2), 0.5))
    obs = np.array([[[0.85, 0.15], [0.15, 0.85]], [[0.5, 0.5], [0.5, 0.5]], [[0.5, 0.5], [0.5, 0.5]]])
    rewards = np.array([[-1.0, -1.0], [-100.0, 10.0], [10.0, -100.0]])
    return POMDP(("tiger-left", "tiger-right"), ("listen", "open-left", "open-right"),
                 ("obs-left", "obs-right"), (keep, reset, reset), obs, rewards, discount, np.array([0.5, 0.5]))


def _envelope(vectors: np.ndarray) -> np.ndarray:
    """The vectors (rows (v0, v1), value v0 (1-p) + v1 p) that are maximal on some interval of [0, 1].

    The classic upper-envelope sweep over lines sorted by slope, then cut to [0, 1].
    """
    lines = sorted({(round(v1 - v0, 12), round(v0, 12)) for v0, v1 in vectors})  # (slope, intercept)
    best: dict[float, float] = {}
    for m, c in lines:
        best[m] = max(c, best.get(m, -np.inf))
    stack: list[tuple[float, float]] = []

    def cross(l1: tuple[float, float], l2: tuple[float, float]) -> float:
        return (l1[1] - l2[1]) / (l2[0] - l1[0])

    for line in sorted(best.items()):
        while len(stack) >= 2 and cross(stack[-2], line) <= cross(stack[-2], stack[-1]):
            stack.pop()
        stack.append(line)
    kept = []
    for k, line in enumerate(stack):
        lo = cross(stack[k - 1], line) if k > 0 else -np.inf
        hi = cross(line, stack[k + 1]) if k + 1 < len(stack) else np.inf
        if min(hi, 1.0) - max(lo, 0.0) > 1e-12:
            kept.append((line[1], line[1] + line[0]))
    return np.array(kept)


def _breakpoints(env: np.ndarray) -> np.ndarray:
    slopes, icpt = env[:, 1] - env[:, 0], env[:, 0]
    order = np.argsort(slopes)
    s, c = slopes[order], icpt[order]
    return (c[:-1] - c[1:]) / (s[1:] - s[:-1])


def _cross_sum(env_a: np.ndarray, env_b: np.ndarray) -> np.ndarray:
    """{a + b} pruned: the sum of two envelopes is the envelope whose breakpoints are the union."""
    cuts = np.unique(np.concatenate([[0.0, 1.0], _breakpoints(env_a), _breakpoints(env_b)]))
    cuts = cuts[(cuts >= 0.0) & (cuts <= 1.0)]
    mids = (cuts[:-1] + cuts[1:]) / 2
    beliefs = np.column_stack([1 - mids, mids])
    ia = np.argmax(beliefs @ env_a.T, axis=1)
    ib = np.argmax(beliefs @ env_b.T, axis=1)
    return np.unique(env_a[ia] + env_b[ib], axis=0)


@lru_cache(maxsize=None)
def exact_tiger_value(discount: float, tol: float = 1e-9) -> float:
    """Exact value iteration with pruning after every cross-sum (incremental pruning).

    ``V_{t+1} = prune(union_a prune(R_a + cross-sum_z gamma T_a O_az V_t))``, from ``V_0 = 0``.
    """
    model = tiger(discount)
    T = [t.toarray() for t in model.transitions]
    O, R = model.observation_probs, model.rewards
    gamma_set = np.zeros((1, 2))  # horizon 0; V_t -> V* at rate discount^t
    prev = -np.inf
    for _ in range(2000):
        candidates = []
        for a in range(3):
            # per observation: the projected vectors gamma T_a diag(O_az) alpha (an envelope again)
            projected = [_envelope(discount * (T[a] @ (O[a, :, z][:, None] * gamma_set.T)).T) for z in range(2)]
            candidates.append(_cross_sum(projected[0], projected[1]) + R[a][None, :])
        gamma_set = _envelope(np.vstack(candidates))
        value = float(np.max(gamma_set @ np.array([0.5, 0.5])))
        if abs(value - prev) < tol:
            break
        prev = value
    return value


@pytest.fixture(scope="module")
def exact_value() -> float:
    return exact_tiger_value(0.95, tol=1e-8)


def test_exact_value_iteration_reproduces_published_tiger_value(exact_value: float) -> None:
    """Our independent exact VI gives Tiger's known optimum (about 19.37 at gamma 0.95, uniform start)."""
    assert exact_value == pytest.approx(19.37, abs=0.01)


def test_solver_brackets_and_reaches_exact_tiger_value(exact_value: float) -> None:
    """Lower <= exact optimum <= upper, and the gap closes to the requested precision."""
    result = solve(tiger(), time_limit=60.0, precision=1e-3)
    assert result.converged
    assert result.lower <= exact_value + 1e-6
    assert result.upper >= exact_value - 1e-6
    assert result.upper - result.lower <= 1e-3 + 1e-9


def test_policy_value_at_start_is_the_reported_lower_bound() -> None:
    """The returned alpha vectors achieve exactly the reported lower bound at the start belief."""
    result = solve(tiger(), time_limit=30.0, precision=1e-2)
    assert result.policy.value(np.array([0.5, 0.5])) == pytest.approx(result.lower, abs=1e-9)
    assert result.n_vectors == result.policy.vectors.shape[0]


def test_tiger_policy_listens_at_uniform_and_opens_when_sure() -> None:
    """At the uniform belief the optimal action is listening; when sure the tiger is left, open right."""
    policy = solve(tiger(), time_limit=30.0, precision=1e-3).policy
    assert policy.action(np.array([0.5, 0.5])) == 0
    assert policy.action(np.array([0.99, 0.01])) == 2
    assert policy.action(np.array([0.01, 0.99])) == 1
