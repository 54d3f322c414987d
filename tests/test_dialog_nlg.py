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
        (Report(0, Request("delivery", "coffee", "nate")), None, "I will bring coffee to nate."),
        (Report(0, Request("guidance", None, "bob")), None, "I will take you to bob."),
    ],
)
def test_paper_sentences(t: Templates, decision, task, expected) -> None:
    """The paper's questions and reports, word for word."""
    assert t.render(decision, task=task) == expected


def test_surface_names_replace_identifiers(t: Templates) -> None:
    """With KB surface names the robot says "Nate", not the identifier."""
    named = t.with_names({"nate": "Nate", "conference_room": "conference room"})
    assert named.report(Request("delivery", "coffee", "nate")) == "I will bring coffee to Nate."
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
