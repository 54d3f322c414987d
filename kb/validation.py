"""The answer to "can the robot do this request?": valid, or the reasons why not."""

from __future__ import annotations

from dataclasses import dataclass

from kb.request import Request

__all__ = ["Validation"]


@dataclass(frozen=True, slots=True)
class Validation:
    """Whether ``request`` is a valid request of the KB, and if not, ``reasons`` (missing facts or rules).

    A validation is truthy exactly when the request is valid.

    >>> bool(Validation(Request("delivery", "coffee", "alice"), True, ()))
    True
    """

    request: Request
    valid: bool
    reasons: tuple[str, ...]

    def __bool__(self) -> bool:
        return self.valid

    def __str__(self) -> str:
        if self.valid:
            return f"{self.request} is valid"
        return f"{self.request} is not valid: " + "; ".join(self.reasons)
