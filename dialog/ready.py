"""A dialog policy ready at once after the robot learns a name, and the solve that replaces it.

Learning a name grows the dialog POMDP: every request that names the new entity is a new state,
its confirmation and its reports are new actions. Re-solving the grown model takes seconds on an
idle machine and tens of seconds on a busy one, and the person should not wait for it. So the agent
answers at once with :func:`mapped_policy` — the previous policy carried onto the grown model —
while a :class:`BackgroundSolve` runs the re-solve in a daemon thread, on objects of its own; the
agent takes its result at the start of a later turn, never in the middle of one
(:meth:`BackgroundSolve.install`).

The mapped policy holds every old vector twice. Once as it is, on the states it knew, the new
states valued at the vector's minimum (the warm start of :func:`dialog.pomdp.solver.extend_policy`).
Once renamed: a known entity of the same kind that takes part in exactly the same requests (an
*analog*; for a new person another person, not a room) is renamed to the new entity in states and
actions. The dialog models are symmetric in such values (the solver relies on it, see
:mod:`dialog.pomdp._symmetry`), so the renamed vectors are what the old policy knew about the
analog, said of the new entity: "is the delivery for Nate?" is valued as "is it for Bob?" was.
Without an analog the mapped policy is the plain warm start.

>>> from dialog.model import build_dialog_model
>>> from dialog.pomdp.solver import solve
>>> from kb import Request
>>> old = build_dialog_model([Request("delivery", i, r) for i in ("coffee", "tea") for r in ("ann", "bob")])
>>> new = build_dialog_model([Request("delivery", i, r) for i in ("coffee", "tea") for r in ("ann", "bob", "nate")])
>>> policy = mapped_policy(solve(old.pomdp, max_iterations=2).policy, old, new, "recipient", "nate")
>>> (policy.n_states, policy.n_actions) == (new.pomdp.n_states, new.pomdp.n_actions)
True
>>> analog(old, new, "recipient", "nate")
'ann'
"""

from __future__ import annotations

import atexit
import concurrent.futures
import dataclasses
import multiprocessing
import os
import secrets
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from dialog.model import UNKNOWN, DialogAction, DialogModel
from dialog.pomdp.policy import AlphaVectorPolicy
from kb.request import Request

__all__ = ["BackgroundSolve", "SolveCancelled", "analog", "mapped_policy", "running_solves", "shutdown_solve_pools",
           "solve_pool"]


class SolveCancelled(Exception):
    """Raised inside a background solve (at its next checkpoint) once it was cancelled."""


# --------------------------------------------------------------------------- the ready policy


def _without(request: Request, slot: str) -> Request:
    return dataclasses.replace(request, **{slot: None})  # type: ignore[arg-type]  # an absent slot is None


def analog(old: DialogModel, new: DialogModel, kind: str, entity: str) -> str | None:
    """A known value of slot ``kind`` of ``old`` that takes part in the same requests as ``entity``
    does in ``new`` (the first in the model's sorted order), or ``None`` when there is none.

    ``kind`` is the slot (``"item"`` or ``"recipient"``), ``entity`` the new value's identifier.
    """
    wanted = {_without(r, kind) for r in new.requests if getattr(r, kind) == entity}
    if not wanted:
        return None
    for value in old.slot_values.get(kind, ()):
        if value in (UNKNOWN, entity):
            continue
        if {_without(r, kind) for r in old.requests if getattr(r, kind) == value} == wanted:
            return value
    return None


def _renamed_action(action: DialogAction, kind: str, source: str, entity: str) -> DialogAction:
    if action.kind == "confirm" and action.slot == kind and action.value == source:
        return dataclasses.replace(action, value=entity)
    if action.request is not None and getattr(action.request, kind) == source:
        return dataclasses.replace(action, request=dataclasses.replace(action.request, **{kind: entity}))
    return action


def _maps(old: DialogModel, new: DialogModel, rename: Callable[[Request], Request],
          rename_action: Callable[[DialogAction], DialogAction]) -> tuple[list[int], list[int]]:
    """For each old state and action, its index in ``new`` after renaming (``-1``: none)."""
    states = [new._state_index.get(rename(r), -1) for r in old.requests] + [new.terminal]
    actions = [new._action_index.get(rename_action(a), -1) for a in old.action_info]
    return states, actions


def mapped_policy(policy: AlphaVectorPolicy, old: DialogModel, new: DialogModel, kind: str, entity: str) -> AlphaVectorPolicy:
    """``policy`` (of ``old``) carried onto ``new``, which adds ``entity`` to slot ``kind`` (see the
    module docstring): the old vectors as they are plus, when :func:`analog` finds a value to
    rename, the same vectors renamed to the new entity. Instant: no solving.

    Raises:
        dialog.pomdp.SolverError: when no vector survives the mapping (no action of ``policy``
            is left in ``new``).
    """
    from dialog.pomdp.solver import extend_policy  # late: the solver module loads scipy.linalg

    same_states, same_actions = _maps(old, new, lambda r: r, lambda a: a)
    plain = extend_policy(policy, same_states, new.pomdp.n_states, same_actions, new.pomdp.n_actions)
    source = analog(old, new, kind, entity)
    if source is None:
        return plain

    def rename(request: Request) -> Request:
        return dataclasses.replace(request, **{kind: entity}) if getattr(request, kind) == source else request

    states, actions = _maps(old, new, rename, lambda a: _renamed_action(a, kind, source, entity))
    renamed = extend_policy(policy, states, new.pomdp.n_states, actions, new.pomdp.n_actions)
    return AlphaVectorPolicy(np.vstack([plain.vectors, renamed.vectors]),
                             np.concatenate([plain.actions, renamed.actions]), new.pomdp.n_actions)


# --------------------------------------------------------------------------- the solve behind it


_RUNNING: dict[str, set[BackgroundSolve]] = {}
_RUNNING_LOCK = threading.Lock()


def running_solves(workspace: str | os.PathLike[str]) -> list[BackgroundSolve]:
    """The background solves of this process that write to ``workspace``'s policy cache and have not ended.

    An agent that is about to solve a model the cache lacks waits for them first: after a name was
    learned, the next agent on the grown KB (the web service's next session) would otherwise solve
    from scratch the model the background is about to cache.
    """
    with _RUNNING_LOCK:
        return [job for job in _RUNNING.get(str(Path(workspace).resolve()), ()) if job.running]


#: How much lower than the server the solve workers run (``os.nice``): a turn never waits behind a solve.
WORKER_NICENESS = 10

_POOLS: dict[int, concurrent.futures.ProcessPoolExecutor] = {}
_POOLS_LOCK = threading.Lock()
_FLAGS: list[str] = []  # the directory of this process's cancel flags, made on first use


#: How often a solve worker looks whether the process it solves for is still there (seconds).
OWNER_CHECK_SECONDS = 2.0


def _lower_priority(niceness: int, owner: int | None = None) -> None:
    """A solve worker's initializer: run at a lower priority than the process that serves turns, and
    end when that process (``owner``) is gone. A server killed with SIGKILL runs no exit handler, and
    its fork server and workers would otherwise stay, the workers holding the fork server's lifeline
    open (:func:`_end_with_owner`)."""
    try:
        os.nice(niceness)
    except (AttributeError, OSError):  # no nice on this platform, or not allowed: the same priority
        pass
    if owner is not None:
        threading.Thread(target=_end_with_owner, args=(owner,), name="owner-watch", daemon=True).start()


def _end_with_owner(owner: int) -> None:
    """Exit this worker at once when the process ``owner`` has ended (checked every
    :data:`OWNER_CHECK_SECONDS`); a solve under way is of no use to anyone then."""
    while True:
        time.sleep(OWNER_CHECK_SECONDS)
        try:
            os.kill(owner, 0)
        except ProcessLookupError:
            os._exit(0)
        except OSError:  # another user's process of that pid: the owner is gone too
            os._exit(0)


def solve_pool(workers: int = 1) -> concurrent.futures.ProcessPoolExecutor:
    """This process's pool of ``workers`` solve processes (one pool per size, made on first call and
    shut down at exit), for :class:`BackgroundSolve` ``pool=``.

    The workers are started by a fork server (``spawn`` where there is none) that has imported the
    agent already, so a new worker is ready in a fraction of a second and never inherits the
    threads or locks of a running server; each runs :data:`WORKER_NICENESS` steps nicer.

    Raises:
        ValueError: ``workers`` is not a positive integer.
    """
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"solve_pool: workers must be a positive integer, found {workers!r}")
    with _POOLS_LOCK:
        pool = _POOLS.get(workers)
        if pool is None:
            context: multiprocessing.context.BaseContext
            if "forkserver" in multiprocessing.get_all_start_methods():
                context = multiprocessing.get_context("forkserver")
                context.set_forkserver_preload(["dialog.agent"])
            else:
                context = multiprocessing.get_context("spawn")
            pool = concurrent.futures.ProcessPoolExecutor(workers, mp_context=context, initializer=_lower_priority,
                                                          initargs=(WORKER_NICENESS, os.getpid()))
            _POOLS[workers] = pool
        return pool


@atexit.register
def shutdown_solve_pools() -> None:
    """Cancel this process's background solves in worker processes and shut their pools down (a
    server that stops; also at exit). A later :func:`solve_pool` call makes a new pool.

    Without it, the interpreter's exit would wait for every queued solve to run to its end.
    """
    with _POOLS_LOCK:
        pools = list(_POOLS.values())
        _POOLS.clear()
    with _RUNNING_LOCK:
        jobs = [job for running in _RUNNING.values() for job in running if job._pool is not None]
    for job in jobs:
        job.cancel()
    for pool in pools:
        pool.shutdown(wait=False, cancel_futures=True)


def _flag_path() -> str:
    """A fresh path for one solve's cancel flag (the file exists once the solve is cancelled)."""
    with _POOLS_LOCK:
        if not _FLAGS:
            _FLAGS.append(tempfile.mkdtemp(prefix="ccgdialog-solves-"))
    return os.path.join(_FLAGS[0], secrets.token_hex(8) + ".cancel")


class _WorkerSide:
    """A background solve as its work sees it in a worker process: the checkpoint (the cancel flag
    file exists: :class:`SolveCancelled`), and the notes and recipes sent back with the result."""

    def __init__(self, flag: str) -> None:
        self.flag = flag
        self.notes: list[str] = []
        self.recipes: dict[str, str] = {}

    def checkpoint(self) -> None:
        if os.path.exists(self.flag):
            raise SolveCancelled("the background solve was cancelled")

    __call__ = checkpoint


_CANCELLED = "cancelled"


def _in_worker(work: Callable[[Any], Any], flag: str) -> tuple[Any, list[str], dict[str, str]] | str:
    """Run ``work`` in a worker process: ``(result, notes, recipes)``, or :data:`_CANCELLED`."""
    side = _WorkerSide(flag)
    try:
        side.checkpoint()  # cancelled while it waited for a worker
        return work(side), side.notes, side.recipes
    except SolveCancelled:
        return _CANCELLED


class BackgroundSolve:
    """One solve running in a daemon thread, or in a worker process, for one agent (mutable; the agent owns it).

    ``work(checkpoint)`` runs in the thread and returns the result; it calls ``checkpoint()``
    now and then (the solver's progress callback does), which raises :class:`SolveCancelled`
    once :meth:`cancel` was called, so a cancelled solve stops at its next trial and keeps nothing.
    The result is published, taken (:meth:`install`) and cancelled under one lock, so after
    :meth:`cancel` returns nothing of the solve is installed, and an install is never half done.

    With ``pool`` (a process pool such as :func:`solve_pool`) ``work`` runs in a worker process
    instead: it must pickle (a module-level function, or a :func:`functools.partial` of one), its
    ``checkpoint`` looks for a flag file :meth:`cancel` writes, and what it appends to
    ``checkpoint.notes`` and ``checkpoint.recipes`` comes back with the result into :attr:`notes`
    and :attr:`recipes`. Everything else (:meth:`install`, :meth:`cancel`, :attr:`ready`,
    :func:`running_solves`) is the same; :attr:`running` holds until the result is published here.

    Attributes:
        target: what the result is for (the agent keeps the dialog model it was started on, and
            installs only while that model is still the manager's).
        notes: lines the work wants said (a safety cap reached), read with the result.
        recipes: solve recipes per model fingerprint the work recorded (see :func:`dialog.agent.solve_recipe`).
    """

    def __init__(self, work: Callable[[Callable[[], None]], Any], target: Any = None, *, name: str = "background-solve",
                 workspace: str | os.PathLike[str] | None = None,
                 pool: concurrent.futures.Executor | None = None) -> None:
        self.target = target
        #: The policy the learner answers with while this solve runs; a new agent on the same model may
        #: borrow it instead of waiting for the solve (:meth:`dialog.agent.Agent`, a web service's next session).
        self.ready: Any = None
        self._key = None if workspace is None else str(Path(workspace).resolve())
        self.notes: list[str] = []
        self.recipes: dict[str, str] = {}
        self._work = work
        self._cancelled = threading.Event()
        self._lock = threading.Lock()
        self._result: Any = None
        self._ready = False
        self._installed = False
        self.error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._pool = pool
        self._future: concurrent.futures.Future[Any] | None = None
        self._flag: str | None = None
        self._ended = threading.Event()

    def start(self) -> BackgroundSolve:
        """Start the thread (with a pool: hand the work to a worker); return ``self``. With a ``workspace`` it is
        listed by :func:`running_solves` until it ends."""
        if self._key is not None:
            with _RUNNING_LOCK:
                _RUNNING.setdefault(self._key, set()).add(self)
        if self._pool is None:
            self._thread.start()
            return self
        self._flag = _flag_path()
        # Submitting may start a worker process (the first one waits for the fork server to import the
        # agent): a thread of its own does it, so the reply that started the solve is not held up.
        threading.Thread(target=self._submit, name=self._thread.name, daemon=True).start()
        return self

    def _submit(self) -> None:
        assert self._pool is not None and self._flag is not None
        if self._cancelled.is_set():
            self._end()
            return
        try:
            future = self._pool.submit(_in_worker, self._work, self._flag)
        except BaseException as exc:  # a pool shut down or broken: no solve, the ready policy goes on
            self.error = exc
            self._end()
            return
        self._future = future
        future.add_done_callback(self._collect)

    def _collect(self, future: concurrent.futures.Future[Any]) -> None:
        """The worker's answer arrived (or the submission was cancelled): publish it unless cancelled."""
        try:
            if future.cancelled():
                return
            exc = future.exception()
            if exc is not None:
                self.error = exc
                return
            answer = future.result()
            if answer == _CANCELLED:
                return
            result, notes, recipes = answer
            with self._lock:
                if not self._cancelled.is_set():
                    self.notes.extend(notes)
                    self.recipes.update(recipes)
                    self._result, self._ready = result, True
        finally:
            self._end()

    def _end(self) -> None:
        if self._key is not None:
            with _RUNNING_LOCK:
                _RUNNING.get(self._key, set()).discard(self)
        with self._lock:
            if self._flag is not None:
                try:
                    os.unlink(self._flag)
                except OSError:
                    pass
            self._ended.set()

    def checkpoint(self) -> None:
        """Raise :class:`SolveCancelled` if the solve was cancelled (called by the work)."""
        if self._cancelled.is_set():
            raise SolveCancelled("the background solve was cancelled")

    def _run(self) -> None:
        try:
            result = self._work(self.checkpoint)
        except SolveCancelled:
            return
        except BaseException as exc:  # kept for the agent to report; the dialog goes on with the ready policy
            self.error = exc
            return
        finally:
            if self._key is not None:
                with _RUNNING_LOCK:
                    _RUNNING.get(self._key, set()).discard(self)
        with self._lock:
            if not self._cancelled.is_set():
                self._result, self._ready = result, True

    @property
    def running(self) -> bool:
        """The thread has not ended yet (with a pool: the worker's answer has not been collected yet)."""
        if self._pool is not None:
            return self._flag is not None and not self._ended.is_set()
        return self._thread.is_alive()

    @property
    def cancelled(self) -> bool:
        return self._cancelled.is_set()

    def install(self, use: Callable[[Any], None]) -> bool:
        """Call ``use(result)`` if the solve finished, was not cancelled and was not installed
        before; all under the lock. Returns whether it did."""
        with self._lock:
            if not self._ready or self._installed or self._cancelled.is_set():
                return False
            use(self._result)
            self._installed = True
            return True

    def cancel(self) -> None:
        """Stop the solve at its next checkpoint; its result, if any, is never installed."""
        with self._lock:
            self._cancelled.set()
            if self._flag is not None and not self._ended.is_set():
                try:  # a running worker sees it at its next checkpoint
                    Path(self._flag).touch()
                except OSError:
                    pass
        future = self._future
        if future is not None:
            future.cancel()  # still waiting for a worker: it never starts

    def wait(self, timeout: float | None = None) -> bool:
        """Wait for the thread to end (at most ``timeout`` seconds); return whether it has."""
        if self._pool is not None:
            return self._flag is None or self._ended.wait(timeout)
        if self._thread.ident is not None:
            self._thread.join(timeout)
        return not self._thread.is_alive()
