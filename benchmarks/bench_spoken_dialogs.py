"""Spoken dialogs against typed ones: does the POMDP's questioning recover what recognition loses?

A scripted language-level user (:class:`dialog.experiments.demo.ScriptedUser`) with a goal drawn
from the shipped domain (a delivery of a known item to a known person, from a seeded generator)
talks to the agent twice: typing its lines, and speaking them (espeak-ng, one of the benchmark
voices of ``bench_speech.py``, white noise at the given signal-to-noise ratio from a seeded
generator), each heard by :class:`dialog.speech.listen.Listener` and answered with
:meth:`dialog.agent.Agent.respond_heard`. At a name prompt the user writes the name (a name
cannot be heard before it is learned). The table gives, for each input, the share of dialogs
that end with the user's request confirmed, and the mean number of turns.

    python benchmarks/bench_spoken_dialogs.py --dialogs 12 --snr 20
    python benchmarks/bench_spoken_dialogs.py --dialogs 12 --snr none --json

Needs espeak-ng (Debian) and pocketsphinx (the voice extra). The agent uses the report policy
(no solving), so the comparison is of the input, not of a solve.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

PEOPLE = ("alice", "bob", "carol", "dave", "ellen")
ITEMS = ("coffee", "coke", "hamburger", "sandwich", "apple")
VOICES = ("en-us@150", "en-us+klatt2@160", "en-us+klatt3@135")


def run_dialog(goal: tuple[str, str], workspace: Path, *, spoken: bool, voice: str, snr: float | None, seed: int,
               max_turns: int = 30) -> dict[str, Any]:
    """One dialog toward ``goal`` = (item, person); spoken or typed. Returns its outcome."""
    from dialog.agent import Agent
    from dialog.experiments.demo import ScriptedUser
    from dialog.manager import Augment
    from dialog.speech import Voice, add_noise, synthesize
    from dialog.speech.listen import Listener, prompt_kind
    from kb.request import Request

    item, person = goal
    user = ScriptedUser("delivery", item, person.capitalize())
    agent = Agent(workspace, params={"policy": "report", "max_turns": max_turns, "transcript": False}, seed=seed)
    agent.start()
    listener = Listener(workspace) if spoken else None
    name, speed = voice.rsplit("@", 1)
    rng = np.random.default_rng(seed)
    response = None
    while not agent.done:
        pending = agent.pending
        assert pending is not None
        line = user.answer(pending)
        if listener is None or isinstance(pending, Augment) or not line.strip():  # nothing to say: typed as it is
            response = agent.respond(line)
            continue
        audio = synthesize(line, Voice(name, int(speed)))
        if snr is not None:
            audio = add_noise(audio, snr, rng)
        heard = listener.hear(agent.grammar, audio, prompt=prompt_kind(pending))
        response = agent.respond_heard(heard.hypotheses)
    assert response is not None
    right = response.request == Request("delivery", item, person) and response.confirmed
    return {"goal": f"{item} for {person}", "spoken": spoken, "voice": voice, "success": bool(right), "turns": len(agent.turns)}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the dialogs; print the table (or ``--json``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dialogs", type=int, default=12, help="how many goals (default 12), each typed and spoken")
    parser.add_argument("--snr", default="20", help="signal-to-noise ratio in dB of the spoken dialogs, or 'none' (default 20)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    snr = None if args.snr == "none" else float(args.snr)

    from tqdm import tqdm

    rng = np.random.default_rng(args.seed)
    goals = [(ITEMS[rng.integers(len(ITEMS))], PEOPLE[rng.integers(len(PEOPLE))]) for _ in range(args.dialogs)]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [(i, goal, spoken) for i, goal in enumerate(goals) for spoken in (False, True)]
        for i, goal, spoken in tqdm(jobs, desc="dialogs", file=sys.stderr):
            workspace = Path(tmp) / f"{i}-{'spoken' if spoken else 'typed'}"
            results.append(run_dialog(goal, workspace, spoken=spoken, voice=VOICES[i % len(VOICES)], snr=snr, seed=args.seed + i))
    table = []
    for spoken in (False, True):
        part = [r for r in results if r["spoken"] == spoken]
        table.append({
            "input": f"spoken, {'clean' if snr is None else f'{snr:g} dB'}" if spoken else "typed",
            "dialogs": len(part),
            "success": sum(r["success"] for r in part) / len(part),
            "turns": sum(r["turns"] for r in part) / len(part),
        })
    if args.json:
        print(json.dumps({"table": table, "dialogs": results}, indent=2))
        return 0
    print(f"{'input':<16} {'dialogs':>7} {'success':>8} {'turns':>6}")
    for t in table:
        print(f"{t['input']:<16} {t['dialogs']:>7} {t['success']:>8.1%} {t['turns']:>6.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
