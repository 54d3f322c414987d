"""Benchmark of the point-based solver: synthetic dialog domains and the classic POMDP files.

For each synthetic dialog domain (n items x n recipients, one task, the shipped parameters:
gamma 0.99, reports +-30) it prints |S|, |A|, |Z|, the solve time, the lower and upper bound at the
initial belief, the simulated discounted reward of the policy (seeded runs, 95% interval) and the
success rate, beside the SARSOP 60 s reference numbers quoted in issue 4. A second table gives what
the policy cache writes for it: the vectors of the policy (a symmetric solve's unfolded set), the
vectors the cache's ``.npz`` holds (the canonical ones, with the renamings that unfold them) and its
size, the SARSOP ``.policy`` XML's size (always the explicit vectors), the time to write and read
each, and the time of one action lookup (``policy.action(b)``) on beliefs of simulated dialogs. A third table
gives the SARSOP ``.policy`` export, full and pruned to the witnesses of reachable beliefs
(``dialog.pomdp.prune.prune_policy``, the default of ``ccgdialog pomdp solve``): vectors and file size of
each, the prune's time, the simulated reward of each (the pruned one read back from its file) on the
same seeded runs, the paired difference (common random numbers: run ``j`` draws the same numbers
under both policies) with its 95% interval, and the ratio of the rewards. Then the classic files
(Tiger, Hallway, Hallway2, TagAvoid from ``../shared/pomdp`` next to the repository, if present)
with their published values. When a ``pomdpsol`` binary (SARSOP) is on PATH, it solves the same
exported ``.pomdp`` files with the same time limit, and its policy is simulated the same way.

    python benchmarks/bench_solver.py                 # 4x4 .. 10x10 and the shared files, 10 s each
    python benchmarks/bench_solver.py --sizes 4,5,6,10,20 --time 10 --sims 2000 --json
    python benchmarks/bench_solver.py --sizes 4,6,8,10 --no-files   # the tables in docs/performance.md
"""

from __future__ import annotations

import os

# one core, as the targets say: keep BLAS from spreading the small products over threads
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse
import dataclasses
import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dialog.pomdp.belief import update
from dialog.pomdp.cache import cached_policy, npz_bytes, policy_path
from dialog.pomdp.cassandra import read_pomdp, write_pomdp
from dialog.pomdp.evaluate import _default_steps, _World, simulate
from dialog.model import build_dialog_model, synthetic_requests
from dialog.pomdp.policyfile import read_policy, write_policy
from dialog.pomdp import POMDP
from dialog.pomdp.prune import MAX_VECTORS, prune_policy
from dialog.pomdp.solver import solve

# Issue 4: SARSOP given 60 s on the dialog POMDPs (lower, upper, simulated reward).
SARSOP_60S = {4: (16.7, 24.7, 17.5), 5: (12.6, 25.5, 16.1), 6: (3.9, 25.9, 13.2), 10: (-21.7, 26.8, -7.1)}

# Issue 15: SARSOP's policy for the 10x10 dialog POMDP after 30 s (vectors, .policy file in MB).
SARSOP_10X10_30S = (761, 0.66)

# Published reward per run for the classic files (the HSVI2 / SARSOP papers' tables; Tiger: the
# exact optimum at the uniform start). Hallway runs end at the goal in those papers.
PUBLISHED = {"Tiger": 19.37, "Hallway": 0.51, "Hallway2": 0.35, "TagAvoid": -6.0}
END_AT_GOAL = {"Hallway", "Hallway2"}


def _shared_dir() -> Path | None:
    here = Path(__file__).resolve().parent.parent
    for candidate in (here.parent / "shared" / "pomdp", here / "shared" / "pomdp"):
        if candidate.is_dir():
            return candidate
    return None


def _sarsop(path: Path, seconds: float, out: Path) -> tuple[float | None, float | None, float]:
    """Run pomdpsol on ``path``; return (lower, upper, seconds) parsed from its summary."""
    start = time.perf_counter()
    proc = subprocess.run(
        ["pomdpsol", "--timeout", str(seconds), "--precision", "0.001", "-o", str(out), str(path)],
        capture_output=True, text=True, check=False,
    )
    elapsed = time.perf_counter() - start
    # the last progress row: "  time  #Trial  #Backup  LBound  UBound  Precision  #Alphas  #Beliefs"
    rows = [line.split() for line in proc.stdout.splitlines() if re.match(r"^\s*[\d.]+\s+\d+\s+\d+\s+-?[\d.]", line)]
    if not rows:
        return None, None, elapsed
    last = rows[-1]
    return float(last[3]), float(last[4]), elapsed


def _row(name: str, pomdp, result, ev, ref: str) -> dict:
    return {
        "domain": name, "S": pomdp.n_states, "A": pomdp.n_actions, "Z": pomdp.n_observations,
        "seconds": round(result.seconds, 2), "lower": round(result.lower, 3), "upper": round(result.upper, 3),
        "gap": round(result.upper - result.lower, 3), "reward": round(ev.mean, 3), "half_width": round(ev.half_width, 3),
        "success": None if ev.success_rate is None else round(ev.success_rate, 4),
        "turns": round(ev.mean_turns, 2), "vectors": result.n_vectors, "reference": ref,
    }


def _beliefs(pomdp: POMDP, policy, runs: int = 20, steps: int = 15, seed: int = 0) -> list[np.ndarray]:
    """Beliefs of simulated dialogs that follow ``policy`` (seeded), start belief first."""
    rng = np.random.default_rng(seed)
    start = np.asarray(pomdp.start, dtype=np.float64)
    out = []
    for _ in range(runs):
        b, s = start.copy(), int(rng.choice(pomdp.n_states, p=start))
        for _ in range(steps):
            out.append(b)
            a = policy.action(b)
            row = pomdp.transitions[a][[s]].toarray().ravel() if hasattr(pomdp.transitions[a], "toarray") else np.asarray(pomdp.transitions[a][s])
            if row.sum() <= 0:
                break
            s = int(rng.choice(pomdp.n_states, p=row / row.sum()))
            o = pomdp.observation_probs[a, s]
            z = int(rng.choice(o.size, p=o / o.sum()))
            try:
                b = update(pomdp, b, a, z)
            except ValueError:
                break
    return out


def _files(name: str, pomdp: POMDP, policy, tmp: Path) -> dict:
    """What the policy cache writes for ``policy``: vectors, sizes, write / read / lookup times."""
    xml = policy_path(pomdp, tmp)
    xml.parent.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    write_policy(policy, xml, model=f"{xml.stem}.pomdp")
    xml_write = time.perf_counter() - t
    t = time.perf_counter()
    data = npz_bytes(policy)
    xml.with_suffix(".npz").write_bytes(data)
    npz_write = time.perf_counter() - t
    t = time.perf_counter()
    loaded = cached_policy(pomdp, tmp)
    npz_read = time.perf_counter() - t
    t = time.perf_counter()
    read_policy(xml, pomdp=pomdp)
    xml_read = time.perf_counter() - t
    assert loaded is not None and np.array_equal(loaded.vectors, policy.vectors)
    beliefs = _beliefs(pomdp, policy)
    t = time.perf_counter()
    for b in beliefs:
        loaded.action(b)
    lookup = (time.perf_counter() - t) / len(beliefs)
    plain = len(npz_bytes(dataclasses.replace(policy, renamed=None)))  # the .npz before the compact form
    written = policy.renamed.base.shape[0] if policy.renamed is not None else policy.vectors.shape[0]
    return {"domain": name, "vectors": int(policy.vectors.shape[0]), "written": int(written),
            "renamings": 0 if policy.renamed is None else int(policy.renamed.renamings.shape[0]),
            "npz_bytes": len(data), "plain_npz_bytes": plain, "xml_bytes": xml.stat().st_size, "npz_write": round(npz_write, 4),
            "npz_read": round(npz_read, 4), "xml_write": round(xml_write, 3), "xml_read": round(xml_read, 3),
            "lookup_ms": round(1e3 * lookup, 4)}


def _paired_returns(pomdp: POMDP, policy, sims: int, seed: int) -> np.ndarray:
    """The discounted return of each of ``sims`` runs of ``policy``, run ``j`` drawing its start state,
    successor states and observations from its own row of numbers drawn once from ``seed`` (so two
    policies meet the same dialog in run ``j`` and their returns can be compared run by run). The
    draws follow :func:`dialog.pomdp.simulate` (the same sampling tables)."""
    world = _World(pomdp)
    steps = _default_steps(pomdp)
    rng = np.random.default_rng(seed)
    u_start, u = rng.random(sims), rng.random((steps, 2, sims))
    states = np.minimum(np.searchsorted(world.cum_start, u_start * world.cum_start[-1], side="right"), world.n_s - 1)
    beliefs = np.repeat(np.asarray(pomdp.start, dtype=np.float64)[None, :], sims, axis=0)
    ret = np.zeros(sims)
    active = ~world.terminal[states]
    discount = 1.0
    for t in range(steps):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        b = beliefs[idx]
        acts = policy.actions[np.argmax(b @ policy.vectors.T, axis=1)]
        ret[idx] += discount * world.R[acts, states[idx]]
        s2 = world.next_states(acts, states[idx], u[t, 0, idx])
        z = world.observations(acts, s2, u[t, 1, idx])
        nb = world.propagate(b, acts) * world.O[acts, :, z]
        mass = nb.sum(axis=1)
        beliefs[idx] = nb / np.where(mass > 0, mass, 1.0)[:, None]
        states[idx] = s2
        active[idx[world.terminal[s2]]] = False
        discount *= pomdp.discount
    return ret


def _export(name: str, pomdp: POMDP, policy, tmp: Path, sims: int, seed: int, end_at_goal: bool) -> dict:
    """The SARSOP export of ``policy``, all vectors and pruned: vectors, sizes, rewards, paired difference."""
    tmp.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    pruned = prune_policy(pomdp, policy, "reachable")
    prune_s = time.perf_counter() - t
    full_file, pruned_file = tmp / "full.policy", tmp / "pruned.policy"
    write_policy(policy, full_file)
    write_policy(pruned, pruned_file)
    back = read_policy(pruned_file, pomdp=pomdp)  # the file, through the project's own reader
    assert np.array_equal(back.vectors, pruned.vectors) and np.array_equal(back.actions, pruned.actions)
    full_ev = simulate(pomdp, policy, sims=sims, seed=seed, end_on_positive_reward=end_at_goal)
    pruned_ev = simulate(pomdp, back, sims=sims, seed=seed, end_on_positive_reward=end_at_goal)
    diff = _paired_returns(pomdp, back, sims, seed) - _paired_returns(pomdp, policy, sims, seed)
    half = 1.96 * float(diff.std(ddof=1)) / np.sqrt(sims)
    return {"domain": name, "vectors": int(policy.vectors.shape[0]), "pruned_vectors": int(pruned.vectors.shape[0]),
            "xml_bytes": full_file.stat().st_size, "pruned_xml_bytes": pruned_file.stat().st_size,
            "prune_s": round(prune_s, 2), "reward": round(full_ev.mean, 3), "half_width": round(full_ev.half_width, 3),
            "pruned_reward": round(pruned_ev.mean, 3), "pruned_half_width": round(pruned_ev.half_width, 3),
            "paired_diff": round(float(diff.mean()), 3), "paired_half_width": round(half, 3),
            "runs_differing": int(np.count_nonzero(diff)),
            "reward_ratio": round(pruned_ev.mean / full_ev.mean, 4) if full_ev.mean else None}


def _print_export(rows: list[dict]) -> None:
    head = f"{'domain':<16}{'vectors':>9}{'pruned':>8}{'.policy':>11}{'pruned':>10}{'prune s':>9}" \
           f"{'reward (95% CI)':>18}{'pruned':>16}{'paired diff':>16}{'differ':>8}{'ratio':>8}"
    print(head)
    print("-" * len(head))
    for r in rows:
        ratio = "-" if r["reward_ratio"] is None else f"{r['reward_ratio']:.3f}"
        print(f"{r['domain']:<16}{r['vectors']:>9}{r['pruned_vectors']:>8}{_size(r['xml_bytes']):>11}{_size(r['pruned_xml_bytes']):>10}"
              f"{r['prune_s']:>9.1f}{r['reward']:>10.2f} ± {r['half_width']:<5.2f}{r['pruned_reward']:>9.2f} ± {r['pruned_half_width']:<5.2f}"
              f"{r['paired_diff']:>+9.2f} ± {r['paired_half_width']:<5.2f}{r['runs_differing']:>7}{ratio:>8}")


def _print_files(rows: list[dict]) -> None:
    head = f"{'domain':<16}{'vectors':>9}{'plain .npz':>12}{'.npz vectors':>14}{'renamings':>11}{'.npz':>10}{'write s':>9}{'read s':>8}" \
           f"{'.policy XML':>13}{'write s':>9}{'read s':>8}{'lookup ms':>11}"
    print(head)
    print("-" * len(head))
    for r in rows:
        print(f"{r['domain']:<16}{r['vectors']:>9}{_size(r['plain_npz_bytes']):>12}{r['written']:>14}{r['renamings']:>11}{_size(r['npz_bytes']):>10}{r['npz_write']:>9.3f}"
              f"{r['npz_read']:>8.3f}{_size(r['xml_bytes']):>13}{r['xml_write']:>9.2f}{r['xml_read']:>8.2f}{r['lookup_ms']:>11.3f}")


def _size(n: int) -> str:
    return f"{n / 1e6:.2f} MB" if n >= 1e5 else f"{n / 1e3:.1f} kB"


def _print_table(rows: list[dict]) -> None:
    head = f"{'domain':<16}{'|S|':>5}{'|A|':>5}{'|Z|':>5}{'time s':>8}{'lower':>9}{'upper':>9}{'gap':>8}" \
           f"{'reward (95% CI)':>20}{'success':>9}{'turns':>7}   reference"
    print(head)
    print("-" * len(head))
    for r in rows:
        succ = "-" if r["success"] is None else f"{r['success']:.3f}"
        reward = f"{r['reward']:.2f} ± {r['half_width']:.2f}"
        print(f"{r['domain']:<16}{r['S']:>5}{r['A']:>5}{r['Z']:>5}{r['seconds']:>8.1f}{r['lower']:>9.2f}{r['upper']:>9.2f}"
              f"{r['gap']:>8.2f}{reward:>20}{succ:>9}{r['turns']:>7.1f}   {r['reference']}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", default="4,5,6,10", help="comma-separated n for n x n dialog domains")
    parser.add_argument("--time", type=float, default=10.0, help="solve time limit per domain in seconds")
    parser.add_argument("--sims", type=int, default=2000, help="simulated runs per policy")
    parser.add_argument("--seed", type=int, default=1, help="simulation seed")
    parser.add_argument("--no-files", action="store_true", help="skip the classic .pomdp files")
    parser.add_argument("--files-time", type=float, default=None, help="time limit for the classic files (default --time)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON instead of a table")
    args = parser.parse_args(argv)
    sarsop = shutil.which("pomdpsol") is not None
    rows: list[dict] = []
    tmp = Path(tempfile.mkdtemp(prefix="bench_solver_"))
    jobs: list[tuple[str, POMDP, bool, str]] = []
    files: list[dict] = []
    exports: list[dict] = []
    for n in (int(x) for x in args.sizes.split(",") if x.strip()):
        pomdp = build_dialog_model(synthetic_requests(n, n)).pomdp
        sarsop_ref = SARSOP_60S.get(n)
        text = f"SARSOP 60 s: {sarsop_ref[0]} / {sarsop_ref[1]}, reward {sarsop_ref[2]}" if sarsop_ref else ""
        jobs.append((f"dialog {n}x{n}", pomdp, False, text))
    shared = None if args.no_files else _shared_dir()
    if shared is not None:
        for name in ("Tiger", "Hallway", "Hallway2", "TagAvoid"):
            path = shared / f"{name}.pomdp"
            if path.exists():
                jobs.append((name, read_pomdp(path), name in END_AT_GOAL, f"published {PUBLISHED[name]}"))
    for name, pomdp, end_at_goal, ref in jobs:
        limit = args.time if name.startswith("dialog") or args.files_time is None else args.files_time
        print(f"solving {name} ({limit:g} s) ...", file=sys.stderr)
        result = solve(pomdp, time_limit=limit)
        ev = simulate(pomdp, result.policy, sims=args.sims, seed=args.seed, end_on_positive_reward=end_at_goal)
        rows.append(_row(name, pomdp, result, ev, ref))
        files.append(_files(name, pomdp, result.policy, tmp / re.sub(r"\W+", "_", name)))
        exports.append(_export(name, pomdp, result.policy, tmp / (re.sub(r"\W+", "_", name) + "_export"),
                               args.sims, args.seed, end_at_goal))
        if sarsop:
            file = tmp / (re.sub(r"\W+", "_", name) + ".pomdp")
            write_pomdp(pomdp, file)
            out = tmp / (file.stem + ".policy")
            lo, up, secs = _sarsop(file, limit, out)
            if out.exists():
                policy = read_policy(out, pomdp=pomdp)
                sev = simulate(pomdp, policy, sims=args.sims, seed=args.seed, end_on_positive_reward=end_at_goal)
                rows.append({"domain": f"  SARSOP {limit:g}s", "S": pomdp.n_states, "A": pomdp.n_actions,
                             "Z": pomdp.n_observations, "seconds": round(secs, 2),
                             "lower": lo if lo is not None else float("nan"),
                             "upper": up if up is not None else float("nan"),
                             "gap": (up - lo) if lo is not None and up is not None else float("nan"),
                             "reward": round(sev.mean, 3), "half_width": round(sev.half_width, 3),
                             "success": None if sev.success_rate is None else round(sev.success_rate, 4),
                             "turns": round(sev.mean_turns, 2), "vectors": policy.vectors.shape[0], "reference": ""})
                files.append({**_files(f"  SARSOP {limit:g}s", pomdp, policy, tmp / (file.stem + "_sarsop")),
                              "xml_bytes": out.stat().st_size})
    shutil.rmtree(tmp, ignore_errors=True)
    if args.json:
        print(json.dumps({"solves": rows, "files": files, "export": exports}, indent=1))
    else:
        print(f"ccgdialog solver, time limit {args.time:g} s, {args.sims} simulated runs (seed {args.seed}); "
              f"pomdpsol {'found' if sarsop else 'not on PATH'}")
        _print_table(rows)
        print("Hallway/Hallway2: bounds are for the file's reset-at-goal model; rewards are per run ending at the goal.")
        print()
        print("What the policy cache writes (vectors: the policy's; .npz vectors: those the .npz holds, a symmetric")
        print("solve's canonical ones with the renamings that unfold them; plain .npz: the same policy in the layout")
        print("before the compact form; the .policy XML holds every vector explicitly).")
        if not sarsop:
            print(f"Issue 15's SARSOP reference at 10x10 (30 s, its own figures): {SARSOP_10X10_30S[0]} vectors, "
                  f"{SARSOP_10X10_30S[1]} MB .policy file.")
        _print_files(files)
        print()
        print("The SARSOP .policy export: every vector, and pruned to the witnesses of reachable beliefs (the")
        print(f"default of 'ccgdialog pomdp solve', at most {MAX_VECTORS} vectors); rewards on the same seeded runs, the pruned")
        print("policy read back from its file; paired diff: pruned minus full, run by run on common random numbers;")
        print("differ: runs whose return changed; ratio: pruned / full mean reward.")
        _print_export(exports)
    return 0


if __name__ == "__main__":
    sys.exit(main())
