"""``ccgdialog study init`` and ``ccgdialog study report`` end to end in a temporary workspace."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import dialog.cli.app as app


@pytest.fixture(autouse=True)
def _study_command(monkeypatch: pytest.MonkeyPatch) -> None:
    """The study command is registered (app.py lists it; this keeps the tests independent of that edit)."""
    if "dialog.cli.study" not in app._SUBCOMMANDS:
        monkeypatch.setattr(app, "_SUBCOMMANDS", app._SUBCOMMANDS + ("dialog.cli.study",))
    monkeypatch.delenv("CCGDIALOG_WORKSPACE", raising=False)


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = app.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_init_then_report_on_the_empty_store(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """init W --preset paper-robot writes the study; report --json on it (no store yet) gives zero dialogs,
    the two conditions and p-values None, on stdout as one JSON object."""
    w = tmp_path / "w"
    code, out, err = run(capsys, "study", "init", str(w), "--preset", "paper-robot", "--no-warm-up", "--seed", "3")
    assert code == 0, err
    assert "within-subject, dual-track vs static" in out and "latte, muffin, Nate, Priya" in out
    assert "study init: preparing the base domain" in err
    assert (w / "study" / "study.yaml").is_file() and (w / "study" / "base" / "kb").is_dir()
    code, out, err = run(capsys, "study", "report", "--workspace", str(w), "--json")
    assert code == 0, err
    data = json.loads(out)
    assert (data["preset"], data["design"], data["conditions"]) == ("paper-robot", "within", ["dual-track", "static"])
    assert data["dialogs"] == 0 and data["surveys"] == 0 and "no surveys yet" in data["note"]
    assert all(t["p_value"] is None for t in data["tests"])


def test_report_with_rows_stored_through_the_store(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Two participants (AB and BA) with surveys, stored by StudyStore: the report's Table 1 has the means
    (dual Q1 (4 + 3)/2 = 3.5, static Q1 (2 + 3)/2 = 2.5), the success counts (the static dialog for nate was
    not confirmed) and writes the CSV and the PNG."""
    from dialog.web.store import StudyStore

    w = tmp_path / "w"
    assert run(capsys, "study", "init", str(w), "--preset", "paper-robot", "--no-warm-up")[0] == 0
    with StudyStore.open(w) as store:
        for p, order in (("p1", ["dual-track", "static"]), ("p2", ["static", "dual-track"])):
            store.add_participant(p, order)
            for trial, agent in enumerate(order, 1):
                sid = f"{p}-{agent}"
                store.add_session(sid, agent, p, trial)
                nate = p == "p1"
                confirmed = not (nate and agent == "static")
                request = {"task": "delivery", "item": "coffee", "recipient": "nate" if nate else "bob"}
                store.finish_session(sid, done=True, confirmed=confirmed, request=request if confirmed else None,
                                     learned=[], turns=3 if agent == "dual-track" else 6)
        store.add_survey("p1-dual-track", 4, 3, 1, 3, "coffee", "nate")
        store.add_survey("p1-static", 2, 1, 3, 1, "coffee", "nate")
        store.add_survey("p2-dual-track", 3, 3, 1, 3)
        store.add_survey("p2-static", 3, 2, 2, 2)
    csv_path, png_path = tmp_path / "r.csv", tmp_path / "r.png"
    code, out, err = run(capsys, "study", "report", str(w), "--json", "--csv", str(csv_path), "--png", str(png_path))
    assert code == 0, err
    data = json.loads(out)
    assert data["participants"] == 2 and data["dialogs"] == 4 and data["surveys"] == 4
    assert data["table"]["dual-track"]["q1"]["mean"] == 3.5 and data["table"]["static"]["q1"]["mean"] == 2.5
    assert data["success"]["dual-track"]["successes"] == 2 and data["success"]["static"]["successes"] == 1
    assert data["turns"]["static"] == {"n": 2, "mean": 6.0, "median": 6.0}
    assert csv_path.read_text(encoding="utf-8").startswith("condition,label,measure,n,mean")
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {csv_path}" in err
    code, out, _ = run(capsys, "study", "report", "--workspace", str(w))
    assert code == 0 and "Table 1" in out and "Dual track (n=2)" in out and "Wilcoxon signed-rank" in out


def test_between_subject_preset_reports_mann_whitney(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """paper-mturk: the tests are Mann-Whitney U and Fisher's exact test."""
    w = tmp_path / "w"
    assert run(capsys, "study", "init", str(w), "--preset", "paper-mturk", "--no-warm-up")[0] == 0
    data = json.loads(run(capsys, "study", "report", str(w), "--json")[1])
    assert data["design"] == "between"
    assert [t["test"] for t in data["tests"]] == ["Mann-Whitney U"] * 5 + ["Fisher exact"]


def test_init_twice_is_one_clear_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A second init without --force fails with one line naming study.yaml and --force; no traceback."""
    w = tmp_path / "w"
    assert run(capsys, "study", "init", str(w), "--preset", "paper-robot", "--no-warm-up")[0] == 0
    code, out, err = run(capsys, "study", "init", str(w), "--preset", "paper-mturk", "--no-warm-up")
    assert code == 1 and out == ""
    assert err.strip().count("\n") == 0 and "study.yaml: a study exists already; pass --force" in err
    assert "Traceback" not in err
    code, out, _ = run(capsys, "study", "init", str(w), "--preset", "paper-mturk", "--no-warm-up", "--force", "--json")
    assert code == 0 and json.loads(out)["preset"] == "paper-mturk"


@pytest.mark.parametrize(("argv", "message"), [
    (["study", "report", "{missing}"], "no such workspace directory"),
    (["study", "report", "{w}", "--workspace", "{other}"], "two workspaces given"),
])
def test_report_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    """A workspace that is not there, or two different ones, is one line on stderr and exit status 1."""
    (tmp_path / "w").mkdir()
    names = {"missing": str(tmp_path / "missing"), "w": str(tmp_path / "w"), "other": str(tmp_path / "other")}
    code, out, err = run(capsys, *[a.format(**names) for a in argv])
    assert code == 1 and out == "" and message in err and err.count("\n") == 1


def test_broken_study_yaml_is_reported_with_its_position(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """report on a study.yaml with a bad design prints path:line:col and the line, not a traceback."""
    w = tmp_path / "w"
    assert run(capsys, "study", "init", str(w), "--preset", "paper-robot", "--no-warm-up")[0] == 0
    path = w / "study" / "study.yaml"
    path.write_text(path.read_text(encoding="utf-8").replace("design: within", "design: sideways"), encoding="utf-8")
    code, _, err = run(capsys, "study", "report", str(w))
    assert code == 1 and f"{path}:5:9: design: expected one of within, between" in err and "Traceback" not in err


def test_workspace_from_the_environment(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """Without W or --workspace the study is made in $CCGDIALOG_WORKSPACE (the one workspace rule)."""
    monkeypatch.setenv("CCGDIALOG_WORKSPACE", str(tmp_path / "env"))
    assert run(capsys, "study", "init", "--preset", "paper-robot", "--no-warm-up")[0] == 0
    assert (tmp_path / "env" / "study" / "study.yaml").is_file()


def test_help_imports_no_numerics() -> None:
    """Building the study command's parser (ccgdialog study init --help) imports no numpy, scipy or matplotlib."""
    code = (
        "import sys\n"
        "from dialog.cli.app import main\n"
        "try:\n    main(['study', 'init', '--help'])\nexcept SystemExit:\n    pass\n"
        "bad = sorted(m for m in ('numpy', 'scipy', 'matplotlib', 'clingo') if m in sys.modules)\n"
        "print('HEAVY', bad)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "--preset" in result.stdout and "HEAVY []" in result.stdout, result.stdout + result.stderr
