"""The chat agent with the paper's Algorithm 1 and with the agent's extensions, on scripted users.

Scripted users (``dialog/experiments/demo.py``) want coffee for Nate and an apple for Dennis (both
unknown to the robot), coffee for Bob and guidance to Carol; each setting runs every user with
seeds 0..N-1 in fresh workspaces of the default domain (one shared policy cache, policies solved
with a fixed number of trials). Prints a Markdown table: mean answers per dialog, share of dialogs
that reported the right request.

Usage::

    python benchmarks/compare_agent_settings.py --seeds 10
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

SETTINGS = [
    ("agent.yaml (all three extensions)", {}),
    ("paper Algorithm 1 (all off)", {"update_plus_on_unknown": False, "augment_belief": "plus", "lookahead": False}),
    ("paper + lookahead", {"update_plus_on_unknown": False, "augment_belief": "plus"}),
    ("extensions without lookahead", {"lookahead": False}),
]


def main(argv: list[str] | None = None) -> int:
    from dialog.experiments.demo import ScriptedUser
    from dialog.agent import Agent
    from kb.request import Request

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--iterations", type=int, default=8, help="solver trials per policy")
    args = parser.parse_args(argv)
    users = [ScriptedUser(), ScriptedUser("delivery", "apple", "Dennis"), ScriptedUser("delivery", "coffee", "Bob"), ScriptedUser("guidance", None, "Carol")]
    with tempfile.TemporaryDirectory(prefix="compare-agent-") as tmp:
        shared = Path(tmp) / "policies"
        shared.mkdir()
        print("| setting | answers per dialog | right request | dialogs |")
        print("|---|---|---|---|")
        for name, manager in SETTINGS:
            turns, right = [], []
            for seed in range(args.seeds):
                for user in users:
                    ws = Path(tempfile.mkdtemp(dir=tmp))
                    os.symlink(shared, ws / "policies")
                    agent = Agent(ws, seed=seed, params={"solve_iterations": args.iterations, "transcript": False, "background_solve": False, "manager": manager})
                    agent.start()
                    n = 0
                    while not agent.done:
                        response = agent.respond(user.answer(agent.pending))
                        n += 1
                    turns.append(n)
                    right.append(response.request == Request(user.task, user.item, user.recipient.lower()))
            print(f"| {name} | {sum(turns) / len(turns):.1f} | {sum(right) / len(right):.2f} | {len(turns)} |", flush=True)
            print(f"{name} done", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
