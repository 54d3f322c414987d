"""Spelling by voice: a name said letter by letter, heard one letter at a time.

Decoded as one utterance, a spelling loses letters and gains others: the name prompt's model lets
any letter follow any other, so "N, A, T, E" spoken by espeak-ng came out as "m a c e", "t t m a t
e t" or "o m a t". People spell with a pause after each letter, so :func:`segments` cuts the
utterance at its pauses (stretches of low energy), and :func:`read_spelling` decodes each piece
alone: with the name prompt's language model, to tell a letter from a word ("nate" said before the
letters), and then, for a letter, with the grammar of one letter
(:func:`dialog.speech.grammar.spelling_jsgf`). The letters of the longest run of such pieces are
the spelling; the robot reads it back before it learns the name ("Nate, N-A-T-E — is that
right?"), since letters that rhyme (b, d, e, g, t, v) and m and n are still confused.

>>> from dialog.speech.audio import Audio
>>> tone = b"\\x00\\x40" * 1600
>>> pause = b"\\x00\\x00" * 3200
>>> [round(s.seconds, 2) for s in segments(Audio(16000, pause + tone + pause + tone + pause))]
[0.26, 0.26]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from dialog.names import written
from dialog.speech.audio import Audio
from dialog.speech.pronounce import LETTERS
from dialog.speech.recognizer import Recognizer

__all__ = ["read_spelling", "segments", "written"]


def segments(
    audio: Audio, *, frame: float = 0.01, pause: float = 0.12, threshold: float = 0.05, margin: float = 0.08
) -> tuple[Audio, ...]:
    """The stretches of speech in ``audio`` between pauses, each with ``margin`` seconds of what
    surrounds it (the decoder needs a little silence either side).

    A frame of ``frame`` seconds is speech when its RMS is above ``threshold`` times the loudest
    frame's; speech resumed within ``pause`` seconds is the same stretch (a stop consonant's
    closure is no pause).

    Raises:
        ValueError: for a frame, pause or margin that is not positive, or a threshold outside (0, 1).
    """
    for name, value in (("frame", frame), ("pause", pause), ("margin", margin)):
        if not value > 0:
            raise ValueError(f"{name}: expected a positive number of seconds, found {value}")
    if not 0 < threshold < 1:
        raise ValueError(f"threshold: expected a number in (0, 1), found {threshold}")
    x = audio.samples.astype(np.float64)
    size = max(1, int(round(frame * audio.rate)))
    count = len(x) // size
    if count == 0:
        return ()
    rms = np.sqrt(np.mean(x[: count * size].reshape(count, size) ** 2, axis=1))
    if not rms.max() > 0:
        return ()
    loud = rms > threshold * rms.max()
    gap, edge = int(round(pause / frame)), int(round(margin / frame))
    stretches: list[list[int]] = []
    for i in np.flatnonzero(loud):
        if stretches and i - stretches[-1][1] <= gap:
            stretches[-1][1] = int(i)
        else:
            stretches.append([int(i), int(i)])
    step = size * 2  # bytes of a frame: 16-bit samples
    return tuple(Audio(audio.rate, audio.pcm[max(0, a - edge) * step : min(count, b + 1 + edge) * step]) for a, b in stretches)


def read_spelling(recognizer: Recognizer, audio: Audio) -> str | None:
    """The letters spelled in ``audio`` ("nate, N, A, T, E" and "N, A, T, E" are "nate"), or
    ``None`` when fewer than two pieces of it are letters.

    ``recognizer``: the name prompt's (its files' language model for spellings, their grammar of
    one letter). The pieces between pauses (:func:`segments`) that open the utterance and whose
    language-model reading is not one letter are words said before the spelling ("nate",
    "her name is"); every piece after them is decoded with the grammar of one letter.
    """
    pieces = list(segments(audio))
    while pieces:
        said = recognizer.recognize(pieces[0]).best
        words = said.text.split() if said is not None else []
        if words and not (len(words) == 1 and words[0] in LETTERS):
            pieces.pop(0)  # "nate" heard as "dave d" or "n a": a word, not one letter
        else:
            break
    letters: list[str | None] = []
    for piece in pieces:
        heard = recognizer.recognize_grammar(piece).best
        letters.append(heard.text if heard is not None and heard.text in LETTERS else None)
    return _longest_run(letters)


def _longest_run(letters: Sequence[str | None]) -> str | None:
    runs: list[list[str]] = [[]]
    for letter in letters:
        if letter is None:
            if runs[-1]:
                runs.append([])
        else:
            runs[-1].append(letter)
    best = max(runs, key=len)
    return "".join(best) if len(best) >= 2 else None


