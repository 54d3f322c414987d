"""Issue 15: dialog models too large for dense arrays (dialog.model.ImplicitDialogPOMDP) and the summary
policy bound to them (dialog.summary.BoundSummaryPolicy), run by the one Algorithm 1 manager."""

from __future__ import annotations

import numpy as np
import pytest

from dialog.manager import Ask, DialogManager, ManagerParams, Observation, Report, Reword
from dialog.model import ImplicitDialogPOMDP, build_dialog_model, build_knowledge_model, synthetic_requests
from dialog.pomdp import POMDPError
from dialog.pomdp.belief import update
from dialog.summary import summary_policy
from kb.request import Request

# Several tasks, an item-less task, a room as recipient: the shapes of the shipped domain.
MIXED = (
    *synthetic_requests(3, 4),
    Request("guidance", None, "person1"),
    Request("guidance", None, "person3"),
    Request("navigation", None, "room1"),
    Request("delivery", "item1", "room1"),
)
PARAMS = (None, {"confirm_yes_when_unknown": 0.0, "unknown_accuracy": 0.6}, {"none_when_absent": 0.3, "yes_no_accuracy": 0.7},
          {"slot_noise": [{"slot": "item", "right": 0.9, "unknown_when_known": 0.02, "unknown_when_unknown": 0.85},
                          {"slot": "recipient", "right": 0.7, "unknown_when_known": 0.1, "unknown_when_unknown": None}]})


def _pairs():
    for params in PARAMS:
        yield build_dialog_model(MIXED, params, implicit=False), build_dialog_model(MIXED, params, implicit=True)
        yield (build_knowledge_model(MIXED, params, both_unknown=True, implicit=False),
               build_knowledge_model(MIXED, params, both_unknown=True, implicit=True))


@pytest.mark.parametrize("index", range(2 * len(PARAMS)))
def test_every_cell_is_the_dense_models(index):
    dense, implicit = list(_pairs())[index]
    assert isinstance(implicit.pomdp, ImplicitDialogPOMDP)
    p, q = dense.pomdp, implicit.pomdp
    assert (p.states, p.actions, p.observations) == (q.states, q.actions, q.observations)
    assert np.array_equal(p.start, q.start) and p.terminal == q.terminal and p.discount == q.discount
    for a in range(p.n_actions):
        cols, block = q.observation_block(a)
        full = np.zeros((p.n_states, p.n_observations))
        full[:, cols] = block
        assert np.array_equal(full, p.observation_probs[a]), p.actions[a]
        # the block leaves out only observations the action never gives
        assert not p.observation_probs[a][:, np.setdiff1d(np.arange(p.n_observations), cols)].any()
        for z in range(p.n_observations):
            assert np.array_equal(q.likelihood(a, z), p.likelihood(a, z)), (p.actions[a], p.observations[z])
        for state in range(p.n_states):
            cols, row = q.observation_row(a, state)
            full_row = np.zeros(p.n_observations)
            full_row[cols] = row
            assert np.array_equal(full_row, p.observation_probs[a, state]), (p.actions[a], p.states[state])
        assert (q.transitions[a] != p.transitions[a]).nnz == 0
    assert np.array_equal(q.reward_rows(np.arange(p.n_actions)), p.rewards)


def test_hand_worked_cells():
    # delivery x {item1, item2} x {person1, person2, person3}: wh-accuracy p(3) = 0.8, yes/no 0.8
    m = build_dialog_model(synthetic_requests(2, 3), implicit=True)
    pomdp = m.pomdp
    s = m.state_index(Request("delivery", "item2", "person3"))
    ask = m.ask("recipient")
    assert pomdp.likelihood(ask, m.value_observation("recipient", "person3"))[s] == pytest.approx(0.8)
    assert pomdp.likelihood(ask, m.value_observation("recipient", "person1"))[s] == pytest.approx(0.1)
    assert pomdp.likelihood(ask, m.yes)[s] == 0.0
    conf = m.confirm("item", "item1")
    assert pomdp.likelihood(conf, m.no)[s] == pytest.approx(0.8)
    assert pomdp.likelihood(conf, m.none)[m.terminal] == 1.0
    rewards = pomdp.reward_rows([m.report(Request("delivery", "item2", "person3")), ask])
    assert rewards[0, s] == m.params.reward_correct_report and rewards[0, 0] == m.params.reward_wrong_report
    assert rewards[1, s] == m.params.reward_wh and rewards[:, m.terminal].tolist() == [0.0, 0.0]
    # Bayes by hand: uniform over 6, "person3" heard: 0.8 on the 2 person3 states, 0.1 on the other 4
    b = update(pomdp, m.uniform_belief(), ask, m.value_observation("recipient", "person3"))
    assert b[s] == pytest.approx(0.8 / (2 * 0.8 + 4 * 0.1))


def test_no_dense_arrays_and_a_clear_error():
    m = build_dialog_model(synthetic_requests(50, 200))  # too large for dense arrays: implicit by itself
    assert isinstance(m.pomdp, ImplicitDialogPOMDP) and m.pomdp.n_states == 10_001
    with pytest.raises(POMDPError, match="implicit"):
        m.pomdp.observation_probs
    with pytest.raises(ValueError, match="too large"):
        build_dialog_model(synthetic_requests(50, 200), implicit=False)


def test_bound_summary_values_are_the_summary_values_times_the_mass():
    m = build_dialog_model(synthetic_requests(4, 5))
    policy = summary_policy(m)
    bound = policy.bind(m)
    rng = np.random.default_rng(3)
    beliefs = rng.dirichlet(np.ones(m.pomdp.n_states - 1) * 0.3, size=5)
    columns = np.vstack([beliefs.T, np.zeros((1, 5))]) * np.array([1.0, 0.5, 0.25, 2.0, 0.1])
    best, report = bound.successor_values(columns)
    for c in range(5):
        b = columns[:, c] / columns[:, c].sum()
        marginals = {s: np.array(list(m.marginal(b, s).values())) for s in policy.slots}
        mass = columns[:, c].sum()
        assert best[c] == pytest.approx(mass * policy.value(marginals))
        assert report[c] == pytest.approx(mass * policy.q[policy.state(marginals)][-1])
    terminal = np.zeros((m.pomdp.n_states, 1))
    terminal[m.terminal] = 1.0
    assert bound.successor_values(terminal)[0].tolist() == [0.0]  # after a report nothing more is worth anything


@pytest.mark.parametrize("dont_know_first", [False, True])
def test_algorithm_1_at_50x200_reports_the_request_told(dont_know_first):
    reqs = synthetic_requests(50, 200)
    d = build_dialog_model(reqs)
    k = build_knowledge_model(reqs, both_unknown=True)
    goal = Request("delivery", "item7", "person35")
    manager = DialogManager(d, k, summary_policy(d).bind(d), ManagerParams(lookahead=True))
    assert isinstance(manager.decide(), (Ask, Reword))
    manager.observe([Observation(d.ask("item"), d.value_observation("item", "item7")),
                     Observation(d.ask("recipient"), d.value_observation("recipient", "person35"))])
    if dont_know_first:
        # "i don't know" to the first question: the next is another question, chosen by the one-step
        # lookahead on the summary values (successor_values), never a report in its place
        first = manager.decide()
        assert isinstance(first, Ask)
        manager.observe([], answered=False)
        second = manager.decide()
        assert isinstance(second, Ask) and second.action != first.action
        value = getattr(goal, second.slot)
        z = d.value_observation(second.slot, value) if second.kind == "ask" else (d.yes if second.value == value else d.no)
        manager.observe([Observation(second.action, z)])
    for _ in range(20):
        decision = manager.decide()
        if isinstance(decision, Report):
            break
        assert isinstance(decision, Ask)
        value = getattr(goal, decision.slot)
        z = d.value_observation(decision.slot, value) if decision.kind == "ask" else (d.yes if decision.value == value else d.no)
        manager.observe([Observation(decision.action, z)])
    assert isinstance(decision, Report) and decision.request == goal


def test_the_entropy_cap_keeps_the_first_reword_in_a_building():
    """h = 0.40358 · 50 + 0.771449 = 20.95 nats at 50 items, above H(uniform) = ln 10,000 = 9.21: no reword
    ever. With entropy_cap 0.9, h = 0.9 · ln 10,000 = 8.29 < 9.21, so the first turn asks for the request."""
    reqs = synthetic_requests(50, 200)
    d = build_dialog_model(reqs)
    k = build_knowledge_model(reqs, both_unknown=True)
    policy = summary_policy(d).bind(d)
    plain = DialogManager(d, k, policy, ManagerParams())
    assert plain.entropy_threshold == pytest.approx(0.40358 * 50 + 0.771449)
    assert isinstance(plain.decide(), Ask)
    capped = DialogManager(d, k, policy, ManagerParams(entropy_cap=0.9))
    assert capped.entropy_threshold == pytest.approx(0.9 * np.log(10_000))
    assert capped.decide() == Reword(first=True)
    # at the paper's 4 x 4 the formula (2.386) is below the cap (0.9 · ln 16 = 2.495): unchanged
    small = build_dialog_model(synthetic_requests(4, 4))
    m = DialogManager(small, build_knowledge_model(synthetic_requests(4, 4)), summary_policy(small).bind(small),
                      ManagerParams(entropy_cap=0.9))
    assert m.entropy_threshold == pytest.approx(2.386, abs=1e-3)
