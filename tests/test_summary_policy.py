"""The scalable dialog policy of issue 15: the summary policy (dialog/summary.py) bound to flat models
(implicit ones where large), the exact flat belief it reads, checked against values worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from dialog.manager import DialogManager, ManagerParams, Observation
from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
from dialog.pomdp.belief import update
from dialog.summary import (
    AUTO_FLAT_MAX_REQUESTS,
    N_FEATURES,
    SummaryPolicy,
    choose_policy,
    slot_feature,
    summary_policy,
)
from kb.request import Request

ITEMS = ("coffee", "tea", "apple")
PEOPLE = ("alice", "bob", "carol")


def requests(items, people):
    return [Request("delivery", i, r) for i in items for r in people]


# --------------------------------------------------------------------------- the exact belief the policy reads


@pytest.mark.parametrize("implicit", [False, True])
def test_marginals_of_a_hand_made_knowledge_belief(implicit):
    """2 items x 2 people + UNKNOWN, no both-unknown state: uniform over the 8 states of S+. P(item =
    UNKNOWN) is 2/8 (UNKNOWN with alice or bob), P(item = coffee) is 3/8 (with alice, bob, UNKNOWN);
    the same on the dense and the implicit model."""
    k = build_knowledge_model(requests(ITEMS[:2], PEOPLE[:2]), implicit=implicit)
    b = k.uniform_belief()
    assert len(k.requests) == 8
    assert k.unknown_item_marginal(b) == pytest.approx(2 / 8)
    assert k.marginal(b, "item")["coffee"] == pytest.approx(3 / 8)
    # a yes to "is it for bob?" (0.8 against 0.2): bob's states weigh 4x the others'. Before, bob has 3 of the
    # 8 states and the others 5, so P(recipient = bob) = 3*0.8 / (3*0.8 + 5*0.2) = 2.4 / 3.4.
    b = update(k.pomdp, b, k.confirm("recipient", "bob"), k.yes)
    assert k.marginal(b, "recipient")["bob"] == pytest.approx(2.4 / 3.4)


def test_a_turn_at_50x200_does_no_work_of_the_square_of_the_domain():
    """At 50 x 200 (10,001 states, 10,252 actions) a decision plus both belief updates of the one
    Algorithm 1 manager on implicit models and the bound summary policy stays far below what any
    ``|S| x |A|`` work would cost (a single dense ``|A| x |S|`` pass is 1e8 numbers, about a second):
    the mean of 20 turns under 50 ms on a loaded machine (the benchmark measures the real figure)."""
    import time

    reqs = synthetic_requests(50, 200)
    d = build_dialog_model(reqs)
    k = build_knowledge_model(reqs)
    manager = DialogManager(d, k, summary_policy(d).bind(d), ManagerParams(update_plus_on_wh=True, entropy_threshold=0.5))
    manager.decide()
    began = time.perf_counter()
    for t in range(20):
        manager.decide()
        manager.observe([Observation(d.ask("item"), d.value_observation("item", "item3"))])
    assert (time.perf_counter() - began) / 20 < 0.050


# --------------------------------------------------------------------------- the summary space and its actions


@pytest.mark.parametrize("marginal,expected", [
    # logit(0.5) = 0: the 11 edges -5, -4.5, ..., 0 are at or below it; second's share 0.3 / 0.5 = 0.6: 1 edge (1/3)
    ([0.5, 0.3, 0.2], 11 * 3 + 1),
    # logit(0.9) = ln 9 = 2.197: 15 edges (-5 .. 2.0); share 0.05 / 0.1 = 0.5: bin 1
    ([0.05, 0.9, 0.05], 15 * 3 + 1),
    # logit(0.97) = ln(97/3) = 3.476: 17 edges (-5 .. 3.0); share 0.03 / 0.03 = 1: bin 2
    ([0.97, 0.03], 17 * 3 + 2),
    # uniform over 200: logit = -ln 199 = -5.29, below every edge; share (1/200) / (199/200) = 1/199: bin 0
    ([1 / 200] * 200, 0),
])
def test_slot_feature_of_hand_made_beliefs(marginal, expected):
    """The summary feature is (bin of logit P(top)) x 3 + (bin of P(second) / (1 - P(top)))."""
    assert slot_feature(np.array(marginal)) == expected


def _forced(summary_index, slots=("item", "recipient")):
    q = np.zeros((N_FEATURES,) * len(slots) + (2 * len(slots) + 1,))
    q[..., summary_index] = 1.0
    return SummaryPolicy(slots, q, 0, "forced")


@pytest.mark.parametrize("summary_index,name", [
    (0, "ask-item"), (1, "ask-recipient"), (2, "confirm-item-tea"), (3, "confirm-recipient-bob"),
    (4, "report-delivery-tea-bob"),
])
def test_summary_actions_map_to_the_concrete_action_of_the_top_values(summary_index, name):
    """Ask slot s, confirm slot s's top value, report the top request: with tea and bob most likely
    (after "tea" and "bob" were heard), each summary action is the named concrete action."""
    m = build_dialog_model(requests(ITEMS, PEOPLE), implicit=True)
    b = update(m.pomdp, m.uniform_belief(), m.ask("item"), m.value_observation("item", "tea"))
    b = update(m.pomdp, b, m.ask("recipient"), m.value_observation("recipient", "bob"))
    assert m.pomdp.actions[_forced(summary_index).bind(m).action(b)] == name


def test_summary_policy_reports_when_sure_and_asks_when_not():
    """At the uniform belief a report is worth r- + (r+ - r-)/|S| < 0 and the policy asks; once each slot's
    top has 0.999 a report is worth about 30 * (0.998) - 30 * 0.002 = 29.9 and the policy reports."""
    m = build_dialog_model(synthetic_requests(20, 50), implicit=True)
    policy = summary_policy(m).bind(m)
    assert m.action_info[policy.action(m.uniform_belief())].kind != "report"
    sure_i = np.full(20, 0.001 / 19)
    sure_i[3] = 0.999
    sure_r = np.full(50, 0.001 / 49)
    sure_r[7] = 0.999
    # the product belief b(i, r) = sure_i[i] * sure_r[r] over the flat states (the terminal has none)
    sure = np.append(sure_i[m.state_values["item"][:-1]] * sure_r[m.state_values["recipient"][:-1]], 0.0)
    info = m.action_info[policy.action(sure)]
    # values are sorted by name (item1, item10, item11, ...): index 3 is whatever name sorts fourth
    assert info.kind == "report"
    assert info.request == Request("delivery", m.slot_values["item"][3], m.slot_values["recipient"][7])


def test_summary_policy_is_kept_on_disk(tmp_path, monkeypatch):
    """A solved summary policy is written under policies/ and read back (not solved again) by a fresh process."""
    import dialog.summary as summary

    m = build_dialog_model(requests(ITEMS, PEOPLE[:2]), implicit=True)
    first = summary_policy(m, tmp_path)
    files = list((tmp_path / "policies").glob("summary-*.npz"))
    assert len(files) == 1
    monkeypatch.setattr(summary, "_MEMORY", {})
    monkeypatch.setattr(summary, "sample_kernel", lambda *a, **k: pytest.fail("solved again"))
    again = summary_policy(m, tmp_path)
    assert np.array_equal(first.q, again.q)


@pytest.mark.parametrize("n_requests,policy,expected", [
    (16, "auto", "flat"), (AUTO_FLAT_MAX_REQUESTS, "auto", "flat"), (AUTO_FLAT_MAX_REQUESTS + 1, "auto", "summary"),
    (10000, "auto", "summary"), (16, "summary", "summary"), (10000, "flat", "flat"),
])
def test_policy_choice_by_size(n_requests, policy, expected):
    """auto: the flat solver's policy up to 10 x 10 requests, the summary policy above; an explicit choice wins."""
    assert choose_policy(n_requests, policy) == expected
