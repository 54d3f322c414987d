"""The paper's simulation experiments (section IV-A): runner, aggregation, tables and plots.

:func:`run_trial` plays one dialog between a simulated user (:mod:`dialog.experiments.simulate`)
and an agent variant (:mod:`dialog.experiments.agents`) on a domain of ``n_items x
n_recipients``; :func:`run_experiment` plays ``trials`` of them per agent and
``|KB|`` size in worker processes and :func:`write_outputs` writes
``results.json``, ``results.csv`` (one row per trial), ``summary.md`` (the
paper's Table 3 and the Fig. 8 metrics, mean and std over batches, beside the
paper's numbers) and two PNG figures.

Reproducibility: trial ``t`` of a ``n_items x n_recipients`` domain draws its goal,
the user's answers and the robot's random observations from three generators
seeded with ``SeedSequence(seed, spawn_key=(n_items, n_recipients, t, k))`` for
``k = 0, 1, 2`` — the children ``SeedSequence(seed).spawn`` would give along
that path — so a trial's numbers depend on neither ``--jobs`` nor on which
other agents or sizes run, and every agent meets the same goals. Policies are
solved once per domain size (the start size and the sizes after adding an item
or a recipient), stored in ``OUT/policies/`` and reused by every process and
every later run with the same policy directory; results are a deterministic
function of the seed and those policies. (A policy is solved under a time limit,
so re-solving it from scratch can change a few decisions.)

Shapes above 10 x 10 requests (or any shape with ``policy="summary"``) have the summary-space
policy of :mod:`dialog.summary` instead of a solved one: the same loop and the same
:class:`~dialog.manager.DialogManager`, over implicit models (no dense arrays,
:class:`~dialog.model.ImplicitDialogPOMDP`) with the policy bound to the dialog model, so both
policies meet the same seeds, goals and answers.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import math
import multiprocessing
import os
import re
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dialog.experiments.agents import AgentSpec, get_agent, resolve_agents
from dialog.manager import Ask, Augment, DialogManager, ManagerParams, Observation, Report, Reword, Stop
from dialog.experiments.metrics import METRICS, TrialRecord, batch_summary, by_size_and_agent, mean_std, trial_record, turn_cap_penalty
from dialog.experiments.profiles import Profile, differences, get_profile
from dialog.experiments.report import interval_text, metric_interval, summary_sections
from dialog.model import DialogModel, KnowledgeModel, build_dialog_model, build_knowledge_model, synthetic_requests
from dialog.pomdp import POMDP
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.experiments.simulate import (
    Domain,
    Goal,
    GoalMix,
    LanguageUser,
    NoiseModel,
    ObservationUser,
    PerDialogUser,
    goal_mix,
    sample_goal,
)
from grammars import atomic_write

#: The time cap of a counted solve (at least; four times ``solve_seconds`` if that is more): far above
#: what 40 trials take on the largest shapes of the paper, so the trial count, not the machine's
#: speed, decides the policy.
COUNTED_CAP_SECONDS = 1800.0

#: Search trials per domain shape when policies are solved for an experiment (a counted solve, so
#: an experiment's numbers do not depend on the machine's speed).
DEFAULT_SOLVE_ITERATIONS = 40

__all__ = [
    "ExperimentConfig",
    "ExperimentResult",
    "ModelCache",
    "AUTHORS_CODE_F1",
    "PAPER_F1",
    "aggregate",
    "parse_kb_sizes",
    "run_experiment",
    "run_trial",
    "summary_markdown",
    "write_outputs",
]

#: Table 3 of the paper: F1 (std) of the KB update per agent and |KB|.
PAPER_F1: dict[str, dict[int, tuple[float, float]]] = {
    "dual-track": {17: (0.79, 0.020), 26: (0.77, 0.025), 37: (0.62, 0.011)},
    "baseline-1": {17: (0.59, 0.030), 26: (0.52, 0.016), 37: (0.47, 0.019)},
    "baseline-2": {17: (0.61, 0.017), 26: (0.66, 0.007), 37: (0.46, 0.022)},
}

#: F1 (dual track, Baseline I, Baseline II) that the authors' experiment code itself gives, 2,000 trials,
#: by its own kind-blind per-trial metric: ``published`` as committed (its user draws one number per
#: dialog), ``independent`` with every answer its own draw (docs/experiments.md).
AUTHORS_CODE_F1: dict[str, dict[str, dict[int, float]]] = {
    "published": {"dual-track": {17: 0.732, 26: 0.603, 37: 0.412},
                  "baseline-1": {17: 0.665, 26: 0.527, 37: 0.293},
                  "baseline-2": {17: 0.728, 26: 0.559, 37: 0.374}},
    "independent": {"dual-track": {17: 0.732, 26: 0.728, 37: 0.552},
                    "baseline-1": {17: 0.758, 26: 0.688, 37: 0.436},
                    "baseline-2": {17: 0.733, 26: 0.725, 37: 0.507}},
}


# --------------------------------------------------------------------------- configuration


def parse_kb_sizes(text: str | Iterable[int | str]) -> tuple[tuple[int, int], ...]:
    """``"17,26,37"`` -> ``((4, 4), (5, 5), (6, 6))``; ``"4x5"`` gives 4 items and 5 recipients.

    A bare number is ``|KB| = n² + 1`` (n items, n recipients, one task, the terminal).

    Raises:
        ValueError: for a number that is not a square plus one, or a malformed entry.
    """
    parts = [p.strip() for p in text.split(",")] if isinstance(text, str) else [str(p) for p in text]
    out = []
    for p in parts:
        if not p:
            continue
        m = re.fullmatch(r"(\d+)x(\d+)", p)
        if m:
            out.append((int(m.group(1)), int(m.group(2))))
            continue
        if not p.isdigit():
            raise ValueError(f"bad |KB| size {p!r}: expected a number such as 17 or a shape such as 4x4")
        n = math.isqrt(int(p) - 1) if int(p) > 1 else 0
        if n < 1 or n * n + 1 != int(p):
            raise ValueError(f"|KB| = {p} is not n*n + 1 (n items x n recipients + the terminal); use a shape such as 4x5")
        out.append((n, n))
    if not out:
        raise ValueError("no |KB| size given")
    return tuple(out)


@dataclass(frozen=True, slots=True)
class ExperimentConfig:
    """Everything that determines an experiment's numbers.

    Attributes:
        trials: trials per agent and size.
        sizes: ``(n_items, n_recipients)`` per size.
        batches: the trials are split into this many consecutive batches (mean/std over them).
        agents: agent names (see :mod:`dialog.experiments.agents`).
        level: ``"observation"`` or ``"language"``.
        seed: the root seed.
        profile: ``"paper"``, ``"paper-printed"``, ``"tuned"`` or ``"fitted"`` (:mod:`dialog.experiments.profiles`): the model, the
            belief-update rules and the turn cap every agent of the run shares.
        max_turns: turn cap; a dialog reaching it ends with the wrong-report penalty; ``None``:
            the profile's.
        unknown_share: share of goals with an entity the robot lacks.
        unknown_item_share: of those lacking one entity, the share lacking the item (else the recipient).
        both_share: of the goals with an entity the robot lacks, the share lacking the item and the
            recipient.
        goal_mix: a named mix (:data:`~dialog.experiments.simulate.GOAL_MIXES`: ``single``,
            ``paper``, ``human-study``) instead of the three shares, computed per domain shape.
        noise: the language-level user's noise.
        solve_seconds: solver time per domain size (only on a policy-cache miss); with
            ``solve_iterations`` set, four times this (at least 30 minutes) is only a cap.
        solve_iterations: search trials per domain size (a counted solve: the same policy on
            any machine, so the same command gives the same numbers); ``None``: timed.
        policy_dir: directory whose ``policies/`` holds the policy cache.
        model_overrides: overrides of the profile's POMDP parameters (``dialog.yaml``'s ``pomdp`` section).
        policy: the dialog policy: ``"flat"`` (the point-based solver's, on the flat POMDP), ``"summary"``
            (the summary-space policy of :mod:`dialog.summary` over implicit models) or ``"auto"``
            (flat up to 10 x 10 requests, summary above: :func:`dialog.summary.choose_policy`).
        user_noise: the observation-level user's draws: ``"independent"`` (every answer its own draw) or
            ``"per-dialog"`` (:class:`~dialog.experiments.simulate.PerDialogUser`, the authors' experiment
            code's one number per dialog until the KB grows; a sensitivity option).
        authors_policies: a directory of the paper authors' SARSOP policies to run with instead of ours.
        manager_overrides: overrides of the manager's parameters (:class:`~dialog.manager.ManagerParams`
            fields such as ``tau_b``, ``ef_threshold``, ``entropy_threshold``) on top of the profile's, for
            every agent; the turn cap is ``max_turns``.
        backend: where the trials run: ``"local"`` (this machine's processes, ``jobs`` of
            :func:`run_experiment`) or ``"ray"`` (tasks on a Ray cluster, :mod:`dialog.experiments.cluster`).
            The records do not depend on it, and it is not part of :meth:`to_json`'s configuration.
        ray_address: with ``backend="ray"``: the cluster to join (``"auto"``, ``"HOST:PORT"``,
            ``"ray://HOST:PORT"``); ``None``: a Ray already started in this process, else a local one.
    """

    trials: int = 3000
    sizes: tuple[tuple[int, int], ...] = ((4, 4), (5, 5), (6, 6))
    batches: int = 5
    agents: tuple[str, ...] = ("dual-track", "baseline-1", "baseline-2", "static", "fixed-8")
    level: str = "observation"
    seed: int = 0
    profile: str = "tuned"
    max_turns: int | None = None
    unknown_share: float = 0.5
    unknown_item_share: float = 0.5
    both_share: float = 0.0
    goal_mix: str | None = None
    noise: NoiseModel = field(default_factory=NoiseModel)
    solve_seconds: float = 10.0
    solve_iterations: int | None = DEFAULT_SOLVE_ITERATIONS
    policy_dir: str = "."
    model_overrides: tuple[tuple[str, Any], ...] = ()
    policy: str = "auto"
    user_noise: str = "independent"
    authors_policies: str | None = None
    manager_overrides: tuple[tuple[str, Any], ...] = ()
    backend: str = "local"
    ray_address: str | None = None

    def __post_init__(self) -> None:
        if self.trials < 1 or self.batches < 1 or self.batches > self.trials:
            raise ValueError(f"need 1 <= batches <= trials, found {self.batches} batches of {self.trials} trials")
        if self.level not in ("observation", "language"):
            raise ValueError(f"level must be 'observation' or 'language', found {self.level!r}")
        if self.max_turns is not None and self.max_turns < 1:
            raise ValueError(f"max_turns must be at least 1, found {self.max_turns}")
        profile = get_profile(self.profile)
        if self.user_noise not in ("independent", "per-dialog"):
            raise ValueError(f"user_noise must be 'independent' or 'per-dialog', found {self.user_noise!r}")
        if self.user_noise == "per-dialog" and self.level != "observation":
            raise ValueError("user_noise 'per-dialog' is a user of the observation level")
        if profile.cycle == "authors" and (self.level != "observation" or self.policy == "summary"):
            raise ValueError(f"profile {profile.name}: the authors' cycle runs at the observation level with flat policies")
        if self.policy not in ("auto", "flat", "summary"):
            raise ValueError(f"policy must be 'auto', 'flat' or 'summary', found {self.policy!r}")
        for n_i, n_r in self.sizes:
            if n_i < 1 or n_r < 1:
                raise ValueError(f"a domain needs at least 1 item and 1 recipient, found {n_i}x{n_r}")
        if self.authors_policies is not None and (self.policy == "summary" or self.level != "observation"):
            raise ValueError("authors_policies: the authors' policies are flat policies of the observation level")
        if self.backend not in ("local", "ray"):
            raise ValueError(f"backend must be 'local' or 'ray', found {self.backend!r}")
        if self.ray_address is not None and self.backend != "ray":
            raise ValueError("ray_address is for backend 'ray'")
        fields = {f.name for f in dataclasses.fields(ManagerParams)} - {"max_turns"}
        for name, _ in self.manager_overrides:
            if name not in fields:
                raise ValueError(f"manager_overrides: unknown manager parameter {name!r} (known: {', '.join(sorted(fields))})")
        self.mix(1, 1)  # a bad share or mix name fails here, not in a worker
        for name in self.agents:
            get_agent(name)

    @property
    def cache_dir(self) -> str:
        """The directory whose ``policies/`` holds this run's policies: ``policy_dir``, or with
        ``authors_policies`` its ``authors-sarsop/`` (their policies never mix with solved ones)."""
        return self.policy_dir if self.authors_policies is None else os.path.join(self.policy_dir, "authors-sarsop")

    def mix(self, n_items: int, n_recipients: int) -> GoalMix:
        """The goal mix on an ``n_items x n_recipients`` domain: the named one, else the three shares."""
        if self.goal_mix is not None:
            return goal_mix(self.goal_mix, n_items, n_recipients)
        return GoalMix(self.unknown_share, self.unknown_item_share, self.both_share)

    @property
    def both_unknown(self) -> bool:
        """Whether the knowledge track has its both-unknown state: some goal lacks both entities, or the
        profile runs the authors' cycle (their S+ always has it)."""
        return get_profile(self.profile).cycle == "authors" or any(self.mix(n_i, n_r).both > 0 for n_i, n_r in self.sizes)

    @property
    def turn_cap(self) -> int:
        """The turn cap in force: ``max_turns``, else the profile's."""
        return self.max_turns if self.max_turns is not None else get_profile(self.profile).max_turns

    def policy_for(self, n_items: int, n_recipients: int) -> str:
        """``"flat"`` or ``"summary"``: the dialog policy of an ``n_items x n_recipients`` domain in this run."""
        from dialog.summary import choose_policy

        return choose_policy(n_items * n_recipients, self.policy)  # type: ignore[arg-type]

    def batch_of(self, trial: int) -> int:
        """The batch of trial ``trial`` (consecutive blocks)."""
        return trial * self.batches // self.trials

    def to_json(self) -> dict[str, Any]:
        """The configuration as JSON-ready values."""
        d = dataclasses.asdict(self)
        d["sizes"] = [list(s) for s in self.sizes]
        d["model_overrides"] = dict(self.model_overrides)
        d["manager_overrides"] = dict(self.manager_overrides)
        del d["backend"], d["ray_address"]  # where it ran is no part of what it is
        return d

    def manager_params(self, spec: AgentSpec) -> ManagerParams:
        """The manager's parameters of agent ``spec`` in this run: its own, else the profile's, with
        ``manager_overrides`` on top."""
        shared = spec.params if spec.params is not None else get_profile(self.profile).manager
        return dataclasses.replace(shared, **dict(self.manager_overrides)) if self.manager_overrides else shared


def _rng(seed: int, key: tuple[int, ...]) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


# --------------------------------------------------------------------------- models, policies, grammars


def _same_structure(a: DialogModel, b: DialogModel) -> bool:
    pa, pb = a.pomdp, b.pomdp
    return (
        pa.n_states == pb.n_states
        and pa.n_actions == pb.n_actions
        and np.array_equal(pa.observation_probs, pb.observation_probs)
        and np.array_equal(pa.rewards, pb.rewards)
    )


class ModelCache:
    """Per-process cache of models, policies and (language level) grammars, keyed by domain.

    A flat policy depends only on the domain's shape (every item with every recipient, all
    values treated alike), so it is solved once per ``(n_items, n_recipients)`` on the
    synthetic model, kept in ``policy_dir/policies/`` (:mod:`dialog.pomdp.cache`) and used for
    every domain of that shape (checked: same matrices). A summary policy depends on the
    slots' size buckets alone (:func:`dialog.summary.summary_policy`, kept in the same
    directory) and is bound to each domain's own dialog model. ``progress``, if set, is called as
    ``progress(label, p)`` while a policy is solved (label ``"solving the 4x4 dialog policy"``, ``p``
    a ``dialog.pomdp.solver.SolveProgress``), e.g. a ``dialog.pomdp.progress.SolveBars``.
    """

    def __init__(self, policy_dir: str | os.PathLike[str], solve_seconds: float = 10.0,
                 model_overrides: dict[str, Any] | None = None,
                 solve_iterations: int | None = DEFAULT_SOLVE_ITERATIONS,
                 profile: str | Profile = "tuned", both_unknown: bool = False,
                 progress: Callable[[str, Any], None] | None = None) -> None:
        self.policy_dir = Path(policy_dir)
        self.progress = progress
        self.both_unknown = both_unknown
        self.solve_seconds = float(solve_seconds)
        self.solve_iterations = solve_iterations
        self.profile = get_profile(profile)
        self.params = self.profile.model_params(model_overrides)
        self._policies: dict[tuple[int, int], tuple[DialogModel, AlphaVectorPolicy]] = {}
        self._models: dict[tuple[Domain, str], tuple[DialogModel, KnowledgeModel, Any]] = {}
        self._grammars: dict[Domain, Any] = {}
        self.solve_log: list[tuple[tuple[int, int], str, float]] = []

    def policy(self, n_items: int, n_recipients: int) -> tuple[DialogModel, AlphaVectorPolicy]:
        """The synthetic dialog model of that shape and its policy (from the disk cache, else solved)."""
        key = (n_items, n_recipients)
        hit = self._policies.get(key)
        if hit is None:
            from dialog.pomdp.cache import get_or_solve
            from dialog.model import dialog_symmetry
            from dialog.pomdp.solver import solve

            model = build_dialog_model(synthetic_requests(n_items, n_recipients), self.params)
            iterations = self.solve_iterations
            seconds = self.solve_seconds if iterations is None else max(4 * self.solve_seconds, COUNTED_CAP_SECONDS)

            report, label = self.progress, f"solving the {n_items}x{n_recipients} dialog policy"
            progress = None if report is None else (lambda p: report(label, p))

            capped: list[bool] = []

            def solve_fn(pomdp: Any, warm_start: Any = None) -> Any:
                result = solve(pomdp, time_limit=seconds, max_iterations=iterations, symmetry=dialog_symmetry(model),
                               progress=progress)
                # A counted solve stopped by the time cap instead of its trial count depends on the
                # machine's speed; the summary says so.
                capped.append(iterations is not None and (result.iterations < iterations or result.seconds >= 0.99 * seconds))
                return result

            if not isinstance(model.pomdp, POMDP):  # a shape this large gets the summary policy (policy_for)
                raise ValueError(f"the {n_items}x{n_recipients} model is implicit: it has no flat policy")
            got = get_or_solve(model.pomdp, workspace=self.policy_dir, solve_fn=solve_fn)
            origin = f"{got.origin} (stopped by the {seconds:g} s cap)" if any(capped) else got.origin
            self.solve_log.append((key, origin, got.seconds))
            hit = (model, got.policy)
            self._policies[key] = hit
        return hit

    def synthetic(self, n_items: int, n_recipients: int) -> DialogModel:
        """The synthetic dialog model of that shape (every item with every recipient), whose POMDP's
        fingerprint names its policy in the cache."""
        return build_dialog_model(synthetic_requests(n_items, n_recipients), self.params)

    def adopt(self, n_items: int, n_recipients: int, policy: AlphaVectorPolicy) -> None:
        """Use ``policy`` (solved elsewhere, e.g. by another machine of a cluster) for that shape from now on.

        Raises:
            ValueError: the policy does not fit the shape's model.
        """
        model = self.synthetic(n_items, n_recipients)
        if policy.n_states != model.pomdp.n_states or policy.n_actions != model.pomdp.n_actions:
            raise ValueError(f"a policy of {policy.n_states} states and {policy.n_actions} actions does not fit "
                             f"the {n_items}x{n_recipients} model ({model.pomdp.n_states} / {model.pomdp.n_actions})")
        self._policies[(n_items, n_recipients)] = (model, policy)

    def models(self, domain: Domain, kind: str = "flat") -> tuple[DialogModel, KnowledgeModel, Any]:
        """Dialog model, knowledge model and policy of ``domain``.

        Args:
            kind: ``"flat"``: dense models and the solved alpha-vector policy of the domain's shape
                (:meth:`policy`); ``"summary"``: implicit models (:class:`~dialog.model.ImplicitDialogPOMDP`,
                whatever the size) and the summary policy bound to the dialog model
                (:class:`~dialog.summary.BoundSummaryPolicy`). The manager takes either.

        Raises:
            ValueError: for another ``kind``.
        """
        if kind not in ("flat", "summary"):
            raise ValueError(f"a policy kind is 'flat' or 'summary', found {kind!r}")
        hit = self._models.get((domain, kind))
        if hit is None:
            requests = domain.requests()
            implicit = kind == "summary"
            dialog = build_dialog_model(requests, self.params, implicit=implicit)
            knowledge = build_knowledge_model(requests, self.params, both_unknown=self.both_unknown, implicit=implicit)
            if implicit:
                hit = (dialog, knowledge, self.summary(dialog).bind(dialog))
            else:
                synthetic, policy = self.policy(len(domain.items), len(domain.recipients))
                if not _same_structure(dialog, synthetic):
                    raise RuntimeError(f"the model of {domain} differs from the synthetic model of its shape")
                hit = (dialog, knowledge, policy)
            self._models[(domain, kind)] = hit
        return hit

    def summary(self, dialog: DialogModel) -> Any:
        """The :class:`~dialog.summary.SummaryPolicy` of ``dialog``'s slot sizes (memory, ``policy_dir``, else
        sampled and solved); the first time a shape is met its time is logged with origin ``"summary"``."""
        from dialog.summary import summary_policy

        began = time.perf_counter()
        policy = summary_policy(dialog, self.policy_dir)
        shape = (len(dialog.slot_values.get("item", ())), len(dialog.slot_values.get("recipient", ())))
        if not any(entry[0] == shape for entry in self.solve_log):
            self.solve_log.append((shape, "summary", time.perf_counter() - began))
        return policy

    def grammar(self, domain: Domain) -> Any:
        """A grammar of the shipped lexicon whose items and people are exactly the domain's."""
        hit = self._grammars.get(domain)
        if hit is None:
            hit = _domain_grammar(domain)
            self._grammars[domain] = hit
        return hit


_ENTITY_LEXEME = re.compile(r"^\s*[^\s#].*::\s*[A-Za-z0-9_]+:(it|pe)\s*(#.*)?$")


def _domain_grammar(domain: Domain) -> Any:
    from grammars import domain_files
    from lexicon.grammar import Grammar

    lexicons = []
    for name, text in sorted(domain_files(".ccg").items()):
        kept = "\n".join(line for line in text.splitlines() if not _ENTITY_LEXEME.match(line))
        lexicons.append((name, kept + "\n"))
    own = [f"{i} :: {i}:it" for i in domain.items] + [f"{r} :: {r}:pe" for r in domain.recipients]
    lexicons.append(("zz-experiment-domain.ccg", "\n".join(own) + "\n"))
    types_text = domain_files("types.txt")["types.txt"]
    return Grammar.from_texts(lexicons, types_text, types_path="types.txt", source="<experiment domain>")


def _name_settings() -> tuple[tuple[str, ...], tuple[str, ...], int]:
    from dialog.agent import load_agent_params

    p = load_agent_params()
    return p.name_fillers, p.name_trailers, p.max_name_words


# --------------------------------------------------------------------------- one trial


def _dismiss(manager: DialogManager, kind: str) -> None:
    """The user named a known entity: drop the unknown ``kind`` mass from ``b+``, reset δ (as the chat agent)."""
    k = manager.knowledge
    states = k.unknown_item_states if kind == "item" else k.unknown_recipient_states
    plus = manager.belief_plus.copy()
    plus[states] = 0.0
    total = plus.sum()
    eps = manager.params.plus_reset_mix
    base = plus / total if total > 0 else k.uniform_belief()
    plus = (1 - eps) * base + eps * k.uniform_belief()
    manager.belief_plus = plus / plus.sum()
    manager.ef_count = 0


def _describe(decision: Any, dialog: DialogModel) -> str:
    if isinstance(decision, (Ask, Report)):
        return dialog.pomdp.actions[decision.action]
    if isinstance(decision, Reword):
        return "reword (say the whole request)"
    if isinstance(decision, Augment):
        return f"augment-{decision.kind} (asks for the new {decision.kind}'s name, trigger: {decision.reason})"
    return "stop"


def run_trial(
    config: ExperimentConfig,
    agent: AgentSpec | str,
    n_items: int,
    n_recipients: int,
    trial: int,
    cache: ModelCache,
    transcript: list[str] | None = None,
) -> TrialRecord:
    """Play trial ``trial`` of ``agent`` on an ``n_items x n_recipients`` domain; return its record.

    The loop is Algorithm 1 as the chat agent runs it (:mod:`dialog.agent`): the manager
    decides; a question is answered by the simulated user (observations, or words that are
    parsed and interpreted); a request for a name is answered with the goal's value of that
    kind — an entity the robot lacks is added (models rebuilt, the manager switched with
    :meth:`~dialog.manager.DialogManager.augment`), a known one is taken as the answer and the
    unknown mass of ``b+`` dropped. ``transcript``, if given, receives one line per move.
    """
    spec = get_agent(agent) if isinstance(agent, str) else agent
    policy_kind = config.policy_for(n_items, n_recipients)  # a dialog keeps the kind of its start shape
    began = time.perf_counter()
    domain = Domain.of_size(n_items, n_recipients)
    key = (n_items, n_recipients, trial)
    mix = config.mix(n_items, n_recipients)
    goal: Goal = sample_goal(domain, _rng(config.seed, key + (0,)), mix.unknown, mix.item, mix.both)
    user_rng, robot_rng = _rng(config.seed, key + (1,)), _rng(config.seed, key + (2,))
    language = config.level == "language"
    user: Any
    if language:
        user = LanguageUser(goal, user_rng, config.noise, domain)
    else:
        user = PerDialogUser(goal, user_rng) if config.user_noise == "per-dialog" else ObservationUser(goal, user_rng)
    profile = get_profile(config.profile)
    shared = config.manager_params(spec)
    if profile.cycle == "authors":
        from dialog.experiments.authors import run_authors_trial

        return run_authors_trial(config, spec, n_items, n_recipients, trial, cache, goal, user, shared, transcript)
    dialog, knowledge, policy = cache.models(domain, policy_kind)
    params = dataclasses.replace(shared, max_turns=None)
    manager = DialogManager(dialog, knowledge, policy, params, spec.trigger_factory())
    p = dialog.params
    log = transcript.append if transcript is not None else (lambda line: None)
    lacks = " nor ".join(f"the {kind} {goal.value(kind)}" for kind in goal.unknown_kinds)
    log(f"goal {goal.request}" + (f" (the robot does not know {lacks})" if lacks else " (all known)"))
    turns, cost, reward = 0, 0.0, 0.0
    confirms, plus_peak = 0, 0.0
    decisions: list[tuple[int, str]] = []
    added: list[tuple[str, str]] = []
    report: str | None = None
    correct = stopped = False
    fillers = _name_settings() if language else None
    while True:
        capped = turn_cap_penalty(turns, config.turn_cap, p.reward_wrong_report, log)
        if capped is not None:
            stopped, reward = True, reward + capped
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
            log(f"robot: {_describe(decision, dialog)} -> {'correct' if correct else 'WRONG'}")
            break
        confirming = isinstance(decision, Ask) and decision.kind == "confirm"
        confirms += int(confirming)
        question_cost = abs(p.reward_confirm) if confirming else abs(p.reward_wh)
        cost += question_cost
        reward -= question_cost
        turns += 1
        log(f"robot: {_describe(decision, dialog)}")
        if isinstance(decision, Augment):
            kind = decision.kind
            decisions.append((turns - 1, kind))
            name: str | None
            if language:
                from dialog.agent import extract_name
                from kb.names import slug

                text = user.say(decision)
                found = extract_name(text, fillers[0], fillers[1], fillers[2])  # type: ignore[index]
                name = slug(found[0], kind) if found else None
                log(f"user: {text!r} -> name {name}")
            else:
                name = user.name(kind)
                log(f"user: the {kind} is {name}")
            if name and domain.knows(kind, name):
                _dismiss(manager, kind)
                a = dialog.ask(kind)
                if a is not None:
                    manager.observe([Observation(a, dialog.value_observation(kind, name))])
                log(f"  {name} is a known {kind}: nothing added")
            elif name and not domain.knows("item" if kind == "recipient" else "recipient", name):
                domain = domain.with_entity(kind, name)
                dialog, knowledge, policy = cache.models(domain, policy_kind)
                manager.augment(kind, name, dialog, knowledge, policy)  # type: ignore[arg-type]
                added.append((kind, name))
                if isinstance(user, PerDialogUser):
                    user.augmented()
                log(f"  added {kind} {name} to the KB ({len(domain.items)} items x {len(domain.recipients)} recipients)")
            else:
                _dismiss(manager, kind)
                manager.observe([])
                log("  no usable name: nothing added")
            continue
        assert isinstance(decision, (Ask, Reword))
        if language:
            from dialog.observe import interpret

            text = user.say(decision)
            grammar = cache.grammar(domain)
            try:
                result = grammar.parse(text, n=5)
            except Exception:  # the dialog goes on whatever the parser does, as in the chat agent
                result = None
            observations = list(interpret(decision, result, dialog, robot_rng, knowledge=knowledge).observations)
            log(f"user: {text!r}")
        else:
            observations = user.answer(decision, dialog, knowledge, domain)
            log("user: " + ", ".join(dialog.pomdp.observations[o.observation] + (" (heard unknown)" if o.plus_observation is not None else "") for o in observations))
        manager.observe(observations)
        if not added:
            k = manager.knowledge
            plus_peak = max(plus_peak, k.unknown_item_marginal(manager.belief_plus),
                            k.unknown_recipient_marginal(manager.belief_plus))
    log(f"turns {turns}, QA cost {cost:g}, reward {reward:g}")
    return trial_record(spec, config, trial, goal, (n_items, n_recipients), decisions, added, report, correct, stopped,
                        turns=turns, cost=cost, reward=reward, began=began, confirms=confirms, plus_peak=plus_peak)


# --------------------------------------------------------------------------- the experiment


@dataclass(frozen=True, slots=True)
class ExperimentResult:
    """Records of every trial (sorted by size, agent, trial) and timings."""

    config: ExperimentConfig
    records: tuple[TrialRecord, ...]
    seconds: float
    solve_seconds: float
    jobs: int
    solves: tuple[tuple[tuple[int, int], str, float], ...] = ()
    imported: tuple[Any, ...] = ()  # the authors' policies used (ImportedPolicy), with authors_policies


_WORKER_CACHES: dict[tuple[Any, ...], ModelCache] = {}


def _cache_for(config: ExperimentConfig) -> ModelCache:
    both = config.both_unknown
    key = (config.cache_dir, config.solve_seconds, config.model_overrides, config.solve_iterations, config.profile, both)
    cache = _WORKER_CACHES.get(key)
    if cache is None:
        cache = ModelCache(config.cache_dir, config.solve_seconds, dict(config.model_overrides), config.solve_iterations,
                           config.profile, both)
        _WORKER_CACHES[key] = cache
    return cache


def _run_chunk(job: tuple[ExperimentConfig, str, int, int, int, int]) -> list[TrialRecord]:
    config, agent, n_i, n_r, start, stop = job
    cache = _cache_for(config)
    return [run_trial(config, agent, n_i, n_r, t, cache) for t in range(start, stop)]


#: In a worker process: where the solves' progress goes to the parent (set by :func:`_init_worker`).
_PROGRESS_QUEUE: Any = None


def _init_worker(queue: Any) -> None:
    global _PROGRESS_QUEUE
    _PROGRESS_QUEUE = queue


def _send_progress(label: str, p: Any) -> None:
    _PROGRESS_QUEUE.put((label, p))


def _import_authors_policies(config: ExperimentConfig, shapes: list[tuple[int, int, str]]) -> tuple[Any, ...]:
    """With ``authors_policies``: their policy of every flat shape, checked and put in the run's cache."""
    if config.authors_policies is None:
        return ()
    from dialog.experiments.authors_policies import import_authors_policy

    params = get_profile(config.profile).model_params(dict(config.model_overrides))
    out = []
    for n_i, n_r, kind in shapes:
        if kind == "flat":
            model = build_dialog_model(synthetic_requests(n_i, n_r), params)
            out.append(import_authors_policy(config.authors_policies, model.pomdp, (n_i, n_r), config.cache_dir))
    return tuple(out)


def _solve_shape(job: tuple[ExperimentConfig, int, int, str],
                 progress: Callable[[str, Any], None] | None = None) -> tuple[tuple[int, int], str, float]:
    config, n_i, n_r, kind = job
    cache = _cache_for(config)
    if kind == "summary":
        began = time.perf_counter()
        cache.models(Domain.of_size(n_i, n_r), "summary")
        return ((n_i, n_r), "summary", time.perf_counter() - began)
    cache.progress = progress if progress is not None else (_send_progress if _PROGRESS_QUEUE is not None else None)
    try:
        cache.policy(n_i, n_r)
    finally:
        cache.progress = None
    return cache.solve_log[-1] if cache.solve_log else ((n_i, n_r), "memory", 0.0)


def _shapes(config: ExperimentConfig) -> list[tuple[int, int, str]]:
    """Every shape a dialog can reach with the kind of policy its start shape has (a dialog keeps it)."""
    out: list[tuple[int, int, str]] = []
    authors = get_profile(config.profile).cycle == "authors"  # adds the item and the recipient at once
    for n_i, n_r in config.sizes:
        kind = config.policy_for(n_i, n_r)
        grown = ((n_i + 1, n_r + 1, kind),) if authors else ((n_i + 1, n_r, kind), (n_i, n_r + 1, kind))
        for shape in ((n_i, n_r, kind), *grown):
            if shape not in out:
                out.append(shape)
    return out


def run_experiment(config: ExperimentConfig, jobs: int = 1, progress: bool | str = True,
                   chunk: int = 50, solve_progress: Callable[[str, Any], None] | None = None,
                   trials_bar: Any = None) -> ExperimentResult:
    """Run every (size, agent, trial) of ``config`` in ``jobs`` processes.

    First the policies of every shape a dialog can reach (the start shape and one more item
    or recipient) are loaded or solved (in parallel), then the trials run in chunks. The
    records do not depend on ``jobs``.

    Args:
        progress: how stderr shows the work (see :func:`dialog.pomdp.progress.progress_style`):
            ``True``/``"auto"`` a bar per policy solve ("solving the 4x4 dialog policy": trials
            done of the total, bounds) and then one for the trials when stderr is a terminal,
            nothing otherwise (or as ``$CCGDIALOG_PROGRESS`` says); ``"bar"``; ``"lines"``
            (plain lines for logs); ``False``/``"none"``.
        solve_progress: called as ``solve_progress(label, p)`` in this process for every policy
            solve, also those in worker processes (``p`` a ``dialog.pomdp.solver.SolveProgress``,
            ``p.done`` on the last call); default: a ``dialog.pomdp.progress.SolveBars`` in the
            ``progress`` style.
        trials_bar: a bar of your own for the trials (``update(n)``; not closed here), e.g. one over
            all the runs of a sweep; default: one made in the ``progress`` style.

    With ``config.backend == "ray"`` the same trials run as Ray tasks
    (:func:`dialog.experiments.cluster.run_on_ray`; ``jobs``: the CPUs of a local Ray this starts)
    and give the same records.
    """
    from dialog.pomdp.progress import SolveBars, progress_style

    if config.backend == "ray":
        from dialog.experiments.cluster import run_on_ray

        (result,) = run_on_ray([config], cpus=jobs, progress=progress, chunk=chunk, trials_bar=trials_bar)
        return result

    style = progress_style(progress, sys.stderr)
    bars = SolveBars(sys.stderr, style) if solve_progress is None and style != "none" else None
    report = solve_progress if solve_progress is not None else bars
    began = time.perf_counter()
    jobs = max(1, int(jobs))
    shapes = _shapes(config)
    imported = _import_authors_policies(config, shapes)
    work = _work(config, chunk)
    total = config.trials * len(config.sizes) * len(config.agents)
    records: list[TrialRecord] = []
    try:
        if jobs == 1:
            solves = [_solve_shape((config, *shape), report) for shape in shapes]
            solve_seconds = time.perf_counter() - began
            if bars is not None:
                bars.close()
            bar = _progress_bar(total, style) if trials_bar is None else _Borrowed(trials_bar)
            for job in work:
                part = _run_chunk(job)
                records.extend(part)
                bar.update(len(part))
        else:
            methods = multiprocessing.get_all_start_methods()
            ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
            queue = ctx.Queue() if report is not None else None
            with ctx.Pool(jobs, initializer=_init_worker, initargs=(queue,)) as pool:
                solving = pool.map_async(_solve_shape, [(config, *s) for s in shapes], chunksize=1)
                _relay_progress(solving, queue, report)
                solves = solving.get()
                solve_seconds = time.perf_counter() - began
                if bars is not None:
                    bars.close()
                bar = _progress_bar(total, style) if trials_bar is None else _Borrowed(trials_bar)
                for part in pool.imap_unordered(_run_chunk, work, chunksize=1):
                    records.extend(part)
                    bar.update(len(part))
        bar.close()
    finally:
        if bars is not None:
            bars.close()
    return ExperimentResult(config, _in_order(config, records), time.perf_counter() - began, solve_seconds, jobs,
                            tuple(solves), imported)


def _work(config: ExperimentConfig, chunk: int) -> list[tuple[ExperimentConfig, str, int, int, int, int]]:
    """The chunks of trials ``(config, agent, n_items, n_recipients, start, stop)`` of a run, by size and agent."""
    work = []
    for n_i, n_r in config.sizes:
        for agent in config.agents:
            for start in range(0, config.trials, chunk):
                work.append((config, agent, n_i, n_r, start, min(config.trials, start + chunk)))
    return work


def _in_order(config: ExperimentConfig, records: Iterable[TrialRecord]) -> tuple[TrialRecord, ...]:
    """The records sorted by size, agent (in ``config``'s order) and trial, whatever order they came in."""
    order = {n: i for i, n in enumerate(config.agents)}
    return tuple(sorted(records, key=lambda r: (config.sizes.index((r.n_items, r.n_recipients)), order[r.agent], r.trial)))


class _Borrowed:
    """Someone else's bar: updated here, closed by its owner."""

    def __init__(self, bar: Any) -> None:
        self.bar = bar

    def update(self, n: int) -> None:
        self.bar.update(n)

    def close(self) -> None:
        pass


def _relay_progress(solving: Any, queue: Any, report: Callable[[str, Any], None] | None) -> None:
    """Hand the workers' progress (``(label, SolveProgress)`` on ``queue``) to ``report`` until ``solving`` is ready."""
    if queue is None or report is None:
        return
    import queue as queues

    while True:
        ready = solving.ready()
        try:
            while True:  # once the solves are done, a moment for the workers' last messages still on their way
                report(*queue.get(timeout=0.05 if not ready else 0.2))
        except queues.Empty:
            pass
        if ready:
            return


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


class _LineBar:
    """The trials done as plain lines on stderr (for logs): at most one every ``every`` seconds, and the last."""

    def __init__(self, total: int, every: float = 10.0) -> None:
        self.total, self.n, self.every = total, 0, every
        self.began = self.last = time.monotonic()

    def update(self, n: int) -> None:
        self.n += n
        now = time.monotonic()
        if now - self.last >= self.every and self.n < self.total:
            self.last = now
            self._write()

    def close(self) -> None:
        self._write()

    def _write(self) -> None:
        sys.stderr.write(f"trials: {self.n}/{self.total} ({time.monotonic() - self.began:.0f} s)\n")
        sys.stderr.flush()


def _progress_bar(total: int, style: str) -> Any:
    if style == "none":
        return _NoBar()
    if style == "lines":
        return _LineBar(total)
    from tqdm import tqdm

    return tqdm(total=total, unit="trial", file=sys.stderr, desc="trials", smoothing=0.1)


# --------------------------------------------------------------------------- aggregation and outputs


def aggregate(records: Sequence[TrialRecord]) -> dict[tuple[int, str], dict[str, tuple[float, float]]]:
    """``{(|KB|, agent): {metric: (mean over batches, std over batches)}}``."""
    out = {}
    for key, rs in by_size_and_agent(records).items():
        per = batch_summary(rs)
        out[key] = {m: mean_std(per, m) for m in METRICS}
    return out


def _fmt(ms: tuple[float, float], digits: int = 2) -> str:
    m, s = ms
    if math.isnan(m):
        return "–"
    return f"{m:.{digits}f} ({s:.{max(digits, 3)}f})"


def _solves_text(result: ExperimentResult) -> str:
    if result.imported:
        shapes = ", ".join(f"{i.shape[0]}x{i.shape[1]} ({Path(i.policy_file).name}: {i.vectors} vectors"
                           + (f", {i.left_out} of the task question left out" if i.left_out else "") + ")" for i in result.imported)
        return (f"Policies: **the authors' SARSOP policies** from `{result.config.authors_policies}`, not ours: {shapes}. "
                "Each model file was checked equal to this profile's model of its shape (every transition, observation "
                "and reward); the vectors were re-indexed to our states and actions.")
    capped = [f"{n_i}x{n_r}" for (n_i, n_r), origin, _ in result.solves if "cap" in origin]
    solved = sum(1 for _, origin, _ in result.solves if origin.startswith("solved"))
    text = (f"Policies: {len(result.solves)} shapes, {solved} solved by this run, the others from the policy cache "
            f"(counted solves of {result.config.solve_iterations} trials)." if result.config.solve_iterations else
            f"Policies: {len(result.solves)} shapes, solved by time ({result.config.solve_seconds:g} s): the numbers depend on the machine.")
    summary = [f"{n_i}x{n_r}" for (n_i, n_r), origin, _ in result.solves if origin == "summary"]
    if summary:
        text += (f" Of them {', '.join(summary)} have the summary-space policy (dialog/summary.py: the exact belief "
                 "over implicit models, planning on sampled per-slot summary dynamics; solved on a miss in seconds, "
                 "no search trials).")
    if capped:
        text += (f" **Stopped by the time cap: {', '.join(capped)}** — these policies, and so the numbers, may "
                 "differ on another machine.")
    return text


def _mix_text(cfg: ExperimentConfig) -> str:
    parts = []
    for n_i, n_r in cfg.sizes:
        s = cfg.mix(n_i, n_r).shares()
        parts.append(f"|KB| {n_i * n_r + 1}: known {s['known']:.2f}, item {s['item']:.2f}, "
                     f"recipient {s['recipient']:.2f}, both {s['both']:.2f}")
    return "; ".join(parts)


def summary_markdown(result: ExperimentResult, command: str = "") -> str:
    """The Markdown summary: the profile and its differences from the paper, Table 3 (F1) beside the
    paper, the Fig. 8 metrics, then the paper's ordering, paired comparisons and diagnostics
    (:mod:`dialog.experiments.report`)."""
    cfg = result.config
    agg = aggregate(result.records)
    groups = by_size_and_agent(result.records)
    sizes = [n_i * n_r + 1 for n_i, n_r in cfg.sizes]
    label = {a: get_agent(a).display for a in cfg.agents}
    profile = get_profile(cfg.profile)
    lines = [f"# Experiment: profile {profile.name}, {cfg.level} level, {cfg.trials} trials per agent and |KB|, "
             f"{cfg.batches} batches, seed {cfg.seed}", ""]
    if command:
        lines += ["```", command, "```", ""]
    lines += [
        f"Wall time {result.seconds:.1f} s with {result.jobs} process(es) (policies: {result.solve_seconds:.1f} s). "
        f"Goal mix {cfg.goal_mix or 'custom'}: {_mix_text(cfg)}; turn cap {cfg.turn_cap}; user answers "
        f"{'one random number per dialog until the KB grows (the authors’ code’s user, a sensitivity option)' if cfg.user_noise == 'per-dialog' else 'independent draws'}. "
        "Values: mean (std) over batches (distinct seeds per batch; the authors' code reran the same seeds in every batch, so its std is 0).",
        "",
        _solves_text(result),
        "",
        f"Profile `{profile.name}`: {profile.description}. Every agent shares its model, policies and "
        "belief-update rules; only the augmentation trigger differs.",
        "",
    ]
    diffs = differences(profile, dict(cfg.model_overrides), cfg.max_turns)
    if diffs:
        lines += ["| parameter | paper | this run |", "|---|---|---|"]
        lines += [f"| {d.parameter} | {d.paper} | {d.value} |" for d in diffs]
    else:
        lines += ["No parameter differs from the profile `paper` (the authors' experiment code's setting)."]
    if cfg.manager_overrides:
        lines += ["", "Manager parameters set for this run (every agent): "
                  + ", ".join(f"{k} = {v}" for k, v in cfg.manager_overrides) + "."]
    lines += [
        "",
        "## Table 3: F1 of the KB update",
        "",
        "F1: ours, per entity and kind-aware (a wrong kind or entity added is a false positive). Kind-blind F1: "
        "the authors' experiment code's, per trial: needed against added at any point, of any kind. "
        "Paper: Table 3 of the paper (mean and std over its 5 batches; reproduced by no version of the authors' code). "
        "Authors' code: the kind-blind F1 their experiment code gives at 2,000 trials, with independent answers / "
        "as published (one random number per dialog). ± is the 95% t-interval of the mean over this run's batches.",
        "",
        "| Agent | |KB| | F1 (std) | F1 ± 95% | kind-blind F1 (std) | kind-blind F1 ± 95% | paper F1 (std) | "
        "authors' code: independent / published | precision | recall |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for size in sizes:
        for a in cfg.agents:
            m = agg.get((size, a))
            if m is None:
                continue
            paper = PAPER_F1.get(a, {}).get(size)
            ptxt = f"{paper[0]:.2f} ({paper[1]:.3f})" if paper else "–"
            rs = groups.get((size, a), [])
            code = [AUTHORS_CODE_F1[k].get(a, {}).get(size) for k in ("independent", "published")]
            ctxt = " / ".join("–" if c is None else f"{c:.3f}" for c in code) if any(c is not None for c in code) else "–"
            lines.append(f"| {label[a]} | {size} | {_fmt(m['f1'])} | {interval_text(*metric_interval(rs, 'f1'))} | "
                         f"{_fmt(m['f1_any'])} | {interval_text(*metric_interval(rs, 'f1_any'))} | {ptxt} | {ctxt} | "
                         f"{_fmt(m['precision'])} | {_fmt(m['recall'])} |")
    lines += [
        "",
        "## Fig. 8: QA cost, success and reward (and Fig. 6: accuracy and the turn of the update)",
        "",
        "| Agent | |KB| | QA cost | success | reward | turns | accuracy | update turn |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for size in sizes:
        for a in cfg.agents:
            m = agg.get((size, a))
            if m is None:
                continue
            lines.append(
                f"| {label[a]} | {size} | {_fmt(m['qa_cost'])} | {_fmt(m['success'])} | {_fmt(m['reward'])} | "
                f"{_fmt(m['turns'])} | {_fmt(m['accuracy'])} | {_fmt(m['update_turn'])} |"
            )
    tau_of: Callable[[int], float] | None = None
    if profile.cycle == "authors":
        from dialog.experiments.authors import authors_tau_b

        tau_of = authors_tau_b
    lines += summary_sections(result.records, cfg.agents, sizes, lambda a: label[a],
                              dict(cfg.manager_overrides).get("tau_b", profile.manager.tau_b), cfg.seed, tau_of)
    return "\n".join(lines) + "\n"


def _csv_text(records: Sequence[TrialRecord]) -> str:
    rows = [r.to_row() for r in records]
    out = io.StringIO()
    if rows:
        writer = csv.DictWriter(out, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return out.getvalue()


def write_outputs(result: ExperimentResult, out: str | os.PathLike[str], command: str = "",
                  figures: bool = True) -> dict[str, Path]:
    """Write ``results.json``, ``results.csv``, ``summary.md``, ``fig6_accuracy_turn.png`` and
    ``fig8_cost_success_reward.png`` (the figures only with ``figures``)."""
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    agg = aggregate(result.records)
    summary = {
        f"{size}/{agent}": {m: [None if math.isnan(x) else x for x in v] for m, v in metrics.items()}
        for (size, agent), metrics in agg.items()
    }
    payload = {
        "config": result.config.to_json(),
        "command": command,
        "seconds": result.seconds,
        "solve_seconds": result.solve_seconds,
        "jobs": result.jobs,
        "backend": result.config.backend,
        "summary": summary,
        "trials": [r.to_json() for r in result.records],
    }
    paths = {
        "json": root / "results.json",
        "csv": root / "results.csv",
        "summary": root / "summary.md",
        "fig6": root / "fig6_accuracy_turn.png",
        "fig8": root / "fig8_cost_success_reward.png",
    }
    atomic_write(paths["json"], json.dumps(payload, indent=1, sort_keys=True, default=_json_default) + "\n")
    atomic_write(paths["csv"], _csv_text(result.records))
    atomic_write(paths["summary"], summary_markdown(result, command))
    if not figures:
        del paths["fig6"], paths["fig8"]
        return paths
    from dialog.experiments.plots import plot_accuracy_turn, plot_cost_success_reward

    plot_accuracy_turn(result.records, result.config.agents, paths["fig6"])
    plot_cost_success_reward(result.records, result.config.agents, paths["fig8"])
    return paths


def _json_default(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if dataclasses.is_dataclass(value):
        return dataclasses.asdict(value)  # type: ignore[arg-type]
    if isinstance(value, (np.integer, np.floating)):
        return value.item()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")
