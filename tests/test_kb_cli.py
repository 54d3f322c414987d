"""The `ccgdialog kb` subcommands: list, add, remove, rename, requests, check; --workspace and --json."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest

from kb import cli


def run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="ccgdialog")
    cli.register(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def test_list_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`kb list item --json` prints the five default items as objects (none learned by a running dialog
    and unconfirmed: no journal in a fresh workspace)."""
    assert run(["kb", "list", "item", "--workspace", str(tmp_path), "--json"]) == 0
    items = json.loads(capsys.readouterr().out)
    assert [i["identifier"] for i in items] == ["apple", "coffee", "coke", "hamburger", "sandwich"]
    assert items[0] == {"kind": "item", "identifier": "apple", "surface": "apple", "unconfirmed": False}


def test_add_remove_rename_roundtrip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """add, rename and remove change the workspace; the options work before or after the subcommand."""
    ws = str(tmp_path)
    assert run(["kb", "--workspace", ws, "add", "recipient", "Nate O'Neil", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["identifier"] == "nate_o_neil"
    assert run(["kb", "rename", "nate_o_neil", "Nate", "--identifier", "nate", "--workspace", ws]) == 0
    assert "renamed nate_o_neil to nate" in capsys.readouterr().out
    assert run(["kb", "requests", "--workspace", ws]) == 0
    lines = capsys.readouterr().out.splitlines()
    # the shipped 63 (5 items x 9 destinations + 9 guidance + 9 navigation), and nate's 5 + 1 + 1
    assert len(lines) == 63 + 7 and "<guidance, -, nate>" in lines and "<navigation, -, nate>" in lines
    assert run(["kb", "remove", "nate", "--workspace", ws]) == 0
    capsys.readouterr()
    assert run(["kb", "requests", "--workspace", ws, "--json"]) == 0
    assert len(json.loads(capsys.readouterr().out)) == 63


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["remove", "nobody"], "no entity `nobody`"),
        (["add", "item", "!!!"], "no letter or digit"),
        (["rename", "bob", "--identifier", "Bad Id"], "not an identifier"),
        (["rename", "bob"], "needs a new surface form"),
        (["add", "vehicle", "car"], None),
    ],
)
def test_errors_one_line_exit_1(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], fragment: str | None) -> None:
    """A refused command prints one error line on stderr and exits 1."""
    if fragment is None:  # argparse refuses it: usage and exit status 2
        with pytest.raises(SystemExit) as caught:
            run(["kb", *argv, "--workspace", str(tmp_path)])
        assert caught.value.code == 2 and "invalid choice: 'vehicle'" in capsys.readouterr().err
        return
    assert run(["kb", *argv, "--workspace", str(tmp_path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ccgdialog kb: error: ") and fragment in err[0]


def test_check_reports_file_line_col(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`kb check` is fine on a fresh workspace and reports a broken file as path:line:col, exit 1."""
    assert run(["kb", "check", "--workspace", str(tmp_path)]) == 0
    assert capsys.readouterr().out.startswith("ok: 2 files")
    (tmp_path / "kb" / "mine.lp").write_text("ok.\nbroken(:- x.\n", encoding="utf-8")
    assert run(["kb", "check", "--workspace", str(tmp_path), "--json"]) == 1
    captured = capsys.readouterr()
    assert json.loads(captured.out)["ok"] is False
    assert f"{tmp_path / 'kb' / 'mine.lp'}:2:8: syntax error" in captured.err


def test_installed_command_never_shows_a_traceback(tmp_path: Path) -> None:
    """The real `ccgdialog kb` entry point exits 1 with a clear message on a broken workspace."""
    (tmp_path / "kb").mkdir()
    (tmp_path / "kb" / "domain.lp").write_text("item(x) :- y.\n", encoding="utf-8")
    done = subprocess.run(
        [sys.executable, "-m", "dialog.cli", "kb", "list", "--workspace", str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 1
    assert "Traceback" not in done.stderr
    assert "domain.lp:1:1: expected one entity per line" in done.stderr


def test_check_lists_warnings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`kb check` passes on a misspelt predicate but points at it: path:line:col and clingo's warning."""
    assert run(["kb", "check", "--workspace", str(tmp_path)]) == 0
    capsys.readouterr()
    (tmp_path / "kb" / "mine.lp").write_text("has_office(R) :- ofice(R, _).\n", encoding="utf-8")
    assert run(["kb", "check", "--workspace", str(tmp_path), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["ok"] is True
    (warning,) = report["warnings"]
    assert warning.startswith(f"{tmp_path / 'kb' / 'mine.lp'}:1:18: warning: atom does not occur in any rule head")
