"""Monte-Carlo evaluation of an alpha-vector policy on a POMDP, vectorised over runs.

All runs advance together: one array of true states, one matrix of beliefs. States, observations and
rewards are drawn from a seeded ``numpy.random.Generator`` only, so equal seeds give equal numbers.

A run ends when it enters an absorbing terminal state (``pomdp.terminal``) or after ``max_steps``.
It counts as a *success* when it ended in a terminal state and the reward of its last step was
positive (for the dialog models: the report named the true request). Models without terminal states
have no success rate (``None``).

Runs are simulated ``chunk`` at a time. A ``time_limit`` stops after the chunk under way when it
runs out (a chunk cut in the middle is dropped, unless it is the first: then its runs count as cut
at the step reached, as ``max_steps`` would cut them), and :attr:`Evaluation.stopped` says so; equal
seeds and chunks give equal numbers for the runs done. :func:`evaluation_bytes` sizes the memory
an evaluation needs, :func:`fitting_chunk` the largest chunk that fits a budget.

Example:
    >>> ev = simulate(pomdp, policy, sims=2000, seed=1)     # doctest: +SKIP
    >>> print(f"{ev.mean:.2f} ± {ev.half_width:.2f}")       # doctest: +SKIP
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.problem import POMDP

__all__ = ["Evaluation", "EvaluationProgress", "EvaluationTooLarge", "evaluation_bytes", "fitting_chunk", "simulate"]


@dataclass(frozen=True, slots=True)
class Evaluation:
    """The outcome of :func:`simulate`.

    Attributes:
        mean: mean discounted reward per run.
        low, high: the 95% confidence interval of ``mean`` (normal approximation).
        std: standard deviation of the per-run discounted reward.
        mean_turns: mean number of steps per run.
        success_rate: share of runs that ended in a terminal state (or, with
            ``end_on_positive_reward``, at a positive reward) with a positive last reward; ``None``
            when the model has no terminal states and runs do not end on rewards.
        sims: number of runs.
        mean_undiscounted: mean undiscounted reward per run.
        requested: the runs asked for (``sims`` is fewer when the time limit stopped the evaluation).
        stopped: ``""`` when every run asked for was done, ``"time"`` when the time limit stopped it.
        cut_at: the step at which the runs of a first chunk were cut by the time limit, else ``None``.
    """

    mean: float
    low: float
    high: float
    std: float
    mean_turns: float
    success_rate: float | None
    sims: int
    mean_undiscounted: float
    requested: int | None = None
    stopped: str = ""
    cut_at: int | None = None

    @property
    def half_width(self) -> float:
        return (self.high - self.low) / 2.0


@dataclass(frozen=True, slots=True)
class EvaluationProgress:
    """A snapshot of a running :func:`simulate`: ``runs`` of ``sims`` ended, ``seconds`` since it began,
    ``done`` on the last call."""

    runs: int
    sims: int
    seconds: float
    done: bool = False


class EvaluationTooLarge(ValueError):
    """A model whose sampling tables alone exceed the memory an evaluation may use."""


def evaluation_bytes(pomdp: POMDP, policy: AlphaVectorPolicy, lookahead: bool = False) -> tuple[int, int]:
    """``(fixed, per_run)``: bytes of the sampling tables, and bytes each run of a chunk adds.

    The tables are the dense observation probabilities and their cumulative sums (``A x S x Z``),
    the rewards, and the transitions four times (stacked, cumulative, and each action's matrix and
    its transpose); a run holds about four belief rows of ``S`` numbers, with ``lookahead`` also a
    successor per observation and its scores against every vector.
    """
    n, n_a, n_z = pomdp.n_states, pomdp.n_actions, pomdp.n_observations
    nnz = sum(int(m.nnz) if sp.issparse(m) else int(np.count_nonzero(m)) for m in pomdp.transitions)
    fixed = 16 * n_a * n * n_z + 8 * n_a * n + 4 * 12 * nnz + 8 * policy.vectors.size
    per_run = 4 * 8 * n + (8 * n_z * (n + policy.vectors.shape[0]) if lookahead else 0)
    return fixed, per_run


def fitting_chunk(pomdp: POMDP, policy: AlphaVectorPolicy, budget: int, chunk: int, lookahead: bool = False) -> int:
    """The largest chunk of runs, at most ``chunk``, whose evaluation fits in ``budget`` bytes.

    Raises:
        EvaluationTooLarge: the sampling tables with one run do not fit (with the numbers).
    """
    fixed, per_run = evaluation_bytes(pomdp, policy, lookahead)
    if fixed + per_run > budget:
        raise EvaluationTooLarge(
            f"the model is too large to evaluate here: its sampling tables need about {_gib(fixed)} "
            f"({pomdp.n_states:,} states, {pomdp.n_actions:,} actions, {pomdp.n_observations:,} observations), "
            f"but {_gib(budget)} of memory may be used"
        )
    return int(max(1, min(chunk, (budget - fixed) // max(per_run, 1))))


def _gib(n: float) -> str:
    return f"{n / (1 << 30):.2f} GiB" if n >= 1 << 30 else f"{n / (1 << 20):.1f} MiB"


def _default_steps(pomdp: POMDP) -> int:
    scale = float(np.max(np.abs(pomdp.rewards))) or 1.0
    if pomdp.discount >= 1.0:
        return 1000
    # beyond this many steps no reward can move the discounted return by more than 1e-4
    steps = math.log(1e-4 * (1.0 - pomdp.discount) / scale) / math.log(pomdp.discount)
    return int(min(1000, max(10, math.ceil(steps))))


def simulate(
    pomdp: POMDP,
    policy: AlphaVectorPolicy,
    *,
    sims: int = 2000,
    seed: int = 0,
    max_steps: int | None = None,
    lookahead: bool = False,
    end_on_positive_reward: bool = False,
    chunk: int = 4096,
    time_limit: float | None = None,
    progress: Callable[[EvaluationProgress], None] | None = None,
) -> Evaluation:
    """Run ``policy`` on ``pomdp`` ``sims`` times from states drawn from ``pomdp.start``.

    Args:
        pomdp, policy: the model and a policy over its states and actions.
        sims: number of runs (at least 2 for an interval).
        seed: seeds the one ``numpy.random.Generator`` all draws come from.
        max_steps: longest run; default: until discounting makes further rewards negligible
            (at most 1000 steps).
        lookahead: choose each action by a one-step lookahead on the policy's values instead of the
            best alpha vector's action.
        end_on_positive_reward: also end a run at its first positive reward and count it a
            success (the convention of the Hallway benchmarks, whose goal states reset the robot).
        chunk: runs simulated at once (memory bound).
        time_limit: seconds after which no further step is simulated (see the module docstring);
            ``None``: no limit.
        progress: called with an :class:`EvaluationProgress` after every step and once at the end.

    Returns:
        An :class:`Evaluation`.

    Raises:
        ValueError: a policy for another state or action space, ``sims < 1``, ``chunk < 1`` or a
            time limit that is not a positive number.
    """
    if policy.n_states != pomdp.n_states or policy.n_actions != pomdp.n_actions:
        raise ValueError(
            f"policy is for {policy.n_states} states / {policy.n_actions} actions, the model has "
            f"{pomdp.n_states} / {pomdp.n_actions}"
        )
    if sims < 1:
        raise ValueError("sims must be at least 1")
    if chunk < 1:
        raise ValueError(f"chunk must be at least 1, found {chunk}")
    if time_limit is not None and not (math.isfinite(time_limit) and time_limit > 0):
        raise ValueError(f"time_limit must be a positive number of seconds, found {time_limit!r}")
    requested = sims
    began = time.perf_counter()
    deadline = None if time_limit is None else began + time_limit
    steps = _default_steps(pomdp) if max_steps is None else int(max_steps)
    rng = np.random.default_rng(seed)
    world = _World(pomdp)
    returns, undiscounted, turns, success = [], [], [], []
    stopped, cut_at, done = "", None, 0
    for start in range(0, sims, chunk):
        k = min(chunk, sims - start)

        def report(ended: int, base: int = start) -> None:
            if progress is not None:
                progress(EvaluationProgress(base + ended, sims, time.perf_counter() - began))

        r, u, t, s, cut = _run(world, policy, k, steps, rng, lookahead, end_on_positive_reward, deadline, report)
        if cut is not None:
            stopped = "time"
            if start > 0:  # a chunk cut in the middle would favour its short runs: leave it out
                break
            cut_at = cut
        returns.append(r)
        undiscounted.append(u)
        turns.append(t)
        success.append(s)
        done = start + k
        if stopped or (deadline is not None and time.perf_counter() >= deadline and done < sims):
            stopped = "time"
            break
    if progress is not None:
        progress(EvaluationProgress(done, sims, time.perf_counter() - began, done=True))
    sims = done
    ret = np.concatenate(returns)
    mean = float(ret.mean())
    std = float(ret.std(ddof=1)) if sims > 1 else 0.0
    half = 1.96 * std / math.sqrt(sims)
    rate = float(np.concatenate(success).mean()) if len(pomdp.terminal) or end_on_positive_reward else None
    return Evaluation(
        mean=mean,
        low=mean - half,
        high=mean + half,
        std=std,
        mean_turns=float(np.concatenate(turns).mean()),
        success_rate=rate,
        sims=sims,
        mean_undiscounted=float(np.concatenate(undiscounted).mean()),
        requested=requested,
        stopped=stopped,
        cut_at=cut_at,
    )


class _World:
    """Sampling tables of a POMDP: all transition rows stacked, cumulative observation tables."""

    def __init__(self, pomdp: POMDP) -> None:
        self.pomdp = pomdp
        n_s = pomdp.n_states
        stack = sp.csr_array(sp.vstack([sp.csr_array(t) for t in pomdp.transitions], format="csr"))
        stack.sort_indices()
        self.indptr, self.indices = stack.indptr, stack.indices
        self.cum = np.cumsum(stack.data)
        self.n_s = n_s
        self.T = [sp.csr_array(t) for t in pomdp.transitions]
        self.TT = [t.T.tocsr() for t in self.T]
        self.O = np.asarray(pomdp.observation_probs, dtype=np.float64)
        self.cumO = np.cumsum(self.O, axis=2)
        self.R = np.asarray(pomdp.rewards, dtype=np.float64)
        self.terminal = np.zeros(n_s, dtype=bool)
        self.terminal[list(pomdp.terminal)] = True
        self.cum_start = np.cumsum(pomdp.start)

    def next_states(self, actions: np.ndarray, states: np.ndarray, u: np.ndarray) -> np.ndarray:
        rows = actions * self.n_s + states
        lo, hi = self.indptr[rows], self.indptr[rows + 1]
        base = np.where(lo > 0, self.cum[np.maximum(lo - 1, 0)], 0.0)
        total = self.cum[hi - 1] - base
        pos = np.searchsorted(self.cum, base + u * total, side="right")
        pos = np.clip(pos, lo, hi - 1)
        return self.indices[pos]

    def observations(self, actions: np.ndarray, states: np.ndarray, u: np.ndarray) -> np.ndarray:
        cum = self.cumO[actions, states]
        z = (u[:, None] * cum[:, -1:] >= cum).sum(axis=1)
        return np.minimum(z, self.O.shape[2] - 1)

    def propagate(self, beliefs: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """``b T_a`` for each row with its own action."""
        out = np.empty_like(beliefs)
        for a in np.unique(actions):
            rows = np.flatnonzero(actions == a)
            out[rows] = (self.TT[int(a)] @ beliefs[rows].T).T
        return out


def _lookahead_actions(world: _World, policy: AlphaVectorPolicy, beliefs: np.ndarray) -> np.ndarray:
    gamma = world.pomdp.discount
    n_a = world.pomdp.n_actions
    q = beliefs @ world.R.T
    vt = policy.vectors.T
    for a in range(n_a):
        bt = (world.TT[a] @ beliefs.T).T  # (k, S)
        # unnormalised successor for every observation: (k, Z, S)
        succ = bt[:, None, :] * world.O[a].T[None, :, :]
        q[:, a] += gamma * (succ @ vt).max(axis=2).sum(axis=1)
    return np.argmax(q, axis=1)


def _run(world: _World, policy: AlphaVectorPolicy, k: int, steps: int, rng: np.random.Generator,
         lookahead: bool, end_on_positive: bool, deadline: float | None = None,
         report: Callable[[int], None] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, int | None]:
    """``k`` runs of at most ``steps`` steps: discounted and undiscounted returns, turns, successes, and
    the step at which the ``deadline`` cut them (``None``: not cut)."""
    pomdp = world.pomdp
    gamma = pomdp.discount
    states = np.minimum(np.searchsorted(world.cum_start, rng.random(k) * world.cum_start[-1], side="right"),
                        world.n_s - 1)
    beliefs = np.repeat(np.asarray(pomdp.start, dtype=np.float64)[None, :], k, axis=0)
    ret = np.zeros(k)
    und = np.zeros(k)
    turns = np.zeros(k, dtype=np.int64)
    last = np.zeros(k)
    active = ~world.terminal[states]
    ended = np.zeros(k, dtype=bool)
    discount = 1.0
    vectors, vec_actions = policy.vectors, policy.actions
    cut: int | None = None
    for step in range(steps):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        if report is not None:
            report(k - idx.size)
        if deadline is not None and step > 0 and time.perf_counter() >= deadline:  # one step at least
            cut = step
            break
        b = beliefs[idx]
        if lookahead:
            acts = _lookahead_actions(world, policy, b)
        else:
            acts = vec_actions[np.argmax(b @ vectors.T, axis=1)]
        s = states[idx]
        r = world.R[acts, s]
        ret[idx] += discount * r
        und[idx] += r
        last[idx] = r
        turns[idx] += 1
        s2 = world.next_states(acts, s, rng.random(idx.size))
        z = world.observations(acts, s2, rng.random(idx.size))
        nb = world.propagate(b, acts) * world.O[acts, :, z]
        mass = nb.sum(axis=1)
        # the true successor always has positive likelihood, so mass > 0 up to rounding
        nb /= np.where(mass > 0, mass, 1.0)[:, None]
        beliefs[idx] = nb
        states[idx] = s2
        done = world.terminal[s2] | (end_on_positive & (r > 0))
        ended[idx[done]] = True
        active[idx[done]] = False
        discount *= gamma
    success = ended & (last > 0)
    return ret, und, turns, success, cut
