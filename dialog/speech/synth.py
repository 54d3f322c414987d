"""Speech output: text to 16 kHz mono audio, and words to phonemes, with Debian's ``espeak-ng``.

:func:`synthesize` speaks a line in a voice (``en-us``, ``en-gb``, a variant such as ``en-us+f3``)
at a speed in words per minute and returns :class:`~dialog.speech.audio.Audio` at the recognizer's
rate; :func:`ipa` gives the phonemes espeak-ng would say for a word, which
:mod:`dialog.speech.pronounce` maps to the recognizer's phone set.
"""

from __future__ import annotations

import shutil
import subprocess
from dataclasses import dataclass

from dialog.speech.audio import RATE, Audio, read_wav, resample
from dialog.speech.errors import SpeechError, SpeechToolMissing

__all__ = ["ESPEAK", "Voice", "espeak_available", "ipa", "synthesize"]

#: The synthesizer's command.
ESPEAK = "espeak-ng"


@dataclass(frozen=True, slots=True)
class Voice:
    """How :func:`synthesize` speaks.

    Attributes:
        name: an espeak-ng voice (``espeak-ng --voices=en`` lists them), optionally ``+variant``.
        speed: words per minute (espeak-ng takes 80 to 450).
        pitch: 0 to 99, espeak-ng's default 50.
    """

    name: str = "en-us"
    speed: int = 160
    pitch: int = 50

    def __post_init__(self) -> None:
        if not self.name or any(c.isspace() for c in self.name):
            raise ValueError(f"Voice.name: expected an espeak-ng voice name, found {self.name!r}")
        if not 80 <= self.speed <= 450:
            raise ValueError(f"Voice.speed: expected 80 to 450 words per minute, found {self.speed}")
        if not 0 <= self.pitch <= 99:
            raise ValueError(f"Voice.pitch: expected 0 to 99, found {self.pitch}")

    def __str__(self) -> str:
        return f"{self.name}@{self.speed}"


def espeak_available() -> bool:
    """Whether ``espeak-ng`` is on the PATH."""
    return shutil.which(ESPEAK) is not None


def _run(arguments: list[str], text: str) -> bytes:
    if not espeak_available():
        raise SpeechToolMissing(f"{ESPEAK} is not installed (on Debian: apt-get install espeak-ng)")
    done = subprocess.run([ESPEAK, *arguments], input=text.encode("utf-8"), capture_output=True, check=False)
    if done.returncode != 0:
        message = done.stderr.decode("utf-8", "replace").strip().splitlines()
        raise SpeechError(f"{ESPEAK} {' '.join(arguments)}: exited with status {done.returncode}: {message[-1] if message else ''}")
    return done.stdout


def synthesize(text: str, voice: Voice | None = None, *, rate: int = RATE) -> Audio:
    """Speak ``text`` with ``voice`` (default :class:`Voice()`); return mono audio at ``rate`` Hz.

    Raises:
        SpeechToolMissing: when espeak-ng is not installed.
        SpeechError: when espeak-ng fails (an unknown voice, say).
    """
    v = voice if voice is not None else Voice()
    wav = _run(["-v", v.name, "-s", str(v.speed), "-p", str(v.pitch), "--stdout", "--stdin"], text)
    return resample(read_wav(wav, rate=None), rate)


def ipa(word: str, *, voice: str = "en-us") -> str:
    """The phonemes espeak-ng says for ``word``, in IPA with stress marks (``"nate"`` -> ``"nˈeɪt"``).

    Raises:
        SpeechToolMissing: when espeak-ng is not installed.
    """
    out = _run(["-q", "--ipa", "-v", voice, "--stdin"], word)
    return " ".join(out.decode("utf-8").split())
