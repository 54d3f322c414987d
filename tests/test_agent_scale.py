"""Issue 15 in the chat agent: the summary policy chosen by size (or by the ``policy`` option), over
implicit models, with the whole of Algorithm 1 and learning a name without a re-solve."""

from __future__ import annotations

import threading
from pathlib import Path

import numpy as np
import pytest

import dialog.pomdp.solver as solver_module
from dialog.agent import Agent, AgentError, policy_kind
from dialog.experiments.demo import ScriptedUser
from dialog.model import ImplicitDialogPOMDP
from dialog.summary import AUTO_FLAT_MAX_REQUESTS, BoundSummaryPolicy, kept_summary_policy
from kb import KnowledgeBase
from kb.request import Request


def _no_solving(*args, **kwargs):
    raise AssertionError("the summary policy needs no POMDP solve")


def play(agent: Agent, user: ScriptedUser, limit: int = 30) -> list:
    agent.start()
    responses = []
    while not agent.done and len(responses) < limit:
        responses.append(agent.respond(user.answer(agent.pending)))
    return responses


@pytest.mark.parametrize(
    ("policy", "n", "expected"),
    [("auto", 63, "solve"), ("auto", AUTO_FLAT_MAX_REQUESTS, "solve"), ("auto", AUTO_FLAT_MAX_REQUESTS + 1, "summary"),
     ("auto", 10_000, "summary"), ("solve", 10_000, "solve"), ("summary", 4, "summary"), ("report", 500, "report")],
)
def test_policy_kind_by_size_and_option(policy, n, expected):
    assert policy_kind(policy, n) == expected


def test_an_unknown_policy_is_refused(tmp_path: Path):
    with pytest.raises(AgentError, match="policy must be one of auto, solve, summary, report"):
        Agent(tmp_path / "ws", params={"policy": "fast"})


def test_the_shipped_domain_keeps_the_flat_policy(tmp_path: Path):
    agent = Agent(tmp_path / "ws", params={"transcript": False})
    assert agent.policy_kind == "solve"
    assert not isinstance(agent.manager.policy, BoundSummaryPolicy)


def test_summary_option_runs_a_whole_dialog_without_solving(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setattr(solver_module, "solve", _no_solving)
    agent = Agent(tmp_path / "ws", params={"policy": "summary", "transcript": False})
    assert agent.policy_kind == "summary"
    assert isinstance(agent.manager.dialog.pomdp, ImplicitDialogPOMDP)
    assert isinstance(agent.manager.knowledge.pomdp, ImplicitDialogPOMDP)
    assert agent.knowledge_policy is None
    assert agent.policy_origin.startswith("summary policy")
    responses = play(agent, ScriptedUser("delivery", "sandwich", "Carol"))
    assert responses[-1].done and responses[-1].confirmed
    assert responses[-1].request == Request("delivery", "sandwich", "carol")


def test_summary_policy_learns_a_name_with_no_resolve(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    import dialog.summary as summary_module

    monkeypatch.setattr(solver_module, "solve", _no_solving)
    monkeypatch.setattr(summary_module, "_MEMORY", {})  # what other tests of this process solved is not kept
    agent = Agent(tmp_path / "ws", params={"policy": "summary", "transcript": False})
    responses = play(agent, ScriptedUser("delivery", "coffee", "Nate"))
    last = responses[-1]
    assert last.confirmed and last.request == Request("delivery", "coffee", "nate")
    assert [(l.kind, l.identifier) for l in last.learned] == [("recipient", "nate")]
    assert "nate" in {e.identifier for e in KnowledgeBase(tmp_path / "ws").entities("recipient")}
    # the grown models are implicit too, and the policy is bound to the grown dialog model
    assert agent.manager.policy.model is agent.manager.dialog
    assert "nate" in agent.manager.dialog.slot_values["recipient"]
    # 9 -> 10 people and rooms is another size bucket: the dialog went on with the neighbouring one's
    # policy while this one was solved in the background, and the next agent finds it kept
    assert agent.policy_origin.startswith("summary policy of the neighbouring size")
    for thread in threading.enumerate():
        if thread.name == "summary-policy":
            thread.join(timeout=120)
    assert kept_summary_policy(agent.manager.dialog, tmp_path / "ws") is not None
    assert Agent(tmp_path / "ws", params={"policy": "summary", "transcript": False}).policy_origin.startswith("summary policy (")


def test_a_grown_workspace_switches_to_the_summary_policy_by_itself(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """The shipped domain has 63 requests; with 3 more items and 3 more people its deliveries alone are
    8 x 8 = 64 and all its requests 8 x (8 + 4 rooms) + 2 x (8 + 4) = 120 > 100: auto takes the summary policy."""
    ws = tmp_path / "ws"
    kb = KnowledgeBase(ws)
    for name in ("Tea", "Muffin", "Latte"):
        kb.add_entity("item", name)
    for name in ("Nate", "Priya", "Hiroshi"):
        kb.add_entity("recipient", name)
    monkeypatch.setattr(solver_module, "solve", _no_solving)
    agent = Agent(ws, params={"transcript": False})
    assert len(agent.manager.dialog.requests) == 120
    assert agent.policy_kind == "summary"
    # the words of the six entities were written at start, so the parser knows them
    responses = play(agent, ScriptedUser("delivery", "muffin", "Priya"))
    assert responses[-1].confirmed and responses[-1].request == Request("delivery", "muffin", "priya")


def test_chat_policy_option(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]):
    import io

    from dialog.cli import main

    monkeypatch.setattr(solver_module, "solve", _no_solving)
    monkeypatch.setattr("sys.stdin", io.StringIO("bring coffee to alice\nyes\n"))
    code = main(["chat", "--workspace", str(tmp_path / "ws"), "--policy", "summary", "--no-transcript", "--progress", "none"])
    out = capsys.readouterr().out
    assert code == 0
    assert "request: <delivery, coffee, alice>" in out and "confirmed: yes" in out


def test_a_cut_summary_policy_file_is_solved_again(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    import dialog.summary as summary_module
    from dialog.model import build_dialog_model, synthetic_requests

    monkeypatch.setattr(summary_module, "_MEMORY", {})
    m = build_dialog_model(synthetic_requests(3, 4))
    policy = summary_module.summary_policy(m, tmp_path)
    (path,) = (tmp_path / "policies").glob("summary-*.npz")
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])  # a crash mid-copy, say
    summary_module._MEMORY.clear()
    assert summary_module.kept_summary_policy(m, tmp_path) is None
    again = summary_module.summary_policy(m, tmp_path)
    assert np.array_equal(again.q, policy.q)
    assert summary_module.kept_summary_policy(m, tmp_path) is not None  # and written whole again


def test_a_policy_solved_for_one_workspace_is_kept_in_another(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    import dialog.summary as summary_module
    from dialog.model import build_dialog_model, synthetic_requests

    monkeypatch.setattr(summary_module, "_MEMORY", {})
    m = build_dialog_model(synthetic_requests(3, 5))
    summary_module.summary_policy(m, tmp_path / "a")
    assert summary_module.kept_summary_policy(m, tmp_path / "b") is not None  # from this process's memory
    assert [p.name for p in (tmp_path / "a" / "policies").glob("summary-*.npz")] == \
        [p.name for p in (tmp_path / "b" / "policies").glob("summary-*.npz")]
