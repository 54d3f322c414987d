"""Witness pruning of a policy to its reachable beliefs (``dialog.pomdp.prune``) and ``pomdp solve --prune``.

The defining property of the exact prune (every witness kept): at every collected belief the pruned
policy takes the full policy's action, with its value. A budget keeps the witnesses the runs use
most. The prune is seeded and deterministic; ``auto`` prunes only a large unfolded symmetric set.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.sparse as sp

from dialog.cli import main
from dialog.model import build_dialog_model, synthetic_requests
from dialog.pomdp import prune as prune_module
from dialog.pomdp.cassandra import read_pomdp, write_pomdp
from dialog.pomdp.evaluate import simulate
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.policyfile import read_policy
from dialog.pomdp.problem import POMDP
from dialog.pomdp.prune import prune_policy, reachable_beliefs, witness_prune
from dialog.pomdp.solver import solve


def _guess_pomdp() -> POMDP:
    """Two hidden states and a terminal one: ``listen`` hears the state right with probability 0.85 and
    keeps it; ``guess0`` / ``guess1`` end the episode (+1 if right, -1 if wrong)."""
    stay = sp.csr_array(np.eye(3))
    end = sp.csr_array(np.array([[0.0, 0.0, 1.0]] * 3))
    obs = np.zeros((3, 3, 3))
    obs[0] = [[0.85, 0.15, 0.0], [0.15, 0.85, 0.0], [0.0, 0.0, 1.0]]
    obs[1, :, 2] = obs[2, :, 2] = 1.0  # a guess hears "done"
    rewards = np.array([[-0.1, -0.1, 0.0], [1.0, -1.0, 0.0], [-1.0, 1.0, 0.0]])
    return POMDP(("s0", "s1", "end"), ("listen", "guess0", "guess1"), ("hear0", "hear1", "done"),
                 (stay, end, end), obs, rewards, 0.95, np.array([0.5, 0.5, 0.0]), terminal=(2,))


#: b = (p, 1 - p, 0): v0 = 2p - 1, v1 = 1 - 2p, v2 = 0.5, v3 = 0.2 (below v2 everywhere),
#: v4 = 2.1p - 1.2 (below v0 everywhere).
GUESS_POLICY = AlphaVectorPolicy(
    np.array([[1.0, -1.0, 0.0], [-1.0, 1.0, 0.0], [0.5, 0.5, 0.0], [0.2, 0.2, 0.0], [0.9, -1.2, 0.0]]),
    np.array([1, 2, 0, 0, 1]), 3)


def test_the_witnesses_of_a_tiny_pomdp_are_the_vectors_that_win_somewhere_reachable() -> None:
    """From p = 0.5 the policy listens (v2 is best for 0.25 < p < 0.75) and reaches p = 0.85 or 0.15 after
    one observation, where v0 or v1 is best and it guesses; a random listen from there reaches 0.97 or
    0.03 (v0 / v1 again) or 0.5. So the witnesses are v0, v1, v2, kept in order; v3 and v4 win nowhere."""
    pomdp = _guess_pomdp()
    beliefs, weights = reachable_beliefs(pomdp, GUESS_POLICY, episodes=200, epsilon=0.2, seed=0)
    p = np.round(beliefs[:, 0], 4)
    assert {0.5, 0.85, 0.15} <= set(p.tolist())
    assert np.all(beliefs[:, 2] == 0)  # no belief wholly in the terminal state
    assert weights[p == 0.5].sum() >= 200  # every run acts at the start belief
    pruned = prune_policy(pomdp, GUESS_POLICY, episodes=200, epsilon=0.2, max_vectors=None)
    assert pruned.vectors.tolist() == GUESS_POLICY.vectors[:3].tolist()
    assert pruned.actions.tolist() == [1, 2, 0]


def test_a_budget_keeps_the_witnesses_that_win_the_most_weight() -> None:
    """With weights given by hand (beliefs won by v0, v2, v1, v1): a budget of 2 starts from the heaviest
    witness (a quarter of the budget, at least one), then adds the witness of the most weight among the
    beliefs the kept set gets wrong; equal weights go to the lower index; the kept vectors keep their
    order."""
    beliefs = np.array([[0.9, 0.1, 0.0], [0.5, 0.5, 0.0], [0.2, 0.8, 0.0], [0.1, 0.9, 0.0]])  # v0, v2, v1, v1
    assert witness_prune(GUESS_POLICY, beliefs, np.array([5.0, 1.0, 1.0, 1.0]), max_vectors=2).vectors.tolist() == [
        [1.0, -1.0, 0.0], [-1.0, 1.0, 0.0]]  # v0 (5); v0 gets v1's beliefs (2) and v2's (1) wrong: v1
    assert witness_prune(GUESS_POLICY, beliefs, np.array([1.0, 3.0, 1.0, 1.0]), max_vectors=1).actions.tolist() == [0]
    # v0, v1 and v2 weigh 2 each: v0 first; with it v1's and v2's beliefs go wrong (2 each): v1
    assert witness_prune(GUESS_POLICY, beliefs, np.array([2.0, 2.0, 1.0, 1.0]), max_vectors=2).actions.tolist() == [1, 2]


def test_ties_go_to_the_lowest_index() -> None:
    """At p = 0.75 v0 and v2 are both worth 0.5: v0 (the lower index) is the witness."""
    assert witness_prune(GUESS_POLICY, np.array([[0.75, 0.25, 0.0]])).actions.tolist() == [1]


@pytest.fixture(scope="module")
def solved():
    """A counted solve of the 3x3 dialog domain: its unfolded set (a few hundred vectors)."""
    pomdp = build_dialog_model(synthetic_requests(3, 3)).pomdp
    return pomdp, solve(pomdp, max_iterations=8).policy


def test_the_exact_prune_acts_as_the_full_policy_at_every_collected_belief(solved) -> None:
    """Every witness kept: the pruned policy's action and value equal the full one's at each belief
    collected (runs and successors, the same seed), and every kept vector is the argmax at one of them."""
    pomdp, full = solved
    beliefs, _ = reachable_beliefs(pomdp, full, episodes=300, seed=4)
    pruned = prune_policy(pomdp, full, episodes=300, seed=4, max_vectors=None)
    assert pruned.vectors.shape[0] < full.vectors.shape[0]
    for b in beliefs:
        assert pruned.action(b) == full.action(b)
        assert abs(pruned.value(b) - full.value(b)) <= 1e-12  # the same vector; the product may round apart
    # the witnesses as the prune computes them: one product for all beliefs, ties to the lowest index
    # (one belief at a time the products may round apart at exact ties between renamed vectors)
    winners = np.unique(np.argmax(beliefs @ full.vectors.T, axis=1))
    assert np.array_equal(pruned.vectors, full.vectors[winners])


def test_a_budgeted_prune_keeps_only_witnesses_and_their_decisions(solved) -> None:
    """Under a budget every kept vector is still a witness, and wherever a belief's argmax was kept the
    pruned policy acts as the full one."""
    pomdp, full = solved
    beliefs, _ = reachable_beliefs(pomdp, full, episodes=300, seed=4)
    exact = prune_policy(pomdp, full, episodes=300, seed=4, max_vectors=None)
    budget = exact.vectors.shape[0] // 2
    pruned = prune_policy(pomdp, full, episodes=300, seed=4, max_vectors=budget)
    assert pruned.vectors.shape[0] <= budget
    kept = {v.tobytes() for v in pruned.vectors}
    assert kept <= {v.tobytes() for v in exact.vectors}
    served = [b for b in beliefs if full.vectors[full.best(b)].tobytes() in kept]
    assert served
    assert all(pruned.action(b) == full.action(b) for b in served)


def test_a_budgeted_prune_simulates_to_the_full_reward_within_noise(solved) -> None:
    """Cut to a third of its witnesses, the 3x3 policy earns the full policy's reward on the same
    seeded runs, within the two 95% intervals."""
    pomdp, full = solved
    exact = prune_policy(pomdp, full, max_vectors=None)
    pruned = prune_policy(pomdp, full, max_vectors=exact.vectors.shape[0] // 3)
    a = simulate(pomdp, full, sims=2000, seed=1)
    b = simulate(pomdp, pruned, sims=2000, seed=1)
    assert b.mean >= a.mean - (a.half_width + b.half_width)


def test_the_prune_is_deterministic_under_its_seed(solved) -> None:
    """The same seed gives the same beliefs and vectors; another seed other beliefs."""
    pomdp, full = solved
    one, w1 = reachable_beliefs(pomdp, full, episodes=200, seed=0)
    two, w2 = reachable_beliefs(pomdp, full, episodes=200, seed=0)
    assert np.array_equal(one, two) and np.array_equal(w1, w2)
    other, _ = reachable_beliefs(pomdp, full, episodes=200, seed=1)
    assert not (one.shape == other.shape and np.array_equal(one, other))
    a = prune_policy(pomdp, full, episodes=200, max_vectors=50)
    b = prune_policy(pomdp, full, episodes=200, max_vectors=50)
    assert np.array_equal(a.vectors, b.vectors) and np.array_equal(a.actions, b.actions)


def test_auto_prunes_only_a_large_unfolded_set(solved, monkeypatch) -> None:
    """``none`` and ``auto`` below the threshold or without a compact form give the policy itself; ``auto``
    above it prunes; an unknown mode is an error naming the choices."""
    pomdp, full = solved
    plain = AlphaVectorPolicy(full.vectors, full.actions, full.n_actions)
    assert prune_policy(pomdp, full, "none") is full
    assert prune_policy(pomdp, full, "auto") is full  # a few hundred vectors
    monkeypatch.setattr(prune_module, "MAX_VECTORS", 10)
    assert prune_policy(pomdp, plain, "auto") is plain  # no compact form: not an unfolded set
    assert prune_policy(pomdp, full, "auto").vectors.shape[0] < full.vectors.shape[0]
    with pytest.raises(ValueError, match="auto, reachable, none"):
        prune_policy(pomdp, full, "all")


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"episodes": 0}, "episodes must be at least 1"),
    ({"epsilon": 1.5}, r"epsilon must be in \[0, 1\]"),
])
def test_bad_arguments_are_refused(solved, kwargs, message) -> None:
    """Bad sample sizes and exploration rates are refused with the value found."""
    pomdp, full = solved
    with pytest.raises(ValueError, match=message):
        reachable_beliefs(pomdp, full, **kwargs)


def test_witness_prune_refuses_beliefs_of_another_shape() -> None:
    """Beliefs over another number of states, a weight per belief missing, or a budget of 0 are errors."""
    with pytest.raises(ValueError, match=r"beliefs must be an array \(n, 3\)"):
        witness_prune(GUESS_POLICY, np.ones((2, 4)) / 4)
    with pytest.raises(ValueError, match="weights"):
        witness_prune(GUESS_POLICY, np.ones((2, 3)) / 3, np.ones(3))
    with pytest.raises(ValueError, match="max_vectors"):
        witness_prune(GUESS_POLICY, np.ones((2, 3)) / 3, max_vectors=0)


def test_the_solve_command_prunes_on_request(tmp_path, capsys) -> None:
    """``pomdp solve --prune none`` writes every vector, ``--prune reachable`` the witnesses, each file read
    back by the project's reader with the count the JSON reports; ``auto`` keeps a small set whole."""
    model = tmp_path / "d33.pomdp"
    write_pomdp(build_dialog_model(synthetic_requests(3, 3)).pomdp, model)
    pomdp = read_pomdp(model)
    counts = {}
    for mode in ("none", "reachable", "auto"):
        out = tmp_path / f"{mode}.policy"
        argv = ["pomdp", "solve", str(model), "--time", "1", "-o", str(out), "--json", "--quiet", "--prune", mode]
        assert main(argv) == 0
        data = json.loads(capsys.readouterr().out)
        assert read_policy(out, pomdp=pomdp).vectors.shape[0] == data["written_vectors"]
        counts[mode] = (data["n_vectors"], data["written_vectors"])
    assert counts["none"][0] == counts["none"][1]
    assert counts["reachable"][1] < counts["reachable"][0]
    if counts["auto"][0] <= prune_module.MAX_VECTORS:
        assert counts["auto"][1] == counts["auto"][0]
    with pytest.raises(SystemExit):
        main(["pomdp", "solve", str(model), "-o", str(tmp_path / "x.policy"), "--prune", "some"])
    assert "invalid choice: 'some'" in capsys.readouterr().err
