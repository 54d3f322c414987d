"""Types of the numeric command-line options every ``ccgdialog`` command shares.

An argparse ``type=`` that refuses a value raises :class:`argparse.ArgumentTypeError`, so a bad
``--seed -5`` or ``--idle-minutes nan`` ends as an option error (``ccgdialog chat: error: argument
--seed: expected a whole number 0 or above, found '-5'``, exit status 2) before any file is read,
instead of a numpy traceback in the middle of a dialog.

>>> seed("7"), count("3"), positive_number("0.5")
(7, 3, 0.5)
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

__all__ = ["count", "positive_number", "seed"]


def _whole(text: str, minimum: int, expected: str) -> int:
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {expected}, found {text!r}") from None
    if value < minimum:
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
    try:
        value = float(text.strip())
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a number above 0 (not nan or inf), found {text!r}")
    return value
