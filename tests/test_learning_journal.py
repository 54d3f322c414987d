"""The learning journal (grammars.Journal, grammars.recover_workspace): what a dialog learned and
nobody confirmed is taken back after the dialog's process died, whatever point it died at."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

import grammars
from grammars import JOURNAL_DIR, Journal, Undo, recover_workspace
from kb import entity_undo

NATE_LINE = 'recipient(nate). name(nate, "Nate").'
LEXEME = 'nate :- NP : nate:pe'


def _workspace(tmp_path: Path) -> Path:
    ws = tmp_path / "ws"
    (ws / "kb").mkdir(parents=True)
    (ws / "lexicon").mkdir()
    (ws / "kb" / "domain.lp").write_text(f'% header\nrecipient(bob). name(bob, "Bob").\n{NATE_LINE}\n', encoding="utf-8")
    (ws / "lexicon" / "learned.ccg").write_text(f"bob :- NP : bob:pe\n{LEXEME}\n", encoding="utf-8")
    return ws


def _steps() -> list[Undo]:
    return [entity_undo("recipient", "Nate"), Undo("lexicon/learned.ccg", "lexicon/.lock", line=LEXEME)]


def _dead_pid() -> int:
    """The pid of a process that has ended (and was reaped)."""
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def _orphan(journal: Journal, pid: int) -> None:
    """Rewrite ``journal``'s file as if the process ``pid`` had written it."""
    data = json.loads(journal.path.read_text(encoding="utf-8"))
    data["owner"]["pid"] = pid
    data["owner"]["start"] = None
    journal.path.write_text(json.dumps(data), encoding="utf-8")


def test_a_dead_dialogs_pending_name_is_taken_back_from_kb_and_lexicon(tmp_path: Path) -> None:
    """Both lines of a name whose dialog's process is gone are removed; the other lines stay."""
    ws = _workspace(tmp_path)
    journal = Journal(ws, label="dialog")
    journal.pending("recipient:nate", _steps())
    pid = _dead_pid()
    _orphan(journal, pid)
    found = recover_workspace(ws)
    assert [key for _, _, key in found.undone] == ["recipient:nate"]
    assert (ws / "kb" / "domain.lp").read_text(encoding="utf-8") == '% header\nrecipient(bob). name(bob, "Bob").\n'
    assert (ws / "lexicon" / "learned.ccg").read_text(encoding="utf-8") == "bob :- NP : bob:pe\n"
    assert not journal.path.exists()
    assert found.lines() == (f"a dialog (pid {pid}) ended without a confirmation: took back nate",)


def test_a_live_dialogs_pending_name_is_left(tmp_path: Path) -> None:
    """This process is alive: its record and its lines are left for it to settle."""
    ws = _workspace(tmp_path)
    journal = Journal(ws)
    journal.pending("recipient:nate", _steps())
    assert recover_workspace(ws).undone == ()
    assert NATE_LINE in (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    assert journal.path.exists()


def test_a_reused_pid_does_not_keep_a_dead_dialogs_record(tmp_path: Path) -> None:
    """A record whose pid now belongs to another process (a different start time) is a dead one's."""
    ws = _workspace(tmp_path)
    journal = Journal(ws)
    journal.pending("recipient:nate", _steps())
    data = json.loads(journal.path.read_text(encoding="utf-8"))
    if data["owner"]["start"] is None:
        pytest.skip("no process start times on this system")
    data["owner"]["start"] = str(int(data["owner"]["start"]) + 1)
    journal.path.write_text(json.dumps(data), encoding="utf-8")
    assert [key for _, _, key in recover_workspace(ws).undone] == ["recipient:nate"]


def test_a_name_a_live_dialog_holds_is_undone_only_after_that_dialog_ends(tmp_path: Path) -> None:
    """A dead dialog's name that a live dialog took over stays while the live one holds it; once it
    lets go without confirming, the next recovery takes the name back."""
    ws = _workspace(tmp_path)
    dead = Journal(ws)
    dead.pending("recipient:nate", _steps())
    _orphan(dead, _dead_pid())
    live = Journal(ws)
    live.hold("recipient:nate")
    found = recover_workspace(ws)
    assert found.undone == () and found.left == ("recipient:nate",)
    assert NATE_LINE in (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    live.settle("recipient:nate")
    assert [key for _, _, key in recover_workspace(ws).undone] == ["recipient:nate"]
    assert NATE_LINE not in (ws / "kb" / "domain.lp").read_text(encoding="utf-8")


def test_a_name_confirmed_after_the_dead_dialog_recorded_it_stays(tmp_path: Path) -> None:
    """Another dialog confirmed the name: the dead one's record is dropped and the lines stay."""
    ws = _workspace(tmp_path)
    dead = Journal(ws)
    dead.pending("recipient:nate", _steps())
    _orphan(dead, _dead_pid())
    other = Journal(ws)
    other.hold("recipient:nate")
    other.keep("recipient:nate")
    found = recover_workspace(ws)
    assert found.undone == ()
    assert NATE_LINE in (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    assert list((ws / JOURNAL_DIR).glob("*.json")) == []  # records gone, the kept mark trimmed


def test_a_mark_older_than_the_change_does_not_keep_it(tmp_path: Path) -> None:
    """Nate confirmed once, later removed and learned again by a dialog that died: taken back."""
    ws = _workspace(tmp_path)
    Journal(ws).keep("recipient:nate")
    dead = Journal(ws)
    dead.pending("recipient:nate", _steps())
    _orphan(dead, _dead_pid())
    assert [key for _, _, key in recover_workspace(ws).undone] == ["recipient:nate"]


def test_undo_is_idempotent_and_touches_only_the_matching_line(tmp_path: Path) -> None:
    """Undoing a name whose lines are gone already changes nothing; "Nate" does not match "Nathan"."""
    ws = _workspace(tmp_path)
    (ws / "kb" / "domain.lp").write_text('recipient(nathan). name(nathan, "Nathan").\n', encoding="utf-8")
    assert entity_undo("recipient", "Nate").apply(ws) is False
    assert entity_undo("item", "Nathan").apply(ws) is False  # the kind counts
    assert entity_undo("recipient", "Nathan").apply(ws) is True
    assert (ws / "kb" / "domain.lp").read_text(encoding="utf-8") == ""


def test_the_kb_undo_matches_whatever_identifier_the_name_got(tmp_path: Path) -> None:
    """The journal is written before the KB picks the identifier: the step matches nate_2 too."""
    step = entity_undo("recipient", "Nate")
    assert step.matches('recipient(nate_2). name(nate_2, "Nate").')
    assert not step.matches('recipient(nate). name(bob, "Nate").')
    assert entity_undo("recipient", 'Al "x').matches('recipient(al_x). name(al_x, "Al \\"x").')


def test_unreadable_records_and_stale_temporary_files_are_removed(tmp_path: Path) -> None:
    """A half-written journal file (not JSON) and the temporary files of interrupted writes go."""
    ws = _workspace(tmp_path)
    (ws / JOURNAL_DIR).mkdir()
    (ws / JOURNAL_DIR / "123-abc.json").write_text("{not json", encoding="utf-8")
    dead = _dead_pid()
    (ws / "kb" / f".domain.lp.{dead}.x1ab_9.tmp").write_text("half", encoding="utf-8")
    (ws / "lexicon" / f".learned.ccg.{dead}.x2.tmp").write_text("half", encoding="utf-8")
    (ws / "transcripts").mkdir()
    (ws / "transcripts" / f".t.jsonl.{dead}.x3.tmp").write_text("half", encoding="utf-8")
    live = ws / "transcripts" / f".u.jsonl.{os.getpid()}.x4.tmp"  # a write in progress in a live process
    live.write_text("half", encoding="utf-8")
    old = ws / "transcripts" / ".v.jsonl.x5.tmp"  # no pid: removed only once an hour old
    old.write_text("half", encoding="utf-8")
    os.utime(old, (0, 0))
    found = recover_workspace(ws)
    assert found.unreadable == ("123-abc.json",)
    assert sorted(found.temporary) == [f"kb/.domain.lp.{dead}.x1ab_9.tmp", f"lexicon/.learned.ccg.{dead}.x2.tmp",
                                       f"transcripts/.t.jsonl.{dead}.x3.tmp", "transcripts/.v.jsonl.x5.tmp"]
    assert list(ws.rglob("*.tmp")) == [live]


def test_an_undo_names_a_file_inside_the_workspace() -> None:
    """A journal record cannot point an undo outside the workspace."""
    with pytest.raises(ValueError, match="inside the workspace"):
        Undo("../elsewhere.lp", "kb/.lock", line="x")
    with pytest.raises(ValueError, match="inside the workspace"):
        Undo("/etc/passwd", "kb/.lock", line="x")
    with pytest.raises(ValueError, match="exactly one"):
        Undo("kb/domain.lp", "kb/.lock")


def test_a_missing_workspace_has_nothing_to_recover(tmp_path: Path) -> None:
    assert recover_workspace(tmp_path / "none") == grammars.Recovery()


def test_crash_point_does_nothing_unless_named() -> None:
    """Only the point the environment names kills the process."""
    code = "import grammars; grammars.crash_point('a'); print('alive')"
    env = {**os.environ, "CCGDIALOG_CRASH_AT": "b"}
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout == "alive\n"
    env["CCGDIALOG_CRASH_AT"] = "a"
    assert subprocess.run([sys.executable, "-c", code], env=env, capture_output=True).returncode == -9


def test_a_journal_that_is_a_symbolic_link_is_refused(tmp_path: Path) -> None:
    """A planted .journal link would send the dialog's records out of the workspace: refused, nothing written there."""
    ws = _workspace(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (ws / JOURNAL_DIR).symlink_to(elsewhere)
    with pytest.raises(OSError, match="symbolic link"):
        Journal(ws).pending("recipient:nate", _steps())
    assert list(elsewhere.iterdir()) == []
    assert recover_workspace(ws).undone == ()


def test_two_dialogs_that_learn_one_name_and_both_end_unconfirmed_leave_no_word(tmp_path: Path) -> None:
    """Two dialogs of one service learn Priya (the second takes the first's entity over); both say
    bye. The KB entity and the word go, together (the word had been left behind: the dialog that
    undid the entity had not written the word, and the one that had let it go to the other)."""
    from dialog.agent import Agent
    from lexicon.grammar import workspace_lexicon

    ws = tmp_path / "ws"
    agents: list[Agent] = []

    def holds(me: int):
        return lambda learned: any(x.identifier == learned.identifier for i, a in enumerate(agents) if i != me and not a.done
                                   for x in a.learned)

    agents += [Agent(ws, seed=0, params={"policy": "report"}, keep_learned=holds(0)),
               Agent(ws, seed=1, params={"policy": "report"}, keep_learned=holds(1))]
    a, b = agents
    a.start(), b.start()
    a.respond("bring a coffee to priya")
    b.respond("bring a coke to priya")
    assert "now I know Priya" in a.respond("Priya").text
    assert "now I know Priya" in b.respond("Priya").text
    a.respond("bye")
    b.respond("bye")
    assert "priya" not in (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    assert not [lx for lx in workspace_lexicon(ws).lexemes if "priya" in lx.words]


def test_a_name_removed_after_the_dead_dialog_recorded_it_is_left(tmp_path: Path) -> None:
    """An operator removed the name after the dialog recorded it (and may have added it again since):
    what is there under the name is the operator's, so recovery leaves it, and trims the mark."""
    ws = _workspace(tmp_path)
    dead = Journal(ws)
    dead.pending("recipient:nate", _steps())
    _orphan(dead, _dead_pid())
    assert grammars.remove_name(ws, "recipient:nate") is None  # no mark before
    found = recover_workspace(ws)
    assert found.undone == () and found.left == ("recipient:nate",)
    assert NATE_LINE in (ws / "kb" / "domain.lp").read_text(encoding="utf-8")
    assert list((ws / JOURNAL_DIR).glob("*.json")) == []


def test_a_removal_older_than_the_change_does_not_keep_it(tmp_path: Path) -> None:
    """Nate removed once, later learned again by a dialog that died: the old mark is no decision about
    the new change, which is taken back."""
    ws = _workspace(tmp_path)
    grammars.remove_name(ws, "recipient:nate")
    dead = Journal(ws)
    dead.pending("recipient:nate", _steps())
    _orphan(dead, _dead_pid())
    assert [key for _, _, key in recover_workspace(ws).undone] == ["recipient:nate"]


def test_removed_since_and_restore(tmp_path: Path) -> None:
    """removed_since is true only for a mark written after the change; restore_removed puts the old mark
    back (a refused removal leaves the journal as it was)."""
    ws = _workspace(tmp_path)
    journal = Journal(ws)
    journal.pending("recipient:nate", _steps())
    assert not journal.removed_since("recipient:nate") and not journal.removed_since(None)
    previous = grammars.remove_name(ws, "recipient:nate")
    assert journal.removed_since("recipient:nate") and not journal.kept_since("recipient:nate")
    grammars.restore_removed(ws, "recipient:nate", previous)
    assert not journal.removed_since("recipient:nate")
    assert not (ws / JOURNAL_DIR / "removed.json").exists()


def test_held_keys_ignore_the_operators_marks(tmp_path: Path) -> None:
    """A live dialog's name kept or removed by an operator is no longer unconfirmed, but the dialog still
    holds it (held_keys), until it settles it."""
    ws = _workspace(tmp_path)
    journal = Journal(ws)
    journal.pending("recipient:nate", _steps())
    journal.hold("item:latte")
    assert grammars.unconfirmed_keys(ws) == grammars.held_keys(ws) == {"recipient:nate", "item:latte"}
    grammars.keep_name(ws, "recipient:nate")
    grammars.remove_name(ws, "item:latte")
    assert grammars.unconfirmed_keys(ws) == frozenset()
    assert grammars.held_keys(ws) == {"recipient:nate", "item:latte"}
    journal.close()
    assert grammars.held_keys(ws) == frozenset()
