"""A word added to a large lexicon is parsed alone, and what the writer and the loader see is exactly a full parse's."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import grammars
from ccgparse.logic import AtomicType
from lexicon.errors import LexiconWriteError
from lexicon.format import Entry, Lexeme, LexiconFile, Template, compile_entries, parse_lexicon, parse_types
from lexicon.grammar import load
from lexicon.writer import add_entry, add_lexeme

_SHIPPED = grammars.domain_file("lexicon.ccg")
_TYPES = grammars.domain_file("types.txt")


def _positions(file: LexiconFile) -> list[tuple[object, ...]]:
    """Every statement with the fields equality leaves out (line and columns)."""
    out: list[tuple[object, ...]] = []
    for s in file.statements:
        if isinstance(s, Lexeme):
            out.append((s, s.line, s.constants_column))
        elif isinstance(s, (Entry, Template)):
            out.append((s, s.line, s.category_column, s.semantics_column))
    return out


def _fresh_parse(text: str, path: str) -> LexiconFile:
    """A parse that no cache can answer: the statements of ``text`` read by lark now."""
    from lexicon._reader import read_statements

    return LexiconFile(read_statements(text, path), path=path, source=text)


def _workspace(tmp_path: Path, people: int) -> Path:
    """A lexicon directory: the shipped files and ``people`` extra person lexemes (by the writer)."""
    directory = tmp_path / "lexicon"
    directory.mkdir()
    (directory / "types.txt").write_text(_TYPES, encoding="utf-8")
    (directory / "lexicon.ccg").write_text(_SHIPPED, encoding="utf-8")
    for k in range(people):
        add_lexeme(directory, f"person {k}", f"person_{k}", "pe")
    return directory


def test_additions_equal_a_full_parse_and_compile(tmp_path: Path) -> None:
    """After words of several types were added one by one, the loaded grammar is a from-scratch load's,
    origins (which carry line numbers) included."""
    directory = _workspace(tmp_path, 12)
    add_lexeme(directory, "mocha latte", "mocha_latte", "it")
    add_lexeme(directory, "the annex", "annex", "ro")
    add_entry(directory, "cuppa", "N", "coffee:it")
    path = directory / "lexicon.ccg"
    text = path.read_text(encoding="utf-8")
    written = parse_lexicon(text, path=str(path))
    fresh = _fresh_parse(text, str(path))
    assert _positions(written) == _positions(fresh)
    hierarchy = parse_types(_TYPES)
    grammar = load(directory)
    expected = compile_entries([fresh], hierarchy)
    assert [(e, e.origin) for e in grammar.entries] == [(e, e.origin) for e in expected]
    assert str(grammar.parse("bring coffee to person 7").best.semantics) == "(delivery:<it,<de,ta>> coffee:it person_7:pe)"


_STATEMENTS = [
    "nate :: nate:pe",
    "zoe :: zoe:pe @ -0.25  # new",
    '"o:k" :: ok:pe',
    "cuppa :- N : coffee:it",
    "template n2(pe) :- N : (lambda $0:pe $0)",
    "bad :: bad:nosuchtype",
    "  ",
    "# only a comment",
]
# Lines like the writer's own (`person 137 :: person_137:pe`), which are read without lark, and near misses.
_word = st.one_of(st.sampled_from(["template", "it's", "ﬁ", "Nate", "o'brien", "a-b", "x_"]), st.text("aZé1'-_", min_size=1, max_size=5))
_lexeme_line = st.builds(
    lambda words, gap, name, colon, type_: f"{gap.join(words)} :: {name}{colon}{type_}",
    st.lists(_word, min_size=1, max_size=3),
    st.sampled_from([" ", "  ", "\t"]),
    st.text("ab_Z1", min_size=1, max_size=4),
    st.sampled_from([":", " : ", ": "]),
    st.sampled_from(["pe", "it", "Pe", "<pe,t>", "pe @ 0.5", "pe # note"]),
)
line_text = st.one_of(
    st.sampled_from(_STATEMENTS),
    _lexeme_line,
    st.text(alphabet=st.sampled_from("ab :-@#\"'\\()<>,$N/01.\r\x0c\u2028"), max_size=30),
)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(min_value=-2, max_value=60), line_text, st.sampled_from(["\n", "\r\n"]), st.booleans())
def test_inserting_any_line_anywhere_is_a_full_parse(after: int, line: str, newline: str, final_newline: bool) -> None:
    """The one-line parse gives the full parse's statements and positions, or the full parse's error."""
    from lexicon.errors import LexiconSyntaxError
    from lexicon.format import _parse_inserted
    from lexicon.writer import _insert

    base = newline.join(
        [
            "# a small lexicon",
            "template np(pe) :- NP : (lambda $0:pe $0)",
            "alice :: alice:pe",
            "",
            "coffee :- N : coffee:it @ 0.5",
            "bob :: bob:pe  # a comment",
        ]
    ) + (newline if final_newline else "")
    path = "mem.ccg"
    old = parse_lexicon(base, path=path)
    text = _insert(base, after, line)
    try:
        expected = _fresh_parse(text, path)
    except LexiconSyntaxError as exc:
        with pytest.raises(LexiconSyntaxError) as raised:
            _parse_inserted(old, after, line, text)
        assert str(raised.value) == str(exc)
        return
    got = _parse_inserted(old, after, line, text)
    assert _positions(got) == _positions(expected)
    assert got.source == text and got.path == path


def test_a_refused_word_changes_nothing(tmp_path: Path) -> None:
    """The writer's checks still run on the quick path: a constant of another type is refused, the file unchanged."""
    directory = _workspace(tmp_path, 3)
    before = (directory / "lexicon.ccg").read_bytes()
    with pytest.raises(LexiconWriteError, match="a constant has one type"):
        add_lexeme(directory, "person one", "person_1", "it")
    with pytest.raises(LexiconWriteError, match="would not load"):
        add_entry(directory, "gizmo", "N", "gizmo:nosuchtype")
    assert (directory / "lexicon.ccg").read_bytes() == before


def test_a_broken_lexicon_still_refuses_the_change(tmp_path: Path) -> None:
    """A lexicon that no longer compiles (edited by hand) refuses the addition, as before: the check is the whole lexicon's."""
    directory = _workspace(tmp_path, 1)
    path = directory / "lexicon.ccg"
    path.write_text(path.read_text(encoding="utf-8") + "zed :: zed:nosuchtype\n", encoding="utf-8")
    before = path.read_bytes()
    with pytest.raises(LexiconWriteError, match="would not load"):
        add_lexeme(directory, "nate", "nate", "pe")
    assert path.read_bytes() == before


def test_positions_after_the_insertion_move_down(tmp_path: Path) -> None:
    """Every statement's line, above and below the inserted word, is the line that holds it."""
    directory = _workspace(tmp_path, 2)
    path = directory / "lexicon.ccg"
    add_lexeme(directory, "nate", "nate", "pe")
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    parsed = parse_lexicon(text, path=str(path))
    nate = next(s for s in parsed.lexemes if s.words == ("nate",))
    assert lines[nate.line - 1] == "nate :: nate:pe"
    assert any(s.line > nate.line for s in parsed.statements)
    for statement in parsed.statements:
        assert _fresh_parse(lines[statement.line - 1], "one.ccg").statements == (statement,)


_TYPE_PAIRS = [(AtomicType(a), AtomicType(b)) for a in ("pe", "it", "ro", "e") for b in ("pe", "de", "th", "e")]


def test_the_compiled_lexicon_pickles_back_exactly(tmp_path: Path) -> None:
    """What the compile cache stores (entries, hierarchy, parsed files) reads back equal, origins and positions included."""
    import pickle

    grammar = load(_workspace(tmp_path, 5))
    entries, hierarchy, files = pickle.loads(pickle.dumps((grammar.entries, grammar.hierarchy, grammar.files)))
    assert [(e, e.origin, e.weight) for e in entries] == [(e, e.origin, e.weight) for e in grammar.entries]
    assert hierarchy == grammar.hierarchy
    assert [(t, u, hierarchy.is_subtype(t, u)) for t, u in _TYPE_PAIRS] == [(t, u, grammar.hierarchy.is_subtype(t, u)) for t, u in _TYPE_PAIRS]
    assert [_positions(f) for f in files] == [_positions(f) for f in grammar.files]
    assert [(f.path, f.source) for f in files] == [(f.path, f.source) for f in grammar.files]


_ADD_IN_A_FRESH_PROCESS = """
import json, sys
from lexicon.writer import add_lexeme
add_lexeme(sys.argv[1], sys.argv[2], sys.argv[3], "pe")
print(json.dumps({"lark": "lark" in sys.modules}))
"""

_DUMP = """
import json, sys
from lexicon.grammar import load
g = load(sys.argv[1])
print(json.dumps([[e.phrase, str(e.category), str(e.semantics), e.weight, e.origin] for e in g.entries]))
"""


def test_a_word_added_in_a_fresh_process_needs_no_lark_and_leaves_the_cache_right(tmp_path: Path) -> None:
    """The writer stores what it compiled: the next process adding a name reads the lexicon from the
    compile cache and the name's line without lark, and a load from that cache equals a compile without one."""
    import json
    import os
    import subprocess
    import sys

    directory = _workspace(tmp_path, 3)
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")}
    env.pop("CCGDIALOG_NO_CACHE", None)

    def run(code: str, *args: str, **extra: str) -> str:
        done = subprocess.run([sys.executable, "-c", code, str(directory), *args], env={**env, **extra}, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        return done.stdout

    run(_ADD_IN_A_FRESH_PROCESS, "person 90", "person_90")  # parses with lark, stores the compiled lexicon
    second = json.loads(run(_ADD_IN_A_FRESH_PROCESS, "person 91", "person_91"))
    assert second == {"lark": False}
    assert "person_91" in (directory / "lexicon.ccg").read_text(encoding="utf-8")
    cached = json.loads(run(_DUMP))
    assert cached == json.loads(run(_DUMP, CCGDIALOG_NO_CACHE="1"))
    assert any(row[2] == "person_91:pe" for row in cached)
