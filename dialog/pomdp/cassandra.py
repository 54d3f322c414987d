"""Cassandra ``.pomdp`` files: a reader for the whole format and a writer of its compact syntax.

The format (Tony Cassandra's, read by pomdp-solve, SARSOP, APPL and most POMDP
tools) is a preamble (``discount``, ``values``, ``states``, ``actions``,
``observations``), an optional ``start`` belief, then ``T``, ``O`` and ``R``
entries. Entries may use names or 0-based numbers, ``*`` for "every", and whole
rows or matrices (``identity``, ``uniform``, ``reset`` for the start belief);
a later entry overrides what earlier ones set. ``#`` starts a comment.

:func:`loads` / :func:`read_pomdp` return a :class:`dialog.POMDP` whose reward
``R(a, s)`` is the expectation of the file's ``R(a, s, s', o)`` over ``s'`` and
``o`` (costs are negated). States that every action keeps in place with zero
reward are marked terminal. :func:`dumps` / :func:`write_pomdp` write a model
back compactly: a default per kind shared by most actions under ``*``, a
default row per action, then only the cells that differ.

>>> p = loads('''discount: 0.95
... values: reward
... states: left right
... actions: listen open
... observations: hear-left hear-right
... T: listen identity
... T: open uniform
... O: listen
... 0.85 0.15
... 0.15 0.85
... O: open uniform
... R: listen : * : * : * -1
... R: open : left : * : * -100
... R: open : right : * : * 10
... ''')
>>> p.rewards.tolist()
[[-1.0, -1.0], [-100.0, 10.0]]
>>> loads(dumps(p)).fingerprint() == p.fingerprint()
True
"""

from __future__ import annotations

import bisect
import os
import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.sparse as sp

from dialog.pomdp.errors import CassandraError, POMDPError
from dialog.pomdp.problem import POMDP
from grammars import atomic_write

__all__ = [
    "CassandraError",
    "MAX_CELLS",
    "MAX_ENTRIES",
    "dumps",
    "loads",
    "read_pomdp",
    "write_pomdp",
]

_TOKEN = re.compile(r"#[^\n]*|:|[^\s:#]+")
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_\-]*\Z")
_INT = re.compile(r"[0-9]+\Z")
_PREAMBLE = ("discount", "values", "states", "actions", "observations")
_RESERVED = frozenset(
    {"discount", "values", "states", "actions", "observations", "start", "include", "exclude",
     "reward", "cost", "uniform", "identity", "reset", "T", "O", "R"}
)


# --------------------------------------------------------------------------- reading


@dataclass(slots=True)
class _Stmt:
    """One T/O/R entry: indices (None = wildcard), its kind and its value."""

    kind: str  # "cell", "row", "matrix"
    a: int | None
    s: int | None
    s2: int | None
    z: int | None
    value: Any  # float, 1-D/2-D array, or "identity" / "uniform" / "reset"
    tok: int  # token index of the entry's first token (for error positions)

    def sets_all(self) -> bool:
        """Whether the entry sets every cell of the action's matrix (so earlier entries do not matter)."""
        if self.kind == "matrix":
            return True
        if self.kind == "row":
            return self.s is None
        return self.s is None and self.s2 is None and self.z is None


class _Reader:
    def __init__(self, text: str, path: str) -> None:
        self.text = text
        self.path = path
        toks: list[str] = []
        offs: list[int] = []
        for m in _TOKEN.finditer(text):
            t = m.group()
            if t[0] != "#":
                toks.append(t)
                offs.append(m.start())
        self.toks = toks
        self.offs = offs
        self.pos = 0
        self._line_starts: list[int] | None = None
        self.discount: float | None = None
        self.cost = False
        self.names: dict[str, list[str] | None] = {}
        self.sizes: dict[str, int] = {}
        self.index: dict[str, dict[str, int]] = {}
        self.start: np.ndarray | None = None
        self.t_stmts: list[_Stmt] = []
        self.r_stmts: list[_Stmt] = []
        self.obs: np.ndarray | None = None
        self.o_last: list[int] = []
        self.specs_started = False

    # -- positions and errors -------------------------------------------------

    def error(self, message: str, tok: int | None = None) -> CassandraError:
        if tok is None:
            tok = self.pos
        if self._line_starts is None:
            self._line_starts = [0] + [m.end() for m in re.finditer(r"\n", self.text)]
        if tok < len(self.offs):
            off = self.offs[tok]
        else:  # end of file: point just past the last token
            off = (self.offs[-1] + len(self.toks[-1])) if self.toks else 0
        line = bisect.bisect_right(self._line_starts, off)
        start = self._line_starts[line - 1]
        end = self.text.find("\n", start)
        source = self.text[start : end if end >= 0 else len(self.text)]
        return CassandraError(message, self.path, line, off - start + 1, source)

    def peek(self, k: int = 0) -> str | None:
        i = self.pos + k
        return self.toks[i] if i < len(self.toks) else None

    def take(self) -> str:
        if self.pos >= len(self.toks):
            raise self.error("unexpected end of file")
        t = self.toks[self.pos]
        self.pos += 1
        return t

    def expect(self, what: str) -> None:
        t = self.peek()
        if t != what:
            raise self.error(f"expected {what!r}, found {'end of file' if t is None else repr(t)}")
        self.pos += 1

    def at_statement(self, k: int = 0) -> bool:
        """Whether the token at pos+k begins a new preamble line, start or entry."""
        t = self.peek(k)
        if t is None:
            return True
        nxt = self.peek(k + 1)
        if t in _PREAMBLE or t in ("T", "O", "R"):
            return nxt == ":"
        if t == "start":
            return nxt in (":", "include", "exclude")
        return False

    def numbers(self, n: int, what: str) -> np.ndarray:
        chunk = self.toks[self.pos : self.pos + n]
        if len(chunk) < n:
            raise self.error(f"expected {n} numbers for {what}, found only {len(chunk)} before the end of file", len(self.toks))
        try:
            values = np.array(chunk, dtype=np.float64)
        except ValueError:
            for k, t in enumerate(chunk):
                try:
                    float(t)
                except ValueError:
                    expected = f"a number for {what}" if n == 1 else f"{n} numbers for {what} (found {k} before it)"
                    raise self.error(f"expected {expected}, found {t!r}", self.pos + k) from None
            raise  # pragma: no cover - numpy and float() disagree
        if not np.all(np.isfinite(values)):
            bad = int(np.flatnonzero(~np.isfinite(values))[0])
            raise self.error(f"expected a finite number for {what}, found {chunk[bad]!r}", self.pos + bad)
        self.pos += n
        return values

    def number(self, what: str) -> float:
        return float(self.numbers(1, what)[0])

    # -- preamble ----------------------------------------------------------------

    def parse(self) -> POMDP:
        if not self.toks:
            raise CassandraError("empty file: expected a POMDP preamble (discount, values, states, actions, observations)", self.path)
        while self.pos < len(self.toks):
            t = self.peek()
            if t in _PREAMBLE and self.peek(1) == ":":
                if self.specs_started:
                    raise self.error(f"{t!r} must come before the T, O and R entries")
                self.preamble(t)
            elif t == "start" and self.peek(1) in (":", "include", "exclude"):
                if self.specs_started:
                    raise self.error("'start' must come before the T, O and R entries")
                self.parse_start()
            elif t in ("T", "O", "R") and self.peek(1) == ":":
                self.entry(t)
            else:
                raise self.error(f"expected 'T:', 'O:', 'R:', 'start' or a preamble line, found {t!r}")
        return self.finish()

    def preamble(self, key: str) -> None:
        first = self.pos
        self.pos += 2
        if key in self.sizes or (key == "discount" and self.discount is not None) or (key == "values" and "values" in self.names):
            raise self.error(f"{key!r} is given twice", first)
        if key == "discount":
            d = self.number("the discount")
            if not 0.0 < d <= 1.0:
                raise self.error(f"the discount must be in (0, 1], found {d}", self.pos - 1)
            self.discount = d
        elif key == "values":
            v = self.take()
            if v not in ("reward", "cost"):
                raise self.error(f"expected 'reward' or 'cost', found {v!r}", self.pos - 1)
            self.cost = v == "cost"
            self.names["values"] = None
        else:
            t = self.peek()
            if t is not None and _INT.match(t) and self.at_statement(1):
                n = int(t)
                self.pos += 1
                if n < 1:
                    raise self.error(f"expected at least one of the {key}, found {n}", self.pos - 1)
                self.sizes[key] = n
                self.names[key] = None
                self.index[key] = {}
            else:
                names: list[str] = []
                seen: dict[str, int] = {}
                while not self.at_statement():
                    tok = self.pos
                    name = self.take()
                    if name == "*" or not name[0].isalpha() and name[0] != "_":
                        raise self.error(f"expected a name (not starting with a digit) in the {key} list, found {name!r}", tok)
                    if name in seen:
                        raise self.error(f"duplicate name {name!r} in the {key} list", tok)
                    seen[name] = len(names)
                    names.append(name)
                if not names:
                    raise self.error(f"expected a count or a list of names for {key}")
                self.sizes[key] = len(names)
                self.names[key] = names
                self.index[key] = seen

    def require_preamble(self) -> None:
        for key in ("states", "actions", "observations"):
            if key not in self.sizes:
                raise self.error(f"'{key}:' must be given before this line")
        if self.obs is None:
            n_a, n_s, n_z = self.sizes["actions"], self.sizes["states"], self.sizes["observations"]
            # O is dense (A, S', Z) and each T is filled in a dense (S, S) scratch matrix:
            # refuse sizes that cannot be held instead of failing deep inside numpy
            if n_a * n_s * n_z > MAX_CELLS or n_s * n_s > MAX_CELLS:
                raise self.error(
                    f"the model is too large: {n_s} states, {n_a} actions, {n_z} observations need "
                    f"{max(n_a * n_s * n_z, n_s * n_s):,} cells in one array; at most {MAX_CELLS:,} are read"
                )
            self.obs = np.zeros((n_a, n_s, n_z))
            self.o_last = [-1] * n_a

    def ref(self, kind: str, wildcard: bool = True) -> int | None:
        tok = self.pos
        t = self.take()
        if t == "*":
            if not wildcard:
                raise self.error(f"expected one of the {kind}, found '*'", tok)
            return None
        n = self.sizes[kind]
        if _INT.match(t):
            i = int(t)
            if i >= n:
                raise self.error(f"{kind[:-1]} number {i} out of range 0..{n - 1}", tok)
            return i
        i2 = self.index[kind].get(t)
        if i2 is None:
            if t == ":" or t in _RESERVED:
                raise self.error(f"expected a {kind[:-1]} name, number or '*', found {t!r}", tok)
            raise self.error(f"unknown {kind[:-1]} {t!r}", tok)
        return i2

    def parse_start(self) -> None:
        self.require_preamble()
        first = self.pos
        self.pos += 1
        n = self.sizes["states"]
        if self.start is not None:
            raise self.error("'start' is given twice", first)
        mode = self.take()
        if mode in ("include", "exclude"):
            self.expect(":")
            chosen = np.zeros(n, dtype=bool)
            count = 0
            while not self.at_statement():
                s = self.ref("states", wildcard=False)
                assert s is not None
                chosen[s] = True
                count += 1
            if not count:
                raise self.error(f"expected state names or numbers after 'start {mode}:'")
            if mode == "exclude":
                chosen = ~chosen
            if not chosen.any():
                raise self.error("'start exclude:' leaves no state", first)
            self.start = chosen / chosen.sum()
            return
        t = self.peek()
        if t == "uniform":
            self.pos += 1
            self.start = np.full(n, 1.0 / n)
        elif t is not None and (t in self.index["states"] or (_INT.match(t) and n > 1 and self.at_statement(1))):
            s = self.ref("states", wildcard=False)
            assert s is not None
            self.start = np.zeros(n)
            self.start[s] = 1.0
        else:
            vec = self.numbers(n, "the start belief")
            if (vec < 0).any():
                k = int(np.flatnonzero(vec < 0)[0])
                raise self.error(f"the start belief must be a distribution, its entry {k} is negative ({vec[k]:.6g})", first)
            if abs(vec.sum() - 1.0) > 1e-4:
                raise self.error(f"the start belief must be a distribution, its entries sum to {vec.sum():.6g}", first)
            self.start = vec if abs(vec.sum() - 1.0) <= 1e-9 else vec / vec.sum()

    # -- entries -----------------------------------------------------------------

    def entry(self, key: str) -> None:
        self.require_preamble()
        self.specs_started = True
        first = self.pos
        self.pos += 2
        n_s, n_z = self.sizes["states"], self.sizes["observations"]
        a = self.ref("actions")
        if key == "T":
            if self.peek() != ":":
                self.t_stmts.append(_Stmt("matrix", a, None, None, None, self.matrix(n_s, n_s, "T", allow_identity=True), first))
                return
            self.pos += 1
            s = self.ref("states")
            if self.peek() != ":":
                self.t_stmts.append(_Stmt("row", a, s, None, None, self.row(n_s, "a T row", allow_reset=True), first))
                return
            self.pos += 1
            s2 = self.ref("states")
            p = self.probability("a transition probability")
            self.t_stmts.append(_Stmt("cell", a, s, s2, None, p, first))
        elif key == "O":
            assert self.obs is not None
            ai = slice(None) if a is None else a
            if self.peek() != ":":
                m = self.matrix(n_s, n_z, "O", allow_identity=n_s == n_z)
                self.obs[ai] = m if not isinstance(m, str) else (np.eye(n_s) if m == "identity" else 1.0 / n_z)
            else:
                self.pos += 1
                s2 = self.ref("states")
                si = slice(None) if s2 is None else s2
                if self.peek() != ":":
                    r = self.row(n_z, "an O row", allow_reset=False)
                    self.obs[ai, si, :] = 1.0 / n_z if isinstance(r, str) else r
                else:
                    self.pos += 1
                    z = self.ref("observations")
                    self.obs[ai, si, slice(None) if z is None else z] = self.probability("an observation probability")
            for i in range(self.sizes["actions"]) if a is None else (a,):
                self.o_last[i] = first
        else:
            self.expect(":")
            s = self.ref("states")
            if self.peek() != ":":
                m = self.numbers(n_s * n_z, "an R matrix (|S| x |O| values)").reshape(n_s, n_z)
                self.r_stmts.append(_Stmt("matrix", a, s, None, None, m, first))
                return
            self.pos += 1
            s2 = self.ref("states")
            if self.peek() != ":":
                self.r_stmts.append(_Stmt("row", a, s, s2, None, self.numbers(n_z, "an R row (|O| values)"), first))
                return
            self.pos += 1
            z = self.ref("observations")
            self.r_stmts.append(_Stmt("cell", a, s, s2, z, self.number("a reward"), first))

    def probability(self, what: str) -> float:
        p = self.number(what)
        if not -1e-9 <= p <= 1.0 + 1e-9:
            raise self.error(f"{what} must be in [0, 1], found {p}", self.pos - 1)
        return p

    def row(self, n: int, what: str, allow_reset: bool) -> Any:
        t = self.peek()
        if t == "uniform" or (allow_reset and t == "reset"):
            self.pos += 1
            return t
        first = self.pos
        r = self.numbers(n, what)
        if (r < -1e-9).any() or (r > 1 + 1e-9).any():
            raise self.error(f"{what} must hold probabilities in [0, 1]", first)
        return r

    def matrix(self, rows: int, cols: int, kind: str, allow_identity: bool) -> Any:
        t = self.peek()
        if t == "uniform" or (t == "identity" and allow_identity):
            self.pos += 1
            return t
        if t == "identity":
            raise self.error(f"'identity' needs a square {kind} matrix")
        first = self.pos
        m = self.numbers(rows * cols, f"a {kind} matrix ({rows} x {cols} values)").reshape(rows, cols)
        if (m < -1e-9).any() or (m > 1 + 1e-9).any():
            raise self.error(f"a {kind} matrix must hold probabilities in [0, 1]", first)
        return m

    # -- assembling ------------------------------------------------------------------

    def finish(self) -> POMDP:
        for section in ("states", "actions", "observations"):
            if section not in self.sizes:
                raise CassandraError(f"missing '{section}:' line", self.path, 1, 1, self.text.split("\n", 1)[0])
        if self.discount is None:
            raise CassandraError("missing 'discount:' line", self.path, 1, 1, self.text.split("\n", 1)[0])
        self.require_preamble()
        assert self.obs is not None
        n_a, n_s, n_z = self.sizes["actions"], self.sizes["states"], self.sizes["observations"]
        start = self.start if self.start is not None else np.full(n_s, 1.0 / n_s)

        per_action: list[list[int]] = [[] for _ in range(n_a)]
        for i, st in enumerate(self.t_stmts):
            for a in range(n_a) if st.a is None else (st.a,):
                per_action[a].append(i)
        transitions: list[sp.csr_array] = []
        built: dict[tuple[Any, ...], sp.csr_array] = {}
        stored = 0
        for a in range(n_a):
            # Only the entries from the last one that sets the whole matrix on matter; actions with
            # the same such entries (e.g. every action under a '*' default) share one matrix.
            ids = per_action[a]
            last_full = max((k for k, i in enumerate(ids) if self.t_stmts[i].sets_all()), default=-1)
            ids = ids[max(last_full, 0) :]
            # a matrix value is an array: compare it with "identity" only when it is a word
            only = self.t_stmts[ids[0]].value if len(ids) == 1 else None
            key = ("identity",) if isinstance(only, str) and only == "identity" else tuple(ids)
            if key not in built:
                first = self.t_stmts[ids[0]] if ids else None
                if (
                    first is not None
                    and isinstance(first.value, str)
                    and first.value == "uniform"
                    and (first.kind == "matrix" or (first.kind == "row" and first.s is None))
                    and stored + n_s * n_s > MAX_ENTRIES
                ):
                    # known before building: a uniform matrix has |S|^2 entries
                    raise self.error(
                        f"the model is too large: a uniform transition matrix of {n_s:,} states holds {n_s * n_s:,} "
                        f"entries, {stored + n_s * n_s:,} with the actions before; at most {MAX_ENTRIES:,} are read",
                        first.tok,
                    )
                built[key] = self.transition_matrix(a, [self.t_stmts[i] for i in ids], start)
                stored += built[key].nnz
                if stored > MAX_ENTRIES:
                    # a short file ("T: 0 uniform", "T: 1 uniform", ...) must not grow to gigabytes
                    tok = self.t_stmts[ids[-1]].tok if ids else len(self.toks)
                    raise self.error(
                        f"the model is too large: the transitions up to action {self.name('actions', a)} hold "
                        f"{stored:,} non-zero entries; at most {MAX_ENTRIES:,} are read",
                        tok,
                    )
            transitions.append(built[key])

        obs = self.obs
        sums = obs.sum(axis=2)
        bad_a, bad_s = np.nonzero(np.abs(sums - 1.0) > 1e-4)
        if bad_a.size:
            a, s = int(bad_a[0]), int(bad_s[0])
            tok = self.o_last[a] if self.o_last[a] >= 0 else len(self.toks)
            raise self.error(
                f"O({self.name('actions', a)}, {self.name('states', s)}, *) sums to {sums[a, s]:.6g}, expected 1", tok
            )
        _renormalise(obs, sums[:, :, None])

        rewards = self.expected_rewards(transitions, obs)
        if self.cost:
            rewards = -rewards
        # Absorbing zero-reward states end an episode.
        stays = np.ones(n_s, dtype=bool)
        for t in {id(t): t for t in transitions}.values():
            stays &= np.abs(t.diagonal() - 1.0) <= 1e-12
        terminal = tuple(int(s) for s in np.flatnonzero(stays & np.all(rewards == 0.0, axis=0)))
        try:
            return POMDP(
                states=self.all_names("states"),
                actions=self.all_names("actions"),
                observations=self.all_names("observations"),
                transitions=tuple(transitions),
                observation_probs=obs,
                rewards=rewards,
                discount=float(self.discount),
                start=start,
                terminal=terminal,
            )
        except POMDPError as exc:  # pragma: no cover - the checks above come first
            raise CassandraError(str(exc), self.path) from None

    def transition_matrix(self, a: int, stmts: list[_Stmt], start: np.ndarray) -> sp.csr_array:
        """Apply ``stmts`` in order to a zero matrix; check and renormalise the rows."""
        n_s = self.sizes["states"]
        if len(stmts) == 1 and isinstance(stmts[0].value, str) and stmts[0].value == "identity":
            return sp.csr_array(sp.eye(n_s, format="csr"))
        m = np.zeros((n_s, n_s))
        for st in stmts:
            si = slice(None) if st.s is None else st.s
            v = st.value
            if st.kind == "matrix":
                m[:] = v if not isinstance(v, str) else (np.eye(n_s) if v == "identity" else 1.0 / n_s)
            elif st.kind == "row":
                m[si, :] = v if not isinstance(v, str) else (1.0 / n_s if v == "uniform" else start)
            else:
                m[si, slice(None) if st.s2 is None else st.s2] = st.value
        sums = m.sum(axis=1)
        bad = np.flatnonzero(np.abs(sums - 1.0) > 1e-4)
        if bad.size:
            tok = stmts[-1].tok if stmts else len(self.toks)
            raise self.error(
                f"T({self.name('actions', a)}, {self.name('states', int(bad[0]))}, *) sums to "
                f"{sums[bad[0]]:.6g}, expected 1",
                tok,
            )
        _renormalise(m, sums[:, None])
        return sp.csr_array(m)

    def expected_rewards(self, transitions: Sequence[sp.csr_array], obs: np.ndarray) -> np.ndarray:
        """``R(a, s) = Σ_{s', o} T(s, a, s') O(o | a, s') R(a, s, s', o)``, over the support cells only."""
        n_a, n_s = len(transitions), self.sizes["states"]
        rewards = np.zeros((n_a, n_s))
        per_action: list[list[_Stmt]] = [[] for _ in range(n_a)]
        for st in self.r_stmts:
            for a in range(n_a) if st.a is None else (st.a,):
                per_action[a].append(st)
        for a in range(n_a):
            if not per_action[a]:
                continue
            if all(st.kind == "cell" and st.s2 is None and st.z is None for st in per_action[a]):
                # R(a, s, *, *) = v: the expectation is v itself, no need to visit the cells.
                for st in per_action[a]:
                    rewards[a, slice(None) if st.s is None else st.s] = st.value
                continue
            t = sp.coo_array(transitions[a])
            t_s, t_s2, t_p = t.row, t.col, t.data
            o_s2, o_z = np.nonzero(obs[a])
            o_p = obs[a][o_s2, o_z]
            counts = np.bincount(o_s2, minlength=n_s)
            starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
            reps = counts[t_s2]
            if int(reps.sum()) > MAX_CELLS:
                st = per_action[a][-1]
                raise self.error(
                    f"the model is too large: the rewards of action {self.name('actions', a)} depend on "
                    f"{int(reps.sum()):,} (state, next state, observation) cells; at most {MAX_CELLS:,} are read",
                    st.tok,
                )
            # cell k belongs to transition entry owner[k] and to the observation entry at obs_idx[k]
            owner = np.repeat(np.arange(t_s.size), reps)
            within = np.arange(owner.size) - np.repeat(np.cumsum(reps) - reps, reps)
            obs_idx = starts[t_s2[owner]] + within
            c_s, c_s2, c_z = t_s[owner], t_s2[owner], o_z[obs_idx]
            weight = t_p[owner] * o_p[obs_idx]
            value = np.zeros(owner.size)
            for st in per_action[a]:
                mask = np.ones(owner.size, dtype=bool)
                if st.s is not None:
                    mask &= c_s == st.s
                if st.s2 is not None:
                    mask &= c_s2 == st.s2
                if st.z is not None:
                    mask &= c_z == st.z
                if st.kind == "cell":
                    value[mask] = st.value
                elif st.kind == "row":
                    value[mask] = st.value[c_z[mask]]
                else:
                    value[mask] = st.value[c_s2[mask], c_z[mask]]
            rewards[a] = np.bincount(c_s, weights=weight * value, minlength=n_s)
            # Where every reachable (s', o) has the same reward, return it exactly (the weights sum to
            # one only up to rounding).
            low = np.full(n_s, np.inf)
            high = np.full(n_s, -np.inf)
            np.minimum.at(low, c_s, value)
            np.maximum.at(high, c_s, value)
            same = low == high
            rewards[a, same] = low[same]
        return rewards

    def name(self, kind: str, i: int) -> str:
        names = self.names.get(kind)
        return names[i] if names else str(i)

    def all_names(self, kind: str) -> tuple[str, ...]:
        names = self.names.get(kind)
        return tuple(names) if names else tuple(str(i) for i in range(self.sizes[kind]))


def _renormalise(m: np.ndarray, sums: np.ndarray) -> None:
    """Divide by the sums, but leave rows that already sum to one within 1e-9 bit-exact."""
    off = np.abs(sums - 1.0) > 1e-9
    if off.any():
        np.divide(m, np.where(off, sums, 1.0), out=m)


#: The largest array (|A| x |S| x |Z| observation cells, or |S| x |S| transition cells) the reader builds.
MAX_CELLS = 2**27
#: The most non-zero transition entries of all distinct transition matrices together (about 400 MB).
MAX_ENTRIES = 2**25


def loads(text: str, path: str = "<string>") -> POMDP:
    """Parse the text of a Cassandra ``.pomdp`` file.

    Models given by counts get the names ``"0"``, ``"1"``, ...; rows and the start belief
    that sum to one within 1e-4 are renormalised.

    Raises:
        CassandraError: ``path:line:col: message`` for a syntax error, an unknown name, a number
            out of range or a distribution that does not sum to one.
    """
    if not isinstance(text, str):
        raise CassandraError(f"expected the file's text (str), found {type(text).__name__}", str(path))
    return _Reader(text, str(path)).parse()


def read_pomdp(path: str | os.PathLike[str]) -> POMDP:
    """Read a Cassandra ``.pomdp`` file. Raises :class:`CassandraError` (see :func:`loads`) or ``OSError``."""
    raw = Path(path).read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:  # the format is ASCII; tolerate Latin-1 comments
        text = raw.decode("latin-1")
    return loads(text, str(path))


# --------------------------------------------------------------------------- writing


def _fmt(x: float) -> str:
    """Shortest exact text of ``x`` with a digit on both sides of the point, as the format asks."""
    x = float(x)
    if x == 0.0:
        return "0.0"
    s = repr(x)
    mant, _, exp = s.partition("e")
    if "." not in mant:
        mant += ".0"
    return f"{mant}e{exp}" if exp else mant


def _names_ok(names: Sequence[str]) -> bool:
    return all(_NAME.match(n) and n not in _RESERVED for n in names)


def _canonical(m: sp.csr_array) -> sp.csr_array:
    c = sp.csr_array(m, copy=True)
    c.sum_duplicates()
    c.eliminate_zeros()
    c.sort_indices()
    return c


def _matrix_key(m: sp.csr_array) -> tuple[bytes, bytes, bytes]:
    return (m.indptr.astype(np.int64).tobytes(), m.indices.astype(np.int64).tobytes(), m.data.tobytes())


def _row_key(m: sp.csr_array, r: int) -> tuple[bytes, bytes]:
    lo, hi = m.indptr[r], m.indptr[r + 1]
    return (m.indices[lo:hi].astype(np.int64).tobytes(), m.data[lo:hi].tobytes())


def _row_dense(m: sp.csr_array, r: int, cols: int) -> np.ndarray:
    out = np.zeros(cols)
    lo, hi = m.indptr[r], m.indptr[r + 1]
    out[m.indices[lo:hi]] = m.data[lo:hi]
    return out


class _Writer:
    def __init__(self, pomdp: POMDP) -> None:
        self.p = pomdp
        self.lines: list[str] = []
        self.use_names = {
            k: _names_ok(v) for k, v in (("s", pomdp.states), ("a", pomdp.actions), ("z", pomdp.observations))
        }

    def n(self, kind: str, i: int) -> str:
        names = {"s": self.p.states, "a": self.p.actions, "z": self.p.observations}[kind]
        return names[i] if self.use_names[kind] else str(i)

    def preamble(self) -> None:
        p = self.p
        out = self.lines
        out.append(f"discount: {_fmt(p.discount)}")
        out.append("values: reward")
        for key, kind, names in (("states", "s", p.states), ("actions", "a", p.actions), ("observations", "z", p.observations)):
            if self.use_names[kind]:
                out.append(f"{key}: " + " ".join(names))
            else:
                out.append(f"# {key} by number; names: " + " ".join(names).replace("\n", " "))
                out.append(f"{key}: {len(names)}")
        start = p.start
        support = np.flatnonzero(start > 0)
        if np.allclose(start, 1.0 / p.n_states, rtol=0, atol=0):
            out.append("start: uniform")
        elif support.size == 1:
            out.append(f"start: {self.n('s', int(support[0]))}")
        elif np.all(start[support] == start[support[0]]) and start[support[0]] == 1.0 / support.size:
            out.append("start include: " + " ".join(self.n("s", int(s)) for s in support))
        else:
            out.append("start: " + " ".join(_fmt(v) for v in start))
        if p.terminal:
            out.append("# terminal (absorbing, zero reward): " + " ".join(self.n("s", s) for s in p.terminal))
        out.append("")

    def matrix(self, key: str, a: str, m: sp.csr_array, base: sp.csr_array | None, col: str, identity_ok: bool) -> None:
        """Emit lines that turn ``base`` (None = all zeros) into ``m`` for action token ``a``."""
        if base is not None and _matrix_key(m) == _matrix_key(base):
            return
        rows, cols = m.shape
        if identity_ok and m.nnz == rows and np.array_equal(m.indices, np.arange(rows)) and np.all(m.data == 1.0):
            self.lines.append(f"{key}: {a} identity")
            return
        if m.nnz == rows * cols and np.all(m.data == 1.0 / cols):
            self.lines.append(f"{key}: {a} uniform")
            return
        if base is not None and base.nnz:
            self.lines.append(f"{key}: {a} : * : * 0.0")
        # The most common row becomes the action's default, written under '*'.
        keys = [_row_key(m, r) for r in range(rows)]
        mode_key, mode_count = Counter(keys).most_common(1)[0]
        if mode_count > 1:
            mode = _row_dense(m, keys.index(mode_key), cols)
            self.row(key, a, "*", mode, None, col)
            for r in range(rows):
                if keys[r] != mode_key:
                    self.row(key, a, self.n("s", r), _row_dense(m, r, cols), mode, col)
        else:
            for r in range(rows):
                self.row(key, a, self.n("s", r), _row_dense(m, r, cols), None, col)

    def row(self, key: str, a: str, s: str, r: np.ndarray, base: np.ndarray | None, col: str) -> None:
        changed = np.flatnonzero(r != base) if base is not None else np.flatnonzero(r)
        if changed.size * 2 > r.size and r.size > 4:
            self.lines.append(f"{key}: {a} : {s}")
            self.lines.append(" ".join(_fmt(v) for v in r))
            return
        for c in changed:
            self.lines.append(f"{key}: {a} : {s} : {self.n(col, int(c))} {_fmt(r[c])}")

    def kind(self, key: str, matrices: list[sp.csr_array], col: str, identity_ok: bool) -> None:
        keys = [_matrix_key(m) for m in matrices]
        common, count = Counter(keys).most_common(1)[0]
        base: sp.csr_array | None = None
        if count > 1:
            base = matrices[keys.index(common)]
            self.lines.append(f"# {key}: the default of {count} actions, then the others")
            self.matrix(key, "*", base, None, col, identity_ok)
        for a, m in enumerate(matrices):
            self.matrix(key, self.n("a", a), m, base, col, identity_ok)
        self.lines.append("")

    def rewards(self) -> None:
        r = self.p.rewards
        for a in range(self.p.n_actions):
            row = r[a]
            if not row.any():
                continue
            name = self.n("a", a)
            mode, count = Counter(row.tolist()).most_common(1)[0]
            if count > 1 and mode != 0.0:
                self.lines.append(f"R: {name} : * : * : * {_fmt(mode)}")
                base = mode
            else:
                base = 0.0
            for s in np.flatnonzero(row != base):
                self.lines.append(f"R: {name} : {self.n('s', int(s))} : * : * {_fmt(row[s])}")

    def text(self) -> str:
        p = self.p
        self.lines.append("# Cassandra POMDP file written by ccgdialog")
        self.preamble()
        self.kind("T", [_canonical(t) for t in p.transitions], "s", identity_ok=True)
        self.kind(
            "O",
            [_canonical(sp.csr_array(p.observation_probs[a])) for a in range(p.n_actions)],
            "z",
            identity_ok=p.n_states == p.n_observations,
        )
        self.rewards()
        return "\n".join(self.lines) + "\n"


def dumps(pomdp: POMDP) -> str:
    """The Cassandra text of ``pomdp`` in compact form (``identity``, ``uniform``, ``*``, sparse cells).

    Names are written when they are valid Cassandra identifiers (a letter, then letters, digits,
    ``_`` or ``-``, and no keyword); otherwise the file uses counts and lists the names in a
    comment. Numbers are written exactly (shortest round-trip form), so :func:`loads` gives back
    equal matrices. Rewards are written as ``R: a : s : * : * r`` (the expectation form).
    """
    return _Writer(pomdp).text()


def write_pomdp(pomdp: POMDP, path: str | os.PathLike[str]) -> None:
    """Write ``pomdp`` to ``path`` atomically (see :func:`dumps`)."""
    atomic_write(path, dumps(pomdp))
