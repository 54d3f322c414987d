"""CCG combinators: how two adjacent categories (or one, for type raising) combine.

Each rule works on categories only and says how the meanings combine:

=======  ==========================================  ===========================
rule     categories                                  meaning
=======  ==========================================  ===========================
``>``    ``X/Y  Y      => X``                        ``f a``
``<``    ``Y    X\\Y    => X``                        ``f a``
``>B``   ``X/Y  Y/Z    => X/Z``                      ``lambda z. f (g z)``
``<B``   ``Y\\Z  X\\Y    => X\\Z``                     ``lambda z. f (g z)``
``>B2``  ``X/Y  (Y/Z)/W => (X/Z)/W``                 ``lambda w z. f (g w z)``
``<B2``  ``(Y\\Z)\\W  X\\Y => (X\\Z)\\W``               ``lambda w z. f (g w z)``
``>Bx``  ``X/Y  Y\\Z    => X\\Z`` (crossed, opt-in)    ``lambda z. f (g z)``
``<Bx``  ``Y/Z  X\\Y    => X/Z`` (crossed, opt-in)     ``lambda z. f (g z)``
``>T``   ``X => T/(T\\X)``                            ``lambda F. F a``
``<T``   ``X => T\\(T/X)``                            ``lambda F. F a``
``Φ``    ``conj X => X[conj]``                        ``b``
``<Φ>``  ``X  X[conj] => X``                          ``a`` and ``b`` pointwise
=======  ==========================================  ===========================

Type raising is restricted to the ``(X, T)`` pairs some lexical category actually takes
(:func:`raising_candidates`). Eisner's normal form (:func:`nf_allows`) forbids the output of
a forward composition as the primary functor of a forward rule (and mirror-wise), and a
type-raised category as the functor of plain application, which removes spurious
derivations of the same meaning without removing any meaning.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass

from .category import (
    AtomicCategory,
    Category,
    ComplexCategory,
    category_variables,
    rename_variables,
    substitute,
    unify,
)
from .logic import (
    Application,
    Conjunction,
    FunctionType,
    Lambda,
    Term,
    Type,
    Variable,
    type_of,
)

__all__ = [
    "AnyCategory",
    "CONJ_NAME",
    "Combination",
    "ConjCategory",
    "NF_BC",
    "NF_BT",
    "NF_FC",
    "NF_FT",
    "NF_NONE",
    "RULES",
    "Raising",
    "apply_semantics",
    "combine",
    "coordinate",
    "meaning_type",
    "nf_allows",
    "raise_category",
    "raise_semantics",
    "raising_candidates",
]

#: Every rule name, in a fixed order (their index is the rule code used inside the chart).
RULES: tuple[str, ...] = (">", "<", ">B", "<B", ">B2", "<B2", ">Bx", "<Bx", ">T", "<T", "Φ", "<Φ>")

#: Normal-form tags: how an edge was made, as far as Eisner's constraints care.
NF_NONE, NF_FC, NF_BC, NF_FT, NF_BT = 0, 1, 2, 3, 4

#: The atomic category name of coordinating words such as "and".
CONJ_NAME = "conj"

_FORWARD_PRIMARY = frozenset({">", ">B", ">B2", ">Bx"})
_BACKWARD_PRIMARY = frozenset({"<", "<B", "<B2", "<Bx"})


@dataclass(frozen=True, slots=True)
class ConjCategory:
    """The half-built coordination ``X[conj]``: a conjunction word followed by an ``X``."""

    category: Category

    def __str__(self) -> str:
        inner = str(self.category)
        if isinstance(self.category, ComplexCategory):
            inner = f"({inner})"
        return f"{inner}[conj]"


AnyCategory = Category | ConjCategory


@dataclass(frozen=True, slots=True)
class Combination:
    """One way two categories combine: the rule, the result category, which side is the
    functor in the meaning (``"left"``/``"right"``), the composition degree (0 for
    application) and the normal-form tag of the result."""

    rule: str
    result: AnyCategory
    functor: str
    degree: int
    tag: int


@dataclass(frozen=True, slots=True)
class Raising:
    """A type-raising a lexical category licenses: ``argument`` => ``T/(T\\argument)`` (rule
    ``>T``) or ``T\\(T/argument)`` (``<T``); ``functor_type`` is the meaning type of ``T|argument``."""

    rule: str
    argument: Category
    target: Category
    functor_type: Type


def nf_allows(rule: str, left_tag: int, right_tag: int) -> bool:
    """Eisner's normal-form constraints on the tags of the two children of ``rule``."""
    if left_tag == NF_FC and rule in _FORWARD_PRIMARY:
        return False
    if right_tag == NF_BC and rule in _BACKWARD_PRIMARY:
        return False
    if left_tag == NF_FT and rule == ">":
        return False
    if right_tag == NF_BT and rule == "<":
        return False
    if right_tag == NF_FT and rule in (">B", ">B2", ">Bx"):
        return False
    if left_tag == NF_BT and rule in ("<B", "<B2", "<Bx"):
        return False
    return True


def _apart(left: Category, right: Category) -> Category:
    """Rename the right category's feature variables away from the left's."""
    lv = set(category_variables(left))
    rv = category_variables(right)
    if not lv or not rv:
        return right
    mapping: dict[str, str] = {}
    n = 0
    for v in rv:
        while True:
            n += 1
            cand = f"V{n}"
            if cand not in lv and cand not in rv:
                break
        mapping[v] = cand
    return rename_variables(right, mapping)


def _canonical(cat: AnyCategory) -> AnyCategory:
    inner = cat.category if isinstance(cat, ConjCategory) else cat
    vs = category_variables(inner)
    if not vs:
        return cat
    names = ["X", "Y", "Z", "W"] + [f"X{i}" for i in range(1, len(vs) + 1)]
    mapping = dict(zip(vs, names))
    out = rename_variables(inner, mapping)
    return ConjCategory(out) if isinstance(cat, ConjCategory) else out


def _fwd(c: Category) -> ComplexCategory | None:
    return c if isinstance(c, ComplexCategory) and c.slash == "/" else None


def _bwd(c: Category) -> ComplexCategory | None:
    return c if isinstance(c, ComplexCategory) and c.slash == "\\" else None


def _peel(cat: Category, degree: int) -> tuple[Category, list[tuple[str, Category]]] | None:
    """Split ``((Y|Z1)|Z2)..`` into ``Y`` and ``[(|, Z1), (|, Z2), ..]`` (``degree`` levels)."""
    zs: list[tuple[str, Category]] = []
    for _ in range(degree):
        if not isinstance(cat, ComplexCategory):
            return None
        zs.insert(0, (cat.slash, cat.argument))
        cat = cat.result
    return cat, zs


@functools.lru_cache(maxsize=200_000)
def _compose(
    functor: ComplexCategory, other: Category, degree: int, slash: str, mark: str, crossed: bool, side: str, tag: int
) -> Combination | None:
    """Composition of ``functor`` (the primary) into ``other`` at ``degree``, in either direction.

    ``slash`` is the direction of harmonic composition (``/`` forward, ``\\`` backward) and
    ``mark`` its rule prefix (``>`` or ``<``); crossed composition (degree 1, the other slash)
    only when ``crossed``. ``None`` when the categories do not compose.
    """
    peeled = _peel(other, degree)
    if peeled is None:
        return None
    core, zs = peeled
    slashes = "".join(sl for sl, _ in zs)
    if slashes == slash * degree:
        rule = f"{mark}B" if degree == 1 else f"{mark}B{degree}"
    elif crossed and degree == 1 and slashes != slash:
        rule = f"{mark}Bx"
    else:
        return None
    s = unify(functor.argument, core)
    if s is None:
        return None
    res: Category = functor.result
    for sl, z in zs:
        res = ComplexCategory(res, sl, z)
    return Combination(rule, _canonical(substitute(res, s)), side, degree, tag)


def combine(
    left: AnyCategory,
    right: AnyCategory,
    *,
    composition: bool = True,
    crossed: bool = False,
    coordination: bool = True,
    max_degree: int = 2,
) -> tuple[Combination, ...]:
    """All ways ``left`` and ``right`` (adjacent, in this order) combine (memoised: a pure
    function of the two categories and the switches).

    >>> from ccgparse.category import parse_category as c
    >>> [(x.rule, str(x.result)) for x in combine(c("S/NP"), c("NP/N"))]
    [('>B', 'S/N')]
    """
    out: list[Combination] = []
    if isinstance(left, ConjCategory):
        return ()
    if isinstance(right, ConjCategory):
        if coordination:
            r = _apart(left, right.category)
            s = unify(left, r)
            if s is not None:
                out.append(Combination("<Φ>", _canonical(substitute(left, s)), "both", 0, NF_NONE))
        return tuple(out)
    if coordination and isinstance(left, AtomicCategory) and left.name == CONJ_NAME:
        if not (isinstance(right, AtomicCategory) and right.name == CONJ_NAME):
            out.append(Combination("Φ", ConjCategory(right), "right", 0, NF_NONE))
        return tuple(out)
    right = _apart(left, right)

    lf, rb = _fwd(left), _bwd(right)
    # application
    if lf is not None:
        s = unify(lf.argument, right)
        if s is not None:
            out.append(Combination(">", _canonical(substitute(lf.result, s)), "left", 0, NF_NONE))
    if rb is not None:
        s = unify(rb.argument, left)
        if s is not None:
            out.append(Combination("<", _canonical(substitute(rb.result, s)), "right", 0, NF_NONE))
    if not composition:
        return tuple(out)
    # harmonic composition of degree 1..max_degree, crossed (degree 1) when enabled
    for degree in range(1, max_degree + 1):
        if lf is not None:
            c = _compose(lf, right, degree, "/", ">", crossed, "left", NF_FC)
            if c is not None:
                out.append(c)
        if rb is not None:
            c = _compose(rb, left, degree, "\\", "<", crossed, "right", NF_BC)
            if c is not None:
                out.append(c)
    return tuple(out)


def raising_candidates(typed_categories: Iterable[tuple[Category, Type]]) -> tuple[Raising, ...]:
    """The type raisings licensed by lexical categories (with their meaning types).

    A lexical ``(S\\NP)/NP`` whose meaning has type ``<e,<e,t>>`` licenses ``NP => S/(S\\NP)``
    (functor type ``<e,t>``) and ``NP => (S\\NP)\\((S\\NP)/NP)``. Only atomic arguments are raised.
    """
    found: dict[tuple[str, Category, Category, Type], None] = {}
    for cat, ty in typed_categories:
        cur: Category = cat
        cur_ty: Type = ty
        while isinstance(cur, ComplexCategory) and isinstance(cur_ty, FunctionType):
            if isinstance(cur.argument, AtomicCategory) and cur.argument.name != CONJ_NAME:
                rule = ">T" if cur.slash == "\\" else "<T"
                found.setdefault((rule, cur.argument, cur.result, cur_ty), None)
            cur = cur.result
            cur_ty = cur_ty.result
    return tuple(Raising(rule, arg, target, fty) for rule, arg, target, fty in found)


def raise_category(cat: AnyCategory, raising: Raising) -> Category | None:
    """The raised category of ``cat`` under ``raising``, or ``None`` if ``cat`` is not its argument."""
    if isinstance(cat, ConjCategory) or not isinstance(cat, AtomicCategory):
        return None
    target = _apart(cat, raising.target)
    arg = _apart(cat, raising.argument)
    s = unify(arg, cat)
    if s is None:
        return None
    target = substitute(target, s)
    if raising.rule == ">T":
        out: Category = ComplexCategory(target, "/", ComplexCategory(target, "\\", cat))
    else:
        out = ComplexCategory(target, "\\", ComplexCategory(target, "/", cat))
    res = _canonical(out)
    assert not isinstance(res, ConjCategory)
    return res


# --------------------------------------------------------------------------- meanings


def _arg_types(ty: Type, n: int) -> list[Type] | None:
    out = []
    for _ in range(n):
        if not isinstance(ty, FunctionType):
            return None
        out.append(ty.arg)
        ty = ty.result
    return out


def apply_semantics(comb_functor: str, degree: int, f: Term, g: Term, g_type: Type | None) -> Term | None:
    """The (unreduced) meaning of a binary combination: ``f`` is the functor's meaning,
    ``g`` the other's; for composition of degree ``n`` the result is
    ``lambda z1..zn. f (g z1 .. zn)``, which needs ``g_type``. ``None`` if ``g`` cannot be composed."""
    del comb_functor
    if degree == 0:
        return Application(f, (g,))
    if g_type is None:
        return None
    tys = _arg_types(g_type, degree)
    if tys is None:
        return None
    zs = tuple(Variable(f"c{i}", t) for i, t in enumerate(tys))
    body: Term = Application(f, (Application(g, zs),))
    for z in reversed(zs):
        body = Lambda(z, body)
    return body


def raise_semantics(a: Term, functor_type: Type) -> Term:
    """``lambda F. F a`` with ``F`` of ``functor_type``."""
    fv = Variable("cF", functor_type)
    return Lambda(fv, Application(fv, (a,)))


def coordinate(a: Term, b: Term, ty: Type) -> Term:
    """Pointwise conjunction of two meanings of type ``ty``: ``(and a b)`` for truth values
    and entities, ``lambda x. (and (a x) (b x))`` for functions."""
    if isinstance(ty, FunctionType):
        x = Variable("cx", ty.arg)
        return Lambda(x, coordinate(Application(a, (x,)), Application(b, (x,)), ty.result))
    return Conjunction((a, b))


def meaning_type(term: Term) -> Type:
    """Shorthand for :func:`ccgparse.logic.type_of` without a hierarchy (used in doc examples)."""
    return type_of(term)

