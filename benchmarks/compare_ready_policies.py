"""Which policy should answer right after the robot learns a name, while the re-solve runs?

The candidates for the grown model (the shipped domain plus a new person, Nate):

* ``mapped``: :func:`dialog.ready.mapped_policy`, the old policy plus its vectors renamed from a
  person who takes part in the same requests to Nate (what ``background_solve`` answers with);
* ``warm start``: :func:`dialog.pomdp.solver.extend_policy`, the old vectors with Nate's states at
  each vector's minimum (the re-solve's warm start, used as it is);
* ``re-solved``: that warm start solved with ``augment_solve_iterations`` trials (what
  ``background_solve: false`` waits for, and what replaces the ready policy later).

Two measures. (1) Simulated runs of each policy on the grown POMDP (``dialog.pomdp.evaluate``,
with the agent's one-step lookahead), from the uniform start belief and from one with half its
mass on Nate's requests; the same seeded runs for every policy. (2) Whole agent dialogs with the
scripted users of ``dialog.experiments.demo`` who want something for Nate or Dennis (unknown to
the robot), seeds 0..N-1: the ready policy kept for the whole dialog (the background solve never
finishes) against ``background_solve: false``.

Usage::

    python benchmarks/compare_ready_policies.py --seeds 10
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np


def _models():
    from dialog.agent import Agent
    from dialog.model import build_dialog_model, load_params
    from kb import KnowledgeBase

    with tempfile.TemporaryDirectory(prefix="ready-") as tmp:
        agent = Agent(tmp, params={"transcript": False, "knowledge_solve_seconds": 0})
        old, policy = agent.manager.dialog, agent.manager.policy
        iterations = agent.params.augment_solve_iterations or agent.params.solve_iterations
        cap = agent.params.augment_solve_seconds
    kb = KnowledgeBase.in_memory()
    entity = kb.add_entity("recipient", "Nate")
    new = build_dialog_model(kb.requests(), load_params())
    return old, new, policy, entity.identifier, iterations, cap


def _simulate(rows: list, new, policies: dict, sims: int) -> None:
    from dialog.pomdp.evaluate import simulate

    nate = np.array([r is not None and "nate" in (r.recipient or "") for r in [*new.requests, None]])
    uniform = new.pomdp.start
    heavy = 0.5 * uniform + 0.5 * nate / nate.sum()
    for start_name, start in (("uniform", uniform), ("half on Nate", heavy)):
        pomdp = dataclasses.replace(new.pomdp, start=start)
        for name, policy in policies.items():
            ev = simulate(pomdp, policy, sims=sims, seed=0, lookahead=True)
            rows.append((start_name, name, ev))


def _dialogs(seeds: int, mode: str) -> tuple[float, float, int]:
    from dialog.agent import Agent
    from dialog.experiments.demo import ScriptedUser
    from kb.request import Request

    users = [ScriptedUser(), ScriptedUser("delivery", "sandwich", "Nate"), ScriptedUser("guidance", None, "Nate"),
             ScriptedUser("delivery", "apple", "Dennis")]
    turns, right = [], []
    with tempfile.TemporaryDirectory(prefix="ready-dialogs-") as tmp:
        shared = Path(tmp) / "policies"  # one policy cache: the grown model is re-solved once
        shared.mkdir()
        for seed in range(seeds):
            for user in users:
                ws = Path(tempfile.mkdtemp(dir=tmp))
                os.symlink(shared, ws / "policies")
                params = {"transcript": False, "knowledge_solve_seconds": 0, "background_solve": mode != "re-solved"}
                agent = Agent(ws, seed=seed, params=params)
                if mode != "re-solved":
                    # the solve never finishes: the ready policy answers for the whole dialog
                    agent._take_background = lambda: None  # type: ignore[method-assign]
                    if mode == "warm start":
                        import dialog.ready as ready

                        agent._ready_policy = _plain_ready(agent, ready)  # type: ignore[method-assign]
                agent.start()
                n = 0
                while not agent.done:
                    response = agent.respond(user.answer(agent.pending))
                    n += 1
                if agent.background is not None:
                    agent.background.cancel()
                turns.append(n)
                right.append(response.request == Request(user.task, user.item, user.recipient.lower()))
    return sum(turns) / len(turns), sum(right) / len(right), len(turns)


def _plain_ready(agent, ready):
    original = agent._ready_policy

    def plain(old, dialog, warm, iterations, kind, identifier, stored):
        _, job = original(old, dialog, warm, iterations, kind, identifier, stored)
        return warm, job

    return plain


def main(argv: list[str] | None = None) -> int:
    from dialog.pomdp.solver import extend_policy, solve
    from dialog.ready import mapped_policy, _maps

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10, help="seeds per scripted user")
    parser.add_argument("--sims", type=int, default=2000, help="simulated runs per policy and start")
    args = parser.parse_args(argv)
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    old, new, policy, nate, iterations, cap = _models()
    states, actions = _maps(old, new, lambda r: r, lambda a: a)
    warm = extend_policy(policy, states, new.pomdp.n_states, actions, new.pomdp.n_actions)
    print("solving the grown model ...", file=sys.stderr, flush=True)
    solved = solve(new.pomdp, time_limit=cap, max_iterations=iterations, warm_start=warm).policy
    policies = {"mapped": mapped_policy(policy, old, new, "recipient", nate), "warm start": warm, "re-solved": solved}
    rows: list = []
    _simulate(rows, new, policies, args.sims)
    print(f"Simulated runs on the grown shipped domain ({new.pomdp.n_states} states), {args.sims} per row, lookahead on:")
    print()
    print("| start belief | policy | vectors | reward (95% CI) | success | mean steps |")
    print("|---|---|---:|---:|---:|---:|")
    for start, name, ev in rows:
        print(f"| {start} | {name} | {policies[name].vectors.shape[0]:,} | {ev.mean:.2f} ± {ev.high - ev.mean:.2f} | "
              f"{ev.success_rate:.3f} | {ev.mean_turns:.2f} |", flush=True)
    print()
    print(f"Agent dialogs, scripted users (coffee, sandwich and guidance for Nate, an apple for Dennis), seeds 0-{args.seeds - 1}:")
    print()
    print("| policy after learning the name | answers per dialog | right request | dialogs |")
    print("|---|---:|---:|---:|")
    for mode in ("mapped", "warm start", "re-solved"):
        print(f"dialogs: {mode} ...", file=sys.stderr, flush=True)
        answers, right, n = _dialogs(args.seeds, mode)
        print(f"| {mode} | {answers:.2f} | {right:.2f} | {n} |", flush=True)
    assert threading  # the agents' background threads are cancelled above
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
