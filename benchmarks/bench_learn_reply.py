"""Benchmark: the robot's reply after it learns a name, with the re-solve in the background or not.

Run:  python benchmarks/bench_learn_reply.py [--runs 3] [--shapes shipped 20x50] [--json]

Per shape a base workspace (the shipped domain, or the shipped domain grown to 20 items x 50
people through the public API as ``ccgdialog kb add`` does, ``bench_kb_scale.build``) whose first
policy is in its cache. Each run copies it, plays "please bring a coffee to nate" (``item 1`` to
``nate`` on the grown domain) up to the name prompt, and times the ``respond`` that reads the name:

* ``background_solve: true``: the reply (KB and lexicon write, grammar reload, both models rebuilt,
  the previous policy mapped onto the new states, the beliefs mapped, the next question) — the
  background solve is then cancelled and waited for, outside the timing;
* ``background_solve: false``: the same reply with the re-solve before it (what the person waited
  for until now).

The shipped domain (63 requests) is solved flat. The 20 x 50 domain (1,188 requests) is planned
with the summary policy (``policy: auto``), where learning a name needs no flat re-solve at all;
there the synchronous peer is the reply plus solving the summary policy of the grown sizes from
scratch (its memory and file cleared), which is what a name costs when it moves a slot into a
size bucket not solved yet. Medians over ``--runs``, wall-clock, on whatever else the machine runs.
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _base(root: Path, shape: str) -> tuple[Path, str, str]:
    """A base workspace of ``shape`` with its first policy cached; the opening line and the name."""
    from dialog.agent import Agent

    workspace = root / f"base-{shape}"
    if shape == "shipped":
        workspace.mkdir()
        opening = "please bring a coffee to nate"
    else:
        from bench_kb_scale import build  # the same grown workspaces as the KB benchmark

        items, people = (int(x) for x in shape.split("x"))
        print(f"{shape}: growing the workspace", file=sys.stderr, flush=True)
        build(workspace, items, people)
        opening = "please bring item 1 to nate"
    Agent(workspace, params={"transcript": False})  # the first policy: shipped, or solved and cached
    return workspace, opening, "Nate"


def _reply(base: Path, root: Path, opening: str, name: str, background: bool) -> tuple[float, str, str]:
    """Seconds of the reply that learns ``name`` on a copy of ``base``; the policy's origin and the reply."""
    from dialog.agent import Agent
    from dialog.manager import Augment

    workspace = Path(tempfile.mkdtemp(dir=root))
    shutil.rmtree(workspace)
    shutil.copytree(base, workspace)
    agent = Agent(workspace, params={"transcript": False, "background_solve": background})
    agent.start()
    agent.respond(opening)
    for _ in range(6):
        if isinstance(agent.pending, Augment):
            break
        agent.respond("nate")
    if not isinstance(agent.pending, Augment):
        raise SystemExit(f"no name prompt on {base.name}: {agent.turns[-1]['robot']!r}")
    start = time.perf_counter()
    response = agent.respond(name)
    seconds = time.perf_counter() - start
    origin = agent.policy_origin
    if agent.background is not None:
        agent.background.cancel()
        agent.background.wait()
    shutil.rmtree(workspace, ignore_errors=True)
    return seconds, origin, response.text


def _summary_solve(base: Path, root: Path) -> float:
    """Seconds to solve the summary policy of the grown 20 x 50 model (Nate added) from scratch."""
    import dialog.summary as summary
    from dialog import _agent_backends as backends
    from dialog.agent import _models

    workspace = Path(tempfile.mkdtemp(dir=root))
    shutil.rmtree(workspace)
    shutil.copytree(base, workspace)
    kb = backends.open_kb(workspace)
    backends.kb_add(kb, "recipient", "Nate")
    dialog, _, _ = _models(backends.kb_requests(kb), workspace, "auto")
    summary._MEMORY.clear()
    start = time.perf_counter()
    summary._solve(summary._plan(dialog, None, 4000, 30, 0))
    seconds = time.perf_counter() - start
    shutil.rmtree(workspace, ignore_errors=True)
    return seconds


def measure(shape: str, runs: int, root: Path) -> dict[str, object]:
    base, opening, name = _base(root, shape)
    on, off, sync = [], [], []
    origins: dict[str, str] = {}
    for k in range(runs):
        print(f"{shape}: run {k + 1} of {runs}", file=sys.stderr, flush=True)
        seconds, origins["on"], text_on = _reply(base, root, opening, name, True)
        on.append(seconds)
        seconds, origins["off"], text_off = _reply(base, root, opening, name, False)
        off.append(seconds)
        if shape != "shipped":
            sync.append(off[-1] + _summary_solve(base, root))
    peer = statistics.median(sync) if sync else statistics.median(off)
    return {
        "shape": shape,
        "runs": runs,
        "on_median_s": round(statistics.median(on), 3),
        "on_max_s": round(max(on), 3),
        "off_median_s": round(statistics.median(off), 3),
        "synchronous_median_s": round(peer, 3),
        "ratio": round(statistics.median(on) / peer, 3),
        "origin_on": origins["on"],
        "origin_off": origins["off"],
        "same_reply": text_on == text_off,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--shapes", nargs="+", default=["shipped", "20x50"])
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-learn-reply-") as tmp:
        rows = [measure(shape, args.runs, Path(tmp)) for shape in args.shapes]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print("| domain | reply after the name, background solve: median (max) | with the re-solve before it: median | synchronous peer | ratio | same reply |")
    print("|---|---:|---:|---:|---:|---|")
    for r in rows:
        print(f"| {r['shape']} | {r['on_median_s']:.2f} s ({r['on_max_s']:.2f}) | {r['off_median_s']:.2f} s | "
              f"{r['synchronous_median_s']:.2f} s | {r['ratio']:.2f} | {'yes' if r['same_reply'] else 'no'} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
