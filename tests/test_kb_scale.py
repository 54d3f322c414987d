"""A grown knowledge base answers exactly what clingo says of its files from scratch, and keeps its checks.

The oracle here is clingo itself, run on the workspace's files as they are on disk, with
nothing of the kb package between: the incremental grounding, the caches of the answer set and
the sorted request list must all agree with it after every change.
"""

from __future__ import annotations

import random
from pathlib import Path

import clingo
import pytest

from kb import DuplicateNameError, KnowledgeBase, Request, UnsatisfiableError


def _from_scratch(workspace: Path) -> tuple[list[Request], frozenset[str]]:
    """The requests (in the documented order) and the atoms of the workspace's program, by clingo alone."""
    ctl = clingo.Control(["--warn=none", "--enum-mode=cautious", "--models=0"])
    for path in sorted((workspace / "kb").glob("*.lp")):
        ctl.add("base", [], path.read_text(encoding="utf-8"))
    ctl.ground([("base", [])])
    models: list[list[clingo.Symbol]] = []
    assert ctl.solve(on_model=lambda m: models.append(m.symbols(atoms=True))).satisfiable
    atoms = models[-1]
    requests = []
    for symbol in atoms:
        if symbol.match("request", 3):
            task, item, destination = (str(a) for a in symbol.arguments)
            requests.append(Request(task, None if item == "none" else item, destination))
    requests.sort(key=lambda r: (r.task, r.item or "", r.recipient))
    return requests, frozenset(str(s) for s in atoms)


def _grown(workspace: Path, items: int, people: int) -> KnowledgeBase:
    kb = KnowledgeBase(workspace)
    for k in range(len(kb.items()) + 1, items + 1):
        kb.add_entity("item", f"item {k}")
    for k in range(len(kb.recipients()) + 1, people + 1):
        kb.add_entity("recipient", f"person {k}")
    return kb


def _agrees(kb: KnowledgeBase, workspace: Path) -> None:
    requests, atoms = _from_scratch(workspace)
    assert list(kb.requests()) == requests
    assert kb.answer_set() == frozenset(a for a in atoms if not a.startswith("__"))
    assert kb.counts()["requests"] == len(requests)
    for request in requests[:: max(1, len(requests) // 50)]:
        assert kb.validate(request).valid


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_changes_equal_a_solve_from_scratch(tmp_path: Path, seed: int) -> None:
    """Random additions (items, people, rooms, roles, repeated names) and removals on a 10 x 30 KB: after
    each, the requests and the answer set are clingo's from scratch, and additions stay incremental."""
    rng = random.Random(seed)
    kb = _grown(tmp_path, 10, 30)
    _agrees(kb, tmp_path)
    pool = [f"name {k}" for k in range(12)] + ["person 3", "Item 2", "Kitchen"]
    for _ in range(25):
        action = rng.choice(["item", "recipient", "room", "recipient", "remove", "role"])
        if action == "remove":
            victim = rng.choice([e.identifier for e in kb.entities() if e.kind != "task"])
            kb.remove_entity(victim)
        elif action == "role":
            person = rng.choice(kb.recipients())
            kb.add_role(person, rng.choice(["night porter", "head of lab", "fire warden"]))
        else:
            name = rng.choice(pool)
            try:
                kb.add_entity(action, name)
            except DuplicateNameError:
                kb.add_entity(action, name, another=True)
            assert kb.incremental
        _agrees(kb, tmp_path)
    assert KnowledgeBase(tmp_path) == kb


def test_additions_at_scale_ground_only_the_new_part(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """On a 10 x 30 workspace an addition builds no new engine (no full grounding), a removal does."""
    import kb.knowledge as knowledge

    kb = _grown(tmp_path, 10, 30)
    built: list[int] = []
    original = knowledge.Engine

    def counting(*args: object, **kwargs: object) -> object:
        built.append(1)
        return original(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(knowledge, "Engine", counting)
    kb.add_entity("recipient", "Nate")
    kb.add_entity("item", "Tea")
    kb.add_entity("room", "Annex")
    assert built == []
    _agrees(kb, tmp_path)
    kb.remove_entity("person_17")
    assert built == [1]
    _agrees(kb, tmp_path)


def test_duplicate_names_are_refused_at_scale(tmp_path: Path) -> None:
    """A name some entity has (any case, any kind) is refused and nothing is written; `another` makes a second one."""
    kb = _grown(tmp_path, 10, 30)
    domain = tmp_path / "kb" / "domain.lp"
    before = domain.read_bytes()
    with pytest.raises(DuplicateNameError) as refused:
        kb.add_entity("recipient", "Person 17")
    assert refused.value.args and "person_17" in str(refused.value)
    with pytest.raises(DuplicateNameError):
        kb.add_entity("item", "PERSON 17")
    assert domain.read_bytes() == before
    assert kb.add_entity("recipient", "Person 17", another=True).identifier == "person_17_2"
    _agrees(kb, tmp_path)


def test_constraints_are_checked_on_the_incremental_path(tmp_path: Path) -> None:
    """A user constraint that reads the added atoms positively is delta-safe: the addition stays incremental,
    and an addition that breaks it is refused with the constraint named, the files left as they were."""
    kb = _grown(tmp_path, 10, 30)
    (tmp_path / "kb" / "banned.lp").write_text(
        "banned(zed).\n% no one who is banned may be a recipient\n:- recipient(R), banned(R).\n", encoding="utf-8"
    )
    kb.reload()
    assert kb.incremental
    files = {p.name: p.read_bytes() for p in (tmp_path / "kb").glob("*.lp")}
    with pytest.raises(UnsatisfiableError) as broken:
        kb.add_entity("recipient", "Zed")
    assert "banned.lp:3" in str(broken.value) or any("banned" in v.text for v in broken.value.violations)
    assert {p.name: p.read_bytes() for p in (tmp_path / "kb").glob("*.lp")} == files
    assert "zed" not in kb.recipients()
    kb.add_entity("recipient", "Yves")  # the KB goes on working after the refusal
    assert kb.incremental
    _agrees(kb, tmp_path)


def test_an_aggregate_constraint_falls_back_to_a_full_check(tmp_path: Path) -> None:
    """A constraint over a count is not delta-safe: additions reload the program, and the limit still holds."""
    kb = _grown(tmp_path, 10, 30)
    (tmp_path / "kb" / "limit.lp").write_text(":- #count { R : recipient(R) } > 31.\n", encoding="utf-8")
    kb.reload()
    assert not kb.incremental
    kb.add_entity("recipient", "Nate")
    with pytest.raises(UnsatisfiableError):
        kb.add_entity("recipient", "Zoe")
    assert "zoe" not in KnowledgeBase(tmp_path).recipients()
    _agrees(kb, tmp_path)
