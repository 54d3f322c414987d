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

import functools
import os
import resource
import signal
import time
from collections.abc import Sequence
from importlib import resources as _resources

import clingo
import clingo.ast as ast

from kb._program import DELTA, VIOLATED, Analysis, Sig, Source, diagnosis_statements, parse_messages, syntax_error
from kb.errors import ConstraintViolation, GroundingTimeout, KBError, KBSyntaxError, SolvingTimeout, UnsatisfiableError

__all__ = [
    "Engine",
    "GROUND_SECONDS",
    "SOLVE_SECONDS",
    "StepUnsatisfiable",
    "diagnose",
    "solve_seconds",
]

#: How long a program with user files may take to ground (seconds; ``CCGDIALOG_GROUND_SECONDS``).
GROUND_SECONDS = 20.0
#: How long one solve of the program may take (seconds; ``CCGDIALOG_SOLVE_SECONDS``, or the
#: ``solve_seconds`` argument of :class:`kb.KnowledgeBase`).
SOLVE_SECONDS = 20.0
#: Memory a trial grounding may take before it is stopped (bytes).
_GROUND_MEMORY = 4 << 30

_ARGS = ["--warn=none", "--enum-mode=cautious", "--models=0"]


class StepUnsatisfiable(Exception):
    """An incremental step made the program unsatisfiable (the engine is now unusable)."""


class Engine:
    """A grounded and solved KB program.

    Raises (from the constructor):
        KBSyntaxError: a source clingo cannot parse or ground.
        UnsatisfiableError: the program has no answer set; names the broken constraints.
    """

    def __init__(self, sources: Sequence[Source], analysis: Analysis, context: str = "", seconds: float | None = None) -> None:
        self.sources = tuple(sources)
        self.analysis = analysis
        self.seconds = solve_seconds(seconds)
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
        _guard_grounding(self.sources)
        try:
            self._ctl.ground([("base", [])])
        except RuntimeError as exc:
            raise _ground_error(self.sources, self._messages, str(exc)) from None
        models: list[Sequence[clingo.Symbol]] = []
        result = _solve(self._ctl, self.sources, self.seconds, lambda m: models.append(m.symbols(atoms=True)))
        if not result.satisfiable:
            raise diagnose(self.sources, analysis, context, self.seconds)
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
        if not _solve(self._ctl, self.sources, self.seconds).satisfiable:
            raise StepUnsatisfiable()
        if not self._determined():
            return None
        cut = len(name) + 1
        new = [str(atom.symbol)[cut:-1] for atom in self._ctl.symbolic_atoms.by_signature(name, 1)]
        self.poisoned = False
        return new


def solve_seconds(seconds: float | None = None) -> float:
    """The solving time limit: ``seconds`` if given, else ``$CCGDIALOG_SOLVE_SECONDS``, else :data:`SOLVE_SECONDS`.

    Raises:
        KBError: a limit that is not a positive number.
    """
    raw: object = seconds if seconds is not None else os.environ.get("CCGDIALOG_SOLVE_SECONDS", SOLVE_SECONDS)
    try:
        value = float(raw)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        value = float("nan")
    if not value > 0 or value == float("inf"):
        where = "solve_seconds" if seconds is not None else "CCGDIALOG_SOLVE_SECONDS"
        raise KBError(f"{where} must be a positive number of seconds, found {raw!r}")
    return value


def _user_paths(sources: Sequence[Source]) -> tuple[str, ...]:
    shipped = _shipped_texts()
    return tuple(s.path for s in sources if not s.managed and s.text not in shipped)


def _solve(
    ctl: clingo.Control,
    sources: Sequence[Source],
    seconds: float,
    on_model: object = None,
) -> clingo.SolveResult:
    """Solve with a time limit: clingo's search runs in its own thread and is cancelled at the limit.

    Grounding is guarded by a trial in a child process (:func:`_guard_grounding`); solving can be
    interrupted, so a program that grounds small but is hard to solve (a pigeonhole of 14 into 13)
    is stopped here instead of hanging every command.

    Raises:
        SolvingTimeout: naming the user files, when the search does not end within ``seconds``.
    """
    with ctl.solve(on_model=on_model, async_=True) as handle:  # type: ignore[call-overload]
        if not handle.wait(seconds):
            handle.cancel()
            handle.wait()
            paths = _user_paths(sources)
            where = f"a rule in {', '.join(paths)} may be hard to solve" if paths else "the program may be hard to solve"
            raise SolvingTimeout(
                f"the program did not finish solving within {seconds:g} s; {where} (e.g. a choice over many "
                "combinations that no answer set satisfies) — raise CCGDIALOG_SOLVE_SECONDS (kb --solve-seconds) for a larger program",
                seconds,
                paths,
            )
        return handle.get()


@functools.lru_cache(maxsize=1)
def _shipped_texts() -> frozenset[str]:
    root = _resources.files("grammars").joinpath("default")
    return frozenset(p.read_text(encoding="utf-8") for p in root.iterdir() if p.name.endswith(".lp"))


def _guard_grounding(sources: Sequence[Source]) -> None:
    """Ground a program with user files first in a child process, stopped after a time limit.

    clingo's grounding cannot be interrupted from Python, so a user rule such as
    ``p(X+1) :- p(X).`` would hang every command. The shipped files and the KB's own entity
    file are known to ground quickly; only a program with other text takes the trial.

    Raises:
        GroundingTimeout: naming the user files, if the trial does not finish in time or runs
            out of memory.
    """
    shipped = _shipped_texts()
    user = [s for s in sources if not s.managed and s.text not in shipped]
    if not user or not hasattr(os, "fork"):
        return
    seconds = float(os.environ.get("CCGDIALOG_GROUND_SECONDS", GROUND_SECONDS))
    pid = os.fork()
    if pid == 0:  # the child: ground, report by exit status, never return into the caller
        status = 1
        try:
            resource.setrlimit(resource.RLIMIT_AS, (_GROUND_MEMORY, _GROUND_MEMORY))
            ctl = clingo.Control(_ARGS, logger=lambda _c, _m: None)
            for source in sources:
                ctl.add("base", [], source.text)
            ctl.ground([("base", [])])
            status = 0
        except MemoryError:
            status = 3
        except BaseException as exc:  # a grounding error: the parent reports it with positions
            status = 3 if "bad_alloc" in str(exc) else 2
        finally:
            os._exit(status)
    deadline = time.monotonic() + seconds
    while True:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        if time.monotonic() >= deadline:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
            status = -1
            break
        time.sleep(0.005)
    names = ", ".join(s.path for s in user)
    if status == -1:
        raise GroundingTimeout(
            f"the program did not finish grounding within {seconds:g} s; a rule in {names} may derive "
            "without end (e.g. p(X+1) :- p(X).) — set CCGDIALOG_GROUND_SECONDS for a larger program"
        )
    if os.WIFSIGNALED(status) or (os.WIFEXITED(status) and os.WEXITSTATUS(status) == 3):
        raise GroundingTimeout(
            f"grounding the program ran out of memory ({_GROUND_MEMORY >> 30} GiB); look at the rules in {names}"
        )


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


def diagnose(sources: Sequence[Source], analysis: Analysis, context: str = "", seconds: float | None = None) -> UnsatisfiableError:
    """Explain why the program has no answer set: solve it with constraints relaxed, violations minimised.

    The search has the solving time limit too (:func:`solve_seconds`); when it runs out, the error
    says the program has no answer set without naming the constraints.
    """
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
    try:
        _solve(ctl, sources, solve_seconds(seconds), lambda m: models.append([s for s in m.symbols(atoms=True) if s.match(VIOLATED, 2)]))
    except SolvingTimeout as exc:
        return UnsatisfiableError(
            f"{prefix}the program has no answer set (which constraints break could not be found within {exc.seconds:g} s)"
        )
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
