"""The likelihood floor and the belief mix: no answer drives a request to probability zero.

Every expected number is worked out by hand in the test's docstring.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from dialog.manager import (
    Augment,
    DialogManager,
    ManagerParams,
    Observation,
    TriggerState,
    ef_test,
    report_policy,
)
from dialog.model import DialogObservation, build_dialog_model, build_knowledge_model
from dialog.pomdp.belief import BeliefError, update
from dialog.pomdp.problem import POMDP
from kb.request import Request


def three_states() -> POMDP:
    """States s0, s1 and the terminal T; one action that keeps the state; O(z | s):
    s0 [1.0, 0.0], s1 [0.5, 0.5], T [0.0, 1.0]."""
    return POMDP(
        ("s0", "s1", "T"), ("a",), ("z0", "z1"), (sp.csr_array(np.eye(3)),),
        np.array([[[1.0, 0.0], [0.5, 0.5], [0.0, 1.0]]]), np.zeros((1, 3)), 0.95, np.array([0.5, 0.5, 0.0]),
        terminal=(2,),
    )


def test_the_exact_update_rules_a_state_out() -> None:
    """Without a floor, z1 (impossible at s0) leaves all mass on s1: 0.5·0 : 0.5·0.5 = 0 : 1."""
    assert update(three_states(), np.array([0.5, 0.5, 0.0]), 0, 1).tolist() == [0.0, 1.0, 0.0]


def test_the_floor_keeps_the_state_possible() -> None:
    """Floor 0.1: O(z1 | s0) = max(0, 0.1) = 0.1, so b' ∝ 0.5·0.1 : 0.5·0.5 = 1 : 5 = 1/6 : 5/6."""
    out = update(three_states(), np.array([0.5, 0.5, 0.0]), 0, 1, floor=0.1)
    assert out == pytest.approx([1 / 6, 5 / 6, 0.0])


def test_the_floor_is_tempered_with_the_weight() -> None:
    """Floor 0.1 at weight 2: 0.1² : 0.5² = 0.01 : 0.25, i.e. 1/26 : 25/26."""
    out = update(three_states(), np.array([0.5, 0.5, 0.0]), 0, 1, weight=2.0, floor=0.1)
    assert out == pytest.approx([1 / 26, 25 / 26, 0.0])


def test_the_floor_leaves_likelihoods_above_it_and_the_terminal_alone() -> None:
    """z0 from [0.25, 0.25, 0.5] with floor 0.1: s0 1.0 and s1 0.5 are above the floor, the terminal keeps
    O(z0 | T) = 0: 0.25 : 0.125 : 0 = 2/3 : 1/3 : 0."""
    out = update(three_states(), np.array([0.25, 0.25, 0.5]), 0, 0, floor=0.1)
    assert out == pytest.approx([2 / 3, 1 / 3, 0.0])


def test_an_observation_impossible_everywhere_is_still_refused() -> None:
    """z1 from the belief [1, 0, 0]: O(z1 | s0) = 0 at the only state with mass; a floor does not make
    it evidence (it says nothing about which state is true)."""
    with pytest.raises(BeliefError, match="zero likelihood"):
        update(three_states(), np.array([1.0, 0.0, 0.0]), 0, 1, floor=0.1)


@pytest.mark.parametrize("floor", [-0.1, 1.0, 2.0])
def test_a_floor_outside_zero_one_is_refused(floor: float) -> None:
    with pytest.raises(BeliefError, match="floor must be in"):
        update(three_states(), np.array([0.5, 0.5, 0.0]), 0, 0, floor=floor)


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"likelihood_floor": -0.01}, "likelihood_floor must be in [0, 1)"),
        ({"likelihood_floor": 1.0}, "likelihood_floor must be in [0, 1)"),
        ({"belief_mix": -0.5}, "belief_mix must be in [0, 1)"),
        ({"belief_mix": 1.0}, "belief_mix must be in [0, 1)"),
    ],
)
def test_bad_manager_values_are_refused(values: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError) as info:
        ManagerParams(**values)
    assert message in str(info.value)


# --------------------------------------------------------------------------- the manager

REQUESTS = (
    Request("delivery", "coffee", "alice"),
    Request("delivery", "tea", "alice"),
    Request("navigation", None, "alice"),
)


def manager(**params: float | bool) -> DialogManager:
    """Two deliveries and a navigation, one recipient: the task (2 values) and the item (2 values) are
    asked. The shipped model: a wh-answer is right with 0.8 (0.2 for the other value of a 2-value
    slot); to the item question a request without an item answers "none" with 0.8, and a request
    with an item never does (likelihood 0)."""
    dialog = build_dialog_model(REQUESTS)
    knowledge = build_knowledge_model(REQUESTS)
    values = {"tau_b": 1.0, "ef_threshold": 1000, **params}
    return DialogManager(dialog, knowledge, report_policy(dialog), ManagerParams(**values))


def answer(m: DialogManager, slot: str, value: str | None) -> Observation:
    d = m.dialog
    z = d.none if value is None else d.value_observation(slot, value)
    return Observation(d.ask(slot), z)


def task_marginal(m: DialogManager) -> float:
    return m.dialog.marginal(m.belief, "task")["delivery"]


def test_without_a_floor_none_to_the_item_question_is_a_trap() -> None:
    """"none" to "What item should I bring?" rules out both deliveries (likelihood 0), and no number of
    "a delivery" answers brings them back: the delivery share stays exactly 0."""
    m = manager()
    m.observe([answer(m, "item", None)])
    for _ in range(3):
        m.observe([answer(m, "task", "delivery")])
    assert task_marginal(m) == 0.0


def test_with_a_floor_three_delivery_answers_bring_it_back() -> None:
    """Floor 0.05, from the uniform 1/3 each: "none" gives 0.05 : 0.05 : 0.8, i.e. 1/18, 1/18, 16/18.
    Each "a delivery" multiplies by 0.8 : 0.8 : 0.2: after one 0.8 : 0.8 : 3.2 (delivery 1/3), after two
    0.64 each (delivery 2/3), after three 0.512 : 0.512 : 0.128, delivery 1.024 / 1.152 = 8/9."""
    m = manager(likelihood_floor=0.05)
    m.observe([answer(m, "item", None)])
    assert m.belief[:3] == pytest.approx([1 / 18, 1 / 18, 16 / 18])
    expected = [1 / 3, 2 / 3, 8 / 9]
    for share in expected:
        m.observe([answer(m, "task", "delivery")])
        assert task_marginal(m) == pytest.approx(share)


def test_the_floor_reaches_the_knowledge_track() -> None:
    """b+ gets the same floor: after "none" to the item question (a confirming question's observation is
    not needed: ``update_plus_on_wh``), no live S+ state is at 0."""
    m = manager(likelihood_floor=0.05, update_plus_on_wh=True)
    m.observe([answer(m, "item", None)])
    live = np.arange(m.knowledge.pomdp.n_states) != m.knowledge.terminal
    assert np.all(m.belief_plus[live] > 0.0)
    exact = manager(update_plus_on_wh=True)
    exact.observe([answer(exact, "item", None)])
    assert np.any(exact.belief_plus[live] == 0.0)


def test_the_belief_mix() -> None:
    """Mix 0.1: "coffee" from the uniform gives likelihoods 0.8 (coffee), 0.2 (tea) and, for the navigation
    that has no item, (1 − 0.8) / 2 values = 0.1: so 8/11, 2/11, 1/11; then 0.9 · that + 0.1 · 1/3:
    0.6879, 0.1970, 0.1152."""
    m = manager(belief_mix=0.1)
    m.observe([answer(m, "item", "coffee")])
    posterior = np.array([8, 2, 1]) / 11
    assert m.belief[:3] == pytest.approx(0.9 * posterior + 0.1 / 3)
    assert m.belief[:3] == pytest.approx([0.6879, 0.1970, 0.1152], abs=1e-4)


def test_an_observation_with_no_belief_update_does_not_mix() -> None:
    """An answer that only carries knowledge-track evidence (weight 0) leaves b exactly as it was."""
    m = manager(belief_mix=0.1)
    m.observe([answer(m, "item", "coffee")])
    before = m.belief.copy()
    unknown = m.knowledge.observation_index(DialogObservation("value", "item", "UNKNOWN"))
    m.observe([Observation(m.dialog.ask("item"), m.dialog.none, plus_observation=unknown, weight=0.0)])
    assert np.array_equal(m.belief, before)


# --------------------------------------------------------------------------- a name the person cannot give


def all_on_unknown_recipient(m: DialogManager) -> None:
    m.belief_plus = np.zeros_like(m.belief_plus)
    m.belief_plus[m.knowledge.unknown_recipient_states[0]] = 1.0


def test_a_plain_dismissal_only_drops_the_mass() -> None:
    """dismiss("recipient"): when b+ puts all its mass on an unknown recipient again, the marginal test
    (τ_b = 0.5) asks for a name again."""
    m = manager(tau_b=0.5)
    m.dismiss("recipient")
    assert m.trigger_state().has_unknown_recipient
    all_on_unknown_recipient(m)
    assert m.decide() == Augment("recipient", "marginal")


def test_a_final_dismissal_stops_asking_for_that_kind() -> None:
    """dismiss("recipient", final=True): the trigger sees no unknown recipient for the rest of the
    dialog, even when b+ puts all its mass there again; items can still be added."""
    m = manager(tau_b=0.5)
    m.dismiss("recipient", final=True)
    state = m.trigger_state()
    assert not state.has_unknown_recipient and state.has_unknown_item
    all_on_unknown_recipient(m)
    assert not isinstance(m.decide(), Augment)
    assert m.given_up == frozenset({"recipient"})


def test_resume_undoes_a_final_dismissal() -> None:
    """resume("recipient") (the person types a name after all): the marginal test asks for it again."""
    m = manager(tau_b=0.5)
    m.dismiss("recipient", final=True)
    m.resume("recipient")
    all_on_unknown_recipient(m)
    assert m.given_up == frozenset() and m.decide() == Augment("recipient", "marginal")


def test_the_ef_test_adds_nothing_when_no_kind_can_be_added() -> None:
    """δ above Δ with neither kind addable: no augmentation (the paper's domains always have both)."""
    base = dict(unknown_item=0.0, unknown_recipient=0.0, ef_count=9, tau_b=0.7, ef_threshold=4, turn=5, augmentations=0)
    assert ef_test(TriggerState(**base, has_unknown_item=False, has_unknown_recipient=False)) is None
    assert ef_test(TriggerState(**base)) is not None


# --------------------------------------------------------------------------- the shipped values


def test_the_paper_profile_keeps_the_exact_update() -> None:
    """The experiments' ``paper`` profile (and ``ManagerParams()``) update exactly: floor and mix 0."""
    from dialog.experiments.profiles import get_profile

    for params in (get_profile("paper").manager, ManagerParams()):
        assert params.likelihood_floor == 0.0 and params.belief_mix == 0.0


def test_the_agent_values_do_what_agent_yaml_says() -> None:
    """agent.yaml's floor is below every non-zero likelihood of the default domain's two models (so only
    impossible answers change), and its mix keeps a request at ε/|requests| while three typed answers
    of the whole request multiply its odds by at least ((p/q)^w)^3 for the least accurate slot: the
    product is above 1, so they make it the most likely whatever came before."""
    from dialog.agent import load_agent_params
    from kb import KnowledgeBase

    from dialog.model import load_params

    p = load_agent_params()
    m = p.manager
    requests = KnowledgeBase.in_memory().requests()
    for fitted in (False, True):  # the guessed noise model and the fitted one the agent uses
        params = load_params(fitted=fitted)
        dialog, knowledge = build_dialog_model(requests, params), build_knowledge_model(requests, params)
        for model in (dialog, knowledge):
            o = model.pomdp.observation_probs
            assert 0.0 < m.likelihood_floor < o[o > 0.0].min(), fitted
    dialog = build_dialog_model(requests)  # the guessed model's least accurate slot bounds the mix
    gains = []
    for slot, values in dialog.slot_values.items():
        right = dialog.params.wh_accuracy_for(len(values))
        wrong = (1.0 - right) / (len(values) - 1)
        gains.append((right / wrong) ** (3 * p.typed_weight))
    assert m.belief_mix / len(dialog.requests) * min(gains) > 1.0
