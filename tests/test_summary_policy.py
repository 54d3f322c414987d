"""The scalable dialog policy of issue 15: factored beliefs (dialog/factored.py) and the summary policy
(dialog/summary.py), checked against the flat models of dialog/model.py and against values worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dialog.factored import FactoredBelief, FactoredManager, FactoredModel
from dialog.manager import DialogManager, ManagerParams, Observation, report_policy
from dialog.model import UNKNOWN, build_dialog_model, build_knowledge_model
from dialog.pomdp.belief import entropy, update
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


def pair(n_i, n_r, both=False, params=None):
    items, people = ITEMS[:n_i], PEOPLE[:n_r]
    reqs = requests(items, people)
    return (build_dialog_model(reqs, params), build_knowledge_model(reqs, params, both_unknown=both),
            FactoredModel(items, people, params=params), FactoredModel(items, people, params=params, knowledge=True, both_unknown=both))


# --------------------------------------------------------------------------- the model's indices


@pytest.mark.parametrize("n_i,n_r,both", [(2, 2, False), (3, 2, False), (2, 3, True), (3, 3, False)])
def test_indices_and_observation_rows_are_the_flat_models(n_i, n_r, both):
    """Every action, observation and state index names the same thing as in the flat model, and the
    per-slot observation model gives the flat model's O(. | a, s) row for every action and state."""
    for flat, fac in zip(pair(n_i, n_r, both)[:2], pair(n_i, n_r, both)[2:]):
        assert (fac.n_states, fac.n_actions, fac.n_observations) == (flat.pomdp.n_states, flat.pomdp.n_actions,
                                                                     flat.pomdp.n_observations)
        assert tuple(fac.action_name(a) for a in range(fac.n_actions)) == flat.pomdp.actions
        assert tuple(fac.observation(z).name for z in range(fac.n_observations)) == flat.pomdp.observations
        for s, request in enumerate(flat.requests):
            assert fac.state_index(request) == s and fac.request_of(s) == request
            for a in range(fac.n_actions):
                assert np.allclose(fac.observation_row(a, request), flat.pomdp.observation_probs[a, s], atol=1e-12)


# --------------------------------------------------------------------------- exact belief updates


def _random_observation(draw, model):
    a = draw(st.integers(0, len(model.asked) + sum(len(model.slot_values[s]) for s in model.asked) - 1))
    info = model.action(a)
    if info.kind == "ask":
        value = draw(st.sampled_from(model.slot_values[info.slot]))
        z = model.value_observation(info.slot, value)
    else:
        z = draw(st.sampled_from((model.yes, model.no)))
    weight = draw(st.sampled_from((1.0, 1.0, 0.5, 0.8)))
    return a, z, weight


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), n_i=st.integers(2, 3), n_r=st.integers(2, 3), both=st.booleans(), knowledge=st.booleans(),
       paper=st.booleans())
def test_factored_update_equals_the_flat_bayes_update(data, n_i, n_r, both, knowledge, paper):
    """Over random sequences of questions and answers (tempered too), the factored belief is the flat
    POMDP's belief (dialog.pomdp.belief.update on the flat model), its marginals and entropy too —
    on both tracks, with and without the both-unknown state, with the shipped and the paper's numbers."""
    params = {"wh_accuracy_exponent": 0.3, "confirm_yes_when_unknown": 0.0} if paper else None
    flat_d, flat_k, fac_d, fac_k = pair(n_i, n_r, both, params)
    flat, fac = (flat_k, fac_k) if knowledge else (flat_d, fac_d)
    b = flat.uniform_belief()
    f = FactoredBelief.uniform(fac)
    for _ in range(data.draw(st.integers(1, 8))):
        a, z, w = _random_observation(data.draw, fac)
        if flat.pomdp.observation_probs[a, :, z] @ b <= 1e-12:
            continue  # the flat update refuses it too (e.g. a yes to a known value with confirm_yes_when_unknown 0 left nothing)
        b = update(flat.pomdp, b, a, z, w)
        f = f.update(fac, a, z, w)
        assert np.allclose(f.joint(fac), b, atol=1e-9)
    for slot in fac.slot_values:
        expected = flat.marginal(b, slot)
        got = f.marginal(slot, fac)
        assert got.keys() == expected.keys() and all(math.isclose(got[k], expected[k], abs_tol=1e-9) for k in got)
    assert math.isclose(f.entropy(), entropy(b), abs_tol=1e-9)


def test_marginals_of_a_hand_made_knowledge_belief():
    """2 items x 2 people + UNKNOWN, no both-unknown state: uniform over the 8 states of S+. P(item =
    UNKNOWN) is 2/8 (UNKNOWN with alice or bob), P(item = coffee) is 3/8 (with alice, bob, UNKNOWN)."""
    k = FactoredModel(ITEMS[:2], PEOPLE[:2], knowledge=True)
    b = FactoredBelief.uniform(k)
    assert k.n_requests == 8
    assert b.unknown_marginal("item") == pytest.approx(2 / 8)
    assert b.marginal("item", k)["coffee"] == pytest.approx(3 / 8)
    # a yes to "is it for bob?" (0.8 against 0.2): bob's states weigh 4x the others'. Before, bob has 3 of the
    # 8 states and the others 5, so P(recipient = bob) = 3*0.8 / (3*0.8 + 5*0.2) = 2.4 / 3.4.
    b = b.update(k, k.confirm("recipient", "bob"), k.yes)
    assert b.marginal("recipient", k)["bob"] == pytest.approx(2.4 / 3.4)


# --------------------------------------------------------------------------- the manager in lockstep with the flat one


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data(), kind=st.sampled_from(("item", "recipient")), dismiss_first=st.booleans())
def test_factored_manager_tracks_both_beliefs_as_the_flat_manager(data, kind, dismiss_first):
    """Fed the same answers (with unknown-entity observations for b+), a dismissal and an augmentation,
    FactoredManager's b and b+ are DialogManager's (the tuned profile's rules: b+ on every answer)."""
    params = ManagerParams(update_plus_on_wh=True, update_plus_on_unknown=True, tau_b=0.8, entropy_threshold=0.5)
    flat_d, flat_k, fac_d, fac_k = pair(2, 3)
    flat = DialogManager(flat_d, flat_k, report_policy(flat_d), params)
    fac = FactoredManager(fac_d, fac_k, summary_policy(fac_d), params)

    def same():
        assert np.allclose(fac.belief.joint(fac.dialog), flat.belief, atol=1e-9)
        assert np.allclose(fac.belief_plus.joint(fac.knowledge), flat.belief_plus, atol=1e-9)
        assert fac.entropy == pytest.approx(flat.entropy, abs=1e-9)

    def turn():
        a, z, w = _random_observation(data.draw, fac.dialog)
        obs = [Observation(a, z, weight=w)]
        info = fac.dialog.action(a)
        if info.kind == "ask" and data.draw(st.booleans()):
            # the user named an entity the robot lacks: a random known value for b, UNKNOWN for b+
            obs = [Observation(a, z, random=True, plus_observation=fac.knowledge.value_observation(info.slot, UNKNOWN))]
        flat.observe(obs)
        fac.observe(obs)
        same()

    for _ in range(data.draw(st.integers(0, 4))):
        turn()
    if dismiss_first:
        flat.dismiss("item" if kind == "recipient" else "recipient")
        fac.dismiss("item" if kind == "recipient" else "recipient")
        same()
    items, people = list(ITEMS[:2]), list(PEOPLE[:3])
    (items if kind == "item" else people).append("zed")
    reqs = requests(items, people)
    new_flat_d, new_flat_k = build_dialog_model(reqs), build_knowledge_model(reqs)
    flat.augment(kind, "zed", new_flat_d, new_flat_k, report_policy(new_flat_d))
    new_d, new_k = FactoredModel(items, people), FactoredModel(items, people, knowledge=True)
    fac.augment(kind, "zed", new_d, new_k, summary_policy(new_d))
    same()
    for _ in range(data.draw(st.integers(0, 3))):
        turn()
    assert fac.ef_count == flat.ef_count


def test_a_turn_at_50x200_is_far_under_10_ms():
    """At 50 x 200 (10,000 requests) a decision plus a belief update takes well under 10 ms (the issue's
    target; measured against a generous 10 ms for the mean of 20 turns on a loaded machine)."""
    import time

    d = FactoredModel([f"item{k}" for k in range(50)], [f"person{k}" for k in range(200)])
    k = FactoredModel(d.known("item"), d.known("recipient"), knowledge=True)
    manager = FactoredManager(d, k, summary_policy(d), ManagerParams(update_plus_on_wh=True, entropy_threshold=0.5))
    began = time.perf_counter()
    for t in range(20):
        manager.decide()
        manager.observe([Observation(d.ask("item"), d.value_observation("item", "item3"))])
    assert (time.perf_counter() - began) / 20 < 0.010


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
    m = FactoredModel(ITEMS, PEOPLE)
    b = FactoredBelief.uniform(m)
    b = b.update(m, m.ask("item"), m.value_observation("item", "tea"))
    b = b.update(m, m.ask("recipient"), m.value_observation("recipient", "bob"))
    assert m.action_name(_forced(summary_index).action(b, m)) == name
    flat = build_dialog_model(requests(ITEMS, PEOPLE))
    assert flat.pomdp.actions[_forced(summary_index).flat_action(b.joint(m), flat)] == name


def test_summary_policy_reports_when_sure_and_asks_when_not():
    """At the uniform belief a report is worth r- + (r+ - r-)/|S| < 0 and the policy asks; once each slot's
    top has 0.999 a report is worth about 30 * (0.998) - 30 * 0.002 = 29.9 and the policy reports."""
    m = FactoredModel([f"item{k}" for k in range(20)], [f"person{k}" for k in range(50)])
    policy = summary_policy(m)
    b = FactoredBelief.uniform(m)
    assert m.action(policy.action(b, m)).kind != "report"
    sure_i = np.full(20, 0.001 / 19)
    sure_i[3] = 0.999
    sure_r = np.full(50, 0.001 / 49)
    sure_r[7] = 0.999
    sure = FactoredBelief((1.0,), ({"task": np.ones(1), "item": sure_i, "recipient": sure_r},))
    info = m.action(policy.action(sure, m))
    # values are sorted by name (item0, item1, item10, ...): index 3 is whatever name sorts fourth
    assert info.kind == "report"
    assert info.request == Request("delivery", m.slot_values["item"][3], m.slot_values["recipient"][7])


def test_summary_policy_is_kept_on_disk(tmp_path, monkeypatch):
    """A solved summary policy is written under policies/ and read back (not solved again) by a fresh process."""
    import dialog.summary as summary

    m = FactoredModel(ITEMS, PEOPLE[:2])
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
