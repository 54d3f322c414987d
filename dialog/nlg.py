"""Language out: the robot's questions and reports, from templates in ``grammars/default/nlg.yaml``.

:class:`Templates` renders a manager :class:`~dialog.manager.Decision` as a line
of text. Entity names come from a ``{identifier: surface name}`` mapping (the
KB's surface forms, e.g. ``nate -> "Nate"``); an identifier without one is said
as it is. A workspace may override any template in ``WORKSPACE/nlg.yaml``.

>>> t = Templates.load()
>>> from kb.request import Request
>>> from dialog.manager import Report
>>> t.report(Request("delivery", "coffee", "nate"))
'I will bring coffee to nate.'
"""

from __future__ import annotations

import os
import string
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


from dialog._yaml import read_yaml
from dialog.errors import DialogError
from dialog.manager import Ask, Augment, Decision, Report, Reword, Stop
from grammars import domain_file
from kb.request import Request

__all__ = ["NLGError", "Templates"]


class NLGError(DialogError, ValueError):
    """A template file that cannot be read, or a template with an unknown placeholder."""


_PLACEHOLDERS = {"task", "item", "recipient", "name", "kind_noun", "turns", "max_words"}


def _merge(base: dict[str, Any], extra: Mapping[str, Any], origin: str) -> None:
    for key, value in extra.items():
        if key not in base:
            raise NLGError(f"{origin}: unknown template {key!r} (known: {', '.join(sorted(base))})")
        if isinstance(base[key], dict):
            if not isinstance(value, Mapping):
                raise NLGError(f"{origin}: template {key!r} must be a mapping")
            for sub, text in value.items():
                base[key][str(sub)] = str(text)
        else:
            base[key] = str(value)


def _check(data: Mapping[str, Any], origin: str) -> None:
    texts = [v for v in data.values() if isinstance(v, str)]
    texts += [t for v in data.values() if isinstance(v, dict) for t in v.values()]
    for text in texts:
        for _, name, _, _ in string.Formatter().parse(text):
            if name is not None and name not in _PLACEHOLDERS:
                raise NLGError(f"{origin}: unknown placeholder {{{name}}} in template {text!r}")


def _load_yaml(text: str, origin: str) -> dict[str, Any]:
    data = read_yaml(text, origin, NLGError)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise NLGError(f"{origin}: expected a mapping of templates")
    return data


@dataclass(frozen=True, slots=True)
class Templates:
    """The robot's sentences; build with :meth:`load`.

    Attributes:
        data: the template mapping (see ``grammars/default/nlg.yaml``).
        names: ``{ASP identifier: surface name}`` used in place of identifiers.
    """

    data: Mapping[str, Any]
    names: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def load(cls, workspace: str | os.PathLike[str] | None = None, names: Mapping[str, str] | None = None) -> Templates:
        """The shipped templates, overridden by ``WORKSPACE/nlg.yaml`` if present.

        Raises:
            NLGError: for a file that is not YAML, an unknown template or placeholder.
        """
        data = _load_yaml(domain_file("nlg.yaml"), "grammars/default/nlg.yaml")
        if workspace is not None:
            path = Path(workspace) / "nlg.yaml"
            if path.is_file():
                _merge(data, _load_yaml(path.read_text(encoding="utf-8"), str(path)), str(path))
        _check(data, "templates")
        return cls(data, dict(names or {}))

    def with_names(self, names: Mapping[str, str]) -> Templates:
        """A copy that says entities by ``names``."""
        return Templates(self.data, dict(names))

    def say(self, identifier: str | None) -> str:
        """The surface name of ``identifier``."""
        if identifier is None:
            return ""
        return self.names.get(identifier, identifier)

    def _fill(self, text: str, **values: Any) -> str:
        return text.format_map({k: values.get(k, "") for k in _PLACEHOLDERS})

    def opening(self) -> str:
        """The first line of a dialog ("How can I help you?")."""
        return str(self.data["opening"])

    def question(self, decision: Ask | Reword, task: str | None = None) -> str:
        """The question for ``decision``; ``task`` (the most likely task) phrases recipient confirmations."""
        if isinstance(decision, Reword):
            return self.opening() if decision.first else str(self.data["reword"])
        if decision.kind == "ask":
            return self._fill(self.data["ask"][decision.slot], task=self.say(task))
        confirm = self.data["confirm"]
        key = decision.slot
        if decision.slot == "recipient" and task is not None and f"recipient_{task}" in confirm:
            key = f"recipient_{task}"
        values = {"task": self.say(task) or "delivery", decision.slot: self.say(decision.value)}
        return self._fill(confirm[key], **values)

    def augment(self, kind: str) -> str:
        """Ask for the name of the unknown ``kind`` ("item" or "recipient")."""
        return str(self.data["augment"][kind])

    def learned(self, name: str) -> str:
        """Thank the user for the new name."""
        return self._fill(self.data["learned"], name=name)

    def bad_name(self, max_words: int) -> str:
        """Ask again for a name that could not be used."""
        return self._fill(self.data["bad_name"], max_words=max_words)

    def known_name(self, name: str) -> str:
        """Say that the "new" name is already known."""
        return self._fill(self.data["known_name"], name=name)

    def report(self, request: Request) -> str:
        """The report of ``request`` ("I will bring coffee to nate.")."""
        reports = self.data["report"]
        text = reports.get(request.task, reports["default"])
        return self._fill(text, task=self.say(request.task), item=self.say(request.item), recipient=self.say(request.recipient))

    def give_up(self, turns: int) -> str:
        """The end of a dialog that reached the turn cap."""
        return self._fill(self.data["give_up"], turns=turns)

    def render(self, decision: Decision, task: str | None = None) -> str:
        """Any decision as text (``task``: the most likely task, for confirmations)."""
        if isinstance(decision, (Ask, Reword)):
            return self.question(decision, task)
        if isinstance(decision, Augment):
            return self.augment(decision.kind)
        if isinstance(decision, Report):
            return self.report(decision.request)
        if isinstance(decision, Stop):
            return self.give_up(decision.turns)
        raise TypeError(f"not a decision: {decision!r}")
