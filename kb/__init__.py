"""The robot's knowledge base: an ASP program run by clingo.

Only this package imports clingo.
"""

from kb.request import Request

__all__ = ["Request"]
