"""The solver on a tiny hand-built dialog POMDP (2 items x 2 recipients) against brute force."""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import pytest
import scipy.sparse as sp

from dialog import POMDP
from dialog.pomdp.solver import PermutationSymmetry, SymmetryError, solve

GAMMA = 0.95
P_WH, P_YN = 0.8, 0.8  # wh-answer and yes/no accuracy
R_WH, R_CONFIRM, R_RIGHT, R_WRONG = -1.5, -1.0, 30.0, -30.0


def tiny_dialog(discount: float = GAMMA) -> POMDP:
    """States (item, recipient) for 2 x 2 plus a terminal state; asks, confirms, reports.

    Observations: item0, item1, rec0, rec1, yes, no, none. A wh-answer names the true value with
    0.8, the other value otherwise; a yes/no answer is right with 0.8; reports go to the terminal.
    """
    states = [(i, r) for i in range(2) for r in range(2)]
    n_s = 5
    actions = ["ask-item", "ask-rec", "conf-item0", "conf-item1", "conf-rec0", "conf-rec1"]
    actions += [f"report-{i}{r}" for i, r in states]
    n_a, n_z = len(actions), 7
    stay = sp.csr_array(np.eye(n_s))
    end = np.zeros((n_s, n_s))
    end[:, 4] = 1.0
    trans = [stay] * 6 + [sp.csr_array(end)] * 4
    obs = np.zeros((n_a, n_s, n_z))
    obs[:, 4, 6] = 1.0  # terminal: none
    rew = np.zeros((n_a, n_s))
    for s, (i, r) in enumerate(states):
        obs[0, s, i], obs[0, s, 1 - i] = P_WH, 1 - P_WH
        obs[1, s, 2 + r], obs[1, s, 3 - r] = P_WH, 1 - P_WH
        for v in range(2):
            p_yes = P_YN if i == v else 1 - P_YN
            obs[2 + v, s, 4], obs[2 + v, s, 5] = p_yes, 1 - p_yes
            p_yes = P_YN if r == v else 1 - P_YN
            obs[4 + v, s, 4], obs[4 + v, s, 5] = p_yes, 1 - p_yes
        obs[6:, s, 6] = 1.0
        rew[0:2, s] = R_WH
        rew[2:6, s] = R_CONFIRM
        for k, target in enumerate(states):
            rew[6 + k, s] = R_RIGHT if target == (i, r) else R_WRONG
    start = np.array([0.25] * 4 + [0.0])
    return POMDP(tuple(f"s{i}{r}" for i, r in states) + ("end",), tuple(actions),
                 ("item0", "item1", "rec0", "rec1", "yes", "no", "none"), tuple(trans), obs, rew,
                 discount, start, terminal=(4,))


def tiny_symmetry() -> PermutationSymmetry:
    """Items may be swapped, and so may recipients (states, confirms, reports, answers alike)."""
    item = np.array([0, 0, 1, 1, -1])
    rec = np.array([0, 1, 0, 1, -1])
    fixed_s = np.array([0, 0, 0, 0, 1])
    a_item = np.array([-1, -1, 0, 1, -1, -1, 0, 0, 1, 1])
    a_rec = np.array([-1, -1, -1, -1, 0, 1, 0, 1, 0, 1])
    fixed_a = np.array([0, 1, 2, 2, 3, 3, 4, 4, 4, 4])
    z_item = np.array([0, 1, -1, -1, -1, -1, -1])
    z_rec = np.array([-1, -1, 0, 1, -1, -1, -1])
    fixed_z = np.array([0, 0, 1, 1, 2, 3, 4])
    return PermutationSymmetry((2, 2), fixed_s, (item, rec), fixed_a, (a_item, a_rec), fixed_z, (z_item, z_rec))


def brute_force_bounds(model: POMDP, depth: int) -> tuple[float, float]:
    """Exhaustive search over all action/observation sequences to ``depth`` at the start belief.

    Leaves get a value known to be below V* (the best blind policy: report now, or ask for ever) or
    above it (30 per unit of mass: knowing the request one would report it at once), so the two
    searches bracket the optimal value.
    """
    n_a = model.n_actions
    T = [t.toarray()[:4, :4] for t in model.transitions]
    O, R = model.observation_probs[:, :4, :], model.rewards[:, :4]

    def leaf_low(b: np.ndarray) -> float:
        report = max(float(R[a] @ b) for a in range(6, 10))
        return max(report, float(b.sum()) * R_CONFIRM / (1 - GAMMA))

    @lru_cache(maxsize=None)
    def value(key: tuple[float, ...], d: int, upper: bool) -> float:
        b = np.array(key)
        if d == 0:
            return R_RIGHT * float(b.sum()) if upper else leaf_low(b)
        best = -np.inf if upper else leaf_low(b)
        for a in range(n_a):
            q = float(R[a] @ b)
            bt = b @ T[a]
            for z in range(7):
                x = bt * O[a, :, z]
                if x.sum() > 1e-15:
                    q += GAMMA * value(tuple(np.round(x, 14)), d - 1, upper)
            best = max(best, q)
        return best

    start = tuple(model.start[:4])
    return value(start, depth, False), value(start, depth, True)


@pytest.fixture(scope="module")
def bracket() -> tuple[float, float]:
    return brute_force_bounds(tiny_dialog(), 15)


def test_brute_force_bracket_is_tight_enough_to_check_against(bracket: tuple[float, float]) -> None:
    """The depth-15 brute-force bracket of V* is narrow (so the next tests say something)."""
    low, high = bracket
    assert low <= high
    assert high - low < 0.1


@pytest.mark.parametrize("use_symmetry", [False, True])
def test_solver_bounds_agree_with_brute_force(bracket: tuple[float, float], use_symmetry: bool) -> None:
    """The solver's interval lies inside the brute-force one widened by the solver's own gap."""
    low, high = bracket
    sym = tiny_symmetry() if use_symmetry else None
    result = solve(tiny_dialog(), time_limit=60.0, precision=0.01, symmetry=sym)
    assert result.lower <= high + 1e-6
    assert result.upper >= low - 1e-6
    assert result.gap < 0.05


def test_solver_policy_asks_first_and_reports_when_sure() -> None:
    """At the uniform start the policy asks; when nearly certain of (1, 0) it reports (1, 0)."""
    policy = solve(tiny_dialog(), time_limit=4.0, precision=0.01).policy
    assert policy.action(np.array([0.25, 0.25, 0.25, 0.25, 0.0])) < 6
    assert policy.action(np.array([0.001, 0.001, 0.997, 0.001, 0.0])) == 6 + 2


def test_symmetry_check_accepts_the_true_symmetry() -> None:
    """The hand-written item/recipient renaming is an exact symmetry of the tiny dialog."""
    tiny_symmetry().verify(tiny_dialog())


def test_symmetry_check_rejects_a_broken_model() -> None:
    """Making one report pay more breaks the symmetry, and solve refuses it with SymmetryError."""
    model = tiny_dialog()
    rewards = model.rewards.copy()
    rewards[6, 0] = 31.0
    broken = POMDP(model.states, model.actions, model.observations, model.transitions,
                   model.observation_probs, rewards, model.discount, model.start, model.terminal)
    with pytest.raises(SymmetryError, match="rewards"):
        solve(broken, time_limit=1.0, symmetry=tiny_symmetry())
