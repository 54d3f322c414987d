"""Algorithm 1 (the dual-track manager) on small hand-computable models."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest

from dialog.manager import (
    Ask,
    Augment,
    DialogManager,
    ManagerError,
    ManagerParams,
    Observation,
    Report,
    Reword,
    Stop,
    TriggerState,
    dual_track,
    ef_test,
    ef_threshold,
    entropy_threshold,
    marginal_test,
    never,
    tau_b,
)
from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
from dialog.pomdp.policy import AlphaVectorPolicy
from kb.request import Request


def constant_policy(model, action: int) -> AlphaVectorPolicy:
    """A policy that always takes ``action``."""
    return AlphaVectorPolicy(np.zeros((1, model.pomdp.n_states)), np.array([action]), model.pomdp.n_actions)


def two_items():
    """1 task, 2 items, 1 recipient: states (item1), (item2), terminal; only the item is asked."""
    requests = synthetic_requests(2, 1)
    return build_dialog_model(requests), build_knowledge_model(requests)


def quiet(**kw) -> ManagerParams:
    """Parameters that never augment unless a test says so (τ_b(3) < 0 would fire at once)."""
    base = dict(tau_b=1.0, ef_threshold=1000)
    base.update(kw)
    return ManagerParams(**base)


def state(**kw) -> TriggerState:
    base = dict(unknown_item=0.0, unknown_recipient=0.0, ef_count=0, tau_b=0.732, ef_threshold=4, turn=0, augmentations=0)
    base.update(kw)
    return TriggerState(**base)


@pytest.mark.parametrize(
    ("size", "expected"),
    [
        # n = floor(sqrt(|KB|)); tau = 1/(1+e^-n) - 1/n, computed by hand:
        (17, 1 / (1 + math.exp(-4)) - 0.25),  # 0.98201 - 0.25 = 0.73201
        (26, 1 / (1 + math.exp(-5)) - 0.2),  # 0.99331 - 0.2 = 0.79331
        (37, 1 / (1 + math.exp(-6)) - 1 / 6),  # 0.99753 - 0.16667 = 0.83086
    ],
)
def test_tau_b_paper_formula(size: int, expected: float) -> None:
    """τ_b follows the paper's formula at the three simulated sizes."""
    assert tau_b(size) == pytest.approx(expected, abs=1e-12)
    assert tau_b(size) == pytest.approx({17: 0.73201, 26: 0.79331, 37: 0.83086}[size], abs=1e-5)


def test_delta_paper_formula() -> None:
    """Δ(|KB|) = ⌊√|KB|⌋: 4, 5, 6 at 17, 26, 37; 1 at 3; 5 at 35 (just below 36)."""
    assert [ef_threshold(n) for n in (17, 26, 37, 3, 35, 36)] == [4, 5, 6, 1, 5, 6]


def test_entropy_threshold_authors_fit() -> None:
    """h = 0.40358·|items| + 0.771449 (the authors' simulator): 2.386 at 4 items, 2.789 at 5."""
    assert entropy_threshold(4) == pytest.approx(2.386, abs=1e-3)
    assert entropy_threshold(5) == pytest.approx(2.789349, abs=1e-6)


def test_manager_uses_state_count_as_kb_size() -> None:
    """|KB| is the dialog track's state count: 4 x 4 -> 17 states, τ_b(17), Δ = 4."""
    requests = synthetic_requests(4, 4)
    d, k = build_dialog_model(requests), build_knowledge_model(requests)
    m = DialogManager(d, k, constant_policy(d, 0))
    assert m.kb_size == 17
    assert m.ef_threshold == 4
    assert m.tau_b == pytest.approx(0.73201, abs=1e-5)


def test_overrides_replace_formulas() -> None:
    """τ_b, Δ, h and |KB| given in ManagerParams win over the formulas."""
    d, k = two_items()
    m = DialogManager(d, k, constant_policy(d, 0), ManagerParams(tau_b=0.5, ef_threshold=9, entropy_threshold=0.1))
    assert (m.tau_b, m.ef_threshold, m.entropy_threshold) == (0.5, 9, 0.1)
    m2 = DialogManager(d, k, constant_policy(d, 0), ManagerParams(kb_size=37))
    assert (m2.ef_threshold, round(m2.tau_b, 5)) == (6, 0.83086)


def test_beliefs_start_uniform() -> None:
    """b and b+ start uniform over their non-terminal states (2 and 4 states here)."""
    d, k = two_items()
    m = DialogManager(d, k, constant_policy(d, 0))
    assert m.belief.tolist() == [0.5, 0.5, 0.0]
    # S+: (item1, p1), (item2, p1), (item1, UNK), (item2, UNK), (UNK, p1) and the terminal.
    live = k.pomdp.n_states - 1
    assert live == 5
    assert m.belief_plus[:-1].tolist() == [1 / live] * live
    assert m.belief_plus[-1] == 0.0


def test_reword_when_entropy_above_h() -> None:
    """Uniform over 2 states has H = ln 2 = 0.693 > h = 0.6: Reword (first); after one item
    observation (b = 0.8/0.2, H = 0.5004) the policy acts."""
    d, k = two_items()
    ask = d.ask("item")
    m = DialogManager(d, k, constant_policy(d, ask), quiet(entropy_threshold=0.6))
    assert m.decide() == Reword(first=True)
    m.observe([Observation(ask, d.value_observation("item", "item1"))])
    assert m.belief[:2] == pytest.approx([0.8, 0.2])
    assert m.entropy == pytest.approx(-(0.8 * math.log(0.8) + 0.2 * math.log(0.2)))
    assert m.decide() == Ask(ask, "ask", "item")


def test_later_reword_is_not_first() -> None:
    """A Reword after the first turn is the 'please reword' one."""
    d, k = two_items()
    ask = d.ask("item")
    m = DialogManager(d, k, constant_policy(d, ask), quiet(entropy_threshold=0.6))
    m.decide()
    m.observe([])  # nothing heard: b stays uniform, so the policy asks next (no reword loop)
    assert m.decide() == Ask(ask, "ask", "item")
    m.observe([])  # the question told nothing either: H(b) = ln 2 is still above h
    assert m.decide() == Reword(first=False)


def test_a_reword_that_told_nothing_is_not_asked_again_at_once() -> None:
    """Algorithm 1 rewords while H(b) > h; an answer that leaves b as it was (an unknown name leaves
    its slot open: no observation) would make that a loop. After such a reword the policy acts;
    after one that lowered H(b), though not below h, the robot may reword again. With O = 0.8 / 0.2 at
    weight 0.5: b ∝ 0.5·sqrt(0.8) : 0.5·sqrt(0.2) = 2 : 1."""
    d, k = two_items()
    ask = d.ask("item")
    m = DialogManager(d, k, constant_policy(d, ask), quiet(entropy_threshold=0.6))
    assert m.decide() == Reword(first=True)
    m.observe([])
    assert m.decide() == Ask(ask, "ask", "item")
    # a reword whose answer did lower H(b) (0.5 weight: b = 0.667/0.333, H = 0.6365 > 0.6) may come again
    m2 = DialogManager(d, k, constant_policy(d, ask), quiet(entropy_threshold=0.6))
    assert m2.decide() == Reword(first=True)
    m2.observe([Observation(ask, d.value_observation("item", "item1"), weight=0.5)])
    assert m2.entropy == pytest.approx(-(2 / 3 * math.log(2 / 3) + 1 / 3 * math.log(1 / 3)))
    assert m2.decide() == Reword(first=False)


def test_ef_count_hand_computed() -> None:
    """Entropies ln2 -> 0.500 -> ln2 -> 0.500 -> 0.500: the queue turns after the second and
    third answers (middle is min, then max), so δ goes 0, 0, 1, 2, 2 — counted at the next
    decide, as Algorithm 1 tests f(b) at the start of an iteration."""
    d, k = two_items()
    ask = d.ask("item")
    z1, z2 = d.value_observation("item", "item1"), d.value_observation("item", "item2")
    m = DialogManager(d, k, constant_policy(d, ask), quiet(entropy_threshold=10.0))
    counts = []
    m.decide()
    for z in (z1, z2, z1, z1):
        m.observe([Observation(ask, z)])
        assert m.ef_count == (counts[-1] if counts else 0)  # observe never counts
        m.decide()
        counts.append(m.ef_count)
    # queue after each answer: [l,l,a] [l,a,l] [a,l,a] [l,a,b] with l = ln 2, a = 0.5004, b < a
    assert counts == [0, 1, 2, 2]


def test_ef_count_triggers_augmentation_above_delta() -> None:
    """δ > Δ (strictly) adds the more likely unknown kind; δ = Δ does not."""
    d, k = two_items()
    ask = d.ask("item")
    z1, z2 = d.value_observation("item", "item1"), d.value_observation("item", "item2")
    m = DialogManager(d, k, constant_policy(d, ask), ManagerParams(entropy_threshold=10.0, ef_threshold=1, tau_b=0.99))
    m.decide()
    m.observe([Observation(ask, z1)])
    m.decide()
    m.observe([Observation(ask, z2)])
    assert isinstance(m.decide(), Ask)  # δ becomes 1 here, after the trigger ran with δ = 0
    m.observe([Observation(ask, z1)])
    assert isinstance(m.decide(), Ask)  # trigger saw δ = 1 = Δ: no; then δ = 2
    m.observe([Observation(ask, z1)])
    decision = m.decide()
    assert isinstance(decision, Augment) and decision.reason == "ef"


@pytest.mark.parametrize(
    ("kw", "expected"),
    [
        (dict(unknown_recipient=0.74), Augment("recipient", "marginal")),
        (dict(unknown_recipient=0.74, unknown_item=0.9), Augment("recipient", "marginal")),  # recipient tested first
        (dict(unknown_item=0.733), Augment("item", "marginal")),
        (dict(unknown_item=0.732, unknown_recipient=0.732), None),  # must exceed τ_b
        (dict(ef_count=5, unknown_item=0.3, unknown_recipient=0.2), Augment("item", "ef")),
        (dict(ef_count=5, unknown_item=0.2, unknown_recipient=0.2), Augment("recipient", "ef")),  # tie
        (dict(ef_count=4, unknown_item=0.3), None),  # δ = Δ is not above Δ
    ],
)
def test_dual_track_trigger_table(kw: dict, expected: Augment | None) -> None:
    """The dual-track trigger: marginal (recipient, then item) above τ_b, else δ > Δ."""
    assert dual_track(state(**kw)) == expected


def test_single_tests_and_never() -> None:
    """marginal_test ignores δ, ef_test ignores the marginals, never never augments."""
    assert marginal_test(state(ef_count=50)) is None
    assert ef_test(state(unknown_recipient=0.99)) is None
    assert never(state(ef_count=50, unknown_recipient=0.99)) is None


def test_plus_updated_only_after_confirming_questions() -> None:
    """A wh-answer leaves b+ as it is; a yes/no to a confirming question updates it."""
    d, k = two_items()
    m = DialogManager(d, k, constant_policy(d, 0), quiet())
    before = m.belief_plus.copy()
    m.observe([Observation(d.ask("item"), d.value_observation("item", "item1"))])
    assert np.array_equal(m.belief_plus, before)
    record = m.observe([Observation(d.confirm("item", "item1"), d.no)])
    assert record.plus_updated == 1
    assert not np.allclose(m.belief_plus, before)


def test_plus_on_wh_option() -> None:
    """With update_plus_on_wh, a wh-answer updates b+ too."""
    d, k = two_items()
    m = DialogManager(d, k, constant_policy(d, 0), quiet(update_plus_on_wh=True))
    before = m.belief_plus.copy()
    m.observe([Observation(d.ask("item"), d.value_observation("item", "item1"))])
    assert not np.allclose(m.belief_plus, before)


def test_no_answers_push_mass_to_unknown_recipient() -> None:
    """Denying every known recipient moves b+ mass onto the unknown-recipient states until the
    marginal passes τ_b and the trigger asks for a new recipient."""
    requests = synthetic_requests(2, 2)
    d, k = build_dialog_model(requests), build_knowledge_model(requests)
    m = DialogManager(d, k, constant_policy(d, d.ask("recipient")), quiet(entropy_threshold=10.0, tau_b=0.6))
    decision = m.decide()
    for _ in range(6):
        m.observe([Observation(d.confirm("recipient", "person1"), d.no), Observation(d.confirm("recipient", "person2"), d.no)])
        decision = m.decide()
        if isinstance(decision, Augment):
            break
    assert decision == Augment("recipient", "marginal")


def test_augment_maps_plus_belief_by_hand() -> None:
    """S+ of 1 item x 1 person: (i1,p1), (i1,UNK), (UNK,p1). With b+ = 0.2/0.5/0.3, adding
    recipient nate gives b over (i1,nate), (i1,p1) = 0.5/0.7, 0.2/0.7 (the unknown item's 0.3
    is dropped); b+ = 0.9·b + 0.1·uniform on the new S+; δ and the queue are reset."""
    requests = synthetic_requests(1, 1)
    d, k = build_dialog_model(requests), build_knowledge_model(requests)
    m = DialogManager(d, k, constant_policy(d, d.report(requests[0])))
    order = [str(r) for r in k.requests]
    assert order == ["<delivery, item1, person1>", "<delivery, item1, UNKNOWN>", "<delivery, UNKNOWN, person1>"]
    m.belief_plus = np.array([0.2, 0.5, 0.3, 0.0])
    m.ef_count = 3
    new = requests + (Request("delivery", "item1", "nate"),)
    d2, k2 = build_dialog_model(new), build_knowledge_model(new)
    m.augment("recipient", "nate", d2, k2, constant_policy(d2, 0))
    assert [str(r) for r in d2.requests] == ["<delivery, item1, nate>", "<delivery, item1, person1>"]
    assert m.belief == pytest.approx([0.5 / 0.7, 0.2 / 0.7, 0.0])
    live = k2.pomdp.n_states - 1
    expected_plus = np.full(k2.pomdp.n_states, 0.1 / live)
    expected_plus[-1] = 0.0
    expected_plus[k2.state_index(Request("delivery", "item1", "nate"))] += 0.9 * 0.5 / 0.7
    expected_plus[k2.state_index(Request("delivery", "item1", "person1"))] += 0.9 * 0.2 / 0.7
    assert m.belief_plus == pytest.approx(expected_plus)
    assert m.ef_count == 0
    assert len(set(m.entropies)) == 1
    assert m.augmentations == [("recipient", "nate")]


def test_augment_refuses_model_without_entity() -> None:
    """augment() checks that the new dialog model knows the entity."""
    requests = synthetic_requests(1, 2)
    d, k = build_dialog_model(requests), build_knowledge_model(requests)
    m = DialogManager(d, k, constant_policy(d, 0))
    with pytest.raises(ManagerError, match="nate"):
        m.augment("recipient", "nate", d, k, constant_policy(d, 0))


def test_report_ends_dialog() -> None:
    """A report action gives Report with its request; the manager then refuses to go on."""
    d, k = two_items()
    request = d.requests[1]
    m = DialogManager(d, k, constant_policy(d, d.report(request)), quiet(entropy_threshold=10.0))
    assert m.decide() == Report(d.report(request), request)
    assert m.done
    with pytest.raises(ManagerError):
        m.observe([])
    with pytest.raises(ManagerError):
        m.decide()


def test_turn_cap_stops() -> None:
    """max_turns = 2: after two answered turns decide() gives Stop(2)."""
    d, k = two_items()
    m = DialogManager(d, k, constant_policy(d, d.ask("item")), quiet(entropy_threshold=10.0, max_turns=2))
    for _ in range(2):
        assert isinstance(m.decide(), Ask)
        m.observe([])
    assert m.decide() == Stop(2)


def test_static_trigger_never_augments() -> None:
    """With the never trigger, even a b+ all on unknown states does not augment."""
    requests = synthetic_requests(2, 2)
    d, k = build_dialog_model(requests), build_knowledge_model(requests)
    m = DialogManager(d, k, constant_policy(d, d.ask("item")), ManagerParams(entropy_threshold=10.0), trigger=never)
    m.belief_plus = np.zeros(k.pomdp.n_states)
    m.belief_plus[k.unknown_recipient_states] = 1.0 / k.unknown_recipient_states.size
    assert isinstance(m.decide(), Ask)


def test_zero_likelihood_observation_is_skipped() -> None:
    """An observation the model says cannot happen is skipped, not turned into a zero belief."""
    d, k = two_items()
    m = DialogManager(d, k, constant_policy(d, 0))
    record = m.observe([Observation(d.report(d.requests[0]), d.value_observation("item", "item1"))])
    assert record.skipped and not record.observations
    assert m.belief.sum() == pytest.approx(1.0)


def test_policy_must_fit_model() -> None:
    """A policy for another model is refused."""
    d, k = two_items()
    other = build_dialog_model(synthetic_requests(3, 3))
    with pytest.raises(ValueError, match="does not fit"):
        DialogManager(d, k, constant_policy(other, 0))


def test_combined_belief_after_augmentation_by_hand() -> None:
    """2 items x 1 person. b = 0.9/0.1 on item1/item2; b+ over (i1,p1), (i1,UNK), (i2,p1), (i2,UNK),
    (UNK,p1) = 0.1/0.3/0.1/0.1/0.4. Adding recipient nate:
    "plus" (paper): (i1,nate), (i1,p1), (i2,nate), (i2,p1) = 0.3, 0.1, 0.1, 0.1 over 0.6;
    "combined": P_b(item) · P_b+(recipient | item) = 0.9·0.75, 0.9·0.25, 0.1·0.5, 0.1·0.5."""
    requests = synthetic_requests(2, 1)
    grown = requests + (Request("delivery", "item1", "nate"), Request("delivery", "item2", "nate"))
    d2, k2 = build_dialog_model(grown), build_knowledge_model(grown)
    results = {}
    for mode in ("plus", "combined"):
        d, k = build_dialog_model(requests), build_knowledge_model(requests)
        m = DialogManager(d, k, constant_policy(d, 0), quiet(augment_belief=mode))
        assert [str(r) for r in k.requests] == [
            "<delivery, item1, person1>", "<delivery, item1, UNKNOWN>", "<delivery, item2, person1>",
            "<delivery, item2, UNKNOWN>", "<delivery, UNKNOWN, person1>",
        ]
        m.belief = np.array([0.9, 0.1, 0.0])
        m.belief_plus = np.array([0.1, 0.3, 0.1, 0.1, 0.4, 0.0])
        m.augment("recipient", "nate", d2, k2, constant_policy(d2, 0))
        results[mode] = m.belief
    assert [str(r) for r in d2.requests] == [
        "<delivery, item1, nate>", "<delivery, item1, person1>", "<delivery, item2, nate>", "<delivery, item2, person1>",
    ]
    assert results["plus"] == pytest.approx([0.5, 1 / 6, 1 / 6, 1 / 6, 0.0])
    assert results["combined"] == pytest.approx([0.675, 0.225, 0.05, 0.05, 0.0])


def test_unknown_evidence_only_when_enabled() -> None:
    """An ask-recipient answer carrying ẑ^R for b+: ignored by default (the paper); with
    update_plus_on_unknown the unknown-recipient marginal goes from 2/8 to
    0.25·0.8 / (0.25·0.8 + 0.5·0.1 + 0.25·0.1) = 0.7273 (p = 0.8 with 3 recipient values)."""
    requests = synthetic_requests(2, 2)
    d, k = build_dialog_model(requests), build_knowledge_model(requests)
    z_hat = k.value_observation("recipient", "UNKNOWN")
    obs = Observation(d.ask("recipient"), d.value_observation("recipient", "person1"), random=True, plus_observation=z_hat)
    paper = DialogManager(d, k, constant_policy(d, 0), quiet())
    paper.observe([obs])
    assert paper.trigger_state().unknown_recipient == pytest.approx(0.25)
    ours = DialogManager(d, k, constant_policy(d, 0), quiet(update_plus_on_unknown=True))
    ours.observe([obs])
    assert ours.trigger_state().unknown_recipient == pytest.approx(0.2 / 0.275)


def test_lookahead_prefers_confirmation_over_early_report() -> None:
    """b = 0.6/0.4 over two items; the policy's vectors are the two reports (value ±30 per state).
    π(b) reports item1 now (value 0.6·30 − 0.4·30 = 6); the lookahead sees that asking first is
    worth more and asks (worked out below)."""
    d, k = two_items()
    report1, report2 = d.report(d.requests[0]), d.report(d.requests[1])
    r = d.params.reward_correct_report
    vectors = np.array([[r, -r, 0.0], [-r, r, 0.0]])
    policy = AlphaVectorPolicy(vectors, np.array([report1, report2]), d.pomdp.n_actions)
    plain = DialogManager(d, k, policy, quiet(entropy_threshold=10.0))
    plain.belief = np.array([0.6, 0.4, 0.0])
    assert isinstance(plain.decide(), Report)
    looking = DialogManager(d, k, policy, quiet(entropy_threshold=10.0, lookahead=True))
    looking.belief = np.array([0.6, 0.4, 0.0])
    decision = looking.decide()
    # Confirm item1: P(yes) = 0.6·0.8 + 0.4·0.2 = 0.56; after yes b = 0.857/0.143 (V = 30·0.714 = 21.4),
    # after no b = 0.273/0.727 (V = 30·0.455 = 13.6): Q = −1 + 0.99·(0.56·21.4 + 0.44·13.6) = 16.8 > 6.
    assert isinstance(decision, Ask)


def test_report_policy_thresholds() -> None:
    """report_policy: the constant vector is worth r− + 0.8·(r+ − r−) = −30 + 0.8·60 = 18, so π(b)
    reports at b = 0.85 (0.85·30 − 0.15·30 = 21 > 18) and asks at b = 0.75 (15 < 18)."""
    from dialog.manager import report_policy

    d, _ = two_items()
    policy = report_policy(d)
    assert policy.vectors.shape == (3, 3)
    assert d.action_info[policy.action(np.array([0.85, 0.15, 0.0]))].kind == "report"
    assert d.action_info[policy.action(np.array([0.75, 0.25, 0.0]))].kind == "ask"
    assert policy.value(np.array([0.75, 0.25, 0.0])) == pytest.approx(18.0)


def test_an_unknown_word_that_is_part_of_the_learned_name_counts_for_it():
    """"a flat white" has one unknown word ("white" is a word the grammar knows); the name learned is
    "flat white". Rebuilding b from the evidence, that answer is the new item's value plainly heard,
    and so is the name the person gave: with the item's wh-accuracy p(3) = 0.8 (the others 0.1 each)
    two such answers give the new item 0.8² / (0.8² + 2·0.1²) = 32/33 of the item marginal; when the
    answer's unknown word is not part of the name, only the name counts: 0.8 / (0.8 + 2·0.1) = 0.8."""
    from dialog.manager import report_policy

    old = [Request("delivery", "coffee", "alice"), Request("delivery", "tea", "alice")]
    new = old + [Request("delivery", "flat_white", "alice")]
    d, k = build_dialog_model(old), build_knowledge_model(old)
    m = DialogManager(d, k, report_policy(d), ManagerParams(augment_belief="evidence"))
    unknown_item = k.value_observation("item", "UNKNOWN")
    m.observe([Observation(d.ask("item"), d.none, plus_observation=unknown_item, weight=0.0)], unknown_words=("flat",))
    d2, k2 = build_dialog_model(new), build_knowledge_model(new)
    m.augment("item", "flat_white", d2, k2, report_policy(d2), words=("flat", "white"))
    assert d2.marginal(m.belief, "item")["flat_white"] == pytest.approx(32 / 33)
    # a learned name that shares no word with the answer's unknown words leaves that answer unread
    m2 = DialogManager(d, k, report_policy(d), ManagerParams(augment_belief="evidence"))
    m2.observe([Observation(d.ask("item"), d.none, plus_observation=unknown_item, weight=0.0)], unknown_words=("latte",))
    m2.augment("item", "flat_white", d2, k2, report_policy(d2), words=("flat", "white"))
    assert d2.marginal(m2.belief, "item")["flat_white"] == pytest.approx(0.8)


def test_doctests() -> None:
    """The examples in dialog.manager run as written (h at 4 items: 0.40358 * 4 + 0.771449 = 2.385769)."""
    import dialog.manager as manager

    result = doctest.testmod(manager)
    assert result.attempted > 0 and result.failed == 0
