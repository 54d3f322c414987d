"""POMDP dialog management: models from the KB, solving, belief tracking and the dual-track agent."""

from dialog.belief import entropy, entropy_fluctuation, lookahead_action, uniform, update
from dialog.cache import CachedPolicy, get_or_solve
from dialog.cassandra import read_pomdp, write_pomdp
from dialog.errors import BeliefError, CassandraError, DialogError, DialogFileError, ModelParamsError, PolicyFileError
from dialog.model import (
    UNKNOWN,
    DialogAction,
    DialogModel,
    DialogObservation,
    KnowledgeModel,
    ModelParams,
    build_dialog_model,
    build_knowledge_model,
    load_params,
    synthetic_requests,
    transfer_belief,
)
from dialog.policy import AlphaVectorPolicy
from dialog.policyfile import read_policy, write_policy
from dialog.pomdp import POMDP, POMDPError
from dialog.evaluate import Evaluation, simulate
from dialog.solver import (
    PermutationSymmetry,
    SolveProgress,
    SolveResult,
    SolverError,
    SymmetryError,
    detect_symmetry,
    dialog_symmetry,
    extend_policy,
    solve,
)
from dialog.manager import Ask, Augment, DialogManager, ManagerParams, Observation, Report, Reword, Stop
from dialog.agent import Agent, AgentParams, Learned, Response

__all__ = [
    "Agent",
    "AgentParams",
    "AlphaVectorPolicy",
    "Ask",
    "Augment",
    "DialogManager",
    "Learned",
    "ManagerParams",
    "Observation",
    "Report",
    "Response",
    "Reword",
    "Stop",
    "BeliefError",
    "build_dialog_model",
    "build_knowledge_model",
    "CachedPolicy",
    "CassandraError",
    "DialogAction",
    "DialogError",
    "DialogFileError",
    "DialogModel",
    "DialogObservation",
    "entropy",
    "entropy_fluctuation",
    "get_or_solve",
    "KnowledgeModel",
    "load_params",
    "lookahead_action",
    "ModelParams",
    "ModelParamsError",
    "PolicyFileError",
    "POMDP",
    "POMDPError",
    "read_policy",
    "read_pomdp",
    "synthetic_requests",
    "transfer_belief",
    "uniform",
    "UNKNOWN",
    "update",
    "write_policy",
    "write_pomdp",
    "Evaluation",
    "PermutationSymmetry",
    "SolveProgress",
    "SolveResult",
    "SolverError",
    "SymmetryError",
    "detect_symmetry",
    "dialog_symmetry",
    "extend_policy",
    "simulate",
    "solve",
]
