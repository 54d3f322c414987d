"""Fuzzing the manager: dialogs with a user who answers random observations.

A fuzz user knows what it wants (a request drawn at random) but answers anything: now a
value drawn from the model at its request (as :class:`~dialog.experiments.simulate.ObservationUser`
does), now any observation of the dialog track at any weight (one the model calls impossible
included), "i don't know", unknown-entity evidence for the knowledge track only, and at a name
prompt either a name it cannot give or a known value. :func:`fuzz_dialog` runs one such dialog
with a :class:`~dialog.manager.DialogManager` as the chat agent drives it and says how it
ended: every dialog must end, with a report or the turn cap's stop, by the cap.

>>> from dialog.manager import ManagerParams, report_policy
>>> from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
>>> requests = synthetic_requests(2, 2)
>>> d, k = build_dialog_model(requests), build_knowledge_model(requests)
>>> outcome = fuzz_dialog(d, k, report_policy(d), ManagerParams(max_turns=10), np.random.default_rng(0))
>>> outcome.ended and outcome.turns <= 10
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from dialog.experiments.simulate import draw_observation
from dialog.manager import Ask, Augment, DialogManager, ManagerParams, Observation, Report, Reword, Stop
from dialog.model import UNKNOWN, DialogModel, DialogObservation, KnowledgeModel

__all__ = ["FuzzOutcome", "fuzz_dialog"]

#: Evidence weights a fuzz answer takes: weaker evidence, the model's, a typed answer's.
WEIGHTS = (0.5, 1.0, 2.0)


@dataclass(frozen=True, slots=True)
class FuzzOutcome:
    """How one fuzz dialog ended.

    Attributes:
        ended: the manager ended the dialog (a report or the cap's stop) before the fuzz's own limit.
        reported: it ended with a report (else with the stop, or not at all).
        correct: the report named the user's request.
        turns: answered turns (the manager's turn counter).
        decisions: decisions the manager made (name prompts do not count as turns).
        given_up: kinds whose name the user could not give.
    """

    ended: bool
    reported: bool
    correct: bool
    turns: int
    decisions: int
    given_up: tuple[str, ...]


def _slots(decision: Ask | Reword, dialog: DialogModel) -> list[tuple[int, str]]:
    if isinstance(decision, Reword):
        return [(a, slot) for slot in dialog.slot_values if (a := dialog.ask(slot)) is not None]
    return [(decision.action, decision.slot)]


def _answer(
    decision: Ask | Reword, dialog: DialogModel, knowledge: KnowledgeModel, state: int, rng: np.random.Generator
) -> list[Observation] | None:
    """The observations of one random answer; ``None`` for "i don't know"."""
    if rng.random() < 0.15:
        return None
    out = []
    for action, slot in _slots(decision, dialog):
        roll = rng.random()
        weight = float(WEIGHTS[int(rng.integers(len(WEIGHTS)))])
        if roll < 0.4:  # the user's own request, through the model's noise
            out.append(Observation(action, draw_observation(dialog.pomdp, action, state, rng), weight=weight))
        elif roll < 0.5 and slot in ("item", "recipient"):  # a word the robot does not know: b+ only
            plus = knowledge._observation_index.get(DialogObservation("value", slot, UNKNOWN))
            if plus is not None and dialog.ask(slot) is not None:
                out.append(Observation(dialog.ask(slot), dialog.none, plus_observation=plus, weight=0.0))  # type: ignore[arg-type]
        else:  # anything at all, even what the model calls impossible
            z = int(rng.integers(dialog.pomdp.n_observations))
            out.append(Observation(action, z, random=bool(rng.random() < 0.3), weight=weight))
    return out


def fuzz_dialog(
    dialog: DialogModel, knowledge: KnowledgeModel, policy: Any, params: ManagerParams, rng: np.random.Generator,
    *, limit: int | None = None,
) -> FuzzOutcome:
    """One dialog of a fresh manager with a fuzz user whose request is drawn with ``rng``.

    A name prompt (:class:`~dialog.manager.Augment`) is answered as a person who cannot give the
    name (:meth:`~dialog.manager.DialogManager.dismiss` with ``final=True``, no turn, as the chat
    agent does after the second "i don't know") or with a known value of that kind (dismissed,
    then observed as the answer to the slot's question); no entity is ever added.

    Args:
        dialog, knowledge, policy: the models and the dialog policy.
        params: the manager's parameters; ``max_turns`` should be set.
        rng: every draw.
        limit: the most decisions the fuzz makes before it calls the dialog unended
            (default ``3 · max_turns + 10``, or 100 without a cap).
    """
    manager = DialogManager(dialog, knowledge, policy, params)
    state = int(rng.integers(len(dialog.requests)))
    cap = limit if limit is not None else (3 * params.max_turns + 10 if params.max_turns is not None else 100)
    decisions = 0
    given_up: list[str] = []
    decision: Any = None
    while not manager.done and decisions < cap:
        decision = manager.decide()
        decisions += 1
        if isinstance(decision, (Report, Stop)):
            break
        if isinstance(decision, Augment):
            kind = decision.kind
            if rng.random() < 0.5:
                manager.dismiss(kind, final=True)
                given_up.append(kind)
                continue
            manager.dismiss(kind)
            ask = dialog.ask(kind)
            values = [v for v in dialog.slot_values.get(kind, ()) if v != UNKNOWN]
            if ask is not None and values:
                value = values[int(rng.integers(len(values)))]
                manager.observe([Observation(ask, dialog.value_observation(kind, value))])
            else:
                manager.observe([])
            continue
        observations = _answer(decision, dialog, knowledge, state, rng)
        if observations is None:
            manager.observe([], answered=False)
        else:
            manager.observe(observations)
    reported = isinstance(decision, Report)
    return FuzzOutcome(
        ended=manager.done,
        reported=reported,
        correct=reported and decision.request == dialog.requests[state],
        turns=manager.turn,
        decisions=decisions,
        given_up=tuple(given_up),
    )
