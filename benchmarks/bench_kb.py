"""Benchmark: one entity addition + requests() against a full reload, at 10, 100 and 1,000 entities.

Run:  python benchmarks/bench_kb.py [--sizes 10 100 1000] [--additions 20] [--json]

Times are wall-clock (median and maximum) and CPU (median, ``time.process_time``;
on a shared machine the wall clock also counts waiting for a core).

A synthetic domain of N entities has N/2 items and N/2 people (one task,
delivery), so (N/2)^2 requests. Each addition alternates a new person (adds
N/2 requests) and a new item. "memory" is an in-memory KB; "workspace" writes
the entity file atomically (fsync) under the lock, as every real change does.
The peer is the in-process full reload: a fresh KnowledgeBase over the same
workspace files, plus requests().
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time

from kb import KnowledgeBase


def _additions(kb: KnowledgeBase, count: int, tag: str) -> tuple[list[float], list[float]]:
    """Wall-clock and CPU seconds of ``count`` additions, each followed by requests()."""
    wall, cpu = [], []
    for k in range(count):
        kind = "recipient" if k % 2 == 0 else "item"
        start, start_cpu = time.perf_counter(), time.process_time()
        kb.add_entity(kind, f"{tag} {kind} {k}")
        kb.requests()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return wall, cpu


def measure(size: int, additions: int, reloads: int) -> dict[str, float]:
    half = size // 2
    memory = KnowledgeBase.synthetic(half, half)
    requests = len(memory.requests())
    mem_times, mem_cpu = _additions(memory, additions, "m")
    texts = {path.rsplit("/", 1)[1]: text for path, text in memory.sources().items()}
    mem_reload, mem_reload_cpu = [], []
    for _ in range(reloads):
        start, start_cpu = time.perf_counter(), time.process_time()
        fresh = KnowledgeBase.in_memory(texts)
        fresh.requests()
        mem_reload.append(time.perf_counter() - start)
        mem_reload_cpu.append(time.process_time() - start_cpu)
    assert fresh == memory, "the reloaded KB differs from the incrementally grown one"
    with tempfile.TemporaryDirectory() as workspace:
        kb = KnowledgeBase.synthetic(half, half, workspace=workspace)
        file_times, file_cpu = _additions(kb, additions, "w")
        reload_times, reload_cpu = [], []
        for _ in range(reloads):
            start, start_cpu = time.perf_counter(), time.process_time()
            again = KnowledgeBase(workspace)
            again.requests()
            reload_times.append(time.perf_counter() - start)
            reload_cpu.append(time.process_time() - start_cpu)
        assert again == kb, "the reloaded KB differs from the incrementally grown one"
        incremental = kb.incremental
    ms = 1000.0
    return {
        "entities": size,
        "requests": requests,
        "add_memory_median_ms": statistics.median(mem_times) * ms,
        "add_memory_max_ms": max(mem_times) * ms,
        "add_memory_cpu_median_ms": statistics.median(mem_cpu) * ms,
        "add_workspace_median_ms": statistics.median(file_times) * ms,
        "add_workspace_max_ms": max(file_times) * ms,
        "add_workspace_cpu_median_ms": statistics.median(file_cpu) * ms,
        "full_reload_memory_ms": statistics.median(mem_reload) * ms,
        "full_reload_memory_cpu_ms": statistics.median(mem_reload_cpu) * ms,
        "full_reload_ms": statistics.median(reload_times) * ms,
        "full_reload_cpu_ms": statistics.median(reload_cpu) * ms,
        "incremental": incremental,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 100, 1000])
    parser.add_argument("--additions", type=int, default=20)
    parser.add_argument("--reloads", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    rows = []
    for size in args.sizes:
        print(f"measuring {size} entities ...", file=sys.stderr)
        rows.append(measure(size, args.additions, args.reloads))
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    print(
        "| entities | requests | add + requests, memory: median / max / CPU ms | full reload, memory: wall / CPU ms "
        "| add + requests, workspace: median / max / CPU ms | full reload, workspace: wall / CPU ms "
        "| speed-up (wall) memory / workspace |"
    )
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        mem_speedup = r["full_reload_memory_ms"] / r["add_memory_median_ms"]
        file_speedup = r["full_reload_ms"] / r["add_workspace_median_ms"]
        print(
            f"| {r['entities']:,} | {r['requests']:,} "
            f"| {r['add_memory_median_ms']:.1f} / {r['add_memory_max_ms']:.1f} / {r['add_memory_cpu_median_ms']:.1f} "
            f"| {r['full_reload_memory_ms']:.1f} / {r['full_reload_memory_cpu_ms']:.1f} "
            f"| {r['add_workspace_median_ms']:.1f} / {r['add_workspace_max_ms']:.1f} / {r['add_workspace_cpu_median_ms']:.1f} "
            f"| {r['full_reload_ms']:.1f} / {r['full_reload_cpu_ms']:.1f} | {mem_speedup:.1f}x / {file_speedup:.1f}x |"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
