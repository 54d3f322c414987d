"""Audit regressions for the lexicon's workspace directory."""

from __future__ import annotations

import os

import pytest

from lexicon.grammar import workspace_lexicon_dir


def test_empty_workspace_path_is_refused(tmp_path, monkeypatch):
    """workspace_lexicon_dir("") is refused instead of copying the lexicon into the current directory."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError, match="empty path"):
        workspace_lexicon_dir("")
    assert os.listdir(tmp_path) == []


def test_workspace_that_is_a_file(tmp_path, capsys):
    """`ccgparse --workspace FILE` exits 1 naming the file and saying it is not a directory."""
    from lexicon.cli import main

    f = tmp_path / "ws"
    f.write_text("x\n")
    assert main(["alice", "--workspace", str(f)]) == 1
    err = capsys.readouterr().err
    assert f"{f}: expected a directory" in err


def test_lexicon_inside_workspace_that_is_a_file(tmp_path):
    """WORKSPACE/lexicon being a regular file raises NotADirectoryError naming it."""
    (tmp_path / "lexicon").write_text("x\n")
    with pytest.raises(NotADirectoryError, match="lexicon"):
        workspace_lexicon_dir(tmp_path)
