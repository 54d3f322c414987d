"""A scripted person for the service's tests and load benchmark: answers by the robot's move.

Over HTTP a client sees the robot's line and its move (the ``action`` of a turn reply:
``"reword"``, ``"ask-item"``, ``"confirm-recipient-bob"``, ``"augment-recipient"``,
``"report-delivery-coffee-nate"`` ...), not the agent's pending decision; this person answers
from the move the way :class:`dialog.experiments.ScriptedUser` answers the decision.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ScriptedPerson"]


def _ident(name: str | None) -> str | None:
    return None if name is None else name.strip().lower().replace(" ", "_")


@dataclass(frozen=True, slots=True)
class ScriptedPerson:
    """A person who wants ``task`` of ``item`` for ``recipient`` (names as they would type them)."""

    task: str = "delivery"
    item: str | None = "coffee"
    recipient: str = "Nate"

    def request(self) -> str:
        """The whole request in one sentence."""
        if self.item is None:
            return f"Please take me to {self.recipient}."
        return f"Please bring a {self.item} to {self.recipient}."

    def wants(self, slot: str, value: str) -> bool:
        """Whether ``value`` (a KB identifier, ``none`` for no item) is what this person wants in ``slot``."""
        goal = {"task": self.task, "item": _ident(self.item) or "none", "recipient": _ident(self.recipient)}[slot]
        return value.lower() == goal

    def answer(self, action: str | None, done: bool = False) -> str:
        """The reply to the robot's move ``action`` (``done``: nothing more to say)."""
        action = action or "reword"
        if action.startswith("report-"):
            task, item, recipient = (action[len("report-"):].split("-", 2) + ["", ""])[:3]
            right = self.wants("task", task) and self.wants("item", item) and self.wants("recipient", recipient)
            return "yes" if right else "no"
        if action.startswith("confirm-"):
            _, slot, value = action.split("-", 2)
            return "yes" if slot in ("task", "item", "recipient") and self.wants(slot, value) else "no"
        if action == "augment-recipient":
            return f"Their name is {self.recipient}."
        if action == "augment-item":
            return f"It is {self.item or 'nothing'}."
        if action == "ask-speaker":
            return f"I am {self.recipient}."
        if action == "ask-item":
            return f"a {self.item}" if self.item else "nothing"
        if action == "ask-recipient":
            return f"it is for {self.recipient}"
        return self.request()
