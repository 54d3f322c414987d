"""The background re-solve in a worker process (:func:`dialog.ready.solve_pool`), as the web service runs it.

A solve in a thread of the server holds the interpreter lock between numpy calls and so slows every
other dialog's turns; in a worker process it does not. The contract is the thread's
(tests/test_background_solve.py): the reply comes first, the solved policy is installed at the start
of a later turn, a cancelled solve installs nothing. Here the worker's work is gated by files the test
writes, so "the solve is still running" is a fact of the test, not a race.
"""

from __future__ import annotations

import functools
import os
import time
from pathlib import Path

import numpy as np
import pytest

from dialog.agent import Agent
from dialog.manager import Augment
from dialog.pomdp.cache import policy_path
from dialog.ready import BackgroundSolve, running_solves, shutdown_solve_pools, solve_pool
from dialog.web.errors import InvalidRequest
from dialog.web.sessions import SessionPool

# One trial decides the policy; the safety cap is out of the way, so a loaded machine solves the same one.
PARAMS = {"transcript": False, "knowledge_solve_seconds": 0, "augment_solve_iterations": 1, "augment_solve_seconds": 300,
          "background_solve": True}


def _gated(started: str, gate: str, checkpoint) -> tuple[str, int]:
    """Work for a worker: say it started, wait for the gate file, pass a checkpoint, note and record."""
    Path(started).write_text(str(os.getpid()))
    deadline = time.monotonic() + 120
    while not os.path.exists(gate):
        assert time.monotonic() < deadline, "the test never opened the gate"
        time.sleep(0.01)
    checkpoint()
    checkpoint.notes.append("a note from the worker")
    checkpoint.recipes["f1"] = "solve(max_iterations=1)"
    return "policy", os.getpid()


def _wait_for(path: Path) -> None:
    deadline = time.monotonic() + 120
    while not path.exists():
        assert time.monotonic() < deadline, f"{path.name} never appeared"
        time.sleep(0.01)


def test_a_worker_solve_is_running_until_its_answer_is_collected_then_installs_once_with_its_notes(tmp_path: Path) -> None:
    """In a worker process (another pid): listed by running_solves while gated; the result, the worker's
    notes and recipes arrive together; install gives it once."""
    started, gate = tmp_path / "started", tmp_path / "gate"
    job = BackgroundSolve(functools.partial(_gated, str(started), str(gate)), "model", workspace=tmp_path,
                          pool=solve_pool(1)).start()
    _wait_for(started)
    assert int(started.read_text()) != os.getpid()
    assert job.running and running_solves(tmp_path) == [job]
    assert not job.install(lambda result: pytest.fail("installed before the worker answered"))
    gate.touch()
    assert job.wait(120) and job.error is None and not job.running
    assert running_solves(tmp_path) == []
    got: list = []
    assert job.install(got.append) and not job.install(got.append)
    assert got[0][0] == "policy" and got[0][1] != os.getpid()
    assert job.notes == ["a note from the worker"] and job.recipes == {"f1": "solve(max_iterations=1)"}


def test_a_cancelled_worker_solve_stops_at_its_checkpoint_and_installs_nothing(tmp_path: Path) -> None:
    """cancel() while the worker waits at its gate: the worker's next checkpoint raises (the flag
    file), the job ends without an error, keeps no notes and installs nothing."""
    started, gate = tmp_path / "started", tmp_path / "gate"
    job = BackgroundSolve(functools.partial(_gated, str(started), str(gate)), pool=solve_pool(1)).start()
    _wait_for(started)
    job.cancel()
    gate.touch()
    assert job.wait(120) and job.error is None and job.cancelled
    assert not job.install(lambda result: pytest.fail("a cancelled solve installed its policy"))
    assert job.notes == [] and job.recipes == {}


def test_a_job_cancelled_before_a_worker_took_it_never_runs(tmp_path: Path) -> None:
    """One worker busy with a gated job: a second job cancelled while it waits for the worker never
    runs (its started file never appears) and ends at once."""
    first_started, gate = tmp_path / "first", tmp_path / "gate"
    first = BackgroundSolve(functools.partial(_gated, str(first_started), str(gate)), pool=solve_pool(1)).start()
    _wait_for(first_started)
    second_started = tmp_path / "second"
    second = BackgroundSolve(functools.partial(_gated, str(second_started), str(gate)), pool=solve_pool(1)).start()
    second.cancel()
    gate.touch()
    assert first.wait(120) and second.wait(120)
    assert first.install(lambda result: None)
    assert not second.install(lambda result: pytest.fail("a cancelled solve installed"))
    assert not second_started.exists()


def test_an_agent_with_a_solve_pool_answers_first_and_takes_the_workers_policy_which_equals_the_foreground_one(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The name's reply comes from the mapped policy; the solve runs in the worker (this process's
    solver is broken on purpose, so a solve here would fail); the next turn after it ended runs on its
    policy, the one in the cache and the one a foreground solve with the same trial gives."""
    def broken(*args, **kwargs):
        raise AssertionError("solved in the server's process")

    monkeypatch.setattr("dialog.pomdp.solver.solve", broken)
    agent = Agent(tmp_path / "on", seed=0, params=PARAMS, solve_pool=solve_pool(1))
    agent.start()
    agent.respond("Please bring a coffee to Nate.")
    assert isinstance(agent.pending, Augment)
    reply = agent.respond("Their name is Nate.")
    assert reply.text == "Thank you, now I know Nate. I will bring the coffee to Nate. Is that right?"
    job = agent.background
    ready = agent.manager.policy
    assert job is not None and "mapped" in agent.policy_origin
    assert job.wait(180) and job.error is None
    assert agent.manager.policy is ready  # nothing swapped between turns
    final = agent.respond("yes")
    assert final.confirmed and "in the background" in agent.turns[-1]["policy_replaced"]
    grown = agent.manager.dialog.pomdp
    assert policy_path(grown, tmp_path / "on").exists()
    monkeypatch.undo()

    off = Agent(tmp_path / "off", seed=0, params={**PARAMS, "background_solve": False})
    off.start()
    off.respond("Please bring a coffee to Nate.")
    off.respond("Their name is Nate.")
    np.testing.assert_array_equal(off.manager.policy.vectors, agent.manager.policy.vectors)
    np.testing.assert_array_equal(off.manager.policy.actions, agent.manager.policy.actions)


def test_shutting_the_pools_down_cancels_their_running_solves_and_a_new_pool_works(tmp_path: Path) -> None:
    """A server that stops: its running worker solve is cancelled (installs nothing); solve_pool then
    makes a fresh pool whose solves run."""
    started, gate = tmp_path / "started", tmp_path / "gate"
    old = solve_pool(1)
    job = BackgroundSolve(functools.partial(_gated, str(started), str(gate)), workspace=tmp_path, pool=old).start()
    _wait_for(started)
    shutdown_solve_pools()
    assert job.cancelled
    gate.touch()
    assert job.wait(120) and not job.install(lambda result: pytest.fail("installed after the shutdown"))
    fresh = solve_pool(1)
    assert fresh is not old
    again = BackgroundSolve(functools.partial(_gated, str(tmp_path / "again"), str(gate)), pool=fresh).start()
    assert again.wait(120) and again.install(lambda result: None)


@pytest.mark.parametrize("workers", [0, -1, 1.5, True, "2"])
def test_a_pool_needs_a_positive_whole_number_of_workers(workers) -> None:
    """solve_pool names its argument and what it found."""
    with pytest.raises(ValueError, match=rf"workers must be a positive integer, found {workers!r}"):
        solve_pool(workers)


@pytest.mark.parametrize("workers", [-1, 1.0, None])
def test_the_session_pool_refuses_a_bad_number_of_solve_workers(tmp_path: Path, workers) -> None:
    """SessionPool(solve_workers=...) accepts 0 (threads) and up, nothing else."""
    with pytest.raises(InvalidRequest, match="solve_workers must be an integer >= 0"):
        SessionPool(tmp_path, store=None, solve_workers=workers)  # type: ignore[arg-type]


_OWNER = """
import os, sys
from dialog.ready import solve_pool
pool = solve_pool(1)
print(pool.submit(os.getpid).result(timeout=120), flush=True)
sys.stdin.read()  # until the test kills this process
"""


def test_a_worker_ends_when_the_process_it_solves_for_is_killed(tmp_path: Path) -> None:
    """A server killed with SIGKILL runs no exit handler: its solve worker notices the owner is gone
    (within OWNER_CHECK_SECONDS, 2 s) and ends, instead of staying alive, niced, holding the fork
    server's lifeline open (so the fork server stayed too)."""
    import signal
    import subprocess
    import sys

    owner = subprocess.Popen([sys.executable, "-c", _OWNER], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                             cwd=Path(__file__).resolve().parents[1])
    try:
        worker = int(owner.stdout.readline())
        os.kill(worker, 0)  # the worker runs
    finally:
        owner.send_signal(signal.SIGKILL)
        owner.wait(timeout=30)
    for _ in range(300):  # up to 30 s on a loaded machine; the check runs every 2 s
        try:
            os.kill(worker, 0)
        except ProcessLookupError:
            break
        try:  # a zombie child of the fork server counts as ended
            with open(f"/proc/{worker}/stat", encoding="ascii") as stat:
                if stat.read().split(")")[-1].split()[0] == "Z":
                    break
        except OSError:
            break
        time.sleep(0.1)
    else:
        pytest.fail(f"the solve worker {worker} outlived its killed owner")
