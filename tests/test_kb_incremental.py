"""Incremental additions give exactly what a full reload of the same files gives."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import grammars
from kb import KINDS, KnowledgeBase, is_refused_name


def _reloaded(kb: KnowledgeBase) -> KnowledgeBase:
    return KnowledgeBase.in_memory({path.rsplit("/", 1)[1]: text for path, text in kb.sources().items()})


def _texts(**extra: str) -> dict[str, str]:
    texts = grammars.domain_files(".lp")
    texts.update({f"{k}.lp": v for k, v in extra.items()})
    return texts


# Names that say something else ("a", "no") are refused before they reach clingo: leave them out.
names = st.text(alphabet=st.sampled_from("abcXY _-'\"\\.():%é王"), min_size=1, max_size=8).filter(
    lambda s: any(c.isalnum() for c in s) and is_refused_name(s) is None
)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(KINDS), names), min_size=1, max_size=6))
def test_incremental_equals_full_reload(additions: list[tuple[str, str]]) -> None:
    """Any sequence of additions, grounded step by step, equals a fresh load of the resulting files."""
    kb = KnowledgeBase.in_memory()
    for kind, name in additions:
        kb.add_entity(kind, name, another=True)
    assert kb.incremental
    fresh = _reloaded(kb)
    assert fresh == kb
    assert fresh.requests() == kb.requests()


def test_chained_user_rules_stay_incremental() -> None:
    """Positive user rules over derived predicates get delta copies: the additions stay incremental and exact."""
    kb = KnowledgeBase.in_memory(
        _texts(
            chain="drink(coffee). drink(coke).\n"
            "deliverable(I) :- request(delivery, I, _).\n"
            "thirsty(R, I) :- request(delivery, I, R), drink(I).\n"
            "drink(X) :- item(X), sold_at(X, bar).\n"
            "sold_at(tea, bar).\n"
        )
    )
    kb.add_entity("item", "Tea")
    kb.add_entity("recipient", "Nate")
    assert kb.incremental
    assert ("nate", "tea") in kb.atoms("thirsty", 2)
    # drinks coffee, coke, tea x destinations: 6 people (nate too) and 4 rooms
    assert len(kb.atoms("thirsty", 2)) == 3 * (6 + 4)
    assert _reloaded(kb) == kb


def test_negation_over_new_atoms_falls_back_to_reload() -> None:
    """A rule reading a changed predicate through `not` is not delta-safe: the addition reloads and stays exact."""
    kb = KnowledgeBase.in_memory(
        _texts(lonely="lonely :- not recipient(nate).\nsad(R) :- recipient(R), not happy(R).\nhappy(alice).\n")
    )
    assert kb.atoms("lonely") == ((),)
    kb.add_entity("recipient", "Nate")
    assert kb.atoms("lonely") == ()
    assert ("nate",) in kb.atoms("sad")
    assert _reloaded(kb) == kb


def test_removal_then_addition() -> None:
    """After a removal (a full reload) additions are incremental again and still exact."""
    kb = KnowledgeBase.synthetic(3, 3)
    kb.remove_entity("person_2")
    kb.add_entity("recipient", "person 2")
    assert kb.incremental
    assert len(kb.requests()) == 9
    assert _reloaded(kb) == kb


def test_additions_do_not_reload(monkeypatch) -> None:
    """With the shipped rules an addition grounds only the new part: no new engine (no full reload) is built."""
    import kb.knowledge as knowledge

    base = KnowledgeBase.synthetic(20, 20)
    built = []
    original = knowledge.Engine

    def counting(*args, **kwargs):
        built.append(1)
        return original(*args, **kwargs)

    monkeypatch.setattr(knowledge, "Engine", counting)
    for k in range(5):
        base.add_entity("recipient", f"new {k}")
        base.add_entity("item", f"thing {k}")
    assert built == []
    assert len(base.requests()) == 25 * 25
    base.remove_entity("item_1")
    assert built == [1]
