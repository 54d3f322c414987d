"""Audit regressions for lexicon files: bytes that are not UTF-8 get path:line:col, not a bare codec error."""

from __future__ import annotations

import pytest

from lexicon import read_lexicon, read_types
from lexicon.errors import LexiconSyntaxError


def test_non_utf8_byte_in_lexicon_reports_line_and_column(tmp_path):
    """A 0xff byte on line 2 after 'béb :- NP : b' is reported at 2:14 (columns count characters)."""
    path = tmp_path / "x.ccg"
    path.write_bytes("alice :- NP : alice:pe\nbéb :- NP : b".encode() + b"\xffob:pe\n")
    with pytest.raises(LexiconSyntaxError) as info:
        read_lexicon(path)
    err = info.value
    assert (err.path, err.line, err.column) == (str(path), 2, 14)
    assert "UTF-8" in err.message and "0xff" in err.message
    assert str(err).startswith(f"{path}:2:14: ")


def test_binary_types_file_is_a_lexicon_error(tmp_path):
    """A binary types file raises LexiconSyntaxError at 1:1 and echoes no control bytes."""
    path = tmp_path / "types.txt"
    path.write_bytes(b"\xff\x00\x1b[31m\n")
    with pytest.raises(LexiconSyntaxError) as info:
        read_types(path)
    assert (info.value.line, info.value.column) == (1, 1)
    assert "\x1b" not in str(info.value) and "\x00" not in str(info.value)


def test_ccgparse_with_a_binary_lexicon_exits_1_with_the_position(tmp_path, capsys):
    """`ccgparse --lexicon DIR` whose .ccg file is binary exits 1 naming file:line:col."""
    from lexicon.cli import main

    (tmp_path / "types.txt").write_text("pe < e\n")
    (tmp_path / "lexicon.ccg").write_bytes(b"\x7fELF\x02\x01\x01\x00\xd0\xff")
    assert main(["alice", "--lexicon", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert f"{tmp_path / 'lexicon.ccg'}:1:9: expected UTF-8 text" in err


def test_deeply_nested_meaning_in_a_lexicon_file(tmp_path, capsys):
    """A meaning nested 3,000 deep in a lexicon file gives file:line:col and exit 1, not a traceback."""
    from lexicon.cli import main

    (tmp_path / "types.txt").write_text("pe < e\n")
    (tmp_path / "lexicon.ccg").write_text("alice :- NP : " + "(" * 3000 + "alice:pe" + ")" * 3000 + "\n")
    assert main(["alice", "--lexicon", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert f"{tmp_path / 'lexicon.ccg'}:1:115: " in err and "Traceback" not in err


@pytest.mark.parametrize("words", [None, 5, ["ok", None], b"zed"])
def test_writer_refuses_words_that_are_not_text(tmp_path, words):
    """add_lexeme with words that are neither text nor a list of texts is a LexiconWriteError, not a TypeError."""
    from lexicon import add_lexeme, workspace_lexicon_dir
    from lexicon.errors import LexiconWriteError

    d = workspace_lexicon_dir(tmp_path)
    before = (d / "lexicon.ccg").read_text()
    with pytest.raises(LexiconWriteError, match="expected words"):
        add_lexeme(d, words, "zed", "pe")
    assert (d / "lexicon.ccg").read_text() == before


@pytest.mark.parametrize(
    ("text", "column", "fragment"),
    [
        ("alice :- S/NP : alice:pe\n", 10, "category S/NP takes 1 argument(s)"),
        ("give :- (S/NP)/NP : (lambda $0:pe alice:pe)\n", 9, "takes 2 argument(s)"),
        ("template t(pe) :- NP/N : (lambda $0:pe $0)\nbob :: bob:pe\n", 19, "category NP/N takes 1"),
    ],
)
def test_category_needs_a_meaning_of_as_many_arguments(text, column, fragment):
    """An entry whose category takes more arguments than its meaning can take is a type error at
    the category (it used to load, and no combinator could ever use it)."""
    from lexicon import compile_entries, parse_lexicon, parse_types
    from lexicon.errors import LexiconTypeError

    h = parse_types("pe < e\n")
    with pytest.raises(LexiconTypeError, match=fragment.replace("(", r"\(").replace(")", r"\)")) as info:
        compile_entries([parse_lexicon(text, path="t.ccg")], h)
    assert (info.value.line, info.value.column) == (1, column)


def test_matching_arity_still_loads():
    """A transitive verb (S\\NP)/NP with a two-argument meaning is accepted."""
    from lexicon import compile_entries, parse_lexicon, parse_types

    h = parse_types("pe < e\n")
    text = "likes :- (S\\NP)/NP : (lambda $0:pe (lambda $1:pe (like:<pe,<pe,t>> $1 $0)))\n"
    assert len(compile_entries([parse_lexicon(text)], h)) == 1
