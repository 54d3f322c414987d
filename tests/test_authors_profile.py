"""The profile ``paper``: the authors' experiment code's thresholds, models, EF count, cycle, metric and user.

Every expected number is worked out by hand from the formulas of that code (``domain_experiment.py``,
``simulator_noparser.py``, ``pomdp_generator.py`` of the authors' pull request 4), not read from our output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dialog.experiments.authors import SignFluctuations, authors_entropy_threshold, authors_tau_b
from dialog.experiments.metrics import TrialRecord, kind_blind_counts, summarize, update_counts
from dialog.experiments.profiles import get_profile
from dialog.experiments.runner import ExperimentConfig, ModelCache, run_trial
from dialog.experiments.simulate import Domain, Goal, PerDialogUser
from dialog.manager import Ask, tau_b
from dialog.model import UNKNOWN, DialogAction, DialogObservation, build_dialog_model, build_knowledge_model
from kb.request import Request


def test_tau_b_is_one_minus_the_printed_formula() -> None:
    """τ_b of the authors' code. Their ``sigmoid(x) = 1/(1+e^-x) + 1/-x`` is called with ``x = -n`` (n = 4, 5, 6
    recipients = ⌊√|KB|⌋ for |KB| 17, 26, 37), so τ_b = 1/(1+e^n) + 1/n:
    n = 4: 1/(1 + 54.598) = 0.017986, + 0.25 = 0.267986;
    n = 5: 1/(1 + 148.413) = 0.006693, + 0.2 = 0.206693;
    n = 6: 1/(1 + 403.429) = 0.002473, + 0.166667 = 0.169139.
    Since 1 − 1/(1+e^-n) = 1/(1+e^n), this is exactly 1 − the printed 1/(1+e^-n) − 1/n."""
    assert authors_tau_b(17) == pytest.approx(0.267986, abs=1e-6)
    assert authors_tau_b(26) == pytest.approx(0.206693, abs=1e-6)
    assert authors_tau_b(37) == pytest.approx(0.169139, abs=1e-6)
    for kb in (17, 26, 37, 50):
        assert authors_tau_b(kb) + tau_b(kb) == pytest.approx(1.0, abs=1e-12)
    paper = get_profile("paper")
    assert paper.cycle == "authors" and paper.manager.tau_b is None  # the formula, not a fixed value


def test_entropy_threshold_is_quadratic_in_items_times_recipients() -> None:
    """h = −0.00104921 x² + 0.0916123 x + 1.21017 with x = |I|·|R|:
    x = 16: −0.268598 + 1.465797 + 1.21017 = 2.407369;
    x = 25: −0.655756 + 2.290308 + 1.21017 = 2.844721;
    x = 36: −1.359776 + 3.298043 + 1.21017 = 3.148437.
    The uniform belief of 4 x 4 has H = ln 16 = 2.773 > 2.407, so the first cycle asks for the whole request."""
    assert authors_entropy_threshold(4, 4) == pytest.approx(2.407369, abs=1e-6)
    assert authors_entropy_threshold(5, 5) == pytest.approx(2.844721, abs=1e-6)
    assert authors_entropy_threshold(6, 6) == pytest.approx(3.148437, abs=1e-6)
    assert math.log(16) > authors_entropy_threshold(4, 4)
    assert get_profile("paper").manager.entropy_threshold is None


def test_paper_profile_model_is_the_authors_generator() -> None:
    """The generator's main: r_max 40, r_min −40, wh −1.5, yes/no −1, discount 0.999, yes/no right 0.8,
    wh right 1/n^0.3, and every model written as an ordinary one (``is_plus=False``), so in the knowledge
    track "is it coffee?" when the truth is the unknown item is a yes with 1 − 0.8 = 0.2, like any wrong
    value. On 4 x 4 the knowledge track has 16 + 4 + 4 + 1 (both unknown) + the terminal = 26 states, and a
    wh-question about the item has 5 values: the right one with 5^−0.3 = 0.617034, each other (the unknown
    entity included) with (1 − 0.617034)/4 = 0.095742."""
    paper = get_profile("paper")
    p = paper.model_params()
    assert (p.reward_correct_report, p.reward_wrong_report, p.reward_wh, p.reward_confirm) == (40.0, -40.0, -1.5, -1.0)
    assert (p.discount, p.yes_no_accuracy, p.confirm_yes_when_unknown) == (0.999, 0.8, 0.2)
    assert paper.max_turns == 50
    requests = Domain.of_size(4, 4).requests()
    k = build_knowledge_model(requests, p, both_unknown=True)
    assert k.pomdp.n_states == 26
    yes = k.observation_index(DialogObservation("yes"))
    confirm = k.action_index(DialogAction("confirm", "item", "coffee"))
    obs = k.pomdp.observation_probs
    for item, expected in (("coffee", 0.8), ("coke", 0.2), (UNKNOWN, 0.2)):
        assert obs[confirm, k.state_index(Request("delivery", item, "alice")), yes] == pytest.approx(expected)
    ask = k.action_index(DialogAction("ask", "item"))
    unknown_state = k.state_index(Request("delivery", UNKNOWN, "alice"))
    z_unknown = k.observation_index(DialogObservation("value", "item", UNKNOWN))
    z_coffee = k.observation_index(DialogObservation("value", "item", "coffee"))
    assert obs[ask, unknown_state, z_unknown] == pytest.approx(0.617034, abs=1e-6)
    assert obs[ask, unknown_state, z_coffee] == pytest.approx(0.095742, abs=1e-6)
    # the dialog track knows 4 items: right with 4^-0.3 = 0.659754
    d = build_dialog_model(requests, p)
    assert d.pomdp.observation_probs[d.ask("item"), d.state_index(Request("delivery", "coffee", "alice")),
                                     d.value_observation("item", "coffee")] == pytest.approx(0.659754, abs=1e-6)


def test_ef_count_counts_sign_changes_with_a_first_drop() -> None:
    """Entropies 2.77, 2.0, 2.0, 1.5, 1.6, 1.6, 1.2: steps −, 0, −, +, 0, −; with the step before the first
    taken as + and a 0 step as +, the signs are (+), −, +, −, +, +, −: changes at steps 1, 2, 3, 4 and 6."""
    ef = SignFluctuations()
    counted = [ef.step(h) for h in (2.77, 2.0, 2.0, 1.5, 1.6, 1.6, 1.2)]
    assert counted == [False, True, True, True, True, False, True]
    assert ef.count == 5


_BASE = dict(agent="a", level="observation", kb_size=17, n_items=4, n_recipients=4, batch=0, goal="g",
             report=None, report_correct=False, turns=5, qa_cost=5.0, reward=-5.0)


def _record(trial: int, kind: str | None, name: str | None, decisions=(), added=(), stopped=False) -> TrialRecord:
    return TrialRecord(**_BASE, trial=trial, unknown_kind=kind, unknown_name=name, decisions=tuple(decisions),
                       added=tuple(added), stopped=stopped)


def test_kind_blind_metric_on_hand_made_records() -> None:
    """Needed against added at any point, per trial. A goal lacking the item whose robot added a recipient is
    a TP kind-blind (and TP 0, FP 1, FN 1 by ours); a known goal with an addition is an FP; a capped trial
    that never added is an FN; a known goal left alone counts nothing. Five trials TP, TP, FP, FN, TN:
    precision 2/3, recall 2/3, F1 2/3."""
    wrong_kind = _record(0, "item", "pop", [(3, "recipient")], [("recipient", "nate")])
    right = _record(1, "both", "pop+nate", [(2, "item"), (2, "recipient")], [("item", "pop"), ("recipient", "nate")])
    needless = _record(2, None, None, [(4, "item"), (4, "recipient")], [("item", "pop"), ("recipient", "nate")])
    capped = _record(3, "recipient", "nate", stopped=True)
    quiet = _record(4, None, None)
    assert [kind_blind_counts(r) for r in (wrong_kind, right, needless, capped, quiet)] == [
        (1, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1), (0, 0, 0)]
    assert update_counts(wrong_kind) == (0, 1, 1)
    m = summarize([wrong_kind, right, needless, capped, quiet])
    assert (m["precision_any"], m["recall_any"], m["f1_any"]) == pytest.approx((2 / 3, 2 / 3, 2 / 3))
    # ours: TP 2 (both of trial 1), FP 2 (trials 0 and 2), FN 2 (trials 0 and 3): 1/2 each
    assert (m["precision"], m["recall"], m["f1"]) == pytest.approx((0.5, 0.5, 0.5))


def _models():
    p = get_profile("paper").model_params()
    domain = Domain.of_size(4, 4)
    return domain, build_dialog_model(domain.requests(), p), build_knowledge_model(domain.requests(), p, both_unknown=True)


def test_per_dialog_user_answers_every_question_at_one_number() -> None:
    """One uniform number u per dialog: the answer is the observation at u of the cumulative row. Truth coffee,
    "is it coffee?": yes 0.8 comes first, so u = 0.9 answers no every time. "What item?": the 5 values in
    order coffee, coke, hamburger, sandwich, unknown with 0.617, 0.096, ...: u = 0.65 lies in (0.617, 0.713],
    so coke every time. After the KB grows, u (and v) are the generator's next numbers. The goal's item
    unknown, u = 0.9: "What item?" gives the unknown item (cdf of the four known values 4 x 0.0957 = 0.383
    < 0.9), which the dialog track hears as the known item at ⌊v·4⌋: v = 0.6 gives the third, hamburger,
    every time."""
    domain, dialog, knowledge = _models()
    user = PerDialogUser(Goal(Request("delivery", "coffee", "alice")), np.random.default_rng(3))
    assert user.u == np.random.default_rng(3).random()
    user.u = 0.9
    confirm = dialog.confirm("item", "coffee")
    answers = {user.answer(Ask(confirm, "confirm", "item", "coffee"), dialog, knowledge, domain)[0].observation for _ in range(20)}
    assert answers == {dialog.no}
    user.u = 0.65
    ask = dialog.ask("item")
    answers = {user.answer(Ask(ask, "ask", "item"), dialog, knowledge, domain)[0].observation for _ in range(20)}
    assert answers == {dialog.value_observation("item", "coke")}
    rng = np.random.default_rng(7)
    user = PerDialogUser(Goal(Request("delivery", "coffee", "alice")), np.random.default_rng(7))
    draws = [rng.random() for _ in range(4)]
    assert (user.u, user.v) == (draws[0], draws[1])
    user.augmented()
    assert (user.u, user.v) == (draws[2], draws[3])
    user = PerDialogUser(Goal(Request("delivery", "pop", "alice"), "item"), np.random.default_rng(3))
    user.u, user.v = 0.9, 0.6
    heard = {user.answer(Ask(ask, "ask", "item"), dialog, knowledge, domain)[0] for _ in range(20)}
    assert len(heard) == 1
    (obs,) = heard
    assert obs.random and obs.observation == dialog.value_observation("item", "hamburger")


def test_per_dialog_user_is_a_labelled_option_never_the_default() -> None:
    """``user_noise`` defaults to independent draws and takes only the two names, at the observation level."""
    assert ExperimentConfig(trials=2, batches=1).user_noise == "independent"
    with pytest.raises(ValueError, match="user_noise"):
        ExperimentConfig(trials=2, batches=1, user_noise="sometimes")
    with pytest.raises(ValueError, match="observation level"):
        ExperimentConfig(trials=2, batches=1, user_noise="per-dialog", level="language")


@pytest.fixture(scope="module")
def cache(tmp_path_factory: pytest.TempPathFactory) -> ModelCache:
    return ModelCache(tmp_path_factory.mktemp("authors-policies"), 2.0, profile="paper", both_unknown=True, solve_iterations=10)


def test_authors_cycle_adds_item_and_recipient_at_once_after_a_question(cache: ModelCache) -> None:
    """The authors' cycle on 2 x 2 (h(4) = −0.016787 + 0.366449 + 1.21017 = 1.559832 nats, above H = ln 4 =
    1.386, so even the first cycle is a question): an augmentation adds both kinds at one turn, with no
    naming turn, right after a question was chosen and before its answer, at most once a dialog."""
    config = ExperimentConfig(trials=40, sizes=((2, 2),), batches=1, agents=("baseline-2",), profile="paper",
                              goal_mix="paper", policy_dir=str(cache.policy_dir), solve_iterations=10, solve_seconds=2.0)
    added_any = False
    for t in range(40):
        lines: list[str] = []
        r = run_trial(config, "baseline-2", 2, 2, t, cache, transcript=lines)
        assert len(r.decisions) in (0, 2)
        if r.decisions:
            added_any = True
            (t1, k1), (t2, k2) = r.decisions
            assert t1 == t2 and {k1, k2} == {"item", "recipient"} and len(r.added) == 2
            at = next(i for i, line in enumerate(lines) if "trigger" in line)
            assert lines[at - 1].startswith("robot: ") and "reword" not in lines[at - 1] and "name" not in lines[at + 1]
            assert lines[at + 1].startswith("user: ")
    assert added_any
