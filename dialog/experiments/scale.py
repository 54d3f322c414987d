"""Experiments at office-building scale: factored beliefs and the summary policy (issue 15).

Two things live here:

* :func:`run_factored_trial` plays one trial of the paper's simulation (observation level) with
  :class:`dialog.factored.FactoredManager` and :class:`dialog.summary.SummaryPolicy` instead of the
  flat :class:`~dialog.manager.DialogManager` and an alpha-vector policy. It draws the goal, the
  user's answers and the robot's random observations from the same seeded generators as
  :func:`dialog.experiments.runner.run_trial` and returns the same
  :class:`~dialog.experiments.metrics.TrialRecord`, so the two paths are compared trial by
  trial. The runner takes this path when the configuration's ``policy`` (``auto`` by size,
  :func:`dialog.summary.choose_policy`) says ``summary``.
* :func:`evaluate_policy` simulates a dialog policy alone on the dialog POMDP of a shape (every goal
  known, no augmentation, no rewording): the flat solver's policy and the summary policy on the
  same seeded runs, for ``benchmarks/bench_scale.py`` and the docs' comparison.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dialog.experiments.agents import AgentSpec, get_agent
from dialog.experiments.metrics import TrialRecord
from dialog.experiments.profiles import get_profile
from dialog.experiments.runner import _rng  # the runner's per-trial streams, so both paths draw alike
from dialog.experiments.simulate import Domain, Goal, _slots_of, sample_goal
from dialog.factored import FactoredBelief, FactoredManager, FactoredModel
from dialog.manager import Ask, Augment, Decision, Observation, Report, Reword, Stop
from dialog.model import UNKNOWN, ModelParams
from dialog.summary import SummaryPolicy, summary_policy
from kb.request import Request

__all__ = [
    "FactoredCache",
    "FactoredObservationUser",
    "PolicyStats",
    "evaluate_policy",
    "flat_chooser",
    "run_factored_trial",
    "summary_chooser",
]


class FactoredCache:
    """Per-process factored models and summary policies, keyed by domain (and by slot sizes on disk).

    Args:
        policy_dir: directory whose ``policies/`` keeps solved summary policies (``None``: memory only).
        params: the POMDP parameters of the run's profile.
        both_unknown: the knowledge track has the both-unknown state.
    """

    def __init__(self, policy_dir: str | os.PathLike[str] | None, params: ModelParams, both_unknown: bool = False) -> None:
        self.policy_dir = None if policy_dir is None else Path(policy_dir)
        self.params = params
        self.both_unknown = both_unknown
        self._models: dict[Domain, tuple[FactoredModel, FactoredModel, SummaryPolicy]] = {}
        self.solve_log: list[tuple[tuple[int, int], str, float]] = []

    def models(self, domain: Domain) -> tuple[FactoredModel, FactoredModel, SummaryPolicy]:
        """Dialog track, knowledge track and summary policy of ``domain``."""
        hit = self._models.get(domain)
        if hit is None:
            dialog = FactoredModel(domain.items, domain.recipients, domain.task, self.params)
            knowledge = FactoredModel(domain.items, domain.recipients, domain.task, self.params, knowledge=True,
                                      both_unknown=self.both_unknown)
            hit = (dialog, knowledge, self.policy(dialog))
            self._models[domain] = hit
        return hit

    def policy(self, dialog: FactoredModel) -> SummaryPolicy:
        """The summary policy of ``dialog``'s shape (memory, disk, else solved; logged)."""
        began = time.perf_counter()
        policy = summary_policy(dialog, self.policy_dir)
        shape = (len(dialog.known("item")), len(dialog.known("recipient")))
        if not any(entry[0] == shape for entry in self.solve_log):
            self.solve_log.append((shape, "summary", time.perf_counter() - began))
        return policy


@dataclass(slots=True)
class FactoredObservationUser:
    """:class:`dialog.experiments.simulate.ObservationUser` on factored models: the same draws from the
    same generator (a knowledge-track observation from ``O+(· | a, s+)``, a random known value for
    the dialog track when it is the unknown-entity observation), in ``O(|Z|)`` per answer."""

    goal: Goal
    rng: np.random.Generator

    def answer(self, decision: Decision, dialog: FactoredModel, knowledge: FactoredModel, domain: Domain) -> list[Observation]:
        """The observations of the user's answer to ``decision`` (an :class:`Ask` or :class:`Reword`)."""
        seen = self.goal.seen_by(domain)
        knowledge.state_index(seen)  # a KeyError for a goal the knowledge track has no state for, as the flat user
        out = []
        for action, slot in _slots_of(decision, dialog):  # type: ignore[arg-type]
            a_plus = knowledge.action_index(dialog.action(action))
            assert a_plus is not None
            p = knowledge.observation_row(a_plus, seen)
            z_plus = int(self.rng.choice(p.size, p=p / p.sum()))
            info = knowledge.observation(z_plus)
            z = dialog.observation_index(info)
            if z is not None:
                out.append(Observation(action, z))
                continue
            values = [v for v in dialog.slot_values[slot] if v != UNKNOWN]
            value = values[int(self.rng.integers(len(values)))]
            out.append(Observation(action, dialog.value_observation(slot, value), random=True, plus_observation=z_plus))
        return out

    def name(self, kind: str) -> str:
        """The answer to "what is the name of the new ``kind``?"."""
        value = self.goal.value(kind)
        return value if value is not None else ""


def _describe(decision: Any, dialog: FactoredModel) -> str:
    if isinstance(decision, (Ask, Report)):
        return dialog.action_name(decision.action)
    if isinstance(decision, Reword):
        return "reword (say the whole request)"
    if isinstance(decision, Augment):
        return f"augment-{decision.kind} (asks for the new {decision.kind}'s name, trigger: {decision.reason})"
    return "stop"


def run_factored_trial(config: Any, agent: AgentSpec | str, n_items: int, n_recipients: int, trial: int,
                       cache: FactoredCache, transcript: list[str] | None = None) -> TrialRecord:
    """Trial ``trial`` of ``agent`` on an ``n_items x n_recipients`` domain with the factored manager and
    the summary policy (``config`` an :class:`~dialog.experiments.runner.ExperimentConfig`).

    The loop of :func:`dialog.experiments.runner.run_trial` at the observation level: the same
    seeds, the same goal, the same answers to the same decisions, the same record.

    Raises:
        ValueError: at the language level (the parser's observations need the flat models).
    """
    if config.level != "observation":
        raise ValueError("the summary policy runs at the observation level only")
    spec = get_agent(agent) if isinstance(agent, str) else agent
    began = time.perf_counter()
    domain = Domain.of_size(n_items, n_recipients)
    key = (n_items, n_recipients, trial)
    mix = config.mix(n_items, n_recipients)
    goal = sample_goal(domain, _rng(config.seed, key + (0,)), mix.unknown, mix.item, mix.both)
    user = FactoredObservationUser(goal, _rng(config.seed, key + (1,)))
    dialog, knowledge, policy = cache.models(domain)
    shared = spec.params if spec.params is not None else get_profile(config.profile).manager
    manager = FactoredManager(dialog, knowledge, policy, dataclasses.replace(shared, max_turns=None), spec.trigger_factory())
    p = dialog.params
    log = transcript.append if transcript is not None else None
    if log:
        lacks = " nor ".join(f"the {kind} {goal.value(kind)}" for kind in goal.unknown_kinds)
        log(f"goal {goal.request}" + (f" (the robot does not know {lacks})" if lacks else " (all known)"))
    turns, cost, reward = 0, 0.0, 0.0
    confirms, plus_peak = 0, 0.0
    decisions: list[tuple[int, str]] = []
    added: list[tuple[str, str]] = []
    report: str | None = None
    correct = stopped = False
    while True:
        if turns >= config.turn_cap:
            stopped = True
            reward += p.reward_wrong_report
            if log:
                log(f"turn cap {config.turn_cap} reached: penalty {p.reward_wrong_report}")
            break
        decision = manager.decide()
        if isinstance(decision, Stop):
            stopped = True
            reward += p.reward_wrong_report
            break
        if isinstance(decision, Report):
            report = str(decision.request)
            correct = decision.request == goal.request
            reward += p.reward_correct_report if correct else p.reward_wrong_report
            if log:
                log(f"robot: {_describe(decision, dialog)} -> {'correct' if correct else 'WRONG'}")
            break
        confirming = isinstance(decision, Ask) and decision.kind == "confirm"
        confirms += int(confirming)
        question_cost = abs(p.reward_confirm) if confirming else abs(p.reward_wh)
        cost += question_cost
        reward -= question_cost
        turns += 1
        if log:
            log(f"robot: {_describe(decision, dialog)}")
        if isinstance(decision, Augment):
            kind = decision.kind
            decisions.append((turns - 1, kind))
            name = user.name(kind)
            if log:
                log(f"user: the {kind} is {name}")
            if name and domain.knows(kind, name):
                manager.dismiss(kind)
                a = dialog.ask(kind)
                if a is not None:
                    manager.observe([Observation(a, dialog.value_observation(kind, name))])
                if log:
                    log(f"  {name} is a known {kind}: nothing added")
            elif name and not domain.knows("item" if kind == "recipient" else "recipient", name):
                domain = domain.with_entity(kind, name)
                dialog, knowledge, policy = cache.models(domain)
                manager.augment(kind, name, dialog, knowledge, policy)  # type: ignore[arg-type]
                added.append((kind, name))
                if log:
                    log(f"  added {kind} {name} to the KB ({len(domain.items)} items x {len(domain.recipients)} recipients)")
            else:
                manager.dismiss(kind)
                manager.observe([])
                if log:
                    log("  no usable name: nothing added")
            continue
        assert isinstance(decision, (Ask, Reword))
        observations = user.answer(decision, dialog, knowledge, domain)
        if log:
            log("user: " + ", ".join(dialog.observation(o.observation).name + (" (heard unknown)" if o.plus_observation is not None else "")
                                     for o in observations))
        manager.observe(observations)
        if not added:
            plus_peak = max(plus_peak, *manager.unknown_marginals())
    if log:
        log(f"turns {turns}, QA cost {cost:g}, reward {reward:g}")
    return TrialRecord(
        agent=spec.name, level=config.level, kb_size=n_items * n_recipients + 1, n_items=n_items,
        n_recipients=n_recipients, trial=trial, batch=config.batch_of(trial), goal=str(goal.request),
        unknown_kind=goal.unknown_kind, unknown_name=goal.unknown_name, decisions=tuple(decisions), added=tuple(added),
        report=report, report_correct=correct, stopped=stopped, turns=turns, qa_cost=cost, reward=reward,
        seconds=time.perf_counter() - began, confirms=confirms, plus_peak=plus_peak,
    )


# --------------------------------------------------------------------------- the policy alone


@dataclass(frozen=True, slots=True)
class PolicyStats:
    """A policy simulated alone on a shape's dialog POMDP.

    Attributes:
        policy: ``"flat"`` or ``"summary"``.
        trials: dialogs played.
        success: share of dialogs that reported the goal.
        turns: mean questions per dialog.
        reward: mean undiscounted reward (the turn cap costs the wrong-report penalty).
        reward_ci: half-width of its 95% normal interval.
        ms_per_turn: mean wall-clock milliseconds per turn (decision + belief update).
        rewards: every dialog's reward, in trial order (for paired comparisons).
    """

    policy: str
    trials: int
    success: float
    turns: float
    reward: float
    reward_ci: float
    ms_per_turn: float
    rewards: tuple[float, ...] = ()


def evaluate_policy(model: FactoredModel, choose: Callable[[FactoredBelief], int], name: str, *, trials: int = 500,
                    seed: int = 0, max_turns: int = 30) -> PolicyStats:
    """Play ``trials`` dialogs of the policy ``choose`` (factored belief -> action of ``model``) on
    ``model``'s dialog POMDP: every goal known and uniform, answers drawn from the model, the belief
    updated exactly; trial ``t`` draws from ``SeedSequence(seed, spawn_key=(n_items, n_recipients, t, k))``,
    so two policies meet the same goals and, while they ask the same questions, the same answers.
    """
    n_i, n_r = len(model.known("item")), len(model.known("recipient"))
    p = model.params
    rewards, turns_all, wins = [], [], 0
    spent, moves = 0.0, 0
    for t in range(trials):
        goal_rng, user_rng = _rng(seed, (n_i, n_r, t, 0)), _rng(seed, (n_i, n_r, t, 1))
        goal = model.request_of(int(goal_rng.integers(model.n_requests)))
        assert goal is not None
        belief = FactoredBelief.uniform(model)
        reward, turns = 0.0, 0
        while True:
            if turns >= max_turns:
                reward += p.reward_wrong_report
                break
            began = time.perf_counter()
            a = choose(belief)
            info = model.action(a)
            if info.kind == "report":
                spent += time.perf_counter() - began
                moves += 1
                ok = info.request == goal
                wins += int(ok)
                reward += p.reward_correct_report if ok else p.reward_wrong_report
                break
            reward += p.reward_wh if info.kind == "ask" else p.reward_confirm
            row = model.observation_row(a, goal)
            z = int(user_rng.choice(row.size, p=row / row.sum()))
            belief = belief.update(model, a, z)
            spent += time.perf_counter() - began
            moves += 1
            turns += 1
        rewards.append(reward)
        turns_all.append(turns)
    r = np.array(rewards)
    ci = 1.96 * float(r.std(ddof=1)) / math.sqrt(len(r)) if len(r) > 1 else float("nan")
    return PolicyStats(name, trials, wins / trials, float(np.mean(turns_all)), float(r.mean()), ci,
                       1000.0 * spent / max(moves, 1), tuple(rewards))


def summary_chooser(model: FactoredModel, policy: SummaryPolicy) -> Callable[[FactoredBelief], int]:
    """``choose`` for :func:`evaluate_policy` from a summary policy."""
    return lambda belief: policy.action(belief, model)


def flat_chooser(model: FactoredModel, policy: Any) -> Callable[[FactoredBelief], int]:
    """``choose`` for :func:`evaluate_policy` from a flat alpha-vector policy of the same shape (its action
    indices are the factored model's; the belief is expanded to the flat one, ``O(|S|)``)."""
    return lambda belief: policy.action(belief.joint(model))


