"""The layering of the packages: imports run one way, only ``kb`` talks to clingo."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
OURS = {"ccgparse", "lexicon", "kb", "dialog", "grammars"}

# package -> the packages of ours it may import (besides itself)
ALLOWED = {
    "grammars": set(),
    "ccgparse": set(),
    "kb": {"grammars"},
    "lexicon": {"ccgparse", "grammars"},
    "dialog": {"ccgparse", "lexicon", "kb", "grammars"},
}


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module.split(".")[0])
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module":
            if node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                found.add(node.args[0].value.split(".")[0])
    return found


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).glob("*.py"))


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_imports_run_one_way(package: str) -> None:
    """A package imports only the packages of ours below it (no cycles between layers)."""
    # The command-line entry points are the top floor and may wire any layer.
    entry_points = {"cli.py", "_cli_lexicon.py"} if package in {"lexicon", "kb"} else set()
    bad = []
    for module in _modules(package):
        if module.name in entry_points:
            continue
        for name in sorted(_imports(module) & OURS - {package} - ALLOWED[package]):
            bad.append(f"{module.relative_to(ROOT)} imports {name}")
    assert not bad, "\n".join(bad)


def test_only_kb_imports_clingo() -> None:
    """clingo is used by the kb package alone."""
    offenders = [
        str(module.relative_to(ROOT))
        for package in sorted(OURS - {"kb"})
        for module in _modules(package)
        if "clingo" in _imports(module)
    ]
    assert not offenders


def test_every_module_declares_all() -> None:
    """Every public module and package names its API with ``__all__``."""
    missing = []
    for package in sorted(OURS):
        for module in _modules(package):
            tree = ast.parse(module.read_text(encoding="utf-8"))
            names = {
                target.id
                for node in tree.body
                if isinstance(node, (ast.Assign, ast.AnnAssign))
                for target in (node.targets if isinstance(node, ast.Assign) else [node.target])
                if isinstance(target, ast.Name)
            }
            if "__all__" not in names and module.name != "__main__.py":
                missing.append(str(module.relative_to(ROOT)))
    assert not missing, "modules without __all__: " + ", ".join(missing)
