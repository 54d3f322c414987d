"""Types of the numeric command-line options every ``ccgdialog`` command shares.

An argparse ``type=`` that refuses a value raises :class:`argparse.ArgumentTypeError`, so a bad
``--seed -5`` or ``--idle-minutes nan`` ends as an option error (``ccgdialog chat: error: argument
--seed: expected a whole number 0 or above, found '-5'``, exit status 2) before any file is read,
instead of a numpy traceback in the middle of a dialog.

>>> seed("7"), count("3"), positive_number("0.5"), byte_size("512M")
(7, 3, 0.5, 536870912)
>>> seed("-5")
Traceback (most recent call last):
...
argparse.ArgumentTypeError: expected a whole number 0 or above, found '-5'
>>> positive_number("nan")
Traceback (most recent call last):
...
argparse.ArgumentTypeError: expected a number above 0 (not nan or inf), found 'nan'
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

__all__ = ["byte_size", "count", "lexeme_weight", "positive_number", "seed"]


def _whole(text: str, minimum: int, expected: str) -> int:
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {expected}, found {text!r}") from None
    if value < minimum:
        raise argparse.ArgumentTypeError(f"expected {expected}, found {text!r}")
    return value


def _finite(text: str, fits: Callable[[float], bool], expected: str) -> float:
    """``text`` as a finite number that ``fits``; else the option error "expected EXPECTED"."""
    try:
        value = float(text.strip())
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or not fits(value):
        raise argparse.ArgumentTypeError(f"expected {expected}, found {text!r}")
    return value


def seed(text: str) -> int:
    """A random seed: a whole number 0 or above (what ``numpy.random.default_rng`` takes).

    Raises:
        argparse.ArgumentTypeError: for anything else.
    """
    return _whole(text, 0, "a whole number 0 or above")


def count(text: str) -> int:
    """A number of things to do (trials, turns, sessions): a whole number 1 or above.

    Raises:
        argparse.ArgumentTypeError: for anything else.
    """
    return _whole(text, 1, "a whole number 1 or above")


def positive_number(text: str) -> float:
    """A finite number above 0 (seconds, minutes, megabytes).

    Raises:
        argparse.ArgumentTypeError: for anything else, ``nan`` and ``inf`` included.
    """
    return _finite(text, lambda value: value > 0, "a number above 0 (not nan or inf)")


#: The largest weight ``lexicon add --weight`` takes either way: a lexeme's weight is added to the
#: score of every reading that uses it (the shipped words use -1 .. 0.2), so one word weighted 1e308
#: would outweigh everything else and tie every reading it is in.
MAX_LEXEME_WEIGHT = 10.0


def lexeme_weight(text: str) -> float:
    """A lexeme's weight: a number from -10 to 10.

    Raises:
        argparse.ArgumentTypeError: for anything else, ``nan`` and ``inf`` included.
    """
    return _finite(text, lambda value: abs(value) <= MAX_LEXEME_WEIGHT,
                   f"a weight from -{MAX_LEXEME_WEIGHT:g} to {MAX_LEXEME_WEIGHT:g} (the shipped words use -1 .. 0.2)")


def byte_size(text: str) -> int:
    """An amount of memory: a number of bytes, or of kibi-, mebi- or gibibytes with ``K``, ``M`` or
    ``G`` (``512M``, ``2G``, ``1.5G``), above 0.

    Raises:
        argparse.ArgumentTypeError: for anything else.
    """
    raw = text.strip()
    scale = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30}.get(raw[-1:].lower(), 1)
    try:
        value = float(raw[:-1] if scale != 1 else raw) * scale
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value < 1:
        raise argparse.ArgumentTypeError(f"expected an amount of memory such as 2G or 512M, found {text!r}")
    return int(value)
