"""One growth rule: a name added to the KB by any door is a word of the lexicon too.

``ccgdialog kb add recipient Zoe`` and :func:`dialog.add_entity` / :func:`dialog.open_kb`
write the KB entity and its lexeme together; a lexeme the lexicon refuses takes the
entity back; the agent's start-up gives a word to an entity added with a plain
:class:`kb.KnowledgeBase`.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import dialog
import lexicon
from dialog.cli import main
from kb import KnowledgeBase


def _reading(workspace: Path, text: str) -> str:
    grammar = lexicon.workspace_lexicon(workspace)
    result = grammar.parser().parse(text)
    return str(lexicon.read_meaning(result.best.semantics)) if result.best is not None else "no parse"


def test_kb_add_command_teaches_the_parser(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`ccgdialog kb add recipient Zoe` -> the workspace parser reads "bring coffee to zoe" as <delivery, coffee, zoe>."""
    ws = tmp_path / "ws"
    assert _reading(ws, "bring coffee to zoe") != "<delivery, coffee, zoe>"
    assert main(["kb", "add", "recipient", "Zoe", "--workspace", str(ws)]) == 0
    assert "the lexicon knows its name" in capsys.readouterr().out
    assert _reading(ws, "bring coffee to zoe") == "<delivery, coffee, zoe>"
    assert "zoe" in KnowledgeBase(ws).recipients()


def test_kb_add_item_and_room_write_their_words(tmp_path: Path) -> None:
    """An item and a room get lexemes of their own types (it, ro)."""
    ws = tmp_path / "ws"
    assert main(["kb", "add", "item", "green tea", "--workspace", str(ws)]) == 0
    assert main(["kb", "add", "room", "lab 3", "--workspace", str(ws)]) == 0
    grammar = lexicon.workspace_lexicon(ws)
    lexemes = {(tuple(lx.words), str(c)) for lx in grammar.lexemes for c in lx.constants}
    assert (("green", "tea"), "green_tea:it") in lexemes
    assert (("lab", "3"), "lab_3:ro") in lexemes
    assert _reading(ws, "bring green tea to alice") == "<delivery, green_tea, alice>"


def test_the_python_door_writes_both(tmp_path: Path) -> None:
    """dialog.add_entity and dialog.open_kb(...).add_entity write the KB entity and its lexeme."""
    ws = tmp_path / "ws"
    zoe = dialog.add_entity(ws, "recipient", "Zoe")
    assert (zoe.identifier, zoe.surface) == ("zoe", "Zoe")
    kb = dialog.open_kb(ws)
    kb.add_entity("recipient", "Quentin")
    assert _reading(ws, "bring coffee to zoe") == "<delivery, coffee, zoe>"
    assert _reading(ws, "take the apple to quentin") == "<delivery, apple, quentin>"


def test_a_refused_word_takes_the_entity_back(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """When the lexicon refuses the lexeme, the KB does not keep the entity (never one without the other)."""
    ws = tmp_path / "ws"
    import dialog.growth as growth

    def refuse(workspace: object, entity: object, kb: object = None) -> bool:
        raise lexicon.LexiconWriteError("refused for the test")

    monkeypatch.setattr(growth, "write_entity_word", refuse)
    with pytest.raises(lexicon.LexiconWriteError):
        dialog.add_entity(ws, "recipient", "Zoe")
    assert "zoe" not in KnowledgeBase(ws).recipients()


def test_a_plain_kb_add_gets_its_word_at_agent_start(tmp_path: Path) -> None:
    """A person added through kb.KnowledgeBase alone (no lexicon) is given its word when an agent starts."""
    ws = tmp_path / "ws"
    KnowledgeBase(ws).add_entity("recipient", "Wilhelmina")
    assert _reading(ws, "bring coffee to wilhelmina") != "<delivery, coffee, wilhelmina>"
    from dialog.growth import give_words_to_entities

    kb = KnowledgeBase(ws)
    assert give_words_to_entities(ws, kb) == ("wilhelmina",)
    assert give_words_to_entities(ws, kb) == ()
    assert _reading(ws, "bring coffee to wilhelmina") == "<delivery, coffee, wilhelmina>"
