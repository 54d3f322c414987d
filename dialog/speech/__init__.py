"""dialog.speech: the robot hears and speaks, offline.

Speech in: a :class:`Recognizer` decodes 16 kHz mono audio with pocketsphinx, using a language
model and pronunciation dictionary made from the workspace's lexicon (:func:`prepare`: every word
the parser knows, the sentence frames of requests and answers filled with its items, people and
rooms, yes and no, letters for spelling; remade when the lexicon grows), and the generic English
model as a fallback. It returns a :class:`Recognition`, an n-best list of :class:`Hypothesis`
values with confidences; :func:`dialog.speech.rescore.rescore` reranks it by what the parser makes
of each hypothesis (and where no hypothesis is a whole request, the frames' finite-state grammar
may complete the best's reading, :func:`dialog.speech.rescore.with_grammar`), and
:class:`dialog.speech.listen.Listener` does both for a dialog turn, with the model of the agent's
current lexicon (a spelling model at the name prompt, where a spelling is heard letter by letter,
:mod:`dialog.speech.spelling`), for :meth:`dialog.agent.Agent.respond_heard`. Speech out: :func:`synthesize` speaks a line with espeak-ng in a
:class:`Voice`. Audio is an :class:`Audio` value, read and written as WAV (:func:`read_wav`,
:func:`write_wav`); :func:`add_noise` mixes white noise at a signal-to-noise ratio. The microphone
and the speaker of ``ccgdialog chat --voice`` are :mod:`dialog.speech.microphone`'s (sounddevice).

Nothing here is imported by ``import dialog``: pocketsphinx is the optional extra
``ccgdialog[voice]``, and espeak-ng is Debian's package.
"""

from __future__ import annotations

from dialog.speech.audio import RATE, Audio, add_noise, read_wav, resample, wav_bytes, write_wav
from dialog.speech.errors import AudioFormatError, NoAudioDevice, SpeechError, SpeechToolMissing
from dialog.speech.grammar import ModelFiles, Vocabulary, prepare, vocabulary
from dialog.speech.recognizer import Hypothesis, Recognition, Recognizer, pocketsphinx_available
from dialog.speech.synth import Voice, espeak_available, ipa, synthesize

__all__ = [
    "Audio",
    "AudioFormatError",
    "Hypothesis",
    "ModelFiles",
    "NoAudioDevice",
    "RATE",
    "Recognition",
    "Recognizer",
    "SpeechError",
    "SpeechToolMissing",
    "Vocabulary",
    "Voice",
    "add_noise",
    "espeak_available",
    "ipa",
    "pocketsphinx_available",
    "prepare",
    "read_wav",
    "resample",
    "synthesize",
    "vocabulary",
    "wav_bytes",
    "write_wav",
]
