"""Commands that start fast and say what they do: --version, help texts, the one workspace rule,
imports kept out of start-up, and the compiled-lexicon cache that makes ``ccgparse TEXT`` quick."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

import pytest

from dialog.cli.app import build_parser as ccgdialog_parser
from dialog.cli.app import main as ccgdialog
from grammars import WORKSPACE_ENV, resolve_workspace
from lexicon.cli import build_parser as ccgparse_parser
from lexicon.cli import main as ccgparse

ROOT = Path(__file__).resolve().parent.parent
SUBCOMMANDS = ("chat", "kb", "lexicon", "pomdp", "simulate", "experiment", "serve", "study", "transcribe")


def _run(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, *args], cwd=ROOT, env={**os.environ, **(env or {})}, capture_output=True, text=True, timeout=120
    )


# --------------------------------------------------------------------------- --version


@pytest.mark.parametrize(("module", "prog"), [("dialog.cli", "ccgdialog"), ("lexicon.cli", "ccgparse")])
def test_version_is_the_distribution_version(module: str, prog: str) -> None:
    result = _run("-m", module, "--version")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == f"{prog} {version('ccgdialog')}"


def test_version_in_process(capsys: pytest.CaptureFixture[str]) -> None:
    assert ccgdialog(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"ccgdialog {version('ccgdialog')}"
    with pytest.raises(SystemExit) as exit_:
        ccgparse(["--version"])
    assert exit_.value.code == 0
    assert capsys.readouterr().out.strip() == f"ccgparse {version('ccgdialog')}"


# --------------------------------------------------------------------------- help texts


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _walk(parser: argparse.ArgumentParser, path: tuple[str, ...]) -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    found = [(path, parser)]
    for name, sub in _subparsers(parser).items():
        found.extend(_walk(sub, (*path, name)))
    return found


def _every_parser() -> list[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    return _walk(ccgdialog_parser(), ("ccgdialog",)) + _walk(ccgparse_parser(), ("ccgparse",))


def test_ccgdialog_help_lists_every_subcommand_with_a_description(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        ccgdialog(["--help"])
    text = capsys.readouterr().out
    subparsers = next(a for a in ccgdialog_parser()._actions if isinstance(a, argparse._SubParsersAction))
    described = {a.dest: a.help for a in subparsers._choices_actions}
    assert set(SUBCOMMANDS) <= set(described)
    for name in described:
        assert described[name], f"ccgdialog {name} has no one-line description"
        assert f"    {name} " in text, f"ccgdialog --help does not list {name}"
        assert " ".join(str(described[name]).split()[:3]) in " ".join(text.split())


def test_the_tree_is_complete() -> None:
    """The walk below sees every (sub)command the issue names, so the markup check covers them."""
    paths = {" ".join(path) for path, _ in _every_parser()}
    for expected in (
        "ccgdialog chat",
        "ccgdialog kb add",
        "ccgdialog kb check",
        "ccgdialog lexicon add",
        "ccgdialog lexicon learn",
        "ccgdialog pomdp solve",
        "ccgdialog simulate",
        "ccgdialog experiment learning",
        "ccgparse",
    ):
        assert expected in paths


#: What is meant for developers, not for someone reading --help.
DEVELOPER_MARKS = ("``", ":func:", ":mod:", ":class:", ":meth:", ":data:", "`", "_COMMANDS", "role_words", "register(", "grammars.")


@pytest.mark.parametrize("path", [" ".join(p) for p, _ in _every_parser()])
def test_help_has_no_markup_or_developer_notes(path: str) -> None:
    parser = dict((" ".join(p), q) for p, q in _every_parser())[path]
    text = parser.format_help()
    for mark in DEVELOPER_MARKS:
        assert mark not in text, f"{path} --help shows {mark!r}"


@pytest.mark.parametrize("path", [" ".join(p) for p, _ in _every_parser()])
def test_every_subcommand_has_a_description(path: str) -> None:
    parser = dict((" ".join(p), q) for p, q in _every_parser())[path]
    for name, sub in _subparsers(parser).items():
        helps = {a.dest: a.help for a in next(x for x in parser._actions if isinstance(x, argparse._SubParsersAction))._choices_actions}
        assert helps.get(name), f"{path} {name} has no help line"
        assert sub.format_help()


# --------------------------------------------------------------------------- the workspace rule


def test_option_beats_environment_beats_default(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(WORKSPACE_ENV, str(tmp_path / "env"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    assert resolve_workspace(tmp_path / "opt") == (tmp_path / "opt", "--workspace")
    assert resolve_workspace() == (tmp_path / "env", WORKSPACE_ENV)
    monkeypatch.delenv(WORKSPACE_ENV)
    assert resolve_workspace() == (tmp_path / "data" / "ccgdialog", "default")
    assert resolve_workspace().describe() == f"workspace: {tmp_path / 'data' / 'ccgdialog'} (from default)"
    with pytest.raises(FileNotFoundError):
        resolve_workspace("")


def _parse_json(capsys: pytest.CaptureFixture[str], *args: str) -> dict[str, object]:
    capsys.readouterr()
    ccgparse([*args, "--json"])
    data = json.loads(capsys.readouterr().out)
    assert isinstance(data, dict)
    return data


def test_ccgparse_follows_the_rule_and_says_so(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv(WORKSPACE_ENV, str(tmp_path / "env"))
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))
    data = _parse_json(capsys, "bring coffee to alice", "--workspace", str(tmp_path / "opt"))
    assert (data["workspace"], data["workspace_from"]) == (str(tmp_path / "opt"), "--workspace")
    data = _parse_json(capsys, "bring coffee to alice")
    assert (data["workspace"], data["workspace_from"]) == (str(tmp_path / "env"), WORKSPACE_ENV)
    monkeypatch.delenv(WORKSPACE_ENV)
    data = _parse_json(capsys, "bring coffee to alice")
    assert (data["workspace"], data["workspace_from"]) == (str(tmp_path / "data" / "ccgdialog"), "default")
    # parsing made no workspace: the shipped lexicon stands for a workspace that has none yet
    assert not (tmp_path / "opt").exists() and not (tmp_path / "env").exists() and not (tmp_path / "data").exists()
    data = _parse_json(capsys, "bring coffee to alice", "--shipped")
    assert data["workspace"] is None and data["lexicon"] == "<shipped>"
    capsys.readouterr()
    ccgparse(["-v", "bring coffee to alice", "--workspace", str(tmp_path / "opt")])
    assert f"workspace: {tmp_path / 'opt'} (from --workspace)" in capsys.readouterr().err


def test_a_word_lexicon_add_wrote_is_known_to_ccgparse(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv(WORKSPACE_ENV, str(tmp_path / "robot"))
    before = _parse_json(capsys, "bring coffee to zorblax")
    assert "zorblax" in before["unknown_words"]
    # a new word for a person the KB has (a word for one it lacks is refused: test_names_drift)
    assert ccgdialog(["lexicon", "add", "zorblax", "alice", "pe"]) == 0
    after = _parse_json(capsys, "bring coffee to zorblax")
    assert after["unknown_words"] == []
    assert "alice:pe" in after["readings"][0]["semantics"]  # type: ignore[index]


def test_a_word_lexicon_add_wrote_is_known_to_ccgparse_across_processes(tmp_path: Path) -> None:
    env = {WORKSPACE_ENV: str(tmp_path / "robot")}
    added = _run("-m", "dialog.cli", "lexicon", "add", "quuxby", "bob", "pe", env=env)
    assert added.returncode == 0, added.stderr
    parsed = _run("-m", "lexicon.cli", "bring coffee to quuxby", "--json", env=env)
    assert parsed.returncode == 0, parsed.stderr
    data = json.loads(parsed.stdout)
    assert data["unknown_words"] == [] and data["workspace"] == str(tmp_path / "robot")


def test_ccgdialog_commands_say_their_workspace(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setenv(WORKSPACE_ENV, str(tmp_path / "env"))
    capsys.readouterr()
    assert ccgdialog(["-v", "lexicon", "check", "--json"]) == 0
    out, err = capsys.readouterr()
    assert json.loads(out)["workspace"] == str(tmp_path / "env")
    assert json.loads(out)["workspace_from"] == WORKSPACE_ENV
    assert f"workspace: {tmp_path / 'env'} (from {WORKSPACE_ENV})" in err
    assert ccgdialog(["kb", "add", "recipient", "Zoe", "--json", "--workspace", str(tmp_path / "opt")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["workspace"], data["workspace_from"]) == (str(tmp_path / "opt"), "--workspace")
    # the word kb add wrote is the parser's too, for the same workspace
    parsed = _parse_json(capsys, "bring coffee to zoe", "--workspace", str(tmp_path / "opt"))
    assert parsed["unknown_words"] == []


# --------------------------------------------------------------------------- what start-up imports

_HEAVY = ("clingo", "scipy", "numpy", "matplotlib", "dialog.pomdp.solver", "lark", "fastapi", "starlette", "uvicorn", "pydantic")

_PROBE = """
import sys
{body}
heavy = {heavy!r}
print(sorted(m for m in sys.modules if any(m == h or m.startswith(h + ".") for h in heavy)))
"""


def _imported(body: str) -> list[str]:
    result = _run("-c", _PROBE.format(body=body, heavy=_HEAVY))
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1].replace("'", '"'))  # type: ignore[no-any-return]


def test_help_imports_nothing_heavy() -> None:
    body = """
import contextlib, io
from dialog.cli.app import build_parser, main
build_parser().format_help()
for argv in (["--help"], *([c, "--help"] for c in {commands!r}), ["kb", "add", "--help"], ["experiment", "learning", "--help"]):
    with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):
        main(argv)
""".format(commands=SUBCOMMANDS)
    assert _imported(body) == []


def test_error_classes_import_nothing_heavy() -> None:
    assert _imported("import kb.errors, dialog.errors, dialog.pomdp.errors, lexicon.errors, kb.cli") == []


def test_a_parse_with_a_warm_cache_imports_nothing_heavy(tmp_path: Path) -> None:
    warm = _run("-m", "lexicon.cli", "--shipped", "bring coffee to alice")
    assert warm.returncode == 0, warm.stderr
    body = """
import contextlib, io
from lexicon.cli import main
with contextlib.redirect_stdout(io.StringIO()):
    assert main(["--shipped", "bring a coffee to alice"]) == 0
"""
    assert _imported(body) == []


def test_the_experiment_commands_default_is_the_runners() -> None:
    from dialog.cli.experiment import DEFAULT_SOLVE_ITERATIONS
    from dialog.experiments import runner

    assert DEFAULT_SOLVE_ITERATIONS == runner.DEFAULT_SOLVE_ITERATIONS


# --------------------------------------------------------------------------- the compiled-lexicon cache

_DUMP = """
import json, sys
import lexicon.grammar as g
grammar = g.load(sys.argv[1])
result = grammar.parse("bring coffee to alice and take bob to the lab", n=5)
from ccgparse.category import parse_category
from ccgparse.logic import parse_term
# a term or category read back from the cache hashes as one made in this process (string hashes
# differ between processes, so a hash stored with the object would not)
hash_ok = all(
    hash(parse_term(str(e.semantics))) == hash(e.semantics) and hash(parse_category(str(e.category))) == hash(e.category)
    for e in grammar.entries
)
print(json.dumps({"readings": [str(r.semantics) for r in result.readings], "scores": [r.score for r in result.readings],
                  "entries": len(grammar.entries), "hash_ok": hash_ok}))
"""


def _lexicon_copy(tmp_path: Path) -> Path:
    from lexicon.grammar import workspace_lexicon_dir

    return workspace_lexicon_dir(tmp_path / "ws")


def test_the_cache_gives_what_a_fresh_compile_gives_in_another_process(tmp_path: Path) -> None:
    directory = _lexicon_copy(tmp_path)
    cache = tmp_path / "cache"
    runs = []
    for seed, extra in (("1", {}), ("2", {}), ("3", {"CCGDIALOG_NO_CACHE": "1"})):
        result = _run("-c", _DUMP, str(directory), env={"XDG_CACHE_HOME": str(cache), "PYTHONHASHSEED": seed, **extra})
        assert result.returncode == 0, result.stderr
        runs.append(json.loads(result.stdout))
    assert list((cache / "ccgdialog" / "lexicon").glob("*.pickle")), "the first run stored nothing"
    assert runs[0] == runs[1] == runs[2]
    assert runs[0]["hash_ok"] and runs[0]["readings"]


def test_a_changed_lexicon_is_never_read_from_a_stale_cache(tmp_path: Path) -> None:
    directory = _lexicon_copy(tmp_path)
    env = {"XDG_CACHE_HOME": str(tmp_path / "cache")}
    probe = "import sys, lexicon.grammar as g; print(sorted(g.load(sys.argv[1]).words() & {'blorptastic'}))"
    assert _run("-c", probe, str(directory), env=env).stdout.strip() == "[]"
    with open(directory / "zz_extra.ccg", "w", encoding="utf-8") as handle:
        handle.write("blorptastic :: coffee:it\n")
    assert _run("-c", probe, str(directory), env=env).stdout.strip() == "['blorptastic']"


def test_a_corrupt_cache_file_is_ignored_and_rebuilt(tmp_path: Path) -> None:
    directory = _lexicon_copy(tmp_path)
    env = {"XDG_CACHE_HOME": str(tmp_path / "cache")}
    first = _run("-c", _DUMP, str(directory), env=env)
    assert first.returncode == 0, first.stderr
    (stored,) = (tmp_path / "cache" / "ccgdialog" / "lexicon").glob("*.pickle")
    stored.write_bytes(stored.read_bytes()[:100])  # truncated
    second = _run("-c", _DUMP, str(directory), env=env)
    assert second.returncode == 0, second.stderr
    assert json.loads(second.stdout) == json.loads(first.stdout)
    assert len(stored.read_bytes()) > 100  # written anew
    stored.write_bytes(b"not a pickle at all")
    third = _run("-c", _DUMP, str(directory), env=env)
    assert third.returncode == 0 and json.loads(third.stdout) == json.loads(first.stdout)


def test_two_workspaces_with_the_same_lexicon_share_one_compile(tmp_path: Path) -> None:
    """A fresh workspace's lexicon is a copy of the shipped files: its compile is found in the cache
    under the files' names and contents, whatever directory holds them, and its files carry their own
    paths (for positioned errors); a word added in one workspace stays out of the other."""
    env = {"XDG_CACHE_HOME": str(tmp_path / "cache")}
    probe = (
        "import sys, lexicon.grammar as g; gr = g.load(sys.argv[1]); "
        "print(sorted({f.path for f in gr.files}), sorted(gr.words() & {'blorptastic'}))"
    )
    one, two = _lexicon_copy(tmp_path / "one"), _lexicon_copy(tmp_path / "two")
    first = _run("-c", probe, str(one), env=env)
    assert first.returncode == 0, first.stderr
    (stored,) = (tmp_path / "cache" / "ccgdialog" / "lexicon").glob("*.pickle")
    second = _run("-c", probe, str(two), env=env)
    assert second.returncode == 0, second.stderr
    assert list((tmp_path / "cache" / "ccgdialog" / "lexicon").glob("*.pickle")) == [stored]  # no second compile
    assert str(two) in second.stdout and str(one) not in second.stdout
    with open(one / "zz_extra.ccg", "w", encoding="utf-8") as handle:
        handle.write("blorptastic :: coffee:it\n")
    assert _run("-c", probe, str(one), env=env).stdout.strip().endswith("['blorptastic']")
    assert _run("-c", probe, str(two), env=env).stdout.strip().endswith("[]")
