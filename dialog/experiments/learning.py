"""The learning experiment: simulated users with words the robot does not know, before and after learning.

Language-level simulated users want a request of the default domain and say it
in their own words: with probability ``p_own`` each of verb, item and person is
said with a word the shipped lexicon lacks (``ferry``/``haul``/``tote`` for
bring, ``java`` for coffee, ``soda`` for coke, ``the big boss`` for alice ...),
inside one of several sentence frames. Questions they answer plainly (the
robot's own words), as the demo user does.

One run: ``N_max`` learning dialogs in a fresh workspace; after each, the robot
learns at once (:func:`dialog.learning.learn_from_dialog`). At each checkpoint N
(default 0, 10, 50, 200) it measures, without learning,

- the parse accuracy on a held-out set of paraphrases (utterances never used
  for learning): the best reading has the user's request (``me`` counting for
  the user), and
- the mean number of user turns of ``eval_dialogs`` held-out dialogs with the
  agent (run in a copy of the workspace, so they teach nothing).

With ``dialogs="pairs"`` the learning dialogs are not run: each is the pair
(utterance, the user's request) directly, the confirmed request of an ideal
dialog (faster; dialog lengths are then still measured with the agent when
``eval_dialogs > 0``).

Everything is seeded (``random.Random(seed)`` for the users, agent seeds from it,
solver bounded by iterations), so a run repeats exactly.
"""

from __future__ import annotations

import random
import shutil
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dialog.learning import learn_from_dialog, request_meaning
from kb.request import Request
from lexicon.grammar import workspace_lexicon
from lexicon.learn import meaning_matches

__all__ = ["Checkpoint", "SimUser", "make_users", "plot", "run_experiment", "table"]

#: The user's own words for what the robot knows (none of them is in the shipped lexicon).
OWN_VERBS = ("ferry", "haul", "tote", "schlep")
OWN_GUIDE = ("usher", "chaperone", "conduct")
OWN_ITEMS = {"coffee": ("java", "cuppa"), "coke": ("soda", "pop"), "hamburger": ("patty",), "sandwich": ("sub",)}
OWN_PEOPLE = {"alice": "the big boss", "bob": "the new intern", "carol": "the chef", "dave": "the janitor"}
KNOWN_VERBS = ("bring", "deliver", "take", "get")
KNOWN_GUIDE = ("take", "guide")
ITEMS = ("coffee", "coke", "hamburger", "sandwich", "apple")
PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
#: Delivery frames: V verb, I item phrase, P person phrase.
FRAMES = ("{V} {I} to {P}", "{V} {I} for {P}", "please {V} {I} to {P}", "could you {V} {I} for {P}", "{V} {P} {I}", "can you {V} {I} to {P} please")
GUIDE_FRAMES = ("{V} me to {P}", "please {V} me to {P}", "could you {V} me to {P}")


@dataclass(frozen=True, slots=True)
class SimUser:
    """A simulated user: the request wanted and the first utterance in the user's words."""

    request: Request
    utterance: str

    def answer(self, decision: Any) -> str:
        """A plain answer (the robot's words) to the agent's pending decision."""
        from dialog.manager import Ask, Augment, Reword

        r = self.request
        if isinstance(decision, Reword):
            return plain(self).utterance
        # The lexicon has no words for task names, and a guidance has no item: to a question about
        # either, the user says the request plainly ("take me to dave"), as a person would.
        if isinstance(decision, Augment):
            value = r.recipient if decision.kind == "recipient" else r.item
            return f"it is {value}" if value else plain(self).utterance
        if isinstance(decision, Ask):
            if decision.kind == "ask":
                if decision.slot == "task" or (decision.slot == "item" and not r.item):
                    return plain(self).utterance
                if decision.slot == "item":
                    return f"a {r.item}"
                return f"it is for {r.recipient}"
            goal = getattr(r, decision.slot, None)
            return "yes" if goal is not None and decision.value == goal else "no"
        from dialog.agent import ReportCheck, SpeakerQuestion

        if isinstance(decision, ReportCheck):  # "Is that right?"
            return "yes" if decision.request == r else "no"
        if isinstance(decision, SpeakerQuestion):  # "Who are you?": the user is the one it is for
            return f"i am {r.recipient}"
        return ""


def _item_phrase(item: str, rng: random.Random, p_own: float) -> str:
    word = rng.choice(OWN_ITEMS[item]) if item in OWN_ITEMS and rng.random() < p_own else item
    det = rng.choice(("", "a ", "the "))
    if det == "a " and word[0] in "aeiou":
        det = "an "
    return det + word


def _person_phrase(person: str, rng: random.Random, p_own: float) -> str:
    return OWN_PEOPLE[person] if person in OWN_PEOPLE and rng.random() < p_own else person


def make_users(n: int, rng: random.Random, *, p_own: float = 0.7, p_guidance: float = 0.15) -> list[SimUser]:
    """``n`` simulated users drawn with ``rng`` (requests uniform over the default domain)."""
    users = []
    for _ in range(n):
        person = rng.choice(PEOPLE)
        if rng.random() < p_guidance:
            verb = rng.choice(OWN_GUIDE) if rng.random() < p_own else rng.choice(KNOWN_GUIDE)
            text = rng.choice(GUIDE_FRAMES).format(V=verb, P=_person_phrase(person, rng, p_own))
            users.append(SimUser(Request("guidance", None, person), text))
            continue
        item = rng.choice(ITEMS)
        verb = rng.choice(OWN_VERBS) if rng.random() < p_own else rng.choice(KNOWN_VERBS)
        frame = rng.choice(FRAMES)
        text = frame.format(V=verb, I=_item_phrase(item, rng, p_own), P=_person_phrase(person, rng, p_own))
        users.append(SimUser(Request("delivery", item, person), text))
    return users


@dataclass(frozen=True, slots=True)
class Checkpoint:
    """The measurements after ``n`` learning dialogs.

    ``reference_turns`` / ``reference_success``: the same held-out dialogs with each request said in
    the robot's own words ("bring a coffee to alice"), before learning; the floor learning aims at.
    ``wrong_pairs``: learning dialogs so far whose reported request was not the user's (learned anyway,
    as a robot cannot tell).
    """

    n: int
    accuracy: float
    held_out: int
    mean_turns: float | None
    eval_dialogs: int
    dialog_success: float | None
    learned_statements: int
    wrong_pairs: int
    reference_turns: float | None = None
    reference_success: float | None = None


def plain(user: SimUser) -> SimUser:
    """The same user saying the request in the robot's own words (the reference for dialog length)."""
    r = user.request
    text = f"take me to {r.recipient}" if r.task == "guidance" else f"bring a {r.item} to {r.recipient}"
    return SimUser(r, text)


def _dialog(workspace: Path, user: SimUser, seed: int, params: dict[str, Any],
            solve_progress: Any = None) -> tuple[int, Request | None, Path | None]:
    from dialog.agent import Agent

    agent = Agent(workspace, seed=seed, params=params, solve_progress=solve_progress)
    agent.start()
    response = agent.respond(user.utterance)
    turns = 1
    while not response.done:
        response = agent.respond(user.answer(agent.pending))
        turns += 1
    return turns, response.request, agent.transcript_path


def _accuracy(workspace: Path, users: Sequence[SimUser]) -> float:
    grammar = workspace_lexicon(workspace)
    right = 0
    for u in users:
        best = grammar.parse(u.utterance).best
        if best is not None and meaning_matches(best.semantics, request_meaning(u.request, grammar), grammar.hierarchy):
            right += 1
    return right / len(users) if users else 0.0


def run_experiment(
    *,
    seed: int = 0,
    checkpoints: Sequence[int] = (0, 10, 50, 200),
    held_out: int = 200,
    eval_dialogs: int = 30,
    dialogs: str = "agent",
    p_own: float = 0.7,
    solve_iterations: int = 8,
    workspace: Path | None = None,
    progress: bool = True,
) -> list[Checkpoint]:
    """Run the experiment (see the module docstring) and return one :class:`Checkpoint` per N.

    ``progress``: a bar of the learning dialogs on stderr and, when stderr is a terminal, one for a
    policy solve (the first dialog's when no cached or shipped policy fits).
    """
    from tqdm import tqdm

    from dialog.pomdp.progress import SolveBars

    if dialogs not in ("agent", "pairs"):
        raise ValueError(f"expected dialogs 'agent' or 'pairs', found {dialogs!r}")
    rng = random.Random(seed)
    n_max = max(checkpoints)
    train = make_users(n_max, rng, p_own=p_own)
    seen = {u.utterance for u in train}
    test: list[SimUser] = []
    while len(test) < held_out:
        (u,) = make_users(1, rng, p_own=p_own)
        if u.utterance not in seen:
            test.append(u)
    evals = [u for u in make_users(eval_dialogs * 4, rng, p_own=p_own) if u.utterance not in seen][:eval_dialogs]
    # The experiment learns explicitly after each training dialog (and never from evaluation ones).
    params = {"solve_iterations": solve_iterations, "learn_words": False}
    owned = workspace is None
    root = Path(tempfile.mkdtemp(prefix="ccgdialog-learning-")) if workspace is None else Path(workspace)
    ws = root / "robot"
    out: list[Checkpoint] = []
    wrong = 0
    reference: tuple[float, float] | None = None
    try:
        bar = tqdm(total=n_max, desc="learning dialogs", disable=not progress, file=sys.stderr)
        bars = SolveBars(sys.stderr, "auto" if progress else "none")
        solving = bars if bars.enabled else None
        done = 0
        for n in sorted(set(checkpoints)):
            while done < n:
                user = train[done]
                if dialogs == "agent":
                    _, request, transcript = _dialog(ws, user, seed * 100_003 + done, params, solving)
                else:
                    request, transcript = user.request, None
                if request is not None:
                    wrong += request != user.request
                    learn_from_dialog(ws, user.utterance, request, transcript)
                done += 1
                bar.update(1)
            accuracy = _accuracy(ws, test)
            turns: list[int] = []
            success = 0
            if eval_dialogs:
                copy = root / f"eval-{n}"
                if ws.exists():
                    shutil.copytree(ws, copy)
                for i, user in enumerate(evals):
                    t, request, _ = _dialog(copy, user, seed * 7_919 + 1_000_000 + i, params, solving)
                    turns.append(t)
                    success += request == user.request
                if reference is None:  # the same dialogs in the robot's own words, before any learning
                    ref = [_dialog(copy, plain(u), seed * 7_919 + 1_000_000 + i, params) for i, u in enumerate(evals)]
                    reference = (
                        round(sum(t for t, _, _ in ref) / len(ref), 3),
                        round(sum(r == u.request for (_, r, _), u in zip(ref, evals)) / len(ref), 4),
                    )
                shutil.rmtree(copy, ignore_errors=True)
            from lexicon.grammar import workspace_lexicon_dir
            from lexicon.learn import read_learned

            learned = len(read_learned(workspace_lexicon_dir(ws)).statements)
            out.append(
                Checkpoint(
                    n,
                    round(accuracy, 4),
                    len(test),
                    round(sum(turns) / len(turns), 3) if turns else None,
                    len(turns),
                    round(success / len(turns), 4) if turns else None,
                    learned,
                    wrong,
                    *(reference or (None, None)),
                )
            )
        bar.close()
    finally:
        if owned:
            shutil.rmtree(root, ignore_errors=True)
    return out


def table(rows: Sequence[Checkpoint]) -> str:
    """The checkpoints as a plain-text table."""
    lines = [
        f"{'N':>5}  {'parse acc.':>10}  {'held-out':>8}  {'mean turns':>10}  {'success':>7}  {'learned':>7}  {'wrong pairs':>11}"
    ]
    for r in rows:
        turns = f"{r.mean_turns:.2f}" if r.mean_turns is not None else "-"
        succ = f"{r.dialog_success:.2f}" if r.dialog_success is not None else "-"
        lines.append(
            f"{r.n:>5}  {r.accuracy:>10.3f}  {r.held_out:>8}  {turns:>10}  {succ:>7}  {r.learned_statements:>7}  {r.wrong_pairs:>11}"
        )
    ref = next((r for r in rows if r.reference_turns is not None), None)
    if ref is not None:
        lines.append(
            f"reference (same held-out dialogs in the robot's own words, no learning): "
            f"mean turns {ref.reference_turns:.2f}, success {ref.reference_success:.2f}"
        )
    return "\n".join(lines)


def plot(rows: Sequence[Checkpoint], path: Path, title: str) -> None:
    """Save the learning curve (accuracy and mean turns against N) as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ns = [r.n for r in rows]
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(ns, [r.accuracy for r in rows], "o-", color="tab:blue", label="held-out parse accuracy")
    ax.legend(loc="lower right", fontsize=8)
    ax.set_xlabel("learning dialogs N")
    ax.set_ylabel("parse accuracy", color="tab:blue")
    ax.set_ylim(0, 1.05)
    ax.set_xscale("symlog", linthresh=10)
    ax.set_xticks(ns)
    ax.set_xticklabels([str(n) for n in ns])
    if all(r.mean_turns is not None for r in rows):
        ax2 = ax.twinx()
        ax2.plot(ns, [r.mean_turns or 0.0 for r in rows], "s--", color="tab:red", label="mean dialog turns")
        ax2.set_ylabel("mean user turns per dialog", color="tab:red")
        ref = next((r.reference_turns for r in rows if r.reference_turns is not None), None)
        if ref is not None:
            ax2.axhline(ref, color="tab:red", linestyle=":", linewidth=1, label="turns in the robot's own words")
        ax2.legend(loc="upper center", fontsize=8)
        ax2.set_ylim(0, max(r.mean_turns or 0 for r in rows) * 1.2 + 0.5)
    ax.set_title(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
