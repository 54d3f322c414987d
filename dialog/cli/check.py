"""``ccgdialog check [--repair] [--json]``: check the whole workspace — KB, lexicon, learning journal.

    ccgdialog check                 load the KB and the lexicon, report where they disagree
    ccgdialog check --repair        ... and fix what can be fixed, one line per fix
    ccgdialog check --json          the findings (and fixes) as one JSON object

What is checked: the knowledge base loads (its files parse, the program has an answer set);
the lexicon loads; the two agree (:func:`dialog.growth.find_drift`: an entity no word names, a word for an
entity the KB lacks, a word the KB would refuse as a name, two entities of one name); the
learning journal holds only the records of dialogs still running (what dead dialogs left was
taken back when this command started, and said so on stderr). ``--repair`` gives wordless
entities their words and removes orphan and refused words; two entities of one name are the
user's to tell apart (the message says how). Exit status 0 when nothing is left to fix, 1 when
something is, 2 for bad options.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

__all__ = ["DESCRIPTION", "check_workspace", "register"]

#: What ``ccgdialog check --help`` says.
DESCRIPTION = """\
Check the whole workspace: the knowledge base and the lexicon load, and they agree (every
person, item and room has a word; every word for one names one the knowledge base has and is a
name it would accept; no two have one name), and the learning journal holds nothing of dialogs
that ended. With --repair, fix what can be fixed: wordless entities get their names as words,
words for things the knowledge base lacks (or that are no names) are removed; one line per fix.
Exit status 0 when nothing is left to fix, else 1.
"""


def _journal_findings(workspace: Path) -> list[dict[str, Any]]:
    from grammars import JOURNAL_DIR, MARK_FILES

    findings = []
    folder = workspace / JOURNAL_DIR
    for path in sorted(folder.glob("*.json")) if folder.is_dir() else ():
        if path.name in MARK_FILES:
            continue
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            changes = [c.get("key") for c in data.get("changes", []) if isinstance(c, dict)]
            pid = (data.get("owner") or {}).get("pid")
        except (OSError, ValueError, AttributeError):
            findings.append({"part": "journal", "severity": "error", "message": f"{path}: unreadable journal record"})
            continue
        findings.append({
            "part": "journal",
            "severity": "info",
            "message": f"{path}: a running {data.get('label', 'dialog')} (pid {pid}) has {len(changes)} unconfirmed change(s)",
        })
    return findings


def check_workspace(workspace: Path, *, repair: bool = False) -> dict[str, Any]:
    """Check (and with ``repair`` fix) ``workspace``; return ``{"ok", "findings", "repairs"}``.

    ``findings`` are ``{"part", "severity", "message"}`` objects (part: ``kb``, ``lexicon``,
    ``names`` or ``journal``; severity ``error``, ``warning`` or ``info``), those left after the
    repair when ``repair`` is given; ``ok`` is whether no error or warning is left.
    """
    from ccgparse.errors import PositionedError
    from dialog.growth import find_drift, repair_drift
    from kb import KnowledgeBase
    from kb.errors import KBError
    from lexicon.grammar import workspace_lexicon

    findings: list[dict[str, Any]] = []
    repairs: list[str] = []
    kb = None
    try:
        kb = KnowledgeBase(workspace)
    except KBError as exc:
        findings.append({"part": "kb", "severity": "error", "message": str(exc).splitlines()[0]})
    lexicon_ok = True
    try:
        workspace_lexicon(workspace)
    except (PositionedError, OSError) as exc:
        lexicon_ok = False
        findings.append({"part": "lexicon", "severity": "error", "message": str(exc).splitlines()[0]})
    if kb is not None and not kb.requests():
        # An emptied or broken KB makes every word an orphan: a repair would wipe the lexicon.
        from kb.readiness import no_request_reason

        findings.append({"part": "kb", "severity": "error",
                         "message": f"the knowledge base allows no request, so the robot cannot run: {no_request_reason(kb)}"})
        if repair:
            findings.append({"part": "names", "severity": "error", "message": "not repaired: with a knowledge base that "
                             "allows no request every word looks orphaned; restore the KB first (kb/domain.lp)"})
            repair = False
    if kb is not None and lexicon_ok:
        drift = find_drift(workspace, kb)
        if repair and any(d.repairable for d in drift):
            repairs.extend(repair_drift(workspace, drift, kb))
            drift = find_drift(workspace, kb)
        findings.extend({"part": "names", "severity": d.severity, "message": d.message} for d in drift)
    findings.extend(_journal_findings(workspace))
    ok = not any(f["severity"] in ("error", "warning") for f in findings)
    return {"ok": ok, "findings": findings, "repairs": repairs}


def _run(args: argparse.Namespace) -> int:
    report = check_workspace(Path(args.workspace), repair=args.repair)
    if args.json:
        out = {**report, "workspace": str(args.workspace), "workspace_from": getattr(args, "workspace_from", "--workspace")}
        print(json.dumps(out, ensure_ascii=False, sort_keys=True))
    else:
        for line in report["repairs"]:
            print(f"fixed: {line}")
        for finding in report["findings"]:
            print(f"{finding['severity']}: {finding['message']}")
        problems = sum(f["severity"] in ("error", "warning") for f in report["findings"])
        if report["ok"]:
            print(f"ok: the knowledge base and the lexicon of {args.workspace} agree" + (f" ({len(report['repairs'])} fix(es))" if report["repairs"] else ""))
        else:
            drifted = any(f["part"] == "names" for f in report["findings"])
            hint = "; ccgdialog check --repair fixes what it can" if drifted and not args.repair else ""
            print(f"{problems} problem(s) left{hint}")
    return 0 if report["ok"] else 1


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``ccgdialog check`` to ``subparsers``."""
    p = subparsers.add_parser(
        "check",
        help="check the whole workspace (knowledge base, lexicon, journal); --repair fixes drift",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--workspace", metavar="DIR", default=None,
                   help="the robot's workspace (default: $CCGDIALOG_WORKSPACE, else the default workspace)")
    p.add_argument("--repair", action="store_true", help="fix what can be fixed and say what was done, one line per fix")
    p.add_argument("--json", action="store_true", help="print the findings as one JSON object on stdout")
    p.set_defaults(func=_run)
