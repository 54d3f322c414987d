"""Whether a knowledge base allows the robot to run: at least one request.

The dialog's state space is the KB's requests (:meth:`kb.KnowledgeBase.requests`); with none there
is nothing to ask about and no dialog model to build. A workspace gets there by an emptied
``domain.lp``, a user file that removes every task or person, or rules that exclude every
request. :func:`no_request_reason` says which, in words a person can act on, and
:func:`require_requests` raises :class:`NoRequestsError` with it.

>>> from kb import KnowledgeBase
>>> no_request_reason(KnowledgeBase.in_memory()) is None
True
>>> print(no_request_reason(KnowledgeBase.in_memory({"domain.lp": "item(coffee). name(coffee, \\"coffee\\")."})))
it has no task (add one with: ccgdialog kb add task NAME, and its facts, see docs/tasks.md)
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from kb.errors import KBError

if TYPE_CHECKING:
    from kb.knowledge import KnowledgeBase

__all__ = ["NoRequestsError", "no_request_reason", "require_requests"]

#: How a person calls the entities of each kind a task may go to.
_KIND_WORDS = {"recipient": "person", "room": "room", "item": "item", "task": "task"}


class NoRequestsError(KBError, ValueError):
    """The knowledge base allows no request, so no dialog can be planned on it."""


def no_request_reason(kb: KnowledgeBase) -> str | None:
    """Why ``kb`` allows no request, or ``None`` when it allows at least one.

    The first reason that holds of: no task; no task with a destination (``destination_kind/2``);
    no entity of any kind the tasks go to; every task carries an item and there is none; else
    rules of the KB exclude every combination (``excluded/3`` or a rule of a user file).
    """
    counts = kb.counts()
    if counts["requests"] > 0:
        return None
    if counts["task"] == 0:
        return "it has no task (add one with: ccgdialog kb add task NAME, and its facts, see docs/tasks.md)"
    specs = kb.task_specs()
    going = [spec for spec in specs if spec.destination_kinds]
    if not going:
        return ("no task has a destination_kind/2 fact, so no task goes anywhere "
                "(e.g. destination_kind(delivery, recipient). in an .lp file, see docs/tasks.md)")
    kinds = sorted({kind for spec in going for kind in spec.destination_kinds})
    if all(counts.get(kind, 0) == 0 for kind in kinds):
        wanted = " or ".join(_KIND_WORDS.get(kind, kind) for kind in kinds)
        return f"it has no {wanted} for a task to go to (add one with: ccgdialog kb add {kinds[0]} NAME)"
    reachable = [spec for spec in going if any(counts.get(kind, 0) for kind in spec.destination_kinds)]
    if all(spec.carries_item for spec in reachable) and counts["item"] == 0:
        return "it has no item, and every task that can go somewhere carries one (add one with: ccgdialog kb add item NAME)"
    return "its rules exclude every request (see excluded/3 and the rules of your own .lp files)"


def require_requests(kb: KnowledgeBase) -> None:
    """Raise :class:`NoRequestsError` (``WORKSPACE/kb: ...``) when ``kb`` allows no request.

    Raises:
        NoRequestsError: with :func:`no_request_reason`'s words, and where the KB lives.
    """
    reason = no_request_reason(kb)
    if reason is None:
        return
    where = f"{kb.workspace}/kb" if kb.workspace is not None else "the knowledge base"
    raise NoRequestsError(f"{where}: the knowledge base allows no request, so the robot cannot run: {reason}")
