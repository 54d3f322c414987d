"""CCG syntactic categories: atoms with optional features, and functors built with ``/`` and ``\\``.

An atomic category is a name with an optional feature list, ``S``, ``S[dcl]``, ``NP[sg]``;
a feature that starts with an upper-case letter is a *variable* (``S[X]``) that unifies with
any value. ``X/Y`` looks for a ``Y`` to its right, ``X\\Y`` for one to its left; slashes
associate to the left (``S/NP/NP`` is ``(S/NP)/NP``). A category without features matches
the same category with any features (as in CCGbank).

>>> c = parse_category("(S[dcl]\\\\NP)/NP")
>>> str(c), c.arity
('(S[dcl]\\\\NP)/NP', 2)
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Any, Union

from ._state import init_names
from .errors import CategorySyntaxError

__all__ = [
    "AtomicCategory",
    "Category",
    "ComplexCategory",
    "category_variables",
    "is_variable",
    "parse_category",
    "rename_variables",
    "substitute",
    "unify",
]

_NAME_RE = re.compile(r"[A-Za-z][A-Za-z0-9_]*")
_FEATURE_RE = re.compile(r"[A-Za-z0-9_]+")


def is_variable(feature: str) -> bool:
    """Whether a feature is a variable (starts with an upper-case letter, e.g. ``X``)."""
    return feature[:1].isupper()


@dataclass(frozen=True, slots=True, eq=False)
class AtomicCategory:
    """An atomic category such as ``N``, ``NP[sg]`` or ``S[X]`` (``X`` a feature variable)."""

    name: str
    features: tuple[str, ...] = ()
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not _NAME_RE.fullmatch(self.name):
            raise CategorySyntaxError(f"expected a category name (a letter, then letters/digits/_), found {self.name!r}")
        feats = self.features
        if isinstance(feats, str):
            feats = (feats,)
        feats = tuple(feats)
        for f in feats:
            if not isinstance(f, str) or not _FEATURE_RE.fullmatch(f):
                raise CategorySyntaxError(f"expected a feature (letters, digits, _), found {f!r}")
        object.__setattr__(self, "features", feats)
        object.__setattr__(self, "_hash", hash(("A", self.name, feats)))

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if type(other) is not AtomicCategory:
            return NotImplemented
        return self._hash == other._hash and self.name == other.name and self.features == other.features

    def __hash__(self) -> int:
        return self._hash

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # a constructor call: the cached hash hashes strings, which differ from process to process
        return (type(self), tuple(getattr(self, name) for name in init_names(type(self))))

    @property
    def arity(self) -> int:
        """Number of arguments (0 for an atom)."""
        return 0

    def __str__(self) -> str:
        if self.features:
            return f"{self.name}[{','.join(self.features)}]"
        return self.name


@dataclass(frozen=True, slots=True, eq=False)
class ComplexCategory:
    """A functor ``result/argument`` (argument to the right) or ``result\\argument`` (to the left)."""

    result: Category
    slash: str
    argument: Category
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.slash not in ("/", "\\"):
            raise CategorySyntaxError(f"expected a slash '/' or '\\', found {self.slash!r}")
        if not isinstance(self.result, (AtomicCategory, ComplexCategory)) or not isinstance(
            self.argument, (AtomicCategory, ComplexCategory)
        ):
            raise CategorySyntaxError("expected categories as result and argument of a functor")
        object.__setattr__(self, "_hash", hash(("C", self.result, self.slash, self.argument)))

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if type(other) is not ComplexCategory:
            return NotImplemented
        return (
            self._hash == other._hash
            and self.slash == other.slash
            and self.argument == other.argument
            and self.result == other.result
        )

    def __hash__(self) -> int:
        return self._hash

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        # a constructor call: the cached hash hashes strings, which differ from process to process
        return (type(self), tuple(getattr(self, name) for name in init_names(type(self))))

    @property
    def arity(self) -> int:
        """Number of arguments before an atomic result is reached."""
        return 1 + self.result.arity

    @property
    def forward(self) -> bool:
        """True for ``/`` (argument to the right)."""
        return self.slash == "/"

    def __str__(self) -> str:
        r = str(self.result)
        a = str(self.argument)
        if isinstance(self.result, ComplexCategory):
            r = f"({r})"
        if isinstance(self.argument, ComplexCategory):
            a = f"({a})"
        return f"{r}{self.slash}{a}"


Category = Union[AtomicCategory, ComplexCategory]


# --------------------------------------------------------------------------- parsing


# Real categories take a handful of arguments; printing, hashing and unifying a category
# recurse over it, so larger ones are refused here with a position instead of overflowing
# the interpreter's stack later.
MAX_CATEGORY_SIZE = 100


class _CatScanner:
    __slots__ = ("text", "pos", "path", "line", "column", "source_line", "size")

    def __init__(self, text: str, path: str | None, line: int, column: int, source_line: str | None) -> None:
        self.text = text
        self.pos = 0
        self.path = path
        self.line = line
        self.column = column
        self.source_line = source_line
        self.size = 0

    def grow(self) -> None:
        """Count one more slash or bracket; refuse categories beyond :data:`MAX_CATEGORY_SIZE`."""
        self.size += 1
        if self.size > MAX_CATEGORY_SIZE:
            raise self.error(
                f"expected a category of at most {MAX_CATEGORY_SIZE} slashes and brackets, found a larger one"
            )

    def error(self, message: str) -> CategorySyntaxError:
        src = self.source_line if self.source_line is not None else " " * (self.column - 1) + self.text.split("\n")[0]
        return CategorySyntaxError(message, path=self.path, line=self.line, column=self.column + self.pos, source_line=src)

    def found(self) -> str:
        if self.pos >= len(self.text):
            return "end of input"
        return repr(self.text[self.pos])

    def ws(self) -> None:
        while self.pos < len(self.text) and self.text[self.pos] in " \t":
            self.pos += 1

    def category(self) -> Category:
        cat = self.primary()
        while True:
            self.ws()
            if self.pos < len(self.text) and self.text[self.pos] in "/\\":
                slash = self.text[self.pos]
                self.grow()
                self.pos += 1
                self.ws()
                cat = ComplexCategory(cat, slash, self.primary())
            else:
                return cat

    def primary(self) -> Category:
        self.ws()
        text = self.text
        if self.pos < len(text) and text[self.pos] == "(":
            self.grow()
            self.pos += 1
            cat = self.category()
            self.ws()
            if self.pos >= len(text) or text[self.pos] != ")":
                raise self.error(f"expected ')' or a slash, found {self.found()}")
            self.pos += 1
            return cat
        m = _NAME_RE.match(text, self.pos)
        if not m:
            raise self.error(f"expected a category (a name such as NP, or '('), found {self.found()}")
        self.pos = m.end()
        feats: list[str] = []
        if self.pos < len(text) and text[self.pos] == "[":
            self.pos += 1
            while True:
                self.ws()
                fm = _FEATURE_RE.match(text, self.pos)
                if not fm:
                    raise self.error(f"expected a feature such as 'dcl' or a variable such as 'X', found {self.found()}")
                feats.append(fm.group(0))
                self.pos = fm.end()
                self.ws()
                if self.pos < len(text) and text[self.pos] == ",":
                    self.pos += 1
                    continue
                if self.pos < len(text) and text[self.pos] == "]":
                    self.pos += 1
                    break
                raise self.error(f"expected ',' or ']' in a feature list, found {self.found()}")
        return AtomicCategory(m.group(0), tuple(feats))


def parse_category(
    text: str,
    *,
    path: str | None = None,
    line: int = 1,
    column: int = 1,
    source_line: str | None = None,
) -> Category:
    """Parse a category such as ``(S\\NP)/NP`` or ``S[X]/S[X]``.

    ``path``/``line``/``column`` give where ``text`` starts in its file and ``source_line``
    the whole file line, for the error message. Raises
    :class:`~ccgparse.errors.CategorySyntaxError`.

    >>> str(parse_category("S/NP/NP"))
    '(S/NP)/NP'
    """
    if not isinstance(text, str):
        raise CategorySyntaxError(f"expected text (str), found {type(text).__name__}")
    sc = _CatScanner(text, path, line, column, source_line)
    cat = sc.category()
    sc.ws()
    if sc.pos < len(text):
        raise sc.error(f"expected a slash or end of category, found {sc.found()}")
    return cat


# --------------------------------------------------------------------------- unification

Substitution = dict[str, str]


def _walk(f: str, s: Substitution) -> str:
    while is_variable(f) and f in s:
        f = s[f]
    return f


def _unify_features(fa: tuple[str, ...], fb: tuple[str, ...], s: Substitution) -> bool:
    if not fa or not fb:
        return True
    if len(fa) != len(fb):
        return False
    for x, y in zip(fa, fb):
        x, y = _walk(x, s), _walk(y, s)
        if x == y:
            continue
        if is_variable(x):
            s[x] = y
        elif is_variable(y):
            s[y] = x
        else:
            return False
    return True


def unify(a: Category, b: Category, subst: Substitution | None = None) -> Substitution | None:
    """Unify two categories (their variables must already be apart); return the feature
    substitution, or ``None`` if they do not match. Features absent on either side match.

    >>> unify(parse_category("S[X]"), parse_category("S[dcl]"))
    {'X': 'dcl'}
    """
    s: Substitution = {} if subst is None else subst
    stack = [(a, b)]
    while stack:
        x, y = stack.pop()
        if x is y:
            continue
        if isinstance(x, AtomicCategory):
            if not isinstance(y, AtomicCategory) or x.name != y.name:
                return None
            if not _unify_features(x.features, y.features, s):
                return None
        else:
            if not isinstance(y, ComplexCategory) or x.slash != y.slash:
                return None
            stack.append((x.argument, y.argument))
            stack.append((x.result, y.result))
    return s


def substitute(cat: Category, subst: Substitution) -> Category:
    """Replace bound feature variables in ``cat`` by their values."""
    if not subst:
        return cat
    if isinstance(cat, AtomicCategory):
        if not cat.features:
            return cat
        feats = tuple(_walk(f, subst) for f in cat.features)
        return cat if feats == cat.features else AtomicCategory(cat.name, feats)
    r = substitute(cat.result, subst)
    a = substitute(cat.argument, subst)
    if r is cat.result and a is cat.argument:
        return cat
    return ComplexCategory(r, cat.slash, a)


def category_variables(cat: Category) -> tuple[str, ...]:
    """The feature variables of ``cat``, in order of first appearance."""
    hit = _VARS_CACHE.get(cat)
    if hit is not None:
        return hit
    res = _category_variables(cat)
    if len(_VARS_CACHE) > 100_000:
        _VARS_CACHE.clear()
    _VARS_CACHE[cat] = res
    return res


_VARS_CACHE: dict[Category, tuple[str, ...]] = {}


def _category_variables(cat: Category) -> tuple[str, ...]:
    out: dict[str, None] = {}

    def walk(c: Category) -> None:
        if isinstance(c, AtomicCategory):
            for f in c.features:
                if is_variable(f):
                    out.setdefault(f, None)
        else:
            walk(c.result)
            walk(c.argument)

    walk(cat)
    return tuple(out)


def rename_variables(cat: Category, mapping: dict[str, str]) -> Category:
    """Rename feature variables by ``mapping`` (names not in it stay)."""
    if isinstance(cat, AtomicCategory):
        if not cat.features:
            return cat
        feats = tuple(mapping.get(f, f) if is_variable(f) else f for f in cat.features)
        return cat if feats == cat.features else AtomicCategory(cat.name, feats)
    r = rename_variables(cat.result, mapping)
    a = rename_variables(cat.argument, mapping)
    if r is cat.result and a is cat.argument:
        return cat
    return ComplexCategory(r, cat.slash, a)
