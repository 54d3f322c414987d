"""The robot's knowledge base: an Answer Set Prolog program run by clingo.

The knowledge base (KB) is the single source of truth for what the robot knows.
*Entities* have a kind (``task``, ``item``, ``recipient`` — people — and
``room``), an ASP identifier and a surface form: ``recipient(nate).
name(nate, "Nate").`` *Tasks are data*: facts say whether a task carries an
item (``carries_item(delivery).``) and where it goes
(``destination_kind(navigation, room).``), and one general rule in ASP derives
the valid requests ``request(TASK, ITEM, DESTINATION)`` from them (a
:class:`TaskSpec` per task); the dialog's POMDP state space is built from
:meth:`KnowledgeBase.requests`, and :meth:`KnowledgeBase.validate` says why a
request is not valid. A :class:`Role` names a person another way
(``role(bob, lab_supervisor).``, "the lab supervisor"). The program is
the ``.lp`` files of a workspace's ``kb/`` directory: the shipped default
domain copied there on first use, and any files of the user's own.
:meth:`KnowledgeBase.add_entity` turns any text into a safe identifier and a
quoted string (no name can inject a rule, see :mod:`kb.names`), and refuses what is
no name at all ("yes", "i don't know", "bye", "to": :func:`is_refused_name`) and a
name it already has (unless a second entity is asked for); every change is
checked by clingo, written atomically under the workspace lock, and grounded
incrementally where the rules allow. Only this package imports clingo.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from grammars import lazy_face

__all__ = [
    "ConstraintViolation",
    "DuplicateNameError",
    "Entity",
    "GroundingTimeout",
    "Identifier",
    "KBEncodingError",
    "KBError",
    "KBLockTimeout",
    "KBSyntaxError",
    "KINDS",
    "KnowledgeBase",
    "MAX_NAME_LENGTH",
    "NotEditableError",
    "Request",
    "Role",
    "SolvingTimeout",
    "TaskSpec",
    "Term",
    "UnknownEntityError",
    "UnknownKindError",
    "UnsafeNameError",
    "UnsatisfiableError",
    "Validation",
    "Value",
    "entity_key",
    "entity_undo",
    "is_refused_name",
    "make_identifier",
    "name_key",
    "normalize_role_phrase",
    "normalize_surface",
    "unconfirmed_entities",
]

#: Where each public name is defined; the module is imported when the name is first read, so
#: ``import kb.errors`` (and ``ccgdialog --help``) does not load clingo.
_EXPORTS = {
    "ConstraintViolation": "kb.errors",
    "DuplicateNameError": "kb.errors",
    "Entity": "kb.entity",
    "GroundingTimeout": "kb.errors",
    "Identifier": "kb.terms",
    "KBEncodingError": "kb.errors",
    "KBError": "kb.errors",
    "KBLockTimeout": "kb.errors",
    "KBSyntaxError": "kb.errors",
    "KINDS": "kb.entity",
    "KnowledgeBase": "kb.knowledge",
    "MAX_NAME_LENGTH": "kb.names",
    "NotEditableError": "kb.errors",
    "Request": "kb.request",
    "Role": "kb.role",
    "SolvingTimeout": "kb.errors",
    "TaskSpec": "kb.role",
    "Term": "kb.terms",
    "UnknownEntityError": "kb.errors",
    "UnknownKindError": "kb.errors",
    "UnsafeNameError": "kb.errors",
    "UnsatisfiableError": "kb.errors",
    "Validation": "kb.validation",
    "Value": "kb.terms",
    "entity_key": "kb._store",
    "entity_undo": "kb._store",
    "is_refused_name": "kb.names",
    "make_identifier": "kb.names",
    "name_key": "kb.names",
    "normalize_role_phrase": "kb.names",
    "normalize_surface": "kb.names",
    "unconfirmed_entities": "kb._store",
}


__getattr__, __dir__ = lazy_face(__name__, _EXPORTS)


if TYPE_CHECKING:  # the names as type checkers and editors see them
    from kb.entity import KINDS, Entity
    from kb.errors import (
        ConstraintViolation,
        DuplicateNameError,
        GroundingTimeout,
        KBEncodingError,
        KBError,
        KBLockTimeout,
        KBSyntaxError,
        NotEditableError,
        SolvingTimeout,
        UnknownEntityError,
        UnknownKindError,
        UnsafeNameError,
        UnsatisfiableError,
    )
    from kb._store import entity_key, entity_undo, unconfirmed_entities
    from kb.knowledge import KnowledgeBase
    from kb.names import MAX_NAME_LENGTH, is_refused_name, make_identifier, normalize_role_phrase, normalize_surface
    from kb.request import Request
    from kb.role import Role, TaskSpec
    from kb.terms import Identifier, Term, Value
    from kb.validation import Validation
