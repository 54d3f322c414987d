"""The web service: the agent over HTTP, for robots' own software and for studies with people.

:func:`create_app` builds the FastAPI application that ``ccgdialog serve`` runs: a JSON API
(``POST /api/sessions``, ``POST /api/sessions/{id}/turns``, ``POST /api/sessions/{id}/survey``
and a few more; see ``docs/web.md``) and the browser page. Each dialog is one
:class:`dialog.agent.Agent` held by the :class:`SessionPool`, which records every turn and
outcome in the :class:`StudyStore`, a SQLite file inside the workspace. The errors derive from
:class:`WebError`. Importing this package is cheap: FastAPI is imported only when an
application is built.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from grammars import lazy_face

__all__ = [
    "InvalidRequest",
    "Limits",
    "ParticipantExists",
    "SessionDone",
    "SessionExists",
    "SessionPool",
    "StoreError",
    "StudyStore",
    "SurveyExists",
    "TooManySessions",
    "TrialsDone",
    "UnknownParticipant",
    "UnknownSession",
    "WebError",
    "create_app",
]

#: Where each public name is defined; the module is imported when the name is first read.
_EXPORTS = {
    "InvalidRequest": "dialog.web.errors",
    "Limits": "dialog.web.sessions",
    "ParticipantExists": "dialog.web.errors",
    "SessionDone": "dialog.web.errors",
    "SessionExists": "dialog.web.errors",
    "SessionPool": "dialog.web.sessions",
    "StoreError": "dialog.web.errors",
    "StudyStore": "dialog.web.store",
    "SurveyExists": "dialog.web.errors",
    "TooManySessions": "dialog.web.errors",
    "TrialsDone": "dialog.web.errors",
    "UnknownParticipant": "dialog.web.errors",
    "UnknownSession": "dialog.web.errors",
    "WebError": "dialog.web.errors",
    "create_app": "dialog.web.app",
}

__getattr__, __dir__ = lazy_face(__name__, _EXPORTS)

if TYPE_CHECKING:  # the names as type checkers and editors see them
    from dialog.web.app import create_app
    from dialog.web.errors import (
        InvalidRequest,
        ParticipantExists,
        SessionDone,
        SessionExists,
        StoreError,
        SurveyExists,
        TooManySessions,
        TrialsDone,
        UnknownParticipant,
        UnknownSession,
        WebError,
    )
    from dialog.web.sessions import Limits, SessionPool
    from dialog.web.store import StudyStore
