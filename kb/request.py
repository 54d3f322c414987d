"""The service request value: what the robot is asked to do."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Request"]


@dataclass(frozen=True, slots=True)
class Request:
    """A service request ``<task, item, recipient>`` in ASP identifiers.

    ``item`` is ``None`` for tasks without an item (guidance, navigation). ``recipient`` is
    the request's destination: a person or a room (``<delivery, sandwich, kitchen>``,
    ``<navigation, -, dave>``), whatever the task's ``destination_kind/2`` facts allow.
    Identifiers are the
    ASP constants of the KB, which are also the lexicon's constant names
    (``coffee`` in ``item(coffee)`` is ``coffee:it`` in a logical form).

    >>> str(Request("delivery", "coffee", "alice"))
    '<delivery, coffee, alice>'
    """

    task: str
    item: str | None
    recipient: str | None

    def __str__(self) -> str:
        return f"<{self.task}, {self.item or '-'}, {self.recipient or '-'}>"
