"""A point-based POMDP solver in the HSVI2 / SARSOP family, anytime, with lower and upper bounds.

The lower bound is a set of alpha vectors (each the exact value of a policy tree), started from the
blind policies (always the same action). The upper bound is the sawtooth interpolation over belief
points, started from the fast informed bound at the corners. Trials walk forward from the initial
belief: the action is the one best for the upper bound, the observation the one whose successor has
the largest weighted excess gap (gap above ``eps / gamma^depth``); every belief on the path is backed
up on the way down and again on the way back. Vectors dominated pointwise, or best at none of the
beliefs seen, are pruned; upper-bound points made redundant by a newer one are dropped. The search
stops when the gap at the initial belief falls below ``precision``, at ``time_limit``, or after
``max_iterations`` trials. Both bounds stay valid at every moment, so an early stop is safe.

Absorbing zero-reward (terminal) states are taken out of the working state space; see
``dialog.pomdp._compiled``.

Example:
    >>> from dialog.pomdp.solver import solve
    >>> result = solve(pomdp, time_limit=5.0)           # doctest: +SKIP
    >>> result.lower <= result.upper                     # doctest: +SKIP
    True
"""

from __future__ import annotations

import dataclasses
import heapq
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Literal, TextIO

import numpy as np
import scipy.sparse as sp

from dialog.pomdp._bounds import (
    LowerBound,
    UpperBound,
    blind_by_iteration,
    fib_cost,
    lu_seconds,
    mdp_by_iteration,
    memory_budget,
    working_bytes,
)
from dialog.pomdp.errors import SolverError, SolverTooLargeError, SymmetryError
from dialog.pomdp._symmetry import Canonicalizer, PermutationSymmetry, RenamedVectors, renamed_vectors
from dialog.pomdp._compiled import MASS_EPS, SolverModel, blind_lower_bound, fast_informed_bound, mdp_values
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.problem import POMDP


#: Batches of simulated runs that unfold a symmetric policy in a counted solve (``max_iterations``).
UNFOLD_BATCHES = 16

__all__ = [
    "PermutationSymmetry",
    "SolveProgress",
    "SolveResult",
    "SolverError",
    "SolverTooLargeError",
    "SymmetryError",
    "detect_symmetry",
    "extend_policy",
    "solve",
    "stderr_progress",
]


def _gib(size: float) -> str:
    return f"{size / (1 << 30):.2f} GiB" if size >= 1 << 28 else f"{size / (1 << 20):.0f} MiB"


@dataclass(frozen=True, slots=True)
class SolveProgress:
    """A snapshot of a running solve: bounds at the initial belief and sizes.

    Attributes:
        seconds: time since the solve began.
        iterations: search trials done.
        lower, upper: the bounds at the start belief.
        n_vectors, n_points: sizes of the lower and upper bound.
        max_iterations: the trials a counted solve will do (``None``: timed).
        time_limit: the solve's time limit (for a counted solve only a cap).
        done: ``True`` on the last call, once the policy is complete.
        phase: ``"search"`` (the trials) or ``"unfold"`` (a symmetric solve turning its canonical
            vectors into plain ones by simulated runs, after the trials).
        unfold_batches: batches of unfolding runs done.
        max_unfold_batches: the most a counted symmetric solve runs (it may stop earlier once
            nothing new is needed); 0 when there is no counted unfolding.
    """

    seconds: float
    iterations: int
    lower: float
    upper: float
    n_vectors: int
    n_points: int
    max_iterations: int | None = None
    time_limit: float | None = None
    done: bool = False
    phase: str = "search"
    unfold_batches: int = 0
    max_unfold_batches: int = 0

    @property
    def gap(self) -> float:
        return self.upper - self.lower

    @property
    def fraction(self) -> float:
        """How far the solve is, 0 to 1: for a counted solve the trials and unfolding batches done
        of their most, else the share of ``time_limit`` spent; 1 once ``done``."""
        if self.done:
            return 1.0
        if self.max_iterations:
            steps = min(self.iterations, self.max_iterations) + self.unfold_batches
            return min(1.0, steps / (self.max_iterations + self.max_unfold_batches))
        if self.time_limit:
            return min(1.0, self.seconds / self.time_limit)
        return 0.0


@dataclass(frozen=True, slots=True)
class SolveResult:
    """What :func:`solve` returns.

    Attributes:
        policy: the lower-bound alpha vectors over all states of the POMDP.
        lower, upper: bounds on the optimal value at the initial belief (``lower`` is achieved by
            ``policy``).
        gap: ``upper - lower``.
        n_vectors: number of alpha vectors in ``policy``.
        seconds: wall-clock time spent.
        iterations: number of search trials.
        converged: whether ``gap <= precision``.
        n_points: number of upper-bound belief points.
        history: progress snapshots, first to last (for plots and monotonicity checks).
        notes: how the precomputation was cut to fit the time or memory (empty when it was not).
    """

    policy: AlphaVectorPolicy
    lower: float
    upper: float
    gap: float
    n_vectors: int
    seconds: float
    iterations: int
    converged: bool
    n_points: int = 0
    history: tuple[SolveProgress, ...] = ()
    notes: tuple[str, ...] = ()


def stderr_progress(stream: TextIO | None = None, every: float = 0.5) -> Callable[[SolveProgress], None]:
    """A progress callback that rewrites one status line on ``stream`` (default ``sys.stderr``)."""
    out = stream if stream is not None else sys.stderr
    last = [-1e9]

    def report(p: SolveProgress) -> None:
        if p.seconds - last[0] < every and not p.done:
            return
        last[0] = p.seconds
        out.write(
            f"\rsolve {p.seconds:6.1f}s  trials {p.iterations:6d}  lower {p.lower:10.4f}  "
            f"upper {p.upper:10.4f}  gap {p.gap:9.4f}  vectors {p.n_vectors:5d}  points {p.n_points:5d}"
        )
        out.flush()

    return report


def extend_policy(
    policy: AlphaVectorPolicy,
    state_map: np.ndarray | list[int],
    n_states: int,
    action_map: np.ndarray | list[int] | None = None,
    n_actions: int | None = None,
    fill: float | None = None,
) -> AlphaVectorPolicy:
    """Carry a policy over to a grown model, for use as ``solve(..., warm_start=...)``.

    Args:
        policy: the old policy.
        state_map: for each old state, its index in the new model (``-1``: gone).
        n_states: number of states of the new model.
        action_map: for each old action, its index in the new model (``-1``: gone); default identity.
        n_actions: number of actions of the new model; default ``policy.n_actions``.
        fill: value for new states; default each vector's minimum (a guess, not a bound).

    Returns:
        A policy on the new model. Its vectors are hints only: :func:`solve` re-evaluates them
        exactly on the new model before trusting them as a lower bound.
    """
    state_map = np.asarray(state_map, dtype=np.intp)
    if state_map.shape != (policy.n_states,):
        raise SolverError(f"state_map has {state_map.size} entries, the policy has {policy.n_states} states")
    n_actions = policy.n_actions if n_actions is None else int(n_actions)
    amap = np.arange(policy.n_actions) if action_map is None else np.asarray(action_map, dtype=np.intp)
    if amap.shape != (policy.n_actions,):
        raise SolverError(f"action_map has {amap.size} entries, the policy has {policy.n_actions} actions")
    new_actions = amap[policy.actions]
    keep = new_actions >= 0
    if not keep.any():
        raise SolverError("no alpha vector survives the action map")
    old = policy.vectors[keep]
    base = old.min(axis=1, keepdims=True) if fill is None else np.full((old.shape[0], 1), float(fill))
    vectors = np.repeat(base, n_states, axis=1)
    ok = state_map >= 0
    vectors[:, state_map[ok]] = old[:, ok]
    return AlphaVectorPolicy(vectors, new_actions[keep], n_actions)


class _Search:
    """State of one solve: the model, both bounds, the optional symmetry frame and the belief store."""

    def __init__(self, model: SolverModel, canon: Canonicalizer | None) -> None:
        self.m = model
        self.canon = canon
        self.lower: LowerBound
        self.upper: UpperBound

    def frame(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Rows ``x`` in the canonical frame (unchanged without a symmetry) and their targets."""
        if self.canon is None:
            return x, None
        xc, target, _ = self.canon.canon(x)
        return xc, target

    def backup(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Back up both bounds at ``b``.

        Returns (upper Q per action, successors in the canonical frame, lower and upper values of
        the successors), one row per (action, observation) pair of the model.
        """
        m, lower, upper = self.m, self.lower, self.upper
        x = m.successors(b)
        mass = x.sum(axis=1)
        live = mass > MASS_EPS
        lv = np.zeros(mass.size)
        uv = np.zeros(mass.size)
        best = np.zeros(mass.size, dtype=np.intp)
        xc_all = np.zeros_like(x)
        targets = None
        if live.any():
            xc, tgt = self.frame(x[live])
            xc_all[live] = xc
            if tgt is not None:
                targets = np.zeros(x.shape, dtype=np.intp)
                targets[live] = tgt
                # renamed copies of one successor (e.g. confirming any of several equally likely
                # values) coincide in the canonical frame: evaluate each distinct row once
                keys = np.ascontiguousarray(np.round(xc, 13)).view(np.dtype((np.void, xc.shape[1] * 8))).ravel()
                _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
                uniq = xc[first]
                lvu, bestu = lower.values(uniq)
                uvu = upper.values(uniq)
                lv[live], best[live] = lvu[inverse], bestu[inverse]
                uv[live] = np.maximum(uvu[inverse], lv[live])
            else:
                lv[live], best[live] = lower.values(xc)
                uv[live] = np.maximum(upper.values(xc), lv[live])
        rb = m.R @ b
        n_a = m.n_actions
        q_low = rb + m.gamma * np.bincount(m.pair_a, weights=lv, minlength=n_a)
        q_up = rb + m.gamma * np.bincount(m.pair_a, weights=uv, minlength=n_a)
        # b itself is stored in its own frame: trials only visit canonical beliefs, and any frame
        # gives valid bounds
        bc = b
        a = int(np.argmax(q_low))
        if q_low[a] > lower.value(bc) + 1e-10:
            sl = m.slices[a]
            ks = best[sl].copy()
            dead = ~live[sl]
            if dead.any():
                _, ks[dead] = lower.values(m.pair_o[sl][dead])
            succ = lower.vectors[ks]
            frames = None
            if targets is not None:
                rows = np.flatnonzero(~dead)
                frames = targets[sl].astype(np.int32)
                frames[dead] = np.arange(m.n, dtype=np.int32)
                succ[rows] = np.take_along_axis(succ[rows], targets[sl][rows], axis=1)
            g = (m.pair_o[sl] * succ).sum(axis=0)
            alpha = m.R[a] + m.gamma * (m.T[a] @ g)
            lower.add(alpha, a, lower.ids[ks].copy(), frames)
        upper.add(bc, float(np.max(q_up)))
        return q_up, xc_all, lv, uv

    def unfold(self, deadline: float, rng: np.random.Generator, batch: int = 512,
               max_steps: int = 100, max_batches: int | None = None,
               on_batch: Callable[[int], None] | None = None
               ) -> tuple[np.ndarray, np.ndarray, bool, list[tuple[int, np.ndarray]]]:
        """Plain (real-frame) vectors that make the final policy act like the canonical one.

        A renamed alpha vector is the value of a renamed policy tree, so every vector moved from
        the canonical frame into a real belief's frame is valid. Which ones are needed is found by
        simulation: batches of runs from the start belief follow the plain policy built so far;
        wherever its value falls short of the canonical bound at the belief reached, the canonical
        best vector is added in that belief's frame (with the successor vectors it was built from,
        one step further) and its action taken instead. The blind-policy vectors come first. Stops
        at ``deadline``, after ``max_batches`` batches, or after four batches in a row that needed
        nothing new; ``complete`` says whether the last batch was such a clean one. ``on_batch``
        is called with the number of batches done after each. Also returns, per plain vector, the
        index of its canonical vector in ``lower`` and its frame (it is ``vectors[index][frame]``).
        """
        m, lower, canon = self.m, self.lower, self.canon
        assert canon is not None
        pos = {int(v): i for i, v in enumerate(lower.ids)}
        buf = np.empty((1024, m.n))
        out_a: list[int] = []
        have: dict[tuple[int, bytes], int] = {}

        origin: list[tuple[int, np.ndarray]] = []  # (vector id, frame) of each plain vector
        expanded: list[bool] = []  # whether its successor vectors are in the plain set

        def emit(i: int, frame: np.ndarray) -> int:
            nonlocal buf
            vector = lower.vectors[i][frame]
            action = canon.action_in_frame(int(lower.actions[i]), frame)
            key = (action, np.round(vector, 9).tobytes())
            if key not in have:
                if len(out_a) == buf.shape[0]:
                    buf = np.concatenate([buf, np.empty_like(buf)])
                buf[len(out_a)] = vector
                have[key] = len(out_a)
                out_a.append(action)
                vid = int(lower.ids[i])
                origin.append((vid, frame))
                expanded.append(lower.succ[vid][0] is None)
            return have[key]

        def expand(k: int) -> None:
            """Add the successor vectors plain vector ``k`` was built from (in its frame)."""
            if expanded[k]:
                return
            expanded[k] = True
            vid, frame = origin[k]
            succ_ids, frames = lower.succ[vid]
            if succ_ids is not None:
                for p, sid in enumerate(succ_ids):
                    emit(pos[lower.resolve(int(sid))], frame if frames is None else frames[p][frame])

        def emit_with_successors(i: int, frame: np.ndarray) -> int:
            k = emit(i, frame)
            expand(k)
            return k

        identity = np.arange(m.n)
        for i in np.flatnonzero([lower.succ[int(v)][0] is None for v in lower.ids]):
            emit(int(i), identity)
        cum_start = np.cumsum(m.start)
        stack = sp.csr_array(sp.vstack(m.T, format="csr"))
        stack.sort_indices()
        indptr, indices, cum = stack.indptr, stack.indices, np.cumsum(stack.data)
        act_arr = np.zeros(0, dtype=np.intp)
        complete = False
        clean = 0
        batches = 0
        while time.perf_counter() < deadline and (max_batches is None or batches < max_batches):
            batches += 1
            states = np.minimum(np.searchsorted(cum_start, rng.random(batch) * cum_start[-1], side="right"), m.n - 1)
            beliefs = np.repeat(m.start[None, :], batch, axis=0)
            alive = np.ones(batch, dtype=bool)
            added = 0
            for _ in range(max_steps):
                idx = np.flatnonzero(alive)
                if idx.size == 0 or time.perf_counter() >= deadline:
                    break
                b = beliefs[idx]
                bc, target, _ = canon.canon(b)
                scores = bc @ lower.vectors.T
                best = np.argmax(scores, axis=1)
                best_val = scores[np.arange(idx.size), best]
                plain = b @ buf[: len(out_a)].T
                choice = np.argmax(plain, axis=1)
                short = plain[np.arange(idx.size), choice] < best_val - 1e-9
                rows_short = np.flatnonzero(short)
                if rows_short.size:
                    # many runs share a belief (all start alike): add each distinct one once
                    keys = np.ascontiguousarray(np.round(b[rows_short], 12)).view(np.dtype((np.void, m.n * 8))).ravel()
                    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
                    made = np.array([emit_with_successors(int(best[rows_short[f]]), target[rows_short[f]]) for f in first])
                    choice[rows_short] = made[inverse]
                    added += first.size
                # the vectors the plain policy acts on must find their successors in the set,
                # so that acting on them earns their value (the set grows closed along runs)
                for k in np.unique(choice):
                    if not expanded[int(k)]:
                        expand(int(k))
                        added += 1
                if len(out_a) != act_arr.size:
                    act_arr = np.array(out_a, dtype=np.intp)
                actions = act_arr[choice]
                # next states for all runs at once from the stacked rows of T (mass missing from a
                # row is the chance of entering a terminal state: the run ends)
                row = actions * m.n + states[idx]
                lo, hi = indptr[row], indptr[row + 1]
                base = np.where(lo > 0, cum[np.maximum(lo - 1, 0)], 0.0)
                target_mass = base + rng.random(idx.size)
                at = np.clip(np.searchsorted(cum, target_mass, side="right"), lo, np.maximum(hi - 1, lo))
                ended = (hi == lo) | (target_mass >= np.where(hi > lo, cum[np.maximum(hi - 1, 0)], 0.0))
                nxt = np.where(ended, 0, indices[np.minimum(at, indices.size - 1)] if indices.size else 0)
                o = m.O[actions, nxt, :]
                z = np.minimum((rng.random(idx.size)[:, None] * o.sum(axis=1, keepdims=True) >= np.cumsum(o, axis=1)).sum(axis=1),
                               m.n_obs - 1)
                nb = np.empty_like(b)
                for a in np.unique(actions):
                    rows = np.flatnonzero(actions == a)
                    nb[rows] = (m.T[int(a)].T @ b[rows].T).T
                nb *= m.O[actions, :, z]
                mass = nb.sum(axis=1)
                ended |= mass <= MASS_EPS
                live = ~ended
                beliefs[idx[live]] = nb[live] / mass[live][:, None]
                states[idx[live]] = nxt[live]
                alive[idx[ended]] = False
            # a clean batch may still have missed a rare belief: stop after several in a row
            clean = clean + 1 if added == 0 else 0
            complete = clean > 0
            if on_batch is not None:
                on_batch(batches)
            if clean >= 4:
                break
        sources = [(pos[vid], frame) for vid, frame in origin]
        return buf[: len(out_a)].copy(), np.array(out_a, dtype=np.intp), complete, sources


def _compact(model: SolverModel, canon: Canonicalizer, canonical: np.ndarray, sources: list[tuple[int, np.ndarray]],
             vectors: np.ndarray) -> RenamedVectors | None:
    """The unfolded ``vectors`` as renamed copies of the ``canonical`` vectors they came from, or
    ``None`` if that form does not expand to exactly the same numbers (then the plain vectors are
    what the cache writes)."""
    used, base_index = np.unique(np.array([i for i, _ in sources], dtype=np.int64), return_inverse=True)
    try:
        renamed = renamed_vectors(canon, model.keep, model.n_full, canonical[used], base_index.ravel(),
                                  [frame for _, frame in sources])
        same = np.array_equal(renamed.expand(), model.to_full(vectors))
    except ValueError:
        return None
    return renamed if same else None


def _warm_vectors(model: SolverModel, warm: AlphaVectorPolicy, leaf: np.ndarray, deadline: float,
                  max_beliefs: int = 2000) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Re-evaluate a warm-start policy exactly on ``model``; return vectors, actions, successors.

    The warm vectors define a finite-state controller: node ``k`` takes the vector's action and
    moves, on observation ``z``, to the vector best at the successor of a belief where ``k`` was best
    (found by expanding the controller from the initial belief). Evaluating the controller for ``j``
    steps with ``leaf`` (a blind-policy vector) after them is the value of a real policy, so every
    iterate is a valid lower bound whatever the warm vectors were.
    """
    vec = np.ascontiguousarray(warm.vectors[:, model.keep])
    acts = np.asarray(warm.actions, dtype=np.intp)
    rep: dict[int, np.ndarray] = {}
    frontier = [model.start]
    seen = 0
    while frontier and seen < max_beliefs:
        b = frontier.pop(0)
        seen += 1
        k = int(np.argmax(vec @ b))
        if k in rep:
            continue
        rep[k] = b
        a = int(acts[k])
        sl = model.slices[a]
        bt = model.T[a].T @ b
        for row in model.pair_o[sl]:
            x = bt * row
            mass = x.sum()
            if mass > MASS_EPS:
                frontier.append(x / mass)
    nodes = np.array(sorted(rep), dtype=np.intp)
    index = {int(k): i for i, k in enumerate(nodes)}
    node_act = acts[nodes]
    nxt: list[np.ndarray] = []
    for k in nodes:
        a = int(acts[k])
        sl = model.slices[a]
        bt = model.T[a].T @ rep[int(k)]
        x = bt[None, :] * model.pair_o[sl]
        dead = x.sum(axis=1) <= MASS_EPS
        x[dead] = model.pair_o[sl][dead]
        choice = np.argmax(x @ vec[nodes].T, axis=1) if x.shape[0] else np.zeros(0, dtype=np.intp)
        nxt.append(choice.astype(np.intp))
    values = np.repeat(leaf[None, :], nodes.size, axis=0)
    groups = [(a, np.flatnonzero(node_act == a)) for a in np.unique(node_act)]
    gamma = model.gamma
    for _ in range(5000):
        if time.perf_counter() >= deadline:
            break
        new = np.empty_like(values)
        for a, members in groups:
            sl = model.slices[int(a)]
            po = model.pair_o[sl]
            succ = np.stack([nxt[i] for i in members]) if po.shape[0] else np.zeros((members.size, 0), np.intp)
            g = np.einsum("pn,kpn->kn", po, values[succ]) if po.shape[0] else np.zeros((members.size, model.n))
            new[members] = model.R[int(a)][None, :] + gamma * (model.T[int(a)] @ g.T).T
        change = float(np.max(np.abs(new - values)))
        values = new
        if change < 1e-9:
            break
    del index
    return values, node_act, nxt


def _check_fits(pomdp: POMDP, budget: int) -> None:
    """Refuse, before anything is built, a model whose matrices and one backup exceed ``budget`` bytes."""
    nnz = sum(int(t.nnz) if sp.issparse(t) else int(np.count_nonzero(t)) for t in pomdp.transitions)
    n, n_a, n_z = pomdp.n_states, pomdp.n_actions, pomdp.n_observations
    model_bytes, backup_bytes = working_bytes(n, n_a, n_z, nnz)
    needed = model_bytes + backup_bytes
    if needed > budget:
        raise SolverTooLargeError(
            f"the model is too large to solve here: its matrices need about {_gib(model_bytes)} and each backup "
            f"{_gib(backup_bytes)} ({n:,} states, {n_a:,} actions, {n_z:,} observations: {n_a * n_z:,} "
            f"action-observation pairs of {n:,} states, {nnz:,} transition entries), but {_gib(budget)} of memory "
            "may be used; shrink the model or set CCGDIALOG_SOLVER_MEMORY",
            needed,
            budget,
        )


def solve(
    pomdp: POMDP,
    *,
    time_limit: float = 10.0,
    precision: float = 1e-3,
    warm_start: AlphaVectorPolicy | None = None,
    max_iterations: int | None = None,
    progress: Callable[[SolveProgress], None] | None = None,
    seed: int = 0,
    max_depth: int = 250,
    gap_factor: float = 0.5,
    symmetry: PermutationSymmetry | Literal["auto"] | None = "auto",
    memory_limit: float | None = None,
) -> SolveResult:
    """Solve ``pomdp`` from its start belief; return the policy and the bounds reached.

    Args:
        pomdp: the model; its discount must be below 1.
        time_limit: wall-clock seconds for the whole call (bounds are valid whenever it stops).
        precision: stop once ``upper - lower`` at the start belief is at most this.
        warm_start: a policy on the same states and actions (see :func:`extend_policy` for a grown
            model); it is re-evaluated exactly, never trusted as is.
        max_iterations: stop after this many search trials. The solve is then counted, not timed:
            every phase runs to its own end (the upper bound's fixed point, at most
            ``UNFOLD_BATCHES`` batches of unfolding runs) and ``time_limit`` is only a cap, so the
            same call returns the same policy on one machine, however busy, as long as the cap is
            not reached (another CPU or numpy/BLAS build rounds differently and may lead the search
            elsewhere).
        progress: called with a :class:`SolveProgress` after every trial (``iterations`` 0, 1,
            2, ...), after every batch of a symmetric solve's unfolding (``phase="unfold"``) and
            once more with ``done=True`` when the policy is complete (see
            :mod:`dialog.pomdp.progress` for a bar on stderr).
        seed: seeds the generator for tie-breaking and for the runs that unfold a symmetric policy.
        max_depth: deepest belief a trial may reach.
        gap_factor: a trial aims to cut the gap at the start belief to this fraction of its current
            value (never below ``precision``).
        symmetry: interchangeable slot values; ``"auto"`` (default) looks for the dialog models'
            item/recipient symmetry with :func:`detect_symmetry`, ``None`` turns it off. It is checked
            exactly against the model first. Both bounds are then kept in a canonical frame, and at the end
            the canonical policy is unfolded into plain vectors for the beliefs simulated runs
            reach (in the last quarter of ``time_limit``); the policy also carries them in compact
            form (``policy.renamed``: the canonical vectors and the renamings that unfold them,
            exactly), which is what the policy cache writes.

        memory_limit: bytes the solver may use (default: ``$CCGDIALOG_SOLVER_MEMORY``, else 80 % of
            the free memory; see :func:`dialog.pomdp._bounds.memory_budget`).

    The bound precomputation counts inside ``time_limit``: its memory and time are estimated from
    the model's sizes before it starts; an exact bound that would not finish in its share of the
    time is computed by iteration instead (still a valid bound, see ``notes``), and the fast
    informed bound is left out (the MDP bound stands in) when it would not fit.

    Returns:
        A :class:`SolveResult`.

    Raises:
        SolverError: discount of 1, or a warm start that does not fit the model.
        SolverTooLargeError: the model's matrices and one backup would not fit in ``memory_limit``.
        SymmetryError: ``symmetry`` is not an exact symmetry of ``pomdp``.
    """
    t0 = time.perf_counter()
    deadline = t0 + float(time_limit)
    if not pomdp.discount < 1.0:
        raise SolverError(f"the solver needs a discount below 1, found {pomdp.discount}")
    if warm_start is not None and (warm_start.n_states != pomdp.n_states or warm_start.n_actions != pomdp.n_actions):
        raise SolverError(
            f"warm start is for {warm_start.n_states} states and {warm_start.n_actions} actions, the model has "
            f"{pomdp.n_states} and {pomdp.n_actions}; map it with extend_policy first"
        )
    rng = np.random.default_rng(seed)
    try:
        memory = memory_budget(memory_limit)
    except ValueError as exc:
        raise SolverError(str(exc)) from None
    _check_fits(pomdp, memory)
    notes: list[str] = []
    model = SolverModel(pomdp)
    if model.n == 0 or model.start_mass <= 0.0:
        vectors = np.zeros((1, pomdp.n_states))
        policy = AlphaVectorPolicy(vectors, np.zeros(1, dtype=np.intp), pomdp.n_actions)
        if progress is not None:
            progress(SolveProgress(time.perf_counter() - t0, 0, 0.0, 0.0, 1, 0, max_iterations, float(time_limit), True))
        return SolveResult(policy, 0.0, 0.0, 0.0, 1, time.perf_counter() - t0, 0, True)

    canon = None
    if isinstance(symmetry, str):
        if symmetry != "auto":
            raise SolverError(f"symmetry must be a PermutationSymmetry, 'auto' or None, found {symmetry!r}")
        symmetry = detect_symmetry(pomdp)
    if symmetry is not None:
        symmetry.verify(pomdp)
        canon = Canonicalizer(symmetry, model.keep)
    # With max_iterations the work is counted, not timed (time_limit is only a cap), so the same
    # call gives the same policy on one machine however busy: each phase runs to its own end.
    counted = max_iterations is not None
    search_deadline = deadline if canon is None else t0 + 0.75 * (deadline - t0)
    span = deadline - t0
    blind_cost = sum(lu_seconds(model.n, t.nnz) for t in model.T if t.nnz)
    if counted or blind_cost <= 0.1 * span:
        blind = blind_lower_bound(model)
    else:
        notes.append(
            f"blind policies evaluated by iteration (an exact solve would take about {blind_cost:.1f} s of the {span:g} s)"
        )
        blind = blind_by_iteration(model, t0 + 0.1 * span)
    search = _Search(model, canon)
    b0 = search.frame(model.start[None])[0][0]
    search.lower = LowerBound(model.n)
    for a, vector in enumerate(blind):
        search.lower.add(vector, a)  # a blind policy's value is its own successor
    if warm_start is not None:
        leaf = blind[int(np.argmax(blind @ b0))]
        budget = deadline if counted else t0 + 0.1 * (deadline - t0)
        wv, wa, nxt = _warm_vectors(model, warm_start, leaf, budget, max_beliefs=500)
        ids = [search.lower.add(v, int(a), np.zeros(0, dtype=np.int64)) for v, a in zip(wv, wa)]
        for i, vid in enumerate(ids):
            recorded = search.lower.succ.get(vid, (None, None))[0]
            if recorded is not None and not recorded.size:  # a warm vector that was kept
                search.lower.succ[vid] = (np.array([ids[j] for j in nxt[i]], dtype=np.int64), None)
    # policy iteration: a few LU solves of the chosen actions' rows (at most the densest action's non-zeros)
    mdp_cost = 10 * lu_seconds(model.n, max((t.nnz for t in model.T), default=0))
    if counted or mdp_cost <= 0.1 * span:
        q_mdp = mdp_values(model)
    else:
        notes.append(f"MDP bound by value iteration (policy iteration would take about {mdp_cost:.1f} s of the {span:g} s)")
        q_mdp = mdp_by_iteration(model, time.perf_counter() + 0.1 * span)
    fib_deadline = deadline if counted else t0 + 0.2 * span
    fib_bytes, fib_seconds, _ = (0, 0.0, 0) if model.deterministic else fib_cost(model)
    fib_room = memory - sum(working_bytes(model.n, model.n_actions, model.n_obs, sum(t.nnz for t in model.T)))
    if fib_bytes > fib_room:
        notes.append(
            f"fast informed bound left out: it needs about {_gib(fib_bytes)} and {_gib(max(fib_room, 0))} are free "
            "(the MDP bound stands in; the upper bound starts higher)"
        )
        q_fib = q_mdp
    elif fib_seconds > fib_deadline - time.perf_counter():
        notes.append(
            f"fast informed bound left out: building it would take about {fib_seconds:.1f} s, more than its share of the time "
            "(the MDP bound stands in; the upper bound starts higher)"
        )
        q_fib = q_mdp
    else:
        q_fib = fast_informed_bound(model, q_mdp, fib_deadline)
    search.upper = UpperBound(q_fib.max(axis=1))
    lower, upper = search.lower, search.upper

    scale = model.start_mass
    history: list[SolveProgress] = []
    unfold_most = UNFOLD_BATCHES if counted and canon is not None else 0

    def snapshot(it: int) -> SolveProgress:
        lo, up = lower.value(b0), upper.value(b0)
        snap = SolveProgress(time.perf_counter() - t0, it, scale * lo, scale * max(up, lo), lower.size, upper.size,
                             max_iterations, float(time_limit), max_unfold_batches=unfold_most)
        history.append(snap)
        if progress is not None:
            progress(snap)
        return snap

    gamma = model.gamma
    iterations = 0
    snap = snapshot(0)
    while snap.gap > precision and time.perf_counter() < search_deadline:
        if max_iterations is not None and iterations >= max_iterations:
            break
        eps = max(precision, gap_factor * snap.gap) / scale
        path: list[np.ndarray] = []
        b = b0
        depth = 0
        while time.perf_counter() < search_deadline:
            q_up, x, lv, uv = search.backup(b)
            path.append(b)
            gap = upper.value(b) - lower.value(b)
            if gap <= eps * gamma ** (-depth) or depth >= max_depth:
                break
            ties = np.flatnonzero(q_up >= q_up.max() - 1e-12)
            a = int(ties[0] if ties.size == 1 else rng.choice(ties))
            sl = model.slices[a]
            mass = x[sl].sum(axis=1)
            score = (uv[sl] - lv[sl]) - mass * eps * gamma ** (-(depth + 1))
            score[mass <= MASS_EPS] = -np.inf
            if score.size == 0 or not np.isfinite(score).any() or score.max() <= 0.0:
                break
            p = int(np.argmax(score))
            b = x[sl][p] / mass[p]
            depth += 1
        for node in reversed(path[:-1]):
            if time.perf_counter() >= search_deadline:
                break
            search.backup(node)
        iterations += 1
        snap = snapshot(iterations)

    renamed = None
    if canon is None:
        vectors, actions = lower.vectors, lower.actions.copy()
    else:
        now = time.perf_counter()
        batch = int(min(512, max(32, 20000 // model.n)))  # keep a step's products small on big models
        last = history[-1]

        def unfolded(batches: int) -> None:
            if progress is not None:
                progress(dataclasses.replace(last, seconds=time.perf_counter() - t0, phase="unfold", unfold_batches=batches))

        if counted:
            vectors, actions, complete, sources = search.unfold(deadline, rng, batch, max_batches=UNFOLD_BATCHES,
                                                                on_batch=unfolded)
        else:
            vectors, actions, complete, sources = search.unfold(max(min(deadline, now + 0.25 * time_limit), now + 0.05), rng,
                                                                batch, on_batch=unfolded)
        renamed = _compact(model, canon, lower.vectors, sources, vectors)
    policy = AlphaVectorPolicy(model.to_full(vectors), actions, pomdp.n_actions, renamed)
    final = history[-1]
    low = policy.value(np.asarray(pomdp.start, dtype=np.float64))
    if progress is not None:
        progress(dataclasses.replace(final, seconds=time.perf_counter() - t0, lower=low, upper=max(final.upper, low),
                                     n_vectors=int(vectors.shape[0]), done=True))
    return SolveResult(
        policy=policy,
        lower=low,
        upper=max(final.upper, low),
        gap=max(final.upper, low) - low,
        n_vectors=int(vectors.shape[0]),
        seconds=time.perf_counter() - t0,
        iterations=iterations,
        converged=max(final.upper, low) - low <= precision,
        n_points=upper.size,
        history=tuple(history),
        notes=tuple(notes),
    )


_SLOTS = ("item", "recipient")
_NOT_RENAMED = ("UNKNOWN", "NONE")


def detect_symmetry(pomdp: POMDP) -> PermutationSymmetry | None:
    """Find the item/recipient renaming symmetry of a POMDP named like the dialog models.

    The names are those of :mod:`dialog.model` (also in its exported ``.pomdp`` files): states
    ``task-item-recipient``, actions ``ask-SLOT``, ``confirm-SLOT-VALUE``, ``report-task-item-recipient``,
    observations ``SLOT-VALUE``, ``yes``, ``no``, ``none``. Known items are interchangeable (so are
    known recipients) when the numbers treat them alike; ``UNKNOWN`` and ``NONE`` are never renamed.
    The result is verified exactly against the matrices; ``None`` when the names do not fit or the
    model is not symmetric (e.g. the KB allows only some combinations).
    """
    values: dict[str, dict[str, int]] = {slot: {} for slot in _SLOTS}
    classes: dict[tuple[object, ...], int] = {}

    def request(parts: list[str]) -> tuple[tuple[object, ...], dict[str, str]] | None:
        if len(parts) != 3:
            return None
        task, item, recipient = parts
        slot_vals = {"item": item, "recipient": recipient}
        key = (task,) + tuple(v if v in _NOT_RENAMED else None for v in slot_vals.values())
        return key, {k: v for k, v in slot_vals.items() if v not in _NOT_RENAMED}

    states = []
    for name in pomdp.states:
        parsed = request(name.split("-"))
        if parsed is None:
            parsed = (("other", name), {})
        states.append((("state",) + parsed[0], parsed[1]))
    actions = []
    for name in pomdp.actions:
        kind, _, rest = name.partition("-")
        if kind == "report":
            parsed = request(rest.split("-"))
            if parsed is None:
                return None
            actions.append((("report",) + parsed[0], parsed[1]))
        elif kind == "confirm":
            slot, _, value = rest.partition("-")
            if slot in _SLOTS and value and value not in _NOT_RENAMED:
                actions.append((("confirm", slot), {slot: value}))
            else:
                actions.append((("confirm", slot, value), {}))
        elif kind == "ask":
            actions.append((("ask", rest), {}))
        else:
            return None
    observations = []
    for name in pomdp.observations:
        slot, _, value = name.partition("-")
        if slot in _SLOTS and value and value not in _NOT_RENAMED:
            observations.append((("value", slot), {slot: value}))
        else:
            observations.append((("fixed", name), {}))
    for _, vals in states:
        for slot, v in vals.items():
            values[slot].setdefault(v, len(values[slot]))
    slots = [slot for slot in _SLOTS if len(values[slot]) >= 2]
    if not slots:
        return None

    def arrays(elements: Sequence[tuple[tuple[object, ...], dict[str, str]]]) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        fixed = np.array([classes.setdefault(key, len(classes)) for key, _ in elements], dtype=np.int64)
        per_slot = []
        for slot in slots:
            col = np.full(len(elements), -1, dtype=np.int64)
            for i, (_, vals) in enumerate(elements):
                if slot in vals:
                    if vals[slot] not in values[slot]:
                        return fixed, ()
                    col[i] = values[slot][vals[slot]]
            per_slot.append(col)
        return fixed, tuple(per_slot)

    s_fixed, s_vals = arrays(states)
    a_fixed, a_vals = arrays(actions)
    z_fixed, z_vals = arrays(observations)
    if not (s_vals and a_vals and z_vals):
        return None
    try:
        sym = PermutationSymmetry(
            n_values=tuple(len(values[slot]) for slot in slots),
            state_fixed=s_fixed, state_values=s_vals,
            action_fixed=a_fixed, action_values=a_vals,
            obs_fixed=z_fixed, obs_values=z_vals,
        )
        sym.verify(pomdp)
    except SymmetryError:
        return None
    return sym
