"""Rendering parses for people and tools: CCG derivation layout, chart listing, JSON, DOT.

>>> from ccgparse import LexicalEntry, Parser, parse_category as c, parse_term as t
>>> p = Parser([LexicalEntry(("alice",), c("NP"), t("alice:pe")),
...             LexicalEntry(("sleeps",), c("S\\\\NP"), t("(lambda $0:pe (sleep:<pe,t> $0))"))])
>>> print(derivation_text(p.parse("alice sleeps").best.derivation))
alice  sleeps
NP     S\\NP
-------------<
S

A word read through a correction shows what was typed and, in parentheses, the word read:

>>> print(derivation_text(p.parse("alcie sleeps").best.derivation))
alcie(alice)  sleeps
NP            S\\NP
--------------------<
S
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .chart import Chart
from .derivation import Derivation

__all__ = ["chart_text", "corrections_json", "derivation_dot", "derivation_json", "derivation_text", "read_as", "result_json"]

_SKIP_MARK = "(skip)"


def _collapse(d: Derivation) -> Derivation:
    """Drop ``+skip`` wrappers: in the layout a skipped token is just a column marked (skip)."""
    done: dict[int, Derivation] = {}
    stack: list[tuple[Derivation, bool]] = [(d, False)]
    while stack:
        node, ready = stack.pop()
        while node.rule == "+skip":
            node = node.children[0]
        if not node.children:
            done[id(node)] = node
            continue
        if not ready:
            stack.append((node, True))
            stack.extend((c, False) for c in node.children)
            continue
        kids = tuple(done[id(_unwrap(c))] for c in node.children)
        done[id(node)] = Derivation(node.rule, node.span, node.category, node.semantics, kids, node.entry, node.words, node.score)
    return done[id(_unwrap(d))]


def _unwrap(d: Derivation) -> Derivation:
    while d.rule == "+skip":
        d = d.children[0]
    return d


def read_as(d: Derivation) -> str | None:
    """The lexicon words a lexical leaf read its typed words as, when a correction made it
    (``"coffee"`` for a leaf over ``coffe``); ``None`` for an exact match or another node."""
    if d.rule != "lex" or d.entry is None or not d.words or tuple(d.words) == d.entry.tokens:
        return None
    return d.entry.phrase


def _typed(d: Derivation) -> str:
    """A leaf's typed words, with the words read in parentheses if a correction made it."""
    shown = " ".join(d.words)
    fixed = read_as(d)
    return shown if fixed is None else f"{shown}({fixed})"


def derivation_text(derivation: Derivation, tokens: Sequence[str] | None = None, *, semantics: bool = False) -> str:
    """The derivation in the usual CCG layout: words on top, each leaf's category under it,
    then one underline per combination with the combinator mark (``>``, ``<``, ``>B``, ``<T``,
    ``<Φ>`` ...) at its end and the resulting category below.

    ``tokens`` (the whole input) adds columns for tokens outside the derivation, marked
    ``(skip)``; ``semantics=True`` adds the final meaning as a last line. A leaf read
    through a correction shows its typed words and then the lexicon words in parentheses,
    ``coffe(coffee)``, ``ham burger(hamburger)``.
    """
    root = _collapse(derivation)
    leaves = [d for d in root.leaves() if d.rule == "lex"]
    if tokens is None:
        lo = min((d.span[0] for d in leaves), default=derivation.span[0])
        hi = max((d.span[1] for d in leaves), default=derivation.span[1])
        words_all: dict[int, str] = {}
        for d in derivation.leaves():
            for k, w in zip(range(*d.span), d.words):
                words_all[k] = w
        cols = list(range(lo, hi))
        word_of = {k: words_all.get(k, "?") for k in cols}
    else:
        cols = list(range(len(tokens)))
        word_of = {k: tokens[k] for k in cols}
    for d in leaves:
        fixed = read_as(d)
        if fixed is not None and d.span[1] - 1 in word_of:
            word_of[d.span[1] - 1] += f"({fixed})"
    # a column per token; a multi-word leaf spans its tokens' columns
    index = {k: n for n, k in enumerate(cols)}
    leaf_at: dict[int, Derivation] = {d.span[0]: d for d in leaves}
    covered = {k for d in leaves for k in range(*d.span)}

    widths = [len(word_of[k]) + 2 for k in cols]
    for d in leaves:
        a, b = index[d.span[0]], index[d.span[1] - 1]
        need = len(str(d.category)) + 2
        have = sum(widths[a:b + 1])
        if need > have:
            widths[b] += need - have
    for k in cols:
        if k not in covered:
            widths[index[k]] = max(widths[index[k]], len(_SKIP_MARK) + 2)

    # levels: height above the leaves
    height: dict[int, int] = {}
    extent: dict[int, tuple[int, int]] = {}
    order: list[Derivation] = []
    stack: list[tuple[Derivation, bool]] = [(root, False)]
    while stack:
        d, done = stack.pop()
        if not d.children:
            height[id(d)] = 0
            extent[id(d)] = (index.get(d.span[0], 0), index.get(d.span[1] - 1, 0))
            continue
        if not done:
            stack.append((d, True))
            stack.extend((c, False) for c in d.children)
            continue
        height[id(d)] = 1 + max(height[id(c)] for c in d.children)
        extent[id(d)] = (min(extent[id(c)][0] for c in d.children), max(extent[id(c)][1] for c in d.children))
        order.append(d)
    for d in order:
        a, b = extent[id(d)]
        need = max(len(str(d.category)), len(d.rule) + 1) + 2
        have = sum(widths[a:b + 1])
        if need > have:
            widths[b] += need - have
    starts = [0]
    for width in widths:
        starts.append(starts[-1] + width)

    def put(row: list[str], col: int, text: str) -> None:
        while len(row) < col + len(text):
            row.append(" ")
        row[col:col + len(text)] = list(text)

    lines: list[list[str]] = [[], []]
    for k in cols:
        n = index[k]
        put(lines[0], starts[n], word_of[k])
        if k in leaf_at:
            put(lines[1], starts[n], str(leaf_at[k].category))
        elif k not in covered:
            put(lines[1], starts[n], _SKIP_MARK)
    top = max((height[id(d)] for d in order), default=0)
    for level in range(1, top + 1):
        under: list[str] = []
        cats: list[str] = []
        for d in order:
            if height[id(d)] != level:
                continue
            a, b = extent[id(d)]
            x0, x1 = starts[a], starts[b + 1] - 1
            mark = d.rule
            put(under, x0, "-" * max(1, x1 - x0 - len(mark)) + mark)
            put(cats, x0, str(d.category))
        lines.append(under)
        lines.append(cats)
    out = ["".join(r).rstrip() for r in lines]
    if semantics and derivation.semantics is not None:
        out.append(str(derivation.semantics))
    return "\n".join(out)


def chart_text(chart: Chart, *, max_edges_per_cell: int | None = None) -> str:
    """The chart as text: each non-empty cell (token span and words), then its edges with
    category, meaning, score and every way the edge was made (entry origin, or combinator
    and child edge ids). A lexical origin read through corrections says so:
    ``lex lexicon.ccg:12 reading 'coffe' as 'coffee' (-0.40)``."""
    tokens = chart.tokens
    lines = [
        f"chart: {len(chart)} edges in {len(chart.cells_)} cells over {len(tokens)} tokens"
        + (" (truncated: budget ran out)" if chart.truncated else "")
    ]
    for span, edges in chart.cells():
        words = " ".join(tokens[span[0]:span[1]])
        lines.append(f"[{span[0]},{span[1]}) {words!r}")
        shown = edges if max_edges_per_cell is None else edges[:max_edges_per_cell]
        for e in shown:
            made = []
            for o in e.origins:
                if o.rule == "lex":
                    src = o.entry.origin if o.entry is not None and o.entry.origin else "lexicon"
                    fixes = "".join(f" reading {c.typed!r} as {c.read_as!r} ({c.cost:.2f})" for c in o.corrections)
                    made.append(f"lex {src}{fixes}")
                elif o.rule == "skip":
                    made.append(f"#{o.children[0]} skipping {tokens[o.skipped]!r}" if o.skipped is not None else "skip")
                else:
                    made.append(f"{o.rule} " + " ".join(f"#{c}" for c in o.children))
            lines.append(f"  #{e.id} {e.category} : {e.semantics}  score {e.score:.3f}  <= " + " | ".join(made))
        if len(shown) < len(edges):
            lines.append(f"  ... {len(edges) - len(shown)} more edges")
    return "\n".join(lines)


def derivation_json(d: Derivation) -> dict[str, Any]:
    """A derivation as nested JSON-ready dicts (rule, span, category, semantics, score,
    words and entry for leaves, ``read_as`` for a leaf read through a correction, children)."""
    made: dict[int, dict[str, Any]] = {}
    stack: list[tuple[Derivation, bool]] = [(d, False)]
    while stack:
        x, ready = stack.pop()
        if x.children and not ready:
            stack.append((x, True))
            stack.extend((c, False) for c in x.children)
            continue
        node: dict[str, Any] = {
            "rule": x.rule,
            "span": list(x.span),
            "category": None if x.category is None else str(x.category),
            "semantics": None if x.semantics is None else str(x.semantics),
            "score": x.score,
        }
        if x.words:
            node["words"] = list(x.words)
        if x.entry is not None:
            node["entry"] = {"tokens": list(x.entry.tokens), "weight": x.entry.weight, "origin": x.entry.origin}
            fixed = read_as(x)
            if fixed is not None:
                node["read_as"] = fixed
        if x.children:
            node["children"] = [made[id(c)] for c in x.children]
        made[id(x)] = node
    return made[id(d)]


def corrections_json(corrections: Sequence[Any]) -> list[dict[str, Any]]:
    """:class:`~ccgparse.correction.Correction` objects as JSON-ready dicts
    ``{start, end, typed, read_as, cost}``."""
    return [{"start": c.start, "end": c.end, "typed": c.typed, "read_as": c.read_as, "cost": c.cost} for c in corrections]


def result_json(result: Any, *, derivations: bool = True) -> dict[str, Any]:
    """A :class:`~ccgparse.parser.ParseResult` as a JSON-ready dict: text, tokens, readings
    (meaning, category, score, skipped token indices, corrections, partial, derivation),
    unknown and skipped words, the best reading's corrections and whether it is partial,
    truncation, diagnosis, timing and chart counters."""
    readings = []
    for r in result.readings:
        item: dict[str, Any] = {
            "semantics": str(r.semantics),
            "category": str(r.category),
            "score": r.score,
            "skipped": list(r.skipped),
            "corrections": corrections_json(r.corrections),
            "partial": r.partial,
        }
        if derivations:
            item["derivation"] = derivation_json(r.derivation)
        readings.append(item)
    return {
        "text": result.text,
        "tokens": list(result.tokens),
        "readings": readings,
        "unknown_words": list(result.unknown_words),
        "skipped_words": list(result.skipped_words),
        "corrections": corrections_json(result.corrections),
        "partial": result.partial,
        "truncated": result.truncated,
        "diagnosis": result.diagnosis,
        "seconds": result.seconds,
        "chart": result.chart.stats(),
    }


def _dot_label(text: str) -> str:
    return text.replace("\\", "\\\\").replace('"', '\\"')


def derivation_dot(derivation: Derivation, *, name: str = "derivation") -> str:
    """A Graphviz DOT digraph of the derivation: one box per node (category, meaning, rule),
    words as leaves."""
    lines = [f"digraph {name} {{", "  node [shape=box, fontname=monospace];"]
    ids: dict[int, str] = {}
    stack = [derivation]
    n = 0
    edges: list[tuple[str, str]] = []
    while stack:
        d = stack.pop()
        nid = f"n{n}"
        n += 1
        ids[id(d)] = nid
        if d.rule == "skip":
            lines.append(f'  {nid} [label="{_dot_label(" ".join(d.words))}\\n(skipped)", style=dashed];')
        else:
            cat = "" if d.category is None else str(d.category)
            sem = "" if d.semantics is None else str(d.semantics)
            head = _typed(d) if d.rule == "lex" else d.rule
            lines.append(f'  {nid} [label="{_dot_label(head)}\\n{_dot_label(cat)}\\n{_dot_label(sem)}"];')
        for c in d.children:
            stack.append(c)
            edges.append((nid, str(id(c))))
    for parent, child in edges:
        lines.append(f"  {parent} -> {ids[int(child)]};")
    lines.append("}")
    return "\n".join(lines)
