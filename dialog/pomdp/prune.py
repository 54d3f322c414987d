"""Witness pruning: keep the alpha vectors that are the best one at reachable beliefs.

A symmetric solve's unfolded policy holds tens of thousands of vectors, none pointwise dominated,
most of them the best vector only at beliefs a run rarely or never reaches. For a file written
for other tools (SARSOP's ``.policy`` XML, which has no room for the compact form) the
point-based answer is to keep the *witnesses* of a large sample of reachable beliefs:

1. :func:`reachable_beliefs` runs seeded episodes from the start belief: the true state and the
   observations are drawn from the model (as :func:`dialog.pomdp.simulate` draws them), the
   action is the policy's own or, with probability ``epsilon``, a uniformly random one. Every
   belief a run acts at is kept with the number of times it was visited, and so is every
   one-step successor ``b_az`` of those beliefs under the policy's action (each observation of
   positive probability), weighted by its expected visits, ``visits(b) (1 - epsilon) P(z | b, a)``.
2. :func:`witness_prune` finds the vector that is the argmax at each of them (ties: the lowest
   index) and keeps those vectors, in their original order. With ``max_vectors`` it keeps only
   that many of them: first the ones that are the argmax at the most weight, then, round by
   round, the witnesses of the beliefs at which the vectors kept so far would choose another
   action than the full policy (the most weight first) — it checks the decisions of the set it
   builds and mends where they go wrong.

Keeping every witness (``max_vectors=None``) is exact on the sample: the kept vectors keep their
order and include every argmax, so the pruned policy takes the full policy's action, with its
value, at every collected belief. The number of witnesses grows with the sample, though (at 10×10
2,825 for the beliefs of 1,000 runs, 6,311 for 4,000; 11,798 for the default sample), because the unfolding made a vector for each naming
of a belief shape a run met. Under a budget the beliefs whose witness was left out are served by
the best kept vector, and the rounds of step 2 make it take the full policy's action at as many of
them as the budget allows (at 4×4 to 10×10 a few hundred to 1,334 vectors take it at every
collected belief). Elsewhere the pruned policy may act differently, so its simulated reward is
measured against the full one's on the same seeded runs (``benchmarks/bench_solver.py``;
docs/pomdp.md, "Pruned .policy exports").

>>> import numpy as np
>>> from dialog.pomdp.policy import AlphaVectorPolicy
>>> full = AlphaVectorPolicy(np.array([[1.0, 0.0], [0.0, 1.0], [0.4, 0.4]]), np.array([0, 1, 2]), 3)
>>> witness_prune(full, np.array([[0.9, 0.1], [0.6, 0.4]])).vectors.tolist()   # the others never win
[[1.0, 0.0]]
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from dialog.pomdp.evaluate import _default_steps, _World
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.problem import POMDP

__all__ = [
    "MAX_VECTORS",
    "PRUNE_MODES",
    "Prune",
    "prune_policy",
    "reachable_beliefs",
    "witness_prune",
]

Prune = Literal["auto", "reachable", "none"]
#: The values of ``prune``: ``"reachable"`` prunes, ``"none"`` keeps every vector, ``"auto"``
#: prunes an unfolded symmetric policy (one with a compact form) of more than :data:`MAX_VECTORS`
#: vectors and keeps any other policy whole.
PRUNE_MODES: tuple[str, ...] = ("auto", "reachable", "none")
#: The default budget of :func:`prune_policy`: within issue 15's bound at 10×10 (twice the 761 vectors
#: of SARSOP's policy), where it keeps the simulated reward of the unfolded set of some 20,000
#: vectors (docs/pomdp.md, "Compact policies").
MAX_VECTORS = 1500

#: Beliefs whose products with the vectors are computed at once (memory: this many times the vectors).
_CHUNK = 2048


def reachable_beliefs(
    pomdp: POMDP,
    policy: AlphaVectorPolicy,
    *,
    episodes: int = 2000,
    epsilon: float = 0.05,
    seed: int = 0,
    successors: bool = True,
    max_steps: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Beliefs reached from ``pomdp.start`` under ``policy``, each once, with how often they are reached.

    Args:
        pomdp, policy: the model and a policy for it.
        episodes: number of simulated runs.
        epsilon: the probability of a uniformly random action at each step instead of the policy's.
        seed: seeds the one ``numpy.random.Generator`` every draw comes from.
        successors: also collect every one-step successor ``b_az`` of the beliefs acted at under
            the policy's action (every observation of positive probability; none wholly in terminal
            states), weighted by its expected visits ``visits(b) (1 - epsilon) P(z | b, a)``.
        max_steps: longest run (default: as :func:`dialog.pomdp.simulate`).

    Returns:
        ``(beliefs, weights)``: an array ``(n, |S|)`` of distinct beliefs in a deterministic order
        (sorted) and their weights (visits, expected visits for a successor; summed for a belief
        that is both).

    Raises:
        ValueError: a policy for another model, ``episodes < 1`` or ``epsilon`` outside ``[0, 1]``.
    """
    if policy.n_states != pomdp.n_states or policy.n_actions != pomdp.n_actions:
        raise ValueError(
            f"policy is for {policy.n_states} states / {policy.n_actions} actions, the model has "
            f"{pomdp.n_states} / {pomdp.n_actions}"
        )
    if episodes < 1:
        raise ValueError(f"episodes must be at least 1, found {episodes}")
    if not 0.0 <= epsilon <= 1.0:
        raise ValueError(f"epsilon must be in [0, 1], found {epsilon}")
    world = _World(pomdp)
    rng = np.random.default_rng(seed)
    steps = _default_steps(pomdp) if max_steps is None else int(max_steps)
    visited, counts = _merge(_episodes(world, policy, episodes, steps, epsilon, rng), None)
    if not successors:
        return visited, counts
    found, weights = [visited], [counts]
    acts = policy.actions[_argmax(policy.vectors, visited)]
    for a in np.unique(acts):
        rows = np.flatnonzero(acts == a)
        b, w = _successors(world, visited[rows], counts[rows] * (1.0 - epsilon), int(a))
        found.append(b)
        weights.append(w)
    return _merge(np.vstack(found), np.concatenate(weights))


def _episodes(world: _World, policy: AlphaVectorPolicy, k: int, steps: int, epsilon: float,
              rng: np.random.Generator) -> np.ndarray:
    """Every belief the ``k`` runs act at (with repeats), in order of step then run."""
    pomdp = world.pomdp
    states = np.minimum(np.searchsorted(world.cum_start, rng.random(k) * world.cum_start[-1], side="right"),
                        world.n_s - 1)
    beliefs = np.repeat(np.asarray(pomdp.start, dtype=np.float64)[None, :], k, axis=0)
    active = ~world.terminal[states]
    seen: list[np.ndarray] = [np.zeros((0, world.n_s))]
    vt = policy.vectors.T
    for _ in range(steps):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        b = beliefs[idx]
        seen.append(b)
        greedy = policy.actions[np.argmax(b @ vt, axis=1)]
        explore = rng.random(idx.size) < epsilon
        acts = np.where(explore, rng.integers(pomdp.n_actions, size=idx.size), greedy)
        s2 = world.next_states(acts, states[idx], rng.random(idx.size))
        z = world.observations(acts, s2, rng.random(idx.size))
        nb = world.propagate(b, acts) * world.O[acts, :, z]
        mass = nb.sum(axis=1)
        nb /= np.where(mass > 0, mass, 1.0)[:, None]  # the true successor has positive likelihood
        beliefs[idx] = nb
        states[idx] = s2
        active[idx[world.terminal[s2]]] = False
    return np.vstack(seen)


def _successors(world: _World, beliefs: np.ndarray, weights: np.ndarray, action: int) -> tuple[np.ndarray, np.ndarray]:
    """The successors ``b_az`` of ``beliefs`` under ``action``, every ``z`` of positive probability,
    normalised, with ``weights * P(z | b, a)``; those wholly in terminal states are left out."""
    predicted = (world.TT[action] @ beliefs.T).T  # (n, S)
    joint = predicted[:, None, :] * world.O[action].T[None, :, :]  # (n, Z, S): P(s', z | b, a)
    mass = joint.sum(axis=2)
    live = joint[:, :, ~world.terminal].sum(axis=2)
    keep = (mass > 0) & (live > 1e-12 * mass)
    return joint[keep] / mass[keep][:, None], (weights[:, None] * mass)[keep]


def _merge(beliefs: np.ndarray, weights: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of ``beliefs`` (exactly equal numbers), sorted, with their summed weights
    (each row counting 1 when ``weights`` is ``None``)."""
    distinct, inverse = np.unique(beliefs, axis=0, return_inverse=True)
    w = np.ones(beliefs.shape[0]) if weights is None else weights
    return distinct, np.bincount(inverse.ravel(), weights=w, minlength=distinct.shape[0])


def _argmax(vectors: np.ndarray, beliefs: np.ndarray) -> np.ndarray:
    """The index of the best vector at each belief (ties: the lowest index)."""
    vt = vectors.T
    parts = [np.argmax(beliefs[i:i + _CHUNK] @ vt, axis=1) for i in range(0, beliefs.shape[0], _CHUNK)]
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int64)


def witness_prune(policy: AlphaVectorPolicy, beliefs: np.ndarray, weights: np.ndarray | None = None,
                  max_vectors: int | None = None) -> AlphaVectorPolicy:
    """The vectors of ``policy`` that are the argmax at one of ``beliefs`` (ties: the lowest index),
    in their original order, with their actions; without the compact form (a subset has none).

    Args:
        policy: the full policy.
        beliefs: an array ``(n, |S|)``.
        weights: how much each belief counts (default: 1 each).
        max_vectors: keep at most this many witnesses; ``None`` keeps them all. Under a budget the
            first quarter are the witnesses of the most weight; then, in steps of a twentieth, the
            witnesses of the most weight among the beliefs where the vectors kept so far choose
            another action than the full policy; it stops early when they choose the same action at
            every belief (ties always go to the lower index).

    Raises:
        ValueError: ``beliefs`` is not an array ``(n, |S|)`` with ``n >= 1``, ``weights`` does not
            fit it or ``max_vectors < 1``.
    """
    beliefs = np.asarray(beliefs, dtype=np.float64)
    if beliefs.ndim != 2 or beliefs.shape[1] != policy.n_states or beliefs.shape[0] == 0:
        raise ValueError(f"beliefs must be an array (n, {policy.n_states}) with n >= 1, found shape {beliefs.shape}")
    if weights is not None and np.shape(weights) != (beliefs.shape[0],):
        raise ValueError(f"weights must be an array ({beliefs.shape[0]},), found shape {np.shape(weights)}")
    if max_vectors is not None and max_vectors < 1:
        raise ValueError(f"max_vectors must be at least 1, found {max_vectors}")
    best = _argmax(policy.vectors, beliefs)
    witnesses = np.unique(best)
    if max_vectors is None or witnesses.size <= max_vectors:
        return _subset(policy, witnesses)
    w = np.ones(beliefs.shape[0]) if weights is None else np.asarray(weights, dtype=np.float64)
    kept = np.zeros(policy.vectors.shape[0], dtype=bool)
    kept[_heaviest(np.bincount(best, weights=w, minlength=kept.size), witnesses, max(1, max_vectors // 4))] = True
    wanted = policy.actions[best]
    step = max(1, max_vectors // 20)
    while (n_kept := int(kept.sum())) < max_vectors:
        subset = np.flatnonzero(kept)
        wrong = policy.actions[subset[_argmax(policy.vectors[subset], beliefs)]] != wanted
        if not wrong.any():
            break
        missed = np.bincount(best[wrong], weights=w[wrong], minlength=kept.size)
        kept[_heaviest(missed, np.flatnonzero((missed > 0) & ~kept), min(step, max_vectors - n_kept))] = True
    return _subset(policy, np.flatnonzero(kept))


def _heaviest(weight: np.ndarray, candidates: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` of ``candidates`` (ascending) with the largest ``weight``; equal weights: the lower index."""
    return candidates[np.argsort(-weight[candidates], kind="stable")[:k]]


def _subset(policy: AlphaVectorPolicy, keep: np.ndarray) -> AlphaVectorPolicy:
    return AlphaVectorPolicy(policy.vectors[keep], policy.actions[keep], policy.n_actions)


def prune_policy(
    pomdp: POMDP,
    policy: AlphaVectorPolicy,
    prune: Prune = "reachable",
    *,
    seed: int = 0,
    episodes: int = 2000,
    epsilon: float = 0.05,
    max_vectors: int | None = MAX_VECTORS,
) -> AlphaVectorPolicy:
    """``policy`` cut to the witnesses of its reachable beliefs (see the module docstring).

    Args:
        pomdp, policy: the model and a policy for it.
        prune: ``"reachable"`` (prune), ``"none"`` (return ``policy`` itself) or ``"auto"`` (prune
            an unfolded symmetric policy of more than :data:`MAX_VECTORS` vectors, return any other
            as it is).
        seed, episodes, epsilon: of :func:`reachable_beliefs` (with the successors).
        max_vectors: the budget of :func:`witness_prune`; ``None`` keeps every witness, so the
            pruned policy takes the full one's action at every collected belief.

    Returns:
        The pruned policy (without the compact form), or ``policy`` itself when nothing is pruned.

    Raises:
        ValueError: an unknown ``prune``, a policy for another model or a bad argument.
    """
    if prune not in PRUNE_MODES:
        raise ValueError(f"prune must be one of {', '.join(PRUNE_MODES)}, found {prune!r}")
    if prune == "none" or (prune == "auto" and (policy.renamed is None or policy.vectors.shape[0] <= MAX_VECTORS)):
        return policy
    beliefs, weights = reachable_beliefs(pomdp, policy, episodes=episodes, epsilon=epsilon, seed=seed)
    return witness_prune(policy, beliefs, weights, max_vectors)
