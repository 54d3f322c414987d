"""Latency of the dialog agent: one turn, and one augmentation, at |KB| = 17, 26, 37.

|KB| is the number of dialog-track states: a synthetic domain of one task with n items and
n people has n * n requests plus the terminal state (4 x 4 -> 17, 5 x 5 -> 26, 6 x 6 -> 37).

* turn: parse an answer + observations from the parse + the Bayes updates of b (and b+) +
  Algorithm 1's decision + NLG, on the agent's own grammar, models and policy (median of
  ``--turns`` repetitions, for a full request and for a yes/no answer).
* augmentation: ``Agent.learn`` — KB addition (clingo, atomic write), lexicon insertion
  (atomic write), grammar reload, both POMDPs rebuilt from the KB, the dialog POMDP re-solved
  (warm start from the previous policy, ``--augment-seconds``), beliefs mapped — with the time
  of each step. "cold" is the same re-solve without the warm start, with the same budget; the
  table gives the lower bound at the start belief each reaches (higher is better).

Usage::

    python benchmarks/bench_turn.py                       # the README table
    python benchmarks/bench_turn.py --sizes 17 --turns 50 --json
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def _setup(n: int, workspace: Path, solve_seconds: float):
    from dialog.agent import Agent
    from kb import KnowledgeBase
    from lexicon.grammar import workspace_lexicon_dir
    from lexicon.writer import add_lexeme

    kb = KnowledgeBase.synthetic(n, n, workspace=workspace)
    directory = workspace_lexicon_dir(workspace)
    for e in kb.entities("item"):
        add_lexeme(directory, e.surface, e.identifier, "it")
    for e in kb.entities("recipient"):
        add_lexeme(directory, e.surface, e.identifier, "pe")
    t0 = time.perf_counter()
    agent = Agent(workspace, params={"solve_seconds": solve_seconds, "transcript": False})
    return agent, time.perf_counter() - t0


def _turn_ms(agent, text: str, question, repeats: int) -> float:
    from dialog.manager import DialogManager
    from dialog.observe import interpret

    m0 = agent.manager
    times = []
    for _ in range(repeats):
        manager = DialogManager(m0.dialog, m0.knowledge, m0.policy, m0.params, m0.trigger)
        manager.decide()
        t0 = time.perf_counter()
        result = agent.grammar.parse(text, n=agent.params.n_best)
        interpretation = interpret(question(manager), result, manager.dialog, agent.rng, knowledge=manager.knowledge)
        manager.observe(interpretation.observations)
        decision = manager.decide()
        agent.templates.render(decision, task="delivery")
        times.append(time.perf_counter() - t0)
    return 1000.0 * statistics.median(times)


def _bench(n: int, turns: int, solve_seconds: float, augment_seconds: float, knowledge_seconds: float = 0.3) -> dict:
    from dialog.manager import Ask, Reword
    from dialog.pomdp.solver import extend_policy, solve

    with tempfile.TemporaryDirectory(prefix="bench-turn-") as tmp:
        ws = Path(tmp)
        agent, start_seconds = _setup(n, ws, solve_seconds)
        dialog = agent.manager.dialog
        size = dialog.pomdp.n_states
        full = _turn_ms(agent, "please bring item 1 to person 2", lambda m: Reword(True), turns)
        confirm = dialog.confirm("recipient", "person_2")
        yes = _turn_ms(agent, "yes", lambda m: Ask(confirm, "confirm", "recipient", "person_2"), turns)

        # Augmentation, step by step (the same calls Agent.learn makes, timed one by one).
        from dialog import _agent_backends as backends
        from dialog.agent import _models

        agent.params = type(agent.params)(**{**_fields(agent.params), "augment_solve_seconds": augment_seconds})
        steps: dict[str, float] = {}
        t = time.perf_counter()
        identifier, _ = backends.kb_add(agent.kb, "recipient", "Nate")
        steps["kb"] = time.perf_counter() - t
        t = time.perf_counter()
        backends.add_word(ws, ("nate",), identifier, "pe")
        steps["lexicon"] = time.perf_counter() - t
        t = time.perf_counter()
        agent.grammar = backends.load_grammar(ws)
        steps["reload"] = time.perf_counter() - t
        t = time.perf_counter()
        new_dialog, new_knowledge, _ = _models(backends.kb_requests(agent.kb), ws, agent.params.policy)
        steps["rebuild"] = time.perf_counter() - t
        t = time.perf_counter()
        warm = agent._warm_start(dialog, new_dialog)
        warm_result = solve(new_dialog.pomdp, time_limit=augment_seconds, warm_start=warm)
        steps["solve"] = time.perf_counter() - t
        t = time.perf_counter()
        solve(new_knowledge.pomdp, time_limit=knowledge_seconds)  # the knowledge track, cached by the agent
        steps["knowledge"] = time.perf_counter() - t
        t = time.perf_counter()
        agent.manager.augment("recipient", identifier, new_dialog, new_knowledge, warm_result.policy)
        steps["map"] = time.perf_counter() - t
        cold_result = solve(new_dialog.pomdp, time_limit=augment_seconds)
        long_result = solve(new_dialog.pomdp, time_limit=solve_seconds)
        assert extend_policy  # imported for the warm start
        return {
            "kb_size": size,
            "n": n,
            "start_seconds": round(start_seconds, 3),
            "turn_full_ms": round(full, 3),
            "turn_yes_ms": round(yes, 3),
            "augment_seconds": round(sum(steps.values()), 3),
            "steps_seconds": {k: round(v, 4) for k, v in steps.items()},
            "new_kb_size": new_dialog.pomdp.n_states,
            "warm_lower": round(warm_result.lower, 3),
            "cold_lower": round(cold_result.lower, 3),
            "cold_long_lower": round(long_result.lower, 3),
            "upper": round(min(warm_result.upper, cold_result.upper, long_result.upper), 3),
        }


def _fields(params) -> dict:
    import dataclasses

    return {f.name: getattr(params, f.name) for f in dataclasses.fields(params)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="17,26,37", help="|KB| values (n*n + 1), comma-separated")
    parser.add_argument("--turns", type=int, default=200, help="repetitions per turn measurement")
    parser.add_argument("--solve-seconds", type=float, default=5.0, help="budget of the first (cold) solve")
    parser.add_argument("--augment-seconds", type=float, default=1.0, help="budget of the re-solve after an augmentation")
    parser.add_argument("--knowledge-seconds", type=float, default=0.3, help="budget of the knowledge-track solve after it")
    parser.add_argument("--json", action="store_true", help="print JSON instead of the table")
    args = parser.parse_args(argv)
    rows = []
    for size in (int(s) for s in args.sizes.split(",")):
        n = math.isqrt(size - 1)
        if n * n + 1 != size:
            parser.error(f"|KB| = {size} is not n*n + 1")
        print(f"|KB| = {size} ...", file=sys.stderr, flush=True)
        rows.append(_bench(n, args.turns, args.solve_seconds, args.augment_seconds, args.knowledge_seconds))
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(f"turn = parse + observations + b/b+ updates + decision + NLG (median of {args.turns}); "
          f"augmentation re-solve budget {args.augment_seconds} s, first solve {args.solve_seconds} s")
    print()
    print("| \\|KB\\| | turn, full request | turn, yes/no | augmentation (warm) | of which kb / lexicon / reload / rebuild / solve / knowledge solve / map | lower bound warm / cold (same budget) / cold 5 s | upper |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        st = r["steps_seconds"]
        parts = " / ".join(f"{st[k]:.3f}" for k in ("kb", "lexicon", "reload", "rebuild", "solve", "knowledge", "map"))
        print(
            f"| {r['kb_size']} -> {r['new_kb_size']} | {r['turn_full_ms']:.2f} ms | {r['turn_yes_ms']:.2f} ms | "
            f"{r['augment_seconds']:.2f} s | {parts} | {r['warm_lower']:.2f} / {r['cold_lower']:.2f} / {r['cold_long_lower']:.2f} | {r['upper']:.2f} |"
        )
    return 0


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    raise SystemExit(main())
