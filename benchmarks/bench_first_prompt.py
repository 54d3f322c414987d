"""Time to the first prompt of ``ccgdialog chat`` on a fresh workspace of the shipped domain.

Each run starts ``python -m dialog.cli chat`` in a new empty workspace (``CCGDIALOG_WORKSPACE``)
and measures the wall time from the start of the process to the first ``robot:`` line on its
stdout; ``bye`` then ends the dialog. ``python -c pass`` is timed the same way in the same run,
so the figures can be compared across machines. With ``--cold-cache`` every run also gets an
empty ``XDG_CACHE_HOME`` (the compiled-lexicon cache is missed, as on the very first start after
installing); ``--no-shipped`` shows what a first chat costs without the shipped policies (each
run then solves the dialog policy).

Usage::

    python benchmarks/bench_first_prompt.py                 # median of 5 runs
    python benchmarks/bench_first_prompt.py --runs 9 --cold-cache --json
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


def _first_prompt(env: dict[str, str]) -> float:
    began = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "dialog.cli", "chat", "--no-transcript"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env, text=True,
    )
    assert proc.stdout is not None and proc.stdin is not None
    line = proc.stdout.readline()
    seconds = time.perf_counter() - began
    proc.stdin.write("bye\n")
    proc.stdin.close()
    proc.stdout.read()
    proc.wait()
    if not line.startswith("robot:"):
        raise SystemExit(f"no prompt from ccgdialog chat (got {line!r})")
    return seconds


def _python_pass() -> float:
    began = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - began


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5, help="runs of each (default 5)")
    parser.add_argument("--cold-cache", action="store_true", help="an empty XDG_CACHE_HOME for every run")
    parser.add_argument("--no-shipped", action="store_true", help="hide the shipped policies (every run solves)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    chats, passes = [], []
    with tempfile.TemporaryDirectory(prefix="bench-first-prompt-") as root:
        for i in range(max(1, args.runs)):
            env = dict(os.environ, CCGDIALOG_WORKSPACE=os.path.join(root, f"ws{i}"), CCGDIALOG_PROGRESS="none")
            if args.cold_cache:
                env["XDG_CACHE_HOME"] = os.path.join(root, f"cache{i}")
            if args.no_shipped:
                env["CCGDIALOG_NO_SHIPPED_POLICIES"] = "1"
            passes.append(_python_pass())
            chats.append(_first_prompt(env))
    result = {
        "runs": len(chats),
        "first_prompt_median_s": statistics.median(chats),
        "first_prompt_max_s": max(chats),
        "python_pass_median_s": statistics.median(passes),
        "cold_cache": args.cold_cache,
        "shipped_policies": not args.no_shipped,
    }
    if args.json:
        print(json.dumps(result))
    else:
        print(f"first prompt of ccgdialog chat on a fresh workspace: median {result['first_prompt_median_s']:.2f} s, "
              f"max {result['first_prompt_max_s']:.2f} s over {result['runs']} runs "
              f"({'cold' if args.cold_cache else 'warm'} lexicon cache, shipped policies {'off' if args.no_shipped else 'on'}); "
              f"python -c pass: median {result['python_pass_median_s']:.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
