"""Fitting the dialog's observation noise from the transcripts of confirmed dialogs.

The POMDPs of :mod:`dialog.model` take their observation noise as guesses (a wh-answer names
the true value with p(n), a yes or no is right with 0.8, an unknown entity is heard as ``ẑ``
with ``unknown_accuracy``). This module measures them in the agent's JSON-lines transcripts
(``WORKSPACE/transcripts/*.jsonl``, one object per turn), taking the request a person
confirmed as the truth, and writes the numbers as the ``fitted`` section of
``WORKSPACE/dialog.yaml`` (``ccgdialog model fit``).

**What is counted.** Only dialogs whose last line says ``"confirmed": true`` and has a
``request``. In each, every observation the dialog track was given on a turn that answered one
of the model's questions — the first request or a rewording (``reword``), a wh-question
(``ask-SLOT``), a confirming question (``confirm-SLOT-VALUE``) — except those of the slots whose
observation was a random draw on that turn (``random_slots``: no evidence). The answers to the
robot's other questions (a name prompt, "Is that right?" after a report, "Who are you?", "Is
'joe' another word for coffee?", a new word's question) are not part of the model and are left
out.

* A value observed for a wh-question's action (``ask-SLOT``; a full request gives one per slot,
  and "no, it is for bob" one for the recipient) is ``right`` when it is the true value,
  ``unknown`` when it is the unknown-entity observation ``ẑ`` (``SLOT-UNKNOWN``), else
  ``wrong``; it is counted under the truth being ``known`` or ``unknown`` to the robot at
  that turn. An entity learned in the dialog (an entry of ``kb_changes`` naming it; a new word
  for a known thing is not a new entity) was unknown on every turn up to and including the one
  that learned it. ``none`` (an absent slot) is not counted, nor is any value of a slot the
  true request lacks, nor a *weaker* ``ẑ`` (``SLOT-UNKNOWN (b+ only, weaker)``: an unknown word
  that cannot quite be a name — a description, a common noun, a slip in a known name — which the
  agent weighs down itself, :func:`dialog.observe.could_be_name`): the fitted ``unknown`` rates
  are those of unknown words that can be names.
* A ``yes`` or ``no`` to ``confirm-SLOT-VALUE`` is right when (VALUE is the true value) equals
  (the answer is yes); one accuracy for every slot.

**The estimator.** The outcomes of one condition (a slot with its truth known, or unknown, or
the yes/no answers) are a categorical draw with K outcomes (3 for a known truth: right, wrong,
unknown; 2 for an unknown one: unknown, wrong — it cannot be named right; 2 for yes/no). With
``smoothing`` pseudo-counts ``s`` per outcome (a symmetric Dirichlet prior, default ``s = 1``,
Laplace's rule) and ``c`` of ``n`` observations with an outcome, its estimate is the posterior
mean ``(c + s) / (n + K·s)`` — so the estimates of a condition sum to 1 — and its 95% interval
the equal-tailed interval of the posterior marginal ``Beta(c + s, n − c + (K − 1)·s)`` (a
Bayesian interval of the Jeffreys kind; with ``s = 1/2`` and two outcomes it is exactly
Jeffreys' interval). A condition with no observation is left out, never invented.

>>> lines = [
...     '{"turn": 0, "robot": "How can I help you?"}',
...     '{"turn": 1, "asked": "reword", "observations": [["ask-task", "task-delivery"], '
...     '["ask-item", "item-coke"], ["ask-recipient", "recipient-UNKNOWN (b+ only)"]]}',
...     '{"turn": 2, "asked": "augment-recipient", "kb_changes": [{"identifier": "nate", "kind": "recipient"}]}',
...     '{"turn": 3, "asked": "confirm-item-coffee", "observations": [["confirm-item-coffee", "no"]]}',
...     '{"turn": 4, "asked": "report-delivery-coke-nate", "request": "<delivery, coke, nate>", "confirmed": true}',
... ]
>>> counts = count_noise(parse_transcripts("\\n".join(lines)).dialogs)
>>> counts.count("item", "known", "right"), counts.count("recipient", "unknown", "unknown"), counts.yes_no_right
(1, 1, 1)
>>> fit = fit_noise(counts)
>>> fit.estimate("item", "known", "right").estimate     # (1 + 1) / (1 + 3)
0.5
>>> fit.yes_no_accuracy.estimate                        # (1 + 1) / (1 + 2)
0.6666666666666666
"""

from __future__ import annotations

import io
import json
import math
import os
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dialog.errors import ModelParamsError, TranscriptError
from dialog.model import SLOTS, UNKNOWN
from kb.request import Request

__all__ = [
    "CONDITIONS",
    "Estimate",
    "NoiseCounts",
    "NoiseFit",
    "OUTCOMES",
    "Transcript",
    "Transcripts",
    "Turn",
    "count_noise",
    "fit_noise",
    "parse_request",
    "parse_transcripts",
    "plot_noise_fit",
    "read_transcripts",
    "write_fitted",
]

#: The truth conditions of a slot: its true value was ``known`` to the robot at that turn, or not.
CONDITIONS: tuple[str, ...] = ("known", "unknown")

#: The outcomes of a wh-observation under each truth condition, in the order of the section.
OUTCOMES: Mapping[str, tuple[str, ...]] = {"known": ("right", "wrong", "unknown"), "unknown": ("unknown", "wrong")}

#: What the ``source`` line of the section says wrote it.
_WRITER = "ccgdialog model fit"

# The observation name of an unknown-entity observation given to b+ only ("recipient-UNKNOWN (b+ only)"),
# and of one the agent weighed down ("recipient-UNKNOWN (b+ only, weaker)": not counted).
_PLUS_ONLY = " (b+ only)"
_PLUS_ONLY_WEAKER = " (b+ only, weaker)"

_REQUEST = re.compile(r"<\s*([^,<>\s]+)\s*,\s*([^,<>\s]+)\s*,\s*([^,<>\s]+)\s*>")


# --------------------------------------------------------------------------- transcripts


@dataclass(frozen=True, slots=True)
class Turn:
    """One line of a transcript, the parts the fit reads.

    Attributes:
        number: the turn's number (``turn``); 0 is the robot's opening line.
        line: its line in the file (1-based).
        asked: the action the robot had asked (``ask-recipient``, ``reword``, ...), if any.
        observations: the ``(action, observation)`` pairs applied for the person's line.
        random_slots: the slots whose observation was a random draw (no evidence).
        learned: the identifiers of the entities learned at this turn (not new words for known things).
        request, confirmed: the line's ``request`` and ``confirmed`` (the last line of a dialog has them).
    """

    number: int
    line: int
    asked: str | None = None
    observations: tuple[tuple[str, str], ...] = ()
    random_slots: tuple[str, ...] = ()
    learned: tuple[str, ...] = ()
    request: Request | None = None
    confirmed: bool = False


@dataclass(frozen=True, slots=True)
class Transcript:
    """One dialog of a transcript file: its turns and how it ended (from its last line).

    Attributes:
        path: the file, ``line`` the line of its first turn.
        turns: the turns, in order.
        request: the request the dialog ended with (``None``: it ended without one).
        confirmed: whether the person confirmed it.
    """

    path: str
    line: int
    turns: tuple[Turn, ...]
    request: Request | None
    confirmed: bool

    @property
    def usable(self) -> bool:
        """Whether the fit counts this dialog: it ended confirmed with a request."""
        return self.confirmed and self.request is not None

    def learned_at(self) -> dict[str, int]:
        """The turn number at which each entity learned in the dialog was learned (its first)."""
        out: dict[str, int] = {}
        for turn in self.turns:
            for identifier in turn.learned:
                out.setdefault(identifier, turn.number)
        return out


@dataclass(frozen=True, slots=True)
class Transcripts:
    """The dialogs read from transcript files.

    Attributes:
        dialogs: every dialog read, confirmed or not, in file order.
        files: how many files were read.
        skipped: one ``path:line:col: why`` per malformed line left out (with ``skip_bad``).
    """

    dialogs: tuple[Transcript, ...] = ()
    files: int = 0
    skipped: tuple[str, ...] = ()

    @property
    def confirmed(self) -> tuple[Transcript, ...]:
        """The dialogs the fit counts (confirmed, with a request)."""
        return tuple(d for d in self.dialogs if d.usable)

    def __add__(self, other: Transcripts) -> Transcripts:
        return Transcripts(self.dialogs + other.dialogs, self.files + other.files, self.skipped + other.skipped)


def parse_request(text: str) -> Request:
    """The request of a transcript's ``request`` field (``str(Request)``; ``-`` for an absent slot).

    >>> parse_request("<navigation, -, kitchen>")
    Request(task='navigation', item=None, recipient='kitchen')

    Raises:
        ValueError: for text of another form.
    """
    match = _REQUEST.fullmatch(text.strip())
    if match is None:
        raise ValueError(f"expected a request like '<delivery, coke, carol>', found {text!r}")
    task, item, recipient = (None if v == "-" else v for v in match.groups())
    if task is None:
        raise ValueError(f"a request needs a task, found {text!r}")
    return Request(task, item, recipient)


def _bad(path: str, number: int, source: str, message: str, column: int = 1) -> TranscriptError:
    return TranscriptError(message, path, number, column, source)


def _strings(value: Any, what: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ValueError(f"{what} must be a list of strings, found {json.dumps(value)[:60]}")
    return tuple(value)


def _turn(entry: Mapping[str, Any], number: int) -> Turn:
    """The :class:`Turn` of one line's object; raises ``ValueError`` saying which field is wrong."""
    if "turn" not in entry:
        raise ValueError("expected a 'turn' number, found none")
    turn = entry["turn"]
    if not isinstance(turn, int) or isinstance(turn, bool) or turn < 0:
        raise ValueError(f"'turn' must be a number 0 or more, found {json.dumps(turn)}")
    asked = entry.get("asked")
    if asked is not None and not isinstance(asked, str):
        raise ValueError(f"'asked' must be an action name or null, found {json.dumps(asked)}")
    pairs = entry.get("observations") or []
    if not isinstance(pairs, list) or not all(
        isinstance(p, list) and len(p) == 2 and all(isinstance(x, str) for x in p) for p in pairs
    ):
        raise ValueError(f"'observations' must be a list of [action, observation] pairs, found {json.dumps(pairs)[:60]}")
    for action, observation in pairs:
        kind, _, slot = action.partition("-")
        if kind == "ask" and slot in SLOTS:
            _observed_value(slot, observation)  # raises for a value of another slot
    random_slots = _strings(entry.get("random_slots") or [], "'random_slots'")
    changes = entry.get("kb_changes") or []
    if not isinstance(changes, list) or not all(isinstance(c, Mapping) for c in changes):
        raise ValueError(f"'kb_changes' must be a list of objects, found {json.dumps(changes)[:60]}")
    learned = []
    for change in changes:
        identifier = change.get("identifier")
        if not isinstance(identifier, str) or not identifier:
            raise ValueError(f"a 'kb_changes' entry needs an 'identifier', found {json.dumps(change)[:60]}")
        if "alias" not in change:  # a new word for a known thing leaves the thing known
            learned.append(identifier)
    raw = entry.get("request")
    if raw is not None and not isinstance(raw, str):
        raise ValueError(f"'request' must be a string or null, found {json.dumps(raw)}")
    request = parse_request(raw) if raw is not None else None
    confirmed = entry.get("confirmed")
    if confirmed is not None and not isinstance(confirmed, bool):
        raise ValueError(f"'confirmed' must be true, false or null, found {json.dumps(confirmed)}")
    return Turn(turn, number, asked, tuple((a, z) for a, z in pairs), random_slots, tuple(learned), request, bool(confirmed))


def parse_transcripts(text: str, path: str | os.PathLike[str] = "<string>", *, skip_bad: bool = False) -> Transcripts:
    """The dialogs of one transcript's text (JSON lines; a line with ``"turn": 0`` starts a new
    dialog, so a file may hold several; blank lines are ignored).

    A dialog ends where the next starts or the text ends; its last line's ``request`` and
    ``confirmed`` say how it ended.

    Args:
        text: the file's text.
        path: the file, for the errors.
        skip_bad: leave a malformed line out (its message goes to :attr:`Transcripts.skipped`)
            instead of raising.

    Raises:
        TranscriptError: ``path:line:col: why`` for a line that is not a JSON object, has a
            field of the wrong form or an observation that does not fit its action (a recipient
            for ``ask-item``), unless ``skip_bad``.
    """
    where = os.fspath(path)
    dialogs: list[Transcript] = []
    skipped: list[str] = []
    current: list[Turn] = []

    def close() -> None:
        if current:
            last = current[-1]
            dialogs.append(Transcript(where, current[0].line, tuple(current), last.request, last.confirmed))
            current.clear()

    lines = text.splitlines()
    for number, source in enumerate(lines, 1):
        if not source.strip():
            continue
        try:
            entry = json.loads(source)
        except json.JSONDecodeError as exc:
            error = _bad(where, number, source, f"not valid JSON: {exc.msg}", exc.colno)
            if not skip_bad:
                raise error from None
            skipped.append(error.headline)
            continue
        try:
            if not isinstance(entry, dict):
                raise ValueError(f"expected a JSON object (one turn), found {type(entry).__name__}")
            turn = _turn(entry, number)
        except ValueError as exc:
            error = _bad(where, number, source, str(exc))
            if not skip_bad:
                raise error from None
            skipped.append(error.headline)
            continue
        if turn.number == 0:
            close()
        current.append(turn)
    close()
    return Transcripts(tuple(dialogs), 1, tuple(skipped))


def read_transcripts(paths: Iterable[str | os.PathLike[str]], *, skip_bad: bool = False, progress: bool = False) -> Transcripts:
    """The dialogs of transcript files; a directory stands for its ``*.jsonl`` files (sorted).

    ``progress``: a bar of the files on stderr when stderr is a terminal.

    Raises:
        TranscriptError: for a malformed line (see :func:`parse_transcripts`), a path that does not
            exist, or a file that is not UTF-8 text.
        OSError: for a file that cannot be read.
    """
    from tqdm import tqdm

    files: list[Path] = []
    for given in paths:
        p = Path(given)
        if p.is_dir():
            files += sorted(f for f in p.glob("*.jsonl") if f.is_file())
        elif p.exists():
            files.append(p)
        else:
            raise TranscriptError("no such file or directory", str(p))
    out = Transcripts()
    for f in tqdm(files, desc="reading transcripts", unit="file", disable=None if progress else True):
        try:
            text = f.read_text(encoding="utf-8")
        except UnicodeDecodeError as exc:
            raise TranscriptError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", str(f)) from None
        out = out + parse_transcripts(text, f, skip_bad=skip_bad)
    return out


# --------------------------------------------------------------------------- counting


@dataclass(frozen=True, slots=True)
class NoiseCounts:
    """How many slot observations had each outcome (see the module docstring).

    Attributes:
        dialogs: the confirmed dialogs counted.
        wh: ``(slot, truth, outcome, count)`` for every count above 0, sorted; ``truth`` is one of
            :data:`CONDITIONS`, ``outcome`` one of its :data:`OUTCOMES`.
        yes_no_right, yes_no_wrong: the yes/no answers to confirming questions that were right / wrong.

    Raises:
        ValueError: for a slot, truth, outcome or count that cannot be.
    """

    dialogs: int = 0
    wh: tuple[tuple[str, str, str, int], ...] = ()
    yes_no_right: int = 0
    yes_no_wrong: int = 0

    def __post_init__(self) -> None:
        for slot, truth, outcome, count in self.wh:
            if slot not in SLOTS or truth not in OUTCOMES or outcome not in OUTCOMES[truth]:
                raise ValueError(f"no such count: slot {slot!r}, truth {truth!r}, outcome {outcome!r}")
            if not isinstance(count, int) or count < 1:
                raise ValueError(f"a count must be a whole number above 0, found {count!r} for {slot}/{truth}/{outcome}")
        if len({(s, t, o) for s, t, o, _ in self.wh}) != len(self.wh):
            raise ValueError("a (slot, truth, outcome) is counted twice")
        for name in ("dialogs", "yes_no_right", "yes_no_wrong"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must not be negative, found {getattr(self, name)}")

    @classmethod
    def of(cls, dialogs: int, wh: Mapping[tuple[str, str, str], int], yes_no_right: int = 0, yes_no_wrong: int = 0) -> NoiseCounts:
        """Counts from a ``{(slot, truth, outcome): count}`` mapping (zero counts left out)."""
        rows = tuple(sorted((s, t, o, int(c)) for (s, t, o), c in wh.items() if c))
        return cls(dialogs, rows, yes_no_right, yes_no_wrong)

    def count(self, slot: str, truth: str, outcome: str) -> int:
        """How many observations of ``slot`` with its truth ``known``/``unknown`` had ``outcome``."""
        return next((c for s, t, o, c in self.wh if (s, t, o) == (slot, truth, outcome)), 0)

    def condition(self, slot: str, truth: str) -> int:
        """How many observations of ``slot`` were made with its truth ``known`` / ``unknown``."""
        return sum(c for s, t, _, c in self.wh if (s, t) == (slot, truth))

    @property
    def yes_no(self) -> int:
        """How many yes/no answers were counted."""
        return self.yes_no_right + self.yes_no_wrong

    @property
    def observations(self) -> int:
        """Every counted observation: wh-observations and yes/no answers."""
        return sum(c for *_, c in self.wh) + self.yes_no


def _question(asked: str | None) -> bool:
    """Whether a turn answered a question of the model (a full request, a wh- or confirming question)."""
    if asked is None or asked == "reword":
        return True
    kind, _, rest = asked.partition("-")
    if kind == "ask":
        return rest in SLOTS
    return kind == "confirm" and rest.partition("-")[0] in SLOTS


def _observed_value(action_slot: str, observation: str) -> str | None:
    """The value an ``ask-SLOT`` observation names (``UNKNOWN`` for ẑ); ``None`` for ``none``.

    Raises ``ValueError`` for an observation that is not a value of the action's slot."""
    for suffix in (_PLUS_ONLY, _PLUS_ONLY_WEAKER):
        if observation.endswith(suffix):
            observation = observation[: -len(suffix)]
            break
    name = observation
    if name == "none":
        return None
    slot, sep, value = name.partition("-")
    if not sep or not value or slot != action_slot:
        raise ValueError(f"observation {observation!r} is not a value of the {action_slot} asked with 'ask-{action_slot}'")
    return value


def _dialog_counts(dialog: Transcript, wh: dict[tuple[str, str, str], int], yes_no: list[int]) -> None:
    """Add the observations of one confirmed dialog to ``wh`` and ``yes_no`` (``[right, wrong]``)."""
    truth = dialog.request
    assert truth is not None
    learned_at = dialog.learned_at()

    def known(value: str, number: int) -> bool:
        return learned_at.get(value, -1) < number

    for turn in dialog.turns:
        if not _question(turn.asked):
            continue
        for action, observation in turn.observations:
            kind, _, rest = action.partition("-")
            if kind == "ask" and rest in SLOTS:
                slot = rest
                if slot in turn.random_slots or observation.endswith(_PLUS_ONLY_WEAKER):
                    continue
                value = _observed_value(slot, observation)  # checked when the line was read
                true_value = getattr(truth, slot)
                if value is None or true_value is None:
                    continue  # "none", or a value of a slot the request lacks: not in the fitted model
                condition = "known" if known(true_value, turn.number) else "unknown"
                if value == UNKNOWN:
                    outcome = "unknown"
                elif value == true_value:
                    # Named, so the model had it: counted as known even on the turn that learned it.
                    condition, outcome = "known", "right"
                else:
                    outcome = "wrong"
                key = (slot, condition, outcome)
                wh[key] = wh.get(key, 0) + 1
            elif kind == "confirm":
                slot, _, value = rest.partition("-")
                if slot not in SLOTS or not value or slot in turn.random_slots:
                    continue
                if observation not in ("yes", "no"):
                    continue  # "none": knowledge-track evidence only
                true_value = getattr(truth, slot)
                if value == UNKNOWN:
                    is_true = true_value is not None and not known(true_value, turn.number)
                else:
                    is_true = value == true_value
                yes_no[0 if is_true == (observation == "yes") else 1] += 1


def count_noise(dialogs: Iterable[Transcript]) -> NoiseCounts:
    """Count the outcomes of the slot observations of the confirmed dialogs among ``dialogs``."""
    wh: dict[tuple[str, str, str], int] = {}
    yes_no = [0, 0]
    n = 0
    for dialog in dialogs:
        if not dialog.usable:
            continue
        n += 1
        _dialog_counts(dialog, wh, yes_no)
    return NoiseCounts.of(n, wh, yes_no[0], yes_no[1])


# --------------------------------------------------------------------------- estimating


@dataclass(frozen=True, slots=True)
class Estimate:
    """One fitted probability: ``estimate`` in the 95% interval ``[low, high]``, from ``count``
    observations with that outcome."""

    estimate: float
    low: float
    high: float
    count: int

    def to_dict(self) -> dict[str, Any]:
        """``{estimate, low, high, count}``, the section's form."""
        return {"estimate": self.estimate, "low": self.low, "high": self.high, "count": self.count}


def _estimate(count: int, total: int, k: int, smoothing: float, level: float) -> Estimate:
    """The posterior mean and equal-tailed interval of one of ``k`` outcomes (see the module docstring)."""
    from scipy.special import betaincinv

    a = count + smoothing
    b = total - count + (k - 1) * smoothing
    tail = (1.0 - level) / 2.0
    low, high = (float(betaincinv(a, b, q)) for q in (tail, 1.0 - tail))
    return Estimate(a / (a + b), low, high, count)


@dataclass(frozen=True, slots=True)
class NoiseFit:
    """The fitted noise model: one :class:`Estimate` per outcome of every observed condition.

    Attributes:
        counts: what was counted.
        smoothing: pseudo-counts per outcome.
        yes_no_accuracy: P(a yes/no answer is right), ``None`` when no yes or no was counted.
        slots: ``(slot, truth, outcome, estimate)`` of every condition with observations, in the
            order of :data:`dialog.model.SLOTS`, :data:`CONDITIONS` and :data:`OUTCOMES`.
    """

    counts: NoiseCounts
    smoothing: float
    yes_no_accuracy: Estimate | None
    slots: tuple[tuple[str, str, str, Estimate], ...]

    def estimate(self, slot: str, truth: str, outcome: str) -> Estimate | None:
        """The estimate of ``outcome`` for ``slot`` with its truth ``known``/``unknown`` (``None``: not observed)."""
        return next((e for s, t, o, e in self.slots if (s, t, o) == (slot, truth, outcome)), None)

    @property
    def source(self) -> str:
        """What the section was fitted from, e.g. ``412 confirmed dialogs, 3,104 slot observations (ccgdialog model fit)``."""
        d, n = self.counts.dialogs, self.counts.observations
        return (f"{d:,} confirmed dialog{'' if d == 1 else 's'}, {n:,} slot observation{'' if n == 1 else 's'} "
                f"({_WRITER})")

    def to_section(self) -> dict[str, Any]:
        """The ``fitted`` section of ``dialog.yaml``: ``source``, ``dialogs``, ``smoothing``,
        ``yes_no_accuracy`` (when observed) and ``slots`` → slot → truth → outcome →
        ``{estimate, low, high, count}``; an unobserved condition is left out."""
        section: dict[str, Any] = {"source": self.source, "dialogs": self.counts.dialogs, "smoothing": float(self.smoothing)}
        if self.yes_no_accuracy is not None:
            section["yes_no_accuracy"] = self.yes_no_accuracy.to_dict()
        slots: dict[str, Any] = {}
        for slot, truth, outcome, e in self.slots:
            slots.setdefault(slot, {}).setdefault(truth, {})[outcome] = e.to_dict()
        section["slots"] = slots
        return section

    def rows(self) -> list[tuple[str, str, str, Estimate]]:
        """The table's rows: ``(slot, truth, outcome, estimate)``, the yes/no accuracy last as
        ``("yes/no", "-", "right", e)``."""
        out = list(self.slots)
        if self.yes_no_accuracy is not None:
            out.append(("yes/no", "-", "right", self.yes_no_accuracy))
        return out

    def table(self) -> str:
        """A table for people: slot, truth, outcome, estimate, 95% interval and count, one row each."""
        head = ("slot", "truth", "outcome", "estimate", "95% interval", "count", "of")
        body = []
        for slot, truth, outcome, e in self.rows():
            of = self.counts.yes_no if slot == "yes/no" else self.counts.condition(slot, truth)
            body.append((slot, truth, outcome, f"{e.estimate:.3f}", f"[{e.low:.3f}, {e.high:.3f}]", f"{e.count:,}", f"{of:,}"))
        widths = [max(len(r[i]) for r in (head, *body)) for i in range(len(head))]
        right = {3, 5, 6}

        def line(cells: Sequence[str]) -> str:
            return "  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(cells, widths))).rstrip()

        return "\n".join([line(head), *(line(r) for r in body)])


def fit_noise(counts: NoiseCounts, smoothing: float = 1.0, level: float = 0.95) -> NoiseFit:
    """Estimate every observed condition's outcome probabilities from ``counts`` (see the module docstring).

    Args:
        counts: what :func:`count_noise` counted.
        smoothing: pseudo-counts per outcome (a positive number; default 1).
        level: the intervals' probability (default 0.95).

    Raises:
        ValueError: for a smoothing that is not a positive number, or a level outside (0, 1).
    """
    if not isinstance(smoothing, (int, float)) or not math.isfinite(smoothing) or smoothing <= 0:
        raise ValueError(f"smoothing must be a positive number of pseudo-counts, found {smoothing!r}")
    if not 0.0 < level < 1.0:
        raise ValueError(f"level must be in (0, 1), found {level!r}")
    rows = []
    for slot in SLOTS:
        for truth in CONDITIONS:
            total = counts.condition(slot, truth)
            if total == 0:
                continue
            outcomes = OUTCOMES[truth]
            for outcome in outcomes:
                rows.append((slot, truth, outcome, _estimate(counts.count(slot, truth, outcome), total, len(outcomes), smoothing, level)))
    yes_no = _estimate(counts.yes_no_right, counts.yes_no, 2, smoothing, level) if counts.yes_no else None
    return NoiseFit(counts, float(smoothing), yes_no, tuple(rows))


# --------------------------------------------------------------------------- writing


def _dump(data: Any) -> str:
    import yaml

    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False, allow_unicode=True)


def _splice(text: str, section: Mapping[str, Any]) -> str | None:
    """``text`` with its top-level ``fitted:`` block replaced by (or, if it has none, followed by)
    ``section``, every other line kept as it was (comments included); ``None`` when the file's
    layout is not one of plain top-level keys at column 0."""
    block = _dump({"fitted": dict(section)})
    lines = text.splitlines(keepends=True)
    start = next((i for i, l in enumerate(lines) if re.match(r"fitted\s*:", l)), None)
    if start is None:
        head = text if not text or text.endswith("\n") else text + "\n"
        return head + ("\n" if head.strip() else "") + block
    end = start + 1
    while end < len(lines) and (not lines[end].strip() or lines[end][:1] in (" ", "\t")):
        end += 1
    while end > start + 1 and not lines[end - 1].strip():
        end -= 1  # the blank lines before the next section stay
    return "".join(lines[:start]) + block + "".join(lines[end:])


def write_fitted(workspace: str | os.PathLike[str], fit: NoiseFit) -> Path:
    """Write ``fit`` as the ``fitted`` section of ``WORKSPACE/dialog.yaml``; return the file's path.

    Every other section keeps its values. The file is changed in place where it can be (its other
    lines, comments included, stay as they were) and otherwise written again as plain YAML; either
    way atomically (:func:`grammars.atomic_write`), so a reader sees the old file or the new one.

    Raises:
        ModelParamsError: if the file is not valid YAML or not a mapping of sections.
        OSError: if it cannot be read or written.
    """
    import yaml

    from dialog._yaml import read_workspace_yaml_text, read_yaml
    from grammars import atomic_write

    path = Path(workspace) / "dialog.yaml"
    text = read_workspace_yaml_text(path, workspace, ModelParamsError) if path.exists() else ""
    data = read_yaml(text, str(path), ModelParamsError) if text.strip() else None
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ModelParamsError(f"{path}: expected a mapping of sections (pomdp, fitted, ...), found {type(data).__name__}")
    section = fit.to_section()
    wanted = {**data, "fitted": section}
    new = _splice(text, section)
    try:
        same = new is not None and yaml.safe_load(new) == wanted
    except yaml.YAMLError:
        same = False
    if new is None or not same:
        rest = {k: v for k, v in data.items() if k != "fitted"}
        new = (_dump(rest) if rest else "") + _dump({"fitted": section})
    atomic_write(path, new)
    return path


# --------------------------------------------------------------------------- figure


def plot_noise_fit(fit: NoiseFit, path: str | os.PathLike[str]) -> Path:
    """Write a PNG of ``fit``: per slot, one stacked bar per truth condition (known, unknown) of its
    outcome shares, with the counts; the yes/no accuracy as a last bar. Returns the path.

    Raises:
        OSError: if the file cannot be written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from grammars import atomic_write

    colours = {"right": "#4c9f70", "wrong": "#d1495b", "unknown": "#edae49"}
    panels = [s for s in SLOTS if any(r[0] == s for r in fit.slots)]
    extra = 1 if fit.yes_no_accuracy is not None else 0
    fig, axes = plt.subplots(1, max(len(panels) + extra, 1), figsize=(2.6 * max(len(panels) + extra, 1), 3.2), squeeze=False)
    for ax, slot in zip(axes[0], panels):
        truths = [t for t in CONDITIONS if fit.counts.condition(slot, t)]
        for x, truth in enumerate(truths):
            bottom = 0.0
            for outcome in OUTCOMES[truth]:
                e = fit.estimate(slot, truth, outcome)
                assert e is not None
                ax.bar(x, e.estimate, bottom=bottom, color=colours[outcome], width=0.6)
                bottom += e.estimate
            ax.text(x, 1.02, f"n={fit.counts.condition(slot, truth):,}", ha="center", fontsize=8)
        ax.set_xticks(range(len(truths)), [f"truth {t}" for t in truths], fontsize=8)
        ax.set_ylim(0, 1.12)
        ax.set_title(slot, fontsize=10)
    if extra:
        ax = axes[0][len(panels)]
        e = fit.yes_no_accuracy
        assert e is not None
        ax.bar(0, e.estimate, color=colours["right"], width=0.6)
        ax.bar(0, 1 - e.estimate, bottom=e.estimate, color=colours["wrong"], width=0.6)
        ax.errorbar(0, e.estimate, yerr=[[e.estimate - e.low], [e.high - e.estimate]], color="black", capsize=4)
        ax.text(0, 1.02, f"n={fit.counts.yes_no:,}", ha="center", fontsize=8)
        ax.set_xticks([0], ["yes / no"], fontsize=8)
        ax.set_ylim(0, 1.12)
        ax.set_title("confirmations", fontsize=10)
    handles = [plt.Rectangle((0, 0), 1, 1, color=colours[o]) for o in ("right", "wrong", "unknown")]
    fig.legend(handles, ["right", "wrong", "unknown (ẑ)"], loc="lower center", ncol=3, fontsize=8, frameon=False)
    fig.suptitle(fit.source, fontsize=9)
    fig.tight_layout(rect=(0, 0.08, 1, 0.95))
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120)
    plt.close(fig)
    target = Path(path)
    atomic_write(target, buf.getvalue())
    return target
