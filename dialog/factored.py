"""The dialog and knowledge tracks of product-shaped domains, with beliefs factored by slot.

A synthetic or office domain in which every item goes with every person (one task) has
``|items| x |people|`` requests: 10,000 at 50 x 200. Its flat POMDP
(:mod:`dialog.model`) would hold a dense ``|A| x |S| x |Z|`` observation array of 2.6e10
cells. Here nothing of size ``|S|`` is built:

* :class:`FactoredModel` is the dialog track (or, with ``knowledge=True``, the knowledge track)
  of such a domain: the same actions, observations and their indices as
  :func:`dialog.model.build_dialog_model` / :func:`~dialog.model.build_knowledge_model` give, worked out
  arithmetically, and the observation model *per slot*: every answer depends on one slot's
  value only (a wh-answer on the asked slot's, a yes/no on the confirmed slot's).
* :class:`FactoredBelief` is a belief over such a model's requests kept as a short mixture of
  product distributions, one weight vector per slot and component. Under a per-slot observation
  model the Bayes update multiplies one slot's vector by a likelihood: **exact** (not an
  approximation of the flat belief) and ``O(values)`` per component. The knowledge track's
  ``S+`` is the product of the slots' values (each with :data:`~dialog.model.UNKNOWN`) minus the
  state whose item and recipient are both unknown (unless ``both_unknown``); that one cell is
  subtracted in closed form. A mixture appears only after an augmentation (``b+`` mixed with the
  uniform belief, as in :class:`~dialog.manager.DialogManager`).
* :class:`FactoredManager` is Algorithm 1 (:class:`~dialog.manager.DialogManager`'s observation
  path: the trigger, the EF count, rewording while ``H(b) > h``, the policy, ``b+`` after
  confirming questions or every answer, augmentation with the paper's ``b := b+`` mapping, the
  dismissal of a known name) over factored beliefs and a policy that reads marginals
  (:class:`dialog.summary.SummaryPolicy`).

>>> m = FactoredModel(("coffee", "tea"), ("alice", "bob", "carol"))
>>> m.n_states, m.n_actions, m.n_observations
(7, 13, 9)
>>> b = FactoredBelief.uniform(m)
>>> b = b.update(m, m.ask("item"), m.value_observation("item", "tea"))
>>> {v: round(p, 3) for v, p in b.marginal("item", m).items()}
{'coffee': 0.2, 'tea': 0.8}
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from dialog.errors import BeliefError
from dialog.manager import (
    Ask,
    Augment,
    AugmentationTrigger,
    Decision,
    ManagerError,
    ManagerParams,
    Observation,
    Report,
    Reword,
    Stop,
    TriggerState,
    dual_track,
    ef_threshold,
    entropy_threshold,
    tau_b,
)
from dialog.model import UNKNOWN, DialogAction, DialogObservation, ModelParams, load_params
from dialog.pomdp import belief as _belief
from kb.request import Request

if TYPE_CHECKING:
    from dialog.summary import SummaryPolicy

__all__ = ["FactoredBelief", "FactoredManager", "FactoredModel"]

Kind = Literal["item", "recipient"]
_PAIR = ("item", "recipient")


def _values(names: Sequence[str], unknown: bool) -> tuple[str, ...]:
    out = sorted(set(names))
    if UNKNOWN in out:
        raise ValueError(f"{UNKNOWN!r} cannot be a known entity")
    return tuple(out) + ((UNKNOWN,) if unknown else ())


class FactoredModel:
    """The dialog track (or the knowledge track) of the domain "task x every item x every recipient".

    Action and observation indices are those of the flat model built from the same requests
    (asks, then confirms slot by slot, then reports in request order; slot values, then yes,
    no, none), so an index means the same here and in :mod:`dialog.model`; a test checks it.

    Args:
        items, recipients: the known entities (any order; kept sorted, as the flat model sorts them).
        task: the one task.
        params: the POMDP parameters, a dict of overrides of the shipped ones, or ``None`` for them.
        knowledge: the knowledge track: each slot also has :data:`UNKNOWN`.
        both_unknown: with ``knowledge``, also the state whose item and recipient are both unknown.

    Raises:
        ValueError: for no item or no recipient, or a name equal to :data:`UNKNOWN`.
    """

    track: str

    def __init__(self, items: Sequence[str], recipients: Sequence[str], task: str = "delivery",
                 params: ModelParams | Mapping[str, Any] | None = None, *, knowledge: bool = False, both_unknown: bool = False) -> None:
        if not items or not recipients:
            raise ValueError("a factored model needs at least one item and one recipient")
        self.params = params if isinstance(params, ModelParams) else load_params(params)
        self.knowledge = knowledge
        self.both_unknown = bool(knowledge and both_unknown)
        self.track = "knowledge" if knowledge else "dialog"
        self.task = task
        self.slot_values: dict[str, tuple[str, ...]] = {
            "task": (task,),
            "item": _values(items, knowledge),
            "recipient": _values(recipients, knowledge),
        }
        self._value_index = {s: {v: i for i, v in enumerate(vs)} for s, vs in self.slot_values.items()}
        self.asked: tuple[str, ...] = tuple(s for s, vs in self.slot_values.items() if len(vs) >= 2)
        n_i, n_r = len(self.slot_values["item"]), len(self.slot_values["recipient"])
        #: the state whose item and recipient are both UNKNOWN is left out (the flat S+ has none)
        self.excludes_both = knowledge and not self.both_unknown
        self.n_requests = n_i * n_r - (1 if self.excludes_both else 0)
        self.n_states = self.n_requests + 1
        self.terminal = self.n_requests
        self._confirm_offset: dict[str, int] = {}
        k = len(self.asked)
        for s in self.asked:
            self._confirm_offset[s] = k
            k += len(self.slot_values[s])
        self._report_offset = k
        self.n_actions = k + self.n_requests
        self._observation_offset: dict[str, int] = {}
        z = 0
        for s, vs in self.slot_values.items():
            self._observation_offset[s] = z
            z += len(vs)
        self.yes, self.no, self.none = z, z + 1, z + 2
        self.n_observations = z + 3

    # -- sizes and names ---------------------------------------------------------

    def known(self, slot: str) -> tuple[str, ...]:
        """The known values of ``slot`` (without :data:`UNKNOWN`)."""
        return tuple(v for v in self.slot_values[slot] if v != UNKNOWN)

    def wh_accuracy(self, slot: str) -> float:
        """``p(n)`` of a wh-answer about ``slot`` (``n`` counting :data:`UNKNOWN` on the knowledge track)."""
        return self.params.wh_accuracy_for(len(self.slot_values[slot]))

    # -- indices -------------------------------------------------------------------

    def ask(self, slot: str) -> int | None:
        """The wh-question about ``slot``, or ``None`` (a slot with one value is never asked)."""
        return self.asked.index(slot) if slot in self.asked else None

    def confirm(self, slot: str, value: str) -> int:
        """The confirming question "is ``slot`` ``value``?". Raises ``KeyError`` if there is none."""
        if slot not in self._confirm_offset:
            raise KeyError(f"no confirming question about {slot!r}")
        return self._confirm_offset[slot] + self._value_index[slot][value]

    def state_index(self, request: Request) -> int:
        """The state of ``request``. Raises ``KeyError`` if the model has no such state."""
        if request.task != self.task:
            raise KeyError(request)
        i = self._value_index["item"][request.item]  # type: ignore[index]
        r = self._value_index["recipient"][request.recipient]  # type: ignore[index]
        n_r = len(self.slot_values["recipient"])
        s = i * n_r + r
        if self.excludes_both and s == self.n_requests:  # the left-out last cell
            raise KeyError(request)
        return s

    def request_of(self, state: int) -> Request | None:
        """The request of ``state`` (``None`` for the terminal)."""
        if state == self.terminal:
            return None
        if not 0 <= state < self.n_requests:
            raise IndexError(state)
        n_r = len(self.slot_values["recipient"])
        return Request(self.task, self.slot_values["item"][state // n_r], self.slot_values["recipient"][state % n_r])

    def report(self, request: Request) -> int:
        """The action reporting ``request``."""
        return self._report_offset + self.state_index(request)

    def value_observation(self, slot: str, value: str) -> int:
        """The observation "the answer names ``value`` for ``slot``"."""
        return self._observation_offset[slot] + self._value_index[slot][value]

    def action(self, a: int) -> DialogAction:
        """The :class:`~dialog.model.DialogAction` of index ``a``."""
        if not 0 <= a < self.n_actions:
            raise IndexError(f"action {a} out of range 0..{self.n_actions - 1}")
        if a < len(self.asked):
            return DialogAction("ask", self.asked[a])
        if a < self._report_offset:
            for s in reversed(self.asked):
                if a >= self._confirm_offset[s]:
                    return DialogAction("confirm", s, self.slot_values[s][a - self._confirm_offset[s]])
        request = self.request_of(a - self._report_offset)
        return DialogAction("report", request=request)

    def action_name(self, a: int) -> str:
        """The action's name (as in the flat model's POMDP)."""
        return self.action(a).name

    def action_index(self, action: DialogAction) -> int | None:
        """The index of ``action`` (``None`` if the model has no such action)."""
        try:
            if action.kind == "ask":
                return self.ask(str(action.slot))
            if action.kind == "confirm":
                return self.confirm(str(action.slot), str(action.value))
            assert action.request is not None
            return self.report(action.request)
        except KeyError:
            return None

    def observation(self, z: int) -> DialogObservation:
        """The :class:`~dialog.model.DialogObservation` of index ``z``."""
        if z == self.yes:
            return DialogObservation("yes")
        if z == self.no:
            return DialogObservation("no")
        if z == self.none:
            return DialogObservation("none")
        for s in reversed(tuple(self.slot_values)):
            if z >= self._observation_offset[s]:
                return DialogObservation("value", s, self.slot_values[s][z - self._observation_offset[s]])
        raise IndexError(z)

    def observation_index(self, observation: DialogObservation) -> int | None:
        """The index of ``observation`` (``None`` if the model has no such observation)."""
        if observation.kind == "yes":
            return self.yes
        if observation.kind == "no":
            return self.no
        if observation.kind == "none":
            return self.none
        index = self._value_index.get(str(observation.slot), {}).get(str(observation.value))
        return None if index is None else self._observation_offset[str(observation.slot)] + index

    # -- the observation model, per slot ---------------------------------------------

    def likelihood(self, a: int, z: int) -> tuple[str, np.ndarray] | None:
        """``O(z | a, s)`` as a function of one slot's value: ``(slot, vector over its values)``.

        ``None`` after a report (the answer says nothing). A ``z`` the question cannot get
        (an item named after "is it for bob?") has the zero vector.
        """
        info = self.action(a)
        if info.kind == "report":
            return None
        slot = str(info.slot)
        values = self.slot_values[slot]
        n = len(values)
        if info.kind == "ask":
            p = np.full(n, self.wh_accuracy(slot))
            if self.knowledge and self.params.unknown_accuracy is not None and values[-1] == UNKNOWN:
                p[-1] = self.params.unknown_accuracy
            heard = self.observation(z)
            if heard.kind != "value" or heard.slot != slot:
                return slot, np.zeros(n)
            v = self._value_index[slot][str(heard.value)]
            out = (1.0 - p) / (n - 1)
            out[v] = p[v]
            return slot, np.round(out, 12)
        if z not in (self.yes, self.no):
            return slot, np.zeros(n)
        q = self.params.yes_no_accuracy
        c = self._value_index[slot][str(info.value)]
        p_yes = np.full(n, 1.0 - q)
        p_yes[c] = q
        if self.knowledge and self.params.confirm_yes_when_unknown is not None and values[-1] == UNKNOWN and c != n - 1:
            p_yes[-1] = self.params.confirm_yes_when_unknown
        return slot, np.round(p_yes if z == self.yes else 1.0 - p_yes, 12)

    def observation_row(self, a: int, request: Request) -> np.ndarray:
        """``O(· | a, s)`` over every observation at the state of ``request`` (``O(|Z|)``)."""
        out = np.zeros(self.n_observations)
        info = self.action(a)
        if info.kind == "report":
            out[self.none] = 1.0
            return out
        slot = str(info.slot)
        truth = self._value_index[slot][getattr(request, slot)]
        values = self.slot_values[slot]
        n = len(values)
        if info.kind == "ask":
            p = self.wh_accuracy(slot)
            if self.knowledge and self.params.unknown_accuracy is not None and values[truth] == UNKNOWN:
                p = self.params.unknown_accuracy
            off = self._observation_offset[slot]
            out[off : off + n] = (1.0 - p) / (n - 1)
            out[off + truth] = p
        else:
            _, yes = self.likelihood(a, self.yes)  # type: ignore[misc]
            out[self.yes] = yes[truth]
            out[self.no] = 1.0 - yes[truth]
        return np.round(out, 12)


# --------------------------------------------------------------------------- beliefs


def _entropy(p: np.ndarray) -> float:
    p = p[p > 0.0]
    return float(-(p * np.log(p)).sum())


@dataclass(frozen=True, slots=True)
class FactoredBelief:
    """A belief over a :class:`FactoredModel`'s requests: a mixture of per-slot products.

    ``b(t, i, r) = Σ_c π_c · t_c[t] · i_c[i] · r_c[r] / Z_c`` over the model's states, with
    ``Z_c`` the component's mass on them (the product minus, on the knowledge track, the
    both-unknown cell). The terminal state holds no mass. Vectors are kept summing to one.

    Attributes:
        weights: ``π``, one per component, summing to one.
        vectors: per component a ``{slot: vector over the slot's values}``.
        excludes_both: the both-unknown cell is not a state.
    """

    weights: tuple[float, ...]
    vectors: tuple[dict[str, np.ndarray], ...]
    excludes_both: bool = False

    @classmethod
    def uniform(cls, model: FactoredModel) -> FactoredBelief:
        """The uniform belief over the model's requests (the paper's initial belief)."""
        vectors = {s: np.full(len(vs), 1.0 / len(vs)) for s, vs in model.slot_values.items()}
        return cls((1.0,), (vectors,), model.excludes_both)

    # -- the pieces ------------------------------------------------------------------

    def _unknown_pair(self, c: int) -> float:
        """The (normalised) product's mass on the both-unknown cell of component ``c``."""
        v = self.vectors[c]
        return float(v["item"][-1] * v["recipient"][-1])

    def _mass(self, c: int) -> float:
        """``Z_c``: component ``c``'s product mass on the states."""
        return 1.0 - self._unknown_pair(c) if self.excludes_both else 1.0

    def marginal_vector(self, slot: str) -> np.ndarray:
        """``P(slot = value)`` for each of the slot's values, in value order (``O(values)`` per component)."""
        out = np.zeros_like(self.vectors[0][slot])
        for c, (w, v) in enumerate(zip(self.weights, self.vectors)):
            m = v[slot].copy()
            if self.excludes_both and slot in _PAIR:
                other = "recipient" if slot == "item" else "item"
                m[-1] *= 1.0 - v[other][-1]
            out += w * m / self._mass(c)
        return out

    def marginal(self, slot: str, model: FactoredModel | None = None) -> dict[str, float]:
        """``{value: P(slot = value)}``; value names come from ``model`` (else the indices as text)."""
        m = self.marginal_vector(slot)
        names = model.slot_values[slot] if model is not None else tuple(str(i) for i in range(m.size))
        return {n: float(p) for n, p in zip(names, m)}

    def unknown_marginal(self, slot: str) -> float:
        """``P(slot is UNKNOWN)`` (knowledge track: its last value; both-unknown state included if there)."""
        return float(self.marginal_vector(slot)[-1])

    def joint(self, model: FactoredModel) -> np.ndarray:
        """The flat belief over ``model``'s states (terminal last): ``O(|S|)``, for tests and small domains."""
        out = np.zeros(model.n_states)
        full = np.zeros(len(model.slot_values["item"]) * len(model.slot_values["recipient"]))
        for c, (w, v) in enumerate(zip(self.weights, self.vectors)):
            task = float(v["task"].sum())
            full += w * task * np.outer(v["item"], v["recipient"]).ravel() / self._mass(c)
        out[: model.n_requests] = full[: model.n_requests]
        return out

    def entropy(self) -> float:
        """``H(b)`` in nats: the sum of the slots' entropies for one unrestricted product (``O(values)``),
        else from the joint (``O(|S|)``; a mixture appears only after an augmentation)."""
        if len(self.weights) == 1 and not self.excludes_both:
            return sum(_entropy(vec) for vec in self.vectors[0].values())
        full = np.zeros(self.vectors[0]["item"].size * self.vectors[0]["recipient"].size)
        for c, (w, v) in enumerate(zip(self.weights, self.vectors)):
            full += w * np.outer(v["item"], v["recipient"]).ravel() / self._mass(c)
        if self.excludes_both:
            full[-1] = 0.0
        return _entropy(full) + sum(_entropy(v["task"]) for v in self.vectors[:1])

    def top_request(self, model: FactoredModel) -> tuple[Request, float]:
        """The most likely request and its probability (each slot's top value for one product;
        over the joint for a mixture)."""
        if len(self.weights) == 1 and not self.excludes_both:
            v = self.vectors[0]
            i, r = int(np.argmax(v["item"])), int(np.argmax(v["recipient"]))
            p = float(v["item"][i] * v["recipient"][r] * v["task"].max())
            return Request(model.task, model.slot_values["item"][i], model.slot_values["recipient"][r]), p
        joint = self.joint(model)
        s = int(np.argmax(joint))
        request = model.request_of(s)
        assert request is not None
        return request, float(joint[s])

    # -- updates -----------------------------------------------------------------------

    def reweighted(self, slot: str, factor: np.ndarray) -> FactoredBelief:
        """The belief times ``factor`` on ``slot``'s values, renormalised (exact Bayes for a likelihood
        that depends on that slot only).

        Raises:
            BeliefError: if nothing is left (the factor is zero wherever the belief has mass).
        """
        new_vectors: list[dict[str, np.ndarray]] = []
        masses = []
        for c, (w, v) in enumerate(zip(self.weights, self.vectors)):
            vec = v[slot] * factor
            total = float(vec.sum())
            new = dict(v)
            if total > 0.0:
                new[slot] = vec / total
            else:
                new[slot] = np.full(vec.size, 1.0 / vec.size)  # any vector: the component's weight is 0
            nv = FactoredBelief((1.0,), (new,), self.excludes_both)
            # evidence of the component: its old mass-normalised product times the factor
            masses.append(w * total * nv._mass(0) / self._mass(c) if total > 0.0 else 0.0)
            new_vectors.append(new)
        z = float(sum(masses))
        if not z > 0.0 or not math.isfinite(z):
            raise BeliefError(f"the observation has zero likelihood under the belief (slot {slot})")
        keep = [i for i, m in enumerate(masses) if m > 0.0]
        return FactoredBelief(tuple(masses[i] / z for i in keep), tuple(new_vectors[i] for i in keep), self.excludes_both)

    def update(self, model: FactoredModel, action: int, observation: int, weight: float = 1.0) -> FactoredBelief:
        """The Bayes update after ``action`` and ``observation``, tempered by ``weight`` (as
        :func:`dialog.pomdp.belief.update`: the likelihood raised to ``weight``, below 1 weaker
        evidence, above 1 stronger): ``O(values)`` per component.

        Raises:
            BeliefError: for a zero-likelihood observation, a report, or a negative or non-finite weight.
        """
        if not (math.isfinite(weight) and weight >= 0.0):
            raise BeliefError(f"an evidence weight must be a non-negative number, found {weight!r}")
        found = model.likelihood(action, observation)
        if found is None:
            raise BeliefError("a report moves the dialog to the terminal state; no belief is kept there")
        slot, likelihood = found
        if weight != 1.0:
            likelihood = likelihood**weight
        return self.reweighted(slot, likelihood)

    def mixed(self, other: FactoredBelief, share: float) -> FactoredBelief:
        """``(1 − share)·self + share·other`` (both over the same model)."""
        if not 0.0 <= share <= 1.0:
            raise ValueError(f"share must be in [0, 1], found {share}")
        weights = [w * (1.0 - share) for w in self.weights] + [w * share for w in other.weights]
        vectors = list(self.vectors) + list(other.vectors)
        keep = [i for i, w in enumerate(weights) if w > 0.0]
        return FactoredBelief(tuple(weights[i] for i in keep), tuple(vectors[i] for i in keep), self.excludes_both)


def _move_unknown(source: FactoredModel, target: FactoredModel, vec: np.ndarray, slot: str, entity: str | None) -> np.ndarray:
    """``vec`` over ``source``'s values of ``slot`` as a vector over ``target``'s: by value name,
    ``UNKNOWN`` becoming ``entity`` (if given), values the target lacks dropped."""
    out = np.zeros(len(target.slot_values[slot]))
    index = target._value_index[slot]
    for k, name in enumerate(source.slot_values[slot]):
        if name == UNKNOWN and entity is not None:
            name = entity
        t = index.get(name)
        if t is not None:
            out[t] += vec[k]
    return out


def transfer(belief: FactoredBelief, source: FactoredModel, target: FactoredModel, *,
             new_item: str | None = None, new_recipient: str | None = None) -> FactoredBelief:
    """``belief`` over ``source`` mapped onto the dialog track ``target`` by request, as
    :func:`dialog.model.transfer_belief`: an unknown value named by ``new_item`` / ``new_recipient``
    becomes it, requests the target lacks lose their mass, the rest is renormalised (the target's
    uniform belief if nothing is left). Exact per component: a product stays a product.

    Raises:
        ValueError: if ``target`` is a knowledge track (it would need the left-out cell's bookkeeping).
    """
    if target.knowledge:
        raise ValueError("a belief is transferred onto a dialog track")
    weights, vectors = [], []
    for c, (w, v) in enumerate(zip(belief.weights, belief.vectors)):
        new = {
            "task": _move_unknown(source, target, v["task"], "task", None),
            "item": _move_unknown(source, target, v["item"], "item", new_item),
            "recipient": _move_unknown(source, target, v["recipient"], "recipient", new_recipient),
        }
        # The target has no UNKNOWN value, so the source's left-out both-unknown cell never maps into it.
        kept = float(new["task"].sum() * new["item"].sum() * new["recipient"].sum())
        mass = w * kept / belief._mass(c)
        if mass <= 0.0:
            continue
        weights.append(mass)
        vectors.append({s: vec / vec.sum() for s, vec in new.items()})
    if not weights:
        return FactoredBelief.uniform(target)
    z = sum(weights)
    return FactoredBelief(tuple(w / z for w in weights), tuple(vectors), False)


def embed(belief: FactoredBelief, dialog: FactoredModel, knowledge: FactoredModel) -> FactoredBelief:
    """A dialog-track belief as a knowledge-track one (no mass on the unknown values)."""
    vectors = []
    for v in belief.vectors:
        vectors.append({s: _move_unknown(dialog, knowledge, v[s], s, None) for s in v})
    return FactoredBelief(belief.weights, tuple(vectors), knowledge.excludes_both)


# --------------------------------------------------------------------------- the manager


class FactoredManager:
    """Algorithm 1 over factored beliefs (:class:`FactoredBelief`) and a summary policy.

    The observation path of :class:`~dialog.manager.DialogManager` with the same decisions
    (:class:`~dialog.manager.Augment`, :class:`~dialog.manager.Reword`, :class:`~dialog.manager.Ask`,
    :class:`~dialog.manager.Report`, :class:`~dialog.manager.Stop`), the same thresholds and
    the same belief-update rules (``update_plus_on_wh``, ``update_plus_on_unknown``, evidence
    weights); an augmentation maps ``b := b+`` as the paper does (``augment_belief="plus"``).
    Not here (the chat agent's language-level extras): the one-step lookahead, re-confirming
    values heard as weaker evidence, "i don't know", the evidence replay and reopening a denied
    report.

    Args:
        dialog, knowledge: the two tracks (:class:`FactoredModel`, the second with ``knowledge=True``).
        policy: reads the dialog belief's marginals and names the next action
            (:meth:`dialog.summary.SummaryPolicy.action`).
        params, trigger: as :class:`~dialog.manager.DialogManager`.

    Raises:
        ValueError: for ``augment_belief`` other than ``"plus"``, ``lookahead`` or ``confirm_random``.
    """

    def __init__(self, dialog: FactoredModel, knowledge: FactoredModel, policy: SummaryPolicy,
                 params: ManagerParams | None = None, trigger: AugmentationTrigger = dual_track) -> None:
        self.params = params or ManagerParams()
        if self.params.augment_belief != "plus" or self.params.lookahead or self.params.confirm_random:
            raise ValueError("the factored manager supports augment_belief='plus' without lookahead or confirm_random")
        self.trigger = trigger
        self.dialog, self.knowledge, self.policy = dialog, knowledge, policy
        self.belief = FactoredBelief.uniform(dialog)
        self.belief_plus = FactoredBelief.uniform(knowledge)
        self.ef_count = 0
        self.turn = 0
        self.augmentations: list[tuple[Kind, str]] = []
        self.done = False
        self.last_decision: Decision | None = None
        self._queue: deque[float] = deque([self.belief.entropy()] * 3, maxlen=3)
        self._iteration_open = False
        self._fruitless_reword = False
        self._dismissed: set[str] = set()

    # -- thresholds and observables (as DialogManager) -----------------------------------

    @property
    def kb_size(self) -> int:
        """``|KB|``: the override, else the dialog track's states (terminal included)."""
        return self.params.kb_size if self.params.kb_size is not None else self.dialog.n_states

    @property
    def tau_b(self) -> float:
        """The marginal threshold in force."""
        return self.params.tau_b if self.params.tau_b is not None else tau_b(self.kb_size)

    @property
    def ef_threshold(self) -> int:
        """Δ in force."""
        return self.params.ef_threshold if self.params.ef_threshold is not None else ef_threshold(self.kb_size)

    @property
    def entropy_threshold(self) -> float:
        """h in force (nats)."""
        if self.params.entropy_threshold is not None:
            return self.params.entropy_threshold
        return entropy_threshold(len(self.dialog.known("item")))

    @property
    def entropy(self) -> float:
        """``H(b)`` (nats)."""
        return self.belief.entropy()

    def unknown_marginals(self) -> tuple[float, float]:
        """``P(item unknown)`` and ``P(recipient unknown)`` under ``b+``."""
        return self.belief_plus.unknown_marginal("item"), self.belief_plus.unknown_marginal("recipient")

    def trigger_state(self) -> TriggerState:
        """The :class:`~dialog.manager.TriggerState` the trigger sees now."""
        item, recipient = self.unknown_marginals()
        return TriggerState(item, recipient, self.ef_count, self.tau_b, self.ef_threshold, self.turn,
                            len(self.augmentations))

    def most_likely(self) -> Request:
        """The most likely request under ``b``."""
        return self.belief.top_request(self.dialog)[0]

    # -- Algorithm 1 -----------------------------------------------------------------------

    def _remember(self, decision: Decision) -> Decision:
        self.last_decision = decision
        return decision

    def decide(self) -> Decision:
        """As :meth:`dialog.manager.DialogManager.decide`; the action comes from the summary policy.

        Raises:
            ManagerError: after the dialog ended.
        """
        if self.done:
            raise ManagerError("the dialog has ended; start a new manager")
        if self.params.max_turns is not None and self.turn >= self.params.max_turns:
            self.done = True
            return self._remember(Stop(self.turn))
        if not self._iteration_open:
            augment = self.trigger(self.trigger_state())
            if augment is not None:
                return self._remember(augment)
            h0, h1, h2 = self._queue
            if _belief.entropy_fluctuation(h0, h1, h2, atol=self.params.ef_atol):
                self.ef_count += 1
            self._iteration_open = True
        if self.entropy > self.entropy_threshold and not self._fruitless_reword:
            return self._remember(Reword(first=self.turn == 0))
        a = self.policy.action(self.belief, self.dialog)
        info = self.dialog.action(a)
        if info.kind == "report":
            assert info.request is not None
            self.done = True
            return self._remember(Report(a, info.request))
        assert info.slot is not None
        return self._remember(Ask(a, info.kind, info.slot, info.value))  # type: ignore[arg-type]

    def observe(self, observations: Sequence[Observation], *, answered: bool = True) -> None:
        """Apply one turn's observations: ``b`` for each, ``b+`` after confirming questions (and, with
        the profile's rules, after wh-answers or from an observation's own ``plus_observation``).

        Raises:
            ManagerError: after the dialog ended, or for an index outside the models.
        """
        if self.done:
            raise ManagerError("the dialog has ended; no more observations")
        d, k = self.dialog, self.knowledge
        for obs in observations:
            if not 0 <= obs.action < d.n_actions or not 0 <= obs.observation < d.n_observations:
                raise ManagerError(f"observation {obs} is outside the dialog model")
        before = self.entropy
        for obs in observations:
            action = d.action(obs.action)
            if obs.weight > 0.0:
                try:
                    self.belief = self.belief.update(d, obs.action, obs.observation, obs.weight)
                except BeliefError:
                    continue
            elif obs.plus_observation is None:
                continue
            if (
                (obs.weight > 0.0 and action.kind == "confirm")
                or (obs.weight > 0.0 and self.params.update_plus_on_wh and action.kind == "ask")
                or (self.params.update_plus_on_unknown and obs.plus_observation is not None)
            ):
                a_plus = k.action_index(action)
                own = obs.plus_observation is not None
                z_plus = obs.plus_observation if own else k.observation_index(d.observation(obs.observation))
                if a_plus is not None and z_plus is not None:
                    try:
                        self.belief_plus = self.belief_plus.update(k, a_plus, z_plus, 1.0 if own else obs.weight)
                    except BeliefError:
                        pass
        self._fruitless_reword = answered and isinstance(self.last_decision, Reword) and self.entropy >= before - 1e-9
        self._queue.append(self.entropy)
        self.turn += 1
        self._iteration_open = False

    def augment(self, kind: Kind, entity: str, dialog: FactoredModel, knowledge: FactoredModel,
                policy: SummaryPolicy | None = None) -> None:
        """Switch to models that know ``entity`` of ``kind``: ``b := b+`` mapped onto the new dialog
        states (the unknown ``kind`` becomes ``entity``, the other unknown slot's states lose their
        mass), ``b+ := (1 − ε)·b + ε·uniform`` on the new S+, δ and the EF queue reset — as
        :meth:`dialog.manager.DialogManager.augment` with ``augment_belief="plus"``.

        Raises:
            ManagerError: after the dialog ended, or if the new dialog model lacks ``entity``.
        """
        if self.done:
            raise ManagerError("the dialog has ended")
        if entity not in dialog.slot_values.get(kind, ()):
            raise ManagerError(f"the new dialog model has no {kind} {entity!r}")
        new_item = entity if kind == "item" else None
        new_recipient = entity if kind == "recipient" else None
        self.belief = transfer(self.belief_plus, self.knowledge, dialog, new_item=new_item, new_recipient=new_recipient)
        self.dialog, self.knowledge = dialog, knowledge
        if policy is not None:
            self.policy = policy
        eps = self.params.plus_reset_mix
        self.belief_plus = embed(self.belief, dialog, knowledge).mixed(FactoredBelief.uniform(knowledge), eps)
        self.ef_count = 0
        self._queue = deque([self.entropy] * 3, maxlen=3)
        self._iteration_open = False
        self.augmentations.append((kind, entity))

    def _drop_unknown(self, kind: str) -> None:
        factor = np.ones(len(self.knowledge.slot_values[kind]))
        factor[-1] = 0.0
        eps = self.params.plus_reset_mix
        uniform = FactoredBelief.uniform(self.knowledge)
        try:
            base = self.belief_plus.reweighted(kind, factor)
        except BeliefError:
            base = uniform
        self.belief_plus = base.mixed(uniform, eps)

    def dismiss(self, kind: str) -> None:
        """The user named a known ``kind`` (or none): the unknown ``kind`` mass of ``b+`` is dropped,
        then mixed with ``ε``·uniform; δ is reset (as :meth:`dialog.manager.DialogManager.dismiss`)."""
        self._dismissed.add(kind)
        self._drop_unknown(kind)
        self.ef_count = 0
