"""Speech in the dialog: the n-best rescored by parse, and recognition confidence tempering the belief.

None of these tests needs pocketsphinx or espeak-ng: they start from recognitions as the
recognizer returns them (:class:`dialog.speech.Recognition` values written out here).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import pytest

import lexicon
from dialog.agent import Agent
from dialog.speech import Hypothesis, Recognition
from dialog.speech.recognizer import posteriors
from dialog.speech.rescore import parse_rank, rescore

PARAMS = {"policy": "report"}


@pytest.fixture(scope="module")
def grammar() -> lexicon.Grammar:
    return lexicon.load_default()


def test_posteriors_are_a_softmax_at_the_temperature() -> None:
    """Scores 0, -0.02, -0.04 at temperature 0.02 weigh 1, e^-1, e^-2 (sum 1.5032): 0.6652,
    0.2447, 0.0900; at a high temperature they tend to equal shares."""
    got = posteriors([0.0, -0.02, -0.04], 0.02)
    total = 1 + math.exp(-1) + math.exp(-2)
    assert got == pytest.approx((1 / total, math.exp(-1) / total, math.exp(-2) / total))
    assert got[0] == pytest.approx(0.6652, abs=1e-4)
    assert posteriors([0.0, -0.02], 1e6) == pytest.approx((0.5, 0.5))
    with pytest.raises(ValueError, match="temperature"):
        posteriors([0.0], 0.0)


@pytest.mark.parametrize(
    ("text", "request_expected", "rank"),
    [
        ("bring coffee to alice", True, 3),  # a reading, every word used, a task
        ("bring coffee to lab is", True, 2),  # "is" skipped
        ("bring coffee to alice", False, 2),  # no request expected: no step for the task
        ("yes", False, 2),
        ("the the", True, 0),  # no reading
        ("", True, 0),
    ],
)
def test_parse_rank_counts_what_the_parse_achieved(grammar: lexicon.Grammar, text: str, request_expected: bool, rank: int) -> None:
    """One step for a reading, one for using every word, one for a task where a request is asked for."""
    assert parse_rank(grammar, text, request=request_expected) == rank


def test_a_hypothesis_that_parses_to_a_full_request_is_moved_first(grammar: lexicon.Grammar) -> None:
    """Confidences 0.5, 0.3, 0.2 with parse ranks 2, 3, 0 and a bonus of 3 weigh 0.5·e^6 = 201.71,
    0.3·e^9 = 2430.92 and 0.2: the full request leads with 2430.92 / 2632.83 = 0.9233."""
    heard = Recognition(
        (Hypothesis("bring coffee to lab is", 0.5), Hypothesis("bring coffee to alice", 0.3), Hypothesis("the the", 0.2)),
        "domain", 1.5, 0.5,
    )
    got = rescore(heard, grammar, bonus=3.0)
    assert [h.text for h in got.hypotheses] == ["bring coffee to alice", "bring coffee to lab is", "the the"]
    total = 0.5 * math.exp(6) + 0.3 * math.exp(9) + 0.2
    assert [h.confidence for h in got.hypotheses] == pytest.approx([0.3 * math.exp(9) / total, 0.5 * math.exp(6) / total, 0.2 / total])
    assert got.hypotheses[0].confidence == pytest.approx(0.9233, abs=1e-4)
    # a bonus of 0 keeps the recognizer's order and confidences
    assert rescore(heard, grammar, bonus=0.0) == heard


def test_a_sure_hearing_is_the_models_own_evidence(tmp_path: Path) -> None:
    """Heard with confidence 1 (above the trust of 0.9), "bring coffee to alice" gives the typed
    line's observations at weight 1, the dialog model's own (speech-grade) accuracy, where typed
    words weigh ``typed_weight`` (2 in the shipped agent.yaml): typed, the robot reports at once;
    heard, it first confirms the recipient, yet no value is weaker evidence (unconfirmed)."""
    typed = Agent(tmp_path / "typed", params=PARAMS, seed=0)
    typed.start()
    spoken = Agent(tmp_path / "spoken", params=PARAMS, seed=0)
    spoken.start()
    assert typed.params.typed_weight == 2.0
    a = typed.respond("bring coffee to alice")
    b = spoken.respond_heard([("bring coffee to alice", 1.0)])
    assert a.observations == b.observations
    assert a.action == "report-delivery-coffee-alice" and b.action == "confirm-recipient-alice"
    assert spoken.manager.unconfirmed == frozenset()


def test_an_unsure_hearing_costs_a_confirming_question_not_a_report(tmp_path: Path) -> None:
    """Heard with confidence 0.5 (weight 0.5 / 0.9 < 1), the same words are weaker evidence: their
    values are unconfirmed, and the robot asks before it reports."""
    agent = Agent(tmp_path / "ws", params=PARAMS, seed=0)
    agent.start()
    r = agent.respond_heard([("bring coffee to alice", 0.5), ("bring coffee to ellen", 0.3)])
    assert not r.done and not r.action.startswith("report")
    assert ("recipient", "alice") in agent.manager.unconfirmed


def test_a_runner_up_keeps_belief_on_what_it_heard(tmp_path: Path) -> None:
    """The second hypothesis's reading is observed at its relative confidence: after hearing alice
    (0.5) over ellen (0.4), ellen's marginal is higher than after hearing alice alone at 0.5."""
    marginals = []
    for hypotheses in ([("bring coffee to alice", 0.5)], [("bring coffee to alice", 0.5), ("bring coffee to ellen", 0.4)]):
        agent = Agent(tmp_path / f"ws{len(hypotheses)}", params=PARAMS, seed=0)
        agent.start()
        agent.respond_heard(hypotheses)
        d = agent.manager.dialog
        marginals.append(d.marginal(agent.manager.belief, "recipient"))
    alone, both = marginals
    assert both["ellen"] > alone["ellen"]
    assert both["alice"] > both["ellen"]  # the best hypothesis still leads


@pytest.mark.parametrize(
    ("hypotheses", "trust", "message"),
    [
        ([("bring coffee to alice", 1.5)], 0.9, "confidence expected in"),
        ([("bring coffee to alice", 0.5)], 0.0, "trust: expected"),
    ],
)
def test_bad_hypotheses_are_refused(tmp_path: Path, hypotheses: list[tuple[str, float]], trust: float, message: str) -> None:
    """A confidence outside [0, 1] or a trust outside (0, 1] is a ValueError naming it."""
    agent = Agent(tmp_path / "ws", params=PARAMS, seed=0)
    agent.start()
    with pytest.raises(ValueError, match=message):
        agent.respond_heard(hypotheses, trust=trust)


def _need_voice() -> None:
    """Skip (fail under CCGDIALOG_REQUIRE_VOICE=1) unless espeak-ng and pocketsphinx are there."""
    from dialog.speech import espeak_available, pocketsphinx_available

    missing = [m for ok, m in ((espeak_available(), "espeak-ng is not installed (apt-get install espeak-ng)"),
                               (pocketsphinx_available(), "the Python package pocketsphinx is not installed (pip install '.[voice]')")) if not ok]
    if missing:
        if os.environ.get("CCGDIALOG_REQUIRE_VOICE") == "1":
            pytest.fail(f"CCGDIALOG_REQUIRE_VOICE=1 but {'; '.join(missing)}")
        pytest.skip("; ".join(missing))


def test_the_coffee_for_nate_story_runs_from_audio_files(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The story spoken: a scripted user who wants coffee for Nate answers every question by voice
    (espeak-ng, en-us at 150 words a minute), except the name prompt, which asks for the name to be
    written. First through the API, which tells which question each answer is for, saving each
    turn as a file; then ``ccgdialog chat --audio-in`` those files in a fresh workspace, with
    ``--audio-out``. Both end with <delivery, coffee, nate> confirmed and Nate learned; afterwards
    the grown recognizer hears "bring a coffee to nate" and the grown lexicon reads it."""
    _need_voice()
    from dialog.cli import main
    from dialog.experiments.demo import ScriptedUser
    from dialog.manager import Augment
    from dialog.speech import Voice, read_wav, synthesize, write_wav
    from dialog.speech.listen import Listener, prompt_kind
    from kb.request import Request
    from lexicon.reading import read_meaning

    user, voice = ScriptedUser("delivery", "coffee", "Nate"), Voice("en-us", 150)
    agent = Agent(tmp_path / "first", params=PARAMS, seed=0)
    agent.start()
    listener = Listener(agent.workspace)
    turns: list[Path] = []
    (tmp_path / "turns").mkdir()
    while not agent.done:
        assert len(turns) < 30
        pending = agent.pending
        assert pending is not None
        if isinstance(pending, Augment):
            path = tmp_path / "turns" / f"{len(turns):02d}.txt"
            path.write_text("nate\n", encoding="utf-8")
            response = agent.respond("nate")
        else:
            path = write_wav(synthesize(user.answer(pending), voice), tmp_path / "turns" / f"{len(turns):02d}.wav")
            response = agent.respond_heard(listener.hear(agent.grammar, read_wav(path), prompt=prompt_kind(pending)).hypotheses)
        turns.append(path)
    assert response.request == Request("delivery", "coffee", "nate") and response.confirmed
    assert [l.identifier for l in response.learned] == ["nate"]

    out_dir = tmp_path / "said"
    argv = ["chat", "--workspace", str(tmp_path / "second"), "--policy", "report", "--no-transcript",
            "--audio-out", str(out_dir), "--audio-in", *map(str, turns)]
    assert main(argv) == 0
    printed = capsys.readouterr().out
    assert "request: <delivery, coffee, nate>" in printed and "confirmed: yes" in printed
    assert "learned: recipient nate" in printed
    robot_lines = [line for line in printed.splitlines() if line.startswith("robot: ")]
    assert len(list(out_dir.glob("*-robot.wav"))) == len(robot_lines)

    grammar = lexicon.workspace_grammar(tmp_path / "second")
    heard = Listener(tmp_path / "second").hear(grammar, synthesize("bring a coffee to nate", voice))
    best = grammar.parse(heard.text).best
    assert best is not None and read_meaning(best.semantics).recipient == "nate"


@pytest.mark.parametrize(
    ("text", "name"),
    [
        ("n a t e", "nate"),
        ("nate n a t e", "nate"),  # the spelling wins over the word said beside it
        ("her name is p r i y a", "priya"),
        ("m a c e please", "mace"),
        ("a coffee", None),  # one letter is no spelling
        ("bring a b", "ab"),
        ("", None),
    ],
)
def test_a_spelled_name_is_its_longest_run_of_letters(text: str, name: str | None) -> None:
    """At the name prompt, two or more single letters in a row are the name's written form."""
    from dialog.speech.listen import spelled_name

    assert spelled_name(text) == name


def test_the_name_prompt_has_its_own_spelling_model(tmp_path: Path, grammar: lexicon.Grammar) -> None:
    """prepare(prompt="name") makes other files than the request model, whose bigrams let any letter
    follow any other (26 × 26 of them, each sentence of two letters); an unknown prompt is refused."""
    from dialog.speech.grammar import prepare, spelling_corpus, vocabulary

    sentences = spelling_corpus(vocabulary(grammar))
    pairs = {s for s, _ in sentences if len(s) == 2 and all(len(w) == 1 for w in s)}
    assert len(pairs) >= 26 * 26
    assert (("a", "l", "i", "c", "e"), 0.5) in sentences and (("alice",), 0.5) in sentences
    if os.environ.get("CCGDIALOG_REQUIRE_VOICE") != "1":
        pytest.importorskip("pocketsphinx")
    request, name = prepare(grammar, tmp_path), prepare(grammar, tmp_path, prompt="name")
    assert request.fingerprint != name.fingerprint and request.words == name.words
    assert "\tn a\t" in name.language_model.read_text(encoding="utf-8") or "\tn a\n" in name.language_model.read_text(encoding="utf-8")
    with pytest.raises(ValueError, match="prompt: expected one of request, name"):
        prepare(grammar, tmp_path, prompt="confirm")


def test_chat_audio_in_refuses_a_bad_file_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A file that is no WAV among --audio-in stops chat before the dialog, one line naming it."""
    from dialog.cli import main

    bad = tmp_path / "turn.wav"
    bad.write_text("junk", encoding="utf-8")
    assert main(["chat", "--workspace", str(tmp_path / "ws"), "--policy", "report", "--audio-in", str(bad)]) == 1
    err = capsys.readouterr().err
    assert err.strip() == f"ccgdialog: {bad}: expected a WAV file (RIFF, PCM), found text ()"
