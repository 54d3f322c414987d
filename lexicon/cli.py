"""The ``ccgparse`` command: parse a sentence with a lexicon and show meanings, derivations and charts.

Examples::

    ccgparse "please bring a coffee to alice"            # n-best meanings with scores
    ccgparse "bring alice a coffee" --derivation         # the best derivation, CCG layout
    ccgparse "bring coffee to alice right now" --chart   # every chart cell and edge
    ccgparse "take me to bob" --json                     # everything, for tools
    ccgparse "bring coffee to alice" --dot | dot -Tpng > d.png
    ccgparse "bring nate a coffee" --workspace DIR       # a robot's own (learned) lexicon
    ccgparse "bring nate a coffee" --shipped             # the shipped lexicon, no workspace
    ccgparse "bring coffe to alcie"                      # misspellings: "corrected: coffe -> coffee, ..."

The lexicon is the workspace's (``--workspace``, else ``$CCGDIALOG_WORKSPACE``, else
the default workspace: the same rule as every ``ccgdialog`` command, so a word
``ccgdialog lexicon add`` just wrote is known here); a workspace without a lexicon
yet reads the shipped one (from which its copy is made) and is not created.

Exit status: 0 when the input has a reading, 1 for input with no reading or input
refused (empty, only punctuation, too long, control characters) or a bad
lexicon file, 2 for bad options. Errors are one line on stderr, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import unicodedata
from collections.abc import Sequence
from typing import Any

__all__ = [
    "MAX_CHARS",
    "MAX_TOKENS",
    "VersionAction",
    "build_parser",
    "distribution_version",
    "main",
]

#: Longest input (in words, and in characters) the command accepts.
MAX_TOKENS = 200
MAX_CHARS = 20_000

_SHOWN_WORD = 40


def build_parser() -> argparse.ArgumentParser:
    """Build the ``ccgparse`` argument parser."""
    p = argparse.ArgumentParser(
        prog="ccgparse",
        description=(
            "Parse a sentence with a CCG lexicon and show its meanings. The lexicon is the workspace's: "
            "--workspace, else $CCGDIALOG_WORKSPACE, else the default workspace (a workspace without a "
            "lexicon yet reads the shipped one)."
        ),
        epilog="Exit status: 0 a reading was found; 1 no reading, refused input or a bad lexicon; 2 bad options.",
    )
    p.add_argument("--version", action=VersionAction)
    p.add_argument("text", nargs="+", metavar="TEXT", help="the sentence (several arguments are joined by spaces)")
    show = p.add_argument_group("what to show")
    show.add_argument("--n", type=_positive, default=5, metavar="K", help="how many distinct meanings (default 5)")
    show.add_argument("--derivation", action="store_true", help="the best reading's derivation in CCG layout")
    show.add_argument("--chart", action="store_true", help="the parse chart: cells, edges, what made each")
    show.add_argument("--json", action="store_true", help="the whole result as JSON on stdout")
    show.add_argument("--dot", action="store_true", help="the best derivation as a Graphviz DOT graph on stdout")
    where = p.add_argument_group("which lexicon").add_mutually_exclusive_group()
    where.add_argument("--lexicon", metavar="PATH", help="a lexicon directory, or a .ccg file with types.txt beside it")
    where.add_argument("--workspace", metavar="DIR", help="the workspace whose lexicon/ to use (default: $CCGDIALOG_WORKSPACE, else the default workspace)")
    where.add_argument("--shipped", action="store_true", help="the shipped lexicon only, whatever the workspace holds")
    rules = p.add_argument_group("parser")
    rules.add_argument("--no-composition", action="store_true", help="no harmonic composition")
    rules.add_argument("--no-type-raising", action="store_true", help="no type raising")
    rules.add_argument("--no-coordination", action="store_true", help="no coordination")
    rules.add_argument("--crossed", action="store_true", help="allow crossed composition")
    rules.add_argument("--application-only", action="store_true", help="forward and backward application only")
    rules.add_argument("--skip-cost", type=float, default=None, metavar="X", help="score of skipping one word (default -1)")
    rules.add_argument("--max-seconds", type=_positive_float, default=None, metavar="S", help="time budget per parse")
    p.add_argument("-v", "--verbose", action="count", default=0, help="say which workspace is used; more log output on stderr")
    return p


def distribution_version() -> str:
    """The installed ``ccgdialog`` distribution's version (``importlib.metadata``)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ccgdialog")
    except PackageNotFoundError:  # a source tree that was never installed
        return "unknown"


class VersionAction(argparse.Action):
    """``--version``: print ``PROG VERSION`` and exit; the version is looked up only when asked for."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, default: Any = argparse.SUPPRESS,
                 help: str = "print the version and exit") -> None:
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        print(f"{parser.prog} {distribution_version()}")
        parser.exit()


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, found {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, found {value}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, found {text!r}") from None
    if not value > 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number, found {text!r}")
    return value


class _Refused(Exception):
    """Input the command will not parse; the message is the one-line reason."""


def _check_input(text: str) -> tuple[str, ...]:
    from ccgparse.tokenizer import tokenize

    if len(text) > MAX_CHARS:
        raise _Refused(f"input too long: {len(text)} characters (at most {MAX_CHARS})")
    for pos, ch in enumerate(text):
        if unicodedata.category(ch) == "Cc" and ch not in "\t\n\r":
            raise _Refused(f"input contains a control character (U+{ord(ch):04X} at position {pos + 1})")
    tokens = tokenize(text)
    if not tokens:
        what = "empty input" if not text.strip() else "no words in the input (only punctuation or symbols)"
        raise _Refused(what)
    if len(tokens) > MAX_TOKENS:
        raise _Refused(f"input too long: {len(tokens)} words (at most {MAX_TOKENS})")
    return tokens


def _shown(word: str) -> str:
    return word if len(word) <= _SHOWN_WORD else f"{word[:_SHOWN_WORD]}...({len(word)} characters)"


def _config(args: argparse.Namespace) -> Any:
    from ccgparse.parser import ParserConfig

    changes: dict[str, Any] = {"n_best": args.n}
    if args.no_composition or args.application_only:
        changes["composition"] = False
    if args.no_type_raising or args.application_only:
        changes["type_raising"] = False
    if args.no_coordination or args.application_only:
        changes["coordination"] = False
    if args.crossed and not args.application_only:
        changes["crossed_composition"] = True
    if args.skip_cost is not None:
        changes["skip_cost"] = args.skip_cost
    if args.max_seconds is not None:
        changes["max_seconds"] = args.max_seconds
    return ParserConfig(**changes)


def _grammar(args: argparse.Namespace) -> tuple[Any, Any]:
    """The grammar to parse with, and the workspace it came from (``None`` for --lexicon and --shipped)."""
    from grammars import resolve_workspace
    from lexicon.grammar import load, load_default, workspace_grammar

    if args.lexicon:
        return load(args.lexicon), None
    if args.shipped:
        return load_default(), None
    workspace = resolve_workspace(args.workspace)
    if args.verbose:
        print(f"ccgparse: {workspace.describe()}", file=sys.stderr)
    from grammars import recover_workspace

    for line in recover_workspace(workspace.path).lines():  # what a dialog killed unconfirmed had learned
        print(f"ccgparse: {line}", file=sys.stderr)
    return workspace_grammar(workspace.path), workspace


def _meaning_text(semantics: Any, hierarchy: Any) -> str:
    from lexicon.reading import read_meaning

    try:
        return str(read_meaning(semantics, hierarchy))
    except Exception:  # a foreign lexicon's meanings may not read as requests
        return "-"


def _corrected(corrections: Any) -> str:
    return ", ".join(f"{_shown(c.typed)} -> {c.read_as}" for c in corrections)


def _print_readings(result: Any, hierarchy: Any) -> None:
    print(f"tokens: {' '.join(_shown(t) for t in result.tokens)}")
    for i, r in enumerate(result.readings, start=1):
        skipped = f"  skipped: {' '.join(_shown(result.tokens[p]) for p in r.skipped)}" if r.skipped else ""
        fixed = f"  corrected: {_corrected(r.corrections)}" if r.corrections else ""
        print(f"{i:3d}. {r.score:7.2f}  {r.semantics}  [{r.category}]  {_meaning_text(r.semantics, hierarchy)}{fixed}{skipped}")
    if result.unknown_words:
        print(f"unknown words: {' '.join(_shown(w) for w in result.unknown_words)}")
    if result.corrections:
        print(f"corrected: {_corrected(result.corrections)}")
    if result.partial:
        print(f"partial: the best reading leaves out {len(result.skipped_words)} of {len(result.tokens)} words")
    if result.skipped_words and result.readings:
        print(f"skipped words (best reading): {' '.join(_shown(w) for w in result.skipped_words)}")
    if result.truncated:
        print("truncated: the time or edge budget ran out; these are the readings found so far")


def _json(result: Any, hierarchy: Any) -> dict[str, Any]:
    from ccgparse.render import result_json
    from lexicon.reading import read_meaning

    data = result_json(result)
    for item, r in zip(data["readings"], result.readings):
        try:
            m = read_meaning(r.semantics, hierarchy)
        except Exception:
            continue
        item["meaning"] = {
            "task": m.task,
            "item": m.item,
            "recipient": m.recipient,
            "answer": m.answer,
            "entity": None if m.entity is None else str(m.entity),
            "room": m.room,
            "speaker": m.speaker,
        }
    return data


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``ccgparse`` with ``argv`` (default: ``sys.argv[1:]``); return the exit status."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING - 10 * min(args.verbose, 2), format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr
    )
    text = " ".join(args.text)
    try:
        _check_input(text)
    except _Refused as exc:
        print(f"ccgparse: {exc}", file=sys.stderr)
        return 1
    from ccgparse.errors import CCGParseError
    from lexicon.errors import LexiconError

    try:
        grammar, workspace = _grammar(args)
        result = grammar.parser(_config(args)).parse(text, n=args.n)
    except (LexiconError, CCGParseError) as exc:
        # file errors span three lines (position, source line, caret): keep them on stderr as they are
        print(f"ccgparse: {exc}", file=sys.stderr)
        return 1
    except (OSError, ValueError) as exc:
        print(f"ccgparse: {exc}", file=sys.stderr)
        return 1
    try:
        return _report(args, result, grammar.hierarchy, workspace)
    except BrokenPipeError:
        # the reader (e.g. `| head`) went away: stop quietly instead of a traceback
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1


def _report(args: argparse.Namespace, result: Any, hierarchy: Any, workspace: Any) -> int:
    from ccgparse.render import chart_text, derivation_dot, derivation_text

    best = result.best
    if args.json:
        data = _json(result, hierarchy)
        # which lexicon answered: the workspace (and what chose it), or none for --lexicon / --shipped
        data["workspace"] = None if workspace is None else str(workspace.path)
        data["workspace_from"] = None if workspace is None else workspace.source
        data["lexicon"] = args.lexicon if args.lexicon else ("<shipped>" if workspace is None else None)
        print(json.dumps(data, ensure_ascii=False, indent=2))
    elif args.dot:
        if best is not None:
            print(derivation_dot(best.derivation))
    else:
        _print_readings(result, hierarchy)
        if args.derivation and best is not None:
            print()
            print(derivation_text(best.derivation, result.tokens, semantics=True))
        if args.chart:
            print()
            print(chart_text(result.chart))
    if best is None:
        reason = result.diagnosis or "no entry covers any word"
        print(f"ccgparse: no parse: {reason}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
