"""Benchmark: cost of one simulated trial per level, agent and |KB| (policies solved once, then cached);
with ``--backend ray``, the Ray backend's throughput against the local backend's.

Run:  python benchmarks/bench_experiment.py [--trials 200] [--kb-sizes 17,26,37] [--policies DIR] [--json]
      python benchmarks/bench_experiment.py --backend ray [--trials 300] [--kb-sizes 17] [--jobs 2] [--ray-address auto]

Runs ``--trials`` trials of every agent of ``--agents`` (default all) at both levels in
this process (no pool) and prints the mean wall-clock and CPU milliseconds per trial
and the mean number of turns. Policies come from ``DIR/policies/`` (solved there on a
miss, 10 s per shape, not counted in the per-trial times).

``--backend ray`` runs one experiment (``--trials`` per agent and size, observation level) three
ways with the policies already in the cache: the local backend in one process, the local backend with
``--jobs`` processes, and the Ray backend (a local Ray of ``--jobs`` CPUs, or the cluster at
``--ray-address``); it prints trials per second, the overhead per trial against the local backend with
as many workers, the time Ray takes to start, and whether the records were the same trial by trial.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

from dialog.experiments.agents import resolve_agents
from dialog.experiments.runner import ExperimentConfig, ModelCache, parse_kb_sizes, run_trial


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=200)
    ap.add_argument("--kb-sizes", default="17,26,37")
    ap.add_argument("--agents", default="all")
    ap.add_argument("--policies", default=None)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--backend", choices=("local", "ray"), default="local",
                    help="ray: compare the Ray backend's throughput with the local backend's")
    ap.add_argument("--jobs", type=int, default=2, help="with --backend ray: local processes and Ray CPUs (default 2)")
    ap.add_argument("--ray-address", default=None, help="with --backend ray: a cluster to join instead of a local Ray")
    args = ap.parse_args()
    if args.backend == "ray":
        return _backends(args)
    policies = args.policies or tempfile.mkdtemp(prefix="bench-experiment-")
    sizes = parse_kb_sizes(args.kb_sizes)
    agents = tuple(a.name for a in resolve_agents(args.agents))
    cache = ModelCache(policies)
    rows = []
    for level in ("observation", "language"):
        config = ExperimentConfig(trials=args.trials, sizes=sizes, batches=1, agents=agents, level=level, policy_dir=policies)
        for n_i, n_r in sizes:
            for shape in ((n_i, n_r), (n_i + 1, n_r), (n_i, n_r + 1)):
                cache.policy(*shape)
            run_trial(config, agents[0], n_i, n_r, 0, cache)  # warm the model and grammar caches
            for agent in agents:
                wall0, cpu0 = time.perf_counter(), time.process_time()
                turns = sum(run_trial(config, agent, n_i, n_r, t, cache).turns for t in range(args.trials))
                wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
                rows.append(dict(level=level, kb_size=n_i * n_r + 1, agent=agent, ms_per_trial=1000 * wall / args.trials,
                                 cpu_ms_per_trial=1000 * cpu / args.trials, turns=turns / args.trials))
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print("| level | |KB| | agent | ms / trial | CPU ms / trial | turns |")
    print("|---|---:|---|---:|---:|---:|")
    for r in rows:
        print(f"| {r['level']} | {r['kb_size']} | {r['agent']} | {r['ms_per_trial']:.1f} | {r['cpu_ms_per_trial']:.1f} | {r['turns']:.1f} |")
    return 0


def _backends(args: argparse.Namespace) -> int:
    """The ``--backend ray`` comparison (see the module docstring)."""
    import dataclasses

    from dialog.experiments.cluster import connected, ray_available
    from dialog.experiments.runner import run_experiment

    if not ray_available():
        print("bench_experiment: --backend ray needs Ray: pip install 'ccgdialog[ray]'")
        return 2
    policies = args.policies or tempfile.mkdtemp(prefix="bench-experiment-")
    agents = tuple(a.name for a in resolve_agents(args.agents))
    config = ExperimentConfig(trials=args.trials, sizes=parse_kb_sizes(args.kb_sizes), batches=1, agents=agents,
                              policy_dir=policies)
    total = args.trials * len(config.sizes) * len(agents)
    run_experiment(dataclasses.replace(config, trials=1), jobs=1, progress=False)  # solve (or load) every policy first
    rows, records = [], {}
    for label, jobs, cfg in (("local, 1 process", 1, config), (f"local, {args.jobs} processes", args.jobs, config)):
        began = time.perf_counter()
        result = run_experiment(cfg, jobs=jobs, progress=False)
        rows.append((label, time.perf_counter() - began))
        records[label] = [r.to_json() | {"seconds": 0.0} for r in result.records]
    began = time.perf_counter()
    with connected(args.ray_address, args.jobs) as ray:
        started = time.perf_counter() - began
        cpus = int(ray.cluster_resources().get("CPU", 0))
        for run in ("first", "second"):  # the first run also starts the workers and imports the package in them
            began = time.perf_counter()
            result = run_experiment(dataclasses.replace(config, backend="ray"), progress=False)
            label = f"ray, {cpus} CPUs ({run} run)"
            rows.append((label, time.perf_counter() - began))
            records[label] = [r.to_json() | {"seconds": 0.0} for r in result.records]
    same = all(v == records["local, 1 process"] for v in records.values())
    reference = dict(rows)[f"local, {args.jobs} processes"]
    out = [dict(backend=label, seconds=s, trials_per_second=total / s, overhead_ms_per_trial=1000 * (s - reference) / total)
           for label, s in rows]
    if args.json:
        print(json.dumps(dict(trials=total, ray_start_seconds=started, identical=same, rows=out), indent=1))
        return 0
    print(f"{total} trials ({', '.join(agents)} at |KB| {args.kb_sizes}, observation level), policies cached; "
          f"Ray started in {started:.1f} s; records identical on every backend: {'yes' if same else 'NO'}")
    print()
    print(f"| backend | wall s | trials / s | overhead ms / trial (vs local, {args.jobs} processes) |")
    print("|---|---:|---:|---:|")
    for r in out:
        print(f"| {r['backend']} | {r['seconds']:.1f} | {r['trials_per_second']:.1f} | {r['overhead_ms_per_trial']:+.1f} |")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
