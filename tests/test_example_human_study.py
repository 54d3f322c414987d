"""The paper's human-study domain, shipped as an example workspace (docs/examples/human-study).

The robot knows 5 items and 5 people (|KB| 26: 25 deliveries and the terminal state, as in the
paper's middle setting); study.yaml lists the 7 x 7 cards participants choose from, 2 items and 2
people unknown to the robot.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from dialog.experiments.demo import ScriptedUser
from dialog.agent import Agent
from kb import KnowledgeBase
from kb.request import Request
from lexicon.grammar import workspace_lexicon
from lexicon.reading import read_meaning

EXAMPLE = Path(__file__).resolve().parent.parent / "docs" / "examples" / "human-study"


def _workspace(tmp_path: Path) -> Path:
    ws = tmp_path / "study"
    shutil.copytree(EXAMPLE, ws)
    return ws


def test_the_example_is_the_papers_setting(tmp_path: Path) -> None:
    """The KB holds the known 5 x 5 and one task, so 25 requests; the cards are 7 x 7 with 2 + 2
    unknown, and the shares of the paper's human-study goal mix follow: 4/49 both unknown,
    10/49 only the item, 10/49 only the person."""
    study = yaml.safe_load((EXAMPLE / "study.yaml").read_text())
    kb = KnowledgeBase(_workspace(tmp_path))
    items, people = set(kb.items()), set(kb.recipients())
    assert len(kb.requests()) == 5 * 5 and {r.task for r in kb.requests()} == {"delivery"}
    unknown_items = set(study["unknown_to_the_robot"]["items"])
    unknown_people = {p.lower() for p in study["unknown_to_the_robot"]["people"]}
    assert set(study["items"]) == items | unknown_items and not items & unknown_items
    assert {p.lower() for p in study["people"]} == people | unknown_people and not people & unknown_people
    cards = [(i, p) for i in study["items"] for p in study["people"]]
    both = sum(i in unknown_items and p.lower() in unknown_people for i, p in cards)
    assert (len(cards), both) == (49, 4)


@pytest.mark.parametrize("seed", range(3))
def test_both_unknown_names_are_learned_in_one_dialog(tmp_path: Path, seed: int) -> None:
    """A participant who wants pop for Dennis (both unknown) gets that request, the robot learns both
    names, and a later session parses the request whole."""
    ws = _workspace(tmp_path)
    agent = Agent(ws, seed=seed, params={"policy": "report"})
    user = ScriptedUser("delivery", "pop", "Dennis")
    agent.start()
    response = None
    for _ in range(40):
        if agent.done:
            break
        response = agent.respond(user.answer(agent.pending))
    assert response is not None and response.done and response.request == Request("delivery", "pop", "dennis")
    result = workspace_lexicon(ws).parse("bring pop to dennis")
    assert read_meaning(result.best.semantics).triple() == ("delivery", "pop", "dennis")  # type: ignore[union-attr]
