"""Spoken turns of the web service: an uploaded recording to what the robot heard.

A turn may carry a recording instead of a line: ``POST /api/sessions/{id}/turns`` as
``multipart/form-data`` with a WAV file in the field :data:`AUDIO_FIELD` (the page sends 16 kHz
mono, converted in the browser; other common rates are resampled here). :func:`read_upload`
checks the file and says in one sentence what is wrong with one it refuses (no WAV, empty,
silent, too long); :class:`Ears` recognizes it with the model of the session's lexicon (one
:class:`dialog.speech.listen.Listener` per workspace, built on the first spoken turn and
remade when the lexicon grows) for the question the robot asked; :func:`heard_json` is what
the reply says was heard.

>>> from dialog.speech import RATE, Audio, wav_bytes
>>> read_upload(wav_bytes(Audio(RATE, b"\\x10\\x00" * RATE)), max_seconds=20).seconds
1.0
>>> read_upload(b"hello", max_seconds=20)
Traceback (most recent call last):
    ...
dialog.web.errors.AudioNotWav: the recording must be a WAV file (16-bit mono PCM), found text
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

from dialog.web.errors import AudioNotWav, AudioRefused, AudioTooLong, SpeechOff

__all__ = ["AUDIO_FIELD", "RATES", "Ears", "heard_json", "read_upload", "speech_available", "speech_missing"]

#: The form field of a spoken turn's recording.
AUDIO_FIELD = "audio"

#: The sample rates a recording may have: 16 kHz is heard as it is, the others (a browser's or a
#: sound card's usual rates) are resampled to it. Other rates are refused: resampling between rates
#: without a large common divisor takes a filter too long to run for every upload.
RATES: tuple[int, ...] = (8000, 11025, 16000, 22050, 24000, 32000, 44100, 48000)


def speech_missing() -> str | None:
    """What this server lacks to hear spoken turns (a sentence naming the packages of the ``voice``
    extra that are not installed: pocketsphinx recognizes, python-multipart reads the forms), or ``None``."""
    import importlib.util

    from dialog.speech import pocketsphinx_available

    missing = [] if pocketsphinx_available() else ["pocketsphinx"]
    if importlib.util.find_spec("python_multipart") is None and importlib.util.find_spec("multipart") is None:
        missing.append("python-multipart")
    if not missing:
        return None
    return f"this server cannot hear speech (its voice extra is not installed: {' and '.join(missing)}); please type instead"


def speech_available() -> bool:
    """Whether this server can hear spoken turns (:func:`speech_missing` finds nothing missing)."""
    return speech_missing() is None


def read_upload(data: bytes, *, max_seconds: float) -> Any:
    """The recording ``data`` (a WAV file's bytes) as 16 kHz :class:`dialog.speech.Audio`.

    Raises:
        AudioNotWav: for bytes that are no 16-bit mono PCM WAV, or a sample rate not in :data:`RATES`.
        AudioRefused: for an empty recording, or one of exact silence (a muted microphone).
        AudioTooLong: for a recording over ``max_seconds``.
    """
    from dialog.speech import RATE, AudioFormatError, read_wav, resample

    if not data:
        raise AudioRefused("the recording is empty: no audio was sent")
    try:
        audio = read_wav(data, rate=None)
    except AudioFormatError as exc:
        found = str(exc).removeprefix("<audio>: ")
        if found.startswith("expected a WAV file"):
            found = found[found.find("found"):].split(" (")[0]
        raise AudioNotWav(f"the recording must be a WAV file (16-bit mono PCM), {found}") from None
    if audio.rate not in RATES:
        raise AudioNotWav(f"the recording's sample rate is {audio.rate} Hz; expected one of "
                          f"{', '.join(str(r) for r in RATES)} Hz (16000 is heard as it is)")
    if not audio.pcm:
        raise AudioRefused("the recording is empty: the WAV file has no samples")
    if audio.seconds > max_seconds:
        raise AudioTooLong(f"the recording is {audio.seconds:.1f} seconds long; at most {max_seconds:g} seconds, "
                           "please say it in fewer words")
    if not audio.samples.any():
        raise AudioRefused("the recording is silent (every sample is zero): is the microphone muted?")
    return resample(audio, RATE)


def heard_json(heard: Any) -> dict[str, Any]:
    """What a reply says was heard: ``{"text", "confidence", "hypotheses": [{"text", "confidence"}, ...],
    "model", "spelled"}`` of a :class:`dialog.speech.listen.Heard` (``text`` "" and ``confidence`` 0
    when nothing was heard). The confidences are rounded to four places."""
    pairs = [{"text": text, "confidence": round(confidence, 4)} for text, confidence in heard.hypotheses]
    return {
        "text": heard.text,
        "confidence": pairs[0]["confidence"] if pairs else 0.0,
        "hypotheses": pairs,
        "model": heard.recognition.model,
        "spelled": heard.spelled,
    }


class Ears:
    """The recognizers of a service's dialogs: one :class:`~dialog.speech.listen.Listener` per
    workspace a session works on, made on its first spoken turn.

    A listener keeps the recognizer of its lexicon and makes a new one when the lexicon has grown
    (a name learned), as ``ccgdialog chat --audio-in`` does. Its files (language model and
    dictionary) are written under ``files`` whatever the session's workspace, in a folder named by
    a digest of the vocabulary, so the copies a per-session study makes share them. A decoder hears
    one utterance at a time: turns on one workspace are heard one after the other, turns on
    different workspaces in parallel. At most ``keep`` listeners are kept, the least recently used
    let go first.

    Args:
        files: the folder under which the recognizers' files are made (``FILES/speech/``).
        keep: how many workspaces' listeners to keep.
        options: passed to :class:`~dialog.speech.recognizer.Recognizer` (``seed``, ``nbest``, ...).

    Raises:
        ValueError: for ``keep`` below 1.
    """

    def __init__(self, files: str | os.PathLike[str], *, keep: int = 8, **options: Any) -> None:
        if keep < 1:
            raise ValueError(f"keep: expected 1 or more, found {keep}")
        self.files = Path(files)
        self.keep = keep
        self.options = options
        self._guard = threading.Lock()
        self._listeners: OrderedDict[Path, tuple[Any, threading.Lock]] = OrderedDict()

    def _listener(self, workspace: Path) -> tuple[Any, threading.Lock]:
        from dialog.speech.listen import Listener

        with self._guard:
            entry = self._listeners.get(workspace)
            if entry is None:
                entry = self._listeners[workspace] = (Listener(self.files, **self.options), threading.Lock())
                while len(self._listeners) > self.keep:
                    self._listeners.popitem(last=False)
            self._listeners.move_to_end(workspace)
            return entry

    def hear(self, workspace: str | os.PathLike[str], agent: Any, audio: Any) -> Any:
        """``audio`` as ``agent`` (working on ``workspace``) is to take it: recognized with the model
        of its lexicon, rescored for its pending question (:func:`dialog.speech.listen.prompt_kind`).

        Returns:
            A :class:`dialog.speech.listen.Heard`.

        Raises:
            SpeechOff: when pocketsphinx is not installed.
        """
        from dialog.speech import SpeechToolMissing
        from dialog.speech.listen import prompt_kind

        missing = speech_missing()
        if missing is not None:
            raise SpeechOff(missing)
        listener, lock = self._listener(Path(workspace))
        with lock:
            try:
                return listener.hear(agent.grammar, audio, prompt=prompt_kind(agent.pending))
            except SpeechToolMissing as exc:
                raise SpeechOff(f"this server cannot hear speech ({exc}); please type instead") from None
