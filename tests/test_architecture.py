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


def _imported_modules(path: Path) -> set[str]:
    """The full dotted names of every module ``path`` imports, at the top or inside a function, by
    ``import``, ``from ... import`` (a name imported from a package counts as its submodule too, so
    ``from dialog import growth`` is ``dialog.growth``) or ``importlib.import_module("...")``, and
    the modules a lazy package face names in its ``_EXPORTS`` table."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module":
            if node.args and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str):
                found.add(node.args[0].value)
        elif isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "_EXPORTS" for t in node.targets):
            if isinstance(node.value, ast.Dict):
                found.update(v.value for v in node.value.values if isinstance(v, ast.Constant) and isinstance(v.value, str))
    return found


def _imports(path: Path) -> set[str]:
    return {name.split(".")[0] for name in _imported_modules(path)}


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_imports_run_one_way(package: str) -> None:
    """A package imports only the packages of ours below it (no cycles between layers)."""
    bad = []
    for module in _modules(package):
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


WEB_STACK = {"fastapi", "starlette", "uvicorn", "pydantic"}


def test_only_the_web_service_imports_the_web_stack() -> None:
    """FastAPI, Starlette, uvicorn and pydantic are imported by dialog.web and the serve command only,
    so the parser, the KB, the agent and the other commands work (and start) without them."""
    offenders = [
        str(module.relative_to(ROOT))
        for package in sorted(OURS)
        for module in _modules(package)
        if _imports(module) & WEB_STACK
        and not _dotted(module).startswith("dialog.web")
        and _dotted(module) != "dialog.cli.serve"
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


# The floors inside dialog/, lowest first: each may import the ones below it, never one above.
DIALOG_FLOORS = ("dialog.pomdp", "dialog", "dialog.speech", "dialog.experiments", "dialog.web", "dialog.cli")


def _floor(module: str) -> int:
    """The floor of a dotted dialog module name (``dialog.pomdp.solver`` -> 0, ``dialog.agent`` -> 1)."""
    parts = module.split(".")
    if len(parts) >= 2 and f"dialog.{parts[1]}" in DIALOG_FLOORS:
        return DIALOG_FLOORS.index(f"dialog.{parts[1]}")
    return DIALOG_FLOORS.index("dialog")


def _dotted(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_dialog_floors_run_one_way() -> None:
    """Inside dialog/: the POMDP toolkit imports nothing of the agent, the agent nothing of the
    experiments, the web service or the commands, the experiments nothing of the web service or the
    commands, the web service (which may use the experiments' agent registry) nothing of the commands."""
    bad = []
    for path in _modules("dialog"):
        name = _dotted(path)
        own = _floor(name)
        for imported in sorted(_imported_modules(path)):
            if imported.split(".")[0] != "dialog" or imported == "dialog":
                continue
            if _floor(imported) > own:
                bad.append(f"{path.relative_to(ROOT)} ({DIALOG_FLOORS[own]}) imports {imported} ({DIALOG_FLOORS[_floor(imported)]})")
    assert not bad, "\n".join(bad)


def test_the_pomdp_toolkit_imports_nothing_of_ours() -> None:
    """dialog.pomdp knows nothing of dialogs, parsers or knowledge bases: only itself, the bottom
    layer's file helpers (grammars: atomic writes, the default workspace) and numpy, scipy."""
    bad = [
        f"{path.relative_to(ROOT)} imports {imported}"
        for path in _modules("dialog/pomdp")
        for imported in sorted(_imported_modules(path))
        if imported.split(".")[0] in OURS - {"grammars"} and not imported.startswith("dialog.pomdp")
    ]
    assert not bad, "\n".join(bad)


def test_dialog_keeps_few_modules_at_its_own_level() -> None:
    """The agent's own modules sit at dialog/'s level; the toolkit, experiments, web service and commands
    in sub-packages."""
    own = sorted(p.name for p in (ROOT / "dialog").glob("*.py"))
    assert len(own) <= 14, own
    assert {p.name for p in (ROOT / "dialog").iterdir() if (p / "__init__.py").exists()} == {"pomdp", "speech", "experiments", "web", "cli"}


def _literal_all(path: Path) -> list[str] | None:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "__all__" for t in node.targets):
            return list(ast.literal_eval(node.value))
    return None


@pytest.mark.parametrize("init", sorted(str(p.relative_to(ROOT)) for pkg in sorted(OURS) for p in (ROOT / pkg).rglob("__init__.py")))
def test_package_faces_have_a_sorted_all(init: str) -> None:
    """Each package's __init__ names its public API in a literal, sorted __all__, and every name resolves."""
    import importlib

    names = _literal_all(ROOT / init)
    assert names is not None, f"{init} has no literal __all__"
    assert names == sorted(names), f"{init}: __all__ is not sorted"
    assert len(set(names)) == len(names)
    module = importlib.import_module(_dotted(ROOT / init))
    missing = [n for n in names if not hasattr(module, n)]
    assert not missing, f"{init}: {missing} do not resolve"
