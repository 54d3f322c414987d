"""The POMDP value shared by models, file formats, solvers and the dialog manager."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import scipy.sparse as sp

from dialog.pomdp.errors import POMDPError

__all__ = ["BeliefModel", "POMDP", "POMDPError"]


class BeliefModel(Protocol):
    """What belief tracking and the one-step lookahead read of a model: a dense :class:`POMDP`, or a
    model too large for dense arrays that computes the same numbers per action
    (``dialog.model.ImplicitDialogPOMDP``)."""

    @property
    def n_states(self) -> int: ...
    @property
    def n_actions(self) -> int: ...
    @property
    def n_observations(self) -> int: ...

    @property
    def states(self) -> tuple[str, ...]: ...
    @property
    def actions(self) -> tuple[str, ...]: ...
    @property
    def observations(self) -> tuple[str, ...]: ...
    @property
    def transitions(self) -> tuple[sp.csr_array, ...]: ...
    @property
    def discount(self) -> float: ...

    def likelihood(self, action: int, observation: int) -> np.ndarray: ...
    def observation_block(self, action: int) -> tuple[np.ndarray, np.ndarray]: ...
    def observation_row(self, action: int, state: int) -> tuple[np.ndarray, np.ndarray]: ...
    def reward_rows(self, actions: np.ndarray | list[int]) -> np.ndarray: ...


@dataclass(frozen=True, eq=False, slots=True)
class POMDP:
    """A finite discrete POMDP with names for its states, actions and observations.

    Attributes:
        states, actions, observations: names, in index order.
        transitions: one ``|S| x |S|`` sparse matrix per action; ``transitions[a][s, s2]`` is
            ``P(s2 | s, a)``; every row sums to 1.
        observation_probs: array ``(|A|, |S|, |Z|)``; ``observation_probs[a, s2, z]`` is
            ``P(z | a, s2)`` for the state ``s2`` reached; every ``[a, s2, :]`` sums to 1.
        rewards: array ``(|A|, |S|)``, the expected immediate reward of action ``a`` in ``s``.
        discount: the discount factor, in ``(0, 1]``.
        start: the initial belief, array ``(|S|,)`` summing to 1.
        terminal: indices of absorbing zero-reward states where an episode ends (may be empty).
    """

    states: tuple[str, ...]
    actions: tuple[str, ...]
    observations: tuple[str, ...]
    transitions: tuple[sp.csr_array, ...]
    observation_probs: np.ndarray
    rewards: np.ndarray
    discount: float
    start: np.ndarray
    terminal: tuple[int, ...] = ()
    # Computed once on first use: hashing a large model costs as much as loading its policy.
    _fingerprint: str | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.validate()

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    @property
    def n_observations(self) -> int:
        return len(self.observations)

    def validate(self, atol: float = 1e-6) -> None:
        """Check shapes and that every distribution sums to one.

        Raises:
            POMDPError: naming the first part that does not fit.
        """
        n_s, n_a, n_z = self.n_states, self.n_actions, self.n_observations
        for kind, names in (("state", self.states), ("action", self.actions), ("observation", self.observations)):
            if not names:
                raise POMDPError(f"a POMDP needs at least one {kind}")
            if len(set(names)) != len(names):
                dup = sorted({n for n in names if names.count(n) > 1})
                raise POMDPError(f"duplicate {kind} names: {', '.join(dup[:5])}")
        if len(self.transitions) != n_a:
            raise POMDPError(f"expected {n_a} transition matrices, found {len(self.transitions)}")
        for a, matrix in enumerate(self.transitions):
            if matrix.shape != (n_s, n_s):
                raise POMDPError(f"transitions for action {self.actions[a]!r} have shape {matrix.shape}, expected {(n_s, n_s)}")
            rows = np.asarray(matrix.sum(axis=1)).ravel()
            bad = np.flatnonzero(np.abs(rows - 1.0) > atol)
            if bad.size:
                s = int(bad[0])
                raise POMDPError(
                    f"T({self.actions[a]}, {self.states[s]}, *) sums to {rows[s]:.6g}, expected 1"
                )
        if self.observation_probs.shape != (n_a, n_s, n_z):
            raise POMDPError(f"observation_probs has shape {self.observation_probs.shape}, expected {(n_a, n_s, n_z)}")
        sums = self.observation_probs.sum(axis=2)
        bad_a, bad_s = np.nonzero(np.abs(sums - 1.0) > atol)
        if bad_a.size:
            a, s = int(bad_a[0]), int(bad_s[0])
            raise POMDPError(f"O({self.actions[a]}, {self.states[s]}, *) sums to {sums[a, s]:.6g}, expected 1")
        if self.rewards.shape != (n_a, n_s):
            raise POMDPError(f"rewards has shape {self.rewards.shape}, expected {(n_a, n_s)}")
        if not 0.0 < self.discount <= 1.0:
            raise POMDPError(f"discount must be in (0, 1], found {self.discount}")
        if self.start.shape != (n_s,) or abs(float(self.start.sum()) - 1.0) > atol or (self.start < -atol).any():
            raise POMDPError("start must be a distribution over the states")
        for s in self.terminal:
            if not 0 <= s < n_s:
                raise POMDPError(f"terminal state index {s} out of range")

    # -- the views belief tracking, the lookahead and simulated users use (an implicit model gives the same) --

    def likelihood(self, action: int, observation: int) -> np.ndarray:
        """``O(z | a, s')`` for every state ``s'``: array ``(|S|,)``."""
        return self.observation_probs[action, :, observation]

    def observation_block(self, action: int) -> tuple[np.ndarray, np.ndarray]:
        """The observations ``action`` can give and their probabilities: ``(indices, matrix (|S|, k))``
        (here every observation; a model that knows which are impossible may leave them out)."""
        return np.arange(self.n_observations), self.observation_probs[action]

    def observation_row(self, action: int, state: int) -> tuple[np.ndarray, np.ndarray]:
        """``O(· | a, s')`` at one state: ``(indices, probabilities)``, here of every observation."""
        return np.arange(self.n_observations), self.observation_probs[action, state]

    def reward_rows(self, actions: np.ndarray | list[int]) -> np.ndarray:
        """``R(a, s)`` for the given actions: array ``(len(actions), |S|)``."""
        return self.rewards[np.asarray(actions, dtype=np.int64)]

    def fingerprint(self) -> str:
        """A SHA-256 hex digest of everything that defines the model (names, numbers, discount).

        Equal models give equal fingerprints; used as the key of the policy cache.
        """
        if self._fingerprint is None:
            object.__setattr__(self, "_fingerprint", self._digest())
        assert self._fingerprint is not None
        return self._fingerprint

    def _digest(self) -> str:
        digest = hashlib.sha256()
        for names in (self.states, self.actions, self.observations):
            digest.update("\x1f".join(names).encode("utf-8"))
            digest.update(b"\x1e")
        for matrix in self.transitions:
            # The canonical CSR form (sorted indices, no duplicates) is unique for a matrix.
            csr = sp.csr_array(matrix, copy=True)
            csr.sum_duplicates()
            csr.sort_indices()
            digest.update(np.asarray(csr.indptr, dtype=np.int64).tobytes())
            digest.update(np.asarray(csr.indices, dtype=np.int64).tobytes())
            digest.update(np.round(np.asarray(csr.data, dtype=np.float64), 12).tobytes())
        for array in (self.observation_probs, self.rewards, self.start):
            digest.update(np.round(np.ascontiguousarray(array, dtype=np.float64), 12).tobytes())
        digest.update(repr((float(self.discount), tuple(self.terminal))).encode())
        return digest.hexdigest()
