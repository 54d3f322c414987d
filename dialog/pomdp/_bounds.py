"""The two value bounds the solver refines (private to :mod:`dialog.pomdp.solver`).

``LowerBound`` is a growing set of alpha vectors (each the value of a policy tree, so every maximum
over them is an achievable value). ``UpperBound`` is the sawtooth interpolation: corner values from
the fast informed bound plus belief points whose values came from Bellman backups of the bound
itself. Both work on unnormalised beliefs over the solver's kept states.

The estimates at the end size the bound precomputation before it starts (see :func:`memory_budget`,
:func:`working_bytes`, :func:`fib_cost`), and the iterative bounds replace the exact ones when a
model is too large to factorise within the time limit.
"""

from __future__ import annotations

import os
import resource
import time
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from dialog.pomdp._compiled import SolverModel

__all__: list[str] = []

# Work arrays of the sawtooth are split so that no temporary exceeds this many floats.
_CHUNK = 2_000_000


class LowerBound:
    """Alpha vectors with their actions; kept free of pointwise-dominated vectors.

    Every vector also remembers what it was built from: for each (action, observation) pair of its
    action, the id of the successor vector and the renaming (frame) it was used in. A vector that is
    dropped because a new one dominates it is *replaced* by that one (a pointwise better successor
    keeps every backup that used it valid), so the record stays a closed policy graph.
    """

    def __init__(self, n: int, capacity: int = 256) -> None:
        self._buf = np.empty((capacity, n))
        self._act = np.empty(capacity, dtype=np.intp)
        self._ids = np.empty(capacity, dtype=np.int64)
        self.size = 0
        self.next_id = 0
        self.succ: dict[int, tuple[np.ndarray | None, np.ndarray | None]] = {}
        self.replaced: dict[int, int] = {}

    @property
    def vectors(self) -> np.ndarray:
        return self._buf[: self.size]

    @property
    def actions(self) -> np.ndarray:
        return self._act[: self.size]

    @property
    def ids(self) -> np.ndarray:
        return self._ids[: self.size]

    def values(self, beliefs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For beliefs ``(L, n)``: (max value, index of the best vector) per row."""
        scores = beliefs @ self.vectors.T
        best = np.argmax(scores, axis=1)
        return scores[np.arange(scores.shape[0]), best], best

    def value(self, b: np.ndarray) -> float:
        return float(np.max(self.vectors @ b))

    def resolve(self, vid: int) -> int:
        """The id of the active vector standing for ``vid`` (itself or what replaced it)."""
        while vid in self.replaced:
            vid = self.replaced[vid]
        return vid

    def add(self, vector: np.ndarray, action: int, succ_ids: np.ndarray | None = None,
            frames: np.ndarray | None = None, tol: float = 1e-12) -> int:
        """Add ``vector`` unless an existing one dominates it; drop those it dominates.

        Args:
            succ_ids: ids of the successor vectors, one per pair of ``action``; ``None``: the
                vector is its own successor (a blind policy's value).
            frames: per pair, the renaming the successor was used in (``None``: no renaming).

        Returns:
            The id of the vector now standing for ``vector`` (a dominating one if it was not added).
        """
        cur = self.vectors
        if self.size:
            better = np.flatnonzero(np.all(cur >= vector - tol, axis=1))
            if better.size:
                return int(self._ids[better[0]])
        vid = self.next_id
        self.next_id += 1
        if self.size:
            dominated = np.all(cur <= vector + tol, axis=1)
            if dominated.any():
                for old in self._ids[: self.size][dominated]:
                    self.replaced[int(old)] = vid
                    self.succ.pop(int(old), None)
                keep = ~dominated
                k = int(keep.sum())
                self._buf[:k] = cur[keep]
                self._act[:k] = self._act[: self.size][keep]
                self._ids[:k] = self._ids[: self.size][keep]
                self.size = k
        if self.size == self._buf.shape[0]:
            self._buf = np.concatenate([self._buf, np.empty_like(self._buf)])
            self._act = np.concatenate([self._act, np.empty_like(self._act)])
            self._ids = np.concatenate([self._ids, np.empty_like(self._ids)])
        self._buf[self.size] = vector
        self._act[self.size] = action
        self._ids[self.size] = vid
        self.size += 1
        self.succ[vid] = (None if succ_ids is None else np.asarray(succ_ids, dtype=np.int64), frames)
        return vid


class UpperBound:
    """Sawtooth upper bound: ``c.b + min(0, min_i delta_i * min_{s in supp p_i} b_s / p_i,s)``.

    ``c`` holds the corner values, ``p_i`` normalised belief points and ``delta_i = v_i - c.p_i``.
    The formula is homogeneous of degree one, as the true value is on the kept states.
    """

    def __init__(self, corners: np.ndarray, capacity: int = 256) -> None:
        self.c = np.asarray(corners, dtype=np.float64)
        n = self.c.size
        self._inv = np.empty((capacity, n))
        self._add = np.empty((capacity, n))
        self._pts = np.empty((capacity, n))
        self._delta = np.empty(capacity)
        self._inv32 = np.empty((capacity, n), dtype=np.float32)
        self._add32 = np.empty((capacity, n), dtype=np.float32)
        self.size = 0

    @property
    def points(self) -> np.ndarray:
        return self._pts[: self.size]

    def values(self, beliefs: np.ndarray) -> np.ndarray:
        """The bound at each row of ``beliefs`` ``(L, n)`` (unnormalised rows allowed).

        The best point for each row is picked with single-precision ratios (twice as fast); its
        term is then recomputed in double precision, so the value returned is exactly the term of
        a real point and a valid upper bound even when rounding picked a slightly worse point.
        """
        base = beliefs @ self.c
        if self.size == 0 or beliefs.shape[0] == 0:
            return base
        n = self.c.size
        inv, add = self._inv32[: self.size], self._add32[: self.size]
        delta32 = self._delta[: self.size].astype(np.float32)
        pick = np.empty(beliefs.shape[0], dtype=np.intp)
        step = max(1, _CHUNK // max(1, self.size * n))
        b32 = beliefs.astype(np.float32)
        for start in range(0, beliefs.shape[0], step):
            block = b32[start : start + step]
            ratio = (block[:, None, :] * inv[None] + add[None]).min(axis=2)
            pick[start : start + step] = np.argmin(ratio * delta32[None], axis=1)
        ratio64 = (beliefs * self._inv[pick] + self._add[pick]).min(axis=1)
        return base + np.minimum(0.0, self._delta[pick] * ratio64)

    def value(self, b: np.ndarray) -> float:
        return float(self.values(b[None])[0])

    def add(self, b: np.ndarray, v: float) -> bool:
        """Add the point ``(b, v)`` (``b`` normalised) if it lowers the bound at ``b``.

        Points made redundant by the new one are dropped: if the new point's sawtooth term at
        ``p_j`` is already below ``v_j``, it is below point j's term at every belief.
        """
        delta = v - float(b @ self.c)
        if delta >= 0.0:
            return False
        if self.size and self.value(b) <= v + 1e-12:
            return False
        support = b > 0
        inv = np.where(support, 1.0 / np.where(support, b, 1.0), 0.0)
        add = np.where(support, 0.0, np.inf)
        if self.size:
            pts = self.points
            ratio = (pts * inv[None] + add[None]).min(axis=1)
            implied = pts @ self.c + delta * ratio
            redundant = implied <= (self._delta[: self.size] + pts @ self.c) + 1e-12
            if redundant.any():
                keep = ~redundant
                k = int(keep.sum())
                for arr in (self._inv, self._add, self._pts, self._delta, self._inv32, self._add32):
                    arr[:k] = arr[: self.size][keep]
                self.size = k
        if self.size == self._pts.shape[0]:
            self._inv = np.concatenate([self._inv, np.empty_like(self._inv)])
            self._add = np.concatenate([self._add, np.empty_like(self._add)])
            self._pts = np.concatenate([self._pts, np.empty_like(self._pts)])
            self._delta = np.concatenate([self._delta, np.empty_like(self._delta)])
            self._inv32 = np.concatenate([self._inv32, np.empty_like(self._inv32)])
            self._add32 = np.concatenate([self._add32, np.empty_like(self._add32)])
        i = self.size
        self._inv32[i] = np.minimum(inv, 1e38).astype(np.float32)  # only used to pick points
        self._add32[i] = add.astype(np.float32)
        self._inv[i], self._add[i], self._pts[i], self._delta[i] = inv, add, b, delta
        self.size += 1
        return True


# --------------------------------------------------------------------------- resource estimates
#
# The bound precomputation (blind policies, MDP values, the fast informed bound) and every backup
# hold matrices whose size follows from |S|, |A|, |Z| and the transitions' non-zeros alone, so
# they are estimated before anything is built: a model that cannot fit is refused with the
# numbers, and a phase that would not finish in its share of the time limit is done a cheaper
# (still valid) way. The rates are deliberately low (a slow laptop), so the estimates err long.

#: Bytes of one stored sparse non-zero (float64 value and int32 index).
_NNZ_BYTES = 12
#: Sparse LU work (``n * nnz``) and sparse products (``nnz * columns``) per second.
_LU_RATE = 1.0e9
_PRODUCT_RATE = 1.0e9
#: Seconds to build one stored non-zero of the fast informed bound's matrices.
_BUILD_SECONDS = 60e-9
#: Alpha vectors assumed when sizing the scores of one backup.
_VECTORS = 256


def memory_budget(limit: float | None = None) -> int:
    """Bytes the solver may use: ``limit``, else ``$CCGDIALOG_SOLVER_MEMORY`` (bytes, or with K/M/G), else
    80 % of the memory the machine has free (and at most the process's address-space limit).

    Raises:
        ValueError: a limit (or the variable) that is not a positive number of bytes.
    """
    if limit is None:
        raw = os.environ.get("CCGDIALOG_SOLVER_MEMORY", "").strip()
        if raw:
            scale = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30}.get(raw[-1].lower(), 1)
            try:
                limit = float(raw[:-1] if scale != 1 else raw) * scale
            except ValueError:
                limit = float("nan")
            if not limit > 0 or limit == float("inf"):
                raise ValueError(f"CCGDIALOG_SOLVER_MEMORY must be a number of bytes such as 2G or 512M, found {raw!r}")
    elif not limit > 0:
        raise ValueError(f"memory_limit must be a positive number of bytes, found {limit!r}")
    if limit is not None and limit > 0:
        return int(limit)
    free = 4 << 30
    try:
        free = int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
        try:
            with open("/proc/meminfo", encoding="ascii") as handle:  # reclaimable cache counts as free
                for line in handle:
                    if line.startswith("MemAvailable:"):
                        free = int(line.split()[1]) * 1024
                        break
        except OSError:
            pass
    except (ValueError, OSError, AttributeError):
        pass
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY and soft > 0:
        free = min(free, soft)
    return int(0.8 * free)


def working_bytes(n: int, n_actions: int, n_obs: int, nnz: int) -> tuple[int, int]:
    """(bytes of the solver's model matrices, bytes of one backup's temporaries), before the model is built.

    The model keeps the observation array and one row per (action, observation) pair, and the
    transitions twice (per action and stacked); a backup makes a few ``pairs x n`` arrays.
    """
    pairs = n_actions * n_obs
    model = 8 * n_actions * n * n_obs + 8 * pairs * n + 2 * _NNZ_BYTES * nnz + 8 * n_actions * n
    backup = 6 * 8 * pairs * n + 8 * pairs * _VECTORS
    return int(model), int(backup)


def lu_seconds(n: int, nnz: int) -> float:
    """Estimated seconds of one sparse LU solve of an ``n x n`` system with ``nnz`` non-zeros."""
    return n * max(nnz, n) / _LU_RATE


def fib_cost(model: SolverModel) -> tuple[int, float, int]:
    """(bytes, seconds to build it and make one sweep, stored non-zeros) of the fast informed bound.

    Its matrices hold, per action, a row ``(z, s)`` for every observation the action can give with
    the entries ``T_a(s, s') O(a, s', z)``: as many non-zeros as there are (s, s', z) with both
    factors positive, counted exactly here without building anything.
    """
    m = model
    total = 0
    for a in range(m.n_actions):
        t = m.T[a]
        if t.nnz == 0:
            continue
        into = np.bincount(t.indices, minlength=m.n)
        obs = (m.O[a] > 0).sum(axis=1)
        total += int(into @ obs)
    # the blocks, their stacked copy and the final array exist at once while it is built
    size = 3 * _NNZ_BYTES * total
    seconds = total * _BUILD_SECONDS + total * m.n_actions / _PRODUCT_RATE
    return size, seconds, total


def blind_by_iteration(model: SolverModel, deadline: float, tol: float = 1e-9) -> np.ndarray:
    """Lower bounds on the blind policies' values by iterating ``alpha <- R_a + gamma T_a alpha`` until ``deadline``.

    Started from ``min(0, min R_a) / (1 - gamma)``, below the true value, the iterates rise
    monotonically towards it, so each is a valid alpha vector (it is at most its own backup).
    For models too large to factorise in the time limit.
    """
    m = model
    gamma = m.gamma
    out = np.empty((m.n_actions, m.n))
    for a, t in enumerate(m.T):
        r = m.R[a]
        v = np.full(m.n, min(0.0, float(r.min())) / (1.0 - gamma))
        for _ in range(10_000):
            new = r + gamma * (t @ v)
            done = float(np.max(np.abs(new - v))) <= tol
            v = np.maximum(new, v)
            if done or time.perf_counter() >= deadline:
                break
        out[a] = v
    return out


def mdp_by_iteration(model: SolverModel, deadline: float, tol: float = 1e-9) -> np.ndarray:
    """Upper bounds ``(n, A)`` on the MDP's optimal Q-values by value iteration from above, until ``deadline``.

    Started from ``max(0, max R) / (1 - gamma)``, above the optimal value, the Bellman operator is
    monotone and every iterate stays an upper bound; for models too large to solve exactly.
    """
    m = model
    gamma = m.gamma
    top = max(0.0, float(m.R.max()) if m.R.size else 0.0) / (1.0 - gamma)
    q = np.full((m.n, m.n_actions), top)
    for _ in range(10_000):
        v = q.max(axis=1)
        new = np.minimum(m.R.T + gamma * np.column_stack([t @ v for t in m.T]), q)
        change = float(np.max(q - new)) if q.size else 0.0
        q = new
        if change <= tol or time.perf_counter() >= deadline:
            break
    return q
