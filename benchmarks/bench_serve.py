"""Load on ``ccgdialog serve``: many dialogs at once over loopback.

Starts ``python -m dialog.cli serve`` on a fresh workspace of the shipped domain (a free port on
127.0.0.1), then runs ``--sessions`` dialogs at the same time, one thread and one keep-alive
HTTP connection each: every thread opens a session (timed) and sends ``--turns`` lines (each
timed), answering the robot's moves as a scripted person who wants a known item for a known
person and says "no" to the robot's report until its last turns, so every dialog really has
about ``--turns`` turns of parsing and belief updates. By default the lines come back to back (the
worst case: every dialog wants the processor at once); ``--think S`` waits 0.5-1.5 S before each
line, as a person reading the reply and typing does. ``--learners K`` of the people want a
person the robot does not know, so their dialogs learn a name (a KB and lexicon write and a
policy re-solve while the others talk).

The peer in the same run: the same scripted dialogs through :meth:`dialog.agent.Agent.respond`
in this process, one at a time (no HTTP, no concurrency), and ``GET /api/health`` over the same
loopback. The table gives p50 / p95 / max of each and the ratio of the served turn to the
in-process turn.

Usage::

    python benchmarks/bench_serve.py                       # 50 sessions x 10 turns
    python benchmarks/bench_serve.py --think 5                # people who read and type
    python benchmarks/bench_serve.py --sessions 20 --learners 5 --json
"""

from __future__ import annotations

import argparse
import http.client
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from dialog.web._script import ScriptedPerson

KNOWN_PEOPLE = ("Alice", "Bob", "Carol", "Dave", "Ellen")
ITEMS = ("coffee", "coke", "apple", "sandwich", "hamburger")
UNKNOWN_PEOPLE = ("Nate", "Priya", "Quentin", "Rosa", "Soren", "Tamsin", "Ulla", "Viggo", "Wanda", "Xavi")


def _person(k: int, learners: int) -> ScriptedPerson:
    name = UNKNOWN_PEOPLE[k % len(UNKNOWN_PEOPLE)] if k < learners else KNOWN_PEOPLE[k % len(KNOWN_PEOPLE)]
    return ScriptedPerson("delivery", ITEMS[(k // len(KNOWN_PEOPLE)) % len(ITEMS)], name)


def _line(person: ScriptedPerson, action: str | None, turn: int, turns: int) -> str:
    """The person's line: their answer, but "no" to a report before the last two turns (the dialog goes on)."""
    answer = person.answer(action)
    if action and action.startswith("report-") and turn < turns - 2:
        return "no"
    return answer


def _percentiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {"n": 0, "p50": float("nan"), "p95": float("nan"), "max": float("nan")}
    ordered = sorted(values)
    p95 = ordered[min(len(ordered) - 1, max(0, round(0.95 * len(ordered)) - 1))]
    return {"n": len(values), "p50": statistics.median(ordered), "p95": p95, "max": ordered[-1]}


class _Client:
    """One keep-alive connection to the server."""

    def __init__(self, port: int) -> None:
        self.conn = http.client.HTTPConnection("127.0.0.1", port, timeout=300)

    def call(self, method: str, path: str, body: dict[str, Any] | None = None) -> tuple[int, dict[str, Any]]:
        data = None if body is None else json.dumps(body).encode()
        try:
            self.conn.request(method, path, body=data, headers={"content-type": "application/json"})
            response = self.conn.getresponse()
        except (BrokenPipeError, ConnectionResetError, http.client.RemoteDisconnected):
            # the server closed a keep-alive connection that sat idle (a person thinking): a new one
            self.conn.close()
            self.conn.request(method, path, body=data, headers={"content-type": "application/json"})
            response = self.conn.getresponse()
        return response.status, json.loads(response.read() or b"{}")


def _start_server(workspace: Path, sessions: int) -> tuple[subprocess.Popen[str], int]:
    command = [sys.executable, "-m", "dialog.cli", "serve", "--workspace", str(workspace), "--port", "0",
               "--max-sessions", str(max(200, 2 * sessions)), "--admin-token", "bench"]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert server.stdout is not None
    first = server.stdout.readline()
    if not first.startswith("serving"):
        server.kill()
        raise SystemExit(f"the server did not start: {first!r} {server.stderr.read() if server.stderr else ''}")
    port = int(first.split("127.0.0.1:")[1].split("/")[0])
    return server, port


def _served(port: int, sessions: int, turns: int, learners: int, think: float = 0.0) -> dict[str, Any]:
    opens: list[float] = []
    latencies: list[float] = []
    errors: list[str] = []
    learned: list[str] = []
    lock = threading.Lock()
    start = threading.Barrier(sessions)

    def participant(k: int) -> None:
        person = _person(k, learners)
        client = _Client(port)
        pauses = random.Random(k)
        try:
            start.wait()
            began = time.perf_counter()
            status, opened = client.call("POST", "/api/sessions", {})
            with lock:
                opens.append(time.perf_counter() - began)
            if status != 201:
                with lock:
                    errors.append(f"open: {status} {opened.get('error')}")
                return
            session, action = opened["session"], opened.get("action")
            for turn in range(turns):
                line = _line(person, action, turn, turns)
                if think > 0:  # a person reads the reply and types: 0.5 to 1.5 times --think
                    time.sleep(think * pauses.uniform(0.5, 1.5))
                began = time.perf_counter()
                status, reply = client.call("POST", f"/api/sessions/{session}/turns", {"text": line})
                seconds = time.perf_counter() - began
                with lock:
                    latencies.append(seconds)
                    if status != 200:
                        errors.append(f"turn: {status} {reply.get('error')}")
                if status != 200:
                    return
                action = reply.get("action")
                if reply["done"]:
                    with lock:
                        learned.extend(x["identifier"] for x in reply.get("learned", ()))
                    return
        except Exception as exc:  # counted, not raised: the benchmark reports errors
            with lock:
                errors.append(f"{type(exc).__name__}: {exc}")

    threads = [threading.Thread(target=participant, args=(k,)) for k in range(sessions)]
    began = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    wall = time.perf_counter() - began
    return {"open": _percentiles(opens), "turn": _percentiles(latencies), "errors": errors, "wall_seconds": wall,
            "learned": sorted(set(learned))}


def _health(port: int, n: int = 50) -> dict[str, float]:
    client = _Client(port)
    times = []
    for _ in range(n):
        began = time.perf_counter()
        client.call("GET", "/api/health")
        times.append(time.perf_counter() - began)
    return _percentiles(times)


def _in_process(sessions: int, turns: int, learners: int) -> dict[str, float]:
    """The same scripted dialogs through Agent.respond, one at a time, on a fresh workspace."""
    from dialog.agent import Agent

    latencies = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(sessions):
            person = _person(k, learners)
            agent = Agent(tmp, seed=k, params={"transcript": False})
            agent.start()
            action: str | None = "reword"
            for turn in range(turns):
                line = _line(person, action, turn, turns)
                began = time.perf_counter()
                response = agent.respond(line)
                latencies.append(time.perf_counter() - began)
                action = response.action
                if response.done:
                    break
    return _percentiles(latencies)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sessions", type=int, default=50, help="dialogs at once (default 50)")
    parser.add_argument("--turns", type=int, default=10, help="lines per dialog (default 10)")
    parser.add_argument("--learners", type=int, default=0, help="how many of the dialogs teach an unknown person (default 0)")
    parser.add_argument("--think", type=float, default=0.0,
                        help="seconds a person takes before each line, on average (default 0: lines back to back)")
    parser.add_argument("--peer-sessions", type=int, default=10, help="dialogs of the in-process peer (default 10)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        workspace = Path(tmp) / "w"
        server, port = _start_server(workspace, args.sessions)
        try:
            idle_health = _health(port)
            served = _served(port, args.sessions, args.turns, args.learners, args.think)
        finally:
            server.send_signal(2)
            try:
                server.wait(timeout=30)
            except subprocess.TimeoutExpired:
                server.kill()
    peer = _in_process(args.peer_sessions, args.turns, min(args.learners, args.peer_sessions))
    ratio = served["turn"]["p50"] / peer["p50"] if peer["p50"] > 0 else float("nan")
    result = {
        "sessions": args.sessions, "turns": args.turns, "learners": args.learners, "think": args.think,
        "cpus": os.cpu_count(),
        "served_turn": served["turn"], "session_open": served["open"], "errors": len(served["errors"]),
        "error_examples": served["errors"][:5], "wall_seconds": round(served["wall_seconds"], 2),
        "learned": served["learned"], "in_process_turn": peer, "health": idle_health,
        "ratio_served_to_in_process_p50": ratio,
    }
    if args.json:
        print(json.dumps(result, indent=2, default=float))
        return 0

    def row(label: str, p: dict[str, float]) -> str:
        return f"{label:<34} {p['n']:>6} {1000 * p['p50']:>9.1f} {1000 * p['p95']:>9.1f} {1000 * p['max']:>9.1f}"

    print(f"{args.sessions} sessions x {args.turns} turns at once over loopback ({args.learners} teach a name, "
          f"{args.think:g} s to think), {os.cpu_count()} CPUs, {result['wall_seconds']} s wall")
    print(f"{'':<34} {'n':>6} {'p50 ms':>9} {'p95 ms':>9} {'max ms':>9}")
    print(row("turn over HTTP (all at once)", served["turn"]))
    print(row("session open over HTTP", served["open"]))
    print(row("turn in process (one at a time)", peer))
    print(row("GET /api/health (idle)", idle_health))
    print(f"errors: {result['errors']}" + (f" (e.g. {served['errors'][0]})" if served["errors"] else ""))
    print(f"served p50 / in-process p50: {ratio:.1f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
