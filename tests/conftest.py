"""Shared fixtures: no test ever touches the user's real workspace; property tests repeat exactly."""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

# Property tests draw the same examples on every run (derandomized, no example database), so the
# suite gives the same verdict on every machine and CI run. HYPOTHESIS_PROFILE=explore draws fresh
# random examples while developing.
settings.register_profile("repeatable", derandomize=True, database=None, print_blob=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))


@pytest.fixture(scope="session")
def _session_cache(tmp_path_factory: pytest.TempPathFactory) -> str:
    return str(tmp_path_factory.mktemp("cache"))


@pytest.fixture(autouse=True)
def _isolated_workspace(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch, _session_cache: str
) -> None:
    """Point the default workspace at a fresh temporary directory for every test, and the user cache
    (compiled lexicons) at one shared by the session."""
    monkeypatch.setenv("CCGDIALOG_WORKSPACE", str(tmp_path_factory.mktemp("workspace")))
    monkeypatch.setenv("XDG_CACHE_HOME", _session_cache)
