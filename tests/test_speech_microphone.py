"""``ccgdialog chat --voice``: the microphone and speaker (sounddevice), the energy endpointer.

No test needs a sound card: a stand-in for the ``sounddevice`` module (:class:`FakeSounddevice`)
plays recordings into the microphone's stream and keeps what the speaker was given. The spoken
dialog also needs espeak-ng and pocketsphinx and is skipped without them, except when
``CCGDIALOG_REQUIRE_VOICE=1`` (``.ci/run`` sets it), when it fails.
"""

from __future__ import annotations

import os
import shutil
import sys
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dialog.cli import main
from dialog.cli.chat import run_chat
from dialog.speech import NoAudioDevice
from dialog.speech.microphone import Endpointer, Endpointing, Microphone, Speaker

RATE = 16000
FRAME = 480  # 30 ms at 16 kHz


def _tone(seconds: float, rate: int = RATE, amplitude: float = 3000.0) -> np.ndarray:
    n = round(seconds * rate)
    return amplitude * np.sin(2 * np.pi * 440 * np.arange(n) / rate)


class FakeSounddevice(types.ModuleType):
    """Stands in for ``sounddevice``: one input and one output device at ``rate``; each input
    stream opened plays the next of ``recordings`` (int16 samples at ``rate``) into its callback,
    then two seconds of silence; ``played`` keeps ``(samples, rate)`` of each ``play``."""

    class PortAudioError(Exception):
        pass

    def __init__(self, recordings: list[np.ndarray] = (), *, rate: int = 48000, inputs: bool = True) -> None:  # type: ignore[assignment]
        super().__init__("sounddevice")
        self.recordings = list(recordings)
        self.rate = rate
        self.inputs = inputs
        self.played: list[tuple[np.ndarray, int]] = []
        self.opened = 0

    def query_devices(self, device: Any = None, kind: str | None = None) -> dict[str, Any]:
        if kind == "input" and not self.inputs:
            raise self.PortAudioError("Error querying device -1")
        return {"name": f"fake {kind}", "max_input_channels": 1 if kind == "input" else 0,
                "max_output_channels": 2 if kind == "output" else 0, "default_samplerate": float(self.rate)}

    def InputStream(self, *, samplerate: int, channels: int, dtype: str, device: Any, blocksize: int, callback: Any) -> Any:
        assert (samplerate, channels, dtype) == (self.rate, 1, "int16")
        fake = self

        class Stream:
            def __enter__(self) -> Stream:
                fake.opened += 1
                sound = fake.recordings.pop(0) if fake.recordings else np.zeros(0)
                signal = np.concatenate([np.asarray(sound, dtype=np.float64), np.zeros(2 * fake.rate)])
                samples = np.clip(np.round(signal), -32768, 32767).astype(np.int16)
                for start in range(0, len(samples), blocksize):
                    block = samples[start:start + blocksize].reshape(-1, 1)
                    callback(block, len(block), None, None)
                return self

            def __exit__(self, *exc: Any) -> None:
                return None

        return Stream()

    def play(self, samples: np.ndarray, rate: int, device: Any = None) -> None:
        self.played.append((np.asarray(samples), rate))

    def wait(self) -> None:
        return None


# ----------------------------------------------------------------------------- the endpointer


def test_an_utterance_ends_after_the_pause_with_its_lead() -> None:
    """0.5 s of silence, 1 s of a tone (RMS -23 dBFS, above -40), 1 s of silence, fed in blocks of
    1000 samples. In frames of 480 samples: frame 16 (samples 7680-8159) is the first loud one (a
    third of it is tone: mean square 3000²/2/3, far above the threshold); the tone ends with frame
    49 (sample 24000 = 50 · 480); 0.8 s of pause is 26.67, so 27 frames, and the utterance ends with
    frame 76. It keeps 10 frames of lead (0.3 s) from frame 6: frames 6 to 76, 71 · 480 = 34080
    samples; it has ended once 77 · 480 = 36960 samples were fed, within the 37th block."""
    signal = np.concatenate([np.zeros(8000), _tone(1.0), np.zeros(16000)])
    end = Endpointer(RATE, Endpointing())
    fed = 0
    for start in range(0, len(signal), 1000):
        fed += len(signal[start:start + 1000])
        if end.feed(signal[start:start + 1000]):
            break
    assert end.done and end.heard_speech
    assert fed == 37000
    assert len(end.audio.samples) == 71 * FRAME


def test_silence_ends_after_the_wait_with_nothing() -> None:
    """Quiet only: after wait_seconds = 1 (34 frames of 30 ms: 33.3 rounded up) the endpointer is
    done with no speech and empty audio."""
    end = Endpointer(RATE, Endpointing(wait_seconds=1.0))
    assert not end.feed(np.zeros(33 * FRAME))
    assert end.feed(np.zeros(FRAME))
    assert not end.heard_speech and end.audio.pcm == b""


def test_a_long_utterance_ends_at_the_limit() -> None:
    """A tone that never pauses ends at max_seconds = 2 (66 frames: 66.67 rounded down), without a
    lead (the tone starts at once)."""
    end = Endpointer(RATE, Endpointing(max_seconds=2.0))
    assert end.feed(_tone(5.0))
    assert len(end.audio.samples) == 66 * FRAME


def test_a_quiet_sound_below_the_threshold_is_no_speech() -> None:
    """A tone of amplitude 100 (RMS 70.7: -53 dBFS) is below -40 dBFS: no speech; at -60 it is."""
    assert not Endpointer(RATE).feed(_tone(1.0, amplitude=100.0))
    low = Endpointer(RATE, Endpointing(threshold_db=-60.0))
    low.feed(_tone(1.0, amplitude=100.0))
    assert low.heard_speech


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("threshold_db", 3.0, "Endpointing.threshold_db: expected a number between -120 and 0, found 3.0"),
        ("pause_seconds", 0.0, "Endpointing.pause_seconds: expected a positive number of seconds, found 0.0"),
        ("max_seconds", float("inf"), "Endpointing.max_seconds: expected a positive number of seconds, found inf"),
        ("wait_seconds", -1.0, "Endpointing.wait_seconds: expected a positive number of seconds, found -1.0"),
        ("lead_seconds", -0.1, "Endpointing.lead_seconds: expected 0 or more seconds, found -0.1"),
    ],
)
def test_bad_endpointing_is_refused_naming_the_field(field: str, value: float, message: str) -> None:
    """Each value out of range is a ValueError naming the field and what was found."""
    with pytest.raises(ValueError) as caught:
        Endpointing(**{field: value})
    assert str(caught.value) == message


# ----------------------------------------------------------------------------- devices


def test_the_microphone_records_at_its_rate_and_gives_16_khz(monkeypatch: pytest.MonkeyPatch) -> None:
    """A device at 48 kHz (frames of 1440 samples): 0.2 s of silence, then 1 s of tone. The first
    loud frame is the seventh (frame 6, a third of it tone), so the lead is the 6 frames before it;
    the tone's 34 frames more end at sample 57600 (40 frames), the pause adds 27 frames: 67 frames,
    2.01 s, which resampled to 16 kHz are 67 · 480 samples."""
    fake = FakeSounddevice([np.concatenate([np.zeros(9600), _tone(1.0, rate=48000)])], rate=48000)
    monkeypatch.setitem(sys.modules, "sounddevice", fake)
    mic = Microphone()
    assert (mic.name, mic.rate) == ("fake input", 48000)
    audio = mic.record_utterance()
    assert audio.rate == RATE and len(audio.samples) == 67 * FRAME


def test_the_speaker_plays_at_its_rate(monkeypatch: pytest.MonkeyPatch) -> None:
    """Speaker.play resamples 16 kHz audio to the device's 48 kHz: three times the samples."""
    from dialog.speech import Audio

    fake = FakeSounddevice(rate=48000)
    monkeypatch.setitem(sys.modules, "sounddevice", fake)
    Speaker().play(Audio.from_samples(_tone(0.5), RATE))
    [(samples, rate)] = fake.played
    assert rate == 48000 and len(samples) == 3 * 8000


@pytest.mark.parametrize(
    ("module", "message"),
    [
        (None, "the Python package sounddevice is not installed (pip install 'ccgdialog[voice]')"),
        (FakeSounddevice(inputs=False), "PortAudio has no input device (Error querying device -1)"),
    ],
    ids=["no sounddevice", "no input device"],
)
def test_chat_voice_without_a_microphone_exits_1_in_one_line(
    module: Any, message: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Without sounddevice, or on a machine with no input device, ``chat --voice`` exits 1 before
    the dialog starts, with one line on stderr saying no microphone was found and why."""
    monkeypatch.setitem(sys.modules, "sounddevice", module)  # None: the import fails
    assert main(["chat", "--voice", "--workspace", str(tmp_path / "ws"), "--policy", "report"]) == 1
    captured = capsys.readouterr()
    assert captured.err == f"ccgdialog chat: no microphone found: {message}\n"
    assert captured.out == "" and not (tmp_path / "ws").exists()


def test_chat_voice_on_this_machine_says_why_it_has_no_microphone(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """With the real sounddevice: where it cannot open a microphone (no PortAudio, no device), the
    one line says so; skipped on a machine that has one."""
    try:
        Microphone()
    except NoAudioDevice as exc:
        reason = str(exc)
    else:
        pytest.skip("this machine has a microphone")
    assert main(["chat", "--voice", "--workspace", str(tmp_path / "ws"), "--policy", "report"]) == 1
    assert capsys.readouterr().err == f"ccgdialog chat: no microphone found: {reason}\n"


def test_voice_and_audio_files_are_exclusive(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``--voice`` with ``--audio-in`` is refused (exit 2) in one line."""
    wav = tmp_path / "a.wav"
    wav.write_bytes(b"")
    assert main(["chat", "--voice", "--audio-in", str(wav)]) == 2
    assert capsys.readouterr().err == "ccgdialog chat: --voice cannot be combined with --audio-in\n"


# ----------------------------------------------------------------------------- a spoken dialog


def _need_voice() -> None:
    from dialog.speech import espeak_available, pocketsphinx_available

    missing = [m for ok, m in ((espeak_available(), "espeak-ng is not installed (apt-get install espeak-ng)"),
                               (pocketsphinx_available(), "the Python package pocketsphinx is not installed (pip install '.[voice]')")) if not ok]
    if missing:
        if os.environ.get("CCGDIALOG_REQUIRE_VOICE") == "1":
            pytest.fail(f"CCGDIALOG_REQUIRE_VOICE=1 but {'; '.join(missing)}", pytrace=False)
        pytest.skip("; ".join(missing))


def test_a_push_to_talk_dialog_through_the_microphone_and_speaker(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, request: pytest.FixtureRequest
) -> None:
    """``chat --voice`` (push-to-talk: each Enter ends a turn) with a 48 kHz stand-in device: the
    person says "bring a coffee to alice" and then "yes" to every question (espeak-ng, en-us at 150
    words a minute). Each turn is heard ("you: ... (heard, C)"), the dialog ends with
    <delivery, coffee, alice> confirmed, and every robot line was played, at the device's rate."""
    _need_voice()
    import io

    from dialog.speech import Voice, resample, synthesize

    workspace = tmp_path / "ws"
    shutil.copytree(request.getfixturevalue("speech_models"), workspace / "speech")
    voice = Voice("en-us", 150)
    said = [synthesize("bring a coffee to alice", voice)] + [synthesize("yes", voice)] * 7
    fake = FakeSounddevice([resample(a, 48000).samples for a in said], rate=48000)
    monkeypatch.setitem(sys.modules, "sounddevice", fake)
    out = io.StringIO()
    # run_chat is what ``chat --voice`` runs; called here to leave out learning words from the
    # dialog (seconds of CPU, and no part of speech)
    assert run_chat(workspace, transcript=False, stdin=io.StringIO("\n" * len(said)), stdout=out, stderr=io.StringIO(),
                    params={"policy": "report", "learn_words": False}, max_turns=8, listen="enter") == 0
    printed = out.getvalue()
    lines = printed.splitlines()
    assert "request: <delivery, coffee, alice>" in lines and "confirmed: yes" in lines, printed
    users = [line for line in lines if line.startswith("you:")]
    assert users and all("(heard, " in line for line in users), printed
    robot = [line for line in lines if line.startswith("robot: ")]
    assert len(fake.played) == len(robot) and all(rate == 48000 and len(s) > 0 for s, rate in fake.played)
    assert fake.opened == len(users)
