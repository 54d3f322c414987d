"""A small scripted user for ``ccgdialog chat --demo`` and the story tests.

It wants one request and answers every question about it truthfully in plain
words, the way a person would type them; it does not need to know what the
robot knows (the robot must find out that a name is new to it).
"""

from __future__ import annotations

from dataclasses import dataclass

from dialog.agent import AliasQuestion, ReportCheck, SpeakerQuestion, SpellingCheck, WordCheck
from dialog.manager import Ask, Augment, Decision, Reword

__all__ = ["ScriptedUser"]


@dataclass(frozen=True, slots=True)
class ScriptedUser:
    """A user whose goal is ``<task, item, recipient>``, with names as the user writes them.

    ``item`` and ``recipient`` are the user's words (e.g. ``"coffee"``, ``"Nate"``); the robot's
    identifiers are compared case-insensitively with them. ``speaker`` is who the user is
    (default: the recipient), said when the robot asks "Who are you?".
    """

    task: str = "delivery"
    item: str | None = "coffee"
    recipient: str = "Nate"
    speaker: str | None = None

    def _is(self, slot: str, value: str | None) -> bool:
        goal = getattr(self, slot)
        if goal is None or value is None:
            return goal is None and value is None
        return goal.lower().replace(" ", "_") == value.lower()

    def request(self) -> str:
        """The whole request in one sentence."""
        if self.task == "guidance" or self.item is None:
            return f"Please take me to {self.recipient}."
        return f"Please bring a {self.item} to {self.recipient}."

    def answer(self, decision: Decision | SpeakerQuestion | ReportCheck | AliasQuestion | SpellingCheck | WordCheck) -> str:
        """The user's reply to the robot's ``decision`` ("Is that right?": yes only for its own request)."""
        if isinstance(decision, ReportCheck):
            r = decision.request
            right = r.task == self.task and self._is("item", r.item) and self._is("recipient", r.recipient)
            return "yes" if right else "no"
        if isinstance(decision, SpeakerQuestion):
            return f"I am {self.speaker or self.recipient}."
        if isinstance(decision, SpellingCheck):  # a spelling read back: yes when it is the name's
            name = self.recipient if decision.augment.kind == "recipient" else (self.item or "")
            return "yes" if decision.name == name.lower() else "no"
        if isinstance(decision, Reword):
            return self.request()
        if isinstance(decision, Augment):
            name = self.recipient if decision.kind == "recipient" else (self.item or "")
            return f"It is {name}." if decision.kind == "item" else f"Their name is {name}."
        if isinstance(decision, Ask):
            if decision.kind == "ask":
                if decision.slot == "task":
                    return self.request()
                if decision.slot == "item":
                    return f"a {self.item}" if self.item else "nothing"
                return f"it is for {self.recipient}"
            return "yes" if self._is(decision.slot, decision.value) else "no"
        return ""
