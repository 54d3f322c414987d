"""Roles: other ways to name a person ("the lab supervisor" is Bob), and what a task takes."""

from __future__ import annotations

from dataclasses import dataclass

from kb.names import quote_string

__all__ = ["Role", "TaskSpec"]


@dataclass(frozen=True, slots=True, order=True)
class Role:
    """``person`` is also called by ``phrase``; ``identifier`` is the role's ASP constant.

    In the program a role is two facts, ``role(bob, lab_supervisor). name(lab_supervisor,
    "lab supervisor").``; several people may share a role (one line each, same identifier
    and phrase). The phrase is a role phrase (:func:`kb.names.normalize_role_phrase`).

    >>> Role("bob", "lab_supervisor", "lab supervisor").facts()
    'role(bob, lab_supervisor). name(lab_supervisor, "lab supervisor").'
    """

    person: str
    identifier: str
    phrase: str

    def facts(self) -> str:
        """The role's two ASP facts on one line, the phrase quoted and escaped."""
        return f"role({self.person}, {self.identifier}). name({self.identifier}, {quote_string(self.phrase)})."


@dataclass(frozen=True, slots=True)
class TaskSpec:
    """What the program says a task takes: an item or not, and the kinds of its destinations.

    ``carries_item`` is the fact ``carries_item(TASK)``; ``destination_kinds`` are the ``K`` of
    ``destination_kind(TASK, K)``, sorted (``recipient`` for people, ``room`` for rooms).

    >>> TaskSpec("navigation", False, ("recipient", "room")).describe()
    'navigation: no item; to a recipient or room'
    """

    task: str
    carries_item: bool
    destination_kinds: tuple[str, ...]

    def describe(self) -> str:
        """One line for people: ``delivery: an item; to a recipient or room``."""
        item = "an item" if self.carries_item else "no item"
        if not self.destination_kinds:
            where = "no destination kind (no destination_kind/2 fact: no request)"
        else:
            where = "to a " + " or ".join(self.destination_kinds)
        return f"{self.task}: {item}; {where}"
