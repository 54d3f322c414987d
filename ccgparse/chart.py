"""The packed CKY chart: edges keyed by (span, category, meaning), with every way each was made.

A :class:`Chart` is filled bottom-up over the tokens that some lexical entry covers
(unknown tokens are left out and reported), plus the unknown tokens a
:class:`~ccgparse.correction.Correction` reads as lexicon words: those positions are
*optional*, any edge may pass over one at the skip cost, so the readings that do not use
the correction stay in the chart at the score they would have without it. An edge is one (span, category, normalised
meaning, normal-form tag); every derivation that reaches the same key is packed into it as
another :class:`Origin` (back-pointer), and the edge's score is the best over its origins
(Viterbi). Inspection: :meth:`Chart.cells`, :meth:`Chart.edges`, :meth:`Chart.edge`,
:meth:`Chart.count_derivations`.

Spans are half-open ``(start, end)`` intervals of indices into the result's ``tokens``.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Iterator
from dataclasses import dataclass

from ._tables import RULE_CODE, Tables
from .combinators import NF_BC, NF_BT, NF_FC, NF_FT, NF_NONE, RULES, AnyCategory
from .correction import Correction
from .derivation import Derivation
from .lexentry import LexicalEntry
from .logic import Term

__all__ = [
    "Budget",
    "Chart",
    "Edge",
    "Origin",
]

LEX = -1
SKIP = -2


class Budget:
    """One budget of processor time and edges for a whole parse (chart building and extraction).

    The time is the parsing thread's own processor time (:func:`time.thread_time`), not the wall
    clock: a parse gets the same readings on a busy machine, or in a server whose other threads hold
    the interpreter, as on an idle one. Chart building may use the first 85% of the time
    (``chart_deadline``), so that reading extraction and the diagnosis still fit in the rest.
    """

    __slots__ = ("deadline", "chart_deadline", "max_edges", "started", "wall_started", "exceeded")

    CHART_SHARE = 0.85

    #: The clock the deadlines are on.
    clock = staticmethod(time.thread_time)

    def __init__(self, max_seconds: float, max_edges: int) -> None:
        self.wall_started = time.perf_counter()
        self.started = self.clock()
        self.deadline = self.started + max_seconds
        self.chart_deadline = self.started + self.CHART_SHARE * max_seconds
        self.max_edges = max_edges
        self.exceeded = False

    def out_of_time(self) -> bool:
        if self.clock() > self.deadline:
            self.exceeded = True
        return self.exceeded

    def elapsed(self) -> float:
        """Wall seconds since the parse began (what a caller waited)."""
        return time.perf_counter() - self.wall_started


@dataclass(frozen=True, slots=True)
class Origin:
    """One way an edge was made: a lexical entry (``rule == "lex"``), a combinator over
    child edges, or ``"skip"`` (the child edge followed by a skipped token). A lexical
    origin read through corrections lists them in ``corrections`` (its ``weight`` includes
    their cost)."""

    rule: str
    children: tuple[int, ...]
    entry: LexicalEntry | None
    skipped: int | None
    weight: float
    corrections: tuple[Correction, ...] = ()


@dataclass(frozen=True, slots=True)
class Edge:
    """A chart edge (a view; the chart stores edges packed in arrays)."""

    id: int
    span: tuple[int, int]
    category: AnyCategory
    semantics: Term
    score: float
    best: Origin
    origins: tuple[Origin, ...]


class Chart:
    """The mutable packed chart of one parse.

    ``optional`` holds the chart positions of unknown tokens that are in the chart only
    because a correction reads them; ``corrections`` the corrections of each corrected
    lexical match (a lexical back-pointer ``(LEX, entry, k, weight)`` with ``k >= 0`` was
    read through ``corrections[k]``).
    """

    def __init__(
        self,
        tables: Tables,
        tokens: tuple[str, ...],
        positions: tuple[int, ...],
        nf: bool,
        *,
        optional: tuple[int, ...] = (),
        corrections: tuple[tuple[Correction, ...], ...] = (),
    ) -> None:
        self.tables = tables
        self.tokens = tokens
        #: token index of each chart position (chart positions leave out unknown tokens
        #: that no correction reads)
        self.positions = positions
        self.n = len(positions)
        #: the chart positions any edge may pass over at the skip cost
        self.optional = optional
        self._free = bytearray(self.n + 1)
        for q in optional:
            self._free[q] = 1
        self.corrections = corrections
        self.normal_form = nf
        self.truncated = False
        self.pruned_ill_typed = 0
        self.blocked_normal_form = 0
        self.seconds = 0.0
        self.skip_inside = False
        self.cat: list[int] = []
        self.sem: list[int] = []
        self.tag: list[int] = []
        self.start: list[int] = []
        self.end: list[int] = []
        self.score: list[float] = []
        self.best: list[tuple[int, int, int, float]] = []
        self.bps: list[list[tuple[int, int, int, float]]] = []
        #: how many skipped tokens in a row end the edge (0 for edges not made by skipping)
        self.run: list[int] = []
        self._derivations: dict[int, Derivation] = {}
        self._raised: dict[tuple[int, int], int] = {}
        self.cells_: dict[tuple[int, int], dict[tuple[int, int, int], int]] = {}
        self.by_cat: dict[tuple[int, int], dict[int, list[int]]] = {}

    # ------------------------------------------------------------------ inspection

    def __len__(self) -> int:
        return len(self.cat)

    def token_span(self, i: int, j: int) -> tuple[int, int]:
        """The token span of chart positions ``[i, j)``."""
        return (self.positions[i], self.positions[j - 1] + 1)

    def known_span(self) -> tuple[int, int]:
        """The chart positions from the first to past the last one that is not optional
        (``(0, n)`` without corrections): an edge over them uses every known word."""
        free = self._free
        lo = 0
        while lo < self.n and free[lo]:
            lo += 1
        hi = self.n
        while hi > lo and free[hi - 1]:
            hi -= 1
        return lo, hi

    def spans_known(self) -> bool:
        """Whether some edge covers every known word (optional positions at the ends may be out)."""
        if not self.optional:
            return bool(self.cells_.get((0, self.n)))
        lo, hi = self.known_span()
        cells = self.cells_
        if lo >= hi:
            return bool(cells)
        return any(cells.get((i, j)) for i in range(lo + 1) for j in range(max(hi, i + 1), self.n + 1))

    def _origin(self, bp: tuple[int, int, int, float]) -> Origin:
        rule, a, b, w = bp
        if rule == LEX:
            return Origin("lex", (), self.tables.entries[a], None, w, self.corrections[b] if b >= 0 else ())
        if rule == SKIP:
            return Origin("skip", (a,), None, self.positions[b], w)
        return Origin(RULES[rule], (a, b) if b >= 0 else (a,), None, None, w)

    def edge(self, eid: int) -> Edge:
        """The edge with id ``eid``."""
        t = self.tables
        return Edge(
            eid,
            self.token_span(self.start[eid], self.end[eid]),
            t.cats[self.cat[eid]],
            t.terms[self.sem[eid]],
            self.score[eid],
            self._origin(self.best[eid]),
            tuple(self._origin(bp) for bp in self.bps[eid]),
        )

    def cells(self) -> list[tuple[tuple[int, int], tuple[Edge, ...]]]:
        """Every non-empty cell as ``(token span, edges best first)``, by span start then width."""
        out = []
        for (i, j), cell in sorted(self.cells_.items(), key=lambda kv: (kv[0][0], kv[0][1])):
            ids = sorted(cell.values(), key=lambda e: (-self.score[e], e))
            out.append((self.token_span(i, j), tuple(self.edge(e) for e in ids)))
        return out

    def edges(self, span: tuple[int, int] | None = None) -> tuple[Edge, ...]:
        """All edges, or those over one token span."""
        if span is None:
            return tuple(self.edge(e) for e in range(len(self.cat)))
        for (i, j), cell in self.cells_.items():
            if self.token_span(i, j) == tuple(span):
                ids = sorted(cell.values(), key=lambda e: (-self.score[e], e))
                return tuple(self.edge(e) for e in ids)
        return ()

    def used_tokens(self, eid: int) -> set[int]:
        """Token indices the best derivation of edge ``eid`` takes from lexical entries
        (corrected tokens included)."""
        if not self.skip_inside and not self.optional:
            return set(self.positions[self.start[eid]:self.end[eid]])
        skipped: set[int] = set()
        stack = [eid]
        best = self.best
        while stack:
            x = stack.pop()
            rule, a, b, _ = best[x]
            if rule == SKIP:
                skipped.add(b)
                stack.append(a)
            elif rule == LEX:
                continue
            else:
                stack.append(a)
                if b >= 0:
                    stack.append(b)
        return {self.positions[q] for q in range(self.start[eid], self.end[eid]) if q not in skipped}

    def corrections_of(self, eid: int) -> tuple[Correction, ...]:
        """The corrections the best derivation of edge ``eid`` reads through, left to right."""
        if not self.corrections:
            return ()
        found: list[Correction] = []
        stack = [eid]
        best = self.best
        while stack:
            rule, a, b, _ = best[stack.pop()]
            if rule == LEX:
                if b >= 0:
                    found.extend(self.corrections[b])
            elif rule == SKIP:
                stack.append(a)
            else:
                stack.append(a)
                if b >= 0:
                    stack.append(b)
        return tuple(sorted(found, key=lambda c: (c.start, c.end)))

    def derivation(self, eid: int) -> Derivation:
        """The best derivation tree of edge ``eid`` (built without recursion, cached)."""
        hit = self._derivations.get(eid)
        if hit is not None:
            return hit
        tables = self.tables
        memo = self._derivations
        stack = [eid]
        tokens = self.tokens
        while stack:
            x = stack[-1]
            if x in memo:
                stack.pop()
                continue
            bp = self.best[x]
            kids = _children(bp)
            missing = [c for c in kids if c not in memo]
            if missing:
                stack.extend(missing)
                continue
            stack.pop()
            span = self.token_span(self.start[x], self.end[x])
            cat = tables.cats[self.cat[x]]
            sem = tables.terms[self.sem[x]]
            rule = bp[0]
            if rule == LEX:
                entry = tables.entries[bp[1]]
                memo[x] = Derivation("lex", span, cat, sem, (), entry, tokens[span[0]:span[1]], self.score[x])
            elif rule == SKIP:
                p = self.positions[bp[2]]
                leaf = Derivation("skip", (p, p + 1), None, None, (), None, (tokens[p],), bp[3])
                memo[x] = Derivation("+skip", span, cat, sem, (memo[bp[1]], leaf), None, (), self.score[x])
            else:
                children = tuple(memo[c] for c in kids)
                memo[x] = Derivation(RULES[rule], span, cat, sem, children, None, (), self.score[x])
        return memo[eid]

    def k_best(self, eid: int, k: int) -> list[tuple[float, Derivation]]:
        """The ``k`` best derivations of edge ``eid`` with their scores, best first.

        Lazy k-best extraction over the packed back-pointers (Huang and Chiang 2005,
        algorithm 3): each edge keeps the derivations found so far and a priority queue of
        candidates; the next best of an edge is popped and its neighbours (one child one rank
        worse) are pushed, asking the children for further derivations only on demand.
        """
        found: dict[int, list[tuple[float, int, tuple[int, ...]]]] = {}
        cand: dict[int, list[tuple[float, int, tuple[int, ...]]]] = {}
        seen: dict[int, set[tuple[int, tuple[int, ...]]]] = {}

        def local(bp: tuple[int, int, int, float]) -> float:
            return bp[3]

        def nth(v: int, n: int) -> tuple[float, int, tuple[int, ...]] | None:
            lst = found.get(v)
            if lst is None:
                lst = found[v] = []
                heap: list[tuple[float, int, tuple[int, ...]]] = []
                seen[v] = set()
                for j, bp in enumerate(self.bps[v]):
                    kids = _children(bp)
                    firsts = [nth(c, 0) for c in kids]
                    if any(f is None for f in firsts):
                        continue
                    sc = local(bp) + sum(f[0] for f in firsts if f is not None)
                    ranks = tuple(0 for _ in kids)
                    heap.append((-sc, j, ranks))
                    seen[v].add((j, ranks))
                heapq.heapify(heap)
                cand[v] = heap
            heap = cand[v]
            while len(lst) <= n and heap:
                negsc, j, ranks = heapq.heappop(heap)
                lst.append((-negsc, j, ranks))
                bp = self.bps[v][j]
                kids = _children(bp)
                for pos in range(len(kids)):
                    nr = ranks[:pos] + (ranks[pos] + 1,) + ranks[pos + 1:]
                    if (j, nr) in seen[v]:
                        continue
                    parts = [nth(c, r) for c, r in zip(kids, nr)]
                    if any(x is None for x in parts):
                        continue
                    seen[v].add((j, nr))
                    sc = local(bp) + sum(x[0] for x in parts if x is not None)
                    heapq.heappush(heap, (-sc, j, nr))
            return lst[n] if n < len(lst) else None

        def build(v: int, n: int) -> Derivation:
            item = nth(v, n)
            assert item is not None
            sc, j, ranks = item
            bp = self.bps[v][j]
            span = self.token_span(self.start[v], self.end[v])
            cat = self.tables.cats[self.cat[v]]
            sem = self.tables.terms[self.sem[v]]
            rule = bp[0]
            if rule == LEX:
                toks = self.tokens[span[0]:span[1]]
                return Derivation("lex", span, cat, sem, (), self.tables.entries[bp[1]], toks, sc)
            kids = tuple(build(c, r) for c, r in zip(_children(bp), ranks))
            if rule == SKIP:
                p = self.positions[bp[2]]
                leaf = Derivation("skip", (p, p + 1), None, None, (), None, (self.tokens[p],), bp[3])
                return Derivation("+skip", span, cat, sem, (kids[0], leaf), None, (), sc)
            return Derivation(RULES[rule], span, cat, sem, kids, None, (), sc)

        out = []
        for n in range(k):
            item = nth(eid, n)
            if item is None:
                break
            out.append((item[0], build(eid, n)))
        return out

    def count_derivations(self, eid: int | None = None) -> int:
        """Number of derivation trees packed into edge ``eid``, or (``None``) into all edges
        that span every known token."""
        memo: dict[int, int] = {}

        def count(e: int) -> int:
            # iterative post-order to stay clear of the recursion limit
            stack = [e]
            while stack:
                x = stack[-1]
                if x in memo:
                    stack.pop()
                    continue
                pending = [c for bp in self.bps[x] for c in _children(bp) if c not in memo]
                if pending:
                    stack.extend(pending)
                    continue
                total = 0
                for bp in self.bps[x]:
                    prod = 1
                    for c in _children(bp):
                        prod *= memo[c]
                    total += prod
                memo[x] = total
                stack.pop()
            return memo[e]

        if eid is not None:
            return count(eid)
        cell = self.cells_.get((0, self.n), {})
        return sum(count(e) for e in cell.values())

    def stats(self) -> dict[str, float | int | bool]:
        """Counters of the parse: edges, cells, pruned combinations, time, truncation."""
        return {
            "edges": len(self.cat),
            "cells": len(self.cells_),
            "pruned_ill_typed": self.pruned_ill_typed,
            "blocked_normal_form": self.blocked_normal_form,
            "seconds": round(self.seconds, 6),
            "truncated": self.truncated,
            "skipping_inside": self.skip_inside,
        }

    def iter_ids(self) -> Iterator[int]:
        return iter(range(len(self.cat)))

    # ------------------------------------------------------------------ filling

    def _add(
        self,
        i: int,
        j: int,
        cat: int,
        sem: int,
        tag: int,
        bp: tuple[int, int, int, float],
        score: float,
        run: int = 0,
        visible: bool = True,
    ) -> int:
        """Insert (or pack into) the edge (i, j, cat, sem, tag). Invisible edges (type-raised
        forms) are kept in the cell for inspection but do not enter combination loops."""
        key = (cat, sem, tag)
        cell = self.cells_.get((i, j))
        if cell is None:
            cell = self.cells_[(i, j)] = {}
            self.by_cat[(i, j)] = {}
        it = cell.get(key)
        if it is None:
            it = len(self.cat)
            self.cat.append(cat)
            self.sem.append(sem)
            self.tag.append(tag)
            self.start.append(i)
            self.end.append(j)
            self.score.append(score)
            self.best.append(bp)
            self.bps.append([bp])
            self.run.append(run)
            cell[key] = it
            if visible:
                self.by_cat[(i, j)].setdefault(cat, []).append(it)
            return it
        self.bps[it].append(bp)
        if run < self.run[it]:
            self.run[it] = run
        if score > self.score[it]:
            self.score[it] = score
            self.best[it] = bp
        return it

    def fill(
        self,
        lexical: list[tuple[int, int, int]],
        *,
        rule_weights: list[float],
        skip_cost: float,
        skip_inside: bool,
        budget: Budget,
        max_skip_run: int = 3,
        corrected: list[tuple[int, int, int, float, int]] | None = None,
    ) -> None:
        """Run CKY over the chart positions. ``lexical`` holds ``(start, end, entry index)``;
        ``corrected`` the matches read through corrections, ``(start, end, entry index, cost,
        k)`` with ``k`` indexing :attr:`corrections`."""
        t0 = time.perf_counter()
        tables = self.tables
        self.skip_inside = skip_inside
        n = self.n
        nf = self.normal_form
        entry_cat, entry_sem, entry_w = tables.entry_cat, tables.entry_sem, tables.entry_weight
        pending: dict[int, set[int]] = {}
        for (i, j, idx) in lexical:
            self._add(i, j, entry_cat[idx], entry_sem[idx], NF_NONE, (LEX, idx, -1, entry_w[idx]), entry_w[idx])
            pending.setdefault(j, set()).add(i)
        for (i, j, idx, cost, k) in corrected or ():
            w = entry_w[idx] + cost
            self._add(i, j, entry_cat[idx], entry_sem[idx], NF_NONE, (LEX, idx, k, w), w)
            pending.setdefault(j, set()).add(i)
        free = self._free
        any_free = bool(self.optional)

        # bitmasks of the normal-form tags each rule forbids on its left / right child
        lmask = [0] * len(RULES)
        rmask = [0] * len(RULES)
        if nf:
            for r in (">", ">B", ">B2", ">Bx"):
                lmask[RULE_CODE[r]] |= 1 << NF_FC
            for r in ("<", "<B", "<B2", "<Bx"):
                rmask[RULE_CODE[r]] |= 1 << NF_BC
            lmask[RULE_CODE[">"]] |= 1 << NF_FT
            rmask[RULE_CODE["<"]] |= 1 << NF_BT
            # a raised category as the secondary functor of composition only re-derives,
            # as a raised category, what composing first and raising never would give
            for r in (">B", ">B2", ">Bx"):
                rmask[RULE_CODE[r]] |= 1 << NF_FT
            for r in ("<B", "<B2", "<Bx"):
                lmask[RULE_CODE[r]] |= 1 << NF_BT

        cats, sems, tags, scores = self.cat, self.sem, self.tag, self.score
        starts_, ends_, best_, bps_, runs = self.start, self.end, self.best, self.bps, self.run
        cells_ = self.cells_
        by_cat = self.by_cat
        comb_cache = tables.comb_cache
        sem_cache = tables.sem_cache
        combinations = tables.combinations
        meaning = tables.meaning
        add = self._add
        starts_to: list[list[int]] = [[] for _ in range(n + 1)]
        ends_from: list[list[int]] = [[] for _ in range(n + 1)]
        max_edges = budget.max_edges
        deadline = budget.chart_deadline
        clock = budget.clock
        pruned = 0
        blocked = 0
        raisings_of = tables.raisings_of
        raise_meaning = tables.raise_meaning
        rule_w = rule_weights
        fwd_raise = RULE_CODE[">T"]
        w_f = rule_w[fwd_raise]
        w_b = rule_w[RULE_CODE["<T"]]
        stop = False
        raised_memo = self._raised

        def raised(e: int, k: int) -> int:
            """The k-th type-raised form of edge e, made on first use (-1 if ill-typed)."""
            rkey = (e, k)
            r = raised_memo.get(rkey)
            if r is not None:
                return r
            rule, rcat, tid, rtag = raisings_of(cats[e])[k]
            m = raise_meaning(tid, sems[e])
            if m < 0:
                self.pruned_ill_typed += 1
                raised_memo[rkey] = -1
                return -1
            w = w_f if rule == fwd_raise else w_b
            r = add(starts_[e], ends_[e], rcat, m, rtag if nf else NF_NONE, (rule, e, -1, w), scores[e] + w, 0, False)
            raised_memo[rkey] = r
            return r

        for j in range(1, n + 1):
            if stop:
                break
            starts = pending.pop(j, set())
            heap = [-i for i in starts]
            heapq.heapify(heap)
            seen = set(starts)
            while heap:
                i = -heapq.heappop(heap)
                if clock() > deadline or len(cats) > max_edges:
                    stop = True
                    break
                span = (i, j)
                cell = cells_.get(span)
                cell_cats = by_cat.get(span)
                for k in ends_from[i]:
                    rc = by_cat.get((k, j))
                    if rc is None:
                        continue
                    lc = by_cat[(i, k)]
                    for lcat, litems in lc.items():
                        for rcat, ritems in rc.items():
                            combs = comb_cache.get((lcat, rcat))
                            if combs is None:
                                combs = combinations(lcat, rcat)
                            if not combs:
                                continue
                            for rule, rescat, op, rtag, side, lk, rk in combs:
                                lm = lmask[rule]
                                rm = rmask[rule]
                                w = rule_w[rule]
                                if not nf:
                                    rtag = NF_NONE
                                for li in litems:
                                    if lk >= 0:
                                        li = raised(li, lk)
                                        if li < 0:
                                            continue
                                    if (lm >> tags[li]) & 1:
                                        blocked += len(ritems)
                                        continue
                                    ls = sems[li]
                                    lscore = scores[li] + w
                                    for ri in ritems:
                                        if rk >= 0:
                                            ri = raised(ri, rk)
                                            if ri < 0:
                                                continue
                                        if (rm >> tags[ri]) & 1:
                                            blocked += 1
                                            continue
                                        key = (op, ls, sems[ri]) if side == 0 else (op, sems[ri], ls)
                                        m = sem_cache.get(key)
                                        if m is None:
                                            m = meaning(*key)
                                        if m < 0:
                                            pruned += 1
                                            continue
                                        sc = lscore + scores[ri]
                                        bp = (rule, li, ri, w)
                                        if cell is None:
                                            cell = cells_[span] = {}
                                            cell_cats = by_cat[span] = {}
                                        ikey = (rescat, m, rtag)
                                        it = cell.get(ikey)
                                        if it is None:
                                            it = len(cats)
                                            cats.append(rescat)
                                            sems.append(m)
                                            tags.append(rtag)
                                            starts_.append(i)
                                            ends_.append(j)
                                            scores.append(sc)
                                            best_.append(bp)
                                            bps_.append([bp])
                                            runs.append(0)
                                            cell[ikey] = it
                                            lst = cell_cats.get(rescat)  # type: ignore[union-attr]
                                            if lst is None:
                                                cell_cats[rescat] = [it]  # type: ignore[index]
                                            else:
                                                lst.append(it)
                                        else:
                                            bps_[it].append(bp)
                                            runs[it] = 0
                                            if sc > scores[it]:
                                                scores[it] = sc
                                                best_[it] = bp
                    if len(cats) > max_edges or clock() > deadline:
                        stop = True
                        break
                if cell is None:
                    continue
                ends_from[i].append(j)
                starts_to[j].append(i)
                for i2 in starts_to[i]:
                    if i2 not in seen:
                        seen.add(i2)
                        heapq.heappush(heap, -i2)
                if j < n and (skip_inside or (any_free and free[j])):
                    # an optional position is passed over freely (it is an unknown word, which
                    # would not be in the chart at all without its correction); known words
                    # count towards the run limit
                    step = 0 if free[j] else 1
                    copied = False
                    for e in [x for lst in cell_cats.values() for x in lst]:  # type: ignore[union-attr]
                        run = runs[e]
                        if step and run >= max_skip_run:
                            continue
                        add(i, j + 1, cats[e], sems[e], tags[e], (SKIP, e, j, skip_cost), scores[e] + skip_cost, run + step)
                        copied = True
                    if copied:
                        pending.setdefault(j + 1, set()).add(i)
            if stop:
                break
        if stop:
            self.truncated = True
            budget.exceeded = True
        self.pruned_ill_typed += pruned
        self.blocked_normal_form += blocked
        self.seconds += time.perf_counter() - t0


def _children(bp: tuple[int, int, int, float]) -> tuple[int, ...]:
    rule, a, b, _ = bp
    if rule == LEX:
        return ()
    if rule == SKIP:
        return (a,)
    return (a, b) if b >= 0 else (a,)

