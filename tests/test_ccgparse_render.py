"""Rendering: CCG derivation layout, chart text, JSON, Graphviz DOT."""

from __future__ import annotations

import json

from ccgparse import (
    LexicalEntry,
    Parser,
    TypeHierarchy,
    chart_text,
    derivation_dot,
    derivation_text,
    parse_category,
    parse_term,
    result_json,
)

LEX = [
    LexicalEntry(("alice",), parse_category("NP"), parse_term("alice:pe"), origin="t.ccg:1"),
    LexicalEntry(("coffee",), parse_category("NP"), parse_term("coffee:it"), origin="t.ccg:2"),
    LexicalEntry(
        ("likes",),
        parse_category("(S\\NP)/NP"),
        parse_term("(lambda $0:it (lambda $1:pe (like:<it,<pe,t>> $0 $1)))"),
        origin="t.ccg:3",
    ),
]
P = Parser(LEX, TypeHierarchy())


def test_derivation_layout_matches_hand_drawn() -> None:
    """'alice likes coffee': columns as wide as word or category + 2, one underline per
    combination ending in its mark, the result category under it."""
    r = P.parse("alice likes coffee")
    expected = "\n".join(
        [
            "alice  likes      coffee",
            "NP     (S\\NP)/NP  NP",
            " " * 7 + "-" * 17 + ">",
            " " * 7 + "S\\NP",
            "-" * 24 + "<",
            "S",
        ]
    )
    assert derivation_text(r.best.derivation) == expected


def test_skipped_tokens_get_a_marked_column() -> None:
    """With the token list, an unknown word shows as a column marked (skip)."""
    r = P.parse("alice likes hot coffee")
    text = derivation_text(r.best.derivation, r.tokens, semantics=True)
    lines = text.splitlines()
    assert lines[0].split() == ["alice", "likes", "hot", "coffee"]
    assert "(skip)" in lines[1]
    assert lines[-1] == "(like:<it,<pe,t>> coffee:it alice:pe)"


def test_chart_text_lists_cells_edges_and_origins() -> None:
    """The chart listing names every cell, the entry origin of lexical edges and the
    combinator with child edge ids of the others."""
    r = P.parse("alice likes coffee")
    text = chart_text(r.chart)
    for span in ("[0,1) 'alice'", "[1,3) 'likes coffee'", "[0,3) 'alice likes coffee'"):
        assert span in text
    assert "lex t.ccg:3" in text
    e = next(e for s, es in r.chart.cells() if s == (0, 3) for e in es)
    assert f"< #{e.best.children[0]} #{e.best.children[1]}" in text


def test_result_json_is_serialisable_and_faithful() -> None:
    """result_json dumps to JSON, and its meaning strings parse back to the readings' meanings."""
    r = P.parse("alice likes coffee right now")
    data = json.loads(json.dumps(result_json(r)))
    assert [parse_term(x["semantics"]) for x in data["readings"]] == list(r.meanings)
    assert data["unknown_words"] == ["right", "now"]
    assert data["readings"][0]["derivation"]["rule"] == "<"


def test_dot_has_one_node_per_derivation_node() -> None:
    """The DOT graph has a node per derivation node and one edge fewer."""
    d = P.parse("alice likes coffee").best.derivation
    dot = derivation_dot(d)
    assert dot.startswith("digraph derivation {") and dot.endswith("}")
    nodes = [ln for ln in dot.splitlines() if "[label=" in ln]
    edges = [ln for ln in dot.splitlines() if "->" in ln]
    assert len(nodes) == len(list(d.nodes())) == 5
    assert len(edges) == 4
