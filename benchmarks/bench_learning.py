"""Benchmark: the cost of one in-agent learning step as the pair store grows, and its parse accuracy.

Run:  python benchmarks/bench_learning.py [--sizes 10 50 200] [--seed 0] [--json]

For each size N, a fresh workspace learns N pairs of simulated users one at a
time (as the agent does after each dialog, ``dialog.learning.learn_from_dialog``);
the table gives the wall-clock and CPU seconds of the last step (store append,
induction on the new pair, perceptron and evidence over all N pairs, validated
atomic write), the number of learned statements, and the parse accuracy on 200
held-out paraphrases. The users are those of the learning experiment
(``dialog/experiments/learning.py``), seeded. For the full experiment with
dialog lengths run ``ccgdialog experiment learning``.
"""

from __future__ import annotations

import argparse
import json
import random
import tempfile
import time
from pathlib import Path

from dialog.experiments.learning import _accuracy, make_users
from dialog.learning import learn_from_dialog


def main(argv: list[str] | None = None) -> int:
    """Print the table (or JSON)."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", type=int, nargs="+", default=[10, 50, 200])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    rng = random.Random(args.seed)
    train = make_users(max(args.sizes), rng)
    seen = {u.utterance for u in train}
    test = [u for u in make_users(600, rng) if u.utterance not in seen][:200]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        ws = Path(tmp)
        done = 0
        for n in sorted(args.sizes):
            wall = cpu = 0.0
            report = None
            while done < n:
                u = train[done]
                t0, c0 = time.perf_counter(), time.process_time()
                report = learn_from_dialog(ws, u.utterance, u.request, None)
                wall, cpu = time.perf_counter() - t0, time.process_time() - c0
                done += 1
            rows.append(
                {
                    "pairs": n,
                    "last_step_wall_s": round(wall, 3),
                    "last_step_cpu_s": round(cpu, 3),
                    "learned": len(report.learned) if report else 0,
                    "held_out_accuracy": round(_accuracy(ws, test), 3),
                }
            )
    if args.json:
        print(json.dumps(rows))
    else:
        print(f"{'pairs':>6}  {'step wall s':>11}  {'step cpu s':>10}  {'learned':>7}  {'held-out acc.':>13}")
        for r in rows:
            print(
                f"{r['pairs']:>6}  {r['last_step_wall_s']:>11.3f}  {r['last_step_cpu_s']:>10.3f}  "
                f"{r['learned']:>7}  {r['held_out_accuracy']:>13.3f}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
