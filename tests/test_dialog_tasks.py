"""Tasks are data: both POMDP tracks follow whatever request/3 derives (navigation, rooms as destinations,
a workspace's own task), and roles become words of the lexicon through the dialog layer."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from dialog import growth
from dialog.model import UNKNOWN, DialogAction, DialogObservation, build_dialog_model, build_knowledge_model, load_params
from dialog.nlg import Templates
from kb import KnowledgeBase, Request, Role, UnknownEntityError, UnsafeNameError

ITEMS = ("apple", "coffee", "coke", "hamburger", "sandwich")
PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
ROOMS = ("conference_room", "kitchen", "lab", "office")
DESTINATIONS = PEOPLE + ROOMS
# The default domain: deliveries carry an item, all three tasks go to every person and room.
N_REQUESTS = len(ITEMS) * len(DESTINATIONS) + len(DESTINATIONS) + len(DESTINATIONS)  # 45 + 9 + 9 = 63


@pytest.fixture(scope="module")
def default_requests() -> tuple[Request, ...]:
    return KnowledgeBase.in_memory().requests()


def test_default_dialog_model_sizes(default_requests) -> None:
    """The dialog track of the default domain, counted by hand: 63 requests and the terminal; one ask per slot,
    one confirm per value (3 tasks + 5 items + 9 destinations), one report per request; the 17 values and
    yes/no/none as observations."""
    m = build_dialog_model(default_requests)
    assert len(default_requests) == N_REQUESTS
    assert m.pomdp.n_states == N_REQUESTS + 1
    assert m.pomdp.n_actions == 3 + (3 + 5 + 9) + N_REQUESTS
    assert m.pomdp.n_observations == (3 + 5 + 9) + 3
    assert m.slot_values["task"] == ("delivery", "guidance", "navigation")
    assert set(m.slot_values["recipient"]) == set(DESTINATIONS)


def test_default_knowledge_model_sizes(default_requests) -> None:
    """The knowledge track adds an unknown destination per (task, item) pair: 5 delivery items, guidance and
    navigation with no item (7); and an unknown item per (task, destination) of the one task with items (9)."""
    k = build_knowledge_model(default_requests)
    assert k.pomdp.n_states == N_REQUESTS + 7 + 9 + 1
    assert len(k.unknown_recipient_states) == 7 and len(k.unknown_item_states) == 9
    # UNKNOWN is one more value of the item and the recipient slot
    assert k.pomdp.n_actions == 3 + (3 + 6 + 10) + (N_REQUESTS + 16)
    assert k.pomdp.n_observations == (3 + 6 + 10) + 3


def test_rooms_fill_the_recipient_slot(default_requests) -> None:
    """A delivery to a room and a navigation are states; a room has its confirmation and its observation."""
    m = build_dialog_model(default_requests)
    for request in (Request("delivery", "sandwich", "kitchen"), Request("navigation", None, "dave"), Request("navigation", None, "lab")):
        assert m.request_of(m.state_index(request)) == request
    m.confirm("recipient", "kitchen")
    m.value_observation("recipient", "conference_room")
    assert m.marginal(m.uniform_belief(), "task") == pytest.approx({"delivery": 45 / 63, "guidance": 9 / 63, "navigation": 9 / 63})


def test_destination_question_accuracy_counts_rooms(default_requests) -> None:
    """The wh-accuracy of the destination question falls with its 9 values: 0.8 - 0.02 * (9 - 4) = 0.70;
    asking the item of a navigation mostly hears "none" (none_when_absent 0.8)."""
    m = build_dialog_model(default_requests)
    p = m.pomdp.observation_probs
    ask_recipient, ask_item = m.ask("recipient"), m.ask("item")
    lab = m.state_index(Request("navigation", None, "lab"))
    assert p[ask_recipient, lab, m.value_observation("recipient", "lab")] == pytest.approx(0.70)
    assert p[ask_recipient, lab, m.value_observation("recipient", "dave")] == pytest.approx(0.30 / 8)
    assert p[ask_item, lab, m.none] == pytest.approx(load_params().none_when_absent)


def test_unknown_states_of_the_knowledge_track(default_requests) -> None:
    """An unknown recipient of a delivery, an unknown person to go to, an unknown item for a room all are
    states; an item-less task never has an unknown item."""
    k = build_knowledge_model(default_requests)
    for request in (
        Request("delivery", "coffee", UNKNOWN),
        Request("navigation", None, UNKNOWN),
        Request("guidance", None, UNKNOWN),
        Request("delivery", UNKNOWN, "kitchen"),
        Request("delivery", UNKNOWN, "bob"),
    ):
        k.state_index(request)
    assert not any(r.task != "delivery" and r.item == UNKNOWN for r in k.requests)
    b = np.zeros(k.pomdp.n_states)
    b[k.state_index(Request("navigation", None, UNKNOWN))] = 1.0
    assert k.unknown_recipient_marginal(b) == 1.0 and k.unknown_item_marginal(b) == 0.0
    # the known states map onto the dialog track's states
    d = build_dialog_model(default_requests)
    s = k.state_index(Request("delivery", "sandwich", "kitchen"))
    assert d.request_of(int(k.dialog_state_of[s])) == Request("delivery", "sandwich", "kitchen")


def test_a_task_the_model_never_heard_of(default_requests) -> None:
    """The model builder knows no task names: a fourth task with an item and rooms only is one more task value."""
    extra = [Request("watering", "apple", room) for room in ROOMS]
    m = build_dialog_model((*default_requests, *extra))
    assert m.slot_values["task"] == ("delivery", "guidance", "navigation", "watering")
    assert m.pomdp.n_states == N_REQUESTS + 4 + 1
    k = build_knowledge_model((*default_requests, *extra))
    k.state_index(Request("watering", UNKNOWN, "lab"))
    k.state_index(Request("watering", "apple", UNKNOWN))
    assert DialogAction("confirm", "task", "watering") in k.action_info
    assert DialogObservation("value", "task", "watering") in k.observation_info


# --------------------------------------------------------------------------- a workspace's own task

DOCS = Path(__file__).resolve().parent.parent / "docs" / "tasks.md"


def _doc_files() -> dict[str, str]:
    """The files of docs/tasks.md's worked example: each code block after a `WORKSPACE/...`: line."""
    import re

    blocks = re.findall(r"`WORKSPACE/([^`]+)`:\n\n```\n(.*?)```", DOCS.read_text(encoding="utf-8"), re.S)
    return dict(blocks)


def _cleaning_workspace(ws: Path) -> Path:
    """docs/tasks.md, step by step: the ASP facts, the lexicon entry, the NLG lines, copied from the page."""
    files = _doc_files()
    assert sorted(files) == ["kb/cleaning.lp", "lexicon/cleaning.ccg", "nlg.yaml"]
    KnowledgeBase(ws)  # the shipped domain, copied on first use
    from lexicon.grammar import workspace_lexicon_dir

    workspace_lexicon_dir(ws)  # the shipped lexicon, copied on first use
    for relative, text in files.items():
        (ws / relative).write_text(text, encoding="utf-8")
    return ws


def test_a_workspace_task_reaches_both_tracks_with_no_code_change(tmp_path: Path) -> None:
    """The cleaning task of docs/tasks.md: its facts give one request per room, both POMDPs have its states,
    the workspace grammar parses "clean the kitchen" to its constant, and the robot has lines for it."""
    ws = _cleaning_workspace(tmp_path / "ws")
    kb = KnowledgeBase(ws)
    assert kb.task_spec("cleaning").destination_kinds == ("room",) and not kb.carries_item("cleaning")
    cleaning = [r for r in kb.requests() if r.task == "cleaning"]
    assert cleaning == [Request("cleaning", None, room) for room in ROOMS]
    m = build_dialog_model(kb.requests())
    assert m.slot_values["task"] == ("cleaning", "delivery", "guidance", "navigation")
    # the numbers on the page: 4 more states and reports, one more task confirmation and observation
    assert (m.pomdp.n_states, m.pomdp.n_actions, m.pomdp.n_observations) == (64 + 4, 83 + 4 + 1, 20 + 1)
    k = build_knowledge_model(kb.requests())
    k.state_index(Request("cleaning", None, UNKNOWN))
    # and cleaning an unknown room in the knowledge track
    assert (k.pomdp.n_states, k.pomdp.n_actions, k.pomdp.n_observations) == (80 + 4 + 1, 101 + 5 + 1, 22 + 1)

    from lexicon.grammar import workspace_lexicon

    result = workspace_lexicon(ws).parse("please clean the kitchen")
    assert str(result.best.semantics) == "(cleaning:<ro,ta> kitchen:ro)"

    t = Templates.load(ws, {e.identifier: e.surface for e in kb.entities()})
    assert t.report(Request("cleaning", None, "kitchen")) == "I will clean the kitchen."
    assert t.question(_ask("recipient"), task="cleaning") == "Which room should I clean?"


def _ask(slot: str, value: str | None = None):
    from dialog.manager import Ask

    return Ask(0, "ask" if value is None else "confirm", slot, value)


def test_a_workspace_task_in_a_whole_dialog(tmp_path: Path) -> None:
    """With the cleaning task in its workspace the agent takes "clean the kitchen" to the report of it."""
    from dialog.agent import Agent

    ws = _cleaning_workspace(tmp_path / "ws")
    agent = Agent(ws, params={"policy": "report"})
    agent.start()
    response = agent.respond("clean a room")
    assert "clean" in response.text.lower()  # one of the task's own lines
    response = agent.respond("the lab")
    said = [response.text]
    for _ in range(12):
        if response.done:
            break
        response = agent.respond("yes")
        said.append(response.text)
    assert response.done and response.request == Request("cleaning", None, "lab")
    # the report, then "Is that right?" answered yes
    assert said[-2].endswith("I will clean the lab. Is that right?")


# --------------------------------------------------------------------------- roles


def test_add_role_writes_kb_and_lexicon(tmp_path: Path) -> None:
    """add_role records role(dave, night_porter) and the lexeme "night porter :: dave:pe"; the grammar then
    names dave by the phrase."""
    from lexicon.grammar import workspace_lexicon

    ws = tmp_path / "ws"
    role = growth.add_role(ws, "dave", "Night Porter")
    assert role == Role("dave", "night_porter", "Night Porter")
    assert KnowledgeBase(ws).roles("dave") == (role,)
    grammar = workspace_lexicon(ws)
    assert any(lx.words == ("night", "porter") and [c.name for c in lx.constants] == ["dave"] for lx in grammar.lexemes)
    assert "dave:pe" in {str(r.semantics) for r in grammar.parse("night porter").readings}


HOSTILE_ROLES = [
    # (phrase, fragment of the refusal): nothing reaches the KB or the lexicon
    ('boss). recipient(evil', "letters, spaces"),
    ('boss :: evil:pe', "letters, spaces"),
    ('x :- y', "letters, spaces"),
    ('"quoted"', "letters, spaces"),
    ("% comment", "letters, spaces"),
    ("boss\nrecipient(evil).", "a line break"),
    ("#include x", "letters, spaces"),
    ("agent 007", "letters, spaces"),
    ("boss_man", "letters, spaces"),
    ("-boss", "letters, spaces"),
    ("", "empty"),
    ("one two three four five six", "at most 5"),
    ("the", "'the'"),
    ("the boss", "function word 'the'"),
    ("boss to", "function word 'to'"),
    ("please", "'please'"),
    ("kitchen", "already names kitchen"),
    ("alice", "already names alice"),
    ("lab supervisor", "already names bob"),
]


@pytest.mark.parametrize(("phrase", "fragment"), HOSTILE_ROLES)
def test_hostile_role_phrases_change_nothing(tmp_path: Path, phrase: str, fragment: str) -> None:
    """A role phrase that is ASP or lexicon syntax, a function word or another entity's name is refused with a
    message, and neither the KB files nor the lexicon files change."""
    from lexicon.grammar import workspace_lexicon_dir

    ws = tmp_path / "ws"
    KnowledgeBase(ws)
    lexicon = workspace_lexicon_dir(ws)

    def snapshot() -> dict[str, str]:
        files = sorted((ws / "kb").glob("*.lp")) + sorted(lexicon.glob("*.ccg"))
        return {str(p): p.read_text(encoding="utf-8") for p in files}

    before = snapshot()
    with pytest.raises(UnsafeNameError, match=fragment):
        growth.add_role(ws, "dave", phrase)
    assert snapshot() == before
    assert KnowledgeBase(ws).roles("dave") == ()


def test_a_role_only_for_a_person(tmp_path: Path) -> None:
    """An item or an unknown identifier cannot have a role."""
    with pytest.raises(UnknownEntityError, match="is an item, not a person"):
        growth.add_role(tmp_path / "ws", "coffee", "night porter")
    with pytest.raises(UnknownEntityError, match="no person `zed`"):
        growth.add_role(tmp_path / "ws", "zed", "night porter")


def test_roles_the_kb_has_without_words_get_them(tmp_path: Path) -> None:
    """A role added to the KB alone gets its word from give_words_to_roles; a refused phrase stays wordless,
    and a second call writes nothing."""
    ws = tmp_path / "ws"
    kb = KnowledgeBase(ws)
    porter = kb.add_role("dave", "night porter")
    kb.add_role("ellen", "boss to")  # a role phrase to the KB, one ending in a function word to the lexicon
    assert growth.give_words_to_roles(ws, kb) == (porter,)
    assert growth.give_words_to_roles(ws, kb) == ()


def _kb_command(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="ccgdialog")
    from dialog.cli import kb as kb_command

    kb_command.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return int(args.func(args))


def test_kb_add_role_command_writes_both(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`ccgdialog kb add role bob "lab manager"` (as the dialog layer registers it) writes the role and its word;
    a refused phrase is one error line, exit 1, and the role is not kept."""
    ws = str(tmp_path / "ws")
    assert _kb_command(["kb", "--workspace", ws, "add", "role", "bob", "lab manager", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["identifier"] == "lab_manager" and out["person"] == "bob" and "reads 'lab manager' as bob" in out["note"]
    lexicon = (tmp_path / "ws" / "lexicon").glob("*.ccg")
    assert any("lab manager :: bob:pe" in p.read_text(encoding="utf-8") for p in lexicon)
    assert _kb_command(["kb", "--workspace", ws, "add", "role", "bob", "the boss"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "was not kept" in err[0] and "function word 'the'" in err[0]
    assert [r.identifier for r in KnowledgeBase(ws).roles("bob")] == ["lab_manager", "lab_supervisor"]


def test_an_item_said_with_an_item_less_task_keeps_the_deliveries(tmp_path: Path) -> None:
    """"take a coffee to my friend hiroshi" reads best as a navigation that mentions coffee. Observing the
    item as "none" would give every delivery likelihood 0 for good (a wh-answer "none" happens only where
    the slot is absent), so no later answer could bring the coffee back; the coffee is observed instead,
    and the deliveries of coffee are the most likely requests."""
    from dialog.agent import Agent

    agent = Agent(tmp_path / "ws", params={"transcript": False, "policy": "report"})
    agent.start()
    response = agent.respond("can you take a coffee to my friend hiroshi")
    assert ("ask-item", "item-coffee") in response.observations
    assert ("ask-item", "none") not in response.observations
    top = agent.manager.top_beliefs(1)[0][0]
    assert (top.task, top.item) == ("delivery", "coffee")
