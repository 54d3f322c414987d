"""Typed lambda calculus: the meanings a CCG parse builds.

Types are atomic (``e``, ``t``, ``pe``, ``it`` ...) or functions, printed SPF-style
``<it,<pe,t>>``. A :class:`TypeHierarchy` read from a types file (``pe < th``) orders the
atomic types; ``e`` is the implicit root of every atomic type except the truth type ``t``.

Terms are constants ``coffee:it``, variables ``$0``, lambdas ``(lambda $0:pe body)``,
applications ``(f a b)`` and conjunctions ``(and a b ...)``. Every printed term parses back
to an equal one; :func:`normalize` gives the beta-normal form with canonical variable names,
so two terms are alpha-equivalent exactly when their normal forms are equal.

>>> t = parse_term("((lambda $0:pe (lambda $1:it (deliver:<it,<pe,a>> $1 $0))) alice:pe)")
>>> str(normalize(t))
'(lambda $0:it (deliver:<it,<pe,a>> $0 alice:pe))'
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any, Union

from ._state import init_names, quick_pickle
from .errors import LogicSyntaxError, LogicTypeError, TypeFileError

__all__ = [
    "Application",
    "AtomicType",
    "Conjunction",
    "Constant",
    "ENTITY",
    "FunctionType",
    "Lambda",
    "TRUTH",
    "Term",
    "Type",
    "TypeHierarchy",
    "Variable",
    "alpha_equivalent",
    "beta_reduce",
    "constants",
    "free_variables",
    "normalize",
    "parse_term",
    "parse_type",
    "type_of",
]

_NAME_RE = re.compile(r"[^\W][\w.'\-]*")
_TYPE_NAME_RE = re.compile(r"[^\W]\w*")
_VAR_NAME_RE = re.compile(r"\w+")


# --------------------------------------------------------------------------- types


@quick_pickle
@dataclass(frozen=True, slots=True)
class AtomicType:
    """A basic semantic type such as ``e``, ``t``, ``pe`` (person) or ``it`` (item)."""

    name: str

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _TYPE_NAME_RE.fullmatch(self.name):
            raise LogicSyntaxError(f"expected a type name (letters, digits, _), found {self.name!r}")

    def __str__(self) -> str:
        return self.name


@quick_pickle
@dataclass(frozen=True, slots=True)
class FunctionType:
    """The type of functions from ``arg`` to ``result``, printed ``<arg,result>``."""

    arg: Type
    result: Type

    def __str__(self) -> str:
        return f"<{self.arg},{self.result}>"


Type = Union[AtomicType, FunctionType]

TRUTH = AtomicType("t")
ENTITY = AtomicType("e")


def _type_arity_chain(ty: Type) -> Iterator[Type]:
    while isinstance(ty, FunctionType):
        yield ty.arg
        ty = ty.result


@dataclass(frozen=True, slots=True)
class TypeHierarchy:
    """A partial order on atomic types: ``is_subtype(pe, th)`` when ``pe < th`` (transitively).

    ``parents`` maps each declared type name to its direct supertypes. ``e`` is the implicit
    top of every atomic type except ``t``; function types are contravariant in the argument
    and covariant in the result.

    >>> h = TypeHierarchy.from_text("pe < th\\nth < e\\n")
    >>> h.is_subtype(AtomicType("pe"), AtomicType("th")), h.is_subtype(AtomicType("th"), AtomicType("pe"))
    (True, False)
    """

    parents: tuple[tuple[str, tuple[str, ...]], ...] = ()
    _ancestors: dict[str, frozenset[str]] = field(default_factory=dict, init=False, repr=False, compare=False)
    _cache: dict[tuple[Type, Type], bool] = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        direct = {name: tuple(ps) for name, ps in self.parents}
        for ps in list(direct.values()):
            for p in ps:
                direct.setdefault(p, ())
        ancestors: dict[str, frozenset[str]] = {}

        def visit(name: str, trail: tuple[str, ...]) -> frozenset[str]:
            if name in ancestors:
                return ancestors[name]
            if name in trail:
                cycle = " < ".join(trail[trail.index(name):] + (name,))
                raise TypeFileError(f"the type hierarchy has a cycle: {cycle}")
            found: set[str] = set()
            for p in direct.get(name, ()):
                found.add(p)
                found |= visit(p, trail + (name,))
            ancestors[name] = frozenset(found)
            return ancestors[name]

        for name in direct:
            visit(name, ())
        self._ancestors.update(ancestors)

    @classmethod
    def from_text(cls, text: str, path: str | None = None) -> TypeHierarchy:
        """Read a types file: one ``child < parent`` (or ``child < p1, p2``, or a bare ``name``) a line.

        ``#`` starts a comment. Raises :class:`~ccgparse.errors.TypeFileError` with
        ``path:line:col`` for a malformed line or a cycle.
        """
        parents: dict[str, list[str]] = {}
        origin: dict[str, tuple[int, int, str]] = {}
        for lineno, raw in enumerate(text.splitlines(), start=1):
            line = raw.split("#", 1)[0]
            if not line.strip():
                continue

            def fail(msg: str, col: int) -> TypeFileError:
                return TypeFileError(msg, path=path, line=lineno, column=col, source_line=raw)

            tokens: list[tuple[str, int]] = []
            for m in re.finditer(r"\S+?(?=\s|<|,|$)|<|,", line):
                tokens.append((m.group(0), m.start() + 1))
            child_tok = tokens[0]
            if not _TYPE_NAME_RE.fullmatch(child_tok[0]):
                raise fail(f"expected a type name (letters, digits, _), found {child_tok[0]!r}", child_tok[1])
            child = child_tok[0]
            parents.setdefault(child, [])
            origin.setdefault(child, (lineno, child_tok[1], raw))
            rest = tokens[1:]
            if not rest:
                continue
            if rest[0][0] != "<":
                raise fail(f"expected '<' after type {child!r}, found {rest[0][0]!r}", rest[0][1])
            rest = rest[1:]
            if not rest:
                raise fail("expected a supertype name after '<', found end of line", len(line.rstrip()) + 1)
            expect_name = True
            for tok, col in rest:
                if expect_name:
                    if not _TYPE_NAME_RE.fullmatch(tok):
                        raise fail(f"expected a supertype name, found {tok!r}", col)
                    if tok == child:
                        raise fail(f"type {child!r} cannot be its own supertype", col)
                    if child == "t" or tok == "t":
                        raise fail("'t' is the truth-value type and takes no part in the entity hierarchy", col)
                    parents[child].append(tok)
                    origin.setdefault(tok, (lineno, col, raw))
                else:
                    if tok != ",":
                        raise fail(f"expected ',' or end of line after a supertype, found {tok!r}", col)
                expect_name = not expect_name
            if expect_name:
                raise fail("expected a supertype name after ',', found end of line", len(line.rstrip()) + 1)
        try:
            return cls(tuple((k, tuple(v)) for k, v in parents.items()))
        except TypeFileError as exc:
            first = exc.message.split(": ", 1)[-1].split(" < ")[0]
            where = origin.get(first)
            if where is None:
                raise TypeFileError(exc.message, path=path) from None
            lineno, col, raw = where
            raise TypeFileError(exc.message, path=path, line=lineno, column=col, source_line=raw) from None

    def declared(self) -> tuple[str, ...]:
        """The names of all types the hierarchy mentions, sorted."""
        return tuple(sorted(self._ancestors))

    def ancestors(self, name: str) -> frozenset[str]:
        """All strict supertypes of the atomic type ``name`` (including the implicit ``e``)."""
        found = self._ancestors.get(name, frozenset())
        if name not in ("t", "e"):
            found = found | {"e"}
        return found

    def is_subtype(self, a: Type, b: Type) -> bool:
        """Whether every value of type ``a`` may be used where ``b`` is expected (reflexive, transitive)."""
        if a == b:
            return True
        key = (a, b)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        if isinstance(a, AtomicType) and isinstance(b, AtomicType):
            res = b.name in self.ancestors(a.name)
        elif isinstance(a, FunctionType) and isinstance(b, FunctionType):
            res = self.is_subtype(b.arg, a.arg) and self.is_subtype(a.result, b.result)
        else:
            res = False
        self._cache[key] = res
        return res

    def join(self, types: Iterable[Type]) -> Type | None:
        """The least type all ``types`` are subtypes of, or ``None`` if there is none."""
        ts = list(dict.fromkeys(types))
        if not ts:
            return None
        best = ts[0]
        for ty in ts[1:]:
            if self.is_subtype(ty, best):
                continue
            if self.is_subtype(best, ty):
                best = ty
                continue
            if not (isinstance(ty, AtomicType) and isinstance(best, AtomicType)):
                return None
            common = (self.ancestors(best.name) | {best.name}) & (self.ancestors(ty.name) | {ty.name})
            if not common:
                return None
            least = [c for c in common if all(c == o or o in self.ancestors(c) for o in common)]
            best = AtomicType(sorted(least)[0]) if least else ENTITY
        return best


def parse_type(text: str, *, path: str | None = None, line: int = 1, column: int = 1) -> Type:
    """Parse a semantic type: ``e``, ``pe``, ``<e,t>``, ``<it,<pe,t>>``.

    Raises :class:`~ccgparse.errors.LogicSyntaxError` saying what was expected.

    >>> parse_type("<it,<pe,t>>")
    FunctionType(arg=AtomicType(name='it'), result=FunctionType(arg=AtomicType(name='pe'), result=AtomicType(name='t')))
    """
    sc = _Scanner(text, path, line, column, None)
    sc.skip_ws()
    ty = sc.parse_type()
    sc.skip_ws()
    if not sc.at_end():
        raise sc.error(f"expected end of type, found {sc.peek_repr()}")
    return ty


# --------------------------------------------------------------------------- terms


class _TermBase:
    """Shared behaviour of all terms: cached hash, fast equality, printing."""

    __slots__ = ()

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # Pickled as a constructor call, never with the cached hash: a hash of strings differs
        # from one process to the next (hash randomisation), so a stored one would be wrong.
        return (type(self), tuple(getattr(self, name) for name in init_names(type(self))))

    def __hash__(self) -> int:
        return self._hash  # type: ignore[attr-defined, no-any-return]

    def __str__(self) -> str:
        out: list[str] = []
        _print(self, {}, out)  # type: ignore[arg-type]
        return "".join(out)


def _eq(a: object, b: object) -> bool:
    if a is b:
        return True
    if type(a) is not type(b):
        return NotImplemented  # type: ignore[return-value]
    if a._hash != b._hash:  # type: ignore[attr-defined]
        return False
    for s in _FIELDS[type(a)]:
        if getattr(a, s) != getattr(b, s):
            return False
    return True


@dataclass(frozen=True, slots=True, eq=False)
class Constant(_TermBase):
    """A typed constant ``name:type``, e.g. ``coffee:it`` or ``deliver:<it,<pe,a>>``."""

    name: str
    type: Type
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME_RE.fullmatch(self.name):
            raise LogicSyntaxError(f"expected a constant name (letters, digits, _ . ' -), found {self.name!r}")
        object.__setattr__(self, "_hash", hash(("c", self.name, self.type)))

    __eq__ = _eq
    __hash__ = _TermBase.__hash__
    __str__ = _TermBase.__str__


@dataclass(frozen=True, slots=True, eq=False)
class Variable(_TermBase):
    """A typed variable, printed ``$name`` (its binder prints ``$name:type``).

    ``name`` is stored without the ``$`` (``Variable("0", pe)`` and ``Variable("$0", pe)`` are
    the same). A variable is bound by the innermost lambda whose variable equals it (name
    and type).
    """

    name: str
    type: Type
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        name = self.name[1:] if isinstance(self.name, str) and self.name.startswith("$") else self.name
        if not isinstance(name, str) or not _VAR_NAME_RE.fullmatch(name):
            raise LogicSyntaxError(f"expected a variable name such as $0, found {self.name!r}")
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "_hash", hash(("v", name, self.type)))

    __eq__ = _eq
    __hash__ = _TermBase.__hash__
    __str__ = _TermBase.__str__


@dataclass(frozen=True, slots=True, eq=False)
class Lambda(_TermBase):
    """Abstraction ``(lambda $0:pe body)``."""

    var: Variable
    body: Term
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash(("l", self.var, self.body)))

    __eq__ = _eq
    __hash__ = _TermBase.__hash__
    __str__ = _TermBase.__str__


@dataclass(frozen=True, slots=True, eq=False)
class Application(_TermBase):
    """Application ``(f a b)`` of ``function`` to one or more ``args`` (curried: ``((f a) b)``)."""

    function: Term
    args: tuple[Term, ...]
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.args, tuple):
            object.__setattr__(self, "args", tuple(self.args))
        if not self.args:
            raise LogicSyntaxError("an application needs at least one argument")
        object.__setattr__(self, "_hash", hash(("a", self.function, self.args)))

    __eq__ = _eq
    __hash__ = _TermBase.__hash__
    __str__ = _TermBase.__str__


@dataclass(frozen=True, slots=True, eq=False)
class Conjunction(_TermBase):
    """Conjunction ``(and a b ...)`` of two or more terms (truth values, or a group of entities)."""

    args: tuple[Term, ...]
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.args, tuple):
            object.__setattr__(self, "args", tuple(self.args))
        if len(self.args) < 2:
            raise LogicSyntaxError(f"a conjunction needs at least two conjuncts, found {len(self.args)}")
        object.__setattr__(self, "_hash", hash(("&", self.args)))

    __eq__ = _eq
    __hash__ = _TermBase.__hash__
    __str__ = _TermBase.__str__


Term = Union[Constant, Variable, Lambda, Application, Conjunction]

# the compared fields of each term class, cheapest first
_FIELDS: dict[type, tuple[str, ...]] = {
    Constant: ("name", "type"),
    Variable: ("name", "type"),
    Lambda: ("var", "body"),
    Application: ("args", "function"),
    Conjunction: ("args",),
}


def _print(term: Term, bound: dict[str, Variable], out: list[str]) -> None:
    if isinstance(term, Constant):
        out.append(f"{term.name}:{term.type}")
    elif isinstance(term, Variable):
        if bound.get(term.name) == term:
            out.append("$" + term.name)
        else:
            out.append(f"${term.name}:{term.type}")
    elif isinstance(term, Lambda):
        out.append(f"(lambda ${term.var.name}:{term.var.type} ")
        saved = bound.get(term.var.name)
        bound[term.var.name] = term.var
        _print(term.body, bound, out)
        if saved is None:
            del bound[term.var.name]
        else:
            bound[term.var.name] = saved
        out.append(")")
    elif isinstance(term, Application):
        out.append("(")
        _print(term.function, bound, out)
        for a in term.args:
            out.append(" ")
            _print(a, bound, out)
        out.append(")")
    elif isinstance(term, Conjunction):
        out.append("(and")
        for a in term.args:
            out.append(" ")
            _print(a, bound, out)
        out.append(")")
    else:
        raise TypeError(f"not a term: {term!r}")


# --------------------------------------------------------------------------- parsing


# Real meanings and types nest a few levels deep; the scanner and everything that walks a
# term afterwards (printing, hashing, reduction) recurse, so deeper input is refused here
# with a position instead of overflowing the interpreter's stack later.
MAX_NESTING = 100


class _Scanner:
    """A tiny hand-written scanner; positions map back into the caller's file."""

    __slots__ = ("text", "pos", "path", "line", "column", "source_line", "depth")

    def __init__(self, text: str, path: str | None, line: int, column: int, source_line: str | None) -> None:
        if not isinstance(text, str):
            raise LogicSyntaxError(f"expected text (str), found {type(text).__name__}")
        self.text = text
        self.pos = 0
        self.path = path
        self.line = line
        self.column = column
        self.source_line = source_line
        self.depth = 0

    def enter(self, what: str) -> None:
        """Count one more open bracket; refuse nesting deeper than :data:`MAX_NESTING`."""
        self.depth += 1
        if self.depth > MAX_NESTING:
            raise self.error(f"expected a {what} nested at most {MAX_NESTING} levels deep, found deeper nesting")

    def error(self, message: str, pos: int | None = None) -> LogicSyntaxError:
        p = self.pos if pos is None else pos
        before = self.text[:p]
        nl = before.count("\n")
        lines = self.text.split("\n")
        if nl == 0:
            col = self.column + p
            src = self.source_line if self.source_line is not None else " " * (self.column - 1) + lines[0]
        else:
            col = p - before.rfind("\n")
            src = lines[nl]
        return LogicSyntaxError(message, path=self.path, line=self.line + nl, column=col, source_line=src)

    def at_end(self) -> bool:
        return self.pos >= len(self.text)

    def skip_ws(self) -> None:
        text, n, p = self.text, len(self.text), self.pos
        while p < n and text[p].isspace():
            p += 1
        self.pos = p

    def peek_repr(self) -> str:
        if self.pos >= len(self.text):
            return "end of input"
        m = re.compile(r"[^\s()<>,]+|.").match(self.text, self.pos)
        assert m is not None
        return repr(m.group(0))

    def expect(self, ch: str, what: str) -> None:
        if self.text.startswith(ch, self.pos):
            self.pos += len(ch)
            return
        raise self.error(f"expected {what}, found {self.peek_repr()}")

    def parse_type(self) -> Type:
        if self.text.startswith("<", self.pos):
            self.enter("type")
            self.pos += 1
            self.skip_ws()
            arg = self.parse_type()
            self.skip_ws()
            self.expect(",", "',' between the argument and result of a function type")
            self.skip_ws()
            res = self.parse_type()
            self.skip_ws()
            self.expect(">", "'>' closing a function type")
            self.depth -= 1
            return FunctionType(arg, res)
        m = _TYPE_NAME_RE.match(self.text, self.pos)
        if not m:
            raise self.error(f"expected a type (a name such as 'pe' or '<e,t>'), found {self.peek_repr()}")
        self.pos = m.end()
        return AtomicType(m.group(0))

    def parse_term(self, scope: list[Variable]) -> Term:
        text = self.text
        if self.pos >= len(text):
            raise self.error("expected a term (constant, $variable or '('), found end of input")
        ch = text[self.pos]
        if ch == "(":
            self.enter("term")
            start = self.pos
            self.pos += 1
            self.skip_ws()
            m = re.compile(r"(lambda|and)(?=[\s()]|$)").match(text, self.pos)
            if m and m.group(1) == "lambda":
                self.pos = m.end()
                self.skip_ws()
                if not text.startswith("$", self.pos):
                    raise self.error(f"expected a typed variable such as $0:pe after 'lambda', found {self.peek_repr()}")
                self.pos += 1
                vm = _VAR_NAME_RE.match(text, self.pos)
                if not vm:
                    raise self.error(f"expected a variable name after '$', found {self.peek_repr()}")
                self.pos = vm.end()
                if not text.startswith(":", self.pos):
                    raise self.error(
                        f"expected ':' and a type after the lambda variable ${vm.group(0)}, found {self.peek_repr()}"
                    )
                self.pos += 1
                vtype = self.parse_type()
                var = Variable(vm.group(0), vtype)
                self.skip_ws()
                scope.append(var)
                body = self.parse_term(scope)
                scope.pop()
                self.skip_ws()
                self.expect(")", "')' closing the lambda")
                self.depth -= 1
                return Lambda(var, body)
            if m and m.group(1) == "and":
                self.pos = m.end()
                args = self._parse_args(scope, "')' closing the conjunction")
                if len(args) < 2:
                    raise self.error(f"expected at least two conjuncts after 'and', found {len(args)}", start)
                self.depth -= 1
                return Conjunction(tuple(args))
            if self.pos < len(text) and text[self.pos] == ")":
                raise self.error("expected a term after '(', found ')'")
            fn = self.parse_term(scope)
            args = self._parse_args(scope, "')' closing the application")
            if not args:
                raise self.error("expected at least one argument in an application '(f a ...)', found ')'", self.pos - 1)
            self.depth -= 1
            return Application(fn, tuple(args))
        if ch == "$":
            start = self.pos
            self.pos += 1
            vm = _VAR_NAME_RE.match(text, self.pos)
            if not vm:
                raise self.error(f"expected a variable name after '$', found {self.peek_repr()}")
            self.pos = vm.end()
            name = vm.group(0)
            if text.startswith(":", self.pos):
                self.pos += 1
                return Variable(name, self.parse_type())
            for v in reversed(scope):
                if v.name == name:
                    return v
            raise self.error(f"expected a bound variable or a typed free variable ${name}:type, found unbound ${name}", start)
        m = _NAME_RE.match(text, self.pos)
        if not m:
            raise self.error(f"expected a term (constant name:type, $variable or '('), found {self.peek_repr()}")
        name = m.group(0)
        self.pos = m.end()
        if not text.startswith(":", self.pos):
            raise self.error(f"expected ':' and a type after constant {name!r}, found {self.peek_repr()}")
        self.pos += 1
        return Constant(name, self.parse_type())

    def _parse_args(self, scope: list[Variable], closing: str) -> list[Term]:
        args: list[Term] = []
        while True:
            self.skip_ws()
            if self.pos >= len(self.text):
                raise self.error(f"expected {closing}, found end of input")
            if self.text[self.pos] == ")":
                self.pos += 1
                return args
            args.append(self.parse_term(scope))


def parse_term(
    text: str,
    *,
    path: str | None = None,
    line: int = 1,
    column: int = 1,
    source_line: str | None = None,
) -> Term:
    """Parse a logical form such as ``(lambda $0:pe (deliver:<it,<pe,a>> coffee:it $0))``.

    ``path``, ``line`` and ``column`` say where ``text`` starts in its file, so errors point
    at the right place; ``source_line`` (the whole file line ``text`` starts on) is shown
    under the message. Raises :class:`~ccgparse.errors.LogicSyntaxError`.

    >>> str(parse_term("(and (want:<pe,t> alice:pe) (want:<pe,t> bob:pe))"))
    '(and (want:<pe,t> alice:pe) (want:<pe,t> bob:pe))'
    """
    sc = _Scanner(text, path, line, column, source_line)
    sc.skip_ws()
    term = sc.parse_term([])
    sc.skip_ws()
    if not sc.at_end():
        raise sc.error(f"expected end of term, found {sc.peek_repr()}")
    return term


# --------------------------------------------------------------------------- reduction

_FV_CACHE: dict[Term, frozenset[Variable]] = {}


def free_variables(term: Term) -> frozenset[Variable]:
    """The variables of ``term`` not bound by an enclosing lambda."""
    hit = _FV_CACHE.get(term)
    if hit is not None:
        return hit
    if isinstance(term, Constant):
        res: frozenset[Variable] = frozenset()
    elif isinstance(term, Variable):
        res = frozenset((term,))
    elif isinstance(term, Lambda):
        res = free_variables(term.body) - {term.var}
    elif isinstance(term, Application):
        res = free_variables(term.function).union(*(free_variables(a) for a in term.args))
    elif isinstance(term, Conjunction):
        res = frozenset().union(*(free_variables(a) for a in term.args))
    else:
        raise TypeError(f"not a term: {term!r}")
    if len(_FV_CACHE) > 200_000:
        _FV_CACHE.clear()
    _FV_CACHE[term] = res
    return res


class _Fresh:
    __slots__ = ("n",)

    def __init__(self) -> None:
        self.n = 0

    def var(self, ty: Type, avoid: frozenset[str]) -> Variable:
        while True:
            self.n += 1
            name = f"r{self.n}"
            if name not in avoid:
                return Variable(name, ty)


def _names(vs: Iterable[Variable]) -> frozenset[str]:
    return frozenset(v.name for v in vs)


def _subst(term: Term, var: Variable, value: Term, fresh: _Fresh) -> Term:
    """Capture-avoiding ``term[var := value]``."""
    if isinstance(term, Variable):
        return value if term == var else term
    if isinstance(term, Constant):
        return term
    if var not in free_variables(term):
        return term
    if isinstance(term, Lambda):
        v = term.var
        body = term.body
        fv_value = free_variables(value)
        if v in fv_value or any(f.name == v.name for f in fv_value):
            nv = fresh.var(v.type, _names(fv_value) | _names(free_variables(body)) | {var.name})
            body = _subst(body, v, nv, fresh)
            v = nv
        return Lambda(v, _subst(body, var, value, fresh))
    if isinstance(term, Application):
        return Application(_subst(term.function, var, value, fresh), tuple(_subst(a, var, value, fresh) for a in term.args))
    if isinstance(term, Conjunction):
        return Conjunction(tuple(_subst(a, var, value, fresh) for a in term.args))
    raise TypeError(f"not a term: {term!r}")


class _Steps:
    __slots__ = ("left",)

    def __init__(self, n: int) -> None:
        self.left = n


def _reduce(term: Term, fresh: _Fresh, steps: _Steps, flatten: bool) -> Term:
    if isinstance(term, (Constant, Variable)):
        return term
    if isinstance(term, Lambda):
        body = _reduce(term.body, fresh, steps, flatten)
        return term if body is term.body else Lambda(term.var, body)
    if isinstance(term, Application):
        fn = _reduce(term.function, fresh, steps, flatten)
        args = term.args
        while isinstance(fn, Lambda) and args:
            steps.left -= 1
            if steps.left < 0:
                raise LogicTypeError("beta reduction did not terminate within its step limit (the term is ill-typed)")
            fn = _reduce(_subst(fn.body, fn.var, args[0], fresh), fresh, steps, flatten)
            args = args[1:]
        if not args:
            return fn
        rargs = tuple(_reduce(a, fresh, steps, flatten) for a in args)
        if flatten and isinstance(fn, Application):
            return Application(fn.function, fn.args + rargs)
        return Application(fn, rargs)
    if isinstance(term, Conjunction):
        out: list[Term] = []
        for a in term.args:
            r = _reduce(a, fresh, steps, flatten)
            if flatten and isinstance(r, Conjunction):
                out.extend(r.args)
            else:
                out.append(r)
        return Conjunction(tuple(out))
    raise TypeError(f"not a term: {term!r}")


_STEP_LIMIT = 10_000


def beta_reduce(term: Term) -> Term:
    """The beta-normal form of ``term`` (normal order, capture-avoiding).

    Raises :class:`~ccgparse.errors.LogicTypeError` if reduction does not end within a step
    limit (only possible for ill-typed terms such as ``(lambda $x ($x $x))`` applied to itself).
    """
    return _reduce_guarded(term, flatten=False)


def _reduce_guarded(term: Term, flatten: bool) -> Term:
    try:
        return _reduce(term, _Fresh(), _Steps(_STEP_LIMIT), flatten)
    except RecursionError:
        raise LogicTypeError("beta reduction nested too deeply (the term is ill-typed or far too large)") from None


def _rename(term: Term, env: dict[Variable, Variable], counter: list[int], avoid: frozenset[str]) -> Term:
    if isinstance(term, Constant):
        return term
    if isinstance(term, Variable):
        return env.get(term, term)
    if isinstance(term, Lambda):
        while True:
            name = str(counter[0])
            counter[0] += 1
            if name not in avoid:
                break
        nv = Variable(name, term.var.type)
        saved = env.get(term.var)
        env[term.var] = nv
        body = _rename(term.body, env, counter, avoid)
        if saved is None:
            del env[term.var]
        else:
            env[term.var] = saved
        return Lambda(nv, body)
    if isinstance(term, Application):
        return Application(_rename(term.function, env, counter, avoid), tuple(_rename(a, env, counter, avoid) for a in term.args))
    if isinstance(term, Conjunction):
        return Conjunction(tuple(_rename(a, env, counter, avoid) for a in term.args))
    raise TypeError(f"not a term: {term!r}")


_NORM_CACHE: dict[Term, Term] = {}


def normalize(term: Term) -> Term:
    """Beta-normal form with nested applications and conjunctions flattened and bound
    variables renamed ``$0, $1, ...`` in order of their binders, so that
    ``normalize(a) == normalize(b)`` exactly when ``a`` and ``b`` are alpha-equivalent
    (after beta reduction).

    Raises :class:`~ccgparse.errors.LogicTypeError` like :func:`beta_reduce`.
    """
    hit = _NORM_CACHE.get(term)
    if hit is not None:
        return hit
    reduced = _reduce_guarded(term, flatten=True)
    avoid = _names(free_variables(reduced))
    res = _rename(reduced, {}, [0], avoid)
    if len(_NORM_CACHE) > 200_000:
        _NORM_CACHE.clear()
    _NORM_CACHE[term] = res
    _NORM_CACHE[res] = res
    return res


def alpha_equivalent(a: Term, b: Term) -> bool:
    """Whether ``a`` and ``b`` differ only in the names of bound variables (no reduction)."""
    return _alpha(a, b, {}, {})


def _alpha(a: Term, b: Term, ea: dict[Variable, int], eb: dict[Variable, int]) -> bool:
    if type(a) is not type(b):
        return False
    if isinstance(a, Constant):
        return a == b
    if isinstance(a, Variable):
        assert isinstance(b, Variable)
        ia, ib = ea.get(a), eb.get(b)
        if ia is None and ib is None:
            return a == b
        return ia == ib and a.type == b.type
    if isinstance(a, Lambda):
        assert isinstance(b, Lambda)
        if a.var.type != b.var.type:
            return False
        depth = len(ea) + len(eb)
        sa, sb = ea.get(a.var), eb.get(b.var)
        ea[a.var] = depth
        eb[b.var] = depth
        try:
            return _alpha(a.body, b.body, ea, eb)
        finally:
            if sa is None:
                del ea[a.var]
            else:
                ea[a.var] = sa
            if sb is None:
                del eb[b.var]
            else:
                eb[b.var] = sb
    if isinstance(a, Application):
        assert isinstance(b, Application)
        return (
            len(a.args) == len(b.args)
            and _alpha(a.function, b.function, ea, eb)
            and all(_alpha(x, y, ea, eb) for x, y in zip(a.args, b.args))
        )
    if isinstance(a, Conjunction):
        assert isinstance(b, Conjunction)
        return len(a.args) == len(b.args) and all(_alpha(x, y, ea, eb) for x, y in zip(a.args, b.args))
    return False


# --------------------------------------------------------------------------- typing

_DEFAULT_HIERARCHY = TypeHierarchy()


def type_of(term: Term, hierarchy: TypeHierarchy | None = None) -> Type:
    """The type of ``term`` under ``hierarchy`` (subtypes may stand for supertypes).

    An application ``(f a)`` needs ``f: <x,y>`` and ``a`` of a subtype of ``x``; a
    conjunction of truth values is ``t``, of entities their least common supertype.
    Raises :class:`~ccgparse.errors.LogicTypeError` saying what was expected and found.

    >>> str(type_of(parse_term("(lambda $0:pe (want:<pe,t> $0))")))
    '<pe,t>'
    """
    return _type_of(term, hierarchy or _DEFAULT_HIERARCHY)


def _type_of(term: Term, h: TypeHierarchy) -> Type:
    if isinstance(term, (Constant, Variable)):
        return term.type
    if isinstance(term, Lambda):
        return FunctionType(term.var.type, _type_of(term.body, h))
    if isinstance(term, Application):
        ft = _type_of(term.function, h)
        for a in term.args:
            if not isinstance(ft, FunctionType):
                raise LogicTypeError(f"expected a function to apply to {a}, found {term.function} of type {ft} in {term}")
            at = _type_of(a, h)
            if not h.is_subtype(at, ft.arg):
                raise LogicTypeError(f"expected an argument of type {ft.arg}, found {a} of type {at} in {term}")
            ft = ft.result
        return ft
    if isinstance(term, Conjunction):
        types = [_type_of(a, h) for a in term.args]
        if all(t == TRUTH for t in types):
            return TRUTH
        if any(not isinstance(t, AtomicType) or t == TRUTH for t in types):
            shown = ", ".join(sorted({str(t) for t in types}))
            raise LogicTypeError(f"expected conjuncts all of type t or all entities, found types {shown} in {term}")
        j = h.join(types)
        if j is None:
            raise LogicTypeError(f"expected conjuncts with a common supertype, found {term}")
        return j
    raise TypeError(f"not a term: {term!r}")


def constants(term: Term) -> tuple[Constant, ...]:
    """Each distinct constant of ``term`` once, in order of first appearance (left to right)."""
    seen: dict[Constant, None] = {}

    def walk(t: Term) -> None:
        if isinstance(t, Constant):
            seen.setdefault(t, None)
        elif isinstance(t, Lambda):
            walk(t.body)
        elif isinstance(t, Application):
            walk(t.function)
            for a in t.args:
                walk(a)
        elif isinstance(t, Conjunction):
            for a in t.args:
                walk(a)

    walk(term)
    return tuple(seen)
