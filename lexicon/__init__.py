"""lexicon: the lexicon files of the CCG parser, the shipped domain, and reading requests off meanings.

Concepts. A *lexicon file* (``*.ccg``, read with a lark grammar in
:mod:`lexicon.format`) holds plain *entries* ``coffee :- N : coffee:it``,
*lexemes* ``nate :: nate:pe`` and *templates* ``template person_np(pe) :- NP :
(lambda $0:pe $0)``; every lexeme becomes an entry through each template for its
type, so the robot learns a new person by adding one lexeme. A *types file*
(``types.txt``) orders the semantic types (``pe < th``). A :class:`Grammar` is the
type-checked entries of a lexicon directory plus its hierarchy and makes a
:class:`ccgparse.Parser`; :func:`load_default` is the shipped domain, and
:func:`workspace_lexicon` a robot's own copy that :func:`add_lexeme` grows (text
level, comments kept, atomic). :func:`read_meaning` reads the request
``<task, item, recipient>``, a yes/no or a single entity off any logical form
by the types of its constants.

>>> import lexicon
>>> str(lexicon.read_meaning(lexicon.parse("please bring a coffee to alice").best.semantics))
'<delivery, coffee, alice>'
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from grammars import lazy_face

__all__ = [
    "Entry",
    "Grammar",
    "Lexeme",
    "LexiconError",
    "LexiconFile",
    "LexiconFileError",
    "LexiconSyntaxError",
    "LexiconTypeError",
    "LexiconWriteError",
    "Meaning",
    "Template",
    "add_entry",
    "add_lexeme",
    "compile_entries",
    "load",
    "load_default",
    "parse",
    "parse_lexicon",
    "parse_types",
    "read_lexicon",
    "read_meaning",
    "read_types",
    "workspace_grammar",
    "workspace_lexicon",
    "workspace_lexicon_dir",
]

#: Where each public name is defined; the module is imported when the name is first read, so a
#: command that needs one module (or a compiled lexicon from the cache) does not load them all.
_EXPORTS = {
    "Entry": "lexicon.format",
    "Grammar": "lexicon.grammar",
    "Lexeme": "lexicon.format",
    "LexiconError": "lexicon.errors",
    "LexiconFile": "lexicon.format",
    "LexiconFileError": "lexicon.errors",
    "LexiconSyntaxError": "lexicon.errors",
    "LexiconTypeError": "lexicon.errors",
    "LexiconWriteError": "lexicon.errors",
    "Meaning": "lexicon.reading",
    "Template": "lexicon.format",
    "add_entry": "lexicon.writer",
    "add_lexeme": "lexicon.writer",
    "compile_entries": "lexicon.format",
    "load": "lexicon.grammar",
    "load_default": "lexicon.grammar",
    "parse": "lexicon.grammar",
    "parse_lexicon": "lexicon.format",
    "parse_types": "lexicon.format",
    "read_lexicon": "lexicon.format",
    "read_meaning": "lexicon.reading",
    "read_types": "lexicon.format",
    "workspace_grammar": "lexicon.grammar",
    "workspace_lexicon": "lexicon.grammar",
    "workspace_lexicon_dir": "lexicon.grammar",
}


__getattr__, __dir__ = lazy_face(__name__, _EXPORTS)


if TYPE_CHECKING:  # the names as type checkers and editors see them
    from lexicon.errors import LexiconError, LexiconFileError, LexiconSyntaxError, LexiconTypeError, LexiconWriteError
    from lexicon.format import (
        Entry,
        Lexeme,
        LexiconFile,
        Template,
        compile_entries,
        parse_lexicon,
        parse_types,
        read_lexicon,
        read_types,
    )
    from lexicon.grammar import (
        Grammar,
        load,
        load_default,
        parse,
        workspace_grammar,
        workspace_lexicon,
        workspace_lexicon_dir,
    )
    from lexicon.reading import Meaning, read_meaning
    from lexicon.writer import add_entry, add_lexeme
