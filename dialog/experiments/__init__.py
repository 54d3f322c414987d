"""Experiments: simulated users, the agent registry, metrics, the experiment runner, plots and the learning experiment.

:class:`ObservationUser` and :class:`LanguageUser` answer the robot's questions
about a sampled :class:`Goal`; :func:`get_agent` names the agents compared (the
dual track and the paper's baselines); :func:`run_experiment` runs seeded trials
over KB sizes and :func:`write_outputs` writes JSON, CSV, a summary and the plots;
:func:`compare_agents` compares two agents on the same trials (McNemar, paired bootstrap);
:func:`fuzz_dialog` runs the manager against a user who answers at random (every dialog must end);
:func:`run_sweep` runs a grid of experiments and :func:`write_sweep` compares them; with
``ExperimentConfig(backend="ray")`` (:func:`run_on_ray`) the trials run on a Ray cluster and give the
same records."""

from __future__ import annotations

from typing import TYPE_CHECKING

from grammars import lazy_face

__all__ = [
    "ALL",
    "AUTHORS_CODE_F1",
    "AgentSpec",
    "Checkpoint",
    "Difference",
    "Domain",
    "ExperimentConfig",
    "ExperimentResult",
    "F1Difference",
    "FuzzOutcome",
    "GOAL_MIXES",
    "Goal",
    "GoalMix",
    "KNOWN_ITEMS",
    "KNOWN_RECIPIENTS",
    "LanguageUser",
    "METRICS",
    "McNemar",
    "ModelCache",
    "NoiseModel",
    "OURS",
    "ObservationUser",
    "PAPER_F1",
    "PROFILES",
    "PairedComparison",
    "PerDialogUser",
    "Profile",
    "RayMissingError",
    "ScriptedUser",
    "SimUser",
    "SweepError",
    "SweepPoint",
    "SweepSpec",
    "TrialRecord",
    "UNKNOWN_ITEMS",
    "UNKNOWN_RECIPIENTS",
    "accurate",
    "agent_names",
    "aggregate",
    "authors_entropy_threshold",
    "authors_tau_b",
    "batch_summary",
    "bootstrap_f1_difference",
    "by_size_and_agent",
    "compare_agents",
    "differences",
    "f1_score",
    "fixed_turns",
    "fuzz_dialog",
    "get_agent",
    "get_profile",
    "goal_mix",
    "interval_text",
    "kind_blind_counts",
    "load_sweep",
    "make_users",
    "mcnemar",
    "mean_interval",
    "mean_std",
    "metric_interval",
    "ordering_verdict",
    "parse_kb_sizes",
    "plot_accuracy_turn",
    "plot_cost_success_reward",
    "plot_sweep_heatmap",
    "plot_sweep_lines",
    "register_agent",
    "resolve_agents",
    "run_authors_trial",
    "run_experiment",
    "run_on_ray",
    "run_sweep",
    "run_trial",
    "sample_goal",
    "success",
    "summarize",
    "summary_markdown",
    "summary_sections",
    "sweep_spec",
    "update_counts",
    "update_turn",
    "write_outputs",
    "write_sweep",
]

#: Where each public name is defined; the module is imported when the name is first read.
_EXPORTS = {
    "ALL": "dialog.experiments.agents",
    "AUTHORS_CODE_F1": "dialog.experiments.runner",
    "AgentSpec": "dialog.experiments.agents",
    "Checkpoint": "dialog.experiments.learning",
    "Difference": "dialog.experiments.profiles",
    "Domain": "dialog.experiments.simulate",
    "ExperimentConfig": "dialog.experiments.runner",
    "ExperimentResult": "dialog.experiments.runner",
    "F1Difference": "dialog.experiments.stats",
    "FuzzOutcome": "dialog.experiments.fuzz",
    "GOAL_MIXES": "dialog.experiments.simulate",
    "Goal": "dialog.experiments.simulate",
    "GoalMix": "dialog.experiments.simulate",
    "KNOWN_ITEMS": "dialog.experiments.simulate",
    "KNOWN_RECIPIENTS": "dialog.experiments.simulate",
    "LanguageUser": "dialog.experiments.simulate",
    "METRICS": "dialog.experiments.metrics",
    "McNemar": "dialog.experiments.stats",
    "ModelCache": "dialog.experiments.runner",
    "NoiseModel": "dialog.experiments.simulate",
    "OURS": "dialog.experiments.agents",
    "ObservationUser": "dialog.experiments.simulate",
    "PAPER_F1": "dialog.experiments.runner",
    "PROFILES": "dialog.experiments.profiles",
    "PairedComparison": "dialog.experiments.stats",
    "PerDialogUser": "dialog.experiments.simulate",
    "Profile": "dialog.experiments.profiles",
    "RayMissingError": "dialog.experiments.cluster",
    "ScriptedUser": "dialog.experiments.demo",
    "SimUser": "dialog.experiments.learning",
    "SweepError": "dialog.experiments.sweep",
    "SweepPoint": "dialog.experiments.sweep",
    "SweepSpec": "dialog.experiments.sweep",
    "TrialRecord": "dialog.experiments.metrics",
    "UNKNOWN_ITEMS": "dialog.experiments.simulate",
    "UNKNOWN_RECIPIENTS": "dialog.experiments.simulate",
    "accurate": "dialog.experiments.metrics",
    "agent_names": "dialog.experiments.agents",
    "aggregate": "dialog.experiments.runner",
    "authors_entropy_threshold": "dialog.experiments.authors",
    "authors_tau_b": "dialog.experiments.authors",
    "batch_summary": "dialog.experiments.metrics",
    "bootstrap_f1_difference": "dialog.experiments.stats",
    "by_size_and_agent": "dialog.experiments.metrics",
    "compare_agents": "dialog.experiments.stats",
    "differences": "dialog.experiments.profiles",
    "f1_score": "dialog.experiments.metrics",
    "fixed_turns": "dialog.experiments.agents",
    "fuzz_dialog": "dialog.experiments.fuzz",
    "get_agent": "dialog.experiments.agents",
    "get_profile": "dialog.experiments.profiles",
    "goal_mix": "dialog.experiments.simulate",
    "interval_text": "dialog.experiments.report",
    "kind_blind_counts": "dialog.experiments.metrics",
    "load_sweep": "dialog.experiments.sweep",
    "make_users": "dialog.experiments.learning",
    "mcnemar": "dialog.experiments.stats",
    "mean_interval": "dialog.experiments.stats",
    "mean_std": "dialog.experiments.metrics",
    "metric_interval": "dialog.experiments.report",
    "ordering_verdict": "dialog.experiments.report",
    "parse_kb_sizes": "dialog.experiments.runner",
    "plot_accuracy_turn": "dialog.experiments.plots",
    "plot_cost_success_reward": "dialog.experiments.plots",
    "plot_sweep_heatmap": "dialog.experiments.plots",
    "plot_sweep_lines": "dialog.experiments.plots",
    "register_agent": "dialog.experiments.agents",
    "resolve_agents": "dialog.experiments.agents",
    "run_authors_trial": "dialog.experiments.authors",
    "run_experiment": "dialog.experiments.runner",
    "run_on_ray": "dialog.experiments.cluster",
    "run_sweep": "dialog.experiments.sweep",
    "run_trial": "dialog.experiments.runner",
    "sample_goal": "dialog.experiments.simulate",
    "success": "dialog.experiments.metrics",
    "summarize": "dialog.experiments.metrics",
    "summary_markdown": "dialog.experiments.runner",
    "summary_sections": "dialog.experiments.report",
    "sweep_spec": "dialog.experiments.sweep",
    "update_counts": "dialog.experiments.metrics",
    "update_turn": "dialog.experiments.metrics",
    "write_outputs": "dialog.experiments.runner",
    "write_sweep": "dialog.experiments.sweep",
}

__getattr__, __dir__ = lazy_face(__name__, _EXPORTS)

if TYPE_CHECKING:  # the names as type checkers and editors see them
    from dialog.experiments.agents import ALL, AgentSpec, OURS, agent_names, fixed_turns, get_agent, register_agent, resolve_agents
    from dialog.experiments.demo import ScriptedUser
    from dialog.experiments.fuzz import FuzzOutcome, fuzz_dialog
    from dialog.experiments.learning import Checkpoint, SimUser, make_users
    from dialog.experiments.authors import authors_entropy_threshold, authors_tau_b, run_authors_trial
    from dialog.experiments.metrics import METRICS, TrialRecord, accurate, kind_blind_counts, batch_summary, by_size_and_agent, f1_score, mean_std, success, summarize, update_counts, update_turn
    from dialog.experiments.plots import plot_accuracy_turn, plot_cost_success_reward, plot_sweep_heatmap, plot_sweep_lines
    from dialog.experiments.cluster import RayMissingError, run_on_ray
    from dialog.experiments.sweep import SweepError, SweepPoint, SweepSpec, load_sweep, run_sweep, sweep_spec, write_sweep
    from dialog.experiments.runner import run_experiment, ExperimentConfig, ExperimentResult, ModelCache, AUTHORS_CODE_F1, PAPER_F1, aggregate, parse_kb_sizes, run_trial, summary_markdown, write_outputs
    from dialog.experiments.stats import F1Difference, McNemar, PairedComparison, bootstrap_f1_difference, compare_agents, mcnemar, mean_interval
    from dialog.experiments.profiles import PROFILES, Difference, Profile, differences, get_profile
    from dialog.experiments.report import interval_text, metric_interval, ordering_verdict, summary_sections
    from dialog.experiments.simulate import GOAL_MIXES, GoalMix, goal_mix, Domain, Goal, KNOWN_ITEMS, KNOWN_RECIPIENTS, LanguageUser, NoiseModel, ObservationUser, PerDialogUser, UNKNOWN_ITEMS, UNKNOWN_RECIPIENTS, sample_goal
