"""Model building and file I/O speed: dialog/knowledge POMDPs, Cassandra files, SARSOP policies.

Run: ``python benchmarks/bench_pomdp_io.py`` (prints Markdown tables; best of 3 runs each).
The shared benchmark files are looked up in ``<repo>/../shared/pomdp/`` and skipped if absent.
"""

from __future__ import annotations

import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dialog.pomdp.cache import get_or_solve
from dialog.pomdp.cassandra import dumps, loads, read_pomdp
from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.policyfile import dumps_policy, loads_policy

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "pomdp"


def best(fn: Callable[[], Any], repeat: int = 3) -> tuple[float, Any]:
    """The fastest of ``repeat`` runs (seconds) and the last result."""
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def models() -> None:
    print("| track | domain | \\|S\\| | \\|A\\| | \\|Z\\| | build s | .pomdp lines | write s | read s |")
    print("|---|---|---|---|---|---|---|---|---|")
    for n in (4, 5, 6, 10, 20):
        reqs = synthetic_requests(n, n)
        for track, build in (("dialog", build_dialog_model), ("knowledge", build_knowledge_model)):
            t_build, model = best(lambda: build(reqs))
            p = model.pomdp
            t_write, text = best(lambda: dumps(p))
            t_read, _ = best(lambda: loads(text))
            print(
                f"| {track} | {n}x{n} | {p.n_states} | {p.n_actions} | {p.n_observations} | {t_build:.3f} | "
                f"{text.count(chr(10))} | {t_write:.3f} | {t_read:.3f} |"
            )


def shared_files() -> None:
    if not SHARED.is_dir():
        print(f"(shared benchmark files not found in {SHARED}; skipped)")
        return
    print("| file | \\|S\\| | \\|A\\| | \\|Z\\| | read s |")
    print("|---|---|---|---|---|")
    for name in ("Tiger", "Hallway", "Hallway2", "TagAvoid"):
        path = SHARED / f"{name}.pomdp"
        if not path.is_file():
            continue
        t, p = best(lambda: read_pomdp(path))
        print(f"| {name} | {p.n_states} | {p.n_actions} | {p.n_observations} | {t:.3f} |")


def policies() -> None:
    rng = np.random.default_rng(0)
    print("| vectors x length | write s | read s | cache hit s |")
    print("|---|---|---|---|")
    for k, n in ((100, 17), (1000, 37), (2000, 121), (5000, 441)):
        policy = AlphaVectorPolicy(np.round(rng.normal(size=(k, n)) * 30, 6), rng.integers(0, 5, size=k), 5)
        t_write, text = best(lambda: dumps_policy(policy))
        t_read, _ = best(lambda: loads_policy(text, n_actions=5))
        print(f"| {k} x {n} | {t_write:.3f} | {t_read:.3f} | |")
    for n, k in ((6, 1000), (20, 5000)):
        pomdp = build_dialog_model(synthetic_requests(n, n)).pomdp
        with tempfile.TemporaryDirectory() as ws:
            stub = AlphaVectorPolicy(
                rng.normal(size=(k, pomdp.n_states)), rng.integers(0, pomdp.n_actions, size=k), pomdp.n_actions
            )
            get_or_solve(pomdp, ws, lambda p, warm_start=None: stub)
            t_hit, hit = best(lambda: get_or_solve(pomdp, ws, lambda p, warm_start=None: stub))
            assert hit.from_cache
            print(f"| {k} x {pomdp.n_states} ({n}x{n} dialog model: fingerprint + cached .npz) | | | {t_hit:.3f} |")


def main() -> int:
    print("### Models: build, write and read (seconds, best of 3)\n")
    models()
    print("\n### Shared Cassandra benchmarks: read (seconds, best of 3)\n")
    shared_files()
    print("\n### SARSOP policy files (seconds, best of 3)\n")
    policies()
    return 0


if __name__ == "__main__":
    sys.exit(main())
