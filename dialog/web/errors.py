"""The errors of the web service: its study store, its session pool and its HTTP layer.

Every error derives from :class:`WebError` (itself a :class:`dialog.errors.DialogError`) and
from the builtin that fits it, so callers can catch either. The HTTP layer maps them to
status codes: an unknown session is a 404, a session or survey in the wrong state a 409, too
many live sessions (or a store another process holds too long) a 503, a full disk a 507, a client
opening too many a 429; a recording that is no WAV file a 415, one too long a 413, an empty or silent
one a 422, and a spoken turn on a server that cannot recognize speech a 501.
"""

from __future__ import annotations

from dialog.errors import DialogError

__all__ = [
    "AudioNotWav",
    "AudioRefused",
    "AudioTooLong",
    "InvalidRequest",
    "LineTooLong",
    "ParticipantExists",
    "SessionDone",
    "SessionExists",
    "SpeechOff",
    "StorageFull",
    "StoreBusy",
    "StoreError",
    "SurveyExists",
    "TooManyOpens",
    "TooManySessions",
    "TrialsDone",
    "UnknownParticipant",
    "UnknownSession",
    "WebError",
]


class WebError(DialogError):
    """Base of every error raised by :mod:`dialog.web`."""


class StoreError(WebError, RuntimeError):
    """The study store cannot do what was asked (a closed store, a value of the wrong type)."""


class StoreBusy(StoreError):
    """Another process held the study store's write lock for longer than the store waits (a 503)."""


class UnknownSession(WebError, LookupError):
    """No session has that id (never created, expired, or a typo)."""


class UnknownParticipant(WebError, LookupError):
    """No participant has that id."""


class SessionExists(StoreError, ValueError):
    """A session id that is already stored (ids are random, so this is a caller's bug)."""


class ParticipantExists(StoreError, ValueError):
    """A participant id that is already stored."""


class SurveyExists(StoreError, ValueError):
    """A session's survey was already stored; each dialog has one survey."""


class InvalidRequest(WebError, ValueError):
    """A request that names an unknown agent, gives an agent with a participant, or has a bad value."""


class SessionDone(WebError, ValueError):
    """A turn for a dialog that has ended, or a survey for one that has not (the state is wrong)."""


class TrialsDone(WebError, ValueError):
    """A participant who has done all their trials asks for another dialog."""


class TooManySessions(WebError, RuntimeError):
    """The pool holds its maximum of live sessions; try again when some have ended or expired."""


class StorageFull(WebError, OSError):
    """The disk (or the user's quota) is full: nothing of the request was stored, and the dialog is as
    it was; the same request succeeds once there is room again."""


class TooManyOpens(WebError, RuntimeError):
    """One client started too many dialogs in the last minute, or holds too many live ones.

    Attributes:
        retry_after: seconds until it may try again.
    """

    def __init__(self, message: str, retry_after: float = 60.0) -> None:
        super().__init__(message)
        self.retry_after = retry_after


class LineTooLong(InvalidRequest):
    """A user line over the limit: refused whole (never cut), in the robot's words (:func:`dialog.nlg.too_long`)."""


class AudioRefused(InvalidRequest):
    """A spoken turn's recording that cannot be heard: empty, silent, or not sent as the ``audio`` field."""


class AudioNotWav(AudioRefused):
    """A recording that is not a 16-bit mono PCM WAV file at a sample rate the service converts from."""


class AudioTooLong(AudioRefused):
    """A recording longer than :attr:`dialog.web.sessions.Limits.max_audio_seconds`: refused whole, not cut."""


class SpeechOff(WebError, RuntimeError):
    """A spoken turn on a server that cannot recognize speech (the ``voice`` extra is not installed)."""
