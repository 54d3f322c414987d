"""Parameter sweeps: many experiments over a grid or a list of settings, compared against a reference.

A sweep is a YAML file::

    base:                       # the setting every point shares (ExperimentConfig fields)
      kb_sizes: "26"
      trials: 100
      agents: [dual-track]
    grid:                       # every combination of these values is a point ...
      manager.tau_b: [0.6, 0.7, 0.8]
      manager.ef_threshold: [3, 4, 5]
    points:                     # ... and/or a list of points of their own
      - {goal_mix: paper, name: paper-goals}
    reference: {manager.tau_b: 0.8, manager.ef_threshold: 5}
    metric: f1                  # what the table sorts by and the pictures show (default f1)

A parameter is an :class:`~dialog.experiments.runner.ExperimentConfig` field (``trials``, ``seed``,
``profile``, ``goal_mix``, ``unknown_share``, ``agents``, ``level``, ``max_turns`` …), ``kb_sizes`` or
``shapes`` (``"17,26"``, ``"5x5"``), ``model.NAME`` (a POMDP parameter of ``dialog.yaml``'s ``pomdp``
section), ``manager.NAME`` (a :class:`~dialog.manager.ManagerParams` field: ``tau_b``,
``ef_threshold`` (Δ), ``entropy_threshold`` (h) …) or ``noise.NAME`` (the language-level user's noise:
``drop``, ``swap``, ``mishear``). ``reference`` names a point by its parameters (or its ``name``); the
default is the first point.

:func:`run_sweep` runs each point as an experiment (:func:`~dialog.experiments.runner.run_experiment`,
locally or on Ray, one progress bar over all the trials) in ``OUT/points/NAME/`` with its own
``results.json``; all points share the policy cache ``OUT/policies/``, so a policy is solved once for
all the points whose model it fits. A point whose ``results.json`` holds its configuration is not run
again: an interrupted sweep reruns only what is missing. :func:`write_sweep` writes ``sweep.csv`` (a
row per point, ``|KB|`` and agent), ``sweep.md`` (the points by the metric; the best and the worst against
the reference on the same trials: success with McNemar's test, F1 with its paired bootstrap interval)
and pictures: a heat map of the metric over the first two swept parameters, a line plot over the first.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import itertools
import json
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dialog.experiments.metrics import METRICS, TrialRecord
from dialog.experiments.runner import ExperimentConfig, ExperimentResult, aggregate, parse_kb_sizes, write_outputs
from dialog.experiments.simulate import NoiseModel

__all__ = ["SWEEP_METRICS", "SweepError", "SweepPoint", "SweepSpec", "load_sweep", "run_sweep", "sweep_markdown", "sweep_rows",
           "sweep_spec", "write_sweep"]

#: Config fields a sweep may not set: where things go and where they run are the sweep's own.
_RESERVED = frozenset({"policy_dir", "backend", "ray_address", "model_overrides", "manager_overrides", "sizes", "noise",
                       "authors_policies"})

#: The metrics of ``sweep.csv`` and of the table in ``sweep.md``.
SWEEP_METRICS: tuple[str, ...] = ("f1", "success", "qa_cost", "reward", "accuracy", "turns")


class SweepError(ValueError):
    """A sweep file that cannot be used; the message names the file and the key."""


@dataclass(frozen=True, slots=True)
class SweepPoint:
    """One experiment of a sweep.

    Attributes:
        name: its directory under ``OUT/points/`` (from its parameters, or the ``name`` it was given).
        params: ``(parameter, value)`` in the order of the file.
        config: the experiment.
    """

    name: str
    params: tuple[tuple[str, Any], ...]
    config: ExperimentConfig


@dataclass(frozen=True, slots=True)
class SweepSpec:
    """A sweep: its points, the swept parameters (the grid's, in order), the reference point and the metric."""

    points: tuple[SweepPoint, ...]
    axes: tuple[str, ...]
    reference: str
    metric: str = "f1"
    source: str = "<sweep>"

    def point(self, name: str) -> SweepPoint:
        """The point called ``name``.

        Raises:
            KeyError: no such point.
        """
        for p in self.points:
            if p.name == name:
                return p
        raise KeyError(f"no point {name!r} in {self.source}")


def _agents(value: Any) -> tuple[str, ...]:
    from dialog.experiments.agents import resolve_agents

    text = value if isinstance(value, str) else ",".join(str(v) for v in value)
    return tuple(a.name for a in resolve_agents(text))


def _config(params: Mapping[str, Any], source: str, where: str) -> ExperimentConfig:
    """The experiment of ``params`` (base and point merged); errors say where."""
    kwargs: dict[str, Any] = {}
    model: dict[str, Any] = {}
    manager: dict[str, Any] = {}
    noise: dict[str, Any] = {}
    fields = {f.name for f in dataclasses.fields(ExperimentConfig)}
    noise_fields = {f.name for f in dataclasses.fields(NoiseModel)}
    try:
        for key, value in params.items():
            head, dot, tail = key.partition(".")
            if dot and head == "model":
                model[tail] = value
            elif dot and head == "manager":
                manager[tail] = value
            elif dot and head == "noise":
                if tail not in noise_fields:
                    raise ValueError(f"unknown noise parameter {tail!r} (known: {', '.join(sorted(noise_fields))})")
                noise[tail] = value
            elif key in ("kb_sizes", "shapes"):
                kwargs["sizes"] = parse_kb_sizes(value if isinstance(value, str) else [str(v) for v in value])
            elif key == "agents":
                kwargs["agents"] = _agents(value)
            elif key in fields and key not in _RESERVED:
                kwargs[key] = value
            else:
                raise ValueError(f"unknown parameter {key!r} (an ExperimentConfig field, kb_sizes, shapes, "
                                 "model.NAME, manager.NAME or noise.NAME)")
        if model:
            from dialog.model import load_params

            load_params(model)  # an unknown POMDP parameter fails here
        return ExperimentConfig(**kwargs, model_overrides=tuple(model.items()), manager_overrides=tuple(manager.items()),
                                noise=NoiseModel(**noise))
    except (ValueError, KeyError, TypeError) as exc:
        message = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        raise SweepError(f"{source}: {where}: {message}") from None


def _slug(params: Sequence[tuple[str, Any]]) -> str:
    if not params:
        return "base"
    text = ",".join(f"{k}={v}" for k, v in params)
    return re.sub(r"[^A-Za-z0-9._=,+-]", "-", text)


def _mapping(value: Any, source: str, where: str) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
        raise SweepError(f"{source}: {where}: expected a mapping of parameter names to values, found {value!r}")
    return dict(value)


def sweep_spec(data: Any, source: str = "<sweep>", policy_dir: str = ".") -> SweepSpec:
    """The sweep described by ``data`` (the YAML file's contents; see the module docstring).

    Args:
        data: the mapping with ``base``, ``grid``, ``points``, ``reference`` and ``metric``.
        source: the file's name, for messages.
        policy_dir: the policy directory of every point.

    Raises:
        SweepError: an unknown key or parameter, a bad value, no point, two points of one name, a
            reference that is no point.
    """
    top = _mapping(data, source, "the file")
    unknown = sorted(set(top) - {"base", "grid", "points", "reference", "metric"})
    if unknown:
        raise SweepError(f"{source}: unknown key {unknown[0]!r} (expected base, grid, points, reference, metric)")
    base = _mapping(top.get("base"), source, "base")
    grid = _mapping(top.get("grid"), source, "grid")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise SweepError(f"{source}: grid: {key}: expected a non-empty list of values, found {values!r}")
    listed = top.get("points") or []
    if not isinstance(listed, list):
        raise SweepError(f"{source}: points: expected a list of mappings, found {listed!r}")
    metric = top.get("metric", "f1")
    if metric not in METRICS:
        raise SweepError(f"{source}: metric: unknown metric {metric!r} (known: {', '.join(METRICS)})")
    raw: list[tuple[str | None, list[tuple[str, Any]]]] = []
    if grid:
        for values in itertools.product(*grid.values()):
            raw.append((None, list(zip(grid, values))))
    for i, entry in enumerate(listed):
        entry = _mapping(entry, source, f"points[{i}]")
        name = entry.pop("name", None)
        raw.append((None if name is None else str(name), list(entry.items())))
    if not raw:
        raw.append((None, []))
    points: list[SweepPoint] = []
    for i, (name, params) in enumerate(raw):
        where = f"point {i} ({_slug(params)})"
        merged = {**base, **dict(params)}
        config = _config(merged, source, where)
        config = dataclasses.replace(config, policy_dir=str(policy_dir))
        points.append(SweepPoint(name or _slug(params), tuple(params), config))
    names = [p.name for p in points]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise SweepError(f"{source}: two points are called {twice[0]!r}")
    reference = top.get("reference")
    if reference is None:
        ref_name = points[0].name
    elif isinstance(reference, str):
        if reference not in names:
            raise SweepError(f"{source}: reference: no point is called {reference!r}")
        ref_name = reference
    else:
        wanted = _mapping(reference, source, "reference")
        found = [p for p in points if dict(p.params) == wanted]
        if not found:
            raise SweepError(f"{source}: reference: no point has exactly the parameters {wanted}")
        ref_name = found[0].name
    return SweepSpec(tuple(points), tuple(grid), ref_name, str(metric), source)


def load_sweep(path: str | Path, policy_dir: str | Path = ".") -> SweepSpec:
    """The sweep of a YAML file (:func:`sweep_spec`).

    Raises:
        SweepError: the file cannot be read, is no YAML, or describes no usable sweep.
    """
    import yaml

    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise SweepError(f"{path}: cannot read the sweep file: {exc.strerror or exc}") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark is not None else ""
        raise SweepError(f"{path}{where}: not YAML: {getattr(exc, 'problem', None) or exc}") from None
    return sweep_spec(data, str(path), str(policy_dir))


# --------------------------------------------------------------------------- running


def _done(point: SweepPoint, directory: Path) -> ExperimentResult | None:
    """The point's finished result from its ``results.json``, if that holds this very configuration."""
    try:
        data = json.loads((directory / "results.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if data.get("config") != json.loads(json.dumps(point.config.to_json())):
        return None
    records = tuple(TrialRecord.from_json(t) for t in data.get("trials", ()))
    return ExperimentResult(point.config, records, float(data.get("seconds", 0.0)), float(data.get("solve_seconds", 0.0)),
                            int(data.get("jobs", 1)))


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    backend: str = "local",
    address: str | None = None,
    jobs: int = 1,
    progress: bool | str = True,
    command: str = "",
    figures: bool = False,
    on_point: Callable[[SweepPoint, ExperimentResult, bool], None] | None = None,
) -> dict[str, ExperimentResult]:
    """Run every point of ``spec`` not finished yet in ``out/points/``; every point's result, by name.

    Args:
        backend: ``"local"`` (points one after the other, each in ``jobs`` processes) or ``"ray"`` (all
            points' trials as tasks of one cluster; ``address`` as :func:`dialog.experiments.cluster.connected`).
        progress: the style of the one bar over all the trials still to run (on stderr).
        command: written into every point's ``results.json``.
        figures: also draw every point's Fig. 6 and Fig. 8 (:func:`~dialog.experiments.runner.write_outputs`);
            the sweep's own pictures are :func:`write_sweep`'s.
        on_point: called as ``on_point(point, result, reused)`` when a point is there.

    Raises:
        dialog.experiments.cluster.RayMissingError: ``backend="ray"`` without Ray installed.
        KeyboardInterrupt: the points finished until then are written.
    """
    from dialog.pomdp.progress import progress_style
    from dialog.experiments.runner import _progress_bar

    root = Path(out)
    results: dict[str, ExperimentResult] = {}
    todo: list[SweepPoint] = []
    for point in spec.points:
        kept = _done(point, root / "points" / point.name)
        if kept is not None:
            results[point.name] = kept
            if on_point is not None:
                on_point(point, kept, True)
        else:
            todo.append(point)
    if not todo:
        return {p.name: results[p.name] for p in spec.points}

    def finished(point: SweepPoint, result: ExperimentResult) -> None:
        write_outputs(result, root / "points" / point.name, command, figures=figures)
        results[point.name] = result
        if on_point is not None:
            on_point(point, result, False)

    total = sum(p.config.trials * len(p.config.sizes) * len(p.config.agents) for p in todo)
    style = progress_style(progress)
    bar = _progress_bar(total, style)
    try:
        if backend == "ray":
            from dialog.experiments.cluster import run_on_ray

            configs = [dataclasses.replace(p.config, backend="ray", ray_address=address) for p in todo]
            run_on_ray(configs, address=address, cpus=jobs, trials_bar=bar,
                       on_done=lambda i, result: finished(todo[i], result))
        elif backend == "local":
            from dialog.experiments.runner import run_experiment

            for point in todo:
                finished(point, run_experiment(point.config, jobs=jobs, progress=style, trials_bar=bar))
        else:
            raise ValueError(f"backend must be 'local' or 'ray', found {backend!r}")
    finally:
        bar.close()
    return {p.name: results[p.name] for p in spec.points}


# --------------------------------------------------------------------------- outputs


def _groups(result: ExperimentResult) -> list[tuple[int, str]]:
    cfg = result.config
    return [(n_i * n_r + 1, a) for n_i, n_r in cfg.sizes for a in cfg.agents]


def _value(v: float) -> str:
    return "" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.6g}"


def sweep_rows(spec: SweepSpec, results: Mapping[str, ExperimentResult]) -> list[dict[str, Any]]:
    """The rows of ``sweep.csv``: per point, ``|KB|`` and agent, the point's parameters and every metric of
    :data:`SWEEP_METRICS` (mean over batches, std over batches, half width of the 95% t-interval)."""
    from dialog.experiments.report import metric_interval

    names = list(dict.fromkeys(k for p in spec.points for k, _ in p.params))
    rows = []
    for point in spec.points:
        result = results[point.name]
        agg = aggregate(result.records)
        params = dict(point.params)
        for size, agent in _groups(result):
            rs = [r for r in result.records if r.kb_size == size and r.agent == agent]
            if not rs:
                continue
            row: dict[str, Any] = {"point": point.name, **{n: params.get(n, "") for n in names},
                                   "kb_size": size, "agent": agent, "trials": len(rs)}
            for m in SWEEP_METRICS:
                mean, half = metric_interval(rs, m)
                row[m] = mean
                row[f"{m}_std"] = agg[(size, agent)][m][1]
                row[f"{m}_ci95"] = half
            rows.append(row)
    return rows


def _against(point: ExperimentResult, reference: ExperimentResult, size: int, agent: str, seed: int) -> Any:
    """The point against the reference on the same trials (same size, agent and trial index)."""
    from dialog.experiments.stats import compare_agents

    mine = [dataclasses.replace(r, agent="point") for r in point.records if r.kb_size == size and r.agent == agent]
    ref = [dataclasses.replace(r, agent="reference") for r in reference.records if r.kb_size == size and r.agent == agent]
    if not mine or not ref:
        return None
    try:
        return compare_agents(mine + ref, "point", "reference", seed=seed)
    except ValueError:  # no shared trial (the reference ran other trial counts)
        return None


def sweep_markdown(spec: SweepSpec, results: Mapping[str, ExperimentResult], command: str = "") -> str:
    """``sweep.md``: every point by the metric, then the best and the worst against the reference."""
    rows = sweep_rows(spec, results)
    metric = spec.metric
    lines = [f"# Sweep: {len(spec.points)} points from {Path(spec.source).name}, by {metric}", ""]
    if command:
        lines += ["```", command, "```", ""]
    lines += [f"Reference point: `{spec.reference}`. Values: the mean over batches ± the half width of its 95% "
              "t-interval. Every point plays the same seeds, so its trials pair with the reference's.", ""]
    groups = list(dict.fromkeys((r["kb_size"], r["agent"]) for r in rows))
    ref_result = results[spec.reference]
    for size, agent in groups:
        part = [r for r in rows if r["kb_size"] == size and r["agent"] == agent]
        part.sort(key=lambda r: (-(r[metric] if not math.isnan(r[metric]) else -math.inf), r["point"]))
        lines += [f"## |KB| {size}, {agent}", "",
                  "| point | " + " | ".join(SWEEP_METRICS) + " |", "|---|" + "---|" * len(SWEEP_METRICS)]
        for r in part:
            mark = " (reference)" if r["point"] == spec.reference else ""
            cells = [_cell(r[m], r[f"{m}_ci95"]) for m in SWEEP_METRICS]
            lines.append(f"| `{r['point']}`{mark} | " + " | ".join(cells) + " |")
        lines.append("")
        if len(part) > 1:
            seed = results[spec.reference].config.seed
            lines += [f"Best and worst by {metric} against the reference (paired on the same trials):", ""]
            for label, r in (("best", part[0]), ("worst", part[-1])):
                c = _against(results[r["point"]], ref_result, size, agent, seed)
                if r["point"] == spec.reference:
                    lines.append(f"- {label}: `{r['point']}`, the reference itself.")
                elif c is None:
                    lines.append(f"- {label}: `{r['point']}`: no trials shared with the reference.")
                else:
                    lines.append(
                        f"- {label}: `{r['point']}`: F1 {c.f1.difference:+.3f} (95% paired bootstrap {c.f1.low:+.3f} .. "
                        f"{c.f1.high:+.3f}{', significant' if c.f1.significant else ''}); success {c.success_a:.3f} against "
                        f"{c.success_b:.3f} (McNemar p = {c.success_test.p_value:.3g}, {c.trials} paired trials)")
            lines.append("")
    return "\n".join(lines)


def _cell(mean: float, half: float) -> str:
    from dialog.experiments.report import interval_text

    return interval_text(mean, half)


def _csv(rows: Sequence[Mapping[str, Any]]) -> str:
    out = io.StringIO()
    if rows:
        writer = csv.DictWriter(out, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        for r in rows:
            writer.writerow({k: _value(v) if isinstance(v, float) else v for k, v in r.items()})
    return out.getvalue()


def write_sweep(spec: SweepSpec, results: Mapping[str, ExperimentResult], out: str | Path,
                command: str = "") -> dict[str, Path]:
    """Write ``sweep.csv``, ``sweep.md`` and the pictures into ``out``; their paths by kind.

    Pictures, per ``|KB|`` and agent: ``heatmap_METRIC_kbN_AGENT.png`` over the first two swept parameters
    (a parameter of more values on the x axis; with more than two swept, the mean over the others), and
    ``line_METRIC_kbN_AGENT.png`` over the first (a line per value of the second).
    """
    from grammars import atomic_write
    from dialog.experiments.plots import plot_sweep_heatmap, plot_sweep_lines

    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    rows = sweep_rows(spec, results)
    paths = {"csv": root / "sweep.csv", "md": root / "sweep.md"}
    atomic_write(paths["csv"], _csv(rows))
    atomic_write(paths["md"], sweep_markdown(spec, results, command))
    axes = [a for a in spec.axes if len({dict(p.params).get(a) for p in spec.points}) > 1]
    metric = spec.metric
    for size, agent in dict.fromkeys((r["kb_size"], r["agent"]) for r in rows):
        part = [r for r in rows if r["kb_size"] == size and r["agent"] == agent and r[axes[0]] != ""] if axes else []
        tag = f"{metric}_kb{size}_{re.sub(r'[^A-Za-z0-9.-]', '-', agent)}"
        if len(axes) >= 2:
            x, y = axes[0], axes[1]
            xs = sorted({r[x] for r in part}, key=_order)
            ys = sorted({r[y] for r in part}, key=_order)
            grid = [[_mean([r[metric] for r in part if r[x] == xv and r[y] == yv]) for xv in xs] for yv in ys]
            path = root / f"heatmap_{tag}.png"
            plot_sweep_heatmap(x, xs, y, ys, grid, metric, f"{metric} at |KB| {size}, {agent}", path)
            paths[f"heatmap:{size}:{agent}"] = path
        if axes:
            x = axes[0]
            xs = sorted({r[x] for r in part}, key=_order)
            series: dict[str, list[float]] = {}
            if len(axes) >= 2:
                for yv in sorted({r[axes[1]] for r in part}, key=_order):
                    series[f"{axes[1]} = {yv}"] = [_mean([r[metric] for r in part if r[x] == xv and r[axes[1]] == yv]) for xv in xs]
            else:
                series[agent] = [_mean([r[metric] for r in part if r[x] == xv]) for xv in xs]
            path = root / f"line_{tag}.png"
            plot_sweep_lines(x, xs, series, metric, f"{metric} at |KB| {size}, {agent}", path)
            paths[f"line:{size}:{agent}"] = path
    return paths


def _order(v: Any) -> tuple[int, Any]:
    """Numbers in numeric order before other values in text order (``None``, the formula, last)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return (1, str(v))
    return (0, v)


def _mean(values: Sequence[float]) -> float:
    vs = [v for v in values if not math.isnan(v)]
    return sum(vs) / len(vs) if vs else math.nan
