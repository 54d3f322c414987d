"""The POMDP toolkit: models, beliefs, file formats, the point-based solver, simulation and the policy cache.

It knows nothing of dialogs: a :class:`POMDP` is states, actions and observations
with sparse transition, observation and reward matrices; :func:`update` is the
Bayes filter; :func:`read_pomdp` / :func:`write_pomdp` speak Cassandra's ``.pomdp``
format and :func:`read_policy` / :func:`write_policy` SARSOP's ``.policy`` XML
(:func:`prune_policy` cuts a large policy to the witnesses of its reachable beliefs for it);
:func:`solve` is a point-based solver with upper and lower bounds (warm starts,
symmetry, counted trials) whose progress :class:`SolveBars` shows on stderr;
:func:`simulate` runs a policy; :func:`get_or_solve` keeps solved policies under
the model's fingerprint (and reads shipped ones, :func:`ship_policy`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from grammars import lazy_face

__all__ = [
    "AlphaVectorPolicy",
    "BeliefError",
    "CachedPolicy",
    "CassandraError",
    "Evaluation",
    "MAX_CELLS",
    "MAX_ENTRIES",
    "POMDP",
    "POMDPError",
    "POMDPFileError",
    "PermutationSymmetry",
    "PolicyFileError",
    "SolveBars",
    "SolveProgress",
    "SolveResult",
    "SolverError",
    "SolverTooLargeError",
    "SymmetryError",
    "cached_policy",
    "detect_symmetry",
    "dumps",
    "dumps_policy",
    "entropy",
    "entropy_fluctuation",
    "extend_policy",
    "get_or_solve",
    "loads",
    "loads_policy",
    "lookahead_action",
    "marginal",
    "policy_path",
    "predict",
    "progress_style",
    "prune_policy",
    "read_policy",
    "read_pomdp",
    "ship_policy",
    "shipped_policy",
    "simulate",
    "solve",
    "stderr_progress",
    "store_policy",
    "uniform",
    "update",
    "write_policy",
    "write_pomdp",
]

#: Where each public name is defined; the module is imported when the name is first read.
_EXPORTS = {
    "AlphaVectorPolicy": "dialog.pomdp.policy",
    "BeliefError": "dialog.pomdp.errors",
    "CachedPolicy": "dialog.pomdp.cache",
    "CassandraError": "dialog.pomdp.errors",
    "Evaluation": "dialog.pomdp.evaluate",
    "MAX_CELLS": "dialog.pomdp.cassandra",
    "MAX_ENTRIES": "dialog.pomdp.cassandra",
    "POMDP": "dialog.pomdp.problem",
    "POMDPError": "dialog.pomdp.errors",
    "POMDPFileError": "dialog.pomdp.errors",
    "PermutationSymmetry": "dialog.pomdp.solver",
    "PolicyFileError": "dialog.pomdp.errors",
    "SolveBars": "dialog.pomdp.progress",
    "SolveProgress": "dialog.pomdp.solver",
    "SolveResult": "dialog.pomdp.solver",
    "SolverError": "dialog.pomdp.errors",
    "SolverTooLargeError": "dialog.pomdp.errors",
    "SymmetryError": "dialog.pomdp.errors",
    "cached_policy": "dialog.pomdp.cache",
    "detect_symmetry": "dialog.pomdp.solver",
    "dumps": "dialog.pomdp.cassandra",
    "dumps_policy": "dialog.pomdp.policyfile",
    "entropy": "dialog.pomdp.belief",
    "entropy_fluctuation": "dialog.pomdp.belief",
    "extend_policy": "dialog.pomdp.solver",
    "get_or_solve": "dialog.pomdp.cache",
    "loads": "dialog.pomdp.cassandra",
    "loads_policy": "dialog.pomdp.policyfile",
    "lookahead_action": "dialog.pomdp.belief",
    "marginal": "dialog.pomdp.belief",
    "policy_path": "dialog.pomdp.cache",
    "predict": "dialog.pomdp.belief",
    "progress_style": "dialog.pomdp.progress",
    "prune_policy": "dialog.pomdp.prune",
    "read_policy": "dialog.pomdp.policyfile",
    "read_pomdp": "dialog.pomdp.cassandra",
    "ship_policy": "dialog.pomdp.cache",
    "shipped_policy": "dialog.pomdp.cache",
    "simulate": "dialog.pomdp.evaluate",
    "solve": "dialog.pomdp.solver",
    "stderr_progress": "dialog.pomdp.solver",
    "store_policy": "dialog.pomdp.cache",
    "uniform": "dialog.pomdp.belief",
    "update": "dialog.pomdp.belief",
    "write_policy": "dialog.pomdp.policyfile",
    "write_pomdp": "dialog.pomdp.cassandra",
}

__getattr__, __dir__ = lazy_face(__name__, _EXPORTS)

if TYPE_CHECKING:  # the names as type checkers and editors see them
    from dialog.pomdp.belief import entropy, entropy_fluctuation, lookahead_action, marginal, predict, uniform, update
    from dialog.pomdp.cache import CachedPolicy, cached_policy, get_or_solve, policy_path, ship_policy, shipped_policy, store_policy
    from dialog.pomdp.cassandra import MAX_CELLS, MAX_ENTRIES, dumps, loads, read_pomdp, write_pomdp
    from dialog.pomdp.errors import BeliefError, CassandraError, POMDPError, POMDPFileError, PolicyFileError, SolverError, SolverTooLargeError, SymmetryError
    from dialog.pomdp.evaluate import Evaluation, simulate
    from dialog.pomdp.policy import AlphaVectorPolicy
    from dialog.pomdp.policyfile import dumps_policy, loads_policy, read_policy, write_policy
    from dialog.pomdp.problem import POMDP
    from dialog.pomdp.progress import SolveBars, progress_style
    from dialog.pomdp.prune import prune_policy
    from dialog.pomdp.solver import PermutationSymmetry, SolveProgress, SolveResult, detect_symmetry, extend_policy, solve, stderr_progress
