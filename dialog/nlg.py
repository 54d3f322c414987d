"""Language out: the robot's questions and reports, from templates in ``grammars/default/nlg.yaml``.

:class:`Templates` renders a manager :class:`~dialog.manager.Decision` as a line
of text. Entity names come from a ``{identifier: surface name}`` mapping (the
KB's surface forms, e.g. ``nate -> "Nate"``); an identifier without one is said
as it is. Each entity's KB kind (``room``, ``recipient`` ...) picks how it is
named (``entity_name``: "the kitchen") and which line is used: the lines are
data per task and per destination kind (``report.delivery_room``,
``confirm.recipient_navigation``), so a workspace's own task gets its own
sentences in ``WORKSPACE/nlg.yaml`` with no code change. A workspace may
override any template there.

>>> t = Templates.load()
>>> from kb.request import Request
>>> t.report(Request("delivery", "coffee", "nate"))
'I will bring the coffee to nate.'
>>> t.with_names({"conference_room": "conference room"}).report(Request("delivery", "sandwich", "conference_room"))
'I will bring the sandwich to the conference room.'
>>> t.report(Request("navigation", None, "dave"))
'I will go to dave.'
"""

from __future__ import annotations

import functools
import os
import string
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dialog._yaml import read_workspace_yaml_text, read_yaml
from dialog.errors import DialogError
from dialog.manager import Ask, Augment, Decision, Report, Reword, Stop
from grammars import domain_file
from kb.request import Request

__all__ = ["NLGError", "TOO_LONG", "Templates", "too_long"]

#: What the robot says to a line over its limit, the same in chat and on the page (the line is not heard).
TOO_LONG = "That is too long for me: at most {limit} characters, please say it in fewer words."


def too_long(line: str, limit: int) -> str | None:
    """The robot's refusal of ``line`` when it has more than ``limit`` characters, else ``None``.

    A line over the limit is refused whole rather than cut: a cut line may end in the middle of a
    name, and the robot would then act on words the person did not say.

    >>> too_long("bring coffee to bob", 400) is None
    True
    >>> too_long("x" * 401, 400)
    'That is too long for me: at most 400 characters, please say it in fewer words.'
    """
    return TOO_LONG.format(limit=limit) if len(line) > limit else None


class NLGError(DialogError, ValueError):
    """A template file that cannot be read, or a template with an unknown placeholder."""


_PLACEHOLDERS = {"task", "item", "recipient", "destination", "tasks", "name", "kind_noun", "turns", "max_words", "word", "known", "letters"}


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


@functools.lru_cache(maxsize=1)
def _shipped_kinds() -> tuple[tuple[str, str], ...]:
    from kb import KnowledgeBase

    return tuple((e.identifier, e.kind) for e in KnowledgeBase.in_memory().entities())


def _entity_kinds(workspace: str | os.PathLike[str] | None) -> dict[str, str]:
    """``{identifier: KB kind}`` of the workspace's KB if it has one, else of the shipped domain."""
    from kb import KBError, KnowledgeBase

    if workspace is not None and (Path(workspace) / "kb" / "domain.lp").is_file():
        try:
            return {e.identifier: e.kind for e in KnowledgeBase(workspace).entities()}
        except KBError:
            pass  # a broken KB is reported where it is used; the sentences fall back to the shipped kinds
    return dict(_shipped_kinds())


@dataclass(frozen=True, slots=True)
class Templates:
    """The robot's sentences; build with :meth:`load`.

    Attributes:
        data: the template mapping (see ``grammars/default/nlg.yaml``).
        names: ``{ASP identifier: surface name}`` used in place of identifiers.
        kinds: ``{ASP identifier: KB kind}`` (``room``, ``recipient``, ...): how an entity is named
            (``entity_name``) and which per-kind line is used; an identifier without a kind is
            said by its name alone (a person the robot just learned, say).
    """

    data: Mapping[str, Any]
    names: Mapping[str, str] = field(default_factory=dict)
    kinds: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def load(
        cls,
        workspace: str | os.PathLike[str] | None = None,
        names: Mapping[str, str] | None = None,
        kinds: Mapping[str, str] | None = None,
    ) -> Templates:
        """The shipped templates, overridden by ``WORKSPACE/nlg.yaml`` if present.

        ``kinds`` defaults to the kinds of the workspace's KB (the shipped domain's without one).

        Raises:
            NLGError: for a file that is not YAML, an unknown template or placeholder.
        """
        data = _load_yaml(domain_file("nlg.yaml"), "grammars/default/nlg.yaml")
        if workspace is not None:
            path = Path(workspace) / "nlg.yaml"
            if path.exists():  # a directory of that name is an error, never silently the shipped templates
                _merge(data, _load_yaml(read_workspace_yaml_text(path, workspace, NLGError), str(path)), str(path))
        _check(data, "templates")
        return cls(data, dict(names or {}), dict(kinds) if kinds is not None else _entity_kinds(workspace))

    def with_names(self, names: Mapping[str, str], kinds: Mapping[str, str] | None = None) -> Templates:
        """A copy that says entities by ``names`` (and ``kinds``, default: the current ones)."""
        return Templates(self.data, dict(names), dict(self.kinds if kinds is None else kinds))

    def say(self, identifier: str | None) -> str:
        """How a sentence names ``identifier``: its surface name, in its kind's ``entity_name`` pattern.

        >>> Templates.load().with_names({"conference_room": "conference room"}).say("conference_room")
        'the conference room'
        """
        if identifier is None:
            return ""
        name = self.names.get(identifier, identifier)
        pattern = self.data.get("entity_name", {}).get(self.kinds.get(identifier, ""))
        if pattern is None:
            return name
        # a KB name that already starts like the pattern ("the hall") is not given it twice
        head = pattern.split("{", 1)[0]
        if head.strip() and name.casefold().startswith(head.casefold()):
            return name
        return self._fill(pattern, name=name)

    def _line(self, section: str, *keys: str) -> str:
        """The first of ``keys`` that ``section`` has (the last key is the section's general line)."""
        lines = self.data[section]
        for key in keys:
            if key in lines:
                return str(lines[key])
        raise NLGError(f"templates: section {section!r} has none of {', '.join(keys)}")

    def _fill(self, text: str, **values: Any) -> str:
        if "recipient" in values and "destination" not in values:
            values["destination"] = values["recipient"]
        return text.format_map({k: values.get(k, "") for k in _PLACEHOLDERS})

    def opening(self) -> str:
        """The first line of a dialog ("How can I help you?")."""
        return str(self.data["opening"])

    def question(self, decision: Ask | Reword, task: str | None = None, heard: str | None = None) -> str:
        """The question for ``decision``; ``task`` (the most likely task) picks the task's own lines.

        A wh-question uses ``ask.SLOT_TASK``, else ``ask.SLOT``; with ``heard`` (the value of the
        slot the robot has heard already) ``ask_heard.SLOT_TASK_KIND`` .. ``ask_heard.SLOT``
        instead, which names it ("Should I bring the coke, or another item?"), falling back to
        the plain question when the templates have no such line. A confirmation of the task
        uses ``confirm.task_VALUE``, else ``confirm.task``; of another slot ``SLOT_TASK_KIND``,
        ``SLOT_TASK``, ``SLOT_KIND``, ``SLOT`` (KIND: the KB kind of the confirmed value).
        """
        if isinstance(decision, Reword):
            return self.opening() if decision.first else str(self.data["reword"])
        slot = decision.slot or ""
        named_task = self.say(task) or str(self.data.get("unnamed_task", "request"))
        if decision.kind == "ask":
            heard_lines = self.data.get("ask_heard")
            if heard is not None and isinstance(heard_lines, Mapping):
                heard_keys = self._keys(slot, task, self.kinds.get(heard))
                line = next((heard_lines[k] for k in heard_keys if k in heard_lines), None)
                if line is not None:
                    said = self.say(heard)
                    if slot == "task":
                        named_task = said
                    return self._fill(str(line), **{"task": named_task, "tasks": self.tasks(), slot: said})
            return self._fill(self._line("ask", *self._keys(slot, task, None)), task=named_task, tasks=self.tasks())
        value = decision.value
        if slot == "task":
            keys: tuple[str, ...] = (f"task_{value}", "task")
            named_task = self.say(value)
        else:
            keys = self._keys(slot, task, self.kinds.get(value or ""))
        return self._fill(self._line("confirm", *keys), **{"task": named_task, slot: self.say(value)})

    def tasks(self) -> str:
        """The KB's tasks as a choice: "a delivery, a guidance or a navigation" (the ``{tasks}`` placeholder).

        >>> Templates.load(kinds={"delivery": "task", "errand": "task"}).tasks()
        'a delivery or an errand'
        """
        named = [self.say(identifier) for identifier, kind in sorted(self.kinds.items()) if kind == "task"]
        said = [f"{'an' if n[:1].lower() in 'aeiou' else 'a'} {n}" for n in named]
        if len(said) <= 1:
            return "".join(said)
        return ", ".join(said[:-1]) + " or " + said[-1]

    @staticmethod
    def _keys(slot: str, task: str | None, kind: str | None) -> tuple[str, ...]:
        """The lookup keys of a slot's line, most specific first."""
        keys = []
        if task is not None and kind is not None:
            keys.append(f"{slot}_{task}_{kind}")
        if task is not None:
            keys.append(f"{slot}_{task}")
        if kind is not None:
            keys.append(f"{slot}_{kind}")
        keys.append(slot)
        return tuple(keys)

    def given_up(self, kind: str, task: str | None = None, *, asking: bool = False) -> str:
        """What the robot can do after the person cannot name the new ``kind`` ("I can't take it
        to someone I don't know."): ``name_given_up.KIND_TASK``, else ``name_given_up.KIND``; with
        ``asking`` the line that also asks for another value of the slot (``name_given_up_ask``:
        "...; who else should get it?"), said in place of that slot's wh-question.

        Raises:
            NLGError: if the templates have no line for ``kind``.
        """
        section = "name_given_up_ask" if asking else "name_given_up"
        return self._fill(self._line(section, *self._keys(kind, task, None)), task=self.say(task))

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
        """The report of ``request`` ("I will bring the coffee to nate.", "I will go to the lab.").

        Uses ``report.TASK_KIND``, ``report.TASK``, ``report.default_KIND``, ``report.default``
        (KIND: the KB kind of the destination).
        """
        kind = self.kinds.get(request.recipient or "")
        keys = [request.task] if kind is None else [f"{request.task}_{kind}", request.task, f"default_{kind}"]
        text = self._line("report", *keys, "default")
        return self._fill(text, task=self.say(request.task), item=self.say(request.item), recipient=self.say(request.recipient))

    def give_up(self, turns: int) -> str:
        """The end of a dialog that reached the turn cap."""
        return self._fill(self.data["give_up"], turns=turns)

    def render(self, decision: Decision, task: str | None = None, heard: str | None = None) -> str:
        """Any decision as text (``task``: the most likely task, for confirmations; ``heard``: the
        value a wh-question's slot was heard as, see :meth:`question`)."""
        if isinstance(decision, (Ask, Reword)):
            return self.question(decision, task, heard)
        if isinstance(decision, Augment):
            return self.augment(decision.kind)
        if isinstance(decision, Report):
            return self.report(decision.request)
        if isinstance(decision, Stop):
            return self.give_up(decision.turns)
        raise TypeError(f"not a decision: {decision!r}")
