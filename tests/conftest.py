"""Shared fixtures: no test ever touches the user's real workspace."""

from __future__ import annotations

import pytest


@pytest.fixture(autouse=True)
def _isolated_workspace(tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch) -> None:
    """Point the default workspace at a fresh temporary directory for every test."""
    monkeypatch.setenv("CCGDIALOG_WORKSPACE", str(tmp_path_factory.mktemp("workspace")))
