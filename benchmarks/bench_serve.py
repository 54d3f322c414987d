"""Load on ``ccgdialog serve``: many participants at once over loopback.

Starts ``python -m dialog.cli serve`` on a fresh workspace of the shipped domain (a free port on
127.0.0.1), then, for each number of ``--participants`` (default 50 and 200), runs that many
dialogs at the same time, one thread and one keep-alive HTTP connection each: every thread opens a
session (timed), waits until all sessions are open (the server's resident memory is read then:
RSS per live session is its growth over the idle server, divided by the sessions), and sends
``--turns`` lines (each timed), answering the robot's moves as a scripted person who wants a known
item for a known person and says "no" to the robot's report until its last turns, so every dialog
really has about ``--turns`` turns of parsing and belief updates. A ``--learner-share`` of the
people (default 10%) want a person the robot does not know, so their dialogs learn a name (a KB
and lexicon write and a policy re-solve while the others talk). By default the lines come back to
back (the worst case: every dialog wants the processor at once); ``--think S`` waits 0.5-1.5 S
before each line, as a person reading the reply and typing does.

The peer in the same run: the same scripted dialogs through :meth:`dialog.agent.Agent.respond`
in this process, one at a time (no HTTP, no concurrency), and ``GET /api/health`` over the same
loopback. The table gives, per run, turn p50 / p95, session open p50 / p95 and RSS per live
session, and the ratio of the served turn to the in-process turn.

Usage::

    python benchmarks/bench_serve.py                          # 50 and 200 participants, 10% learners
    python benchmarks/bench_serve.py --participants 20 --turns 6   # a busy machine
    python benchmarks/bench_serve.py --think 5                   # people who read and type
    python benchmarks/bench_serve.py --participants 20 --learner-share 0.25 --json
    python benchmarks/bench_serve.py --participants 200 --solve-workers 0 --server-log serve.log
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


def _rss_mb(pid: int) -> float:
    """The resident memory of process ``pid`` in MB (Linux ``/proc``; NaN elsewhere)."""
    try:
        with open(f"/proc/{pid}/status", encoding="ascii") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def _start_server(workspace: Path, sessions: int, solve_workers: int = 1,
                  log: Path | None = None) -> tuple[subprocess.Popen[str], int]:
    # every participant comes from this one address: the per-client limits are set out of the way
    command = [sys.executable, "-m", "dialog.cli", "serve", "--workspace", str(workspace), "--port", "0",
               "--max-sessions", str(max(200, 2 * sessions)), "--admin-token", "bench",
               "--opens-per-minute", str(10 * sessions + 100), "--max-sessions-per-client", str(2 * sessions + 10),
               "--solve-workers", str(solve_workers)]
    # the server's log goes to --server-log (appended), else nowhere: a pipe nobody reads could fill and stop it
    errors: Any = open(log, "a", encoding="utf-8") if log is not None else subprocess.DEVNULL
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=errors, text=True)
    if log is not None:
        errors.close()  # the server has its own copy
    assert server.stdout is not None
    first = server.stdout.readline()
    if not first.startswith("serving"):
        server.kill()
        raise SystemExit(f"the server did not start: {first!r} (its log: --server-log)")
    port = int(first.split("127.0.0.1:")[1].split("/")[0])
    return server, port


def _served(port: int, sessions: int, turns: int, learners: int, think: float = 0.0, pid: int | None = None) -> dict[str, Any]:
    opens: list[float] = []
    latencies: list[float] = []
    errors: list[str] = []
    learned: list[str] = []
    lock = threading.Lock()
    start = threading.Barrier(sessions)
    opened_all = threading.Barrier(sessions + 1)  # every session open: the main thread reads the RSS
    go = threading.Barrier(sessions + 1)
    rss = {"idle": _rss_mb(pid) if pid else float("nan"), "live": float("nan"), "live_sessions": 0}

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
                    errors.append(f"open: {status} {opened.get('error')}")
                else:
                    rss["live_sessions"] += 1
            opened_all.wait()
            go.wait()
            if status != 201:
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
    opened_all.wait()
    time.sleep(0.5)  # let the allocator settle before reading
    rss["live"] = _rss_mb(pid) if pid else float("nan")
    go.wait()
    for t in threads:
        t.join()
    wall = time.perf_counter() - began
    per_session = (rss["live"] - rss["idle"]) / rss["live_sessions"] if rss["live_sessions"] else float("nan")
    return {"open": _percentiles(opens), "turn": _percentiles(latencies), "errors": errors, "wall_seconds": wall,
            "learned": sorted(set(learned)), "rss_idle_mb": rss["idle"], "rss_live_mb": rss["live"],
            "rss_per_session_mb": per_session}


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


def _run(participants: int, turns: int, learners: int, think: float, solve_workers: int = 1,
         log: Path | None = None) -> dict[str, Any]:
    """One fresh server and workspace, ``participants`` dialogs at once; the served measurements."""
    with tempfile.TemporaryDirectory() as tmp:
        workspace = Path(tmp) / "w"
        server, port = _start_server(workspace, participants, solve_workers, log)
        try:
            idle_health = _health(port)
            served = _served(port, participants, turns, learners, think, pid=server.pid)
        finally:
            server.send_signal(2)
            try:
                server.wait(timeout=60)
            except subprocess.TimeoutExpired:
                server.kill()
    return {"participants": participants, "learners": learners, "turns": turns, "think": think,
            "served_turn": served["turn"], "session_open": served["open"], "errors": len(served["errors"]),
            "error_examples": served["errors"][:5], "wall_seconds": round(served["wall_seconds"], 2),
            "learned": served["learned"], "health": idle_health, "rss_idle_mb": served["rss_idle_mb"],
            "rss_live_mb": served["rss_live_mb"], "rss_per_session_mb": served["rss_per_session_mb"]}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--participants", default="50,200",
                        help="dialogs at once, one run each: a comma-separated list (default 50,200)")
    parser.add_argument("--learner-share", type=float, default=0.1,
                        help="the share of participants who teach an unknown person (default 0.1)")
    parser.add_argument("--turns", type=int, default=10, help="lines per dialog (default 10)")
    parser.add_argument("--think", type=float, default=0.0,
                        help="seconds a person takes before each line, on average (default 0: lines back to back)")
    parser.add_argument("--peer-sessions", type=int, default=10, help="dialogs of the in-process peer (default 10)")
    parser.add_argument("--solve-workers", type=int, default=1,
                        help="the server's --solve-workers: processes for the learners' re-solves (default 1; "
                             "0: a thread of the server)")
    parser.add_argument("--server-log", type=Path, default=None,
                        help="append the server's log (its stderr: tracebacks of any HTTP 500) to this file")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    try:
        counts = [int(x) for x in str(args.participants).split(",") if x.strip()]
    except ValueError:
        parser.error(f"--participants: expected numbers separated by commas, found {args.participants!r}")
    if not counts or min(counts) < 1:
        parser.error("--participants: at least one number, each 1 or more")
    if args.solve_workers < 0:
        parser.error(f"--solve-workers: expected 0 or more, found {args.solve_workers}")
    if not 0.0 <= args.learner_share <= 1.0:
        parser.error(f"--learner-share: expected 0 .. 1, found {args.learner_share}")
    runs = []
    for n in counts:
        learners = round(args.learner_share * n)
        print(f"bench_serve: {n} participants ({learners} learners) ...", file=sys.stderr, flush=True)
        runs.append(_run(n, args.turns, learners, args.think, args.solve_workers, args.server_log))
    peer = _in_process(args.peer_sessions, args.turns, min(round(args.learner_share * args.peer_sessions), args.peer_sessions))
    for run in runs:
        run["ratio_served_to_in_process_p50"] = run["served_turn"]["p50"] / peer["p50"] if peer["p50"] > 0 else float("nan")
    if args.json:
        from dialog.web._json import dumps

        print(dumps({"cpus": os.cpu_count(), "solve_workers": args.solve_workers, "load_average": os.getloadavg()[0],
                     "runs": runs, "in_process_turn": peer}, indent=2))
        return 0

    print(f"participants at once over loopback, {args.turns} turns each, {args.think:g} s to think, {os.cpu_count()} CPUs, "
          f"{args.solve_workers} solve worker(s), load average {os.getloadavg()[0]:.1f} at the end")
    head = (f"{'participants':>12} {'learners':>8} {'turn p50':>9} {'turn p95':>9} {'open p50':>9} {'open p95':>9} "
            f"{'RSS/session':>11} {'errors':>6} {'wall s':>7}")
    print(head)
    for run in runs:
        t, o = run["served_turn"], run["session_open"]
        print(f"{run['participants']:>12} {run['learners']:>8} {1000 * t['p50']:>7.0f}ms {1000 * t['p95']:>7.0f}ms "
              f"{1000 * o['p50']:>7.0f}ms {1000 * o['p95']:>7.0f}ms {run['rss_per_session_mb']:>9.2f}MB "
              f"{run['errors']:>6} {run['wall_seconds']:>7.1f}")
    print(f"in process, one at a time: turn p50 {1000 * peer['p50']:.1f} ms, p95 {1000 * peer['p95']:.1f} ms "
          f"({peer['n']} turns)")
    for run in runs:
        if run["error_examples"]:
            print(f"errors at {run['participants']}: e.g. {run['error_examples'][0]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
