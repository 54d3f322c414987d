"""People talking to the robot in their own words, as a stranger did: a new name on a grown KB,
answers to "Is that right?" that are no yes, corrections after the report, a yes-sayer, what is no
name at the name prompt, names with control characters and spelled names.

The dialogs run on the report policy (no solving) so each takes about a second.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from dialog.agent import Agent, ReportCheck, _answer_word
from dialog.manager import (
    Augment,
    DialogManager,
    ManagerParams,
    Observation,
    Report,
    TriggerState,
    never,
    placed_test,
    report_policy,
)
from dialog.model import UNKNOWN, DialogObservation, build_dialog_model, build_knowledge_model, synthetic_requests
from kb import KnowledgeBase
from kb.request import Request

PARAMS = {"policy": "report", "background_solve": False, "transcript": False}

#: Fourteen people beside the shipped five: 19 in all, where tau_b (0.917) first stood above what one
#: answer naming a new person gives the unknown recipient under b+ (0.915).
MORE_PEOPLE = ("frank", "gina", "hank", "iris", "jack", "kara", "liam", "mona", "nico", "olga", "pete",
               "quinn", "rosa", "sam")
EVEN_MORE = tuple(f"{a}{b}" for a in ("bel", "cor", "dun", "fal") for b in ("ina", "ora", "ardo", "ix", "um", "enz"))


@pytest.fixture(scope="module")
def grown(tmp_path_factory: pytest.TempPathFactory) -> dict[int, Path]:
    """Workspaces with 19 and 43 people (their words are given by the agent on start)."""
    out = {}
    for people in (MORE_PEOPLE, MORE_PEOPLE + EVEN_MORE):
        ws = tmp_path_factory.mktemp("grown") / "ws"
        kb = KnowledgeBase(ws)
        for name in people:
            kb.add_entity("recipient", name)
        Agent(ws, params=PARAMS)  # gives the new people their words once
        out[5 + len(people)] = ws
    return out


def _copy(source: Path, tmp_path: Path) -> Path:
    target = tmp_path / "ws"
    shutil.copytree(source, target)
    return target


def _agent(workspace: Path, **params: object) -> Agent:
    agent = Agent(workspace, seed=0, params={**PARAMS, **params})
    agent.start()
    return agent


# --------------------------------------------------------------------------- 1. a new name at any KB size


@pytest.mark.parametrize(("people", "noise"), [(19, "fitted"), (19, "tuned"), (43, "fitted")])
def test_a_new_name_in_a_first_request_is_asked_for_on_a_grown_kb(grown, tmp_path, people, noise):
    """"bring a coffee to nate" on a KB of 19 or 43 people leads to the name prompt, not a reword."""
    agent = _agent(_copy(grown[people], tmp_path), noise_model=noise)
    assert len([p for p in agent.manager.dialog.slot_values["recipient"] if agent.templates.kinds.get(p) == "recipient"]) == people
    response = agent.respond("bring a coffee to nate")
    assert response.action == "augment-recipient"
    assert "Nate" in response.text


def test_the_tuned_model_asks_for_a_new_name_on_the_shipped_domain(tmp_path):
    """The guessed noise gives one such answer an unknown marginal of 0.68 against tau_b 0.875: the
    robot asked "Is this delivery for Alice?" about a request naming someone else."""
    agent = _agent(tmp_path / "ws", noise_model="tuned")
    assert agent.respond("bring a coffee to nate").action == "augment-recipient"


def test_the_marginal_test_alone_asks_to_reword_on_a_grown_kb(grown, tmp_path):
    """Without ``name_placed`` the grown KB shows the cause: b+'s unknown recipient stays below tau_b."""
    agent = _agent(_copy(grown[19], tmp_path), manager={"name_placed": False})
    response = agent.respond("bring a coffee to nate")
    state = agent.manager.trigger_state()
    assert response.action == "reword"
    assert 0.5 < state.unknown_recipient < state.tau_b


@pytest.mark.parametrize(
    ("placed", "recipient", "item", "expected"),
    [
        (frozenset({"recipient"}), True, True, Augment("recipient", "placed")),
        (frozenset({"item"}), True, True, Augment("item", "placed")),
        (frozenset({"item", "recipient"}), True, True, Augment("recipient", "placed")),
        (frozenset({"recipient"}), False, True, None),  # the person said they cannot name them
        (frozenset(), True, True, None),
    ],
)
def test_placed_test(placed, recipient, item, expected):
    """The placed test asks the name of a kind whose unknown word an answer placed, recipient first."""
    state = TriggerState(0.1, 0.1, 0, 0.99, 9, 1, 0, has_unknown_item=item, has_unknown_recipient=recipient,
                         placed=placed)
    assert placed_test(state) == expected


def _manager() -> DialogManager:
    requests = synthetic_requests(4, 4)
    dialog = build_dialog_model(requests)
    knowledge = build_knowledge_model(requests)
    return DialogManager(dialog, knowledge, report_policy(dialog), ManagerParams(name_placed=True, update_plus_on_unknown=True))


@pytest.mark.parametrize(
    ("random", "plus_weight", "placed"),
    [(False, 1.0, {"recipient"}), (True, 1.0, set()), (False, 0.5, set())],
)
def test_only_a_word_the_reading_placed_counts(random, plus_weight, placed):
    """ẑ from a reading at full weight marks the slot; a random draw or a word that is no name does not."""
    m = _manager()
    d, k = m.dialog, m.knowledge
    zhat = k.observation_index(DialogObservation("value", "recipient", UNKNOWN))
    obs = Observation(d.ask("recipient"), d.value_observation("recipient", "person1"), random=random, weight=0.0,
                      plus_observation=zhat, plus_weight=plus_weight)
    m.observe([obs])
    assert m.trigger_state().placed == frozenset(placed)


def test_a_known_value_heard_after_the_word_ends_the_name_question():
    """After "nate", an answer naming a known person ("person2") is the recipient: no name prompt."""
    m = _manager()
    d, k = m.dialog, m.knowledge
    zhat = k.observation_index(DialogObservation("value", "recipient", UNKNOWN))
    ask = d.ask("recipient")
    m.observe([Observation(ask, d.value_observation("recipient", "person1"), weight=0.0, plus_observation=zhat)])
    m.observe([Observation(ask, d.value_observation("recipient", "person2"))])
    assert m.trigger_state().placed == frozenset()


# --------------------------------------------------------------------------- 5. only a yes is a yes


def _reported(tmp_path: Path) -> Agent:
    agent = _agent(tmp_path / "ws")
    agent.respond("bring a coffee to alice")
    assert isinstance(agent.pending, ReportCheck)
    return agent


@pytest.mark.parametrize("line", ["to", "bring", "coffee", "alice", "the", "bring a coffee to alice", "yet"])
def test_a_word_that_is_no_yes_does_not_confirm_the_report(tmp_path, line):
    """A word of the request, or the whole request again, at "Is that right?" asks for a yes or no."""
    agent = _reported(tmp_path)
    response = agent.respond(line)
    assert not response.done and not agent.confirmed
    assert isinstance(agent.pending, ReportCheck)
    assert response.text.startswith("Please just say yes or no.")


@pytest.mark.parametrize("line", ["yes", "yse", "yess", "Yesss!", "ues", "yes please", "okey"])
def test_a_yes_and_its_slips_confirm_the_report(tmp_path, line):
    """A yes word, or a slip in one, confirms."""
    agent = _reported(tmp_path)
    response = agent.respond(line)
    assert response.done and response.confirmed and response.request == Request("delivery", "coffee", "alice")


@pytest.mark.parametrize(
    ("token", "answer"),
    [("yes", True), ("yse", True), ("yesss", True), ("ys", True), ("nope", False), ("nopr", False), ("wromg", False),
     ("yet", None), ("yew", None), ("coffee", None), ("to", None), ("k", None)],
)
def test_answer_words_and_their_slips(token, answer):
    """A slip is one edit from an answer word of three letters or more, in a token that is no word."""
    assert _answer_word(token) is answer


def test_another_request_at_the_report_is_a_correction(tmp_path):
    """"a coke" (no yes or no word) names another request: the report of it, with the person kept."""
    agent = _reported(tmp_path)
    response = agent.respond("a coke")
    assert not agent.confirmed
    assert response.action == "report-delivery-coke-alice"


# --------------------------------------------------------------------------- 6. a correction changes its slot


@pytest.mark.parametrize(
    ("line", "action"),
    [("no wait, a coke", "report-delivery-coke-alice"), ("no, I meant bob", "report-delivery-coffee-bob"),
     ("no, it's for carol", "report-delivery-coffee-carol"), ("no, a coke for bob", "report-delivery-coke-bob")],
)
def test_a_correction_after_the_report_changes_the_slot_it_names(tmp_path, line, action):
    """The slot the correction names changes; the others stand, so the next line reports at once."""
    agent = _reported(tmp_path)
    response = agent.respond(line)
    assert response.action == action
    assert response.text.endswith("Is that right?")
    assert agent.respond("yes").confirmed


def test_a_correction_keeps_the_belief_of_the_slots_it_leaves():
    """After a no that corrects the item, b's marginals of the task and the recipient are as before.

    Each (task, recipient) group of states shares one item-denial factor, ``((|I| − 1)·q + (1 − q)) / |I|``,
    so the recipient marginal is unchanged; the denied item's marginal falls to ``(1 − q) / (1 − q + 3q)``
    of a uniform item (``q = 0.8``: 0.2 / 2.6 = 1/13)."""
    m = _manager()
    d = m.dialog
    rng = np.random.default_rng(0)
    m.belief = np.append(rng.dirichlet(np.ones(d.pomdp.n_states - 1)), 0.0)
    before = d.marginal(m.belief, "recipient")
    request = Request("delivery", "item1", "person1")
    m.done = True
    m.last_decision = Report(d.report(request), request)
    m.reopen(request, kept=("task", "recipient"))
    after = d.marginal(m.belief, "recipient")
    assert after == pytest.approx(before, abs=1e-12)
    assert d.marginal(m.belief, "item")["item1"] == pytest.approx(1 / 13, abs=1e-12)
    assert ("recipient", "person1") not in m.unconfirmed and ("item", "item1") in m.unconfirmed


# --------------------------------------------------------------------------- 2. a yes-sayer teaches no word


@pytest.mark.parametrize(("first", "slot"), [("bring a coffee to ximena", "recipient"), ("fetch a joe for bob", "item")])
def test_a_yes_sayer_teaches_no_word_for_a_value_they_never_named(tmp_path, first, slot):
    """A person who says yes to everything, on a robot that adds no one (a static KB): the dialog ends
    confirmed with the robot's own guess for the slot of the unknown word, and that word is learned
    for nothing (no word question either; the pair is not stored)."""
    ws = tmp_path / "ws"
    agent = Agent(ws, seed=0, params=PARAMS, trigger=never)
    agent.start()
    agent.respond(first)
    asked = []
    while not agent.done and len(asked) < 12:
        asked.append(agent.respond("yes").action)
    assert agent.confirmed
    assert "word-check" not in asked
    assert agent.learning is not None and not agent.learning.tentative and not agent.learning.added
    assert not (ws / "pairs").exists() or not any((ws / "pairs").iterdir())


def test_a_value_the_person_named_still_teaches_the_word(tmp_path):
    """"fetch a joe for bob", then "coffee" to "What item should I bring?": the person named the
    value, so "joe" is aligned with coffee (tentative, asked about at the end)."""
    agent = Agent(tmp_path / "ws", seed=0, params=PARAMS, trigger=never)
    agent.start()
    agent.respond("fetch a joe for bob")
    assert agent.respond("coffee").action.startswith("report-delivery-coffee-bob")
    response = agent.respond("yes")
    assert response.action == "word-check" and "'joe'" in response.text


# --------------------------------------------------------------------------- 3. what is no name at the name prompt


def _at_name_prompt(tmp_path: Path, first: str = "bring a coffee to nate") -> Agent:
    agent = _agent(tmp_path / "ws")
    assert agent.respond(first).action.startswith("augment-")
    return agent


@pytest.mark.parametrize("line", ["yes", "Yes.", "yes please", "yep, that's it", "no", "i don't know", "dunno", "?",
                                  "no idea", "not sure"])
def test_answers_that_are_no_name_teach_nothing_at_the_name_prompt(tmp_path, line):
    """At "I don't know Nate yet. Please write their name", none of these is learned: the robot asks
    again (or helps, for "?"), and the KB keeps its people."""
    agent = _at_name_prompt(tmp_path)
    people = {e.identifier for e in agent.kb.entities("recipient")}
    response = agent.respond(line)
    assert not response.learned and response.action == "augment-recipient"
    assert {e.identifier for e in KnowledgeBase(tmp_path / "ws").entities("recipient")} == people


def test_a_bare_yes_keeps_no_guess_of_an_item(tmp_path):
    """"bring a kombucha to alice", then "yes" at "I don't know kombucha yet ...": the robot's guess
    of the name (any unknown words of the request, a whole foreign line too) is not learned."""
    agent = _at_name_prompt(tmp_path, "bring a kombucha to alice")
    assert agent.pending == Augment("item", agent.pending.reason)
    response = agent.respond("yes")
    assert not response.learned and response.action == "augment-item"


@pytest.mark.parametrize("line", ["latte", "its a latte", "Latte"])
def test_the_other_slots_word_is_no_name_at_the_name_prompt(tmp_path, line):
    """"could you bring a latte to ines": asked for the person's name, "its a latte" names the word
    the request said where an item goes (after "a"), not the person (said after "to"): it is not
    learned as a person, the robot says why and asks again; "ines" then is the person."""
    agent = _at_name_prompt(tmp_path, "could you bring a latte to ines")
    assert agent.pending.kind == "recipient"
    response = agent.respond(line)
    assert not response.learned and response.action == "augment-recipient"
    assert "I took 'latte' for the item" in response.text
    assert "latte" not in {e.identifier for e in KnowledgeBase(tmp_path / "ws").entities("recipient")}
    learned = agent.respond("ines").learned
    assert [(x.kind, x.identifier) for x in learned] == [("recipient", "ines")]


# --------------------------------------------------------------------------- 4. control characters in a name


@pytest.mark.parametrize(("line", "fragment"), [("Ni\tna", "a tab"), ("her name is Ni\x07na", "U+0007"),
                                                ("Nina\x1b[31m", "an escape"), ("Ni\u200bna", "U+200B"),
                                                ("Ni\nna", "a line break")])
def test_a_name_with_a_control_character_is_refused_with_the_reason(tmp_path, line, fragment):
    """A control or format character inside the answer: refused, saying which, and asked again."""
    agent = _at_name_prompt(tmp_path)
    response = agent.respond(line)
    assert not response.learned and response.action == "augment-recipient"
    assert fragment in response.text


def test_white_space_at_the_ends_of_a_name_is_dropped(tmp_path):
    """"\\tNina\\r\\n" is Nina: a line's own end and a stray tab before it are no part of the name."""
    agent = _at_name_prompt(tmp_path)
    response = agent.respond("\tNina\r\n")
    assert [(x.surface, x.words) for x in response.learned] == [("Nina", ("nina",))]


# --------------------------------------------------------------------------- 7. spelled names


@pytest.mark.parametrize(("line", "surface", "word"), [("Z-O-E", "Zoe", "zoe"), ("z o e", "Zoe", "zoe"),
                                                       ("n a t e", "Nate", "nate"), ("N.A.T.E.", "Nate", "nate"),
                                                       ("her name is Z O E", "Zoe", "zoe")])
def test_a_spelled_name_is_learned_as_the_word_it_spells(tmp_path, line, surface, word):
    """A name spelled letter by letter is the joined word, written as a name."""
    agent = _at_name_prompt(tmp_path)
    response = agent.respond(line)
    assert [(x.surface, x.words) for x in response.learned] == [(surface, (word,))]


@pytest.mark.parametrize("line", ["no", "i can't", "who knows", "no idea"])
def test_after_i_dont_know_saying_so_again_goes_on_without_the_name(tmp_path, line):
    """"I don't know" at the name prompt is answered "if not, say so and we go on without it": a
    second "no", "i can't" or "who knows" says so, and the robot goes on without adding anyone."""
    agent = _at_name_prompt(tmp_path)
    assert agent.respond("i don't know").action == "augment-recipient"
    response = agent.respond(line)
    assert not response.learned and not isinstance(agent.pending, Augment)


@pytest.mark.parametrize("first", ["bring un cafe a bob", "trae un cafe a alice", "apporte un café à alice"])
def test_a_yes_sayer_teaches_no_foreign_article(tmp_path, first):
    """Foreign articles and joining words ("un", "a", "à") are never names: a person who says yes to
    everything after a mixed-language request teaches the robot no entity and no word from them."""
    agent = _agent(tmp_path / "ws")
    agent.respond(first)
    for line in ("un", "yes", "yes", "yes", "yes"):
        if agent.done:
            break
        agent.respond(line)
    kb = KnowledgeBase(tmp_path / "ws")
    assert not {e.identifier for kind in ("item", "recipient") for e in kb.entities(kind)} & {"un", "trae_un", "apporte_un"}
    from lexicon.learn import read_learned
    from lexicon.grammar import workspace_lexicon_dir

    learned = read_learned(workspace_lexicon_dir(tmp_path / "ws"))
    assert not any("un" in s.words for s in (*learned.statements, *learned.tentative))


@pytest.mark.parametrize("line", ["it is spelled N-A-T-E", "her name is Naet, sorry, Nate", "its Naet, i mean Nate",
                                  "it's spelt n a t e", "Naet, no wait, Nate", "actually, it is Nate"])
def test_a_name_taken_back_or_spelled_in_a_sentence_is_the_last_one_said(tmp_path, line):
    """"it is spelled N-A-T-E" kept the person "Spelled Nate", and "her name is Naet, sorry, Nate" the
    person "Naet sorry Nate": the name is what follows the last self-correction or "spelled"."""
    agent = _at_name_prompt(tmp_path)
    learned = agent.respond(line).learned
    assert [(x.identifier, x.surface) for x in learned] == [("nate", "Nate")]


@pytest.mark.parametrize("first", ["bring a coffee to nate", "bring a coffee to \u0412\u043eb"])
def test_a_look_alike_of_a_known_name_is_that_person_and_teaches_no_look_alike_word(tmp_path, first):
    """"\u0412\u043eb" (Cyrillic В and о, Latin b) at the name prompt was learned as a word for Bob
    ("воb :: bob:pe"), a word that reads like "bob" and is not: it is now the known Bob, and no word of
    mixed letters is kept, asked about or learned."""
    agent = _at_name_prompt(tmp_path, first)
    response = agent.respond("\u0412\u043eb")
    assert not response.learned
    assert "\u0432\u043eb" not in response.text.lower()
    assert "Bob" in response.text
    from lexicon.grammar import workspace_lexicon_dir

    words = " ".join(p.read_text(encoding="utf-8") for p in workspace_lexicon_dir(tmp_path / "ws").glob("*.ccg"))
    assert "\u0432\u043eb" not in words.lower()


def test_an_accented_spelling_of_a_known_name_is_no_look_alike(tmp_path):
    """Accents are no look-alike: with Zoë in the KB, "Zoe" is not taken for a look-alike (the name
    prompt learns "zoe" as one more word for her, as before); "Zoe" with a Cyrillic о is."""
    KnowledgeBase(tmp_path / "ws").add_entity("recipient", "Zoë")
    agent = _agent(tmp_path / "ws")
    assert agent._look_alike("recipient", "Zoe") is None
    assert agent._look_alike("recipient", "Z\u043ee") == "zoe"  # a Cyrillic о
