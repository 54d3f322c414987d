"""Transcripts of the real chat agent on the shipped domain, talking with a simulated person.

:func:`simulate_transcripts` runs dialogs of :class:`dialog.agent.Agent`, each on a fresh
workspace of the shipped domain (one policy cache shared by all, so a model is solved once),
with a :class:`ChatUser`: the language-level user of :mod:`dialog.experiments.simulate`
(:class:`~dialog.experiments.simulate.LanguageUser`: varied phrasings, dropped and swapped
words, misheard values, names the robot does not know) who also answers the agent's own
questions ("Is that right?", "Who are you?", "Is 'joe' another word for coffee?") and makes
typos. Each dialog's JSON-lines transcript is written to one directory, the input of
``ccgdialog model fit`` (:mod:`dialog.experiments.fit`).

Every draw comes from generators seeded by ``seed`` and the dialog's number; the policies are
solved with a fixed number of trials, so a run is the same on every machine.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from dialog.agent import AliasQuestion, ReportCheck, SpeakerQuestion, SpellingCheck, WordCheck
from dialog.experiments.simulate import Domain, Goal, GoalMix, LanguageUser, NoiseModel, sample_goal
from dialog.manager import Ask, Augment, Decision, Reword

__all__ = ["ChatUser", "add_typo", "simulate_transcripts"]


def add_typo(text: str, rng: np.random.Generator) -> str:
    """``text`` with one typing slip in one of its words of four letters or more: a letter left
    out, two neighbouring letters swapped, or a letter typed twice (the first letter is kept, as
    people seldom get it wrong). Text without such a word comes back as it was.

    >>> add_typo("bring a coffee to alice", np.random.default_rng(3)) != "bring a coffee to alice"
    True
    >>> add_typo("to a b", np.random.default_rng(3))
    'to a b'
    """
    words = text.split()
    long = [i for i, w in enumerate(words) if len(w) >= 4 and w.isalpha()]
    if not long:
        return text
    i = long[int(rng.integers(len(long)))]
    w = words[i]
    k = 1 + int(rng.integers(len(w) - 1))  # a position after the first letter
    slip = int(rng.integers(3))
    if slip == 0:
        w = w[:k] + w[k + 1 :]
    elif slip == 1 and k + 1 < len(w) and w[k] != w[k + 1]:
        w = w[:k] + w[k + 1] + w[k] + w[k + 2 :]
    else:
        w = w[: k + 1] + w[k:]
    words[i] = w
    return " ".join(words)


@dataclass(slots=True)
class ChatUser:
    """A person who wants ``goal`` and answers whatever the chat agent asks.

    Questions of the dialog (a full request, wh- and confirming questions) and name prompts are
    answered by a :class:`~dialog.experiments.simulate.LanguageUser` with ``noise`` (values misheard
    as other values of ``domain``); a wh- or confirming answer gets a typo with probability
    ``typo`` (names given at a name prompt never do). "Is that right?" gets a yes exactly when the
    report is the goal; "Who are you?" the goal's recipient; "Is 'joe' another word for coffee?"
    a no; a new word's question a yes when its value is the goal's.

    Raises:
        ValueError: for a ``typo`` outside [0, 1].
    """

    goal: Goal
    rng: np.random.Generator
    noise: NoiseModel = field(default_factory=NoiseModel)
    domain: Domain | None = None
    typo: float = 0.0
    words: LanguageUser = field(init=False)

    def __post_init__(self) -> None:
        if not 0.0 <= self.typo <= 1.0:
            raise ValueError(f"typo must be in [0, 1], found {self.typo}")
        self.words = LanguageUser(self.goal, self.rng, self.noise, self.domain)

    def answer(self, pending: Decision | SpeakerQuestion | ReportCheck | AliasQuestion | SpellingCheck | WordCheck | None) -> str:
        """The person's line in answer to the agent's ``pending`` question ("bye" to anything else)."""
        want = self.goal.request
        if isinstance(pending, ReportCheck):
            return "yes" if pending.request == want else "no"
        if isinstance(pending, SpeakerQuestion):
            return f"i am {want.recipient}"
        if isinstance(pending, AliasQuestion):
            return "no"
        if isinstance(pending, WordCheck):
            return "yes" if getattr(want, pending.slot, None) == pending.value else "no"
        if isinstance(pending, Augment):
            return self.words.say(pending)
        if isinstance(pending, (Ask, Reword)):
            line = self.words.say(pending)
            if self.typo and self.rng.random() < self.typo:
                line = add_typo(line, self.rng)
            return line
        return "bye"


def _shipped_domain(workspace: Path) -> Domain:
    """The shipped domain's items and people (rooms are left out: the user's phrases are for people)."""
    from dialog.growth import open_kb

    kb = open_kb(workspace)
    return Domain(tuple(sorted(kb.items())), tuple(sorted(kb.recipients())))


def simulate_transcripts(
    out: str | os.PathLike[str],
    dialogs: int,
    seed: int = 0,
    *,
    noise: NoiseModel | None = None,
    typo: float = 0.1,
    mix: GoalMix | None = None,
    solve_iterations: int = 8,
    max_lines: int = 40,
    progress: bool = True,
) -> tuple[Path, ...]:
    """Run ``dialogs`` dialogs of the chat agent on the shipped domain; write their transcripts to ``out``.

    Each dialog gets a fresh workspace of the shipped domain (what one dialog learns is not known to
    the next) and a :class:`ChatUser` whose goal is drawn from ``mix``; the transcripts are
    ``out/dialog-NNNN.jsonl``. The agent runs with its shipped settings, except that it learns no
    words (a fresh workspace would forget them) and solves each policy with ``solve_iterations``
    trials; a person who is still talking after ``max_lines`` lines leaves (the dialog ends
    unconfirmed).

    Args:
        out: the directory of the transcripts (created).
        dialogs: how many dialogs.
        seed: seeds the goals, the person's words and the agent's random observations.
        noise: the person's noise (default: the simulator's drops and swaps, 5% misheard values).
        typo: the probability of a typo in an answer to a question.
        mix: which goals lack an entity (default: half of them, item or recipient alike).
        progress: a bar of the dialogs on stderr.

    Returns:
        The transcript files, in order.

    Raises:
        ValueError: for a negative number of dialogs or a probability out of range.
    """
    from tqdm import tqdm

    from dialog.agent import Agent

    if dialogs < 0:
        raise ValueError(f"dialogs must be 0 or more, found {dialogs}")
    noise = noise if noise is not None else NoiseModel(mishear=0.05)
    mix = mix if mix is not None else GoalMix()
    target = Path(out)
    target.mkdir(parents=True, exist_ok=True)
    # The same dialogs on every run: no policy solved behind the person's back (background_solve off).
    params = {"learn_words": False, "solve_iterations": solve_iterations, "augment_solve_iterations": min(2, solve_iterations),
              "background_solve": False}
    written: list[Path] = []
    with tempfile.TemporaryDirectory(prefix="ccgdialog-transcripts-") as tmp:
        root = Path(tmp)
        shared = root / "policies"
        shared.mkdir()
        domain: Domain | None = None
        bar = tqdm(range(dialogs), desc="dialogs", unit="dialog", disable=not progress, file=sys.stderr)
        confirmed = 0
        for i in bar:
            ws = root / f"dialog-{i:04d}"
            ws.mkdir()
            os.symlink(shared, ws / "policies")
            if domain is None:
                domain = _shipped_domain(ws)
            goal_rng, user_rng = (np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(i, k))) for k in (0, 1))
            goal = sample_goal(domain, goal_rng, mix.unknown, mix.item, mix.both)
            user = ChatUser(goal, user_rng, noise, domain, typo)
            agent = Agent(ws, seed=int(np.random.SeedSequence(seed, spawn_key=(i, 2)).generate_state(1)[0]), params=params)
            agent.transcript_path = target / f"dialog-{i:04d}.jsonl"
            agent.start()
            response = None
            for _ in range(max_lines):
                response = agent.respond(user.answer(agent.pending))
                if response.done:
                    break
            if not agent.done:
                response = agent.abandon()
            confirmed += bool(response is not None and response.confirmed)
            bar.set_postfix(confirmed=confirmed, refresh=False)
            written.append(agent.transcript_path)
            shutil.rmtree(ws)
        bar.close()
    return tuple(written)

