"""Fuzzing the chat agent's manager: do dialogs with a user who answers at random always end?

Each dialog is one :func:`dialog.experiments.fuzz.fuzz_dialog` on the default domain (63
requests) with the chat agent's manager parameters (grammars/default/agent.yaml: the turn cap,
the likelihood floor, the belief mix, the lookahead): the user's answers are values drawn at its
request, any observation at any weight (impossible ones included), "i don't know",
unknown-entity evidence, and names it cannot give. The table counts the dialogs that ended (a
report or the cap's stop), those that reported and reported right, and the most turns and
decisions any dialog took; ``--exact`` runs the same dialogs with the paper's update (floor and
mix 0) beside it.

Usage::

    python benchmarks/bench_traps.py                        # 1,000 dialogs, the shipped policy
    python benchmarks/bench_traps.py --policy report --exact --json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm


def _models(policy: str):
    from dialog.agent import Agent
    from dialog.manager import report_policy

    with tempfile.TemporaryDirectory(prefix="bench-traps-") as tmp:
        agent = Agent(Path(tmp) / "ws", seed=0, params={"transcript": False})
        m = agent.manager
        chosen = m.policy if policy == "shipped" else report_policy(m.dialog)
        return m.dialog, m.knowledge, chosen, agent.params.manager


def _run(label: str, models, params, dialogs: int, seed: int) -> dict:
    from dialog.experiments.fuzz import fuzz_dialog

    dialog, knowledge, policy = models
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    outcomes = [fuzz_dialog(dialog, knowledge, policy, params, rng)
                for _ in tqdm(range(dialogs), desc=label, file=sys.stderr, leave=False)]
    seconds = time.perf_counter() - t0
    return {
        "update": label,
        "dialogs": dialogs,
        "ended": sum(o.ended for o in outcomes),
        "reported": sum(o.reported for o in outcomes),
        "correct": sum(o.correct for o in outcomes),
        "given_up": sum(bool(o.given_up) for o in outcomes),
        "mean_turns": round(float(np.mean([o.turns for o in outcomes])), 2),
        "max_turns": max(o.turns for o in outcomes),
        "max_decisions": max(o.decisions for o in outcomes),
        "turn_cap": params.max_turns,
        "seconds": round(seconds, 1),
    }


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dialogs", type=int, default=1000, help="dialogs per row (default 1000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the fuzz users (default 0)")
    parser.add_argument("--policy", choices=("shipped", "report"), default="shipped",
                        help="the agent's shipped solved policy, or the report policy (fast)")
    parser.add_argument("--exact", action="store_true", help="also run the paper's exact update (floor and mix 0)")
    parser.add_argument("--json", action="store_true", help="print JSON lines instead of a table")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    dialog, knowledge, policy, params = _models(args.policy)
    rows = [_run("agent.yaml", (dialog, knowledge, policy), params, args.dialogs, args.seed)]
    if args.exact:
        exact = dataclasses.replace(params, likelihood_floor=0.0, belief_mix=0.0)
        rows.append(_run("exact", (dialog, knowledge, policy), exact, args.dialogs, args.seed))
    if args.json:
        for row in rows:
            print(json.dumps({"policy": args.policy, **row}))
        return 0
    keys = list(rows[0])
    print(f"policy: {args.policy}, seed {args.seed}")
    print(" | ".join(keys))
    for row in rows:
        print(" | ".join(str(row[k]) for k in keys))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
