"""Reading the KB program: sources, clingo messages, rule analysis, delta rules, diagnosis.

The analysis serves incremental grounding. When an entity is added, its facts
are new atoms of a few predicates; every rule whose body mentions an affected
predicate gets *delta* copies in which one affected body literal ``p(X)`` is
replaced by ``__dSTEP(p(X))`` (the atoms new in this step), and whose head is
also produced wrapped, so rules further down the chain see what is new
(semi-naive evaluation). That is exact for positive rules; a rule that reads an
affected predicate through default negation, an aggregate, a choice or a
conditional literal is not delta-safe, and then the knowledge base falls back
to a full reload.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

import clingo
import clingo.ast as ast

from kb.errors import KBSyntaxError

__all__ = [
    "Analysis",
    "Constraint",
    "Sig",
    "Source",
    "analyse",
    "parse_messages",
    "program_warnings",
    "syntax_error",
]

Sig = tuple[str, int]

DELTA = "__dSTEP"
VIOLATED = "__violated"


@dataclass(frozen=True, slots=True)
class Source:
    """One file of the program: its display path, its text, and whether the KB writes it."""

    path: str
    text: str
    managed: bool = False

    def line(self, number: int) -> str | None:
        lines = self.text.splitlines()
        return lines[number - 1] if 1 <= number <= len(lines) else None


_MESSAGE = re.compile(r"^(?P<file>.*?):(?P<line>\d+):(?P<col>\d+)(?:-(?:\d+:)?\d+)?: (?P<level>\w+): (?P<text>.*)$")


def parse_messages(messages: Iterable[str]) -> list[tuple[int, int, str]]:
    """Turn clingo's logger messages into ``(line, column, text)`` of the errors, notes folded in."""
    found: list[tuple[int, int, str]] = []
    for message in messages:
        lines = message.rstrip("\n").split("\n")
        head = _MESSAGE.match(lines[0])
        if not head:
            found.append((1, 1, message.strip()))
            continue
        text = head["text"]
        extra: list[str] = []
        for rest in lines[1:]:
            note = _MESSAGE.match(rest)
            if note:
                extra.append(f"{note['level']} at {note['line']}:{note['col']}: {note['text']}")
            elif rest.strip():
                text += " " + rest.strip()
        if extra:
            text += " (" + "; ".join(extra) + ")"
        if head["level"] in ("error", "fatal"):
            found.append((int(head["line"]), int(head["col"]), text))
    return found


def syntax_error(source: Source, messages: Sequence[str], fallback: str) -> KBSyntaxError:
    """Build the :class:`KBSyntaxError` for clingo's ``messages`` about ``source``."""
    found = parse_messages(messages) or [(1, 1, fallback)]
    line, column, text = found[0]
    others = tuple((source.path, ln, col, msg) for ln, col, msg in found[1:])
    return KBSyntaxError(source.path, line, column, text, source.line(line), others)


@dataclass(frozen=True, slots=True)
class Constraint:
    """An integrity constraint of the program, where it is, and its source text."""

    path: str
    line: int
    column: int
    text: str


@dataclass(slots=True)
class _Rule:
    node: ast.AST
    heads: frozenset[Sig]
    body_all: frozenset[Sig]
    body_neg: frozenset[Sig]
    body_pos: tuple[tuple[int, Sig], ...]
    simple: bool
    constraint: bool
    variables: tuple[str, ...]
    where: Constraint | None


@dataclass(slots=True)
class Analysis:
    """What the incremental engine and the diagnosis need to know of the program's rules."""

    rules: list[_Rule] = field(default_factory=list)
    # predicates of statements other than rules that read or define atoms (#external, #minimize, ...)
    complex_sigs: set[Sig] = field(default_factory=set)
    # a #script or #include makes the program opaque to the analysis
    opaque: bool = False
    statements: list[tuple[Source, list[ast.AST]]] = field(default_factory=list)
    _delta_cache: dict[frozenset[Sig], str | None] = field(default_factory=dict)

    def affected(self, new: Iterable[Sig]) -> set[Sig]:
        """The predicates whose atoms can change when atoms of ``new`` are added."""
        result = set(new)
        changed = True
        while changed:
            changed = False
            for rule in self.rules:
                if rule.body_all & result and not rule.heads <= result:
                    result |= rule.heads
                    changed = True
        return result

    def delta_rules(self, new: frozenset[Sig]) -> str | None:
        """The delta rules (with the placeholder ``__dSTEP``) for adding atoms of ``new``; None if not delta-safe."""
        if new in self._delta_cache:
            return self._delta_cache[new]
        text = self._delta_rules(new)
        self._delta_cache[new] = text
        return text

    def _delta_rules(self, new: frozenset[Sig]) -> str | None:
        if self.opaque:
            return None
        affected = self.affected(new)
        if affected & self.complex_sigs:
            return None
        out: list[str] = []
        for rule in self.rules:
            if not rule.body_all & affected:
                continue
            if not rule.simple or rule.body_neg & affected:
                return None
            node = rule.node
            for index, sig in rule.body_pos:
                if sig not in affected:
                    continue
                body = list(node.body)
                literal = body[index]
                body[index] = literal.update(atom=_wrap(literal.atom.symbol, DELTA))
                copy = node.update(body=body)
                out.append(str(copy))
                if not rule.constraint:
                    out.append(str(copy.update(head=node.head.update(atom=_wrap(node.head.atom.symbol, DELTA)))))
        return "\n".join(out)

    def constraints(self) -> list[Constraint]:
        """Every integrity constraint, in program order."""
        return [rule.where for rule in self.rules if rule.constraint and rule.where is not None]


def _wrap(term: ast.AST, name: str) -> ast.AST:
    return ast.SymbolicAtom(ast.Function(term.location, name, [term], 0))


def _sig(term: ast.AST) -> Sig | None:
    kind = term.ast_type
    if kind == ast.ASTType.Function:
        return (term.name, len(term.arguments))
    if kind == ast.ASTType.SymbolicTerm:
        symbol = term.symbol
        if symbol.type == clingo.SymbolType.Function:
            return (symbol.name if symbol.positive else "-" + symbol.name, len(symbol.arguments))
        return None
    if kind == ast.ASTType.UnaryOperation and term.argument.ast_type == ast.ASTType.Function:
        return ("-" + term.argument.name, len(term.argument.arguments))
    return None


def _children(node: object) -> Iterable[object]:
    if isinstance(node, ast.AST):
        for key in node.child_keys:
            yield getattr(node, key)
    elif isinstance(node, (list, tuple, ast.ASTSequence)):
        yield from node


def _collect(node: object, sigs: set[Sig], variables: list[str] | None = None) -> None:
    """Every predicate signature (and optionally variable name) under ``node``."""
    stack = [node]
    while stack:
        current = stack.pop()
        if isinstance(current, ast.AST):
            if current.ast_type == ast.ASTType.SymbolicAtom:
                sig = _sig(current.symbol)
                if sig is not None:
                    sigs.add(sig)
            elif current.ast_type == ast.ASTType.Variable and variables is not None:
                if current.name != "_" and current.name not in variables:
                    variables.append(current.name)
        stack.extend(_children(current))


def _source_text(source: Source, location: ast.Location) -> str:
    lines = source.text.splitlines()
    begin, end = location.begin, location.end
    if not (1 <= begin.line <= len(lines)) or not (1 <= end.line <= len(lines)):
        return ""
    if begin.line == end.line:
        text = lines[begin.line - 1][begin.column - 1 : end.column - 1]
    else:
        parts = [lines[begin.line - 1][begin.column - 1 :]]
        parts += lines[begin.line : end.line - 1]
        parts.append(lines[end.line - 1][: end.column - 1])
        text = " ".join(p.strip() for p in parts)
    return " ".join(text.split())


def _analyse_rule(node: ast.AST, source: Source) -> _Rule:
    head = node.head
    constraint = False
    simple = True
    heads: set[Sig] = set()
    if head.ast_type == ast.ASTType.Literal and head.atom.ast_type == ast.ASTType.BooleanConstant and not head.atom.value:
        constraint = True
    elif (
        head.ast_type == ast.ASTType.Literal
        and head.sign == ast.Sign.NoSign
        and head.atom.ast_type == ast.ASTType.SymbolicAtom
        and _sig(head.atom.symbol) is not None
    ):
        heads.add(_sig(head.atom.symbol))  # type: ignore[arg-type]
    else:
        simple = False
        _collect(head, heads)
    body_all: set[Sig] = set()
    body_neg: set[Sig] = set()
    body_pos: list[tuple[int, Sig]] = []
    variables: list[str] = []
    for index, element in enumerate(node.body):
        if element.ast_type == ast.ASTType.Literal and element.atom.ast_type == ast.ASTType.SymbolicAtom:
            sig = _sig(element.atom.symbol)
            if sig is None:
                simple = False
                _collect(element, body_all)
                continue
            body_all.add(sig)
            if element.sign == ast.Sign.NoSign:
                body_pos.append((index, sig))
                _collect(element, set(), variables)
            else:
                body_neg.add(sig)
        elif element.ast_type == ast.ASTType.Literal and element.atom.ast_type in (
            ast.ASTType.Comparison,
            ast.ASTType.BooleanConstant,
        ):
            continue
        else:
            simple = False
            _collect(element, body_all)
    if not simple:
        # Unknown structure: every predicate it mentions may be read and written.
        everything = heads | body_all
        heads = set(everything)
        body_all = set(everything)
    where = None
    if constraint:
        begin = node.location.begin
        where = Constraint(source.path, begin.line, begin.column, _source_text(source, node.location))
    return _Rule(
        node=node,
        heads=frozenset(heads),
        body_all=frozenset(body_all),
        body_neg=frozenset(body_neg),
        body_pos=tuple(body_pos),
        simple=simple,
        constraint=constraint,
        variables=tuple(variables),
        where=where,
    )


# Statements that neither read nor define atoms of the answer set.
_IGNORED = {
    ast.ASTType.Program,
    ast.ASTType.ShowSignature,
    ast.ASTType.ShowTerm,
    ast.ASTType.Defined,
    ast.ASTType.Definition,
}


def analyse(sources: Sequence[Source]) -> Analysis:
    """Parse every unmanaged source with clingo's parser and analyse its rules.

    Raises:
        KBSyntaxError: for the first source clingo cannot parse, with its messages.
    """
    analysis = Analysis()
    for source in sources:
        if source.managed:
            continue
        messages: list[str] = []
        statements: list[ast.AST] = []
        part = ["base"]

        def take(node: ast.AST, part: list[str] = part, statements: list[ast.AST] = statements) -> None:
            statements.append(node)
            kind = node.ast_type
            if kind == ast.ASTType.Program:
                part[0] = node.name
                return
            if part[0] != "base":
                return
            if kind == ast.ASTType.Rule:
                analysis.rules.append(_analyse_rule(node, source))
            elif kind == ast.ASTType.Script:
                analysis.opaque = True
            elif kind not in _IGNORED:
                sigs: set[Sig] = set()
                _collect(node, sigs)
                analysis.complex_sigs |= sigs

        try:
            ast.parse_string(source.text, take, logger=lambda _code, msg: messages.append(msg), message_limit=20)
        except RuntimeError as exc:
            raise syntax_error(source, messages, str(exc)) from None
        if "#include" in source.text:
            analysis.opaque = True
        analysis.statements.append((source, statements))
    return analysis


def diagnosis_statements(analysis: Analysis) -> tuple[list[tuple[Source, list[ast.AST]]], list[tuple[Constraint, tuple[str, ...]]]]:
    """The program with every constraint ``:- B.`` turned into ``__violated(K, (Vars)) :- B.``.

    Returns the rewritten statements per source and, for each K, the constraint and its variable names.
    """
    by_node = {id(rule.node): rule for rule in analysis.rules}
    table: list[tuple[Constraint, tuple[str, ...]]] = []
    rewritten: list[tuple[Source, list[ast.AST]]] = []
    for source, statements in analysis.statements:
        out: list[ast.AST] = []
        for node in statements:
            rule = by_node.get(id(node))
            if rule is not None and rule.constraint and rule.where is not None:
                loc = node.location
                number = ast.SymbolicTerm(loc, clingo.Number(len(table)))
                values = ast.Function(loc, "", [ast.Variable(loc, v) for v in rule.variables], 0)
                head = ast.Literal(loc, ast.Sign.NoSign, ast.SymbolicAtom(ast.Function(loc, VIOLATED, [number, values], 0)))
                out.append(node.update(head=head))
                table.append((rule.where, rule.variables))
            else:
                out.append(node)
        rewritten.append((source, out))
    return rewritten, table


def _relocate(node: Any, path: str) -> Any:
    """A copy of ``node`` whose locations name ``path`` (clingo's parser says ``<string>``)."""
    if isinstance(node, ast.AST):
        changes: dict[str, Any] = {key: _relocate(getattr(node, key), path) for key in node.child_keys}
        if "location" in node.keys():
            loc = node.location
            changes["location"] = ast.Location(
                ast.Position(path, loc.begin.line, loc.begin.column), ast.Position(path, loc.end.line, loc.end.column)
            )
        return node.update(**changes)
    if isinstance(node, (list, tuple, ast.ASTSequence)):
        return [_relocate(child, path) for child in node]
    return node


def program_warnings(sources: Sequence[Source]) -> list[str]:
    """clingo's warnings about the program (e.g. an atom no rule defines: often a typo), as ``path:line:col: warning: ...``."""
    messages: list[str] = []
    ctl = clingo.Control(logger=lambda _code, message: messages.append(message), message_limit=100)
    for source in sources:
        if source.managed:
            ctl.add("base", [], source.text)
            continue
        with ast.ProgramBuilder(ctl) as builder:

            def take(node: ast.AST, path: str = source.path, builder: ast.ProgramBuilder = builder) -> None:
                builder.add(_relocate(node, path))

            ast.parse_string(source.text, take)
    try:
        ctl.ground([("base", [])])
    except RuntimeError:
        pass
    found: list[str] = []
    for message in messages:
        lines = message.rstrip("\n").split("\n")
        head = _MESSAGE.match(lines[0])
        detail = " ".join(line.strip() for line in lines[1:] if line.strip())
        if head:
            found.append(f"{head['file']}:{head['line']}:{head['col']}: warning: {head['text']} {detail}".rstrip())
        else:
            found.append(f"warning: {message.strip()}")
    return found
