"""The clingo engine behind a knowledge base: one ``clingo.Control``, grounded once, extended step by step.

A full load adds every source to the ``base`` part, grounds and solves it, and
returns the answer set (with ``--enum-mode=cautious`` the atoms true in every
answer set; for the usual stratified program that is its one answer set).
An addition of facts is one new program part ``__add_N`` with the facts, the
same facts wrapped as ``__dN(...)`` and the delta rules of
:class:`kb._program.Analysis`; only that part is grounded, so its cost is the
size of what is new, not of the whole KB. The step is given up (and the caller
reloads in full) whenever exactness is not guaranteed: a non-delta-safe rule,
a grounding error, or solver variables left after grounding.
"""

from __future__ import annotations

from collections.abc import Sequence

import clingo
import clingo.ast as ast

from kb._program import DELTA, VIOLATED, Analysis, Sig, Source, diagnosis_statements, parse_messages, syntax_error
from kb.errors import ConstraintViolation, KBSyntaxError, UnsatisfiableError

__all__ = ["Engine", "StepUnsatisfiable", "diagnose"]

_ARGS = ["--warn=none", "--enum-mode=cautious", "--models=0"]


class StepUnsatisfiable(Exception):
    """An incremental step made the program unsatisfiable (the engine is now unusable)."""


class Engine:
    """A grounded and solved KB program.

    Raises (from the constructor):
        KBSyntaxError: a source clingo cannot parse or ground.
        UnsatisfiableError: the program has no answer set; names the broken constraints.
    """

    def __init__(self, sources: Sequence[Source], analysis: Analysis, context: str = "") -> None:
        self.sources = tuple(sources)
        self.analysis = analysis
        self.poisoned = False
        self._step = 0
        self._messages: list[str] = []
        self._ctl = clingo.Control(_ARGS, logger=self._log, message_limit=50)
        for source in self.sources:
            self._messages.clear()
            try:
                self._ctl.add("base", [], source.text)
            except RuntimeError as exc:
                raise syntax_error(source, self._messages, str(exc)) from None
        self._messages.clear()
        try:
            self._ctl.ground([("base", [])])
        except RuntimeError as exc:
            raise _ground_error(self.sources, self._messages, str(exc)) from None
        models: list[Sequence[clingo.Symbol]] = []
        result = self._ctl.solve(on_model=lambda m: models.append(m.symbols(atoms=True)))
        if not result.satisfiable:
            raise diagnose(self.sources, analysis, context)
        #: The atoms of the answer set, as clingo prints them.
        self.atoms: list[str] = [str(symbol) for symbol in models[-1]]
        self.incremental = not analysis.opaque and self._determined()

    def _log(self, _code: clingo.MessageCode, message: str) -> None:
        self._messages.append(message)

    def _determined(self) -> bool:
        try:
            return float(self._ctl.statistics["problem"]["generator"]["vars"]) == 0.0
        except (KeyError, RuntimeError):
            return False

    def add_step(self, atoms: Sequence[str], sigs: frozenset[Sig]) -> list[str] | None:
        """Add fact ``atoms`` (ASP text without the dot) of predicates ``sigs`` incrementally.

        Returns the atoms that became true, or None when this step cannot be done
        incrementally (then :attr:`poisoned` tells whether the engine is still usable).

        Raises:
            StepUnsatisfiable: the facts break the program (the engine is poisoned).
        """
        if self.poisoned or not self.incremental:
            return None
        template = self.analysis.delta_rules(sigs)
        if template is None:
            return None
        self._step += 1
        name = f"__d{self._step}"
        part = f"__add_{self._step}"
        facts = "\n".join(f"{atom}. {name}({atom})." for atom in atoms)
        self.poisoned = True  # until the step has gone through
        try:
            self._ctl.add(part, [], facts + "\n" + template.replace(DELTA, name))
            self._ctl.ground([(part, [])])
        except RuntimeError:
            return None
        if not self._ctl.solve().satisfiable:
            raise StepUnsatisfiable()
        if not self._determined():
            return None
        cut = len(name) + 1
        new = [str(atom.symbol)[cut:-1] for atom in self._ctl.symbolic_atoms.by_signature(name, 1)]
        self.poisoned = False
        return new


def _ground_error(sources: Sequence[Source], messages: Sequence[str], fallback: str) -> KBSyntaxError:
    """Find which source clingo refused at grounding time: ground each alone."""
    for source in sources:
        if source.managed:
            continue
        found: list[str] = []
        ctl = clingo.Control(["--warn=none"], logger=lambda _c, m: found.append(m), message_limit=50)
        try:
            ctl.add("base", [], source.text)
            ctl.ground([("base", [])])
        except RuntimeError as exc:
            return syntax_error(source, found, str(exc))
    errors = parse_messages(messages) or [(1, 1, fallback)]
    line, column, text = errors[0]
    return KBSyntaxError("<program>", line, column, text)


def diagnose(sources: Sequence[Source], analysis: Analysis, context: str = "") -> UnsatisfiableError:
    """Explain why the program has no answer set: solve it with constraints relaxed, violations minimised."""
    rewritten, table = diagnosis_statements(analysis)
    ctl = clingo.Control(["--warn=none", "--opt-mode=opt"])
    for source in sources:
        if source.managed:
            ctl.add("base", [], source.text)
    with ast.ProgramBuilder(ctl) as builder:
        for _source, statements in rewritten:
            for statement in statements:
                builder.add(statement)
    ctl.add("base", [], f"#minimize {{ 1@1000,K,V : {VIOLATED}(K,V) }}.")
    prefix = f"{context}: " if context else ""
    try:
        ctl.ground([("base", [])])
    except RuntimeError:
        return UnsatisfiableError(f"{prefix}the program has no answer set")
    models: list[list[clingo.Symbol]] = []
    ctl.solve(on_model=lambda m: models.append([s for s in m.symbols(atoms=True) if s.match(VIOLATED, 2)]))
    if not models:
        return UnsatisfiableError(
            f"{prefix}the program has no answer set, and not because of an integrity constraint "
            "(look for rules such as `a :- not a.`)"
        )
    found: list[tuple[int, tuple[str, ...], ConstraintViolation]] = []
    for symbol in models[-1]:
        number, values = symbol.arguments
        where, names = table[number.number]
        shown = tuple(str(v) for v in values.arguments)
        found.append((number.number, shown, ConstraintViolation(where.path, where.line, where.column, where.text, tuple(zip(names, shown)))))
    found.sort(key=lambda f: (f[0], f[1]))
    violations = tuple(f[2] for f in found)
    if not violations:
        return UnsatisfiableError(f"{prefix}the program has no answer set")
    first = violations[0]
    source_line = next((s.line(first.line) for s in sources if s.path == first.path), None)
    return UnsatisfiableError(f"{prefix}the knowledge base would have no answer set", violations, source_line)
