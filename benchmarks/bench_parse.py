"""Parsing speed: ccgparse (composition and type raising on) against NLTK's CCGChartParser.

The same sentences (the development set's sentences made of known words, plus longer
commands up to 17 tokens) and the same lexicon (the shipped default domain, exported with
:func:`lexicon.nltk_export.to_nltk`) go through

* ours with the default configuration (composition, type raising, coordination, normal form),
* ours with application only,
* NLTK's ``CCGChartParser`` with ``ApplicationRuleSet`` and with ``DefaultRuleSet``,

in one invocation. Each run parses every sentence once (ours: n-best meanings with
derivations; NLTK: the list of its trees with their semantics); the first run warms caches
and is not counted (NLTK has no caches to warm). The table shows sentences per second (median of the runs), the ratio
of ours to each, and the median time of the longest sentence.

    python benchmarks/bench_parse.py            # 5 runs (about two minutes: NLTK's default rule set is slow)
    python benchmarks/bench_parse.py --runs 5 --json
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

SENTENCES: tuple[str, ...] = (
    "bring coffee to alice",
    "please bring a coffee to alice",
    "bring alice a coffee",
    "can you bring the sandwich to bob",
    "deliver a hamburger to carol please",
    "take the coke to dave",
    "get ellen an apple",
    "i want you to bring an apple to bob",
    "bring a coffee for carol",
    "could you please deliver coffee to ellen",
    "take me to alice",
    "please guide me to bob",
    "coffee",
    "a sandwich",
    "it is for dave",
    "for dave",
    "dave",
    "yes",
    "no it is not",
    # longer commands
    "could you please bring a coffee from the kitchen to alice",
    "i want you to bring an apple from the kitchen to bob in the lab",
    "please can you take the sandwich from the office to carol in the kitchen please",
    "i want you to bring a coffee from the kitchen to alice in the conference room please",
)


def _time_runs(parse_one: Callable[[int], object], n: int, runs: int, warm_up: bool) -> list[list[float]]:
    """Seconds per sentence for each run (``runs`` lists of ``n`` times)."""
    if warm_up:
        for i in range(n):
            parse_one(i)
    out = []
    for _ in range(runs):
        times = []
        for i in range(n):
            start = time.perf_counter()
            parse_one(i)
            times.append(time.perf_counter() - start)
        out.append(times)
    return out


def measure(runs: int = 5, sentences: Sequence[str] = SENTENCES, *, progress: bool = False) -> dict[str, Any]:
    """Time every parser on ``sentences``; return the table's numbers as a dict."""
    from nltk.ccg import chart as nltk_chart

    from ccgparse.parser import Parser, ParserConfig
    from ccgparse.tokenizer import tokenize
    from lexicon import load_default
    from lexicon.nltk_export import to_nltk

    grammar = load_default()
    tokens = [tokenize(s) for s in sentences]
    longest = max(range(len(sentences)), key=lambda i: len(tokens[i]))
    exported = to_nltk(grammar.entries)
    nltk_words = [exported.tokens(t) for t in tokens]
    lexicon = exported.lexicon()

    ours_full = Parser(grammar.entries, grammar.hierarchy, ParserConfig(max_seconds=30.0))
    ours_app = Parser(
        grammar.entries,
        grammar.hierarchy,
        ParserConfig(composition=False, type_raising=False, coordination=False, max_seconds=30.0),
    )
    nltk_app = nltk_chart.CCGChartParser(lexicon, nltk_chart.ApplicationRuleSet, max_time=None)
    nltk_def = nltk_chart.CCGChartParser(lexicon, nltk_chart.DefaultRuleSet, max_time=None)

    def ours(parser: Parser) -> Callable[[int], object]:
        return lambda i: parser.parse_tokens(tokens[i])

    def nltk(parser: Any) -> Callable[[int], object]:
        return lambda i: list(parser.parse(nltk_words[i]))

    # cold start of ours: a fresh parser, first pass over the suite (grammar caches empty)
    cold = Parser(grammar.entries, grammar.hierarchy, ParserConfig(max_seconds=30.0))
    start = time.perf_counter()
    for t in tokens:
        cold.parse_tokens(t)
    cold_seconds = time.perf_counter() - start

    rows: list[dict[str, Any]] = []
    for name, parse_one, warm_up in (
        ("ours: composition + type raising", ours(ours_full), True),
        ("ours: application only", ours(ours_app), True),
        ("NLTK CCGChartParser ApplicationRuleSet", nltk(nltk_app), False),
        ("NLTK CCGChartParser DefaultRuleSet", nltk(nltk_def), False),
    ):
        if progress:
            print(f"timing {name} ...", file=sys.stderr, flush=True)
        per_run = _time_runs(parse_one, len(sentences), runs, warm_up)
        median = statistics.median(sum(r) for r in per_run)
        rows.append(
            {
                "parser": name,
                "sentences_per_second": len(sentences) / median,
                "suite_seconds_median": median,
                "longest_ms": 1000 * statistics.median(r[longest] for r in per_run),
            }
        )
    base = rows[0]["sentences_per_second"]
    for row in rows:
        row["ours_ratio"] = base / row["sentences_per_second"]
    return {
        "sentences": len(sentences),
        "runs": runs,
        "longest_sentence": sentences[longest],
        "longest_tokens": len(tokens[longest]),
        "ours_cold_first_pass_seconds": cold_seconds,
        "rows": rows,
        "python": sys.version.split()[0],
    }


def _num(x: float) -> str:
    return f"{x:,.0f}" if x >= 100 else f"{x:.2f}"


def table(data: dict[str, Any]) -> str:
    """The measurements as a Markdown table plus the target lines."""
    lines = [
        f"{data['sentences']} sentences, median of {data['runs']} runs (ours after one warm-up run); "
        f"longest: {data['longest_tokens']} tokens",
        "",
        "| parser | sentences/s | ours is x times faster | longest sentence (ms) |",
        "|---|---:|---:|---:|",
    ]
    for row in data["rows"]:
        lines.append(
            f"| {row['parser']} | {_num(row['sentences_per_second'])} | {row['ours_ratio']:,.1f} | {row['longest_ms']:,.1f} |"
        )
    rows = data["rows"]
    lines += [
        "",
        f"ours (cold, fresh parser, first pass over the suite): {data['ours_cold_first_pass_seconds'] * 1000:,.0f} ms",
        f"target >= 1x NLTK application-only: {rows[0]['sentences_per_second'] / rows[2]['sentences_per_second']:,.1f}x",
        f"target >= 100x NLTK default rule set: {rows[0]['sentences_per_second'] / rows[3]['sentences_per_second']:,.1f}x",
        f"target 17-token command < 20 ms: {rows[0]['longest_ms']:,.1f} ms",
    ]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark and print the table (or JSON)."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=5, help="timed runs per parser (median; default 5, at least 5)")
    p.add_argument("--json", action="store_true", help="print the numbers as JSON")
    p.add_argument("--save", metavar="PATH", help="also write the numbers as JSON to PATH")
    args = p.parse_args(argv)
    if args.runs < 5:
        p.error("--runs must be at least 5")
    data = measure(args.runs, progress=True)
    if args.save:
        with open(args.save, "w", encoding="utf-8") as handle:
            json.dump(data, handle, indent=2)
    print(json.dumps(data, indent=2) if args.json else table(data))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
