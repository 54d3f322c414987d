"""Progress of solves on stderr: a bar on a terminal, plain lines for a log, or nothing.

:func:`dialog.pomdp.solver.solve` calls its ``progress`` callback with a
:class:`~dialog.pomdp.solver.SolveProgress` after every search trial and once more with
``done=True``. :class:`SolveBars` turns those calls into one bar per solve, labelled with what is
being solved::

    bars = SolveBars()                                   # the style from $CCGDIALOG_PROGRESS or the stream
    solve(pomdp, max_iterations=8, progress=bars.callback("solving the dialog policy"))
    bars.close()

The style (:func:`progress_style`):

* ``"bar"``: a tqdm bar per solve: for a counted solve (``max_iterations``) the trials done of
  the total, then the batches of a symmetric solve's unfolding (at most
  ``dialog.pomdp.solver.UNFOLD_BATCHES``; the bar counts both), for a timed one the seconds of
  the time limit; and the bounds at the start belief;
* ``"lines"``: for logs, one plain line when a solve starts, one every ``every`` seconds
  (default 10) and one when it ends;
* ``"none"``: nothing;
* ``"auto"`` (the default): ``$CCGDIALOG_PROGRESS`` if it is set to one of the above, else
  ``"bar"`` when the stream is a terminal and ``"none"`` when it is not (a pipe or a log file
  stays clean).

``SolveBars(plain=True)`` is for what a person sees (``ccgdialog chat``): the bar shows the label,
the share done and the time only, and the plain lines put the solver's numbers (trials,
unfolding, the bounds) in brackets marked ``solver:``, for the developer reading a log.

Progress never goes to stdout.
"""

from __future__ import annotations

import io
import os
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:  # the solver (numpy, scipy) is not needed to show progress
    from dialog.pomdp.evaluate import EvaluationProgress
    from dialog.pomdp.solver import SolveProgress

__all__ = ["EvaluationBar", "PROGRESS_ENV", "PROGRESS_STYLES", "SolveBars", "progress_style"]

#: The environment variable that chooses the style of ``"auto"``.
PROGRESS_ENV = "CCGDIALOG_PROGRESS"
#: The styles :func:`progress_style` accepts.
PROGRESS_STYLES = ("auto", "bar", "lines", "none")


def progress_style(requested: str | bool | None = "auto", stream: TextIO | None = None) -> str:
    """The style to use: ``"bar"``, ``"lines"`` or ``"none"``.

    Args:
        requested: one of :data:`PROGRESS_STYLES`; ``True``/``None`` mean ``"auto"``, ``False``
            means ``"none"``.
        stream: where progress would go (default ``sys.stderr``); ``"auto"`` asks whether it is
            a terminal.

    Raises:
        ValueError: for an unknown style (also in ``$CCGDIALOG_PROGRESS``).
    """
    if requested is None or requested is True:
        requested = "auto"
    elif requested is False:
        requested = "none"
    if requested not in PROGRESS_STYLES:
        raise ValueError(f"progress style must be one of {', '.join(PROGRESS_STYLES)}, found {requested!r}")
    if requested != "auto":
        return requested
    env = os.environ.get(PROGRESS_ENV, "").strip().lower()
    if env and env != "auto":
        if env not in PROGRESS_STYLES:
            raise ValueError(f"${PROGRESS_ENV} must be one of {', '.join(PROGRESS_STYLES)}, found {env!r}")
        return env
    out = stream if stream is not None else sys.stderr
    try:
        return "bar" if out.isatty() else "none"
    except (AttributeError, ValueError):  # a closed or odd stream
        return "none"


def _sized(stream: TextIO) -> bool:
    """Whether ``stream`` is a terminal that reports its size."""
    try:
        size = os.get_terminal_size(stream.fileno())
    except (AttributeError, ValueError, OSError, io.UnsupportedOperation):
        return False
    return size.columns > 0 and size.lines > 0


def _bounds(p: SolveProgress) -> str:
    return f"lower {p.lower:.3f} upper {p.upper:.3f}"


def _solver(p: SolveProgress) -> str:
    """The solver's numbers of ``p``, labelled for developers (the plain style's lines)."""
    total = f"/{p.max_iterations}" if p.max_iterations else ""
    unfolding = f", unfolding batch {p.unfold_batches}" if p.phase == "unfold" and not p.done else ""
    return f"[solver: {p.iterations}{total} trials{unfolding}; bounds at the start belief: {_bounds(p)}]"


class SolveBars:
    """One progress bar (or plain line, or nothing) per solve, on ``stream`` (default ``sys.stderr``).

    Call it as ``bars(label, progress)`` (the form ``Agent(solve_progress=...)`` and
    ``run_experiment(solve_progress=...)`` take) or hand ``bars.callback(label)`` to
    :func:`~dialog.pomdp.solver.solve` or :func:`~dialog.pomdp.cache.get_or_solve`. Each label
    has its own bar, so solves running side by side (an experiment's worker processes) each show
    theirs; a bar ends when its solve reports ``done``, or at :meth:`close`.

    Args:
        stream: where to write (default: ``sys.stderr`` at construction).
        style: see :func:`progress_style` (default ``"auto"``).
        every: seconds between two plain lines in the ``"lines"`` style.
        plain: for a person rather than a developer (see the module docstring): no solver numbers
            on the bar, and labelled ones on the lines.
    """

    def __init__(self, stream: TextIO | None = None, style: str | bool | None = "auto", every: float = 10.0,
                 *, plain: bool = False) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.plain = plain
        self.style = progress_style(style, self.stream)
        self.every = float(every)
        self._bars: dict[str, Any] = {}  # label -> its tqdm bar (style "bar") or None (style "lines")
        self._last_line: dict[str, float] = {}

    @property
    def enabled(self) -> bool:
        """Whether anything is written."""
        return self.style != "none"

    def callback(self, label: str) -> Callable[[SolveProgress], None]:
        """A ``progress`` callback for one solve, shown as ``label``."""

        def report(p: SolveProgress) -> None:
            self(label, p)

        return report

    def __call__(self, label: str, p: SolveProgress) -> None:
        if self.style == "none":
            return
        if label not in self._bars:
            self._bars[label] = self._start(label, p)
        if self.style == "bar":
            self._update_bar(self._bars[label], p)
        else:
            self._line(label, p)
        if p.done:
            self._end(label)

    def close(self) -> None:
        """End every open bar."""
        for label in list(self._bars):
            self._end(label)

    def _end(self, label: str) -> None:
        bar = self._bars.pop(label, None)
        self._last_line.pop(label, None)
        if bar is not None:
            bar.close()

    # -- the styles ------------------------------------------------------------------

    def _start(self, label: str, p: SolveProgress) -> Any:
        self._last_line[label] = time.monotonic()
        if self.style == "lines":
            if self.plain:
                kind = f"up to {p.time_limit or 0:g} s" if not p.max_iterations else f"[solver: {p.max_iterations} trials]"
                self._write(f"{label}: started {kind}")
                return None
            kind = f"{p.max_iterations} trials" if p.max_iterations else f"up to {p.time_limit or 0:g} s"
            self._write(f"{label}: {kind} ...")
            return None
        from tqdm import tqdm  # imported late: only a shown bar needs it

        if p.max_iterations:
            total: float = p.max_iterations + p.max_unfold_batches
            fmt = "{desc}: {percentage:3.0f}%|{bar}| [{elapsed}{postfix}]"
        else:
            total = float(p.time_limit or 1.0)
            fmt = "{desc}: {percentage:3.0f}%|{bar}| {elapsed} of " + f"{total:g} s" + "{postfix}"
        # a terminal that reports no size (a pty made without one) would hide the bar: assume 100 x 24
        sized = _sized(self.stream)
        return tqdm(total=total, desc=label, file=self.stream, bar_format=fmt, leave=True, mininterval=0.2,
                    dynamic_ncols=sized, ncols=None if sized else 100, nrows=None if sized else 24)

    def _update_bar(self, bar: Any, p: SolveProgress) -> None:
        if bar is None:
            return
        if p.max_iterations:
            position = float(bar.total) if p.done else float(min(p.iterations, p.max_iterations) + p.unfold_batches)
            trials = f"trials {p.iterations}/{p.max_iterations}"
        else:
            position = float(bar.total if p.done else min(p.seconds, bar.total))
            trials = f"trials {p.iterations}"
        bar.n = min(position, float(bar.total))
        if self.plain:  # the share done and the time say enough to a person
            if p.done:
                bar.refresh()
            else:
                bar.update(0)
            return
        postfix = trials
        if p.phase == "unfold" and not p.done:
            postfix += f", unfolding {p.unfold_batches}" + (f"/{p.max_unfold_batches}" if p.max_unfold_batches else "")
        bar.set_postfix_str(f"{postfix}, {_bounds(p)}", refresh=False)
        if p.done:
            bar.refresh()
        else:
            bar.update(0)  # redraws at most every mininterval

    def _line(self, label: str, p: SolveProgress) -> None:
        now = time.monotonic()
        if self.plain:
            if p.done:
                self._write(f"{label}: done in {p.seconds:.1f} s {_solver(p)}")
            elif now - self._last_line.get(label, 0.0) >= self.every:
                self._last_line[label] = now
                self._write(f"{label}: {p.seconds:.1f} s so far {_solver(p)}")
            return
        if p.done:
            self._write(f"{label}: done, {p.iterations} trials in {p.seconds:.1f} s, {_bounds(p)}")
        elif now - self._last_line.get(label, 0.0) >= self.every:
            self._last_line[label] = now
            total = f"/{p.max_iterations}" if p.max_iterations else ""
            unfolding = f", unfolding batch {p.unfold_batches}" if p.phase == "unfold" else ""
            self._write(f"{label}: {p.iterations}{total} trials{unfolding}, {p.seconds:.1f} s, {_bounds(p)}")

    def _write(self, text: str) -> None:
        self.stream.write(text + "\n")
        self.stream.flush()


class EvaluationBar:
    """The progress of one :func:`dialog.pomdp.evaluate.simulate` on ``stream`` (default ``sys.stderr``):
    a bar of the runs ended of those asked for, plain lines every ``every`` seconds, or nothing.

    Hand the instance itself to ``simulate(progress=...)``; :meth:`close` ends the bar.
    """

    def __init__(self, label: str, stream: TextIO | None = None, style: str | bool | None = "auto",
                 every: float = 10.0) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.style = progress_style(style, self.stream)
        self.every = every
        self._bar: Any = None
        self._last = 0.0

    def __call__(self, p: EvaluationProgress) -> None:
        if self.style == "bar":
            if self._bar is None:
                from tqdm import tqdm

                sized = _sized(self.stream)
                self._bar = tqdm(total=p.sims, desc=self.label, file=self.stream, unit=" runs", leave=True,
                                 mininterval=0.2, dynamic_ncols=sized, ncols=None if sized else 100)
            self._bar.n = p.runs
            if p.done:
                self._bar.refresh()
            else:
                self._bar.update(0)
        elif self.style == "lines":
            now = time.monotonic()
            if p.done:
                self._write(f"{self.label}: {p.runs} of {p.sims} runs in {p.seconds:.1f} s")
            elif not self._last or now - self._last >= self.every:
                self._last = now
                self._write(f"{self.label}: {p.runs} of {p.sims} runs ended, {p.seconds:.1f} s")

    def close(self) -> None:
        """End the bar (if one is shown)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def _write(self, text: str) -> None:
        self.stream.write(text + "\n")
        self.stream.flush()
