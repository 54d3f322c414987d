"""Progress of solves: the solver's callback, the bars on stderr, and the commands and APIs that show them.

Progress goes to stderr only (never stdout), as a bar when stderr is a terminal or when asked
(``--progress bar``, ``$CCGDIALOG_PROGRESS``), as plain lines with ``lines``, and not at all on a
pipe by default. No timed assertions.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest

from dialog.model import build_dialog_model, load_params, synthetic_requests
from dialog.pomdp.progress import SolveBars, progress_style
from dialog.pomdp.solver import SolveProgress, solve


class _Tty(io.StringIO):
    """A stream that says it is a terminal."""

    def isatty(self) -> bool:
        return True


@pytest.fixture(scope="module")
def small_pomdp():
    return build_dialog_model(synthetic_requests(2, 2), load_params()).pomdp


def test_counted_solve_reports_every_trial_and_the_end(small_pomdp) -> None:
    """A counted solve calls back with iterations 0, 1, ..., N (knowing N), then once with done."""
    calls: list[SolveProgress] = []
    result = solve(small_pomdp, max_iterations=5, time_limit=120.0, progress=calls.append, precision=0.0)
    iterations = [c.iterations for c in calls if not c.done]
    assert iterations == list(range(result.iterations + 1))
    assert result.iterations == 5 and iterations[-1] == 5
    assert all(c.max_iterations == 5 and c.time_limit == 120.0 for c in calls)
    assert [c.done for c in calls].count(True) == 1 and calls[-1].done
    assert calls[-1].fraction == 1.0 and calls[-1].lower == pytest.approx(result.lower)
    fractions = [c.fraction for c in calls]
    assert fractions == sorted(fractions) and fractions[0] == 0.0


def test_timed_solve_reports_its_time_limit(small_pomdp) -> None:
    calls: list[SolveProgress] = []
    solve(small_pomdp, time_limit=0.5, progress=calls.append)
    assert calls and all(c.max_iterations is None and c.time_limit == 0.5 for c in calls)
    assert calls[-1].done and all(0.0 <= c.fraction <= 1.0 for c in calls)


def _snap(it: int, total: int | None = 4, done: bool = False) -> SolveProgress:
    return SolveProgress(0.1 * it, it, 1.0, 2.0, 3, 4, total, 10.0, done)


def test_bar_style_draws_a_bar_with_trials_and_bounds() -> None:
    out = _Tty()
    bars = SolveBars(out)
    assert bars.style == "bar"
    for it in range(5):
        bars("solving the 2x2 dialog policy", _snap(it))
    bars("solving the 2x2 dialog policy", _snap(4, done=True))
    text = out.getvalue()
    assert "solving the 2x2 dialog policy" in text and "4/4 trials" in text and "100%" in text
    assert "lower 1.000 upper 2.000" in text


def test_lines_style_writes_plain_lines() -> None:
    out = io.StringIO()
    bars = SolveBars(out, style="lines")
    callback = bars.callback("solving the knowledge-track policy")
    for it in range(3):
        callback(_snap(it))
    callback(_snap(3, done=True))
    lines = out.getvalue().splitlines()
    assert lines[0] == "solving the knowledge-track policy: 4 trials ..."
    assert lines[-1].startswith("solving the knowledge-track policy: done, 3 trials")
    assert "\r" not in out.getvalue()


def test_auto_is_quiet_on_a_pipe_and_a_bar_on_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("CCGDIALOG_PROGRESS", raising=False)
    pipe = io.StringIO()
    bars = SolveBars(pipe)
    bars("x", _snap(0))
    bars("x", _snap(4, done=True))
    assert pipe.getvalue() == "" and not bars.enabled
    assert progress_style("auto", _Tty()) == "bar"
    assert progress_style(False, _Tty()) == "none" and progress_style(True, io.StringIO()) == "none"
    monkeypatch.setenv("CCGDIALOG_PROGRESS", "lines")
    assert progress_style("auto", io.StringIO()) == "lines"
    assert progress_style("none", io.StringIO()) == "none"
    monkeypatch.setenv("CCGDIALOG_PROGRESS", "loud")
    with pytest.raises(ValueError, match="CCGDIALOG_PROGRESS"):
        progress_style()
    with pytest.raises(ValueError, match="one of"):
        progress_style("sometimes")


def test_a_new_label_closes_the_previous_bar() -> None:
    out = _Tty()
    bars = SolveBars(out)
    bars("first", _snap(1))
    bars("second", _snap(1, total=None))
    bars.close()
    text = out.getvalue()
    assert "first" in text and "second" in text and "of 10 s" in text
