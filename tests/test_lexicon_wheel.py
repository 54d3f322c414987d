"""The built wheel carries the grammar files: install it in a fresh venv and run ccgparse elsewhere.

Builds from a copy of the source tree (so the work tree gets no build/ directory), without
build isolation when setuptools and wheel are at hand (offline, fast), else with pip's
isolated build (fetching setuptools and wheel from the package index). The venv sees the
system site-packages (and, when the tests run in a venv, that venv's packages) for the
dependencies, and the wheel is installed with --no-deps.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import site
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_IGNORE = shutil.ignore_patterns(
    ".git", "build", "dist", "*.egg-info", "__pycache__", ".hypothesis", ".pytest_cache", ".mypy_cache", ".venv*", "out"
)


def _can_build_offline() -> bool:
    if importlib.util.find_spec("wheel") is None:
        return False
    import setuptools

    return int(setuptools.__version__.split(".")[0]) >= 68


def _run(cmd: list[str], cwd: Path, timeout: float = 180) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def test_wheel_installs_and_ccgparse_runs_from_elsewhere(tmp_path: Path) -> None:
    """pip wheel + fresh venv + ccgparse --derivation from another directory names the right meaning."""
    if not (ROOT / "pyproject.toml").is_file():
        pytest.skip("not run from a source tree")
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=_IGNORE)
    wheels = tmp_path / "wheels"
    build = [sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-w", str(wheels), "-q"]
    if _can_build_offline():
        build.append("--no-build-isolation")
    done = _run(build, tmp_path)
    assert done.returncode == 0, done.stdout + done.stderr
    (wheel,) = wheels.glob("ccgdialog-*.whl")

    venv = tmp_path / "venv"
    done = _run([sys.executable, "-m", "venv", "--without-pip", "--system-site-packages", str(venv)], tmp_path)
    assert done.returncode == 0, done.stderr
    python = venv / "bin" / "python"
    if sys.prefix != sys.base_prefix:
        # We run inside a virtual environment (as .ci/run does), whose packages
        # --system-site-packages does not show: point the new venv at them, after its own.
        purelib = _run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], tmp_path)
        parent = [p for p in site.getsitepackages() if Path(p).is_dir()]
        (Path(purelib.stdout.strip()) / "_parent_env.pth").write_text("".join(f"{p}\n" for p in parent))
    done = _run(
        [sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index", "--force-reinstall", "-q", str(wheel)],
        tmp_path,
    )
    assert done.returncode == 0, done.stdout + done.stderr

    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = _run([str(python), "-c", "import lexicon, grammars; print(lexicon.__file__); print(grammars.__file__)"], elsewhere)
    assert all(str(venv) in line for line in where.stdout.split()), where.stdout + where.stderr

    done = _run([str(venv / "bin" / "ccgparse"), "please bring a coffee to alice", "--derivation"], elsewhere)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "1.    0.20  (delivery:<it,<de,ta>> coffee:it alice:pe)" in out
    assert "<delivery, coffee, alice>" in out
    assert "(S/PP)/NP" in out  # the derivation's category row
