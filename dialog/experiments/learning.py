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

From a file (:func:`run_from_file`, ``ccgdialog experiment learning --from FILE``): labelled
commands of our own (tests/data/learning_commands.tsv, read by :func:`read_commands`) in
phrasings the shipped grammar does not read. Each training command opens a dialog with the
agent (its shipped policy unless told otherwise) and a :class:`FileUser` who answers truthfully;
the agent learns after each confirmed dialog as it does in use. The test half's exact parses
(the best reading's request is the label) are read before and after, its dialogs run on copies
of the workspace that learn nothing, the learned statements are judged against the labels
(:func:`judge_statements`) and the development set is read before and after
(:class:`FileReport`, :func:`file_table`).
"""

from __future__ import annotations

import os
import random
import shutil
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ccgparse.logic import AtomicType, Constant
from dialog.errors import DialogError
from dialog.learning import learn_from_dialog, request_meaning
from kb.request import Request
from lexicon.format import Lexeme
from lexicon.grammar import Grammar, workspace_lexicon
from lexicon.learn import meaning_matches
from lexicon.reading import read_meaning

__all__ = [
    "COMMAND_COLUMNS",
    "Checkpoint",
    "CommandFileError",
    "DEV_SET",
    "DialogRecord",
    "DialogSummary",
    "FileReport",
    "FileUser",
    "JudgedStatement",
    "LabelledCommand",
    "RegressionCheck",
    "SimUser",
    "file_table",
    "judge_statements",
    "make_users",
    "plot",
    "read_commands",
    "read_request",
    "run_experiment",
    "run_from_file",
    "table",
]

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

    # turn for turn reproducible: a name learned is re-solved before the next line, never in the background
    agent = Agent(workspace, seed=seed, params={"background_solve": False, **params}, solve_progress=solve_progress)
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


# =========================================================================== from a file of our own commands
#
# ``ccgdialog experiment learning --from FILE``: labelled commands (tests/data/learning_commands.tsv) in
# phrasings the shipped grammar does not read. The training half opens confirmed dialogs with the agent,
# which learns after each as it always does; the test half measures exact parses before and after, and
# the learned statements are judged against the file's word labels.

#: The columns every command file has, in order; ``words``, ``kind`` and ``half`` may follow.
COMMAND_COLUMNS = ("text", "task", "item", "recipient")
_OPTIONAL_COLUMNS = ("words", "kind", "half")
HALVES = ("train", "test")
KINDS = ("new", "control")
#: Who the simulated user is when a command is for the speaker ("lug me a soda"); "Who are you?" gets it.
SPEAKER = "alice"


class CommandFileError(DialogError, ValueError):
    """A command file that cannot be read; the message is ``path:line: what was expected, what was found``."""


@dataclass(frozen=True, slots=True)
class LabelledCommand:
    """One row of a command file.

    Attributes:
        text: the command as typed.
        task, item, recipient: the request it asks for, ``"-"`` for none, recipient ``"me"`` for the speaker
            (the form :func:`read_request` gives).
        words: the new words of the line as ``(phrase, value)``: a verb's task or a name's entity.
        control: a phrasing the shipped grammar reads (kept to see that nothing breaks).
        half: ``"train"``, ``"test"`` or ``None`` (a file without the column, such as the development set).
        line: the row's line number in its file.
    """

    text: str
    task: str
    item: str
    recipient: str
    words: tuple[tuple[str, str], ...] = ()
    control: bool = False
    half: str | None = None
    line: int = 0

    @property
    def label(self) -> tuple[str, str, str]:
        """``(task, item, recipient)`` as in the file."""
        return (self.task, self.item, self.recipient)

    def request(self, speaker: str = SPEAKER) -> Request:
        """The request a dialog should end with (``me`` is ``speaker``).

        Raises:
            ValueError: the row has no task (an answer fragment of the development set).
        """
        if self.task == "-":
            raise ValueError(f"line {self.line}: {self.text!r} is no request (task '-')")
        recipient = speaker if self.recipient == "me" else self.recipient
        return Request(self.task, None if self.item == "-" else self.item, None if recipient == "-" else recipient)


def read_commands(path: str | os.PathLike[str]) -> tuple[LabelledCommand, ...]:
    """The rows of a command file: ``# comment`` lines, then a header, then one command a line, tab-separated.

    The header starts ``text task item recipient`` and may go on with ``words``, ``kind`` and ``half``
    (in that order; see tests/data/learning_commands.tsv); tests/data/commands.tsv, the development
    set, is a file of the four first columns.

    Raises:
        CommandFileError: a missing or unknown header, a row with the wrong number of fields, an empty
            field, a ``words`` label that is not ``phrase=value`` or names a phrase not in the text, an
            unknown ``kind`` or ``half``, or a command twice.
        OSError: the file cannot be read.
    """
    p = Path(path)
    lines = p.read_text(encoding="utf-8").splitlines()
    header: tuple[str, ...] | None = None
    out: list[LabelledCommand] = []
    seen: dict[str, int] = {}
    for number, line in enumerate(lines, start=1):
        if not line.strip() or line.startswith("#"):
            continue
        fields = tuple(line.split("\t"))
        where = f"{p}:{number}"
        if header is None:
            n = len(fields)
            if fields[:4] != COMMAND_COLUMNS or fields[4:] != _OPTIONAL_COLUMNS[: n - 4]:
                want = "\t".join(COMMAND_COLUMNS + _OPTIONAL_COLUMNS)
                raise CommandFileError(f"{where}: expected a header of {want!r} (the last three optional), found {line!r}")
            header = fields
            continue
        if len(fields) != len(header):
            raise CommandFileError(f"{where}: expected {len(header)} tab-separated fields, found {len(fields)}: {line!r}")
        if any(not f.strip() for f in fields):
            raise CommandFileError(f"{where}: a field is empty (write '-' for none): {line!r}")
        row = dict(zip(header, (f.strip() for f in fields)))
        text = row["text"]
        if text in seen:
            raise CommandFileError(f"{where}: {text!r} is already line {seen[text]}")
        seen[text] = number
        words = _read_words(row.get("words", "-"), text, where)
        kind = row.get("kind", "new")
        if kind not in KINDS:
            raise CommandFileError(f"{where}: expected kind {' or '.join(KINDS)}, found {kind!r}")
        half = row.get("half")
        if half is not None and half not in HALVES:
            raise CommandFileError(f"{where}: expected half {' or '.join(HALVES)}, found {half!r}")
        out.append(LabelledCommand(text, row["task"], row["item"], row["recipient"], words, kind == "control", half, number))
    if header is None:
        raise CommandFileError(f"{p}: no header line (expected {chr(9).join(COMMAND_COLUMNS)!r} first)")
    return tuple(out)


def _read_words(field_: str, text: str, where: str) -> tuple[tuple[str, str], ...]:
    if field_ == "-":
        return ()
    out = []
    tokens = f" {' '.join(text.lower().replace(',', ' ').split())} "
    for part in field_.split(";"):
        phrase, sep, value = (s.strip() for s in part.partition("="))
        if not sep or not phrase or not value:
            raise CommandFileError(f"{where}: expected words as phrase=value;..., found {part!r}")
        if f" {phrase} " not in tokens and f" {phrase}'" not in tokens:
            raise CommandFileError(f"{where}: the labelled phrase {phrase!r} is not in the text {text!r}")
        out.append((phrase, value))
    return tuple(out)


def read_request(grammar: Grammar, text: str) -> tuple[str, str, str]:
    """The request of ``text``'s best reading in ``grammar`` as ``(task, item, recipient)``.

    ``"-"`` for what the reading leaves open (all three when there is no reading), recipient ``"me"``
    when the reading names the speaker. The same reading as tests/test_lexicon_commands.py's.
    """
    best = grammar.parse(text).best
    if best is None:
        return ("-", "-", "-")
    m = read_meaning(best.semantics, grammar.hierarchy)
    return (m.task or "-", m.item or "-", m.recipient or ("me" if m.speaker else "-"))


@dataclass(frozen=True, slots=True)
class FileUser:
    """A simulated user who opens with a labelled command and answers truthfully in plain words.

    ``rooms``: the room identifiers (said "the kitchen", not "kitchen"). ``speaker``: who the user is.
    """

    command: LabelledCommand
    rooms: frozenset[str]
    speaker: str = SPEAKER

    @property
    def goal(self) -> Request:
        """The request the user wants."""
        return self.command.request(self.speaker)

    def _place(self, identifier: str) -> str:
        if self.command.recipient == "me" and identifier == self.speaker:
            return "me"
        words = identifier.replace("_", " ")
        return f"the {words}" if identifier in self.rooms else words

    def plain(self) -> str:
        """The request in the robot's own words ("bring a coffee to alice", "go to the kitchen")."""
        g = self.goal
        where = self._place(g.recipient) if g.recipient else ""
        if g.task == "delivery":
            item = f"{'an' if (g.item or 'x')[0] in 'aeiou' else 'a'} {g.item}" if g.item else "something"
            return f"bring {item} to {where}".strip() if where else f"bring {item}"
        if g.task == "guidance":
            return f"take me to {where}"
        return f"go to {where}"

    def answer(self, decision: Any) -> str:
        """The answer to the agent's pending question ``decision`` (``""`` for one it does not know).

        A word question (an object with ``words``, ``slot`` and ``value``: "Does 'scoot' mean go?") is
        answered yes exactly when the file labels that phrase with that value.
        """
        from dialog.agent import ReportCheck, SpeakerQuestion
        from dialog.manager import Ask, Augment, Reword

        g = self.goal
        if all(hasattr(decision, a) for a in ("words", "slot", "value")) and not isinstance(decision, Ask):
            words = decision.words
            phrase = words if isinstance(words, str) else " ".join(words)
            return "yes" if (phrase.lower(), str(decision.value)) in set(self.command.words) else "no"
        if isinstance(decision, ReportCheck):  # "Is that right?"
            return "yes" if decision.request == g else "no"
        if isinstance(decision, SpeakerQuestion):  # "Who are you?"
            return f"i am {self.speaker}"
        if isinstance(decision, Reword):
            return self.plain()
        if isinstance(decision, Augment):  # "What is its name?": the known one it is
            if decision.kind == "item":
                return f"it is {g.item}" if g.item else self.plain()
            return f"it is {self._place(g.recipient)}" if g.recipient else self.plain()
        if isinstance(decision, Ask):
            if decision.kind == "confirm":
                return "yes" if decision.value is not None and getattr(g, decision.slot, None) == decision.value else "no"
            if decision.slot == "item" and g.item:
                return f"{'an' if g.item[0] in 'aeiou' else 'a'} {g.item}"
            if decision.slot == "recipient" and g.recipient:
                return f"it is for {self._place(g.recipient)}" if g.task == "delivery" else f"to {self._place(g.recipient)}"
            return self.plain()
        return ""


@dataclass(frozen=True, slots=True)
class DialogRecord:
    """One dialog of the experiment: its command, how it ended and what the robot asked.

    ``outcome``: ``right`` (a confirmed request that is the label's), ``wrong`` (a confirmed request that
    is not) or ``unconfirmed`` (no report, or a report the user said no to at the end).
    """

    text: str
    outcome: str
    turns: int
    request: str | None
    word_questions: int
    word_yes: int


@dataclass(frozen=True, slots=True)
class DialogSummary:
    """The outcomes of a set of dialogs."""

    dialogs: int
    right: int
    wrong: int
    unconfirmed: int
    mean_turns: float | None
    word_questions: int
    word_yes: int

    @classmethod
    def of(cls, records: Sequence[DialogRecord]) -> DialogSummary:
        """Count ``records``."""
        n = len(records)
        return cls(
            n,
            sum(r.outcome == "right" for r in records),
            sum(r.outcome == "wrong" for r in records),
            sum(r.outcome == "unconfirmed" for r in records),
            round(sum(r.turns for r in records) / n, 3) if n else None,
            sum(r.word_questions for r in records),
            sum(r.word_yes for r in records),
        )


@dataclass(frozen=True, slots=True)
class JudgedStatement:
    """A learned statement and whether a label of the file says it: its words mean the constant it means.

    ``value``: the constant the statement means (a verb's task, a name's entity), ``None`` when it means
    no single one; ``type`` that constant's type. Right iff a label pairs the statement's words with
    that constant and, for a name, the type is the known entity's own (``canteen :: kitchen:pe`` is
    wrong: a room is ``ro``). ``status``: ``kept`` (in the lexicon) or ``tentative`` (waiting for evidence).
    """

    text: str
    phrase: str
    value: str | None
    type: str | None
    right: bool
    evidence: int
    status: str


@dataclass(frozen=True, slots=True)
class RegressionCheck:
    """The development set read before and after learning.

    ``worse``: commands read right before and not after, each with what it reads after.
    """

    rows: int
    right_before: int
    right_after: int
    worse: tuple[tuple[str, str], ...]
    better: int
    source: str


@dataclass(frozen=True, slots=True)
class FileReport:
    """Everything ``experiment learning --from FILE`` measures (see :func:`run_from_file`)."""

    source: str
    seed: int
    ask_words: bool
    policy: str
    train: int
    test: int
    accuracy_before: float
    accuracy_after: float
    right_before: int
    right_after: int
    train_accuracy_before: float
    train_accuracy_after: float
    dialogs: DialogSummary
    eval_before: DialogSummary | None
    eval_after: DialogSummary | None
    kept: tuple[JudgedStatement, ...]
    tentative: tuple[JudgedStatement, ...]
    precision_kept: float | None
    labels: int
    labels_learned: int
    regression: RegressionCheck | None
    test_rows: tuple[tuple[str, str, str, str], ...]
    dialog_records: tuple[DialogRecord, ...]
    eval_records: tuple[DialogRecord, ...]
    seconds: float

    @property
    def gain_share(self) -> float | None:
        """How much of the distance to 100% the test accuracy went: (after - before) / (1 - before)."""
        if self.accuracy_before >= 1.0:
            return None
        return round((self.accuracy_after - self.accuracy_before) / (1.0 - self.accuracy_before), 4)

    def to_json(self) -> dict[str, Any]:
        """The report as JSON-ready data (every field, and ``gain_share``)."""
        from dataclasses import asdict

        data = asdict(self)
        data["gain_share"] = self.gain_share
        return data


def _rooms(grammar: Grammar) -> frozenset[str]:
    return frozenset(lx.constants[0].name for lx in grammar.lexemes_of_type("ro"))


def _statement_meaning(statement: Any, grammar: Grammar) -> tuple[Constant, bool] | None:
    """The one constant a learned statement means, and whether it is a task: a lexeme's constant, or an
    entry's task, else its entity; ``None`` when there is no single one."""
    from ccgparse.logic import FunctionType, constants

    if isinstance(statement, Lexeme):
        return (statement.constants[0], False) if len(set(statement.constants)) == 1 else None
    semantics = getattr(statement, "semantics", None)
    if semantics is None:
        return None
    found = constants(semantics)
    task_type = AtomicType("ta")
    tasks: set[Constant] = set()
    for c in found:
        # An action makes a task of things (delivery:<it,<de,ta>>); a constant that takes a task as an
        # argument (mention:<ta,<th,ta>>) only carries one.
        t, takes_task = c.type, False
        while isinstance(t, FunctionType):
            takes_task = takes_task or grammar.hierarchy.is_subtype(t.arg, task_type)
            t = t.result
        if isinstance(c.type, FunctionType) and not takes_task and grammar.hierarchy.is_subtype(t, task_type):
            tasks.add(c)
    if tasks:
        return (next(iter(tasks)), True) if len(tasks) == 1 else None
    # An entity entry: the constants that name things; the placeholders (somewhere, something, me) do not count.
    entities = {c for c in found if isinstance(c.type, AtomicType) and c.type.name not in ("ud", "ui", "up", "sp")}
    return (next(iter(entities)), False) if len(entities) == 1 else None


def judge_statements(
    statements: Sequence[Any], labels: frozenset[tuple[str, str]], known: Grammar, status: str
) -> tuple[JudgedStatement, ...]:
    """Judge learned statements against ``labels`` (``(phrase, value)``); see :class:`JudgedStatement`.

    ``statements`` are :class:`lexicon.learn.LearnedStatement` or anything with ``statement`` (or itself a
    lexeme or entry), ``words`` and optionally ``evidence``; a verb entry means its task. ``known``: the
    grammar whose lexemes give each entity its own type (the shipped one).
    """
    types: dict[str, set[str]] = {}
    for lx in known.lexemes:
        if len(lx.constants) == 1:
            types.setdefault(lx.constants[0].name, set()).add(str(lx.constants[0].type))
    out = []
    for s in statements:
        statement = getattr(s, "statement", s)
        words = tuple(getattr(s, "words", None) or getattr(statement, "words", ()))
        phrase = " ".join(words)
        meant = _statement_meaning(statement, known)
        value = type_ = None
        right = False
        if meant is not None:
            constant, is_task = meant
            value, type_ = constant.name, str(constant.type)
            right = (phrase, value) in labels and (is_task or type_ in types.get(value, set()))
        out.append(JudgedStatement(str(statement), phrase, value, type_, right, int(getattr(s, "evidence", 0) or 0), status))
    return tuple(out)


def _dialog_record(workspace: Path, user: FileUser, seed: int, params: dict[str, Any], max_turns: int) -> DialogRecord:
    from dialog.agent import Agent

    agent = Agent(workspace, seed=seed, params={"background_solve": False, **params})  # reproducible, as above
    agent.start()
    response = agent.respond(user.command.text)
    turns, asked, yes = 1, 0, 0
    while not response.done and turns < max_turns:
        pending = agent.pending
        reply = user.answer(pending)
        if all(hasattr(pending, a) for a in ("words", "slot", "value")):
            asked += 1
            yes += reply == "yes"
        response = agent.respond(reply)
        turns += 1
    if not response.done:
        agent.abandon()
    request = response.request if response.done else None
    if request is None or not response.confirmed:
        outcome = "unconfirmed"
    else:
        outcome = "right" if request == user.goal else "wrong"
    return DialogRecord(user.command.text, outcome, turns, str(request) if request else None, asked, yes)


def _read_all(grammar: Grammar, rows: Sequence[LabelledCommand]) -> list[tuple[str, str, str]]:
    return [read_request(grammar, r.text) for r in rows]


def _eval_dialogs(ws: Path, root: Path, name: str, users: Sequence[FileUser], seed: int, params: dict[str, Any],
                  max_turns: int, bar: Any) -> tuple[DialogRecord, ...]:
    """Dialogs on a copy of ``ws`` with learning off: they teach the workspace nothing."""
    copy = root / name
    if ws.exists():
        shutil.copytree(ws, copy)
    quiet = {**params, "learn_words": False}
    try:
        out = []
        for i, user in enumerate(users):
            out.append(_dialog_record(copy, user, seed * 7_919 + 1_000_000 + i, quiet, max_turns))
            bar.update(1)
        return tuple(out)
    finally:
        shutil.rmtree(copy, ignore_errors=True)


#: The development set beside the tests, when the experiment runs from a source checkout.
DEV_SET = Path(__file__).resolve().parents[2] / "tests" / "data" / "commands.tsv"


def run_from_file(
    path: str | os.PathLike[str],
    *,
    seed: int = 0,
    ask_words: bool = True,
    policy: str | None = None,
    eval_dialogs: bool = True,
    dev_set: str | os.PathLike[str] | None = DEV_SET,
    max_turns: int = 20,
    workspace: str | os.PathLike[str] | None = None,
    progress: bool = True,
) -> FileReport:
    """Learn from confirmed dialogs on the file's training half; measure the test half before and after.

    In a fresh workspace (``workspace/robot`` if given, kept; else a temporary one): read the test half
    (exact parse: the best reading's request is the label), optionally run its dialogs on a copy of the
    workspace without learning; then one dialog per training command with a :class:`FileUser`, the agent
    learning after each as it does in use; then read the test half again (and its dialogs again, on a
    copy), judge the learned statements against the labels, and read the development set ``dev_set``
    before and after (``None``: no regression check).

    ``ask_words`` sets the agent's ``ask_new_words`` parameter (the word question "I did not know
    'scoot'. Does it mean go?"); ``policy`` its ``policy`` (``None``: the shipped solved policy, as in chat).
    Dialogs are seeded from ``seed``; the run repeats exactly.

    Raises:
        CommandFileError: the file cannot be read, or has no ``half`` column or an empty half.
    """
    import time

    from tqdm import tqdm

    from lexicon.grammar import workspace_lexicon_dir
    from lexicon.learn import read_learned

    started = time.monotonic()
    rows = read_commands(path)
    train = [r for r in rows if r.half == "train"]
    test = [r for r in rows if r.half == "test"]
    if not train or not test:
        raise CommandFileError(f"{path}: expected rows in both halves (a 'half' column of train and test), "
                               f"found {len(train)} train and {len(test)} test")
    dev = read_commands(dev_set) if dev_set is not None and Path(dev_set).is_file() else None
    params: dict[str, Any] = {}
    if policy is not None:
        params["policy"] = policy
    params["ask_new_words"] = ask_words
    owned = workspace is None
    root = Path(tempfile.mkdtemp(prefix="ccgdialog-learning-")) if workspace is None else Path(workspace)
    ws = root / "robot"
    try:
        before = workspace_lexicon(ws)
        rooms = _rooms(before)
        train_users = [FileUser(r, rooms) for r in train]
        test_users = [FileUser(r, rooms) for r in test]
        test_before = _read_all(before, test)
        train_before = _read_all(before, train)
        dev_before = _read_all(before, dev) if dev else []
        total = len(train) + (2 * len(test) if eval_dialogs else 0)
        bar = tqdm(total=total, desc="dialogs", disable=not progress, file=sys.stderr)
        eval_before = _eval_dialogs(ws, root, "eval-before", test_users, seed, params, max_turns, bar) if eval_dialogs else ()
        records = []
        for i, user in enumerate(train_users):
            records.append(_dialog_record(ws, user, seed * 100_003 + i, params, max_turns))
            bar.update(1)
        eval_after = _eval_dialogs(ws, root, "eval-after", test_users, seed, params, max_turns, bar) if eval_dialogs else ()
        bar.close()
        after = workspace_lexicon(ws)
        test_after = _read_all(after, test)
        train_after = _read_all(after, train)
        learned = read_learned(workspace_lexicon_dir(ws))
        labels = frozenset(w for r in rows for w in r.words)
        kept = judge_statements(learned.statements, labels, before, "kept")
        tentative = judge_statements(tuple(getattr(learned, "tentative", ()) or ()), labels, before, "tentative")
        regression = None
        if dev:
            dev_after = _read_all(after, dev)
            worse = tuple((r.text, " ".join(a)) for r, b, a in zip(dev, dev_before, dev_after) if b == r.label and a != r.label)
            better = sum(b != r.label and a == r.label for r, b, a in zip(dev, dev_before, dev_after))
            regression = RegressionCheck(len(dev), sum(b == r.label for r, b in zip(dev, dev_before)),
                                         sum(a == r.label for r, a in zip(dev, dev_after)), worse, better, str(dev_set))
        right_before = sum(g == r.label for r, g in zip(test, test_before))
        right_after = sum(g == r.label for r, g in zip(test, test_after))
        return FileReport(
            source=str(path),
            seed=seed,
            ask_words=ask_words,
            policy=policy or "shipped",
            train=len(train),
            test=len(test),
            accuracy_before=round(right_before / len(test), 4),
            accuracy_after=round(right_after / len(test), 4),
            right_before=right_before,
            right_after=right_after,
            train_accuracy_before=round(sum(g == r.label for r, g in zip(train, train_before)) / len(train), 4),
            train_accuracy_after=round(sum(g == r.label for r, g in zip(train, train_after)) / len(train), 4),
            dialogs=DialogSummary.of(records),
            eval_before=DialogSummary.of(eval_before) if eval_dialogs else None,
            eval_after=DialogSummary.of(eval_after) if eval_dialogs else None,
            kept=kept,
            tentative=tentative,
            precision_kept=round(sum(s.right for s in kept) / len(kept), 4) if kept else None,
            labels=len(labels),
            labels_learned=len({(s.phrase, s.value) for s in kept if s.right}),
            regression=regression,
            test_rows=tuple((r.text, " ".join(r.label), " ".join(b), " ".join(a)) for r, b, a in zip(test, test_before, test_after)),
            dialog_records=tuple(records),
            eval_records=tuple(eval_after),
            seconds=round(time.monotonic() - started, 1),
        )
    finally:
        if owned:
            shutil.rmtree(root, ignore_errors=True)


def file_table(report: FileReport) -> str:
    """The report as a Markdown table and a few lines (what docs/learning.md shows)."""

    def pct(x: float | None) -> str:
        return "-" if x is None else f"{x:.3f}"

    def dialogs(s: DialogSummary | None) -> str:
        if s is None or not s.dialogs:
            return "-"
        return f"{s.right} right, {s.wrong} wrong, {s.unconfirmed} unconfirmed; {s.mean_turns:.2f} turns"

    d = report.dialogs
    lines = [
        "| measure | before | after |",
        "|---|---:|---:|",
        f"| test half: exact parses ({report.test} commands) | {report.right_before} ({pct(report.accuracy_before)}) "
        f"| {report.right_after} ({pct(report.accuracy_after)}) |",
        f"| training half: exact parses ({report.train} commands) | {pct(report.train_accuracy_before)} "
        f"| {pct(report.train_accuracy_after)} |",
        f"| test half: dialogs (no learning) | {dialogs(report.eval_before)} | {dialogs(report.eval_after)} |",
    ]
    if report.regression is not None:
        g = report.regression
        lines.append(f"| development set: exact parses ({g.rows} commands) | {g.right_before} | {g.right_after} |")
    gain = report.gain_share
    lines += [
        "",
        f"- gain: {'-' if gain is None else f'{gain:.2f}'} of the distance to 100% on the test half",
        f"- training dialogs: {d.dialogs}: {d.right} right, {d.wrong} wrong, {d.unconfirmed} unconfirmed, "
        f"{d.mean_turns if d.mean_turns is not None else '-'} user turns on average; word questions {d.word_questions} "
        f"(yes {d.word_yes})",
        f"- statements kept: {len(report.kept)}, right by the labels: {sum(s.right for s in report.kept)} "
        f"(precision {pct(report.precision_kept)}); tentative: {len(report.tentative)} "
        f"(right {sum(s.right for s in report.tentative)})",
        f"- labelled words with a kept right statement: {report.labels_learned} of {report.labels}",
    ]
    if report.regression is not None:
        worse = report.regression.worse
        lines.append(f"- development set: {len(worse)} read worse after learning" + (": " + "; ".join(
            f"{t!r} now {a}" for t, a in worse) if worse else "") + f", {report.regression.better} better")
    wrong = [s for s in report.kept if not s.right]
    if wrong:
        lines.append("- kept statements no label says: " + "; ".join(f"`{s.text}`" for s in wrong))
    lines.append(f"- seed {report.seed}, policy {report.policy}, word question {'on' if report.ask_words else 'off'}, "
                 f"{report.seconds:.0f} s")
    return "\n".join(lines)
