"""People talking to the robot in their own words, a second round: an unknown name that is also an
English word ("to wade"), an introduction to "Who are you?" ("i'm nate"), two people in one request,
a name corrected after the report ("no wait, his name is Nathan"), an empty line, a name typed in
capitals.

The dialogs run on the report policy (no solving) so each takes about a second.
"""

from __future__ import annotations

import pytest

from dialog.agent import Agent
from dialog.names import display_name
from kb import KnowledgeBase

PARAMS = {"policy": "report", "background_solve": False, "transcript": False}


def _agent(workspace, **params: object) -> Agent:
    agent = Agent(workspace, seed=0, params={**PARAMS, **params})
    agent.start()
    return agent


def _people(workspace) -> set[str]:
    return {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}


# --------------------------------------------------------------------------- 1. "to wade"


def test_an_english_word_where_the_person_goes_is_asked_for_as_a_name(tmp_path):
    """ "wade" is an English verb; after "to" it stands where the request names its person, and the
    grammar knows no person by it: the robot asks for the name, saying the word back."""
    agent = _agent(tmp_path / "ws")
    response = agent.respond("bring a coffee to wade")
    assert response.action == "augment-recipient"
    assert "Wade" in response.text


@pytest.mark.parametrize(
    ("line", "recipient"),
    [("bring a coffee to the kitchen", "kitchen"), ("bring a coffee to bob", "bob")],
)
def test_known_destinations_keep_their_meaning(tmp_path, line, recipient):
    """A room after "to the" and a known person are reported at once, with no name prompt."""
    agent = _agent(tmp_path / "ws")
    response = agent.respond(line)
    assert response.action.startswith("report")
    assert agent.pending.request.recipient == recipient


@pytest.mark.parametrize("line", ["bring a coffee to him", "bring me a coffee"])
def test_pronouns_are_no_new_names(tmp_path, line):
    """ "him" and "me" are words of the grammar: no name prompt, nothing learned."""
    agent = _agent(tmp_path / "ws")
    response = agent.respond(line)
    assert not response.action.startswith("augment")
    assert agent.learned == []


# --------------------------------------------------------------------------- 2. "i'm nate" to "Who are you?"


@pytest.mark.parametrize("intro", ["i'm nate", "it's nate", "this is nate", "my name is nate", "nate"])
def test_an_introduction_gives_the_name_asked_for(tmp_path, intro):
    """ "get me a coffee" -> "Who are you?" -> "i'm nate": Nate is learned from the introduction (no
    second prompt for "their name"), is the speaker, and the coffee is reported for him."""
    ws = tmp_path / "ws"
    agent = _agent(ws)
    assert agent.respond("get me a coffee").action == "ask-speaker"
    response = agent.respond(intro)
    assert not response.action.startswith("augment"), response.text
    assert [(lr.identifier, lr.surface) for lr in agent.learned] == [("nate", "Nate")]
    assert agent.speaker == "nate"
    assert response.text.startswith("Nice to meet you, Nate.")
    assert agent.pending.request.recipient == "nate"
    assert agent.respond("yes").confirmed
    assert "nate" in _people(ws)


def test_an_introduction_of_a_known_person_learns_nothing(tmp_path):
    """ "i'm bob": Bob is known; he is the speaker and nothing is learned."""
    agent = _agent(tmp_path / "ws")
    agent.respond("get me a coffee")
    agent.respond("i'm bob")
    assert agent.speaker == "bob" and agent.learned == []


# --------------------------------------------------------------------------- 5. an empty line


@pytest.mark.parametrize("line", ["", "   ", "\t", None])
def test_an_empty_first_line_is_asked_again_without_a_change(tmp_path, line):
    """An empty line is no observation: both beliefs stay exactly as they were, the opening question
    is asked again, politely, and no manager turn passes."""
    agent = _agent(tmp_path / "ws")
    belief, plus, turn = agent.manager.belief.copy(), agent.manager.belief_plus.copy(), agent.manager.turn
    response = agent.respond(line)
    assert response.text == "Sorry, I did not get that. How can I help you?"
    assert response.observations == ()
    assert (agent.manager.belief == belief).all() and (agent.manager.belief_plus == plus).all()
    assert agent.manager.turn == turn
    # and the dialog goes on as if the line had not been typed
    assert agent.respond("bring a coffee to bob").action.startswith("report")


def test_an_empty_line_at_the_report_check_asks_the_check_again(tmp_path):
    """An empty line to "Is that right?" is neither a yes nor a no: the report is asked again."""
    agent = _agent(tmp_path / "ws")
    agent.respond("bring a coffee to bob")
    response = agent.respond("  ")
    assert response.text == "Sorry, I did not get that. I will bring the coffee to Bob. Is that right?"
    assert agent.respond("yes").confirmed


# --------------------------------------------------------------------------- 6. "NATE"


@pytest.mark.parametrize(
    ("typed", "shown"),
    [("NATE", "Nate"), ("nate", "Nate"), ("McKay", "McKay"), ("DeShawn", "DeShawn"), ("o'brien", "O'Brien"),
     ("mary JANE", "Mary Jane"), ("JJ", "JJ")],
)
def test_display_name(typed, shown):
    """All lower case or all capitals: the usual capitalisation; a deliberate mixed case is kept;
    one or two capitals may be initials."""
    assert display_name(typed) == shown


@pytest.mark.parametrize(("typed", "shown"), [("LATTE", "latte"), ("latte", "latte"), ("BLT", "BLT")])
def test_display_name_of_an_item(typed, shown):
    """An item shouted in capitals is written in lower case; an acronym of three letters is kept."""
    assert display_name(typed, "item") == shown


@pytest.mark.parametrize(("typed", "shown"), [("NATE", "Nate"), ("McKay", "McKay")])
def test_a_name_in_capitals_is_learned_in_the_usual_capitalisation(tmp_path, typed, shown):
    """ "NATE" at the name prompt is learned and said as "Nate"; "McKay" as typed."""
    ws = tmp_path / "ws"
    agent = _agent(ws)
    agent.respond("bring a coffee to nate")
    response = agent.respond(typed)
    assert [lr.surface for lr in agent.learned] == [shown]
    assert f"now I know {shown}." in response.text
    assert {e.surface for e in KnowledgeBase(ws).entities("recipient")} >= {shown}


# --------------------------------------------------------------------------- 3. two people at once


def test_two_unknown_people_are_served_one_at_a_time_and_said_so(tmp_path):
    """ "to nate and ines": the robot says it starts with Nate and that Ines must be asked for again;
    only Nate is asked for and learned, and no word of "and ines" is learned for him."""
    ws = tmp_path / "ws"
    agent = _agent(ws)
    response = agent.respond("bring a coffee to nate and ines")
    assert response.text.startswith("I can do that for one person at a time, so I will start with Nate; "
                                     "ask me again for Ines after that.")
    assert response.action == "augment-recipient" and "I don't know Nate yet." in response.text
    agent.respond("nate")
    final = agent.respond("yes")
    assert final.request.recipient == "nate" and final.confirmed
    assert "ines" not in _people(ws)
    assert not any("ines" in word for word in final.words_learned)


@pytest.mark.parametrize(
    ("line", "first", "second"),
    [("bring a coffee to alice and bob", "alice", "Bob"), ("give alice and nate a coffee", "alice", "Nate"),
     ("bring a coffee to bob or to carol", "bob", "Carol")],
)
def test_two_people_named_start_with_the_first(tmp_path, line, first, second):
    """Known or not, the first person named is the one served, and the other is named in the answer."""
    agent = _agent(tmp_path / "ws")
    response = agent.respond(line)
    assert f"ask me again for {second} after that." in response.text
    assert agent.pending.request.recipient == first


@pytest.mark.parametrize("line", ["bring a coffee and a coke to bob", "go to the lab and the kitchen",
                                  "bring a coffee to bob and come back"])
def test_lines_with_and_that_name_one_person_are_read_as_before(tmp_path, line):
    """Two items, two rooms or "and come back": no word of serving people one at a time."""
    agent = _agent(tmp_path / "ws")
    assert "one person at a time" not in agent.respond(line).text


# --------------------------------------------------------------------------- 4. "no wait, his name is Nathan"


def _reported_nate(ws) -> Agent:
    agent = _agent(ws)
    agent.respond("bring a coffee to nate")
    response = agent.respond("nate")
    assert response.text.endswith("I will bring the coffee to Nate. Is that right?")
    return agent


def test_a_name_corrected_after_the_report_replaces_the_unconfirmed_one(tmp_path):
    """ "no wait, his name is Nathan": Nate is taken out of the KB and the lexicon at once, Nathan is
    learned in his place, the request is reported again with Nathan, and a yes keeps only Nathan."""
    ws = tmp_path / "ws"
    agent = _reported_nate(ws)
    response = agent.respond("no wait, his name is Nathan")
    assert "nate" not in _people(ws) and "nathan" in _people(ws)
    assert response.text == "Sorry, I had the name wrong: Nathan, not Nate. I will bring the coffee to Nathan. Is that right?"
    assert [lr.identifier for lr in agent.learned] == ["nathan"]
    final = agent.respond("yes")
    assert final.confirmed and final.request.recipient == "nathan"
    assert _people(ws) >= {"nathan"} and "nate" not in _people(ws)
    from lexicon.grammar import workspace_lexicon

    words = {lx.words for lx in workspace_lexicon(ws).lexemes if any(c.name in ("nate", "nathan") for c in lx.constants)}
    assert ("nathan",) in words and not any(c.name == "nate" for lx in workspace_lexicon(ws).lexemes for c in lx.constants)


def test_a_corrected_name_not_confirmed_is_not_kept(tmp_path):
    """After the correction a "bye" ends the dialog unconfirmed: neither Nate nor Nathan stays."""
    ws = tmp_path / "ws"
    agent = _reported_nate(ws)
    agent.respond("no wait, his name is Nathan")
    agent.respond("bye")
    assert not {"nate", "nathan"} & _people(ws)


@pytest.mark.parametrize("line", ["no", "no, bring a coke"])
def test_a_plain_no_after_the_report_corrects_no_name(tmp_path, line):
    """A no or a correction of the item leaves the learned Nate in place (it is the request that is
    wrong, not the name)."""
    ws = tmp_path / "ws"
    agent = _reported_nate(ws)
    agent.respond(line)
    assert "nate" in _people(ws) and [lr.identifier for lr in agent.learned] == ["nate"]


@pytest.mark.parametrize("line", ["no, the name is fine", "no, the name is fine but bring a coke"])
def test_a_sentence_about_the_name_that_gives_none_learns_nothing(tmp_path, line):
    """ "the name is fine" holds a naming frame but no name ("fine" is an English word in lower case,
    and "but bring a coke" goes on): no "Fine" is learned and Nate is not taken back."""
    ws = tmp_path / "ws"
    agent = _reported_nate(ws)
    agent.respond(line)
    assert [lr.identifier for lr in agent.learned] == ["nate"]
    assert "fine" not in _people(ws)


def test_a_learned_item_name_can_be_corrected_too(tmp_path):
    """ "a latte" learned as latte, then "no, it is called a flat white": flat white replaces it."""
    ws = tmp_path / "ws"
    agent = _agent(ws)
    agent.respond("bring a latte to bob")
    agent.respond("latte")
    response = agent.respond("no, it is called a flat white")
    assert response.text.endswith("I will bring the flat white to Bob. Is that right?")
    assert [lr.identifier for lr in agent.learned] == ["flat_white"]
    items = {e.identifier for e in KnowledgeBase(ws).entities("item")}
    assert "flat_white" in items and "latte" not in items
