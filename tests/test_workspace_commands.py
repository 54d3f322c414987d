"""The commands that manage a robot's workspace (``kb``, ``lexicon``, ``check``) as a stranger uses them.

Each test is one defect found by trying the commands on a fresh workspace, and fails on the code
before the change: a word given to a second person ("dave" for bob), a word holding lexicon syntax
kept as its last word (``":: bad"`` became "bad"), ``kb add --another`` leaving a workspace that
``check`` rejects, an operator's ``kb add`` lost to an unconfirmed dialog, a rename to the same name
in another spelling that said "the lexicon had no word for it", ``kb remove`` of a task. The
expected lines are written out by hand, as a person should read them.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from dialog.cli import main as ccgdialog
from kb import KnowledgeBase
from lexicon.constants import naming_lines


def _lines(ws: Path, constant: str) -> list[str]:
    return sorted(line.text for line in naming_lines(ws / "lexicon", constant))


def _reads(ws: Path, text: str) -> str | None:
    """The best reading of ``text`` with the workspace's lexicon."""
    from lexicon.grammar import workspace_lexicon

    result = workspace_lexicon(ws).parser().parse(text, n=1)
    return str(result.best.semantics) if result.best is not None else None


@pytest.fixture()
def ws(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> Path:
    """A fresh workspace (the shipped domain: alice, bob, carol, dave, ellen, each with a word)."""
    where = tmp_path / "ws"
    assert ccgdialog(["lexicon", "list", "--workspace", str(where)]) == 0
    assert ccgdialog(["kb", "list", "--workspace", str(where)]) == 0
    capsys.readouterr()
    return where


def _run(ws: Path, capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    status = ccgdialog([*argv, "--workspace", str(ws)])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


# ------------------------------------------------------------------ lexicon add: one word, one person


def test_lexicon_add_refuses_a_word_of_another_person(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `lexicon add dave bob pe` was accepted, so "dave" read as Dave or Bob. Refused with the
    owner named and the way to mean it; nothing written."""
    status, out, err = _run(ws, capsys, "lexicon", "add", "dave", "bob", "pe")
    assert status == 1 and out == ""
    assert err == (
        "ccgdialog lexicon: error: refusing 'dave' :: bob:pe: 'dave' is already a word for the person `dave` ('Dave'); "
        "one word for two people is ambiguous (the robot could not tell which one is meant): give a word of its own, "
        "or add --ambiguous if one word for both is meant\n"
    )
    assert _lines(ws, "bob") == ["bob :: bob:pe", "lab supervisor :: bob:pe"]


def test_lexicon_add_refuses_a_role_word_of_another_person(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A role's words count as the person's words: "lab supervisor" is Bob's, so not Carol's too."""
    status, _, err = _run(ws, capsys, "lexicon", "add", "lab supervisor", "carol", "pe")
    assert status == 1 and "'lab supervisor' is already a word for the person `bob` ('Bob')" in err
    assert "lab supervisor :: carol:pe" not in _lines(ws, "carol")


def test_lexicon_add_ambiguous_is_meant(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """With --ambiguous the word is written; a word no one has, and a word of another kind's entity
    ("coffee" names an item, not a person), need no flag."""
    assert _run(ws, capsys, "lexicon", "add", "dave", "bob", "pe", "--ambiguous")[:2] == (0, "added\n")
    assert "dave :: bob:pe" in _lines(ws, "bob")
    assert _run(ws, capsys, "lexicon", "add", "bobby", "bob", "pe")[:2] == (0, "added\n")
    assert _run(ws, capsys, "lexicon", "add", "latte", "coffee", "it")[:2] == (0, "added\n")


# ------------------------------------------------------------------ lexicon syntax is no word


@pytest.mark.parametrize(
    ("words", "syntax", "alone"),
    [(":: bad", "::", "bad"), ("bad :- N", ":-", "bad n"), ("bad:pe", ":", "bad pe"), ("bad # x", "#", "bad x"),
     ("bad @ 2", "@", "bad 2"), ("$0 bad", "$", "0 bad"), ("\\x bad", "\\", "x bad")],
)
def test_lexicon_add_refuses_lexicon_syntax(
    ws: Path, capsys: pytest.CaptureFixture[str], words: str, syntax: str, alone: str
) -> None:
    """Defect: `lexicon add ":: bad" dave pe` stored the word "bad" (the tokenizer dropped "::"). Words
    holding the lexicon's syntax are refused, saying which mark and what the words alone would be."""
    before = _lines(ws, "dave")
    status, _, err = _run(ws, capsys, "lexicon", "add", words, "dave", "pe")
    assert status == 1
    assert err == (
        f"ccgdialog lexicon: error: refusing {words!r}: {syntax!r} is lexicon syntax, and a word is what people say, "
        f"never a piece of a lexicon line; give the words alone, e.g. {alone!r}\n"
    )
    assert _lines(ws, "dave") == before


def test_kb_add_refuses_a_name_with_lexicon_syntax(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The same name through `kb add` is refused too, and the KB keeps no entity of it; a name with an
    apostrophe or a full stop is no syntax and is added."""
    status, _, err = _run(ws, capsys, "kb", "add", "recipient", "nate :: boss")
    assert status == 1 and "'::' is lexicon syntax" in err and len(err.splitlines()) == 1
    assert "nate_boss" not in KnowledgeBase(ws).recipients()
    assert _run(ws, capsys, "kb", "add", "recipient", "O'Neil")[0] == 0
    assert _run(ws, capsys, "kb", "add", "recipient", "Dr. Who")[0] == 0
    assert _lines(ws, "dr_who") == ["dr who :: dr_who:pe"]


# ------------------------------------------------------------------ kb rename to the same name


@pytest.mark.parametrize("spelled", ["\uff22\uff4f\uff42", "Bob", "  Bob "])
def test_kb_rename_to_the_same_name_changes_nothing(ws: Path, capsys: pytest.CaptureFixture[str], spelled: str) -> None:
    """Defect: `kb rename bob "Ｂｏｂ"` (fullwidth) said "the lexicon had no word for it", though Bob has
    the word "bob": fullwidth letters are "Bob" once normalised (NFKC), so nothing is renamed, and it says so."""
    domain = (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    status, out, _ = _run(ws, capsys, "kb", "rename", "bob", spelled)
    assert status == 0
    spelling = "" if spelled == "Bob" else f" ({spelled!r} is that name once normalised)"
    assert out == f"nothing changed: the recipient bob is already called 'Bob'{spelling}\n"
    assert (ws / "kb" / "domain.lp").read_text(encoding="utf-8") == domain
    assert _lines(ws, "bob") == ["bob :: bob:pe", "lab supervisor :: bob:pe"]


def test_kb_rename_in_capitals_keeps_the_word(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A new spelling of the same words ("BOB") is a new surface form, and the word "bob" reads it as
    before: the note says that, not that the lexicon had no word."""
    status, out, _ = _run(ws, capsys, "kb", "rename", "bob", "BOB")
    assert status == 0 and out == "renamed bob to bob (BOB); the lexicon reads 'bob' as before\n"
    assert KnowledgeBase(ws).entity("bob").surface == "BOB"
    assert _lines(ws, "bob") == ["bob :: bob:pe", "lab supervisor :: bob:pe"]


# ------------------------------------------------------------------ kb remove: people, items and rooms


def test_kb_remove_refuses_a_task(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb remove delivery` removed the task without a word, and every request with it. Refused,
    with the count of requests it makes: the shipped domain's 5 items to 5 people or 4 rooms, 5 x 9 = 45."""
    status, out, err = _run(ws, capsys, "kb", "remove", "delivery")
    assert status == 1 and out == ""
    assert err == (
        "ccgdialog kb: error: `delivery` is a task, not a person, item or room: removing it takes away every "
        "request it makes (45 of them) and the words that ask for it stay in the lexicon; to remove it all the "
        "same: ccgdialog kb remove delivery --task\n"
    )
    assert "delivery" in KnowledgeBase(ws).tasks()


def test_kb_remove_task_when_meant(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """With --task the task goes, and the note does not claim the lexicon had no word for it."""
    status, out, _ = _run(ws, capsys, "kb", "remove", "navigation", "--task")
    assert status == 0
    assert out == "removed task navigation (navigation); the words that ask for it stay in the lexicon (a task's words are its verbs)\n"
    assert KnowledgeBase(ws).tasks() == ("delivery", "guidance")


def test_kb_remove_of_a_role_identifier_says_how(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`kb remove lab_supervisor` said the role was "not defined in domain.lp but by another .lp file",
    which is false: it names the role and the command that removes it."""
    status, _, err = _run(ws, capsys, "kb", "remove", "lab_supervisor")
    assert status == 1
    assert err == ("ccgdialog kb: error: `lab_supervisor` is a role of bob ('lab supervisor'), not a person, item or "
                   "room; to take the role away: ccgdialog kb remove role bob lab_supervisor\n")
    assert [r.identifier for r in KnowledgeBase(ws).roles("bob")] == ["lab_supervisor"]


# ------------------------------------------------------------------ a second person of one name


def test_kb_add_another_is_a_workspace_check_accepts(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb add recipient --another Alice` made alice_2 with the word "alice", which read as the
    first Alice only (the second could never be meant), and `check` called the workspace broken. The
    second Alice gets the word "alice 2" of its own; "alice" stays the first one's; check says ok."""
    status, out, _ = _run(ws, capsys, "kb", "add", "recipient", "--another", "Alice")
    assert status == 0
    assert out == ("added recipient alice_2 (Alice); the lexicon knows it as 'alice 2' "
                   "('alice' stays the word of the person `alice`)\n")
    assert _lines(ws, "alice_2") == ["alice 2 :: alice_2:pe"]
    assert _lines(ws, "alice") == ["alice :: alice:pe"]
    assert _reads(ws, "bring coffee to alice 2") == "(delivery:<it,<de,ta>> coffee:it alice_2:pe)"
    assert _reads(ws, "bring coffee to alice") == "(delivery:<it,<de,ta>> coffee:it alice:pe)"
    status, out, _ = _run(ws, capsys, "check")
    assert (status, out) == (0, f"ok: the knowledge base and the lexicon of {ws} agree\n")
    assert _run(ws, capsys, "kb", "check")[0] == 0


def test_one_word_for_two_of_one_name_is_still_drift(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """What `--another` now avoids stays an error: a second Alice whose only word is "alice" (an older
    version's add, or a hand edit) is one word for two people."""
    KnowledgeBase(ws).add_entity("recipient", "Alice", another=True)  # the KB alone: no word
    assert ccgdialog(["lexicon", "add", "alice", "alice_2", "pe", "--ambiguous", "--workspace", str(ws)]) == 0
    capsys.readouterr()
    status, out, _ = _run(ws, capsys, "check")
    assert status == 1
    assert (f"error: {ws}/kb/domain.lp: the recipient `alice` ('Alice') and the recipient `alice_2` ('Alice') have one "
            "name: 'Alice' is ambiguous; rename one (ccgdialog kb rename alice_2 NEW) or remove it\n") in out


# ------------------------------------------------------------------ the operator's add wins over a live dialog


FAST = {"policy": "report", "transcript": False, "learn_words": False}


def _learning_agent(ws: Path) -> object:
    """A live dialog (in this process) that has learned the person Nate and not been confirmed."""
    from dialog.agent import Agent
    from dialog.experiments.demo import ScriptedUser

    agent = Agent(ws, seed=0, params=FAST)
    agent.start()
    user = ScriptedUser(recipient="Nate")
    for _ in range(8):
        agent.respond(user.answer(agent.pending))
        if agent.learned:
            return agent
    raise AssertionError("no name learned")


def test_kb_add_of_a_name_a_live_dialog_learned_is_kept(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Defect: `kb add recipient Nate` while a dialog had learned Nate unconfirmed was refused ("already
    known"), and when that dialog ended without a confirmation Nate was taken away: the operator's add was
    lost. Now the add marks Nate kept; the dialog's unconfirmed end leaves Nate and his word."""
    agent = _learning_agent(ws)
    assert "nate" in KnowledgeBase(ws).recipients()
    status, out, _ = _run(ws, capsys, "kb", "add", "recipient", "Nate")
    assert status == 0
    assert out == ("added recipient nate (Nate); a running dialog had learned it and nobody had confirmed it yet: "
                   "it is kept now, whatever that dialog's end\n")
    agent.respond("bye")  # type: ignore[attr-defined]
    assert agent.done and not agent.confirmed  # type: ignore[attr-defined]
    assert "nate" in KnowledgeBase(ws).recipients()
    assert _lines(ws, "nate") == ["nate :: nate:pe"]
    assert not list((ws / ".journal").glob("*-*.json"))  # the dialog's record is cleared


def test_kept_name_survives_the_recovery_of_a_killed_dialog(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The same for a dialog that dies instead (its record left for recovery): the kept mark, written after
    its change, makes recovery leave Nate."""
    import json

    from grammars import recover_workspace

    _learning_agent(ws)
    assert _run(ws, capsys, "kb", "add", "recipient", "Nate")[0] == 0
    (record,) = [p for p in (ws / ".journal").glob("*.json") if p.name != "kept.json"]
    data = json.loads(record.read_text(encoding="utf-8"))
    data["owner"]["pid"] = 2**22 + 1  # above Linux's pid limit: a process that is gone
    record.write_text(json.dumps(data), encoding="utf-8")
    found = recover_workspace(ws)
    assert found.undone == () and found.left == ("recipient:nate",)
    assert "nate" in KnowledgeBase(ws).recipients() and _lines(ws, "nate") == ["nate :: nate:pe"]


def test_kb_add_of_a_name_known_for_good_is_still_refused(ws: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """No running dialog holds Bob: `kb add recipient Bob` stays the duplicate it always was."""
    status, _, err = _run(ws, capsys, "kb", "add", "recipient", "Bob")
    assert status == 1 and "'Bob' is already known: the recipient `bob` has that name" in err


# ------------------------------------------------------------------ read-through leftovers


def test_chat_recovers_the_workspace_once(ws: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    """`ccgdialog chat` recovered the workspace twice (the command at start, then the agent it built):
    the agent now takes what the command's recovery found."""
    import io
    import sys

    import dialog.agent
    import grammars

    calls: list[Path] = []
    real = grammars.recover_workspace

    def counted(workspace: object) -> object:
        calls.append(Path(str(workspace)))
        return real(workspace)  # type: ignore[arg-type]

    monkeypatch.setattr(grammars, "recover_workspace", counted)
    monkeypatch.setattr(dialog.agent, "recover_workspace", counted)
    monkeypatch.setattr(sys, "stdin", io.StringIO("bring coffee to bob\nyes\n"))
    assert ccgdialog(["chat", "--workspace", str(ws), "--no-transcript", "--policy", "report"]) == 0
    assert "request: <delivery, coffee, bob>" in capsys.readouterr().out
    assert calls == [ws]


def test_agent_on_its_own_still_recovers(ws: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An agent built without a recovery of its caller recovers the workspace itself, as before."""
    import dialog.agent

    calls: list[object] = []
    real = dialog.agent.recover_workspace
    monkeypatch.setattr(dialog.agent, "recover_workspace", lambda w: calls.append(w) or real(w))
    dialog.agent.Agent(ws, params=FAST)
    assert calls == [ws]


@pytest.mark.parametrize(("turns", "cap", "expected"), [(0, 1, None), (4, 5, None), (5, 5, -20.0), (7, 5, -20.0)])
def test_turn_cap_penalty(turns: int, cap: int, expected: float | None) -> None:
    """The turn cap shared by the runner's and the authors' cycles: the wrong-report penalty once the
    answered turns reach the cap (and a transcript line), nothing before."""
    from dialog.experiments.metrics import turn_cap_penalty

    lines: list[str] = []
    assert turn_cap_penalty(turns, cap, -20.0, lines.append) == expected
    assert lines == ([] if expected is None else [f"turn cap {cap} reached: penalty -20.0"])


@pytest.mark.parametrize("weight", ["1e308", "11", "-10.5", "inf", "nan", "heavy"])
def test_lexicon_add_refuses_a_weight_beyond_ten(tmp_path: Path, capsys: pytest.CaptureFixture[str], weight: str) -> None:
    """A weight of 1e308 made every reading with the word score 1e308 (two such words tied every
    reading): lexicon add takes -10 .. 10 and says so; nothing is written."""
    ws = tmp_path / "ws"
    with pytest.raises(SystemExit) as stop:
        ccgdialog(["lexicon", "--workspace", str(ws), "add", "evil", "alice", "pe", "--weight", weight])
    assert stop.value.code == 2
    assert "expected a weight from -10 to 10" in capsys.readouterr().err
    assert not (ws / "lexicon" / "learned.ccg").exists() or "evil" not in (ws / "lexicon" / "learned.ccg").read_text()


def test_lexicon_add_takes_a_weight_within_ten(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ws = tmp_path / "ws"
    assert ccgdialog(["lexicon", "--workspace", str(ws), "add", "ally", "alice", "pe", "--weight", "-10"]) == 0


# ------------------------------------------------------------------ a link to nothing is no missing file


@pytest.mark.parametrize("target", ["domain.missing", "../../elsewhere/domain.lp"])
def test_a_dangling_link_for_the_kb_is_refused_and_left_alone(ws: Path, capsys: pytest.CaptureFixture[str], target: str) -> None:
    """kb/domain.lp as a symbolic link to a file that is gone: `kb list` showed the shipped domain and
    `kb add` wrote a fresh file over the link, so the people learned were lost for good. Both now
    refuse in one line, and the link stays as it was."""
    assert _run(ws, capsys, "kb", "add", "recipient", "Nate")[0] == 0
    entities = ws / "kb" / "domain.lp"
    entities.unlink()
    entities.symlink_to(target)
    for argv in (("kb", "list"), ("kb", "add", "recipient", "Zora")):
        status, out, err = _run(ws, capsys, *argv)
        assert status == 1 and out == ""
        assert err.strip() == (f"ccgdialog kb: error: {entities}: a symbolic link to a file that does not exist; "
                               "restore that file or replace the link with the program file")
        assert "elsewhere" not in err
    assert entities.is_symlink() and os.readlink(entities) == target
