"""The robot's sentences (dialog/nlg.py, grammars/default/nlg.yaml)."""

from __future__ import annotations

import pytest

from dialog.manager import Ask, Augment, Report, Reword, Stop
from dialog.nlg import NLGError, Templates
from kb.request import Request


@pytest.fixture
def t() -> Templates:
    return Templates.load()


@pytest.mark.parametrize(
    ("decision", "task", "expected"),
    [
        (Reword(first=True), None, "How can I help you?"),
        (Reword(first=False), None, "Please reword your service request."),
        (Ask(0, "ask", "item"), "delivery", "What item should I bring?"),
        (Ask(0, "ask", "recipient"), "delivery", "Who should I bring the item to?"),
        (Ask(0, "confirm", "recipient", "ellen"), "delivery", "Is this delivery for ellen?"),
        (Ask(0, "confirm", "item", "hamburger"), "delivery", "Do you want me to deliver hamburger?"),
        (Augment("recipient"), None, "It seems I do not know the person you are talking about. Please write their name so I can learn it."),
        (Augment("item"), None, "It seems I do not know the item you are talking about. Please write its name so I can learn it."),
        (Report(0, Request("delivery", "coffee", "nate")), None, "I will bring the coffee to nate."),
        (Report(0, Request("guidance", None, "bob")), None, "I will take you to bob."),
    ],
)
def test_paper_sentences(t: Templates, decision, task, expected) -> None:
    """The paper's questions and reports, word for word."""
    assert t.render(decision, task=task) == expected


def test_surface_names_replace_identifiers(t: Templates) -> None:
    """With KB surface names the robot says "Nate", not the identifier."""
    named = t.with_names({"nate": "Nate", "conference_room": "conference room"})
    assert named.report(Request("delivery", "coffee", "nate")) == "I will bring the coffee to Nate."
    assert named.render(Ask(0, "confirm", "recipient", "nate"), task="delivery") == "Is this delivery for Nate?"


def test_guidance_confirmation(t: Templates) -> None:
    """A recipient confirmation while guidance is most likely uses the guidance phrasing."""
    assert t.render(Ask(0, "confirm", "recipient", "bob"), task="guidance") == "Should I take you to bob?"


def test_give_up_names_turns(t: Templates) -> None:
    """The turn-cap ending says how many turns were spent."""
    assert "30" in t.render(Stop(30))


def test_workspace_override(tmp_path) -> None:
    """WORKSPACE/nlg.yaml overrides single templates and keeps the rest."""
    (tmp_path / "nlg.yaml").write_text('opening: "Hello, what do you need?"\nask:\n  item: "Which item?"\n')
    t = Templates.load(tmp_path)
    assert t.render(Reword(first=True)) == "Hello, what do you need?"
    assert t.render(Ask(0, "ask", "item")) == "Which item?"
    assert t.render(Reword(first=False)) == "Please reword your service request."


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('opening: "Hi {user}"\n', "unknown placeholder"),
        ('greeting: "Hi"\n', "unknown template"),
        ("opening: [unclosed\n", "not valid YAML"),
    ],
)
def test_bad_workspace_templates(tmp_path, text: str, fragment: str) -> None:
    """A broken nlg.yaml is refused with a message naming the problem."""
    (tmp_path / "nlg.yaml").write_text(text)
    with pytest.raises(NLGError, match=fragment):
        Templates.load(tmp_path)


NAMES = {"dave": "Dave", "kitchen": "kitchen", "conference_room": "conference room", "lab": "lab", "sandwich": "sandwich"}


@pytest.mark.parametrize(
    ("decision", "task", "expected"),
    [
        (Ask(0, "ask", "recipient"), "navigation", "Where should I go?"),
        (Ask(0, "ask", "recipient"), "guidance", "Where should I take you?"),
        (Ask(0, "confirm", "recipient", "kitchen"), "delivery", "Should I bring it to the kitchen?"),
        (Ask(0, "confirm", "recipient", "dave"), "delivery", "Is this delivery for Dave?"),
        (Ask(0, "confirm", "recipient", "conference_room"), "guidance", "Should I take you to the conference room?"),
        (Ask(0, "confirm", "recipient", "lab"), "navigation", "Should I go to the lab?"),
        (Ask(0, "confirm", "recipient", "dave"), "navigation", "Should I go to Dave?"),
        (Ask(0, "confirm", "recipient", "lab"), None, "Do you mean the lab?"),
        (Ask(0, "confirm", "recipient", "dave"), None, "Is this request for Dave?"),
        (Ask(0, "confirm", "task", "navigation"), "delivery", "Should I go somewhere?"),
        (Ask(0, "confirm", "task", "delivery"), "navigation", "Do you want a delivery?"),
        (Report(0, Request("navigation", None, "dave")), None, "I will go to Dave."),
        (Report(0, Request("navigation", None, "lab")), None, "I will go to the lab."),
        (Report(0, Request("delivery", "sandwich", "kitchen")), None, "I will bring the sandwich to the kitchen."),
        (Report(0, Request("guidance", None, "conference_room")), None, "I will take you to the conference room."),
    ],
)
def test_lines_per_task_and_destination_kind(t: Templates, decision, task, expected) -> None:
    """Each task has its own lines, and a room destination its own (named "the kitchen" by its KB name)."""
    assert t.with_names(NAMES).render(decision, task=task) == expected


def test_kinds_come_from_the_workspace_kb(tmp_path) -> None:
    """Without explicit kinds the templates read them from the workspace's KB: a room added there is "the" room."""
    from kb import KnowledgeBase

    KnowledgeBase(tmp_path).add_entity("room", "The Hall")
    KnowledgeBase(tmp_path).add_entity("room", "library")
    t = Templates.load(tmp_path, {"the_hall": "The Hall", "library": "library"})
    assert t.report(Request("navigation", None, "library")) == "I will go to the library."
    # a KB name that already starts with "the" is not given a second one
    assert t.report(Request("navigation", None, "the_hall")) == "I will go to The Hall."
    assert Templates.load(tmp_path, kinds={}).report(Request("navigation", None, "library")) == "I will go to library."


def test_a_workspace_task_gets_its_lines_from_nlg_yaml(tmp_path) -> None:
    """A task of the workspace's own speaks its own lines from WORKSPACE/nlg.yaml, per destination kind."""
    (tmp_path / "nlg.yaml").write_text(
        "ask:\n  recipient_cleaning: Which room should I clean?\n"
        "confirm:\n  task_cleaning: Should I clean a room?\n  recipient_cleaning_room: Should I clean {destination}?\n"
        "report:\n  cleaning_room: I will clean {destination}.\n",
        encoding="utf-8",
    )
    t = Templates.load(tmp_path, {"kitchen": "kitchen"}, kinds={"kitchen": "room", "cleaning": "task"})
    assert t.render(Ask(0, "ask", "recipient"), task="cleaning") == "Which room should I clean?"
    assert t.render(Ask(0, "confirm", "task", "cleaning")) == "Should I clean a room?"
    assert t.render(Ask(0, "confirm", "recipient", "kitchen"), task="cleaning") == "Should I clean the kitchen?"
    assert t.report(Request("cleaning", None, "kitchen")) == "I will clean the kitchen."
    # without lines of its own a task falls back to the general ones
    assert t.report(Request("dusting", None, "kitchen")) == "I will do the dusting task in the kitchen."
    assert t.report(Request("dusting", None, "nate")) == "I will do the dusting task for nate."


def test_task_question_lists_the_kb_tasks(tmp_path) -> None:
    """The task question names the KB's tasks, a workspace's own task too."""
    assert Templates.load().render(Ask(0, "ask", "task")) == "What can I do for you: a delivery, a guidance or a navigation?"
    from kb import KnowledgeBase

    KnowledgeBase(tmp_path).add_entity("task", "errand")
    # in identifier order, each with its article
    assert Templates.load(tmp_path).render(Ask(0, "ask", "task")).endswith(": a delivery, an errand, a guidance or a navigation?")
