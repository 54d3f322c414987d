"""The errors of the dialog agent.

Every error derives from :class:`DialogError` and from the builtin that fits it,
so callers can catch either. A ``dialog.yaml`` that cannot be read is a
:class:`DialogFileError`, rendered like the toolkit's file errors as
``path:line:col: message`` followed by the offending source line and a caret.
A transcript line that cannot be read is a :class:`TranscriptError`, one of them.
The POMDP toolkit's own errors (:class:`dialog.pomdp.POMDPError` and its
subclasses) are re-exported here for callers that catch them from one place.
"""

from __future__ import annotations

from dialog.pomdp.errors import BeliefError, CassandraError, POMDPError, POMDPFileError, PolicyFileError

__all__ = [
    "BeliefError",
    "CassandraError",
    "DialogError",
    "DialogFileError",
    "ModelParamsError",
    "POMDPError",
    "PolicyFileError",
    "TranscriptError",
]


class DialogError(Exception):
    """Base of every error raised by the dialog agent (its models, manager, NLG and agent)."""


class ModelParamsError(DialogError, ValueError):
    """Dialog model parameters that are unknown, of the wrong type or out of range."""


class DialogFileError(DialogError, POMDPFileError):
    """A dialog file (``dialog.yaml``, ``agent.yaml``, templates) that cannot be read; positioned like
    the toolkit's file errors."""


class TranscriptError(DialogFileError):
    """A transcript (``WORKSPACE/transcripts/*.jsonl``) that cannot be read: a line that is not a
    JSON object, or a field of the wrong form; positioned ``path:line:col``."""
