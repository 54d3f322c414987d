"""`ccgdialog lexicon list --learned`, `lexicon forget WORDS`, `lexicon learn` on a workspace."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dialog.cli import main
from kb.request import Request
from lexicon.grammar import workspace_lexicon, workspace_lexicon_dir
from lexicon.learn import read_learned
from lexicon.pairs import PairStore

DELIVERY = "(delivery:<it,<de,ta>> {}:it {}:pe)"


def _ws(tmp_path: Path) -> Path:
    """Two dialogs each for 'java' and for 'a soda to the top dog'; one for 'a cuppa'."""
    store = PairStore(tmp_path)
    for _ in range(2):
        store.append("bring java to bob", DELIVERY.format("coffee", "bob"))
        store.append("bring a soda to the top dog", DELIVERY.format("coke", "alice"))
    store.append("bring a cuppa to bob", DELIVERY.format("tea", "bob"))
    return tmp_path


def test_learn_relearns_from_all_stored_pairs(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`lexicon learn` keeps java, soda and top dog (two dialogs each; a learned phrase never starts
    with an article: "the" is read by the person N template) and leaves cuppa tentative (one)."""
    ws = _ws(tmp_path)
    assert main(["lexicon", "learn", "--workspace", str(ws), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert (out["pairs"], out["parsed_before"], out["parsed_after"]) == (5, 0, 4)
    assert sorted(" ".join(r["words"]) for r in out["learned"]) == ["java", "soda", "top dog"]
    assert [(r["words"], r["status"], r["evidence"]) for r in out["tentative"]] == [(["cuppa"], "tentative", 1)]
    assert workspace_lexicon(ws).parse("bring java to the top dog").best is not None


def test_list_learned_shows_evidence(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`lexicon list --learned` prints every kept and tentative statement with its status and evidence."""
    ws = _ws(tmp_path)
    main(["lexicon", "learn", "--workspace", str(ws)])
    capsys.readouterr()
    assert main(["lexicon", "list", "--learned", "--workspace", str(ws)]) == 0
    lines = capsys.readouterr().out.splitlines()
    java = next(line for line in lines if line.startswith("java "))
    assert java.startswith("java :: coffee:it @ ") and "# kept, evidence 2 (pairs " in java
    assert any(line.startswith("cuppa :: tea:it @ -0.5    # tentative, evidence 1 (pairs ") for line in lines)
    assert len(lines) == 4


def test_forget_removes_a_multi_word_name(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`lexicon forget top dog` removes that lexeme; `list --learned --json` shows it as forgotten."""
    ws = _ws(tmp_path)
    main(["lexicon", "learn", "--workspace", str(ws)])
    assert main(["lexicon", "forget", "top", "dog", "--workspace", str(ws)]) == 0
    capsys.readouterr()
    main(["lexicon", "list", "--learned", "--json", "--workspace", str(ws)])
    out = json.loads(capsys.readouterr().out)
    assert ["top", "dog"] in out["forgotten"]
    assert all("dog" not in r["words"] for r in out["learned"] + out["tentative"])


def test_forget_takes_back_a_tentative_statement(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`lexicon forget cuppa` removes the tentative statement; the list no longer shows it."""
    ws = _ws(tmp_path)
    main(["lexicon", "learn", "--workspace", str(ws)])
    capsys.readouterr()
    assert main(["lexicon", "forget", "cuppa", "--workspace", str(ws), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [(r["words"], r["status"]) for r in out["removed"]] == [(["cuppa"], "tentative")]
    assert read_learned(workspace_lexicon_dir(ws)).tentative == ()


def test_learn_reports_a_corrupt_pair_store_and_goes_on(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A bad line is a warning with path:line on stderr; the good pairs are still learned."""
    ws = _ws(tmp_path)
    with open(PairStore(ws).path, "a", encoding="utf-8") as handle:
        handle.write("not a pair\n")
    assert main(["lexicon", "learn", "--workspace", str(ws)]) == 0
    err = capsys.readouterr().err
    assert f"{PairStore(ws).path}:6: not JSON" in err
    assert len(read_learned(workspace_lexicon_dir(ws)).statements) == 3


def test_forget_without_words_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A phrase with no word in it is refused with exit status 1 and a message."""
    assert main(["lexicon", "forget", "?!", "--workspace", str(tmp_path)]) == 1
    assert "expected a word or phrase to forget" in capsys.readouterr().err


def test_request_type_of_the_agent_is_what_learning_takes() -> None:
    """The hook takes kb.Request values (the agent's report type)."""
    assert Request("delivery", "coffee", "bob").item == "coffee"
