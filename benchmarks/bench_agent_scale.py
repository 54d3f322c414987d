"""Benchmark: the chat agent on an office building's workspace, up to 50 items x 200 people.

Run:  python benchmarks/bench_agent_scale.py [--shapes 20x50 50x200] [--runs 3] [--json]

Each shape ITEMSxPEOPLE is a fresh workspace grown from the shipped domain through the public API,
as ``ccgdialog kb add`` does (``bench_kb_scale.build``: ``item K`` and ``person K`` in the KB and
the lexicon). At 50 x 200 the agent's dialog track has 10,608 requests (deliveries to people and
rooms, guidances, navigations), so ``policy: auto`` takes the summary policy over implicit models.

Per shape (wall-clock; the caches, ``XDG_CACHE_HOME``, are a temporary directory of this run):

* first prompt, fresh process: from starting ``ccgdialog chat`` to its first robot line. The first
  start samples and solves the summary policy and writes it to ``WORKSPACE/policies/``; later
  starts read it (median over ``--runs``). ``python -c pass`` in the same run gives the ratio.
* Agent(): the agent's construction in this process, the summary policy cached.
* turn: ``Agent.respond`` for the lines of a dialog with known names ("bring item 50 to person 199",
  then the answers a user gives), median and max, and the dialog's turns.
* augmentation: the ``respond`` that learns a new person's name at the name prompt, end to end (KB
  addition, lexicon line, grammar reload, both models rebuilt from the KB, the summary policy
  bound, the beliefs mapped), then the report.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_kb_scale import build  # noqa: E402  (the same grown workspaces as the KB benchmark)
from bench_startup import first_prompt  # noqa: E402


def _first_prompt(workspace: Path, env: dict[str, str], timeout: float = 300.0) -> float:
    argv = [sys.executable, "-m", "dialog.cli", "chat", "--workspace", str(workspace), "--no-transcript", "--progress", "none"]
    return first_prompt(argv, env, timeout)


def _python_pass(env: dict[str, str], runs: int) -> float:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], env=env, check=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _answer(agent, goal: dict[str, str]) -> str:
    """What a user who wants ``goal`` answers to the agent's pending question."""
    from dialog.agent import ReportCheck, SpeakerQuestion
    from dialog.manager import Ask, Augment, Reword

    pending = agent.pending
    if isinstance(pending, ReportCheck):
        r = pending.request
        return "yes" if (r.item, r.recipient) == (goal["item_id"], goal["recipient_id"]) else "no"
    if isinstance(pending, SpeakerQuestion):
        return f"i am {goal['recipient']}"
    if isinstance(pending, Augment):
        return goal["recipient"] if pending.kind == "recipient" else goal["item"]
    if isinstance(pending, Reword):
        return f"bring {goal['item']} to {goal['recipient']}"
    if isinstance(pending, Ask):
        wanted = {"task": "delivery", "item": goal["item_id"], "recipient": goal["recipient_id"]}[pending.slot]
        if pending.kind == "ask":
            return {"task": "a delivery", "item": goal["item"], "recipient": goal["recipient"]}[pending.slot]
        return "yes" if pending.value == wanted else "no"
    return "bye"


def _dialog(agent, goal: dict[str, str], first: str, limit: int = 20) -> tuple[list[float], list, float | None]:
    """Play a dialog; return each respond's seconds, the responses and the seconds of the learning turn."""
    agent.start()
    times: list[float] = []
    responses: list = []
    learning: float | None = None
    line = first
    while not agent.done and len(responses) < limit:
        known = len(agent.learned)
        start = time.perf_counter()
        response = agent.respond(line)
        seconds = time.perf_counter() - start
        times.append(seconds)
        responses.append(response)
        if len(agent.learned) > known and learning is None:
            learning = seconds
        line = _answer(agent, goal)
    return times, responses, learning


def measure(shape: tuple[int, int], runs: int, root: Path, env: dict[str, str]) -> dict[str, object]:
    from dialog.agent import Agent

    items, people = shape
    workspace = root / f"ws-{items}x{people}"
    print(f"{items}x{people}: growing the workspace", file=sys.stderr)
    grown = build(workspace, items, people)
    print(f"{items}x{people}: first prompts", file=sys.stderr)
    first = _first_prompt(workspace, env)
    later = statistics.median(_first_prompt(workspace, env) for _ in range(runs))
    start = time.perf_counter()
    agent = Agent(workspace, params={"transcript": False})
    construct = time.perf_counter() - start
    requests = len(agent.manager.dialog.requests)
    kind = agent.policy_kind
    k, m = items, people - 1  # grown names (the shipped ones are coffee, alice, ...)
    goal = {"item": f"item {k}", "item_id": f"item_{k}", "recipient": f"person {m}", "recipient_id": f"person_{m}"}
    times, responses, _ = _dialog(agent, goal, f"bring item {k} to person {m}")
    known_ok = bool(responses and responses[-1].confirmed)
    agent = Agent(workspace, params={"transcript": False})
    new = {"item": f"item {k}", "item_id": f"item_{k}", "recipient": "Zanzibar", "recipient_id": "zanzibar"}
    learn_times, learn_responses, learning = _dialog(agent, new, f"bring item {k} to zanzibar")
    learned_ok = bool(learn_responses and learn_responses[-1].confirmed and learn_responses[-1].learned)
    return {
        "shape": f"{items}x{people}",
        "requests": requests,
        "policy": kind,
        "grow_s": grown,
        "first_prompt_first_s": first,
        "first_prompt_s": later,
        "agent_s": construct,
        "turn_median_ms": 1000 * statistics.median(times),
        "turn_max_ms": 1000 * max(times),
        "turns": len(times),
        "known_confirmed": known_ok,
        "augmentation_s": learning,
        "learn_turns": len(learn_times),
        "learned_confirmed": learned_ok,
    }


def table(rows: list[dict], python_s: float) -> str:
    head = ("| shape | requests | policy | first prompt, first start | first prompt, later (x python -c pass) | Agent() "
            "| turn median / max | turns | augmentation | confirmed (known / learned) |")
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        aug = "–" if r["augmentation_s"] is None else f"{r['augmentation_s']:.2f} s"
        lines.append(
            f"| {r['shape']} | {r['requests']:,} | {r['policy']} | {r['first_prompt_first_s']:.2f} s "
            f"| {r['first_prompt_s']:.2f} s ({r['first_prompt_s'] / python_s:.0f}x) | {r['agent_s']:.2f} s "
            f"| {r['turn_median_ms']:.0f} / {r['turn_max_ms']:.0f} ms | {r['turns']} | {aug} "
            f"| {'yes' if r['known_confirmed'] else 'NO'} / {'yes' if r['learned_confirmed'] else 'NO'} |"
        )
    lines.append(f"\n`python -c pass`: {1000 * python_s:.0f} ms")
    return "\n".join(lines)


def _shape(text: str) -> tuple[int, int]:
    items, _, people = text.partition("x")
    return int(items), int(people)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--shapes", nargs="+", type=_shape, default=[(20, 50), (50, 200)])
    parser.add_argument("--runs", type=int, default=3, help="fresh processes per later-start figure (median)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON instead of a table")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-agent-scale-") as tmp:
        root = Path(tmp)
        os.environ["XDG_CACHE_HOME"] = str(root / "cache")
        env = {**os.environ}
        python_s = _python_pass(env, max(3, args.runs))
        rows = [measure(shape, args.runs, root, env) for shape in args.shapes]
    if args.json:
        print(json.dumps({"python_pass_s": python_s, "rows": rows}, indent=2))
    else:
        print(table(rows, python_s))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
