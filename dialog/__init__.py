"""dialog: the dual-track POMDP dialog agent, with its POMDP toolkit, experiments and commands.

The package has three sub-packages and the agent itself:

* :mod:`dialog.pomdp` — the general POMDP toolkit (models, beliefs, file formats, the
  solver, simulation, the policy cache); it knows nothing of dialogs;
* the agent, at this level — the dialog and knowledge models built from the KB
  (:func:`build_dialog_model`, :func:`build_knowledge_model`), the paper's Algorithm 1
  (:class:`DialogManager`), reading utterances (:func:`interpret`), sentences
  (:class:`Templates`), learning from confirmed dialogs, and the :class:`Agent` that joins
  them to the parser, the KB and the lexicon;
* :mod:`dialog.experiments` — simulated users, the agents compared, metrics, the runner;
* :mod:`dialog.cli` — the ``ccgdialog`` command.

Imports run one way: ``pomdp`` imports nothing of ours, the agent imports ``pomdp`` (and
ccgparse, lexicon, kb), experiments import the agent, and the commands import everything.
The names below are imported on first use, so ``import dialog`` is cheap.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from grammars import lazy_face

__all__ = [
    "Agent",
    "AgentError",
    "AgentParams",
    "AlphaVectorPolicy",
    "Ask",
    "Augment",
    "BeliefError",
    "CachedPolicy",
    "CassandraError",
    "DialogAction",
    "DialogError",
    "DialogFileError",
    "DialogManager",
    "DialogModel",
    "DialogObservation",
    "Evaluation",
    "Interpretation",
    "KnowledgeModel",
    "Learned",
    "ManagerError",
    "ManagerParams",
    "ModelParams",
    "ModelParamsError",
    "NLGError",
    "Observation",
    "POMDP",
    "POMDPError",
    "PermutationSymmetry",
    "PolicyFileError",
    "Report",
    "Response",
    "Reword",
    "SLOTS",
    "SolveProgress",
    "SolveResult",
    "SolverError",
    "Stop",
    "SymmetryError",
    "Templates",
    "UNKNOWN",
    "add_entity",
    "add_role",
    "build_dialog_model",
    "build_knowledge_model",
    "detect_symmetry",
    "dialog_symmetry",
    "entropy",
    "entropy_fluctuation",
    "extend_policy",
    "get_or_solve",
    "interpret",
    "learn_from_dialog",
    "load_params",
    "lookahead_action",
    "open_kb",
    "read_policy",
    "read_pomdp",
    "simulate",
    "solve",
    "synthetic_requests",
    "transfer_belief",
    "uniform",
    "update",
    "write_policy",
    "write_pomdp",
]

#: Where each public name is defined; the module is imported when the name is first read.
_EXPORTS = {
    "Agent": "dialog.agent",
    "AgentError": "dialog.agent",
    "AgentParams": "dialog.agent",
    "AlphaVectorPolicy": "dialog.pomdp",
    "Ask": "dialog.manager",
    "Augment": "dialog.manager",
    "BeliefError": "dialog.pomdp",
    "CachedPolicy": "dialog.pomdp",
    "CassandraError": "dialog.pomdp",
    "DialogAction": "dialog.model",
    "DialogError": "dialog.errors",
    "DialogFileError": "dialog.errors",
    "DialogManager": "dialog.manager",
    "DialogModel": "dialog.model",
    "DialogObservation": "dialog.model",
    "Evaluation": "dialog.pomdp",
    "Interpretation": "dialog.observe",
    "KnowledgeModel": "dialog.model",
    "Learned": "dialog.agent",
    "ManagerError": "dialog.manager",
    "ManagerParams": "dialog.manager",
    "ModelParams": "dialog.model",
    "ModelParamsError": "dialog.errors",
    "NLGError": "dialog.nlg",
    "Observation": "dialog.manager",
    "POMDP": "dialog.pomdp",
    "POMDPError": "dialog.pomdp",
    "PermutationSymmetry": "dialog.pomdp",
    "PolicyFileError": "dialog.pomdp",
    "Report": "dialog.manager",
    "Response": "dialog.agent",
    "Reword": "dialog.manager",
    "SLOTS": "dialog.model",
    "SolveProgress": "dialog.pomdp",
    "SolveResult": "dialog.pomdp",
    "SolverError": "dialog.pomdp",
    "Stop": "dialog.manager",
    "SymmetryError": "dialog.pomdp",
    "Templates": "dialog.nlg",
    "UNKNOWN": "dialog.model",
    "add_entity": "dialog.growth",
    "add_role": "dialog.growth",
    "build_dialog_model": "dialog.model",
    "build_knowledge_model": "dialog.model",
    "detect_symmetry": "dialog.pomdp",
    "dialog_symmetry": "dialog.model",
    "entropy": "dialog.pomdp",
    "entropy_fluctuation": "dialog.pomdp",
    "extend_policy": "dialog.pomdp",
    "get_or_solve": "dialog.pomdp",
    "interpret": "dialog.observe",
    "learn_from_dialog": "dialog.learning",
    "load_params": "dialog.model",
    "lookahead_action": "dialog.pomdp",
    "open_kb": "dialog.growth",
    "read_policy": "dialog.pomdp",
    "read_pomdp": "dialog.pomdp",
    "simulate": "dialog.pomdp",
    "solve": "dialog.pomdp",
    "synthetic_requests": "dialog.model",
    "transfer_belief": "dialog.model",
    "uniform": "dialog.pomdp",
    "update": "dialog.pomdp",
    "write_policy": "dialog.pomdp",
    "write_pomdp": "dialog.pomdp",
}

__getattr__, __dir__ = lazy_face(__name__, _EXPORTS)

if TYPE_CHECKING:  # the names as type checkers and editors see them
    from dialog.growth import add_entity, add_role, open_kb
    from dialog.agent import Agent, AgentError, AgentParams, Learned, Response
    from dialog.errors import DialogError, DialogFileError, ModelParamsError
    from dialog.learning import learn_from_dialog
    from dialog.manager import Ask, Augment, DialogManager, ManagerError, ManagerParams, Observation, Report, Reword, Stop
    from dialog.model import DialogAction, DialogModel, DialogObservation, KnowledgeModel, ModelParams, SLOTS, UNKNOWN, build_dialog_model, build_knowledge_model, dialog_symmetry, load_params, synthetic_requests, transfer_belief
    from dialog.nlg import NLGError, Templates
    from dialog.observe import Interpretation, interpret
    from dialog.pomdp import AlphaVectorPolicy, BeliefError, CachedPolicy, CassandraError, Evaluation, POMDP, POMDPError, PermutationSymmetry, PolicyFileError, SolveProgress, SolveResult, SolverError, SymmetryError, detect_symmetry, entropy, entropy_fluctuation, extend_policy, get_or_solve, lookahead_action, read_policy, read_pomdp, simulate, solve, uniform, update, write_policy, write_pomdp
