"""The study report: the paper's Table 1, turns and success per condition, significance tests, a Likert chart.

:func:`study_report` reads a :class:`dialog.web.store.StudyStore` (or the same rows as plain
lists of dicts) and gives a :class:`StudyReport`:

* **Table 1** — the mean answer to each survey question (0 = strongly disagree .. 4 = strongly
  agree) per condition, with the number of surveys and the count of every answer;
* **dialogs** per condition, **turns** (user turns of the finished dialogs: mean and median) and
  the **success rate**: a dialog succeeds when its request was confirmed and, where the survey
  names the item and the recipient the person meant, the confirmed request has that item and
  that recipient (card id = KB identifier); a dialog that never ended is no success;
* **tests** of the first condition (the agent under study) against each other one, two-sided,
  flagged at the paper's 0.1 level (``p < 0.1``):

  - within-subject (every participant met every condition): the Wilcoxon signed-rank test on the
    participants' pairs for each question and for turns (``scipy.stats.wilcoxon``, zero
    differences dropped — ``zero_method="wilcox"`` — and tied differences given their mid-rank);
    success by McNemar's exact test (:func:`dialog.experiments.stats.mcnemar`);
  - between-subject: the Mann-Whitney U test (``scipy.stats.mannwhitneyu``, two-sided, ties
    given their mid-rank) for each question and for turns; success by Fisher's exact test
    (``scipy.stats.fisher_exact``).

  The rank tests are exact — the p-value counts all ``2^m`` sign assignments of the ``m``
  non-zero differences, or all ways to split the pooled values into the two groups — while that
  is at most :data:`EXACT_LIMIT` cases, and use the normal approximation (with tie correction)
  above. Too little data (fewer than 2 pairs, or 2 values per condition; no difference at all)
  gives the p-value ``None`` and the reason, never an error.

:meth:`StudyReport.to_json`, :meth:`~StudyReport.to_csv`, :meth:`~StudyReport.table` and
:meth:`~StudyReport.likert_png` render it; all work on an empty store ("no surveys yet").
"""

from __future__ import annotations

import csv
import io
import json
import math
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dialog.web.study import QUESTIONS, SCALE, StudyConfig

__all__ = [
    "ALPHA",
    "CSV_COLUMNS",
    "Comparison",
    "ConditionSummary",
    "EXACT_LIMIT",
    "Rating",
    "StudyReport",
    "session_success",
    "study_report",
]

#: The paper's significance level.
ALPHA = 0.1
#: The most sign assignments / splits an exact rank test enumerates (2^16: 16 untied pairs).
EXACT_LIMIT = 2**16
#: The columns of :meth:`StudyReport.to_csv`, one row per condition and measure.
CSV_COLUMNS: tuple[str, ...] = (
    "condition",     # the agent name
    "label",         # its display name
    "measure",       # q1..q4, turns or success
    "n",             # surveys (q1..q4), finished dialogs (turns) or dialogs (success)
    "mean",          # mean answer, mean turns, or the success rate
    "median",        # median answer / turns (empty for success)
    "compared_with", # the condition the test compares this one with (empty on the first condition's rows)
    "test",          # the test's name
    "method",        # exact or normal approximation
    "statistic",     # W (Wilcoxon: sum of the ranks of the positive differences), U of the first condition, ...
    "p_value",       # two-sided; empty when there was too little data
    "significant",   # p < 0.1
    "note",          # why the p-value is missing, or a remark
)
_MEASURES = ("q1", "q2", "q3", "q4", "turns", "success")
#: The fewest pairs (Wilcoxon) or values per condition (Mann-Whitney) a rank test is run on.
_MIN_SAMPLE = 2


@dataclass(frozen=True, slots=True)
class Rating:
    """The answers to one question in one condition.

    Attributes:
        question: ``"q1"`` .. ``"q4"``.
        n: surveys.
        mean, median: of the answers (``None`` without surveys).
        counts: how many answered 0, 1, .. 4.
    """

    question: str
    n: int
    mean: float | None
    median: float | None
    counts: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class ConditionSummary:
    """One condition (an agent) of the study.

    Attributes:
        condition, label: the agent's name and display name.
        dialogs: sessions started; finished: sessions that ended (``done``).
        surveys: surveys filled in.
        ratings: one :class:`Rating` per question.
        turns_mean, turns_median: user turns of the finished dialogs (``None`` without any).
        successes: successful dialogs (:func:`session_success`); success_rate: of all dialogs
            (``None`` without any).
    """

    condition: str
    label: str
    dialogs: int
    finished: int
    surveys: int
    ratings: tuple[Rating, ...]
    turns_mean: float | None
    turns_median: float | None
    successes: int
    success_rate: float | None


@dataclass(frozen=True, slots=True)
class Comparison:
    """A two-sided test of one measure between two conditions.

    Attributes:
        measure: ``"q1"`` .. ``"q4"``, ``"turns"`` or ``"success"``.
        a, b: the conditions compared (``a`` the agent under study).
        test: ``"Wilcoxon signed-rank"``, ``"Mann-Whitney U"``, ``"McNemar"`` or ``"Fisher exact"``.
        method: how the p-value was found (``"exact"``, ``"normal approximation"``).
        n: pairs (within) or dialogs/surveys in both groups (between).
        statistic: Wilcoxon's W+ (the rank sum of the positive differences a - b), U of ``a``,
            McNemar's count of pairs only ``a`` got right, Fisher's odds ratio; ``None`` untested.
        p_value: ``None`` when there is too little data (see ``note``).
        note: why there is no p-value, or a remark (e.g. the smallest p-value the pairs allow).
    """

    measure: str
    a: str
    b: str
    test: str
    method: str
    n: int
    statistic: float | None
    p_value: float | None
    note: str = ""

    @property
    def significant(self) -> bool:
        """``p < 0.1`` (the paper's level)."""
        return self.p_value is not None and self.p_value < ALPHA

    def to_json(self) -> dict[str, Any]:
        """The fields and ``significant`` as JSON values."""
        return {"measure": self.measure, "a": self.a, "b": self.b, "test": self.test, "method": self.method,
                "n": self.n, "statistic": self.statistic, "p_value": self.p_value,
                "significant": self.significant, "note": self.note}


def _count(n: int, word: str) -> str:
    """``1 pair``, ``2 pairs``."""
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _rounded(x: float | None, digits: int = 4) -> float | None:
    return None if x is None else round(float(x), digits)


@dataclass(frozen=True, slots=True)
class StudyReport:
    """What :func:`study_report` finds (see the module docstring).

    Attributes:
        preset, design: the study's (``preset`` ``None`` without a study config; ``design``
            inferred from the participants then).
        conditions, labels: the agent names compared, the first under study, and their display names.
        questions, scale: the survey statements and the answer labels.
        participants: participants stored; dialogs: the sessions counted; surveys: their surveys.
        left_out: sessions not counted (with a study: sessions without a participant, e.g. an
            experimenter trying the page; and sessions of agents that are no condition).
        summaries: one :class:`ConditionSummary` per condition.
        tests: one :class:`Comparison` per measure and condition other than the first.
        note: ``"no surveys yet"`` and the like, or ``""``.
    """

    preset: str | None
    design: str
    conditions: tuple[str, ...]
    labels: tuple[str, ...]
    questions: tuple[str, ...]
    scale: tuple[str, ...]
    participants: int
    dialogs: int
    surveys: int
    left_out: int
    summaries: tuple[ConditionSummary, ...]
    tests: tuple[Comparison, ...]
    note: str

    def summary(self, condition: str) -> ConditionSummary:
        """The summary of ``condition``.

        Raises:
            KeyError: for a condition the study does not compare.
        """
        for s in self.summaries:
            if s.condition == condition:
                return s
        raise KeyError(f"no condition {condition!r} (the study compares {', '.join(self.conditions) or 'none'})")

    def test(self, measure: str, b: str | None = None) -> Comparison:
        """The test of ``measure`` between the first condition and ``b`` (default: the second).

        Raises:
            KeyError: for an unknown measure or condition.
        """
        for t in self.tests:
            if t.measure == measure and (b is None or t.b == b):
                return t
        raise KeyError(f"no test of {measure!r}" + (f" against {b!r}" if b else ""))

    def to_json(self) -> dict[str, Any]:
        """The report as JSON values: ``{"preset", "design", "conditions", "labels", "questions", "scale",
        "alpha", "participants", "dialogs", "surveys", "left_out", "note", "table", "turns",
        "success", "tests"}`` where ``table[condition][q]`` is ``{"n", "mean", "median", "counts"}``,
        ``turns[condition]`` ``{"n", "mean", "median"}``, ``success[condition]``
        ``{"dialogs", "finished", "successes", "rate"}`` and ``tests`` a list of :meth:`Comparison.to_json`."""
        return {
            "preset": self.preset,
            "design": self.design,
            "conditions": list(self.conditions),
            "labels": dict(zip(self.conditions, self.labels)),
            "questions": [{"id": f"q{k}", "text": q} for k, q in enumerate(self.questions, 1)],
            "scale": list(self.scale),
            "alpha": ALPHA,
            "participants": self.participants,
            "dialogs": self.dialogs,
            "surveys": self.surveys,
            "left_out": self.left_out,
            "note": self.note,
            "table": {s.condition: {r.question: {"n": r.n, "mean": _rounded(r.mean), "median": r.median,
                                                 "counts": list(r.counts)} for r in s.ratings}
                      for s in self.summaries},
            "turns": {s.condition: {"n": s.finished, "mean": _rounded(s.turns_mean), "median": s.turns_median}
                      for s in self.summaries},
            "success": {s.condition: {"dialogs": s.dialogs, "finished": s.finished, "successes": s.successes,
                                      "rate": _rounded(s.success_rate)} for s in self.summaries},
            "tests": [t.to_json() for t in self.tests],
        }

    def csv_rows(self) -> list[dict[str, Any]]:
        """The rows of :meth:`to_csv` as dicts of :data:`CSV_COLUMNS`."""
        rows = []
        for k, s in enumerate(self.summaries):
            for measure in _MEASURES:
                if measure == "turns":
                    n, mean, median = s.finished, s.turns_mean, s.turns_median
                elif measure == "success":
                    n, mean, median = s.dialogs, s.success_rate, None
                else:
                    r = s.ratings[int(measure[1:]) - 1]
                    n, mean, median = r.n, r.mean, r.median
                test = next((t for t in self.tests if t.measure == measure and t.b == s.condition), None) if k else None
                rows.append({
                    "condition": s.condition, "label": s.label, "measure": measure, "n": n,
                    "mean": "" if mean is None else f"{mean:.4f}", "median": "" if median is None else f"{median:g}",
                    "compared_with": test.a if test else "", "test": test.test if test else "",
                    "method": test.method if test else "",
                    "statistic": "" if test is None or test.statistic is None else f"{test.statistic:g}",
                    "p_value": "" if test is None or test.p_value is None else f"{test.p_value:.6g}",
                    "significant": "" if test is None else str(test.significant).lower(),
                    "note": test.note if test else "",
                })
        return rows

    def to_csv(self, path: str | Path) -> Path:
        """Write :data:`CSV_COLUMNS` rows (one per condition and measure) to ``path``, atomically; return it.

        The test columns are on the rows of the conditions compared with the first one.
        """
        from grammars import atomic_write

        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=list(CSV_COLUMNS), lineterminator="\n")
        writer.writeheader()
        writer.writerows(self.csv_rows())
        target = Path(path)
        atomic_write(target, buffer.getvalue())
        return target

    def table(self) -> str:
        """The report as text: the study line, Table 1, dialogs/turns/success and the tests."""
        head = f"Study: {self.preset or 'no study config'} ({self.design}-subject"
        head += f": {' vs '.join(self.labels)})" if self.labels else ")"
        lines = [head + f", {_count(self.participants, 'participant')}, {_count(self.dialogs, 'dialog')}, "
                        f"{_count(self.surveys, 'survey')}"]
        if self.left_out:
            lines.append(f"({self.left_out} {'session' if self.left_out == 1 else 'sessions'} left out: no participant, "
                         "or an agent that is no condition)")
        if self.note:
            lines.append(f"Note: {self.note}")
        width = max([len(f"{s.label} (n={s.surveys})") for s in self.summaries] + [10])
        qs = [f"Q{k}" for k in range(1, len(self.questions) + 1)]
        lines += ["", f"Table 1: mean answer (0 = {self.scale[0]} .. {len(self.scale) - 1} = {self.scale[-1]})",
                  " " * width + "".join(f"{q:>8}" for q in qs)]
        for s in self.summaries:
            cells = "".join(f"{'–' if r.mean is None else f'{r.mean:.2f}':>8}" for r in s.ratings)
            lines.append(f"{s.label + f' (n={s.surveys})':<{width}}{cells}")
        lines += [f"  Q{k}: {q}" for k, q in enumerate(self.questions, 1)]
        lines += ["", f"{'':<{width}}{'dialogs':>9}{'finished':>10}{'turns mean':>12}{'median':>8}{'success':>9}"]
        for s in self.summaries:
            rate = "–" if s.success_rate is None else f"{s.success_rate:.2f}"
            mean = "–" if s.turns_mean is None else f"{s.turns_mean:.2f}"
            median = "–" if s.turns_median is None else f"{s.turns_median:g}"
            lines.append(f"{s.label:<{width}}{s.dialogs:>9}{s.finished:>10}{mean:>12}{median:>8}{rate:>9}")
        if self.tests:
            lines += ["", f"Tests (two-sided; * significant at {ALPHA:g}):"]
            for t in self.tests:
                name = t.measure.upper() if t.measure.startswith("q") else t.measure
                stat = "" if t.statistic is None else f" statistic {t.statistic:g},"
                p = "p –" if t.p_value is None else f"p = {t.p_value:.3g}{' *' if t.significant else ''}"
                why = f" ({t.note})" if t.note else ""
                lines.append(f"  {name:<8} {t.test}, {t.method}, n = {t.n},{stat} {p}{why}")
        return "\n".join(lines) + "\n"

    def answer_colors(self, question: int) -> list[tuple[float, float, float, float]]:
        """The RGBA colour of each answer 0 .. 4 of question ``question`` (0-based) in :meth:`likert_png`:
        red for the answer that speaks against the robot, green for the one that speaks for it, so
        for a negative statement (Q3 "frustrated", :func:`dialog.web.study.good_direction`) the
        scale runs green to red."""
        from matplotlib import colormaps

        from dialog.web.study import good_direction

        steps = max(len(self.scale) - 1, 1)
        shades = [0.08 + 0.84 * k / steps for k in range(len(self.scale))]
        if good_direction(self.questions[question]) < 0:
            shades.reverse()
        return [tuple(float(x) for x in colormaps["RdYlGn"](v)) for v in shades]  # type: ignore[misc]

    def likert_png(self, path: str | Path) -> Path:
        """Draw the answers as the paper's survey figure: per question and condition a horizontal bar of
        the shares of each answer 0 .. 4, stacked, labelled with the question and ``n``, the scale words
        in the legend, coloured by :meth:`answer_colors` (green where the answer is good for the robot);
        an empty study gives a figure that says "no surveys yet". Written atomically.
        """
        from dialog.experiments.plots import _pyplot, _save

        plt = _pyplot()
        rows = [(q, s) for q in range(len(self.questions)) for s in self.summaries]
        fig, ax = plt.subplots(figsize=(9.0, 1.2 + 0.42 * max(len(rows), 2)))
        palettes = [self.answer_colors(q) for q in range(len(self.questions))]
        if self.surveys == 0:
            ax.text(0.5, 0.5, "no surveys yet", ha="center", va="center", fontsize=14, transform=ax.transAxes)
            ax.set_axis_off()
        else:
            labels, ticks = [], []
            for row, (q, s) in enumerate(rows):
                y = row + 0.6 * q  # a gap between the questions' groups of bars
                r = s.ratings[q]
                left = 0.0
                for k, count in enumerate(r.counts):
                    share = 100.0 * count / r.n if r.n else 0.0
                    ax.barh(y, share, left=left, color=palettes[q][k], edgecolor="white",
                            label=f"{k} {self.scale[k]}" if row == 0 else None)
                    if share >= 8:
                        ax.text(left + share / 2, y, str(count), ha="center", va="center", fontsize=7)
                    left += share
                ticks.append(y)
                labels.append(f"Q{q + 1} {s.label} (n={r.n})")
            ax.set_yticks(ticks, labels, fontsize=8)
            ax.invert_yaxis()
            ax.set_xlim(0, 100)
            from dialog.web.study import good_direction

            flipped = [f"Q{k}" for k, q in enumerate(self.questions, 1) if good_direction(q) < 0]
            note = f"; green is the good answer ({', '.join(flipped)}: disagreeing is good, colours reversed)" if flipped else ""
            ax.set_xlabel(f"share of answers (%); the numbers in the bars are counts{note}", fontsize=8)
            ax.legend(ncols=len(self.scale), fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
        text = "; ".join(f"Q{k}: {q}" for k, q in enumerate(self.questions, 1))
        ax.set_title(f"Survey answers per question and condition\n{text}", fontsize=8, pad=24)
        target = Path(path)
        _save(fig, target)
        plt.close(fig)
        return target


# --------------------------------------------------------------------------- reading the rows


def _decoded(value: Any) -> Any:
    """A JSON column as stored (text) or as the store gives it (decoded)."""
    if isinstance(value, (str, bytes)):
        try:
            return json.loads(value)
        except ValueError:
            return None
    return value


def session_success(session: Mapping[str, Any], survey: Mapping[str, Any] | None = None) -> bool:
    """Whether a dialog succeeded: its request was confirmed and, where the survey names the item or
    the recipient the person meant (card ids), the request's item or recipient is that one.

    >>> s = {"done": 1, "confirmed": 1, "request": {"task": "delivery", "item": "coffee", "recipient": "nate"}}
    >>> session_success(s), session_success(s, {"intended_item": "latte", "intended_recipient": None})
    (True, False)
    """
    request = _decoded(session.get("request"))
    if not session.get("confirmed") or not isinstance(request, Mapping):
        return False
    if survey is not None:
        for column, key in (("intended_item", "item"), ("intended_recipient", "recipient")):
            meant = survey.get(column)
            if meant not in (None, "") and request.get(key) != meant:
                return False
    return True


def _rows(source: Any) -> tuple[list[dict[str, Any]], list[dict[str, Any]], list[dict[str, Any]]]:
    """``(sessions, surveys, participants)`` of a store or of a mapping of row lists."""
    if callable(getattr(source, "sessions", None)):
        participants = source.participants() if callable(getattr(source, "participants", None)) else []
        return list(source.sessions()), list(source.surveys()), list(participants)
    if isinstance(source, Mapping):
        return (list(source.get("sessions", []) or []), list(source.get("surveys", []) or []),
                list(source.get("participants", []) or []))
    raise TypeError(f"expected a StudyStore or a mapping of row lists, found {type(source).__name__}")


def _label(agent: str) -> str:
    try:
        from dialog.experiments.agents import get_agent

        return get_agent(agent).display
    except KeyError:
        return agent


def _median(values: Sequence[float]) -> float | None:
    return float(statistics.median(values)) if values else None


def _mean(values: Sequence[float]) -> float | None:
    return float(statistics.fmean(values)) if values else None


# --------------------------------------------------------------------------- the tests


def _wilcoxon(measure: str, a: str, b: str, pairs: Sequence[tuple[float, float]]) -> Comparison:
    name = "Wilcoxon signed-rank"
    if not pairs:
        return Comparison(measure, a, b, name, "–", 0, None, None, "no participant has values for both conditions yet")
    if len(pairs) < _MIN_SAMPLE:
        return Comparison(measure, a, b, name, "–", len(pairs), None, None,
                          f"only {len(pairs)} pair so far; the test needs at least {_MIN_SAMPLE}")
    untied = [(x, y) for x, y in pairs if x != y]
    m = len(untied)
    if m == 0:
        return Comparison(measure, a, b, name, "–", len(pairs), None, None,
                          f"all {len(pairs)} pairs are equal (no difference to test)")
    import numpy as np
    from scipy import stats

    xs = np.array([x for x, _ in pairs], dtype=float)
    ys = np.array([y for _, y in pairs], dtype=float)
    exact = 2**m <= EXACT_LIMIT
    method: Any = stats.PermutationMethod(n_resamples=np.inf) if exact else "asymptotic"
    result = stats.wilcoxon(xs, ys, zero_method="wilcox", alternative="two-sided", method=method)
    d = xs - ys
    d = d[d != 0]
    ranks = stats.rankdata(np.abs(d))
    w_plus = float(ranks[d > 0].sum())
    equal = len(pairs) - m
    note = f"{equal} equal {'pair' if equal == 1 else 'pairs'} dropped" if equal else ""
    smallest = 2.0 / 2**m
    if exact and smallest >= ALPHA:
        note = "; ".join(filter(None, [note, f"{m} untied {'pair' if m == 1 else 'pairs'}: p cannot fall below {smallest:.3g}"]))
    return Comparison(measure, a, b, name, "exact" if exact else "normal approximation", len(pairs), w_plus,
                      float(min(1.0, result.pvalue)), note)


def _mann_whitney(measure: str, a: str, b: str, xs: Sequence[float], ys: Sequence[float]) -> Comparison:
    name = "Mann-Whitney U"
    n = len(xs) + len(ys)
    if not xs or not ys:
        what = "finished dialogs" if measure == "turns" else "surveys"
        return Comparison(measure, a, b, name, "–", n, None, None, f"no {what} of {a if not xs else b} yet")
    if min(len(xs), len(ys)) < _MIN_SAMPLE:
        return Comparison(measure, a, b, name, "–", n, None, None,
                          f"only {min(len(xs), len(ys))} value for {a if len(xs) < _MIN_SAMPLE else b} so far; "
                          f"the test needs at least {_MIN_SAMPLE} per condition")
    if len(set(xs) | set(ys)) == 1:
        return Comparison(measure, a, b, name, "–", n, None, None, f"all {n} values are equal (no difference to test)")
    import numpy as np
    from scipy import stats

    exact = math.comb(n, len(xs)) <= EXACT_LIMIT
    method: Any = stats.PermutationMethod(n_resamples=np.inf) if exact else "asymptotic"
    result = stats.mannwhitneyu(np.asarray(xs, dtype=float), np.asarray(ys, dtype=float), alternative="two-sided",
                                method=method)
    return Comparison(measure, a, b, name, "exact" if exact else "normal approximation", n, float(result.statistic),
                      float(min(1.0, result.pvalue)))


def _mcnemar(a: str, b: str, pairs: Sequence[tuple[bool, bool]]) -> Comparison:
    if not pairs:
        return Comparison("success", a, b, "McNemar", "–", 0, None, None, "no participant has dialogs in both conditions yet")
    from dialog.experiments.stats import mcnemar

    t = mcnemar([x for x, _ in pairs], [y for _, y in pairs])
    note = f"{_count(t.only_a, 'pair')} only {a} succeeded, {t.only_b} only {b}"
    if t.only_a + t.only_b == 0:
        note = "no pair where only one condition succeeded"
    return Comparison("success", a, b, "McNemar", "exact", len(pairs), float(t.only_a), t.p_value, note)


def _fisher(a: str, b: str, xs: Sequence[bool], ys: Sequence[bool]) -> Comparison:
    n = len(xs) + len(ys)
    if not xs or not ys:
        return Comparison("success", a, b, "Fisher exact", "–", n, None, None, f"no dialogs of {a if not xs else b} yet")
    from scipy import stats

    table = [[sum(xs), len(xs) - sum(xs)], [sum(ys), len(ys) - sum(ys)]]
    result = stats.fisher_exact(table, alternative="two-sided")
    odds = float(result.statistic)
    return Comparison("success", a, b, "Fisher exact", "exact", n, None if math.isnan(odds) else odds,
                      float(min(1.0, result.pvalue)), f"{table[0][0]}/{len(xs)} against {table[1][0]}/{len(ys)}")


# --------------------------------------------------------------------------- the report


def _pick(sessions: Sequence[dict[str, Any]], surveyed: Mapping[str, Any]) -> dict[str, Any]:
    """A participant's session in one condition: the one with a survey, else the last finished, else the last."""
    for s in reversed(sessions):
        if s["id"] in surveyed:
            return s
    for s in reversed(sessions):
        if s.get("done"):
            return s
    return sessions[-1]


def study_report(source: Any, config: StudyConfig | None = None) -> StudyReport:
    """The report of a study's stored dialogs and surveys (see the module docstring).

    Args:
        source: a :class:`dialog.web.store.StudyStore`, or a mapping ``{"sessions": [...], "surveys":
            [...], "participants": [...]}`` of row dicts with the store's columns (JSON columns as
            text or decoded; ``store.export()`` is one).
        config: the study (:func:`dialog.web.study.load_study`): its design, conditions, questions.
            ``None`` (plain serve mode): every session counts, the conditions are the agents seen (the
            dual track first), the design is within-subject when some participant met two of them.

    Raises:
        TypeError: for a source that is neither.
    """
    sessions, surveys, participants = _rows(source)
    survey_of = {s["session"]: s for s in surveys}
    agents_seen = sorted({s["agent"] for s in sessions}, key=lambda a: (a != "dual-track", a))
    if config is not None:
        conditions = tuple(config.conditions)
        used = [s for s in sessions if s.get("participant") and s["agent"] in conditions]
        if not used and not participants:  # a study without participants yet: count what there is
            used = [s for s in sessions if s["agent"] in conditions]
        design, preset, questions, scale = config.design, config.preset, config.questions, config.scale
    else:
        conditions = tuple(agents_seen)
        used = list(sessions)
        met: dict[str, set[str]] = {}
        for s in sessions:
            if s.get("participant"):
                met.setdefault(s["participant"], set()).add(s["agent"])
        design = "within" if any(len(v) > 1 for v in met.values()) else "between"
        preset, questions, scale = None, QUESTIONS, SCALE
    used_ids = {s["id"] for s in used}
    used_surveys = [v for k, v in survey_of.items() if k in used_ids]
    by_condition: dict[str, list[dict[str, Any]]] = {c: [] for c in conditions}
    for s in used:
        by_condition[s["agent"]].append(s)
    n_q = len(questions)

    def answers(rows: Sequence[dict[str, Any]], q: int) -> list[int]:
        return [int(survey_of[s["id"]][f"q{q}"]) for s in rows
                if s["id"] in survey_of and survey_of[s["id"]].get(f"q{q}") is not None]

    def success(s: dict[str, Any]) -> bool:
        return session_success(s, survey_of.get(s["id"]))

    summaries = []
    for c in conditions:
        rows = by_condition[c]
        ratings = []
        for q in range(1, n_q + 1):
            values = answers(rows, q)
            counts = tuple(sum(1 for v in values if v == k) for k in range(len(scale)))
            ratings.append(Rating(f"q{q}", len(values), _mean(values), _median(values), counts))
        finished = [s for s in rows if s.get("done")]
        turns = [float(s.get("turns") or 0) for s in finished]
        wins = sum(1 for s in rows if success(s))
        summaries.append(ConditionSummary(
            c, _label(c), len(rows), len(finished), sum(1 for s in rows if s["id"] in survey_of), tuple(ratings),
            _mean(turns), _median(turns), wins, wins / len(rows) if rows else None,
        ))

    tests: list[Comparison] = []
    a = conditions[0] if conditions else None
    for b in conditions[1:]:
        assert a is not None
        if design == "within":
            per: dict[str, dict[str, list[dict[str, Any]]]] = {}
            for s in used:
                if s.get("participant"):
                    per.setdefault(s["participant"], {}).setdefault(s["agent"], []).append(s)
            both = [(p[a], p[b]) for _, p in sorted(per.items()) if a in p and b in p]
            chosen = [(_pick(x, survey_of), _pick(y, survey_of)) for x, y in both]
            for q in range(1, n_q + 1):
                pairs = [(float(survey_of[x["id"]][f"q{q}"]), float(survey_of[y["id"]][f"q{q}"]))
                         for x, y in chosen if x["id"] in survey_of and y["id"] in survey_of]
                tests.append(_wilcoxon(f"q{q}", a, b, pairs))
            tests.append(_wilcoxon("turns", a, b, [(float(x.get("turns") or 0), float(y.get("turns") or 0))
                                                    for x, y in chosen if x.get("done") and y.get("done")]))
            tests.append(_mcnemar(a, b, [(success(x), success(y)) for x, y in chosen]))
        else:
            ra, rb = by_condition[a], by_condition[b]
            for q in range(1, n_q + 1):
                tests.append(_mann_whitney(f"q{q}", a, b, [float(v) for v in answers(ra, q)],
                                           [float(v) for v in answers(rb, q)]))
            tests.append(_mann_whitney("turns", a, b, [float(s.get("turns") or 0) for s in ra if s.get("done")],
                                       [float(s.get("turns") or 0) for s in rb if s.get("done")]))
            tests.append(_fisher(a, b, [success(s) for s in ra], [success(s) for s in rb]))

    if not used:
        note = "no dialogs and no surveys yet"
    elif not used_surveys:
        note = "no surveys yet"
    else:
        note = ""
    return StudyReport(
        preset=preset, design=design, conditions=conditions, labels=tuple(_label(c) for c in conditions),
        questions=tuple(questions), scale=tuple(scale), participants=len(participants), dialogs=len(used),
        surveys=len(used_surveys), left_out=len(sessions) - len(used), summaries=tuple(summaries), tests=tuple(tests),
        note=note,
    )
