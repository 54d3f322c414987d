"""``ccgdialog serve``: the agent as a web service (JSON API and browser page) on loopback.

    ccgdialog serve --workspace W [--host 127.0.0.1] [--port 8000] [--admin-token T] [--allow-host NAME]

It binds 127.0.0.1 unless told otherwise, builds the domain's prototype agent first (every
session's agent is a clone of it, so nobody waits for a build or a policy), prints the URL and the admin token (given, from ``$CCGDIALOG_ADMIN_TOKEN``,
or made up at random) and serves until interrupted. With ``--port 0`` the system picks a free
port; the printed URL says which. It answers only requests that name it (``Host`` 127.0.0.1,
localhost, [::1], ``--host`` or ``--allow-host``), so a web page elsewhere cannot drive it through
DNS rebinding. FastAPI and uvicorn are imported only by the handler, so
``ccgdialog --help`` stays fast.
"""

from __future__ import annotations

import argparse
import errno
import os
import secrets
import socket
import sys
from pathlib import Path
from typing import Any

from lexicon import _cli_options as options

__all__ = ["ADMIN_TOKEN_ENV", "bind_socket", "register", "served_names"]

#: The environment variable an admin token may come from.
ADMIN_TOKEN_ENV = "CCGDIALOG_ADMIN_TOKEN"


def register(subparsers: Any) -> None:
    """Add the ``serve`` subcommand."""
    p = subparsers.add_parser(
        "serve",
        help="run the robot as a web service: a JSON API for robots' software and a browser page for people",
        description=(
            "Serve the dialog agent over HTTP: POST /api/sessions starts a dialog, POST /api/sessions/ID/turns "
            "sends a line; the browser page is at /, the API docs at /docs. With a study in the workspace "
            "(ccgdialog study init) it runs the study and stores every dialog and survey in W/study/study.sqlite3."
        ),
    )
    p.add_argument("--workspace", type=Path, default=None, help="the robot's workspace (default: $CCGDIALOG_WORKSPACE, else the default workspace)")
    p.add_argument("--host", default="127.0.0.1", help="the address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--allow-host", action="append", default=[], metavar="NAME",
                   help="a host name the service answers to besides 127.0.0.1, localhost, [::1] and --host "
                        "(e.g. the name participants type; repeat for more); requests naming another host get 400")
    p.add_argument("--port", type=int, default=8000, help="the port (default 8000; 0: any free port)")
    p.add_argument("--admin-token", default=None,
                   help=f"the token of the report and export endpoints (default: ${ADMIN_TOKEN_ENV}, else a random one, printed)")
    p.add_argument("--max-sessions", type=options.count, default=200, help="live dialogs at once (default 200; one more gets a 503)")
    p.add_argument("--opens-per-minute", type=options.count, default=30, metavar="N",
                   help="dialogs one client address may start in any minute (default 30; one more gets a 429)")
    p.add_argument("--max-sessions-per-client", type=options.count, default=20, metavar="N",
                   help="live dialogs one client address may hold (default 20; behind a proxy every client has its address)")
    p.add_argument("--idle-minutes", type=options.positive_number, default=30.0, help="a dialog without a turn for this long ends (default 30)")
    p.add_argument("--keep-runs", type=options.seed, default=20, metavar="N",
                   help="with a per-session study: keep the working copies of the N newest ended dialogs, remove "
                        "older ones (default 20; the store has every turn)")
    p.add_argument("--seed", type=options.seed, default=0, help="seed of the agents (the k-th dialog gets seed + k)")
    p.add_argument("--no-warm", action="store_true", help="do not build an agent before serving (start faster, first dialog slower)")
    p.add_argument("--solve-workers", type=options.seed, default=1, metavar="N",
                   help="processes that re-solve the dialog policy after a dialog learned a name, at a lower priority "
                        "(default 1; 0: a thread of the server, which slows every other dialog's turns while it solves)")
    p.add_argument("--transcripts", action="store_true",
                   help="also write each dialog's JSON-lines transcript to W/transcripts/ (the store has every turn anyway)")
    p.set_defaults(func=_handler)


def bind_socket(host: str, port: int) -> socket.socket:
    """A listening TCP socket on ``host``:``port`` (IPv4 or IPv6).

    Raises:
        OSError: with a message that says what to do, when the port is taken or the address is not
            this machine's.
    """
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM, flags=socket.AI_PASSIVE)
    except socket.gaierror as exc:
        raise OSError(errno.EADDRNOTAVAIL, f"cannot listen on {host!r}: {exc.strerror}") from None
    family, kind, proto, _, address = infos[0]
    sock = socket.socket(family, kind, proto)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind(address)
        sock.listen(128)
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            raise OSError(exc.errno, f"port {port} on {host} is already in use; stop the other server or pick another with --port") from None
        if exc.errno == errno.EADDRNOTAVAIL:
            raise OSError(exc.errno, f"{host} is not an address of this machine; use --host 127.0.0.1 (or 0.0.0.0 for every address)") from None
        raise
    sock.set_inheritable(True)
    return sock


def served_names(host: str, extra: list[str] | tuple[str, ...] = ()) -> tuple[str, ...]:
    """The ``Host`` names the service answers to besides the loopback ones: ``host`` itself and
    ``extra``; for a wildcard ``host`` (``0.0.0.0``, ``::``) this machine's name and addresses instead."""
    names = [*extra]
    if host in ("0.0.0.0", "::", ""):
        machine = socket.gethostname()
        names.append(machine)
        try:
            names.extend(str(info[4][0]) for info in socket.getaddrinfo(machine, None))
        except OSError:  # a machine name without an address: its name and --allow-host only
            pass
    else:
        names.append(host)
    return tuple(dict.fromkeys(names))


def _url(host: str, port: int) -> str:
    shown = host if host not in ("0.0.0.0", "::", "") else "127.0.0.1"
    if ":" in shown:
        shown = f"[{shown}]"
    return f"http://{shown}:{port}/"


def _handler(args: argparse.Namespace) -> int:
    if not 0 <= args.port <= 65535:
        print(f"ccgdialog serve: --port must be 0..65535, found {args.port}", file=sys.stderr)
        return 2
    try:
        sock = bind_socket(args.host, args.port)
    except OSError as exc:
        print(f"ccgdialog serve: {exc.strerror or exc}", file=sys.stderr)
        return 1
    try:
        return _serve(args, sock)
    finally:
        sock.close()


def _check_domain(pool: Any) -> None:
    """Refuse to serve a KB that allows no request (one line, exit 1), also with ``--no-warm``: else
    every session would fail on opening. A per-session study's dialogs run on its base domain."""
    from kb import KnowledgeBase
    from kb.readiness import require_requests

    workspace = pool.workspace
    if getattr(pool.study, "kb", "shared") == "per-session":
        from dialog.web.study import base_workspace

        workspace = base_workspace(pool.workspace)
    require_requests(KnowledgeBase(workspace))


def _serve(args: argparse.Namespace, sock: socket.socket) -> int:
    import uvicorn

    from dialog.web.app import create_app
    from dialog.web.sessions import Limits

    token = args.admin_token or os.environ.get(ADMIN_TOKEN_ENV) or secrets.token_urlsafe(24)
    limits = Limits(max_sessions=args.max_sessions, idle_seconds=60.0 * args.idle_minutes, keep_runs=args.keep_runs,
                    opens_per_minute=args.opens_per_minute, max_sessions_per_client=args.max_sessions_per_client)
    app = create_app(args.workspace, admin_token=token, limits=limits, seed=args.seed,
                     agent_params={"transcript": True} if args.transcripts else None,
                     allowed_hosts=served_names(args.host, args.allow_host), solve_workers=args.solve_workers)
    pool = app.state.pool
    _check_domain(pool)
    if not args.no_warm:
        print("ccgdialog serve: preparing the agent ...", file=sys.stderr, flush=True)
        origin = pool.warm()
        print(f"ccgdialog serve: agent ready (policy: {origin})", file=sys.stderr, flush=True)
    port = sock.getsockname()[1]
    study = getattr(pool.study, "preset", None)
    print(f"serving {args.workspace} at {_url(args.host, port)}" + (f" (study {study})" if study else ""), flush=True)
    print(f"API docs: {_url(args.host, port)}docs", flush=True)
    print(f"admin token: {token}", flush=True)
    if args.host not in ("127.0.0.1", "::1", "localhost"):
        print(f"ccgdialog serve: listening on {args.host}: other machines can reach this service", file=sys.stderr, flush=True)
    # keep-alive for 30 s (uvicorn's default is 5): a robot or page sends the next line after the
    # person has read the reply and typed, and should not need a new connection for it
    config = uvicorn.Config(app, log_level="warning", access_log=False, lifespan="on", timeout_graceful_shutdown=5,
                            timeout_keep_alive=30)
    server = uvicorn.Server(config)
    try:
        server.run(sockets=[sock])
    except KeyboardInterrupt:  # uvicorn shuts down gracefully, then passes the Ctrl-C on
        pass
    print("ccgdialog serve: stopped", file=sys.stderr, flush=True)
    return 0
