"""The learning experiment's simulated users and a small seeded run (ideal pairs, no agent)."""

from __future__ import annotations

import random

from dialog.experiments.learning import OWN_ITEMS, OWN_PEOPLE, OWN_VERBS, SimUser, make_users, plain, run_experiment
from dialog.manager import Ask
from kb.request import Request
from lexicon.grammar import load_default


def test_users_repeat_with_the_seed() -> None:
    """The same seed gives the same users; another seed other ones."""
    a = make_users(20, random.Random(3))
    assert a == make_users(20, random.Random(3))
    assert a != make_users(20, random.Random(4))


def test_the_users_own_words_are_unknown_to_the_shipped_lexicon() -> None:
    """Every own word of the simulated users is one the robot must learn (none is in the default lexicon)."""
    known = load_default().words()
    own = set(OWN_VERBS) | {w for ws in OWN_ITEMS.values() for w in ws} | {p.split()[-1] for p in OWN_PEOPLE.values()}
    assert not own & known


def test_a_guidance_user_answers_an_item_question_with_the_plain_request() -> None:
    """Asked for an item it does not want, a guidance user says 'take me to dave'."""
    user = SimUser(Request("guidance", None, "dave"), "usher me to the janitor")
    assert user.answer(Ask(0, "ask", "item", None)) == plain(user).utterance == "take me to dave"


def test_a_small_run_learns_and_repeats() -> None:
    """With ideal pairs, held-out accuracy after 20 learning pairs is above the accuracy before (a
    statement is kept only once two pairs align it the same way, so 6 pairs of these varied users
    keep none), and a second run with the same seed gives the same numbers."""
    kwargs = dict(seed=1, checkpoints=(0, 20), held_out=20, eval_dialogs=0, dialogs="pairs", progress=False)
    first = run_experiment(**kwargs)  # type: ignore[arg-type]
    assert [c.n for c in first] == [0, 20]
    assert first[1].learned_statements > 0
    assert first[1].accuracy > first[0].accuracy
    assert first == run_experiment(**kwargs)  # type: ignore[arg-type]


def test_the_simulated_user_answers_the_report_check_and_who_it_is() -> None:
    """'Is that right?' gets yes for the wanted request and no for another; 'Who are you?' names the
    person the request is for (without these the experiment's dialogs ran to the turn cap)."""
    from dialog.experiments.learning import SimUser
    from dialog.agent import ReportCheck, SpeakerQuestion

    user = SimUser(Request("delivery", "coffee", "bob"), "ferry java to bob")
    assert user.answer(ReportCheck(Request("delivery", "coffee", "bob"), 0)) == "yes"
    assert user.answer(ReportCheck(Request("delivery", "coke", "bob"), 0)) == "no"
    assert user.answer(SpeakerQuestion()) == "i am bob"
