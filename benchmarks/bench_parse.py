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

A second table times the development set of people's commands (``tests/data/commands.tsv``,
typos, fillers, pronouns and all): ours on every command, and ours against NLTK's
application-only parser on the commands made only of known words (NLTK can neither skip a word
nor correct one), with the median, 95th percentile and slowest command.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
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


COMMANDS = Path(__file__).resolve().parent.parent / "tests" / "data" / "commands.tsv"


def _commands() -> list[str]:
    lines = [line for line in COMMANDS.read_text(encoding="utf-8").splitlines() if line.strip() and not line.startswith("#")]
    return [line.split("\t")[0] for line in lines[1:]]


def measure_commands(runs: int = 5, *, progress: bool = False) -> dict[str, Any]:
    """Time ours on every development command, and ours against NLTK application-only on those of known words."""
    from nltk.ccg import chart as nltk_chart

    from ccgparse.parser import Parser, ParserConfig
    from ccgparse.tokenizer import tokenize
    from lexicon import load_default
    from lexicon.nltk_export import to_nltk

    grammar = load_default()
    texts = _commands()
    tokens = [tokenize(t) for t in texts]
    ours = Parser(grammar.entries, grammar.hierarchy, ParserConfig(max_seconds=30.0))
    ours_app = Parser(
        grammar.entries,
        grammar.hierarchy,
        ParserConfig(composition=False, type_raising=False, coordination=False, corrections=False, max_seconds=30.0),
    )
    words = grammar.words()
    known = [i for i, t in enumerate(tokens) if t and all(w in words for w in t)]
    exported = to_nltk(grammar.entries)
    nltk_words = {i: exported.tokens(tokens[i]) for i in known}
    nltk_app = nltk_chart.CCGChartParser(exported.lexicon(), nltk_chart.ApplicationRuleSet, max_time=None)
    if progress:
        print(f"timing ours on {len(texts)} commands ...", file=sys.stderr, flush=True)
    every = _time_runs(lambda i: ours.parse_tokens(tokens[i]), len(texts), runs, True)
    per_command = [statistics.median(r[i] for r in every) for i in range(len(texts))]
    ordered = sorted(per_command)
    slowest = max(range(len(texts)), key=lambda i: per_command[i])
    if progress:
        print(f"timing ours and NLTK application-only on {len(known)} commands of known words ...", file=sys.stderr, flush=True)
    ours_known = _time_runs(lambda j: ours_app.parse_tokens(tokens[known[j]]), len(known), runs, True)
    nltk_known = _time_runs(lambda j: list(nltk_app.parse(nltk_words[known[j]])), len(known), runs, False)
    ours_s = statistics.median(sum(r) for r in ours_known)
    nltk_s = statistics.median(sum(r) for r in nltk_known)
    return {
        "commands": len(texts),
        "median_ms": 1000 * statistics.median(per_command),
        "p95_ms": 1000 * ordered[int(0.95 * (len(ordered) - 1))],
        "max_ms": 1000 * per_command[slowest],
        "slowest": texts[slowest],
        "known_word_commands": len(known),
        "ours_application_only_seconds": ours_s,
        "nltk_application_only_seconds": nltk_s,
        "ours_ratio": nltk_s / ours_s,
    }


def commands_table(data: dict[str, Any]) -> str:
    """The command-set measurements as lines of text."""
    return "\n".join(
        [
            f"development commands: {data['commands']}, per command median {data['median_ms']:.2f} ms, "
            f"95th percentile {data['p95_ms']:.2f} ms, slowest {data['max_ms']:.2f} ms ({data['slowest']!r})",
            f"{data['known_word_commands']} commands of known words, application only: ours "
            f"{data['ours_application_only_seconds'] * 1000:,.0f} ms, NLTK {data['nltk_application_only_seconds'] * 1000:,.0f} ms "
            f"(ours is {data['ours_ratio']:,.1f}x faster)",
        ]
    )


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
    data["commands"] = measure_commands(args.runs, progress=True)
    if args.save:
        with open(args.save, "w", encoding="utf-8") as handle:
            json.dump(data, handle, indent=2)
    print(json.dumps(data, indent=2) if args.json else table(data) + "\n\n" + commands_table(data["commands"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
