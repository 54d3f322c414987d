"""The web service's spoken turns: a WAV file posted as a form is heard, answered and reported.

Through FastAPI's test client, with commands spoken by espeak-ng. The tests that listen need
espeak-ng and pocketsphinx (the voice extra) and are skipped without them, except when
``CCGDIALOG_REQUIRE_VOICE=1`` (``.ci/run`` sets it), when they fail. The recognizer's files for
the shipped lexicon are made once for the session and copied into each test's workspace (the
service reuses files it finds there, named by a digest of the vocabulary).
"""

from __future__ import annotations

import io
import os
import shutil
import wave
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("fastapi")
pytest.importorskip("httpx")

from fastapi.testclient import TestClient  # noqa: E402

import lexicon  # noqa: E402
from dialog.web._script import ScriptedPerson  # noqa: E402
from dialog.web.app import create_app  # noqa: E402
from dialog.web.sessions import Limits  # noqa: E402
from lexicon.reading import read_meaning  # noqa: E402

FAST = {"policy": "report", "learn_words": False}
LIMITS = Limits(opens_per_minute=10_000, max_sessions_per_client=200)


def _need_voice() -> None:
    """Skip (fail under CCGDIALOG_REQUIRE_VOICE=1) unless espeak-ng, pocketsphinx and python-multipart are there."""
    from dialog.speech import espeak_available
    from dialog.web.audio import speech_missing

    missing = [m for m in (None if espeak_available() else "espeak-ng is not installed (apt-get install espeak-ng)",
                           speech_missing()) if m]
    if missing:
        if os.environ.get("CCGDIALOG_REQUIRE_VOICE") == "1":
            pytest.fail(f"CCGDIALOG_REQUIRE_VOICE=1 but {'; '.join(missing)}", pytrace=False)
        pytest.skip("; ".join(missing))


def _wav(samples: np.ndarray | bytes, rate: int = 16000, channels: int = 1, width: int = 2) -> bytes:
    """A WAV file's bytes (PCM ``width`` bytes a sample)."""
    pcm = samples if isinstance(samples, bytes) else np.asarray(samples, dtype="<i2").tobytes()
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(width)
        w.setframerate(rate)
        w.writeframes(pcm)
    return buffer.getvalue()


def _said(text: str, rate: int = 16000) -> bytes:
    """``text`` spoken by espeak-ng (en-us, 150 words a minute) as a mono WAV file at ``rate``."""
    from dialog.speech import Voice, synthesize, wav_bytes

    return wav_bytes(synthesize(text, Voice("en-us", 150), rate=rate))


def _speak(client: TestClient, session: str, wav: bytes) -> Any:
    return client.post(f"/api/sessions/{session}/turns", files={"audio": ("turn.wav", wav, "audio/wav")})


def _reading(grammar: lexicon.Grammar, text: str) -> tuple[str | None, str | None, str | None]:
    best = grammar.parse(text).best
    assert best is not None, f"no reading of {text!r}"
    m = read_meaning(best.semantics)
    return m.task, m.item, m.recipient


@pytest.fixture(scope="module")
def models(request: pytest.FixtureRequest) -> Path:
    """The recognizer's files for the shipped lexicon (``speech/``; conftest's ``speech_models``)."""
    _need_voice()
    return Path(request.getfixturevalue("speech_models"))


def _service(workspace: Path, models: Path, **options: Any) -> TestClient:
    shutil.copytree(models, workspace / "speech")
    return TestClient(create_app(workspace, agent_params=FAST, limits=options.pop("limits", LIMITS), **options))


@pytest.fixture(scope="module")
def client(models: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[TestClient]:
    with _service(tmp_path_factory.mktemp("spoken") / "w", models) as c:
        yield c


def test_a_spoken_request_is_heard_answered_and_stored(client: TestClient) -> None:
    """'bring a coffee to alice' sent as a 16 kHz WAV: the reply's ``heard`` is a best hypothesis
    that reads as <delivery, coffee, alice>, with a confidence in (0, 1] and the n-best's
    confidences summing to 1 (to the rounding); the robot moves on that request (a question or
    report about the delivery, its coffee or Alice, not the opening again), and the stored turn's
    line is what was heard."""
    session = client.post("/api/sessions").json()["session"]
    r = _speak(client, session, _said("bring a coffee to alice"))
    assert r.status_code == 200, r.text
    data = r.json()
    heard = data["heard"]
    grammar = lexicon.workspace_grammar(client.app.state.workspace)
    assert _reading(grammar, heard["text"]) == ("delivery", "coffee", "alice"), heard
    assert 0 < heard["confidence"] <= 1 and heard["confidence"] == heard["hypotheses"][0]["confidence"]
    assert heard["hypotheses"][0]["text"] == heard["text"] and heard["model"] == "domain"
    assert sum(h["confidence"] for h in heard["hypotheses"]) == pytest.approx(1.0, abs=1e-3)
    assert not data["done"] and data["action"] != "reword"
    assert any(word in data["action"] for word in ("delivery", "coffee", "alice")), data
    turns = client.get(f"/api/sessions/{session}").json()["turns"]
    assert turns[-1] == {"user": heard["text"], "robot": data["text"]}

    typed = client.post(f"/api/sessions/{session}/turns", json={"text": "bye"}).json()
    assert typed["done"] and typed["heard"] is None, "a typed line has nothing heard"


def test_a_recording_at_the_browsers_rate_is_resampled(client: TestClient) -> None:
    """The same command at 48 kHz (a browser's rate) is resampled by the server and heard as the
    same request; /api/study says the server hears speech and for how long."""
    session = client.post("/api/sessions").json()["session"]
    r = _speak(client, session, _said("bring a coffee to alice", rate=48000))
    assert r.status_code == 200, r.text
    grammar = lexicon.workspace_grammar(client.app.state.workspace)
    assert _reading(grammar, r.json()["heard"]["text"]) == ("delivery", "coffee", "alice")
    assert client.get("/api/study").json()["speech"] == {"enabled": True, "max_seconds": 20.0, "field": "audio"}


RATE = 16000
TONE = (8000 * np.sin(2 * np.pi * 440 * np.arange(RATE) / RATE)).astype("<i2")  # one second of a 440 Hz tone

#: (label, the file's bytes, the status, a fragment of the error message).
BAD_RECORDINGS: list[tuple[str, bytes, int, str]] = [
    ("text", b"bring a coffee to alice", 415, "must be a WAV file (16-bit mono PCM), found text"),
    ("binary", bytes(range(256)) * 4, 415, "found binary data that is no WAV"),
    ("stereo", _wav(np.repeat(TONE, 2), channels=2), 415, "expected mono audio, found 2 channels"),
    ("8-bit", _wav(bytes(RATE), width=1), 415, "expected 16-bit samples, found 8-bit"),
    ("odd rate", _wav(TONE, rate=12345), 415, "sample rate is 12345 Hz; expected one of 8000"),
    ("empty file", b"", 422, "the recording is empty: no audio was sent"),
    ("no samples", _wav(b""), 422, "the WAV file has no samples"),
    ("silence", _wav(np.zeros(RATE, dtype="<i2")), 422, "silent (every sample is zero): is the microphone muted?"),
    ("too long", _wav(np.tile(TONE, 21)), 413, "the recording is 21.0 seconds long; at most 20 seconds"),
]


@pytest.mark.parametrize(("label", "wav", "status", "message"), BAD_RECORDINGS, ids=[b[0] for b in BAD_RECORDINGS])
def test_a_bad_recording_is_a_4xx_with_a_plain_message(client: TestClient, label: str, wav: bytes, status: int,
                                                       message: str) -> None:
    """Each recording the robot cannot hear is refused with its status and one sentence saying why;
    the agent hears nothing of it and the dialog goes on (a typed line is answered as the first)."""
    session = client.post("/api/sessions").json()["session"]
    r = _speak(client, session, wav)
    assert r.status_code == status, r.text
    assert message in r.json()["error"] and "\n" not in r.json()["error"]
    assert client.get(f"/api/sessions/{session}").json()["turns"] == [{"user": None, "robot": "How can I help you?"}]
    assert client.post(f"/api/sessions/{session}/turns", json={"text": "bring a coffee to alice"}).status_code == 200


def test_a_form_without_the_recording_and_a_body_of_another_kind_are_refused(client: TestClient) -> None:
    """A form whose file is not in the field 'audio' is a 422 naming the field and the fields found;
    a turn that is neither JSON nor a form is a 415 saying both; a spoken turn for an unknown
    session is a 404."""
    session = client.post("/api/sessions").json()["session"]
    r = client.post(f"/api/sessions/{session}/turns", files={"sound": ("turn.wav", _wav(TONE), "audio/wav")})
    assert r.status_code == 422 and "file field 'audio'; found the fields ['sound']" in r.json()["error"]
    r = client.post(f"/api/sessions/{session}/turns", content=b"bring coffee", headers={"content-type": "text/plain"})
    assert r.status_code == 415 and "multipart/form-data" in r.json()["error"] and "'text/plain'" in r.json()["error"]
    assert _speak(client, "no-such-session", _wav(TONE)).status_code == 404


def test_the_upload_limit_is_its_own(models: Path, tmp_path: Path) -> None:
    """Limits(max_audio_bytes=40000): a 1.5 s recording (48044 bytes) is a 413 before it is read,
    a 1 s one (32044 bytes) is heard; a typed turn keeps the 16 KiB body limit."""
    with _service(tmp_path / "w", models, limits=Limits(max_audio_bytes=40_000)) as c:
        session = c.post("/api/sessions").json()["session"]
        r = _speak(c, session, _wav(np.tile(TONE, 2)[: RATE * 3 // 2]))
        assert r.status_code == 413 and r.json()["error"] == "the recording is over the limit of 40000 bytes"
        assert _speak(c, session, _wav(TONE)).status_code == 200
        big = c.post(f"/api/sessions/{session}/turns", json={"text": "a" * 20_000})
        assert big.status_code == 413 and "16384 bytes" in big.json()["error"]


def test_a_server_without_the_voice_extra_says_so(client: TestClient, monkeypatch: pytest.MonkeyPatch) -> None:
    """Where pocketsphinx is missing, a spoken turn is a 501 saying what to install (and to type
    instead), and /api/study says the server hears no speech, so the page hides its microphone."""
    import dialog.web.app as web_app

    reason = "this server cannot hear speech (its voice extra is not installed: pocketsphinx); please type instead"
    monkeypatch.setattr(web_app, "speech_missing", lambda: reason)
    monkeypatch.setattr(web_app, "speech_available", lambda: False)
    session = client.post("/api/sessions").json()["session"]
    r = _speak(client, session, _wav(TONE))
    assert r.status_code == 501 and r.json()["error"] == reason
    assert client.get("/api/study").json()["speech"]["enabled"] is False


def test_the_recognizer_grows_with_the_lexicon(models: Path, tmp_path: Path) -> None:
    """A spoken turn ("bring a coffee") builds the workspace's recognizer from the shipped lexicon,
    which lacks Nate; the dialog goes on typed, teaches the robot Nate and is confirmed; in the next
    dialog "bring a coffee to nate", spoken, is heard with the grown lexicon's model (a second set
    of files) and reads as a delivery to nate."""
    workspace = tmp_path / "w"
    with _service(workspace, models) as c:
        first = c.post("/api/sessions").json()["session"]
        spoken = _speak(c, first, _said("bring a coffee"))
        assert spoken.status_code == 200, spoken.text
        person, action = ScriptedPerson("delivery", "coffee", "Nate"), spoken.json()["action"]
        for _ in range(20):
            data = c.post(f"/api/sessions/{first}/turns", json={"text": person.answer(action)}).json()
            if data["done"]:
                break
            action = data["action"]
        assert data["confirmed"] and [x["identifier"] for x in data["learned"]] == ["nate"], data
        second = c.post("/api/sessions").json()["session"]
        r = _speak(c, second, _said("bring a coffee to nate"))
        assert r.status_code == 200, r.text
        heard = r.json()["heard"]
        assert _reading(lexicon.workspace_grammar(workspace), heard["text"]) == ("delivery", "coffee", "nate"), heard
        assert len([p for p in (workspace / "speech").iterdir() if (p / "words.txt").is_file()]) == 2


def test_the_modules_examples_run() -> None:
    """The doctests of dialog.web.audio (a recording read, a text refused) pass."""
    import doctest

    import dialog.web.audio

    result = doctest.testmod(dialog.web.audio)
    assert result.attempted >= 2 and result.failed == 0
