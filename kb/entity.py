"""Entities: the things the robot knows, each with a kind, an ASP identifier and a surface form."""

from __future__ import annotations

from dataclasses import dataclass

from kb.names import quote_string

__all__ = ["Entity", "KINDS"]

#: The entity kinds, in display order. Each is a unary ASP predicate (``item(coffee).``).
KINDS: tuple[str, ...] = ("task", "item", "recipient", "room")


@dataclass(frozen=True, slots=True, order=True)
class Entity:
    """One entity: ``kind`` (one of :data:`KINDS`), its ASP ``identifier`` and its ``surface`` form.

    In the program an entity is two facts, ``recipient(nate). name(nate, "Nate").``

    >>> Entity("recipient", "nate", "Nate").facts()
    'recipient(nate). name(nate, "Nate").'
    """

    kind: str
    identifier: str
    surface: str

    def facts(self) -> str:
        """The entity's two ASP facts on one line, the surface form quoted and escaped."""
        return f"{self.kind}({self.identifier}). name({self.identifier}, {quote_string(self.surface)})."
