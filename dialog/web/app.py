"""The HTTP service: :func:`create_app` builds the FastAPI application ``ccgdialog serve`` runs.

The contract (all JSON; see ``docs/web.md`` and the page at ``/docs``)::

    POST /api/sessions                {"agent"?: str} | {"participant"?: id}  -> 201 {"session", "text", "trial", "trials"}
    POST /api/sessions/{id}/turns     {"text": str}                          -> {"text", "done", "request", "learned", ...}
                                      or multipart/form-data, audio=FILE.wav  -> the same, with "heard"
    GET  /api/sessions/{id}           the session's own transcript
    POST /api/sessions/{id}/survey    {"q1".."q4": 0..4, "intended_item"?, "intended_recipient"?} -> 201
    POST /api/participants                                                   -> 201 {"participant", "trials"}
    GET  /join                        303 to the page with a fresh participant id
    GET  /api/study, /api/health      the cards and questions; a liveness check
    GET  /api/admin/report|export|sessions    with the admin token (Authorization: Bearer T, or ?token=T)
    GET  /, /static/{name}            the browser page and its assets (package data; no CDN)
    GET  /docs, /openapi.json         this API, as a page and as OpenAPI

Every error is ``{"error": "<one sentence>", "detail": ...}`` with a 4xx status: 400 for a ``Host``
header that is not the server's (:data:`LOOPBACK_HOSTS` and ``allowed_hosts``), 404 for an
unknown session, 409 for a turn after the end or a second survey, 401 without the admin token,
413 for a body over the limit (a spoken turn's limit is ``Limits.max_audio_bytes``) or a recording
over ``Limits.max_audio_seconds``, 415 for a turn that is neither JSON nor a form with a WAV file,
or a recording that is no WAV, 422 for a body that does not fit (with the validation errors as
``detail``) or an empty or silent recording, 429 (with Retry-After) when one client starts too many
dialogs, 501 for a spoken turn on a server without the voice extra, 503 when too many
dialogs are live, 507 when the disk is full (nothing of the request
is stored and the dialog is as it was: send it again). Bad input is never a 500. Handlers are plain
functions, so FastAPI runs them in its thread pool: dialogs run in parallel, the turns of one
dialog one at a time (:class:`~dialog.web.sessions.SessionPool`).
"""

# No ``from __future__ import annotations`` here: FastAPI reads the handlers' annotations at
# definition time, and the body models are local to create_app (they carry its limits).
import math
import mimetypes
import os
import re
import secrets
import threading
from contextlib import asynccontextmanager
from importlib import resources
from pathlib import Path
from typing import Any, AsyncIterator, Optional, Sequence

from fastapi import Body, FastAPI, Query, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import HTMLResponse, JSONResponse, RedirectResponse, Response
from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, ValidationError
from starlette.concurrency import run_in_threadpool
from starlette.exceptions import HTTPException as StarletteHTTPException

from dialog.web import _json
from dialog.web.audio import AUDIO_FIELD, RATES, read_upload, speech_available, speech_missing
from dialog.web.errors import (
    AudioNotWav,
    AudioRefused,
    AudioTooLong,
    InvalidRequest,
    SessionDone,
    SpeechOff,
    StorageFull,
    StoreBusy,
    StoreError,
    SurveyExists,
    TooManyOpens,
    TooManySessions,
    TrialsDone,
    UnknownParticipant,
    UnknownSession,
    WebError,
)
from dialog.web.ratelimit import OpenRate
from dialog.web.sessions import DEFAULT_AGENT, Limits, SessionPool
from dialog.web.store import StudyStore, storage_full
from dialog.web.study import QUESTIONS, SCALE

__all__ = ["LOOPBACK_HOSTS", "StrictJSONResponse", "create_app"]

#: The status of each error of the web layer (the first matching class wins).
_STATUS: tuple[tuple[type[BaseException], int], ...] = (
    (UnknownSession, 404),
    (UnknownParticipant, 404),
    (SessionDone, 409),
    (SurveyExists, 409),
    (TrialsDone, 409),
    (TooManySessions, 503),
    (TooManyOpens, 429),
    (StorageFull, 507),
    (AudioNotWav, 415),
    (AudioTooLong, 413),
    (SpeechOff, 501),
    (InvalidRequest, 422),
    (StoreBusy, 503),
    (StoreError, 422),
)

#: A static asset's name: one file of the package's static folder, no path, no hidden file.
_ASSET = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*(\.[A-Za-z0-9]+)+")
#: The longest asset name looked up (file systems refuse names over 255 bytes with an error).
_ASSET_CHARS = 128
_TYPES = {".js": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8",
          ".html": "text/html; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png",
          ".json": "application/json", ".ico": "image/x-icon", ".txt": "text/plain; charset=utf-8"}
_PLACEHOLDER = """<!doctype html><html lang="en"><head><meta charset="utf-8"><title>ccgdialog</title></head>
<body><h1>ccgdialog</h1><p>The browser page is not installed; the API is described at <a href="/docs">/docs</a>.</p></body></html>"""


class StrictJSONResponse(JSONResponse):
    """A JSON response that is JSON for every reader: non-finite floats become ``null``
    (:func:`dialog.web._json.finite`), and what still is no JSON is an error here."""

    def render(self, content: Any) -> bytes:
        return _json.dumps(content, ensure_ascii=False, separators=(",", ":")).encode("utf-8")


def _error(status: int, message: str, detail: Any = None) -> JSONResponse:
    body: dict[str, Any] = {"error": message}
    if detail is not None:
        body["detail"] = detail
    return StrictJSONResponse(body, status_code=status)


class _TooLarge(Exception):
    pass


#: The path of a dialog's turns, the one endpoint that takes a recording.
_TURNS = re.compile(r"/api/sessions/[^/]+/turns")


def _multipart(headers: dict[bytes, bytes]) -> bool:
    """Whether a request's body is ``multipart/form-data`` (a spoken turn's form)."""
    kind = headers.get(b"content-type", b"").split(b";", 1)[0].strip().lower()
    return kind == b"multipart/form-data"


class _BodyLimit:
    """ASGI middleware: a request body over ``limit`` bytes is answered 413 (by its Content-Length
    at once, or as soon as a streamed body passes the limit), never read whole. A turn sent as a
    form (a recording) may be up to ``audio_limit`` bytes."""

    def __init__(self, app: Any, limit: int, audio_limit: int | None = None) -> None:
        self.app = app
        self.limit = limit
        self.audio_limit = audio_limit if audio_limit is not None else limit

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or ())
        spoken = _multipart(headers) and _TURNS.fullmatch(scope.get("path", "")) is not None
        limit = self.audio_limit if spoken else self.limit
        what = "the recording" if spoken else "the request body"
        length = headers.get(b"content-length")
        if length is not None and (not length.isdigit() or int(length) > limit):
            await _error(413, f"{what} is over the limit of {limit} bytes")(scope, receive, send)
            return
        received = 0
        started = too_large = False
        refusal = _error(413, f"{what} is over the limit of {limit} bytes")

        async def limited_receive() -> dict[str, Any]:
            nonlocal received, too_large
            message = await receive()
            if message.get("type") == "http.request":
                received += len(message.get("body", b""))
                if received > limit:
                    too_large = True
                    raise _TooLarge
            return message

        async def tracking_send(message: dict[str, Any]) -> None:
            nonlocal started
            if too_large:  # whatever the app made of the cut-off body, the answer is the 413
                if message.get("type") == "http.response.start" and not started:
                    started = True
                    await refusal(scope, receive, send)
                return
            if message.get("type") == "http.response.start":
                started = True
            await send(message)

        try:
            await self.app(scope, limited_receive, tracking_send)
        except _TooLarge:
            if not started:
                await refusal(scope, receive, send)


#: The names a request may give as its ``Host``, whatever the server's ``--host``: this machine's loopback.
LOOPBACK_HOSTS: tuple[str, ...] = ("127.0.0.1", "::1", "localhost")


def _host_name(value: str) -> str:
    """The name of a ``Host`` header without its port, lower case: ``[::1]:8000`` -> ``::1``."""
    value = value.strip().lower()
    if value.startswith("["):
        return value[1:value.find("]")] if "]" in value else value
    if value.count(":") == 1:
        value = value.split(":", 1)[0]
    return value.rstrip(".")


class _HostCheck:
    """ASGI middleware: a request whose ``Host`` is not one of ``allowed`` is answered 400.

    A web page from anywhere can make a browser send requests to a server on this machine by a name
    its own DNS points here (DNS rebinding); such requests carry that page's name as their Host, so
    a server that answers only its own names cannot be driven that way. The in-process test client
    (its peer is ``testclient``, which no socket can be) may use its ``testserver`` name.
    """

    def __init__(self, app: Any, allowed: frozenset[str]) -> None:
        self.app = app
        self.allowed = allowed

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            await self.app(scope, receive, send)
            return
        raw = dict(scope.get("headers") or ()).get(b"host")
        name = _host_name(raw.decode("latin-1")) if raw is not None else ""
        client = scope.get("client") or ("", 0)
        if name in self.allowed or (name == "testserver" and client[0] == "testclient"):
            await self.app(scope, receive, send)
            return
        shown = name[:64] or "none"
        await _error(400, f"this server does not answer to the host name {shown!r}; use one of "
                          f"{', '.join(sorted(self.allowed))} (serve --allow-host adds more)")(scope, receive, send)


#: The card lists of GET /api/study and the KB kind of each (rooms only where the domain has them).
_CARD_KINDS = (("items", "item"), ("people", "recipient"), ("rooms", "room"))


def _shown(entities: Any) -> list[dict[str, str]]:
    """Entities as cards: ``{"id", "name"}`` sorted by name, nothing more (no known/unknown hint)."""
    cards = [{"id": e.identifier, "name": e.surface} for e in entities]
    return sorted(cards, key=lambda c: (c["name"].casefold(), c["id"]))


def _static_dir() -> Any:
    return resources.files("dialog.web").joinpath("static")


def _validation_detail(exc: RequestValidationError) -> list[dict[str, Any]]:
    """The validation errors without the input (which may be huge, or bytes): where, what, which kind."""
    out = []
    for error in exc.errors():
        out.append({"loc": [str(x) for x in error.get("loc", ())], "msg": str(error.get("msg", "")),
                    "type": str(error.get("type", ""))})
    return out


def create_app(
    workspace: str | os.PathLike[str] | None = None,
    *,
    admin_token: str | None = None,
    limits: Limits | None = None,
    seed: int = 0,
    agent_params: dict[str, Any] | None = None,
    default_agent: str = DEFAULT_AGENT,
    store: StudyStore | None = None,
    allowed_hosts: Sequence[str] = (),
    solve_workers: int = 1,
) -> FastAPI:
    """The web service on ``workspace`` (default :func:`grammars.default_workspace`).

    Args:
        workspace: the robot's workspace; with ``study/study.yaml`` (``ccgdialog study init``) the
            service runs that study.
        admin_token: the token of the admin endpoints; ``None``: they always answer 401.
        limits: body size, line length, live dialogs and idle expiry (:class:`~dialog.web.sessions.Limits`).
        seed: seeds the agents.
        agent_params: overrides of the agents' parameters (e.g. ``{"policy": "report"}`` for fast tests).
        default_agent: the agent of a session that names none.
        store: the study store (default: ``WORKSPACE/study/study.sqlite3``).
        allowed_hosts: the names requests may give as their ``Host`` besides :data:`LOOPBACK_HOSTS`
            (the server's own ``--host`` and ``--allow-host`` values); any other is answered 400.
        solve_workers: processes for the policy re-solves after a learned name (0: a thread of the
            server; :class:`~dialog.web.sessions.SessionPool`).

    Returns:
        A FastAPI application; ``app.state.pool`` and ``app.state.store`` are its session pool and store.
    """
    from grammars import default_workspace

    root = Path(workspace) if workspace is not None else default_workspace()
    root.mkdir(parents=True, exist_ok=True)
    limits = limits or Limits()
    store = store if store is not None else StudyStore.open(root)
    pool = SessionPool(root, store, limits=limits, seed=seed, agent_params=agent_params, default_agent=default_agent,
                       solve_workers=solve_workers)
    max_chars = pool.max_input_chars
    opens = OpenRate(limits.opens_per_minute)

    def client_of(request: Request) -> str:
        """Who asks: the client address (the in-process test client has none of its own)."""
        return request.client.host if request.client is not None else "unknown"

    def count_open(request: Request) -> str:
        """Count one dialog (or participant) ``request``'s client starts; 429 past the per-minute limit."""
        client = client_of(request)
        wait = opens.take(client)
        if wait > 0:
            raise TooManyOpens(f"too many dialogs started from your address in the last minute (at most "
                               f"{limits.opens_per_minute}); please wait {math.ceil(wait)} seconds", retry_after=wait)
        return client

    @asynccontextmanager
    async def lifespan(app: FastAPI) -> AsyncIterator[None]:
        pool.start_sweeping()
        yield
        pool.close()
        if solve_workers:  # queued re-solves would otherwise hold the exit until they have all run
            from dialog.ready import shutdown_solve_pools

            shutdown_solve_pools()
        try:  # the .sqlite3 file alone then holds every row (a copy of it without its -wal is whole)
            store.checkpoint()
        except WebError:
            pass

    app = FastAPI(
        title="ccgdialog",
        version=_version(),
        description="A service robot's dialog agent over HTTP: start a dialog, send the person's lines, "
                    "read the robot's replies and the request it understood, store a survey.",
        docs_url=None, redoc_url=None, lifespan=lifespan, default_response_class=StrictJSONResponse,
    )
    app.state.pool = pool
    app.state.store = store
    app.state.workspace = root
    app.add_middleware(_BodyLimit, limit=limits.max_body_bytes, audio_limit=max(limits.max_body_bytes, limits.max_audio_bytes))
    app.add_middleware(_HostCheck, allowed=frozenset(_host_name(h) for h in (*LOOPBACK_HOSTS, *allowed_hosts) if h))

    # ------------------------------------------------------------------- errors

    @app.exception_handler(RequestValidationError)
    async def _invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        detail = _validation_detail(exc)
        first = detail[0] if detail else {"loc": [], "msg": "invalid", "type": ""}
        if first["type"] == "json_invalid":
            return _error(422, "the request body is not valid JSON", detail)
        where = ".".join(x for x in first["loc"] if x != "body") or "the body"
        return _error(422, f"the request does not fit: {where}: {first['msg']}", detail)

    @app.exception_handler(StarletteHTTPException)
    async def _http(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        message = exc.detail if isinstance(exc.detail, str) else "request refused"
        if exc.status_code == 404 and message == "Not Found":
            message = f"no such endpoint: {request.method} {request.url.path} (see /docs)"
        elif exc.status_code == 405:
            message = f"{request.method} is not allowed on {request.url.path} (see /docs)"
        elif exc.status_code == 400 and "parsing the body" in message:
            message = "the request body is not JSON that can be read"
        response = _error(exc.status_code, message)
        for key, value in (exc.headers or {}).items():
            response.headers[key] = value
        return response

    @app.exception_handler(WebError)
    async def _web(request: Request, exc: WebError) -> JSONResponse:
        status = next((code for kind, code in _STATUS if isinstance(exc, kind)), 500)
        response = _error(status, str(exc))
        if status in (503, 507):
            response.headers["Retry-After"] = "60"
        elif isinstance(exc, TooManyOpens):
            response.headers["Retry-After"] = str(max(1, math.ceil(exc.retry_after)))
        return response

    @app.exception_handler(Exception)
    async def _internal(request: Request, exc: Exception) -> JSONResponse:
        if storage_full(exc):  # a write of the agent or of a study's copy, not through the store
            response = _error(507, "the server's disk is full: nothing was changed; please try again in a few minutes")
            response.headers["Retry-After"] = "60"
            return response
        return _error(500, f"internal error ({type(exc).__name__}); the server log has the details")

    # ------------------------------------------------------------------- bodies

    class SessionBody(BaseModel):
        """Start a dialog: with an agent of the registry, or as a participant's next trial (not both)."""

        model_config = ConfigDict(extra="forbid")
        agent: Optional[StrictStr] = Field(None, max_length=64, description="an agent name, e.g. dual-track or static")
        participant: Optional[StrictStr] = Field(None, max_length=64, description="a participant id from POST /api/participants")

    class TurnBody(BaseModel):
        """One line the person says (typed)."""

        model_config = ConfigDict(extra="forbid")
        # the length is checked by the pool, which refuses a long line in the robot's own words
        text: StrictStr = Field(min_length=1, description=f"what the person says (at most {max_chars} characters)")

    class SurveyBody(BaseModel):
        """The survey after a dialog: four answers 0 (strongly disagree) .. 4 (strongly agree)."""

        model_config = ConfigDict(extra="forbid")
        q1: StrictInt = Field(ge=0, le=4, description="The task was easy")
        q2: StrictInt = Field(ge=0, le=4, description="The robot understood me")
        q3: StrictInt = Field(ge=0, le=4, description="The robot frustrated me")
        q4: StrictInt = Field(ge=0, le=4, description="I would use the robot in the future")
        intended_item: Optional[StrictStr] = Field(None, min_length=1, max_length=64, description="the item's card id")
        intended_recipient: Optional[StrictStr] = Field(None, min_length=1, max_length=64, description="the person's card id")

    def check_admin(request: Request, token: Optional[str]) -> None:
        given = token
        header = request.headers.get("authorization", "")
        if header.lower().startswith("bearer "):
            given = header[7:].strip()
        if admin_token is None:
            raise StarletteHTTPException(401, "the admin endpoints are off: the server has no admin token")
        if not given or not secrets.compare_digest(given.encode(), admin_token.encode()):
            raise StarletteHTTPException(401, "a valid admin token is needed (Authorization: Bearer TOKEN, or ?token=TOKEN)",
                                         headers={"WWW-Authenticate": "Bearer"})

    # ------------------------------------------------------------------- the page

    @app.get("/", response_class=HTMLResponse, summary="The browser page", include_in_schema=True)
    def page() -> Response:
        """The chat page for people (package data ``dialog/web/static/index.html``)."""
        index = _static_dir().joinpath("index.html")
        text = index.read_text(encoding="utf-8") if index.is_file() else _PLACEHOLDER
        return HTMLResponse(text, headers={"Cache-Control": "no-cache"})

    @app.get("/static/{name}", summary="An asset of the page")
    def asset(name: str) -> Response:
        """A file of the page's folder (scripts, style, images); nothing outside it."""
        if len(name) > _ASSET_CHARS:
            raise StarletteHTTPException(404, f"no asset of a name that long ({len(name)} characters)")
        if not _ASSET.fullmatch(name):
            raise StarletteHTTPException(404, f"no asset {name!r}")
        path = _static_dir().joinpath(name)
        try:
            data = path.read_bytes() if path.is_file() else None
        except OSError:  # a name the file system refuses, or a file that cannot be read: not an asset
            data = None
        if data is None:
            raise StarletteHTTPException(404, f"no asset {name!r}")
        suffix = os.path.splitext(name)[1].lower()
        kind = _TYPES.get(suffix) or mimetypes.guess_type(name)[0] or "application/octet-stream"
        return Response(data, media_type=kind, headers={"Cache-Control": "no-cache", "X-Content-Type-Options": "nosniff"})

    @app.get("/docs", response_class=HTMLResponse, summary="This API as a page")
    def docs() -> Response:
        """Every endpoint with its body and responses, from the OpenAPI schema (no CDN)."""
        from dialog.web._docs import render_docs

        return HTMLResponse(render_docs(app.openapi()))

    # ------------------------------------------------------------------- study and health

    cards_lock = threading.Lock()
    kb_holder: dict[str, Any] = {}

    def kb_cards() -> dict[str, list[dict[str, Any]]]:
        """The workspace KB's items, people and rooms as cards (read again each time: dialogs may have taught
        new ones), without the names live dialogs learned and nobody has confirmed yet: those are one
        visitor's and may be undone."""
        from kb import KnowledgeBase

        with cards_lock:
            kb = kb_holder.get("kb")
            if kb is None:
                kb = kb_holder["kb"] = KnowledgeBase(root)
            else:
                kb.reload()
            hidden = pool.unconfirmed_names(root)
            cards = {kind: _shown(e for e in kb.entities(entity) if e.identifier not in hidden) for kind, entity in _CARD_KINDS}
        return {kind: cards[kind] for kind, _ in _CARD_KINDS if cards[kind] or kind != "rooms"}

    study_rooms: list[list[dict[str, str]]] = []

    def rooms_of_study() -> list[dict[str, str]]:
        """The rooms of a study's base domain (or of the workspace with a shared KB), read once: a
        study's cards are fixed."""
        from kb import KnowledgeBase

        with cards_lock:
            if not study_rooms:
                config = pool.study
                where = root
                if getattr(config, "kb", "shared") == "per-session":
                    from dialog.web.study import base_workspace

                    where = base_workspace(root)
                try:
                    study_rooms.append(_shown(KnowledgeBase(where).entities("room")))
                except Exception:  # a base domain that cannot be read: the cards without rooms
                    study_rooms.append([])
            return study_rooms[0]

    @app.get("/api/health", summary="Is the service up")
    def health() -> dict[str, Any]:
        """``{"ok": true, "study": preset or null, "live": live dialogs}``."""
        study = pool.study
        return {"ok": True, "study": getattr(study, "preset", None), "live": pool.live_count()}

    @app.get("/api/study", summary="The cards and the survey")
    def study() -> dict[str, Any]:
        """The study's preset, design, cards (items, people and, where the domain has them, rooms: each
        ``{"id", "name"}``, sorted by name, with no hint of which names the robot knows), survey
        questions and scale, the longest line the robot hears, and whether it hears speech (``speech``:
        ``{"enabled", "max_seconds", "field"}``, for the page's microphone button). Without a study:
        ``preset`` null and the workspace KB's items, people and rooms as cards."""
        config = pool.study
        speech = {"enabled": speech_available(), "max_seconds": limits.max_audio_seconds, "field": AUDIO_FIELD}
        if config is None:
            return {"preset": None, "design": None, "cards": kb_cards(), "questions": list(QUESTIONS),
                    "scale": list(SCALE), "trials": 1, "max_input_chars": max_chars, "speech": speech}
        cards: dict[str, Any] = config.shown_cards
        rooms = rooms_of_study()
        if rooms:
            cards["rooms"] = rooms
        return {"preset": config.preset, "design": config.design, "cards": cards,
                "questions": list(config.questions), "scale": list(config.scale), "trials": config.trials_per_participant,
                "max_input_chars": max_chars, "speech": speech}

    # ------------------------------------------------------------------- participants and sessions

    @app.post("/api/participants", status_code=201, summary="A new participant")
    def participants(request: Request) -> dict[str, Any]:
        """A random participant id and its assignment (stored; the condition order is not returned)."""
        count_open(request)
        participant, trials = pool.add_participant()
        return {"participant": participant, "trials": trials}

    @app.get("/join", summary="Join a study", status_code=303, response_class=RedirectResponse)
    def join(request: Request) -> RedirectResponse:
        """A fresh participant, redirected to the page with their id (the link to give participants)."""
        count_open(request)
        participant, _ = pool.add_participant()
        return RedirectResponse(f"/?participant={participant}", status_code=303)

    @app.post("/api/sessions", status_code=201, summary="Start a dialog")
    def open_session(request: Request, body: Optional[SessionBody] = Body(None)) -> dict[str, Any]:
        """The robot's first line and the session id to send the person's lines to. With a participant,
        the agent is their next trial's condition (409 when all trials are done). One client address
        starts at most ``opens_per_minute`` dialogs a minute and holds ``max_sessions_per_client``
        live ones (429 with Retry-After beyond)."""
        client = count_open(request)
        if body is None:
            return pool.open(client=client).to_json()
        return pool.open(agent=body.agent, participant=body.participant, client=client).to_json()

    turn_body = {
        "required": True,
        "content": {
            "application/json": {"schema": TurnBody.model_json_schema()},
            "multipart/form-data": {"schema": {
                "type": "object", "required": [AUDIO_FIELD],
                "properties": {AUDIO_FIELD: {"type": "string", "format": "binary", "description": (
                    f"a WAV file, 16-bit mono PCM, 16 kHz (or {', '.join(str(r) for r in RATES if r != 16000)} Hz, "
                    f"resampled), at most {limits.max_audio_seconds:g} seconds and {limits.max_audio_bytes} bytes")}},
            }},
        },
    }

    @app.post("/api/sessions/{session}/turns", summary="Say one line", openapi_extra={"requestBody": turn_body})
    async def turn(session: str, request: Request) -> dict[str, Any]:
        """The robot's reply; ``done`` once the dialog ended, then ``request`` is what it will do (KB
        identifiers) and ``learned`` the names it learned. 409 after the end.

        A typed line is JSON, ``{"text": ...}``. A spoken one is a form (``multipart/form-data``)
        with the recording as the file field ``audio``: the reply's ``heard`` says what the robot
        heard (``text``, ``confidence``, the n-best ``hypotheses``), null for a typed line. A
        recording that is no WAV is a 415, one too long a 413, an empty or silent one a 422; a
        server without the voice extra answers 501."""
        headers = {k.lower().encode("latin-1"): v.encode("latin-1") for k, v in request.headers.items()}
        if _multipart(headers):
            data = await spoken(request)
            reply = await run_in_threadpool(
                lambda: pool.turn_heard(session, read_upload(data, max_seconds=limits.max_audio_seconds)))
            return reply.to_json()
        kind = headers.get(b"content-type", b"application/json").split(b";", 1)[0].strip().lower()
        if kind != b"application/json" and not kind.endswith(b"+json"):
            raise StarletteHTTPException(415, f"a turn is JSON ({{\"text\": ...}}) or, spoken, multipart/form-data with "
                                              f"a WAV file in the field {AUDIO_FIELD!r}; found {kind.decode('latin-1')!r}")
        raw = await request.body()
        try:
            body = TurnBody.model_validate_json(raw)
        except ValidationError as exc:
            raise RequestValidationError(exc.errors(include_input=False)) from None
        return (await run_in_threadpool(pool.turn, session, body.text)).to_json()

    async def spoken(request: Request) -> bytes:
        """The recording of a spoken turn's form, as bytes.

        Raises:
            SpeechOff: when this server cannot hear speech (:func:`dialog.web.audio.speech_missing`).
            AudioRefused: for a form without the file field ``audio``.
        """
        missing = speech_missing()
        if missing is not None:  # before the form is read: Starlette reads it with python-multipart
            raise SpeechOff(missing)
        async with request.form(max_files=1, max_fields=8) as form:
            upload = form.get(AUDIO_FIELD)
            if upload is None or isinstance(upload, str):
                raise AudioRefused(f"a spoken turn is a form with the recording as the file field {AUDIO_FIELD!r}; "
                                   f"found the fields {sorted(form.keys()) or 'none'}")
            return bytes(await upload.read())

    @app.get("/api/sessions/{session}", summary="A dialog's transcript")
    def read_session(session: str) -> dict[str, Any]:
        """The session's turns, whether it ended, its request and what it learned (for the holder of its id)."""
        return pool.transcript(session)

    @app.post("/api/sessions/{session}/survey", status_code=201, summary="Store the survey")
    def survey(session: str, body: SurveyBody) -> dict[str, Any]:
        """The four answers after an ended dialog (409 before its end, or a second time)."""
        pool.survey(session, body.q1, body.q2, body.q3, body.q4, intended_item=body.intended_item,
                    intended_recipient=body.intended_recipient)
        return {"ok": True}

    # ------------------------------------------------------------------- admin

    @app.get("/api/admin/report", summary="The study report (admin)")
    def report(request: Request, token: Optional[str] = Query(None, max_length=256)) -> Response:
        """The study report as JSON (``ccgdialog study report --json``). Needs the admin token."""
        check_admin(request, token)
        try:
            from dialog.web.report import study_report
        except ImportError:
            return _error(501, "the study report is not installed in this version")
        return StrictJSONResponse(study_report(store, pool.study).to_json())

    @app.get("/api/admin/export", summary="Everything stored (admin)")
    def export(request: Request, token: Optional[str] = Query(None, max_length=256)) -> dict[str, Any]:
        """Every table of the store: participants, sessions, turns, surveys. Needs the admin token."""
        check_admin(request, token)
        return store.export()

    @app.get("/api/admin/sessions", summary="Every session (admin)")
    def admin_sessions(request: Request, token: Optional[str] = Query(None, max_length=256)) -> dict[str, Any]:
        """Every stored session and how many are live. Needs the admin token."""
        check_admin(request, token)
        return {"live": pool.live_count(), "sessions": store.sessions()}

    return app


def _version() -> str:
    try:
        from lexicon.cli import distribution_version

        return str(distribution_version())
    except Exception:
        return "0"
