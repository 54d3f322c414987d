"""A name is checked before it is kept: in the KB, by ``kb add``, and by the lexicon writer.

Tables of refused inputs with the message fragment each must produce, one row per mistake.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import grammars
from dialog.cli import main
from kb import DuplicateNameError, KBError, KnowledgeBase, UnsafeNameError, is_refused_name
from kb.names import not_names
from lexicon.errors import LexiconWriteError
from lexicon.writer import add_entry, add_lexeme

# (what a person said at the name prompt, fragment of the reason)
NOT_NAMES = [
    ("yes", "a yes or no"),
    ("No.", "a yes or no"),
    ("yes please", "a yes or no"),
    ("okay", "a yes or no"),
    ("um", "filler"),
    ("uh...", "filler"),
    ("I don't know", "refusal to answer"),
    ("i dont know", "refusal to answer"),
    ("I don\u2019t know.", "refusal to answer"),
    ("no idea", "refusal to answer"),
    ("nobody", "refusal to answer"),
    ("never mind", "refusal to answer"),
    ("hello", "greeting"),
    ("Good morning!", "greeting"),
    ("bye", "farewell"),
    ("thank you", "farewell"),
    ("to", "I use in requests to join"),
    ("a", "I use in requests to join"),
    ("the", "I use in requests to join"),
    ("to the", "I use in requests to join"),
    ("me", "I use in requests to join"),
    ("bring", "I use in requests for what to do"),
    ("please", "I use in requests for what to do"),
]

# Names that must stay possible: the shipped entities and ordinary names near the refused words.
NAMES = ["Nate", "Mary Ann", "Bob", "coffee", "conference room", "Will", "Yessica", "Tobias", "Noah", "Hi-Fi speaker"]


@pytest.mark.parametrize(("text", "fragment"), NOT_NAMES)
def test_is_refused_name_gives_the_reason(text: str, fragment: str) -> None:
    """Each phrase people say instead of a name is refused, and the reason names what it is."""
    reason = is_refused_name(text)
    assert reason is not None and fragment in reason and "not a name" in reason


@pytest.mark.parametrize("text", NAMES)
def test_ordinary_names_pass(text: str) -> None:
    """A real name, even one that starts like a refused word, passes."""
    assert is_refused_name(text) is None


def test_every_shipped_entity_name_passes() -> None:
    """No name of the shipped domain is on the list (the list never refuses what the robot knows)."""
    for entity in KnowledgeBase.in_memory().entities():
        assert is_refused_name(entity.surface, entity.kind) is None, entity


def test_a_task_may_be_named_by_a_verb() -> None:
    """The words of a request may name a task ("fetch"), but not a person or item."""
    assert is_refused_name("Fetch", "task") is None
    assert "I use in requests for what to do" in (is_refused_name("Fetch", "recipient") or "")
    assert is_refused_name("bye", "task") is not None


def test_the_list_is_package_data_with_reasons() -> None:
    """not_names.txt ships in grammars/default and every phrase has a reason."""
    text = grammars.domain_file("not_names.txt")
    assert "[a greeting]" in text
    table = not_names()
    assert {"yes", "no", "bye", "to", "please", "i dont know"} <= set(table)
    assert all(reason for reason, _ in table.values())


@pytest.mark.parametrize(("text", "fragment"), NOT_NAMES)
def test_add_entity_refuses_what_is_no_name(text: str, fragment: str) -> None:
    """KnowledgeBase.add_entity raises UnsafeNameError with the reason; the KB is unchanged."""
    kb = KnowledgeBase.in_memory()
    before = kb.answer_set()
    with pytest.raises(UnsafeNameError, match=fragment):
        kb.add_entity("recipient", text)
    assert kb.answer_set() == before


def test_rename_and_role_refuse_what_is_no_name() -> None:
    """A rename to "yes" and a role called "please" are refused like a new name."""
    kb = KnowledgeBase.in_memory()
    kb.add_entity("recipient", "Nate")
    with pytest.raises(UnsafeNameError, match="a yes or no"):
        kb.rename_entity("nate", "yes")
    with pytest.raises(UnsafeNameError, match="I use in requests for what to do"):
        kb.add_role("bob", "please")
    assert kb.surface("nate") == "Nate" and not kb.roles("bob")[1:]


def test_a_known_name_is_refused_unless_another_is_asked_for() -> None:
    """A second "Nate" (any case, any kind) says who has the name; another=True makes nate_2."""
    kb = KnowledgeBase.in_memory()
    kb.add_entity("recipient", "Nate")
    for kind, text in [("recipient", "Nate"), ("recipient", "NATE"), ("item", "nate"), ("recipient", "Alice")]:
        with pytest.raises(DuplicateNameError, match="already known") as info:
            kb.add_entity(kind, text)
        assert isinstance(info.value, KBError) and info.value.existing in ("nate", "alice")
    assert kb.add_entity("recipient", "Nate", another=True).identifier == "nate_2"


@pytest.mark.parametrize(
    ("argv", "status", "fragment"),
    [
        (["recipient", "yes"], 1, "a yes or no"),
        (["recipient", "i don't know"], 1, "refusal to answer"),
        (["recipient", "bye"], 1, "farewell"),
        (["recipient", "Alice"], 1, "already known: the recipient `alice`"),
        (["recipient", "Alice", "--another"], 0, ""),
        (["task", "fetch"], 0, ""),
    ],
)
def test_kb_add_command(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], status: int, fragment: str) -> None:
    """`ccgdialog kb add` refuses with the reason (exit 1) or adds (exit 0; --another for a second Alice)."""
    assert main(["kb", "add", *argv, "--workspace", str(tmp_path / "ws")]) == status
    captured = capsys.readouterr()
    assert fragment in captured.err and "Traceback" not in captured.err
    if status == 0:
        assert "added" in captured.out


# --------------------------------------------------------------------------- the lexicon writer


def _lexicon(tmp_path: Path) -> Path:
    d = tmp_path / "lex"
    d.mkdir()
    (d / "types.txt").write_text("pe < e\nit < e\n")
    (d / "lexicon.ccg").write_text(
        "template np(pe) :- NP : (lambda $0:pe $0)\ntemplate np(it) :- NP : (lambda $0:it $0)\n"
        "alice :: alice:pe\ncoffee :: coffee:it\n"
    )
    return d


# (words, constant, type, fragment)
BAD_LEXEMES = [
    ("nate", "alice", "it", "the lexicon already has alice:pe"),
    ("java", "coffee", "pe", "the lexicon already has coffee:it"),
    ("not", "not", "pe", "reserved"),
    ("nobody", "none", "it", "reserved"),
]


@pytest.mark.parametrize(("words", "constant", "type_name", "fragment"), BAD_LEXEMES)
def test_add_lexeme_refuses(tmp_path: Path, words: str, constant: str, type_name: str, fragment: str) -> None:
    """A constant with another type, and a reserved constant, are refused naming both; nothing is written."""
    d = _lexicon(tmp_path)
    before = (d / "lexicon.ccg").read_text()
    with pytest.raises(LexiconWriteError, match=fragment):
        add_lexeme(d, words, constant, type_name)
    assert (d / "lexicon.ccg").read_text() == before


def test_add_lexeme_same_type_is_fine(tmp_path: Path) -> None:
    """Another word for a constant of the same type is added (one constant, one type, many words)."""
    d = _lexicon(tmp_path)
    assert add_lexeme(d, "ali", "alice", "pe")
    assert "ali :: alice:pe" in (d / "lexicon.ccg").read_text()


@pytest.mark.parametrize(
    ("semantics", "fragment"),
    [("alice:it", "the lexicon already has alice:pe"), ("not:pe", "reserved")],
)
def test_add_entry_refuses(tmp_path: Path, semantics: str, fragment: str) -> None:
    """add_entry checks the constants of its meaning the same way."""
    d = _lexicon(tmp_path)
    before = (d / "lexicon.ccg").read_text()
    with pytest.raises(LexiconWriteError, match=fragment):
        add_entry(d, "someone", "NP", semantics)
    assert (d / "lexicon.ccg").read_text() == before


# --------------------------------------------------------------------------- locks and temporary files


def test_file_lock_refuses_a_symlink(tmp_path: Path) -> None:
    """A symbolic link planted as a lock is not followed: FileLockError, and its target is never created."""
    lock = tmp_path / ".lock"
    target = tmp_path / "target"
    lock.symlink_to(target)
    with pytest.raises(grammars.FileLockError, match="symbolic link"):
        with grammars.file_lock(lock, timeout=1):
            pass
    assert not target.exists()
    assert isinstance(grammars.FileLockError(1, "x"), OSError)


def test_atomic_write_leaves_no_temporary_file_on_failure(tmp_path: Path) -> None:
    """A write that fails (the target is a directory) raises and leaves nothing behind."""
    target = tmp_path / "here"
    target.mkdir()
    with pytest.raises(OSError):
        grammars.atomic_write(target, "text")
    assert os.listdir(tmp_path) == ["here"] and os.listdir(target) == []


def test_atomic_write_cleans_up_when_interrupted(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """An interrupt during the write (fsync here) removes the temporary file and keeps the old content."""
    target = tmp_path / "file.txt"
    target.write_text("old")

    def boom(_fd: int) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(KeyboardInterrupt):
        grammars.atomic_write(target, "new")
    monkeypatch.undo()
    assert target.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["file.txt"]


def test_start_up_repair_gives_no_word_to_a_name_that_is_no_name(tmp_path: Path) -> None:
    """KB entities named "to", "a", "bring" (written into domain.lp by hand) get no person lexeme
    when the agent starts; a real wordless person does."""
    from dialog.agent import Agent
    from kb import KnowledgeBase
    from lexicon import workspace_lexicon

    ws = tmp_path / "ws"
    KnowledgeBase(ws)
    domain = ws / "kb" / "domain.lp"
    domain.write_text(
        domain.read_text()
        + 'recipient(to). name(to, "to").\nrecipient(a). name(a, "a").\n'
        + 'recipient(bring). name(bring, "bring").\nrecipient(zoe). name(zoe, "Zoe").\n'
    )
    Agent(ws, params={"policy": "report"})
    people = {c.name for lx in workspace_lexicon(ws).lexemes for c in lx.constants}
    assert "zoe" in people and not {"to", "a", "bring"} & people


@pytest.mark.parametrize(
    ("answer", "learned"),
    [
        ("i don't know how to spell it", None),
        ("sorry, i'm not sure how you write that", None),
        ("no idea, sorry", None),
        ("i dont know how you spell it, Takeshi", "Takeshi"),
        ("i forgot, it is takeshi", "Takeshi"),
        ("Takeshi", "Takeshi"),
    ],
)
def test_not_knowing_the_name_in_a_longer_answer(tmp_path, answer, learned):
    """An answer that opens by not knowing the name ("i don't know how to spell it") is "i don't know",
    not a name ("spell" was learned as a person): unless another part of it gives the name."""
    from dialog.agent import Agent
    from dialog.manager import Augment

    agent = Agent(tmp_path / "ws", params={"transcript": False, "policy": "report"})
    agent.start()
    agent.respond("bring a coffee to takeshi")
    for line in ("it is for takeshi", "bring coffee to takeshi"):
        if isinstance(agent.pending, Augment):
            break
        agent.respond(line)
    assert isinstance(agent.pending, Augment) and agent.pending.kind == "recipient"
    response = agent.respond(answer)
    if learned is None:
        assert agent.learned == [] and "That is all right" in response.text
    else:
        assert [l.surface for l in agent.learned] == [learned]
