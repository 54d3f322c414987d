"""Errors a person can act on: malformed files with path:line:col, broken constraints named, changes not kept."""

from __future__ import annotations

from pathlib import Path

import pytest

import grammars
from kb import KBError, KBSyntaxError, KnowledgeBase, NotEditableError, UnsatisfiableError

# (file name, text, line, column, message fragment): positions worked out by hand from the text.
SYNTAX_ERRORS = [
    ("bad.lp", "item(x.\n", 1, 7, "syntax error, unexpected ."),
    ("third.lp", "a.\nb.\n  c(:- d.\n", 3, 5, "unexpected :-"),
    ("unsafe.lp", "p(X) :- q.\n", 1, 1, "unsafe variables"),
    ("unsafe2.lp", "% a comment\nok.\n  r(Y) :- item(X).\n", 3, 3, "unsafe variables"),
    ("quote.lp", 'name(x, "open).\n', 1, 9, 'lexer error, unexpected "'),
    ("domain.lp", "item(coffee). name(coffee, \"coffee\").\n  item(x) :- y.\n", 2, 3, "one entity per line"),
    ("domain.lp", "item(coffee).\nrecipient(coffee).\n", 2, 11, "already defined on line 1"),
    ("domain.lp", 'item(tea). name(cup, "tea").\n', 1, 17, "name/2 names `cup`"),
]


@pytest.mark.parametrize(("name", "text", "line", "column", "fragment"), SYNTAX_ERRORS)
def test_syntax_error_table(tmp_path: Path, name: str, text: str, line: int, column: int, fragment: str) -> None:
    """A malformed .lp file raises KBSyntaxError at path:line:col with the message, the source line and a caret."""
    KnowledgeBase(tmp_path)
    (tmp_path / "kb" / name).write_text(text, encoding="utf-8")
    with pytest.raises(KBSyntaxError) as caught:
        KnowledgeBase(tmp_path)
    error = caught.value
    assert isinstance(error, ValueError)
    path = str(tmp_path / "kb" / name)
    assert (error.path, error.line, error.column) == (path, line, column)
    assert fragment in error.message
    rendered = str(error).split("\n")
    assert rendered[0].startswith(f"{path}:{line}:{column}: ")
    source_line = text.split("\n")[line - 1]
    assert rendered[1] == "    " + source_line
    assert rendered[2] == "    " + " " * (column - 1) + "^"


def _texts(**extra: str) -> dict[str, str]:
    texts = grammars.domain_files(".lp")
    texts.update({f"{k}.lp": v for k, v in extra.items()})
    return texts


def test_unsatisfiable_program_names_the_constraint() -> None:
    """A constraint broken by existing facts makes loading fail with the constraint's place and text."""
    with pytest.raises(UnsatisfiableError) as caught:
        KnowledgeBase.in_memory(_texts(rules="% no coffee here\n:- item(coffee).\n"))
    (violation,) = caught.value.violations
    assert (violation.path, violation.line, violation.column) == ("<memory>/rules.lp", 2, 1)
    assert violation.text == ":- item(coffee)."
    assert "<memory>/rules.lp:2:1: integrity constraint `:- item(coffee).` is violated" in str(caught.value)


def test_no_answer_set_without_constraint() -> None:
    """A program without answer sets for another reason says so instead of naming a constraint."""
    with pytest.raises(UnsatisfiableError, match="not because of an integrity constraint") as caught:
        KnowledgeBase.in_memory(_texts(loop="paradox :- not paradox.\n"))
    assert caught.value.violations == ()


@pytest.mark.parametrize(
    ("rule", "kind", "name", "instance"),
    [
        # a simple constraint: the incremental step itself finds the violation
        (':- recipient(X), name(X, "Voldemort").', "recipient", "Voldemort", (("X", "voldemort"),)),
        # an aggregate: not delta-safe, the full reload finds it
        (":- #count { I : item(I) } > 5.", "item", "tea", ()),
        # the shipped constraint: one identifier, one kind (a user fact makes `tea` a room)
        ("room(tea).", "item", "Tea", None),
    ],
)
def test_addition_breaking_a_constraint_is_not_kept(tmp_path: Path, rule: str, kind: str, name: str, instance) -> None:
    """An addition that breaks an integrity constraint raises UnsatisfiableError, and the files stay as they were."""
    kb = KnowledgeBase(tmp_path)
    (tmp_path / "kb" / "rules.lp").write_text(rule + "\n", encoding="utf-8")
    kb.reload()
    entity_file = tmp_path / "kb" / "domain.lp"
    before_bytes = entity_file.read_bytes()
    before = kb.answer_set()
    if instance is None:
        # `tea` is taken by the user's room fact, so the new item is tea_2 and nothing breaks
        assert kb.add_entity(kind, name).identifier == "tea_2"
        return
    with pytest.raises(UnsatisfiableError) as caught:
        kb.add_entity(kind, name)
    (violation,) = caught.value.violations
    assert violation.path == str(tmp_path / "kb" / "rules.lp") and violation.line == 1
    assert violation.text == rule
    assert violation.instance == instance
    assert entity_file.read_bytes() == before_bytes
    assert kb.answer_set() == before
    assert KnowledgeBase(tmp_path) == kb
    kb.add_entity("room", "Attic")  # the KB still works after the refused change
    assert "attic" in KnowledgeBase(tmp_path).rooms()


def test_user_file_entities_are_not_editable(tmp_path: Path) -> None:
    """An entity defined by a user file cannot be removed through the KB; the error says where to edit."""
    kb = KnowledgeBase(tmp_path)
    (tmp_path / "kb" / "more.lp").write_text("item(tea).\n", encoding="utf-8")
    kb.reload()
    with pytest.raises(NotEditableError, match="another .lp file"):
        kb.remove_entity("tea")
    assert isinstance(NotEditableError("x"), KBError)
