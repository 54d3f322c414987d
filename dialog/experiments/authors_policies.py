"""The authors' own SARSOP policies, run in our experiment: how much of a result is the policy.

The paper's experiment code (see :mod:`dialog.experiments.authors`) ships, beside its generator,
the models and the SARSOP policies it ran with: ``1NN.pomdp`` and ``1NN.policy`` for one task, ``N``
items and ``N`` recipients (``144`` for ``|KB|`` 17, ``155`` for 26 and for 17's grown model, ...).
Their models are the ``paper`` profile's models exactly, up to names and order; so their policies
can drive our cycle, and what differs between their figures and ours can be measured policy by
policy. This module reads such a pair, checks that the model is the one our profile builds for that
shape (every transition, observation and reward, to 1e-9), re-indexes the policy's alpha vectors to
our states and actions and puts it in a policy cache, where the experiment finds it instead of
solving (``ccgdialog experiment --authors-policies DIR``).

Their generator's names: states ``t0_pI_rJ`` and ``terminal``; actions ``ask_t``, ``ask_p``,
``ask_r``, ``confirm_t0``, ``confirm_pI``, ``confirm_rJ``, ``go_t0_pI_rJ``; observations ``t0``,
``pI``, ``rJ``, ``yes``, ``no``, ``none`` (``I``, ``J`` from 0). Our single-task models have no
task question: a vector whose action is ``ask_t`` or ``confirm_t0`` is left out, and the count is
reported. The files are read from the directory the user names; none is part of this project.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["AuthorsPolicyError", "ImportedPolicy", "authors_file_stem", "import_authors_policy"]

#: Models must agree this closely (their files print probabilities with 0.1 % steps as decimals).
TOLERANCE = 1e-9


class AuthorsPolicyError(ValueError):
    """An authors' model or policy file that is missing, unreadable, or not our model."""


@dataclass(frozen=True, slots=True)
class ImportedPolicy:
    """One imported policy: the shape, the files, vectors kept and left out, the largest model difference."""

    shape: tuple[int, int]
    pomdp_file: str
    policy_file: str
    vectors: int
    left_out: int
    largest_difference: float


def authors_file_stem(n_items: int, n_recipients: int) -> str:
    """The authors' generator's file name of a shape: one task, then items, then recipients.

    >>> authors_file_stem(5, 5)
    '155'
    """
    return f"1{n_items}{n_recipients}"


_STATE = re.compile(r"t0_p(\d+)_r(\d+)")


def _state(name: str) -> str | None:
    if name == "terminal":
        return "TERMINAL"
    m = _STATE.fullmatch(name)
    return None if m is None else f"delivery-item{int(m.group(1)) + 1}-person{int(m.group(2)) + 1}"


def _action(name: str) -> str | None:
    if name == "ask_p":
        return "ask-item"
    if name == "ask_r":
        return "ask-recipient"
    m = re.fullmatch(r"confirm_([pr])(\d+)", name)
    if m is not None:
        return f"confirm-item-item{int(m.group(2)) + 1}" if m.group(1) == "p" else f"confirm-recipient-person{int(m.group(2)) + 1}"
    if name.startswith("go_"):
        state = _state(name[3:])
        return None if state is None or state == "TERMINAL" else f"report-{state}"
    return None  # ask_t, confirm_t0: no task question in a one-task model


def _observation(name: str) -> str:
    if name == "t0":
        return "task-delivery"
    m = re.fullmatch(r"([pr])(\d+)", name)
    if m is not None:
        return f"item-item{int(m.group(2)) + 1}" if m.group(1) == "p" else f"recipient-person{int(m.group(2)) + 1}"
    return name


def _index(names: tuple[str, ...], wanted: str | None, what: str, path: Path) -> int:
    if wanted is None or wanted not in names:
        raise AuthorsPolicyError(f"{path}: the {what} {wanted!r} is not in our model of this shape")
    return names.index(wanted)


def import_authors_policy(
    directory: str | os.PathLike[str], ours: Any, shape: tuple[int, int], cache: str | os.PathLike[str]
) -> ImportedPolicy:
    """Read ``DIRECTORY/1NN.pomdp`` and ``1NN.policy``, check the model equals ``ours`` (a
    :class:`dialog.pomdp.POMDP` of that shape) and store the re-indexed policy in ``cache`` (a
    directory whose ``policies/`` the experiment's policy cache reads).

    Raises:
        AuthorsPolicyError: a file is missing or unreadable, a name does not map, or the models differ
            (the message names the file, the matrix and the largest difference).
    """
    from dialog.pomdp.cache import store_policy
    from dialog.pomdp.cassandra import read_pomdp
    from dialog.pomdp.errors import POMDPError
    from dialog.pomdp.policy import AlphaVectorPolicy
    from dialog.pomdp.policyfile import read_policy

    stem = authors_file_stem(*shape)
    model_path, policy_path = Path(directory) / f"{stem}.pomdp", Path(directory) / f"{stem}.policy"
    for path in (model_path, policy_path):
        if not path.is_file():
            raise AuthorsPolicyError(f"{path}: no such file (the authors' {shape[0]}x{shape[1]} model and policy are {stem}.pomdp and {stem}.policy)")
    try:
        theirs = read_pomdp(model_path)
        policy = read_policy(policy_path, pomdp=theirs)
    except (POMDPError, OSError) as exc:
        raise AuthorsPolicyError(str(exc)) from None
    if len(theirs.states) != len(ours.states):
        raise AuthorsPolicyError(f"{model_path}: {len(theirs.states)} states, our {shape[0]}x{shape[1]} model has {len(ours.states)}")
    S = [_index(ours.states, _state(s), "state", model_path) for s in theirs.states]
    A = {i: _index(ours.actions, _action(a), "action", model_path) for i, a in enumerate(theirs.actions) if _action(a) is not None}
    Z = [_index(ours.observations, _observation(z), "observation", model_path) for z in theirs.observations]
    if sorted(A.values()) != list(range(ours.n_actions)):
        raise AuthorsPolicyError(f"{model_path}: its actions do not cover our model's {ours.n_actions} actions")
    largest = 0.0
    for theirs_a, ours_a in A.items():
        for what, mine, other in (
            ("transition", ours.transitions[ours_a].toarray()[np.ix_(S, S)], theirs.transitions[theirs_a].toarray()),
            ("observation", ours.observation_probs[ours_a][np.ix_(S, Z)], theirs.observation_probs[theirs_a]),
            ("reward", ours.rewards[ours_a][S], theirs.rewards[theirs_a]),
        ):
            diff = float(np.max(np.abs(mine - other)))
            if diff > TOLERANCE:
                raise AuthorsPolicyError(
                    f"{model_path}: not our model of the {shape[0]}x{shape[1]} domain: the {what}s of "
                    f"{theirs.actions[theirs_a]} differ by up to {diff:.3g} (is the profile 'paper'?)"
                )
            largest = max(largest, diff)
    if abs(theirs.discount - ours.discount) > TOLERANCE:
        raise AuthorsPolicyError(f"{model_path}: discount {theirs.discount:g}, ours {ours.discount:g}")
    keep = [k for k in range(len(policy.actions)) if int(policy.actions[k]) in A]
    if not keep:
        raise AuthorsPolicyError(f"{policy_path}: no vector of a question or report our model has")
    vectors = np.zeros((len(keep), ours.n_states))
    vectors[:, S] = policy.vectors[keep]
    actions = np.array([A[int(policy.actions[k])] for k in keep], dtype=np.int64)
    store_policy(ours, AlphaVectorPolicy(vectors, actions, ours.n_actions), cache)
    return ImportedPolicy(shape, str(model_path), str(policy_path), len(keep), len(policy.actions) - len(keep), largest)
