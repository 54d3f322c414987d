"""A cache of compiled lexicons on disk, so a command does not parse ~700 lexicon lines at every start.

Reading the shipped lexicon through the lark grammar and compiling its templates takes a few
hundred milliseconds, far more than the parse a ``ccgparse TEXT`` asks for. The compiled result
(entries, type hierarchy, parsed files) is kept in ``$XDG_CACHE_HOME/ccgdialog/lexicon/``
(``~/.cache/ccgdialog/lexicon/``) under a key that is the SHA-256 of

* the text and the name of every lexicon file and of the types file, and
* the source of the code that parses and compiles them (``ccgparse``, ``lexicon.format``, its reader and grammar),

so an edited lexicon, a new word or a changed parser gives a new key and is compiled afresh:
the cache is never stale, only missed. A file that cannot be read, does not unpickle, is not
the current user's, or holds something else is ignored (and rebuilt); writes are atomic, and
only the newest few files are kept. ``CCGDIALOG_NO_CACHE=1`` turns the cache off.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import pickle
from collections.abc import Callable, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

__all__ = ["cache_dir", "cached", "lookup", "store"]

#: How many compiled lexicons the cache keeps (the newest by modification time).
KEEP = 8

_FORMAT = b"ccgdialog-lexicon-cache-1"


def cache_dir() -> Path | None:
    """The cache directory, or ``None`` when the cache is off."""
    if os.environ.get("CCGDIALOG_NO_CACHE"):
        return None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    return Path(base) / "ccgdialog" / "lexicon"


@lru_cache(maxsize=1)
def _code_fingerprint() -> bytes:
    import ccgparse
    import lexicon.format

    digest = hashlib.sha256(_FORMAT)
    here = Path(lexicon.format.__file__).parent
    sources = sorted(Path(ccgparse.__file__).parent.glob("*.py")) + [here / n for n in ("format.py", "_reader.py", "format.lark")]
    for path in sources:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.digest()


def _key(lexicons: Sequence[tuple[str | None, str]], types: tuple[str | None, str]) -> str:
    digest = hashlib.sha256(_code_fingerprint())
    for name, text in (*lexicons, types):
        for part in (str(name), text):
            raw = part.encode("utf-8", "surrogatepass")
            digest.update(len(raw).to_bytes(8, "little"))
            digest.update(raw)
    return digest.hexdigest()


def _read(path: Path) -> Any:
    try:
        st = os.stat(path)
        if hasattr(os, "getuid") and st.st_uid != os.getuid():
            return None  # only ever unpickle what this user wrote
        with open(path, "rb") as handle:
            data = pickle.load(handle)
    except Exception:  # missing, unreadable, truncated, from another version: build anew
        return None
    if not (isinstance(data, tuple) and len(data) == 2 and data[0] == _FORMAT):
        return None
    return data[1]


def _write(directory: Path, path: Path, value: Any) -> None:
    from grammars import atomic_write

    with contextlib.suppress(Exception):  # a read-only or full disk only costs the next start its time
        directory.mkdir(parents=True, exist_ok=True, mode=0o700)
        atomic_write(path, pickle.dumps((_FORMAT, value), protocol=pickle.HIGHEST_PROTOCOL))
        olds = sorted(directory.glob("*.pickle"), key=lambda p: p.stat().st_mtime, reverse=True)
        for old in olds[KEEP:]:
            old.unlink(missing_ok=True)


def cached(
    lexicons: Sequence[tuple[str | None, str]],
    types: tuple[str | None, str],
    build: Callable[[], Any],
    check: Callable[[Any], bool],
) -> Any:
    """The compiled lexicon of ``lexicons`` (``[(name, text)]``) and ``types`` (``(name, text)``): from the
    cache when it holds one that ``check`` accepts, else ``build()`` (stored for the next time).

    Errors of ``build`` (a bad lexicon line) propagate and nothing is stored.
    """
    directory = cache_dir()
    if directory is None:
        return build()
    path = directory / f"{_key(lexicons, types)}.pickle"
    value = _read(path)
    if value is not None and check(value):
        return value
    value = build()
    _write(directory, path, value)
    return value


def lookup(lexicons: Sequence[tuple[str | None, str]], types: tuple[str | None, str], check: Callable[[Any], bool]) -> Any:
    """What the cache holds for these files (as :func:`cached` would return it), or ``None``."""
    directory = cache_dir()
    if directory is None:
        return None
    value = _read(directory / f"{_key(lexicons, types)}.pickle")
    return value if value is not None and check(value) else None


def store(lexicons: Sequence[tuple[str | None, str]], types: tuple[str | None, str], value: Any) -> None:
    """Keep ``value`` as the compiled lexicon of these files (what :func:`cached`'s ``build`` would have made)."""
    directory = cache_dir()
    if directory is not None:
        _write(directory, directory / f"{_key(lexicons, types)}.pickle", value)
