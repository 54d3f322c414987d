"""Per-trial records and the paper's metrics, defined exactly (README, section "Experiments").

A :class:`TrialRecord` is what one simulated dialog leaves behind. Everything else
is a function of records:

* ``needed`` — the goal has an entity the robot's start KB lacks.
* **KB-update counts** per trial (:func:`update_counts`):
  ``TP`` = the goal's missing entities that were added to the KB (with their kinds);
  ``FP`` = 1 if the robot asked to add an entity of a kind it did not lack (or when no
  entity was missing) or added an entity that is not the goal's, else 0;
  ``FN`` = the goal's missing entities that were not added. A goal lacks one entity (TP +
  FN = 1) or, in the ``both`` mixes, its item and its recipient (TP + FN = 2).
  A trial can count TP and FP (first the wrong kind, then the right one).
  Precision = ΣTP / (ΣTP + ΣFP), recall = ΣTP / (ΣTP + ΣFN), F1 their harmonic mean,
  over the trials of a batch (0 when a denominator is 0).
* **kind-blind KB-update counts** per trial (:func:`kind_blind_counts`, the authors' experiment
  code's metric): the trial is positive when the goal lacked an entity (``needed``) and predicted
  positive when the robot decided to add an entity at any point, of whatever kind; ``TP`` = both,
  ``FP`` = added without need, ``FN`` = needed and never added (a dialog stopped by the turn cap
  without adding is one). ``f1_any``, ``precision_any``, ``recall_any`` are their micro ratios over
  the trials of a batch, as above.
* **accuracy** of the augmentation decision (:func:`accurate`): the first decision about
  the KB was right — no entity missing and never asked to add one, or one missing and
  the first request to add was for its kind.
* **update turn** (:func:`update_turn`): answered turns before the first request to add
  an entity (``None`` if there was none).
* **success** (:func:`success`): the reported request is the goal (so a missing entity
  was added) and no wrong entity entered the KB; the turn cap is a failure.
* **QA cost**: the sum of the magnitudes of the question costs (confirming 1.0,
  wh-question 1.5; the request to reword and the request for a name count as
  wh-questions), **dialog reward**: the undiscounted sum of rewards (minus the QA cost,
  plus the report's bonus or penalty, the penalty also at the turn cap), **turns**: the
  user's answers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = [
    "METRICS",
    "TrialRecord",
    "accurate",
    "batch_summary",
    "by_size_and_agent",
    "f1_score",
    "kind_blind_counts",
    "mean_std",
    "success",
    "summarize",
    "trial_record",
    "turn_cap_penalty",
    "update_counts",
    "update_turn",
]


@dataclass(frozen=True, slots=True)
class TrialRecord:
    """What one simulated dialog did.

    Attributes:
        agent, level: agent name and ``"observation"`` / ``"language"``.
        kb_size, n_items, n_recipients: the start domain (``|KB|`` counts the terminal).
        trial, batch: index of the trial within its size, and its batch.
        goal: the goal request as text.
        unknown_kind, unknown_name: the entity the start KB lacks (``None`` if none).
        decisions: ``(turn, kind)`` of every request to add an entity, in order.
        added: ``(kind, identifier)`` of every entity that entered the KB.
        report: the reported request as text (``None`` after the turn cap).
        report_correct: the report was the goal.
        stopped: the turn cap ended the dialog.
        turns: the user's answers.
        qa_cost: the sum of the question costs' magnitudes.
        reward: the undiscounted dialog reward.
        seconds: wall-clock time of the trial.
        confirms: the confirming questions the robot asked.
        plus_peak: the highest unknown marginal of ``b+`` (item or recipient) during the dialog,
            before any augmentation: how close the marginal test came to ``τ_b``.
    """

    agent: str
    level: str
    kb_size: int
    n_items: int
    n_recipients: int
    trial: int
    batch: int
    goal: str
    unknown_kind: str | None
    unknown_name: str | None
    decisions: tuple[tuple[int, str], ...]
    added: tuple[tuple[str, str], ...]
    report: str | None
    report_correct: bool
    stopped: bool
    turns: int
    qa_cost: float
    reward: float
    seconds: float = 0.0
    confirms: int = 0
    plus_peak: float = 0.0

    @property
    def needed(self) -> bool:
        """Whether the start KB lacked one of the goal's entities."""
        return self.unknown_kind is not None

    @property
    def missing(self) -> frozenset[tuple[str, str]]:
        """``(kind, name)`` of every entity the start KB lacked (two when ``unknown_kind`` is ``both``,
        whose ``unknown_name`` is ``item+recipient``)."""
        if self.unknown_kind is None or self.unknown_name is None:
            return frozenset()
        if self.unknown_kind == "both":
            item, _, recipient = self.unknown_name.partition("+")
            return frozenset({("item", item), ("recipient", recipient)})
        return frozenset({(self.unknown_kind, self.unknown_name)})

    def to_row(self) -> dict[str, Any]:
        """A flat dict for CSV: raw fields plus the derived metrics."""
        tp, fp, fn = update_counts(self)
        turn = update_turn(self)
        row = asdict(self)
        row["decisions"] = ";".join(f"{t}:{k}" for t, k in self.decisions)
        row["added"] = ";".join(f"{k}:{n}" for k, n in self.added)
        tp_any, fp_any, fn_any = kind_blind_counts(self)
        row.update(needed=self.needed, tp=tp, fp=fp, fn=fn, tp_any=tp_any, fp_any=fp_any, fn_any=fn_any, accurate=accurate(self), success=success(self),
                   update_turn="" if turn is None else turn)
        return row

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict (lists for tuples)."""
        d = asdict(self)
        d["decisions"] = [list(x) for x in self.decisions]
        d["added"] = [list(x) for x in self.added]
        return d

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> TrialRecord:
        """The inverse of :meth:`to_json`."""
        d = dict(d)
        d["decisions"] = tuple((int(t), str(k)) for t, k in d["decisions"])
        d["added"] = tuple((str(k), str(n)) for k, n in d["added"])
        return cls(**d)


def update_counts(r: TrialRecord) -> tuple[int, int, int]:
    """``(TP, FP, FN)`` of one trial's KB updates (see the module docstring): TP and FN count the
    missing entities added and not added (0 or 1 each, up to 2 for a goal lacking both), FP is 0 or 1.

    >>> base = dict(agent="a", level="observation", kb_size=17, n_items=4, n_recipients=4, trial=0, batch=0,
    ...             goal="g", report=None, report_correct=False, stopped=False, turns=3, qa_cost=3.0, reward=-3.0)
    >>> update_counts(TrialRecord(**base, unknown_kind="item", unknown_name="pop",
    ...                           decisions=((2, "item"),), added=(("item", "pop"),)))
    (1, 0, 0)
    """
    missing = r.missing
    kinds = {kind for kind, _ in missing}
    added = set(r.added)
    wrong_decision = any(kind not in kinds for _, kind in r.decisions)
    wrong_addition = any(entity not in missing for entity in added)
    tp = len(missing & added)
    fp = int(wrong_decision or wrong_addition)
    fn = len(missing - added)
    return tp, fp, fn


def kind_blind_counts(r: TrialRecord) -> tuple[int, int, int]:
    """``(TP, FP, FN)`` of one trial by the authors' experiment code's metric: needed against added at any
    point, the kind and the name not looked at; each 0 or 1.

    >>> base = dict(agent="a", level="observation", kb_size=17, n_items=4, n_recipients=4, trial=0, batch=0,
    ...             goal="g", report=None, report_correct=False, stopped=False, turns=3, qa_cost=3.0, reward=-3.0)
    >>> kind_blind_counts(TrialRecord(**base, unknown_kind="item", unknown_name="pop",
    ...                               decisions=((2, "recipient"),), added=(("recipient", "nate"),)))
    (1, 0, 0)
    """
    augmented = bool(r.decisions)
    return int(r.needed and augmented), int(augmented and not r.needed), int(r.needed and not augmented)


def accurate(r: TrialRecord) -> bool:
    """The first decision about the KB was right (see the module docstring)."""
    if not r.needed:
        return not r.decisions
    return bool(r.decisions) and r.decisions[0][1] in {kind for kind, _ in r.missing}


def update_turn(r: TrialRecord) -> int | None:
    """Answered turns before the first request to add an entity, ``None`` if none."""
    return r.decisions[0][0] if r.decisions else None


def success(r: TrialRecord) -> bool:
    """The report was the goal and no wrong entity entered the KB."""
    if r.stopped or not r.report_correct:
        return False
    return all(entity in r.missing for entity in r.added)


def f1_score(tp: float, fp: float, fn: float) -> tuple[float, float, float]:
    """``(precision, recall, F1)`` from counts; a 0/0 ratio is 0.

    >>> [round(x, 4) for x in f1_score(3, 1, 2)]
    [0.75, 0.6, 0.6667]
    """
    precision = tp / (tp + fp) if tp + fp > 0 else 0.0
    recall = tp / (tp + fn) if tp + fn > 0 else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return precision, recall, f1


#: The metrics of :func:`summarize`, in table order.
METRICS: tuple[str, ...] = (
    "f1", "precision", "recall", "f1_any", "precision_any", "recall_any", "accuracy", "success", "qa_cost", "reward",
    "turns", "update_turn", "trials",
)


def summarize(records: Sequence[TrialRecord]) -> dict[str, float]:
    """The metrics of a set of trials (one batch, usually).

    ``update_turn`` is the mean over trials with a request to add an entity (NaN if none);
    the rest are means or, for precision/recall/F1, ratios of summed counts.
    """
    if not records:
        return {m: math.nan for m in METRICS} | {"trials": 0.0}
    counts = np.array([update_counts(r) for r in records], dtype=float).sum(axis=0)
    precision, recall, f1 = f1_score(*counts)
    blind = np.array([kind_blind_counts(r) for r in records], dtype=float).sum(axis=0)
    precision_any, recall_any, f1_any = f1_score(*blind)
    turns = [t for r in records if (t := update_turn(r)) is not None]
    return {
        "f1": f1,
        "precision": precision,
        "recall": recall,
        "f1_any": f1_any,
        "precision_any": precision_any,
        "recall_any": recall_any,
        "accuracy": float(np.mean([accurate(r) for r in records])),
        "success": float(np.mean([success(r) for r in records])),
        "qa_cost": float(np.mean([r.qa_cost for r in records])),
        "reward": float(np.mean([r.reward for r in records])),
        "turns": float(np.mean([r.turns for r in records])),
        "update_turn": float(np.mean(turns)) if turns else math.nan,
        "trials": float(len(records)),
    }


def by_size_and_agent(records: Iterable[TrialRecord]) -> dict[tuple[int, str], list[TrialRecord]]:
    """The records grouped by ``(|KB|, agent)``, in the order they come."""
    out: dict[tuple[int, str], list[TrialRecord]] = {}
    for r in records:
        out.setdefault((r.kb_size, r.agent), []).append(r)
    return out


def batch_summary(records: Iterable[TrialRecord]) -> dict[int, dict[str, float]]:
    """:func:`summarize` per batch: ``{batch: metrics}``."""
    by: dict[int, list[TrialRecord]] = {}
    for r in records:
        by.setdefault(r.batch, []).append(r)
    return {b: summarize(rs) for b, rs in sorted(by.items())}


def mean_std(per_batch: Mapping[int, Mapping[str, float]], metric: str) -> tuple[float, float]:
    """Mean and (population) standard deviation of ``metric`` over batches, NaNs left out."""
    values = np.array([m[metric] for m in per_batch.values()], dtype=float)
    values = values[~np.isnan(values)]
    if values.size == 0:
        return math.nan, math.nan
    return float(values.mean()), float(values.std())


def turn_cap_penalty(turns: int, cap: int, penalty: float, log: Callable[[str], Any]) -> float | None:
    """At the head of each turn of a simulated dialog: the reward its end at the turn cap adds (the
    wrong-report ``penalty``) once ``turns`` answered turns have reached ``cap``, and the transcript
    line saying so (through ``log``); ``None`` while the dialog may go on. Shared by the runner's
    cycle and the authors' cycle, so a capped trial counts the same in both.

    >>> lines = []
    >>> turn_cap_penalty(29, 30, -30.0, lines.append), lines
    (None, [])
    >>> turn_cap_penalty(30, 30, -30.0, lines.append), lines
    (-30.0, ['turn cap 30 reached: penalty -30.0'])
    """
    if turns < cap:
        return None
    log(f"turn cap {cap} reached: penalty {penalty}")
    return penalty


def trial_record(
    spec: Any, config: Any, trial: int, goal: Any, shape: tuple[int, int], decisions: list[Any], added: list[Any],
    report: Any, correct: bool, stopped: bool, *, turns: int, cost: float, reward: float, began: float, confirms: int,
    plus_peak: float,
) -> TrialRecord:
    """The record of one finished trial (shared by this runner and the authors' cycle)."""
    n_items, n_recipients = shape
    return TrialRecord(
        agent=spec.name,
        level=config.level,
        kb_size=n_items * n_recipients + 1,
        n_items=n_items,
        n_recipients=n_recipients,
        trial=trial,
        batch=config.batch_of(trial),
        goal=str(goal.request),
        unknown_kind=goal.unknown_kind,
        unknown_name=goal.unknown_name,
        decisions=tuple(decisions),
        added=tuple(added),
        report=report,
        report_correct=correct,
        stopped=stopped,
        turns=turns,
        qa_cost=cost,
        reward=reward,
        seconds=time.perf_counter() - began,
        confirms=confirms,
        plus_peak=plus_peak,
    )
