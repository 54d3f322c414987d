"""ccgparse: a CCG semantic parser with typed lambda-calculus meanings.

Concepts. A :class:`~ccgparse.lexentry.LexicalEntry` pairs words with a syntactic
:mod:`category <ccgparse.category>` (``(S\\NP)/NP``) and a meaning, a term of a typed
lambda calculus (:mod:`ccgparse.logic`: constants ``coffee:it``, lambdas, applications,
conjunctions, over a :class:`~ccgparse.logic.TypeHierarchy` such as ``pe < th``).
Combinators (application, composition, type raising, coordination) join adjacent
constituents; their meanings combine by lambda application and beta reduction, and a
combination whose meaning is ill-typed is dropped.
"""

from .category import AtomicCategory, Category, ComplexCategory, parse_category
from .errors import (
    CategorySyntaxError,
    CCGParseError,
    LogicSyntaxError,
    LogicTypeError,
    ParserInputError,
    TypeFileError,
)
from .lexentry import LexicalEntry
from .logic import (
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
    normalize,
    parse_term,
    parse_type,
    type_of,
)

__all__ = [
    "Application",
    "AtomicCategory",
    "AtomicType",
    "CCGParseError",
    "Category",
    "CategorySyntaxError",
    "ComplexCategory",
    "Conjunction",
    "Constant",
    "FunctionType",
    "Lambda",
    "LexicalEntry",
    "LogicSyntaxError",
    "LogicTypeError",
    "ParserInputError",
    "Term",
    "Type",
    "TypeFileError",
    "TypeHierarchy",
    "Variable",
    "alpha_equivalent",
    "beta_reduce",
    "constants",
    "normalize",
    "parse_category",
    "parse_term",
    "parse_type",
    "type_of",
]
