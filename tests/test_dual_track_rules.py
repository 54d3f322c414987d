"""Three rules of the dual track beyond the paper, on small hand-computable models:

* the EF test gated by ``b+`` (``ManagerParams.ef_gate``, :func:`dialog.manager.gated_ef_test`);
* the report check asks the doubted slot once before it adds (``report_doubt="ask"``);
* an unknown word heard with a random draw for ``b`` still speaks for ``b+`` after the other slot's
  entity is learned (both unknown: the second is not forgotten when the first is added).
"""

from __future__ import annotations

import numpy as np
import pytest

from dialog.manager import (
    Ask,
    Augment,
    DialogManager,
    ManagerParams,
    Observation,
    TriggerState,
    dual_track,
    ef_test,
    gated_ef_test,
    report_policy,
)
from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
from kb.request import Request


def _state(**kw) -> TriggerState:
    base = dict(unknown_item=0.0, unknown_recipient=0.0, ef_count=5, tau_b=0.8, ef_threshold=4, turn=6, augmentations=0)
    base.update(kw)
    return TriggerState(**base)


def test_the_gated_ef_test_adds_only_what_b_plus_gives_at_least_the_gate() -> None:
    """δ = 5 > Δ = 4. Unknown item 0.05, recipient 0.04: the EF test adds the item (the larger);
    gated at 0.1 it adds nothing, and the dual track neither (no marginal above τ_b 0.8); at 0.12
    for the item the gate passes. Gate 0 is the paper's EF test."""
    low = _state(unknown_item=0.05, unknown_recipient=0.04, ef_gate=0.1)
    assert ef_test(low) == Augment("item", "ef")
    assert gated_ef_test(low) is None
    assert dual_track(low) is None
    assert gated_ef_test(_state(unknown_item=0.12, unknown_recipient=0.04, ef_gate=0.1)) == Augment("item", "ef")
    assert gated_ef_test(_state(unknown_item=0.05, unknown_recipient=0.04)) == Augment("item", "ef")
    # the gate reads the marginal of the kind the EF test picked, not the larger of the two
    assert gated_ef_test(_state(unknown_item=0.08, unknown_recipient=0.07, ef_gate=0.075)) == Augment("item", "ef")
    assert gated_ef_test(_state(unknown_item=0.074, unknown_recipient=0.07, ef_gate=0.075)) is None


def test_ef_gate_is_checked() -> None:
    with pytest.raises(ValueError, match="ef_gate"):
        ManagerParams(ef_gate=1.5)
    with pytest.raises(ValueError, match="report_doubt"):
        ManagerParams(report_doubt="maybe")  # type: ignore[arg-type]


REQUESTS = (Request("delivery", "coffee", "alice"), Request("delivery", "coffee", "bob"),
            Request("delivery", "coke", "alice"), Request("delivery", "coke", "bob"))


def _doubting(m: DialogManager) -> Request:
    """b sure of coffee for bob; b+ gives it 0.4, the unknown recipient 0.35, the unknown item 0.25."""
    d, k = m.dialog, m.knowledge
    wanted = Request("delivery", "coffee", "bob")
    m.belief = np.zeros_like(m.belief)
    m.belief[d.state_index(wanted)] = 1.0
    plus = np.zeros_like(m.belief_plus)
    plus[k.state_index(wanted)] = 0.4
    plus[k.state_index(Request("delivery", "coffee", "UNKNOWN"))] = 0.35
    plus[k.state_index(Request("delivery", "UNKNOWN", "bob"))] = 0.25
    m.belief_plus = plus
    return wanted


def test_the_report_check_first_asks_the_doubted_slot_then_adds() -> None:
    """With report_doubt "ask" the first doubt about the recipient asks "who?" instead of a name;
    doubted again at the next report, the recipient is added."""
    d, k = build_dialog_model(REQUESTS), build_knowledge_model(REQUESTS)
    params = ManagerParams(report_check=True, report_doubt="ask", tau_b=0.8, entropy_threshold=10.0)
    m = DialogManager(d, k, report_policy(d), params=params)
    _doubting(m)
    assert m.decide() == Ask(d.ask("recipient"), "ask", "recipient")
    m.observe([])  # nothing heard: b and b+ as they were
    assert m.decide() == Augment("recipient", "report")
    # "add" (the default): the name at once
    m = DialogManager(d, k, report_policy(d), params=ManagerParams(report_check=True, tau_b=0.8, entropy_threshold=10.0))
    _doubting(m)
    assert m.decide() == Augment("recipient", "report")


def test_the_second_unknown_word_survives_the_first_augmentation() -> None:
    """Both unknown, at the observation level: the full request's two unknown words come with random
    draws for b (item1, person1). The recipient nate is added. b+ still hears the unknown item word
    (its unknown-item marginal well above the 0.1·share a reset b+ would give), and b hears the
    unknown recipient word as nate; the random item1 is no evidence for b."""
    requests = synthetic_requests(2, 2)
    d, k = build_dialog_model(requests), build_knowledge_model(requests, both_unknown=True)
    params = ManagerParams(update_plus_on_wh=True, augment_belief="evidence", tau_b=1.0, ef_threshold=1000)
    m = DialogManager(d, k, report_policy(d), params=params)
    z_item, z_recipient = k.value_observation("item", "UNKNOWN"), k.value_observation("recipient", "UNKNOWN")
    for _ in range(2):
        m.observe([Observation(d.ask("item"), d.value_observation("item", "item1"), random=True, plus_observation=z_item),
                   Observation(d.ask("recipient"), d.value_observation("recipient", "person1"), random=True,
                               plus_observation=z_recipient)])
    assert k.unknown_item_marginal(m.belief_plus) > 0.9 and k.unknown_recipient_marginal(m.belief_plus) > 0.9
    grown = requests + tuple(Request("delivery", item, "nate") for item in ("item1", "item2"))
    d2, k2 = build_dialog_model(grown), build_knowledge_model(grown, both_unknown=True)
    m.augment("recipient", "nate", d2, k2, report_policy(d2))
    reset = 0.1 * len(k2.unknown_item_states) / (k2.pomdp.n_states - 1)
    assert k2.unknown_item_marginal(m.belief_plus) > 0.5 > reset
    recipients = d2.marginal(m.belief, "recipient")
    assert max(recipients, key=recipients.get) == "nate" and recipients["nate"] > 0.9
    items = d2.marginal(m.belief, "item")
    assert items["item1"] == pytest.approx(items["item2"])
