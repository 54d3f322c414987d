"""The parts of an experiment's summary that judge it: intervals, paired tests, the paper's ordering, and why.

:func:`summary_sections` gives the Markdown that :func:`dialog.experiments.runner.summary_markdown`
puts after its tables:

* **The paper's ordering** — one line per run: does the dual track's F1 lie above both
  baselines' at every ``|KB|`` (the paper's Table 3), and is each gap significant (the
  paired bootstrap interval of the F1 difference excludes 0)?
* **Paired comparisons** — the dual track against every other agent on the same trials:
  success rates with McNemar's exact p-value, the F1 difference with its 95% interval.
* **Why** — per agent and ``|KB|``: confirming questions per dialog, the highest unknown
  marginal ``b+`` reached before an augmentation (against ``τ_b`` in force), and the share
  of dialogs that asked to add an entity.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from dialog.experiments.metrics import TrialRecord, batch_summary, by_size_and_agent
from dialog.experiments.stats import PairedComparison, compare_agents, mean_interval
from dialog.manager import tau_b as paper_tau_b

__all__ = ["interval_text", "metric_interval", "ordering_verdict", "summary_sections"]

_BASELINES = ("baseline-1", "baseline-2")


def metric_interval(records: Sequence[TrialRecord], metric: str, level: float = 0.95) -> tuple[float, float]:
    """``(mean over batches, half width of its t-interval)`` of ``metric``."""
    per = batch_summary(records)
    return mean_interval([m[metric] for m in per.values()], level)


def interval_text(mean: float, half: float, digits: int = 2) -> str:
    """``0.95 ± 0.01`` (just the mean when the interval is unknown; ``–`` for no value)."""
    if math.isnan(mean):
        return "–"
    if math.isnan(half):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {half:.{max(digits, 2)}f}"


#: ``{(|KB|, other agent): the dual track against it}`` — the bootstraps are computed once per summary.
Comparisons = dict[tuple[int, str], PairedComparison]


def _comparisons(records: Sequence[TrialRecord], sizes: Sequence[int], others: Sequence[str], seed: int) -> Comparisons:
    out: Comparisons = {}
    for size in sizes:
        rs = [r for r in records if r.kb_size == size]
        for other in others:
            out[(size, other)] = compare_agents(rs, "dual-track", other, seed=seed)
    return out


def _identical(records: Sequence[TrialRecord], a: str, b: str) -> bool:
    """Whether agents ``a`` and ``b`` asked and added the same in every shared trial."""
    seen: dict[tuple[int, int, int], dict[str, tuple[object, ...]]] = {}
    for r in records:
        seen.setdefault((r.n_items, r.n_recipients, r.trial), {})[r.agent] = (r.decisions, r.added, r.report)
    pairs = [v for v in seen.values() if a in v and b in v]
    return bool(pairs) and all(v[a] == v[b] for v in pairs)


def ordering_verdict(records: Sequence[TrialRecord], sizes: Sequence[int], seed: int = 0,
                     comparisons: Comparisons | None = None) -> str:
    """One line: whether the dual track's F1 is above both baselines' at every size (and significantly).

    ``comparisons`` (the dual track against each baseline per size) are computed when not given.
    Empty when the run lacks the dual track or a baseline.
    """
    agents = {r.agent for r in records}
    if "dual-track" not in agents or not all(b in agents for b in _BASELINES):
        return ""
    if comparisons is None:
        comparisons = _comparisons(records, sizes, _BASELINES, seed)
    fails, weak = [], []
    for size in sizes:
        for b in _BASELINES:
            c = comparisons[(size, b)]
            same = [x for x in records if x.kb_size == size and x.agent in ("dual-track", b)]
            if c.f1.difference == 0 and _identical(same, "dual-track", b):
                fails.append(f"|KB| {size}: the dual track is identical to {b} trial by trial (the same additions in every dialog)")
            elif c.f1.difference <= 0:
                fails.append(f"|KB| {size}: dual track {c.f1.difference:+.2f} F1 against {b} "
                             f"(interval {c.f1.low:+.2f} .. {c.f1.high:+.2f})")
            elif not c.f1.significant:
                weak.append(f"|KB| {size} against {b} ({c.f1.difference:+.2f}, interval {c.f1.low:+.2f} .. {c.f1.high:+.2f})")
    if fails:
        return "The paper's ordering (the dual track's F1 above both baselines at each |KB|) does **not** hold: " + "; ".join(fails) + "."
    if weak:
        return ("The paper's ordering holds at every |KB|, but not significantly everywhere: " + "; ".join(weak) + ".")
    return "The paper's ordering (the dual track's F1 above both baselines at each |KB|) holds at every |KB|, each gap significant (paired bootstrap, 95%)."


def summary_sections(
    records: Sequence[TrialRecord],
    agents: Sequence[str],
    sizes: Sequence[int],
    label: Callable[[str], str],
    tau_b: float | None,
    seed: int = 0,
    tau_of: Callable[[int], float] | None = None,
) -> list[str]:
    """The Markdown lines of the ordering, the paired comparisons and the diagnostics.

    ``tau_b`` is the fixed threshold of the run's profile, ``None`` for a formula of ``|KB|``: ``tau_of``,
    else the paper's printed one.
    """
    lines: list[str] = []
    others = [a for a in agents if a != "dual-track"] if "dual-track" in agents else []
    comparisons = _comparisons(records, sizes, others, seed)
    verdict = ordering_verdict(records, sizes, seed, comparisons)
    if verdict:
        lines += ["", "## The paper's ordering", "", verdict]
    if "dual-track" in agents and len(agents) > 1:
        lines += [
            "",
            "## Paired comparisons with the dual track (same seeded trials)",
            "",
            "Success by McNemar's exact test on the trials only one of the two got right; F1 difference "
            "(dual track minus the other) with a paired bootstrap 95% interval (2,000 resamples).",
            "",
            "| |KB| | other agent | success dual / other | only dual / only other | McNemar p | F1 difference [95%] |",
            "|---|---|---|---|---|---|",
        ]
        for size in sizes:
            for other in others:
                c = comparisons[(size, other)]
                lines.append(
                    f"| {size} | {label(other)} | {c.success_a:.3f} / {c.success_b:.3f} | "
                    f"{c.success_test.only_a} / {c.success_test.only_b} | {c.success_test.p_value:.3g} | "
                    f"{c.f1.difference:+.3f} [{c.f1.low:+.3f}, {c.f1.high:+.3f}] |"
                )
    groups = by_size_and_agent(records)
    lines += [
        "",
        "## Why: confirmations and the knowledge belief",
        "",
        "Confirming questions per dialog, the highest unknown marginal of b+ reached before any "
        "augmentation (mean over dialogs; the marginal test fires above tau_b), and the share of "
        "dialogs that asked to add an entity.",
        "",
        "| Agent | |KB| | confirms / dialog | peak b+ marginal | tau_b | asked to add |",
        "|---|---|---|---|---|---|",
    ]
    for size in sizes:
        threshold = tau_b if tau_b is not None else (tau_of or paper_tau_b)(size)
        for a in agents:
            found = groups.get((size, a))
            if not found:
                continue
            rs = found
            confirms = float(np.mean([r.confirms for r in rs]))
            peak = float(np.mean([r.plus_peak for r in rs]))
            asked = float(np.mean([bool(r.decisions) for r in rs]))
            lines.append(f"| {label(a)} | {size} | {confirms:.2f} | {peak:.3f} | {threshold:.3f} | {asked:.2f} |")
    return lines
