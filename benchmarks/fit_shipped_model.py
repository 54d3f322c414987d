"""The shipped domain's noise model, fitted from simulated chats with the real agent.

Runs N dialogs of the chat agent (each on a fresh workspace of the shipped domain, one shared
policy cache) with a simulated person who types with typos, drops and swaps words, mishears
values and names people and items the robot does not know
(:func:`dialog.experiments.transcripts.simulate_transcripts`); then fits the noise model from
the transcripts of the confirmed dialogs (:mod:`dialog.experiments.fit`) and prints the table.

Writes ``OUT/transcripts/*.jsonl``, ``OUT/fit.json`` (the ``fitted`` section) and ``OUT/fit.png``;
it changes no workspace (``ccgdialog model fit OUT/transcripts --workspace W`` writes one).

Usage::

    python benchmarks/fit_shipped_model.py --dialogs 300 --seed 0 --out fit-run
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    from dialog.experiments.simulate import NoiseModel
    from dialog.experiments.transcripts import simulate_transcripts
    from dialog.experiments.fit import count_noise, fit_noise, plot_noise_fit, read_transcripts
    from grammars import atomic_write

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dialogs", type=int, default=300, help="how many dialogs (default 300)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the goals, the words and the agent (default 0)")
    parser.add_argument("--out", type=Path, required=True, help="directory for the transcripts and the fit (emptied)")
    parser.add_argument("--typo", type=float, default=0.1, help="probability of a typo in an answer (default 0.1)")
    parser.add_argument("--mishear", type=float, default=0.05, help="probability that a value is misheard (default 0.05)")
    parser.add_argument("--smoothing", type=float, default=1.0, help="pseudo-counts per outcome (default 1)")
    args = parser.parse_args(argv)
    transcripts = args.out / "transcripts"
    shutil.rmtree(transcripts, ignore_errors=True)
    began = time.perf_counter()
    simulate_transcripts(transcripts, args.dialogs, args.seed, noise=NoiseModel(mishear=args.mishear), typo=args.typo)
    seconds = time.perf_counter() - began
    read = read_transcripts([transcripts])
    fit = fit_noise(count_noise(read.dialogs), args.smoothing)
    atomic_write(args.out / "fit.json", json.dumps({"fitted": fit.to_section()}, indent=2) + "\n")
    plot_noise_fit(fit, args.out / "fit.png")
    print(f"{args.dialogs} dialogs (seed {args.seed}, typo {args.typo}, mishear {args.mishear}) in {seconds:.0f} s; "
          f"{len(read.confirmed)} confirmed")
    print(fit.source)
    print()
    print(fit.table())
    print(f"\nwrote {args.out / 'fit.json'} and {args.out / 'fit.png'}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
