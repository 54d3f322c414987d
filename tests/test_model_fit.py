"""Fitting the noise model from transcripts (dialog.experiments.fit, ``ccgdialog model fit``): what is counted,
the smoothed estimates and their intervals, the fitted section of dialog.yaml, errors and the
transcripts of the chat agent on the shipped domain."""

from __future__ import annotations

import doctest
import importlib
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from dialog.cli.app import main
from dialog.errors import ModelParamsError, TranscriptError
from dialog.experiments.fit import (
    NoiseCounts,
    count_noise,
    fit_noise,
    parse_transcripts,
    read_transcripts,
    write_fitted,
)
from dialog.model import load_params


def _lines(*entries: dict) -> str:
    return "".join(json.dumps(e) + "\n" for e in entries)


def _obs(*pairs: tuple[str, str]) -> list[list[str]]:
    return [list(p) for p in pairs]


# Two confirmed dialogs whose counts are worked out by hand (see test_hand_counts).
NATE = _lines(
    {"turn": 0, "robot": "How can I help you?"},
    # task right; item coffee for coke: wrong; recipient nate still unknown: ẑ
    {"turn": 1, "asked": "reword", "observations": _obs(("ask-task", "task-delivery"), ("ask-item", "item-coffee"),
                                                        ("ask-recipient", "recipient-UNKNOWN (b+ only)"))},
    # a random draw: no evidence
    {"turn": 2, "asked": "ask-recipient", "observations": _obs(("ask-recipient", "recipient-bob")), "random_slots": ["recipient"]},
    # nate unknown, heard as alice: wrong for an unknown truth
    {"turn": 3, "asked": "ask-recipient", "observations": _obs(("ask-recipient", "recipient-alice"))},
    # the name prompt: learns nate; its observation is not part of the model
    {"turn": 4, "asked": "augment-recipient", "observations": _obs(("ask-recipient", "recipient-nate")),
     "kb_changes": [{"identifier": "nate", "kind": "recipient", "surface": "Nate", "words": ["nate"]}]},
    # nate known now: right
    {"turn": 5, "asked": "ask-recipient", "observations": _obs(("ask-recipient", "recipient-nate"))},
    # "is it coffee?" - "no": right
    {"turn": 6, "asked": "confirm-item-coffee", "observations": _obs(("confirm-item-coffee", "no"))},
    {"turn": 7, "asked": "ask-item", "observations": _obs(("ask-item", "item-coke"))},
    # a yes to "who should I bring it to?" confirms the top value nate: right
    {"turn": 8, "asked": "ask-recipient", "observations": _obs(("confirm-recipient-nate", "yes"))},
    # the answer to "Is that right?" is not part of the model
    {"turn": 9, "asked": "report-delivery-coke-nate", "observations": _obs(("ask-item", "item-apple")),
     "request": "<delivery, coke, nate>", "confirmed": True},
)
CAROL = _lines(
    {"turn": 0, "robot": "How can I help you?"},
    # task right, item none (not counted), recipient right
    {"turn": 1, "asked": "reword", "observations": _obs(("ask-task", "task-guidance"), ("ask-item", "none"),
                                                        ("ask-recipient", "recipient-carol"))},
    # "is it for carol?" - "no": wrong
    {"turn": 2, "asked": "confirm-recipient-carol", "observations": _obs(("confirm-recipient-carol", "no"))},
    # "is it coffee?" to a guidance - "yes": wrong; a value of the absent item is not counted
    {"turn": 3, "asked": "confirm-item-coffee", "observations": _obs(("confirm-item-coffee", "yes"), ("ask-item", "item-coffee"))},
    # a new word for the known carol: carol stays known
    {"turn": 4, "asked": "ask-alias-recipient", "kb_changes": [{"identifier": "carol", "kind": "recipient", "alias": ["caz"]}]},
    {"turn": 5, "asked": "ask-recipient", "observations": _obs(("ask-recipient", "recipient-carol"))},
    {"turn": 6, "asked": "report-guidance-NONE-carol", "request": "<guidance, -, carol>", "confirmed": True},
)
# Unconfirmed, or confirmed without a request: nothing of them counts.
UNCONFIRMED = _lines(
    {"turn": 0, "robot": "How can I help you?"},
    {"turn": 1, "asked": "reword", "observations": _obs(("ask-task", "task-delivery"), ("ask-item", "item-tea"),
                                                        ("ask-recipient", "recipient-dave"))},
    {"turn": 2, "asked": "confirm-item-tea", "observations": _obs(("confirm-item-tea", "no"))},
    {"turn": 3, "asked": "report-delivery-tea-dave", "request": "<delivery, coffee, bob>", "confirmed": False},
)
NO_REQUEST = _lines(
    {"turn": 0, "robot": "How can I help you?"},
    {"turn": 1, "asked": "reword", "observations": _obs(("ask-item", "item-tea"))},
    {"turn": 2, "asked": "ask-item", "request": None, "confirmed": True},
)
UNFINISHED = _lines(
    {"turn": 0, "robot": "How can I help you?"},
    {"turn": 1, "asked": "reword", "observations": _obs(("ask-item", "item-tea"))},
)


def _hand_counts() -> NoiseCounts:
    return count_noise(parse_transcripts(NATE + CAROL).dialogs)


def _transcripts(tmp_path: Path, **files: str) -> Path:
    d = tmp_path / "transcripts"
    d.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (d / f"{name}.jsonl").write_text(text, encoding="utf-8")
    return d


# --------------------------------------------------------------------------- (a) counts by hand


def test_hand_counts() -> None:
    """Every outcome of the two dialogs above, counted on paper: task right 2; item known right 1
    (coke), wrong 1 (coffee for coke); recipient known right 3 (nate after learning, carol twice),
    unknown ẑ 1 and wrong 1 (alice, before nate was learned); yes/no right 2, wrong 2. Random
    draws, the name prompt's and the report answer's observations, none and the absent item are
    not counted."""
    c = _hand_counts()
    expected = {
        ("task", "known", "right"): 2,
        ("item", "known", "right"): 1,
        ("item", "known", "wrong"): 1,
        ("recipient", "known", "right"): 3,
        ("recipient", "unknown", "unknown"): 1,
        ("recipient", "unknown", "wrong"): 1,
    }
    assert {(s, t, o): n for s, t, o, n in c.wh} == expected
    assert (c.dialogs, c.yes_no_right, c.yes_no_wrong, c.observations) == (2, 2, 2, 13)


def test_hand_estimates_are_the_smoothed_shares() -> None:
    """Add-one estimates (c + 1) / (n + K): K = 3 outcomes for a known truth, 2 for an unknown one
    and for yes/no; a condition never observed (item with an unknown truth) is left out."""
    fit = fit_noise(_hand_counts())
    want = {
        ("task", "known", "right"): 3 / 5, ("task", "known", "wrong"): 1 / 5, ("task", "known", "unknown"): 1 / 5,
        ("item", "known", "right"): 2 / 5, ("item", "known", "wrong"): 2 / 5, ("item", "known", "unknown"): 1 / 5,
        ("recipient", "known", "right"): 4 / 6, ("recipient", "known", "wrong"): 1 / 6,
        ("recipient", "known", "unknown"): 1 / 6,
        ("recipient", "unknown", "unknown"): 2 / 4, ("recipient", "unknown", "wrong"): 2 / 4,
    }
    assert {(s, t, o): e.estimate for s, t, o, e in fit.slots} == pytest.approx(want, abs=1e-12)
    assert fit.estimate("item", "unknown", "unknown") is None
    assert fit.yes_no_accuracy is not None
    assert fit.yes_no_accuracy.estimate == pytest.approx(3 / 6)
    assert fit.yes_no_accuracy.count == 2


def test_smoothing_changes_the_pseudo_counts() -> None:
    """Smoothing 0.5: (c + 0.5) / (n + 0.5 K)."""
    fit = fit_noise(_hand_counts(), smoothing=0.5)
    assert fit.estimate("recipient", "known", "right").estimate == pytest.approx(3.5 / 4.5)  # type: ignore[union-attr]
    assert fit.estimate("recipient", "unknown", "wrong").estimate == pytest.approx(1.5 / 3)  # type: ignore[union-attr]
    assert fit.yes_no_accuracy.estimate == pytest.approx(2.5 / 5)  # type: ignore[union-attr]


def test_interval_of_a_zero_count_is_the_beta_1_b_interval() -> None:
    """With count 0 the posterior marginal is Beta(1, n + K - 1), whose quantile has the closed form
    1 - (1 - q)^(1 / b): task wrong (n 2, K 3) is Beta(1, 4), recipient known wrong (n 3) Beta(1, 5)."""
    fit = fit_noise(_hand_counts())
    for (slot, b) in (("task", 4), ("recipient", 5)):
        e = fit.estimate(slot, "known", "wrong")
        assert e is not None and e.count == 0
        assert e.low == pytest.approx(1 - 0.975 ** (1 / b), rel=1e-9)
        assert e.high == pytest.approx(1 - 0.025 ** (1 / b), rel=1e-9)


def test_section_has_the_contract_layout() -> None:
    """The fitted section: source, dialogs, smoothing, yes_no_accuracy and slot -> truth -> outcome
    -> {estimate, low, high, count}, outcomes in the contract's order."""
    section = fit_noise(_hand_counts()).to_section()
    assert list(section) == ["source", "dialogs", "smoothing", "yes_no_accuracy", "slots"]
    assert section["source"] == "2 confirmed dialogs, 13 slot observations (ccgdialog model fit)"
    assert (section["dialogs"], section["smoothing"]) == (2, 1.0)
    assert set(section["yes_no_accuracy"]) == {"estimate", "low", "high", "count"}
    slots = section["slots"]
    assert list(slots) == ["task", "item", "recipient"]
    assert list(slots["task"]) == ["known"] and list(slots["item"]) == ["known"]
    assert list(slots["recipient"]) == ["known", "unknown"]
    assert list(slots["recipient"]["known"]) == ["right", "wrong", "unknown"]
    assert list(slots["recipient"]["unknown"]) == ["unknown", "wrong"]
    assert slots["recipient"]["unknown"]["wrong"]["count"] == 1
    assert all(type(v) is float for v in (section["smoothing"], slots["task"]["known"]["right"]["low"]))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(0, 40), min_size=5, max_size=5), st.integers(0, 30), st.integers(0, 30),
       st.floats(0.05, 5.0))
def test_estimates_of_a_condition_sum_to_one_inside_their_intervals(known: list[int], right: int, wrong: int,
                                                                     smoothing: float) -> None:
    """For any counts: a condition's estimates sum to 1, each lies in its interval inside [0, 1]."""
    wh = {("item", "known", "right"): known[0], ("item", "known", "wrong"): known[1],
          ("item", "known", "unknown"): known[2], ("item", "unknown", "unknown"): known[3],
          ("item", "unknown", "wrong"): known[4]}
    fit = fit_noise(NoiseCounts.of(1, wh, right, wrong), smoothing)
    for truth in ("known", "unknown"):
        rows = [e for s, t, _, e in fit.slots if t == truth]
        if rows:
            assert sum(e.estimate for e in rows) == pytest.approx(1.0)
    for *_, e in fit.rows():
        assert 0.0 <= e.low <= e.estimate <= e.high <= 1.0


@pytest.mark.parametrize("smoothing", [0.0, -1.0, float("nan"), float("inf")])
def test_smoothing_must_be_positive(smoothing: float) -> None:
    with pytest.raises(ValueError, match="smoothing must be a positive number"):
        fit_noise(_hand_counts(), smoothing)


# --------------------------------------------------------------------------- (b) fit-back


TRUE_KNOWN = {"right": 0.85, "wrong": 0.10, "unknown": 0.05}
TRUE_UNKNOWN = {"unknown": 0.9, "wrong": 0.1}
TRUE_YES_NO = 0.9
ITEMS = ("coffee", "coke", "tea", "apple")
PEOPLE = ("alice", "bob", "carol", "dave")


def _simulated(dialogs: int, seed: int) -> str:
    """Transcripts drawn from the known noise model above: per dialog a full request, a wh-question
    about the item and one about the recipient (a new item or person is learned in between), two
    confirming questions, and one random draw that is always wrong (it must not count)."""
    rng = np.random.default_rng(seed)
    out: list[dict] = []

    def draw(slot: str, truth: str, known: bool, values: tuple[str, ...]) -> str:
        p = TRUE_KNOWN if known else TRUE_UNKNOWN
        outcome = str(rng.choice(list(p), p=list(p.values())))
        if outcome == "right":
            return f"{slot}-{truth}"
        if outcome == "unknown":
            return f"{slot}-UNKNOWN (b+ only)"
        return f"{slot}-{rng.choice([v for v in values if v != truth])}"

    for _ in range(dialogs):
        new_item, new_person = rng.random() < 0.4, rng.random() < 0.4
        item = "juice" if new_item else str(rng.choice(ITEMS))
        person = "nate" if new_person else str(rng.choice(PEOPLE))
        turns: list[dict] = [{"turn": 0}]

        def add(asked: str, pairs: list[tuple[str, str]], **extra: object) -> None:
            turns.append({"turn": len(turns), "asked": asked, "observations": _obs(*pairs), **extra})

        add("reword", [("ask-task", draw("task", "delivery", True, ("delivery", "guidance"))),
                       ("ask-item", draw("item", item, not new_item, ITEMS)),
                       ("ask-recipient", draw("recipient", person, not new_person, PEOPLE))])
        wrong = "bob" if person != "bob" else "carol"
        add("ask-recipient", [("ask-recipient", f"recipient-{wrong}")], random_slots=["recipient"])
        for slot, value, new, values in (("item", item, new_item, ITEMS), ("recipient", person, new_person, PEOPLE)):
            add(f"ask-{slot}", [(f"ask-{slot}", draw(slot, value, not new, values))])
            if new:
                add(f"augment-{slot}", [], kb_changes=[{"identifier": value, "kind": slot}])
        for slot, value, values in (("item", item, ITEMS), ("recipient", person, PEOPLE)):
            asked = value if rng.random() < 0.5 else str(rng.choice(values))
            answer_right = rng.random() < TRUE_YES_NO
            yes = (asked == value) == answer_right
            add(f"confirm-{slot}-{asked}", [(f"confirm-{slot}-{asked}", "yes" if yes else "no")])
        turns.append({"turn": len(turns), "asked": f"report-delivery-{item}-{person}",
                      "request": f"<delivery, {item}, {person}>", "confirmed": True})
        out += turns
    return _lines(*out)


def _truths() -> list[tuple[str, str, str, float]]:
    rows = [(s, "known", o, p) for s in ("task", "item", "recipient") for o, p in TRUE_KNOWN.items()]
    rows += [(s, "unknown", o, p) for s in ("item", "recipient") for o, p in TRUE_UNKNOWN.items()]
    return rows


def test_fit_back_recovers_the_true_noise_model() -> None:
    """About 2,600 observations drawn from known probabilities: every true value lies in its 95%
    interval, the random draws (always wrong) are left out, the unknown condition is seen."""
    fit = fit_noise(count_noise(parse_transcripts(_simulated(300, seed=7)).dialogs))
    assert 2000 <= fit.counts.observations <= 3500
    assert fit.counts.condition("item", "unknown") >= 100
    for slot, truth, outcome, p in _truths():
        e = fit.estimate(slot, truth, outcome)
        assert e is not None
        assert e.low <= p <= e.high, f"{slot}/{truth}/{outcome}: {p} not in [{e.low:.3f}, {e.high:.3f}]"
    assert fit.yes_no_accuracy is not None
    assert fit.yes_no_accuracy.low <= TRUE_YES_NO <= fit.yes_no_accuracy.high


def test_interval_narrows_with_more_data() -> None:
    """Ten times the dialogs: every interval is narrower (about sqrt(10) times)."""
    small = fit_noise(count_noise(parse_transcripts(_simulated(60, seed=1)).dialogs))
    large = fit_noise(count_noise(parse_transcripts(_simulated(600, seed=2)).dialogs))
    for (slot, truth, outcome, a), (*_, b) in zip(small.rows(), large.rows()):
        assert b.high - b.low < 0.7 * (a.high - a.low), f"{slot}/{truth}/{outcome}"


# --------------------------------------------------------------------------- (c) the command and dialog.yaml


WORKSPACE_YAML = """\
# robot 7's settings
pomdp:
  # a rougher yes/no
  yes_no_accuracy: 0.75
  discount: 0.95

other:
  keep: [1, 2]
"""


def test_command_writes_the_section_and_keeps_the_rest(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The fitted section goes into dialog.yaml; the other sections and their comments stay; the
    model still reads its pomdp section; a second run replaces the section (same file)."""
    ws = tmp_path / "ws"
    _transcripts(ws, nate=NATE, carol=CAROL, unconfirmed=UNCONFIRMED)
    (ws / "dialog.yaml").write_text(WORKSPACE_YAML, encoding="utf-8")
    assert main(["model", "fit", "--workspace", str(ws)]) == 0
    out = capsys.readouterr().out
    assert "2 confirmed dialogs, 13 slot observations" in out and "1 unconfirmed dialog left out" in out
    assert "recipient  unknown  wrong       0.500" in out
    text = (ws / "dialog.yaml").read_text(encoding="utf-8")
    assert text.startswith(WORKSPACE_YAML)  # every line of the rest as it was, comments included
    data = yaml.safe_load(text)
    assert data["pomdp"] == {"yes_no_accuracy": 0.75, "discount": 0.95}
    assert data["other"] == {"keep": [1, 2]}
    assert data["fitted"] == fit_noise(_hand_counts()).to_section()
    assert load_params(workspace=ws).yes_no_accuracy == 0.75
    assert main(["model", "fit", "--workspace", str(ws)]) == 0
    assert (ws / "dialog.yaml").read_text(encoding="utf-8") == text


def test_section_replaced_in_the_middle_of_a_file(tmp_path: Path) -> None:
    """An old fitted section between two others is replaced where it stands."""
    before = "pomdp:\n  discount: 0.9\n\nfitted:\n  dialogs: 1\n  source: old\n\n# last\nlast: 1\n"
    (tmp_path / "dialog.yaml").write_text(before, encoding="utf-8")
    write_fitted(tmp_path, fit_noise(_hand_counts()))
    text = (tmp_path / "dialog.yaml").read_text(encoding="utf-8")
    assert text.startswith("pomdp:\n  discount: 0.9\n\nfitted:\n")
    assert text.endswith("\n\n# last\nlast: 1\n")
    data = yaml.safe_load(text)
    assert data["fitted"]["dialogs"] == 2 and data["last"] == 1


def test_flow_style_file_is_written_again_as_plain_yaml(tmp_path: Path) -> None:
    (tmp_path / "dialog.yaml").write_text("{pomdp: {discount: 0.9}, fitted: {dialogs: 1}}\n", encoding="utf-8")
    write_fitted(tmp_path, fit_noise(_hand_counts()))
    data = yaml.safe_load((tmp_path / "dialog.yaml").read_text(encoding="utf-8"))
    assert data["pomdp"] == {"discount": 0.9} and data["fitted"]["dialogs"] == 2


def test_a_dialog_yaml_that_is_not_a_mapping_is_refused(tmp_path: Path) -> None:
    (tmp_path / "dialog.yaml").write_text("- 1\n- 2\n", encoding="utf-8")
    with pytest.raises(ModelParamsError, match="expected a mapping of sections"):
        write_fitted(tmp_path, fit_noise(_hand_counts()))
    assert (tmp_path / "dialog.yaml").read_text(encoding="utf-8") == "- 1\n- 2\n"


def test_dry_run_json_and_png(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--dry-run writes no dialog.yaml; --json prints the section; --png draws a PNG."""
    ws = tmp_path / "ws"
    files = _transcripts(tmp_path / "study", nate=NATE, carol=CAROL)
    png = tmp_path / "noise.png"
    assert main(["model", "fit", str(files), "--workspace", str(ws), "--dry-run", "--json", "--png", str(png)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["fitted"] == json.loads(json.dumps(fit_noise(_hand_counts()).to_section()))
    assert data["written"] is None and data["files"] == 2 and data["dialogs_read"] == 2
    assert not (ws / "dialog.yaml").exists()
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# (line, message fragment) of each kind of malformed transcript line
BAD_LINES = [
    ('{"turn": 1, "asked": "reword"', "not valid JSON"),
    ('[1, 2]', "expected a JSON object (one turn), found list"),
    ('{"asked": "reword"}', "expected a 'turn' number"),
    ('{"turn": "one"}', "'turn' must be a number 0 or more"),
    ('{"turn": 1, "asked": 3}', "'asked' must be an action name or null"),
    ('{"turn": 1, "observations": [["ask-item"]]}', "'observations' must be a list of [action, observation] pairs"),
    ('{"turn": 1, "random_slots": "item"}', "'random_slots' must be a list of strings"),
    ('{"turn": 1, "kb_changes": [{"kind": "item"}]}', "a 'kb_changes' entry needs an 'identifier'"),
    ('{"turn": 1, "request": "delivery coke carol", "confirmed": true}', "expected a request like"),
    ('{"turn": 1, "request": "<delivery, coke, carol>", "confirmed": "yes"}', "'confirmed' must be true, false or null"),
    ('{"turn": 1, "asked": "ask-item", "observations": [["ask-item", "recipient-bob"]]}',
     "observation 'recipient-bob' is not a value of the item"),
]


@pytest.mark.parametrize(("bad", "message"), BAD_LINES)
def test_malformed_line_names_file_and_line(tmp_path: Path, capsys: pytest.CaptureFixture[str], bad: str, message: str) -> None:
    """Each malformed line: one line ``file:3:col: why`` on stderr, exit status 2, nothing written;
    with --skip-bad the line is left out with a counted warning."""
    ws = tmp_path / "ws"
    text = NATE.splitlines(keepends=True)
    text[2] = bad + "\n"
    files = _transcripts(ws, broken="".join(text) + CAROL)
    path = files / "broken.jsonl"
    assert main(["model", "fit", "--workspace", str(ws)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"ccgdialog model fit: {path}:3:") and message in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not (ws / "dialog.yaml").exists()
    assert main(["model", "fit", "--workspace", str(ws), "--skip-bad", "--dry-run"]) == 0
    err = capsys.readouterr().err
    assert f"warning: 1 malformed line skipped: {path}:3:" in err and message in err


def test_parse_error_carries_its_position() -> None:
    with pytest.raises(TranscriptError) as info:
        parse_transcripts('{"turn": 0}\n{"turn": 1,, }\n', "t.jsonl")
    assert (info.value.path, info.value.line, info.value.column) == ("t.jsonl", 2, 12)
    assert info.value.headline == "t.jsonl:2:12: not valid JSON: Expecting property name enclosed in double quotes"


@pytest.mark.parametrize(("argv", "message"), [
    (["--smoothing", "0"], "--smoothing must be a positive number"),
    (["MISSING"], "MISSING: no such file or directory"),
])
def test_bad_arguments_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str], message: str) -> None:
    argv = [str(tmp_path / a) if a == "MISSING" else a for a in argv]
    assert main(["model", "fit", "--workspace", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1


# --------------------------------------------------------------------------- (d) only confirmed dialogs


def test_only_confirmed_dialogs_with_a_request_count(tmp_path: Path) -> None:
    """Unconfirmed dialogs, one confirmed without a request and one that never ended add nothing."""
    files = _transcripts(tmp_path, a=NATE, b=UNCONFIRMED, c=CAROL + NO_REQUEST, d=UNFINISHED)
    read = read_transcripts([files])
    assert (read.files, len(read.dialogs), len(read.confirmed)) == (4, 5, 2)
    assert count_noise(read.dialogs) == _hand_counts()


def test_no_confirmed_dialog_is_an_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _transcripts(tmp_path, b=UNCONFIRMED)
    assert main(["model", "fit", "--workspace", str(tmp_path)]) == 2
    assert "no confirmed dialog to fit (1 dialogs in 1 files" in capsys.readouterr().err
    assert not (tmp_path / "dialog.yaml").exists()


# --------------------------------------------------------------------------- transcripts of the chat agent


def test_typo_is_one_slip_in_one_long_word() -> None:
    """A typo changes one word of four letters or more by one letter left out, swapped or doubled."""
    from dialog.experiments.transcripts import add_typo

    rng = np.random.default_rng(0)
    text = "please bring a coffee to alice"
    for _ in range(50):
        slipped = add_typo(text, rng)
        changed = [(a, b) for a, b in zip(text.split(), slipped.split()) if a != b]
        assert len(changed) == 1
        a, b = changed[0]
        assert len(a) >= 4 and abs(len(a) - len(b)) <= 1 and a[0] == b[0]
        assert sorted(a) == sorted(b) or len(b) != len(a)


def test_chat_user_answers_the_agents_own_questions() -> None:
    from dialog.agent import ReportCheck, SpeakerQuestion
    from dialog.experiments.simulate import Goal
    from dialog.experiments.transcripts import ChatUser
    from kb.request import Request

    goal = Goal(Request("delivery", "coffee", "nate"), "recipient")
    user = ChatUser(goal, np.random.default_rng(0))
    assert user.answer(ReportCheck(Request("delivery", "coffee", "nate"), 0)) == "yes"
    assert user.answer(ReportCheck(Request("delivery", "coffee", "bob"), 0)) == "no"
    assert user.answer(SpeakerQuestion()) == "i am nate"
    with pytest.raises(ValueError, match="typo must be in"):
        ChatUser(goal, np.random.default_rng(0), typo=2.0)


def test_simulated_chats_are_fitted_and_reproducible(tmp_path: Path) -> None:
    """Three dialogs of the real agent with known goals (the shipped policy, no solving): every
    transcript is read back, the confirmed ones are counted, and the same seed says the same lines."""
    from dialog.experiments.simulate import GoalMix
    from dialog.experiments.transcripts import simulate_transcripts

    def run(out: Path) -> list[list[str]]:
        paths = simulate_transcripts(out, 3, seed=5, mix=GoalMix(unknown=0.0), progress=False)
        assert [p.name for p in paths] == ["dialog-0000.jsonl", "dialog-0001.jsonl", "dialog-0002.jsonl"]
        return [[json.loads(l).get("user") for l in p.read_text(encoding="utf-8").splitlines()] for p in paths]

    first = run(tmp_path / "a")
    assert first == run(tmp_path / "b")
    read = read_transcripts([tmp_path / "a"])
    assert len(read.dialogs) == 3
    counts = count_noise(read.dialogs)
    assert counts.dialogs == len(read.confirmed) >= 1
    assert counts.condition("item", "unknown") == 0  # every goal was known
    assert counts.condition("task", "known") >= counts.dialogs


@pytest.mark.parametrize("module", ["dialog.experiments.fit", "dialog.experiments.transcripts"])
def test_doctests(module: str) -> None:
    result = doctest.testmod(importlib.import_module(module))
    assert result.attempted > 0 and result.failed == 0


def test_help_lists_model_fit(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["model", "--help"])
    assert "fit" in capsys.readouterr().out
    assert main(["model"]) == 2
