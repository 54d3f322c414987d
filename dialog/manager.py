"""The dual-track dialog manager: the paper's Algorithm 1 on observations.

:class:`DialogManager` is the one mutable engine of a dialog. It holds the
dialog-track belief ``b`` (over S, used to pick actions), the knowledge-track
belief ``b+`` (over S+, used only to decide when the KB is missing an entity),
the entropy-fluctuation (EF) counter ``δ`` and the queue of the last three
dialog beliefs. It works on *observations* (indices into the models' Z), never
on text, so the same manager drives the chat agent (:mod:`dialog.agent`, which
turns parses into observations with :mod:`dialog.observe`) and simulated users
that answer with observations directly.

One iteration of Algorithm 1 is::

    decision = manager.decide()          # Augment? else (after the EF count) Reword / Ask / Report
    ...                                  # the caller asks, the user answers
    manager.observe([Observation(...)])  # b every time, b+ after confirming questions

and, when the decision is :class:`Augment`, the caller learns the entity's
name, rebuilds the models and calls :meth:`DialogManager.augment` before the
next :meth:`DialogManager.decide`.

Beyond the paper, two things people do in real answers reach the manager:

* *weaker evidence* — an observation carries a weight ``w`` in ``[0, 1]`` and the
  update is tempered, ``b'(s) ∝ b(s) · O(s, a, z)^w`` (a value read through a typo
  correction, or from a reading that left a word out). A value heard only at
  ``w < 1`` is :attr:`DialogManager.unconfirmed`: a report that names it becomes
  the confirming question of that value, so nothing is reported on a guessed word;
* *no answer* — ``observe([], answered=False)`` ("i don't know") changes no belief,
  and the next decision is not the same question again when another question is
  worth asking (a one-step lookahead picks it; never a report in its place);
* *evidence that outlives an augmentation* — every observation that is not a random
  draw is kept by value (:class:`Evidence`), with the answer's unknown words (a random
  draw only for the unknown-entity observation it carried, at weight 0 for ``b``); with
  ``augment_belief="evidence"`` both beliefs are rebuilt from it on the grown models,
  the unknown-entity observation read as the new entity where its name was heard;
* *a denied report* — :meth:`DialogManager.reopen` goes on after "no" to "Is that
  right?", with the reported request weakened and its values to be confirmed.

Thresholds (paper, section III-D; ``n = ⌊√|KB|⌋`` with ``|KB|`` the number of
dialog-track states, terminal included — 17 for a 4 x 4 domain)::

    τ_b(|KB|) = 1 / (1 + e^(−n)) − 1 / n        marginal threshold on b+
    Δ(|KB|)   = max(0, n)                       EF count threshold
    h(|I|)    = 0.40358 · |I| + 0.771449        entropy threshold (the authors' code;
                                                the paper gives no value), |I| = known items

Every threshold can be overridden in :class:`ManagerParams`; the augmentation
trigger is a plain function (see :class:`TriggerState`), so other strategies
(baselines, a static KB, a fixed number of turns) plug in without changing the
manager.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal, TypeAlias

import numpy as np

from dialog.pomdp import belief as _belief
from dialog.errors import BeliefError, DialogError
from dialog.model import UNKNOWN, DialogAction, DialogModel, DialogObservation, KnowledgeModel
from dialog.pomdp.policy import AlphaVectorPolicy
from kb.request import Request

if TYPE_CHECKING:
    from dialog.summary import BoundSummaryPolicy

#: What the manager acts on: a solved (or report) alpha-vector policy, or the summary policy bound to the model.
Policy: TypeAlias = "AlphaVectorPolicy | BoundSummaryPolicy"

__all__ = [
    "Ask",
    "Augment",
    "AugmentationTrigger",
    "Decision",
    "DialogManager",
    "Evidence",
    "ManagerError",
    "ManagerParams",
    "Observation",
    "Report",
    "Reword",
    "Stop",
    "TriggerState",
    "TurnRecord",
    "dual_track",
    "ef_test",
    "ef_threshold",
    "entropy_threshold",
    "gated_ef_test",
    "marginal_test",
    "never",
    "placed_test",
    "report_policy",
    "report_test",
    "tau_b",
]

Kind = Literal["item", "recipient"]


class ManagerError(DialogError, RuntimeError):
    """A call that does not fit the manager's state (e.g. observing after the report)."""


# --------------------------------------------------------------------------- thresholds


def _root(kb_size: int) -> int:
    if kb_size < 1:
        raise ValueError(f"|KB| must be at least 1, found {kb_size}")
    return math.isqrt(kb_size)


def tau_b(kb_size: int) -> float:
    """The paper's marginal threshold ``τ_b(|KB|) = 1/(1+e^(−⌊√|KB|⌋)) − 1/⌊√|KB|⌋``.

    >>> round(tau_b(17), 4), round(tau_b(26), 4), round(tau_b(37), 4)
    (0.732, 0.7933, 0.8309)
    """
    n = _root(kb_size)
    return 1.0 / (1.0 + math.exp(-n)) - 1.0 / n


def ef_threshold(kb_size: int) -> int:
    """The paper's EF-count threshold ``Δ(|KB|) = max(0, ⌊√|KB|⌋)``.

    >>> ef_threshold(17), ef_threshold(26), ef_threshold(37)
    (4, 5, 6)
    """
    return max(0, _root(kb_size))


def entropy_threshold(n_items: int) -> float:
    """The entropy threshold ``h`` of the authors' code: ``0.40358 · |items| + 0.771449``.

    The paper names ``h`` but gives no value; this linear fit is the one the authors'
    public simulator uses (nats, natural logarithm). At the uniform belief it is below
    ``H = ln |S|`` for the paper's domains, so the first turn asks for the whole request.

    >>> round(entropy_threshold(4), 4)
    2.3858
    """
    return 0.40358 * n_items + 0.771449


# --------------------------------------------------------------------------- values


@dataclass(frozen=True, slots=True)
class ManagerParams:
    """Parameters of Algorithm 1; ``None`` means "the paper's formula".

    Attributes:
        tau_b: marginal threshold on ``b+``; ``None``: :func:`tau_b` of ``|KB|``.
        ef_threshold: Δ, the EF count that must be *exceeded*; ``None``: :func:`ef_threshold`.
        entropy_threshold: h in nats; ``None``: :func:`entropy_threshold` of the known items
            (of the current dialog model, so it grows with the KB).
        entropy_cap: with the formula's ``h`` (``entropy_threshold`` ``None``), at most this share of
            ``ln`` of the number of requests. The formula grows linearly with the items and the
            entropy only with their logarithm: at 50 items ``h`` is 21 nats and ``H(b)`` at most
            ``ln 10,608 = 9.3``, so the robot would never ask for the whole request. ``None``: no cap
            (the paper); the chat agent sets 0.9, above the formula's share at the paper's sizes
            (0.86 / 0.87 / 0.89 at |KB| 17 / 26 / 37), so it changes nothing there.
        kb_size: ``|KB|`` for the formulas; ``None``: the dialog model's state count
            (requests + terminal), re-read after every augmentation.
        update_plus_on_wh: also update ``b+`` after wh-questions and full requests
            (the paper: only after confirming questions).
        update_plus_on_unknown: also update ``b+`` with an observation that carries its own
            knowledge-track observation (:attr:`Observation.plus_observation`, e.g. the
            unknown-recipient observation for an answer whose name the parser does not know).
            Not in the paper (default off); the chat agent turns it on (``agent.yaml``).
        augment_belief: what ``b`` becomes after an augmentation. ``"evidence"``: ``b`` is
            rebuilt from the uniform belief on the new states by replaying the dialog's real
            evidence (:attr:`DialogManager.evidence`: every observation that was not a random
            draw, the unknown word now read as the new entity when it was the learned name), and
            ``b+`` from its uniform prior on the new S+ by replaying the same evidence by its own
            rules (the other slot's ``ẑ`` included, also one that came with a random draw for
            ``b``) — so a random observation never outlives an augmentation, and a second unknown
            entity is still noticed. ``"plus"`` (the paper):
            the re-initialised ``b+`` mapped onto the new states. ``"combined"``: the other
            slots' joint distribution from ``b`` (which heard every wh-answer) times the
            augmented slot's conditional distribution from the mapped ``b+`` (which knows
            about the unknown entity): ``b(t, i, r) = P_b(t, i) · P_b+(r | t, i)`` for a new
            recipient, ``P_b(t, r) · P_b+(i | t, r)`` for a new item.
        plus_reset_mix: after an augmentation (``"plus"``, ``"combined"``) ``b+`` becomes
            ``(1 − ε)·b + ε·uniform`` on the new S+, with ``ε`` this value, so a second unknown
            entity can still be detected; also the mix after a dismissed kind.
        confirm_random: a value heard only through a random observation counts as unconfirmed
            (:attr:`DialogManager.unconfirmed`): a report that names it becomes its confirming
            question. Not in the paper (default off); the chat agent turns it on.
        lookahead: choose among a few candidate actions (the policy's, each slot's wh-question,
            the confirmation of each slot's most likely value, the report of the most likely
            request) by a one-step lookahead on the policy's value function instead of taking
            ``π(b)`` as it is; guards against a report a weakly solved policy makes too early.
            Not in the paper (default off); the chat agent turns it on. For alpha-vector policies
            only: the summary policy plans the whole dialog itself, and its lookahead would cost
            a product with every successor belief (0.2 s a turn at 10,000 requests).
        report_check: before a report, ask the trigger once more with ``b+`` of the request and of
            its unknown-entity variants (:attr:`TriggerState.reporting`; :func:`report_test`). Not in
            the paper (default off).
        report_doubt: what the report check does when ``b+`` doubts the request: ``"add"`` asks for
            the new entity's name at once; ``"ask"`` first asks that slot's wh-question again (the
            first doubt of each kind in a dialog) and adds only if ``b+`` still doubts at the next
            report — a known name heard wrong is then heard right, at the cost of one question,
            instead of a request for a name nobody lacks.
        ef_gate: the dual track's EF test adds an entity only when ``b+`` gives that kind's unknown
            entity a marginal of at least this (:func:`gated_ef_test`; Baseline II's EF test is
            never gated). Not in the paper (0 there).
        max_turns: after this many answered turns :meth:`DialogManager.decide` returns
            :class:`Stop`; ``None``: no cap.
        ef_atol: entropy differences up to this count as no change in the EF test.
        likelihood_floor: in every update of ``b`` and ``b+``, the likelihood ``O(z | s, a)`` of
            a state that is not terminal is at least this (:func:`dialog.pomdp.belief.update`), so
            an answer the model calls impossible for a request ("none" to "What item should I
            bring?" for a delivery) makes it unlikely, never impossible. 0: the paper's exact
            update. Not in the paper; the chat agent sets it (``agent.yaml``).
        belief_mix: after every update of ``b``, ``b`` becomes ``(1 − ε)·b + ε·uniform`` over the
            requests (``ε`` this value): no history of answers holds a request below ``ε / |S|``, so
            a few consistent answers bring it back whatever was heard before (the person may
            have changed their mind, or the parser misread them). 0: the paper's update. Not in
            the paper; the chat agent sets it (``agent.yaml``).
        name_placed: an answer whose reading places a word the robot does not know in a slot
            (an unknown-entity observation ``ẑ`` of that slot that is no random draw, at a
            ``plus_weight`` of at least 1: the word can be a name and is no slip of a known one)
            makes the trigger ask that slot's name at once (:func:`placed_test`), until a known
            value of the slot is heard. The marginal test alone cannot be relied on for it: one
            ``ẑ`` lifts ``b+``'s unknown marginal to a share bounded below 1 (its prior falls as
            ``1 / |values|``), while ``τ_b(|KB|)`` rises towards 1 with the KB, so from about 19
            people on the robot asked to reword a request it had read in full. The name prompt
            costs no more than the wh-question the dialog would ask next: a known name given
            there is that slot's answer. Not in the paper (default off); the chat agent turns it on.
    """

    tau_b: float | None = None
    ef_threshold: int | None = None
    entropy_threshold: float | None = None
    entropy_cap: float | None = None
    kb_size: int | None = None
    update_plus_on_wh: bool = False
    update_plus_on_unknown: bool = False
    augment_belief: Literal["plus", "combined", "evidence"] = "plus"
    plus_reset_mix: float = 0.1
    confirm_random: bool = False
    lookahead: bool = False
    report_check: bool = False
    report_doubt: Literal["add", "ask"] = "add"
    ef_gate: float = 0.0
    max_turns: int | None = None
    ef_atol: float = 1e-9
    likelihood_floor: float = 0.0
    belief_mix: float = 0.0
    name_placed: bool = False

    def __post_init__(self) -> None:
        if not 0.0 <= self.plus_reset_mix <= 1.0:
            raise ValueError(f"plus_reset_mix must be in [0, 1], found {self.plus_reset_mix}")
        if not 0.0 <= self.likelihood_floor < 1.0:
            raise ValueError(f"likelihood_floor must be in [0, 1), found {self.likelihood_floor}")
        if not 0.0 <= self.belief_mix < 1.0:
            raise ValueError(f"belief_mix must be in [0, 1), found {self.belief_mix}")
        if self.max_turns is not None and self.max_turns < 1:
            raise ValueError(f"max_turns must be at least 1, found {self.max_turns}")
        if self.augment_belief not in ("plus", "combined", "evidence"):
            raise ValueError(f"augment_belief must be 'plus', 'combined' or 'evidence', found {self.augment_belief!r}")
        if not 0.0 <= self.ef_gate <= 1.0:
            raise ValueError(f"ef_gate must be in [0, 1], found {self.ef_gate}")
        if self.report_doubt not in ("add", "ask"):
            raise ValueError(f"report_doubt must be 'add' or 'ask', found {self.report_doubt!r}")
        if self.kb_size is not None and self.kb_size < 1:
            raise ValueError(f"kb_size must be at least 1, found {self.kb_size}")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None) -> ManagerParams:
        """Build from a ``{name: value}`` mapping (e.g. a YAML section); unknown names raise ``ValueError``."""
        values = dict(values or {})
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(values) - known)
        if unknown:
            raise ValueError(f"unknown manager parameter(s) {', '.join(unknown)} (known: {', '.join(sorted(known))})")
        return cls(**values)


@dataclass(frozen=True, slots=True)
class Observation:
    """One observation ``z`` made after dialog-track action ``action``.

    Attributes:
        action: index of the dialog-track action whose answer this is (for a full request,
            the wh-question of the slot: the paper's "sequence of three observations").
        observation: index in the dialog track's Z.
        random: True when the parse gave nothing usable and ``z`` was drawn at random.
        plus_observation: index in the knowledge track's Z+ to use for ``b+`` instead of the
            same-named observation (e.g. the unknown-entity observation); ``None``: same name.
        weight: how much ``z`` counts, in ``[0, 1]``: the likelihood is tempered,
            ``b'(s) ∝ b(s) · O(s, a, z)^w`` (:func:`dialog.pomdp.belief.update`). 1 is the plain Bayes
            update; less is weaker evidence (a value read through a typo correction or from a
            reading that left a word out; the manager then confirms that value before it
            reports it), more is stronger (a typed answer read in full, trusted more than the
            model's speech-grade accuracy: the agent's ``typed_weight``, at most 4); 0 leaves ``b`` as it is, for an observation that only carries
            knowledge-track evidence in ``plus_observation`` (``ẑ`` for a slot the answer left
            open while it had unknown words), which then updates ``b+`` with ``plus_weight``. When
            ``b+`` takes the same-named observation (after a confirming question) it is
            tempered by the same ``w``.
        plus_weight: the weight of ``plus_observation`` in ``b+``'s update: 1 for an unknown word
            that can be a name; less for one that cannot quite ("my colleague", "everyone": a
            description or a common word may be someone the robot knows).

    Raises:
        ValueError: for a weight outside ``[0, 4]``.
    """

    action: int
    observation: int
    random: bool = False
    plus_observation: int | None = None
    weight: float = 1.0
    plus_weight: float = 1.0

    def __post_init__(self) -> None:
        for name in ("weight", "plus_weight"):
            value = getattr(self, name)
            if not 0.0 <= value <= _belief.MAX_WEIGHT:
                raise ValueError(f"an observation's {name} must be in [0, {_belief.MAX_WEIGHT:g}], found {value!r}")


@dataclass(frozen=True, slots=True)
class Evidence:
    """One piece of real evidence of a dialog, kept by value (not by index) so that it can be
    replayed on the models of a grown KB (:attr:`ManagerParams.augment_belief` ``"evidence"``).

    Attributes:
        action: the dialog-track action answered (a report with observation ``no``: the user
            said the reported request was wrong, :meth:`DialogManager.reopen`).
        observation: the dialog-track observation.
        weight: its evidence weight (0: knowledge-track evidence only).
        plus: the knowledge-track observation it carried (``ẑ``), if any.
        words: the answer's unknown words (which name a later learned entity, or not).
        plus_weight: the weight ``plus`` had in ``b+``'s update.
        kept: for a denied report, the slots whose values the person did not correct
            (:meth:`DialogManager.reopen`).
    """

    action: DialogAction
    observation: DialogObservation
    weight: float = 1.0
    plus: DialogObservation | None = None
    words: tuple[str, ...] = ()
    plus_weight: float = 1.0
    kept: tuple[str, ...] = ()


@dataclass(frozen=True, slots=True)
class Ask:
    """Ask a question: a wh-question (``kind="ask"``) or a confirming one (``kind="confirm"``)."""

    action: int
    kind: Literal["ask", "confirm"]
    slot: str
    value: str | None = None


@dataclass(frozen=True, slots=True)
class Reword:
    """Ask for the whole request in one sentence (Algorithm 1: ``H(b) > h``); ``first`` on turn 0."""

    first: bool = False


@dataclass(frozen=True, slots=True)
class Augment:
    """Add a new entity of ``kind`` to the KB (ask its name, then call :meth:`DialogManager.augment`)."""

    kind: Kind
    reason: Literal["marginal", "placed", "ef", "report", "other"] = "other"


@dataclass(frozen=True, slots=True)
class Report:
    """Report the request (the dialog ends)."""

    action: int
    request: Request


@dataclass(frozen=True, slots=True)
class Stop:
    """The turn cap was reached before a report (the dialog ends without a request)."""

    turns: int


Decision = Ask | Reword | Augment | Report | Stop


@dataclass(frozen=True, slots=True)
class TriggerState:
    """What an augmentation trigger sees at the start of an iteration.

    Attributes:
        unknown_item, unknown_recipient: marginals of the unknown item / recipient under ``b+``.
        ef_count: δ, the number of entropy fluctuations counted so far (since the last augmentation).
        tau_b, ef_threshold: the thresholds in force.
        turn: answered turns so far in this dialog.
        augmentations: entities added so far in this dialog.
        has_unknown_item, has_unknown_recipient: whether S+ has such states at all (and the
            person has not said they cannot name one of that kind, :meth:`DialogManager.dismiss`).
        reporting: ``None`` at the start of an iteration; when the policy is about to report a
            request and :attr:`ManagerParams.report_check` is on, ``b+`` of that request and of its
            two unknown-entity variants: ``(known, recipient unknown, item unknown)`` (0 for a
            variant S+ does not have). The trigger is asked once more then; a trigger that does
            not read this field gives the same answer as at the start of the iteration.
        gave_up: the person said in this dialog they cannot name someone or something
            (:meth:`DialogManager.dismiss`).
        ef_gate: :attr:`ManagerParams.ef_gate` (:func:`gated_ef_test`).
        placed: the kinds whose unknown word an answer's reading placed in the slot, with no known
            value of the slot heard since (:attr:`ManagerParams.name_placed`; empty when it is off).
    """

    unknown_item: float
    unknown_recipient: float
    ef_count: int
    tau_b: float
    ef_threshold: int
    turn: int
    augmentations: int
    has_unknown_item: bool = True
    has_unknown_recipient: bool = True
    reporting: tuple[float, float, float] | None = None
    gave_up: bool = False
    ef_gate: float = 0.0
    placed: frozenset[str] = frozenset()

    def more_likely(self) -> Kind:
        """The kind whose unknown marginal is larger (recipient on a tie, as Algorithm 1 tests it first)."""
        if not self.has_unknown_recipient:
            return "item"
        if not self.has_unknown_item:
            return "recipient"
        return "item" if self.unknown_item > self.unknown_recipient else "recipient"


#: A trigger returns the kind of entity to add, or ``None``; it must be a pure function of its state.
AugmentationTrigger = Callable[[TriggerState], Augment | None]


def marginal_test(state: TriggerState) -> Augment | None:
    """Algorithm 1 lines 5-8: unknown recipient, then unknown item, marginal above ``τ_b``."""
    if state.has_unknown_recipient and state.unknown_recipient > state.tau_b:
        return Augment("recipient", "marginal")
    if state.has_unknown_item and state.unknown_item > state.tau_b:
        return Augment("item", "marginal")
    return None


def placed_test(state: TriggerState) -> Augment | None:
    """Not in the paper: an unknown word an answer placed in a slot is asked for by name
    (:attr:`ManagerParams.name_placed`), the recipient first as in :func:`marginal_test`; never a kind
    the person said they cannot name."""
    if state.has_unknown_recipient and "recipient" in state.placed:
        return Augment("recipient", "placed")
    if state.has_unknown_item and "item" in state.placed:
        return Augment("item", "placed")
    return None


def ef_test(state: TriggerState) -> Augment | None:
    """Algorithm 1 lines 9-10: ``δ > Δ`` adds the more likely kind (none when neither kind can be added)."""
    if not (state.has_unknown_item or state.has_unknown_recipient):
        return None
    if state.ef_count > state.ef_threshold:
        return Augment(state.more_likely(), "ef")
    return None


def gated_ef_test(state: TriggerState) -> Augment | None:
    """:func:`ef_test`, when ``b+`` gives the kind it would add an unknown marginal of at least
    ``state.ef_gate`` (0, the paper: always). Not in the paper: the entropy of ``b`` also
    fluctuates in a long dialog about known names misheard, where ``b+`` sees nothing missing."""
    augment = ef_test(state)
    if augment is None or state.ef_gate <= 0.0:
        return augment
    marginal = state.unknown_item if augment.kind == "item" else state.unknown_recipient
    return augment if marginal >= state.ef_gate else None


def report_test(state: TriggerState) -> Augment | None:
    """Not in the paper: at the report, the knowledge track doubts what the dialog track is sure of.

    ``b`` knows only the KB's requests, so a goal with an entity the KB lacks can end in a confident
    report of a known request (the unknown name misheard as a known one twice). ``b+`` models that
    case: when it gives the request about to be reported less than one half (``reporting[0]``), the
    request is more likely not what the person wants, and the kind whose unknown marginal is larger
    is added — not after the person said they cannot name someone or something (the doubt is then
    about what the dialog gave up, and the robot goes on with what it knows).
    """
    if state.reporting is None or state.reporting[0] >= 0.5 or state.gave_up:
        return None
    if not (state.has_unknown_item or state.has_unknown_recipient):
        return None
    return Augment(state.more_likely(), "report")


def dual_track(state: TriggerState) -> Augment | None:
    """The paper's trigger: :func:`marginal_test`, else :func:`ef_test` (:func:`gated_ef_test` with the
    manager's ``ef_gate``); with the manager's ``report_check`` also :func:`report_test` before a
    report (both tracks' beliefs compared); with its ``name_placed`` also :func:`placed_test`."""
    return marginal_test(state) or placed_test(state) or gated_ef_test(state) or report_test(state)


def never(state: TriggerState) -> Augment | None:
    """A static KB: never augment."""
    return None


@dataclass(frozen=True, slots=True)
class TurnRecord:
    """What one :meth:`DialogManager.observe` did, for transcripts and explanations.

    Attributes:
        observations: the observations applied, in order.
        skipped: observations not applied because the model gives them zero likelihood.
        plus_updated: how many of them also updated ``b+``.
        entropy, entropy_plus: ``H(b)`` and ``H(b+)`` after the turn.
    """

    observations: tuple[Observation, ...]
    skipped: tuple[Observation, ...]
    plus_updated: int
    entropy: float
    entropy_plus: float


def report_policy(dialog: DialogModel, confidence: float = 0.8) -> AlphaVectorPolicy:
    """A policy built without solving: one alpha vector per report plus a constant "keep asking" vector.

    The report vectors are the reports' rewards; the constant one is worth what a report is
    worth at belief ``confidence`` in its request, ``r− + confidence·(r+ − r−)``, and is tagged
    with a wh-question. So ``π(b)`` reports once some request has probability above
    ``confidence``, and with :attr:`ManagerParams.lookahead` the questions are chosen by a
    one-step lookahead on these values. Instant for any domain size: a fallback when solving
    is too slow, and a deterministic policy for tests.
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), found {confidence}")
    reports = dialog.actions_of_kind("report")
    asks = dialog.actions_of_kind("ask")
    rewards = np.array(dialog.pomdp.reward_rows(reports), dtype=np.float64)
    params = dialog.params
    floor = params.reward_wrong_report + confidence * (params.reward_correct_report - params.reward_wrong_report)
    if asks.size == 0:
        return AlphaVectorPolicy(rewards, reports, dialog.pomdp.n_actions)
    keep = np.full((1, dialog.pomdp.n_states), floor)
    keep[0, dialog.terminal] = 0.0
    return AlphaVectorPolicy(np.vstack([rewards, keep]), np.append(reports, asks[:1]), dialog.pomdp.n_actions)


# --------------------------------------------------------------------------- the manager


@functools.lru_cache(maxsize=2)
def _track_maps(dialog: DialogModel, knowledge: KnowledgeModel) -> tuple[np.ndarray, np.ndarray]:
    """Dialog-track action and observation index -> knowledge-track index, by value (``-1``: none).

    Kept for the last two model pairs (which it keeps alive): a large domain has ten thousand
    actions, and experiments start a manager per dialog on the same models."""
    actions = np.array([knowledge._action_index.get(a, -1) for a in dialog.action_info], dtype=np.int64)
    observations = np.array([knowledge._observation_index.get(o, -1) for o in dialog.observation_info], dtype=np.int64)
    actions.flags.writeable = False
    observations.flags.writeable = False
    return actions, observations


class DialogManager:
    """Algorithm 1 of the paper over a dialog model, a knowledge model and a dialog policy.

    Args:
        dialog: the dialog-track model (:func:`dialog.model.build_dialog_model`).
        knowledge: the knowledge-track model built from the same requests.
        policy: an alpha-vector policy for ``dialog.pomdp``, or a summary policy bound to ``dialog``
            (:meth:`dialog.summary.SummaryPolicy.bind`, for domains of any size).
        params: thresholds and options (:class:`ManagerParams`).
        trigger: the augmentation strategy (default :func:`dual_track`).

    Both beliefs start uniform over their non-terminal states; δ = 0; the belief queue
    holds three copies of ``b``.

    Raises:
        ValueError: if the policy does not fit the dialog model.
    """

    def __init__(
        self,
        dialog: DialogModel,
        knowledge: KnowledgeModel,
        policy: Policy,
        params: ManagerParams | None = None,
        trigger: AugmentationTrigger = dual_track,
    ) -> None:
        self.params = params or ManagerParams()
        self.trigger = trigger
        self._install(dialog, knowledge, policy)
        self.belief = dialog.uniform_belief()
        self.belief_plus = knowledge.uniform_belief()
        self.ef_count = 0
        self.turn = 0
        self.augmentations: list[tuple[Kind, str]] = []
        self.done = False
        self.last_decision: Decision | None = None
        self._queue: deque[float] = deque([_belief.entropy(self.belief)] * 3, maxlen=3)
        self._iteration_open = False  # the EF test of the current iteration has run
        # (slot, value) pairs heard only as weaker evidence, and those heard plainly or confirmed
        self._weak: set[tuple[str, str]] = set()
        self._plain: set[tuple[str, str]] = set()
        # the question the user just could not answer ("i don't know"), not to be repeated as it is
        self._unanswered: int | None = None
        self._fruitless_reword = False  # the last reword told the dialog track nothing
        # (slot, value) pairs the user confirmed with a plain yes
        self._confirmed: set[tuple[str, str]] = set()
        # the dialog's real evidence (never a random draw), for rebuilding beliefs after an augmentation
        self._evidence: list[Evidence] = []
        # kinds the user could not name ("i don't know" at the name prompt)
        self._dismissed: set[str] = set()
        # kinds no longer added in this dialog (the user cannot give the name: dismiss(kind, final=True))
        self._given_up: set[str] = set()
        self._doubted: set[str] = set()
        # kinds whose unknown word an answer placed in the slot (ManagerParams.name_placed)
        self._placed: set[str] = set()

    # -- models ----------------------------------------------------------------

    def _install(self, dialog: DialogModel, knowledge: KnowledgeModel, policy: Policy) -> None:
        if policy.n_states != dialog.pomdp.n_states or policy.n_actions != dialog.pomdp.n_actions:
            raise ValueError(
                f"the policy ({policy.n_states} states, {policy.n_actions} actions) does not fit the dialog "
                f"model ({dialog.pomdp.n_states} states, {dialog.pomdp.n_actions} actions)"
            )
        self.dialog = dialog
        self.knowledge = knowledge
        self.policy = policy
        self._plus_action, self._plus_observation = _track_maps(dialog, knowledge)

    @property
    def kb_size(self) -> int:
        """``|KB|`` for the formulas: the override, else the dialog track's state count (terminal included)."""
        return self.params.kb_size if self.params.kb_size is not None else self.dialog.pomdp.n_states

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
        h = entropy_threshold(len(self.dialog.slot_values.get("item", ())))
        if self.params.entropy_cap is not None:
            h = min(h, self.params.entropy_cap * math.log(max(len(self.dialog.requests), 2)))
        return h

    # -- observables -------------------------------------------------------------

    @property
    def entropy(self) -> float:
        """``H(b)`` of the dialog belief (nats)."""
        return _belief.entropy(self.belief)

    @property
    def entropy_plus(self) -> float:
        """``H(b+)`` of the knowledge belief (nats)."""
        return _belief.entropy(self.belief_plus)

    @property
    def entropies(self) -> tuple[float, float, float]:
        """The entropies of the last three dialog beliefs, oldest first (the EF queue)."""
        h0, h1, h2 = self._queue
        return (h0, h1, h2)

    def trigger_state(self) -> TriggerState:
        """The :class:`TriggerState` the trigger sees now."""
        k = self.knowledge
        return TriggerState(
            unknown_item=k.unknown_item_marginal(self.belief_plus),
            unknown_recipient=k.unknown_recipient_marginal(self.belief_plus),
            ef_count=self.ef_count,
            tau_b=self.tau_b,
            ef_threshold=self.ef_threshold,
            turn=self.turn,
            augmentations=len(self.augmentations),
            has_unknown_item=bool(k.unknown_item_states.size) and "item" not in self._given_up,
            has_unknown_recipient=bool(k.unknown_recipient_states.size) and "recipient" not in self._given_up,
            gave_up=bool(self._given_up),
            ef_gate=self.params.ef_gate,
            placed=frozenset(self._placed),
        )

    def top_beliefs(self, n: int = 3) -> list[tuple[Request, float]]:
        """The ``n`` most likely requests under ``b`` (ties broken by state order)."""
        order = np.argsort(-self.belief, kind="stable")
        out = []
        for s in order:
            request = self.dialog.request_of(int(s))
            if request is not None:
                out.append((request, float(self.belief[s])))
            if len(out) == n:
                break
        return out

    def most_likely(self) -> Request:
        """The most likely request under ``b``."""
        return self.top_beliefs(1)[0][0]

    @property
    def confirmed(self) -> frozenset[tuple[str, str]]:
        """The ``(slot, value)`` pairs the user confirmed with a plain yes in this dialog."""
        return frozenset(self._confirmed)

    @property
    def given_up(self) -> frozenset[str]:
        """The kinds whose new entity the person cannot name: none is added in this dialog
        (:meth:`dismiss` with ``final=True``)."""
        return frozenset(self._given_up)

    @property
    def evidence(self) -> tuple[Evidence, ...]:
        """The dialog's real evidence so far, oldest first (a random observation is kept only for the
        unknown-entity observation it carried, at weight 0 for ``b``)."""
        return tuple(self._evidence)

    @property
    def unconfirmed(self) -> frozenset[tuple[str, str]]:
        """The ``(slot, value)`` pairs heard only as weaker evidence (weight below 1), never plainly
        nor confirmed; a report that names one is replaced by the question confirming it."""
        return frozenset(self._weak)

    def top_values(self) -> dict[str, str]:
        """The most likely value of each slot under the marginals of ``b`` (a slot whose top is
        tied between values is left out: a yes or no could not say which was meant)."""
        out: dict[str, str] = {}
        for slot, values in self.dialog.slot_values.items():
            marg = self.dialog.marginal(self.belief, slot)
            ranked = sorted(values, key=lambda v: -marg.get(v, 0.0))
            if not ranked:
                continue
            best = marg.get(ranked[0], 0.0)
            if best <= 0.0 or (len(ranked) > 1 and marg.get(ranked[1], 0.0) >= best - 1e-12):
                continue
            out[slot] = ranked[0]
        return out

    # -- Algorithm 1 -------------------------------------------------------------

    def decide(self) -> Decision:
        """Run Algorithm 1 up to the action choice and return the decision.

        In order: the augmentation trigger on ``b+`` and δ (returns :class:`Augment`; the
        caller then calls :meth:`augment` and ``decide`` again), the EF test on the queue
        (once per iteration), ``H(b) > h`` gives :class:`Reword`, else ``a = π(b)`` gives
        :class:`Ask` or :class:`Report`. The turn cap gives :class:`Stop`.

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
        a = self.policy.action(self.belief)
        if self.params.lookahead and isinstance(self.policy, AlphaVectorPolicy):
            a = self._lookahead(a)
        if a == self._unanswered:
            # The user could not answer this question a moment ago: ask the best other one.
            a = self._best_question(exclude={a}, default=a)
        a = self._confirm_weak(a)
        info = self.dialog.action_info[a]
        if info.kind == "report":
            assert info.request is not None
            if self.params.report_check:
                augment = self.trigger(dataclasses.replace(self.trigger_state(), reporting=self._reporting(info.request)))
                if augment is not None:
                    ask = self._doubt_question(augment)
                    return self._remember(augment if ask is None else ask)
            self.done = True
            return self._remember(Report(a, info.request))
        assert info.slot is not None
        return self._remember(Ask(a, info.kind, info.slot, info.value))  # type: ignore[arg-type]

    def _doubt_question(self, augment: Augment) -> Ask | None:
        """With ``report_doubt == "ask"``, the wh-question of the kind ``b+`` doubts at a report, the first
        time in the dialog it doubts that kind (the answer tells both tracks more); ``None``: add it."""
        if augment.reason != "report" or self.params.report_doubt != "ask" or augment.kind in self._doubted:
            return None
        self._doubted.add(augment.kind)
        a = self.dialog.ask(augment.kind)
        return None if a is None else Ask(a, "ask", augment.kind)

    def _reporting(self, request: Request) -> tuple[float, float, float]:
        """``b+`` of ``request`` and of its unknown-recipient and unknown-item variants (0 where S+ has none)."""
        k = self.knowledge

        def mass(r: Request) -> float:
            try:
                return float(self.belief_plus[k.state_index(r)])
            except KeyError:
                return 0.0

        recipient = mass(Request(request.task, request.item, UNKNOWN)) if request.recipient is not None else 0.0
        item = mass(Request(request.task, UNKNOWN, request.recipient)) if request.item is not None else 0.0
        return mass(request), recipient, item

    def _confirm_weak(self, a: int) -> int:
        """``a``, unless it reports a value heard only as weaker evidence: then the question confirming it."""
        info = self.dialog.action_info[a]
        if info.kind != "report" or info.request is None or not self._weak:
            return a
        for slot in self.dialog.slot_values:
            value = getattr(info.request, slot, None)
            if value is not None and (slot, value) in self._weak:
                try:
                    return self.dialog.confirm(slot, value)
                except KeyError:  # a model without that confirming question
                    continue
        return a

    def _questions(self) -> list[int]:
        """Each slot's wh-question and the confirmation of its most likely value (slots with a choice)."""
        d = self.dialog
        candidates = []
        for slot, values in d.slot_values.items():
            ask = d.ask(slot)
            if ask is None or len(values) < 2:
                continue
            candidates.append(ask)
            marg = d.marginal(self.belief, slot)
            best = max(values, key=lambda v: marg.get(v, 0.0))
            candidates.append(d.confirm(slot, best))
        return candidates

    def _best_question(self, exclude: set[int], default: int) -> int:
        """The question of :meth:`_questions` outside ``exclude`` with the best one-step lookahead value.

        Only questions: a report is never chosen because a question went unanswered. ``default``
        when there is no other question.
        """
        candidates = [a for a in dict.fromkeys(self._questions()) if a not in exclude]
        if not candidates:
            return default
        return self._lookahead_best(candidates, candidates[0])

    def _lookahead(self, chosen: int) -> int:
        """The best of a few candidate actions by ``R(b, a) + γ Σ_z P(z | b, a) V(b_az)``."""
        d = self.dialog
        candidates = [chosen]
        for slot, values in d.slot_values.items():
            ask = d.ask(slot)
            if ask is None:
                continue
            candidates.append(ask)
            marg = d.marginal(self.belief, slot)
            best = max(values, key=lambda v: marg.get(v, 0.0))
            candidates.append(d.confirm(slot, best))
        candidates.append(d.report(self.most_likely()))
        return self._lookahead_best(candidates, chosen)

    def _lookahead_best(self, candidates: Sequence[int], chosen: int) -> int:
        """The candidate with the largest ``R(b, a) + γ Σ_z P(z | b, a) V(b_az)``; ties go to the one
        whose answers most raise the value of reporting, then to the earlier candidate
        (``chosen`` if no candidate beats it)."""
        d = self.dialog
        pomdp = d.pomdp
        actions = list(dict.fromkeys(candidates))
        # Each candidate's successor beliefs, one column per observation it can give:
        # P(z | b, a) · b_az = O(z | a, ·) ⊙ T_a^T b, all candidates side by side.
        blocks = [pomdp.observation_block(a)[1] for a in actions]
        owner = np.repeat(np.arange(len(actions)), [block.shape[1] for block in blocks])
        joints = np.hstack([_belief.predict(pomdp, self.belief, a)[:, None] * block for a, block in zip(actions, blocks)])
        # Most (action, observation) pairs cannot happen (an item question is never answered
        # "yes"): their successor is the zero vector, worth 0, so only the columns with mass are valued.
        live = np.flatnonzero(joints.sum(axis=0) > 0.0)
        best_values = np.zeros(joints.shape[1])
        report_values = np.zeros(joints.shape[1])
        if isinstance(self.policy, AlphaVectorPolicy):
            values = self.policy.vectors @ joints[:, live]
            best_values[live] = values.max(axis=0)
            report_action = np.array([info.kind == "report" for info in d.action_info], dtype=bool)
            is_report = report_action[self.policy.actions]
            if is_report.any():
                report_values[live] = values[is_report].max(axis=0)
        else:  # a policy that values beliefs itself (the summary policy)
            best_values[live], report_values[live] = self.policy.successor_values(joints[:, live])
        future = np.bincount(owner, weights=best_values, minlength=len(actions))
        immediate = pomdp.reward_rows(actions) @ self.belief
        q = immediate + pomdp.discount * future
        # Ties (e.g. under the report policy's constant vector) go to the action whose answers
        # most raise the value of reporting.
        informative = np.bincount(owner, weights=report_values, minlength=len(actions))
        best_action, best_key = chosen, (-np.inf, -np.inf)
        for a, value, info in zip(actions, q, informative):
            key = (round(float(value), 9), float(info))
            if key > best_key:
                best_action, best_key = a, key
        return best_action

    def _remember(self, decision: Decision) -> Decision:
        self.last_decision = decision
        return decision

    def observe(
        self, observations: Sequence[Observation], *, answered: bool = True, unknown_words: Sequence[str] = ()
    ) -> TurnRecord:
        """Apply one turn's observations: update ``b`` for each, ``b+`` after confirming questions.

        An empty sequence is a turn in which nothing was observed. An observation the model
        gives zero likelihood is skipped (and listed in the record) instead of breaking the
        belief. Each update is tempered by the observation's :attr:`~Observation.weight`; a
        value heard only at a weight below 1 is remembered as :attr:`unconfirmed` until it is
        heard plainly or confirmed with a yes. Afterwards ``H(b)`` joins the EF queue and the
        turn counter advances.

        ``answered=False`` says the user could not answer the last question ("i don't know"):
        the next :meth:`decide` asks the best other question instead of the same one, if the
        policy would repeat it and there is another (never a report in its place).
        ``unknown_words`` are the answer's unknown words, kept with its evidence (:attr:`evidence`)
        so that after an augmentation an unknown-entity observation counts for the new entity
        only when the learned name was among them.

        Raises:
            ManagerError: after the dialog ended, or for an index outside the models.
        """
        if self.done:
            raise ManagerError("the dialog has ended; no more observations")
        for obs in observations:
            if not 0 <= obs.action < self.dialog.pomdp.n_actions or not 0 <= obs.observation < self.dialog.pomdp.n_observations:
                raise ManagerError(f"observation {obs} is outside the dialog model")
        before = self.entropy
        applied, skipped, plus_updated = self._apply(observations)
        # A reword whose answer told the dialog track nothing (an unknown name left its slot open)
        # is not asked again at once: the next decision goes to the policy, so Algorithm 1's
        # "H(b) > h: reword" cannot loop for ever on a request with an unknown entity.
        # ("i don't know" to a reword is no such answer: the request is asked for again.)
        self._fruitless_reword = answered and isinstance(self.last_decision, Reword) and self.entropy >= before - 1e-9
        words = tuple(unknown_words)
        for obs in applied:
            plus = None if obs.plus_observation is None else self.knowledge.observation_info[obs.plus_observation]
            if obs.random and plus is None:
                continue
            # A random observation is not evidence for b, but the unknown-entity observation it
            # carried is evidence for b+ (and, once that entity is learned, for its value).
            weight = 0.0 if obs.random else obs.weight
            self._evidence.append(
                Evidence(self.dialog.action_info[obs.action], self.dialog.observation_info[obs.observation], weight, plus, words,
                         obs.plus_weight)
            )
        self._note_placed(applied)
        self._queue.append(self.entropy)
        self.turn += 1
        self._iteration_open = False
        last = self.last_decision
        self._unanswered = last.action if not answered and isinstance(last, Ask) else None
        return TurnRecord(tuple(applied), tuple(skipped), plus_updated, self.entropy, self.entropy_plus)

    def _apply(
        self, observations: Sequence[Observation], *, dialog_track: bool = True, plus_track: bool = True
    ) -> tuple[list[Observation], list[Observation], int]:
        """Update ``b`` (and ``b+`` where Algorithm 1 says so) with each observation, in order."""
        applied: list[Observation] = []
        skipped: list[Observation] = []
        plus_updated = 0
        for obs in observations:
            kind = self.dialog.action_info[obs.action].kind
            if obs.weight > 0.0:
                if dialog_track:
                    try:
                        self.belief = _belief.update(self.dialog.pomdp, self.belief, obs.action, obs.observation, obs.weight,
                                                     floor=self.params.likelihood_floor)
                    except BeliefError:
                        skipped.append(obs)
                        continue
                    self._mix()
                    self._note_evidence(obs)
            elif obs.plus_observation is None:
                continue  # no evidence for either track
            applied.append(obs)
            if plus_track and (
                (obs.weight > 0.0 and kind == "confirm")
                or (obs.weight > 0.0 and self.params.update_plus_on_wh and kind == "ask")
                or (self.params.update_plus_on_unknown and obs.plus_observation is not None)
            ):
                a_plus = int(self._plus_action[obs.action])
                own = obs.plus_observation is not None
                z_plus = obs.plus_observation if own else int(self._plus_observation[obs.observation])
                if a_plus >= 0 and z_plus is not None and z_plus >= 0:
                    try:
                        weight = obs.plus_weight if own else obs.weight
                        self.belief_plus = _belief.update(self.knowledge.pomdp, self.belief_plus, a_plus, z_plus, weight,
                                                          floor=self.params.likelihood_floor)
                        plus_updated += 1
                    except BeliefError:
                        pass
        return applied, skipped, plus_updated

    def _note_placed(self, applied: Sequence[Observation]) -> None:
        """With ``name_placed``: the kinds whose unknown word these observations place in the slot, and
        those whose known value they hear (no longer asked for by name)."""
        if not self.params.name_placed:
            return
        for obs in applied:
            z = self.dialog.observation_info[obs.observation]
            action = self.dialog.action_info[obs.action]
            if not obs.random and obs.weight > 0.0 and z.kind == "value" and z.slot in self._placed and z.value != UNKNOWN:
                self._placed.discard(z.slot)
            elif not obs.random and obs.weight > 0.0 and z.kind == "yes" and action.kind == "confirm" and action.slot in self._placed:
                self._placed.discard(action.slot)
            if obs.random or obs.plus_observation is None or obs.plus_weight < 1.0:
                continue
            plus = self.knowledge.observation_info[obs.plus_observation]
            if plus.kind == "value" and plus.value == UNKNOWN and plus.slot in ("item", "recipient"):
                self._placed.add(plus.slot)

    def _mix(self) -> None:
        """``b := (1 − ε)·b + ε·uniform`` with ``ε = params.belief_mix`` (nothing when it is 0)."""
        eps = self.params.belief_mix
        if eps > 0.0:
            self.belief = (1.0 - eps) * self.belief + eps * self.dialog.uniform_belief()

    def _note_evidence(self, obs: Observation) -> None:
        """Keep track of the values heard only as weaker evidence (see :attr:`unconfirmed`)
        and of those confirmed with a yes (:attr:`confirmed`)."""
        action = self.dialog.action_info[obs.action]
        z = self.dialog.observation_info[obs.observation]
        if obs.random:
            # A random draw confirms nothing; with confirm_random its value must be confirmed
            # before it is reported.
            if self.params.confirm_random and z.kind == "value" and z.slot is not None and z.value is not None:
                if (z.slot, z.value) not in self._plain:
                    self._weak.add((z.slot, z.value))
            return
        if action.kind == "confirm" and z.kind == "yes" and action.slot is not None and action.value is not None:
            key = (action.slot, action.value)
            if obs.weight >= 1.0:
                self._confirmed.add(key)
        elif z.kind == "value" and z.slot is not None and z.value is not None:
            key = (z.slot, z.value)
        else:
            return
        if obs.weight < 1.0:
            if key not in self._plain:
                self._weak.add(key)
        else:
            self._plain.add(key)
            self._weak.discard(key)

    def _combined(self, kind: Kind, plus: np.ndarray, dialog: DialogModel) -> np.ndarray:
        """``P_b(other slots) · P_b+(kind | other slots)`` on the new dialog states."""
        others = ("task", "recipient") if kind == "item" else ("task", "item")

        def key(request: Request) -> tuple[str | None, ...]:
            return tuple(getattr(request, slot) for slot in others)

        prior: dict[tuple[str | None, ...], float] = {}
        for s, request in enumerate(self.dialog.requests):
            prior[key(request)] = prior.get(key(request), 0.0) + float(self.belief[s])
        group: dict[tuple[str | None, ...], float] = {}
        size: dict[tuple[str | None, ...], int] = {}
        for s, request in enumerate(dialog.requests):
            group[key(request)] = group.get(key(request), 0.0) + float(plus[s])
            size[key(request)] = size.get(key(request), 0) + 1
        out = np.zeros(dialog.pomdp.n_states)
        for s, request in enumerate(dialog.requests):
            k = key(request)
            conditional = plus[s] / group[k] if group[k] > 0.0 else 1.0 / size[k]
            out[s] = prior.get(k, 0.0) * conditional
        total = float(out.sum())
        return out / total if total > 0.0 else plus

    def augment(
        self,
        kind: Kind,
        entity: str,
        dialog: DialogModel,
        knowledge: KnowledgeModel,
        policy: Policy,
        words: Sequence[str] = (),
    ) -> None:
        """Switch to models that know the new entity ``entity`` (an ASP identifier) of ``kind``.

        ``b`` becomes the re-initialised ``b+`` mapped onto the new dialog states: each S+
        state keeps its mass on the same request, the states with the unknown ``kind`` give
        theirs to the same request with ``entity``, the states with the *other* unknown slot
        (and the terminal) lose theirs, and the result is renormalised (uniform if nothing is
        left). With ``params.augment_belief == "combined"`` that mapped ``b+`` only supplies
        the new slot's conditional distribution; the other slots keep ``b``'s. ``b+`` becomes ``(1 − ε)·b`` on the new S+ plus ``ε``·uniform (``ε =
        params.plus_reset_mix``). δ is reset to 0 and the EF queue to three copies of ``H(b)``.

        With ``params.augment_belief == "evidence"`` both beliefs are rebuilt from
        :attr:`evidence` instead (see :class:`ManagerParams`); ``words`` are the new entity's
        words: an unknown-entity observation of ``kind`` made for an answer whose unknown words
        include one of them becomes the observation of ``entity`` (without ``words``: every one does).

        Raises:
            ManagerError: after the dialog ended, or if the new dialog model lacks ``entity``.
        """
        if self.done:
            raise ManagerError("the dialog has ended")
        if entity not in dialog.slot_values.get(kind, ()):
            raise ManagerError(f"the new dialog model has no {kind} {entity!r}")
        self._placed.discard(kind)
        if self.params.augment_belief == "evidence":
            self._rebuild(kind, entity, dialog, knowledge, policy, tuple(words))
            self.augmentations.append((kind, entity))
            return
        old = self.knowledge
        mapped = np.zeros(dialog.pomdp.n_states)
        for s, request in enumerate(old.requests):
            mass = self.belief_plus[s]
            if mass == 0.0:
                continue
            item, recipient = request.item, request.recipient
            if kind == "item" and item == UNKNOWN:
                item = entity
            if kind == "recipient" and recipient == UNKNOWN:
                recipient = entity
            target = dialog._state_index.get(Request(request.task, item, recipient))
            if target is not None:
                mapped[target] += mass
        total = float(mapped.sum())
        belief = mapped / total if total > 0.0 else dialog.uniform_belief()
        if self.params.augment_belief == "combined":
            belief = self._combined(kind, belief, dialog)
        self._install(dialog, knowledge, policy)
        self.belief = belief
        embedded = np.zeros(knowledge.pomdp.n_states)
        for s, request in enumerate(dialog.requests):
            t = knowledge._state_index.get(request)
            if t is not None:
                embedded[t] = belief[s]
        eps = self.params.plus_reset_mix
        plus = (1.0 - eps) * embedded + eps * knowledge.uniform_belief()
        self.belief_plus = plus / plus.sum()
        self.ef_count = 0
        self._queue = deque([self.entropy] * 3, maxlen=3)
        self._iteration_open = False
        self._unanswered = None
        self.augmentations.append((kind, entity))

    # -- evidence, denial, dismissal ------------------------------------------------

    def _remap(self, kind: Kind, entity: str, words: tuple[str, ...]) -> list[Evidence]:
        """The evidence with ``ẑ`` of ``kind`` read as ``entity`` where the learned words were heard."""
        unknown = DialogObservation("value", kind, UNKNOWN)
        out: list[Evidence] = []
        for e in self._evidence:
            if e.plus != unknown:
                out.append(e)
            elif not words or set(words) & set(e.words):
                # The unknown word was (part of) the name just learned: that slot's value, plainly heard
                # ("a flat white" has only "flat" unknown; the name learned is "flat white").
                out.append(Evidence(DialogAction("ask", kind), DialogObservation("value", kind, entity), 1.0, None, ()))
                if e.weight > 0.0 and e.action.kind == "confirm":
                    out.append(dataclasses.replace(e, plus=None))  # keep the no of "no, it is for nate"
            elif e.weight > 0.0:
                out.append(dataclasses.replace(e, plus=None))  # another unknown word: keep only what b heard
        return out

    def _indexed(self, e: Evidence) -> Observation | None:
        """``e`` as an observation of the current models (``None`` if they lack its action or value)."""
        a = self.dialog._action_index.get(e.action)
        z = self.dialog._observation_index.get(e.observation)
        if a is None or z is None:
            return None
        plus = None
        if e.plus is not None:
            plus = self.knowledge._observation_index.get(e.plus)
            if plus is None and e.weight == 0.0:
                return None
        return Observation(a, z, plus_observation=plus, weight=e.weight, plus_weight=e.plus_weight if plus is not None else 1.0)

    def _rebuild(
        self, kind: Kind, entity: str, dialog: DialogModel, knowledge: KnowledgeModel, policy: Policy,
        words: tuple[str, ...],
    ) -> None:
        """``augment_belief == "evidence"``: both beliefs from the dialog's real evidence on the new models."""
        # The name the person just gave is an answer naming the slot's value, as a wh-answer is.
        evidence = [*self._remap(kind, entity, words),
                    Evidence(DialogAction("ask", kind), DialogObservation("value", kind, entity), 1.0, None, ())]
        self._install(dialog, knowledge, policy)
        self.belief = dialog.uniform_belief()
        # b+ too starts again from its prior (the unknown entities of S+ at their share) and hears the
        # evidence by its own rules: the other slot's unknown words still count, and nothing of b's
        # random draws does.
        self.belief_plus = knowledge.uniform_belief()
        self._weak, self._plain, self._confirmed = set(), set(), set()
        for e in evidence:
            if e.action.kind == "report" and e.observation.kind == "no" and e.action.request is not None:
                self._deny(e.action.request, e.kept)
                continue
            obs = self._indexed(e)
            if obs is None:
                continue
            self._apply([obs], plus_track=False)
            if obs.weight == 0.0 and obs.plus_observation is not None:
                # weight 0 was for b only (a random draw, or an answer that told b nothing): b+
                # heard its unknown-entity observation at plus_weight
                obs = dataclasses.replace(obs, weight=1.0)
            self._apply([obs], dialog_track=False)
        self._dismissed.discard(kind)
        for other in tuple(self._dismissed):
            self._drop_unknown(other)
        self._evidence = evidence
        self.ef_count = 0
        self._queue = deque([self.entropy] * 3, maxlen=3)
        self._iteration_open = False
        self._unanswered = None

    def _deny(self, request: Request, kept: Sequence[str] = ()) -> None:
        """``b`` after "no, that is not right" to the report of ``request``: that state's likelihood is
        ``1 − q`` against ``q`` for every other state (``q`` the yes/no accuracy), and the
        request's values not confirmed with a yes become unconfirmed (confirmed before a report),
        but for the slots ``kept`` (the person corrected only the others)."""
        s = self.dialog._state_index.get(request)
        if s is not None:
            q = self.dialog.params.yes_no_accuracy
            likelihood = np.full(self.dialog.pomdp.n_states, q)
            likelihood[s] = 1.0 - q
            belief = self.belief * likelihood
            if kept:
                belief = self._corrected(request, tuple(kept), q)
            total = float(belief.sum())
            if total > 0.0:
                self.belief = belief / total
        for slot in self.dialog.slot_values:
            value = getattr(request, slot, None)
            if value is not None and (slot, value) not in self._confirmed and slot not in kept:
                self._plain.discard((slot, value))
                self._weak.add((slot, value))

    def _corrected(self, request: Request, kept: tuple[str, ...], q: float) -> np.ndarray:
        """``b`` (unnormalised) after a no that corrects only the slots of ``request`` outside ``kept``:
        what ``b`` heard of the kept slots stands (their joint marginal is kept), what it heard of the
        corrected ones is taken back (uniform given the kept values), and a request with the
        corrected slots' reported values is denied (``1 − q`` against ``q``)."""
        requests = self.dialog.requests
        denied = [slot for slot in self.dialog.slot_values if slot not in kept]

        def key(r: Request) -> tuple[str | None, ...]:
            return tuple(getattr(r, slot, None) for slot in kept)

        mass: dict[tuple[str | None, ...], float] = {}
        count: dict[tuple[str | None, ...], int] = {}
        for t, other in enumerate(requests):
            mass[key(other)] = mass.get(key(other), 0.0) + float(self.belief[t])
            count[key(other)] = count.get(key(other), 0) + 1
        belief = np.zeros(self.dialog.pomdp.n_states)
        for t, other in enumerate(requests):
            same = all(getattr(other, slot, None) == getattr(request, slot, None) for slot in denied)
            belief[t] = mass[key(other)] / count[key(other)] * ((1.0 - q) if same else q)
        return belief

    def reopen(self, request: Request, *, kept: Sequence[str] = ()) -> None:
        """Go on after the user said the reported ``request`` is wrong ("no" to "Is that right?").

        The dialog is open again: ``b`` denies the reported request (:meth:`_deny`: that state is
        weighted ``1 − q`` against ``q``, and its values not confirmed with a yes must be confirmed
        before another report names them); the denial is kept in :attr:`evidence`; the turn
        counts as answered. ``kept``: the slots the person's correction leaves as reported ("no wait,
        a coke" corrects only the item): their values stand as heard, not to be confirmed again.

        Raises:
            ManagerError: if the dialog has not ended with a report.
        """
        if not self.done or not isinstance(self.last_decision, Report):
            raise ManagerError("only a dialog that ended with a report can be reopened")
        self.done = False
        self._deny(request, tuple(kept))
        self._evidence.append(Evidence(DialogAction("report", request=request), DialogObservation("no"), kept=tuple(kept)))
        self._queue.append(self.entropy)
        self.turn += 1
        self._iteration_open = False
        self._unanswered = None

    def _drop_unknown(self, kind: str) -> None:
        states = self.knowledge.unknown_item_states if kind == "item" else self.knowledge.unknown_recipient_states
        plus = self.belief_plus.copy()
        plus[states] = 0.0
        total = plus.sum()
        eps = self.params.plus_reset_mix
        uniform = self.knowledge.uniform_belief()
        plus = (1 - eps) * (plus / total if total > 0 else uniform) + eps * uniform
        self.belief_plus = plus / plus.sum()

    def dismiss(self, kind: str, *, final: bool = False) -> None:
        """The user cannot name the new ``kind`` ("i don't know" at the name prompt): the unknown
        ``kind`` mass of ``b+`` is dropped (then mixed with ``ε``·uniform, ``ε = plus_reset_mix``),
        also after a later augmentation of the other kind, and δ is reset to 0.

        ``final=True``: the person cannot give that name at all, so no entity of ``kind`` is added
        in this dialog (the trigger sees no unknown ``kind``, :meth:`trigger_state`); the dialog
        goes on with the known values and ends with one of them, or with the turn cap or a bye
        (until :meth:`resume`).
        """
        if final:
            self._given_up.add(kind)
        self._dismissed.add(kind)
        self._placed.discard(kind)
        self._drop_unknown(kind)
        self.ef_count = 0

    def resume(self, kind: str) -> None:
        """The person names a new ``kind`` after all (a word that can be a name, after "i don't know
        his name"): an entity of ``kind`` may be added again in this dialog (undoes ``final``)."""
        self._given_up.discard(kind)
