"""Shared fixtures: no test ever touches the user's real workspace; property tests repeat exactly."""

from __future__ import annotations

import os
from pathlib import Path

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


@pytest.fixture(scope="session")
def speech_models(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A ``speech/`` folder holding the recognizer's files for the shipped lexicon, made once a session
    (about five seconds of CPU): copied into a fresh workspace, they are reused there, being named by a
    digest of the vocabulary. Needs pocketsphinx; the tests that use it check for it first."""
    from dialog.speech import prepare
    from lexicon import workspace_grammar

    root = tmp_path_factory.mktemp("speech-models")
    prepare(workspace_grammar(root / "ws"), root)
    return root / "speech"


@pytest.fixture(autouse=True)
def _isolated_workspace(
    tmp_path_factory: pytest.TempPathFactory, monkeypatch: pytest.MonkeyPatch, _session_cache: str
) -> None:
    """Point the default workspace at a fresh temporary directory for every test, and the user cache
    (compiled lexicons) at one shared by the session."""
    monkeypatch.setenv("CCGDIALOG_WORKSPACE", str(tmp_path_factory.mktemp("workspace")))
    monkeypatch.setenv("XDG_CACHE_HOME", _session_cache)


# Scheduling for `pytest -n 2 --dist loadgroup` (the README's test command). The longest modules
# are sent to the workers first, so the short tests left at the end fill both workers evenly instead
# of one long module running alone at the end. The modules whose tests share an expensive module-scoped
# fixture (a solved policy set, a small learning run, a server and a browser) run on one worker as one
# group, so the fixture is built once instead of once per worker. Ranks and groups only order and place
# tests: each test's verdict is the same in any order.
SLOW_FIRST = (
    "test_experiment_claims",
    "test_experiment_ray",
    "test_web_browser",
    "test_learning_experiment",
    "test_fuzz_dialogs",
    "test_learning_crash",
    "test_learning_aligned",
    "test_dialog_learning_right",
    "test_background_solve",
    "test_experiment_profiles",
    "test_agent_scale",
    "test_authors_profile",
    "test_speech",
    "test_web_audio",
)
#: Modules whose tests share an expensive module-scoped fixture: one group each.
SHARED_FIXTURE = frozenset({
    "test_authors_profile", "test_dialog_agent", "test_experiment_claims", "test_experiment_profiles",
    "test_experiment_ray", "test_experiment_run", "test_experiment_shapes", "test_learning_agent", "test_learning_crash",
    "test_learning_experiment", "test_study_config", "test_web_api", "test_web_browser",
})


#: Modules that share a session-scoped fixture: one group for them all, so it is made on one worker only
#: (``speech_models``: five seconds of CPU).
SHARED_GROUPS = {"test_web_audio": "speech-models", "test_speech_microphone": "speech-models"}


def _module(item: pytest.Item) -> str:
    return item.nodeid.split("::", 1)[0].rsplit("/", 1)[-1].removesuffix(".py")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    rank = {name: i for i, name in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(_module(item), len(rank)))  # stable: file order otherwise
    for item in items:
        if _module(item) in SHARED_FIXTURE:
            item.add_marker(pytest.mark.xdist_group(_module(item)))
        elif _module(item) in SHARED_GROUPS:
            item.add_marker(pytest.mark.xdist_group(SHARED_GROUPS[_module(item)]))
