"""Dialogs that taught junk before, replayed: each ends right and keeps no wrong word, entity or correction.

Each case is a person as real users were seen to talk to the robot: a Spanish request, a
self-correction inside the first line, slang and typos, an item-name prompt answered with a
sentence about a known item, a contraction, a friend with a name the robot lacks, and a
person nobody can name. The person answers the robot's questions from their own script and
says yes to "Is that right?" only for the request they meant. After the dialog the workspace
grammar is compared with the shipped one: every compiled lexical entry it gained must be on
the case's list of words it may keep, and every entity the KB gained on its list of entities.
Tentative statements (evidence the parser does not use yet) may hold nothing of a forbidden
word either.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pytest

import lexicon
from ccgparse.logic import constants
from dialog.agent import Agent, ReportCheck, SpeakerQuestion
from dialog.manager import Ask, Augment, Reword
from kb import KnowledgeBase
from kb.request import Request
from lexicon.grammar import workspace_lexicon, workspace_lexicon_dir
from lexicon.learn import read_learned

SHIPPED_ENTITIES = {
    "item": {"coffee", "coke", "hamburger", "sandwich", "apple"},
    "recipient": {"alice", "bob", "carol", "dave", "ellen"},
}


@dataclass(frozen=True)
class Person:
    """Someone with a request in mind who answers from a script.

    ``answers`` maps a kind of question to the lines given, in turn (the last one repeats):
    ``"item"``, ``"recipient"``, ``"task"`` (wh-questions), ``"reword"``, ``"name-item"`` and
    ``"name-recipient"`` (the name prompt), ``"speaker"`` ("Who are you?"), ``"word"`` (a
    question about what a new word means). A yes/no question about a value is answered
    truthfully against ``goal``; so is "Is that right?".
    """

    opening: str
    goal: Request
    answers: dict[str, tuple[str, ...]] = field(default_factory=dict)
    #: a yes/no question whose value is in here is answered yes (an alias the person offered)
    also_yes: tuple[str, ...] = ()

    def reply(self, pending: object, counts: dict[str, int]) -> str:
        def scripted(kind: str, default: str) -> str:
            lines = self.answers.get(kind)
            if not lines:
                return default
            k = counts.get(kind, 0)
            counts[kind] = k + 1
            return lines[min(k, len(lines) - 1)]

        g = self.goal
        if isinstance(pending, ReportCheck):
            return "yes" if pending.request == g else "no"
        if isinstance(pending, SpeakerQuestion):
            return scripted("speaker", f"i am {g.recipient}")
        if isinstance(pending, Reword):
            return scripted("reword", self.opening)
        if isinstance(pending, Augment):
            return scripted(f"name-{pending.kind}", "i don't know")
        if isinstance(pending, Ask):
            if pending.kind == "ask":
                if pending.slot == "item":
                    return scripted("item", f"a {g.item}" if g.item else "nothing")
                if pending.slot == "recipient":
                    return scripted("recipient", f"it is for {g.recipient}")
                return scripted("task", self.opening)
            value = pending.value
            wanted = {"task": g.task, "item": g.item, "recipient": g.recipient}.get(pending.slot)
            return "yes" if value == wanted or value in self.also_yes else "no"
        words = getattr(pending, "words", None)
        if words is not None:  # "Does 'joe' mean coffee?": yes only when it does
            return scripted("word", "no")
        return "yes"


@dataclass(frozen=True)
class Case:
    person: Person
    #: phrases (space-joined words) the grammar may gain, each with the one constant it may mean
    may_keep: dict[str, str] = field(default_factory=dict)
    #: entities the KB may gain: (kind, identifier)
    new_entities: frozenset[tuple[str, str]] = frozenset()
    #: words no statement, kept or tentative, may hold
    forbidden: tuple[str, ...] = ()
    #: (sentence, request or None) the grown grammar must read so (None: not as a whole request)
    reads: tuple[tuple[str, Request | None], ...] = ()


CASES = {
    "spanish": Case(
        Person(
            "¿Puedes traerle un café a Alice, por favor?",
            Request("delivery", "coffee", "alice"),
            {"item": ("un café", "coffee"), "recipient": ("alice",), "reword": ("bring a coffee to alice",),
             "task": ("bring a coffee to alice",)},
        ),
        forbidden=("puedes", "por", "favor", "traerle", "alice", "a", "un"),
        reads=(("bring coffee to alice", Request("delivery", "coffee", "alice")),),
    ),
    "no wait": Case(
        Person("Could you bring Alice a coffee? No wait, a coke", Request("delivery", "coke", "alice"),
               {"item": ("a coke",), "recipient": ("alice",)}),
        forbidden=("no", "wait"),
        reads=(("bring a coke to alice", Request("delivery", "coke", "alice")),),
    ),
    "giv bob somethin": Case(
        Person("hiya, could you giv bob somethin to eat, maybe a sandwhich", Request("delivery", "sandwich", "bob"),
               {"item": ("a sandwich",), "recipient": ("bob",)}),
        forbidden=("hiya", "somethin", "giv", "maybe", "eat"),
    ),
    "cup of joe": Case(
        Person("could alice get a cup of joe", Request("delivery", "coffee", "alice"),
               {"item": ("joe", "coffee"), "name-item": ("joe means coffee", "coffee"), "word": ("yes",),
                "recipient": ("alice",)},
               also_yes=("coffee",)),
        may_keep={"joe": "coffee"},
        forbidden=("means", "joe_means_coffee", "cup"),
        reads=(("bring a coke to alice", Request("delivery", "coke", "alice")),),
    ),
    "i'd really like": Case(
        Person("i'd really like a hamburger", Request("delivery", "hamburger", "dave"),
               {"speaker": ("i'm dave",), "recipient": ("it is for me, dave",)}),
        forbidden=("d", "really"),
    ),
    "my friend yusuf": Case(
        Person("can you take a coffee to my friend yusuf", Request("delivery", "coffee", "yusuf"),
               {"name-recipient": ("his name is Yusuf",), "recipient": ("yusuf",), "item": ("a coffee",)}),
        may_keep={"yusuf": "yusuf"},
        new_entities=frozenset({("recipient", "yusuf")}),
        forbidden=("friend", "find", "my"),
        reads=(("bring a coke to yusuf", Request("delivery", "coke", "yusuf")),),
    ),
    "the new intern": Case(
        Person("bring a sandwich to the new intern", Request("delivery", "sandwich", "bob"),
               {"name-recipient": ("i don't know his name", "sorry, no idea"),
                "recipient": ("i don't know his name", "ok then bring it to bob"),
                "reword": ("bring a sandwich to bob",)}),
        forbidden=("intern", "new", "enter"),
        reads=(("bring a sandwich to the new intern", None),),
    ),
}


def play(ws: Path, person: Person, seed: int, limit: int = 30) -> tuple[Agent, object]:
    agent = Agent(ws, seed=seed)
    agent.start()
    agent.respond(person.opening)
    counts: dict[str, int] = {}
    last = None
    for _ in range(limit):
        if agent.done:
            break
        assert agent.pending is not None
        last = agent.respond(person.reply(agent.pending, counts))
    assert agent.done, f"the dialog did not end in {limit} turns"
    return agent, last


def gained_entries(ws: Path) -> set[tuple[str, frozenset[str]]]:
    """(phrase, names of the constants it means) of every compiled entry the workspace gained."""
    shipped = {(e.tokens, e.category, e.semantics) for e in lexicon.load_default().entries}
    out = set()
    for e in workspace_lexicon(ws).entries:
        if (e.tokens, e.category, e.semantics) not in shipped:
            out.add((" ".join(e.tokens), frozenset(c.name for c in constants(e.semantics))))
    return out


def all_statements(ws: Path) -> list[object]:
    learned = read_learned(workspace_lexicon_dir(ws))
    return [s.statement for s in (*learned.statements, *getattr(learned, "tentative", ()))]


@pytest.mark.parametrize("name", sorted(CASES))
def test_replayed_dialog_ends_right_and_keeps_nothing_wrong(tmp_path: Path, name: str) -> None:
    """The dialog ends with the person's request confirmed; what the robot kept is right."""
    case = CASES[name]
    ws = tmp_path / "ws"
    agent, last = play(ws, case.person, seed=0)
    assert getattr(last, "confirmed", False), f"{name}: not confirmed; ended with {getattr(last, 'text', last)!r}"
    assert last.request == case.person.goal

    kb = KnowledgeBase(ws)
    gained = {(kind, e.identifier) for kind in SHIPPED_ENTITIES for e in kb.entities(kind)
              if e.identifier not in SHIPPED_ENTITIES[kind]}
    assert gained == set(case.new_entities)

    for phrase, names in gained_entries(ws):
        assert phrase in case.may_keep, f"{name}: kept a word nobody taught: {phrase!r} = {sorted(names)}"
        assert names == {case.may_keep[phrase]}, f"{name}: {phrase!r} kept as {sorted(names)}"
    for turn in agent.turns:  # nor does the robot ask what such a word means
        if turn.get("action") == "word-check":
            asked = set(str(turn.get("robot", "")).lower().replace("'", " ").replace(".", " ").split())
            assert not asked & set(case.forbidden) - {"a"}, f"{name}: asked about a forbidden word: {turn['robot']!r}"
    for statement in all_statements(ws):
        words = set(statement.words)
        assert not words & set(case.forbidden), f"{name}: a statement of a forbidden word: {statement}"

    grammar = workspace_lexicon(ws)
    for sentence, want in case.reads:
        result = grammar.parse(sentence)
        got = None
        if result.best is not None and not result.partial:
            m = lexicon.read_meaning(result.best.semantics)
            got = Request(m.task, m.item, m.recipient)
        if want is None:
            assert got is None or got.recipient not in SHIPPED_ENTITIES["recipient"], f"{sentence!r} read as {got}"
        else:
            assert got == want, f"{sentence!r} read as {got}"


@pytest.mark.parametrize("stop", [KeyboardInterrupt, RuntimeError])
def test_a_dialog_stopped_while_it_learns_a_name_keeps_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, stop: type) -> None:
    """Ctrl-C (or a failure) while the robot rebuilds its models for a name it just wrote to the KB and
    the lexicon: a KeyboardInterrupt leaves the name among the dialog's lessons, so ending the dialog
    (what the chat does on Ctrl-C) takes it back; any other failure takes it back at once."""
    ws = tmp_path / "ws"
    agent = Agent(ws, seed=0, params={"policy": "report"})
    agent.start()
    agent.respond("bring a coke to zara")
    counts: dict[str, int] = {}
    person = Person("bring a coke to zara", Request("delivery", "coke", "zara"), {"name-recipient": ("Zara",), "recipient": ("zara",)})
    for _ in range(10):
        if isinstance(agent.pending, Augment):
            break
        agent.respond(person.reply(agent.pending, counts))
    assert isinstance(agent.pending, Augment)

    def interrupted(*args: object, **kwargs: object) -> object:
        raise stop("stopped while re-solving")

    monkeypatch.setattr(Agent, "_policy", interrupted)
    if stop is KeyboardInterrupt:
        with pytest.raises(KeyboardInterrupt):
            agent.respond("her name is Zara")
        monkeypatch.undo()
        agent.abandon()
    else:
        agent.respond("her name is Zara")  # the name prompt says it could not store it
        monkeypatch.undo()
    assert "zara" not in {e.identifier for e in KnowledgeBase(ws).entities("recipient")}
    assert workspace_lexicon(ws).parse("bring a coke to zara").unknown_words == ("zara",)


@pytest.mark.parametrize(
    ("answers", "want"),
    [
        (("yes but bring coke",), Request("delivery", "coke", "bob")),
        (("yes, but to carol",), Request("delivery", "coffee", "carol")),
        (("yes?", "yes"), Request("delivery", "coffee", "bob")),
    ],
)
def test_a_yes_with_a_reservation_is_no_confirmation(tmp_path: Path, answers: tuple[str, ...], want: Request) -> None:
    """"Is that right?" answered "yes but bring coke" or "yes, but to carol" is the correction it
    carries, not a confirmation of the coffee for Bob; "yes?" asks back and is asked again."""
    agent = Agent(tmp_path / "ws", seed=0, params={"policy": "report"})
    agent.start()
    first = agent.respond("bring coffee to bob")
    assert first.text == "I will bring the coffee to Bob. Is that right?"
    second = agent.respond(answers[0])
    assert not agent.done and not getattr(second, "confirmed", False)
    person = Person("bring coffee to bob", want)
    counts: dict[str, int] = {}
    for line in answers[1:]:
        agent.respond(line)
    for _ in range(10):
        if agent.done:
            break
        agent.respond(person.reply(agent.pending, counts))
    assert agent.done and agent.confirmed and agent.turns[-1]["request"] == str(want)


def at_name_prompt(ws: Path, lines: tuple[str, ...]) -> Agent:
    """An agent (the instant report policy) that asks for a person's name after ``lines``."""
    agent = Agent(ws, seed=0, params={"policy": "report"})
    agent.start()
    for line in lines:
        if not isinstance(agent.pending, Augment):
            agent.respond(line)
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "recipient"
    return agent


@pytest.mark.parametrize(
    ("answer", "refusal"),
    [
        ("the lounge", "a person's name comes without 'the'"),
        ("the new guy", "a person's name comes without 'the'"),
        ("his name is bob jr", "it holds 'bob', a name I already know"),
        ("Coffee Smith", "it holds 'coffee', a name I already know"),
        ("Alice Cooper", "it holds 'alice', a name I already know"),
    ],
)
def test_a_name_prompt_answer_that_is_no_new_persons_name_is_refused(tmp_path: Path, answer: str, refusal: str) -> None:
    """At "Please write their name": a place or description with "the" is no person (the robot learns no
    rooms, and "lounge" must not become a person), and a name holding a known name ("bob jr") is not
    cut down to its unknown part ("Jr"); nothing is added, and the robot asks again."""
    ws = tmp_path / "ws"
    agent = at_name_prompt(ws, ("bring a coke to zara", "zara"))
    response = agent.respond(answer)
    assert refusal in response.text and isinstance(agent.pending, Augment)
    assert {e.identifier for e in KnowledgeBase(ws).entities("recipient")} == SHIPPED_ENTITIES["recipient"]
    assert agent.respond("Zara").text.startswith("Thank you, now I know Zara.")


def test_a_name_asked_for_and_not_learned_teaches_the_first_line_nothing(tmp_path: Path) -> None:
    """"bring a coffee to the boss": the robot takes "boss" for someone it does not know and asks for
    the name; the person answers with a known name ("Bobb", read as Bob). The boss may or may not be
    Bob: the first line's words for the person teach nothing, and no "Does 'boss' mean Bob?" is asked.
    (A description is weaker evidence of someone unknown than a name: it takes a third mention.)"""
    ws = tmp_path / "ws"
    agent = at_name_prompt(ws, ("bring a coffee to the boss", "the boss", "the boss"))
    assert agent.respond("Bobb").text.startswith("I already know Bob.")
    for _ in range(6):
        if agent.done:
            break
        agent.respond("yes")
    assert agent.done and agent.confirmed and agent.turns[-1]["request"] == "<delivery, coffee, bob>"
    assert all(t.get("action") != "word-check" for t in agent.turns)
    learned = read_learned(workspace_lexicon_dir(ws))
    assert learned.statements == () and learned.tentative == ()


@pytest.mark.parametrize("line", ["do not bring coffee to bob", "don't bring coffee to bob", "never bring coffee to bob"])
def test_a_request_said_with_a_negation_the_parse_leaves_out_is_not_reported_at_once(tmp_path: Path, line: str) -> None:
    """The reading of "do not bring coffee to bob" leaves out the negation: its values are weaker
    evidence, so the robot asks before it reports (it reported the coffee for Bob at once)."""
    agent = Agent(tmp_path / "ws", seed=0, params={"policy": "report"})
    agent.start()
    plain = Agent(tmp_path / "plain", seed=0, params={"policy": "report"})
    plain.start()
    assert plain.respond("bring coffee to bob").text == "I will bring the coffee to Bob. Is that right?"
    assert not agent.respond(line).text.startswith("I will bring the coffee to Bob.")
