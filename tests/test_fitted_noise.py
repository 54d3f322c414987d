"""The observation noise fitted from transcripts in the models: dialog.model.SlotNoise, fitted_noise,
load_params(fitted=True), and what it does to b+ at a first mention of an unknown name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dialog.errors import ModelParamsError
from dialog.model import SlotNoise, build_dialog_model, build_knowledge_model, fitted_noise, load_params
from dialog.pomdp.belief import update
from kb.request import Request

# Two people and one item per task: small enough to write every probability down.
REQUESTS = (Request("delivery", "coffee", "alice"), Request("delivery", "coffee", "bob"),
            Request("delivery", "coke", "alice"), Request("delivery", "coke", "bob"))
NOISE = {"slot_noise": [{"slot": "recipient", "right": 0.9, "unknown_when_known": 0.02, "unknown_when_unknown": 0.85},
                        {"slot": "item", "right": 0.8, "unknown_when_known": 0.05, "unknown_when_unknown": None}]}


def _row(model, slot: str, state: Request) -> dict[str, float]:
    a = model.ask(slot)
    obs = model.pomdp.observation_probs[a, model.state_index(state)]
    return {model.pomdp.observations[z]: round(float(p), 9) for z, p in enumerate(obs) if p > 0}


def test_a_known_recipient_is_named_right_misheard_or_unknown_as_fitted() -> None:
    """Knowledge track, truth bob, recipient values alice, bob, UNKNOWN: bob 0.9, the unknown word 0.02,
    alice the rest 0.08 (one other known value)."""
    k = build_knowledge_model(REQUESTS, NOISE)
    assert _row(k, "recipient", Request("delivery", "coffee", "bob")) == {
        "recipient-bob": 0.9, "recipient-UNKNOWN": 0.02, "recipient-alice": 0.08}


def test_an_unknown_recipient_gives_the_unknown_word_as_fitted() -> None:
    """Truth unknown: ẑ 0.85, the two known values share 0.15."""
    k = build_knowledge_model(REQUESTS, NOISE)
    assert _row(k, "recipient", Request("delivery", "coffee", "UNKNOWN")) == {
        "recipient-UNKNOWN": 0.85, "recipient-alice": 0.075, "recipient-bob": 0.075}


def test_without_a_fitted_unknown_rate_the_unknown_truth_is_heard_as_often_as_a_known_one() -> None:
    """Item: unknown_when_unknown not fitted, so the unknown item is named with the known rate 0.8; a known
    item (coke): coke 0.8, ẑ 0.05, coffee 0.15."""
    k = build_knowledge_model(REQUESTS, NOISE)
    assert _row(k, "item", Request("delivery", "coke", "alice")) == {
        "item-coke": 0.8, "item-UNKNOWN": 0.05, "item-coffee": 0.15}
    assert _row(k, "item", Request("delivery", "UNKNOWN", "alice")) == {
        "item-UNKNOWN": 0.8, "item-coffee": 0.1, "item-coke": 0.1}


def test_the_dialog_track_renormalizes_what_it_can_hear() -> None:
    """The dialog track has no unknown entity and ignores ẑ: bob is heard with 0.9 / 0.98."""
    d = build_dialog_model(REQUESTS, NOISE)
    row = _row(d, "recipient", Request("delivery", "coffee", "bob"))
    assert row == {"recipient-bob": round(0.9 / 0.98, 9), "recipient-alice": round(0.08 / 0.98, 9)}


def test_a_first_mention_of_an_unknown_name_is_strong_evidence_under_a_fitted_model() -> None:
    """b+ from uniform over S+ (4 known, 2 unknown-recipient, 2 unknown-item states); after ẑ for the
    recipient: unknown-recipient states weigh 0.85 each, known ones 0.02, unknown-item ones (whose
    recipient is known) 0.02: P(recipient unknown) = 2·0.85 / (2·0.85 + 6·0.02) = 0.934."""
    k = build_knowledge_model(REQUESTS, NOISE)
    b = update(k.pomdp, k.uniform_belief(), k.ask("recipient"), k.value_observation("recipient", "UNKNOWN"))
    assert k.unknown_recipient_marginal(b) == pytest.approx(1.7 / (1.7 + 0.12), abs=1e-9)
    guessed = build_knowledge_model(REQUESTS)  # the guessed model: ẑ is one more wrong value, p(3) = 0.8
    g = update(guessed.pomdp, guessed.uniform_belief(), guessed.ask("recipient"), guessed.value_observation("recipient", "UNKNOWN"))
    assert guessed.unknown_recipient_marginal(g) == pytest.approx(1.6 / (1.6 + 6 * 0.1), abs=1e-9)


def test_a_workspace_fitted_section_becomes_the_overrides(tmp_path: Path) -> None:
    (tmp_path / "dialog.yaml").write_text(
        "pomdp:\n  discount: 0.95\n"
        "fitted:\n  source: test\n  yes_no_accuracy: {estimate: 0.93, low: 0.9, high: 0.95, count: 80}\n"
        "  slots:\n    recipient:\n      known: {right: {estimate: 0.9}, wrong: {estimate: 0.07}, unknown: {estimate: 0.03}}\n"
        "      unknown: {unknown: {estimate: 0.8}, wrong: {estimate: 0.2}}\n", encoding="utf-8")
    overrides, origin = fitted_noise(tmp_path)
    assert origin.endswith("dialog.yaml") and overrides["yes_no_accuracy"] == 0.93
    assert overrides["slot_noise"] == [{"slot": "recipient", "right": 0.9, "unknown_when_known": 0.03, "unknown_when_unknown": 0.8}]
    p = load_params(workspace=tmp_path, fitted=True)
    assert p.discount == 0.95 and p.yes_no_accuracy == 0.93
    assert p.slot_noise == (SlotNoise("recipient", 0.9, 0.03, 0.8),)
    assert load_params(workspace=tmp_path).slot_noise == ()  # only when asked for


@pytest.mark.parametrize(
    ("section", "message"),
    [("fitted: [1, 2]\n", "must be a mapping"),
     ("fitted:\n  slots:\n    recipient:\n      known: {right: {estimate: x}}\n", "finite estimate"),
     ("fitted:\n  slots:\n    recipient:\n      known: {right: {estimate: 0.9}, unknown: {estimate: 0.3}}\n", "more than 1")],
)
def test_a_malformed_fitted_section_says_where(tmp_path: Path, section: str, message: str) -> None:
    (tmp_path / "dialog.yaml").write_text(section, encoding="utf-8")
    with pytest.raises(ModelParamsError, match=message):
        load_params(workspace=tmp_path, fitted=True)


def test_slot_noise_is_checked() -> None:
    with pytest.raises(ModelParamsError, match="unknown slot"):
        SlotNoise("colour", 0.5, 0.1)
    with pytest.raises(ModelParamsError, match="twice"):
        load_params({"slot_noise": [{"slot": "item", "right": 0.5, "unknown_when_known": 0.1}] * 2})


def test_every_row_sums_to_one_with_fitted_noise() -> None:
    k = build_knowledge_model(REQUESTS, NOISE, both_unknown=True)
    sums = k.pomdp.observation_probs.sum(axis=2)
    assert np.allclose(sums, 1.0, atol=1e-9)


@pytest.mark.parametrize(
    ("word", "slot", "tokens", "text", "expected"),
    [("nate", "recipient", ("bring", "coffee", "to", "nate"), "bring coffee to nate", True),
     ("priya", "recipient", (), "", True),
     ("intern", "recipient", ("to", "the", "intern"), "to the intern", False),      # a description
     ("guy", "recipient", ("to", "the", "new", "guy"), "to the new guy", False),    # an English noun
     ("everyone", "recipient", ("to", "everyone"), "to everyone", False),
     ("rose", "recipient", ("to", "rose"), "to Rose", True),                        # typed as a name
     ("rose", "recipient", ("to", "rose"), "to rose", True),                        # where the person goes
     ("rose", "recipient", ("a", "rose", "please"), "a rose please", False),        # an English noun
     ("zed", "recipient", ("to", "my", "zed"), "to my Zed", False),                 # after a possessive
     ("kombucha", "item", ("a", "kombucha"), "a kombucha", True),                   # items take articles
     ("somebody", "item", (), "", False)],
)
def test_an_unknown_word_is_a_possible_name_only_when_it_looks_like_one(word, slot, tokens, text, expected) -> None:
    from dialog.observe import could_be_name

    assert could_be_name(word, slot, tokens, text) is expected


def test_a_weaker_unknown_word_moves_b_plus_by_the_tempered_likelihood() -> None:
    """plus_weight 0.5: the unknown-recipient states weigh 0.85^0.5, the others 0.02^0.5."""
    from dialog.manager import DialogManager, ManagerParams, Observation, report_policy

    d, k = build_dialog_model(REQUESTS, NOISE), build_knowledge_model(REQUESTS, NOISE)
    for weight, expected in ((1.0, 1.7 / 1.82), (0.5, 2 * 0.85**0.5 / (2 * 0.85**0.5 + 6 * 0.02**0.5))):
        m = DialogManager(d, k, report_policy(d), params=ManagerParams(update_plus_on_unknown=True))
        z = k.value_observation("recipient", "UNKNOWN")
        m.observe([Observation(d.ask("recipient"), d.none, plus_observation=z, weight=0.0, plus_weight=weight)])
        assert k.unknown_recipient_marginal(m.belief_plus) == pytest.approx(expected, abs=1e-9)


def _reporting_manager(report_check: bool, trigger):
    from dialog.manager import DialogManager, ManagerParams, report_policy

    d, k = build_dialog_model(REQUESTS), build_knowledge_model(REQUESTS)
    m = DialogManager(d, k, report_policy(d), params=ManagerParams(report_check=report_check, tau_b=0.8,
                                                                    entropy_threshold=10.0), trigger=trigger)
    wanted = Request("delivery", "coffee", "bob")
    m.belief = np.zeros_like(m.belief)
    m.belief[d.state_index(wanted)] = 1.0  # the dialog track is sure of it
    plus = np.zeros_like(m.belief_plus)
    plus[k.state_index(wanted)] = 0.4  # the knowledge track gives it less than one half
    plus[k.state_index(Request("delivery", "coffee", "UNKNOWN"))] = 0.35
    plus[k.state_index(Request("delivery", "UNKNOWN", "bob"))] = 0.25
    m.belief_plus = plus
    return m, wanted


def test_before_a_report_the_dual_track_adds_what_b_plus_doubts() -> None:
    """b+ gives the request 0.4 (< 1/2), the unknown recipient 0.35 against the unknown item 0.25: no
    marginal reaches τ_b 0.8, so only the report check adds — the recipient."""
    from dialog.manager import Augment, Report, dual_track, marginal_test

    m, wanted = _reporting_manager(True, dual_track)
    assert m.decide() == Augment("recipient", "report")
    m, wanted = _reporting_manager(False, dual_track)  # the paper: no second look
    assert m.decide() == Report(m.dialog.report(wanted), wanted)
    m, wanted = _reporting_manager(True, marginal_test)  # Baseline I does not read the report state
    assert m.decide() == Report(m.dialog.report(wanted), wanted)
