"""No input makes a ccgdialog command hang or crash: a broken workspace is one clear message and exit 1.

Each row of ``BROKEN`` breaks a fresh workspace one way; every command that reads the broken part
must exit with status 1, print where the problem is (``path:line:col`` for a file) and never a
Python traceback. The commands run in-process through :func:`dialog.cli.main`, as a user's shell
would run them.
"""

from __future__ import annotations

import io
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from dialog.cli import main
from kb import KBError, KnowledgeBase, SolvingTimeout
from lexicon.grammar import workspace_lexicon_dir

PIGEONHOLE = "pigeon(1..14). hole(1..13).\n1 { in(P,H) : hole(H) } 1 :- pigeon(P).\n:- in(P,H), in(Q,H), P < Q.\n"


def _workspace(tmp_path: Path) -> Path:
    ws = tmp_path / "ws"
    KnowledgeBase(ws)
    workspace_lexicon_dir(ws)  # copies the shipped lexicon and types
    return ws


def _append(path: Path, text: str) -> None:
    with path.open("a", encoding="utf-8") as handle:
        handle.write(text)


# (what is broken, how to break it, the commands that read it, fragment stderr must hold)
BROKEN: list[tuple[str, Callable[[Path], None], tuple[str, ...], str]] = [
    ("user .lp syntax error", lambda ws: (ws / "kb" / "bad.lp").write_text("p(.\n"), ("chat", "kb", "pomdp"), "bad.lp:1:3:"),
    (
        "bad line in lexicon.ccg",
        lambda ws: _append(ws / "lexicon" / "lexicon.ccg", "zzz :- NP : (\n"),
        ("chat", "lexicon"),
        "lexicon.ccg:",
    ),
    (
        "bad line in learned.ccg",
        lambda ws: (ws / "lexicon" / "learned.ccg").write_text("zzz :- NP : (\n"),
        ("chat", "lexicon"),
        "learned.ccg:1:14:",
    ),
    ("bad types.txt", lambda ws: _append(ws / "lexicon" / "types.txt", "pe < < e\n"), ("chat", "lexicon"), "types.txt:"),
    ("bad dialog.yaml", lambda ws: (ws / "dialog.yaml").write_text("pomdp:\n  x: [1\n"), ("chat", "pomdp"), "dialog.yaml:3:1:"),
    (
        "unsatisfiable user rule",
        lambda ws: (ws / "kb" / "unsat.lp").write_text(":- recipient(alice).\n"),
        ("chat", "kb", "pomdp"),
        "unsat.lp:1:1:",
    ),
    (
        "a pipe named like a program file",
        lambda ws: os.mkfifo(ws / "kb" / "pipe.lp"),
        ("chat", "kb", "pomdp"),
        "pipe.lp: expected a program file, found a pipe",
    ),
    (
        "planted symlink as the kb lock",
        lambda ws: (ws / "kb" / ".lock").unlink(missing_ok=True) or (ws / "kb" / ".lock").symlink_to(ws.parent / "elsewhere"),
        ("kb-add",),
        "symbolic link",
    ),
]

COMMANDS: dict[str, Callable[[Path], list[str]]] = {
    "chat": lambda ws: ["chat", "--workspace", str(ws), "--no-transcript"],
    "kb": lambda ws: ["kb", "check", "--workspace", str(ws)],
    "kb-add": lambda ws: ["kb", "add", "recipient", "Zed", "--workspace", str(ws)],
    "lexicon": lambda ws: ["lexicon", "check", "--workspace", str(ws)],
    "pomdp": lambda ws: ["pomdp", "export", "--workspace", str(ws), "-o", str(ws.parent / "out.pomdp")],
}


def _run(argv: list[str], capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> tuple[int, str]:
    monkeypatch.setattr(sys, "stdin", io.StringIO("bye\n"))
    status = main(argv)
    captured = capsys.readouterr()
    return status, captured.err


@pytest.mark.parametrize(
    ("what", "command", "breaking", "fragment"),
    [(what, command, breaking, fragment) for what, breaking, commands, fragment in BROKEN for command in commands],
    ids=[f"{what}-{command}" for what, _, commands, _ in BROKEN for command in commands],
)
def test_a_broken_workspace_is_one_clear_error(
    tmp_path: Path,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    what: str,
    command: str,
    breaking: Callable[[Path], None],
    fragment: str,
) -> None:
    """Every command that reads the broken part exits 1 with the place of the problem and no traceback."""
    ws = _workspace(tmp_path)
    breaking(ws)
    status, err = _run(COMMANDS[command](ws), capsys, monkeypatch)
    assert status == 1, err
    assert "Traceback" not in err
    assert fragment in err, err
    assert not (ws.parent / "elsewhere").exists()  # a planted lock link is never followed


@pytest.mark.parametrize("command", ["chat", "kb", "lexicon", "pomdp"])
def test_workspace_that_is_a_file(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, command: str) -> None:
    """--workspace naming a file is refused by name, exit 1, no traceback."""
    afile = tmp_path / "afile"
    afile.write_text("not a workspace\n")
    status, err = _run(COMMANDS[command](afile), capsys, monkeypatch)
    assert status == 1 and "Traceback" not in err
    assert str(afile) in err and ("directory" in err), err


@pytest.mark.parametrize("command", ["kb", "chat"])
def test_a_program_that_is_hard_to_solve_stops_within_the_limit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, command: str
) -> None:
    """Pigeonhole 14 into 13 grounds small but has no answer set that clingo finds quickly: the solve is
    cancelled at CCGDIALOG_SOLVE_SECONDS and the command names the user's file."""
    ws = _workspace(tmp_path)
    (ws / "kb" / "pigeon.lp").write_text(PIGEONHOLE)
    monkeypatch.setenv("CCGDIALOG_SOLVE_SECONDS", "1")
    began = time.monotonic()
    status, err = _run(COMMANDS[command](ws), capsys, monkeypatch)
    assert time.monotonic() - began < 15
    assert status == 1 and "Traceback" not in err
    assert "pigeon.lp" in err and "did not finish solving within 1 s" in err, err


def test_solving_timeout_is_a_kb_error_naming_the_file(tmp_path: Path) -> None:
    """The API raises SolvingTimeout (a KBError and a TimeoutError) with the limit and the user files."""
    ws = _workspace(tmp_path)
    (ws / "kb" / "pigeon.lp").write_text(PIGEONHOLE)
    began = time.monotonic()
    with pytest.raises(SolvingTimeout) as info:
        KnowledgeBase(ws, solve_seconds=0.5)
    assert time.monotonic() - began < 10
    assert isinstance(info.value, KBError) and isinstance(info.value, TimeoutError)
    assert info.value.seconds == 0.5 and any(p.endswith("pigeon.lp") for p in info.value.paths)


@pytest.mark.parametrize("bad", ["0", "-1", "soon", "inf"])
def test_a_bad_solve_limit_is_refused(monkeypatch: pytest.MonkeyPatch, bad: str) -> None:
    """CCGDIALOG_SOLVE_SECONDS must be a positive number; anything else is a KBError saying so."""
    monkeypatch.setenv("CCGDIALOG_SOLVE_SECONDS", bad)
    with pytest.raises(KBError, match="CCGDIALOG_SOLVE_SECONDS must be a positive number"):
        KnowledgeBase.in_memory()


# --------------------------------------------------------------------------- the POMDP solver


def _write_big_pomdp(path: Path, n: int = 150) -> None:
    """A short file of n states, actions and observations like the probe's, with rewards that make work.

    Transitions and observations are uniform (dense), so the fast informed bound's matrices would hold
    n^4 entries (half a billion, gigabytes, at n = 150); action a pays 10 in state a, every step costs 1.
    """
    lines = ["discount: 0.95", "values: reward", f"states: {n}", f"actions: {n}", f"observations: {n}", "start: uniform"]
    lines += ["T: * uniform", "O: * uniform"]
    for s in range(n):
        lines += [f"R: * : {s} : * : * -1", f"R: {s} : {s} : * : * 10"]
    path.write_text("\n".join(lines) + "\n", encoding="ascii")


def test_uniform_150_model_solves_within_its_time(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The probe's 130-byte file (150 states, actions, observations, all uniform) ends in time with a policy."""
    path = tmp_path / "uniform.pomdp"
    path.write_text(
        "discount: 0.95\nvalues: reward\nstates: 150\nactions: 150\nobservations: 150\nstart: uniform\n"
        "T: * uniform\nO: * uniform\nR: * : * : * : * -1\n"
    )
    began = time.monotonic()
    status = main(["pomdp", "solve", str(path), "--time", "5", "-o", str(tmp_path / "u.policy"), "--quiet"])
    err = capsys.readouterr().err
    assert time.monotonic() - began < 12
    assert "Traceback" not in err and "MemoryError" not in err
    assert status == 0 and (tmp_path / "u.policy").is_file(), err


def test_big_model_ends_within_time_with_a_policy_or_a_clear_refusal(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """150 x 150 x 150 with --time 5: a policy (the precomputation cut to fit, said in a note) or the
    refusal with the numbers; never a MemoryError, never much past the limit."""
    path = tmp_path / "big.pomdp"
    _write_big_pomdp(path)
    began = time.monotonic()
    status = main(["pomdp", "solve", str(path), "--time", "5", "-o", str(tmp_path / "big.policy"), "--quiet"])
    err = capsys.readouterr().err
    assert time.monotonic() - began < 12
    assert "Traceback" not in err and "MemoryError" not in err
    if status == 0:
        assert (tmp_path / "big.policy").is_file()
        assert "fast informed bound left out" in err  # its matrices would be gigabytes
    else:
        assert status == 1 and "too large to solve here" in err and "150 states" in err, err


def test_model_that_does_not_fit_is_refused_with_the_numbers(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """With 50 MiB allowed the 150-model is refused before anything is built: sizes, need and limit are named."""
    path = tmp_path / "big.pomdp"
    _write_big_pomdp(path)
    monkeypatch.setenv("CCGDIALOG_SOLVER_MEMORY", "50M")
    status = main(["pomdp", "solve", str(path), "--time", "5", "-o", str(tmp_path / "big.policy"), "--quiet"])
    err = capsys.readouterr().err
    assert status == 1 and "Traceback" not in err
    for fragment in ("too large to solve here", "150 states, 150 actions, 150 observations", "50 MiB", "CCGDIALOG_SOLVER_MEMORY"):
        assert fragment in err, err
    assert not (tmp_path / "big.policy").exists()


def test_solver_api_refusal_and_notes(tmp_path: Path) -> None:
    """solve() raises SolverTooLargeError (a SolverError and a MemoryError) past memory_limit, and reports
    in notes what it cut to keep the bound precomputation inside time_limit."""
    from dialog.pomdp.cassandra import read_pomdp
    from dialog.pomdp import POMDPError
    from dialog.pomdp.solver import SolverError, SolverTooLargeError, solve

    path = tmp_path / "big.pomdp"
    _write_big_pomdp(path, 120)
    pomdp = read_pomdp(path)
    with pytest.raises(SolverTooLargeError) as info:
        solve(pomdp, time_limit=2, memory_limit=10 << 20)
    assert isinstance(info.value, SolverError) and isinstance(info.value, MemoryError) and isinstance(info.value, POMDPError)
    assert info.value.needed > info.value.available == 10 << 20
    began = time.perf_counter()
    result = solve(pomdp, time_limit=2)
    assert time.perf_counter() - began < 6
    assert any("fast informed bound" in note for note in result.notes)
    # the bounds stay bounds: the policy's value is the lower one, below the upper
    assert result.lower <= result.upper + 1e-9
    assert np.isfinite(result.lower)


def test_a_short_file_of_huge_transitions_is_refused_at_once(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Ten lines "T: k uniform" over 11,000 states would be 1.2 billion entries: the reader refuses before
    building them, pointing at the line, in well under the time one matrix takes to build."""
    path = tmp_path / "wide.pomdp"
    lines = ["discount: 0.9", "values: reward", "states: 11000", "actions: 10", "observations: 1", "start: uniform"]
    lines += [f"T: {a} uniform" for a in range(10)] + ["O: * uniform", "R: * : * : * : * 1"]
    path.write_text("\n".join(lines) + "\n")
    began = time.monotonic()
    status = main(["pomdp", "solve", str(path), "--time", "5", "-o", str(tmp_path / "w.policy"), "--quiet"])
    err = capsys.readouterr().err
    assert time.monotonic() - began < 5
    assert status == 1 and "Traceback" not in err
    assert "wide.pomdp:7:1: the model is too large" in err, err


@pytest.mark.parametrize("bad", ["lots", "0", "-2G", "G"])
def test_a_bad_solver_memory_limit_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch, bad: str
) -> None:
    """CCGDIALOG_SOLVER_MEMORY that is no positive size is one clear error, not a silent default."""
    path = tmp_path / "tiny.pomdp"
    path.write_text("discount: 0.9\nvalues: reward\nstates: 2\nactions: 1\nobservations: 1\nT: * uniform\nO: * uniform\nR: * : * : * : * 1\n")
    monkeypatch.setenv("CCGDIALOG_SOLVER_MEMORY", bad)
    status = main(["pomdp", "solve", str(path), "--time", "1", "-o", str(tmp_path / "t.policy"), "--quiet"])
    err = capsys.readouterr().err
    assert status == 1 and "Traceback" not in err
    assert "CCGDIALOG_SOLVER_MEMORY must be a number of bytes" in err, err


def test_kb_solve_seconds_option(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """`kb --solve-seconds S` sets the limit for one command (the environment says 60 here)."""
    ws = _workspace(tmp_path)
    (ws / "kb" / "pigeon.lp").write_text(PIGEONHOLE)
    monkeypatch.setenv("CCGDIALOG_SOLVE_SECONDS", "60")
    began = time.monotonic()
    status, err = _run(["kb", "check", "--workspace", str(ws), "--solve-seconds", "0.5"], capsys, monkeypatch)
    assert time.monotonic() - began < 15
    assert status == 1 and "within 0.5 s" in err and "pigeon.lp" in err, err
