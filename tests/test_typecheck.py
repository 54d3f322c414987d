"""The packages type-check with mypy (the type checker the project runs in CI)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def test_packages_type_check(tmp_path: Path) -> None:
    """``mypy ccgparse lexicon kb grammars dialog`` reports no errors."""
    pytest.importorskip("mypy")
    result = subprocess.run(
        [sys.executable, "-m", "mypy", "--cache-dir", str(tmp_path / "cache"), "ccgparse", "lexicon", "kb", "grammars", "dialog"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=540,
    )
    assert result.returncode == 0, result.stdout + result.stderr
