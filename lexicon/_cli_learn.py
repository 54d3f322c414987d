"""The learning commands of ``ccgdialog lexicon``: list learned words, forget one, re-learn from all pairs.

    ccgdialog lexicon list --learned     kept and tentative statements with their evidence, refused and forgotten ones
    ccgdialog lexicon forget WORDS       remove the learned statements of a phrase and never learn it again
    ccgdialog lexicon learn [--keep]     re-learn from every stored pair (WORKSPACE/pairs/)

``lexicon/_cli_lexicon.py`` adds these rows to its command table and calls
:func:`list_learned` for ``list --learned``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

from lexicon import _cli_options as options

__all__ = ["COMMANDS", "dump", "list_learned"]


def dump(args: argparse.Namespace, data: object, **options: object) -> str:
    """``data`` as JSON text (``options`` as for ``json.dumps``), with the workspace the command used
    (``workspace``, ``workspace_from``) when ``data`` is an object; a list stays a list."""
    workspace = getattr(args, "workspace", None)
    if isinstance(data, dict) and workspace is not None and not getattr(args, "lexicon", None):
        data = {**data, "workspace": str(workspace), "workspace_from": getattr(args, "workspace_from", "--workspace")}
    return json.dumps(data, **options)  # type: ignore[arg-type]


def _directory(args: argparse.Namespace) -> Path:
    from lexicon.grammar import workspace_lexicon_dir

    if getattr(args, "lexicon", None):
        p = Path(args.lexicon)
        return p if p.is_dir() else p.parent
    return workspace_lexicon_dir(getattr(args, "workspace", None))


def _row(s: object) -> dict[str, object]:
    from lexicon.format import Lexeme
    from lexicon.learn import LearnedStatement

    assert isinstance(s, LearnedStatement)
    st = s.statement
    row: dict[str, object] = {
        "words": list(s.words), "weight": s.weight, "status": s.status, "evidence": s.evidence,
        "pairs": list(s.pairs), "confirmed": s.confirmed,
    }
    if isinstance(st, Lexeme):
        row["constants"] = [str(c) for c in st.constants]
    else:
        row["category"] = str(st.category)
        row["semantics"] = str(st.semantics)
    return row


def _evidence(s: object) -> str:
    """``kept, evidence 2 (pairs a1,b2)`` and ``, confirmed by a person`` when one said yes."""
    from lexicon.learn import LearnedStatement

    assert isinstance(s, LearnedStatement)
    shown = ",".join(s.pairs[:6]) + (",..." if len(s.pairs) > 6 else "")
    text = f"{s.status}, evidence {s.evidence}" + (f" (pairs {shown})" if shown else "")
    return text + (", confirmed by a person" if s.confirmed else "")


def list_learned(args: argparse.Namespace) -> int:
    """``lexicon list --learned``: the kept statements (what the parser uses), then the tentative ones
    (waiting for a second dialog or a person's yes), one a line with its evidence; then the refused
    statements and the forgotten phrases. Skipped lines of the tentative file are warnings on stderr."""
    from lexicon.learn import read_learned

    learned = read_learned(_directory(args))
    for problem in learned.problems:
        print(f"warning: {problem}", file=sys.stderr)
    if getattr(args, "json", False):
        print(
            dump(
                args,
                {
                    "learned": [_row(s) for s in learned.statements],
                    "tentative": [_row(s) for s in learned.tentative],
                    "refused": [_row(s) for s in learned.refused],
                    "forgotten": [list(w) for w in learned.forgotten],
                },
                ensure_ascii=False,
            )
        )
        return 0
    for s in learned.statements + learned.tentative:
        print(f"{s.statement}    # {_evidence(s)}")
    for s in learned.refused:
        print(f"# refused: {s.statement}")
    for words in learned.forgotten:
        print(f"# forgotten: {' '.join(words)}")
    if not (learned.statements or learned.tentative or learned.refused or learned.forgotten):
        print("no learned words", file=sys.stderr)
    return 0


def _forget_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("words", nargs="+", help='the phrase to forget, e.g. java or "the big boss"')


def _forget(args: argparse.Namespace) -> int:
    from lexicon.learn import forget

    removed = forget(_directory(args), " ".join(args.words))
    if args.json:
        print(dump(args, {"ok": True, "removed": [_row(s) for s in removed]}, ensure_ascii=False))
    else:
        for s in removed:
            print(f"removed {s.statement}")
        print(f"forgot {' '.join(args.words)!r} ({len(removed)} kept or tentative statement(s) removed; it will not be learned again)")
    return 0


def _learn_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--keep", action="store_true", help="start from the current learned words instead of from none")
    p.add_argument("--epochs", type=int, default=None, help="perceptron passes over the pairs")
    p.add_argument("--seed", type=options.seed, default=0, help="seed of the pair order (default 0)")


def _learn(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from grammars import default_workspace
    from lexicon.learn import LearnParams, learn, read_learned
    from lexicon.pairs import PairStore
    from lexicon.format import read_types

    directory = _directory(args)
    workspace = Path(args.workspace) if getattr(args, "workspace", None) else (
        directory.parent if getattr(args, "lexicon", None) else default_workspace()
    )
    params = LearnParams(seed=args.seed)
    if args.epochs is not None:
        params = replace(params, epochs=args.epochs)
    loaded = PairStore(workspace).load(read_types(directory / "types.txt"))
    for problem in loaded.problems:
        print(f"warning: {problem}", file=sys.stderr)
    report = learn(directory, loaded.pairs, reset=not args.keep, params=params, problems=[str(p) for p in loaded.problems])
    if args.json:
        print(
            dump(
                args,
                {
                    "ok": True,
                    "pairs": report.pairs,
                    "parsed_before": report.parsed_before,
                    "parsed_after": report.parsed_after,
                    "added": [_row(s) for s in report.added],
                    "removed": [_row(s) for s in report.removed],
                    "learned": [_row(s) for s in report.learned],
                    "tentative": [_row(s) for s in read_learned(directory).tentative],
                    "problems": list(report.problems),
                },
                ensure_ascii=False,
            )
        )
    else:
        waiting = read_learned(directory).tentative
        print(
            f"{report.pairs} pair(s); {report.parsed_before} parsed to their confirmed meaning before, "
            f"{report.parsed_after} after; {len(report.learned)} kept statement(s) "
            f"(+{len(report.added)} -{len(report.removed)}), {len(waiting)} tentative"
        )
        for s in report.added:
            print(f"+ {s.statement}    # {_evidence(s)}")
        for s in waiting:
            print(f"? {s.statement}    # {_evidence(s)}")
        for s in report.removed:
            print(f"- {s.statement}")
    return 0


#: (name, help, add-arguments, handler) rows for ``lexicon/_cli_lexicon.py``'s command table.
COMMANDS: tuple[tuple[str, str, Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]], ...] = (
    ("forget", "remove a learned word or phrase (kept or tentative) and never learn it again", _forget_args, _forget),
    ("learn", "re-learn words from every stored training pair", _learn_args, _learn),
)
