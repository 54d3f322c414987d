"""The policy cache: solved policies kept in ``WORKSPACE/policies/<fingerprint>.policy``.

A policy is stored under the SHA-256 fingerprint of its POMDP
(:meth:`dialog.POMDP.fingerprint`), in SARSOP's XML format (so ``pomdpeval``
can check it), written atomically, with a binary copy ``<fingerprint>.npz``
beside it that loads in milliseconds even for thousands of long vectors (the
XML is the reference: without the ``.npz``, or if it does not fit, the XML is read). The XML always
holds the explicit vectors (SARSOP reads nothing else); the ``.npz`` of a symmetric solve's policy is
compact (``format`` 2): the few canonical vectors and, per plain vector, its canonical vector and
the renaming of slot values that unfolds it (:class:`dialog.pomdp._symmetry.RenamedVectors`);
expanding it is a gather, so the loaded vectors equal the solved ones bit for bit. An ``.npz`` of
the older plain layout (``vectors``, ``actions``) is still read; one of an unknown ``format`` is
ignored (the XML is read instead). A model seen before — the default domain at
start-up, a KB that grew back to a known size — then loads in milliseconds
instead of being solved again. A cached file that cannot be read, or that does
not fit the model, is solved again and replaced.

Shipped policies: a read-only directory (for the shipped domain, ``grammars/default/policies/``,
see :mod:`dialog.shipped`) may hold ``<fingerprint>.npz`` files, each with the ``recipe`` that
made it (a text naming the solve, such as ``"solve(max_iterations=8)"``). On a workspace miss,
:func:`get_or_solve` given ``shipped=`` and ``recipe=`` takes the shipped policy whose
fingerprint *and* recipe match — so it is the policy that solve would have computed, and never
one for a changed model — and reports ``origin="shipped"``. It is read in place each time (not
copied: the workspace's XML copy of a large policy takes longer to write than the shipped file
to read). The file is compact and exact: for a symmetric solve the compact form above, else the
distinct numbers of the vectors (float64) and, per entry, the index of its number (xz-compressed);
write one with :func:`ship_policy`.
"""

from __future__ import annotations

import io
import logging
import lzma
from importlib.resources.abc import Traversable
import os
import threading
import time
import zipfile
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dialog.pomdp._symmetry import RenamedVectors
from dialog.pomdp.errors import PolicyFileError
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.policyfile import read_policy, write_policy
from dialog.pomdp.problem import POMDP
from grammars import atomic_write, default_workspace

__all__ = ["CachedPolicy", "cached_policy", "get_or_solve", "npz_bytes", "policy_from_npz", "policy_path", "ship_policy",
           "shipped_policy", "store_policy"]

_log = logging.getLogger(__name__)

SolveFn = Callable[..., Any]
#: A directory of shipped policies: a path, or a package resource (``importlib.resources.files(...)``).
ShippedDir = str | os.PathLike[str] | Traversable


@dataclass(frozen=True, slots=True)
class CachedPolicy:
    """What :func:`get_or_solve` returns.

    Attributes:
        policy: the policy for the model.
        path: the cache file holding it (for a shipped policy, the shipped file).
        origin: ``"cache"`` (the workspace's), ``"shipped"`` (read from the shipped policies) or
            ``"solved in N s"``.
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
        """Whether the policy was loaded (from the workspace or the shipped ones) rather than solved."""
        return self.origin in ("cache", "shipped")


def policy_path(pomdp: POMDP, workspace: str | os.PathLike[str] | None = None) -> Path:
    """Where the policy of ``pomdp`` is cached: ``WORKSPACE/policies/<fingerprint>.policy``."""
    root = Path(workspace) if workspace is not None else default_workspace()
    return root / "policies" / f"{pomdp.fingerprint()}.policy"


def cached_policy(pomdp: POMDP, workspace: str | os.PathLike[str] | None = None) -> AlphaVectorPolicy | None:
    """The cached policy of ``pomdp``, or ``None`` if there is none (or it is unreadable or does not fit)."""
    return _load(policy_path(pomdp, workspace), pomdp)


#: Policies read from the cache, by file and version: agents of one domain (a web service's dialogs)
#: share one policy object instead of a copy each. A policy file is only ever replaced, never changed in
#: place, so a new version has a new key; the arrays are read-only, so no reader can spoil them for another.
_READ: OrderedDict[tuple[Any, ...], AlphaVectorPolicy] = OrderedDict()
_READ_LOCK = threading.Lock()
_READ_KEPT = 16


def _version(path: Path) -> tuple[Any, ...] | None:
    """``(path, mtime, size, inode)`` of the XML file and of its ``.npz`` beside it; ``None`` without the XML."""
    key: list[Any] = [str(path)]
    for part in (path, path.with_suffix(".npz")):
        try:
            st = part.stat()
        except OSError:
            if part == path:
                return None
            key.append(None)
            continue
        key.append((st.st_mtime_ns, st.st_size, st.st_ino))
    return tuple(key)


def _load(path: Path, pomdp: POMDP) -> AlphaVectorPolicy | None:
    version = _version(path)
    if version is not None:
        with _READ_LOCK:
            kept = _READ.get(version)
            if kept is not None:
                _READ.move_to_end(version)
        if kept is not None and kept.n_actions == pomdp.n_actions and kept.vectors.shape[1] == pomdp.n_states:
            return kept
    policy = _read(path, pomdp)
    if policy is not None and version is not None:
        for array in (policy.vectors, policy.actions):
            array.flags.writeable = False
        with _READ_LOCK:
            _READ[version] = policy
            while len(_READ) > _READ_KEPT:
                _READ.popitem(last=False)
    return policy


def _read(path: Path, pomdp: POMDP) -> AlphaVectorPolicy | None:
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
            if "format" in data:
                return _from_compact(data, pomdp)
            vectors = np.asarray(data["vectors"], dtype=np.float64)
            actions = np.asarray(data["actions"], dtype=np.int64)
        if vectors.ndim != 2 or vectors.shape[1] != pomdp.n_states:
            return None
        return AlphaVectorPolicy(vectors, actions, pomdp.n_actions)
    except (OSError, KeyError, ValueError, TypeError, IndexError, EOFError, zipfile.BadZipFile):
        return None


#: The ``format`` of a compact ``.npz`` (canonical vectors and renamings); a file of another
#: format is not read (the XML, or a new solve, stands in).
COMPACT_FORMAT = 2


def _compact_arrays(policy: AlphaVectorPolicy) -> dict[str, Any]:
    """The arrays of a compact ``.npz`` for a policy with a compact form (see :class:`RenamedVectors`)."""
    rv = policy.renamed
    assert rv is not None
    return {
        "format": np.asarray(COMPACT_FORMAT),
        "base": np.asarray(rv.base, dtype=np.float64),
        "base_index": rv.base_index,
        "frame_index": rv.frame_index,
        "renamings": rv.renamings,
        "n_values": np.asarray(rv.n_values, dtype=np.int64),
        "state_fixed": rv.state_fixed,
        "state_values": np.stack(rv.state_values).astype(np.int64),
        "actions": np.asarray(policy.actions, dtype=np.int32),
    }


def _from_compact(data: Any, pomdp: POMDP) -> AlphaVectorPolicy | None:
    """The policy of a compact ``.npz`` (``None`` for another format or one that does not fit ``pomdp``)."""
    if int(data["format"]) != COMPACT_FORMAT:
        return None
    n_values = tuple(int(x) for x in data["n_values"])
    state_values = np.asarray(data["state_values"], dtype=np.int64)
    rv = RenamedVectors(
        base=np.asarray(data["base"], dtype=np.float64),
        base_index=np.asarray(data["base_index"], dtype=np.int64),
        frame_index=np.asarray(data["frame_index"], dtype=np.int64),
        renamings=np.asarray(data["renamings"], dtype=np.int64),
        n_values=n_values,
        state_fixed=np.asarray(data["state_fixed"], dtype=np.int64),
        state_values=tuple(state_values),
    )
    actions = np.asarray(data["actions"], dtype=np.int64)
    n_s = pomdp.n_states
    if (rv.base.ndim != 2 or rv.base.shape[1] != n_s or rv.state_fixed.shape != (n_s,)
            or state_values.shape != (len(n_values), n_s) or rv.renamings.ndim != 2
            or rv.renamings.shape[1] != sum(n_values) or rv.base_index.shape != actions.shape
            or rv.frame_index.shape != actions.shape or actions.size == 0):
        return None
    if (rv.base_index.min() < 0 or rv.base_index.max() >= rv.base.shape[0] or rv.frame_index.min() < 0
            or rv.frame_index.max() >= rv.renamings.shape[0]):
        return None
    bounds = np.repeat(np.asarray(n_values, dtype=np.int64), n_values)  # each slot's values name its own values
    if rv.renamings.size and (rv.renamings.min() < 0 or (rv.renamings >= bounds[None, :]).any()):
        return None
    return AlphaVectorPolicy(rv.expand(), actions, pomdp.n_actions, rv)


def _check_fits(pomdp: POMDP, policy: AlphaVectorPolicy) -> None:
    """Raise ``ValueError`` unless ``policy`` has ``pomdp``'s states and actions."""
    if policy.n_states != pomdp.n_states or policy.n_actions != pomdp.n_actions:
        raise ValueError(
            f"policy for {policy.n_states} states / {policy.n_actions} actions does not fit a model with "
            f"{pomdp.n_states} / {pomdp.n_actions}"
        )


def store_policy(pomdp: POMDP, policy: AlphaVectorPolicy, workspace: str | os.PathLike[str] | None = None) -> Path:
    """Write ``policy`` as the cached policy of ``pomdp`` (atomically); return the file's path.

    Raises:
        ValueError: if the policy does not fit the model's states and actions.
    """
    _check_fits(pomdp, policy)
    return _store(policy_path(pomdp, workspace), policy)


def _store(path: Path, policy: AlphaVectorPolicy) -> Path:
    write_policy(policy, path, model=f"{path.stem}.pomdp")
    atomic_write(path.with_suffix(".npz"), npz_bytes(policy))
    return path


def npz_bytes(policy: AlphaVectorPolicy) -> bytes:
    """The cache's ``.npz`` of ``policy``: compact (format 2) when it has a compact form, else the plain
    ``vectors`` and ``actions``."""
    buffer = io.BytesIO()
    if policy.renamed is not None:
        np.savez_compressed(buffer, **_compact_arrays(policy))
    else:
        np.savez(buffer, vectors=policy.vectors, actions=policy.actions)
    return buffer.getvalue()


def policy_from_npz(data: bytes, pomdp: POMDP) -> AlphaVectorPolicy:
    """The policy of ``pomdp`` held in ``data``, the bytes of a cache ``.npz`` (:func:`npz_bytes`): how a
    policy travels between machines that share no file system.

    Raises:
        PolicyFileError: the bytes are no such file, or their policy does not fit ``pomdp``.
    """
    policy = _load_npz(io.BytesIO(data), pomdp)  # type: ignore[arg-type]
    if policy is None:
        raise PolicyFileError(f"the {len(data)} bytes are not a cached policy of this model "
                              f"({pomdp.n_states} states, {pomdp.n_actions} actions)", "<policy bytes>")
    return policy


def _shipped_file(directory: ShippedDir, pomdp: POMDP) -> Traversable:
    root: Traversable = directory if isinstance(directory, Traversable) else Path(directory)
    return root.joinpath(f"{pomdp.fingerprint()}.npz")


#: Shipped policies read so far in this process, by file, its size and time of change, and recipe
#: (a web service starts one agent per dialog, each of which would read and unpack the same file).
_SHIPPED_READ: dict[tuple[str, int, int, str], AlphaVectorPolicy | None] = {}


def shipped_policy(pomdp: POMDP, directory: ShippedDir, recipe: str) -> AlphaVectorPolicy | None:
    """The policy of ``pomdp`` shipped in ``directory`` and made with ``recipe``, or ``None``.

    ``None`` when there is no ``<fingerprint>.npz`` for the model, when it was made with another
    recipe, or when it is unreadable or does not fit the model's states and actions. A file on
    disk is read once per process while its size and time of change stay the same.
    """
    file = _shipped_file(directory, pomdp)
    if not isinstance(file, Path):
        return _read_shipped(pomdp, directory, recipe)
    try:
        stat = file.stat()
    except OSError:
        return None
    key = (str(file), stat.st_size, stat.st_mtime_ns, recipe)
    if key not in _SHIPPED_READ:
        if len(_SHIPPED_READ) > 64:
            _SHIPPED_READ.clear()
        _SHIPPED_READ[key] = _read_shipped(pomdp, directory, recipe)
    return _SHIPPED_READ[key]


def _read_shipped(pomdp: POMDP, directory: ShippedDir, recipe: str) -> AlphaVectorPolicy | None:
    try:
        with _shipped_file(directory, pomdp).open("rb") as handle, np.load(handle, allow_pickle=False) as data:
            if str(data["recipe"]) != recipe or str(data["fingerprint"]) != pomdp.fingerprint():
                return None
            if "format" in data:
                return _from_compact(data, pomdp)
            values = np.asarray(data["values"], dtype=np.float64)
            shape = tuple(int(x) for x in data["shape"])
            index = np.frombuffer(lzma.decompress(data["index_xz"].tobytes()), dtype=np.dtype(str(data["index_dtype"])))
            actions = np.asarray(data["actions"], dtype=np.int64)
        if len(shape) != 2 or index.size != shape[0] * shape[1] or (index.size and int(index.max()) >= values.size):
            return None
        vectors = values[index.reshape(shape)]
        if vectors.ndim != 2 or vectors.shape[1] != pomdp.n_states or actions.shape != (vectors.shape[0],):
            return None
        if actions.size and (actions.min() < 0 or actions.max() >= pomdp.n_actions):
            return None
        return AlphaVectorPolicy(vectors, actions, pomdp.n_actions)
    except (OSError, KeyError, ValueError, TypeError, IndexError, EOFError, lzma.LZMAError, zipfile.BadZipFile):
        return None


def ship_policy(pomdp: POMDP, policy: AlphaVectorPolicy, directory: str | os.PathLike[str], recipe: str) -> Path:
    """Write ``policy`` as the shipped policy of ``pomdp`` made with ``recipe``: ``directory/<fingerprint>.npz``
    (compressed; atomically). Returns the file's path.

    Raises:
        ValueError: if the policy does not fit the model's states and actions.
    """
    _check_fits(pomdp, policy)
    path = Path(directory) / f"{pomdp.fingerprint()}.npz"
    buffer = io.BytesIO()
    if policy.renamed is not None:
        np.savez_compressed(buffer, **_compact_arrays(policy), recipe=np.str_(recipe), fingerprint=np.str_(pomdp.fingerprint()))
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, buffer.getvalue())
        return path
    vectors = np.asarray(policy.vectors, dtype=np.float64)
    values, inverse = np.unique(vectors, return_inverse=True)
    dtype = np.uint16 if values.size <= 1 << 16 else np.uint32
    index = np.ascontiguousarray(inverse.reshape(vectors.shape), dtype=dtype)
    np.savez_compressed(
        buffer,
        values=values,
        index_xz=np.frombuffer(lzma.compress(index.tobytes(), preset=9), dtype=np.uint8),
        index_dtype=np.str_(np.dtype(dtype).str),
        shape=np.asarray(vectors.shape, dtype=np.int64),
        actions=np.asarray(policy.actions, dtype=np.int32),
        recipe=np.str_(recipe),
        fingerprint=np.str_(pomdp.fingerprint()),
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, buffer.getvalue())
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
    shipped: ShippedDir | None = None,
    recipe: str | None = None,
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
        time_limit, precision: of the default solver.
        progress: the default solver's progress callback (called with a
            ``dialog.pomdp.solver.SolveProgress`` after every trial and when done; e.g.
            ``dialog.pomdp.progress.SolveBars().callback("solving")``). A ``solve_fn`` of your own
            reports its own progress.
        shipped: a directory of shipped policies (see the module docstring), looked in on a
            workspace miss.
        recipe: how a miss would be solved (e.g. ``"solve(max_iterations=8)"``); a shipped policy
            is only taken when its recipe is the same. Default for the default solver:
            ``"solve(time_limit=T, precision=P)"``; with a ``solve_fn`` and no recipe, the shipped
            policies are not looked at.

    Returns:
        A :class:`CachedPolicy`. When the policy cannot be stored (a read-only workspace) it is
        still returned, with a warning logged and ``origin`` saying it was not cached.
    """
    began = time.perf_counter()
    path = policy_path(pomdp, workspace)
    policy = _load(path, pomdp)
    if policy is not None:
        return CachedPolicy(policy, path, "cache", time.perf_counter() - began)
    if recipe is None and solve_fn is None:
        recipe = f"solve(time_limit={time_limit:g}, precision={precision:g})"
    if shipped is not None and recipe is not None:
        policy = shipped_policy(pomdp, shipped, recipe)
        if policy is not None:
            where = Path(str(_shipped_file(shipped, pomdp)))
            return CachedPolicy(policy, where, "shipped", time.perf_counter() - began)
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
