"""The policy cache: solved policies kept in ``WORKSPACE/policies/<fingerprint>.policy``.

A policy is stored under the SHA-256 fingerprint of its POMDP
(:meth:`dialog.POMDP.fingerprint`), in SARSOP's XML format (so ``pomdpeval``
can check it), written atomically, with a binary copy ``<fingerprint>.npz``
beside it that loads in milliseconds even for thousands of long vectors (the
XML is the reference: without the ``.npz``, or if it does not fit, the XML is read). A model seen before — the default domain at
start-up, a KB that grew back to a known size — then loads in milliseconds
instead of being solved again. A cached file that cannot be read, or that does
not fit the model, is solved again and replaced.
"""

from __future__ import annotations

import io
import logging
import os
import time
import zipfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dialog.pomdp.errors import PolicyFileError
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.policyfile import read_policy, write_policy
from dialog.pomdp.problem import POMDP
from grammars import atomic_write, default_workspace

__all__ = ["CachedPolicy", "cached_policy", "get_or_solve", "policy_path", "store_policy"]

_log = logging.getLogger(__name__)

SolveFn = Callable[..., Any]


@dataclass(frozen=True, slots=True)
class CachedPolicy:
    """What :func:`get_or_solve` returns.

    Attributes:
        policy: the policy for the model.
        path: the cache file holding it.
        origin: ``"cache"`` or ``"solved in N s"``.
        seconds: time spent in this call (loading or solving and storing).
        solve_result: what the solve function returned when it ran (e.g. a
            ``dialog.pomdp.solver.SolveResult`` with bounds), ``None`` for a cache hit.
    """

    policy: AlphaVectorPolicy
    path: Path
    origin: str
    seconds: float
    solve_result: Any = None

    @property
    def from_cache(self) -> bool:
        """Whether the policy was loaded rather than solved."""
        return self.origin == "cache"


def policy_path(pomdp: POMDP, workspace: str | os.PathLike[str] | None = None) -> Path:
    """Where the policy of ``pomdp`` is cached: ``WORKSPACE/policies/<fingerprint>.policy``."""
    root = Path(workspace) if workspace is not None else default_workspace()
    return root / "policies" / f"{pomdp.fingerprint()}.policy"


def cached_policy(pomdp: POMDP, workspace: str | os.PathLike[str] | None = None) -> AlphaVectorPolicy | None:
    """The cached policy of ``pomdp``, or ``None`` if there is none (or it is unreadable or does not fit)."""
    return _load(policy_path(pomdp, workspace), pomdp)


def _load(path: Path, pomdp: POMDP) -> AlphaVectorPolicy | None:
    fast = _load_npz(path.with_suffix(".npz"), pomdp)
    if fast is not None and path.is_file():
        return fast
    try:
        return read_policy(path, pomdp=pomdp)
    except FileNotFoundError:
        return None
    except (PolicyFileError, OSError, ValueError) as exc:
        _log.warning("ignoring unusable cached policy %s: %s", path, exc)
        return None


def _load_npz(path: Path, pomdp: POMDP) -> AlphaVectorPolicy | None:
    try:
        with np.load(path, allow_pickle=False) as data:
            vectors = np.asarray(data["vectors"], dtype=np.float64)
            actions = np.asarray(data["actions"], dtype=np.int64)
        if vectors.ndim != 2 or vectors.shape[1] != pomdp.n_states:
            return None
        return AlphaVectorPolicy(vectors, actions, pomdp.n_actions)
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):
        return None


def store_policy(pomdp: POMDP, policy: AlphaVectorPolicy, workspace: str | os.PathLike[str] | None = None) -> Path:
    """Write ``policy`` as the cached policy of ``pomdp`` (atomically); return the file's path.

    Raises:
        ValueError: if the policy does not fit the model's states and actions.
    """
    if policy.n_states != pomdp.n_states or policy.n_actions != pomdp.n_actions:
        raise ValueError(
            f"policy for {policy.n_states} states / {policy.n_actions} actions does not fit a model with "
            f"{pomdp.n_states} / {pomdp.n_actions}"
        )
    return _store(policy_path(pomdp, workspace), policy)


def _store(path: Path, policy: AlphaVectorPolicy) -> Path:
    write_policy(policy, path, model=f"{path.stem}.pomdp")
    buffer = io.BytesIO()
    np.savez(buffer, vectors=policy.vectors, actions=policy.actions)
    atomic_write(path.with_suffix(".npz"), buffer.getvalue())
    return path


def _default_solver(time_limit: float, precision: float, progress: Callable[..., None] | None) -> SolveFn:
    from dialog.pomdp.solver import solve  # imported late: the solver is only needed on a cache miss

    def run(pomdp: POMDP, warm_start: AlphaVectorPolicy | None = None) -> Any:
        return solve(pomdp, time_limit=time_limit, precision=precision, warm_start=warm_start, progress=progress)

    return run


def get_or_solve(
    pomdp: POMDP,
    workspace: str | os.PathLike[str] | None = None,
    solve_fn: SolveFn | None = None,
    warm_start: AlphaVectorPolicy | None = None,
    *,
    time_limit: float = 10.0,
    precision: float = 1e-3,
    progress: Callable[..., None] | None = None,
) -> CachedPolicy:
    """The policy of ``pomdp`` from the cache, else solved, stored and returned.

    Args:
        pomdp: the model.
        workspace: the workspace directory (default: :func:`grammars.default_workspace`).
        solve_fn: called as ``solve_fn(pomdp, warm_start=warm_start)`` on a miss; returns an
            :class:`AlphaVectorPolicy` or an object with a ``policy`` attribute (a
            ``SolveResult``). Default: :func:`dialog.pomdp.solver.solve` with ``time_limit``,
            ``precision`` and ``progress``.
        warm_start: passed to ``solve_fn`` on a miss (e.g. the previous policy extended to a grown KB).

    Returns:
        A :class:`CachedPolicy`. When the policy cannot be stored (a read-only workspace) it is
        still returned, with a warning logged and ``origin`` saying it was not cached.
    """
    began = time.perf_counter()
    path = policy_path(pomdp, workspace)
    policy = _load(path, pomdp)
    if policy is not None:
        return CachedPolicy(policy, path, "cache", time.perf_counter() - began)
    fn = solve_fn if solve_fn is not None else _default_solver(time_limit, precision, progress)
    result = fn(pomdp, warm_start=warm_start)
    solved = result if isinstance(result, AlphaVectorPolicy) else result.policy
    if solved.n_states != pomdp.n_states or solved.n_actions != pomdp.n_actions:
        raise ValueError(
            f"the solve function returned a policy for {solved.n_states} states / {solved.n_actions} actions, "
            f"the model has {pomdp.n_states} / {pomdp.n_actions}"
        )
    try:
        _store(path, solved)
        stored = ""
    except OSError as exc:
        # a read-only or broken workspace must not throw away a policy that took seconds to solve
        _log.warning("could not cache the policy in %s: %s", path, exc)
        stored = f" (not cached: {exc.strerror or exc})"
    seconds = time.perf_counter() - began
    return CachedPolicy(solved, path, f"solved in {seconds:.2f} s{stored}", seconds, result)
