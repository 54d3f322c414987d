"""The experiment's figures (matplotlib, Agg backend): the paper's Fig. 6 and Fig. 8, and a sweep's heat map and lines."""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from dialog.experiments.agents import get_agent
from dialog.experiments.metrics import TrialRecord, batch_summary, mean_std

__all__ = ["plot_accuracy_turn", "plot_cost_success_reward", "plot_sweep_heatmap", "plot_sweep_lines"]


def _pyplot():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:  # type: ignore[no-untyped-def]
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=120, bbox_inches="tight")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(buf.getvalue())
    tmp.replace(path)


def _by(records: Sequence[TrialRecord]) -> dict[tuple[str, int], list[TrialRecord]]:
    out: dict[tuple[str, int], list[TrialRecord]] = {}
    for r in records:
        out.setdefault((r.agent, r.kb_size), []).append(r)
    return out


def _ellipse(ax, xs: np.ndarray, ys: np.ndarray, color: str) -> None:  # type: ignore[no-untyped-def]
    """A 1-sigma covariance ellipse of the points (nothing for fewer than two)."""
    from matplotlib.patches import Ellipse

    if xs.size < 2:
        return
    cov = np.cov(np.vstack([xs, ys]))
    if not np.all(np.isfinite(cov)):
        return
    vals, vecs = np.linalg.eigh(cov)
    vals = np.maximum(vals, 0.0)
    angle = math.degrees(math.atan2(vecs[1, -1], vecs[0, -1]))
    width, height = 2 * math.sqrt(vals[-1]), 2 * math.sqrt(vals[0])
    ax.add_patch(Ellipse((xs.mean(), ys.mean()), max(width, 1e-3), max(height, 1e-3), angle=angle,
                         facecolor=color, alpha=0.2, edgecolor=color))


def plot_accuracy_turn(records: Sequence[TrialRecord], agents: Sequence[str], path: str | Path) -> None:
    """Fig. 6: accuracy of the augmentation decision against the mean turn of the KB update.

    One marker per agent and |KB| at the mean over batches, a 1-sigma covariance ellipse
    over the batches, the |KB| written beside it. Agents that never update are left out.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    groups = _by(records)
    for k, agent in enumerate(agents):
        color = colors[k % len(colors)]
        shown = False
        for (a, size), rs in sorted(groups.items()):
            if a != agent:
                continue
            per = batch_summary(rs)
            pts = np.array([(m["update_turn"], m["accuracy"]) for m in per.values()], dtype=float)
            pts = pts[~np.isnan(pts[:, 0])]
            if pts.size == 0:
                continue
            _ellipse(ax, pts[:, 0], pts[:, 1], color)
            mx, my = pts[:, 0].mean(), pts[:, 1].mean()
            ax.plot(mx, my, "o", color=color, label=None if shown else get_agent(agent).display)
            ax.annotate(str(size), (mx, my), textcoords="offset points", xytext=(5, 4), fontsize=8)
            shown = True
    ax.set_xlabel("turn of the KB update (mean over trials with an update)")
    ax.set_ylabel("accuracy of the augmentation decision")
    ax.set_title("KB-update accuracy vs. turn (ellipses: 1σ over batches)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, Path(path))
    plt.close(fig)


def plot_cost_success_reward(records: Sequence[TrialRecord], agents: Sequence[str], path: str | Path) -> None:
    """Fig. 8: QA cost, success and dialog reward per agent against |KB| (error bars: std over batches)."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    groups = _by(records)
    sizes = sorted({s for _, s in groups})
    for agent in agents:
        for ax, metric, title in zip(axes, ("qa_cost", "success", "reward"), ("QA cost", "overall success", "dialog reward")):
            means, stds = [], []
            for size in sizes:
                rs = groups.get((agent, size), [])
                m, s = mean_std(batch_summary(rs), metric) if rs else (math.nan, math.nan)
                means.append(m)
                stds.append(s)
            ax.errorbar(sizes, means, yerr=stds, marker="o", capsize=3, label=get_agent(agent).display)
            ax.set_title(title)
            ax.set_xlabel("|KB|")
            ax.set_xticks(sizes)
            ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    _save(fig, Path(path))
    plt.close(fig)


def plot_sweep_heatmap(x_name: str, xs: Sequence[object], y_name: str, ys: Sequence[object],
                       values: Sequence[Sequence[float]], metric: str, title: str, path: str | Path) -> None:
    """A sweep's heat map: ``values[j][i]`` (the metric at ``xs[i]``, ``ys[j]``) as colours, each cell
    written out; a point that was not run is blank."""
    plt = _pyplot()
    grid = np.array(values, dtype=float)
    fig, ax = plt.subplots(figsize=(1.2 * len(xs) + 2.6, 0.9 * len(ys) + 1.8))
    image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", cmap="viridis", aspect="auto")
    finite = grid[np.isfinite(grid)]
    middle = (finite.min() + finite.max()) / 2 if finite.size else 0.0
    for j in range(grid.shape[0]):
        for i in range(grid.shape[1]):
            if np.isfinite(grid[j, i]):
                ax.text(i, j, f"{grid[j, i]:.2f}", ha="center", va="center", fontsize=9,
                        color="black" if grid[j, i] > middle else "white")
    ax.set_xticks(range(len(xs)), [str(x) for x in xs])
    ax.set_yticks(range(len(ys)), [str(y) for y in ys])
    ax.set_xlabel(x_name)
    ax.set_ylabel(y_name)
    ax.set_title(title, fontsize=10)
    fig.colorbar(image, ax=ax, label=metric)
    fig.tight_layout()
    _save(fig, Path(path))
    plt.close(fig)


def plot_sweep_lines(x_name: str, xs: Sequence[object], series: Mapping[str, Sequence[float]], metric: str, title: str,
                     path: str | Path) -> None:
    """A sweep's line plot: the metric over one swept parameter, a line per series (e.g. per value of a second)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    numeric = all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs)
    where = [float(x) for x in xs] if numeric else list(range(len(xs)))  # type: ignore[arg-type]
    for label, ys in series.items():
        ax.plot(where, [float(y) for y in ys], marker="o", label=label)
    if not numeric:
        ax.set_xticks(where, [str(x) for x in xs])
    ax.set_xlabel(x_name)
    ax.set_ylabel(metric)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    if len(series) > 1:
        ax.legend(fontsize=8)
    _save(fig, Path(path))
    plt.close(fig)
