"""Spelling by voice and the frames' grammar: pieces of audio between pauses, the read-back at the
name prompt, and the grammar's sentence completing the language model's reading.

None of these tests needs pocketsphinx or espeak-ng: audio is made of tones and silence here, and
recognitions are written out as the recognizer returns them.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import lexicon
from dialog.agent import Agent, SpellingCheck
from dialog.experiments.demo import ScriptedUser
from dialog.manager import Augment
from dialog.speech import Audio, Hypothesis, Recognition, SpeechError
from dialog.speech.grammar import jsgf, spelling_jsgf, vocabulary
from dialog.speech.rescore import reading, with_grammar
from dialog.speech.spelling import segments, written

RATE = 16000


@pytest.fixture(scope="module")
def grammar() -> lexicon.Grammar:
    return lexicon.load_default()


def _tone(seconds: float, amplitude: int = 8000) -> bytes:
    # a square wave: loud frames throughout (every 10 ms frame has the same RMS, `amplitude`)
    period = 40
    wave = [amplitude if (i // (period // 2)) % 2 else -amplitude for i in range(int(seconds * RATE))]
    return b"".join(int(v).to_bytes(2, "little", signed=True) for v in wave)


def _silence(seconds: float) -> bytes:
    return b"\x00\x00" * int(seconds * RATE)


def test_audio_is_cut_at_its_pauses_with_a_margin_each_side() -> None:
    """0.3 s silence, 0.2 s tone, 0.3 s silence, 0.1 s tone, 0.3 s silence: two pieces; with the
    margin of 0.08 s each side they last 0.2 + 0.16 = 0.36 s and 0.1 + 0.16 = 0.26 s."""
    audio = Audio(RATE, _silence(0.3) + _tone(0.2) + _silence(0.3) + _tone(0.1) + _silence(0.3))
    assert [round(p.seconds, 2) for p in segments(audio)] == [0.36, 0.26]


def test_a_gap_shorter_than_a_pause_does_not_cut() -> None:
    """A 0.05 s gap (a stop's closure) inside a word is below the 0.12 s pause: one piece of
    0.1 + 0.05 + 0.1 s and the two margins, 0.41 s; with pause=0.03 it is two pieces."""
    audio = Audio(RATE, _silence(0.2) + _tone(0.1) + _silence(0.05) + _tone(0.1) + _silence(0.2))
    assert [round(p.seconds, 2) for p in segments(audio)] == [0.41]
    assert len(segments(audio, pause=0.03)) == 2


def test_a_quiet_tone_far_below_the_loudest_is_no_speech() -> None:
    """A tone at 2% of the loudest's amplitude is below the threshold of 5%: one piece, not two."""
    audio = Audio(RATE, _silence(0.2) + _tone(0.2) + _silence(0.3) + _tone(0.2, amplitude=160) + _silence(0.2))
    assert len(segments(audio)) == 1
    assert segments(Audio(RATE, _silence(0.5))) == ()


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"frame": 0.0}, "frame: expected a positive number of seconds, found 0.0"),
        ({"pause": -1.0}, "pause: expected a positive number of seconds, found -1.0"),
        ({"threshold": 1.0}, r"threshold: expected a number in \(0, 1\), found 1.0"),
    ],
)
def test_bad_segment_options_are_refused_by_name(options: dict[str, float], message: str) -> None:
    """Each bad option of segments() is named in its error."""
    with pytest.raises(ValueError, match=message):
        segments(Audio(RATE, _tone(0.1)), **options)


def test_a_spelling_is_read_back_in_capitals_and_hyphens() -> None:
    """The read-back says each letter: "nate" is N-A-T-E; words of a name are kept apart."""
    assert written("nate") == "N-A-T-E"
    assert written("mary ann") == "M-A-R-Y A-N-N"


def test_the_frames_grammar_has_one_alternative_per_frame_and_a_rule_per_slot(grammar: lexicon.Grammar) -> None:
    """Two frames, two alternatives; {det} is optional; every person of the lexicon is a choice of
    <person>; a frame with a word the lexicon does not know is refused with its line."""
    text = jsgf(vocabulary(grammar), "bring {det} {item} to {person}\nyes\n")
    lines = text.splitlines()
    assert lines[2] == "public <utterance> = ( bring [<det>] <item> to <person> ) | ( yes );"
    person = next(line for line in lines if line.startswith("<person> = "))
    assert set(person[len("<person> = ") : -1].split(" | ")) >= {"alice", "bob", "carol", "dave", "ellen"}
    assert "<det> = a | an | the | some;" in lines
    with pytest.raises(SpeechError, match=r"frames.txt:2: the lexicon does not know the word 'zorp'"):
        jsgf(vocabulary(grammar), "yes\nzorp {item}\n")


def test_the_spelling_grammar_is_one_letter(grammar: lexicon.Grammar) -> None:
    """The name prompt's grammar is a single letter of 26."""
    rule = spelling_jsgf(vocabulary(grammar)).splitlines()[2]
    assert rule.startswith("public <letter> = ") and rule.count("|") == 25


def _recognition(*pairs: tuple[str, float], model: str = "domain") -> Recognition:
    return Recognition(tuple(Hypothesis(t, c) for t, c in pairs), model, 1.0, 0.1)


@pytest.mark.parametrize(
    ("best", "heard", "taken"),
    [
        ("walk to m", "walk to ellen", True),  # navigation, no one: completed with ellen
        ("bring coffee to", "bring coffee to alice", True),  # the recipient added
        ("bring coffee to m", "bring a burger to alice", False),  # another item: another request
        ("bring coffee to alice", "bring coffee to bob", False),  # the best is a whole request
        ("bring coffee to m", "bring coffee to", False),  # the grammar's is no whole request
        ("the the", "go to the kitchen", True),  # no reading at all: anything whole is better
    ],
)
def test_the_grammar_is_taken_where_it_completes_the_reading(
        grammar: lexicon.Grammar, best: str, heard: str, taken: bool) -> None:
    """with_grammar puts the grammar's hypothesis first only when the best is no whole request,
    the grammar's is one, and it agrees with every slot the best's reading fills."""
    lm = _recognition((best, 0.7), ("bring tea", 0.3))
    got = with_grammar(lm, _recognition((heard, 1.0), model="grammar"), grammar)
    assert (got.hypotheses[0].text == heard) is taken
    if not taken:
        assert got == lm


def test_the_grammar_hypothesis_takes_the_best_confidence(grammar: lexicon.Grammar) -> None:
    """Best 0.6, then 0.1 (equal to the grammar's, merged into it) and 0.3: the grammar's hypothesis
    gets the best's 0.6; the former best and the 0.3 share the remaining 0.4 as 0.6 : 0.3, so
    0.4 · 0.6 / 0.9 = 0.266667 and 0.4 · 0.3 / 0.9 = 0.133333."""
    lm = _recognition(("walk to m", 0.6), ("walk to ellen", 0.1), ("walk to them", 0.3))
    got = with_grammar(lm, _recognition(("walk to ellen", 1.0), model="grammar"), grammar)
    assert [(h.text, round(h.confidence, 6)) for h in got.hypotheses] == [
        ("walk to ellen", 0.6), ("walk to m", 0.266667), ("walk to them", 0.133333)]
    assert got.model == "domain+grammar"
    assert reading(grammar, "walk to ellen") == ("navigation", None, "ellen")


def _at_name_prompt(workspace: Path) -> Agent:
    agent = Agent(workspace, params={"policy": "report"})
    user = ScriptedUser()
    agent.start()
    while not isinstance(agent.pending, Augment):
        assert agent.pending is not None
        agent.respond(user.answer(agent.pending))
    return agent


def test_a_spoken_spelling_is_read_back_and_learned_after_a_yes(tmp_path: Path) -> None:
    """"nate" spelled at the name prompt: the robot says "Nate, N-A-T-E — is that right?" and has
    learned nothing; a no asks for the spelling again; a second spelling is read back; a yes
    learns Nate, as a written "nate" would be."""
    agent = _at_name_prompt(tmp_path / "ws")
    response = agent.respond_heard([("mate", 0.8)], spelled=True)
    assert response.text == "Mate, M-A-T-E — is that right?"
    assert isinstance(agent.pending, SpellingCheck) and not response.learned
    response = agent.respond_heard([("no", 0.9)])
    assert response.text == "Sorry, I heard it wrong. Please spell it again, one letter at a time."
    assert isinstance(agent.pending, Augment)
    response = agent.respond_heard([("nate", 0.8)], spelled=True)
    assert response.text == "Nate, N-A-T-E — is that right?"
    response = agent.respond_heard([("maybe", 0.9)])
    assert response.text == "Please just say yes or no. Nate, N-A-T-E — is that right?"
    response = agent.respond_heard([("yes", 0.9)])
    assert [entity.surface for entity in response.learned] == ["Nate"]
    assert not isinstance(agent.pending, (Augment, SpellingCheck))


def test_a_written_name_is_learned_without_a_read_back(tmp_path: Path) -> None:
    """A name typed at the name prompt (no spelling heard) is learned at once, as before."""
    agent = _at_name_prompt(tmp_path / "ws")
    response = agent.respond("nate")
    assert [entity.surface for entity in response.learned] == ["Nate"] and not isinstance(agent.pending, SpellingCheck)


def test_the_scripted_user_says_yes_only_to_its_own_name_spelled() -> None:
    """The demo's user who wants coffee for Nate answers the read-back of "nate" yes, of "mate" no."""
    asked = Augment("recipient")
    user = ScriptedUser()
    assert user.answer(SpellingCheck(asked, "nate")) == "yes"
    assert user.answer(SpellingCheck(asked, "mate")) == "no"


def _bench() -> object:
    import importlib.util

    path = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_speech.py"
    spec = importlib.util.spec_from_file_location("bench_speech", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_calibration_error_weighs_each_bin_by_its_share() -> None:
    """Confidences 0.95 (right, right, wrong, wrong) and 0.15 (wrong, right): bins 9 and 1;
    |0.5 - 0.95| · 4/6 + |0.5 - 0.15| · 2/6 = 0.3 + 0.116667 = 0.416667; all right at 1.0: 0."""
    bench = _bench()
    got = bench.calibration_error([0.95] * 4 + [0.15] * 2, [True, True, False, False, False, True])  # type: ignore[attr-defined]
    assert got == pytest.approx(0.3 + 0.35 / 3)
    assert bench.calibration_error([1.0, 1.0], [True, True]) == 0.0  # type: ignore[attr-defined]


def test_a_replay_at_another_temperature_follows_the_posteriors(grammar: lexicon.Grammar) -> None:
    """Raw scores 0 and -0.05 for "bring coffee to m" (rank 2) and "bring coffee to alice" (rank 3):
    at T = 0.05 posteriors 1/(1+e^-1) = 0.7311 and 0.2689, rescored 0.7311·e^6 = 294.9 against
    0.2689·e^9 = 2178.8, so the whole request leads at 0.8808; at T = 0.005 the first's posterior is
    1/(1+e^-10) and the second's e^-10/(1+e^-10): 0.99995·e^6 against 0.0000454·e^9, so the partial
    reading leads at 403.4 / 403.8 = 0.9991 and is wrong."""
    bench = _bench()
    record = {"raw": [["bring coffee to m", 0.0], ["bring coffee to alice", -0.05]], "raw_model": "domain",
              "audio": 1.0, "framed": None, "expected": ["delivery", "coffee", "alice"]}
    confidence, right = bench.replay(record, grammar, 0.05)  # type: ignore[attr-defined]
    assert right and confidence == pytest.approx(0.8808, abs=1e-4)
    confidence, right = bench.replay(record, grammar, 0.005)  # type: ignore[attr-defined]
    assert not right and confidence == pytest.approx(0.9991, abs=1e-4)
