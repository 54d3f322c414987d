"""The solver's working form of a POMDP and its initial bounds (private to :mod:`dialog.pomdp.solver`).

Absorbing zero-reward states (every action keeps them, every reward is 0) are cut out: the value of
a belief is then homogeneous in the mass left on the other states, ``V(m * b) = m * V(b)``, because
whatever a policy does there it earns nothing. Beliefs inside the solver are vectors over the kept
states only, unnormalised after a step (their sum is the probability of staying out of the terminal
states and seeing the observation).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from dialog.pomdp.problem import POMDP

__all__: list[str] = []

# Below this probability mass a successor belief counts as impossible.
MASS_EPS = 1e-13


class SolverModel:
    """Matrices of a POMDP restricted to its non-absorbing states, laid out for fast backups.

    Attributes:
        keep: indices (into the POMDP's states) of the states the solver works on.
        n, n_actions, n_obs, gamma: sizes and discount.
        T: per action, the ``n x n`` (sub-stochastic) transition matrix among kept states.
        TT: all ``T[a].T`` stacked, ``(A*n, n)``; ``(TT @ b).reshape(A, n)`` is ``b T_a`` for every a.
        R: rewards ``(A, n)``.
        pair_a, pair_z: the (action, observation) pairs that can lead to a kept state, sorted by action.
        pair_o: ``(L, n)``; row ``p`` is ``O(pair_a[p], ., pair_z[p])`` over the kept states.
        slices: per action, the slice of its pairs in the pair arrays.
        start_mass, start: mass of the initial belief on kept states and the normalised belief.
    """

    def __init__(self, pomdp: POMDP) -> None:
        n_s = pomdp.n_states
        transitions = [sp.csr_array(t, dtype=np.float64) for t in pomdp.transitions]
        rewards = np.asarray(pomdp.rewards, dtype=np.float64)
        obs = np.asarray(pomdp.observation_probs, dtype=np.float64)
        absorbing = np.all(rewards == 0.0, axis=0)
        for t in transitions:
            absorbing &= np.abs(t.diagonal() - 1.0) <= 1e-12
        self.pomdp = pomdp
        self.keep = np.flatnonzero(~absorbing)
        self.absorbing = np.flatnonzero(absorbing)
        self.n_full = n_s
        self.n = int(self.keep.size)
        self.n_actions = pomdp.n_actions
        self.n_obs = pomdp.n_observations
        self.gamma = float(pomdp.discount)
        keep = self.keep
        self.T = [sp.csr_array(t[keep][:, keep]) for t in transitions]
        for t in self.T:
            t.sum_duplicates()
            t.eliminate_zeros()
        self.R = np.ascontiguousarray(rewards[:, keep])
        self.O = np.ascontiguousarray(obs[:, keep, :])
        self.TT = sp.csr_array(sp.vstack([t.T for t in self.T], format="csr")) if self.n else None
        self.deterministic = all(bool(np.all(np.diff(t.indptr) <= 1)) for t in self.T)
        continues = np.array([t.nnz > 0 for t in self.T], dtype=bool)
        pa, pz = np.nonzero((self.O > 0).any(axis=1) & continues[:, None]) if self.n else (np.zeros(0, int),) * 2
        self.pair_a = pa.astype(np.intp)
        self.pair_z = pz.astype(np.intp)
        self.pair_o = np.ascontiguousarray(self.O[pa, :, pz]) if self.n else np.zeros((0, 0))
        bounds = np.searchsorted(self.pair_a, np.arange(self.n_actions + 1))
        self.slices = [slice(int(bounds[a]), int(bounds[a + 1])) for a in range(self.n_actions)]
        start = np.asarray(pomdp.start, dtype=np.float64)[keep]
        self.start_mass = float(start.sum())
        self.start = start / self.start_mass if self.start_mass > 0 else start
        r_max = float(rewards.max()) if rewards.size else 0.0
        r_min = float(rewards.min()) if rewards.size else 0.0
        self.r_max, self.r_min = r_max, r_min

    def successors(self, b: np.ndarray) -> np.ndarray:
        """Unnormalised successor beliefs ``(L, n)`` of ``b`` for every (action, observation) pair."""
        bt = (self.TT @ b).reshape(self.n_actions, self.n)
        return bt[self.pair_a] * self.pair_o

    def to_full(self, vectors: np.ndarray) -> np.ndarray:
        """Alpha vectors over the kept states -> over all states (0 on the absorbing ones)."""
        full = np.zeros((vectors.shape[0], self.n_full))
        full[:, self.keep] = vectors
        return full


def blind_lower_bound(model: SolverModel) -> np.ndarray:
    """The value of always taking one action, per action: ``(A, n)``; each row is a valid alpha vector.

    Solves ``(I - gamma T_a) alpha = R_a`` exactly (sparse LU); discount must be below 1.
    """
    n, gamma = model.n, model.gamma
    eye = sp.identity(n, format="csc")
    out = np.empty((model.n_actions, n))
    for a, t in enumerate(model.T):
        if t.nnz == 0:
            out[a] = model.R[a]
            continue
        if _is_identity(t):
            out[a] = model.R[a] / (1.0 - gamma)
            continue
        out[a] = spla.spsolve(sp.csc_matrix(eye - gamma * t), model.R[a])
    return out


def _is_identity(t: sp.csr_array) -> bool:
    if t.nnz != t.shape[0]:
        return False
    coo = t.tocoo()
    return bool(np.all(coo.row == coo.col) and np.allclose(coo.data, 1.0))


def mdp_values(model: SolverModel, max_iterations: int = 100) -> np.ndarray:
    """Exact optimal Q-values ``(n, A)`` of the fully observable MDP, by policy iteration.

    They bound the POMDP's optimal value from above at every belief (knowing the state never hurts).
    """
    n, n_a, gamma = model.n, model.n_actions, model.gamma
    eye = sp.identity(n, format="csc")
    policy = np.argmax(model.R, axis=0)
    rows = np.arange(n)
    q = np.zeros((n, n_a))
    for _ in range(max_iterations):
        t_pi = sp.vstack([model.T[int(policy[s])][[s]] for s in range(n)], format="csc")
        v = spla.spsolve(sp.csc_matrix(eye - gamma * t_pi), model.R[policy, rows])
        v = np.atleast_1d(v)
        q = model.R.T + gamma * np.column_stack([t @ v for t in model.T])
        improved = np.argmax(q, axis=1)
        stay = q[rows, policy] >= q[rows, improved] - 1e-10
        if stay.all():
            break
        policy = np.where(stay, policy, improved)
    return q


def fast_informed_bound(model: SolverModel, q: np.ndarray, deadline: float, tol: float = 1e-6) -> np.ndarray:
    """Iterate the fast informed bound operator from the MDP Q-values ``q`` until ``deadline`` or ``tol``.

    The operator is monotone and ``q`` is above its fixed point, so every iterate is an upper bound on
    the POMDP's optimal Q-values; stopping early is safe. With deterministic transitions the FIB equals
    the MDP bound and nothing is iterated.
    """
    if model.deterministic or model.n == 0:
        return q
    gamma = model.gamma
    stacks = []
    for a in range(model.n_actions):
        zs = np.flatnonzero((model.O[a] > 0).any(axis=0))
        t = model.T[a]
        if t.nnz == 0 or zs.size == 0:
            stacks.append((zs, None))
            continue
        # rows (z, s): T_a(s, s') * O(a, s', z)
        blocks = [sp.csr_array(t.multiply(model.O[a, :, z][None, :])) for z in zs]
        stacks.append((zs, sp.csr_array(sp.vstack(blocks, format="csr"))))
    q = q.copy()
    while time.perf_counter() < deadline:
        new = model.R.T.copy()
        for a, (zs, stack) in enumerate(stacks):
            if stack is None:
                continue
            best = (stack @ q).max(axis=1).reshape(zs.size, model.n).sum(axis=0)
            new[:, a] += gamma * best
        new = np.minimum(new, q)
        change = float(np.max(q - new)) if q.size else 0.0
        q = new
        if change <= tol:
            break
    return q
