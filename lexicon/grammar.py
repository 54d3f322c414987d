"""A grammar: the lexical entries of some lexicon files plus their type hierarchy.

A lexicon *directory* holds ``*.ccg`` lexicon files (read in name order, so
templates in one file apply to lexemes in another) and one ``types.txt``. The
shipped default domain is such a directory inside the ``grammars`` package; a
workspace keeps its own copy in ``WORKSPACE/lexicon/`` that the lexicon writer
grows.

>>> g = load_default()
>>> str(g.parse("bring coffee to alice").best.semantics)
'(delivery:<it,<de,ta>> coffee:it alice:pe)'
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from ccgparse.lexentry import LexicalEntry
from ccgparse.logic import Type, TypeHierarchy
from ccgparse.parser import ParseResult, Parser, ParserConfig
from grammars import atomic_write, default_workspace, domain_files, file_lock, link_out_of_workspace
from lexicon.format import Lexeme, LexiconFile, _read_utf8, compile_entries, parse_lexicon, parse_types

__all__ = [
    "Grammar",
    "LEXICON_SUFFIX",
    "TYPES_FILE",
    "lexicon_files",
    "load",
    "load_default",
    "parse",
    "workspace_grammar",
    "workspace_lexicon",
    "workspace_lexicon_dir",
]

#: File name ending of lexicon files in a lexicon directory.
LEXICON_SUFFIX = ".ccg"
#: Name of the types file in a lexicon directory.
TYPES_FILE = "types.txt"


@dataclass(frozen=True, slots=True)
class Grammar:
    """Lexical entries and the type hierarchy their meanings are typed in.

    Attributes:
        entries: every lexical entry (lexemes already expanded through templates).
        hierarchy: the semantic type hierarchy.
        files: the parsed lexicon files, for inspection (lexemes, templates, positions).
        source: where the grammar was read from (a directory, a file, or ``<default>``).
    """

    entries: tuple[LexicalEntry, ...]
    hierarchy: TypeHierarchy
    files: tuple[LexiconFile, ...] = ()
    source: str = ""
    _parsers: dict[object, Parser] = field(default_factory=dict, init=False, repr=False, compare=False)
    _without: dict[frozenset[str], Grammar] = field(default_factory=dict, init=False, repr=False, compare=False)

    @classmethod
    def from_texts(
        cls, lexicons: Sequence[tuple[str | None, str]], types_text: str, *, types_path: str | None = None, source: str = ""
    ) -> Grammar:
        """Build a grammar from ``[(path, lexicon text), ...]`` and the types file text.

        Raises:
            LexiconSyntaxError, LexiconTypeError: for the first bad line.
        """
        hierarchy = parse_types(types_text, path=types_path)
        files = tuple(parse_lexicon(text, path=path) for path, text in lexicons)
        return cls(compile_entries(files, hierarchy), hierarchy, files, source)

    def parser(self, config: ParserConfig | None = None) -> Parser:
        """A :class:`ccgparse.Parser` over this grammar (cached per config)."""
        key = config
        hit = self._parsers.get(key)
        if hit is None:
            hit = Parser(self.entries, self.hierarchy, config) if config is not None else Parser(self.entries, self.hierarchy)
            self._parsers[key] = hit
        return hit

    def parse(self, text: str, *, n: int | None = None, config: ParserConfig | None = None) -> ParseResult:
        """Parse ``text`` with :meth:`parser` (``n`` best distinct meanings)."""
        return self.parser(config).parse(text, n=n)

    @property
    def lexemes(self) -> tuple[Lexeme, ...]:
        """Every lexeme of every file, in file order."""
        return tuple(lx for f in self.files for lx in f.lexemes)

    def lexemes_of_type(self, type_: Type | str) -> tuple[Lexeme, ...]:
        """The single-constant lexemes whose constant is of ``type_`` or a subtype of it."""
        from ccgparse.logic import parse_type

        t = parse_type(type_) if isinstance(type_, str) else type_
        return tuple(
            lx for lx in self.lexemes if len(lx.constants) == 1 and self.hierarchy.is_subtype(lx.constants[0].type, t)
        )

    def words(self) -> frozenset[str]:
        """Every word some entry covers."""
        return frozenset(tok for e in self.entries for tok in e.tokens)

    def without_constants(self, names: frozenset[str] | set[str] | Sequence[str]) -> Grammar:
        """This grammar without the lexemes that name any constant in ``names`` (and without the entries
        their templates made of them); ``self`` when no lexeme does. Made once per set of names.

        A service hides the names other dialogs learned and nobody confirmed yet this way: they are in the
        workspace's lexicon file, but a parser of this grammar reads them as unknown words.

        >>> g = Grammar.from_texts([(None, "template np(pe) :- NP : (lambda $0:pe $0)\\nnate :: nate:pe\\nbob :: bob:pe")], "th\\npe < th")
        >>> g.without_constants({"nate"}).parse("nate").unknown_words, g.parse("nate").unknown_words
        (('nate',), ())
        >>> g.without_constants({"dave"}) is g
        True
        """
        from ccgparse.logic import constants

        hidden = frozenset(names)
        hit = self._without.get(hidden)
        if hit is not None:
            return hit

        def named(lexeme: object) -> bool:
            return isinstance(lexeme, Lexeme) and any(c.name in hidden for c in lexeme.constants)

        words = {lx.words for f in self.files for lx in f.lexemes if named(lx)}
        if not words:
            grammar = self
        else:
            # An entry a template made of a hidden lexeme covers its words and means its constant;
            # dropping those is compiling the files without the lexeme, without compiling them again.
            entries = tuple(e for e in self.entries
                            if not (e.tokens in words and any(c.name in hidden for c in constants(e.semantics))))
            files = tuple(dataclasses.replace(f, statements=tuple(st for st in f.statements if not named(st)))
                          for f in self.files)
            grammar = Grammar(entries, self.hierarchy, files, self.source)
        if len(self._without) >= 8:  # the hidden names change rarely; a few sets are plenty
            self._without.pop(next(iter(self._without)))
        self._without[hidden] = grammar
        return grammar


def lexicon_files(directory: str | os.PathLike[str]) -> list[Path]:
    """The lexicon files of a lexicon directory, in name order."""
    d = Path(directory)
    return sorted(p for p in d.iterdir() if p.is_file() and p.name.endswith(LEXICON_SUFFIX))


def load(path: str | os.PathLike[str]) -> Grammar:
    """Load a grammar from a lexicon directory, or from one lexicon file and the ``types.txt`` beside it.

    Raises:
        FileNotFoundError: no such path, no lexicon file, or no types file.
        LexiconSyntaxError, LexiconTypeError: for the first bad line.
    """
    p = Path(path)
    if p.is_dir():
        files = lexicon_files(p)
        if not files:
            raise FileNotFoundError(f"{p}: no *{LEXICON_SUFFIX} lexicon file in this directory")
        types_path = p / TYPES_FILE
    elif p.is_file():
        files = [p]
        types_path = p.parent / TYPES_FILE
    else:
        raise FileNotFoundError(f"{p}: no such lexicon file or directory")
    if not types_path.is_file():
        raise FileNotFoundError(f"{types_path}: the types file of lexicon {p} is missing")
    types = (str(types_path), _read_utf8(types_path))
    lexicons = tuple((str(f), _read_utf8(f)) for f in files)
    return _grammar_of(lexicons, types, str(p))


#: The grammars made in this process, by the texts they were made from: a workspace's lexicon is
#: loaded many times per dialog, and a shared grammar also keeps its parsers' caches warm.
_MADE: dict[tuple[tuple[tuple[str | None, str], ...], tuple[str | None, str], str], Grammar] = {}
_MADE_MAX = 16


def _grammar_of(lexicons: tuple[tuple[str | None, str], ...], types: tuple[str | None, str], source: str) -> Grammar:
    """The grammar of these ``(name, text)`` lexicon files and types file: made once per process, and
    compiled once per content on this machine (:mod:`lexicon._cache`)."""
    from lexicon._cache import cached

    key = (lexicons, types, source)
    hit = _MADE.get(key)
    if hit is not None:
        return hit

    def build() -> tuple[tuple[LexicalEntry, ...], TypeHierarchy, tuple[LexiconFile, ...]]:
        hierarchy = parse_types(types[1], path=types[0])
        parsed = tuple(parse_lexicon(text, path=name) for name, text in lexicons)
        return compile_entries(parsed, hierarchy), hierarchy, parsed

    # Keyed by file names without their directories: every fresh workspace holds a copy of the shipped
    # files, and its compiled lexicon is the shipped one. The compiled entries and types carry no path;
    # the parsed files do (for positioned errors later), so they get this call's paths back.
    entries, hierarchy, files = cached(_by_name(lexicons), _by_name((types,))[0], build, _compiled_ok)
    files = tuple(f if f.path == name else dataclasses.replace(f, path=name) for f, (name, _) in zip(files, lexicons))
    grammar = Grammar(entries, hierarchy, files, source)
    if len(_MADE) >= _MADE_MAX:
        _MADE.pop(next(iter(_MADE)))
    _MADE[key] = grammar
    return grammar


def _cached_files(lexicons: Sequence[tuple[str, str]], types: tuple[str, str]) -> tuple[LexiconFile, ...] | None:
    """The parsed lexicon files of these ``(path, text)`` files from the compile cache (with these paths), or None.

    For the lexicon writer, which reads every file of a directory before it changes one: a lexicon
    the cache holds needs no lark parse.
    """
    from lexicon._cache import lookup

    value = lookup(_by_name(lexicons), _by_name((types,))[0], _compiled_ok)
    if value is None:
        return None
    return tuple(f if f.path == name else dataclasses.replace(f, path=name) for f, (name, _) in zip(value[2], lexicons))


def _store_compiled(
    files: Sequence[LexiconFile],
    types: tuple[str, str],
    entries: tuple[LexicalEntry, ...],
    hierarchy: TypeHierarchy,
    source: str,
) -> None:
    """Keep the compiled lexicon of ``files`` (each with its path and text) as :func:`_grammar_of` would on
    its next load of the directory ``source``: in the compile cache, and as the grammar this process made
    of them. The lexicon writer has it right after a change."""
    from lexicon._cache import store

    lexicons = tuple((f.path, f.source) for f in files)
    store(_by_name(lexicons), _by_name((types,))[0], (entries, hierarchy, tuple(files)))
    if any(f.path is None for f in files):
        return
    key = (lexicons, types, source)
    if key not in _MADE:
        if len(_MADE) >= _MADE_MAX:
            _MADE.pop(next(iter(_MADE)))
        _MADE[key] = Grammar(entries, hierarchy, tuple(files), source)


def _by_name(files: Sequence[tuple[str | None, str]]) -> tuple[tuple[str | None, str], ...]:
    """``(name, text)`` with each name cut to its last component (the cache key's view of the files)."""
    return tuple((None if name is None else os.path.basename(name), text) for name, text in files)


def _compiled_ok(value: object) -> bool:
    """Whether a cached value has the shape :func:`_grammar_of` stores."""
    return (
        isinstance(value, tuple)
        and len(value) == 3
        and isinstance(value[0], tuple)
        and all(isinstance(e, LexicalEntry) for e in value[0])
        and isinstance(value[1], TypeHierarchy)
        and isinstance(value[2], tuple)
        and all(isinstance(f, LexiconFile) for f in value[2])
    )


@lru_cache(maxsize=1)
def _default() -> Grammar:
    lexicons = tuple((name, text) for name, text in domain_files(LEXICON_SUFFIX).items())
    types = (TYPES_FILE, domain_files(TYPES_FILE)[TYPES_FILE])
    return _grammar_of(lexicons, types, "<default>")


def load_default() -> Grammar:
    """The shipped default domain's grammar (read once, then shared)."""
    return _default()


def workspace_lexicon_dir(workspace: str | os.PathLike[str] | None = None) -> Path:
    """The lexicon directory of ``workspace`` (default: :func:`grammars.default_workspace`), created on first use.

    On first use it copies the shipped lexicon files and ``types.txt`` into
    ``WORKSPACE/lexicon/`` (under the workspace lock, atomically per file); later
    calls leave the directory as it is, so learned words persist.

    Raises ``FileNotFoundError`` for an empty path and ``NotADirectoryError`` when the
    workspace or its ``lexicon`` is a file.
    """
    if workspace is not None and os.fspath(workspace) == "":
        # Path("") is the current directory: never scatter a lexicon there by accident
        raise FileNotFoundError("expected a workspace directory, found an empty path")
    root = Path(workspace) if workspace is not None else default_workspace()
    directory = root / "lexicon"
    for place in (root, directory):
        if place.exists() and not place.is_dir():
            raise NotADirectoryError(f"{place}: expected a directory for the lexicon, found a file")
    marker = directory / TYPES_FILE
    if marker.is_file() and lexicon_files(directory):
        _check_workspace_lexicon(root, directory)
        return directory
    with file_lock(directory / ".lock"):
        if not (marker.is_file() and lexicon_files(directory)):
            for name, text in domain_files(LEXICON_SUFFIX).items():
                if not os.path.lexists(directory / name):
                    atomic_write(directory / name, text)
            # types.txt last: its presence marks a complete copy.
            if not os.path.lexists(marker):
                atomic_write(marker, domain_files(TYPES_FILE)[TYPES_FILE])
    _check_workspace_lexicon(root, directory)
    return directory


def _check_workspace_lexicon(root: Path, directory: Path) -> None:
    """Refuse a workspace lexicon the robot cannot work with, instead of loading an empty grammar.

    A lexicon file or ``types.txt`` that is a symbolic link out of the workspace is refused (its
    target is never read). The shipped base file (``lexicon.ccg``) must be a file; and when it is
    the only base file (the others being ``learned.ccg``, which holds learned words only), it must
    be there and hold a statement: without it no request parses and the robot would say nothing
    about why.

    Raises:
        LexiconFileError: ``WORKSPACE/lexicon/FILE: ...``, saying how to get the shipped file back.
    """
    from lexicon.errors import LexiconFileError
    from lexicon.learn import LEARNED_FILE

    for path in (*sorted(directory.glob(f"*{LEXICON_SUFFIX}")), directory / TYPES_FILE):
        if link_out_of_workspace(path, root):
            raise LexiconFileError("a symbolic link out of the workspace; refused", path=str(path))
    base = [p for p in lexicon_files(directory) if p.name != LEARNED_FILE]
    types = directory / TYPES_FILE
    for name in domain_files(LEXICON_SUFFIX):
        path = directory / name
        again = f"to start again from the shipped one, remove it and {types} (learned words are kept)"
        if path.is_dir():
            raise LexiconFileError(f"expected the robot's base lexicon file, found a directory; {again}", path=str(path))
        if any(p != path for p in base):
            continue  # a lexicon of the workspace's own files: theirs to make
        if not path.exists():
            raise LexiconFileError(
                "missing: the robot's base lexicon is gone (only learned words are left, so no request parses); "
                f"to get the shipped one back, remove {types} (learned words are kept)", path=str(path))
        if not any(line.strip() and not line.lstrip().startswith("#") for line in _read_utf8(path).splitlines()):
            raise LexiconFileError(f"empty: the robot's base lexicon holds no words, so no request parses; {again}", path=str(path))


def workspace_lexicon(workspace: str | os.PathLike[str] | None = None) -> Grammar:
    """The grammar of ``workspace``'s lexicon, copying the shipped one there on first use.

    Raises:
        LexiconSyntaxError, LexiconTypeError: if someone broke the workspace's files.
    """
    return load(workspace_lexicon_dir(workspace))


def workspace_grammar(workspace: str | os.PathLike[str]) -> Grammar:
    """The grammar ``workspace``'s lexicon gives, for reading only: the shipped one while the workspace has
    no ``lexicon/`` yet (its copy would be made from it on first write), else the workspace's own files.

    Nothing is created for a workspace that has no lexicon, so a parse never makes a workspace.

    Raises:
        FileNotFoundError: for an empty path.
        NotADirectoryError: when the workspace or its ``lexicon`` is a file.
        LexiconSyntaxError, LexiconTypeError: if someone broke the workspace's files.
    """
    if os.fspath(workspace) == "":
        raise FileNotFoundError("expected a workspace directory, found an empty path")
    root = Path(workspace)
    directory = root / "lexicon"
    for place in (root, directory):
        if place.exists() and not place.is_dir():
            raise NotADirectoryError(f"{place}: expected a directory for the lexicon, found a file")
    if not directory.exists():
        return load_default()
    return workspace_lexicon(root)


def parse(text: str, *, n: int | None = None) -> ParseResult:
    """Parse ``text`` with the default domain: ``lexicon.parse("bring coffee to alice").best``.

    Returns a :class:`ccgparse.ParseResult`; read its best reading's request with
    :func:`lexicon.read_meaning` (``read_meaning(result.best.semantics)``).
    """
    return load_default().parse(text, n=n)
