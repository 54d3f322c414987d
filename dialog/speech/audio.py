"""Audio values: 16-bit mono PCM with its rate, read from and written to WAV files.

:class:`Audio` is a frozen value holding the samples as little-endian 16-bit bytes. :func:`read_wav`
checks a file is what the recognizer takes (a WAV, 16-bit, mono, :data:`RATE` Hz) and says what it
found otherwise; :func:`resample` and :func:`add_noise` make the versions the benchmark needs
(white noise at a given signal-to-noise ratio, drawn from a seeded generator).

>>> a = Audio(RATE, b"\\x00\\x00" * 160)
>>> a.seconds
0.01
"""

from __future__ import annotations

import io
import os
import wave
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dialog.speech.errors import AudioFormatError

__all__ = [
    "Audio",
    "RATE",
    "add_noise",
    "read_wav",
    "resample",
    "wav_bytes",
    "write_wav",
]

#: The sample rate the recognizer's acoustic model was trained on.
RATE = 16000


@dataclass(frozen=True, slots=True)
class Audio:
    """Mono 16-bit PCM audio.

    Attributes:
        rate: samples per second.
        pcm: the samples, little-endian signed 16-bit, two bytes each.
    """

    rate: int
    pcm: bytes

    def __post_init__(self) -> None:
        if self.rate <= 0:
            raise AudioFormatError(f"expected a positive sample rate, found {self.rate}")
        if len(self.pcm) % 2:
            raise AudioFormatError(f"expected 16-bit samples (an even number of bytes), found {len(self.pcm)} bytes")

    @property
    def samples(self) -> np.ndarray:
        """The samples as a read-only int16 array."""
        return np.frombuffer(self.pcm, dtype="<i2")

    @property
    def seconds(self) -> float:
        """The duration."""
        return len(self.pcm) / 2 / self.rate

    @classmethod
    def from_samples(cls, samples: np.ndarray, rate: int) -> Audio:
        """Audio from float or integer samples on the int16 scale, rounded and clipped to 16 bits."""
        clipped = np.clip(np.round(np.asarray(samples, dtype=np.float64)), -32768, 32767).astype("<i2")
        return cls(rate, clipped.tobytes())


def _describe(path: str | os.PathLike[str] | None) -> str:
    return os.fspath(path) if path is not None else "<audio>"


def read_wav(source: str | os.PathLike[str] | bytes, *, rate: int | None = RATE) -> Audio:
    """Read a 16-bit mono WAV file (a path, or the file's bytes).

    Args:
        source: the file's path or its contents.
        rate: the sample rate the file must have; ``None`` takes any rate.

    Raises:
        AudioFormatError: for a file that is not a WAV, not 16-bit, not mono, or at another rate;
            the message names the file and what was found.
        OSError: for a file that cannot be read.
    """
    where = "<audio>" if isinstance(source, bytes) else _describe(source)
    data = source if isinstance(source, bytes) else Path(source).read_bytes()
    try:
        with wave.open(io.BytesIO(data), "rb") as w:
            channels, width, found_rate, frames = w.getnchannels(), w.getsampwidth(), w.getframerate(), w.getnframes()
            pcm = w.readframes(frames)
    except (wave.Error, EOFError) as exc:
        if data[:4] == b"RIFF" and data[8:12] == b"WAVE":  # a WAV of another sample format or header
            raise AudioFormatError(f"{where}: expected 16-bit mono PCM, found {_kind(data)}"
                                   f" (convert it: sox IN.wav -r {rate or RATE} -c 1 -b 16 OUT.wav)") from None
        raise AudioFormatError(f"{where}: expected a WAV file (RIFF, PCM), found {_kind(data)} ({exc})") from None
    if channels != 1:
        raise AudioFormatError(f"{where}: expected mono audio, found {channels} channels")
    if width != 2:
        raise AudioFormatError(f"{where}: expected 16-bit samples, found {8 * width}-bit")
    if rate is not None and found_rate != rate:
        raise AudioFormatError(
            f"{where}: expected {rate} Hz audio, found {found_rate} Hz (convert it: sox IN.wav -r {rate} -c 1 -b 16 OUT.wav)"
        )
    return Audio(found_rate, pcm)


def _kind(data: bytes) -> str:
    if not data:
        return "an empty file"
    if data[:4] == b"RIFF" and data[8:12] == b"WAVE":
        return _wav_format(data)
    head = data[:64]
    if all(b in (9, 10, 13) or 32 <= b < 127 for b in head):
        return "text"
    return "binary data that is no WAV"


def write_wav(audio: Audio, path: str | os.PathLike[str]) -> Path:
    """Write ``audio`` as a 16-bit mono WAV file at ``path``; return the path."""
    target = Path(path)
    with wave.open(str(target), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(audio.rate)
        w.writeframes(audio.pcm)
    return target


def wav_bytes(audio: Audio) -> bytes:
    """The bytes of ``audio`` as a WAV file."""
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(audio.rate)
        w.writeframes(audio.pcm)
    return buffer.getvalue()


def resample(audio: Audio, rate: int = RATE) -> Audio:
    """``audio`` at ``rate`` samples per second (polyphase filtering, so no aliasing)."""
    if audio.rate == rate:
        return audio
    from math import gcd

    from scipy.signal import resample_poly

    g = gcd(rate, audio.rate)
    return Audio.from_samples(resample_poly(audio.samples.astype(np.float64), rate // g, audio.rate // g), rate)


def add_noise(audio: Audio, snr_db: float, rng: np.random.Generator) -> Audio:
    """``audio`` with white Gaussian noise added at ``snr_db`` decibels signal-to-noise ratio.

    The signal's power is measured over its non-silent samples (those above 1% of the peak), so
    the pauses a synthesizer leaves do not lower it.

    Raises:
        AudioFormatError: for silent audio, which has no signal to measure.
    """
    x = audio.samples.astype(np.float64)
    loud = np.abs(x) > 0.01 * np.max(np.abs(x), initial=0.0)
    if not loud.any():
        raise AudioFormatError("cannot add noise at a signal-to-noise ratio to silent audio")
    power = float(np.mean(x[loud] ** 2))
    noise = rng.normal(0.0, np.sqrt(power / 10 ** (snr_db / 10)), size=x.shape)
    return Audio.from_samples(x + noise, audio.rate)


def _wav_format(data: bytes) -> str:
    """What a WAV file the reader cannot take holds, from its ``fmt`` chunk: "a 24-bit PCM WAV file
    with 2 channels" (PCM, said as such, also when the header is the extensible kind)."""
    at = 12
    while at + 8 <= len(data):
        chunk, size = data[at:at + 4], int.from_bytes(data[at + 4:at + 8], "little")
        if chunk == b"fmt " and size >= 16 and at + 24 <= len(data):
            tag = int.from_bytes(data[at + 8:at + 10], "little")
            channels = int.from_bytes(data[at + 10:at + 12], "little")
            bits = int.from_bytes(data[at + 22:at + 24], "little")
            if tag == 0xFFFE and size >= 40 and at + 34 <= len(data):  # WAVE_FORMAT_EXTENSIBLE: the sub-format says
                tag = int.from_bytes(data[at + 32:at + 34], "little")
            kind = "PCM" if tag == 1 else ("floating-point" if tag == 3 else f"format-{tag}")
            return f"a {bits}-bit {kind} WAV file with {channels} channel{'s' if channels != 1 else ''}"
        at += 8 + size + (size & 1)
    return "a WAV file with no format chunk"
