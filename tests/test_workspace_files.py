"""Crash-safe workspace writes keep ordinary file permissions; the CLI survives a closed pipe."""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

from grammars import atomic_write


def test_new_file_gets_the_mode_open_would_give(tmp_path: Path) -> None:
    """A new file is 0666 less the umask (0644 under umask 022), not mkstemp's private 0600."""
    old = os.umask(0o022)
    try:
        atomic_write(tmp_path / "a.txt", "x")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "a.txt").stat().st_mode) == 0o644


def test_replaced_file_keeps_its_mode(tmp_path: Path) -> None:
    """Rewriting a file keeps the permissions its owner gave it."""
    path = tmp_path / "b.txt"
    path.write_text("old")
    path.chmod(0o640)
    atomic_write(path, "new")
    assert path.read_text() == "new"
    assert stat.S_IMODE(path.stat().st_mode) == 0o640


@pytest.mark.parametrize("command", ["kb requests", "lexicon list"])
def test_closed_pipe_ends_quietly(tmp_path: Path, command: str) -> None:
    """``ccgdialog kb requests | head -1`` (and ``lexicon list``) print no error when head closes the pipe."""
    code = (
        "import sys; from dialog.cli import main; "
        f"sys.exit(main({command.split()!r} + ['--workspace', sys.argv[1]]))"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(tmp_path / "ws")], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.wait(timeout=60)
    assert "Traceback" not in err and "Broken pipe" not in err
