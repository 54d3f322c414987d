"""Audit regressions for the knowledge base: bad workspaces, binary .lp files, wrong argument types."""

from __future__ import annotations

import os

import pytest

from kb import KBError, KBSyntaxError, KnowledgeBase, Request, UnsafeNameError


def test_binary_user_file_reports_line_and_column(tmp_path):
    """A user .lp file with a non-UTF-8 byte on line 2, column 6 raises KBSyntaxError there."""
    KnowledgeBase(tmp_path)
    (tmp_path / "kb" / "mine.lp").write_bytes(b"ok(1).\nok(2)\xff.\n")
    with pytest.raises(KBSyntaxError) as info:
        KnowledgeBase(tmp_path)
    err = info.value
    assert (err.path, err.line, err.column) == (str(tmp_path / "kb" / "mine.lp"), 2, 6)
    assert "UTF-8" in err.message


def test_empty_workspace_path_is_refused(tmp_path, monkeypatch):
    """KnowledgeBase("") is refused instead of writing kb/ into the current directory."""
    monkeypatch.chdir(tmp_path)
    with pytest.raises(KBError, match="empty path"):
        KnowledgeBase("")
    assert not (tmp_path / "kb").exists()


@pytest.mark.parametrize("which", ["workspace", "kb"])
def test_a_file_where_the_workspace_should_be(tmp_path, which):
    """A workspace (or its kb/) that is a regular file gets a KBError naming it."""
    place = tmp_path / "w" if which == "workspace" else tmp_path / "kb"
    place.write_text("not a directory\n")
    with pytest.raises(KBError, match="expected a directory") as info:
        KnowledgeBase(tmp_path / "w" if which == "workspace" else tmp_path)
    assert str(place) in str(info.value)


def test_cli_empty_workspace_exits_1(tmp_path, monkeypatch, capsys):
    """`ccgdialog kb --workspace '' list` exits 1 with a message and creates nothing."""
    import argparse

    from kb.cli import register

    parser = argparse.ArgumentParser(prog="ccgdialog")
    register(parser.add_subparsers())
    monkeypatch.chdir(tmp_path)
    args = parser.parse_args(["kb", "--workspace", "", "list"])
    assert args.func(args) == 1
    assert "empty path" in capsys.readouterr().err
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("bad", [None, ("delivery", "coffee", "alice")])
def test_validate_needs_a_request(bad):
    """validate() with something that is not a Request raises TypeError, not AttributeError."""
    with pytest.raises(TypeError, match="Request"):
        KnowledgeBase.in_memory().validate(bad)


def test_validate_still_accepts_a_request():
    """A known request is valid (the type check lets real requests through)."""
    assert KnowledgeBase.in_memory().validate(Request("delivery", "coffee", "alice")).valid


def test_rename_to_a_non_text_identifier():
    """rename_entity(new_identifier=5) is an UnsafeNameError, not a TypeError from a regex."""
    with pytest.raises(UnsafeNameError):
        KnowledgeBase.in_memory().rename_entity("alice", new_identifier=5)


@pytest.mark.parametrize("counts", [("3", 2), (2.5, 2), (True, 2)])
def test_synthetic_needs_whole_numbers(counts):
    """synthetic() with counts that are not integers says so."""
    with pytest.raises(TypeError, match="whole numbers"):
        KnowledgeBase.synthetic(*counts)


def test_in_memory_needs_program_text():
    """in_memory() with a non-string program raises TypeError naming the file."""
    with pytest.raises(TypeError, match="x.lp"):
        KnowledgeBase.in_memory({"x.lp": None})


def test_closed_pipe_ends_quietly(tmp_path):
    """`ccgdialog kb --json requests | head -c 10`: the reader going away ends the command with
    status 1 and no traceback (it used to print a BrokenPipeError traceback twice)."""
    import subprocess
    import sys

    KnowledgeBase.synthetic(40, 40, workspace=tmp_path)  # 1,600 requests: far more than a pipe buffer
    driver = (
        "import argparse, sys\n"
        "from kb.cli import register\n"
        "p = argparse.ArgumentParser(prog='ccgdialog')\n"
        "register(p.add_subparsers())\n"
        "a = p.parse_args(['kb', '--workspace', sys.argv[1], '--json', 'requests'])\n"
        "sys.exit(a.func(a))\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", driver, str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.read(10)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 1
    assert "Traceback" not in err and "BrokenPipe" not in err


def _kb_cli(argv: list[str]) -> int:
    import argparse

    from kb.cli import register

    parser = argparse.ArgumentParser(prog="ccgdialog")
    register(parser.add_subparsers())
    args = parser.parse_args(argv)
    return int(args.func(args))


def test_no_requests_is_said_not_silent(tmp_path, capsys):
    """With the request rules deleted, `kb requests` says on stderr that no request is derived and
    `kb check` says it as an error with the reason, exit 1 (both printed nothing / only '0 requests'
    before)."""
    KnowledgeBase(tmp_path)
    (tmp_path / "kb" / "requests.lp").unlink()
    assert _kb_cli(["kb", "--workspace", str(tmp_path), "requests"]) == 0
    captured = capsys.readouterr()
    assert captured.out.strip() == "" and "no valid requests" in captured.err
    assert _kb_cli(["kb", "--workspace", str(tmp_path), "check"]) == 1
    assert "error: the knowledge base allows no request, so the robot cannot run: no task has a destination_kind/2" in capsys.readouterr().out


def test_requests_of_the_default_domain_print_no_warning(tmp_path, capsys):
    """The shipped domain's 63 requests (5 items x (5 people + 4 rooms) deliveries, 9 guidance, 9 navigation)
    come without the warning."""
    assert _kb_cli(["kb", "--workspace", str(tmp_path), "requests"]) == 0
    captured = capsys.readouterr()
    assert len(captured.out.splitlines()) == 5 * 9 + 9 + 9 and captured.err == ""
