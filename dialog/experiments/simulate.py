"""Simulated users for the paper's experiments (section IV), at two levels.

A simulated user wants one request ``<task, item, recipient>`` (a :class:`Goal`);
its item or its recipient may be unknown to the robot. It answers the robot's
decisions (:mod:`dialog.manager`):

* :class:`ObservationUser` answers with *observations*, as the paper's simulation
  did: each answer is drawn from the knowledge-track observation model
  ``O+(z | a, s+)`` at the user's true state ``s+`` (the goal as the robot's
  current KB sees it, with :data:`~dialog.model.UNKNOWN` for an entity the KB
  lacks). An unknown-entity observation ``ẑ`` has no counterpart in the dialog
  track, so ``b`` gets a random value of the asked slot (the paper's "random
  observation") while ``b+`` may get ``ẑ`` itself.
* :class:`LanguageUser` answers in *words*: varied phrasings from templates,
  yes/no variants, corrections ("no, it is for bob"), unknown names, and
  occasional noise (a dropped word, two swapped words). Its lines go through
  the real parser and :func:`dialog.observe.interpret`, so the whole pipeline runs.

Both answer a request for a new entity's name (:class:`~dialog.manager.Augment`)
with the goal's value of that kind, as a person would: the unknown name when the
robot was right to ask, the known name when it was not.

Domains (:class:`Domain`) are "every item with every recipient" for one task,
named from fixed pools (:data:`KNOWN_ITEMS`, :data:`KNOWN_RECIPIENTS`); the
entities the robot does not know come from :data:`UNKNOWN_ITEMS` /
:data:`UNKNOWN_RECIPIENTS`. ``|KB| = n_items · n_recipients + 1`` (terminal):
17, 26, 37 for 4x4, 5x5, 6x6.

All randomness comes from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from dialog.manager import Ask, Augment, Decision, Observation, Reword
from dialog.model import UNKNOWN, DialogModel, DialogObservation, KnowledgeModel
from dialog.pomdp.problem import BeliefModel
from kb.request import Request

__all__ = [
    "GOAL_MIXES",
    "Domain",
    "Goal",
    "GoalMix",
    "KNOWN_ITEMS",
    "KNOWN_RECIPIENTS",
    "LanguageUser",
    "NoiseModel",
    "ObservationUser",
    "PerDialogUser",
    "UNKNOWN_ITEMS",
    "UNKNOWN_RECIPIENTS",
    "draw_observation",
    "goal_mix",
    "sample_goal",
]

Kind = Literal["item", "recipient"]

#: Item names the robot may know, in the order domains take them.
KNOWN_ITEMS: tuple[str, ...] = ("coffee", "coke", "hamburger", "sandwich", "apple", "tea", "water", "cookie", "muffin")
#: People the robot may know, in the order domains take them.
KNOWN_RECIPIENTS: tuple[str, ...] = ("alice", "bob", "carol", "dave", "ellen", "frank", "grace", "heidi", "ivan")
#: Items the robot never knows at the start (the goal's unknown item is one of them).
UNKNOWN_ITEMS: tuple[str, ...] = ("pop", "juice", "donut")
#: People the robot never knows at the start.
UNKNOWN_RECIPIENTS: tuple[str, ...] = ("nate", "dennis", "mallory")


@dataclass(frozen=True, slots=True)
class Domain:
    """What the robot knows: one task, every known item with every known recipient.

    Attributes:
        items, recipients: the known entities (ASP identifiers = the words for them).
        task: the one task (``delivery``).
    """

    items: tuple[str, ...]
    recipients: tuple[str, ...]
    task: str = "delivery"

    @classmethod
    def of_size(cls, n_items: int, n_recipients: int) -> Domain:
        """The first ``n_items`` of :data:`KNOWN_ITEMS` and ``n_recipients`` of :data:`KNOWN_RECIPIENTS`;
        past the pools (an office building's 20 x 50, 50 x 200) the names go on as ``item10``, ``item11``,
        ... and ``person10``, ... (none is an unknown entity's name).

        >>> Domain.of_size(10, 2).items[-2:]
        ('muffin', 'item10')

        Raises:
            ValueError: for a size below 1.
        """
        if n_items < 1 or n_recipients < 1:
            raise ValueError(f"domain sizes must be at least 1 item and 1 recipient, found {n_items} x {n_recipients}")
        items = KNOWN_ITEMS[:n_items] + tuple(f"item{k}" for k in range(len(KNOWN_ITEMS) + 1, n_items + 1))
        people = KNOWN_RECIPIENTS[:n_recipients] + tuple(f"person{k}" for k in range(len(KNOWN_RECIPIENTS) + 1, n_recipients + 1))
        return cls(items, people)

    @property
    def kb_size(self) -> int:
        """``|KB|``: the dialog track's states, terminal included."""
        return len(self.items) * len(self.recipients) + 1

    def requests(self) -> tuple[Request, ...]:
        """Every valid request of the domain."""
        return tuple(Request(self.task, i, r) for i in self.items for r in self.recipients)

    def knows(self, kind: str, name: str) -> bool:
        """Whether ``name`` is a known entity of ``kind``."""
        return name in (self.items if kind == "item" else self.recipients)

    def with_entity(self, kind: str, name: str) -> Domain:
        """The domain after adding the entity ``name`` of ``kind`` (kept sorted)."""
        if kind == "item":
            return Domain(tuple(sorted({*self.items, name})), self.recipients, self.task)
        return Domain(self.items, tuple(sorted({*self.recipients, name})), self.task)


@dataclass(frozen=True, slots=True)
class Goal:
    """The request a simulated user wants; ``unknown_kind`` names the slot the robot's start KB lacks
    (``"both"``: the item and the recipient)."""

    request: Request
    unknown_kind: Kind | Literal["both"] | None = None

    @property
    def needs_augmentation(self) -> bool:
        """True if the robot's start KB lacks one of the goal's entities."""
        return self.unknown_kind is not None

    @property
    def unknown_kinds(self) -> tuple[Kind, ...]:
        """The kinds the robot's start KB lacks: none, one, or ``("item", "recipient")``."""
        if self.unknown_kind is None:
            return ()
        return ("item", "recipient") if self.unknown_kind == "both" else (self.unknown_kind,)

    @property
    def unknown_name(self) -> str | None:
        """The name of the entity the robot must learn, if any (``item+recipient`` when both are unknown)."""
        if self.unknown_kind is None:
            return None
        return "+".join(getattr(self.request, kind) for kind in self.unknown_kinds)

    def value(self, kind: str) -> str | None:
        """The goal's value of slot ``kind``."""
        return getattr(self.request, kind)

    def seen_by(self, domain: Domain) -> Request:
        """The goal as ``domain`` sees it: entities it lacks become :data:`UNKNOWN`."""
        r = self.request
        item = r.item if r.item is None or domain.knows("item", r.item) else UNKNOWN
        recipient = r.recipient if r.recipient is None or domain.knows("recipient", r.recipient) else UNKNOWN
        return Request(r.task, item, recipient)


@dataclass(frozen=True, slots=True)
class GoalMix:
    """Which goals a simulated user has: the shares of goals lacking an item, a recipient, or both.

    ``unknown`` is the share of goals with some entity the robot lacks; of those, ``both`` lack the
    item and the recipient, and of the rest ``item`` lack the item (else the recipient).
    """

    unknown: float = 0.5
    item: float = 0.5
    both: float = 0.0

    def __post_init__(self) -> None:
        for name in ("unknown", "item", "both"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"goal mix: {name} share must be in [0, 1], found {p}")

    def shares(self) -> dict[str, float]:
        """The share of all goals per kind of goal: ``known``, ``item``, ``recipient``, ``both``."""
        single = self.unknown * (1.0 - self.both)
        return {"known": 1.0 - self.unknown, "item": single * self.item, "recipient": single * (1.0 - self.item),
                "both": self.unknown * self.both}


#: The goal mixes of the paper, by name. ``single``: half the goals lack one entity, item or
#: recipient alike, never both (our default). ``paper``: the authors' public simulator — half the
#: goals known, the other half uniform over the knowledge track's unknown states, so with ``n_i``
#: items and ``n_r`` recipients ``n_r`` of the ``n_i + n_r + 1`` lack the item, ``n_i`` the
#: recipient and one both (:func:`goal_mix`). ``human-study``: the paper's study with people, 7
#: items and 7 people of which 2 and 2 are unknown, drawn independently: 24/49 of the goals lack an
#: entity, 4/49 both.
GOAL_MIXES: tuple[str, ...] = ("single", "paper", "human-study")


def goal_mix(name: str, n_items: int, n_recipients: int) -> GoalMix:
    """The goal mix ``name`` (:data:`GOAL_MIXES`) on an ``n_items x n_recipients`` domain.

    >>> m = goal_mix("paper", 4, 4)
    >>> round(m.shares()["both"], 4), round(m.shares()["item"], 4)
    (0.0556, 0.2222)
    >>> round(goal_mix("human-study", 7, 7).shares()["both"], 4)
    0.0816

    Raises:
        ValueError: for an unknown name.
    """
    if name == "single":
        return GoalMix(0.5, 0.5, 0.0)
    if name == "paper":
        return GoalMix(0.5, n_recipients / (n_items + n_recipients), 1.0 / (n_items + n_recipients + 1))
    if name == "human-study":
        return GoalMix(24 / 49, 0.5, 4 / 24)
    raise ValueError(f"unknown goal mix {name!r} (known: {', '.join(GOAL_MIXES)})")


def sample_goal(
    domain: Domain,
    rng: np.random.Generator,
    unknown_share: float = 0.5,
    unknown_item_share: float = 0.5,
    both_share: float = 0.0,
) -> Goal:
    """Draw a goal: with probability ``unknown_share`` some entity is unknown, else both are known.

    Of the unknown goals a share ``both_share`` lacks the item and the recipient; the others lack
    their item with probability ``unknown_item_share`` (else their recipient). An unknown name is
    uniform over :data:`UNKNOWN_ITEMS` / :data:`UNKNOWN_RECIPIENTS`, a known slot uniform over the
    known values; a known goal is uniform over the domain's requests. (With ``both_share`` 0 the
    draws are those of the one-unknown sampler, so older results reproduce.)

    Raises:
        ValueError: for a share outside [0, 1].
    """
    for name, p in (("unknown_share", unknown_share), ("unknown_item_share", unknown_item_share), ("both_share", both_share)):
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"{name} must be in [0, 1], found {p}")
    unknown = bool(rng.random() < unknown_share)
    item = domain.items[int(rng.integers(len(domain.items)))]
    recipient = domain.recipients[int(rng.integers(len(domain.recipients)))]
    if not unknown:
        return Goal(Request(domain.task, item, recipient))
    if both_share > 0.0 and rng.random() < both_share:
        new_item = UNKNOWN_ITEMS[int(rng.integers(len(UNKNOWN_ITEMS)))]
        new_recipient = UNKNOWN_RECIPIENTS[int(rng.integers(len(UNKNOWN_RECIPIENTS)))]
        return Goal(Request(domain.task, new_item, new_recipient), "both")
    if rng.random() < unknown_item_share:
        new = UNKNOWN_ITEMS[int(rng.integers(len(UNKNOWN_ITEMS)))]
        return Goal(Request(domain.task, new, recipient), "item")
    new = UNKNOWN_RECIPIENTS[int(rng.integers(len(UNKNOWN_RECIPIENTS)))]
    return Goal(Request(domain.task, item, new), "recipient")


# --------------------------------------------------------------------------- observation level


def draw_observation(pomdp: BeliefModel, action: int, state: int, rng: np.random.Generator) -> int:
    """One observation index drawn from ``O(· | action, state)`` of a dense or implicit model.

    Only the observations the action can give take part (:meth:`~dialog.pomdp.POMDP.observation_row`,
    in index order); the others have probability 0, so the draw is the one a full row gives.
    """
    cols, p = pomdp.observation_row(action, state)
    return int(cols[rng.choice(p.size, p=p / p.sum())])


def _slots_of(decision: Decision, dialog: DialogModel) -> list[tuple[int, str]]:
    """The (dialog action, slot) pairs a decision's answer observes: a full request gives one per asked slot."""
    if isinstance(decision, Reword):
        out = []
        for slot in ("task", "item", "recipient"):
            a = dialog.ask(slot)
            if a is not None:
                out.append((a, slot))
        return out
    if isinstance(decision, Ask):
        return [(decision.action, decision.slot)]
    raise ValueError(f"no answer is expected to {decision!r}")


@dataclass(slots=True)
class ObservationUser:
    """A user who answers with observations drawn from the knowledge-track model (the paper's simulation).

    Args:
        goal: what the user wants.
        rng: the generator every draw uses.
    """

    goal: Goal
    rng: np.random.Generator

    def state(self, knowledge: KnowledgeModel, domain: Domain) -> int:
        """The user's true state in ``knowledge`` (the goal as ``domain`` sees it)."""
        return knowledge.state_index(self.goal.seen_by(domain))

    def draw(self, knowledge: KnowledgeModel, plus_action: int, state: int) -> int:
        """One observation index of Z+ drawn from ``O+(· | plus_action, state)``."""
        return draw_observation(knowledge.pomdp, plus_action, state, self.rng)

    def answer(self, decision: Decision, dialog: DialogModel, knowledge: KnowledgeModel, domain: Domain) -> list[Observation]:
        """The observations of the user's answer to ``decision`` (an :class:`Ask` or :class:`Reword`).

        Each observation is drawn from the knowledge model at the user's state for the
        same-named action; a value the dialog track lacks (``ẑ``) becomes a random value
        of the slot for ``b`` (``random=True``) and is kept as ``plus_observation``.
        """
        s_plus = self.state(knowledge, domain)
        out = []
        for action, slot in _slots_of(decision, dialog):
            a_plus = knowledge.action_index(dialog.action_info[action])
            z_plus = self.draw(knowledge, a_plus, s_plus)
            info = knowledge.observation_info[z_plus]
            z = dialog._observation_index.get(info)
            if z is not None:
                out.append(Observation(action, z))
                continue
            # ẑ: the dialog track cannot hear an unknown entity; it hears a random known value.
            values = [v for v in dialog.slot_values[slot] if v != UNKNOWN]
            value = values[self.random_index(len(values))]
            out.append(Observation(action, dialog.value_observation(slot, value), random=True, plus_observation=z_plus))
        return out

    def random_index(self, n: int) -> int:
        """The index of the random known value the dialog track hears for ``ẑ``, of ``n``."""
        return int(self.rng.integers(n))

    def name(self, kind: str) -> str:
        """The answer to "what is the name of the new ``kind``?": the goal's value of that slot."""
        value = self.goal.value(kind)
        return value if value is not None else ""


@dataclass(slots=True)
class PerDialogUser(ObservationUser):
    """The authors' experiment code's user: one uniform number per dialog answers every question.

    Their simulator re-seeds the random generator with the trial number before every answer to a
    question, so within a dialog every such answer is the observation at the same point ``u`` of its
    distribution's cumulative sum (observations in model order: the slot's values, the unknown one
    last, then yes, no, none), and a new ``u`` comes only when the KB grows (the seed counts the
    recipients). So about a fifth of the dialogs answer no to every confirming question (``u`` above
    0.8) and a fifth yes to every one (``u`` below 0.2). Their random value for the dialog track when
    the answer is the unknown entity is the generator's next number, so it too is one per dialog
    (``v``: the value at ``⌊v·n⌋`` of the ``n`` known ones). A sensitivity option (``--user-noise
    per-dialog``), never a default. Answers to a request to reword are drawn from ``rng`` as they come.

    Args:
        goal, rng: as :class:`ObservationUser`; ``u`` and then ``v`` are drawn from ``rng`` at the start.
    """

    u: float = field(default=-1.0, init=False)
    v: float = field(default=-1.0, init=False)
    _fixed: bool = field(default=False, init=False)

    def __post_init__(self) -> None:
        self.u, self.v = float(self.rng.random()), float(self.rng.random())

    def augmented(self) -> None:
        """The KB grew: new numbers answer the questions from now on."""
        self.u, self.v = float(self.rng.random()), float(self.rng.random())

    def random_index(self, n: int) -> int:
        """``⌊v·n⌋`` when answering a question, else a fresh draw."""
        if not self._fixed:
            return ObservationUser.random_index(self, n)
        return min(int(self.v * n), n - 1)

    def answer(self, decision: Decision, dialog: DialogModel, knowledge: KnowledgeModel, domain: Domain) -> list[Observation]:
        """As :meth:`ObservationUser.answer`; a question's answer is the observation at ``u``."""
        self._fixed = isinstance(decision, Ask)
        try:
            return ObservationUser.answer(self, decision, dialog, knowledge, domain)
        finally:
            self._fixed = False

    def draw(self, knowledge: KnowledgeModel, plus_action: int, state: int) -> int:
        """The observation at ``u`` of ``O+(· | plus_action, state)`` when answering a question, else a fresh draw."""
        if not self._fixed:
            return ObservationUser.draw(self, knowledge, plus_action, state)
        cols, p = knowledge.pomdp.observation_row(plus_action, state)
        cdf = np.cumsum(p / p.sum())
        return int(cols[min(int(np.searchsorted(cdf, self.u, side="right")), cols.size - 1)])


# --------------------------------------------------------------------------- language level


@dataclass(frozen=True, slots=True)
class NoiseModel:
    """Noise in what the simulated user types.

    Attributes:
        drop: probability that one word (of a line with two or more) is left out.
        swap: probability that two neighbouring words are swapped.
        correction: probability that a "no" to a confirming question also names the right value.
        mishear: probability that a value the user says comes out as another known value of its
            slot, and a yes as a no (or the reverse) — a speech recogniser's confusion; needs the
            user's ``domain``.
    """

    drop: float = 0.05
    swap: float = 0.05
    correction: float = 0.3
    mishear: float = 0.0

    def __post_init__(self) -> None:
        for name in ("drop", "swap", "correction", "mishear"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], found {p}")


_FULL = (
    "bring {a}{item} to {recipient}",
    "please bring {a}{item} to {recipient}",
    "deliver {a}{item} to {recipient}",
    "take {a}{item} to {recipient}",
    "get {recipient} {a}{item}",
    "bring {recipient} {a}{item}",
    "can you bring {a}{item} for {recipient}",
    "could you deliver {a}{item} to {recipient} please",
    "i want you to bring {a}{item} to {recipient}",
)
_ITEM = ("{item}", "a {item}", "the {item}", "it is a {item}", "{item} please")
_RECIPIENT = ("{recipient}", "for {recipient}", "to {recipient}", "it is for {recipient}", "{recipient} please")
_YES = ("yes", "yeah", "yep", "sure", "correct", "yes it is")
_NO = ("no", "nope", "no it is not")
_NO_CORRECT = {"item": "no it is a {item}", "recipient": "no it is for {recipient}"}
_NAME = ("{name}", "{name}", "his name is {name}", "it is called {name}", "{name} please", "the name is {name}")
_NAME_ITEM = ("{name}", "{name}", "it is called {name}", "the item is {name}", "{name} please")


@dataclass(slots=True)
class LanguageUser:
    """A user who answers in words; the robot must parse them.

    Args:
        goal: what the user wants.
        rng: the generator every draw uses.
        noise: how often words are dropped, swapped or misheard, and how often a "no" carries a correction.
        domain: the robot's start domain, the values a misheard word turns into (``None``: no mishearing).
    """

    goal: Goal
    rng: np.random.Generator
    noise: NoiseModel = field(default_factory=NoiseModel)
    domain: Domain | None = None

    def _pick(self, options: Sequence[str]) -> str:
        return options[int(self.rng.integers(len(options)))]

    def _heard(self, slot: str, value: str) -> str:
        if self.domain is None or not self.noise.mishear or self.rng.random() >= self.noise.mishear:
            return value
        others = [v for v in (self.domain.items if slot == "item" else self.domain.recipients) if v != value]
        return self._pick(others) if others else value

    def _fill(self, template: str) -> str:
        r = self.goal.request
        article = "a " if self.rng.random() < 0.5 else ""
        item = self._heard("item", r.item) if r.item else ""
        recipient = self._heard("recipient", r.recipient) if r.recipient else ""
        return template.format(a=article, item=item, recipient=recipient)

    def _noisy(self, text: str) -> str:
        words = text.split()
        if len(words) >= 2 and self.rng.random() < self.noise.drop:
            del words[int(self.rng.integers(len(words)))]
        if len(words) >= 2 and self.rng.random() < self.noise.swap:
            i = int(self.rng.integers(len(words) - 1))
            words[i], words[i + 1] = words[i + 1], words[i]
        return " ".join(words)

    def say(self, decision: Decision) -> str:
        """The user's line in answer to ``decision``.

        Full requests and wh-answers come from templates; a confirming question gets a
        yes/no variant (true to the goal), a "no" sometimes with the right value; a name
        question gets the goal's value of that kind in a short phrase (names are not garbled).
        """
        if isinstance(decision, Augment):
            name = self.goal.value(decision.kind) or ""
            templates = _NAME_ITEM if decision.kind == "item" else _NAME
            return self._pick(templates).format(name=name.capitalize() if decision.kind == "recipient" else name)
        if isinstance(decision, Reword):
            return self._noisy(self._fill(self._pick(_FULL)))
        if isinstance(decision, Ask):
            if decision.kind == "ask":
                templates = _ITEM if decision.slot == "item" else _RECIPIENT
                if decision.slot == "task":
                    return self._noisy(self._fill(self._pick(_FULL)))
                return self._noisy(self._fill(self._pick(templates)))
            truth = self.goal.value(decision.slot) == decision.value
            if self.domain is not None and self.noise.mishear and self.rng.random() < self.noise.mishear:
                truth = not truth
            if truth:
                return self._noisy(self._pick(_YES))
            if decision.slot in _NO_CORRECT and self.rng.random() < self.noise.correction:
                return self._noisy(self._fill(_NO_CORRECT[decision.slot]))
            return self._noisy(self._pick(_NO))
        raise ValueError(f"no answer is expected to {decision!r}")
