"""Thin adapters from the agent to the KB, the lexicon, the parser and the policy cache.

The agent needs a handful of operations from packages that grow beside it; this
module is the one place that knows their exact call shapes, so the agent itself
reads as the paper's loop.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dialog.model import DialogModel
from dialog.pomdp.policy import AlphaVectorPolicy
from kb.request import Request

__all__ = [
    "ENTITY_TYPES",
    "add_word",
    "kb_add",
    "kb_kinds",
    "kb_names",
    "kb_requests",
    "load_grammar",
    "open_kb",
    "solve_policy",
    "tokenize",
]

#: The lexicon type of a new entity of each kind.
ENTITY_TYPES: Mapping[str, str] = {"recipient": "pe", "item": "it"}

def tokenize(text: str) -> tuple[str, ...]:
    """The parser's tokens of ``text``, so a learned word matches what the parser will see."""
    from ccgparse.tokenizer import tokenize as _tokenize

    return tuple(_tokenize(text))


# --------------------------------------------------------------------------- KB


def open_kb(workspace: Path) -> Any:
    """The workspace's :class:`kb.KnowledgeBase` (the shipped domain copied there on first use)."""
    from kb import KnowledgeBase

    return KnowledgeBase(workspace)


def kb_requests(kb: Any) -> tuple[Request, ...]:
    """The valid requests of the KB, ``none`` items as ``None``."""
    out = []
    for r in kb.requests():
        item = None if r.item in (None, "none") else r.item
        out.append(Request(r.task, item, r.recipient))
    return tuple(out)


def kb_add(kb: Any, kind: str, surface: str) -> tuple[str, str]:
    """Add an entity; return its ASP identifier and stored surface form."""
    entity = kb.add_entity(kind, surface)
    return entity.identifier, entity.surface


def kb_names(kb: Any) -> dict[str, str]:
    """``{identifier: surface form}`` of every entity the KB knows."""
    return {e.identifier: e.surface for e in kb.entities()}


def kb_kinds(kb: Any) -> dict[str, str]:
    """``{identifier: kind}`` of every entity the KB knows (``recipient``, ``room`` ...)."""
    return {e.identifier: e.kind for e in kb.entities()}


# --------------------------------------------------------------------------- lexicon


def load_grammar(workspace: Path) -> Any:
    """The workspace's grammar (copied from the shipped lexicon on first use)."""
    from lexicon.grammar import workspace_lexicon

    return workspace_lexicon(workspace)


def add_word(workspace: Path, words: tuple[str, ...], constant: str, type_name: str) -> bool:
    """Insert the lexeme ``words :: constant:type_name`` into the workspace lexicon (atomically).

    Returns whether the lexicon changed (``False``: the same lexeme was already there).
    """
    from lexicon.grammar import workspace_lexicon_dir
    from lexicon.writer import add_lexeme

    return bool(add_lexeme(workspace_lexicon_dir(workspace), list(words), constant, type_name))


# --------------------------------------------------------------------------- policies


def solve_policy(
    model: DialogModel,
    workspace: Path,
    seconds: float,
    warm_start: AlphaVectorPolicy | None = None,
    iterations: int | None = None,
) -> tuple[AlphaVectorPolicy, str]:
    """A policy for ``model``: from the workspace's policy cache, else solved (and cached).

    ``iterations`` bounds the solver's trials (with four times ``seconds`` as the wall-clock cap),
    which makes the policy independent of the machine's speed unless the cap is hit; ``None``:
    only the time limit.
    Returns the policy and where it came from (``"cache"`` or ``"solved in N s"``).
    """
    from dialog.pomdp import POMDP
    from dialog.pomdp.cache import get_or_solve
    from dialog.pomdp.solver import solve

    def run(pomdp: Any, warm_start: AlphaVectorPolicy | None = None) -> Any:
        if iterations is None:
            return solve(pomdp, time_limit=seconds, warm_start=warm_start)
        return solve(pomdp, time_limit=4.0 * seconds, max_iterations=iterations, warm_start=warm_start)

    pomdp = model.pomdp
    if not isinstance(pomdp, POMDP):
        raise ValueError(f"a model of {pomdp.n_states:,} states is implicit: it is planned by the summary policy, not solved")
    result = get_or_solve(pomdp, workspace, run, warm_start)
    return result.policy, result.origin
