"""Studies: presets, the 7 x 7 cards, study.yaml, participant assignment and per-session workspaces."""

from __future__ import annotations

import os
import random
import time
from collections import Counter
from pathlib import Path

import pytest

from dialog.web.study import (
    PRESETS,
    UNKNOWN_ITEMS,
    UNKNOWN_PEOPLE,
    Card,
    StudyConfig,
    StudyError,
    StudyFileError,
    assign,
    base_workspace,
    init_study,
    load_study,
    parse_study,
    session_workspace,
    study_dir,
)


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, StudyConfig]:
    """A paper-robot study made once for the module (no warm-up: that solves for about a minute)."""
    root = tmp_path_factory.mktemp("study")
    return root, init_study(root, "paper-robot", seed=5, warm_up=False)


# --------------------------------------------------------------------------- presets and assignment


def test_presets_mirror_the_paper() -> None:
    """paper-robot: within-subject, dual track vs static KB, two trials; paper-mturk: between, vs fixed N = 8, one."""
    robot, mturk = PRESETS["paper-robot"], PRESETS["paper-mturk"]
    assert (robot.design, robot.conditions, robot.trials_per_participant) == ("within", ("dual-track", "static"), 2)
    assert (mturk.design, mturk.conditions, mturk.trials_per_participant) == ("between", ("dual-track", "fixed-8"), 1)
    assert robot.questions[2] == "The robot frustrated me" and robot.scale[0] == "strongly disagree"
    assert len(robot.scale) == 5


@pytest.mark.parametrize("seed", [0, 1, 7, 12345])
def test_within_subject_orders_are_counterbalanced(seed: int) -> None:
    """Over 8 participants (4 blocks of AB + BA) exactly 4 get dual track first and 4 static first, and
    each block of two holds both orders."""
    config = StudyConfig("custom", "within", ("dual-track", "static"), 2, seed=seed)
    orders = [config.assign(i) for i in range(8)]
    assert Counter(orders) == {("dual-track", "static"): 4, ("static", "dual-track"): 4}
    for block in range(4):
        assert {orders[2 * block], orders[2 * block + 1]} == {("dual-track", "static"), ("static", "dual-track")}


@pytest.mark.parametrize("seed", [0, 3, 99])
def test_between_subject_assignment_is_balanced(seed: int) -> None:
    """Over 8 participants exactly 4 meet the dual track and 4 the fixed-8 agent, one trial each."""
    config = StudyConfig("custom", "between", ("dual-track", "fixed-8"), 1, seed=seed)
    orders = [config.assign(i) for i in range(8)]
    assert Counter(orders) == {("dual-track",): 4, ("fixed-8",): 4}


def test_assignment_is_reproducible_and_seeded() -> None:
    """The same seed and index give the same order every time; across seeds the block orders differ
    (some of 20 blocks must differ between seeds 0 and 1, else the seed did nothing)."""
    a = StudyConfig("custom", "within", ("dual-track", "static"), 2, seed=0)
    b = StudyConfig("custom", "within", ("dual-track", "static"), 2, seed=1)
    assert [a.assign(i) for i in range(40)] == [assign(a, i) for i in range(40)]
    assert [a.assign(i) for i in range(0, 40, 2)] != [b.assign(i) for i in range(0, 40, 2)]


def test_three_conditions_within_cover_all_six_orders_per_block() -> None:
    """With three conditions a block holds the 3! = 6 orders once each."""
    config = StudyConfig("custom", "within", ("dual-track", "static", "fixed-8"), 3)
    assert len(set(config.assign(i) for i in range(6))) == 6


def test_an_explicit_rng_shuffles_the_block() -> None:
    """A given random.Random is used instead of the seed (same state, same order)."""
    config = PRESETS["paper-robot"]
    assert config.assign(0, random.Random(4)) == config.assign(0, random.Random(4))


@pytest.mark.parametrize("index", [-1, 1.5, "0", True])
def test_bad_participant_index(index: object) -> None:
    """A participant index is a non-negative int."""
    with pytest.raises(StudyError, match="participant index"):
        PRESETS["paper-robot"].assign(index)  # type: ignore[arg-type]


BAD_CONFIGS = [
    ({"design": "sideways"}, "study design: expected one of within, between"),
    ({"conditions": ("dual-track",)}, "study conditions: expected at least two"),
    ({"conditions": ("static", "static")}, "expected distinct agent names"),
    ({"trials_per_participant": 1}, "within-subject study of 2 conditions has 2 trial(s)"),
    ({"kb": "global"}, "study kb: expected one of per-session, shared"),
    ({"scale": ("yes",)}, "study scale: expected at least two response labels"),
    ({"seed": "zero"}, "study seed: expected an integer"),
    ({"items": (Card("a", "A", True), Card("a", "B", False))}, "expected distinct card ids"),
]


@pytest.mark.parametrize(("change", "message"), BAD_CONFIGS, ids=[m for _, m in BAD_CONFIGS])
def test_bad_config_fields_are_named(change: dict[str, object], message: str) -> None:
    """Each field out of range is refused with a message naming it."""
    fields = {"preset": "custom", "design": "within", "conditions": ("dual-track", "static"), "trials_per_participant": 2}
    with pytest.raises(StudyError, match=message.replace("(", r"\(").replace(")", r"\)")):
        StudyConfig(**{**fields, **change})  # type: ignore[arg-type]


# --------------------------------------------------------------------------- init: the cards and the base domain


def test_cards_are_7_by_7_with_2_and_2_unknown(study: tuple[Path, StudyConfig]) -> None:
    """7 items and 7 people; the unknown ones are latte, muffin, Nate, Priya with the ids the KB gives them
    when learned (nate, priya: lower case); of the 49 item-person pairs 5 x 5 = 25 need no new name."""
    _, config = study
    assert len(config.items) == 7 and len(config.people) == 7
    assert sorted(c.name for c in config.items if not c.known) == sorted(UNKNOWN_ITEMS) == ["latte", "muffin"]
    assert sorted(c.name for c in config.people if not c.known) == sorted(UNKNOWN_PEOPLE) == ["Nate", "Priya"]
    assert {c.id for c in config.people if not c.known} == {"nate", "priya"}
    known_pairs = sum(1 for i in config.items for p in config.people if i.known and p.known)
    assert known_pairs == 25 and round(1 - known_pairs / 49, 2) == 0.49
    assert config.cards["items"][0] == {"id": "apple", "name": "apple", "known": True}


def test_base_domain_knows_exactly_the_known_cards(study: tuple[Path, StudyConfig]) -> None:
    """The base KB has every known card and none of the unknown ones; the unknown names are unknown
    words of its lexicon (so the parser leaves them for the robot to learn)."""
    from dialog._agent_backends import load_grammar
    from kb import KnowledgeBase

    root, config = study
    base = base_workspace(root)
    kb = KnowledgeBase(base)
    assert set(kb.items()) == {c.id for c in config.items if c.known}
    assert set(kb.recipients()) == {c.id for c in config.people if c.known}
    words = load_grammar(base).words()
    for name in UNKNOWN_ITEMS + UNKNOWN_PEOPLE:
        assert name.lower() not in words


def test_the_base_policy_is_ready(study: tuple[Path, StudyConfig]) -> None:
    """An agent on the base domain finds its dialog policy (shipped or cached) instead of solving it."""
    from dialog.agent import Agent

    root, _ = study
    agent = Agent(base_workspace(root), params={"transcript": False})
    assert agent.policy_origin in ("shipped", "cache")


def test_study_yaml_round_trips(study: tuple[Path, StudyConfig]) -> None:
    """load_study reads back the config init wrote, seed included."""
    root, config = study
    assert (study_dir(root) / "study.yaml").is_file()
    loaded = load_study(root)
    assert loaded == config and loaded is not None and loaded.seed == 5


def test_no_study_is_none(tmp_path: Path) -> None:
    """A workspace without study.yaml has no study."""
    assert load_study(tmp_path) is None


def test_init_refuses_an_existing_study_without_force(tmp_path: Path) -> None:
    """A second init says the study exists and how to replace it; --force replaces it."""
    init_study(tmp_path, "paper-mturk", warm_up=False)
    with pytest.raises(StudyError, match="a study exists already; pass --force"):
        init_study(tmp_path, "paper-robot", warm_up=False)
    assert load_study(tmp_path).preset == "paper-mturk"  # type: ignore[union-attr]
    assert init_study(tmp_path, "paper-robot", warm_up=False, force=True).preset == "paper-robot"
    assert load_study(tmp_path).preset == "paper-robot"  # type: ignore[union-attr]


@pytest.mark.parametrize(("preset", "kb", "message"), [
    ("paper-lab", "per-session", "unknown study preset 'paper-lab' (known: paper-mturk, paper-robot)"),
    ("paper-robot", "global", "unknown kb mode 'global'"),
])
def test_init_refuses_bad_arguments(tmp_path: Path, preset: str, kb: str, message: str) -> None:
    """Unknown presets and kb modes are refused, naming the known ones."""
    with pytest.raises(StudyError, match=message.replace("(", r"\(").replace(")", r"\)")):
        init_study(tmp_path, preset, kb=kb, warm_up=False)


def test_shared_study_uses_the_workspace_itself(tmp_path: Path) -> None:
    """kb: shared: no base copy; sessions work on W; a W that already knows Nate cannot hold the study."""
    from dialog.growth import add_entity

    config = init_study(tmp_path / "w", "paper-robot", kb="shared", warm_up=False)
    assert config.kb == "shared" and not base_workspace(tmp_path / "w").exists()
    assert session_workspace(tmp_path / "w", config, "abc") == tmp_path / "w"
    add_entity(tmp_path / "v", "recipient", "Nate")
    with pytest.raises(StudyError, match="needs 'Nate' to be unknown"):
        init_study(tmp_path / "v", "paper-robot", kb="shared", warm_up=False)


# --------------------------------------------------------------------------- study.yaml errors

BAD_FILES = [
    # (replace this, by this, message fragment, line)
    ("design: within", "design: [within", "not valid YAML", 6),
    ("seed: 5", "seed: 5\ncolour: red", "unknown field 'colour'", 12),
    ("design: within", "design: sideways", "design: expected one of within, between, found 'sideways'", 5),
    ("- static", "- statik", "unknown agent 'statik'", 8),
    ("trials_per_participant: 2", "trials_per_participant: 1", "has 2 trial(s) per participant, found 1", 9),
    ("kb: per-session", "kb: global", "kb: expected one of per-session, shared", 10),
    ("seed: 5", "seed: 5\nseed: 6", "the field 'seed' appears twice", 12),
    ("version: 1", "version: 2", "expected version 1, found 2", 3),
    ("    known: false", "    known: maybe", "expected a card {id: text, name: text, known: true|false}", 37),
]


@pytest.mark.parametrize(("old", "new", "message", "line"), BAD_FILES, ids=[r[2] for r in BAD_FILES])
def test_broken_study_yaml_is_positioned(study: tuple[Path, StudyConfig], old: str, new: str, message: str, line: int) -> None:
    """Each broken study.yaml gives path:line:col, the message and the line with a caret."""
    root, _ = study
    text = (study_dir(root) / "study.yaml").read_text(encoding="utf-8")
    assert old in text
    with pytest.raises(StudyFileError) as info:
        parse_study(text.replace(old, new, 1), "W/study/study.yaml")
    shown = str(info.value)
    assert shown.startswith(f"W/study/study.yaml:{line}:") and message in shown
    assert "^" in shown.splitlines()[-1]


def test_load_study_positions_errors_in_the_file(tmp_path: Path) -> None:
    """load_study names the file it read."""
    path = study_dir(tmp_path) / "study.yaml"
    path.parent.mkdir(parents=True)
    path.write_text("- just\n- a list\n", encoding="utf-8")
    with pytest.raises(StudyFileError, match=f"{path}:1:1: expected a mapping of study fields"):
        load_study(tmp_path)


# --------------------------------------------------------------------------- per-session workspaces


def test_session_workspace_is_a_fresh_copy_of_the_base(study: tuple[Path, StudyConfig]) -> None:
    """A session's workspace has the base's KB and lexicon; what it learns stays there (the base and the
    next session do not know it); a second call returns the same directory; making one is fast."""
    from dialog.growth import add_entity
    from kb import KnowledgeBase

    root, config = study
    started = time.perf_counter()
    first = session_workspace(root, config, "s-one_1")
    elapsed = time.perf_counter() - started
    assert first == study_dir(root) / "runs" / "s-one_1" and (first / "kb").is_dir() and (first / "lexicon").is_dir()
    assert elapsed < 1.0
    add_entity(first, "recipient", "Nate")
    assert "nate" in KnowledgeBase(first).recipients()
    assert "nate" not in KnowledgeBase(base_workspace(root)).recipients()
    assert "nate" not in KnowledgeBase(session_workspace(root, config, "s-two")).recipients()
    assert session_workspace(root, config, "s-one_1") == first
    assert "nate" in KnowledgeBase(first).recipients()
    assert not [p for p in (study_dir(root) / "runs").iterdir() if p.name.startswith(".")]  # no staging left


def test_session_policies_are_hard_links(study: tuple[Path, StudyConfig]) -> None:
    """A policy file of the base is linked, not copied, into a new session's workspace."""
    root, config = study
    policy = base_workspace(root) / "policies" / "f00.npz"
    policy.parent.mkdir(exist_ok=True)
    policy.write_bytes(b"policy")
    try:
        copy = session_workspace(root, config, "linked") / "policies" / "f00.npz"
        assert copy.read_bytes() == b"policy" and os.stat(copy).st_ino == os.stat(policy).st_ino
    finally:
        policy.unlink()


@pytest.mark.parametrize("bad", ["", "..", "a/b", "a\\b", ".hidden", "x" * 129, "naïve", "a b"])
def test_session_ids_must_be_safe_path_components(study: tuple[Path, StudyConfig], bad: str) -> None:
    """Only token_urlsafe characters, 1-128 of them: nothing that climbs out of runs/."""
    root, config = study
    with pytest.raises(StudyError, match="a session id is 1-128 letters"):
        session_workspace(root, config, bad)


def test_token_urlsafe_ids_are_accepted(study: tuple[Path, StudyConfig]) -> None:
    """What the server makes (secrets.token_urlsafe(16)) is a valid id."""
    import secrets

    root, config = study
    sid = secrets.token_urlsafe(16)
    assert session_workspace(root, config, sid).name == sid


def test_no_study_means_the_workspace_itself(tmp_path: Path) -> None:
    """Without a study config a session works on W (plain serve mode)."""
    assert session_workspace(tmp_path, None, "whatever") == tmp_path


def test_warm_up_puts_a_grown_domains_policy_in_the_base_cache(tmp_path: Path) -> None:
    """With one unknown card (latte) the warm-up solves the 6 x 5 domain once; a session that then learns
    latte finds that policy in its cache instead of solving (one short solve, so a few seconds)."""
    from dialog._agent_backends import tokenize
    from dialog.agent import Agent
    from dialog.web.study import _warm_up

    config = init_study(tmp_path, "paper-robot", warm_up=False)
    base = base_workspace(tmp_path)
    # one search trial per re-solve and no knowledge-track solve keep the test to seconds
    (base / "agent.yaml").write_text("agent:\n  augment_solve_iterations: 1\n  knowledge_solve_seconds: 0\n", encoding="utf-8")
    latte = next(c for c in config.items if c.name == "latte")
    assert _warm_up(base, (latte,), (), tmp_path / "scratch", None, lambda text: None) == 1
    assert len(list((base / "policies").glob("*.npz"))) >= 1
    agent = Agent(session_workspace(tmp_path, config, "warm"), params={"transcript": False})
    agent.learn("item", "latte", tokenize("latte"))
    assert agent.policy_origin == "cache"


@pytest.mark.parametrize("module", ["dialog.web.study", "dialog.web.report"])
def test_docstring_examples_run(module: str) -> None:
    """The examples in the study modules' docstrings run as written."""
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0
