"""Nothing is lost: concurrent writers both land, a writer killed at any point leaves the old or the new state."""

from __future__ import annotations

import os
import random
import signal
import time
from pathlib import Path

from kb import KnowledgeBase


def _child(body) -> int:
    """Fork a child running ``body()``; the child never returns into pytest."""
    pid = os.fork()
    if pid == 0:  # pragma: no cover - runs in the child
        code = 0
        try:
            body()
        except BaseException:
            code = 1
        finally:
            os._exit(code)
    return pid


def test_reload_gives_an_equal_kb(tmp_path: Path) -> None:
    """A workspace KB after additions, a removal and a rename reloads to an equal KB."""
    kb = KnowledgeBase(tmp_path)
    kb.add_entity("recipient", "Nate")
    kb.add_entity("item", "juice")
    kb.remove_entity("coke")
    kb.rename_entity("bob", "Robert")
    again = KnowledgeBase(tmp_path)
    assert again == kb
    assert again.surface("bob") == "Robert" and "coke" not in again.items()


def test_shipped_files_are_copied_not_changed(tmp_path: Path) -> None:
    """The workspace starts as a copy of the shipped domain; changing it leaves the package data alone."""
    import grammars

    shipped = grammars.domain_files(".lp")
    kb = KnowledgeBase(tmp_path)
    assert {name: (tmp_path / "kb" / name).read_text(encoding="utf-8") for name in shipped} == shipped
    kb.add_entity("recipient", "Nate")
    assert grammars.domain_files(".lp") == shipped


def test_two_processes_adding_at_once_both_land(tmp_path: Path) -> None:
    """Two processes adding 12 entities each to one workspace at the same time lose none of them."""
    KnowledgeBase(tmp_path)
    go = tmp_path / "go"

    def writer(prefix: str) -> None:
        kb = KnowledgeBase(tmp_path)
        while not go.exists():
            time.sleep(0.001)
        for k in range(12):
            kb.add_entity("recipient", f"{prefix} {k}")

    pids = [_child(lambda: writer("ann")), _child(lambda: writer("ben"))]
    go.touch()
    for pid in pids:
        _, status = os.waitpid(pid, 0)
        assert os.waitstatus_to_exitcode(status) == 0
    people = set(KnowledgeBase(tmp_path).recipients())
    expected = {f"ann_{k}" for k in range(12)} | {f"ben_{k}" for k in range(12)}
    assert expected <= people
    assert len(people) == 5 + 24


def test_sigkill_during_writes_leaves_a_consistent_prefix(tmp_path: Path) -> None:
    """A writer killed with SIGKILL at 40 random moments: the workspace always loads and holds e_0 … e_(n-1)."""
    KnowledgeBase(tmp_path)
    rng = random.Random(20261213)
    ready = tmp_path / "ready"
    seen = 0
    kills = 0
    # 40 kills at random moments; on a loaded machine a few more, later ones, make sure some additions land.
    delays = [rng.uniform(0.0, 0.03) for _ in range(40)]
    extra = 0
    while delays:
        delay = delays.pop(0)
        if ready.exists():
            ready.unlink()

        def writer() -> None:
            kb = KnowledgeBase(tmp_path)
            n = sum(1 for item in kb.items() if item.startswith("e_"))
            ready.touch()
            while True:
                kb.add_entity("item", f"e {n}")
                n += 1

        pid = _child(writer)
        while not ready.exists():
            time.sleep(0.0005)
        time.sleep(delay)
        os.kill(pid, signal.SIGKILL)
        _, status = os.waitpid(pid, 0)
        kills += os.WIFSIGNALED(status)
        kb = KnowledgeBase(tmp_path)  # must load: never a broken file
        added = sorted(int(item[2:]) for item in kb.items() if item.startswith("e_"))
        assert added == list(range(len(added))), "not a prefix"
        assert len(added) >= seen, "an addition was lost"
        assert set(kb.recipients()) == {"alice", "bob", "carol", "dave", "ellen"}
        seen = len(added)
        if not delays and seen == 0 and extra < 10:
            extra += 1
            delays.append(0.3)
    assert kills == 40 + extra
    assert seen > 0
    KnowledgeBase(tmp_path).add_entity("item", "last")
    assert list((tmp_path / "kb").glob(".*.tmp")) == []  # leftovers of killed writes are cleaned up
