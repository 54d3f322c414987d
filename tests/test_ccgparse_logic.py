"""Typed lambda calculus: parsing, printing, reduction, alpha-equivalence, typing."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ccgparse.errors import CCGParseError, LogicSyntaxError, LogicTypeError, TypeFileError
from ccgparse.logic import (
    Application,
    AtomicType,
    Conjunction,
    Constant,
    FunctionType,
    Lambda,
    Term,
    Type,
    TypeHierarchy,
    Variable,
    alpha_equivalent,
    beta_reduce,
    constants,
    free_variables,
    normalize,
    parse_term,
    parse_type,
    type_of,
)

PE, IT, TH, T, E = (AtomicType(n) for n in ("pe", "it", "th", "t", "e"))
H = TypeHierarchy.from_text("# people and items are things\npe < th\nit < ob\nro < th\n")

# --------------------------------------------------------------------------- strategies

atomic_types = st.sampled_from([PE, IT, T, E, AtomicType("ro")])
types: st.SearchStrategy[Type] = st.recursive(
    atomic_types, lambda inner: st.builds(FunctionType, inner, inner), max_leaves=4
)
const_names = st.sampled_from(["alice", "coffee", "bring", "want", "conference_room", "x1", "t-shirt"])
var_names = st.sampled_from(["0", "1", "2", "x", "y"])


def any_terms() -> st.SearchStrategy[Term]:
    """Random (not necessarily well-typed) terms, with free and shadowed variables."""
    leaves = st.one_of(st.builds(Constant, const_names, types), st.builds(Variable, var_names, types))
    return st.recursive(
        leaves,
        lambda inner: st.one_of(
            st.builds(Lambda, st.builds(Variable, var_names, types), inner),
            st.builds(Application, inner, st.lists(inner, min_size=1, max_size=3).map(tuple)),
            st.builds(Conjunction, st.lists(inner, min_size=2, max_size=3).map(tuple)),
        ),
        max_leaves=12,
    )


@st.composite
def typed_term(draw: st.DrawFn, ty: Type, env: tuple[Variable, ...] = (), depth: int = 3) -> Term:
    """A well-typed term of type ``ty`` whose free variables come from ``env``."""
    options = ["const"]
    if any(v.type == ty for v in env):
        options.append("var")
    if depth > 0:
        options += ["app", "redex"]
        if isinstance(ty, FunctionType):
            options.append("lam")
        if ty == T:
            options.append("and")
    kind = draw(st.sampled_from(options))
    if kind == "const":
        return Constant(draw(const_names), ty)
    if kind == "var":
        return draw(st.sampled_from([v for v in env if v.type == ty]))
    if kind == "lam":
        assert isinstance(ty, FunctionType)
        v = Variable(draw(var_names), ty.arg)
        return Lambda(v, draw(typed_term(ty.result, env + (v,), depth - 1)))
    if kind == "and":
        return Conjunction((draw(typed_term(T, env, depth - 1)), draw(typed_term(T, env, depth - 1))))
    arg_ty = draw(atomic_types)
    arg = draw(typed_term(arg_ty, env, depth - 1))
    if kind == "app":
        fn = draw(typed_term(FunctionType(arg_ty, ty), env, depth - 1))
        return Application(fn, (arg,))
    v = Variable(draw(var_names), arg_ty)
    body = draw(typed_term(ty, env + (v,), depth - 1))
    return Application(Lambda(v, body), (arg,))


def rename_bound(term: Term, prefix: str, env: dict[Variable, Variable] | None = None) -> Term:
    """Rename every binder to a fresh unique name (an alpha-equivalent copy)."""
    env = {} if env is None else env
    if isinstance(term, Constant):
        return term
    if isinstance(term, Variable):
        return env.get(term, term)
    if isinstance(term, Lambda):
        nv = Variable(f"{prefix}{len(env)}_{id(term) % 997}", term.var.type)
        inner = dict(env)
        inner[term.var] = nv
        return Lambda(nv, rename_bound(term.body, prefix, inner))
    if isinstance(term, Application):
        return Application(rename_bound(term.function, prefix, env), tuple(rename_bound(a, prefix, env) for a in term.args))
    assert isinstance(term, Conjunction)
    return Conjunction(tuple(rename_bound(a, prefix, env) for a in term.args))


# --------------------------------------------------------------------------- properties


@settings(max_examples=300, deadline=None)
@given(any_terms())
def test_printed_terms_parse_back_equal(term: Term) -> None:
    """Every printed term, including free and shadowed variables, parses back to an equal term."""
    assert parse_term(str(term)) == term


@settings(max_examples=200, deadline=None)
@given(types)
def test_printed_types_parse_back_equal(ty: Type) -> None:
    """Every printed type parses back to an equal type."""
    assert parse_type(str(ty)) == ty


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_beta_reduction_preserves_type(data: st.DataObject) -> None:
    """Beta reduction (and normalisation) of a well-typed term keeps its type."""
    ty = data.draw(types)
    term = data.draw(typed_term(ty))
    assert type_of(term, H) == ty
    assert type_of(beta_reduce(term), H) == ty
    assert type_of(normalize(term), H) == ty


@settings(max_examples=200, deadline=None)
@given(st.data())
def test_alpha_equivalent_terms_normalise_equal(data: st.DataObject) -> None:
    """A copy with every bound variable renamed is alpha-equivalent and normalises to the same term."""
    term = data.draw(typed_term(data.draw(types)))
    copy = rename_bound(term, "q")
    assert alpha_equivalent(term, copy)
    assert normalize(term) == normalize(copy)


@settings(max_examples=100, deadline=None)
@given(st.data())
def test_normal_form_has_no_redex(data: st.DataObject) -> None:
    """The normal form of a well-typed term contains no application of a lambda."""
    term = normalize(data.draw(typed_term(data.draw(types))))

    def redex_free(t: Term) -> bool:
        if isinstance(t, Application):
            return not isinstance(t.function, Lambda) and redex_free(t.function) and all(map(redex_free, t.args))
        if isinstance(t, Lambda):
            return redex_free(t.body)
        if isinstance(t, Conjunction):
            return all(map(redex_free, t.args))
        return True

    assert redex_free(term)


# --------------------------------------------------------------------------- hand-derived examples


def test_beta_reduction_substitutes_argument() -> None:
    """((lambda x (lambda y (deliver y x))) alice) reduces to (lambda y (deliver y alice))."""
    t = parse_term("((lambda $0:pe (lambda $1:it (deliver:<it,<pe,t>> $1 $0))) alice:pe)")
    assert normalize(t) == parse_term("(lambda $0:it (deliver:<it,<pe,t>> $0 alice:pe))")


def test_beta_reduction_avoids_capture() -> None:
    """Substituting a free $1 under a binder named $1 renames the binder instead of capturing."""
    t = parse_term("((lambda $0:pe (lambda $1:pe (knows:<pe,<pe,t>> $0 $1))) $1:pe)")
    r = beta_reduce(t)
    assert isinstance(r, Lambda)
    assert r.var.name != "1"
    assert free_variables(r) == {Variable("1", PE)}
    assert alpha_equivalent(r, parse_term("(lambda $9:pe (knows:<pe,<pe,t>> $1:pe $9))"))


def test_normalize_flattens_curried_application_and_conjunction() -> None:
    """((f a) b) normalises to (f a b); (and a (and b c)) to (and a b c)."""
    assert normalize(parse_term("((f:<it,<pe,t>> coffee:it) alice:pe)")) == parse_term("(f:<it,<pe,t>> coffee:it alice:pe)")
    assert normalize(parse_term("(and p:t (and q:t r:t))")) == parse_term("(and p:t q:t r:t)")


def test_non_terminating_reduction_raises_type_error() -> None:
    """The ill-typed omega term does not hang: it raises LogicTypeError."""
    w = "(lambda $0:e ($0 $0))"
    with pytest.raises(LogicTypeError):
        normalize(parse_term(f"({w} {w})"))


def test_subtype_argument_is_accepted() -> None:
    """A pe argument fits a function expecting th (pe < th); an it argument does not."""
    assert type_of(parse_term("(near:<th,t> alice:pe)"), H) == T
    with pytest.raises(LogicTypeError, match="expected an argument of type th, found coffee:it of type it"):
        type_of(parse_term("(near:<th,t> coffee:it)"), H)


def test_function_subtyping_is_contravariant() -> None:
    """<th,t> is a subtype of <pe,t>, not the other way round."""
    assert H.is_subtype(FunctionType(TH, T), FunctionType(PE, T))
    assert not H.is_subtype(FunctionType(PE, T), FunctionType(TH, T))


def test_every_entity_type_is_below_e_but_t_is_not() -> None:
    """e is the implicit root of the atomic entity types; t stays apart."""
    assert H.is_subtype(PE, E) and H.is_subtype(AtomicType("zz"), E)
    assert not H.is_subtype(T, E)


def test_conjunction_of_entities_types_to_common_supertype() -> None:
    """(and alice:pe kitchen:ro) has type th, the least common supertype."""
    assert type_of(parse_term("(and alice:pe kitchen:ro)"), H) == TH


def test_constants_in_order_of_first_appearance() -> None:
    """constants() lists each constant once, left to right."""
    t = parse_term("(deliver:<it,<pe,a>> coffee:it (and alice:pe coffee:it))")
    assert [c.name for c in constants(t)] == ["deliver", "coffee", "alice"]


def test_variable_dollar_prefix_is_optional() -> None:
    """Variable('$0', t) and Variable('0', t) are the same variable."""
    assert Variable("$0", T) == Variable("0", T)
    assert str(Lambda(Variable("0", T), Variable("0", T))) == "(lambda $0:t $0)"


# --------------------------------------------------------------------------- bad input tables

BAD_TERMS = [
    ("", "expected a term"),
    ("coffee", "expected ':' and a type after constant 'coffee'"),
    ("coffee:", "expected a type"),
    ("(lambda $0 x:e)", "expected ':' and a type after the lambda variable $0"),
    ("(lambda x:e x:e)", "expected a typed variable such as $0:pe after 'lambda'"),
    ("(f:<e,t> a:e", "expected ')' closing the application, found end of input"),
    ("(f:<e,t>)", "expected at least one argument"),
    ("(and p:t)", "expected at least two conjuncts"),
    ("$0", "unbound $0"),
    ("f:<e,t", "expected '>' closing a function type"),
    ("f:<e t>", "expected ',' between the argument and result"),
    ("a:e b:e", "expected end of term, found 'b:e'"),
    ("()", "expected a term after '('"),
]


@pytest.mark.parametrize("text,fragment", BAD_TERMS)
def test_bad_terms_report_what_was_expected(text: str, fragment: str) -> None:
    """Each malformed logical form raises LogicSyntaxError (a ValueError) naming what was expected."""
    with pytest.raises(LogicSyntaxError) as info:
        parse_term(text)
    assert isinstance(info.value, ValueError)
    assert fragment in info.value.message


def test_term_error_position_is_offset_into_file() -> None:
    """A term parsed from column 10 of line 3 reports path:3:col with the caret under the problem."""
    line = "give :- N : (lambda $0 x:e)"
    col = line.index("(") + 1
    with pytest.raises(LogicSyntaxError) as info:
        parse_term(line[col - 1:], path="lex.ccg", line=3, column=col, source_line=line)
    e = info.value
    assert (e.path, e.line, e.column) == ("lex.ccg", 3, line.index("$0") + 3)
    rendered = str(e).splitlines()
    assert rendered[0].startswith(f"lex.ccg:3:{line.index('$0') + 3}: expected ':'")
    assert rendered[1].strip() == line
    assert rendered[2].index("^") - rendered[1].index("g") == line.index("$0") + 2


BAD_TYPE_FILES = [
    ("pe <\n", 1, "expected a supertype name after '<', found end of line"),
    ("pe < th\nit th\n", 2, "expected '<' after type 'it', found 'th'"),
    ("pe < pe\n", 1, "cannot be its own supertype"),
    ("pe < th,\n", 1, "expected a supertype name after ','"),
    ("a < b\nb < c\nc < a\n", 1, "cycle"),
    ("p-e < th\n", 1, "expected a type name"),
    ("t < e\n", 1, "truth-value type"),
]


@pytest.mark.parametrize("text,line,fragment", BAD_TYPE_FILES)
def test_bad_type_files_report_line_and_message(text: str, line: int, fragment: str) -> None:
    """Each malformed types file raises TypeFileError at path:line with what was expected."""
    with pytest.raises(TypeFileError) as info:
        TypeHierarchy.from_text(text, path="types.txt")
    assert isinstance(info.value, CCGParseError) and isinstance(info.value, ValueError)
    assert info.value.line == line
    assert fragment in info.value.message
    assert str(info.value).startswith(f"types.txt:{line}:")
