"""Exact value symmetries of a POMDP: interchangeable values of a state factor (private).

A :class:`PermutationSymmetry` says that states, actions and observations carry values of some
*slots* (for the dialog models: the item and the recipient) and that renaming the values of a slot
(the same renaming in states, actions and observations) maps the POMDP onto itself. Then the optimal
value is invariant: ``V*(sigma b) = V*(b)``. The solver uses it to store both bounds in a canonical
frame (the values of each slot sorted by their marginal probability), so one upper-bound point or one
alpha vector serves every belief of its orbit. Any permutation of the group gives valid bounds, so
the canonical frame only has to be a cheap good guess, not a true canonical form.

:func:`PermutationSymmetry.verify` checks invariance under a generating set of transpositions, so a
wrong description is rejected instead of giving wrong bounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from dialog.pomdp.errors import SymmetryError
from dialog.pomdp.problem import POMDP

__all__ = ["PermutationSymmetry", "SymmetryError"]


class _Keys:
    """Integer codes of (fixed class, slot values) for one kind of element (states, actions, obs)."""

    def __init__(self, fixed: np.ndarray, values: tuple[np.ndarray, ...], sizes: tuple[int, ...]) -> None:
        self.fixed = np.asarray(fixed, dtype=np.int64)
        self.values = tuple(np.asarray(v, dtype=np.int64) for v in values)
        self.strides = []
        stride = 1
        for size in sizes:
            self.strides.append(stride)
            stride *= size + 1
        self.base = self.fixed * stride
        self.codes = self.encode(self.values)
        order = np.argsort(self.codes, kind="stable")
        self.sorted_codes = self.codes[order]
        self.order = order
        if np.any(np.diff(self.sorted_codes) == 0):
            raise SymmetryError("two elements have the same fixed class and slot values")

    def encode(self, values: tuple[np.ndarray, ...]) -> np.ndarray:
        code = self.base.copy() if values[0].ndim == 1 else np.broadcast_to(self.base, values[0].shape).copy()
        for v, stride in zip(values, self.strides):
            code = code + (v + 1) * stride
        return code

    def lookup(self, codes: np.ndarray) -> np.ndarray:
        """Indices of the elements with ``codes``; ``-1`` where there is none."""
        pos = np.clip(np.searchsorted(self.sorted_codes, codes), 0, self.sorted_codes.size - 1)
        found = self.sorted_codes[pos] == codes
        return np.where(found, self.order[pos], -1)

    def permuted(self, perms: tuple[np.ndarray, ...]) -> np.ndarray:
        """The index each element goes to when slot k's values are renamed by ``perms[k]``."""
        new = tuple(np.where(v >= 0, p[np.maximum(v, 0)], -1) for v, p in zip(self.values, perms))
        return self.lookup(self.encode(new))


@dataclass(frozen=True, eq=False, slots=True)
class PermutationSymmetry:
    """Slots whose values may be renamed without changing the POMDP.

    Attributes:
        n_values: number of interchangeable values of each slot.
        state_fixed, action_fixed, obs_fixed: an int class per state / action / observation that no
            renaming changes (e.g. the kind of action, the task); elements with different classes are
            never mapped onto each other.
        state_values, action_values, obs_values: per slot, an int array with each element's value
            index in ``0 .. n_values[k]-1``, or ``-1`` when the element has no value of that slot.
    """

    n_values: tuple[int, ...]
    state_fixed: np.ndarray
    state_values: tuple[np.ndarray, ...]
    action_fixed: np.ndarray
    action_values: tuple[np.ndarray, ...]
    obs_fixed: np.ndarray
    obs_values: tuple[np.ndarray, ...]

    def keys(self) -> tuple[_Keys, _Keys, _Keys]:
        return (
            _Keys(self.state_fixed, self.state_values, self.n_values),
            _Keys(self.action_fixed, self.action_values, self.n_values),
            _Keys(self.obs_fixed, self.obs_values, self.n_values),
        )

    def verify(self, pomdp: POMDP, atol: float = 1e-9) -> None:
        """Check that renaming the values of any slot maps ``pomdp`` onto itself.

        It checks the swap of values 0 and 1 and the cyclic shift of all values; the two generate
        every permutation of a slot, so this proves invariance under the whole group.

        Raises:
            SymmetryError: naming the first slot, value and part (T, O or R) that breaks it.
        """
        n_s, n_a, n_z = pomdp.n_states, pomdp.n_actions, pomdp.n_observations
        for name, arrays, n in (("state", self.state_values, n_s), ("action", self.action_values, n_a),
                                ("observation", self.obs_values, n_z)):
            if len(arrays) != len(self.n_values) or any(v.shape != (n,) for v in arrays):
                raise SymmetryError(f"{name} slot values do not fit the model's {n} {name}s")
            for v, size in zip(arrays, self.n_values):
                if v.max(initial=-1) >= size or v.min(initial=-1) < -1:
                    raise SymmetryError(f"a {name} value index is out of range")
        skeys, akeys, zkeys = self.keys()
        stack = sp.csr_array(sp.vstack([sp.csr_array(t) for t in pomdp.transitions], format="csr"))
        obs, rew = pomdp.observation_probs, pomdp.rewards
        for k, size in enumerate(self.n_values):
            # the swap (0 1) and the cycle (0 1 ... n-1) generate all permutations of a slot
            for name, gen in (("swap", np.r_[1, 0, 2:size]), ("cycle", np.r_[1:size, 0])):
                if size < 2:
                    continue
                perms = tuple(np.arange(s) for s in self.n_values)
                perms = perms[:k] + (gen.astype(np.int64),) + perms[k + 1:]
                j = name
                sigma, pi, rho = skeys.permuted(perms), akeys.permuted(perms), zkeys.permuted(perms)
                where = f"slot {k}, {j} of its values"
                for part, p in (("state", sigma), ("action", pi), ("observation", rho)):
                    if (p < 0).any():
                        raise SymmetryError(f"{where}: some {part} has no image")
                if np.max(np.abs(rew[pi][:, sigma] - rew)) > atol:
                    raise SymmetryError(f"{where}: rewards R are not invariant")
                if np.max(np.abs(obs[pi][:, sigma][:, :, rho] - obs)) > atol:
                    raise SymmetryError(f"{where}: observation probabilities O are not invariant")
                rows = (pi[:, None] * n_s + sigma[None, :]).ravel()
                moved = stack[rows][:, sigma]
                diff = moved - stack
                if diff.nnz and np.max(np.abs(diff.data)) > atol:
                    raise SymmetryError(f"{where}: transitions T are not invariant")


class Canonicalizer:
    """Maps beliefs over the solver's kept states to the canonical frame (slot values by marginal)."""

    def __init__(self, sym: PermutationSymmetry, keep: np.ndarray) -> None:
        skeys, akeys, _ = sym.keys()
        self.sym = sym
        self.n_values = sym.n_values
        full_index = np.full(sym.state_fixed.size, -1, dtype=np.int64)
        full_index[keep] = np.arange(keep.size)
        self.keep = keep
        self.values = tuple(v[keep] for v in sym.state_values)
        self.base = skeys.base[keep]
        self.strides = skeys.strides
        self.skeys = skeys
        self.akeys = akeys
        self.full_index = full_index
        # per slot: a kept state holding each value (to read off the value renaming of a frame)
        self.rep = []
        for v, size in zip(self.values, self.n_values):
            rep = np.full(size, -1, dtype=np.int64)
            rows = np.flatnonzero(v >= 0)
            rep[v[rows]] = rows
            self.rep.append(rep)
        # indicator matrices (n, n_values[k]) for slot marginals
        self.ind = []
        for v, size in zip(self.values, self.n_values):
            m = np.zeros((keep.size, size))
            rows = np.flatnonzero(v >= 0)
            m[rows, v[rows]] = 1.0
            self.ind.append(m)

    def frames(self, x: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
        """For rows ``x`` ``(L, n)``: ``target`` ``(L, n)`` (kept index each state goes to) and, per
        slot, ``order`` ``(L, n_values)`` (the real value at each canonical position)."""
        n_rows = x.shape[0]
        code = np.broadcast_to(self.base, (n_rows, self.base.size)).copy()
        orders = []
        for v, ind, stride in zip(self.values, self.ind, self.strides):
            marg = x @ ind
            order = np.argsort(-marg, axis=1, kind="stable")
            rank = np.empty_like(order)
            np.put_along_axis(rank, order, np.arange(order.shape[1])[None, :].repeat(n_rows, 0), axis=1)
            new = np.where(v[None, :] >= 0, np.take_along_axis(rank, np.maximum(v, 0)[None, :].repeat(n_rows, 0), 1), -1)
            code += (new + 1) * stride
            orders.append(order)
        full = self.skeys.lookup(code)
        target = self.full_index[full]
        return target, orders

    def canon(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        """Rows of ``x`` moved to their canonical frames, with the frames."""
        target, orders = self.frames(x)
        out = np.zeros_like(x)
        np.put_along_axis(out, target, x, axis=1)
        return out, target, orders

    def real_action(self, action: int, orders: list[np.ndarray]) -> int:
        """The real action of canonical ``action`` in a frame given by one row's ``orders``."""
        vals = tuple(
            np.array([o[v] if v >= 0 else -1]) for v, o in zip((av[action] for av in self.akeys.values), orders)
        )
        code = self.akeys.base[action] + sum((v + 1) * s for v, s in zip(vals, self.akeys.strides))
        return int(self.akeys.lookup(np.asarray(code))[0])

    def action_in_frame(self, action: int, frame: np.ndarray) -> int:
        """The real action of stored ``action`` for a vector used in ``frame`` (``vector[frame]``)."""
        orders = []
        for v, rep in zip(self.values, self.rep):
            f = v[frame[rep]]  # the stored value that each real value is renamed to
            inv = np.empty_like(f)
            inv[f] = np.arange(f.size)
            orders.append(inv)
        return self.real_action(action, orders)


@dataclass(frozen=True, eq=False, slots=True)
class RenamedVectors:
    """Alpha vectors written as renamed copies of a few base vectors: the compact form of an
    unfolded symmetric policy.

    Plain vector ``k`` is ``base[base_index[k]][state_map]``, where ``state_map`` sends each state
    to the state whose slot values are ``renaming``'s images of its own (``renamings[frame_index[k]]``
    holds, slot after slot, the image of each value). Expanding is a gather, so the vectors come
    back bit for bit: the same values and the same argmax as the explicit vectors.

    Attributes:
        base: ``(B, |S|)`` the base (canonical) vectors over all states.
        base_index: ``(K,)`` the base vector of each plain vector.
        frame_index: ``(K,)`` the renaming of each plain vector, a row of ``renamings``.
        renamings: ``(F, sum(n_values))`` the distinct renamings used.
        n_values: the number of values of each slot.
        state_fixed, state_values: the states' classes and slot values (as in
            :class:`PermutationSymmetry`), over all states.
    """

    base: np.ndarray
    base_index: np.ndarray
    frame_index: np.ndarray
    renamings: np.ndarray
    n_values: tuple[int, ...]
    state_fixed: np.ndarray
    state_values: tuple[np.ndarray, ...]

    @property
    def n_vectors(self) -> int:
        return int(self.base_index.size)

    def state_maps(self) -> np.ndarray:
        """``(F, |S|)``: for each renaming, the state each state's value is read from."""
        keys = _Keys(self.state_fixed, self.state_values, self.n_values)
        n_f = self.renamings.shape[0]
        code = np.broadcast_to(keys.base, (n_f, keys.base.size)).copy()
        start = 0
        for v, size, stride in zip(keys.values, self.n_values, keys.strides):
            perm = self.renamings[:, start:start + size]
            start += size
            new = np.where(v[None, :] >= 0, np.take_along_axis(perm, np.broadcast_to(np.maximum(v, 0), (n_f, v.size)), 1), -1)
            code += (new + 1) * stride
        maps = keys.lookup(code)
        if (maps < 0).any():
            raise ValueError("a renaming sends some state outside the model")
        return maps

    def expand(self) -> np.ndarray:
        """The plain vectors ``(K, |S|)``."""
        maps = self.state_maps()
        return np.take_along_axis(self.base[self.base_index], maps[self.frame_index], axis=1)


def renamed_vectors(canon: Canonicalizer, keep_full: np.ndarray, n_full: int, base_kept: np.ndarray,
                    base_index: np.ndarray, frames: list[np.ndarray]) -> RenamedVectors:
    """The compact form of plain vectors ``base_kept[base_index[k]][frames[k]]`` (over the kept
    states ``keep_full``, zero on the other states of the ``n_full``)."""
    sym = canon.sym
    base = np.zeros((base_kept.shape[0], n_full))
    base[:, keep_full] = base_kept
    stacked = np.asarray(frames, dtype=np.int64).reshape(len(frames), canon.keep.size)
    # per slot, the value each real value is read from
    table = np.concatenate([v[stacked[:, rep]] for v, rep in zip(canon.values, canon.rep)], axis=1)
    renamings, frame_index = np.unique(table, axis=0, return_inverse=True)
    small = np.int16 if max(canon.n_values) < 1 << 15 else np.int32
    return RenamedVectors(
        base=base, base_index=np.asarray(base_index, dtype=np.int32), frame_index=frame_index.ravel().astype(np.int32),
        renamings=renamings.astype(small), n_values=tuple(int(x) for x in sym.n_values),
        state_fixed=np.asarray(sym.state_fixed, dtype=np.int64), state_values=tuple(np.asarray(v, dtype=np.int64) for v in sym.state_values),
    )
