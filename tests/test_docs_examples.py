"""Every ```python block of README.md and docs/**/*.md runs as written.

Each block runs in its own interpreter, in an empty current directory, with a fresh HOME,
no ``CCGDIALOG_WORKSPACE`` and the XDG directories inside that HOME, and must exit 0
without creating the default workspace: an example that needs a workspace makes one
in a temporary directory and passes it explicitly. Blocks not meant to run are fenced
``text``, ``console`` or ``sh``.

A block that says what it prints does so with ``# => LINE`` comments, after a ``print(...)``
on the same line or on a line of their own (for a print in a loop): the printed lines of such a
block are compared, in order, with those comments; a comment that ends in ``...`` stands for
every line that starts with what comes before it (for a value that depends on a solved policy).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT = 120

_FENCE = re.compile(r"^```(\S*)\s*$")
_EXPECT = re.compile(r"^(?:print\(.*\)\s*)?#\s*=>\s?(.*)$")


def doc_files() -> list[Path]:
    files = [ROOT / "README.md"]
    files += sorted((ROOT / "docs").rglob("*.md"))
    return [f for f in files if f.is_file()]


def python_blocks(text: str) -> list[tuple[int, str]]:
    """(line number of the opening fence, code) of each ```python block, in order."""
    blocks: list[tuple[int, str]] = []
    lang: str | None = None
    start = 0
    lines: list[str] = []
    for number, line in enumerate(text.splitlines(), 1):
        match = _FENCE.match(line)
        if lang is None:
            if match:
                lang, start, lines = match.group(1), number, []
        elif line.strip() == "```":
            if lang == "python":
                blocks.append((start, "\n".join(lines) + "\n"))
            lang = None
        else:
            lines.append(line)
    assert lang is None, f"a code block opened at line {start} is never closed"
    return blocks


def expected_output(code: str) -> list[str]:
    return [m.group(1).rstrip() for line in code.splitlines() if (m := _EXPECT.match(line.strip()))]


def _matches(printed: str, expected: str) -> bool:
    if expected.endswith("..."):
        return printed.startswith(expected[:-3])
    return printed == expected


CASES = [
    pytest.param(path, index, line, code, id=f"{path.relative_to(ROOT)}:{line}")
    for path in doc_files()
    for index, (line, code) in enumerate(python_blocks(path.read_text(encoding="utf-8")))
]


def test_there_are_examples() -> None:
    assert any(path.name == "README.md" for path, *_ in (case.values for case in CASES))
    assert len(CASES) >= 8


def _environment(home: Path, scratch: Path) -> dict[str, str]:
    """The reader's environment with a fresh HOME: no workspace variable, the XDG directories in HOME."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("CCGDIALOG_", "XDG_"))}
    env.update(
        HOME=str(home),
        XDG_DATA_HOME=str(home / ".local" / "share"),
        XDG_CONFIG_HOME=str(home / ".config"),
        XDG_CACHE_HOME=str(home / ".cache"),
        TMPDIR=str(scratch),
        MPLBACKEND="Agg",
        PYTHONDONTWRITEBYTECODE="1",
    )
    return env


FENCES = {"python", "sh", "console", "text", "prolog", "yaml", "json", ""}


@pytest.mark.parametrize("path", doc_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_code_blocks_say_what_they_are(path: Path) -> None:
    """A block is Python (and then runs) or one of the kinds that do not: no ``py`` or ``python3`` escapes."""
    langs = [m.group(1) for m in map(_FENCE.match, path.read_text(encoding="utf-8").splitlines()) if m]
    assert set(langs[::2]) <= FENCES, f"{path.name}: fences {sorted(set(langs[::2]) - FENCES)}"


def test_the_fake_home_holds_the_default_workspace(tmp_path: Path) -> None:
    """The check below looks where grammars.default_workspace() points in the blocks' environment."""
    home, scratch = tmp_path / "home", tmp_path / "tmp"
    home.mkdir()
    scratch.mkdir()
    done = subprocess.run(
        [sys.executable, "-c", "import grammars; print(grammars.default_workspace())"],
        cwd=tmp_path, env=_environment(home, scratch), capture_output=True, text=True, timeout=TIMEOUT,
    )
    assert done.returncode == 0, done.stderr
    assert Path(done.stdout.strip()) == home / ".local" / "share" / "ccgdialog"
    assert not (home / ".local" / "share" / "ccgdialog").exists()


@pytest.mark.parametrize(("path", "index", "line", "code"), CASES)
def test_python_block_runs(path: Path, index: int, line: int, code: str, tmp_path: Path) -> None:
    home = tmp_path / "home"
    cwd = tmp_path / "cwd"
    scratch = tmp_path / "tmp"  # the blocks' tempfile.mkdtemp() workspaces, removed with tmp_path
    for directory in (home, cwd, scratch):
        directory.mkdir()
    env = _environment(home, scratch)
    where = f"{path.relative_to(ROOT)}, python block {index} at line {line}"
    try:
        done = subprocess.run(
            [sys.executable, "-c", code],
            cwd=cwd,
            env=env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
        )
    except subprocess.TimeoutExpired:
        pytest.fail(f"{where} ran longer than {TIMEOUT} s")
    assert done.returncode == 0, f"{where} failed:\n{done.stderr}"
    default = home / ".local" / "share" / "ccgdialog"  # grammars.default_workspace() in this environment
    assert not default.exists(), f"{where} wrote to the default workspace {default}"
    expected = expected_output(code)
    if expected:
        printed = [line.rstrip() for line in done.stdout.splitlines()]
        assert len(printed) == len(expected) and all(map(_matches, printed, expected)), (
            f"{where} printed other values than its comments say:\n" + "\n".join(printed)
        )
