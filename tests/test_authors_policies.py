"""The authors' SARSOP policies in our experiment (dialog.experiments.authors_policies): files in their
generator's names and order are checked against our model, re-indexed, and drive the same dialogs
as the policy they came from."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from dialog.experiments.authors_policies import AuthorsPolicyError, authors_file_stem, import_authors_policy
from dialog.experiments.profiles import get_profile
from dialog.experiments.runner import ExperimentConfig, run_experiment
from dialog.model import build_dialog_model, synthetic_requests
from dialog.pomdp import POMDP
from dialog.pomdp.cache import cached_policy, store_policy
from dialog.pomdp.cassandra import write_pomdp
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.policyfile import write_policy
from dialog.pomdp.solver import solve


def _ours(n: int) -> POMDP:
    return build_dialog_model(synthetic_requests(n, n), get_profile("paper").model_params({})).pomdp


def _their_names(n: int) -> tuple[list[str], list[str], list[str]]:
    """The authors' generator's states, actions and observations of an n x n one-task domain, in
    a scrambled state order (a re-indexing that only maps names in order would be caught)."""
    states = [f"t0_p{i}_r{j}" for i in range(n) for j in range(n)][::-1] + ["terminal"]
    actions = (["ask_t", "ask_p", "ask_r", "confirm_t0"] + [f"confirm_p{i}" for i in range(n)]
               + [f"confirm_r{j}" for j in range(n)] + [f"go_t0_p{i}_r{j}" for i in range(n) for j in range(n)])
    observations = ["t0"] + [f"p{i}" for i in range(n)] + [f"r{j}" for j in range(n)] + ["yes", "no", "none"]
    return states, actions, observations


def _ours_name(kind: str, name: str) -> str | None:
    """Our name of one of their names, worked out by hand from the two naming schemes."""
    if kind == "state":
        if name == "terminal":
            return "TERMINAL"
        _, p, r = name.split("_")
        return f"delivery-item{int(p[1:]) + 1}-person{int(r[1:]) + 1}"
    if kind == "action":
        table = {"ask_p": "ask-item", "ask_r": "ask-recipient"}
        if name in table:
            return table[name]
        if name.startswith("confirm_p"):
            return f"confirm-item-item{int(name[9:]) + 1}"
        if name.startswith("confirm_r"):
            return f"confirm-recipient-person{int(name[9:]) + 1}"
        if name.startswith("go_"):
            return "report-" + str(_ours_name("state", name[3:]))
        return None
    table = {"t0": "task-delivery", "yes": "yes", "no": "no", "none": "none"}
    if name in table:
        return table[name]
    return f"item-item{int(name[1:]) + 1}" if name[0] == "p" else f"recipient-person{int(name[1:]) + 1}"


def _write_theirs(ours: POMDP, policy: AlphaVectorPolicy, n: int, directory: Path, *, spoil: bool = False) -> None:
    """Write ``ours`` and ``policy`` as the authors' files: their names, their order, their two
    task actions (which our one-task model lacks: identity, no-information, cost 1)."""
    states, actions, observations = _their_names(n)
    S = [ours.states.index(str(_ours_name("state", s))) for s in states]
    Z = [ours.observations.index(str(_ours_name("obs", z))) for z in observations]
    transitions, obs, rewards = [], [], []
    for a in actions:
        mine = _ours_name("action", a)
        if mine is None:
            transitions.append(sp.csr_array(np.eye(len(states))))
            obs.append(np.tile(np.eye(len(observations))[-1], (len(states), 1)))
            rewards.append(np.full(len(states), -1.0))
            continue
        k = ours.actions.index(mine)
        transitions.append(sp.csr_array(ours.transitions[k].toarray()[np.ix_(S, S)]))
        obs.append(ours.observation_probs[k][np.ix_(S, Z)])
        rewards.append(ours.rewards[k][S])
    o = np.array(obs)
    if spoil:
        o[1, 0] = np.roll(o[1, 0], 1)  # ask_p's observations at one state moved by one
    theirs = POMDP(tuple(states), tuple(actions), tuple(observations), tuple(transitions), o, np.array(rewards),
                   ours.discount, ours.start[S], (states.index("terminal"),))
    stem = authors_file_stem(n, n)
    write_pomdp(theirs, directory / f"{stem}.pomdp")
    A = {ours.actions.index(str(_ours_name("action", a))): i for i, a in enumerate(actions) if _ours_name("action", a) is not None}
    vectors = np.vstack([policy.vectors[:, S], np.full((1, len(states)), -1e6)])  # one vector of ask_t, never best
    acts = np.array([A[int(a)] for a in policy.actions] + [actions.index("ask_t")])
    write_policy(AlphaVectorPolicy(vectors, acts, len(actions)), directory / f"{stem}.policy")


@pytest.fixture(scope="module")
def solved() -> dict[int, tuple[POMDP, AlphaVectorPolicy]]:
    """Our paper-profile models of 2x2 and 3x3 and short solves of them."""
    out = {}
    for n in (2, 3):
        model = _ours(n)
        out[n] = (model, solve(model, time_limit=60, max_iterations=3).policy)
    return out


def test_a_policy_in_their_names_comes_back_as_ours(solved: dict, tmp_path: Path) -> None:
    """Re-indexed vectors equal the original ones state by state; the ask_t vector is left out."""
    model, policy = solved[2]
    _write_theirs(model, policy, 2, tmp_path)
    got = import_authors_policy(tmp_path, model, (2, 2), tmp_path / "cache")
    assert (got.vectors, got.left_out) == (len(policy.actions), 1)
    assert got.largest_difference < 1e-9
    back = cached_policy(model, tmp_path / "cache")
    assert back is not None
    order = np.lexsort(policy.vectors.T)
    order_back = np.lexsort(back.vectors.T)
    assert np.allclose(back.vectors[order_back], policy.vectors[order])
    assert list(back.actions[order_back]) == list(policy.actions[order])


def test_a_different_model_is_refused_with_its_file_and_matrix(solved: dict, tmp_path: Path) -> None:
    model, policy = solved[2]
    _write_theirs(model, policy, 2, tmp_path, spoil=True)
    with pytest.raises(AuthorsPolicyError, match=r"122\.pomdp: not our model of the 2x2 domain: the observations of ask_p differ"):
        import_authors_policy(tmp_path, model, (2, 2), tmp_path / "cache")


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(AuthorsPolicyError, match=r"133\.pomdp: no such file"):
        import_authors_policy(tmp_path, _ours(3), (3, 3), tmp_path / "cache")


def test_the_experiment_runs_the_same_dialogs_with_the_imported_policies(solved: dict, tmp_path: Path) -> None:
    """The authors' cycle at 2x2 (growing to 3x3) with our solved policies, once from our cache and once
    written in the authors' format and imported: trial for trial the same records."""
    for n, (model, policy) in solved.items():
        _write_theirs(model, policy, n, tmp_path)
        store_policy(model, policy, tmp_path / "ours")
    common = dict(trials=12, sizes=((2, 2),), batches=2, agents=("dual-track", "baseline-2"), profile="paper", goal_mix="paper")
    ours = run_experiment(ExperimentConfig(**common, policy_dir=str(tmp_path / "ours")), jobs=1, progress=False)  # type: ignore[arg-type]
    theirs = run_experiment(ExperimentConfig(**common, policy_dir=str(tmp_path / "out"), authors_policies=str(tmp_path)),  # type: ignore[arg-type]
                            jobs=1, progress=False)
    from dataclasses import asdict

    assert [dict(asdict(r), seconds=0) for r in theirs.records] == [dict(asdict(r), seconds=0) for r in ours.records]
    assert [i.shape for i in theirs.imported] == [(2, 2), (3, 3)]
    assert not ours.imported


def test_authors_policies_are_flat_observation_level_policies() -> None:
    with pytest.raises(ValueError, match="flat policies of the observation level"):
        ExperimentConfig(trials=4, sizes=((2, 2),), batches=1, agents=("dual-track",), profile="tuned", policy="summary",
                         authors_policies="somewhere")
