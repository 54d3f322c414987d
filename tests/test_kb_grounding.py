"""A user rule that never finishes grounding is stopped with a clear error instead of hanging."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from kb import KnowledgeBase
from kb.errors import GroundingTimeout, KBError


def _workspace_with(tmp_path: Path, name: str, text: str) -> Path:
    ws = tmp_path / "ws"
    KnowledgeBase(ws)  # copies the shipped domain
    (ws / "kb" / name).write_text(text, encoding="utf-8")
    return ws


def test_endless_rule_is_stopped_in_time(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """p(X+1) :- p(X). derives without end: loading raises GroundingTimeout naming the file, in about the limit."""
    ws = _workspace_with(tmp_path, "counting.lp", "p(0).\np(X+1) :- p(X).\n")
    monkeypatch.setenv("CCGDIALOG_GROUND_SECONDS", "1")
    began = time.monotonic()
    with pytest.raises(GroundingTimeout) as info:
        KnowledgeBase(ws)
    assert time.monotonic() - began < 10
    assert "counting.lp" in str(info.value) and isinstance(info.value, KBError)


def test_ordinary_user_rules_still_load(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A user file that grounds quickly passes the trial and takes part in the program."""
    ws = _workspace_with(tmp_path, "offices.lp", "office(alice, lab).\nhas_office(P) :- office(P, _).\n")
    monkeypatch.setenv("CCGDIALOG_GROUND_SECONDS", "5")
    kb = KnowledgeBase(ws)
    assert kb.atoms("has_office") == (("alice",),)


def test_kb_check_reports_the_endless_rule(tmp_path: Path) -> None:
    """`ccgdialog kb check` exits 1 with one clear line, no traceback."""
    ws = _workspace_with(tmp_path, "counting.lp", "p(0).\np(X+1) :- p(X).\n")
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from dialog.cli import main; sys.exit(main(sys.argv[1:]))",
         "kb", "check", "--workspace", str(ws)],
        capture_output=True, text=True, timeout=60, env={**os.environ, "CCGDIALOG_GROUND_SECONDS": "1"},
    )
    assert proc.returncode == 1
    assert "counting.lp" in proc.stderr + proc.stdout and "Traceback" not in proc.stderr
