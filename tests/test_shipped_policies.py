"""The solved policies shipped for the shipped domain (``grammars/default/policies/``).

A fresh workspace of the shipped domain takes its dialog and knowledge-track policies from them,
without solving, so the first chat prompts at once. When a change of the shipped grammar, KB,
``dialog.yaml``, ``agent.yaml`` or of the solver changes what the agent would solve, these tests
fail: regenerate the files with ``python benchmarks/ship_policies.py``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import dialog.pomdp.solver as solver_module
from dialog.agent import SHIPPED_POLICIES, Agent, solve_recipe
from dialog.model import build_dialog_model, load_params, synthetic_requests
from dialog.pomdp.cache import get_or_solve, policy_path, ship_policy, shipped_policy
from dialog.pomdp.solver import solve

REGENERATE = "the shipped policies are stale: regenerate them with python benchmarks/ship_policies.py"


def _no_solving(*args, **kwargs):
    raise AssertionError("a fresh workspace of the shipped domain solved a policy instead of taking the shipped one")


def test_a_fresh_workspace_takes_the_shipped_policies_without_solving(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Both tracks' policies come from the shipped files (origin "shipped"); the solver is never called;
    the shipped directory holds exactly these two files (no stale fingerprint)."""
    monkeypatch.setattr(solver_module, "solve", _no_solving)
    monkeypatch.delenv("CCGDIALOG_NO_SHIPPED_POLICIES", raising=False)
    progress: list[object] = []
    agent = Agent(tmp_path / "ws", params={"transcript": False}, solve_progress=lambda label, p: progress.append(label))
    assert agent.policy_origin == "shipped", REGENERATE
    assert agent.knowledge_policy_origin == "shipped", REGENERATE
    assert progress == []
    names = {agent.manager.dialog.pomdp.fingerprint() + ".npz", agent.manager.knowledge.pomdp.fingerprint() + ".npz"}
    assert {p.name for p in SHIPPED_POLICIES.iterdir() if p.name.endswith(".npz")} == names, REGENERATE
    assert agent.start() == "How can I help you?"
    # read in place, not copied into the workspace
    assert not policy_path(agent.manager.dialog.pomdp, agent.workspace).exists()


def test_the_shipped_dialog_policy_is_what_the_agent_solves(tmp_path: Path) -> None:
    """The dialog policy is a counted solve: solving it again on a fresh workspace gives a policy of the
    shipped one's quality, and on the machine and libraries that made it, the shipped one itself.

    A counted solve is repeatable on one machine with one numpy/BLAS build, but another CPU or
    build rounds differently and the search can take another path: one such pair ends at a lower
    bound of 10.00 instead of 11.10 at the start belief. So the check is the value at the start
    belief (within 15 %) and the decisions at it, and exact equality only where it can hold."""
    agent = Agent(tmp_path / "ws", params={"transcript": False, "knowledge_solve_seconds": 0}, shipped=False)
    assert agent.policy_origin.startswith("solved"), agent.policy_origin
    pomdp = agent.manager.dialog.pomdp
    recipe = solve_recipe(agent.params.solve_iterations, agent.params.solve_seconds)
    assert agent.recipes[pomdp.fingerprint()] == recipe
    shipped = shipped_policy(pomdp, SHIPPED_POLICIES, recipe)
    assert shipped is not None, REGENERATE
    solved = agent.manager.policy
    start = pomdp.start
    v_shipped, v_solved = shipped.value(start), solved.value(start)
    assert v_solved > 0.0 and abs(v_shipped - v_solved) <= 0.15 * v_solved, (v_shipped, v_solved, REGENERATE)
    if shipped.vectors.shape == solved.vectors.shape and np.allclose(shipped.vectors, solved.vectors, rtol=0.0, atol=1e-9):
        assert np.array_equal(shipped.actions, solved.actions), REGENERATE


def test_other_solve_settings_do_not_take_the_shipped_policies(tmp_path: Path) -> None:
    """Other solve settings (another recipe) solve as before."""
    agent = Agent(tmp_path / "a", params={"transcript": False, "solve_iterations": 1, "knowledge_solve_seconds": 0})
    assert agent.policy_origin.startswith("solved")


def test_no_shipped_policies_from_the_environment(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """CCGDIALOG_NO_SHIPPED_POLICIES=1 turns the shipped policies off: the agent solves."""
    monkeypatch.setenv("CCGDIALOG_NO_SHIPPED_POLICIES", "1")
    monkeypatch.setattr(solver_module, "solve", _no_solving)
    with pytest.raises(AssertionError, match="solved a policy"):
        Agent(tmp_path / "ws", params={"transcript": False})


# --------------------------------------------------------------------------- the cache's side


@pytest.fixture(scope="module")
def small():
    pomdp = build_dialog_model(synthetic_requests(2, 2), load_params()).pomdp
    return pomdp, solve(pomdp, max_iterations=3).policy


def test_ship_and_read_back_exactly(small, tmp_path: Path) -> None:
    pomdp, policy = small
    path = ship_policy(pomdp, policy, tmp_path, "solve(max_iterations=3)")
    assert path.name == f"{pomdp.fingerprint()}.npz"
    back = shipped_policy(pomdp, tmp_path, "solve(max_iterations=3)")
    assert back is not None
    assert np.array_equal(back.vectors, policy.vectors) and np.array_equal(back.actions, policy.actions)
    assert shipped_policy(pomdp, tmp_path, "solve(max_iterations=4)") is None  # another recipe
    other = build_dialog_model(synthetic_requests(2, 3), load_params()).pomdp
    assert shipped_policy(other, tmp_path, "solve(max_iterations=3)") is None  # another model


def test_a_shipped_file_is_read_once_until_it_changes(small, tmp_path: Path) -> None:
    """The same shipped file gives the same policy object again (a web service starts one agent
    per dialog); a file written anew is read anew, and a file taken away gives None."""
    import os

    pomdp, policy = small
    path = ship_policy(pomdp, policy, tmp_path, "r")
    first = shipped_policy(pomdp, tmp_path, "r")
    assert first is not None and shipped_policy(pomdp, tmp_path, "r") is first
    ship_policy(pomdp, policy, tmp_path, "r")
    stat = path.stat()
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))
    again = shipped_policy(pomdp, tmp_path, "r")
    assert again is not None and again is not first
    assert np.array_equal(again.vectors, policy.vectors)
    path.unlink()
    assert shipped_policy(pomdp, tmp_path, "r") is None


def test_get_or_solve_prefers_the_workspace_then_the_shipped_then_solves(small, tmp_path: Path) -> None:
    pomdp, policy = small
    shipped = tmp_path / "shipped"
    ship_policy(pomdp, policy, shipped, "r1")
    calls: list[int] = []

    def solve_fn(p, warm_start=None):
        calls.append(1)
        return solve(p, max_iterations=1)

    got = get_or_solve(pomdp, tmp_path / "ws", solve_fn, shipped=shipped, recipe="r1")
    assert got.origin == "shipped" and got.from_cache and not calls
    assert got.path == shipped / f"{pomdp.fingerprint()}.npz"
    got = get_or_solve(pomdp, tmp_path / "ws", solve_fn, shipped=shipped, recipe="r2")
    assert got.origin.startswith("solved") and calls == [1]
    got = get_or_solve(pomdp, tmp_path / "ws", solve_fn, shipped=shipped, recipe="r1")
    assert got.origin == "cache"  # the workspace's own policy comes first


def test_a_broken_shipped_file_is_ignored(small, tmp_path: Path) -> None:
    pomdp, policy = small
    path = ship_policy(pomdp, policy, tmp_path, "r")
    path.write_bytes(path.read_bytes()[:100])
    assert shipped_policy(pomdp, tmp_path, "r") is None
    got = get_or_solve(pomdp, tmp_path / "ws", lambda p, warm_start=None: solve(p, max_iterations=1), shipped=tmp_path, recipe="r")
    assert got.origin.startswith("solved")
