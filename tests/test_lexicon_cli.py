"""The ccgparse command and the ccgdialog lexicon subcommand."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lexicon.cli import build_parser, main


def test_default_output_lists_meanings_with_scores(capsys: pytest.CaptureFixture[str]) -> None:
    """ccgparse TEXT prints numbered meanings with scores and the request each reads as."""
    assert main(["please bring a coffee to alice"]) == 0
    out = capsys.readouterr().out
    first = [line for line in out.splitlines() if line.strip().startswith("1.")][0]
    assert "(delivery:<it,<de,ta>> coffee:it alice:pe)" in first
    assert "<delivery, coffee, alice>" in first


def test_derivation_shows_ccg_layout(capsys: pytest.CaptureFixture[str]) -> None:
    """--derivation prints words, categories and combinator marks under lines."""
    assert main(["bring", "alice", "a", "coffee", "--derivation"]) == 0
    out = capsys.readouterr().out
    assert "(S/NP)/NP" in out and "NP/N" in out
    assert any(line.rstrip().endswith(">") and set(line.strip()) <= {"-", ">"} for line in out.splitlines())


def test_unknown_words_are_reported(capsys: pytest.CaptureFixture[str]) -> None:
    """Unknown words are listed, and the best reading's skipped words too."""
    assert main(["bring coffee to alice pronto"]) == 0
    out = capsys.readouterr().out
    assert "unknown words: pronto" in out
    assert "<delivery, coffee, alice>" in out


def test_json_has_readings_meanings_and_unknown_words(capsys: pytest.CaptureFixture[str]) -> None:
    """--json prints one JSON object with readings (each with its read meaning) and unknown words."""
    assert main(["bring pop to nate", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["unknown_words"] == ["pop", "nate"]
    assert data["readings"][0]["meaning"]["task"] == "delivery"
    assert data["readings"][0]["meaning"]["item"] is None


def test_dot_is_a_digraph(capsys: pytest.CaptureFixture[str]) -> None:
    """--dot prints a Graphviz digraph of the best derivation."""
    assert main(["take me to bob", "--dot"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("digraph") and "->" in out and out.rstrip().endswith("}")


def test_chart_lists_cells(capsys: pytest.CaptureFixture[str]) -> None:
    """--chart prints the chart after the readings."""
    assert main(["bring coffee to alice", "--chart"]) == 0
    out = capsys.readouterr().out
    assert "coffee" in out and "(S/PP)/NP" in out


def test_n_limits_readings(capsys: pytest.CaptureFixture[str]) -> None:
    """--n 1 prints exactly one reading."""
    assert main(["bring coffee to alice", "--n", "1"]) == 0
    out = capsys.readouterr().out
    assert sum(1 for line in out.splitlines() if line.strip()[:2] in ("1.", "2.")) == 1


BAD_INPUT = [
    ("", "empty input"),
    ("   ", "empty input"),
    ("?!... ,,", "only punctuation"),
    ("bring\x07 coffee", "control character (U+0007"),
    ("bring \x1b[31mcoffee", "control character (U+001B"),
    (" ".join(["coffee"] * 10_000), "input too long"),
    (" ".join(["a"] * 5_000), "input too long: 5000 words"),
]


@pytest.mark.parametrize("text, fragment", BAD_INPUT, ids=[f[1] for f in BAD_INPUT])
def test_bad_input_exits_1_with_one_line_reason(text: str, fragment: str, capsys: pytest.CaptureFixture[str]) -> None:
    """Refused input: exit status 1, one line on stderr naming the reason, nothing on stdout."""
    assert main([text]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and fragment in captured.err


@pytest.mark.parametrize("text", ["x" * 5000, "zzz qqq", "日本語のテキスト"])
def test_input_without_reading_says_no_parse(text: str, capsys: pytest.CaptureFixture[str]) -> None:
    """Words no entry covers (a 5,000-character token, non-ASCII text): exit 1 and 'no parse: ...'."""
    assert main([text]) == 1
    captured = capsys.readouterr()
    assert captured.err.startswith("ccgparse: no parse: ")
    assert "Traceback" not in captured.err
    assert all(len(line) < 400 for line in captured.out.splitlines())


def test_non_ascii_input_still_parses_known_words(capsys: pytest.CaptureFixture[str]) -> None:
    """'Bring coffee to Alice ☕ – naïveté' parses the known words and lists the unknown one."""
    assert main(["Bring coffee to Alice ☕ – naïveté"]) == 0
    out = capsys.readouterr().out
    assert "<delivery, coffee, alice>" in out and "unknown words: naïveté" in out


def test_application_only_still_parses_devset_sentence(capsys: pytest.CaptureFixture[str]) -> None:
    """--application-only parses a sentence that needs no composition."""
    assert main(["can you bring the sandwich to bob", "--application-only"]) == 0
    assert "<delivery, sandwich, bob>" in capsys.readouterr().out


def test_bad_lexicon_file_is_a_one_error_message(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--lexicon with a broken file: exit 1, the error with path:line:col on stderr."""
    (tmp_path / "types.txt").write_text("pe < e\n")
    (tmp_path / "l.ccg").write_text("alice :- NP : alice:pe\nbob :- NP bob:pe\n")
    assert main(["alice", "--lexicon", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert f"{tmp_path / 'l.ccg'}:2:" in err and "Traceback" not in err


def test_missing_lexicon_path_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--lexicon pointing nowhere: exit 1 with a one-line message."""
    assert main(["alice", "--lexicon", str(tmp_path / "nope")]) == 1
    assert "no such lexicon" in capsys.readouterr().err


def test_bad_options_exit_2() -> None:
    """--n 0 is a usage error (status 2)."""
    with pytest.raises(SystemExit) as info:
        build_parser().parse_args(["x", "--n", "0"])
    assert info.value.code == 2


def test_workspace_lexicon_is_used_and_grows(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """ccgdialog lexicon add puts nate into the workspace; ccgparse --workspace then knows him."""
    from dialog.cli import main as ccgdialog

    ws = tmp_path / "ws"
    assert main(["bring nate a coffee", "--workspace", str(ws)]) == 0
    assert "unknown words: nate" in capsys.readouterr().out
    from kb import KnowledgeBase

    KnowledgeBase(ws).add_entity("recipient", "Nate")  # the KB alone: a word is for a person it has
    assert ccgdialog(["lexicon", "--workspace", str(ws), "add", "Nate", "nate", "pe"]) == 0
    assert capsys.readouterr().out.strip() == "added"
    assert main(["bring nate a coffee", "--workspace", str(ws)]) == 0
    assert "<delivery, coffee, nate>" in capsys.readouterr().out
    assert ccgdialog(["lexicon", "--workspace", str(ws), "list", "--type", "pe"]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == "nate :: nate:pe"


def test_lexicon_add_refuses_bad_name_with_status_1(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """An unsafe constant name is refused: exit 1 and a one-line error."""
    from dialog.cli import main as ccgdialog

    assert ccgdialog(["lexicon", "--workspace", str(tmp_path), "add", "x", "x).\nevil", "pe"]) == 1
    err = capsys.readouterr().err
    assert "ASP identifier" in err and "Traceback" not in err


def test_lexicon_check_reports_ok(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """ccgdialog lexicon check loads the (copied) workspace lexicon."""
    from dialog.cli import main as ccgdialog

    assert ccgdialog(["lexicon", "--workspace", str(tmp_path), "--json", "check"]) == 0
    data = json.loads(capsys.readouterr().out)
    # 5 items and 10 other words for them, 5 people and 2 roles, 4 rooms and "laboratory", and 8
    # clipped or other room names ("conference", "conf room", "meeting room", "conference hall",
    # "boardroom", "kitchenette", "labs", "laboratories"), then 18 words of other languages for the items
    # ("café", "manzana", ...) and 10 for the rooms ("cocina", "büro", ...)
    assert data["ok"] is True and data["lexemes"] == 15 + 7 + 5 + 8 + 18 + 10
