"""Dialog-track and knowledge-track models: sizes, names and hand-computed probabilities."""

from __future__ import annotations

import random

import numpy as np
import pytest

from dialog.errors import ModelParamsError
from dialog.model import (
    UNKNOWN,
    DialogAction,
    build_dialog_model,
    build_knowledge_model,
    load_params,
    synthetic_requests,
    transfer_belief,
)
from kb import Request


@pytest.fixture
def m22():
    return build_dialog_model(synthetic_requests(2, 2))


def test_dialog_sizes_2x2(m22):
    """2 items x 2 people, one task: 4 requests + terminal, 2 asks + 4 confirms + 4 reports, 5 values + yes/no/none."""
    p = m22.pomdp
    assert (p.n_states, p.n_actions, p.n_observations) == (5, 10, 8)
    assert p.states[-1] == "TERMINAL" and p.terminal == (4,)
    assert set(p.actions[:2]) == {"ask-item", "ask-recipient"}
    assert m22.ask("task") is None  # one task only: nothing to ask


def test_questions_keep_state_reports_go_to_terminal(m22):
    """T is the identity for questions and sends every state to the terminal for reports."""
    p = m22.pomdp
    assert np.array_equal(p.transitions[m22.ask("item")].toarray(), np.eye(5))
    assert np.array_equal(p.transitions[m22.confirm("recipient", "person2")].toarray(), np.eye(5))
    to_term = np.zeros((5, 5))
    to_term[:, 4] = 1.0
    assert np.array_equal(p.transitions[m22.report(Request("delivery", "item2", "person1"))].toarray(), to_term)


def test_wh_observation_2x2(m22):
    """Asking the item: right with 0.8, the other item with 0.2; the terminal says none."""
    o = m22.pomdp.observation_probs[m22.ask("item")]
    s = m22.state_index(Request("delivery", "item2", "person1"))
    assert o[s, m22.value_observation("item", "item2")] == pytest.approx(0.8)
    assert o[s, m22.value_observation("item", "item1")] == pytest.approx(0.2)
    assert o[s].sum() == pytest.approx(1.0)
    assert o[m22.terminal, m22.none] == 1.0


def test_confirm_observation_2x2(m22):
    """Confirming person1: yes 0.8 / no 0.2 where the recipient is person1, yes 0.2 / no 0.8 elsewhere."""
    o = m22.pomdp.observation_probs[m22.confirm("recipient", "person1")]
    right = m22.state_index(Request("delivery", "item2", "person1"))
    wrong = m22.state_index(Request("delivery", "item2", "person2"))
    assert (o[right, m22.yes], o[right, m22.no]) == pytest.approx((0.8, 0.2))
    assert (o[wrong, m22.yes], o[wrong, m22.no]) == pytest.approx((0.2, 0.8))


def test_rewards_2x2(m22):
    """r^W = -1.5, r^C = -1.0, a report is +30 in its own state and -30 elsewhere, 0 in the terminal."""
    r = m22.pomdp.rewards
    s = m22.state_index(Request("delivery", "item1", "person2"))
    rep = m22.report(Request("delivery", "item1", "person2"))
    assert r[m22.ask("item"), s] == -1.5
    assert r[m22.confirm("item", "item1"), s] == -1.0
    assert r[rep, s] == 30.0
    assert r[rep, m22.state_index(Request("delivery", "item1", "person1"))] == -30.0
    assert np.all(r[:, m22.terminal] == 0.0)


def test_start_is_uniform_over_requests(m22):
    """The initial belief is uniform over the four requests, none on the terminal."""
    assert m22.pomdp.start.tolist() == [0.25, 0.25, 0.25, 0.25, 0.0]


def test_wh_accuracy_falls_with_domain_size():
    """p(n) = 0.8 up to 4 values, minus 0.02 per extra value, floor 0.5; wrong mass spread evenly."""
    p = load_params()
    assert [p.wh_accuracy_for(n) for n in (2, 4)] == [0.8, 0.8]
    assert p.wh_accuracy_for(5) == pytest.approx(0.78)
    assert p.wh_accuracy_for(10) == pytest.approx(0.68)
    assert p.wh_accuracy_for(30) == pytest.approx(0.5)
    m = build_dialog_model(synthetic_requests(5, 3))
    o = m.pomdp.observation_probs[m.ask("item")]
    s = m.state_index(Request("delivery", "item3", "person1"))
    assert o[s, m.value_observation("item", "item3")] == pytest.approx(0.78)
    assert o[s, m.value_observation("item", "item5")] == pytest.approx(0.22 / 4)


def test_power_law_wh_accuracy():
    """wh_accuracy_exponent 0.3: p(n) = 1 / n^0.3 (5 items: 0.6170), the rest of the mass spread evenly."""
    m = build_dialog_model(synthetic_requests(5, 3), {"wh_accuracy_exponent": 0.3})
    o = m.pomdp.observation_probs[m.ask("item")]
    s = m.state_index(Request("delivery", "item3", "person1"))
    assert o[s, m.value_observation("item", "item3")] == pytest.approx(0.6170339)
    assert o[s, m.value_observation("item", "item1")] == pytest.approx((1 - 0.6170339) / 4)
    # 3 people: 1 / 3^0.3 = 0.71922
    o = m.pomdp.observation_probs[m.ask("recipient"), s]
    assert o[m.value_observation("recipient", "person1")] == pytest.approx(0.7192230)


def test_knowledge_confirm_known_when_unknown():
    """confirm_yes_when_unknown 0: "is it person1?" is never a yes when the recipient is unknown, so a
    "no" weighs 1 / 0.8 for the unknown against a wrong known person; known states keep 0.8 / 0.2."""
    k = build_knowledge_model(synthetic_requests(2, 2), {"confirm_yes_when_unknown": 0.0})
    o = k.pomdp.observation_probs[k.confirm("recipient", "person1")]
    unknown = k.state_index(Request("delivery", "item1", UNKNOWN))
    right = k.state_index(Request("delivery", "item1", "person1"))
    wrong = k.state_index(Request("delivery", "item1", "person2"))
    assert (o[unknown, k.yes], o[unknown, k.no]) == (0.0, 1.0)
    assert o[right, k.yes] == pytest.approx(0.8) and o[wrong, k.yes] == pytest.approx(0.2)
    # confirming the unknown itself is unchanged
    o = k.pomdp.observation_probs[k.confirm("recipient", UNKNOWN)]
    assert o[unknown, k.yes] == pytest.approx(0.8) and o[right, k.yes] == pytest.approx(0.2)
    # the dialog track has no unknown states, so the parameter changes nothing there
    plain = build_dialog_model(synthetic_requests(2, 2))
    assert np.array_equal(build_dialog_model(synthetic_requests(2, 2), {"confirm_yes_when_unknown": 0.0}).pomdp.observation_probs,
                          plain.pomdp.observation_probs)


def test_guidance_item_question_mostly_none():
    """Asking for the item of a guidance request gives none with 0.8, each of 2 items with 0.1."""
    m = build_dialog_model(synthetic_requests(2, 2, ("delivery", "guidance")))
    s = m.state_index(Request("guidance", None, "person1"))
    o = m.pomdp.observation_probs[m.ask("item"), s]
    assert o[m.none] == pytest.approx(0.8)
    assert o[m.value_observation("item", "item1")] == pytest.approx(0.1)
    assert o[m.value_observation("item", "item2")] == pytest.approx(0.1)
    # confirming an item in a guidance state: the answer is no with 0.8
    c = m.pomdp.observation_probs[m.confirm("item", "item1"), s]
    assert c[m.no] == pytest.approx(0.8)


def test_state_order_does_not_depend_on_input_order():
    """Shuffled and duplicated requests give the same model (equal fingerprints)."""
    reqs = list(synthetic_requests(3, 2, ("delivery", "guidance")))
    shuffled = reqs * 2
    random.Random(4).shuffle(shuffled)
    assert build_dialog_model(reqs).pomdp.fingerprint() == build_dialog_model(shuffled).pomdp.fingerprint()


def test_knowledge_sizes_2x2():
    """S+ = 4 requests + 2 unknown-recipient + 2 unknown-item states + terminal; Z+ adds the two unknowns."""
    k = build_knowledge_model(synthetic_requests(2, 2))
    p = k.pomdp
    assert p.n_states == 9
    assert len(k.unknown_recipient_states) == 2 and len(k.unknown_item_states) == 2
    assert {k.request_of(int(s)) for s in k.unknown_item_states} == {
        Request("delivery", UNKNOWN, "person1"),
        Request("delivery", UNKNOWN, "person2"),
    }
    assert "item-UNKNOWN" in p.observations and "recipient-UNKNOWN" in p.observations
    # A+: asks (2) + confirms (3 items + 3 recipients) + one report per non-terminal state (8)
    assert p.n_actions == 2 + 6 + 8
    assert DialogAction("confirm", "item", UNKNOWN) in k.action_info


def test_knowledge_wh_about_unknown_recipient():
    """Asking the recipient when it is unknown: the unknown observation with p(3) = 0.8, each known person 0.1."""
    k = build_knowledge_model(synthetic_requests(2, 2))
    s = k.state_index(Request("delivery", "item1", UNKNOWN))
    o = k.pomdp.observation_probs[k.ask("recipient"), s]
    assert o[k.value_observation("recipient", UNKNOWN)] == pytest.approx(0.8)
    assert o[k.value_observation("recipient", "person1")] == pytest.approx(0.1)
    assert o[k.value_observation("recipient", "person2")] == pytest.approx(0.1)


def test_knowledge_unknown_accuracy_parameter():
    """With unknown_accuracy 0.9 the unknown observation has 0.9 and each known person 0.05."""
    k = build_knowledge_model(synthetic_requests(2, 2), {"unknown_accuracy": 0.9})
    s = k.state_index(Request("delivery", "item1", UNKNOWN))
    o = k.pomdp.observation_probs[k.ask("recipient"), s]
    assert o[k.value_observation("recipient", UNKNOWN)] == pytest.approx(0.9)
    assert o[k.value_observation("recipient", "person2")] == pytest.approx(0.05)
    # a known person is still answered with p(3) = 0.8
    s2 = k.state_index(Request("delivery", "item1", "person2"))
    assert k.pomdp.observation_probs[k.ask("recipient"), s2, k.value_observation("recipient", "person2")] == pytest.approx(0.8)


def test_knowledge_confirm_unknown():
    """Confirming the unknown item: yes with 0.8 in unknown-item states, 0.2 elsewhere."""
    k = build_knowledge_model(synthetic_requests(2, 2))
    o = k.pomdp.observation_probs[k.confirm("item", UNKNOWN)]
    for s in range(k.terminal):
        expected = 0.8 if s in set(k.unknown_item_states.tolist()) else 0.2
        assert o[s, k.yes] == pytest.approx(expected)


def test_knowledge_guidance_unknown_recipient_only():
    """Guidance has no item: it gets an unknown-recipient state but no unknown-item state."""
    k = build_knowledge_model(synthetic_requests(1, 1, ("delivery", "guidance")))
    reqs = set(k.requests)
    assert Request("guidance", None, UNKNOWN) in reqs
    assert not any(r.task == "guidance" and r.item == UNKNOWN for r in reqs)


def test_knowledge_both_unknown_state():
    """With both_unknown a task with items gets one (task, UNKNOWN, UNKNOWN) state, in both unknown
    sets (2x2: 4 + 2 + 2 + 1 live states, marginals 3/9 at the uniform belief); asking the item
    there observes the unknown item with p(3) = 0.8 (two known items plus the unknown), asking the
    recipient the unknown recipient with p(3) = 0.8. Without it (the paper's S+) there is none."""
    assert not any(
        r.item == UNKNOWN and r.recipient == UNKNOWN for r in build_knowledge_model(synthetic_requests(2, 2)).requests
    )
    k = build_knowledge_model(synthetic_requests(2, 2, ("delivery", "guidance")), both_unknown=True)
    both = [r for r in k.requests if r.item == UNKNOWN and r.recipient == UNKNOWN]
    assert both == [Request("delivery", UNKNOWN, UNKNOWN)]
    s = k.state_index(both[0])
    assert s in set(k.unknown_item_states.tolist()) and s in set(k.unknown_recipient_states.tolist())
    o = k.pomdp.observation_probs
    assert o[k.ask("item"), s, k.value_observation("item", UNKNOWN)] == pytest.approx(0.8)
    assert o[k.ask("recipient"), s, k.value_observation("recipient", UNKNOWN)] == pytest.approx(0.8)
    k2 = build_knowledge_model(synthetic_requests(2, 2), both_unknown=True)
    b = k2.uniform_belief()
    assert k2.pomdp.n_states == 10
    assert k2.unknown_item_marginal(b) == pytest.approx(3 / 9) and k2.unknown_recipient_marginal(b) == pytest.approx(3 / 9)


def test_knowledge_to_dialog_mapping_and_marginals():
    """Known states map to the dialog model's states, unknown ones to -1; marginals sum the unknown states."""
    reqs = synthetic_requests(2, 2)
    k = build_knowledge_model(reqs)
    d = build_dialog_model(reqs)
    for s, r in enumerate(k.requests):
        t = int(k.dialog_state_of[s])
        if UNKNOWN in (r.item, r.recipient):
            assert t == -1
        else:
            assert d.requests[t] == r
    assert k.dialog_state_of[k.terminal] == d.terminal
    b = k.uniform_belief()
    assert k.unknown_item_marginal(b) == pytest.approx(2 / 8)
    assert k.unknown_recipient_marginal(b) == pytest.approx(2 / 8)


def test_transfer_belief_after_adding_recipient():
    """Mass on <delivery, item1, UNKNOWN> moves to the new person; unknown-item mass is dropped, rest renormalised."""
    k = build_knowledge_model(synthetic_requests(1, 1))
    d = build_dialog_model(list(synthetic_requests(1, 1)) + [Request("delivery", "item1", "dennis")])
    b = np.zeros(k.pomdp.n_states)
    b[k.state_index(Request("delivery", "item1", UNKNOWN))] = 0.6
    b[k.state_index(Request("delivery", "item1", "person1"))] = 0.2
    b[k.state_index(Request("delivery", UNKNOWN, "person1"))] = 0.2
    out = transfer_belief(b, k, d, new_recipient="dennis")
    assert out[d.state_index(Request("delivery", "item1", "dennis"))] == pytest.approx(0.75)
    assert out[d.state_index(Request("delivery", "item1", "person1"))] == pytest.approx(0.25)


def test_params_overrides_and_workspace(tmp_path):
    """A workspace dialog.yaml overrides the shipped values and a dict overrides both."""
    (tmp_path / "dialog.yaml").write_text("pomdp:\n  discount: 0.9\n  reward_wh: -2\nmanager: {h: 1}\n")
    p = load_params(workspace=tmp_path)
    assert (p.discount, p.reward_wh, p.reward_confirm) == (0.9, -2.0, -1.0)
    assert load_params({"discount": 0.5}, workspace=tmp_path).discount == 0.5
    m = build_dialog_model(synthetic_requests(2, 2), {"reward_correct_report": 10})
    assert m.pomdp.rewards.max() == 10.0


@pytest.mark.parametrize(
    ("overrides", "fragment"),
    [
        ({"discont": 0.9}, "unknown parameter 'discont'"),
        ({"discount": 1.5}, "discount must be in (0, 1]"),
        ({"yes_no_accuracy": -0.1}, "yes_no_accuracy must be a probability"),
        ({"reward_wh": "high"}, "must be a number"),
        ({"wh_accuracy_min": 0.9}, "must not exceed wh_accuracy"),
        ({"wh_reference_size": 2.5}, "must be an integer"),
    ],
)
def test_params_errors(overrides, fragment):
    """Each bad parameter is refused with a message naming it."""
    with pytest.raises(ModelParamsError, match=None) as info:
        load_params(overrides)
    assert fragment in str(info.value)


def test_workspace_yaml_syntax_error(tmp_path):
    """A broken workspace dialog.yaml is reported with its path and line."""
    (tmp_path / "dialog.yaml").write_text("pomdp:\n  discount: [0.9\n")
    with pytest.raises(ModelParamsError) as info:
        load_params(workspace=tmp_path)
    assert str(tmp_path / "dialog.yaml") + ":" in str(info.value)


def _naive_observation(model, action, request, p):
    """The observation distribution of the README's rules, written cell by cell (an independent oracle)."""
    out = {}
    if request is None or action.kind == "report":
        return {"none": 1.0}
    if action.kind == "confirm":
        truth = getattr(request, action.slot)
        true = truth == action.value
        q = p.yes_no_accuracy
        yes = q if true else 1 - q
        if truth == UNKNOWN and action.value != UNKNOWN and p.confirm_yes_when_unknown is not None:
            yes = p.confirm_yes_when_unknown
        return {"yes": yes, "no": 1 - yes}
    values = model.slot_values[action.slot]
    n = len(values)
    truth = getattr(request, action.slot)
    if truth is None:
        out["none"] = p.none_when_absent
        for v in values:
            out[f"{action.slot}-{v}"] = (1 - p.none_when_absent) / n
        return out
    acc = n ** -p.wh_accuracy_exponent if p.wh_accuracy_exponent is not None else p.wh_accuracy_for(n)
    if truth == UNKNOWN and p.unknown_accuracy is not None:
        acc = p.unknown_accuracy
    for v in values:
        out[f"{action.slot}-{v}"] = acc if v == truth else (1 - acc) / (n - 1)
    return out


@pytest.mark.parametrize("knowledge", [False, True])
@pytest.mark.parametrize(
    "overrides",
    [
        {},
        {"unknown_accuracy": 0.9, "yes_no_accuracy": 0.7, "none_when_absent": 0.6},
        {"wh_accuracy_exponent": 0.3, "confirm_yes_when_unknown": 0.0},  # the authors' public simulator
    ],
)
def test_matrices_match_cell_by_cell_rules(knowledge, overrides):
    """Every O, T and R cell of a mixed delivery/guidance 3x5 domain equals the rules applied one cell at a time."""
    reqs = synthetic_requests(3, 5, ("delivery", "guidance"))
    model = (build_knowledge_model if knowledge else build_dialog_model)(reqs, overrides)
    p = load_params(overrides)
    pomdp = model.pomdp
    z_index = {name: i for i, name in enumerate(pomdp.observations)}
    for a, action in enumerate(model.action_info):
        t = pomdp.transitions[a].toarray()
        for s in range(pomdp.n_states):
            request = model.request_of(s)
            expected = np.zeros(pomdp.n_observations)
            for name, prob in _naive_observation(model, action, request, p).items():
                expected[z_index[name]] = prob
            np.testing.assert_allclose(pomdp.observation_probs[a, s], expected, atol=1e-11)
            goes_to = model.terminal if action.kind == "report" or request is None else s
            assert t[s, goes_to] == 1.0
            if request is None:
                reward = 0.0
            elif action.kind == "report":
                reward = 30.0 if action.request == request else -30.0
            else:
                reward = -1.5 if action.kind == "ask" else -1.0
            assert pomdp.rewards[a, s] == reward
