"""Dialog policies simulated alone at office-building scale (issue 15).

The experiments' trials run through :func:`dialog.experiments.runner.run_trial` whatever the policy
(the runner's :class:`~dialog.experiments.runner.ModelCache` gives implicit models and the bound
summary policy when the configuration says ``summary``). What lives here is the policy alone:
:func:`evaluate_policy` plays a dialog policy on the dialog POMDP of a shape (every goal known, no
augmentation, no rewording, the flat belief updated exactly by Bayes' rule), so the flat solver's
policy, the summary policy and pomdp-py's planner meet the same seeded goals and answers, for
``benchmarks/bench_scale.py`` and the docs' comparison.

>>> from dialog.model import build_dialog_model, synthetic_requests
>>> from dialog.summary import summary_policy
>>> m = build_dialog_model(synthetic_requests(3, 3))
>>> stats = evaluate_policy(m, summary_chooser(m, summary_policy(m)), "summary", trials=20)
>>> stats.trials, 0.0 <= stats.success <= 1.0
(20, True)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from dialog.experiments.runner import _rng  # the runner's per-trial streams, so both paths draw alike
from dialog.experiments.simulate import draw_observation
from dialog.model import DialogModel
from dialog.pomdp.belief import update
from dialog.summary import SummaryPolicy

__all__ = [
    "PolicyStats",
    "evaluate_policy",
    "flat_chooser",
    "summary_chooser",
]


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


def evaluate_policy(model: DialogModel, choose: Callable[[np.ndarray], int], name: str, *, trials: int = 500,
                    seed: int = 0, max_turns: int = 30) -> PolicyStats:
    """Play ``trials`` dialogs of the policy ``choose`` (flat belief -> action of ``model``) on
    ``model``'s dialog POMDP (dense or implicit): every goal known and uniform, answers drawn from
    the model at the goal's state, the belief updated exactly (``O(|S|)`` a turn); trial ``t`` draws
    from ``SeedSequence(seed, spawn_key=(n_items, n_recipients, t, k))``, so two policies meet the
    same goals and, while they ask the same questions, the same answers. Reaching ``max_turns``
    costs the wrong-report penalty.
    """
    n_i, n_r = len(model.slot_values.get("item", ())), len(model.slot_values.get("recipient", ()))
    p = model.params
    pomdp: Any = model.pomdp  # dense or implicit: the belief update reads likelihoods and transitions alone
    rewards, turns_all, wins = [], [], 0
    spent, moves = 0.0, 0
    for t in range(trials):
        goal_rng, user_rng = _rng(seed, (n_i, n_r, t, 0)), _rng(seed, (n_i, n_r, t, 1))
        state = int(goal_rng.integers(len(model.requests)))
        goal = model.requests[state]
        belief = model.uniform_belief()
        reward, turns = 0.0, 0
        while True:
            if turns >= max_turns:
                reward += p.reward_wrong_report
                break
            began = time.perf_counter()
            a = choose(belief)
            info = model.action_info[a]
            if info.kind == "report":
                spent += time.perf_counter() - began
                moves += 1
                ok = info.request == goal
                wins += int(ok)
                reward += p.reward_correct_report if ok else p.reward_wrong_report
                break
            reward += p.reward_wh if info.kind == "ask" else p.reward_confirm
            z = draw_observation(pomdp, a, state, user_rng)
            belief = update(pomdp, belief, a, z)
            spent += time.perf_counter() - began
            moves += 1
            turns += 1
        rewards.append(reward)
        turns_all.append(turns)
    r = np.array(rewards)
    ci = 1.96 * float(r.std(ddof=1)) / math.sqrt(len(r)) if len(r) > 1 else float("nan")
    return PolicyStats(name, trials, wins / trials, float(np.mean(turns_all)), float(r.mean()), ci,
                       1000.0 * spent / max(moves, 1), tuple(rewards))


def summary_chooser(model: DialogModel, policy: SummaryPolicy) -> Callable[[np.ndarray], int]:
    """``choose`` for :func:`evaluate_policy` from a summary policy (bound to ``model``, as the manager uses it)."""
    return policy.bind(model).action


def flat_chooser(model: DialogModel, policy: Any) -> Callable[[np.ndarray], int]:
    """``choose`` for :func:`evaluate_policy` from a flat alpha-vector policy of ``model``'s shape (the
    synthetic model's indices are ``model``'s: same sorted requests)."""
    if policy.n_states != model.pomdp.n_states or policy.n_actions != model.pomdp.n_actions:
        raise ValueError(f"the policy ({policy.n_states} states, {policy.n_actions} actions) does not fit the model "
                         f"({model.pomdp.n_states} states, {model.pomdp.n_actions} actions)")
    return policy.action
