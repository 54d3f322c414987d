"""Grammars: loading lexicon directories and files, the default domain, workspace copies, doctests."""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import pytest

import lexicon
from ccgparse.parser import ParserConfig
from lexicon.errors import LexiconSyntaxError, LexiconTypeError
from lexicon.grammar import load, load_default, workspace_lexicon, workspace_lexicon_dir

TYPES = "pe < e\nit < e\nta < e\n"


def test_default_grammar_has_the_domain_words() -> None:
    """The shipped grammar knows the domain's items, people, rooms and request words."""
    words = load_default().words()
    assert {"coffee", "coke", "hamburger", "sandwich", "apple"} <= words
    assert {"alice", "bob", "carol", "dave", "ellen"} <= words
    assert {"kitchen", "office", "lab", "conference", "room"} <= words
    assert {"bring", "deliver", "take", "get", "guide", "please", "yes", "no", "nope"} <= words
    assert not {"pop", "nate", "juice", "priya"} & words


def test_default_grammar_lexemes_by_type() -> None:
    """lexemes_of_type finds the five people and the two roles (th: also the 15 item words and 13 room words)."""
    g = load_default()
    assert [lx.words for lx in g.lexemes_of_type("pe")] == [
        ("alice",), ("bob",), ("carol",), ("dave",), ("ellen",), ("lab", "supervisor"), ("pr", "director")
    ]
    # items: 5 names, 10 other words (plurals, burger, cola, coca cola, coca-cola); rooms: 4, laboratory,
    # and 8 other words (conference, conf room, meeting room, conference hall, boardroom, kitchenette,
    # labs, laboratories); then words of other languages: 18 for the items (café, cafe, caffe, caffè,
    # kaffee, koffie, kaffe, coca, hamburguesa, hamburguer, sándwich, bocadillo, panino, manzana, pomme,
    # apfel, mela, maçã) and 10 for the rooms (cocina, cuisine, küche, kueche, oficina, bureau, büro,
    # buero, laboratorio, labor)
    assert len(g.lexemes_of_type("th")) == 7 + (5 + 10 + 18) + (4 + 1 + 8 + 10)


def test_load_directory_reads_every_lexicon_file_in_name_order(tmp_path: Path) -> None:
    """A directory's *.ccg files load together: templates in one file serve lexemes in another."""
    (tmp_path / "types.txt").write_text(TYPES)
    (tmp_path / "a_templates.ccg").write_text("template np(pe) :- NP : (lambda $0:pe $0)\n")
    (tmp_path / "b_people.ccg").write_text("nate :: nate:pe\n")
    g = load(tmp_path)
    assert [str(e) for e in g.entries] == ["nate :- NP : nate:pe"]
    assert str(g.parse("Nate!").best.semantics) == "nate:pe"  # type: ignore[union-attr]


def test_load_one_file_uses_types_beside_it(tmp_path: Path) -> None:
    """A single lexicon file loads with the types.txt of its directory."""
    (tmp_path / "types.txt").write_text(TYPES)
    (tmp_path / "x.ccg").write_text("coffee :- NP : coffee:it\n")
    (tmp_path / "y.ccg").write_text("tea :- NP : tea:it\n")
    assert [e.tokens for e in load(tmp_path / "x.ccg").entries] == [("coffee",)]


@pytest.mark.parametrize(
    "files, error, fragment",
    [
        ({"l.ccg": "coffee :- NP : coffee:it\n"}, FileNotFoundError, "types file"),
        ({"types.txt": TYPES}, FileNotFoundError, "no *.ccg"),
        ({"types.txt": "pe <\n", "l.ccg": ""}, LexiconSyntaxError, "types.txt:1:"),
        ({"types.txt": TYPES, "l.ccg": "x :- NP : (a:<pe,t> b:it)\n"}, LexiconTypeError, "l.ccg:1:"),
    ],
)
def test_load_errors_name_the_file(tmp_path: Path, files: dict[str, str], error: type, fragment: str) -> None:
    """Missing or broken files raise errors that name the file (and position)."""
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    with pytest.raises(error) as info:
        load(tmp_path)
    assert fragment in str(info.value)


def test_missing_path_is_file_not_found(tmp_path: Path) -> None:
    """load() of a path that does not exist raises FileNotFoundError."""
    with pytest.raises(FileNotFoundError):
        load(tmp_path / "nope")


def test_workspace_copy_is_made_once_and_keeps_learned_words(tmp_path: Path) -> None:
    """The first use copies the shipped files; later uses keep what the writer added."""
    directory = workspace_lexicon_dir(tmp_path)
    assert directory == tmp_path / "lexicon"
    assert sorted(p.name for p in directory.glob("*") if not p.name.startswith(".")) == ["lexicon.ccg", "types.txt"]
    assert lexicon.add_lexeme(directory, "nate", "nate", "pe")
    g = workspace_lexicon(tmp_path)
    assert "nate" in g.words()
    assert str(g.parse("bring nate a coffee").best.semantics) == "(delivery:<it,<de,ta>> coffee:it nate:pe)"  # type: ignore[union-attr]
    assert "nate" not in load_default().words()


def test_workspace_defaults_to_the_environment(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Without an argument the workspace is $CCGDIALOG_WORKSPACE."""
    monkeypatch.setenv("CCGDIALOG_WORKSPACE", str(tmp_path / "ws"))
    assert workspace_lexicon_dir() == tmp_path / "ws" / "lexicon"


def test_parser_is_cached_per_config() -> None:
    """Grammar.parser returns the same parser for the same config and another for another config."""
    g = load_default()
    assert g.parser() is g.parser()
    app = ParserConfig(composition=False, type_raising=False)
    assert g.parser(app) is g.parser(app) and g.parser(app) is not g.parser()


@pytest.mark.parametrize("module", ["lexicon", "lexicon.format", "lexicon.grammar", "lexicon.reading", "lexicon.writer"])
def test_docstring_examples_run(module: str) -> None:
    """The examples in the modules' docstrings are right."""
    result = doctest.testmod(importlib.import_module(module))
    assert result.failed == 0 and result.attempted > 0
