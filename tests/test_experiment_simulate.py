"""Simulated users: goals, answers drawn from the knowledge-track observation model, words through the parser."""

from __future__ import annotations

import numpy as np
import pytest

from dialog.manager import Ask, Augment, Reword
from dialog.model import UNKNOWN, build_dialog_model, build_knowledge_model
from dialog.experiments.simulate import Domain, Goal, LanguageUser, NoiseModel, ObservationUser, sample_goal
from kb.request import Request

DOMAIN = Domain.of_size(2, 2)  # coffee, coke x alice, bob


def models():
    return build_dialog_model(DOMAIN.requests()), build_knowledge_model(DOMAIN.requests())


def test_domain_sizes_match_the_paper():
    """|KB| = items x recipients + terminal: 17, 26, 37 for 4x4, 5x5, 6x6."""
    assert [Domain.of_size(n, n).kb_size for n in (4, 5, 6)] == [17, 26, 37]


def test_goal_shares():
    """unknown_share 0.5 gives about half unknown goals; 0 gives none; unknown names are never known."""
    rng = np.random.default_rng(1)
    goals = [sample_goal(DOMAIN, rng, 0.5) for _ in range(4000)]
    share = np.mean([g.needs_augmentation for g in goals])
    assert abs(share - 0.5) < 0.03
    assert all(not DOMAIN.knows(g.unknown_kind, g.unknown_name) for g in goals if g.unknown_kind)
    assert not any(sample_goal(DOMAIN, rng, 0.0).needs_augmentation for _ in range(200))


def test_wh_answers_follow_the_knowledge_model():
    """Unknown recipient, 3 recipient values in S+ (alice, bob, unknown): p = 0.8 for ẑ, 0.1 for each known name."""
    dialog, knowledge = models()
    user = ObservationUser(Goal(Request("delivery", "coffee", "nate"), "recipient"), np.random.default_rng(7))
    ask = Ask(dialog.ask("recipient"), "ask", "recipient")
    n = 5000
    unknown = alice = 0
    for _ in range(n):
        (obs,) = user.answer(ask, dialog, knowledge, DOMAIN)
        if obs.plus_observation is not None:
            unknown += 1
            assert obs.random and knowledge.observation_info[obs.plus_observation].value == UNKNOWN
        elif dialog.observation_info[obs.observation].value == "alice":
            alice += 1
    assert abs(unknown / n - 0.8) < 0.02
    assert abs(alice / n - 0.1) < 0.015


def test_confirm_answers_follow_the_knowledge_model():
    """Confirming the wrong value gets "no" with probability 0.8, the right one "yes" with 0.8."""
    dialog, knowledge = models()
    user = ObservationUser(Goal(Request("delivery", "coffee", "alice")), np.random.default_rng(3))
    wrong = Ask(dialog.confirm("recipient", "bob"), "confirm", "recipient", "bob")
    right = Ask(dialog.confirm("item", "coffee"), "confirm", "item", "coffee")
    n = 4000
    no = sum(user.answer(wrong, dialog, knowledge, DOMAIN)[0].observation == dialog.no for _ in range(n))
    yes = sum(user.answer(right, dialog, knowledge, DOMAIN)[0].observation == dialog.yes for _ in range(n))
    assert abs(no / n - 0.8) < 0.02 and abs(yes / n - 0.8) < 0.02


def test_full_request_observes_both_slots():
    """A full request (reword) gives one item and one recipient observation (one task: no task slot)."""
    dialog, knowledge = models()
    user = ObservationUser(Goal(Request("delivery", "coke", "bob")), np.random.default_rng(0))
    obs = user.answer(Reword(first=True), dialog, knowledge, DOMAIN)
    assert [dialog.action_info[o.action].slot for o in obs] == ["item", "recipient"]


def test_name_answer_is_the_goal_value():
    """Asked for a new entity's name, the user gives the goal's value of that kind."""
    user = ObservationUser(Goal(Request("delivery", "pop", "bob"), "item"), np.random.default_rng(0))
    assert user.name("item") == "pop" and user.name("recipient") == "bob"


def test_language_user_is_truthful_without_noise():
    """Without noise, yes/no answers are true to the goal and wh-answers name the goal's value."""
    dialog, _ = models()
    user = LanguageUser(Goal(Request("delivery", "coffee", "alice")), np.random.default_rng(2), NoiseModel(0, 0, 0))
    yes = Ask(dialog.confirm("item", "coffee"), "confirm", "item", "coffee")
    no = Ask(dialog.confirm("recipient", "bob"), "confirm", "recipient", "bob")
    for _ in range(30):
        assert user.say(yes).split()[0] in {"yes", "yeah", "yep", "sure", "correct"}
        assert user.say(no).split()[0] in {"no", "nope"}
        assert "alice" in user.say(Ask(dialog.ask("recipient"), "ask", "recipient"))
    assert "Nate" in LanguageUser(Goal(Request("delivery", "coffee", "nate"), "recipient"), np.random.default_rng(0)).say(
        Augment("recipient"))


def test_language_user_noise_drops_words():
    """With drop probability 1, a multi-word line loses exactly one word: the same user without noise
    (same seed, so the same template and fillers) says the line with that one word still in it."""
    goal = Goal(Request("delivery", "coffee", "alice"))
    for seed in range(20):
        clean = LanguageUser(goal, np.random.default_rng(seed), NoiseModel(0.0, 0.0, 0.0)).say(Reword()).split()
        noisy = LanguageUser(goal, np.random.default_rng(seed), NoiseModel(1.0, 0.0, 0.0)).say(Reword()).split()
        assert len(clean) >= 2 and len(noisy) == len(clean) - 1, (clean, noisy)
        assert any(clean[:i] + clean[i + 1 :] == noisy for i in range(len(clean))), (clean, noisy)


def test_language_answers_parse_to_the_goal():
    """Noise-free full requests, parsed with the domain grammar and interpreted, observe the goal's values."""
    from dialog.experiments.runner import ModelCache
    from dialog.observe import interpret

    dialog, knowledge = models()
    grammar = ModelCache(".", 1.0).grammar(DOMAIN)
    rng = np.random.default_rng(0)
    user = LanguageUser(Goal(Request("delivery", "coke", "bob")), np.random.default_rng(4), NoiseModel(0, 0, 0))
    for _ in range(15):
        text = user.say(Reword())
        inter = interpret(Reword(), grammar.parse(text, n=5), dialog, rng, knowledge=knowledge)
        heard = {dialog.observation_info[o.observation].name for o in inter.observations}
        assert heard == {"item-coke", "recipient-bob"}, text


def test_bad_shares_are_refused():
    """A share outside [0, 1] raises ValueError."""
    with pytest.raises(ValueError):
        sample_goal(DOMAIN, np.random.default_rng(0), 1.5)


def test_language_user_mishears():
    """With mishear 1 every value comes out as another known value and every yes/no is flipped."""
    dialog, _ = models()
    goal = Goal(Request("delivery", "coffee", "alice"))
    user = LanguageUser(goal, np.random.default_rng(6), NoiseModel(0, 0, 0, mishear=1.0), DOMAIN)
    right = Ask(dialog.confirm("item", "coffee"), "confirm", "item", "coffee")
    for _ in range(20):
        assert user.say(right).split()[0] in {"no", "nope"}
        line = user.say(Ask(dialog.ask("recipient"), "ask", "recipient"))
        assert "bob" in line and "alice" not in line
