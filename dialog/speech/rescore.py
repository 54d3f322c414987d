"""N-best rescoring by what the parser makes of each hypothesis.

The recognizer ranks its hypotheses by sound and word order alone, and on the development set the
spoken request is often in its n-best list but not first ("bring coffee to lab is" before "bring
coffee to alice"). :func:`rescore` parses every hypothesis and multiplies its confidence by
``exp(bonus · rank)``, where the rank (:func:`parse_rank`) counts what the parse achieved: a
reading at all, a reading that uses every word, and (where a request is expected) a reading that
names a task. So a hypothesis that parses to a full request beats one that does not, unless the
recognizer was far surer of the other; among equals the recognizer's order stands.

Where even the best after rescoring is no whole request, :func:`with_grammar` takes what the
finite-state grammar of the frames heard instead, when that is one.
"""

from __future__ import annotations

import math
from dataclasses import replace

from lexicon import Grammar
from lexicon.reading import read_meaning

from dialog.speech.recognizer import Recognition

__all__ = ["BONUS", "parse_rank", "reading", "rescore", "with_grammar"]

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


def reading(grammar: Grammar, text: str) -> tuple[str | None, str | None, str | None] | None:
    """The request ``text``'s best reading asks for, as (task, item, recipient), ``None`` for a slot
    it does not fill ("me" for a recipient who is the speaker); ``None`` for no reading.

    >>> import lexicon
    >>> g = lexicon.load_default()
    >>> reading(g, "bring coffee to alice"), reading(g, "bring coffee to m"), reading(g, "")
    (('delivery', 'coffee', 'alice'), ('delivery', 'coffee', None), None)
    """
    if not text.strip():
        return None
    parsed = grammar.parse(text)
    if parsed.best is None:
        return None
    m = read_meaning(parsed.best.semantics)
    return (m.task, m.item, m.recipient or ("me" if m.speaker else None))


def with_grammar(recognition: Recognition, grammar_heard: Recognition, grammar: Grammar) -> Recognition:
    """``recognition`` (rescored, with a request expected) with the grammar's hypothesis first, when
    that completes the best's reading: the best is no whole request (:func:`parse_rank` below 3),
    the grammar's is one, and its reading (:func:`reading`) agrees with the best's on every slot
    the best's fills and fills more ("walk to m" and "walk to ellen"; not "bring carol f the some
    apple" and "bring carol the sandwich", whose item differs).

    The grammar's hypothesis takes the best's confidence; the others share the rest in their
    proportions (a hypothesis equal to the grammar's is merged into it). On the development set
    (every twelfth command from the third, three voices, clean) this read 75% of requests right,
    against 70% for the language model alone, 44% for the grammar alone, and 68% when the
    grammar's whole request is taken wherever the best is none: its sentence is always a frame's,
    so it often says another request the frames allow.

    >>> import lexicon
    >>> from dialog.speech.recognizer import Hypothesis
    >>> g = lexicon.load_default()
    >>> lm = Recognition((Hypothesis("bring coffee to m", 0.8), Hypothesis("bring coffee to", 0.2)), "domain", 1.0, 0.1)
    >>> fsg = Recognition((Hypothesis("bring coffee to alice", 1.0),), "grammar", 1.0, 0.1)
    >>> [(h.text, round(h.confidence, 2)) for h in with_grammar(lm, fsg, g).hypotheses]
    [('bring coffee to alice', 0.8), ('bring coffee to m', 0.16), ('bring coffee to', 0.04)]
    >>> other = Recognition((Hypothesis("bring a burger to alice", 1.0),), "grammar", 1.0, 0.1)
    >>> with_grammar(lm, other, g) == lm
    True
    """
    heard = grammar_heard.best
    best = recognition.best
    if heard is None or (best is not None and parse_rank(grammar, best.text) >= 3):
        return recognition
    if parse_rank(grammar, heard.text) < 3:
        return recognition
    said, completed = reading(grammar, best.text) if best is not None else None, reading(grammar, heard.text)
    if completed is None or said == completed:
        return recognition
    if said is not None and any(a is not None and a != b for a, b in zip(said, completed)):
        return recognition  # the grammar heard another request, not this one completed
    top = best.confidence if best is not None else 1.0
    rest = [h for h in recognition.hypotheses if h.text != heard.text]
    total = sum(h.confidence for h in rest)
    scaled = [replace(h, confidence=(1.0 - top) * h.confidence / total) for h in rest] if total > 0 else []
    first = replace(heard, confidence=top if scaled else 1.0)
    return replace(
        recognition,
        hypotheses=(first, *scaled),
        model=f"{recognition.model}+grammar",
        decode_seconds=recognition.decode_seconds + grammar_heard.decode_seconds,
    )
