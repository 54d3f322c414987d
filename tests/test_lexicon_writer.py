"""The lexicon writer: text-level insertion, safety of names, atomic writes."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lexicon.errors import LexiconWriteError
from lexicon.format import Lexeme, compile_entries, parse_lexicon, read_lexicon, read_types
from lexicon.writer import add_entry, add_lexeme

TYPES = "th < e\npe < th\nit < th\nro < th\nta < e\n"
LEXICON = """\
# people and things
template np(pe) :- NP : (lambda $0:pe $0)
template n(it) :- N : (lambda $0:it $0)

# ---- people
alice :: alice:pe
bob :: bob:pe   # a comment after bob

# ---- items
coffee :: coffee:it

# ---- verbs
bring :- (S/PP)/NP : (lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))
"""


@pytest.fixture
def lexdir(tmp_path: Path) -> Path:
    (tmp_path / "types.txt").write_text(TYPES)
    (tmp_path / "lexicon.ccg").write_text(LEXICON)
    return tmp_path


def _lines(path: Path) -> list[str]:
    return path.read_text().splitlines()


def test_new_person_goes_after_the_last_person(lexdir: Path) -> None:
    """add_lexeme inserts right after the last lexeme of the same type; every other line stays."""
    assert add_lexeme(lexdir, "Nate", "nate", "pe") is True
    lines = _lines(lexdir / "lexicon.ccg")
    old = LEXICON.splitlines()
    assert lines == old[:7] + ["nate :: nate:pe"] + old[7:]


def test_new_item_goes_after_the_last_item(lexdir: Path) -> None:
    """A new item follows coffee, not the people."""
    add_lexeme(lexdir / "lexicon.ccg", "pop", "pop", "it")
    lines = _lines(lexdir / "lexicon.ccg")
    assert lines[lines.index("coffee :: coffee:it") + 1] == "pop :: pop:it"


def test_multiword_name_is_tokenised_like_an_utterance(lexdir: Path) -> None:
    """'Mary-Jane  SMITH' becomes the words the parser will see."""
    add_lexeme(lexdir, "Mary-Jane  SMITH", "mary_jane_smith", "pe")
    f = read_lexicon(lexdir / "lexicon.ccg")
    assert Lexeme(("mary-jane", "smith"), f.lexemes[2].constants) == f.lexemes[2]


def test_same_lexeme_twice_changes_nothing(lexdir: Path) -> None:
    """Adding a lexeme that is already there returns False and leaves the file alone."""
    before = (lexdir / "lexicon.ccg").read_bytes()
    assert add_lexeme(lexdir, "bob", "bob", "pe") is False
    assert (lexdir / "lexicon.ccg").read_bytes() == before


@pytest.mark.parametrize(
    "words",
    [
        "nate :: evil:pe",
        "nate :- S : yes:yn",
        "nate # comment",
        'nate"quote',
        "bob\ncarol :: carol:pe",
        "x\r\ny",
        "tab\there",
    ],
)
def test_a_name_cannot_add_another_statement(lexdir: Path, words: str) -> None:
    """Names with lexicon syntax in them are either refused or stored as plain words of one lexeme."""
    before = read_lexicon(lexdir / "lexicon.ccg")
    try:
        add_lexeme(lexdir, words, "nate", "pe")
    except LexiconWriteError:
        assert read_lexicon(lexdir / "lexicon.ccg") == before
        return
    after = read_lexicon(lexdir / "lexicon.ccg")
    assert len(after.statements) == len(before.statements) + 1
    (new,) = [s for s in after.statements if s not in before.statements]
    assert isinstance(new, Lexeme) and [str(c) for c in new.constants] == ["nate:pe"]


@pytest.mark.parametrize(
    "words, constant, type_name, fragment",
    [
        ("nate", "Nate", "pe", "ASP identifier"),
        ("nate", "nate:pe", "pe", "ASP identifier"),
        ("nate", "nate).\nevil(x", "pe", "ASP identifier"),
        ("nate", "", "pe", "ASP identifier"),
        ("nate", "nate", "person", "expected one of the types file's types"),
        ("nate", "nate", "<pe,t>", "expected one of the types file's types"),
        ("nate", "nate", "ta", "would not load"),
        ("?!", "nate", "pe", "without any word"),
        ("", "nate", "pe", "without any word"),
        ("nate\x00", "nate", "pe", "control characters"),
        ("a b c d e f g h i", "nate", "pe", "at most"),
        ("x" * 5000, "nate", "pe", "longer than"),
    ],
)
def test_bad_additions_are_refused_and_write_nothing(
    lexdir: Path, words: str, constant: str, type_name: str, fragment: str
) -> None:
    """Invalid names, types or words raise LexiconWriteError saying why; the file is unchanged."""
    before = (lexdir / "lexicon.ccg").read_bytes()
    with pytest.raises(LexiconWriteError) as info:
        add_lexeme(lexdir, words, constant, type_name)
    assert fragment in str(info.value)
    assert (lexdir / "lexicon.ccg").read_bytes() == before


def test_add_entry_goes_after_entries_of_its_category(lexdir: Path) -> None:
    """add_entry puts a new verb after the last entry with the same category."""
    assert add_entry(
        lexdir, "fetch", "(S/PP)/NP", "(lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))"
    )
    lines = _lines(lexdir / "lexicon.ccg")
    assert lines[-1].startswith("fetch :- (S/PP)/NP : ")
    assert add_entry(lexdir, "fetch", "(S/PP)/NP", "(lambda $0:it (lambda $1:pe (delivery:<it,<pe,ta>> $0 $1)))") is False


def test_add_entry_refuses_ill_typed_meaning(lexdir: Path) -> None:
    """An entry whose meaning does not type-check is refused before anything is written."""
    before = (lexdir / "lexicon.ccg").read_bytes()
    with pytest.raises(LexiconWriteError, match="would not load"):
        add_entry(lexdir, "fetch", "S/NP", "(lambda $0:it (deliver:<pe,ta> $0))")
    assert (lexdir / "lexicon.ccg").read_bytes() == before


def test_interrupted_replace_leaves_the_old_file(lexdir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """If the final rename fails, the old file is intact and no temporary file is left behind."""
    before = (lexdir / "lexicon.ccg").read_bytes()

    def boom(src: object, dst: object) -> None:
        raise OSError("disk gone")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk gone"):
        add_lexeme(lexdir, "nate", "nate", "pe")
    monkeypatch.undo()
    assert (lexdir / "lexicon.ccg").read_bytes() == before
    assert sorted(p.name for p in lexdir.iterdir() if not p.name.startswith(".lock")) == ["lexicon.ccg", "types.txt"]


def test_interrupted_write_leaves_the_old_file(lexdir: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """If fsync of the temporary file fails, the old file is intact."""
    before = (lexdir / "lexicon.ccg").read_bytes()

    def boom(fd: int) -> None:
        raise OSError("fsync failed")

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(OSError):
        add_lexeme(lexdir, "nate", "nate", "pe")
    monkeypatch.undo()
    assert (lexdir / "lexicon.ccg").read_bytes() == before


def test_crlf_files_keep_crlf(tmp_path: Path) -> None:
    """A file with CRLF line ends gets a CRLF line."""
    (tmp_path / "types.txt").write_text(TYPES)
    (tmp_path / "l.ccg").write_bytes(b"template np(pe) :- NP : (lambda $0:pe $0)\r\nalice :: alice:pe\r\n")
    add_lexeme(tmp_path, "nate", "nate", "pe")
    assert (tmp_path / "l.ccg").read_bytes().endswith(b"alice :: alice:pe\r\nnate :: nate:pe\r\n")


_names = st.text(alphabet=st.sampled_from("abz9 :#\"'-\n@()\\"), min_size=1, max_size=8)
_types = st.sampled_from(["pe", "it", "ro"])


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.lists(st.tuples(_names, _types), min_size=1, max_size=6))
def test_any_insert_sequence_keeps_the_file_valid(tmp_path: Path, ops: list[tuple[str, str]]) -> None:
    """After any sequence of additions (accepted or refused) the file loads, keeps its old lines in order,
    and holds exactly the accepted lexemes on top of the old statements."""
    d = tmp_path / f"case{abs(hash(tuple(ops)))}"
    d.mkdir()
    (d / "types.txt").write_text(TYPES)
    (d / "lexicon.ccg").write_text(LEXICON + "template room(ro) :- NP : (lambda $0:ro $0)\n")
    original = (d / "lexicon.ccg").read_text().splitlines()
    accepted = 0
    for i, (words, type_name) in enumerate(ops):
        try:
            if add_lexeme(d, words, f"n{i}", type_name):
                accepted += 1
        except LexiconWriteError:
            pass
    f = read_lexicon(d / "lexicon.ccg")
    compile_entries([f], read_types(d / "types.txt"))
    lines = (d / "lexicon.ccg").read_text().splitlines()
    it = iter(lines)
    assert all(line in it for line in original), "old lines must stay, in order"
    assert len(f.lexemes) == 3 + accepted
    assert len(lines) == len(original) + accepted
    assert parse_lexicon((d / "lexicon.ccg").read_text()) == f


def _add_many(directory: str, prefix: str, count: int) -> None:
    for i in range(count):
        add_lexeme(directory, f"{prefix}{i}", f"{prefix}{i}", "pe")


def test_concurrent_writers_lose_nothing(lexdir: Path) -> None:
    """Two processes adding lexemes at once: the lock serialises them and every lexeme arrives."""
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_add_many, args=(str(lexdir), p, 5)) for p in ("ann", "ben")]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    names = {c.name for lx in read_lexicon(lexdir / "lexicon.ccg").lexemes for c in lx.constants}
    assert {f"{p}{i}" for p in ("ann", "ben") for i in range(5)} <= names
