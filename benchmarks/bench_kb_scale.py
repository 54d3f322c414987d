"""Benchmark: the knowledge base and the lexicon of an office building, up to 50 items x 200 people.

Run:  python benchmarks/bench_kb_scale.py [--shapes 5x5 20x50 50x200] [--additions 20] [--runs 3] [--json]

Each shape ITEMSxPEOPLE is a fresh workspace grown through the public API from the shipped
domain (5 items, 5 people, 4 rooms, 3 tasks): ``dialog.growth.open_kb(ws).add_entity`` adds
``item K`` and ``person K`` to the KB and their words to the workspace lexicon, as
``ccgdialog kb add`` and the agent do. At 50x200 that is 10,000 delivery requests to people
(10,200 with the rooms) plus 204 guidances and 204 navigations, and a lexicon of 254 names.

Per shape, wall-clock milliseconds (medians; a "fresh process" figure is timed inside a new
interpreter, imports included, and is the median over ``--runs`` processes):

* add + requests: ``KnowledgeBase.add_entity`` (under the lock, atomic fsync'd write, the
  incremental grounding) and then ``requests()``, alternating a person and an item; the peer is
  clingo grounding and solving the same program from scratch (``clingo.Control``, every ``.lp``
  file, ``ground``, ``solve`` collecting the atoms) in this process, and the ratio is peer / ours;
  after the additions the requests are compared with a fresh load's, and the run stops if they differ;
  "memory" is the same addition to an in-memory KB of the same files (no lock, no disk write);
* open: ``KnowledgeBase(ws)`` and ``requests()`` in a fresh process (and in this process);
* validate: ``validate(request)`` of a valid and of an invalid request (microseconds);
* lexicon add: ``lexicon.writer.add_lexeme`` of a new person's word (lock, checks, atomic write)
  in a process that has read the lexicon before, as the agent has; the peer is reading and
  compiling the same lexicon files from scratch (lark parse + ``compile_entries``) in this process;
  the grammar reload after it is ``lexicon.grammar.workspace_lexicon`` as the agent calls it;
* lexicon add, fresh process: the same insertion in a new interpreter (imports included) after a process
  that loaded the grammar, as ``ccgdialog kb add`` does it without the KB and the ``dialog`` imports;
* grammar load, fresh process: ``workspace_lexicon(ws)`` with the compile cache off
  (``CCGDIALOG_NO_CACHE=1``: lark imported, every file parsed and compiled) and from a warm cache;
* parse: ``bring item K to person M`` and ``bring coffee to person M`` with the workspace grammar
  (a warm parser; the first parse, which builds the parser's indexes, is reported apart);
* agent start-up (the KB and lexicon part), fresh process: open the KB, load the grammar, the
  start-up repair of words (``give_words_to_entities`` / ``_roles``), the NLG templates with the KB's
  names, and the request list as the agent takes it (``dialog._agent_backends.kb_requests``) — what
  ``dialog.Agent.__init__`` does before it builds and solves its POMDPs, which this does not measure.

The caches (``XDG_CACHE_HOME``) are a temporary directory of this run.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

_CHILD_OPEN = """
import sys, time
t = time.perf_counter()
from kb import KnowledgeBase
kb = KnowledgeBase(sys.argv[1]); n = len(kb.requests())
print((time.perf_counter() - t) * 1000)
"""

_CHILD_GRAMMAR = """
import sys, time
t = time.perf_counter()
from lexicon.grammar import workspace_lexicon
g = workspace_lexicon(sys.argv[1]); n = len(g.entries)
print((time.perf_counter() - t) * 1000)
"""

_CHILD_ADD_WORD = """
import sys, time
t = time.perf_counter()
from lexicon.grammar import workspace_lexicon_dir
from lexicon.writer import add_lexeme
add_lexeme(workspace_lexicon_dir(sys.argv[1]), "fresh person " + sys.argv[2], "fresh_person_" + sys.argv[2], "pe")
print((time.perf_counter() - t) * 1000)
"""

_CHILD_STARTUP = """
import sys, time
from pathlib import Path
t = time.perf_counter()
from dialog import _agent_backends as backends
from dialog.growth import give_words_to_entities, give_words_to_roles
from dialog.nlg import Templates
ws = Path(sys.argv[1])
kb = backends.open_kb(ws)
grammar = backends.load_grammar(ws)
repaired = give_words_to_entities(ws, kb, grammar)
if give_words_to_roles(ws, kb, grammar) or repaired:
    grammar = backends.load_grammar(ws)
templates = Templates.load(ws, backends.kb_names(kb), backends.kb_kinds(kb))
requests = backends.kb_requests(kb)
print((time.perf_counter() - t) * 1000)
"""


def _ms(start: float) -> float:
    return (time.perf_counter() - start) * 1000.0


def build(workspace: Path, items: int, people: int) -> float:
    """Grow the shipped domain of ``workspace`` to ``items`` x ``people`` (KB and lexicon); return seconds."""
    from dialog.growth import open_kb

    start = time.perf_counter()
    kb = open_kb(workspace)
    for k in range(len(kb.items()) + 1, items + 1):
        kb.add_entity("item", f"item {k}")
    for k in range(len(kb.recipients()) + 1, people + 1):
        kb.add_entity("recipient", f"person {k}")
    return time.perf_counter() - start


def _child(code: str, workspace: Path, env: dict[str, str], runs: int) -> float:
    times = []
    for run in range(runs):
        out = subprocess.run([sys.executable, "-c", code, str(workspace), str(run)], env=env, capture_output=True, text=True)
        if out.returncode != 0:
            raise SystemExit(f"a measuring process failed:\n{out.stderr}")
        times.append(float(out.stdout.strip().splitlines()[-1]))
    return statistics.median(times)


def _scratch_solve(workspace: Path) -> float:
    """Milliseconds for clingo to ground and solve the workspace's program from scratch (the peer)."""
    import clingo

    texts = [p.read_text(encoding="utf-8") for p in sorted((workspace / "kb").glob("*.lp"))]
    start = time.perf_counter()
    ctl = clingo.Control(["--warn=none", "--enum-mode=cautious", "--models=0"])
    for text in texts:
        ctl.add("base", [], text)
    ctl.ground([("base", [])])
    atoms: list[object] = []
    ctl.solve(on_model=lambda m: atoms.append(m.symbols(atoms=True)))
    return _ms(start)


def measure(shape: tuple[int, int], additions: int, runs: int, root: Path, env: dict[str, str]) -> dict[str, object]:
    from kb import KnowledgeBase, Request
    from lexicon.format import compile_entries, parse_lexicon, parse_types
    from lexicon.grammar import lexicon_files, workspace_lexicon, workspace_lexicon_dir
    from lexicon.writer import add_lexeme

    items, people = shape
    workspace = root / f"ws-{items}x{people}"
    print(f"{items}x{people}: building the workspace ...", file=sys.stderr)
    built = build(workspace, items, people)
    kb = KnowledgeBase(workspace)
    counts = kb.counts()
    row: dict[str, object] = {
        "shape": f"{items}x{people}",
        "items": counts["item"],
        "people": counts["recipient"],
        "rooms": counts["room"],
        "requests": counts["requests"],
        "build_s": built,
    }
    print(f"{items}x{people}: measuring ...", file=sys.stderr)
    # The KB: one addition and the request list, against clingo solving it all from scratch.
    peer, peer_cpu = [], []
    for _ in range(runs):
        start_cpu = time.process_time()
        peer.append(_scratch_solve(workspace))
        peer_cpu.append((time.process_time() - start_cpu) * 1000.0)
    adds = []
    for k in range(additions):
        kind = "recipient" if k % 2 == 0 else "item"
        start = time.perf_counter()
        kb.add_entity(kind, f"bench {kind} {k}")
        kb.requests()
        adds.append(_ms(start))
    if KnowledgeBase(workspace).requests() != kb.requests():
        raise SystemExit(f"{items}x{people}: the incrementally grown requests differ from a fresh load's")
    memory = KnowledgeBase.in_memory({p.name: p.read_text(encoding="utf-8") for p in (workspace / "kb").glob("*.lp")})
    memory_adds, memory_cpu = [], []
    for k in range(additions):
        kind = "recipient" if k % 2 == 0 else "item"
        start, start_cpu = time.perf_counter(), time.process_time()
        memory.add_entity(kind, f"memory {kind} {k}")
        memory.requests()
        memory_adds.append(_ms(start))
        memory_cpu.append((time.process_time() - start_cpu) * 1000.0)
    row.update(
        add_requests_ms=statistics.median(adds),
        add_requests_max_ms=max(adds),
        add_requests_memory_ms=statistics.median(memory_adds),
        add_requests_memory_cpu_ms=statistics.median(memory_cpu),
        scratch_solve_cpu_ms=statistics.median(peer_cpu),
        scratch_solve_ms=statistics.median(peer),
        incremental=kb.incremental,
    )
    start = time.perf_counter()
    KnowledgeBase(workspace).requests()
    row["open_in_process_ms"] = _ms(start)
    row["open_fresh_process_ms"] = _child(_CHILD_OPEN, workspace, env, runs)
    rng = random.Random(0)
    valid = [rng.choice(kb.requests()) for _ in range(200)]
    invalid = [Request("delivery", "pizza", r.recipient) for r in valid]
    for label, requests in (("validate_valid_us", valid), ("validate_invalid_us", invalid)):
        start = time.perf_counter()
        for request in requests:
            kb.validate(request)
        row[label] = _ms(start) * 1000.0 / len(requests)
    # The lexicon: an insertion in a process that has the grammar, then the reload the agent does.
    directory = workspace_lexicon_dir(workspace)
    workspace_lexicon(workspace)
    lex_adds, lex_cpu, reloads = [], [], []
    for k in range(max(3, additions // 4)):
        start, start_cpu = time.perf_counter(), time.process_time()
        add_lexeme(directory, f"lexicon person {k}", f"lexicon_person_{k}", "pe")
        lex_adds.append(_ms(start))
        lex_cpu.append((time.process_time() - start_cpu) * 1000.0)
        start = time.perf_counter()
        grammar = workspace_lexicon(workspace)
        reloads.append(_ms(start))
    files = [(str(p), p.read_text(encoding="utf-8")) for p in lexicon_files(directory)]
    types = (directory / "types.txt").read_text(encoding="utf-8")
    scratch = []
    for n in range(runs):
        start = time.perf_counter()
        hierarchy = parse_types(types)
        compile_entries([parse_lexicon(text + "\n" * (n + 1), path) for path, text in files], hierarchy)  # never a cached parse
        scratch.append(_ms(start))
    row.update(
        lexemes=len(grammar.lexemes),
        entries=len(grammar.entries),
        lexicon_add_ms=statistics.median(lex_adds),
        lexicon_add_cpu_ms=statistics.median(lex_cpu),
        lexicon_scratch_ms=statistics.median(scratch),
        grammar_reload_ms=statistics.median(reloads),
    )
    _child(_CHILD_GRAMMAR, workspace, env, 1)  # the cache as a session that loaded the grammar leaves it
    row["lexicon_add_fresh_process_ms"] = _child(_CHILD_ADD_WORD, workspace, env, runs)
    cold_env = {**env, "CCGDIALOG_NO_CACHE": "1"}
    row["grammar_cold_ms"] = _child(_CHILD_GRAMMAR, workspace, cold_env, runs)
    _child(_CHILD_GRAMMAR, workspace, env, 1)  # fills the cache
    row["grammar_cached_ms"] = _child(_CHILD_GRAMMAR, workspace, env, runs)
    # Parsing with every name known.
    start = time.perf_counter()
    grammar.parse("bring coffee to person 2")
    row["parse_first_ms"] = _ms(start)
    sentences = [f"bring item {rng.randint(1, items)} to person {rng.randint(1, people)}" for _ in range(50)]
    sentences += [f"bring coffee to person {rng.randint(1, people)}" for _ in range(50)]
    parse_times = []
    for sentence in sentences:
        start = time.perf_counter()
        result = grammar.parse(sentence)
        parse_times.append(_ms(start))
        if result.best is None:
            raise SystemExit(f"{items}x{people}: no parse of {sentence!r}")
    row["parse_ms"] = statistics.median(parse_times)
    row["parse_max_ms"] = max(parse_times)
    row["startup_kb_lexicon_ms"] = _child(_CHILD_STARTUP, workspace, env, runs)
    shutil.rmtree(workspace, ignore_errors=True)
    return row


def _shape(text: str) -> tuple[int, int]:
    items, _, people = text.lower().partition("x")
    return int(items), int(people)


def table(rows: list[dict[str, object]]) -> str:
    """Two markdown tables: the knowledge base, then the lexicon and the start-up."""
    kb = [
        "| shape | requests | add + requests ms, workspace: median (max) | memory: wall / CPU | clingo from scratch: wall / CPU "
        "| ratio (scratch / memory, wall) | open ms: fresh process / in process | validate µs: valid / invalid |",
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    lexicon = [
        "| shape | lexemes / entries | lexicon add ms: wall / CPU | from scratch ms | ratio | lexicon add, fresh process ms | grammar reload after add ms "
        "| grammar load ms, fresh process: cold / cached | parse ms: median (max; first) | start-up, KB + lexicon, fresh process ms |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        f: dict[str, Any] = dict(r)
        kb.append(
            f"| {f['shape']} | {f['requests']:,} | {f['add_requests_ms']:.1f} ({f['add_requests_max_ms']:.1f}) "
            f"| {f['add_requests_memory_ms']:.1f} / {f['add_requests_memory_cpu_ms']:.1f} "
            f"| {f['scratch_solve_ms']:.1f} / {f['scratch_solve_cpu_ms']:.1f} | {f['scratch_solve_ms'] / f['add_requests_memory_ms']:.1f}x "
            f"| {f['open_fresh_process_ms']:.0f} / {f['open_in_process_ms']:.0f} "
            f"| {f['validate_valid_us']:.1f} / {f['validate_invalid_us']:.1f} |"
        )
        lexicon.append(
            f"| {f['shape']} | {f['lexemes']} / {f['entries']} | {f['lexicon_add_ms']:.1f} / {f['lexicon_add_cpu_ms']:.1f} "
            f"| {f['lexicon_scratch_ms']:.1f} | {f['lexicon_scratch_ms'] / f['lexicon_add_ms']:.1f}x | {f['lexicon_add_fresh_process_ms']:.0f} "
            f"| {f['grammar_reload_ms']:.1f} | {f['grammar_cold_ms']:.0f} / {f['grammar_cached_ms']:.0f} "
            f"| {f['parse_ms']:.2f} ({f['parse_max_ms']:.2f}; {f['parse_first_ms']:.1f}) | {f['startup_kb_lexicon_ms']:.0f} |"
        )
    return "\n".join(kb) + "\n\n" + "\n".join(lexicon)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--shapes", nargs="+", type=_shape, default=[(5, 5), (20, 50), (50, 200)], metavar="ITEMSxPEOPLE")
    parser.add_argument("--additions", type=int, default=20, help="KB additions timed per shape (default 20)")
    parser.add_argument("--runs", type=int, default=3, help="fresh processes (and peer runs) per figure (default 3)")
    parser.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench-kb-scale-") as tmp:
        root = Path(tmp)
        env = {**os.environ, "XDG_CACHE_HOME": str(root / "cache")}
        env.pop("CCGDIALOG_NO_CACHE", None)
        os.environ["XDG_CACHE_HOME"] = env["XDG_CACHE_HOME"]
        rows = [measure(shape, args.additions, args.runs, root, env) for shape in args.shapes]
    if args.json:
        print(json.dumps(rows, indent=2))
    else:
        print(table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
