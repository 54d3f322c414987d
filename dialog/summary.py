"""A dialog policy planned in a small summary space, for domains of any size.

The flat POMDP of an ``n_items x n_people`` domain has ``n_items · n_people + 1`` states and as
many report actions; a point-based solver's effort grows with their square. But what a good
dialog policy has to know of the belief is small: how sure it is of each slot's top value, and
whether a second value competes. This module plans there, in the spirit of Williams and Young's
summary POMDP (2005):

* **Exact:** the belief itself, a vector over the domain's requests updated by Bayes' rule. A domain
  too large for dense arrays has an implicit model (:class:`dialog.model.ImplicitDialogPOMDP`) that
  computes each answer's likelihood from the slots in ``O(|S|)``: 10,000 requests cost
  microseconds per answer, for any request set (several tasks, tasks without an item, rooms).
* **Summary state:** per asked slot, the bin of ``logit P(top value)`` (half-unit bins from −5 to 9)
  and the bin of the second value's share of the rest, ``P(second) / (1 − P(top))`` (below 1/3,
  below 2/3, above): :func:`slot_feature`. The joint summary state is the tuple over the slots
  (90 x 90 states for item and recipient; a third slot, such as the task, on 10 coarse bins:
  :func:`coarse_map`).
* **Summary actions:** ask slot ``s``, confirm slot ``s``'s top value, report the top request;
  mapped back to the concrete action of the model (:meth:`SummaryPolicy.concrete`).
* **Approximate:** the planning. Each slot's summary dynamics (:class:`SlotKernel`) are estimated
  by sampling: many simulated slots of ``n`` values, the exact Bayes update, random asks and
  confirmations, the bins before and after counted. An action on one slot leaves the others'
  marginals as they are, so the joint summary MDP is the product of the slot kernels; the report's
  reward is the expected one, ``r− + (r+ − r−) · Π_s E[P(top_s) | bin_s]`` (exact for a product
  belief, where the top request's probability is the product of the slots' tops). Value
  iteration on it (:func:`solve_summary`) takes about a second; the result is kept in memory and,
  with a directory, on disk (:func:`summary_policy`), keyed by the slots' size buckets
  (:func:`size_bucket`) and the model's numbers. Where the sampled model or the bins are coarse,
  the policy can be worse than the flat optimum: the benchmark ``benchmarks/bench_scale.py``
  measures how much.
* **Used** through :meth:`SummaryPolicy.bind`: a :class:`BoundSummaryPolicy` acts where an
  alpha-vector policy does, so one :class:`dialog.manager.DialogManager` runs Algorithm 1 with
  either.

>>> from dialog.manager import Ask, DialogManager, Reword
>>> from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
>>> m = build_dialog_model(synthetic_requests(2, 2))
>>> policy = summary_policy(m)
>>> m.pomdp.actions[policy.bind(m).action(m.uniform_belief())].startswith(("ask-", "confirm-"))
True
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import threading
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from dialog.model import ModelParams
from kb.request import Request


__all__ = [
    "AUTO_FLAT_MAX_REQUESTS",
    "BUCKET_RATIO",
    "BoundSummaryPolicy",
    "COARSE_LOGIT_BINS",
    "EXACT_SIZES",
    "LOGIT_EDGES",
    "N_FEATURES",
    "SHARE_EDGES",
    "SlotKernel",
    "SummaryPolicy",
    "choose_policy",
    "coarse_map",
    "coarsen",
    "kept_summary_policy",
    "sample_kernel",
    "size_bucket",
    "slot_feature",
    "solve_in_background",
    "solve_summary",
    "summary_action_names",
    "summary_policy",
    "summary_slots",
]

#: Bin edges of ``logit P(top value)``: bins below -5, [-5, -4.5), ..., [8.5, 9), 9 and above.
LOGIT_EDGES: np.ndarray = np.arange(-5.0, 9.01, 0.5)
#: Bin edges of the second value's share of the mass left by the top value.
SHARE_EDGES: np.ndarray = np.array([1.0 / 3.0, 2.0 / 3.0])
#: Bins per slot.
N_FEATURES = (LOGIT_EDGES.size + 1) * (SHARE_EDGES.size + 1)

#: ``--policy auto`` takes the flat solver's policy up to this many requests (10 x 10), the summary policy above.
AUTO_FLAT_MAX_REQUESTS = 100

#: Bumped whenever the sampling or the solution changes, so cached policies are not reused.
_RECIPE = 4


def choose_policy(n_requests: int, policy: Literal["flat", "summary", "auto"] = "auto") -> Literal["flat", "summary"]:
    """Which dialog policy a domain of ``n_requests`` requests gets: ``policy`` unless ``"auto"``, then the
    flat solver's up to :data:`AUTO_FLAT_MAX_REQUESTS`, the summary policy above.

    >>> choose_policy(36), choose_policy(100), choose_policy(101), choose_policy(16, "summary")
    ('flat', 'flat', 'summary', 'summary')

    Raises:
        ValueError: for another ``policy`` or ``n_requests < 1``.
    """
    if n_requests < 1:
        raise ValueError(f"a domain needs at least one request, found {n_requests}")
    if policy == "auto":
        return "flat" if n_requests <= AUTO_FLAT_MAX_REQUESTS else "summary"
    if policy not in ("flat", "summary"):
        raise ValueError(f"policy must be 'flat', 'summary' or 'auto', found {policy!r}")
    return policy


# --------------------------------------------------------------------------- the summary state


def _features(p1: np.ndarray, p2: np.ndarray) -> np.ndarray:
    """Vectorised :func:`slot_feature` from the top and second probabilities.

    Both are rounded to 12 decimals first: a uniform slot of 4 values has a second share of exactly
    1/3, a bin edge, and a marginal summed from a flat belief lands a rounding error above or below
    it (into a bin the sampled kernels never reached, where the policy reported at once)."""
    p1 = np.clip(np.round(p1, 12), 1e-300, 1.0)
    p2 = np.round(p2, 12)
    rest = np.maximum(1.0 - p1, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        logit = np.where(rest > 0.0, np.log(p1) - np.log(np.where(rest > 0.0, rest, 1.0)), np.inf)
        share = np.where(rest > 1e-300, p2 / np.where(rest > 1e-300, rest, 1.0), 0.0)
    a = np.searchsorted(LOGIT_EDGES, logit, side="right")
    b = np.searchsorted(SHARE_EDGES, share, side="right")
    return a * (SHARE_EDGES.size + 1) + b


def slot_feature(marginal: np.ndarray) -> int:
    """The summary feature of one slot's distribution: ``logit bin x share bins + share bin``.

    The logit bin is the number of :data:`LOGIT_EDGES` at or below ``log(p1 / (1 - p1))``, the
    share bin the number of :data:`SHARE_EDGES` at or below ``p2 / (1 - p1)`` (``p1``, ``p2`` the
    two largest probabilities).

    >>> slot_feature(np.array([0.5, 0.3, 0.2]))   # logit 0: 11 edges (-5 .. 0) at or below; share 0.6: 1
    34
    >>> slot_feature(np.array([0.25, 0.25, 0.25, 0.25]))   # logit -1.0986: 8 edges (-5 .. -1.5); share 1/3: 1
    25
    """
    m = np.asarray(marginal, dtype=np.float64)
    if m.size == 1:
        return int(_features(np.array([1.0]), np.array([0.0]))[0])
    top2 = np.partition(m, m.size - 2)[-2:]
    return int(_features(np.array([top2[1]]), np.array([top2[0]]))[0])


def _top2_rows(b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    part = np.partition(b, b.shape[1] - 2, axis=1)
    return part[:, -1], part[:, -2]


# --------------------------------------------------------------------------- one slot's summary dynamics


@dataclass(frozen=True, eq=False, slots=True)
class SlotKernel:
    """The sampled summary dynamics of one slot of ``n`` values.

    Attributes:
        n, wh_accuracy, yes_no_accuracy: the slot's size and the observation model's accuracies.
        transitions: ``(2, F, F)``: ``P(next bin | bin, action)`` for action 0 = ask the slot,
            1 = confirm its top value (``F`` = :data:`N_FEATURES`). A pair never sampled stays in its bin.
        top: ``(F,)``: the mean top probability of the beliefs sampled in each bin (the bin's
            middle where none was).
        visits: ``(2, F)``: the samples behind each row.
    """

    n: int
    wh_accuracy: float
    yes_no_accuracy: float
    transitions: np.ndarray
    top: np.ndarray
    visits: np.ndarray


def _bin_middles() -> np.ndarray:
    edges = np.concatenate([[LOGIT_EDGES[0] - 0.5], LOGIT_EDGES, [LOGIT_EDGES[-1] + 0.5]])
    mids = (edges[:-1] + edges[1:]) / 2.0
    p = 1.0 / (1.0 + np.exp(-mids))
    return np.repeat(p, SHARE_EDGES.size + 1)


def sample_kernel(n: int, wh_accuracy: float, yes_no_accuracy: float, *, episodes: int = 4000, steps: int = 30,
                  seed: int = 0) -> SlotKernel:
    """Estimate a slot's summary dynamics by simulating ``episodes`` slots of ``n`` values for ``steps`` turns.

    Each simulated slot has a true value drawn uniformly and starts from the uniform belief; at
    every turn it is asked (a wh-answer right with ``wh_accuracy``, else one of the other values
    uniformly) or its top value is confirmed (yes/no right with ``yes_no_accuracy``), each with
    probability 1/2, and the belief is updated exactly. All episodes run at once as one
    ``(episodes, n)`` array.

    Raises:
        ValueError: for ``n < 2`` or accuracies outside ``[0, 1]``.
    """
    if n < 2:
        raise ValueError(f"a slot needs at least two values to be asked, found {n}")
    for name, p in (("wh_accuracy", wh_accuracy), ("yes_no_accuracy", yes_no_accuracy)):
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"{name} must be in [0, 1], found {p}")
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(n,)))
    F = N_FEATURES
    counts = np.zeros((2, F, F))
    top_sum = np.zeros(F)
    top_n = np.zeros(F)
    rows = np.arange(episodes)
    belief = np.full((episodes, n), 1.0 / n)
    truth = rng.integers(n, size=episodes)
    wrong = (1.0 - wh_accuracy) / (n - 1)
    q = yes_no_accuracy
    p1, p2 = _top2_rows(belief)
    f = _features(p1, p2)
    for _ in range(steps):
        np.add.at(top_sum, f, p1)
        np.add.at(top_n, f, 1.0)
        action = rng.integers(2, size=episodes)
        ask = action == 0
        # wh-answers: the true value with wh_accuracy, else another value uniformly
        other = rng.integers(n - 1, size=episodes)
        other = other + (other >= truth)
        answer = np.where(rng.random(episodes) < wh_accuracy, truth, other)
        like = np.full((episodes, n), 1.0)
        like[ask] = wrong
        like[rows[ask], answer[ask]] = wh_accuracy
        # confirmations of the top value
        conf = ~ask
        top = np.argmax(belief, axis=1)
        right = top == truth
        yes = rng.random(episodes) < np.where(right, q, 1.0 - q)
        c_rows = rows[conf]
        like[c_rows] = np.where(yes[conf], 1.0 - q, q)[:, None]
        like[c_rows, top[conf]] = np.where(yes[conf], q, 1.0 - q)
        belief = belief * like
        belief /= belief.sum(axis=1, keepdims=True)
        p1, p2 = _top2_rows(belief)
        g = _features(p1, p2)
        np.add.at(counts, (action, f, g), 1.0)
        f = g
    visits = counts.sum(axis=2)
    transitions = np.zeros_like(counts)
    for a in range(2):
        seen = visits[a] > 0
        transitions[a, seen] = counts[a, seen] / visits[a, seen, None]
        unseen = np.flatnonzero(~seen)
        transitions[a, unseen, unseen] = 1.0
    middles = _bin_middles()
    top = np.where(top_n > 0, top_sum / np.maximum(top_n, 1.0), middles)
    return SlotKernel(n, float(wh_accuracy), float(yes_no_accuracy), transitions, top, visits)


# --------------------------------------------------------------------------- the summary MDP and its policy


#: Logit bins merged into one coarse bin of a coarse slot (the share bins are merged too).
COARSE_LOGIT_BINS = 3


def coarse_map() -> np.ndarray:
    """Fine feature -> coarse bin: ``logit bin // COARSE_LOGIT_BINS`` (the share of the second value dropped).

    With three slots the joint summary space would be 90^3 states: its value iteration takes
    seconds to minutes. Every slot but the two largest (in the shipped domain: the task, 3
    values, which the first sentence nearly always settles) is planned on these 10 coarse bins.

    >>> m = coarse_map(); int(m.max()) + 1, int(m[0]), int(m[3 * 3]), int(m[-1])
    (10, 0, 1, 9)
    """
    logit = np.arange(N_FEATURES) // (SHARE_EDGES.size + 1)
    return (logit // COARSE_LOGIT_BINS).astype(np.int64)


_COARSE = coarse_map()


def coarsen(kernel: SlotKernel) -> SlotKernel:
    """``kernel`` on the coarse bins of :func:`coarse_map`: each coarse row is the visit-weighted mean
    of its fine rows, lumped into coarse columns; the top probability is averaged alike."""
    m = _COARSE
    c = int(m.max()) + 1
    lump = np.zeros((N_FEATURES, c))
    lump[np.arange(N_FEATURES), m] = 1.0
    transitions = np.zeros((2, c, c))
    visits = np.zeros((2, c))
    for a in range(2):
        w = kernel.visits[a]
        rows = lump.T @ (w[:, None] * (kernel.transitions[a] @ lump))
        visits[a] = lump.T @ w
        seen = visits[a] > 0
        transitions[a, seen] = rows[seen] / visits[a, seen, None]
        unseen = np.flatnonzero(~seen)
        transitions[a, unseen, unseen] = 1.0
    weight = lump.T @ (kernel.visits.sum(axis=0) + 1e-9)
    top = (lump.T @ ((kernel.visits.sum(axis=0) + 1e-9) * kernel.top)) / weight
    return SlotKernel(kernel.n, kernel.wh_accuracy, kernel.yes_no_accuracy, transitions, top, visits)


def summary_action_names(slots: Sequence[str]) -> tuple[str, ...]:
    """The summary actions over ``slots``: ``ask-<slot>`` for each, ``confirm-<slot>`` (its top value) for
    each, then ``report`` (the top request).

    >>> summary_action_names(("item", "recipient"))
    ('ask-item', 'ask-recipient', 'confirm-item', 'confirm-recipient', 'report')
    """
    return tuple(f"ask-{s}" for s in slots) + tuple(f"confirm-{s}" for s in slots) + ("report",)


@dataclass(frozen=True, eq=False, slots=True)
class SummaryPolicy:
    """A solved summary MDP: the best summary action in every joint summary state.

    Attributes:
        slots: the asked slots, in the model's order.
        q: ``(F, ..., F, 2·len(slots) + 1)``: the value of each summary action
            (:func:`summary_action_names`) in each joint state.
        iterations: value-iteration sweeps it took.
        key: what it was solved for (slot sizes and the model's numbers), as text.
    """

    slots: tuple[str, ...]
    q: np.ndarray
    iterations: int
    key: str
    coarse: tuple[bool, ...] = ()

    def _index(self, features: Sequence[np.ndarray | int]) -> tuple[Any, ...]:
        """The indices into :attr:`q` of per-slot fine features (a coarse slot's mapped by :func:`coarse_map`)."""
        coarse = self.coarse or (False,) * len(self.slots)
        return tuple(_COARSE[f] if c else f for f, c in zip(features, coarse))

    @property
    def action_names(self) -> tuple[str, ...]:
        """The summary actions, in the order of ``q``'s last axis."""
        return summary_action_names(self.slots)

    def state(self, marginals: Mapping[str, np.ndarray]) -> tuple[int, ...]:
        """The joint summary state of per-slot marginal distributions."""
        return tuple(int(i) for i in self._index([slot_feature(marginals[s]) for s in self.slots]))

    def summary_action(self, marginals: Mapping[str, np.ndarray]) -> int:
        """The index (into :attr:`action_names`) of the best summary action for these marginals."""
        return int(np.argmax(self.q[self.state(marginals)]))

    def value(self, marginals: Mapping[str, np.ndarray]) -> float:
        """The summary value of the joint state of these marginals."""
        return float(np.max(self.q[self.state(marginals)]))

    def concrete(self, summary: int, marginals: Mapping[str, np.ndarray], slot_values: Mapping[str, Sequence[str]],
                 top_request: Request, model: Any) -> int:
        """The concrete action of ``model`` (a flat :class:`dialog.model.DialogModel`, dense or implicit) for
        summary action ``summary``: the slot's wh-question, the confirmation of the slot's top value, or
        the report of ``top_request``."""
        k = len(self.slots)
        if summary < k:
            a = model.ask(self.slots[summary])
            assert a is not None
            return int(a)
        if summary < 2 * k:
            slot = self.slots[summary - k]
            values = slot_values[slot]
            return int(model.confirm(slot, values[int(np.argmax(marginals[slot]))]))
        return int(model.report(top_request))

    def bind(self, model: Any) -> BoundSummaryPolicy:
        """This policy for the flat dialog model ``model`` (dense or implicit), as the manager uses policies."""
        return BoundSummaryPolicy(self, model)

    def flat_action(self, belief: np.ndarray, model: Any) -> int:
        """The concrete action of a flat :class:`dialog.model.DialogModel` for a flat belief (``O(|S|)``)."""
        from dialog.pomdp.belief import marginal

        marginals = {s: marginal(belief, model.state_values[s], len(model.slot_values[s])) for s in self.slots}
        summary = self.summary_action(marginals)
        s = int(np.argmax(belief[: model.terminal]))
        return self.concrete(summary, marginals, model.slot_values, model.requests[s], model)


class BoundSummaryPolicy:
    """A :class:`SummaryPolicy` bound to one flat dialog model, usable where an alpha-vector policy is.

    :class:`dialog.manager.DialogManager` asks a policy for :attr:`n_states`, :attr:`n_actions`,
    :meth:`action` of a belief and, for its one-step lookahead, :meth:`successor_values` of
    many unnormalised successor beliefs at once. The model may be implicit
    (:class:`dialog.model.ImplicitDialogPOMDP`): everything here is ``O(|S|)`` per belief.
    """

    def __init__(self, policy: SummaryPolicy, model: Any) -> None:
        import scipy.sparse as sp

        self.summary = policy
        self.model = model
        self.n_states = int(model.pomdp.n_states)
        self.n_actions = int(model.pomdp.n_actions)
        self._terminal = int(model.terminal)
        # per slot: the one-hot (values x states) matrix that sums a belief into the slot's marginal
        self._onehot = {}
        for slot in policy.slots:
            v = np.asarray(model.state_values[slot])
            keep = np.flatnonzero(v >= 0)
            self._onehot[slot] = sp.csr_array(
                (np.ones(keep.size), (v[keep], keep)), shape=(len(model.slot_values[slot]), self.n_states)
            )

    def __repr__(self) -> str:
        return f"BoundSummaryPolicy(slots={self.summary.slots}, states={self.n_states})"

    def action(self, belief: np.ndarray) -> int:
        """The concrete action of the bound model at ``belief`` (a flat belief over its states)."""
        if belief.shape != (self.n_states,):
            raise ValueError(f"belief has shape {belief.shape}, the policy expects ({self.n_states},)")
        return self.summary.flat_action(belief, self.model)

    def value(self, belief: np.ndarray) -> float:
        """The summary value at ``belief``."""
        return float(self.successor_values(np.asarray(belief, dtype=np.float64)[:, None])[0][0])

    def successor_values(self, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For columns ``P(z | b, a) · b_az`` (unnormalised successor beliefs, ``(|S|, C)``): the mass times
        the summary value of the normalised belief, and the mass times the report action's value.
        A column whose mass is all in the terminal state (after a report) is worth 0."""
        mass = joints.sum(axis=0) - joints[self._terminal]
        ok = mass > 0.0
        safe = np.where(ok, mass, 1.0)
        index = []
        for slot in self.summary.slots:
            marg = (self._onehot[slot] @ joints) / safe
            if marg.shape[0] == 1:
                p1, p2 = marg[0], np.zeros(marg.shape[1])
            else:
                part = np.partition(marg, marg.shape[0] - 2, axis=0)
                p1, p2 = part[-1], part[-2]
            index.append(_features(p1, p2))
        q = self.summary.q[self.summary._index(index)]  # (C, actions)
        best = np.where(ok, q.max(axis=1) * mass, 0.0)
        report = np.where(ok, q[:, -1] * mass, 0.0)
        return best, report


def solve_summary(kernels: Sequence[SlotKernel], params: ModelParams, slots: Sequence[str], *,
                  tolerance: float = 1e-6, max_iterations: int = 20000, key: str = "",
                  coarse: Sequence[bool] = ()) -> SummaryPolicy:
    """Value iteration on the joint summary MDP of independent slots.

    ``V(f) = max(R_report(f), max_s r_wh + γ Σ T_s(f'_s | f_s, ask) V(f'), max_s r_confirm + γ Σ ...)``
    with ``R_report(f) = r− + (r+ − r−) · Π_s top_s[f_s]``; a report ends the dialog.

    Raises:
        ValueError: for no slot or a kernel per slot missing.
    """
    if not slots or len(kernels) != len(slots):
        raise ValueError(f"need one kernel per slot, found {len(kernels)} kernels for slots {tuple(slots)}")
    k = len(slots)
    gamma = params.discount
    shape = tuple(int(kern.transitions.shape[1]) for kern in kernels)
    top = np.ones(shape)
    for s, kern in enumerate(kernels):
        top = top * kern.top.reshape((1,) * s + (shape[s],) + (1,) * (k - s - 1))
    report = params.reward_wrong_report + (params.reward_correct_report - params.reward_wrong_report) * top
    value = report.copy()
    costs = ((0, params.reward_wh), (1, params.reward_confirm))

    flipped = [np.ascontiguousarray(kern.transitions.transpose(0, 2, 1)) for kern in kernels]

    def expected(value: np.ndarray, s: int, a: int) -> np.ndarray:
        # E[V] over the acted slot's next bin: one matrix product on the first and last axes,
        # a batched one over (before, F, after) in between
        if s == k - 1:
            return (value.reshape(-1, shape[s]) @ flipped[s][a]).reshape(shape)
        before = math.prod(shape[:s])
        return np.matmul(kernels[s].transitions[a], value.reshape(before, shape[s], -1)).reshape(shape)

    iterations = 0
    for iterations in range(1, max_iterations + 1):
        new = report.copy()
        for s in range(k):
            for a, cost in costs:
                np.maximum(new, cost + gamma * expected(value, s, a), out=new)
        delta = float(np.max(np.abs(new - value)))
        value = new
        if delta < tolerance:
            break
    q = np.empty(shape + (2 * k + 1,))
    for s in range(k):
        for a, cost in costs:
            q[..., a * k + s] = cost + gamma * expected(value, s, a)
    q[..., 2 * k] = report
    return SummaryPolicy(tuple(slots), q, iterations, key, tuple(bool(c) for c in coarse))


# --------------------------------------------------------------------------- solved once, kept


_MEMORY: dict[str, SummaryPolicy] = {}


def _key(sizes: Sequence[tuple[str, int, float]], params: ModelParams, episodes: int, steps: int, seed: int) -> str:
    data = {
        "recipe": _RECIPE,
        "slots": [list(s) for s in sizes],
        "yes_no": params.yes_no_accuracy,
        "rewards": [params.reward_wh, params.reward_confirm, params.reward_correct_report, params.reward_wrong_report],
        "discount": params.discount,
        "episodes": episodes,
        "steps": steps,
        "seed": seed,
        "bins": [LOGIT_EDGES.tolist(), SHARE_EDGES.tolist()],
    }
    return json.dumps(data, sort_keys=True)


#: Slots of up to this many values are planned for their own size; larger ones share a policy per size bucket.
EXACT_SIZES = 24
#: The ratio between neighbouring size buckets above :data:`EXACT_SIZES`.
BUCKET_RATIO = 1.1


def size_bucket(n: int) -> int:
    """The slot size a policy is sampled for: ``n`` up to :data:`EXACT_SIZES`, else the nearest size
    of the geometric grid ``EXACT_SIZES · BUCKET_RATIO^k``.

    The summary state (the logit of the top value and the second's share) barely changes between
    a slot of 200 values and one of 205, so learning a name rarely needs a new policy: at 200
    people the bucket changes about every twentieth name (the grid: ..., 178, 195, 215, ...).

    >>> [size_bucket(n) for n in (3, 24, 25, 50, 200, 201, 10000)]
    [3, 24, 24, 51, 195, 195, 9726]
    """
    if n < 1:
        raise ValueError(f"a slot needs at least one value, found {n}")
    if n <= EXACT_SIZES:
        return n
    k = round(math.log(n / EXACT_SIZES) / math.log(BUCKET_RATIO))
    return max(EXACT_SIZES, round(EXACT_SIZES * BUCKET_RATIO**k))


@dataclass(frozen=True, slots=True)
class _Plan:
    """Where the summary policy of one model's slot sizes is kept, and how it is made."""

    slots: tuple[str, ...]
    sizes: tuple[tuple[str, int, float], ...]
    coarse: tuple[bool, ...]
    key: str
    path: Path | None
    params: ModelParams
    episodes: int
    steps: int
    seed: int


def summary_slots(model: Any) -> tuple[str, ...]:
    """The slots a summary policy of ``model`` plans over: those with a choice, in the model's order."""
    return tuple(s for s in ("task", "item", "recipient") if len(model.slot_values.get(s, ())) >= 2)


def _plan(model: Any, directory: str | os.PathLike[str] | None, episodes: int, steps: int, seed: int) -> _Plan:
    params: ModelParams = model.params
    slots = summary_slots(model)
    if not slots:
        raise ValueError("the model has no slot to ask about")
    sizes = tuple((s, size_bucket(len(model.slot_values[s])), round(params.wh_accuracy_for(len(model.slot_values[s])), 6))
                  for s in slots)
    # every slot but the two largest is planned on coarse bins (see coarse_map)
    largest = sorted(range(len(slots)), key=lambda i: -sizes[i][1])[:2]
    coarse = tuple(i not in largest for i in range(len(slots)))
    key = _key(sizes, params, episodes, steps, seed) + json.dumps({"coarse": coarse})
    digest = hashlib.sha256(key.encode()).hexdigest()[:20]
    path = None if directory is None else Path(directory) / "policies" / f"summary-{digest}.npz"
    return _Plan(slots, sizes, coarse, key, path, params, episodes, steps, seed)


def _kept(plan: _Plan) -> SummaryPolicy | None:
    hit = _MEMORY.get(plan.key)
    if hit is not None:
        if plan.path is not None and not plan.path.exists():
            try:  # solved for another workspace of this process: kept in this one too, for its next agent
                _store(plan.path, hit)
            except OSError:
                pass  # a read-only workspace: the next agent solves it again
        return hit
    if plan.path is None or not plan.path.exists():
        return hit
    try:
        with np.load(plan.path, allow_pickle=False) as data:
            if str(data["key"]) == plan.key:
                hit = SummaryPolicy(plan.slots, np.array(data["q"]), int(data["iterations"]), plan.key, plan.coarse)
    except (OSError, ValueError, KeyError, zipfile.BadZipFile):
        return None  # unreadable (a cut file too): solved again and replaced
    if hit is not None:
        _MEMORY[plan.key] = hit
    return hit


def _solve(plan: _Plan) -> SummaryPolicy:
    p = plan.params
    kernels = [sample_kernel(n, acc, p.yes_no_accuracy, episodes=plan.episodes, steps=plan.steps, seed=plan.seed)
               for _, n, acc in plan.sizes]
    kernels = [coarsen(kern) if c else kern for kern, c in zip(kernels, plan.coarse)]
    hit = solve_summary(kernels, p, plan.slots, key=plan.key, coarse=plan.coarse)
    if plan.path is not None:
        _store(plan.path, hit)
    _MEMORY[plan.key] = hit
    return hit


def summary_policy(model: Any, directory: str | os.PathLike[str] | None = None, *, episodes: int = 4000,
                   steps: int = 30, seed: int = 0) -> SummaryPolicy:
    """The summary policy of a dialog model's slot sizes and numbers: from memory, from
    ``directory/policies/summary-<hash>.npz``, else sampled and solved (about a second) and kept.

    ``model`` is a flat :class:`dialog.model.DialogModel`, dense or implicit (its asked slots, their
    value counts and ``params``); the dialog track's accuracies are used.
    """
    plan = _plan(model, directory, episodes, steps, seed)
    return _kept(plan) or _solve(plan)


def kept_summary_policy(model: Any, directory: str | os.PathLike[str] | None = None, *, episodes: int = 4000,
                        steps: int = 30, seed: int = 0) -> SummaryPolicy | None:
    """:func:`summary_policy` if it is in memory or on disk, else ``None`` (nothing is solved)."""
    return _kept(_plan(model, directory, episodes, steps, seed))


_BACKGROUND: dict[str, threading.Thread] = {}


def solve_in_background(model: Any, directory: str | os.PathLike[str] | None = None, *, episodes: int = 4000,
                        steps: int = 30, seed: int = 0) -> threading.Thread | None:
    """Start solving :func:`summary_policy` of ``model`` in a daemon thread, unless it is kept or already
    being solved; return the thread (``None`` when there is nothing to do). The result goes to memory and
    ``directory`` as :func:`summary_policy` keeps it (an atomic write, so a process that ends meanwhile
    leaves no half file), and the next call finds it. Used when a learned name moves a slot into a size
    bucket not solved yet: the dialog goes on with the neighbouring bucket's policy instead of waiting."""
    plan = _plan(model, directory, episodes, steps, seed)
    running = _BACKGROUND.get(plan.key)
    if _kept(plan) is not None or (running is not None and running.is_alive()):
        return None
    thread = threading.Thread(target=_solve, args=(plan,), name="summary-policy", daemon=True)
    _BACKGROUND[plan.key] = thread
    thread.start()
    return thread


def _store(path: Path, policy: SummaryPolicy) -> None:
    from grammars import atomic_write

    import io

    buffer = io.BytesIO()
    np.savez_compressed(buffer, q=policy.q, iterations=np.array(policy.iterations), key=np.array(policy.key))
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, buffer.getvalue())


