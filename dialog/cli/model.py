"""``ccgdialog model fit``: estimate the dialog's observation noise from transcripts (:mod:`dialog.experiments.fit`).

::

    ccgdialog model fit --workspace ROBOT                 # ROBOT/transcripts, writes ROBOT/dialog.yaml
    ccgdialog model fit study/*.jsonl --workspace ROBOT --dry-run --json
    ccgdialog model fit --workspace ROBOT --png noise.png --smoothing 0.5

The table (or, with ``--json``, one JSON object) goes to stdout; unless ``--dry-run`` the
``fitted`` section of ``WORKSPACE/dialog.yaml`` is written. A transcript line that cannot be
read, a path that does not exist or transcripts without a confirmed dialog give one line
``ccgdialog model fit: ...`` on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``model`` subcommand with ``fit``."""
    p = subparsers.add_parser(
        "model",
        help="fit the dialog model's observation noise from transcripts of confirmed dialogs",
        description="Work on the dialog model's parameters (dialog.yaml).",
    )
    sub = p.add_subparsers(dest="model_command", metavar="ACTION")
    p.set_defaults(func=lambda args: _usage(p))
    f = sub.add_parser(
        "fit",
        help="estimate the noise of wh-answers, yes/no answers and unknown names from transcripts",
        description=(
            "Count, in the transcripts of confirmed dialogs (the confirmed request is the truth), how often a "
            "slot's answer named the true value, another value or an unknown entity, and how often a yes or no "
            "was right; print the smoothed estimates with 95% intervals and write them as the fitted section "
            "of the workspace's dialog.yaml."
        ),
    )
    f.add_argument("transcripts", nargs="*", type=Path, metavar="TRANSCRIPT",
                   help="JSON-lines transcript files or directories of them (default: the workspace's transcripts)")
    f.add_argument("--workspace", type=Path, default=None,
                   help="the workspace whose dialog.yaml gets the fitted section "
                        "(default: $CCGDIALOG_WORKSPACE, else the default workspace)")
    f.add_argument("--smoothing", type=float, default=1.0, metavar="X",
                   help="pseudo-counts added to every outcome (default 1)")
    f.add_argument("--png", type=Path, default=None, metavar="FILE", help="also draw the fitted outcomes as a PNG figure")
    f.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    f.add_argument("--dry-run", action="store_true", help="print the fit, write nothing to dialog.yaml")
    f.add_argument("--skip-bad", action="store_true",
                   help="leave out transcript lines that cannot be read (counted, with a warning) instead of stopping")
    f.set_defaults(func=_fit)


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2


def _fail(message: str) -> int:
    sys.stderr.write(f"ccgdialog model fit: {message}\n")
    return 2


def _fit(args: argparse.Namespace) -> int:
    import math

    from dialog.errors import ModelParamsError, TranscriptError
    from dialog.experiments.fit import count_noise, fit_noise, plot_noise_fit, read_transcripts, write_fitted

    if not math.isfinite(args.smoothing) or args.smoothing <= 0:
        return _fail(f"--smoothing must be a positive number of pseudo-counts, found {args.smoothing}")
    workspace = Path(args.workspace)
    sources = list(args.transcripts) or [workspace / "transcripts"]
    try:
        read = read_transcripts(sources, skip_bad=args.skip_bad, progress=True)
        counts = count_noise(read.dialogs)
    except TranscriptError as exc:
        return _fail(exc.headline)
    except OSError as exc:
        return _fail(f"{exc.filename or ''}: cannot read: {exc.strerror or exc}")
    if read.skipped:
        first = read.skipped[0]
        more = f" (first: {first})" if len(read.skipped) > 1 else f": {first}"
        sys.stderr.write(f"ccgdialog model fit: warning: {len(read.skipped)} malformed line"
                         f"{'' if len(read.skipped) == 1 else 's'} skipped{more}\n")
    where = ", ".join(str(s) for s in sources)
    if counts.dialogs == 0:
        return _fail(f"{where}: no confirmed dialog to fit ({len(read.dialogs)} dialogs in {read.files} files, "
                     f"none ended with a confirmed request)")
    fit = fit_noise(counts, args.smoothing)
    written: Path | None = None
    if not args.dry_run:
        try:
            written = write_fitted(workspace, fit)
        except ModelParamsError as exc:
            return _fail(str(exc))
        except OSError as exc:
            return _fail(f"{workspace / 'dialog.yaml'}: cannot write: {exc.strerror or exc}")
    if args.png is not None:
        try:
            plot_noise_fit(fit, args.png)
        except OSError as exc:
            return _fail(f"{args.png}: cannot write: {exc.strerror or exc}")
    unconfirmed = len(read.dialogs) - counts.dialogs
    if args.json:
        data = {
            "fitted": fit.to_section(),
            "files": read.files,
            "dialogs_read": len(read.dialogs),
            "unconfirmed": unconfirmed,
            "skipped_lines": len(read.skipped),
            "written": None if written is None else str(written),
            "png": None if args.png is None else str(args.png),
        }
        sys.stdout.write(json.dumps(data, sort_keys=True) + "\n")
        return 0
    lines = [
        f"{fit.source}; {unconfirmed:,} unconfirmed dialog{'' if unconfirmed == 1 else 's'} left out; "
        f"smoothing {fit.smoothing:g}",
        "",
        fit.table(),
        "",
        f"wrote the fitted section of {written}" if written is not None else "dry run: dialog.yaml not changed",
    ]
    if args.png is not None:
        lines.append(f"wrote {args.png}")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0
