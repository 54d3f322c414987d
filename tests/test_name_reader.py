"""The name prompt's one reader (dialog.names.read_name_answer) and the alias question it leads to.

The table is written from how people answer "It seems I do not know the person/item you are talking
about. Please write their name": a frame around the name, a hedge, a comma, a correction of the
spelling, a sentence about a thing the robot knows, not knowing the name, or no name at all.
"""

from __future__ import annotations

import functools
from pathlib import Path

import pytest

from dialog.agent import Agent, AliasQuestion, ReportCheck, load_agent_params
from dialog.manager import Augment
from dialog.names import NameAnswer, read_name_answer
from dialog.observe import interpret
from kb import KnowledgeBase
from kb.names import is_refused_name, is_stray_word, stands_for_nothing
from lexicon.grammar import load_default

P, I = "recipient", "item"

# (kind asked for, the answer, what it says)
#   ("name", surface)         the new name, as the person typed it
#   ("alias", word, target)   another word for the known target ("" : the dialog's unknown word)
#   ("dont_know",)            the person cannot give the name
#   ("refused", fragment)     no name, with the reason
ANSWERS = [
    # a name alone, or in a frame the grammar reads
    (P, "yusuf", ("name", "yusuf")),
    (P, "Yusuf", ("name", "Yusuf")),
    (P, "his name is yusuf", ("name", "yusuf")),
    (P, "her name is Priya", ("name", "Priya")),
    (P, "his name's Nate", ("name", "Nate")),
    (P, "their name is Sam", ("name", "Sam")),
    (P, "the name is Nate", ("name", "Nate")),
    (P, "call him Nate", ("name", "Nate")),
    (P, "call her Priya", ("name", "Priya")),
    (P, "it's Priya", ("name", "Priya")),
    (P, "it is for Nate", ("name", "Nate")),
    (P, "it's for Hiroshi", ("name", "Hiroshi")),
    (P, "just nate", ("name", "nate")),
    (P, "nate please", ("name", "nate")),
    (P, "Nate, please", ("name", "Nate")),
    (P, "he is called Tobias", ("name", "Tobias")),
    (P, "she's Mary Ann", ("name", "Mary Ann")),
    (P, "i think it's priya", ("name", "priya")),
    (P, "Priya, I think", ("name", "Priya")),
    (P, "priya i guess", ("name", "priya")),
    (P, "Priya, with a y", ("name", "Priya")),
    (P, "i forgot, it is hiroshi", ("name", "hiroshi")),
    (P, "Hiroshi, yes", ("name", "Hiroshi")),
    (P, "my friend yusuf", ("name", "yusuf")),
    (P, "oh, his name is Yusuf", ("name", "Yusuf")),
    (P, "bring coffee to Nate", ("name", "Nate")),
    (P, "i dont know how you spell it, Takeshi", ("name", "Takeshi")),
    (I, "latte", ("name", "latte")),
    (I, "it's called a flat white", ("name", "flat white")),
    (I, "it is called latte", ("name", "latte")),
    (I, "they call it cortado", ("name", "cortado")),
    (I, "a croissant please", ("name", "croissant")),
    (I, "latte for alice", ("name", "latte")),
    (I, "just a bagel", ("name", "bagel")),
    # a sentence about a thing the robot knows: another word for it, not a new name
    (I, "joe means coffee", ("alias", "joe", "coffee")),
    (I, "joe is coffee", ("alias", "joe", "coffee")),
    (I, "joe is just coffee", ("alias", "joe", "coffee")),
    (I, "joe is another word for coffee", ("alias", "joe", "coffee")),
    (I, "it's a kind of coffee", ("alias", "", "coffee")),
    (I, "it's like coffee", ("alias", "", "coffee")),
    (I, "same as coffee", ("alias", "", "coffee")),
    (I, "that's what we call coffee", ("alias", "", "coffee")),
    (I, "it means a sandwich", ("alias", "", "sandwich")),
    (P, "the boss is alice", ("alias", "boss", "alice")),
    (P, "that means alice", ("alias", "", "alice")),
    # the person cannot give the name
    (P, "i don't know", ("dont_know",)),
    (P, "no idea", ("dont_know",)),
    (P, "i don't know his name", ("dont_know",)),
    (P, "i don't know how to spell it", ("dont_know",)),
    (P, "sorry, i'm not sure how you write that", ("dont_know",)),
    (P, "no idea, sorry", ("dont_know",)),
    (I, "no idea what it is called", ("dont_know",)),
    # no name at all: the reason comes from the one list of never-names
    (P, "yes", ("refused", "a yes or no")),
    (P, "nope", ("refused", "a yes or no")),
    (P, "um", ("refused", "filler")),
    (P, "hiya", ("refused", "greeting")),
    (P, "hello", ("refused", "greeting")),
    (P, "the new intern", ("refused", "description of a person")),
    (P, "my friend", ("refused", "description of a person")),
    (P, "the boss", ("refused", "description of a person")),
    (P, "d", ("refused", "end of a contraction")),
    (P, "x", ("refused", "single letter")),
    (P, "the", ("refused", "I use in requests")),
    (I, "somethin", ("refused", "does not name")),
    (I, "something", ("refused", "does not name")),
    (P, "", ("refused", "no name")),
]


@functools.lru_cache(maxsize=1)
def _grammar():
    return load_default()


def _read(kind: str, answer: str) -> NameAnswer:
    p = load_agent_params()
    return read_name_answer(answer, _grammar(), kind=kind, fillers=p.name_fillers, trailers=p.name_trailers,
                            max_words=p.max_name_words)


def test_the_table_is_large_and_covers_every_result() -> None:
    """At least 50 answers, and every kind of result is in the table."""
    assert len(ANSWERS) >= 50
    assert {row[2][0] for row in ANSWERS} == {"name", "alias", "dont_know", "refused"}


@pytest.mark.parametrize(("kind", "answer", "expected"), ANSWERS)
def test_an_answer_at_the_name_prompt(kind: str, answer: str, expected: tuple[str, ...]) -> None:
    """Each answer reads as the name, an alias of a known thing, not knowing, or a refusal with its reason."""
    read = _read(kind, answer)
    assert read.kind == expected[0], read
    if read.kind == "name":
        assert read.surface == expected[1], read
        assert read.words and not any(is_stray_word(w) for w in read.words)
    elif read.kind == "alias":
        assert (read.surface, read.target) == expected[1:], read
    elif read.kind == "refused":
        assert expected[1] in read.reason, read


@pytest.mark.parametrize("answer", ["i'd", "you'd", "we'll", "they're", "it's", "don't", "i've", "i'm"])
def test_a_contraction_leaves_no_name(answer: str) -> None:
    """A contraction alone is no name: the tokenizer's pieces ("i d") are never-names or stray letters."""
    assert _read(P, answer).kind == "refused"


@pytest.mark.parametrize(
    ("line", "stray"),
    [
        ("i'd rather have a hamburger", "d"),
        ("we'll probably want coffee for bob", "ll"),
        ("they're waiting for coffee, bring it to bob", "re"),
        ("i've got to get coffee to bob", "ve"),
        ("you'd better bring coffee to bob", "d"),
    ],
)
def test_a_contraction_is_no_unknown_entity_evidence(line: str, stray: str) -> None:
    """The piece a contraction leaves ("d" of "i'd") is not among the unknown words the dialog weighs."""
    from dialog.manager import Reword
    from dialog.model import build_dialog_model, load_params
    import numpy as np

    kb = KnowledgeBase.in_memory()
    model = build_dialog_model(tuple(kb.requests()), load_params())
    result = _grammar().parse(line, n=5)
    assert stray in result.unknown_words  # the parser does not know it: the filter is what removes it
    said = interpret(Reword(), result, model, np.random.default_rng(0))
    assert stray not in said.unknown_words


def test_the_never_names_are_one_list_with_the_message_a_parameter() -> None:
    """The KB's refusal and the name prompt's come from the same entry; only the wording differs."""
    assert is_refused_name("nope") == "'nope' is a yes or no, not a name"
    assert is_refused_name("nope", message="{reason}") == "a yes or no"
    assert _read(P, "nope").reason == is_refused_name("nope")
    assert is_refused_name("Yusuf") is None and is_refused_name("Mary Ann") is None


# --------------------------------------------------------------------------- the alias question

PARAMS = {"transcript": False, "policy": "report", "learn_words": False}


def _at_item_prompt(workspace: Path) -> Agent:
    """An agent asking for the item's name after "bring a cup of joe to alice"."""
    agent = Agent(workspace, params=PARAMS)
    agent.start()
    for line in ("bring a cup of joe to alice", "a cup of joe", "a cup of joe"):
        if isinstance(agent.pending, Augment):
            break
        agent.respond(line)
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "item"
    return agent


def _finish_with_yes(agent: Agent, limit: int = 6) -> None:
    for _ in range(limit):
        if agent.done:
            return
        agent.respond("yes")
    assert agent.done


def _words_for(workspace: Path, word: str) -> list[str]:
    """The lexicon lines of the workspace that give ``word`` a meaning (weights and marks left out)."""
    lines = []
    for path in sorted((workspace / "lexicon").glob("*.ccg")):
        lines += [line.split("#")[0].split(" @")[0].strip() for line in path.read_text(encoding="utf-8").splitlines()
                  if line.startswith(f"{word} ::")]
    return lines


def test_joe_means_coffee_asks_and_a_yes_keeps_joe_for_coffee(tmp_path: Path) -> None:
    """"joe means coffee" at the item prompt asks "Is 'joe' another word for coffee?"; a yes keeps
    ``joe :: coffee:it``, no new item, and the dialog ends with coffee, confirmed."""
    ws = tmp_path / "ws"
    agent = _at_item_prompt(ws)
    items = {e.identifier for e in KnowledgeBase(ws).entities("item")}
    response = agent.respond("joe means coffee")
    assert response.text == "Is 'joe' another word for coffee?"
    assert isinstance(agent.pending, AliasQuestion) and response.action == "ask-alias-item"
    response = agent.respond("yes")
    assert response.text.startswith("Thank you, now I know that 'joe' means coffee.")
    _finish_with_yes(agent)
    assert agent.confirmed and agent.turns[-1]["request"] == "<delivery, coffee, alice>"
    assert {e.identifier for e in KnowledgeBase(ws).entities("item")} == items
    assert _words_for(ws, "joe") == ["joe :: coffee:it"]
    # a later dialog on the workspace reads "joe" as coffee
    later = Agent(ws, params=PARAMS)
    result = later.grammar.parse("bring joe to bob", n=1)
    assert str(result.readings[0].semantics) == "(delivery:<it,<de,ta>> coffee:it bob:pe)"


def test_a_kind_of_coffee_takes_the_word_the_dialog_did_not_know(tmp_path: Path) -> None:
    """"it's a kind of coffee" names no word: the question is about "joe", the request's unknown word."""
    agent = _at_item_prompt(tmp_path / "ws")
    response = agent.respond("it's a kind of coffee")
    assert response.text == "Is 'joe' another word for coffee?"


def test_a_no_to_the_alias_question_asks_for_the_name_again(tmp_path: Path) -> None:
    """A no: nothing is kept, and the name prompt is asked again."""
    ws = tmp_path / "ws"
    agent = _at_item_prompt(ws)
    agent.respond("joe means coffee")
    response = agent.respond("no")
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "item"
    assert response.text.endswith("Please write its name so I can learn it.")
    assert _words_for(ws, "joe") == []


def test_an_alias_is_taken_back_when_the_dialog_ends_unconfirmed(tmp_path: Path) -> None:
    """A yes to "Is 'joe' another word for coffee?" is kept only when the dialog ends confirmed: nothing
    is written while it runs, and "bye" before a confirmed report leaves nothing."""
    ws = tmp_path / "ws"
    agent = _at_item_prompt(ws)
    agent.respond("joe means coffee")
    agent.respond("yes")
    assert _words_for(ws, "joe") == []
    response = agent.respond("bye")
    assert response.done and not response.confirmed
    assert _words_for(ws, "joe") == [] and agent.aliases == []


def test_an_alias_is_taken_back_after_a_no_to_the_report_and_abandon(tmp_path: Path) -> None:
    """A no to "Is that right?" reopens the dialog; a person who then leaves takes nothing with them."""
    ws = tmp_path / "ws"
    agent = _at_item_prompt(ws)
    agent.respond("joe means coffee")
    agent.respond("yes")
    for _ in range(6):
        if agent.turns[-1]["action"].startswith("report"):
            break
        agent.respond("yes")
    assert agent.turns[-1]["action"].startswith("report")
    agent.respond("no")
    assert not agent.done
    agent.abandon()
    assert agent.done and _words_for(ws, "joe") == []


def test_the_alias_of_a_person_at_the_item_prompt_is_refused(tmp_path: Path) -> None:
    """"joe means alice" at the item prompt: alice is a person; no question, the name is asked again."""
    agent = _at_item_prompt(tmp_path / "ws")
    response = agent.respond("joe means alice")
    assert "Alice is a person I know, not an item" in response.text
    assert isinstance(agent.pending, Augment)


def test_the_boss_is_alice_at_the_person_prompt(tmp_path: Path) -> None:
    """"bring a coffee to the boss", then "the boss is alice" at the person prompt: "boss" may become a
    word for alice (a description is no name, but it may be another word for someone); the yes keeps
    ``boss :: alice:pe``, no person is added, and the report is for Alice."""
    ws = tmp_path / "ws"
    agent = Agent(ws, params=PARAMS)
    agent.start()
    people = {e.identifier for e in KnowledgeBase(ws).entities("recipient")}
    for line in ("bring a coffee to the boss", "the boss", "the boss"):
        if isinstance(agent.pending, Augment):
            break
        agent.respond(line)
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "recipient"
    assert agent.respond("the boss is alice").text == "Is 'boss' another word for Alice?"
    agent.respond("yes")
    _finish_with_yes(agent)
    assert agent.confirmed and agent.turns[-1]["request"] == "<delivery, coffee, alice>"
    assert _words_for(ws, "boss") == ["boss :: alice:pe"]
    assert {e.identifier for e in KnowledgeBase(ws).entities("recipient")} == people


@pytest.mark.parametrize(("word", "nothing"), [("d", True), ("ll", True), ("hiya", True), ("somethin", True),
                                               ("the", True), ("boss", False), ("intern", False), ("joe", False)])
def test_what_stands_for_nothing(word: str, nothing: bool) -> None:
    """Stray pieces and never-names stand for nothing; a description of a person may stand for someone."""
    assert stands_for_nothing(word) is nothing


def test_the_report_is_the_known_thing_not_a_new_item(tmp_path: Path) -> None:
    """The yes counts as the answer: the belief's item is coffee, and no item joe_means_coffee exists."""
    ws = tmp_path / "ws"
    agent = _at_item_prompt(ws)
    agent.respond("joe means coffee")
    agent.respond("yes")
    assert agent.manager.top_values().get("item") == "coffee"
    identifiers = {e.identifier for e in KnowledgeBase(ws).entities()}
    assert not any(i.startswith("joe") for i in identifiers)


def test_a_taught_word_is_a_learned_statement_that_forget_takes_back(tmp_path: Path) -> None:
    """The yes to "Is 'joe' another word for coffee?" keeps ``joe`` as a learned statement a person
    confirmed: `lexicon list --learned` shows it, `lexicon forget joe` removes it, and a later
    "joe means coffee" does not teach it again."""
    from lexicon.grammar import workspace_lexicon_dir
    from lexicon.learn import forget, read_learned

    ws = tmp_path / "ws"
    agent = _at_item_prompt(ws)
    agent.respond("joe means coffee")
    agent.respond("yes")
    _finish_with_yes(agent)
    assert agent.confirmed and agent.aliases == [("joe", "coffee")]
    (kept,) = read_learned(workspace_lexicon_dir(ws)).statements
    assert str(kept.statement).startswith("joe :: coffee:it") and kept.confirmed
    forget(workspace_lexicon_dir(ws), "joe")
    again = _at_item_prompt(tmp_path / "ws")
    again.respond("joe means coffee")
    again.respond("yes")
    _finish_with_yes(again)
    assert again.confirmed and again.aliases == [] and _words_for(ws, "joe") == []


def test_a_taught_word_the_confirmed_request_contradicts_is_not_kept(tmp_path: Path) -> None:
    """"joe means coffee", yes; then the person changes the item and confirms the coke: 'joe' for coffee
    did not hold in this dialog, so it is not kept."""
    ws = tmp_path / "ws"
    agent = _at_item_prompt(ws)
    agent.respond("joe means coffee")
    agent.respond("yes")
    for _ in range(8):
        if agent.done:
            break
        pending = agent.pending
        if isinstance(pending, ReportCheck):
            line = "yes" if pending.request.item == "coke" else "no, a coke"
        elif getattr(pending, "slot", None) == "item":
            line = "yes" if getattr(pending, "value", None) == "coke" else "no, a coke"
        else:
            line = "yes"
        agent.respond(line)
    assert agent.done and agent.confirmed and agent.turns[-1]["request"] == "<delivery, coke, alice>"
    assert agent.aliases == [] and _words_for(ws, "joe") == []
