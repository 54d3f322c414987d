"""The live dialogs of the web service: one :class:`dialog.agent.Agent` per session.

A :class:`SessionPool` opens a session with an agent of the registry (``"dual-track"`` by
default, or the condition of a participant's next trial), passes each user line to it and
records every turn and the outcome in the :class:`~dialog.web.store.StudyStore`::

    pool = SessionPool(workspace, store)
    opened = pool.open()                      # Opened(session, text, trial, trials)
    reply = pool.turn(opened.session, "bring coffee to nate")
    reply = pool.turn_heard(opened.session, audio)   # a spoken line: reply.heard says what was heard
    ...                                       # until reply.done
    pool.survey(opened.session, 4, 3, 0, 4)

Where a session's agent works: with a study of ``kb: per-session`` on a fresh copy of the
study's base domain (:func:`dialog.web.study.session_workspace`), else on the workspace itself,
which every session then shares: a name one dialog learns and confirms is in the workspace's KB
and lexicon for every later dialog. Sharing is safe: the KB and lexicon writes take the
workspace locks, an agent that meets a name another dialog added meanwhile takes that entity
over instead of failing, and a dialog that ends unconfirmed removes what it learned only when
no other dialog confirmed it or still uses it.

Opening a session on a shared workspace builds no agent: the pool keeps one never-started agent
per workspace and agent name, the prototype (built at the service's start by :meth:`SessionPool.warm`,
or by the first open of that agent), and a session's agent is its :meth:`~dialog.agent.Agent.clone`:
its own beliefs, history and journal over the prototype's KB snapshot, grammar, models and
policy (about a millisecond, where a build takes tens). So an open waits for no build, no solve
and no other session. The prototype is built again in the turn that confirms a dialog that
learned a name, before that reply is sent, so a session opened after it knows every name
confirmed before it opened;
it never knows a name that is unconfirmed (the prototype hides those like any agent,
:attr:`dialog.agent.Agent.hidden`). When the workspace's files change otherwise (an operator's
``kb add``, a dialog learning a name, the words a confirmed dialog learned), the next open
starts a rebuild in the background (at most one every two seconds) and is itself a clone of the
prototype as it was. A per-session study's sessions each build an agent on
their own copy.

Concurrency: the pool is thread-safe. Turns of one session run one at a time (a lock per
session); different sessions run in parallel. Agents for one workspace are built one at a time,
so a policy that is not cached yet is solved once while the other builders wait for it and
then read it from the cache; likewise the answers to "what is their name?" (which may learn the
name and re-solve the policy) of one workspace go one at a time. Ids are ``secrets.token_urlsafe(16)`` (128 random bits), so a
session cannot be found by guessing. At most ``Limits.max_sessions`` dialogs are live; one
idle for ``Limits.idle_seconds`` ends as if the person said "bye" (:meth:`SessionPool.start_sweeping`
looks for them on a timer; opening a session looks too).
"""

from __future__ import annotations

import dataclasses
import os
import secrets
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from dialog.web.errors import (
    InvalidRequest,
    LineTooLong,
    SessionDone,
    StorageFull,
    TooManyOpens,
    TooManySessions,
    TrialsDone,
    UnknownParticipant,
    UnknownSession,
    WebError,
)
from dialog.web.store import StudyStore, storage_full, utc_now

__all__ = [
    "DEFAULT_AGENT",
    "Limits",
    "Opened",
    "Reply",
    "SessionPool",
    "learned_json",
    "request_json",
]

#: The agent of a session that names none.
DEFAULT_AGENT = "dual-track"


@dataclass(frozen=True, slots=True)
class Limits:
    """The service's limits.

    Attributes:
        max_sessions: live dialogs at once; one more is refused (:class:`TooManySessions`).
        idle_seconds: a dialog without a turn for this long ends (as if the person said "bye").
        max_body_bytes: the largest request body the HTTP layer reads.
        max_input_chars: the longest user line (the agent's own ``max_input_chars`` by default).
        keep_runs: with a per-session study, the working copies of ended dialogs kept (the newest;
            the older are removed: the store has every turn).
        opens_per_minute: dialogs one client address may start in any minute (the HTTP layer's 429).
        max_sessions_per_client: live dialogs one client address may hold at once.
        sweep_seconds: how often the service looks for idle dialogs (default: a quarter of
            ``idle_seconds``, at most a minute), so they end on time whether or not anyone opens another.
        max_audio_bytes: the largest request body of a spoken turn (its recording); the default
            holds 20 seconds at 48 kHz, a browser's rate, and 65 at the 16 kHz the page sends.
        max_audio_seconds: the longest recording a spoken turn may carry (refused whole, not cut).

    Raises:
        ValueError: naming the field, for a value out of range.
    """

    max_sessions: int = 200
    idle_seconds: float = 1800.0
    max_body_bytes: int = 16 * 1024
    max_input_chars: int | None = None
    keep_runs: int = 20
    opens_per_minute: int = 30
    max_sessions_per_client: int = 20
    sweep_seconds: float | None = None
    max_audio_bytes: int = 2 * 1024 * 1024
    max_audio_seconds: float = 20.0

    def __post_init__(self) -> None:
        for name in ("max_sessions", "max_body_bytes", "opens_per_minute", "max_sessions_per_client", "max_audio_bytes"):
            value = getattr(self, name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"Limits.{name} must be a positive integer, found {value!r}")
        for name in ("idle_seconds", "sweep_seconds", "max_audio_seconds"):
            value = getattr(self, name)
            if value is None and name == "sweep_seconds":
                continue
            if (not isinstance(value, (int, float)) or isinstance(value, bool) or not value > 0
                    or value == float("inf")):
                raise ValueError(f"Limits.{name} must be a positive number, found {value!r}")
        chars = self.max_input_chars
        if chars is not None and (not isinstance(chars, int) or isinstance(chars, bool) or chars < 1):
            raise ValueError(f"Limits.max_input_chars must be a positive integer or None, found {chars!r}")
        if not isinstance(self.keep_runs, int) or isinstance(self.keep_runs, bool) or self.keep_runs < 0:
            raise ValueError(f"Limits.keep_runs must be an integer >= 0, found {self.keep_runs!r}")

    @property
    def sweep_interval(self) -> float:
        """Seconds between two looks for idle dialogs: ``sweep_seconds``, else ``min(60, idle_seconds / 4)``."""
        return self.sweep_seconds if self.sweep_seconds is not None else min(60.0, self.idle_seconds / 4)


def request_json(request: Any) -> dict[str, Any] | None:
    """``{"task", "item", "recipient"}`` of a :class:`kb.request.Request` (KB identifiers; item ``None``
    for a task without one), or ``None``."""
    if request is None:
        return None
    item = request.item if request.item not in (None, "none") else None
    return {"task": request.task, "item": item, "recipient": request.recipient}


def learned_json(learned: Any) -> list[dict[str, str]]:
    """``[{"kind", "identifier", "surface"}, ...]`` of the agent's :class:`dialog.agent.Learned` values."""
    return [{"kind": x.kind, "identifier": x.identifier, "surface": x.surface} for x in learned]


@dataclass(frozen=True, slots=True)
class Opened:
    """A new session: its id, the robot's first line, the trial (``None`` without a participant) and
    the robot's move (:attr:`dialog.agent.Response.action`, e.g. ``"reword"``)."""

    session: str
    text: str
    trial: int | None = None
    trials: int | None = None
    action: str | None = None

    def to_json(self) -> dict[str, Any]:
        """The JSON body of ``POST /api/sessions``."""
        return {"session": self.session, "text": self.text, "trial": self.trial, "trials": self.trials,
                "action": self.action}


@dataclass(frozen=True, slots=True)
class Reply:
    """The robot's answer to one line: its text, whether the dialog ended, the request, what it learned,
    whether the person confirmed the request, the robot's move (:attr:`dialog.agent.Response.action`:
    ``"ask-item"``, ``"confirm-recipient-bob"``, ``"augment-recipient"`` (asking for a name), ...) and,
    for a spoken line, what was heard (:func:`dialog.web.audio.heard_json`; ``None`` for a typed one)."""

    text: str
    done: bool
    request: dict[str, Any] | None
    learned: tuple[dict[str, str], ...]
    confirmed: bool = False
    action: str | None = None
    heard: dict[str, Any] | None = None

    def to_json(self) -> dict[str, Any]:
        """The JSON body of ``POST /api/sessions/{id}/turns``."""
        return {"text": self.text, "done": self.done, "request": self.request, "learned": list(self.learned),
                "confirmed": self.confirmed, "action": self.action, "heard": self.heard}


class _Live:
    """A live session: its agent, its lock and when it was last used (mutable; the pool's own)."""

    __slots__ = ("agent", "agent_name", "client", "id", "key", "last_used", "lock", "participant", "trial", "turns",
                 "unsaved")

    def __init__(self, id: str, agent: Any, agent_name: str, key: Path, participant: str | None, trial: int | None) -> None:
        self.id = id
        self.agent = agent
        self.agent_name = agent_name
        self.key = key
        self.participant = participant
        self.trial = trial
        self.turns = 0
        self.lock = threading.Lock()
        self.last_used = time.monotonic()
        #: ``(line, reply, turn stored)`` of a turn the agent answered but the store could not keep
        #: (a full disk): kept until stored, and answered again when the same line is sent again.
        self.unsaved: tuple[str, Reply, bool] | None = None
        self.client: str | None = None


#: An open looks whether the workspace's files changed (:func:`_stamp`) at most this often, in seconds.
_STAMP_SECONDS = 0.25

#: Background rebuilds of a workspace's prototypes start at most this often, in seconds.
_REBUILD_SECONDS = 2.0

#: The folders of a workspace whose files an agent reads (KB, lexicon, the journal of unconfirmed names).
_READ_FOLDERS = ("kb", "lexicon", ".journal")


def _stamp(workspace: Path) -> tuple[tuple[str, int, int, int], ...]:
    """What the files an agent reads look like now: ``(path, inode, size, mtime)`` of each file in
    :data:`_READ_FOLDERS` and of the workspace's YAML files, sorted; a few ``stat`` calls. Any write
    changes it (writes replace files, so the inode changes even within one clock tick)."""
    out = []
    for folder in ("", *_READ_FOLDERS):
        try:
            with os.scandir(workspace / folder) as entries:
                for entry in entries:
                    if folder == "" and not entry.name.endswith((".yaml", ".yml")):
                        continue
                    try:
                        st = entry.stat(follow_symlinks=False)
                    except OSError:
                        continue
                    out.append((f"{folder}/{entry.name}", st.st_ino, st.st_size, st.st_mtime_ns))
        except OSError:
            continue
    return tuple(sorted(out))


def _load_study(workspace: Path) -> Any:
    """The workspace's study config, or ``None`` (no study)."""
    from dialog.web import study

    return study.load_study(workspace)


def _session_workspace(workspace: Path, config: Any, session_id: str) -> Path:
    if config is None:
        return workspace
    from dialog.web.study import session_workspace

    return Path(session_workspace(workspace, config, session_id))


class SessionPool:
    """The live dialogs of one workspace (see the module docstring).

    Args:
        workspace: the workspace (a study's, with ``study/study.yaml``, or a plain one).
        store: where turns, outcomes and surveys are recorded.
        limits: the pool's limits.
        seed: seeds the agents (the k-th session gets ``seed + k``).
        agent_params: overrides of the agents' parameters (:func:`dialog.agent.load_agent_params`);
            the agents' JSON-lines transcripts are off unless ``{"transcript": True}`` (the store
            has the turns).
        default_agent: the agent of a session that names none and has no participant.
        study: the study config; default: read from the workspace (``None`` without a study).
        clock: seconds, for the idle expiry (tests pass a fake one).
        solve_workers: the processes that re-solve a policy after a dialog learned a name
            (:func:`dialog.ready.solve_pool`, shared by the pools of this process), so the solve
            never takes the interpreter from the other dialogs' turns; 0: a thread of this process.

    Raises:
        InvalidRequest: for an unknown ``default_agent``, or ``solve_workers`` not an integer >= 0.
    """

    def __init__(
        self,
        workspace: str | os.PathLike[str],
        store: StudyStore,
        *,
        limits: Limits | None = None,
        seed: int = 0,
        agent_params: Mapping[str, Any] | None = None,
        default_agent: str = DEFAULT_AGENT,
        study: Any = ...,
        clock: Callable[[], float] = time.monotonic,
        solve_workers: int = 1,
    ) -> None:
        if not isinstance(solve_workers, int) or isinstance(solve_workers, bool) or solve_workers < 0:
            raise InvalidRequest(f"solve_workers must be an integer >= 0, found {solve_workers!r}")
        self.solve_workers = solve_workers
        self.workspace = Path(workspace)
        self.store = store
        self._root = self.workspace.resolve()
        self.limits = limits or Limits()
        self.study = _load_study(self.workspace) if study is ... else study
        self._seed = seed
        self._params = {"transcript": False, **dict(agent_params or {})}
        self._clock = clock
        self._spec(default_agent)
        self.default_agent = default_agent
        self._live: dict[str, _Live] = {}
        self._reserved = 0
        self._reserving: dict[str, int] = {}  # opens under way per client
        self._opening: set[str] = set()  # ids of the sessions being opened
        self._created = 0
        self._guard = threading.Lock()  # the dicts and counters below
        self._builders: dict[Path, threading.Lock] = {}
        # One agent per (workspace, agent name), never started, that each session of a shared workspace
        # is cloned from: (generation it covers, files' stamp when built, agent); see _prototype.
        self._prototypes: dict[tuple[Path, str], tuple[int, Any, Any]] = {}
        self._generation: dict[Path, int] = {}  # confirmed dialogs so far, per workspace
        self._rebuilt_at: dict[Path, float] = {}  # when a background rebuild last started
        self._stamped: dict[Path, float] = {}  # when an open last looked at the workspace's files
        self._expired_at: float | None = None  # when an open last looked for idle dialogs (the pool's clock)
        self._refreshing: set[Any] = set()  # workspaces with a background rebuild (or recovery) under way
        self._learners: dict[Path, threading.Lock] = {}
        self._confirmed: dict[Path, set[str]] = {}
        self._param_cache: dict[str, Any] = {}
        self._max_chars: int | None = None
        self._closed = False
        self._ears: Any = None
        self._sweeper: threading.Thread | None = None
        self._stop_sweeping = threading.Event()

    # ----------------------------------------------------------------- helpers

    @staticmethod
    def _spec(name: str) -> Any:
        from dialog.experiments.agents import agent_names, get_agent

        if not isinstance(name, str) or name not in agent_names():
            raise InvalidRequest(f"unknown agent {name!r} (known: {', '.join(agent_names())})")
        return get_agent(name)

    @property
    def trials_per_participant(self) -> int:
        """Dialogs per participant: the study's, else 1."""
        return int(self.study.trials_per_participant) if self.study is not None else 1

    @property
    def max_input_chars(self) -> int:
        """The longest user line: the limit's, else the agents' ``max_input_chars`` (read once)."""
        if self.limits.max_input_chars is not None:
            return self.limits.max_input_chars
        if self._max_chars is None:
            from dialog.agent import load_agent_params

            self._max_chars = load_agent_params(self._params, workspace=self.workspace).max_input_chars
        return self._max_chars

    def live_count(self) -> int:
        """How many dialogs are live (not ended, not expired)."""
        with self._guard:
            return len(self._live)

    def _agent_params(self, spec: Any, workspace: Path) -> Any:
        """The agent parameters of ``spec`` (read once per agent name: every session's workspace has the
        same ``agent.yaml``, the workspace's own or the study base's copy)."""
        from dialog.agent import load_agent_params

        with self._guard:
            cached = self._param_cache.get(spec.name)
        if cached is not None:
            return cached
        params = load_agent_params(self._params, workspace=workspace)
        if spec.params is not None:  # a registered variant with manager parameters of its own
            params = dataclasses.replace(params, manager=dataclasses.replace(spec.params, max_turns=params.max_turns))
        with self._guard:
            self._param_cache[spec.name] = params
        return params

    def _build(self, workspace: Path, agent_name: str, session_id: str, seed: int) -> Any:
        """An agent on ``workspace``; agents of one workspace are built one at a time (see the module docstring)."""
        key = workspace.resolve()
        with self._guard:
            builder = self._builders.setdefault(key, threading.Lock())
        with builder:
            return self._build_agent(workspace, agent_name, session_id, seed)

    def _build_agent(self, workspace: Path, agent_name: str, session_id: str | None, seed: int,
                     recovered: Any = None) -> Any:
        """An agent on ``workspace`` (call with the workspace's builder lock held); ``session_id`` ``None``:
        a prototype, whose clones get their own ``keep_learned``; ``recovered`` as for the agent."""
        from dialog.agent import Agent

        spec = self._spec(agent_name)
        key = workspace.resolve()
        keep = None if session_id is None else (lambda learned: self._keeps(session_id, key, learned))
        return Agent(
            workspace, seed=seed, params=self._agent_params(spec, workspace), trigger=spec.trigger_factory(),
            keep_learned=keep, solve_pool=self._solve_pool(), recovered=recovered,
        )

    def _key(self, workspace: Path) -> Path:
        """``workspace`` resolved (the pool's own workspace without a system call)."""
        return self._root if workspace is self.workspace or workspace == self.workspace else workspace.resolve()

    def _shared(self, workspace: Path) -> bool:
        """Whether sessions on ``workspace`` are cloned from a prototype: every session of a shared
        workspace (a per-session study's copies are built one by one)."""
        return self._key(workspace) == self._root

    def _prototype(self, workspace: Path, agent_name: str) -> Any:
        """The never-started agent of ``agent_name`` on ``workspace`` that sessions are cloned from.

        Built on the first call for that agent (the service builds the default one at start,
        :meth:`warm`), rebuilt when a dialog ends confirmed (:meth:`_refresh`). When the workspace's
        KB, lexicon or journal files changed since it was built (an operator's ``kb add``, or a
        dialog learning a name), a rebuild starts in the background and this one is returned: the
        open does not wait for it. A name a dialog confirmed is in the prototype before that
        dialog's last reply is sent, so a session opened after that reply sees it."""
        key = self._key(workspace)
        now = time.monotonic()
        with self._guard:
            held = self._prototypes.get((key, agent_name))
            look = now - self._stamped.get(key, -1.0) >= _STAMP_SECONDS
            if look:
                self._stamped[key] = now
        if held is None:
            return self._rebuild(workspace, agent_name, 0)
        if look and held[1] != _stamp(key):
            self._refresh_later(workspace)
        return held[2]

    def _rebuild(self, workspace: Path, agent_name: str, wanted: int, recovered: Any = None) -> Any:
        """The prototype of ``agent_name`` on ``workspace``, built now unless the one held was built
        after the ``wanted``-th confirmed dialog (its generation); one build at a time per workspace.
        ``recovered``: as for :class:`dialog.agent.Agent` (``None``: the build recovers the workspace)."""
        key = workspace.resolve()
        with self._guard:
            builder = self._builders.setdefault(key, threading.Lock())
        with builder:
            with self._guard:
                held = self._prototypes.get((key, agent_name))
                if held is not None and held[0] >= wanted:
                    return held[2]
                generation = self._generation.get(key, 0)  # every confirmed dialog counted so far is on disk
            agent = self._build_agent(workspace, agent_name, None, self._seed, recovered)
            stamp = _stamp(key)  # after the build: what it wrote itself (a word for a new entity) is no change
            with self._guard:
                held = self._prototypes.get((key, agent_name))
                if held is None or held[0] <= generation:
                    self._prototypes[(key, agent_name)] = (generation, stamp, agent)
            return agent

    def _refresh(self, key: Path) -> None:
        """A dialog on workspace ``key`` that learned a name (or a word for a known thing) confirmed
        its request: rebuild the workspace's prototypes now, so every session opened from here on
        knows what it kept. Dialogs
        confirmed at the same time share one rebuild. Never raises: a prototype that cannot be rebuilt
        now is dropped (the next open of its agent builds one).

        The rebuild skips the recovery of dialogs that died in another process (it takes the
        lexicon's lock, which the other confirmed dialogs' word learning holds under load); the
        recovery follows in the background (:meth:`_recover_later`)."""
        from grammars import Recovery

        with self._guard:
            wanted = self._generation[key] = self._generation.get(key, 0) + 1
            names = sorted(name for k, name in self._prototypes if k == key)
        for name in names:
            try:
                self._rebuild(key, name, wanted, recovered=Recovery())
            except Exception:  # the dialog's reply stands; no session may read the stale prototype
                with self._guard:
                    held = self._prototypes.get((key, name))
                    if held is not None and held[0] < wanted:
                        del self._prototypes[(key, name)]
        self._recover_later(key)

    def _recover_later(self, key: Path) -> None:
        """In a background thread: take back what dialogs that died in another process left unconfirmed
        in workspace ``key`` (:func:`grammars.recover_workspace`), and rebuild the prototypes if that
        took anything back."""
        with self._guard:
            if ("recover", key) in self._refreshing or self._closed:
                return
            self._refreshing.add(("recover", key))

        def run() -> None:
            from grammars import recover_workspace

            try:
                undone = recover_workspace(key).undone
            except Exception:  # a lock held long: the next recovery (the next confirmed dialog's) tries again
                undone = ()
            finally:
                with self._guard:
                    self._refreshing.discard(("recover", key))
            if undone:
                self._refresh_later(key)

        threading.Thread(target=run, name="ccgdialog-prototype-recovery", daemon=True).start()

    def _refresh_later(self, workspace: Path) -> None:
        """Rebuild the prototypes of ``workspace`` in a background thread (one at a time per workspace,
        at most one start every :data:`_REBUILD_SECONDS`: a busy service learns words at every
        confirmed dialog, and a later open starts the next rebuild)."""
        key = workspace.resolve()
        now = time.monotonic()
        with self._guard:
            if key in self._refreshing or self._closed or now - self._rebuilt_at.get(key, -1e9) < _REBUILD_SECONDS:
                return
            self._refreshing.add(key)
            self._rebuilt_at[key] = now
            wanted = self._generation.get(key, 0) + 1
            names = sorted(name for k, name in self._prototypes if k == key)

        def run() -> None:
            try:
                with self._guard:  # counted as a change, so the prototypes held now are not new enough
                    self._generation[key] = max(self._generation.get(key, 0), wanted)
                for name in names:
                    self._rebuild(workspace, name, wanted)
            except Exception:  # a workspace that cannot be read now: the next open tries again
                pass
            finally:
                with self._guard:
                    self._refreshing.discard(key)

        threading.Thread(target=run, name="ccgdialog-prototype-rebuild", daemon=True).start()

    def _session_agent(self, workspace: Path, agent_name: str, session_id: str, seed: int) -> Any:
        """The agent of a new session: a clone of the workspace's prototype (a shared workspace), else built."""
        if not self._shared(workspace):
            return self._build(workspace, agent_name, session_id, seed)
        key = self._root
        spec = self._spec(agent_name)
        return self._prototype(workspace, agent_name).clone(
            seed, trigger=spec.trigger_factory(), keep_learned=lambda learned: self._keeps(session_id, key, learned))

    def _solve_pool(self) -> Any:
        """The process pool of the agents' background solves, or ``None`` (``solve_workers`` 0: threads)."""
        if self.solve_workers == 0:
            return None
        from dialog.ready import solve_pool

        return solve_pool(self.solve_workers)

    def _learner(self, key: Path) -> threading.Lock:
        with self._guard:
            return self._learners.setdefault(key, threading.Lock())

    def _keeps(self, session_id: str, key: Path, learned: Any) -> bool:
        """Whether an unconfirmed dialog must leave ``learned`` in the workspace: another dialog confirmed
        it, or a live one holds it (learned it too, or took it over)."""
        with self._guard:
            if learned.identifier in self._confirmed.get(key, set()):
                return True
            others = [s for s in self._live.values() if s.key == key and s.id != session_id]
        return any(x.identifier == learned.identifier for s in others for x in list(s.agent.learned))

    def unconfirmed_names(self, workspace: str | os.PathLike[str]) -> frozenset[str]:
        """The identifiers live dialogs on ``workspace`` learned and no dialog has confirmed: in its KB
        for now, but one visitor's, and undone if that dialog ends unconfirmed."""
        key = Path(workspace).resolve()
        with self._guard:
            confirmed = set(self._confirmed.get(key, set()))
            live = [s for s in self._live.values() if s.key == key]
        return frozenset(x.identifier for s in live for x in list(s.agent.learned) if x.identifier not in confirmed)

    def warm(self) -> str:
        """Build the default agent's prototype (:meth:`_prototype`; with a per-session study one agent
        on the base domain, thrown away) so the first session does not wait for a build or a policy;
        return the origin of its policy.

        A policy the agent took from the shipped ones is also written to the workspace's policy cache,
        which later agents read faster than the shipped (compressed) file; the prototype is then built
        again from the cache, whose arrays are read-only (its sessions share them).
        """
        config = self.study
        workspace = self.workspace
        if config is not None and getattr(config, "kb", "shared") == "per-session":
            from dialog.web.study import base_workspace

            workspace = base_workspace(self.workspace)
        if self._shared(workspace):  # the prototype the sessions are cloned from
            agent = self._prototype(workspace, self.default_agent)
        else:
            agent = self._build(workspace, self.default_agent, "warm-up", self._seed)
        solver = self._solve_pool()
        if solver is not None:  # start the solve workers now, not when the first name is learned
            solver.submit(os.getpid)
        from dialog.pomdp.cache import store_policy

        manager = agent.manager
        cached = False
        for origin, model, policy in ((agent.policy_origin, manager.dialog, manager.policy),
                                      (agent.knowledge_policy_origin, manager.knowledge, agent.knowledge_policy)):
            if origin == "shipped" and policy is not None:
                try:
                    store_policy(model.pomdp, policy, workspace)
                    cached = True
                except (OSError, ValueError):  # a read-only workspace: later agents read the shipped file
                    pass
        if cached and self._shared(workspace):
            with self._guard:
                self._prototypes.pop((workspace.resolve(), self.default_agent), None)
            self._prototype(workspace, self.default_agent)
        return str(agent.policy_origin)

    # ----------------------------------------------------------------- participants

    def add_participant(self) -> tuple[str, int]:
        """A new participant: a random id and the condition order of the next index (stored).

        Returns ``(id, trials)``; the order itself is not returned (participants do not see it).
        Without a study a participant has one dialog with the default agent.
        """
        participant = secrets.token_urlsafe(16)
        with self._guard:  # the index and the insert together: two participants never share an index
            index = self.store.participant_count()
            if self.study is not None:
                conditions = tuple(self.study.assign(index))
            else:
                conditions = (self.default_agent,)
            self.store.add_participant(participant, list(conditions))
        return participant, len(conditions)

    def _next_trial(self, participant: str) -> tuple[str, int, int]:
        """``(agent, trial, trials)`` of the participant's next dialog; call with the guard held."""
        row = self.store.participant(participant)
        if row is None:
            raise UnknownParticipant(f"no participant {participant!r}; join again to get an id")
        conditions = list(row["conditions"])
        trial = len(self.store.sessions(participant=participant)) + 1
        if trial > len(conditions):
            raise TrialsDone(f"participant {participant!r} has done all {len(conditions)} dialog(s); thank you")
        return conditions[trial - 1], trial, len(conditions)

    # ----------------------------------------------------------------- sessions

    def open(self, agent: str | None = None, participant: str | None = None, client: str | None = None) -> Opened:
        """Start a dialog: the agent ``agent`` (default :attr:`default_agent`) or the participant's next trial.

        ``client`` is who asks (the HTTP layer passes the client address); one client holds at most
        :attr:`Limits.max_sessions_per_client` live dialogs.

        Raises:
            InvalidRequest: an unknown agent, or an agent given with a participant (the
                assignment decides).
            UnknownParticipant: no such participant.
            TrialsDone: the participant has had all their dialogs.
            TooManySessions: :attr:`Limits.max_sessions` dialogs are live.
            TooManyOpens: ``client`` holds :attr:`Limits.max_sessions_per_client` live dialogs.
        """
        if participant is not None and agent is not None:
            raise InvalidRequest("a participant's dialogs use the agent of their assignment; leave 'agent' out")
        if agent is not None:
            self._spec(agent)
        now = self._clock()
        if self._expired_at is None or now - self._expired_at >= min(1.0, self.limits.idle_seconds / 4):  # the sweep does the rest
            self._expired_at = now
            self.expire()
        session_id = secrets.token_urlsafe(16)
        with self._guard:
            if self._closed:
                raise TooManySessions("the service is shutting down")
            if len(self._live) + self._reserved >= self.limits.max_sessions:
                raise TooManySessions(f"{self.limits.max_sessions} dialogs are under way; please try again in a few minutes")
            if client is not None:
                held = sum(1 for s in self._live.values() if s.client == client) + self._reserving.get(client, 0)
                if held >= self.limits.max_sessions_per_client:
                    raise TooManyOpens(f"you have {held} dialogs under way (at most {self.limits.max_sessions_per_client}); "
                                       "finish one, or wait until idle ones end", retry_after=min(60.0, self.limits.idle_seconds))
            trial = trials = None
            name = agent or self.default_agent
            if participant is not None:
                name, trial, trials = self._next_trial(participant)
                # the session row claims the trial at once, so a second tab gets the next one
                self.store.add_session(session_id, name, participant=participant, trial=trial)
            self._reserved += 1
            self._opening.add(session_id)
            if client is not None:
                self._reserving[client] = self._reserving.get(client, 0) + 1
            seed = self._seed + self._created
            self._created += 1
        try:
            if participant is None:
                self.store.add_session(session_id, name)
            workspace = _session_workspace(self.workspace, self.study, session_id)
            bot = self._session_agent(workspace, name, session_id, seed)
            text = bot.start()
            action = bot.turns[-1].get("action") if bot.turns else None  # start() logged its move
            self.store.add_turn(session_id, 0, None, text, action)
        except BaseException as exc:
            with self._guard:
                self._reserved -= 1
                self._opening.discard(session_id)
                self._unreserve(client)
            try:
                if self.store.session(session_id) is not None:
                    self.store.update_session(session_id, finished=utc_now())
            except (OSError, WebError):  # a full disk: the row stays unfinished, the error below says why
                pass
            if isinstance(exc, OSError) and not isinstance(exc, StorageFull) and storage_full(exc):
                raise StorageFull("the server's disk is full: no dialog can start now; please try again in a few minutes") from None
            raise
        live = _Live(session_id, bot, name, self._key(workspace), participant, trial)
        live.last_used = self._clock()
        live.client = client
        with self._guard:
            self._reserved -= 1
            self._opening.discard(session_id)
            self._unreserve(client)
            self._live[session_id] = live
        return Opened(session_id, text, trial, trials, action)

    def _unreserve(self, client: str | None) -> None:
        """One open of ``client`` is no longer under way (call with the guard held)."""
        if client is not None:
            left = self._reserving.get(client, 0) - 1
            if left > 0:
                self._reserving[client] = left
            else:
                self._reserving.pop(client, None)

    def _get(self, session_id: str) -> _Live:
        with self._guard:
            live = self._live.get(session_id)
        if live is not None:
            return live
        row = self._stored(session_id)
        if row["done"]:
            raise SessionDone("this dialog has ended; start a new one")
        raise UnknownSession(f"session {session_id!r} has expired; start a new one")

    def turn(self, session_id: str, text: str) -> Reply:
        """The robot's reply to ``text`` in session ``session_id`` (recorded as the next turn).

        Raises:
            UnknownSession: no such live session (never opened, or expired).
            SessionDone: the dialog has ended.
            InvalidRequest: ``text`` is not a non-empty string.
            LineTooLong: ``text`` is over :attr:`max_input_chars` (:func:`dialog.nlg.too_long` says so).
        """
        if not isinstance(text, str) or not text:
            raise InvalidRequest(f"text must be 1 to {self.max_input_chars} characters")
        from dialog.nlg import too_long

        refusal = too_long(text, self.max_input_chars)
        if refusal is not None:  # refused whole, in the robot's words; the agent does not hear it
            raise LineTooLong(refusal)
        return self._answer(session_id, text, lambda live: (text, live.agent.respond(text), None))

    def turn_heard(self, session_id: str, audio: Any) -> Reply:
        """The robot's reply to a spoken line: ``audio`` (16 kHz :class:`dialog.speech.Audio`, see
        :func:`dialog.web.audio.read_upload`) recognized with the model of the session's lexicon and
        answered with :meth:`dialog.agent.Agent.respond_heard`; the reply's ``heard`` says what was
        heard, and the turn is stored with the best hypothesis as the person's line.

        Raises:
            UnknownSession: no such live session (never opened, or expired).
            SessionDone: the dialog has ended.
            SpeechOff: this server cannot recognize speech.
        """
        from dialog.web.audio import Ears, heard_json

        with self._guard:
            if self._ears is None:
                self._ears = Ears(self.workspace)
            ears = self._ears

        def respond(live: _Live) -> tuple[str, Any, dict[str, Any]]:
            heard = ears.hear(live.key, live.agent, audio)
            return heard.text, live.agent.respond_heard(heard.hypotheses, spelled=heard.spelled is not None), heard_json(heard)

        return self._answer(session_id, None, respond)

    def _answer(self, session_id: str, text: str | None, respond: Callable[[_Live], tuple[str, Any, Any]]) -> Reply:
        """The reply ``respond(live)`` makes in session ``session_id``, under the session's lock, stored
        as its next turn; ``respond`` returns the person's line as stored, the agent's response and
        what was heard. ``text`` is the typed line (``None`` for a spoken one): sent again after a
        full disk, it gets the reply it had."""
        live = self._get(session_id)
        with live.lock:
            with self._guard:
                gone = self._live.get(session_id) is not live  # ended or expired while we waited
            if gone:
                self._get(session_id)  # raises SessionDone or UnknownSession (expired)
            agent = live.agent
            if live.unsaved is not None:
                kept = self._save_unsaved(live)
                if kept is not None and text is not None and kept[0] == text:  # the line sent again after a full disk
                    return kept[1]
            if agent.done:
                raise SessionDone("this dialog has ended; start a new one")
            live.last_used = self._clock()
            from dialog.manager import Augment

            confirmed_before = bool(agent.confirmed)
            if isinstance(agent.pending, Augment):
                # the answer to "what is their name?" may learn it: a KB and lexicon write and a policy
                # re-solve. Learners on one workspace go one at a time, so each solve has the processor
                # to itself (parallel solves share it and each may stop at its time cap, with a worse policy)
                with self._learner(live.key):
                    said, response, heard = respond(live)
            else:
                said, response, heard = respond(live)
            # a name a confirmed dialog kept is in the workspace now: every session opened after this reply
            # knows it (the words it learned are written too; the next open sees the files changed and
            # starts a rebuild in the background)
            grew = (agent.confirmed and (not confirmed_before or response.done) and bool(agent.learned or agent.aliases)
                    and self._shared(live.key))
            live.turns += 1
            live.last_used = self._clock()
            reply = Reply(response.text, response.done, request_json(response.request), tuple(learned_json(response.learned)),
                          bool(response.confirmed), response.action, heard)
            live.unsaved = (said, reply, False)
            try:
                self._save_unsaved(live)
            finally:
                if grew:
                    self._refresh(live.key)
            return reply

    def _save_unsaved(self, live: _Live) -> tuple[str, Reply, bool] | None:
        """Store the turn the agent answered last (and the outcome, when it ended the dialog); return
        what was stored. Call with the session's lock held.

        Raises:
            StorageFull: the disk is full; the turn stays in ``live.unsaved`` for the next try.
        """
        assert live.unsaved is not None
        text, reply, stored = live.unsaved
        try:
            if not stored:
                self.store.add_turn(live.id, live.turns, text, reply.text, reply.action)
                live.unsaved = (text, reply, True)
            if reply.done:
                self._finish(live, reply)
        except (OSError, StorageFull) as exc:
            if not storage_full(exc):
                raise
            raise StorageFull("the server's disk is full: your line was heard but could not be stored; "
                              "please send it again in a few minutes") from None
        kept, live.unsaved = live.unsaved, None
        return kept

    def _finish(self, live: _Live, reply: Reply) -> None:
        """Record the outcome and let the session go; a confirmed dialog's names are kept from now on."""
        self.store.finish_session(
            live.id, done=reply.done, confirmed=reply.confirmed, request=reply.request,
            learned=list(reply.learned), turns=live.turns,
        )
        with self._guard:
            if reply.confirmed:
                self._confirmed.setdefault(live.key, set()).update(x["identifier"] for x in reply.learned)
            self._live.pop(live.id, None)
        self._prune_runs()

    def _prune_runs(self) -> None:
        """With a per-session study: remove the copies of ended dialogs but the newest ``Limits.keep_runs``."""
        if self.study is None or getattr(self.study, "kb", "shared") != "per-session":
            return
        from dialog.web.study import prune_runs

        with self._guard:
            live = set(self._live) | set(self._opening)
        try:
            prune_runs(self.workspace, self.limits.keep_runs, live)
        except OSError:  # a copy that cannot be removed now goes with a later one
            pass

    def _end(self, live: _Live) -> None:
        """End an abandoned dialog as if the person said "bye" (what it learned unconfirmed is undone)."""
        if live.unsaved is not None:
            try:
                self._save_unsaved(live)
            except StorageFull:
                pass
        try:
            if not live.agent.done:
                live.agent.respond("bye")
        except Exception:  # an agent that cannot say goodbye still lets its session go
            pass
        try:  # the row first: a session that is no longer live has its end stored
            self.store.update_session(live.id, done=False, confirmed=False, learned=[], turns=live.turns, finished=utc_now())
        except WebError:
            pass
        with self._guard:
            self._live.pop(live.id, None)
        self._prune_runs()

    def expire(self) -> int:
        """End the dialogs idle for ``Limits.idle_seconds`` or more; return how many ended."""
        now = self._clock()
        with self._guard:
            idle = [s for s in self._live.values() if now - s.last_used >= self.limits.idle_seconds]
        ended = 0
        for live in idle:
            if not live.lock.acquire(blocking=False):
                continue  # a turn is running: not idle after all
            try:
                if now - live.last_used >= self.limits.idle_seconds:
                    self._end(live)
                    ended += 1
            finally:
                live.lock.release()
        return ended

    def start_sweeping(self) -> None:
        """End idle dialogs on a timer: a daemon thread calls :meth:`expire` every
        :attr:`Limits.sweep_interval` seconds until :meth:`close` (a second call does nothing), and
        removes the per-session copies of ended dialogs past ``Limits.keep_runs``."""
        with self._guard:
            if self._sweeper is not None or self._closed:
                return
            self._sweeper = threading.Thread(target=self._sweep, name="ccgdialog-idle-sweep", daemon=True)
        self._sweeper.start()

    def _sweep(self) -> None:
        self._prune_runs()  # copies an earlier server left
        while not self._stop_sweeping.wait(self.limits.sweep_interval):
            try:
                self.expire()
                self._prune_runs()
            except Exception:  # a sweep that fails (a store gone) tries again next time
                pass

    def close(self) -> None:
        """End every live dialog (unconfirmed names are undone), stop the idle sweep and refuse new dialogs."""
        self._stop_sweeping.set()
        with self._guard:
            self._closed = True
            live = list(self._live.values())
            sweeper = self._sweeper
        if sweeper is not None and sweeper is not threading.current_thread():
            sweeper.join(timeout=30)
        for session in live:
            with session.lock:
                self._end(session)

    # ----------------------------------------------------------------- reading and surveys

    def transcript(self, session_id: str) -> dict[str, Any]:
        """``{"session", "done", "confirmed", "turns": [{"user", "robot"}, ...], "request", "learned"}`` from the store.

        Raises:
            UnknownSession: no such session.
        """
        row = self._stored(session_id)
        turns = [{"user": t["user"], "robot": t["robot"]} for t in self.store.turns(session_id)]
        return {"session": session_id, "done": row["done"], "confirmed": row["confirmed"], "turns": turns,
                "request": row["request"], "learned": row["learned"], "trial": row["trial"]}

    def _stored(self, session_id: str) -> dict[str, Any]:
        """The stored row of ``session_id``.

        Raises:
            UnknownSession: no such session (or an id that is not a string).
        """
        row = self.store.session(session_id) if isinstance(session_id, str) else None
        if row is None:
            raise UnknownSession(f"no session {session_id!r}")
        return row

    def survey(
        self,
        session_id: str,
        q1: int,
        q2: int,
        q3: int,
        q4: int,
        intended_item: str | None = None,
        intended_recipient: str | None = None,
    ) -> None:
        """Store the survey of an ended dialog.

        Raises:
            UnknownSession: no such session.
            SessionDone: the dialog has not ended yet.
            SurveyExists: the dialog has its survey.
        """
        row = self._stored(session_id)
        if not row["done"]:
            raise SessionDone("the survey comes after the dialog; finish the dialog first")
        self.store.add_survey(session_id, q1, q2, q3, q4, intended_item=intended_item, intended_recipient=intended_recipient)
