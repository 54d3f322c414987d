"""Export a lexicon to NLTK's CCG lexicon format, and read NLTK's meanings back as our terms.

NLTK (``nltk.ccg``) serves as an independent oracle: the same entries, parsed
by NLTK's ``CCGChartParser``, must give the same meanings as ours when both use
application only. :func:`to_nltk` writes ``nltk.ccg.lexicon.fromstring`` text
(``word => category {semantics}``, lambdas as ``\\x0.body``); NLTK's lexicon has
no multi-word entries, so a phrase is exported as one word joined by ``_`` and
:meth:`NltkLexicon.tokens` joins such phrases in a sentence (longest first).

NLTK's semantics are untyped, so :func:`from_nltk` gives constants back their
types from the exported entries, and :meth:`NltkLexicon.typed_meaning` replays an
NLTK derivation on our typed terms so that derivations whose meaning is
ill-typed (which NLTK keeps, and we prune) can be told apart.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from ccgparse.category import AtomicCategory, Category, ComplexCategory
from ccgparse.errors import CCGParseError
from ccgparse.lexentry import LexicalEntry
from ccgparse.logic import (
    Application,
    Conjunction,
    Constant,
    FunctionType,
    Lambda,
    Term,
    Type,
    TypeHierarchy,
    Variable,
    normalize,
    type_of,
)

__all__ = ["NltkLexicon", "from_nltk", "nltk_category", "nltk_semantics", "nltk_variants", "to_nltk"]

_NLTK_VAR = re.compile(r"^(?:[a-df-z]\d*|e\d*|[A-Z]\d*)$")
_NLTK_RESERVED = frozenset({"and", "or", "not", "all", "exists", "some", "iota", "implies", "iff", "lambda"})
_PLAIN = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


def nltk_category(cat: Category) -> str:
    """Our category in NLTK's syntax (fully parenthesised; features as ``S[to]``).

    Raises:
        ValueError: for features NLTK cannot write (it allows letters only).
    """
    if isinstance(cat, AtomicCategory):
        for f in cat.features:
            if not f.isalpha():
                raise ValueError(f"NLTK features are letters only, cannot export {cat}")
        return f"{cat.name}[{','.join(cat.features)}]" if cat.features else cat.name
    assert isinstance(cat, ComplexCategory)
    return f"({nltk_category(cat.result)}{cat.slash}{nltk_category(cat.argument)})"


def _const_name(name: str) -> str:
    if _PLAIN.match(name) and not _NLTK_VAR.match(name) and name.lower() not in _NLTK_RESERVED:
        return name
    return "c_" + re.sub(r"[^A-Za-z0-9_]", lambda m: f"_{ord(m.group(0)):x}_", name)


def nltk_semantics(term: Term) -> str:
    """Our term in NLTK's lambda syntax: ``\\x0.delivery(x0,alice)``; types are dropped."""
    names: dict[Variable, str] = {}
    counter = [0]

    def var_name(v: Variable) -> str:
        if v not in names:
            prefix = "F" if isinstance(v.type, FunctionType) else "x"
            names[v] = f"{prefix}{counter[0]}"
            counter[0] += 1
        return names[v]

    def show(t: Term) -> str:
        if isinstance(t, Constant):
            return _const_name(t.name)
        if isinstance(t, Variable):
            return var_name(t)
        if isinstance(t, Lambda):
            return f"(\\{var_name(t.var)}.{show(t.body)})"
        if isinstance(t, Application):
            fn = show(t.function)
            if not isinstance(t.function, (Constant, Variable)):
                fn = f"({fn})" if not fn.startswith("(") else fn
            return f"{fn}({','.join(show(a) for a in t.args)})"
        if isinstance(t, Conjunction):
            return "(" + " & ".join(show(a) for a in t.args) + ")"
        raise TypeError(f"not a term: {t!r}")

    return show(term)


@dataclass
class NltkLexicon:
    """An exported lexicon: the text for ``nltk.ccg.lexicon.fromstring`` plus what is needed to read results back."""

    text: str
    entries: tuple[LexicalEntry, ...]
    start: str
    phrases: dict[tuple[str, ...], str] = field(default_factory=dict)
    constants: dict[str, Constant] = field(default_factory=dict)
    _order: dict[str, list[LexicalEntry]] = field(default_factory=dict, repr=False)
    _lexicon: Any = field(default=None, repr=False)

    def lexicon(self) -> Any:
        """The ``nltk.ccg.lexicon.CCGLexicon`` (built once)."""
        if self._lexicon is None:
            from nltk.ccg import lexicon as nltk_lexicon

            self._lexicon = nltk_lexicon.fromstring(self.text, include_semantics=True)
        return self._lexicon

    def with_start(self, start: str) -> NltkLexicon:
        """The same lexicon with another start (root) category, e.g. ``NP`` for short answers."""
        lines = self.text.split("\n")
        prims = [p.strip() for p in lines[0][2:].split(",")]
        if start in prims:
            prims.remove(start)
        lines[0] = ":- " + ", ".join([start] + prims)
        return NltkLexicon("\n".join(lines), self.entries, start, self.phrases, self.constants, self._order)

    def tokens(self, tokens: Sequence[str]) -> list[str]:
        """Our tokens as NLTK words: multi-word phrases of the lexicon joined (longest match first)."""
        out: list[str] = []
        i = 0
        longest = max((len(p) for p in self.phrases), default=1)
        while i < len(tokens):
            for n in range(min(longest, len(tokens) - i), 1, -1):
                joined = self.phrases.get(tuple(tokens[i : i + n]))
                if joined is not None:
                    out.append(joined)
                    i += n
                    break
            else:
                out.append(tokens[i])
                i += 1
        return out

    def entry_of(self, token: Any, word: str) -> LexicalEntry:
        """Our entry behind an NLTK leaf token of ``word``."""
        nltk_tokens = self.lexicon().categories(word)
        for nt, ours in zip(nltk_tokens, self._order[word]):
            if nt is token:
                return ours
        raise KeyError(f"no exported entry for NLTK token {token} of {word!r}")

    def typed_meaning(self, tree: Any, hierarchy: TypeHierarchy) -> Term | None:
        """Replay an NLTK derivation tree on our typed terms; ``None`` if some step is ill-typed.

        Only application (``>`` and ``<``) is replayed; other rules raise ``ValueError``.
        """
        label = tree.label()
        rule = label[1]
        if rule == "Leaf":
            child = tree[0]
            word = child[0] if not isinstance(child, str) else child
            return self.entry_of(label[0], str(word)).semantics
        parts = [self.typed_meaning(c, hierarchy) for c in tree]
        if any(p is None for p in parts):
            return None
        if rule == ">":
            fn, arg = parts
        elif rule == "<":
            arg, fn = parts
        else:
            raise ValueError(f"cannot replay NLTK rule {rule!r} (application only)")
        application = Application(fn, (arg,))  # type: ignore[arg-type]
        try:
            # check the application itself: reduction may drop an argument of the wrong type
            type_of(application, hierarchy)
            return normalize(application)
        except CCGParseError:
            return None


def to_nltk(entries: Iterable[LexicalEntry], start: str = "S") -> NltkLexicon:
    """Export ``entries`` to NLTK's lexicon format with start category ``start``.

    Raises:
        ValueError: for an entry NLTK cannot express (a feature with digits, a variable feature).
    """
    entries = tuple(entries)
    prims: dict[str, None] = {start: None}
    phrases: dict[tuple[str, ...], str] = {}
    constants: dict[str, Constant] = {}
    order: dict[str, list[LexicalEntry]] = {}
    lines: list[str] = []

    def atoms(c: Category) -> None:
        if isinstance(c, AtomicCategory):
            prims.setdefault(c.name, None)
        else:
            atoms(c.result)
            atoms(c.argument)

    def collect(t: Term) -> None:
        if isinstance(t, Constant):
            constants.setdefault(_const_name(t.name), t)
        elif isinstance(t, Lambda):
            collect(t.body)
        elif isinstance(t, Application):
            collect(t.function)
            for a in t.args:
                collect(a)
        elif isinstance(t, Conjunction):
            for a in t.args:
                collect(a)

    for e in entries:
        word = "_".join(e.tokens)
        if len(e.tokens) > 1:
            phrases[e.tokens] = word
        if not re.fullmatch(r"[^\s{}#=]+", word) or word.endswith("-"):
            raise ValueError(f"NLTK cannot hold the word {word!r}")
        atoms(e.category)
        collect(e.semantics)
        order.setdefault(word, []).append(e)
        lines.append(f"{word} => {nltk_category(e.category)} {{{nltk_semantics(e.semantics)}}}")
    head = ":- " + ", ".join(prims)
    return NltkLexicon("\n".join([head, *lines]) + "\n", entries, start, phrases, constants, order)


def nltk_variants(
    entries: Iterable[LexicalEntry], words: Iterable[str] | None = None, start: str = "S", limit: int = 256
) -> list[NltkLexicon]:
    """Exports that together hold every entry, one entry per (phrase, category) in each.

    NLTK's chart keys a leaf by (position, category), so two entries of one word with
    the same category but different meanings (``take`` as delivery and as guidance)
    collapse into the first one. Parsing with each of these lexicons and taking the
    union gives NLTK every entry. ``words`` restricts the entries to phrases made of
    those words (a sentence's), which keeps the number of variants small.

    Raises:
        ValueError: if more than ``limit`` variants would be needed.
    """
    import itertools

    wanted = None if words is None else set(words)
    groups: dict[tuple[tuple[str, ...], Category], list[LexicalEntry]] = {}
    for e in entries:
        if wanted is not None and not set(e.tokens) <= wanted:
            continue
        groups.setdefault((e.tokens, e.category), []).append(e)
    choices = list(groups.values())
    count = 1
    for c in choices:
        count *= len(c)
    if count > limit:
        raise ValueError(f"{count} NLTK lexicon variants needed (more than {limit})")
    return [to_nltk(pick, start) for pick in itertools.product(*choices)] if choices else [to_nltk((), start)]


def from_nltk(expression: Any, constants: dict[str, Constant], types: dict[str, Type] | None = None) -> Term:
    """Turn an NLTK semantic expression back into our term, typing constants from ``constants``.

    Lambda variables get the types in ``types`` (by NLTK variable name) when given,
    else the type their first use as an argument of a typed constant requires.

    Raises:
        ValueError: for an NLTK expression kind we do not have (quantifiers, negation ...)
            or an unknown constant.
    """
    from nltk.sem import logic as L

    var_types: dict[str, Type] = dict(types or {})

    def infer(e: Any) -> None:
        if isinstance(e, L.ApplicationExpression):
            fn, args = e.uncurry()
            if isinstance(fn, L.ConstantExpression) and str(fn.variable) in constants:
                t: Type = constants[str(fn.variable)].type
                for a in args:
                    if not isinstance(t, FunctionType):
                        break
                    if isinstance(a, L.AbstractVariableExpression) and not isinstance(a, L.ConstantExpression):
                        var_types.setdefault(str(a.variable), t.arg)
                    t = t.result
            infer(fn)
            for a in args:
                infer(a)
        elif isinstance(e, L.LambdaExpression):
            infer(e.term)
        elif isinstance(e, L.AndExpression):
            infer(e.first)
            infer(e.second)

    infer(expression)

    def conv(e: Any) -> Term:
        if isinstance(e, L.ConstantExpression):
            name = str(e.variable)
            if name not in constants:
                raise ValueError(f"unknown constant {name!r} in NLTK meaning {expression}")
            return constants[name]
        if isinstance(e, L.AbstractVariableExpression):
            name = str(e.variable)
            if name not in var_types:
                raise ValueError(f"cannot type variable {name!r} in NLTK meaning {expression}")
            return Variable(name, var_types[name])
        if isinstance(e, L.LambdaExpression):
            name = str(e.variable)
            if name not in var_types:
                raise ValueError(f"cannot type variable {name!r} in NLTK meaning {expression}")
            return Lambda(Variable(name, var_types[name]), conv(e.term))
        if isinstance(e, L.ApplicationExpression):
            fn, args = e.uncurry()
            return Application(conv(fn), tuple(conv(a) for a in args))
        if isinstance(e, L.AndExpression):
            return Conjunction((conv(e.first), conv(e.second)))
        raise ValueError(f"cannot convert NLTK expression {e} ({type(e).__name__})")

    return normalize(conv(expression))
