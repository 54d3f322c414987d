"""ccgparse: a CCG semantic parser with typed lambda-calculus meanings.

Concepts. A :class:`~ccgparse.lexentry.LexicalEntry` pairs words with a syntactic
:mod:`category <ccgparse.category>` (``(S\\NP)/NP``) and a meaning, a term of a typed
lambda calculus (:mod:`ccgparse.logic`: constants ``coffee:it``, lambdas, applications,
conjunctions, over a :class:`~ccgparse.logic.TypeHierarchy` such as ``pe < th``).
Combinators (application, composition, type raising, coordination) join adjacent
constituents; their meanings combine by lambda application and beta reduction, and a
combination whose meaning is ill-typed is dropped. A :class:`~ccgparse.parser.Parser`
fills a packed CKY :class:`~ccgparse.chart.Chart` (edges keyed by span, category and
normalised meaning, each remembering every way it was made), scores edges with a linear
model (entry weights, rule weights, a cost per skipped word), and returns a
:class:`~ccgparse.parser.ParseResult` with the n best *distinct* meanings, the unknown and
skipped words, a diagnosis when no reading uses every word, and the chart itself. An
unknown word close to a lexicon word ("coffe", "alcie", "ham burger") may be read as it at
a cost, as one more lexical edge; each reading lists such a
:class:`~ccgparse.correction.Correction` and says whether it is ``partial`` (skips words).
Corrections respect English: a common English word ("friend", "intern") is read as another
word only with its part of speech and only where nothing else reads the rest, and one or two
letters ("go t the lab") or two words typed together ("tothe") only where that gives a full
reading.
One budget of time and edges bounds every parse. :mod:`ccgparse.render` prints derivations in
the usual CCG layout, charts as text, results as JSON and derivations as Graphviz DOT.

>>> from ccgparse import LexicalEntry, Parser, parse_category, parse_term
>>> p = Parser([LexicalEntry(("alice",), parse_category("NP"), parse_term("alice:pe")),
...             LexicalEntry(("sleeps",), parse_category("S\\\\NP"),
...                          parse_term("(lambda $0:pe (sleep:<pe,t> $0))"))])
>>> str(p.parse("Alice sleeps!").best.semantics)
'(sleep:<pe,t> alice:pe)'
"""

from .category import AtomicCategory, Category, ComplexCategory, parse_category, unify
from .chart import Chart, Edge, Origin
from .combinators import RULES, ConjCategory
from .correction import Correction
from .derivation import Derivation
from .errors import (
    CategorySyntaxError,
    CCGParseError,
    LogicSyntaxError,
    LogicTypeError,
    ParserInputError,
    PositionedError,
    TypeFileError,
)
from .lexentry import LexicalEntry
from .parser import Parser, ParserConfig, ParserConfigError, ParseResult, Reading
from .render import chart_text, derivation_dot, derivation_json, derivation_text, result_json
from .tokenizer import tokenize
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
    free_variables,
    type_of,
)

__all__ = [
    "Application",
    "AtomicCategory",
    "AtomicType",
    "CCGParseError",
    "Category",
    "CategorySyntaxError",
    "Chart",
    "ComplexCategory",
    "ConjCategory",
    "Conjunction",
    "Constant",
    "Correction",
    "Derivation",
    "Edge",
    "FunctionType",
    "Lambda",
    "LexicalEntry",
    "LogicSyntaxError",
    "LogicTypeError",
    "Origin",
    "ParseResult",
    "Parser",
    "ParserConfig",
    "ParserConfigError",
    "ParserInputError",
    "PositionedError",
    "RULES",
    "Reading",
    "Term",
    "Type",
    "TypeFileError",
    "TypeHierarchy",
    "Variable",
    "alpha_equivalent",
    "beta_reduce",
    "chart_text",
    "constants",
    "derivation_dot",
    "derivation_json",
    "derivation_text",
    "free_variables",
    "normalize",
    "parse_category",
    "parse_term",
    "parse_type",
    "result_json",
    "tokenize",
    "type_of",
    "unify",
]
