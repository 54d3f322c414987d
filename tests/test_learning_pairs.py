"""The training-pair store: append-safe JSON lines, corrupt lines reported with file:line and skipped."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ccgparse.logic import TypeHierarchy, parse_term
from lexicon.pairs import PairStore, PairStoreError

DELIVERY = "(delivery:<it,<pe,ta>> coffee:it bob:pe)"
TYPES = TypeHierarchy.from_text("th < e\npe < th\nob < th\nit < ob\nta < e\n")


def test_append_then_load_gives_the_pair_back(tmp_path: Path) -> None:
    """A stored pair comes back with its utterance, normalised meaning and transcript reference."""
    store = PairStore(tmp_path)
    transcript = tmp_path / "transcripts" / "t1.jsonl"
    store.append("Fetch java for Bob!", DELIVERY, transcript=transcript)
    (pair,) = store.load().pairs
    assert pair.utterance == "Fetch java for Bob!"
    assert pair.meaning == parse_term(DELIVERY)
    assert pair.transcript == "transcripts/t1.jsonl"
    assert pair.line == 1


def test_pairs_are_one_json_object_a_line_in_the_workspace(tmp_path: Path) -> None:
    """The store is WORKSPACE/pairs/pairs.jsonl with one JSON object per pair, in order of appending."""
    store = PairStore(tmp_path)
    store.append("fetch java for bob", DELIVERY)
    store.append("grab a soda for bob", "(delivery:<it,<pe,ta>> coke:it bob:pe)")
    lines = (tmp_path / "pairs" / "pairs.jsonl").read_text(encoding="utf-8").splitlines()
    assert [json.loads(x)["utterance"] for x in lines] == ["fetch java for bob", "grab a soda for bob"]


def test_corrupt_lines_are_reported_with_file_and_line_and_skipped(tmp_path: Path) -> None:
    """Bad JSON, a non-object, a missing utterance and an unparsable meaning are each one problem; good lines load."""
    store = PairStore(tmp_path)
    store.append("fetch java for bob", DELIVERY)
    with open(store.path, "a", encoding="utf-8") as handle:
        handle.write("{not json\n")
        handle.write("[1, 2]\n")
        handle.write(json.dumps({"meaning": DELIVERY}) + "\n")
        handle.write(json.dumps({"utterance": "x", "meaning": "(delivery:<it"}) + "\n")
        handle.write(json.dumps({"utterance": "grab soda for bob", "meaning": "(delivery:<it,<pe,ta>> coke:it bob:pe)"}) + "\n")
    loaded = store.load()
    assert [p.utterance for p in loaded.pairs] == ["fetch java for bob", "grab soda for bob"]
    assert [p.line for p in loaded.problems] == [2, 3, 4, 5]
    assert all(str(p).startswith(f"{store.path}:{p.line}: ") for p in loaded.problems)


def test_appending_to_a_corrupt_store_keeps_every_old_line(tmp_path: Path) -> None:
    """A new pair goes after the bad lines; nothing already in the file is lost."""
    store = PairStore(tmp_path)
    store.path.parent.mkdir(parents=True)
    store.path.write_text("garbage without newline", encoding="utf-8")
    store.append("fetch java for bob", DELIVERY)
    lines = store.path.read_text(encoding="utf-8").splitlines()
    assert lines[0] == "garbage without newline" and len(lines) == 2
    assert len(store.load().pairs) == 1


def test_load_with_a_hierarchy_skips_meanings_that_do_not_type_check(tmp_path: Path) -> None:
    """A stored meaning with swapped arguments (a person where an item belongs) is a problem, not a pair."""
    store = PairStore(tmp_path)
    store.append("fetch bob for java", "(delivery:<it,<pe,ta>> bob:pe coffee:it)")
    loaded = store.load(TYPES)
    assert loaded.pairs == () and "type-check" in loaded.problems[0].message


@pytest.mark.parametrize(
    "utterance, meaning, fragment",
    [
        ("", DELIVERY, "non-empty utterance"),
        ("   ", DELIVERY, "non-empty utterance"),
        ("x" * 401, DELIVERY, "at most 400"),
        ("fetch java", "(delivery:<it", "does not parse"),
        ("fetch java", 42, "logical form"),
    ],
)
def test_append_refuses_bad_pairs(tmp_path: Path, utterance: str, meaning: object, fragment: str) -> None:
    """Each bad pair is refused with a message naming what is wrong, and nothing is written."""
    store = PairStore(tmp_path)
    with pytest.raises(PairStoreError, match=fragment):
        store.append(utterance, meaning)  # type: ignore[arg-type]
    assert not store.path.exists()


def test_a_missing_store_is_empty(tmp_path: Path) -> None:
    """A workspace without pairs has no pairs and no problems."""
    loaded = PairStore(tmp_path).load()
    assert loaded.pairs == () and loaded.problems == ()
