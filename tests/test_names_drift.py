"""One source of truth for names: the KB's entities and the lexicon's words never drift apart.

Each test is one defect of "Words and entities drift apart" (a `kb remove` or `kb rename` that
left the old words, a rename that taught no word, a duplicate check fooled by punctuation or
look-alike letters, `lexicon add` of words for nothing, checks that said ok to all of it), and
fails on the code before the change.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dialog.cli import main as ccgdialog
from dialog.growth import find_drift
from kb import KnowledgeBase, name_key
from lexicon.constants import naming_lines


def _lines(ws: Path, constant: str) -> list[str]:
    return [line.text for line in naming_lines(ws / "lexicon", constant)]


def _reads(ws: Path, text: str) -> tuple[str | None, tuple[str, ...]]:
    """The best reading of ``text`` with the workspace's lexicon, and its unknown words."""
    from lexicon.grammar import workspace_lexicon

    result = workspace_lexicon(ws).parser().parse(text, n=1)
    return (str(result.best.semantics) if result.best is not None else None), tuple(result.unknown_words)


def _domain(ws: Path) -> str:
    return (ws / "kb" / "domain.lp").read_text(encoding="utf-8")


@pytest.fixture()
def ws(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    """A fresh workspace (the shipped domain: alice, bob, carol, dave, ellen, each with a word)."""
    where = tmp_path / "ws"
    assert ccgdialog(["lexicon", "list", "--workspace", str(where)]) == 0  # copies the shipped lexicon
    assert ccgdialog(["kb", "list", "--workspace", str(where)]) == 0
    capsys.readouterr()
    return where


# ------------------------------------------------------------------ the duplicate check


@pytest.mark.parametrize(
    ("a", "b", "same"),
    [
        ("Alice", "Alice.", True),  # punctuation at the end
        ("Bob", "(Bob)", True),  # brackets
        ("Bob", " bob ", True),  # case and white space
        ("Bob", "\u0412\u041e\u0412", True),  # Cyrillic capitals В О В look like B O B
        ("Alice", "\u0410lice", True),  # a Cyrillic А
        ("Ellen", "\u0395llen", True),  # a Greek Ε
        ("Bob", "\uff22\uff4f\uff42", True),  # fullwidth: NFKC
        ("Anne-Marie", "anne marie", True),  # a hyphen is a separator
        ("O'Neil", "ONeil", True),  # apostrophes are dropped
        ("Zoë", "Zoe", True),  # accents dropped: "zoe" is how people type Zoë
        ("José", "JOSE", True),
        ("Zoë", "Zoey", False),
        ("Al Ice", "Alice", False),  # the words of a name count
    ],
)
def test_name_key_table(a: str, b: str, same: bool) -> None:
    """Each pair is one name or two by the rules of kb.names.name_key (worked out from the rules, not the code)."""
    assert (name_key(a) == name_key(b)) is same


@pytest.mark.parametrize(
    ("name", "owner"),
    [("Alice.", "alice"), ("(Bob)", "bob"), (" bob ", "bob"), ("\u0412\u041e\u0412", "bob"), ("\u0410lice", "alice")],
)
def test_kb_add_refuses_a_name_that_normalizes_to_a_known_one(
    ws: Path, capsys: pytest.CaptureFixture[str], name: str, owner: str
) -> None:
    """Defect: `kb add recipient "Alice."` (or "(Bob)") passed the duplicate check and made "alice" ambiguous."""
    assert ccgdialog(["kb", "add", "recipient", name, "--workspace", str(ws)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is already known: the recipient" in err[0] and f"`{owner}`" in err[0]
    assert "kb add --another" in err[0]
    assert KnowledgeBase(ws).recipients() == ("alice", "bob", "carol", "dave", "ellen")


def test_kb_rename_refuses_the_name_of_another_entity(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A rename to a name another entity has ("Alice." for carol) would make that name ambiguous: refused, nothing changed."""
    before = _domain(ws)
    assert ccgdialog(["kb", "rename", "carol", "Alice.", "--workspace", str(ws)]) == 1
    assert "the recipient `alice` has that name ('Alice')" in capsys.readouterr().err
    assert _domain(ws) == before and _lines(ws, "carol") == ["carol :: carol:pe", "pr director :: carol:pe"]


# ------------------------------------------------------------------ remove and rename


def test_kb_remove_takes_every_word_of_the_entity(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb remove ellen` left "ellen :: ellen:pe", so "ellen" still parsed to a person the KB
    no longer has and could never be learned again. Her own word, a learned word and a role's word go."""
    assert ccgdialog(["kb", "add", "role", "ellen", "night porter", "--workspace", str(ws)]) == 0
    assert ccgdialog(["lexicon", "add", "elle", "ellen", "pe", "--workspace", str(ws)]) == 0
    capsys.readouterr()
    assert sorted(_lines(ws, "ellen")) == ["elle :: ellen:pe", "ellen :: ellen:pe", "night porter :: ellen:pe"]
    assert ccgdialog(["kb", "remove", "ellen", "--workspace", str(ws)]) == 0
    assert "3 word(s) removed from the lexicon" in capsys.readouterr().out
    assert _lines(ws, "ellen") == []
    assert "ellen" not in KnowledgeBase(ws).recipients() and "role(ellen" not in _domain(ws)
    assert _reads(ws, "bring a coffee to ellen")[1] == ("ellen",)  # unknown again: learnable
    assert not list((ws / ".journal").glob("*.json"))  # the unit left no record behind
    # and the name can be had again, with its word
    assert ccgdialog(["kb", "add", "recipient", "Ellen", "--workspace", str(ws)]) == 0
    assert _lines(ws, "ellen") == ["ellen :: ellen:pe"]


def test_kb_remove_takes_learned_words_kept_and_tentative(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Words learned for the entity in learned.ccg and tentative.jsonl name it too: they go with it."""
    lexicon = ws / "lexicon"
    (lexicon / "learned.ccg").write_text("the boss :: ellen:pe  # learned evidence=2 pairs=a,b\n", encoding="utf-8")
    tentative = {"v": 1, "status": "tentative", "statement": "elly :: ellen:pe", "evidence": 1, "pairs": ["c"], "confirmed": False}
    other = {**tentative, "statement": "bobby :: bob:pe"}
    (lexicon / "tentative.jsonl").write_text(
        json.dumps(tentative, sort_keys=True) + "\n" + json.dumps(other, sort_keys=True) + "\n", encoding="utf-8"
    )
    assert "ellen:pe" in str(_reads(ws, "bring a coffee to the boss")[0])
    assert ccgdialog(["kb", "remove", "ellen", "--workspace", str(ws)]) == 0
    capsys.readouterr()
    assert (lexicon / "learned.ccg").read_text(encoding="utf-8") == ""
    assert [json.loads(line)["statement"] for line in (lexicon / "tentative.jsonl").read_text(encoding="utf-8").splitlines()] == [
        "bobby :: bob:pe"
    ]


def test_kb_rename_identifier_rewrites_the_constant_of_every_word(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb rename zoe --identifier zoey` left "zoe :: zoe:pe": "zoe" parsed to a constant the
    KB no longer has. Every word of zoe now means zoey, words unchanged."""
    assert ccgdialog(["kb", "add", "recipient", "Zoe", "--workspace", str(ws)]) == 0
    assert ccgdialog(["kb", "add", "role", "zoe", "night porter", "--workspace", str(ws)]) == 0
    capsys.readouterr()
    assert ccgdialog(["kb", "rename", "zoe", "--identifier", "zoey", "--workspace", str(ws)]) == 0
    assert "2 lexicon line(s) rewritten" in capsys.readouterr().out
    assert _lines(ws, "zoe") == []
    assert sorted(_lines(ws, "zoey")) == ["night porter :: zoey:pe", "zoe :: zoey:pe"]
    assert "role(zoey, night_porter)" in _domain(ws)
    assert "zoey:pe" in str(_reads(ws, "bring a coffee to zoe")[0])
    assert find_drift(ws) == ()


def test_kb_rename_surface_teaches_the_new_word_and_replaces_the_old(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb rename dave "David"` taught no word "david". Now "david" reads as dave and, by
    default, "dave" (a name the KB no longer gives him) is no word any more."""
    assert ccgdialog(["kb", "rename", "dave", "David", "--workspace", str(ws)]) == 0
    assert "the lexicon now reads 'david'" in capsys.readouterr().out
    assert _lines(ws, "dave") == ["david :: dave:pe"]
    assert "dave:pe" in str(_reads(ws, "bring a coffee to david")[0])
    assert _reads(ws, "bring a coffee to dave")[1] == ("dave",)
    assert KnowledgeBase(ws).surface("dave") == "David"


def test_kb_rename_keep_word_keeps_the_old_word_too(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`--keep-word` keeps "bob" as a nickname beside "robert"; with a new identifier both follow it."""
    assert ccgdialog(["kb", "rename", "bob", "Robert", "--identifier", "robert", "--keep-word", "--workspace", str(ws)]) == 0
    capsys.readouterr()
    assert sorted(_lines(ws, "robert")) == ["bob :: robert:pe", "lab supervisor :: robert:pe", "robert :: robert:pe"]
    assert _lines(ws, "bob") == []
    assert find_drift(ws) == ()


# ------------------------------------------------------------------ one unit under a crash


def _killed(ws: Path, point: str, *argv: str) -> None:
    env = {**os.environ, "CCGDIALOG_CRASH_AT": point}
    done = subprocess.run([sys.executable, "-m", "dialog.cli", *argv, "--workspace", str(ws)], env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == -9, done.stderr  # SIGKILL at the crash point


@pytest.mark.parametrize("point", ["names:recorded", "names:kb-written"])
def test_a_kill_inside_kb_remove_is_finished_by_the_next_start(ws: Path, capsys: pytest.CaptureFixture[str], point: str) -> None:
    """A kill between the KB write and the lexicon write left a half state (the entity gone, its
    word kept). The unit is recorded before its first write, so the next command finishes it."""
    _killed(ws, point, "kb", "remove", "ellen")
    assert list((ws / ".journal").glob("*.json"))  # the record outlived the process
    assert ccgdialog(["kb", "list", "recipient", "--workspace", str(ws)]) == 0
    out, err = capsys.readouterr()
    assert "was interrupted: finished remove ellen" in err
    assert "ellen" not in out and _lines(ws, "ellen") == [] and "ellen" not in _domain(ws)
    assert find_drift(ws) == ()


@pytest.mark.parametrize("point", ["names:recorded", "names:kb-written"])
def test_a_kill_inside_kb_rename_is_finished_by_the_next_start(ws: Path, capsys: pytest.CaptureFixture[str], point: str) -> None:
    """The same for a new identifier: the KB line and the words end up on the new constant together."""
    _killed(ws, point, "kb", "rename", "carol", "--identifier", "caroline")
    assert ccgdialog(["check", "--workspace", str(ws)]) == 0
    assert "finished rename carol to caroline" in capsys.readouterr().err
    assert sorted(_lines(ws, "caroline")) == ["carol :: caroline:pe", "pr director :: caroline:pe"]
    assert "recipient(caroline)" in _domain(ws) and "role(caroline, pr_director)" in _domain(ws)
    assert _lines(ws, "carol") == [] and KnowledgeBase(ws).recipients() == ("alice", "bob", "caroline", "dave", "ellen")


# ------------------------------------------------------------------ lexicon add


@pytest.mark.parametrize(
    ("words", "constant", "type_name", "fragment"),
    [
        ("ghost", "ghost", "pe", "the knowledge base has no person `ghost`"),
        ("mug", "mug", "it", "the knowledge base has no item `mug`"),
        ("attic", "attic", "ro", "the knowledge base has no room `attic`"),
        ("to", "bob", "pe", "'to' is a word I use in requests to join their parts"),
        ("yes", "coffee", "it", "'yes' is a yes or no"),
        ("java", "bob", "it", "the lexicon already has bob:pe"),  # the lexicon's own refusal comes first
    ],
)
def test_lexicon_add_refuses_words_for_nothing_and_words_that_are_no_names(
    ws: Path, capsys: pytest.CaptureFixture[str], words: str, constant: str, type_name: str, fragment: str
) -> None:
    """Defect: `lexicon add ghost ghost pe` and `lexicon add to bob pe` wrote words for no entity, or
    words `kb add` refuses. Each is refused in one line, exit 1, the lexicon unchanged."""
    before = (ws / "lexicon" / "lexicon.ccg").read_text(encoding="utf-8")
    assert ccgdialog(["lexicon", "add", words, constant, type_name, "--workspace", str(ws)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ccgdialog lexicon: error: refusing") and fragment in err[0]
    assert (ws / "lexicon" / "lexicon.ccg").read_text(encoding="utf-8") == before


def test_lexicon_add_refuses_a_constant_of_another_kind(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A room the KB has (added without its word) is no person: `lexicon add attic attic pe` is refused."""
    KnowledgeBase(ws).add_entity("room", "Attic")
    assert ccgdialog(["lexicon", "add", "attic", "attic", "pe", "--workspace", str(ws)]) == 1
    assert "`attic` is the room 'Attic' of the knowledge base, not a person (type pe)" in capsys.readouterr().err
    assert ccgdialog(["lexicon", "add", "attic", "attic", "ro", "--workspace", str(ws)]) == 0


def test_lexicon_add_still_takes_a_word_for_a_known_entity_or_a_non_entity(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A new word for bob, a description for alice ("the boss" may name a person) and a word of a type
    that names no KB entity are fine."""
    assert ccgdialog(["lexicon", "add", "bobby", "bob", "pe", "--workspace", str(ws)]) == 0
    assert ccgdialog(["lexicon", "add", "the boss", "alice", "pe", "--workspace", str(ws)]) == 0
    assert capsys.readouterr().out.split() == ["added", "added"]
    assert find_drift(ws) == ()


# ------------------------------------------------------------------ checks that see drift


def _drift_all_kinds(ws: Path) -> None:
    """Every kind of drift, made behind the commands' backs (a plain KB, a written lexicon line)."""
    kb = KnowledgeBase(ws)
    kb.add_entity("recipient", "Zed")  # no word
    kb.remove_entity("ellen")  # her word stays: an orphan
    kb.add_entity("recipient", "Alice.", another=True)  # one name for two people (and no word)
    kb.rename_entity("dave", "David")  # his only word is still "dave"
    with (ws / "lexicon" / "lexicon.ccg").open("a", encoding="utf-8") as out:
        out.write("to :: bob:pe\n")  # a word that is no name


def test_kb_check_and_lexicon_check_report_drift_with_exit_1(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb check` and `lexicon check` said ok to all of it. Now each drift is a line and the status is 1."""
    _drift_all_kinds(ws)
    assert ccgdialog(["kb", "check", "--workspace", str(ws)]) == 1
    out = capsys.readouterr().out
    assert "the word 'ellen' names the person `ellen`, which the knowledge base does not have" in out
    assert "'to' is a word I use in requests to join their parts, not a name of the person `bob`" in out
    assert "no word of the lexicon names the person `zed` ('Zed')" in out
    assert "the recipient `alice` ('Alice') and the recipient `alice_2` ('Alice.') have one name" in out
    assert "the name 'David' of the person `dave` is no word of the lexicon (it knows 'dave')" in out
    assert "ok:" not in out
    assert ccgdialog(["lexicon", "check", "--workspace", str(ws), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] is False
    assert sorted(d["severity"] for d in data["drift"]) == ["error", "error", "error", "warning", "warning", "warning"]
    assert f"{ws / 'lexicon' / 'lexicon.ccg'}:" in next(d["message"] for d in data["drift"] if "'ellen'" in d["message"])


def test_a_fresh_workspace_has_no_drift(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The shipped KB and lexicon agree: every check says ok, exit 0."""
    assert find_drift(ws) == ()
    for argv in (["kb", "check"], ["lexicon", "check"], ["check"]):
        assert ccgdialog([*argv, "--workspace", str(ws)]) == 0
        assert capsys.readouterr().out.splitlines()[-1].startswith("ok:")


def test_check_repair_fixes_drift_one_line_per_fix(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`ccgdialog check --repair` removes the orphan and the refused word, teaches "david", gives zed
    his word, says so one line each, and leaves the two Alices for the user (exit 1 while they remain)."""
    _drift_all_kinds(ws)
    assert ccgdialog(["check", "--workspace", str(ws)]) == 1
    assert "problem(s) left; ccgdialog check --repair" in capsys.readouterr().out
    assert ccgdialog(["check", "--repair", "--workspace", str(ws)]) == 1
    fixed = [line for line in capsys.readouterr().out.splitlines() if line.startswith("fixed: ")]
    assert fixed == [
        "fixed: removed lexicon.ccg: ellen :: ellen:pe  (a word for a thing the knowledge base lacks)",
        "fixed: removed lexicon.ccg: to :: bob:pe  (a word that is no name)",
        "fixed: taught the word 'david' for the person `dave`",
        "fixed: gave the person `zed` its word 'zed'",
    ]
    assert [d.kind for d in find_drift(ws)] == ["same-name", "wordless"]  # alice_2: the user's to settle
    assert ccgdialog(["kb", "remove", "alice_2", "--workspace", str(ws)]) == 0
    capsys.readouterr()
    assert ccgdialog(["check", "--json", "--workspace", str(ws)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ok"] is True and data["findings"] == [] and data["repairs"] == []


def test_a_journal_step_that_replaces_a_line_is_idempotent(tmp_path: Path) -> None:
    """The unit's rewrite steps survive the journal's JSON and change nothing when done twice (a recovery
    after a crash may redo a step that was already done); a replacement that would match again is refused."""
    from grammars import Undo

    (tmp_path / "lexicon").mkdir()
    path = tmp_path / "lexicon" / "a.ccg"
    path.write_text("zoe :: zoe:pe\nbob :: bob:pe\n", encoding="utf-8")
    step = Undo.from_json(Undo("lexicon/a.ccg", "lexicon/.lock", line="zoe :: zoe:pe", replace="zoe :: zoey:pe").to_json())
    assert step.apply(tmp_path) is True
    assert step.apply(tmp_path) is False
    assert path.read_text(encoding="utf-8") == "zoe :: zoey:pe\nbob :: bob:pe\n"
    with pytest.raises(ValueError, match="one other line"):
        Undo("lexicon/a.ccg", "lexicon/.lock", pattern=r"zoe :: .*", replace="zoe :: zoey:pe")


def test_check_repair_never_wipes_the_lexicon_of_an_emptied_kb(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: an emptied kb/domain.lp made every word an orphan, and `check --repair` removed them
    all (37 fixes). Now it refuses to repair, says why, and exits 1; the lexicon is untouched."""
    lexicon = sorted(p.read_text(encoding="utf-8") for p in (ws / "lexicon").glob("*.ccg"))
    (ws / "kb" / "domain.lp").write_text("", encoding="utf-8")
    assert ccgdialog(["check", "--repair", "--workspace", str(ws)]) == 1
    out = capsys.readouterr().out
    assert "not repaired: with a knowledge base that allows no request" in out and "fixed:" not in out
    assert sorted(p.read_text(encoding="utf-8") for p in (ws / "lexicon").glob("*.ccg")) == lexicon
