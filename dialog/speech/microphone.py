"""The microphone and the speaker, through sounddevice (PortAudio), for ``ccgdialog chat --voice``.

A :class:`Microphone` opens the default (or a named) input device and records one utterance, as
16 kHz mono :class:`~dialog.speech.audio.Audio` whatever the device's own rate: push-to-talk
(:meth:`Microphone.record_until`, from the robot's turn until the person presses Enter) or until a
pause (:meth:`Microphone.record_utterance`), found by the signal's energy (:class:`Endpointer`).
A :class:`Speaker` plays the robot's lines. Both raise :class:`~dialog.speech.errors.NoAudioDevice`
in one sentence when sounddevice, its PortAudio library or the device is missing.

The endpointer alone needs no device:

>>> import numpy as np
>>> quiet, loud = np.zeros(8000), np.full(8000, 3000.0)
>>> end = Endpointer(16000, Endpointing(pause_seconds=0.3, lead_seconds=0.0))
>>> [end.feed(block) for block in (quiet, loud, quiet)]
[False, False, True]
>>> end.heard_speech, round(end.audio.seconds, 2)
(True, 0.81)
"""

from __future__ import annotations

import math
import queue
from collections import deque
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from dialog.speech.audio import RATE, Audio, resample
from dialog.speech.errors import NoAudioDevice

__all__ = ["Endpointer", "Endpointing", "Microphone", "Speaker", "load_sounddevice"]

T = TypeVar("T")

#: The length of the frames whose energy is measured, in seconds.
FRAME_SECONDS = 0.03


def load_sounddevice() -> Any:
    """The ``sounddevice`` module.

    Raises:
        NoAudioDevice: when it is not installed, or cannot load the PortAudio library.
    """
    try:
        import sounddevice
    except ImportError:
        raise NoAudioDevice("the Python package sounddevice is not installed (pip install 'ccgdialog[voice]')") from None
    except OSError as exc:  # sounddevice loads PortAudio when imported
        raise NoAudioDevice(f"sounddevice cannot load the PortAudio library ({exc}; on Debian: apt-get install libportaudio2)") from None
    return sounddevice


def _device_info(sd: Any, device: int | str | None, kind: str) -> dict[str, Any]:
    what = "microphone" if kind == "input" else "speaker"
    try:
        info = dict(sd.query_devices(device, kind=kind))
    except Exception as exc:  # sounddevice raises ValueError or PortAudioError when there is none
        detail = str(exc).strip() or type(exc).__name__
        raise NoAudioDevice(f"PortAudio has no {kind} device ({detail})" if device is None
                            else f"no {what} {device!r} ({detail})") from None
    if int(info.get(f"max_{kind}_channels", 0)) < 1:
        raise NoAudioDevice(f"the device {info.get('name', device)!r} has no {kind} channels")
    return info


@dataclass(frozen=True, slots=True)
class Endpointing:
    """When an utterance recorded until a pause begins and ends.

    The signal is cut into frames of 30 ms (:data:`FRAME_SECONDS`); a frame whose RMS is above
    ``threshold_db`` decibels of full scale is speech.

    Attributes:
        threshold_db: the loudness of speech, in dB of full scale (0 is the loudest a 16-bit
            sample holds); -40 is well above a quiet room picked up by a laptop's microphone.
        pause_seconds: quiet after speech that ends the utterance.
        max_seconds: the longest utterance; it ends there even without a pause.
        wait_seconds: how long to wait for speech to begin; then nothing was said.
        lead_seconds: the audio kept from before the first loud frame, so the first sound is not cut.

    Raises:
        ValueError: naming the field, for a value out of range.
    """

    threshold_db: float = -40.0
    pause_seconds: float = 0.8
    max_seconds: float = 15.0
    wait_seconds: float = 10.0
    lead_seconds: float = 0.3

    def __post_init__(self) -> None:
        if not -120 < self.threshold_db < 0:
            raise ValueError(f"Endpointing.threshold_db: expected a number between -120 and 0, found {self.threshold_db}")
        for name in ("pause_seconds", "max_seconds", "wait_seconds"):
            value = getattr(self, name)
            if not (value > 0 and math.isfinite(value)):
                raise ValueError(f"Endpointing.{name}: expected a positive number of seconds, found {value}")
        if not (0 <= self.lead_seconds and math.isfinite(self.lead_seconds)):
            raise ValueError(f"Endpointing.lead_seconds: expected 0 or more seconds, found {self.lead_seconds}")


class Endpointer:
    """Finds one utterance in a stream of samples by their energy (mutable: fed block by block).

    Speech begins at the first loud frame; the utterance keeps ``lead_seconds`` of frames before
    it and ends with the frame that completes ``pause_seconds`` of quiet frames after the last loud
    one, or at ``max_seconds``. Without a loud frame in ``wait_seconds`` it ends with nothing.

    Args:
        rate: the samples' rate.
        config: the thresholds and times.
    """

    def __init__(self, rate: int, config: Endpointing | None = None) -> None:
        self.rate = rate
        self.config = config if config is not None else Endpointing()
        self.frame = max(1, round(rate * FRAME_SECONDS))
        seconds = self.frame / rate
        self._pause_frames = math.ceil(self.config.pause_seconds / seconds - 1e-9)
        self._max_frames = max(1, math.floor(self.config.max_seconds / seconds + 1e-9))
        self._wait_frames = max(1, math.ceil(self.config.wait_seconds / seconds - 1e-9))
        self._lead: deque[np.ndarray] = deque(maxlen=max(1, math.floor(self.config.lead_seconds / seconds + 1e-9)))
        self._keep_lead = self.config.lead_seconds > 0
        # full scale is 32768; a frame is loud when its mean square is above this
        self._loud = (32768.0 * 10 ** (self.config.threshold_db / 20)) ** 2
        self._rest = np.zeros(0)
        self._kept: list[np.ndarray] = []
        self._frames = self._quiet = 0
        self.heard_speech = False
        self.done = False

    def feed(self, samples: np.ndarray) -> bool:
        """Take the next samples (on the int16 scale); return whether the utterance has ended."""
        if self.done:
            return True
        data = np.concatenate([self._rest, np.asarray(samples, dtype=np.float64).reshape(-1)])
        whole = len(data) // self.frame * self.frame
        self._rest = data[whole:]
        for frame in data[:whole].reshape(-1, self.frame):
            self._frames += 1
            loud = float(np.mean(frame ** 2)) > self._loud
            if not self.heard_speech:
                if loud:
                    self.heard_speech = True
                    self._kept = [*self._lead, frame] if self._keep_lead else [frame]
                    self._frames = 1
                elif self._frames >= self._wait_frames:
                    self.done = True
                else:
                    self._lead.append(frame)
            else:
                self._kept.append(frame)
                self._quiet = 0 if loud else self._quiet + 1
                if self._quiet >= self._pause_frames or self._frames >= self._max_frames:
                    self.done = True
            if self.done:
                break
        return self.done

    @property
    def audio(self) -> Audio:
        """The utterance so far (empty before speech began), at the samples' rate."""
        samples = np.concatenate(self._kept) if self._kept else np.zeros(0)
        return Audio.from_samples(samples, self.rate)


class Microphone:
    """An input device, recording utterances as 16 kHz mono audio.

    Args:
        device: a sounddevice device (index or name); ``None``: the default input.
        block_seconds: how much audio each read of the device holds.

    Raises:
        NoAudioDevice: without sounddevice, PortAudio or an input device.
    """

    def __init__(self, device: int | str | None = None, *, block_seconds: float = FRAME_SECONDS) -> None:
        self._sd = load_sounddevice()
        info = _device_info(self._sd, device, "input")
        self.device = device
        self.name = str(info.get("name", device))
        # the device's own rate: PortAudio may refuse 16 kHz; the recording is resampled instead
        self.rate = int(round(float(info.get("default_samplerate") or RATE)))
        self.block = max(1, round(self.rate * block_seconds))

    @contextmanager
    def _stream(self, blocks: queue.Queue[np.ndarray]) -> Iterator[None]:
        def callback(indata: Any, frames: int, time: Any, status: Any) -> None:
            blocks.put(np.array(indata, dtype=np.int16).reshape(-1))

        try:
            stream = self._sd.InputStream(samplerate=self.rate, channels=1, dtype="int16", device=self.device,
                                          blocksize=self.block, callback=callback)
        except Exception as exc:  # PortAudioError: the device is busy, gone, or refuses mono 16-bit
            raise NoAudioDevice(f"the microphone {self.name!r} cannot be opened ({str(exc).strip() or type(exc).__name__})") from None
        with stream:
            yield

    def record_until(self, stop: Callable[[], T]) -> tuple[Audio, T]:
        """Record while ``stop()`` runs (push-to-talk: it waits for Enter); return the recording at
        16 kHz and what ``stop`` returned."""
        blocks: queue.Queue[np.ndarray] = queue.Queue()
        with self._stream(blocks):
            result = stop()
        parts = []
        while not blocks.empty():
            parts.append(blocks.get_nowait())
        samples = np.concatenate(parts) if parts else np.zeros(0, dtype=np.int16)
        return resample(Audio.from_samples(samples, self.rate), RATE), result

    def record_utterance(self, config: Endpointing | None = None) -> Audio:
        """Record one utterance, from the first loud frame to the pause after it (see
        :class:`Endpointer`), at 16 kHz; empty audio when nobody spoke within ``wait_seconds``.

        Raises:
            NoAudioDevice: when the device stops sending sound.
        """
        end = Endpointer(self.rate, config)
        blocks: queue.Queue[np.ndarray] = queue.Queue()
        with self._stream(blocks):
            while True:
                try:
                    block = blocks.get(timeout=5.0)
                except queue.Empty:
                    raise NoAudioDevice(f"the microphone {self.name!r} sent no sound for 5 seconds") from None
                if end.feed(block):
                    break
        return resample(end.audio, RATE)


class Speaker:
    """An output device that plays audio (the robot's lines).

    Args:
        device: a sounddevice device (index or name); ``None``: the default output.

    Raises:
        NoAudioDevice: without sounddevice, PortAudio or an output device.
    """

    def __init__(self, device: int | str | None = None) -> None:
        self._sd = load_sounddevice()
        info = _device_info(self._sd, device, "output")
        self.device = device
        self.name = str(info.get("name", device))
        self.rate = int(round(float(info.get("default_samplerate") or RATE)))

    def play(self, audio: Audio) -> None:
        """Play ``audio`` (at the device's rate) and wait until it has been heard: the microphone is
        opened only after the robot has finished speaking, so it does not hear itself."""
        sound = resample(audio, self.rate)
        try:
            self._sd.play(sound.samples, sound.rate, device=self.device)
            self._sd.wait()
        except Exception as exc:  # PortAudioError: the device went away
            raise NoAudioDevice(f"the speaker {self.name!r} cannot play ({str(exc).strip() or type(exc).__name__})") from None
