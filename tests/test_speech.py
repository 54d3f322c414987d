"""Speech: the recognizer's grammar made from the lexicon, recognition of synthesized commands, bad audio.

The tests that speak or listen need Debian's espeak-ng and the pocketsphinx package (the voice
extra); without them they are skipped saying which is missing, except when
``CCGDIALOG_REQUIRE_VOICE=1`` (``.ci/run`` sets it), when they fail. The language model, the
phone mapping, the noise and the WAV checks are tested without either.
"""

from __future__ import annotations

import io
import math
import os
import wave
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest

import lexicon
from dialog.cli import main
from dialog.speech import RATE, Audio, AudioFormatError, add_noise, read_wav, write_wav
from dialog.speech.grammar import arpa, prepare, vocabulary
from dialog.speech.pronounce import from_ipa, spelled
from lexicon.reading import read_meaning


def _need_voice() -> None:
    """Skip (fail under CCGDIALOG_REQUIRE_VOICE=1) unless espeak-ng and pocketsphinx are there."""
    from dialog.speech import espeak_available, pocketsphinx_available

    missing = []
    if not espeak_available():
        missing.append("espeak-ng is not installed (apt-get install espeak-ng)")
    if not pocketsphinx_available():
        missing.append("the Python package pocketsphinx is not installed (pip install '.[voice]')")
    if missing:
        reason = "; ".join(missing)
        if os.environ.get("CCGDIALOG_REQUIRE_VOICE") == "1":
            pytest.fail(f"CCGDIALOG_REQUIRE_VOICE=1 but {reason}")
        pytest.skip(reason)


def _need_pocketsphinx() -> None:
    from dialog.speech import pocketsphinx_available

    if not pocketsphinx_available():
        if os.environ.get("CCGDIALOG_REQUIRE_VOICE") == "1":
            pytest.fail("CCGDIALOG_REQUIRE_VOICE=1 but the Python package pocketsphinx is not installed")
        pytest.skip("the Python package pocketsphinx is not installed (pip install '.[voice]')")


# ----------------------------------------------------------------------------- recognition


def test_a_synthesized_command_is_recognized_and_parses_to_its_request(tmp_path: Path) -> None:
    """'bring a coffee to alice', spoken by espeak-ng and saved as a WAV, is heard as words that
    parse to <delivery, coffee, alice>, the request the typed sentence asks for."""
    _need_voice()
    from dialog.speech import Recognizer, Voice, synthesize

    path = write_wav(synthesize("bring a coffee to alice", Voice("en-us", 150)), tmp_path / "bring.wav")
    grammar = lexicon.load_default()
    heard = Recognizer.for_workspace(grammar, tmp_path / "ws").recognize_file(path)
    assert heard.model == "domain" and heard.best is not None
    best = grammar.parse(heard.best.text).best
    assert best is not None
    m = read_meaning(best.semantics)
    assert (m.task, m.item, m.recipient) == ("delivery", "coffee", "alice")
    assert abs(sum(h.confidence for h in heard.hypotheses) - 1.0) < 1e-9
    assert len({h.text for h in heard.hypotheses}) == len(heard.hypotheses)


def test_transcribe_prints_the_hypotheses_and_their_readings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``ccgdialog transcribe FILE --json`` gives the n-best, the first reading the spoken request."""
    _need_voice()
    import json

    from dialog.speech import Voice, synthesize

    path = write_wav(synthesize("take me to the kitchen", Voice("en-us", 150)), tmp_path / "take.wav")
    assert main(["transcribe", str(path), "--workspace", str(tmp_path / "ws"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    first = out["hypotheses"][0]
    assert (first["task"], first["recipient"]) == ("guidance", "kitchen")
    assert 0 < first["confidence"] <= 1


# ----------------------------------------------------------------------------- the grammar


def test_the_grammar_is_made_again_when_the_lexicon_grows(tmp_path: Path) -> None:
    """A person added to the workspace lexicon after the first files were made is in the next ones:
    a new fingerprint, a pronunciation (espeak-ng's, or the letters' without it) and n-grams of the
    frames that name a person ("to nate")."""
    _need_pocketsphinx()
    workspace = tmp_path / "ws"
    first = prepare(lexicon.workspace_lexicon(workspace), workspace)
    assert "nate" not in first.words
    assert prepare(lexicon.workspace_lexicon(workspace), workspace) == first  # unchanged: reused
    assert lexicon.add_lexeme(lexicon.workspace_lexicon_dir(workspace), "nate", "nate", "pe")
    second = prepare(lexicon.workspace_lexicon(workspace), workspace)
    assert second.fingerprint != first.fingerprint and second.directory != first.directory
    assert "nate" in second.words
    entries = [line.split() for line in second.dictionary.read_text().splitlines()]
    assert any(e[0] == "nate" and e[1:] in (["N", "EY", "T"], ["EH", "N", "EY", "T", "IY"]) for e in entries)
    model = second.language_model.read_text()
    assert "\tto nate\t" in model or "\tto nate\n" in model
    assert "\tnate\t" in model


def test_every_word_of_the_lexicon_and_every_letter_can_be_heard(tmp_path: Path) -> None:
    """The dictionary has a pronunciation for each lexicon word (made-up ones too) and each letter."""
    _need_pocketsphinx()
    grammar = lexicon.load_default()
    files = prepare(grammar, tmp_path)
    heard = set(files.words)
    assert set("abcdefghijklmnopqrstuvwxyz") <= heard
    spoken = {w for w in grammar.words() if any(c.isalpha() for c in w)}
    assert spoken <= heard, sorted(spoken - heard)[:10]


def test_the_language_model_matches_witten_bell_by_hand() -> None:
    """One sentence "a b", bigrams. Unigrams a, b, </s> once each: c = 3, T = 3, uniform 1/3, so
    p(a) = (1 + 3/3) / 6 = 1/3. After <s>: c = 1, T = 1, so p(a|<s>) = (1 + 1/3) / 2 = 2/3 and the
    backoff weight of <s> is T / (c + T) = 1/2."""
    model = arpa([(("a", "b"), 1.0)], order=2)
    lines = dict((parts[1], parts) for parts in (line.split("\t") for line in model.splitlines()) if len(parts) >= 2)
    assert math.isclose(10 ** float(lines["a"][0]), 1 / 3, rel_tol=1e-5)
    assert math.isclose(10 ** float(lines["<s> a"][0]), 2 / 3, rel_tol=1e-5)
    assert math.isclose(10 ** float(lines["<s>"][2]), 1 / 2, rel_tol=1e-5)


def test_the_language_model_is_a_distribution_after_every_history() -> None:
    """Read back as a backoff model, p(. | h) sums to 1 over the vocabulary for every listed history."""
    model = arpa([(("bring", "coffee", "to", "alice"), 1.0), (("bring", "alice", "coffee"), 0.5), (("yes",), 0.2)], order=3)
    prob: dict[tuple[str, ...], float] = {}
    bow: dict[tuple[str, ...], float] = defaultdict(lambda: 1.0)
    for line in model.splitlines():
        parts = line.split("\t")
        if len(parts) >= 2:
            gram = tuple(parts[1].split())
            prob[gram] = 10 ** float(parts[0])
            if len(parts) == 3:
                bow[gram] = 10 ** float(parts[2])
    vocab = [g[0] for g in prob if len(g) == 1 and g[0] != "<s>"]

    def p(gram: tuple[str, ...]) -> float:
        if gram in prob:
            return prob[gram]
        return bow[gram[:-1]] * p(gram[1:])

    histories = [g for g in prob if len(g) < 3 and g != ("</s>",)]
    for h in histories:
        assert math.isclose(sum(p((*h, w)) for w in vocab), 1.0, rel_tol=1e-4), h


def test_a_frame_with_a_word_the_lexicon_lacks_is_refused() -> None:
    """Frames teach no word the parser would skip: one it does not know is an error naming its line."""
    from dialog.speech import SpeechError
    from dialog.speech.grammar import corpus

    vocab = vocabulary(lexicon.load_default())
    with pytest.raises(SpeechError, match=r"frames.txt:2: the lexicon does not know the word 'teleport'"):
        corpus(vocab, "# frames\nteleport to {room}\n")
    with pytest.raises(SpeechError, match=r"frames.txt:1: unknown slot \{drink\}"):
        corpus(vocab, "bring {drink} to {person}\n")


# ----------------------------------------------------------------------------- phones and noise


@pytest.mark.parametrize(
    "ipa, phones",
    [
        ("nˈeɪt", ("N", "EY", "T")),
        ("hˈæmbɜːɡɚ", ("HH", "AE", "M", "B", "ER", "G", "ER")),
        ("tʃˈiːz", ("CH", "IY", "Z")),
        ("ðə", ("DH", "AH")),
    ],
)
def test_espeak_phonemes_map_to_the_cmu_phones(ipa: str, phones: tuple[str, ...]) -> None:
    """IPA as espeak-ng writes it maps to the CMU dictionary's phones (as cmudict spells these words)."""
    assert from_ipa(ipa) == phones


def test_a_name_spelled_is_the_names_of_its_letters() -> None:
    """'nate' letter by letter is en, ay, tee, ee."""
    assert spelled("nate") == ("EH", "N", "EY", "T", "IY", "IY")


def test_noise_is_added_at_the_asked_signal_to_noise_ratio() -> None:
    """A 440 Hz sine of amplitude 10000 has power 5e7; at 20 dB the noise added has power 5e5."""
    t = np.arange(RATE) / RATE
    clean = Audio.from_samples(10000 * np.sin(2 * np.pi * 440 * t), RATE)
    noisy = add_noise(clean, 20.0, np.random.default_rng(0))
    noise = noisy.samples.astype(float) - clean.samples.astype(float)
    assert 10 * math.log10(5e7 / np.mean(noise**2)) == pytest.approx(20.0, abs=0.1)
    assert add_noise(clean, 20.0, np.random.default_rng(0)) == noisy  # seeded: reproducible


# ----------------------------------------------------------------------------- bad audio


def _wav(rate: int = RATE, channels: int = 1, width: int = 2, frames: int = 1600) -> bytes:
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(width)
        w.setframerate(rate)
        w.writeframes(b"\x00" * frames * channels * width)
    return buffer.getvalue()


BAD_AUDIO = [
    ("text.wav", b"bring a coffee to alice\n", "expected a WAV file (RIFF, PCM), found text"),
    ("empty.wav", b"", "expected a WAV file (RIFF, PCM), found an empty file"),
    ("noise.wav", bytes(range(256)) * 4, "expected a WAV file (RIFF, PCM), found binary data that is no WAV"),
    ("fast.wav", _wav(rate=22050), "expected 16000 Hz audio, found 22050 Hz"),
    ("stereo.wav", _wav(channels=2), "expected mono audio, found 2 channels"),
    ("byte.wav", _wav(width=1), "expected 16-bit samples, found 8-bit"),
    # sox writes 24- and 32-bit PCM with the extensible header, which the reader cannot take: the
    # message says what the file holds (it said "a format other than PCM")
    ("deep.wav", b"RIFF\x3c\x00\x00\x00WAVEfmt \x28\x00\x00\x00\xfe\xff\x01\x00\x80\x3e\x00\x00\x80\xbb\x00\x00"
     b"\x03\x00\x18\x00\x16\x00\x18\x00\x04\x00\x00\x00\x01\x00\x00\x00\x00\x00\x10\x00\x80\x00\x00\xaa"
     b"\x00\x38\x9b\x71data\x00\x00\x00\x00", "expected 16-bit mono PCM, found a 24-bit PCM WAV file with 1 channel"),
    ("float.wav", b"RIFF\x24\x00\x00\x00WAVEfmt \x10\x00\x00\x00\x03\x00\x01\x00\x80\x3e\x00\x00\x00\xfa\x00\x00"
     b"\x04\x00\x20\x00data\x00\x00\x00\x00", "expected 16-bit mono PCM, found a 32-bit floating-point WAV file with 1 channel"),
]


@pytest.mark.parametrize("name, data, message", BAD_AUDIO, ids=[row[0] for row in BAD_AUDIO])
def test_bad_audio_is_refused_naming_the_file(tmp_path: Path, name: str, data: bytes, message: str) -> None:
    """Each bad file is refused with the file's name and what was expected and found."""
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(AudioFormatError) as caught:
        read_wav(path)
    assert str(caught.value).startswith(f"{path}: {message}")


@pytest.mark.parametrize("name, data, message", BAD_AUDIO[:1] + BAD_AUDIO[3:4], ids=["text", "rate"])
def test_transcribe_reports_bad_audio_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str, data: bytes, message: str
) -> None:
    """``ccgdialog transcribe`` of a bad file exits 1 with one line on stderr and no traceback."""
    path = tmp_path / name
    path.write_bytes(data)
    assert main(["transcribe", str(path), "--workspace", str(tmp_path / "ws")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"ccgdialog: {path}: {message}")
    assert "Traceback" not in err


@pytest.mark.parametrize("module", ["dialog.speech.audio", "dialog.speech.pronounce", "dialog.speech.recognizer", "dialog.speech.rescore", "dialog.speech.listen"])
def test_the_module_examples_run(module: str) -> None:
    """The examples in the speech modules' docstrings run as written."""
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0
