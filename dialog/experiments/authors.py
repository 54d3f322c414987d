"""The authors' experiment code's dialog cycle: the simulation behind the paper's section IV.

The paper's simulation is not its authors' repository's default branch but an unmerged pull request
of it (``bu-air-lab/KB_augment_dialog``, pull request 4, folder ``agent/``: ``domain_experiment.py``,
``simulator_noparser.py``, ``pomdp_generator.py``). The profile ``paper``
(:mod:`dialog.experiments.profiles`) follows that code where it is the method, with our solver's
policies in place of their SARSOP files; this module holds what our Algorithm 1
(:meth:`dialog.manager.DialogManager.decide`) does otherwise:

* ``τ_b`` (:func:`authors_tau_b`): their code calls ``sigmoid(x) = 1/(1+e^-x) + 1/-x`` with
  ``x = -n``, which is ``1/(1+e^n) + 1/n`` = 1 − the printed formula: 0.268 / 0.207 / 0.169 at
  ``|KB|`` 17 / 26 / 37 (printed: 0.732 / 0.793 / 0.831);
* ``h`` (:func:`authors_entropy_threshold`): quadratic in ``x = |I|·|R|``,
  ``−0.00104921 x² + 0.0916123 x + 1.21017`` nats (2.41 / 2.84 / 3.15), of the current KB;
* the EF count (:class:`SignFluctuations`): the sign changes of the entropy's steps, a step of 0
  counting as a rise and the step before the first as a rise, so a first drop counts; counted at the
  start of every cycle, before anything else;
* the cycle (:func:`run_authors_trial`): while ``H(b) > h`` the whole request is asked for (one
  wh-question's cost, no trigger); otherwise ``a = π(b)``; a report ends the dialog; for a question,
  if nothing was added yet, the trigger is asked, and if it fires the unknown item *and* the unknown
  recipient enter the KB at once (no naming turn; ``b`` becomes ``b+`` on the grown model, the both-
  unknown state included) and the question chosen is still asked, on the grown model. One
  augmentation per dialog.

A trial's record is the one :func:`dialog.experiments.runner.run_trial` writes: ``decisions`` has
both kinds at the turn of the augmentation, ``added`` both entities (the goal's name of a kind it
lacks, else a name of the unknown pools: their code adds "the unknown item" whether or not the goal
needs one), so the kind-blind metric (:func:`dialog.experiments.metrics.kind_blind_counts`) is theirs.
"""

from __future__ import annotations

import dataclasses
import math
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from dialog.experiments.metrics import TrialRecord, trial_record, turn_cap_penalty
from dialog.experiments.simulate import UNKNOWN_ITEMS, UNKNOWN_RECIPIENTS, Domain, Goal
from dialog.manager import Ask, DialogManager, ManagerParams, Reword, TriggerState, ef_threshold, never
from dialog.model import UNKNOWN, DialogModel, KnowledgeModel
from kb.request import Request

if TYPE_CHECKING:
    from dialog.experiments.agents import AgentSpec
    from dialog.experiments.runner import ExperimentConfig, ModelCache

__all__ = ["SignFluctuations", "authors_entropy_threshold", "authors_tau_b", "grown_belief", "run_authors_trial"]


def authors_tau_b(kb_size: int) -> float:
    """The marginal threshold of the authors' experiment code: ``1/(1+e^n) + 1/n``, ``n = ⌊√|KB|⌋``.

    It is 1 − the paper's printed ``1/(1+e^-n) − 1/n`` (:func:`dialog.manager.tau_b`).

    >>> round(authors_tau_b(17), 4), round(authors_tau_b(26), 4), round(authors_tau_b(37), 4)
    (0.268, 0.2067, 0.1691)

    Raises:
        ValueError: for ``|KB| < 1``.
    """
    if kb_size < 1:
        raise ValueError(f"|KB| must be at least 1, found {kb_size}")
    n = math.isqrt(kb_size)
    return 1.0 / (1.0 + math.exp(n)) + 1.0 / n


def authors_entropy_threshold(n_items: int, n_recipients: int) -> float:
    """The entropy threshold ``h`` of the authors' experiment code (nats): ``−0.00104921 x² + 0.0916123 x
    + 1.21017`` with ``x = |I|·|R|`` of the current KB.

    >>> [round(authors_entropy_threshold(n, n), 3) for n in (4, 5, 6)]
    [2.407, 2.845, 3.148]
    """
    x = n_items * n_recipients
    return -0.00104921 * x * x + 0.0916123 * x + 1.21017


class SignFluctuations:
    """The EF count of the authors' experiment code: sign changes of the entropy's steps.

    :meth:`step` takes ``H(b)`` at the start of each cycle. The sign of a step ``H_k − H_(k−1)`` is
    ``+1`` for a rise or no change (``|step| ≤ atol``), ``−1`` for a drop; the (missing) step before the
    first counts as ``+1``, so the first drop is a fluctuation. :attr:`count` is the number of steps
    whose sign differs from the step before.

    >>> ef = SignFluctuations()
    >>> [ef.step(h) for h in (2.8, 2.0, 2.0, 1.5, 1.6, 1.6)], ef.count
    ([False, True, True, True, True, False], 4)
    """

    def __init__(self, atol: float = 1e-12) -> None:
        self.count = 0
        self.atol = atol
        self._last: float | None = None
        self._sign = 1

    def step(self, entropy: float) -> bool:
        """Take the next entropy; return whether its step changed sign (and so counted)."""
        changed = False
        if self._last is not None:
            sign = -1 if entropy - self._last < -self.atol else 1
            changed = sign != self._sign
            self.count += int(changed)
            self._sign = sign
        self._last = entropy
        return changed


def grown_belief(belief_plus: np.ndarray, knowledge: KnowledgeModel, dialog: DialogModel, item: str, recipient: str) -> np.ndarray:
    """``b+`` as the dialog belief of the grown KB: the unknown item read as ``item``, the unknown
    recipient as ``recipient`` (the both-unknown state as both), each state's mass kept.

    Raises:
        ValueError: if ``dialog`` lacks a state ``b+`` gives mass to, or no mass is left.
    """
    out = np.zeros(dialog.pomdp.n_states)
    for s, request in enumerate(knowledge.requests):
        mass = float(belief_plus[s])
        if mass == 0.0:
            continue
        grown = Request(request.task, item if request.item == UNKNOWN else request.item,
                        recipient if request.recipient == UNKNOWN else request.recipient)
        try:
            out[dialog.state_index(grown)] += mass
        except KeyError:
            raise ValueError(f"the grown dialog model has no state for {grown}") from None
    total = float(out.sum())
    if total <= 0.0:
        raise ValueError("b+ has no mass on a request")
    return out / total


def _new_name(goal: Goal, domain: Domain, kind: str) -> str:
    """The entity added for ``kind``: the goal's, if the KB lacks it, else the first name of the unknown pool."""
    value = goal.value(kind)
    if value is not None and not domain.knows(kind, value):
        return value
    pool = UNKNOWN_ITEMS if kind == "item" else UNKNOWN_RECIPIENTS
    return next(name for name in pool if not domain.knows(kind, name))


def run_authors_trial(
    config: ExperimentConfig,
    spec: AgentSpec,
    n_items: int,
    n_recipients: int,
    trial: int,
    cache: ModelCache,
    goal: Goal,
    user: Any,
    params: ManagerParams,
    transcript: list[str] | None = None,
) -> TrialRecord:
    """Play one trial in the authors' experiment code's cycle (see the module docstring).

    ``goal`` and ``user`` (an :class:`~dialog.experiments.simulate.ObservationUser` or
    :class:`~dialog.experiments.simulate.PerDialogUser`) are the runner's, so every agent meets the
    same seeded goals; ``params`` the manager's (the profile's, or the agent's own): a fixed ``tau_b``,
    ``ef_threshold`` or ``entropy_threshold`` there replaces the formula. The trigger is the agent's (:mod:`dialog.experiments.agents`): it sees ``b+``'s
    unknown marginals, the EF count, :func:`authors_tau_b` and ``Δ = ⌊√|KB|⌋`` of the start KB.
    """
    began = time.perf_counter()
    domain = Domain.of_size(n_items, n_recipients)
    dialog, knowledge, policy = cache.models(domain, "flat")
    profile_params = params
    manager = DialogManager(dialog, knowledge, policy, dataclasses.replace(profile_params, max_turns=None), never)
    trigger = spec.trigger_factory()
    kb_size = domain.kb_size
    tau = profile_params.tau_b if profile_params.tau_b is not None else authors_tau_b(kb_size)
    delta = profile_params.ef_threshold if profile_params.ef_threshold is not None else ef_threshold(kb_size)
    p = dialog.params
    log = transcript.append if transcript is not None else (lambda line: None)
    lacks = " nor ".join(f"the {kind} {goal.value(kind)}" for kind in goal.unknown_kinds)
    log(f"goal {goal.request}" + (f" (the robot does not know {lacks})" if lacks else " (all known)"))
    ef = SignFluctuations()
    turns, cost, reward, confirms, plus_peak = 0, 0.0, 0.0, 0, 0.0
    decisions: list[tuple[int, str]] = []
    added: list[tuple[str, str]] = []
    report: str | None = None
    correct = stopped = False
    while True:
        capped = turn_cap_penalty(turns, config.turn_cap, p.reward_wrong_report, log)
        if capped is not None:
            stopped, reward = True, reward + capped
            break
        ef.step(manager.entropy)
        n_i, n_r = len(domain.items), len(domain.recipients)
        h = profile_params.entropy_threshold if profile_params.entropy_threshold is not None else authors_entropy_threshold(n_i, n_r)
        decision: Ask | Reword
        if manager.entropy > h:
            decision = Reword(first=turns == 0)
            log("robot: reword (say the whole request)")
        else:
            a = manager.policy.action(manager.belief)
            info = manager.dialog.action_info[a]
            if info.kind == "report":
                assert info.request is not None
                report = str(info.request)
                correct = info.request == goal.request
                reward += p.reward_correct_report if correct else p.reward_wrong_report
                log(f"robot: {manager.dialog.pomdp.actions[a]} -> {'correct' if correct else 'WRONG'}")
                break
            assert info.slot is not None
            decision = Ask(a, info.kind, info.slot, info.value)  # type: ignore[arg-type]
            log(f"robot: {manager.dialog.pomdp.actions[a]}")
            if not added:
                k = manager.knowledge
                state = TriggerState(k.unknown_item_marginal(manager.belief_plus), k.unknown_recipient_marginal(manager.belief_plus),
                                     ef.count, tau, delta, turns, 0)
                augment = trigger(state)
                if augment is not None:
                    item, recipient = _new_name(goal, domain, "item"), _new_name(goal, domain, "recipient")
                    grown = domain.with_entity("item", item).with_entity("recipient", recipient)
                    g_dialog, g_knowledge, g_policy = cache.models(grown, "flat")
                    belief = grown_belief(manager.belief_plus, manager.knowledge, g_dialog, item, recipient)
                    manager = DialogManager(g_dialog, g_knowledge, g_policy, dataclasses.replace(profile_params, max_turns=None), never)
                    manager.belief = belief
                    domain = grown
                    decisions += [(turns, "item"), (turns, "recipient")]
                    added += [("item", item), ("recipient", recipient)]
                    log(f"  trigger ({augment.reason}): added item {item} and recipient {recipient} "
                        f"({len(domain.items)} items x {len(domain.recipients)} recipients)")
                    if hasattr(user, "augmented"):
                        user.augmented()
                    decision = Ask(g_dialog.action_index(info), info.kind, info.slot, info.value)  # type: ignore[arg-type]
        confirming = isinstance(decision, Ask) and decision.kind == "confirm"
        confirms += int(confirming)
        question_cost = abs(p.reward_confirm) if confirming else abs(p.reward_wh)
        cost += question_cost
        reward -= question_cost
        turns += 1
        manager.last_decision = decision
        observations = user.answer(decision, manager.dialog, manager.knowledge, domain)
        log("user: " + ", ".join(manager.dialog.pomdp.observations[o.observation] + (" (heard unknown)" if o.plus_observation is not None else "")
                                 for o in observations))
        manager.observe(observations)
        if not added:
            k = manager.knowledge
            plus_peak = max(plus_peak, k.unknown_item_marginal(manager.belief_plus), k.unknown_recipient_marginal(manager.belief_plus))
    log(f"turns {turns}, QA cost {cost:g}, reward {reward:g}")
    return trial_record(spec, config, trial, goal, (n_items, n_recipients), decisions, added, report, correct, stopped,
                        turns=turns, cost=cost, reward=reward, began=began, confirms=confirms, plus_peak=plus_peak)
