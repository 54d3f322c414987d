"""Belief tracking as pure functions: Bayes update, entropy, the paper's entropy fluctuation, marginals.

A belief is a 1-D numpy array over a POMDP's states that sums to one. No
function here changes its arguments.

>>> import numpy as np
>>> bool(np.isclose(entropy(uniform(4)), np.log(4)))
True
>>> entropy_fluctuation(1.0, 2.0, 1.5)
True
"""

from __future__ import annotations

import numpy as np

from dialog.pomdp.errors import BeliefError
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.problem import POMDP, BeliefModel  # POMDP: the doctests build one

__all__ = [
    "BeliefError",
    "MAX_WEIGHT",
    "entropy",
    "entropy_fluctuation",
    "lookahead_action",
    "marginal",
    "predict",
    "uniform",
    "update",
]


#: The largest evidence weight ``w`` of a tempered update (:func:`update`): as if heard four times.
MAX_WEIGHT = 4.0


def uniform(n: int) -> np.ndarray:
    """The uniform belief over ``n`` states.

    Raises:
        ValueError: if ``n < 1``.
    """
    if n < 1:
        raise ValueError(f"a belief needs at least one state, found n = {n}")
    return np.full(n, 1.0 / n)


def predict(pomdp: BeliefModel, belief: np.ndarray, action: int) -> np.ndarray:
    """The distribution of the next state after ``action`` from ``belief``: ``b'(s') = Σ_s T(s, a, s') b(s)``."""
    return np.asarray(pomdp.transitions[action].T @ belief, dtype=np.float64)


def _check(pomdp: BeliefModel, belief: np.ndarray, action: int, observation: int | None = None) -> None:
    if belief.shape != (pomdp.n_states,):
        raise BeliefError(f"belief has shape {belief.shape}, the POMDP has {pomdp.n_states} states")
    if not 0 <= action < pomdp.n_actions:
        raise BeliefError(f"action index {action} out of range 0..{pomdp.n_actions - 1}")
    if observation is not None and not 0 <= observation < pomdp.n_observations:
        raise BeliefError(f"observation index {observation} out of range 0..{pomdp.n_observations - 1}")


def update(
    pomdp: BeliefModel, belief: np.ndarray, action: int, observation: int, weight: float = 1.0, *, floor: float = 0.0
) -> np.ndarray:
    """The Bayes update ``b'(s') ∝ O(z | a, s')^w Σ_s T(s, a, s') b(s)``, tempered by ``w = weight``.

    ``w = 1`` is the plain Bayes update. ``0 < w < 1`` treats ``z`` as weaker evidence (a
    word read through a typo correction, a reading that left a word out): the likelihood is
    raised to the power ``w``, which is the Bayes update under the flatter observation model
    ``O^w`` (renormalised over states, not over ``z``) and, written out, the geometric mean
    ``b'^w · b^(1−w)`` of the plain posterior ``b'`` and the prediction ``b``. Likelihood
    ratios shrink from ``O(s)/O(t)`` to ``(O(s)/O(t))^w``, so ``n`` observations at ``w`` move
    the belief as ``n·w`` plain ones would, and a state the model rules out (``O = 0``) stays
    ruled out. ``w = 0`` leaves the prediction unchanged.

    With ``floor = f > 0`` the likelihood of every state that is not terminal is at least
    ``f`` before it is tempered, ``max(O(z | a, s'), f)^w``: an observation the model calls
    impossible at a state makes it less likely, never impossible, so a later observation can
    bring it back (terminal states keep their own likelihood). An observation with zero
    likelihood at every state the belief can reach still raises :class:`BeliefError`: it says
    nothing about which state is the true one.

    >>> import scipy.sparse as sp
    >>> m = POMDP(("s0", "s1"), ("a",), ("z0", "z1"), (sp.csr_array(np.eye(2)),),
    ...           np.array([[[0.8, 0.2], [0.2, 0.8]]]), np.zeros((1, 2)), 0.95, np.array([0.5, 0.5]))
    >>> update(m, np.array([0.5, 0.5]), 0, 0).round(4).tolist()
    [0.8, 0.2]
    >>> update(m, np.array([0.5, 0.5]), 0, 0, weight=0.5).round(4).tolist()   # sqrt(0.8):sqrt(0.2) = 2:1
    [0.6667, 0.3333]
    >>> update(m, np.array([0.5, 0.5]), 0, 0, floor=0.4).round(4).tolist()   # 0.8 : max(0.2, 0.4) = 2:1
    [0.6667, 0.3333]

    Args:
        pomdp: the model.
        belief: the current belief ``(|S|,)``.
        action, observation: indices of the action taken and the observation made.
        weight: the evidence weight ``w`` in ``[0, 4]``: below 1 weaker evidence than the model's
            observation probabilities say, above 1 stronger (as if heard ``w`` times).
        floor: the least likelihood of a state that is not terminal, in ``[0, 1)``; 0 is the
            exact update.

    Returns:
        A new belief summing to one.

    Raises:
        BeliefError: if the observation has zero likelihood under ``belief`` and ``action``
            (the model says it cannot happen), for a shape or index out of range, a
            weight outside ``[0, 4]`` or a floor outside ``[0, 1)``.
    """
    belief = np.asarray(belief, dtype=np.float64)
    _check(pomdp, belief, action, observation)
    if not np.all(np.isfinite(belief)) or np.any(belief < 0.0):
        raise BeliefError("belief holds a negative or non-finite probability")
    if not 0.0 <= weight <= MAX_WEIGHT:
        raise BeliefError(f"an evidence weight must be in [0, {MAX_WEIGHT:g}], found {weight!r}")
    if not 0.0 <= floor < 1.0:
        raise BeliefError(f"a likelihood floor must be in [0, 1), found {floor!r}")
    likelihood = pomdp.likelihood(action, observation)
    prediction = predict(pomdp, belief, action)
    if floor > 0.0:
        if not float(prediction @ likelihood) > 0.0:
            raise BeliefError(
                f"observation {pomdp.observations[observation]!r} has zero likelihood after action "
                f"{pomdp.actions[action]!r} from this belief"
            )
        floored = np.maximum(likelihood, floor)
        terminal = list(getattr(pomdp, "terminal", ()))
        floored[terminal] = likelihood[terminal]
        likelihood = floored
    if weight != 1.0:
        likelihood = likelihood**weight
    joint = prediction * likelihood
    total = float(joint.sum())
    if not total > 0.0 or not np.isfinite(total):
        raise BeliefError(
            f"observation {pomdp.observations[observation]!r} has zero likelihood after action "
            f"{pomdp.actions[action]!r} from this belief"
        )
    out = joint / total
    np.maximum(out, 0.0, out=out)
    return out


def entropy(belief: np.ndarray) -> float:
    """The paper's ``H(b) = -Σ b(s) log b(s)`` with the natural logarithm (``0 log 0 = 0``)."""
    p = np.asarray(belief, dtype=np.float64)
    p = p[p > 0.0]
    return float(-np.sum(p * np.log(p)))


def entropy_fluctuation(h0: float, h1: float, h2: float, atol: float = 1e-12) -> bool:
    """The paper's ``f(b) = sign(H(b[1]) - H(b[0])) ⊕ sign(H(b[2]) - H(b[1]))``.

    ``h0, h1, h2`` are the entropies of the last three beliefs, oldest first. True when the
    entropy turns: the middle one is strictly the highest or strictly the lowest of the three.
    A difference of at most ``atol`` counts as zero, and a zero difference is no change of
    direction, so a flat step (``h1 == h0`` or ``h2 == h1``) never counts as a fluctuation.

    >>> entropy_fluctuation(2.0, 1.0, 1.5), entropy_fluctuation(2.0, 1.5, 1.0), entropy_fluctuation(1.0, 1.0, 2.0)
    (True, False, False)
    """
    d1 = h1 - h0
    d2 = h2 - h1
    if abs(d1) <= atol or abs(d2) <= atol:
        return False
    return (d1 > 0) != (d2 > 0)


def marginal(belief: np.ndarray, labels: np.ndarray, n_labels: int) -> np.ndarray:
    """Sum ``belief`` by label: ``out[k] = Σ_{s: labels[s] = k} belief[s]``; states labelled ``-1`` are left out.

    >>> marginal(np.array([0.2, 0.3, 0.5]), np.array([1, 0, -1]), 2).tolist()
    [0.3, 0.2]
    """
    keep = labels >= 0
    return np.bincount(labels[keep], weights=belief[keep], minlength=n_labels)


def lookahead_action(pomdp: BeliefModel, policy: AlphaVectorPolicy, belief: np.ndarray) -> int:
    """The action of a one-step lookahead on the policy's value function.

    ``argmax_a R(b, a) + γ Σ_z max_k α_k · (O(z|a,·) ⊙ T_a^T b)``, i.e. the expected reward now
    plus the discounted value of every possible next belief, weighted by its probability.
    One vectorised product per action.
    """
    if belief.shape != (pomdp.n_states,):
        raise BeliefError(f"belief has shape {belief.shape}, the POMDP has {pomdp.n_states} states")
    vectors = policy.vectors
    best_value = -np.inf
    best = 0
    for a in range(pomdp.n_actions):
        joint = predict(pomdp, belief, a)[:, None] * pomdp.observation_block(a)[1]  # (|S|, |Z_a|)
        future = float(np.max(vectors @ joint, axis=0).sum())
        value = float(pomdp.reward_rows([a])[0] @ belief) + pomdp.discount * future
        if value > best_value + 1e-12:
            best_value, best = value, a
    return best
