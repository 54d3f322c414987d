"""Benchmark: how long the commands take to start, each beside ``python -c pass`` measured in the same run.

Run:  python benchmarks/bench_startup.py [--runs 10] [--chat-runs 3] [--modules] [--json]

Every figure is the median wall-clock time of fresh processes (min beside it), started
round-robin so that a busy moment of the machine falls on every command alike. Machines
differ two- to threefold in these numbers, so the ratio to ``python -c pass`` (the
interpreter's own start) is the figure to compare between machines.

* ``python -c pass`` and ``python -c "import dialog"``: the interpreter, and the agent's package face;
* ``ccgdialog --version``, ``ccgdialog --help``, ``ccgparse "bring a coffee to alice"``: the console
  scripts next to this interpreter (``python -m ...`` when there are none, or with ``--modules``,
  which also measures another source tree put first with ``PYTHONPATH``);
* ``ccgparse ... (no lexicon cache)``: the same parse with ``CCGDIALOG_NO_CACHE=1``, i.e. the
  lexicon files parsed and compiled anew, as on the very first run;
* ``ccgdialog chat, first prompt``: a chat on a fresh temporary workspace
  (``CCGDIALOG_WORKSPACE``), stdin a pipe, timed until the first ``robot:`` line is on stdout.

The commands run with a fresh empty workspace and their own cache directory
(``XDG_CACHE_HOME``), and with bytecode written to a temporary ``PYTHONPYCACHEPREFIX``
(so also where ``PYTHONDONTWRITEBYTECODE`` is set, the measured runs load compiled
bytecode as an installed package does); one warm-up run per command fills both.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SENTENCE = "bring a coffee to alice"


#: Run ``python -m MODULE`` instead of the console scripts (``--modules``).
_MODULES = False


def _script(name: str, module: str) -> list[str]:
    """The console script ``name`` next to this interpreter, else ``python -m module``."""
    beside = Path(sys.executable).with_name(name)
    return [str(beside)] if beside.is_file() and not _MODULES else [sys.executable, "-m", module]


def _cases() -> list[tuple[str, list[str], dict[str, str]]]:
    ccgdialog = _script("ccgdialog", "dialog.cli")
    ccgparse = _script("ccgparse", "lexicon.cli")
    return [
        ("python -c pass", [sys.executable, "-c", "pass"], {}),
        ('python -c "import dialog"', [sys.executable, "-c", "import dialog"], {}),
        ("ccgdialog --version", [*ccgdialog, "--version"], {}),
        ("ccgdialog --help", [*ccgdialog, "--help"], {}),
        (f'ccgparse "{SENTENCE}"', [*ccgparse, SENTENCE], {}),
        (f'ccgparse "{SENTENCE}" (no lexicon cache)', [*ccgparse, SENTENCE], {"CCGDIALOG_NO_CACHE": "1"}),
    ]


def _once(argv: list[str], env: dict[str, str]) -> float | None:
    """Seconds of one run, or ``None`` when the command failed (said once on stderr)."""
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seconds = time.perf_counter() - start
    if done.returncode != 0:
        print(f"{' '.join(argv)} failed ({done.returncode}): {done.stderr.decode(errors='replace')[-300:]}", file=sys.stderr)
        return None
    return seconds


def first_prompt(argv: list[str], env: dict[str, str], timeout: float) -> float:
    """Seconds from starting the chat command ``argv`` to its first robot line (then its input is closed)."""
    start = time.perf_counter()
    chat = subprocess.Popen(argv, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert chat.stdout is not None and chat.stdin is not None
        while True:
            line = chat.stdout.readline()
            if line.startswith("robot:"):
                seconds = time.perf_counter() - start
                break
            if line == "" or time.perf_counter() - start > timeout:
                raise SystemExit("ccgdialog chat ended (or timed out) before its first prompt")
        chat.stdin.close()
        chat.wait(timeout=60)
    finally:
        if chat.poll() is None:
            chat.kill()
            chat.wait()
    return seconds


def _first_prompt(base_env: dict[str, str], timeout: float) -> float:
    """Seconds from starting ``ccgdialog chat`` on a fresh workspace to its first robot line."""
    with tempfile.TemporaryDirectory(prefix="bench-chat-") as workspace:
        env = {**base_env, "CCGDIALOG_WORKSPACE": workspace}
        return first_prompt([*_script("ccgdialog", "dialog.cli"), "chat", "--no-transcript"], env, timeout)


def measure(runs: int, chat_runs: int, chat_timeout: float) -> list[dict[str, object]]:
    with tempfile.TemporaryDirectory(prefix="bench-startup-") as tmp:
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONDONTWRITEBYTECODE", "CCGDIALOG_NO_CACHE")}
        env.update(
            {
                "PYTHONPYCACHEPREFIX": os.path.join(tmp, "pycache"),
                "XDG_CACHE_HOME": os.path.join(tmp, "cache"),
                "CCGDIALOG_WORKSPACE": os.path.join(tmp, "workspace"),  # never created: nothing here writes it
            }
        )
        cases = [c for c in _cases() if _once(c[1], {**env, **c[2]}) is not None]  # warm-up: bytecode, lexicon cache
        times: dict[str, list[float]] = {label: [] for label, _, _ in cases}
        for _ in range(runs):
            for label, argv, extra in cases:
                seconds = _once(argv, {**env, **extra})
                if seconds is not None:
                    times[label].append(seconds)
        chat: list[float] = [_first_prompt(env, chat_timeout) for _ in range(chat_runs)]
        if os.path.exists(env["CCGDIALOG_WORKSPACE"]):
            shutil.rmtree(env["CCGDIALOG_WORKSPACE"])
            print("note: a command created the benchmark's workspace", file=sys.stderr)
    if chat:
        times["ccgdialog chat, first prompt (fresh workspace)"] = chat
    base = statistics.median(times["python -c pass"])
    return [
        {
            "command": label,
            "runs": len(values),
            "median_ms": statistics.median(values) * 1000,
            "min_ms": min(values) * 1000,
            "ratio": statistics.median(values) / base,
        }
        for label, values in times.items()
    ]


def _machine() -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (
        f"{platform.system()} {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"load average {load:.2f} at the start"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=10, help="runs of each command (default 10)")
    parser.add_argument("--chat-runs", type=int, default=3, help="chats timed to their first prompt (default 3; 0: none)")
    parser.add_argument("--chat-timeout", type=float, default=300.0, help="give up on a chat after this many seconds")
    parser.add_argument("--modules", action="store_true", help="run python -m MODULE instead of the console scripts")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    global _MODULES
    _MODULES = args.modules
    machine = _machine()
    print(f"measuring {args.runs} runs of each command, {args.chat_runs} chats ...", file=sys.stderr)
    rows = measure(args.runs, args.chat_runs, args.chat_timeout)
    if args.json:
        print(json.dumps({"machine": machine, "rows": rows}, indent=2))
        return 0
    print(f"{machine}\n")
    print("| command | runs | median ms | min ms | x python -c pass |")
    print("|---|---:|---:|---:|---:|")
    for r in rows:
        print(f"| `{r['command']}` | {r['runs']} | {r['median_ms']:.0f} | {r['min_ms']:.0f} | {r['ratio']:.1f}x |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
