"""Listening in a dialog: one utterance to the hypotheses the agent answers.

A :class:`Listener` keeps one :class:`~dialog.speech.recognizer.Recognizer` per lexicon (a lexicon
that grew, a person learned, gets its new model on the next utterance), recognizes an utterance,
rescores the n-best by parse (:func:`dialog.speech.rescore.rescore`, expecting a request where the
robot asked for one; there, when no hypothesis reads as a whole request, the frames' grammar hears
the utterance again, :func:`hear_with_grammar`) and, at the name prompt, reads a spelled name: a name the robot does not know
cannot be in the recognizer's dictionary, so the person spells it ("N A T E", or "nate, N A T E")
and the letters become the written form (:func:`spelled_name`; where the speaker paused between
the letters, each is heard alone, :func:`dialog.speech.spelling.read_spelling`). Once learned, the name is in the
lexicon, so its pronunciation (espeak-ng's phonemes in the recognizer's phones, else its letters)
is in the next model and the name is heard when said.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lexicon import Grammar

from dialog.speech.audio import Audio
from dialog.speech.grammar import prepare
from dialog.speech.pronounce import LETTERS
from dialog.speech.recognizer import Recognition, Recognizer
from dialog.speech.rescore import parse_rank, rescore, with_grammar
from dialog.speech.spelling import read_spelling

__all__ = ["Heard", "Listener", "hear_with_grammar", "prompt_kind", "spelled_name"]


def spelled_name(text: str) -> str | None:
    """The word spelled in ``text`` (a run of two or more single letters), or ``None``.

    The spelling wins over a word said beside it: the recognizer cannot hear an unknown name, so
    what it made of the said name is no evidence of its letters.

    >>> spelled_name("nate n a t e"), spelled_name("it is n a t e"), spelled_name("bring a coffee")
    ('nate', 'nate', None)
    """
    runs: list[list[str]] = [[]]
    for word in text.split():
        if len(word) == 1 and word in LETTERS:
            runs[-1].append(word)
        elif runs[-1]:
            runs.append([])
    best = max(runs, key=len)
    return "".join(best) if len(best) >= 2 else None


def hear_with_grammar(recognizer: Recognizer, audio: Audio, rescored: Recognition, grammar: Grammar) -> Recognition:
    """``rescored`` (the request prompt's n-best after :func:`~dialog.speech.rescore.rescore`), with
    what the frames' grammar hears in ``audio`` first when the best is no whole request and the
    grammar's sentence is one (:func:`~dialog.speech.rescore.with_grammar`). The grammar decodes
    only then, so a request heard whole costs no second pass."""
    best = rescored.best
    if best is not None and parse_rank(grammar, best.text) >= 3:
        return rescored
    return with_grammar(rescored, recognizer.recognize_grammar(audio), grammar)


def prompt_kind(pending: Any) -> str:
    """What the robot's pending question asks for: ``"request"`` (its first question, or the request
    put another way), ``"name"`` (the name of someone or something it does not know), or
    ``"answer"`` (a slot's value, a yes or no)."""
    from dialog.manager import Ask, Augment, Reword

    if isinstance(pending, Reword) or (isinstance(pending, Ask) and pending.kind == "ask" and pending.slot == "task"):
        return "request"
    if isinstance(pending, Augment):
        return "name"
    return "answer"


@dataclass(frozen=True, slots=True)
class Heard:
    """One utterance as the agent is to take it.

    Attributes:
        recognition: the recognizer's n-best, rescored by parse.
        hypotheses: ``(text, confidence)`` pairs for :meth:`dialog.agent.Agent.respond_heard`, best
            first; at the name prompt a spelled name replaces the words it was heard in.
        spelled: the name spelled, if one was.
    """

    recognition: Recognition
    hypotheses: tuple[tuple[str, float], ...]
    spelled: str | None = None

    @property
    def text(self) -> str:
        """The best hypothesis ("" when nothing was heard)."""
        return self.hypotheses[0][0] if self.hypotheses else ""


class Listener:
    """Recognizes a dialog's utterances with the model of the agent's current lexicon.

    Args:
        workspace: where the recognizer's files are made (``WORKSPACE/speech/``).
        grammar_fallback: where a request was asked for and the language model's best reading is
            no whole request, decode again with the frames' grammar (:func:`hear_with_grammar`).
        options: passed to :class:`~dialog.speech.recognizer.Recognizer` (``nbest``, ``seed``, ...).
    """

    def __init__(self, workspace: str | os.PathLike[str], *, grammar_fallback: bool = True, **options: Any) -> None:
        self.workspace = Path(workspace)
        self.grammar_fallback = grammar_fallback
        self.options = options
        self._recognizers: dict[str, Recognizer] = {}

    def recognizer(self, grammar: Grammar, prompt: str = "request") -> Recognizer:
        """The recognizer of ``grammar``'s lexicon for ``prompt`` (the name prompt's model is made for
        spelling; the others share the request model), made once per lexicon."""
        files = prepare(grammar, self.workspace, prompt="name" if prompt == "name" else "request")
        if files.fingerprint not in self._recognizers:
            # a lexicon that grew makes new models; the old ones are not used again
            kept = {k: r for k, r in self._recognizers.items() if r.files.words == files.words}
            self._recognizers = {**kept, files.fingerprint: Recognizer(files, **self.options)}
        return self._recognizers[files.fingerprint]

    def hear(self, grammar: Grammar, audio: Audio, *, prompt: str = "request") -> Heard:
        """``audio`` recognized with ``grammar``'s model, rescored for ``prompt`` (see :func:`prompt_kind`).

        Raises:
            ValueError: for an unknown ``prompt``.
            AudioFormatError: for audio at another rate than 16 kHz.
        """
        if prompt not in ("request", "name", "answer"):
            raise ValueError(f"prompt: expected request, name or answer, found {prompt!r}")
        recognizer = self.recognizer(grammar, prompt)
        recognition = recognizer.recognize(audio)
        if prompt != "name":  # a spelling is no reading: the name prompt's n-best keeps its order
            recognition = rescore(recognition, grammar, request=prompt == "request")
        if prompt == "request" and self.grammar_fallback:
            recognition = hear_with_grammar(recognizer, audio, recognition, grammar)
        pairs = [(h.text, h.confidence) for h in recognition.hypotheses]
        spelled = None
        if prompt == "name":
            for text, _ in pairs:
                spelled = spelled_name(text)
                if spelled is not None:
                    # the first hypothesis with a spelling is the answer; its confidence is the
                    # share of every hypothesis spelling some letters
                    share = sum(c for t, c in pairs if spelled_name(t) is not None)
                    # letter by letter, where the speaker paused between them, it is heard better
                    spelled = read_spelling(recognizer, audio) or spelled
                    pairs = [(spelled, share)]
                    break
        return Heard(recognition, tuple(pairs), spelled)
