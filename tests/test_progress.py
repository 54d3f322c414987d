"""Progress of solves: the solver's callback, the bars on stderr, and the commands and APIs that show them.

Progress goes to stderr only (never stdout), as a bar when stderr is a terminal or when asked
(``--progress bar``, ``$CCGDIALOG_PROGRESS``), as plain lines with ``lines``, and not at all on a
pipe by default. No timed assertions.
"""

from __future__ import annotations

import io
import json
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
    """A counted solve calls back with iterations 0, 1, ..., N (knowing N), then per batch of the
    symmetric model's unfolding (rising, at most their known most), then once with done; the
    fraction rises from 0 to 1."""
    calls: list[SolveProgress] = []
    result = solve(small_pomdp, max_iterations=5, time_limit=120.0, progress=calls.append, precision=0.0)
    iterations = [c.iterations for c in calls if c.phase == "search" and not c.done]
    assert iterations == list(range(result.iterations + 1))
    batches = [c.unfold_batches for c in calls if c.phase == "unfold" and not c.done]
    assert batches == list(range(1, len(batches) + 1)) and 0 < len(batches) <= calls[0].max_unfold_batches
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
    assert "solving the 2x2 dialog policy" in text and "trials 4/4" in text and "100%" in text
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


def test_solves_side_by_side_have_a_bar_each() -> None:
    """Two labels open two bars (parallel solves); each ends with its done, the rest at close."""
    out = _Tty()
    bars = SolveBars(out)
    bars("first", _snap(1))
    bars("second", _snap(1, total=None))
    bars("first", _snap(4, done=True))
    assert list(bars._bars) == ["second"]
    bars.close()
    text = out.getvalue()
    assert "first" in text and "second" in text and "of 10 s" in text and not bars._bars


# --------------------------------------------------------------------------- commands and APIs


def test_pomdp_solve_shows_a_bar_on_a_terminal_and_nothing_extra_on_stdout(tmp_path: Path, capsys, monkeypatch) -> None:
    from dialog.cli import main
    from dialog.pomdp.cassandra import write_pomdp

    monkeypatch.delenv("CCGDIALOG_PROGRESS", raising=False)
    model = tmp_path / "d22.pomdp"
    write_pomdp(build_dialog_model(synthetic_requests(2, 2), load_params()).pomdp, model)
    command = ["pomdp", "solve", str(model), "--time", "0.5", "-o", str(tmp_path / "d22.policy"), "--json"]
    assert main(command) == 0  # stderr is not a terminal: no progress
    quiet = capsys.readouterr()
    assert "solving" not in quiet.err and set(json.loads(quiet.out)) >= {"lower", "upper"}
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    assert main(command) == 0
    out = capsys.readouterr().out
    assert json.loads(out).keys() == json.loads(quiet.out).keys()  # stdout is the JSON alone
    text = tty.getvalue()
    assert "solving d22.pomdp" in text and "100%" in text and "of 0.5 s" in text and "lower" in text
    assert "solving" not in out


def test_simulate_progress_goes_to_stderr_only(tmp_path: Path, capsys, monkeypatch) -> None:
    """simulate with a bar solves the 2x2 policy (and the grown shape's) on stderr; stdout is the same as without."""
    from dialog.cli import main

    monkeypatch.delenv("CCGDIALOG_PROGRESS", raising=False)
    command = ["simulate", "--kb-size", "2x2", "--solve-iterations", "3", "--trials", "2", "--policies", str(tmp_path)]
    tty = _Tty()
    monkeypatch.setattr(sys, "stderr", tty)
    assert main(command) == 0
    with_bar = capsys.readouterr().out
    text = tty.getvalue()
    assert "solving the 2x2 dialog policy" in text and "trials 3/3" in text
    assert "solving" not in with_bar and "\r" not in with_bar
    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert main([*command, "--progress", "none"]) == 0
    assert capsys.readouterr().out == with_bar
    lines = io.StringIO()
    monkeypatch.setattr(sys, "stderr", lines)
    assert main([*command, "--progress", "lines", "--policies", str(tmp_path / "again")]) == 0
    assert capsys.readouterr().out == with_bar
    assert "solving the 2x2 dialog policy: done, 3 trials" in lines.getvalue() and "\r" not in lines.getvalue()


def test_agent_reports_its_solves_with_labels(tmp_path: Path) -> None:
    """Agent(solve_progress=...) gets (label, progress) for its counted solve, iterations rising to the total."""
    from dialog.agent import Agent

    calls: list[tuple[str, SolveProgress]] = []
    agent = Agent(tmp_path / "ws", params={"solve_iterations": 2, "knowledge_solve_seconds": 0, "transcript": False},
                  solve_progress=lambda label, p: calls.append((label, p)))
    assert agent.policy_origin.startswith("solved")
    assert {label for label, _ in calls} == {"solving the dialog policy"}
    iterations = [p.iterations for _, p in calls if p.phase == "search" and not p.done]
    assert iterations == [0, 1, 2] and calls[-1][1].done and calls[-1][1].max_iterations == 2


def test_chat_shows_the_solve_on_a_terminal_stderr(tmp_path: Path, monkeypatch) -> None:
    """On a terminal the chat's bar says what is solved and how far it is, in plain words: none of the
    solver's numbers (trials, unfolding, bounds), which a person cannot act on."""
    from dialog.cli.chat import run_chat

    monkeypatch.delenv("CCGDIALOG_PROGRESS", raising=False)
    out, err = io.StringIO(), _Tty()
    params = {"solve_iterations": 2, "knowledge_solve_seconds": 0}
    assert run_chat(workspace=tmp_path / "ws", stdin=io.StringIO("bye\n"), stdout=out, stderr=err, params=params) == 0
    assert "solving the dialog policy" in err.getvalue() and "100%" in err.getvalue()
    for jargon in ("trials", "unfolding", "lower", "upper"):
        assert jargon not in err.getvalue(), jargon
    assert "solving" not in out.getvalue() and out.getvalue().startswith("robot: How can I help you?")


def test_plain_lines_label_the_solver_numbers_for_developers() -> None:
    """SolveBars(plain=True) in the lines style: the numbers stay, inside a bracket marked 'solver:'."""
    out = io.StringIO()
    bars = SolveBars(out, "lines", plain=True)
    bars("learning Nate", _snap(0))
    bars("learning Nate", _snap(4, done=True))
    lines = out.getvalue().splitlines()
    assert lines[0] == "learning Nate: started [solver: 4 trials]"
    assert lines[-1].startswith("learning Nate: done in ") and "[solver: 4/4 trials; bounds at the start belief: lower" in lines[-1]
    for line in lines:
        head = line.split("[solver:")[0]
        assert not any(w in head for w in ("trials", "unfolding", "lower", "upper")), line


def test_get_or_solve_passes_progress_to_the_default_solver(small_pomdp, tmp_path: Path) -> None:
    from dialog.pomdp.cache import get_or_solve

    calls: list[SolveProgress] = []
    got = get_or_solve(small_pomdp, tmp_path, time_limit=0.3, progress=calls.append)
    assert got.origin.startswith("solved") and calls and calls[-1].done
    calls.clear()
    assert get_or_solve(small_pomdp, tmp_path, time_limit=0.3, progress=calls.append).origin == "cache" and not calls


@pytest.mark.parametrize("jobs", [1, 2])
def test_run_experiment_relays_every_solve(tmp_path: Path, jobs: int) -> None:
    """run_experiment(solve_progress=...) hears every shape's solve, from worker processes too."""
    from dialog.experiments.runner import ExperimentConfig, run_experiment

    config = ExperimentConfig(trials=2, sizes=((2, 2),), batches=1, agents=("dual-track",), solve_iterations=2,
                              policy_dir=str(tmp_path))
    calls: list[tuple[str, SolveProgress]] = []
    result = run_experiment(config, jobs=jobs, progress=False, solve_progress=lambda label, p: calls.append((label, p)))
    assert len(result.records) == 2
    done = {label for label, p in calls if p.done}
    assert done == {"solving the 2x2 dialog policy", "solving the 3x2 dialog policy", "solving the 2x3 dialog policy"}
    for label in done:
        its = [p.iterations for name, p in calls if name == label and p.phase == "search" and not p.done]
        assert its == [0, 1, 2], (label, its)
