"""Benchmark: cost of one simulated trial per level, agent and |KB| (policies solved once, then cached).

Run:  python benchmarks/bench_experiment.py [--trials 200] [--kb-sizes 17,26,37] [--policies DIR] [--json]

Runs ``--trials`` trials of every agent of ``--agents`` (default all) at both levels in
this process (no pool) and prints the mean wall-clock and CPU milliseconds per trial
and the mean number of turns. Policies come from ``DIR/policies/`` (solved there on a
miss, 10 s per shape, not counted in the per-trial times).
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
    args = ap.parse_args()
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


if __name__ == "__main__":
    raise SystemExit(main())
