"""N-best rescoring by what the parser makes of each hypothesis.

The recognizer ranks its hypotheses by sound and word order alone, and on the development set the
spoken request is often in its n-best list but not first ("bring coffee to lab is" before "bring
coffee to alice"). :func:`rescore` parses every hypothesis and multiplies its confidence by
``exp(bonus · rank)``, where the rank (:func:`parse_rank`) counts what the parse achieved: a
reading at all, a reading that uses every word, and (where a request is expected) a reading that
names a task. So a hypothesis that parses to a full request beats one that does not, unless the
recognizer was far surer of the other; among equals the recognizer's order stands.
"""

from __future__ import annotations

import math
from dataclasses import replace

from lexicon import Grammar
from lexicon.reading import read_meaning

from dialog.speech.recognizer import Recognition

__all__ = ["BONUS", "parse_rank", "rescore"]

#: How much each step of :func:`parse_rank` multiplies a confidence by, as a natural logarithm
#: (e^3: twenty times).
BONUS = 3.0


def parse_rank(grammar: Grammar, text: str, *, request: bool = True) -> int:
    """How well ``text`` parses, 0 to 3: 1 for a reading, 1 more when it uses every word (none
    skipped, none unknown), 1 more when it names a task and ``request`` says one is expected.

    >>> import lexicon
    >>> g = lexicon.load_default()
    >>> parse_rank(g, "bring coffee to alice"), parse_rank(g, "bring coffee to have is")
    (3, 2)
    >>> parse_rank(g, "yes", request=False), parse_rank(g, "", request=False)
    (2, 0)
    """
    if not text.strip():
        return 0
    parsed = grammar.parse(text)
    if parsed.best is None:
        return 0
    meaning = read_meaning(parsed.best.semantics)
    if meaning.empty:
        return 0
    whole = not parsed.skipped_words and not parsed.unknown_words
    return 1 + int(whole) + int(request and meaning.task is not None)


def rescore(recognition: Recognition, grammar: Grammar, *, request: bool = True, bonus: float = BONUS) -> Recognition:
    """``recognition`` with each confidence times ``exp(bonus · parse_rank)``, renormalized, and
    its hypotheses sorted by the new confidences (ties keep the recognizer's order).

    ``request``: a request is what the robot asked for (its first question), so a reading that
    names a task ranks higher; at a question about one slot or a yes/no question, pass ``False``.

    Raises:
        ValueError: for a negative bonus.
    """
    if bonus < 0:
        raise ValueError(f"bonus: expected 0 or more, found {bonus}")
    if not recognition.hypotheses:
        return recognition
    weights = [h.confidence * math.exp(bonus * parse_rank(grammar, h.text, request=request)) for h in recognition.hypotheses]
    total = sum(weights)
    rescored = [
        replace(h, confidence=w / total if total > 0 else 1.0 / len(weights))
        for h, w in zip(recognition.hypotheses, weights)
    ]
    order = sorted(range(len(rescored)), key=lambda i: -rescored[i].confidence)
    return replace(recognition, hypotheses=tuple(rescored[i] for i in order))
