"""Human-participant studies: presets, the study's domain, participant assignment and per-session workspaces.

The paper's human-participant section compares the dual-track agent with a baseline on delivery
requests that people make up from cards of 7 items and 7 people, of which 2 items and 2 people
are unknown to the robot (so about 1 - (5/7)^2 = 49% of requests need no new name). Each dialog
is followed by a four-statement survey (0 = strongly disagree .. 4 = strongly agree).

* :data:`PRESETS` — ``paper-robot`` (within-subject: each participant talks to the dual track
  and to a static-KB agent, two trials in counterbalanced order) and ``paper-mturk``
  (between-subject: the dual track or the fixed-N = 8 agent, one trial, balanced assignment).
* :func:`init_study` — writes ``W/study/study.yaml`` and the study's base domain
  ``W/study/base/`` (the shipped default domain with its 5 items and 5 people; the cards add
  :data:`UNKNOWN_ITEMS` and :data:`UNKNOWN_PEOPLE`), solves its policies once (and the policies
  of the domains a dialog can grow into by learning card names), so no participant waits.
* :func:`load_study` — the :class:`StudyConfig` of a workspace, or ``None`` without a study.
* :func:`assign` — the condition order of the index-th participant (seeded, balanced blocks).
* :func:`session_workspace` — where a session's agent works: a fresh copy of the base domain
  at ``W/study/runs/<session>/`` (``kb: per-session``, every participant meets the same KB as in
  the paper) or ``W`` itself (``kb: shared``).

>>> PRESETS["paper-robot"].design, PRESETS["paper-robot"].conditions
('within', ('dual-track', 'static'))
>>> [PRESETS["paper-robot"].assign(i) for i in range(4)].count(("dual-track", "static"))
2
"""

from __future__ import annotations

import dataclasses
import errno
import itertools
import os
import random
import re
import shutil
import tempfile
import time
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from dialog.errors import DialogError, DialogFileError
from grammars import WorkspaceFileError, atomic_write, read_workspace_text

__all__ = [
    "Card",
    "DESIGNS",
    "KB_MODES",
    "NEGATIVE_QUESTIONS",
    "PRESETS",
    "QUESTIONS",
    "SCALE",
    "StudyConfig",
    "StudyError",
    "StudyFileError",
    "UNKNOWN_ITEMS",
    "UNKNOWN_PEOPLE",
    "assign",
    "base_workspace",
    "good_direction",
    "init_study",
    "load_study",
    "parse_study",
    "prune_runs",
    "session_workspace",
    "study_dir",
    "validate_session_id",
]

#: The survey statements of the paper, Q1-Q4.
QUESTIONS: tuple[str, ...] = (
    "The task was easy",
    "The robot understood me",
    "The robot frustrated me",
    "I would use the robot in the future",
)
#: The statements worded against the robot: for these "strongly disagree" is the good answer.
NEGATIVE_QUESTIONS: frozenset[str] = frozenset({"The robot frustrated me"})


def good_direction(question: str) -> int:
    """``+1`` when agreeing with ``question`` speaks for the robot, ``-1`` when disagreeing does
    (a statement of :data:`NEGATIVE_QUESTIONS`, or one that says the robot frustrated or annoyed).

    >>> [good_direction(q) for q in QUESTIONS]
    [1, 1, -1, 1]
    """
    text = question.strip().lower()
    if question in NEGATIVE_QUESTIONS or any(word in text for word in ("frustrat", "annoy", "confus")):
        return -1
    return 1


#: The response labels, 0 .. 4.
SCALE: tuple[str, ...] = ("strongly disagree", "disagree", "neutral", "agree", "strongly agree")
#: The study designs.
DESIGNS: tuple[str, ...] = ("within", "between")
#: Where a session's agent learns: a fresh copy of the base domain, or the workspace itself.
KB_MODES: tuple[str, ...] = ("per-session", "shared")
#: The items of the cards the base domain does not know (unknown words of the shipped lexicon).
UNKNOWN_ITEMS: tuple[str, ...] = ("latte", "muffin")
#: The people of the cards the base domain does not know (unknown words of the shipped lexicon).
UNKNOWN_PEOPLE: tuple[str, ...] = ("Nate", "Priya")

_STUDY_DIR = "study"
_CONFIG_FILE = "study.yaml"
_VERSION = 1
#: A session id is one path component: what ``secrets.token_urlsafe`` makes (letters, digits, - and _).
_SESSION_ID = re.compile(r"[A-Za-z0-9_-]{1,128}")
#: What a session's copy of the base domain leaves out (policies are hard-linked instead).
_NOT_COPIED = frozenset({"policies", "study", "transcripts"})


class StudyError(DialogError, ValueError):
    """A study that cannot be made, read or run as asked (an existing study, a bad preset or session id)."""


class StudyFileError(DialogFileError, StudyError):
    """A ``study.yaml`` that cannot be read: rendered ``path:line:col: message``, the line and a caret."""


@dataclass(frozen=True, slots=True)
class Card:
    """One card shown to participants: an item or a person.

    Attributes:
        id: the KB identifier (for a name the base KB lacks: the one it gets when learned,
            :func:`kb.make_identifier` of the name, e.g. ``"Nate"`` -> ``nate``).
        name: the name on the card.
        known: whether the base KB knows it.
    """

    id: str
    name: str
    known: bool

    def to_json(self) -> dict[str, Any]:
        """``{"id", "name", "known"}``."""
        return {"id": self.id, "name": self.name, "known": self.known}


@dataclass(frozen=True, slots=True)
class StudyConfig:
    """A study: its design, conditions, cards and survey.

    Attributes:
        preset: ``"paper-robot"``, ``"paper-mturk"`` or ``"custom"``.
        design: ``"within"`` (every participant meets every condition, counterbalanced) or
            ``"between"`` (one condition each, balanced).
        conditions: agent names of :mod:`dialog.experiments.agents` (``"dual-track"``, ``"static"``,
            ``"fixed-8"`` ...), the first being the agent under study.
        trials_per_participant: dialogs per participant (the number of conditions within, 1 between).
        kb: ``"per-session"`` (each dialog on a fresh copy of the base domain) or ``"shared"``.
        items, people: the cards.
        questions: the survey statements, Q1 first.
        scale: the response labels, 0 first.
        seed: seeds the assignment of participants to condition orders.

    Raises:
        StudyError: naming the field, for a value out of its range.
    """

    preset: str
    design: str
    conditions: tuple[str, ...]
    trials_per_participant: int
    kb: str = "per-session"
    items: tuple[Card, ...] = ()
    people: tuple[Card, ...] = ()
    questions: tuple[str, ...] = QUESTIONS
    scale: tuple[str, ...] = SCALE
    seed: int = 0

    def __post_init__(self) -> None:
        problem = _config_problem({f.name: getattr(self, f.name) for f in dataclasses.fields(self)})
        if problem is not None:
            raise StudyError(f"study {problem[0]}: {problem[1]}")

    @property
    def cards(self) -> dict[str, list[dict[str, Any]]]:
        """``{"items": [{"id", "name", "known"}, ...], "people": [...]}`` (a fresh dict each time)."""
        return {"items": [c.to_json() for c in self.items], "people": [c.to_json() for c in self.people]}

    @property
    def shown_cards(self) -> dict[str, list[dict[str, Any]]]:
        """The cards as participants may see them: ``{"items": [{"id", "name"}, ...], "people": [...]}``,
        sorted by name, with nothing that tells a name the robot knows from one it does not."""
        return {kind: sorted(({"id": c.id, "name": c.name} for c in cards), key=lambda c: (c["name"].casefold(), c["id"]))
                for kind, cards in (("items", self.items), ("people", self.people))}

    def assign(self, index: int, rng: random.Random | None = None) -> tuple[str, ...]:
        """The condition order of the ``index``-th participant (0-based); see :func:`assign`."""
        return assign(self, index, rng)

    def to_json(self) -> dict[str, Any]:
        """The config as plain JSON values (the fields of ``study.yaml``)."""
        return {
            "version": _VERSION,
            "preset": self.preset,
            "design": self.design,
            "conditions": list(self.conditions),
            "trials_per_participant": self.trials_per_participant,
            "kb": self.kb,
            "seed": self.seed,
            "questions": list(self.questions),
            "scale": list(self.scale),
            "cards": self.cards,
        }


def _config_problem(fields: Mapping[str, Any]) -> tuple[str, str] | None:
    """``(field, what is wrong)`` for the first field of a config that is out of range, else ``None``."""
    c: Any = SimpleNamespace(**fields)
    if not isinstance(c.preset, str) or not c.preset:
        return "preset", f"expected a name, found {c.preset!r}"
    if c.design not in DESIGNS:
        return "design", f"expected one of {', '.join(DESIGNS)}, found {c.design!r}"
    if (not isinstance(c.conditions, tuple) or len(c.conditions) < 2
            or not all(isinstance(x, str) and x for x in c.conditions)):
        return "conditions", f"expected at least two agent names, found {c.conditions!r}"
    if len(set(c.conditions)) != len(c.conditions):
        return "conditions", f"expected distinct agent names, found {list(c.conditions)!r}"
    expected = len(c.conditions) if c.design == "within" else 1
    if type(c.trials_per_participant) is not int or c.trials_per_participant != expected:
        return ("trials_per_participant",
                f"a {c.design}-subject study of {len(c.conditions)} conditions has {expected} trial(s) per "
                f"participant, found {c.trials_per_participant!r}")
    if c.kb not in KB_MODES:
        return "kb", f"expected one of {', '.join(KB_MODES)}, found {c.kb!r}"
    for name in ("items", "people"):
        cards = getattr(c, name)
        if not isinstance(cards, tuple) or not all(isinstance(x, Card) for x in cards):
            return name, f"expected a list of cards, found {cards!r}"
        ids = [x.id for x in cards]
        if len(set(ids)) != len(ids):
            return name, f"expected distinct card ids, found {ids!r}"
    if not c.questions or not all(isinstance(q, str) and q for q in c.questions):
        return "questions", f"expected a list of statements, found {c.questions!r}"
    if len(c.scale) < 2 or not all(isinstance(s, str) and s for s in c.scale):
        return "scale", f"expected at least two response labels, found {c.scale!r}"
    if type(c.seed) is not int:
        return "seed", f"expected an integer, found {c.seed!r}"
    return None


#: The presets; ``init_study`` fills in the cards and the seed.
PRESETS: Mapping[str, StudyConfig] = {
    "paper-robot": StudyConfig("paper-robot", "within", ("dual-track", "static"), 2),
    "paper-mturk": StudyConfig("paper-mturk", "between", ("dual-track", "fixed-8"), 1),
}


def assign(config: StudyConfig, index: int, rng: random.Random | None = None) -> tuple[str, ...]:
    """The conditions of the ``index``-th participant (0-based), in trial order.

    Participants come in blocks: within-subject, a block holds every order of the conditions once
    (for two conditions: AB and BA), between-subject every condition once. The order of a block is
    shuffled by ``rng``; by default a ``random.Random`` seeded with the study's seed and the block
    number, so an index always gets the same assignment (the server only needs to count the
    participants before) and any ``k`` complete blocks are exactly balanced: over 8 participants of
    a two-condition study, 4 get AB and 4 BA (within), or 4 each condition (between). A given
    ``rng`` is used as it is: the caller keeps blocks balanced by passing a generator in the same
    state for every index of a block.

    >>> c = PRESETS["paper-mturk"]
    >>> sorted(c.assign(0) + c.assign(1))
    ['dual-track', 'fixed-8']

    Raises:
        StudyError: for a negative index.
    """
    if type(index) is not int or index < 0:
        raise StudyError(f"a participant index is a non-negative integer, found {index!r}")
    if config.design == "within":
        orders: list[tuple[str, ...]] = list(itertools.permutations(config.conditions))
    else:
        orders = [(c,) for c in config.conditions]
    block, place = divmod(index, len(orders))
    shuffler = rng if rng is not None else random.Random(f"ccgdialog-study/{config.seed}/{block}")
    shuffler.shuffle(orders)
    return orders[place]


def study_dir(workspace: str | os.PathLike[str]) -> Path:
    """``W/study``: the study's config, store, base domain and per-session runs."""
    return Path(workspace) / _STUDY_DIR


def base_workspace(workspace: str | os.PathLike[str]) -> Path:
    """``W/study/base``: the base domain every per-session dialog starts from."""
    return study_dir(workspace) / "base"


def validate_session_id(session_id: str) -> str:
    """``session_id`` if it is a safe path component (letters, digits, ``-``, ``_``; 1-128 characters).

    Raises:
        StudyError: for anything else (``..``, a slash, an empty id).
    """
    if not isinstance(session_id, str) or not _SESSION_ID.fullmatch(session_id):
        raise StudyError(f"a session id is 1-128 letters, digits, '-' or '_', found {session_id!r}")
    return session_id


# --------------------------------------------------------------------------- study.yaml


def _write_config(path: Path, config: StudyConfig) -> None:
    import yaml

    head = (
        "# A human-participant study (written by 'ccgdialog study init'; see docs/study.md).\n"
        "# Sessions, turns, assignments and surveys are stored in study.sqlite3 beside this file.\n"
    )
    atomic_write(path, head + yaml.safe_dump(config.to_json(), sort_keys=False, allow_unicode=True, width=100))


def load_study(workspace: str | os.PathLike[str]) -> StudyConfig | None:
    """The study of ``workspace`` (``W/study/study.yaml``), or ``None`` when it has none.

    Raises:
        StudyFileError: ``path:line:col: message`` for a file that is no valid study config (YAML
            syntax, a missing or unknown field, a value out of range, an unknown agent).
    """
    path = study_dir(workspace) / _CONFIG_FILE
    try:
        text = read_workspace_text(path, workspace)
    except FileNotFoundError:
        return None
    except WorkspaceFileError as exc:  # a link out of the workspace, bytes that are not UTF-8
        raise StudyFileError(exc.message, exc.path) from None
    return parse_study(text, str(path))


def parse_study(text: str, origin: str = "<string>") -> StudyConfig:
    """The :class:`StudyConfig` in ``text`` (the format :func:`init_study` writes).

    Raises:
        StudyFileError: positioned at the offending value.
    """
    import yaml

    lines = text.splitlines()

    def fail(message: str, mark: Any = None) -> StudyFileError:
        line = mark.line + 1 if mark is not None else 0
        column = mark.column + 1 if mark is not None else 0
        source = lines[mark.line] if mark is not None and mark.line < len(lines) else ""
        return StudyFileError(message, origin, line, column, source)

    try:
        root = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.YAMLError as exc:
        raise fail(f"not valid YAML: {getattr(exc, 'problem', None) or exc}", getattr(exc, "problem_mark", None)) from None
    if not isinstance(root, yaml.MappingNode):
        raise fail("expected a mapping of study fields", getattr(root, "start_mark", None))
    nodes: dict[str, Any] = {}
    for key, node in root.value:
        name = key.value if isinstance(key, yaml.ScalarNode) else None
        if name in nodes:
            raise fail(f"the field {name!r} appears twice", key.start_mark)
        nodes[str(name)] = node
    known = {"version", "preset", "design", "conditions", "trials_per_participant", "kb", "seed", "questions",
             "scale", "cards"}
    for key, _ in root.value:
        if key.value not in known:
            raise fail(f"unknown field {key.value!r} (expected one of {', '.join(sorted(known))})", key.start_mark)
    for name in ("preset", "design", "conditions", "trials_per_participant", "cards"):
        if name not in nodes:
            raise fail(f"missing field {name!r}", root.start_mark)
    data = yaml.safe_load(text)

    def value(name: str, default: Any = None) -> Any:
        return data.get(name, default)

    version = value("version", _VERSION)
    if version != _VERSION:
        raise fail(f"expected version {_VERSION}, found {version!r}", nodes["version"].start_mark)
    cards: dict[str, tuple[Card, ...]] = {}
    raw_cards = value("cards")
    if not isinstance(raw_cards, dict):
        raise fail("expected cards: a mapping with items and people", nodes["cards"].start_mark)
    card_nodes = {k.value: v for k, v in nodes["cards"].value}
    for kind in ("items", "people"):
        entries = raw_cards.get(kind, [])
        mark = card_nodes.get(kind, nodes["cards"]).start_mark
        if not isinstance(entries, list):
            raise fail(f"expected cards.{kind}: a list of cards", mark)
        out = []
        for k, entry in enumerate(entries):
            entry_mark = card_nodes[kind].value[k].start_mark
            if (not isinstance(entry, dict) or set(entry) != {"id", "name", "known"}
                    or not isinstance(entry["id"], str) or not isinstance(entry["name"], str)
                    or not isinstance(entry["known"], bool)):
                raise fail(f"expected a card {{id: text, name: text, known: true|false}}, found {entry!r}", entry_mark)
            out.append(Card(entry["id"], entry["name"], entry["known"]))
        cards[kind] = tuple(out)

    def tuple_of(name: str, default: tuple[str, ...]) -> tuple[str, ...]:
        raw = value(name, list(default))
        if not isinstance(raw, list):
            raise fail(f"expected {name}: a list, found {raw!r}", nodes[name].start_mark)
        return tuple(raw)

    fields = {
        "preset": value("preset"),
        "design": value("design"),
        "conditions": tuple_of("conditions", ()),
        "trials_per_participant": value("trials_per_participant"),
        "kb": value("kb", "per-session"),
        "questions": tuple_of("questions", QUESTIONS),
        "scale": tuple_of("scale", SCALE),
        "seed": value("seed", 0),
    }
    problem = _config_problem({**fields, "items": cards["items"], "people": cards["people"]})
    if problem is not None:
        name, message = problem
        node = nodes.get(name) or (nodes["cards"] if name in ("items", "people") else root)
        raise fail(f"{name}: {message}", node.start_mark)
    config = StudyConfig(items=cards["items"], people=cards["people"], **fields)
    from dialog.experiments.agents import agent_names

    for k, name in enumerate(config.conditions):
        if name not in agent_names():
            raise fail(f"unknown agent {name!r} (known: {', '.join(agent_names())})", nodes["conditions"].value[k].start_mark)
    return config


# --------------------------------------------------------------------------- the study's domain


def _cards(kb: Any) -> tuple[tuple[Card, ...], tuple[Card, ...]]:
    """The cards: the base KB's items and people plus the unknown ones, each sorted by name."""
    from kb import make_identifier

    taken: set[str] = set()
    for kind in ("task", "item", "recipient", "room"):
        taken.update(e.identifier for e in kb.entities(kind))
    out = []
    for kind, unknown in (("item", UNKNOWN_ITEMS), ("recipient", UNKNOWN_PEOPLE)):
        known = {e.surface.lower() for e in kb.entities(kind)}
        cards = [Card(e.identifier, e.surface, True) for e in kb.entities(kind)]
        for name in unknown:
            if name.lower() in known:
                raise StudyError(
                    f"the study needs {name!r} to be unknown to the robot, but the knowledge base of "
                    f"{kb.workspace} already has it; use a fresh workspace (or --kb per-session)"
                )
            cards.append(Card(make_identifier(name, kind, taken), name, False))
        out.append(tuple(sorted(cards, key=lambda c: c.name.lower())))
    return out[0], out[1]


def _link_or_copy(source: Path, target: Path) -> None:
    try:
        os.link(source, target)
    except OSError as exc:
        if exc.errno not in (errno.EXDEV, errno.EPERM, errno.EMLINK, errno.ENOTSUP, errno.EACCES):
            raise
        shutil.copy2(source, target)


def _copy_workspace(source: Path, target: Path) -> None:
    """Copy the workspace ``source`` to the new directory ``target``: its files and directories but
    transcripts, lock files, a study (``W/study``) and policies; the policy files are hard-linked (copied across file
    systems). Policy files are only ever replaced (atomically), never changed in place, so a link
    shares nothing a session could spoil."""
    target.mkdir(parents=True)
    for entry in sorted(source.iterdir()):
        if entry.name in _NOT_COPIED or entry.name.endswith(".lock") or entry.name.startswith("."):
            continue
        if entry.is_dir():
            shutil.copytree(entry, target / entry.name, ignore=shutil.ignore_patterns(".lock", ".*.tmp"))
        else:
            shutil.copy2(entry, target / entry.name)
    policies = source / "policies"
    if policies.is_dir():
        (target / "policies").mkdir()
        for entry in sorted(policies.iterdir()):
            if entry.is_file() and not entry.name.startswith("."):
                _link_or_copy(entry, target / "policies" / entry.name)


def session_workspace(workspace: str | os.PathLike[str], config: StudyConfig | None, session_id: str) -> Path:
    """The workspace a session's agent works on.

    ``kb: per-session``: ``W/study/runs/<session_id>/``, made on first call as a fresh copy of the
    base domain (its KB and lexicon copied, its solved policies hard-linked; a few milliseconds) —
    put in place by one rename, so a crash leaves a whole copy or none; later calls return it as it
    is. ``kb: shared`` or no study (``config`` ``None``): ``W`` itself.

    Raises:
        StudyError: for a session id that is no safe path component, or a study without its base
            domain (run ``ccgdialog study init`` again).
    """
    root = Path(workspace)
    if config is None or config.kb == "shared":
        return root
    validate_session_id(session_id)
    runs = study_dir(root) / "runs"
    target = runs / session_id
    if target.is_dir():
        return target
    base = base_workspace(root)
    if not (base / "kb").is_dir():
        raise StudyError(f"{base}: the study's base domain is missing; run 'ccgdialog study init {root} --force'")
    runs.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(dir=runs, prefix=f".{session_id}.")) / "w"
    try:
        _copy_workspace(base, staging)
        try:
            staging.rename(target)
        except OSError:
            if not target.is_dir():  # another thread made it first: keep theirs
                raise
    finally:
        shutil.rmtree(staging.parent, ignore_errors=True)
    return target


def prune_runs(workspace: str | os.PathLike[str], keep: int, live: Collection[str] = (), *,
               stale_seconds: float = 3600.0) -> int:
    """Remove the per-session copies (``W/study/runs/<session>/``) of ended dialogs but the ``keep`` newest,
    and staging folders of copies that were never finished (older than ``stale_seconds``); return how
    many were removed.

    A copy is only the dialog's working state: the store has its every turn and outcome, so an ended
    dialog's copy is kept for a while to look into, not for the record. ``live`` are the sessions
    still under way, never removed.

    Raises:
        ValueError: for a negative ``keep``.
    """
    if not isinstance(keep, int) or isinstance(keep, bool) or keep < 0:
        raise ValueError(f"keep must be an integer >= 0, found {keep!r}")
    runs = study_dir(workspace) / "runs"
    try:
        entries = list(os.scandir(runs))
    except OSError:  # no runs yet
        return 0
    now = time.time()
    ended: list[tuple[float, str, str]] = []
    stale: list[str] = []
    for entry in entries:
        try:
            if not entry.is_dir(follow_symlinks=False):
                continue
            mtime = entry.stat(follow_symlinks=False).st_mtime
        except OSError:
            continue
        if entry.name.startswith("."):
            if now - mtime > stale_seconds:
                stale.append(entry.path)
        elif entry.name not in live:
            ended.append((mtime, entry.name, entry.path))
    ended.sort(reverse=True)
    removed = 0
    for path in stale + [path for _, _, path in ended[keep:]]:
        shutil.rmtree(path, ignore_errors=True)
        removed += not os.path.exists(path)
    return removed


def _warm_up(workspace: Path, items: tuple[Card, ...], people: tuple[Card, ...], scratch: Path,
             solve_progress: Callable[[str, Any], None] | None, say: Callable[[str], None]) -> int:
    """Solve the policies of every domain one dialog can grow into by learning card names (one unknown
    item, one unknown person, or one of each) into ``workspace/policies``; return how many domains.

    Each is solved as the dialog would (:meth:`dialog.agent.Agent.learn`: warm-started from the
    smaller domain's policy), on a throw-away copy of ``workspace``, and its policy files moved into
    ``workspace/policies``: a later dialog that learns the same names finds them in the cache.
    """
    from dialog._agent_backends import tokenize
    from dialog.agent import Agent

    new_items = [("item", c) for c in items if not c.known]
    new_people = [("recipient", c) for c in people if not c.known]
    plans: list[tuple[tuple[str, Card], ...]] = [(x,) for x in new_items + new_people]
    plans += [(i, p) for i in new_items for p in new_people]
    (workspace / "policies").mkdir(exist_ok=True)
    for k, plan in enumerate(plans, 1):
        names = " and ".join(card.name for _, card in plan)
        say(f"study init: the policy for a dialog that learns {names} ({k} of {len(plans)})")
        copy = scratch / f"grow-{k}"
        _copy_workspace(workspace, copy)
        # the re-solve in the foreground: its policy is what this warm-up is for
        agent = Agent(copy, solve_progress=solve_progress, params={"transcript": False, "background_solve": False})
        for kind, card in plan:
            agent.learn(kind, card.name, tokenize(card.name))
        for entry in sorted((copy / "policies").iterdir()):
            there = workspace / "policies" / entry.name
            if entry.is_file() and not entry.name.startswith(".") and not there.exists():
                os.replace(entry, there)
        shutil.rmtree(copy, ignore_errors=True)
    return len(plans)


def init_study(
    workspace: str | os.PathLike[str],
    preset: str,
    *,
    seed: int = 0,
    kb: str = "per-session",
    force: bool = False,
    warm_up: bool = True,
    solve_progress: Callable[[str, Any], None] | None = None,
    say: Callable[[str], None] | None = None,
) -> StudyConfig:
    """Make the study ``preset`` in ``workspace``; return its config.

    Writes ``W/study/study.yaml`` (atomically, last: a study is there only once all of it is) and,
    for ``kb="per-session"``, the base domain ``W/study/base/``: a workspace of the shipped default
    domain (KB and lexicon). ``kb="shared"`` uses ``W``'s own KB, which must not know the cards'
    unknown names yet. The dialog policy of the base domain is prepared once (an
    :class:`dialog.agent.Agent` is made on it: the shipped policy, or a solve), and with ``warm_up``
    also the policies of every domain a dialog grows into by learning the cards' unknown names
    (8 solves of several seconds each), so no participant waits for a solve.

    Args:
        preset: a name of :data:`PRESETS`.
        seed: seeds the assignment of participants.
        kb: ``"per-session"`` or ``"shared"``.
        force: replace an existing study's config and base domain (the store is kept).
        warm_up: solve the grown domains' policies too (tests leave it off).
        solve_progress: ``solve_progress(label, p)`` during solves (a ``dialog.pomdp.progress.SolveBars``).
        say: called with a line before each long step (e.g. print on stderr).

    Raises:
        StudyError: for an unknown preset or kb mode, an existing study without ``force``, or a
            shared KB that already knows a card's unknown name.
    """
    from dialog.agent import Agent
    from dialog.growth import open_kb

    if preset not in PRESETS:
        raise StudyError(f"unknown study preset {preset!r} (known: {', '.join(sorted(PRESETS))})")
    if kb not in KB_MODES:
        raise StudyError(f"unknown kb mode {kb!r} (expected one of {', '.join(KB_MODES)})")
    tell = say if say is not None else (lambda text: None)
    root = Path(workspace)
    if root.exists() and not root.is_dir():
        raise StudyError(f"{root}: expected a directory (a workspace), found a file")
    folder = study_dir(root)
    config_path = folder / _CONFIG_FILE
    if config_path.exists() and not force:
        raise StudyError(f"{config_path}: a study exists already; pass --force to replace its config and base "
                         "domain (the stored sessions and surveys are kept)")
    folder.mkdir(parents=True, exist_ok=True)
    if base_workspace(root).exists():  # a new base (per-session), or none at all (shared)
        shutil.rmtree(base_workspace(root))
    domain = base_workspace(root) if kb == "per-session" else root
    tell(f"study init: preparing the base domain in {domain}")
    started = time.monotonic()
    items, people = _cards(open_kb(domain))  # refuses a shared KB that knows a card's name, before any solve
    Agent(domain, solve_progress=solve_progress, params={"transcript": False})  # the base policy: shipped or solved
    if warm_up:
        scratch = Path(tempfile.mkdtemp(dir=folder, prefix=".warm-up."))
        try:
            _warm_up(domain, items, people, scratch, solve_progress, tell)
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
    config = dataclasses.replace(PRESETS[preset], kb=kb, items=items, people=people, seed=seed)
    _write_config(config_path, config)
    tell(f"study init: done in {time.monotonic() - started:.1f} s")
    return config
