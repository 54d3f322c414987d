"""``ccgdialog pomdp export / solve / evaluate``."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dialog.pomdp.cassandra import read_pomdp, write_pomdp
from dialog.cli import main
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.policyfile import read_policy, write_policy

TIGER = """discount: 0.95
values: reward
states: tiger-left tiger-right
actions: listen open-left open-right
observations: obs-left obs-right
T: listen identity
T: open-left uniform
T: open-right uniform
O: listen
0.85 0.15
0.15 0.85
O: open-left uniform
O: open-right uniform
R: listen : * : * : * -1
R: open-left : tiger-left : * : * -100
R: open-left : tiger-right : * : * 10
R: open-right : tiger-left : * : * 10
R: open-right : tiger-right : * : * -100
"""


def test_export_synthetic(tmp_path, capsys):
    """4x4: 16 requests + terminal; 2 asks + 8 confirms + 16 reports; 1 task + 8 values + yes/no/none."""
    out = tmp_path / "d.pomdp"
    assert main(["pomdp", "export", "--items", "4", "--recipients", "4", "-o", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["states"], data["actions"], data["observations"]) == (17, 26, 12)
    p = read_pomdp(out)
    assert p.n_states == 17 and p.terminal == (16,)


def test_export_knowledge_track(tmp_path, capsys):
    """The knowledge track of 2x3 adds 2 unknown-recipient and 3 unknown-item states."""
    out = tmp_path / "k.pomdp"
    assert main(["pomdp", "export", "--track", "knowledge", "--items", "2", "--recipients", "3", "-o", str(out)]) == 0
    assert "|S| = 12" in capsys.readouterr().out


def test_export_workspace(tmp_path, capsys):
    """Exporting a workspace builds the model from its KB (the shipped default domain on first use)."""
    out = tmp_path / "w.pomdp"
    assert main(["pomdp", "export", "--workspace", str(tmp_path / "ws"), "-o", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["states"] == read_pomdp(out).n_states > 1


def test_export_needs_both_sizes(tmp_path, capsys):
    """--items without --recipients is refused with exit status 1."""
    assert main(["pomdp", "export", "--items", "3", "-o", str(tmp_path / "x.pomdp")]) == 1
    assert "--recipients" in capsys.readouterr().err


def test_solve_writes_policy(tmp_path, capsys):
    """Solving Tiger writes a readable policy and reports bounds with lower <= upper."""
    model = tmp_path / "tiger.pomdp"
    model.write_text(TIGER)
    out = tmp_path / "tiger.policy"
    assert main(["pomdp", "solve", str(model), "--time", "2", "--precision", "0.01", "-o", str(out), "--json",
                 "--progress", "lines"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["lower"] <= data["upper"] + 1e-9
    assert "solving tiger.pomdp: done" in captured.err and "lower" in captured.err  # the progress lines
    assert read_policy(out, pomdp=read_pomdp(model)).n_states == 2


def test_evaluate_always_listen(tmp_path, capsys):
    """Always listening for 10 steps earns -(1 - 0.95^10) / 0.05 every run, with a zero-width interval."""
    model = tmp_path / "tiger.pomdp"
    model.write_text(TIGER)
    pol = tmp_path / "listen.policy"
    write_policy(AlphaVectorPolicy(np.zeros((1, 2)), np.array([0]), 3), pol)
    argv = ["pomdp", "evaluate", str(model), str(pol), "--sims", "50", "--seed", "3", "--max-steps", "10", "--json"]
    assert main(argv) == 0
    data = json.loads(capsys.readouterr().out)
    expected = -(1 - 0.95**10) / 0.05
    assert data["mean"] == pytest.approx(expected)
    assert data["low"] == pytest.approx(expected) and data["high"] == pytest.approx(expected)
    assert data["mean_turns"] == 10
    assert data["success_rate"] is None


def test_evaluate_text_output(tmp_path, capsys):
    """The text form names the mean, the 95% interval, the turns and the success rate."""
    from dialog.model import build_dialog_model, synthetic_requests

    m = build_dialog_model(synthetic_requests(2, 2))
    write_pomdp(m.pomdp, tmp_path / "d.pomdp")
    # always report <delivery, item1, person1>: right in a quarter of the runs, one turn each
    report = m.report(m.requests[0])
    write_policy(AlphaVectorPolicy(np.zeros((1, 5)), np.array([report]), m.pomdp.n_actions), tmp_path / "r.policy")
    assert main(["pomdp", "evaluate", str(tmp_path / "d.pomdp"), str(tmp_path / "r.policy"), "--sims", "4000"]) == 0
    text = capsys.readouterr().out
    assert "95% interval" in text and "mean turns 1.00" in text
    rate = float(text.split("success rate ")[1].split()[0])
    assert abs(rate - 0.25) < 0.03
    mean = float(text.split("mean discounted reward ")[1].split()[0])
    assert math.isclose(mean, 0.25 * 30 - 0.75 * 30, abs_tol=1.5)


def test_bad_pomdp_file_one_line(tmp_path, capsys):
    """A broken .pomdp file gives exit 1 and one stderr line with path:line:col."""
    bad = tmp_path / "bad.pomdp"
    bad.write_text(TIGER.replace("T: open-left uniform", "T: open-left unifrm"))
    assert main(["pomdp", "solve", str(bad), "-o", str(tmp_path / "x.policy")]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert f"{bad}:7:" in err[0]


def test_bad_policy_file_one_line(tmp_path, capsys):
    """A policy for another model gives exit 1 and one line naming the policy file."""
    model = tmp_path / "tiger.pomdp"
    model.write_text(TIGER)
    pol = tmp_path / "p.policy"
    write_policy(AlphaVectorPolicy(np.zeros((1, 3)), np.array([0]), 3), pol)
    assert main(["pomdp", "evaluate", str(model), str(pol)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{pol}:" in err[0] and "2 states" in err[0]


def test_missing_file(tmp_path, capsys):
    """A file that does not exist is one line and exit 1, not a traceback."""
    assert main(["pomdp", "solve", str(tmp_path / "nope.pomdp"), "-o", str(tmp_path / "x.policy")]) == 1
    assert "cannot read" in capsys.readouterr().err
