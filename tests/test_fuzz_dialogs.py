"""A fuzzed dialog test: seeded language-level users who type as people do, and worse.

Each user wants one request of the default domain (sometimes with an item or a person the robot
does not know, sometimes both) and says it through typos, fillers, junk, refusals ("i don't
know"), answers to another slot than the one asked, "yes" to a wh-question, hostile names at the
name prompt, "help", and sudden endings ("bye", or just walking away). Dialogs run in a few
workspaces, many dialogs each, so whatever one dialog teaches the robot the next ones live with.

After every dialog: no exception came out of the agent, the KB and the lexicon of the workspace
load, no KB entity and no lexeme is named by a function word, filler, yes/no, refusal, greeting or
farewell, and a report is a request the KB holds. A user who stated a request of known words and
answered every question truthfully, with no junk, gets that request whenever the robot reports.

``FUZZ_DIALOGS`` (environment) sets the number of dialogs (default 75, in chunks of 25 the test
runner spreads over its workers; ``FUZZ_DIALOGS=5000`` for a long run); the policy is the
agent's "report" policy, so no dialog waits for the solver. Learning words from reported dialogs re-parses every stored pair and grows with
the workspace, so it is on in one chunk in ten (``LEARNING_EVERY``) and off in the others; names
are learned at the name prompt in every chunk.
"""

from __future__ import annotations

import os
import random
import re
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from ccgparse.tokenizer import tokenize
from dialog.agent import Agent, Response
from kb import KnowledgeBase, Request
from lexicon import workspace_lexicon

TOTAL = int(os.environ.get("FUZZ_DIALOGS", "75"))
CHUNK = 25
LEARNING_EVERY = 10
PARAMS = {"policy": "report"}

ITEMS = ("coffee", "coke", "hamburger", "sandwich", "apple")
PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
ROOMS = ("kitchen", "lab", "office", "conference room")
NEW_ITEMS = ("latte", "juice", "muffin", "tea", "bagel")
NEW_PEOPLE = ("priya", "nate", "dennis", "yuki", "omar")

#: Words that must never name an entity or be a lexeme of one.
NOT_NAMES = frozenset(
    "a an the to for of in on at and or but is it its it's this that yes no yeah yep nope ok okay sure "
    "please thanks thank you bye goodbye hello hi hey help quit stop cancel exit i me my we us "
    "know dont don't not idea whatever anything nothing maybe bring take get give go".split()
)

JUNK = ("asdf qwerty", "???", "", "lol", "hmm", "zzzz zzz", "1234", "the the the", "bring bring", "to to")
REFUSALS = ("i don't know", "not sure", "whatever", "no idea", "dunno", "anything")
FILLERS_BEFORE = ("", "", "hey robot ", "um ", "please ", "could you ", "can you please ", "robot, ")
FILLERS_AFTER = ("", "", " please", " thanks", " now", " asap")


def _typo(word: str, rng: random.Random) -> str:
    if len(word) < 5 or rng.random() > 0.15:
        return word
    i = rng.randrange(1, len(word) - 1)
    return word[:i] + word[i + 1 :]  # one letter dropped: "cofee"


@dataclass
class FuzzUser:
    """One seeded user: a goal, a way of talking, and the patience to keep at it."""

    rng: random.Random
    task: str
    item: str | None
    recipient: str
    careful: bool  # truthful, no junk, known words only
    turns: int = 0
    log: list[str] = field(default_factory=list)

    @classmethod
    def make(cls, seed: int) -> FuzzUser:
        rng = random.Random(seed)
        task = rng.choices(("delivery", "navigation", "guidance"), (0.7, 0.15, 0.15))[0]
        careful = rng.random() < 0.3
        unknown = 0.0 if careful else 0.35
        if task == "delivery":
            item: str | None = rng.choice(NEW_ITEMS) if rng.random() < unknown else rng.choice(ITEMS)
        else:
            item = None
        if rng.random() < 0.15 and not careful:
            recipient = rng.choice(ROOMS)
        else:
            recipient = rng.choice(NEW_PEOPLE) if rng.random() < unknown else rng.choice(PEOPLE)
        return cls(rng, task, item, recipient, careful)

    @property
    def known_goal(self) -> bool:
        return (self.item is None or self.item in ITEMS) and self.recipient in PEOPLE + ROOMS

    def _noisy(self, text: str) -> str:
        if self.careful:
            return text
        text = " ".join(_typo(w, self.rng) for w in text.split())
        return self.rng.choice(FILLERS_BEFORE) + text + self.rng.choice(FILLERS_AFTER)

    def _the(self, place: str) -> str:
        return f"the {place}" if place in ROOMS else place

    def first(self) -> str:
        r = self._the(self.recipient)
        if self.task == "delivery":
            frames = (f"bring a {self.item} to {r}", f"give {r} a {self.item}", f"take the {self.item} to {r}",
                      f"{r} needs a {self.item}", f"get {r} some {self.item}")
        elif self.task == "navigation":
            frames = (f"go to {r}", f"walk to {r}", f"head over to {r}")
        else:
            frames = (f"take me to {r}", f"guide me to {r}", f"show me the way to {r}")
        return self._noisy(self.rng.choice(frames))

    def _mess(self) -> str | None:
        """Now and then, something other than an answer."""
        if self.careful:
            return None
        roll = self.rng.random()
        if roll < 0.08:
            return self.rng.choice(JUNK)
        if roll < 0.14:
            return self.rng.choice(REFUSALS)
        if roll < 0.17:
            return "help"
        if roll < 0.22:
            return self.rng.choice(PEOPLE + ITEMS)  # an answer to some other question
        if roll < 0.26:
            return "yes"
        return None

    def answer(self, response: Response) -> str | None:
        """The next line, or None when the user walks away."""
        self.turns += 1
        if not self.careful and self.rng.random() < 0.02:
            return None
        if not self.careful and self.rng.random() < 0.02:
            return self.rng.choice(("bye", "cancel", "never mind", "stop"))
        action = response.action
        if action.startswith("augment-"):
            slot = action.split("-", 1)[1]
            name = self.item if slot == "item" else self.recipient
            if not self.careful and self.rng.random() < 0.3:
                return self.rng.choice(("yes", "no", "to", "please", "bye", "i don't know", "the", "asdf"))
            frame = self.rng.choice(("{}", "{}", "her name is {}", "it is called {}", "{} please", "it's {}"))
            return frame.format(name or "something")
        mess = self._mess()
        if mess is not None:
            return mess
        if action == "ask-speaker":
            return "i am alice"
        if action.startswith("ask-task") or action == "reword":
            return self.first()
        if action.startswith("ask-item"):
            return f"a {self.item}" if self.item else self.first()
        if action.startswith("ask-recipient"):
            return f"it is for {self._the(self.recipient)}"
        if action.startswith("confirm-"):
            parts = action.split("-", 2)
            slot, value = parts[1], parts[2]
            truth = {"task": self.task, "item": self.item or "", "recipient": self.recipient.replace(" ", "_")}[slot]
            return "yes" if value == truth else "no"
        # anything else ("Is that right?" after a report, a question this user does not know)
        return "yes"


def _check_workspace(ws: Path) -> None:
    kb = KnowledgeBase(ws)
    grammar = workspace_lexicon(ws)
    bad = [e.identifier for e in kb.entities() if e.identifier in NOT_NAMES]
    assert not bad, f"entities named by function words: {bad}"
    for lexeme in grammar.lexemes:
        words = " ".join(lexeme.words)
        assert words not in NOT_NAMES, f"lexeme named by a function word: {lexeme}"
        for c in lexeme.constants:
            assert c.name not in NOT_NAMES, f"lexeme constant named by a function word: {lexeme}"


def _run(ws: Path, seed: int, learn_words: bool = True) -> tuple[FuzzUser, Request | None]:
    user = FuzzUser.make(seed)
    agent = Agent(ws, seed=seed, params={**PARAMS, "learn_words": learn_words})
    user.log.append("robot: " + agent.start())
    line: str | None = user.first()
    response: Response | None = None
    for _ in range(40):
        if line is None:
            break
        user.log.append("you: " + line)
        response = agent.respond(line)
        user.log.append("robot: " + response.text)
        if response.done:
            break
        line = user.answer(response)
    return user, (response.request if response is not None and response.done else None)


@pytest.mark.parametrize("chunk", range(max(1, (TOTAL + CHUNK - 1) // CHUNK)))
def test_fuzzed_dialogs_never_crash_or_learn_junk(tmp_path: Path, chunk: int) -> None:
    """A chunk of seeded dialogs in one workspace: no exception, the workspace loads after each,
    nothing junk is learned, reports are valid requests, careful users with known goals are
    understood."""
    ws = tmp_path / "ws"
    seeds = range(chunk * CHUNK, min(TOTAL, (chunk + 1) * CHUNK))
    for seed in seeds:
        user, request = _run(ws, seed, learn_words=chunk % LEARNING_EVERY == 0)
        transcript = "\n".join(user.log)
        _check_workspace(ws)
        if request is not None:
            kb = KnowledgeBase(ws)
            assert kb.validate(request).valid, f"seed {seed}: invalid report {request}\n{transcript}"
            if user.careful and user.known_goal:
                want = Request(user.task, user.item, user.recipient.replace(" ", "_"))
                assert request == want, f"seed {seed}: reported {request}, wanted {want}\n{transcript}"


def test_the_fuzz_user_is_what_it_says() -> None:
    """The generator is seeded (same seed, same user) and mixes careful and messy users, unknown
    names and rooms."""
    a, b = FuzzUser.make(7), FuzzUser.make(7)
    assert (a.task, a.item, a.recipient, a.first()) == (b.task, b.item, b.recipient, b.first())
    users = [FuzzUser.make(s) for s in range(300)]
    assert any(u.careful for u in users) and any(not u.careful for u in users)
    assert any(u.item in NEW_ITEMS and u.recipient in NEW_PEOPLE for u in users)
    assert any(u.recipient in ROOMS for u in users)
    assert all(re.fullmatch(r"[a-z ]+", w) for w in NOT_NAMES if w not in ("it's", "don't"))
    assert all(tokenize(w) for w in NOT_NAMES)


_CHILD = """
import sys
sys.path.insert(0, {tests!r})
from pathlib import Path
import test_fuzz_dialogs as f
for seed in range({start}, {start} + 40):
    f._run(Path({ws!r}), seed, learn_words=True)
"""


@pytest.mark.parametrize("kill", range(8))
def test_a_dialog_killed_at_any_point_leaves_a_workspace_that_loads(tmp_path: Path, kill: int) -> None:
    """Fuzzed dialogs in a child process killed with SIGKILL after a seeded random time: the
    workspace's KB and lexicon still load, and hold nothing junk."""
    import signal
    import subprocess
    import sys
    import time

    ws = tmp_path / "ws"
    KnowledgeBase(ws)
    workspace_lexicon(ws)  # the workspace exists before the child starts writing to it
    code = _CHILD.format(tests=str(Path(__file__).parent), start=1000 + 40 * kill, ws=str(ws))
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    time.sleep(random.Random(kill).uniform(1.5, 6.0))
    child.send_signal(signal.SIGKILL)
    _, err = child.communicate(timeout=30)
    assert b"Traceback" not in err, err.decode(errors="replace")
    _check_workspace(ws)
