"""``ccgdialog study``: make a human-participant study in a workspace, and report on it.

::

    ccgdialog study init W --preset paper-robot          # within-subject: dual track vs static KB
    ccgdialog study init W --preset paper-mturk --seed 3 # between-subject: dual track vs fixed-8
    ccgdialog serve --workspace W                        # participants open http://HOST:PORT/join
    ccgdialog study report --workspace W                 # Table 1, turns, success, tests
    ccgdialog study report --workspace W --json --csv report.csv --png likert.png
    ccgdialog study backup OUT --workspace W               # a consistent copy of the store

``init`` writes ``W/study/study.yaml`` and the study's base domain and solves its policies
(progress on stderr); ``report`` prints the tables on stdout (``--json``: one JSON object) and
writes the CSV and the Likert chart when asked. See ``docs/study.md``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from lexicon import _cli_options as options

__all__ = ["register"]

#: The presets' names, written out so that building the parser imports nothing of the study module.
_PRESETS = ("paper-mturk", "paper-robot")
_KB_MODES = ("per-session", "shared")


def _workspace_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("workspace_arg", nargs="?", type=Path, default=None, metavar="W",
                   help="the workspace (the same as --workspace)")
    p.add_argument("--workspace", type=Path, default=None,
                   help="the workspace (default: $CCGDIALOG_WORKSPACE, else the default workspace)")


def register(subparsers: Any) -> None:
    """Add the ``study`` subcommand with ``init``, ``report`` and ``backup``."""
    from dialog.pomdp.progress import PROGRESS_STYLES

    s = subparsers.add_parser(
        "study",
        help="make a human-participant study (cards, conditions, assignment) and report on it",
        description="Human-participant studies as in the paper: 'init' makes the 7 x 7 domain with 2 items and "
                    "2 people the robot does not know and the conditions; 'ccgdialog serve' runs it; 'report' "
                    "gives Table 1, turns, success and the significance tests.",
    )
    kinds = s.add_subparsers(dest="study_command", metavar="ACTION")
    init = kinds.add_parser(
        "init",
        help="make a study in a workspace",
        description="Write W/study/study.yaml and the base domain W/study/base/ and solve its policies, so no "
                    "participant waits. paper-robot: within-subject, dual track vs static KB, two trials in "
                    "counterbalanced order; paper-mturk: between-subject, dual track vs fixed N = 8, one trial.",
    )
    _workspace_arguments(init)
    init.add_argument("--preset", required=True, choices=_PRESETS, help="the study design")
    init.add_argument("--seed", type=options.seed, default=0, help="seed of the participants' assignment (default 0)")
    init.add_argument("--kb", choices=_KB_MODES, default="per-session",
                      help="per-session (default): every dialog on a fresh copy of the base domain, as in the paper; "
                           "shared: dialogs learn into the workspace's own KB")
    init.add_argument("--force", action="store_true", help="replace an existing study's config and base domain "
                                                           "(stored sessions and surveys are kept)")
    init.add_argument("--no-warm-up", dest="warm_up", action="store_false",
                      help="do not solve the policies of the domains a dialog grows into by learning the cards' "
                           "unknown names (about a minute); the first dialog that learns them waits instead")
    init.add_argument("--progress", choices=PROGRESS_STYLES, default="auto",
                      help="policy solves on stderr: a bar, plain lines or none; auto (default): a bar on a terminal")
    init.add_argument("--json", action="store_true", help="print the study config as JSON")
    init.set_defaults(func=_init)
    report = kinds.add_parser(
        "report",
        help="Table 1, turns, success and the significance tests of a study",
        description="Read W/study/study.sqlite3 and print the mean answer per question and condition (the paper's "
                    "Table 1), dialogs, turns and success per condition and the tests (Wilcoxon signed-rank "
                    "within-subject, Mann-Whitney U between-subject; McNemar / Fisher for success), two-sided, "
                    "flagged at 0.1. Works on an empty store.",
    )
    _workspace_arguments(report)
    report.add_argument("--json", action="store_true", help="print one JSON object instead of the tables")
    report.add_argument("--csv", type=Path, default=None, metavar="F", help="also write one row per condition and measure")
    report.add_argument("--png", type=Path, default=None, metavar="F", help="also write the Likert bar chart")
    report.set_defaults(func=_report)
    backup = kinds.add_parser(
        "backup",
        help="a consistent copy of the study's store (safe while the server runs)",
        description="Copy W/study/study.sqlite3 with SQLite's backup API into OUT: every table as one "
                    "transaction saw it, in one self-contained file (a plain copy of the file without its -wal "
                    "file may hold no tables). OUT may be a directory (the copy is OUT/study.sqlite3).",
    )
    backup.add_argument("out", type=Path, metavar="OUT", help="the file to write (or a directory to write it into)")
    backup.add_argument("--workspace", type=Path, default=None,
                        help="the workspace (default: $CCGDIALOG_WORKSPACE, else the default workspace)")
    backup.add_argument("--force", action="store_true", help="replace OUT if it exists")
    backup.set_defaults(func=_backup, workspace_arg=None)
    s.set_defaults(func=_usage(s))


def _usage(parser: argparse.ArgumentParser) -> Any:
    def handler(args: argparse.Namespace) -> int:
        parser.print_help(sys.stderr)
        return 2

    return handler


def _where(args: argparse.Namespace) -> Path:
    """The workspace: the positional W, else what ``--workspace`` resolved to (``$CCGDIALOG_WORKSPACE``, the default).

    Raises:
        StudyError: W and a different --workspace both given.
    """
    from dialog.web.study import StudyError

    chosen = Path(args.workspace)
    if args.workspace_arg is None:
        return chosen
    if getattr(args, "workspace_from", "--workspace") == "--workspace" and chosen != args.workspace_arg:
        raise StudyError(f"two workspaces given: {args.workspace_arg} and --workspace {chosen}; give one")
    return Path(args.workspace_arg)


def _init(args: argparse.Namespace) -> int:
    from dialog.pomdp.progress import SolveBars
    from dialog.web.study import init_study

    where = _where(args)
    bars = SolveBars(sys.stderr, args.progress)
    try:
        config = init_study(where, args.preset, seed=args.seed, kb=args.kb, force=args.force, warm_up=args.warm_up,
                            solve_progress=bars if bars.enabled else None,
                            say=lambda text: print(text, file=sys.stderr, flush=True))
    finally:
        bars.close()
    if args.json:
        print(json.dumps(config.to_json(), indent=1))
        return 0
    unknown = [c.name for c in config.items + config.people if not c.known]
    print(f"study {config.preset} in {where}: {config.design}-subject, {' vs '.join(config.conditions)}, "
          f"{config.trials_per_participant} trial(s) per participant, kb {config.kb}")
    print(f"cards: items {', '.join(c.name for c in config.items)}; people {', '.join(c.name for c in config.people)}")
    print(f"unknown to the robot: {', '.join(unknown)}")
    print(f"next: ccgdialog serve --workspace {where}   (participants open http://127.0.0.1:8000/join)")
    print(f"then: ccgdialog study report --workspace {where}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from dialog.web.report import study_report
    from dialog.web.study import StudyError, load_study

    where = _where(args)
    if not where.is_dir():
        raise StudyError(f"{where}: no such workspace directory")
    config = load_study(where)
    from dialog.web.store import STORE_FILE, StudyStore

    path = where / STORE_FILE
    if path.is_file():
        with StudyStore(path) as store:
            report = study_report(store, config)
    else:
        print(f"ccgdialog study report: {path} does not exist yet (no sessions stored)", file=sys.stderr)
        report = study_report({"sessions": [], "surveys": [], "participants": []}, config)
    written = []
    if args.csv is not None:
        written.append(report.to_csv(args.csv))
    if args.png is not None:
        written.append(report.likert_png(args.png))
    if args.json:
        from dialog.web._json import dumps

        print(dumps(report.to_json(), indent=1))
    else:
        print(report.table(), end="")
    for path in written:
        print(f"wrote {path}", file=sys.stderr)
    return 0


def _backup(args: argparse.Namespace) -> int:
    from dialog.web.store import STORE_FILE, StudyStore
    from dialog.web.study import StudyError

    where = Path(args.workspace)
    source = where / STORE_FILE
    if not source.is_file():
        raise StudyError(f"{source}: no study store to back up (no dialog has been stored in {where})")
    target = Path(args.out)
    if target.is_dir():
        target = target / source.name
    if target.exists() and not args.force:
        raise StudyError(f"{target}: exists already; give another name or --force to replace it")
    if target.resolve() == source.resolve():
        raise StudyError(f"{target}: is the store itself; give another name")
    if not target.parent.is_dir():
        raise StudyError(f"{target.parent}: no such directory")
    with StudyStore(source) as store:
        written = store.backup(target)
        sessions = len(store.sessions())
    print(f"backed up {source} to {written} ({sessions} sessions)")
    return 0
