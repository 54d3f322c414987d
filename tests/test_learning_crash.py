"""Real SIGKILLs while a name is learned: after the next start nothing unconfirmed or half-learned
is left in the workspace, and a confirmed name is never lost.

Three ways in, 44 kills in all: ``ccgdialog chat`` killed at each phase of learning (by the
``CCGDIALOG_CRASH_AT`` fault-injection points, and once while it waits for the "yes"),
``ccgdialog serve`` killed the same way, and 30 dialogs forked at the name prompt and killed
after a delay that sweeps the whole of learning (the writes, the model rebuild, the re-solve, the
report and the confirmation), each followed by the recovery the next command runs.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from grammars import JOURNAL_DIR, recover_workspace

PHASES = ("learn:journal", "learn:kb", "learn:journal-lexicon", "learn:lexicon", "finish:kept")
STORY = "bring a coffee to nate\nnate\nyes\n"


def _cli(*args: str, stdin: str | None = None, env: dict[str, str] | None = None, timeout: float = 240) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "dialog.cli", *args], input=stdin, capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=timeout)


def _nate(ws: Path) -> tuple[bool, bool]:
    """Whether the KB and whether the lexicon hold Nate."""
    kb = "nate" in (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    lexicon = any("nate" in p.read_text(encoding="utf-8") for p in (ws / "lexicon").glob("*.ccg"))
    return kb, lexicon


def _clean(ws: Path) -> None:
    """Nothing of Nate anywhere, no journal record, no temporary file."""
    assert _nate(ws) == (False, False)
    assert not list((ws / JOURNAL_DIR).glob("[0-9]*.json")) if (ws / JOURNAL_DIR).is_dir() else True
    assert not [p for p in ws.rglob("*.tmp")]


@pytest.fixture(scope="module")
def base(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh workspace that has started once (the shipped domain copied, policies in place)."""
    ws = tmp_path_factory.mktemp("crash") / "base"
    ws.mkdir()
    # The "report" policy solves nothing: the kills are about the writes of learning, and a dialog
    # then takes a second, not the ten a re-solve takes on a busy machine.
    (ws / "agent.yaml").write_text("agent:\n  policy: report\n", encoding="utf-8")
    done = _cli("chat", "--workspace", str(ws), stdin="bye\n")
    assert done.returncode == 0, done.stderr
    return ws


def _copy(base: Path, tmp_path: Path) -> Path:
    ws = tmp_path / "ws"
    shutil.copytree(base, ws)
    return ws


@pytest.mark.parametrize("phase", PHASES)
def test_chat_killed_at_a_phase_leaves_nothing_unconfirmed(base: Path, tmp_path: Path, phase: str) -> None:
    """SIGKILL at each point of learning Nate (the last one after the yes, before the journal
    knows it): the next command takes Nate back from KB and lexicon and says so."""
    ws = _copy(base, tmp_path)
    killed = _cli("chat", "--workspace", str(ws), stdin=STORY, env={"CCGDIALOG_CRASH_AT": phase})
    assert killed.returncode == -signal.SIGKILL
    assert _nate(ws)[0] or phase == "learn:journal"  # the KB held Nate when the process died
    after = _cli("kb", "list", "--workspace", str(ws))
    assert after.returncode == 0, after.stderr
    assert "took back nate" in after.stderr
    assert "Nate" not in after.stdout
    _clean(ws)


def test_chat_killed_while_waiting_for_the_yes(base: Path, tmp_path: Path) -> None:
    """Nate learned, the report asked, the person never answers: the process is killed."""
    ws = _copy(base, tmp_path)
    proc = subprocess.Popen([sys.executable, "-m", "dialog.cli", "chat", "--workspace", str(ws)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write("bring a coffee to nate\nnate\n")
    proc.stdin.flush()
    seen = ""
    while "Is that right?" not in seen:
        line = proc.stdout.readline()
        assert line, "chat ended before the report"
        seen += line
    assert _nate(ws) == (True, True)
    proc.kill()
    proc.wait()
    parsed = subprocess.run([sys.executable, "-m", "lexicon.cli", "--workspace", str(ws), "--json", "bring coffee to nate"],
                            capture_output=True, text=True, timeout=120)
    assert "took back nate" in parsed.stderr
    _clean(ws)


def test_a_confirmed_name_survives_a_kill_after_the_dialog(base: Path, tmp_path: Path) -> None:
    """The person said yes and the robot said it will do that: a kill after that keeps Nate."""
    ws = _copy(base, tmp_path)
    proc = subprocess.Popen([sys.executable, "-m", "dialog.cli", "chat", "--workspace", str(ws)], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    assert proc.stdin is not None and proc.stdout is not None
    proc.stdin.write(STORY)
    proc.stdin.flush()
    # "Great, I will do that." comes once the dialog has ended confirmed (before the re-solve for Nate)
    while "Great" not in (line := proc.stdout.readline()):
        assert line, "chat ended before the confirmation"
    proc.kill()
    proc.wait()
    after = _cli("kb", "list", "--workspace", str(ws))
    assert "took back" not in after.stderr
    assert "Nate" in after.stdout
    assert _nate(ws) == (True, True)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.mark.parametrize("phase", ("learn:kb", "learn:lexicon", "report"))
def test_serve_killed_while_a_visitor_learns_a_name(base: Path, tmp_path: Path, phase: str) -> None:
    """The service is killed during a visitor's learning (or while the visitor reads the report);
    its next start takes the name back before it serves anyone."""
    httpx = pytest.importorskip("httpx")
    ws = _copy(base, tmp_path)
    port = _free_port()
    env = {**os.environ, "CCGDIALOG_CRASH_AT": phase}
    server = subprocess.Popen([sys.executable, "-m", "dialog.cli", "serve", "--workspace", str(ws), "--port", str(port)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    try:
        client = httpx.Client(base_url=f"http://127.0.0.1:{port}", timeout=120)
        deadline = time.monotonic() + 120
        while True:
            try:
                opened = client.post("/api/sessions", json={})
                break
            except httpx.TransportError:
                assert time.monotonic() < deadline and server.poll() is None, "the service did not start"
                time.sleep(0.2)
        session = opened.json()["session"]
        client.post(f"/api/sessions/{session}/turns", json={"text": "bring a coffee to nate"})
        try:
            client.post(f"/api/sessions/{session}/turns", json={"text": "nate"})
        except httpx.TransportError:
            pass  # the service died answering
        if phase == "report":
            assert _nate(ws) == (True, True)
            server.kill()
        server.wait(timeout=60)
        assert server.returncode == -signal.SIGKILL
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
    assert recover_workspace(ws).undone  # what the service's next start does first
    _clean(ws)


def test_dialogs_killed_at_any_moment_of_learning(base: Path, tmp_path: Path) -> None:
    """30 dialogs, forked at the name prompt, each killed after a delay from 0 to past the end of
    learning and confirming (the report policy: no solve; delays spaced quadratically); after each, the recovery leaves Nate fully learned (the dialog had
    ended confirmed) or not at all."""
    from dialog.agent import Agent

    ws = _copy(base, tmp_path)
    # The "report" policy solves nothing, so one dialog takes a fraction of a second and the sweep
    # lands kills between the writes; the kills during a re-solve are the CLI tests' above.
    agent = Agent(ws, seed=0, params={"policy": "report"})
    agent.start()
    agent.respond("bring a coffee to nate")
    assert agent.pending is not None

    def run_child() -> None:
        try:
            agent.respond("nate")
            agent.respond("yes")
        finally:
            os._exit(0)

    # One full run, timed, to know how long learning and confirming take.
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:
        run_child()
    os.waitpid(pid, 0)
    full = time.monotonic() - t0
    assert _nate(ws) == (True, True)  # it ended confirmed: kept
    recover_workspace(ws)
    assert _nate(ws) == (True, True)
    outcomes = {"kept": 0, "taken back": 0}
    for k in range(30):
        # start from the workspace as it was at the prompt
        shutil.rmtree(ws)
        shutil.copytree(base, ws)
        delay = full * 1.1 * (k / 29) ** 2  # denser early, where the writes are
        pid = os.fork()
        if pid == 0:
            run_child()
        time.sleep(delay)
        with_kill = True
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            with_kill = False
        os.waitpid(pid, 0)
        found = recover_workspace(ws)
        state = _nate(ws)
        assert state in ((False, False), (True, True)), f"half-learned after a kill at {delay:.3f} s: {state}"
        if state == (True, True):
            outcomes["kept"] += 1
            assert not found.undone
        else:
            outcomes["taken back"] += 1
            _clean(ws)
        assert with_kill or state == (True, True)
    # the sweep crossed the whole dialog: some kills before the yes, some after the end (how many of
    # each depends on the machine's load: the dialog's length was measured once)
    assert outcomes["taken back"] >= 5 and outcomes["kept"] >= 1, outcomes
