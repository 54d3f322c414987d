"""Experiments on a Ray cluster: the same trial function, the same seeds, the same records.

:func:`run_on_ray` runs the chunks of trials of one or more experiments
(:class:`~dialog.experiments.runner.ExperimentConfig`) as Ray tasks. Nothing about a trial changes:
a task calls :func:`~dialog.experiments.runner.run_trial` with the trial's own seeds
(``SeedSequence(seed, spawn_key=(n_items, n_recipients, t, k))``), so a run's records are those of the
local backend for any number of workers, and a task that Ray reruns after its worker died
(``max_retries``) gives the same records again.

Policies are tasks too. Every flat policy a run needs is named by the fingerprint of its POMDP and
the recipe of its solve (the counted search trials, or the time of a timed solve): each such pair is
taken from the driver's policy cache (``policy_dir/policies/``) when it is there, else solved once by a
task, whatever the number of experiments (the points of a sweep) that need it. The policy travels as
the bytes of the cache's ``.npz`` through Ray's object store, and the driver keeps a solved one in its
cache for the next run; the workers need no shared file system (each has a scratch directory of its
own, where it also keeps the summary policies it solves, which are seeded and so the same everywhere).
A chunk's task depends on the policies of its shapes, so trials start as soon as theirs are solved.

Ray is the ``ray`` extra (``pip install 'ccgdialog[ray]'``); without it the entry points raise
:class:`RayMissingError`, whose message says how to install it. Ctrl-C cancels the cluster's
tasks; the experiments already finished have been handed to ``on_done``.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from dialog.experiments.metrics import TrialRecord
from dialog.pomdp import POMDP
from dialog.experiments.runner import (
    ExperimentConfig,
    ExperimentResult,
    ModelCache,
    _import_authors_policies,
    _in_order,
    _progress_bar,
    _shapes,
    _work,
    run_trial,
)

__all__ = ["RAY_HINT", "RayMissingError", "connected", "ray_available", "run_on_ray"]

#: What to do without Ray, in one line.
RAY_HINT = "--backend ray needs Ray, which is not installed: pip install 'ccgdialog[ray]' (or pip install 'ray>=2.9')"

#: How often Ray reruns a task whose worker died (the records do not change: the trials are seeded).
MAX_RETRIES = 3


class RayMissingError(ImportError):
    """The ray backend was asked for, and the ``ray`` package is not installed."""


def ray_available() -> bool:
    """Whether the ``ray`` package can be imported."""
    return importlib.util.find_spec("ray") is not None


def _ray() -> Any:
    try:
        import ray
    except ImportError:
        raise RayMissingError(RAY_HINT) from None
    return ray


@contextmanager
def connected(address: str | None = None, cpus: int | None = None) -> Iterator[Any]:
    """Ray, ready: the one already started in this process, else ``address`` joined, else a local Ray of
    ``cpus`` CPUs started (and shut down on leaving).

    Args:
        address: ``"auto"`` (the cluster this machine belongs to), ``"HOST:PORT"`` or
            ``"ray://HOST:PORT"`` (Ray Client); ``None``: a local Ray.
        cpus: the CPUs of a local Ray (``None``: all of this machine's).

    Raises:
        RayMissingError: Ray is not installed.
    """
    ray = _ray()
    if ray.is_initialized():
        yield ray
        return
    options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    if address is None:
        ray.init(num_cpus=cpus, **options)
    else:
        ray.init(address=address, **options)
    try:
        yield ray
    finally:
        ray.shutdown()


# --------------------------------------------------------------------------- what the workers run

#: In a worker: its scratch directory and its caches of models and policies, by experiment setting.
_SCRATCH: list[str] = []
_CACHES: dict[tuple[Any, ...], ModelCache] = {}


def _scratch() -> str:
    if not _SCRATCH:
        _SCRATCH.append(tempfile.mkdtemp(prefix="ccgdialog-ray-"))
    return _SCRATCH[0]


def _setting(config: ExperimentConfig) -> tuple[Any, ...]:
    """What a worker's :class:`ModelCache` depends on (the policy directory is the worker's own)."""
    return (config.solve_seconds, config.model_overrides, config.solve_iterations, config.profile, config.both_unknown)


def _worker_cache(config: ExperimentConfig) -> ModelCache:
    key = _setting(config)
    cache = _CACHES.get(key)
    if cache is None:
        directory = os.path.join(_scratch(), f"setting-{len(_CACHES)}")
        cache = ModelCache(directory, config.solve_seconds, dict(config.model_overrides), config.solve_iterations,
                           config.profile, config.both_unknown)
        _CACHES[key] = cache
    return cache


def _solve_task(config: ExperimentConfig, n_items: int, n_recipients: int) -> tuple[bytes, tuple[tuple[int, int], str, float]]:
    """Solve the flat policy of a shape in this worker's scratch directory; its ``.npz`` bytes and the solve's log entry."""
    from dialog.pomdp.cache import npz_bytes

    cache = _worker_cache(config)
    _, policy = cache.policy(n_items, n_recipients)
    logs = [entry for entry in cache.solve_log if entry[0] == (n_items, n_recipients)]
    log = logs[-1] if logs else ((n_items, n_recipients), "memory", 0.0)
    return npz_bytes(policy), log


def _chunk_task(job: tuple[ExperimentConfig, str, int, int, int, int], shapes: tuple[tuple[int, int], ...],
                *policies: bytes) -> list[TrialRecord]:
    """Run one chunk of trials with the flat policies of ``shapes`` (their ``.npz`` bytes, in order)."""
    from dialog.pomdp.cache import policy_from_npz

    config, agent, n_i, n_r, start, stop = job
    cache = _worker_cache(config)
    for (a, b), blob in zip(shapes, policies):
        if (a, b) not in cache._policies:
            cache.adopt(a, b, policy_from_npz(blob, _flat(cache, a, b)))
    return [run_trial(config, agent, n_i, n_r, t, cache) for t in range(start, stop)]


# --------------------------------------------------------------------------- the driver


def _flat(cache: ModelCache, n_items: int, n_recipients: int) -> POMDP:
    """The flat POMDP of a shape's synthetic model (the one its policy is solved on)."""
    pomdp = cache.synthetic(n_items, n_recipients).pomdp
    if not isinstance(pomdp, POMDP):
        raise ValueError(f"the {n_items}x{n_recipients} model is implicit: it has no flat policy")
    return pomdp


def _recipe(config: ExperimentConfig) -> str:
    """How a missing flat policy is solved: the same recipe gives the same policy."""
    if config.solve_iterations is not None:
        return f"solve(max_iterations={config.solve_iterations})"
    return f"solve(time_limit={config.solve_seconds:g})"


class _Point:
    """The driver's account of one experiment on the cluster."""

    def __init__(self, config: ExperimentConfig) -> None:
        self.config = config
        self.began = time.perf_counter()
        self.shapes = _shapes(config)
        self.imported = _import_authors_policies(config, self.shapes)
        self.flat: tuple[tuple[int, int], ...] = tuple((a, b) for a, b, kind in self.shapes if kind == "flat")
        self.policies: list[Any] = []  # object refs of the flat shapes' .npz bytes
        self.logs: list[Any] = []  # a solve's log entry, or a ref to one
        self.records: list[TrialRecord] = []
        self.pending = 0
        self.solve_seconds = 0.0


def run_on_ray(
    configs: Sequence[ExperimentConfig],
    *,
    address: str | None = None,
    cpus: int | None = None,
    progress: bool | str = True,
    chunk: int = 50,
    trials_bar: Any = None,
    on_done: Callable[[int, ExperimentResult], None] | None = None,
) -> list[ExperimentResult]:
    """Run every trial of every experiment of ``configs`` as Ray tasks; their results, in order.

    Args:
        configs: the experiments (their ``backend`` is not looked at).
        address: the cluster (see :func:`connected`); default: the first config's ``ray_address``.
        cpus: the CPUs of a local Ray started here (default: all of this machine's).
        progress: the style of the trials' bar on stderr (:func:`dialog.pomdp.progress.progress_style`):
            one bar over the trials of all the experiments.
        chunk: trials per task.
        trials_bar: a bar of your own (``update(n)``; not closed here) instead of that one.
        on_done: called as ``on_done(index, result)`` as soon as an experiment's last trial is back
            (a sweep writes its point then, so an interrupted sweep keeps it).

    Raises:
        RayMissingError: Ray is not installed.
        KeyboardInterrupt: after cancelling the tasks still running or waiting.
    """
    from dialog.pomdp.cache import cached_policy, npz_bytes, store_policy
    from dialog.pomdp.progress import progress_style

    if address is None and configs:
        address = configs[0].ray_address
    with connected(address, cpus) as ray:
        solve = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(_solve_task).options(num_returns=2)
        run = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(_chunk_task)
        points = [_Point(c) for c in configs]
        solved: dict[tuple[str, str], tuple[Any, Any]] = {}  # (fingerprint, recipe) -> (policy ref, log)
        to_store: dict[Any, tuple[str, Any]] = {}  # policy ref of a task -> (cache dir, pomdp)
        for point in points:
            cache = ModelCache(point.config.cache_dir, point.config.solve_seconds, dict(point.config.model_overrides),
                               point.config.solve_iterations, point.config.profile, point.config.both_unknown)
            for n_i, n_r, kind in point.shapes:  # the log in the order of the local backend's
                if kind == "summary":  # solved by each worker that needs it, in seconds (seeded: the same everywhere)
                    point.logs.append(((n_i, n_r), "summary", 0.0))
                    continue
                pomdp = _flat(cache, n_i, n_r)
                key = (pomdp.fingerprint(), _recipe(point.config))
                if key not in solved:
                    began = time.perf_counter()
                    kept = cached_policy(pomdp, point.config.cache_dir)
                    if kept is not None:
                        solved[key] = (ray.put(npz_bytes(kept)), ((n_i, n_r), "cache", time.perf_counter() - began))
                    else:
                        policy_ref, log_ref = solve.remote(point.config, n_i, n_r)
                        solved[key] = (policy_ref, log_ref)
                        to_store[policy_ref] = (point.config.cache_dir, pomdp)
                policy_ref, log = solved[key]  # a point that needs a policy another point needed shares it
                point.policies.append(policy_ref)
                point.logs.append(log)
        owner: dict[Any, int] = {}
        for index, point in enumerate(points):
            for job in _work(point.config, chunk):
                ref = run.remote(job, point.flat, *point.policies)
                owner[ref] = index
                point.pending += 1
        total = sum(p.config.trials * len(p.config.sizes) * len(p.config.agents) for p in points)
        bar = trials_bar if trials_bar is not None else _progress_bar(total, progress_style(progress, sys.stderr))
        results: list[ExperimentResult | None] = [None] * len(points)
        waiting = list(owner)
        workers = int(ray.cluster_resources().get("CPU", 1))
        try:
            while waiting:
                done, waiting = ray.wait(waiting, num_returns=1, timeout=1.0)
                for ref in done:
                    point = points[owner[ref]]
                    part = ray.get(ref)
                    point.records.extend(part)
                    point.pending -= 1
                    bar.update(len(part))
                    if point.pending == 0:
                        index = owner[ref]
                        result = _finish(ray, point, workers)
                        results[index] = result
                        if on_done is not None:
                            on_done(index, result)
                for ref in [r for r in to_store if _ready(ray, r)]:
                    directory, pomdp = to_store.pop(ref)
                    _keep(ray, ref, directory, pomdp, store_policy)
        except KeyboardInterrupt:
            for ref in waiting:
                ray.cancel(ref, force=True)
            for ref in list(to_store):  # keep the policies solved so far, stop the solves still running
                if _ready(ray, ref):
                    directory, pomdp = to_store.pop(ref)
                    _keep(ray, ref, directory, pomdp, store_policy)
                else:
                    ray.cancel(ref, force=True)
            raise
        finally:
            if trials_bar is None:
                bar.close()
        for ref, (directory, pomdp) in to_store.items():
            _keep(ray, ref, directory, pomdp, store_policy)
    return [r for r in results if r is not None]


def _ready(ray: Any, ref: Any) -> bool:
    done, _ = ray.wait([ref], timeout=0)
    return bool(done)


def _keep(ray: Any, ref: Any, directory: str, pomdp: Any, store: Callable[..., Any]) -> None:
    """Keep a policy a task solved in the driver's cache (a read-only cache only loses the copy)."""
    from dialog.pomdp.cache import policy_from_npz

    from dialog.pomdp.errors import PolicyFileError

    try:
        store(pomdp, policy_from_npz(ray.get(ref), pomdp), directory)
    except (OSError, PolicyFileError, ray.exceptions.RayError):  # a read-only cache, a solve that failed or was cancelled
        pass


def _finish(ray: Any, point: _Point, workers: int) -> ExperimentResult:
    logs = tuple(ray.get(log) if not isinstance(log, tuple) else log for log in point.logs)
    solve_seconds = sum(seconds for _, origin, seconds in logs if origin.startswith("solved"))
    return ExperimentResult(point.config, _in_order(point.config, point.records), time.perf_counter() - point.began,
                            solve_seconds, workers, logs, point.imported)
