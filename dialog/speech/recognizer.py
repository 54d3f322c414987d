"""Speech recognition: 16 kHz mono audio to an n-best list of what was said, with pocketsphinx.

A :class:`Recognizer` decodes with the language model and dictionary made from the workspace's
lexicon (:func:`dialog.speech.grammar.prepare`), so it hears the words the parser knows in the
orders people use; when that gives nothing (speech far from every frame), it decodes again with
pocketsphinx's generic English model. :meth:`Recognizer.recognize` returns a :class:`Recognition`:
the distinct hypotheses best first, each with a confidence (its share of the n-best's path
scores, so near-equal rivals each get little), and the time decoding took.
"""

from __future__ import annotations

import math
import os
import time
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from lexicon import Grammar

from dialog.speech.audio import RATE, Audio, add_noise, read_wav
from dialog.speech.errors import AudioFormatError, SpeechError, SpeechToolMissing
from dialog.speech.grammar import ModelFiles, prepare

__all__ = ["TEMPERATURE", "Hypothesis", "Recognition", "Recognizer", "pocketsphinx_available", "posteriors"]

#: The default temperature of the confidences (see :class:`Recognizer`).
TEMPERATURE = 0.01

# Silence around the speech: the front end needs a few frames of it to find where speech starts and ends.
_PAD = b"\x00\x00" * (RATE // 5)


def pocketsphinx_available() -> bool:
    """Whether the ``pocketsphinx`` package can be imported."""
    try:
        import pocketsphinx  # noqa: F401
    except ImportError:
        return False
    return True


@dataclass(frozen=True, slots=True)
class Hypothesis:
    """One thing the speaker may have said.

    Attributes:
        text: the words, lower case, separated by single spaces ("" for nothing heard).
        confidence: in [0, 1]; the confidences of a recognition's hypotheses sum to 1.
        score: the decoder's path score, a natural logarithm (higher is better; only differences
            between hypotheses of one utterance mean anything).
    """

    text: str
    confidence: float
    score: float = 0.0


@dataclass(frozen=True, slots=True)
class Recognition:
    """What a :class:`Recognizer` heard in one utterance.

    Attributes:
        hypotheses: distinct hypotheses, most confident first (empty when nothing was heard).
        model: ``"domain"`` (the lexicon's language model), ``"generic"`` (the fallback), or
            ``"grammar"`` (the lexicon's finite-state grammar, :meth:`Recognizer.recognize_grammar`).
        audio_seconds: how long the utterance is.
        decode_seconds: how long decoding took.
    """

    hypotheses: tuple[Hypothesis, ...]
    model: str
    audio_seconds: float
    decode_seconds: float

    @property
    def best(self) -> Hypothesis | None:
        """The most confident hypothesis, or ``None``."""
        return self.hypotheses[0] if self.hypotheses else None

    @property
    def real_time_factor(self) -> float:
        """Decoding time over audio time (below 1: faster than real time)."""
        return self.decode_seconds / self.audio_seconds if self.audio_seconds else 0.0


class Recognizer:
    """A pocketsphinx decoder over a lexicon's language model, with the generic model as fallback.

    Args:
        files: the language model and dictionary (:func:`dialog.speech.grammar.prepare`).
        nbest: how many distinct hypotheses to keep at most (10: on the development set, every
            twelfth command from the third, the spoken request was among ten for 81.9% of the
            utterances and among five for 77.1%, and rescoring found it: 72.4% right against 70.5%).
        fallback: decode with the generic English model when the lexicon's gives nothing.
        noise_floor_db: white noise this many decibels below the speech is added before decoding
            (``None``: none). The acoustic model was trained on recorded speech, which always has a
            noise floor; synthesized speech has exact digital silence between words, on which the
            front end's noise estimate and cepstral normalization go wrong (measured on the
            development set, espeak-ng's en-us voice: 15 of 40 commands read right without a floor,
            31 of 40 at 30 dB). Recorded speech, already above such a floor, is barely changed.
        seed: seeds the floor's noise and the front end's dither, so decoding is reproducible.
        temperature: the confidences are the n-best list's posteriors at this temperature,
            ``softmax(score / temperature)``. The decoder's scores are scaled for its search,
            not as probabilities: rivals differ by a few hundredths, so at 1 every confidence
            is nearly equal. On synthesized commands of the development set (every sixth from
            the second, three voices) the log loss of "this hypothesis reads as the spoken
            request" was 1.59 at 0.01, 1.15 at 0.02, 1.006 at 0.05 and 1.001 at 1: beyond their
            order the scores tell little, and the parse (:func:`dialog.speech.rescore.rescore`)
            does most of the ranking. What the dialog uses is the confidence of the best after
            rescoring, and that was fitted (``bench_speech.py --fit``: every 36th command from
            the third, clean, 20 and 10 dB): the log loss of "the best reads as the request" was
            least at 0.01 (0.816; 0.868 at 0.05), and on the measured subset the expected
            calibration error fell from 0.36 to 0.20 in clean speech and from 0.40 to 0.22 at
            20 dB (0.21 and 0.22 at 10 dB).
    Raises:
        SpeechToolMissing: when pocketsphinx is not installed.
    """

    def __init__(
        self,
        files: ModelFiles,
        *,
        nbest: int = 10,
        fallback: bool = True,
        noise_floor_db: float | None = 35.0,
        seed: int = 1,
        temperature: float = TEMPERATURE,
    ) -> None:
        if nbest < 1:
            raise ValueError(f"nbest: expected 1 or more, found {nbest}")
        if not temperature > 0:
            raise ValueError(f"temperature: expected a positive number, found {temperature}")
        try:
            import pocketsphinx
        except ImportError:
            raise SpeechToolMissing("pocketsphinx is not installed (pip install 'ccgdialog[voice]')") from None
        self.files = files
        self.nbest = nbest
        self.fallback = fallback
        self.noise_floor_db = noise_floor_db
        self.seed = seed
        self.temperature = temperature
        self._ps = pocketsphinx
        self._decoder = self._make(str(files.language_model), str(files.dictionary))
        self._generic: object | None = None
        self._grammar_added = False

    @classmethod
    def for_workspace(cls, grammar: Grammar, workspace: str | os.PathLike[str], **options: object) -> Recognizer:
        """A recognizer for ``grammar``, its files made (or reused) in ``workspace``."""
        return cls(prepare(grammar, workspace), **options)  # type: ignore[arg-type]

    def _make(self, lm: str, dictionary: str) -> object:
        ps = self._ps
        # dither: exact digital silence has no log energy; the seed keeps decoding reproducible
        return ps.Decoder(
            hmm=ps.get_model_path("en-us/en-us"), lm=lm, dict=dictionary, logfn=os.devnull, dither=True, seed=self.seed
        )

    def _generic_decoder(self) -> object:
        if self._generic is None:
            ps = self._ps
            self._generic = self._make(ps.get_model_path("en-us/en-us.lm.bin"), ps.get_model_path("en-us/cmudict-en-us.dict"))
        return self._generic

    def _signal(self, audio: Audio) -> bytes:
        padded = Audio(audio.rate, _PAD + audio.pcm + _PAD)
        if self.noise_floor_db is None or not audio.samples.any():
            return padded.pcm
        # one generator per utterance, from the seed and the audio, so equal audio decodes equally
        rng = np.random.default_rng([self.seed, zlib.crc32(audio.pcm)])
        return add_noise(padded, self.noise_floor_db, rng).pcm

    def _decode(self, decoder: object, pcm: bytes) -> tuple[Hypothesis, ...]:
        d = decoder
        d.start_utt()  # type: ignore[attr-defined]
        d.process_raw(pcm, full_utt=True)  # type: ignore[attr-defined]
        d.end_utt()  # type: ignore[attr-defined]
        best = d.hyp()  # type: ignore[attr-defined]
        if best is None or not best.hypstr.strip():
            return ()
        # pocketsphinx gives a path score as a probability-like number; its logarithm is the score
        scores: dict[str, float] = {}
        for i, h in enumerate(d.nbest()):  # type: ignore[attr-defined]
            if i >= 10 * self.nbest:
                break
            if h is None or not h.score > 0:  # the n-best search can end in an empty entry
                continue
            text = _clean(h.hypstr)
            score = math.log(h.score)
            if text and score > scores.get(text, -math.inf):
                scores[text] = score
        top = _clean(best.hypstr)
        # the best path leads even when the n-best search ranks it otherwise
        lead = max(scores.values(), default=0.0)
        scores[top] = max(scores.get(top, -math.inf), lead)
        ranked = [top] + sorted((t for t in scores if t != top), key=lambda t: (-scores[t], t))
        kept = ranked[: self.nbest]
        return tuple(Hypothesis(t, c, scores[t]) for t, c in zip(kept, posteriors([scores[t] for t in kept], self.temperature)))

    def recognize(self, audio: Audio) -> Recognition:
        """What was said in ``audio``.

        Raises:
            AudioFormatError: for audio at another rate than 16 kHz.
        """
        if audio.rate != RATE:
            raise AudioFormatError(f"expected {RATE} Hz audio, found {audio.rate} Hz")
        start = time.perf_counter()
        signal = self._signal(audio)
        hypotheses, model = self._decode(self._decoder, signal), "domain"
        if not hypotheses and self.fallback:
            hypotheses, model = self._decode(self._generic_decoder(), signal), "generic"
        return Recognition(hypotheses, model, audio.seconds, time.perf_counter() - start)

    def recognize_grammar(self, audio: Audio) -> Recognition:
        """What was said in ``audio``, decoded with the files' finite-state grammar instead of the
        language model: one hypothesis (model ``"grammar"``), a sentence of the grammar, or none.

        The grammar only has the frames' sentences, so what it hears always reads as one of them:
        on its own it is worse than the language model (on the development set, every twelfth
        command from the first, three voices: 54% of requests read right against 73%), but where
        the language model's best reading is no whole request it is often right
        (:func:`dialog.speech.rescore.with_grammar`).

        Raises:
            AudioFormatError: for audio at another rate than 16 kHz.
            SpeechError: when the files have no grammar.
        """
        if audio.rate != RATE:
            raise AudioFormatError(f"expected {RATE} Hz audio, found {audio.rate} Hz")
        if self.files.grammar is None:
            raise SpeechError(f"{self.files.directory}: no grammar among the recognizer's files")
        start = time.perf_counter()
        d = self._decoder
        default = d.current_search()  # type: ignore[attr-defined]
        if not self._grammar_added:
            d.add_jsgf_string("grammar", self.files.grammar.read_text(encoding="utf-8"))  # type: ignore[attr-defined]
            self._grammar_added = True
        d.activate_search("grammar")  # type: ignore[attr-defined]
        try:
            d.start_utt()  # type: ignore[attr-defined]
            d.process_raw(self._signal(audio), full_utt=True)  # type: ignore[attr-defined]
            d.end_utt()  # type: ignore[attr-defined]
            best = d.hyp()  # type: ignore[attr-defined]
        finally:
            d.activate_search(default)  # type: ignore[attr-defined]
        text = _clean(best.hypstr) if best is not None else ""
        hypotheses = (Hypothesis(text, 1.0, math.log(best.score) if best.score > 0 else 0.0),) if text else ()
        return Recognition(hypotheses, "grammar", audio.seconds, time.perf_counter() - start)

    def recognize_file(self, path: str | os.PathLike[str]) -> Recognition:
        """What was said in the 16 kHz mono WAV file at ``path``.

        Raises:
            AudioFormatError: for a file that is no such WAV, naming it.
            OSError: for a file that cannot be read.
        """
        return self.recognize(read_wav(Path(path)))


def posteriors(scores: Sequence[float], temperature: float) -> tuple[float, ...]:
    """``softmax(score / temperature)`` of log ``scores``: non-negative, summing to 1.

    >>> [round(p, 3) for p in posteriors([0.0, -0.01], 0.01)]
    [0.731, 0.269]

    Raises:
        ValueError: for a temperature that is not positive.
    """
    if not temperature > 0:
        raise ValueError(f"temperature: expected a positive number, found {temperature}")
    if not scores:
        return ()
    top = max(scores)
    weights = [math.exp((s - top) / temperature) for s in scores]
    total = sum(weights)
    return tuple(w / total for w in weights)


def _clean(text: str) -> str:
    # pocketsphinx marks filler and silence words as <sil>, [NOISE], (1) alternatives
    words = [w.split("(")[0] for w in text.split() if not (w.startswith("<") or w.startswith("["))]
    return " ".join(words)
