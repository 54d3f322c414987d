"""The knowledge base: the one mutable object that holds what the robot knows."""

from __future__ import annotations

import bisect
import functools
import hashlib
import itertools
import numbers
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field

import clingo

import grammars
from kb._engine import Engine, StepUnsatisfiable, diagnose
from kb._engine import solve_seconds as solve_seconds_checked
from kb._program import Analysis, Sig, Source, analyse, program_warnings
from kb._store import ENTITY_FILE, FileStore, MemoryStore, parse_managed, render_entities
from kb.entity import KINDS, Entity
from kb.errors import DuplicateNameError, NotEditableError, UnknownEntityError, UnknownKindError, UnsafeNameError
from kb.names import (
    is_identifier,
    is_refused_name,
    make_identifier,
    name_key,
    normalize_role_phrase,
    normalize_surface,
    quote_string,
    unquote_string,
)
from kb.request import Request
from kb.role import Role, TaskSpec
from kb.terms import Value, to_value
from kb.validation import Validation

__all__ = ["KnowledgeBase"]

_NONE = "none"

#: The predicates of each kind of addition: an entity of each kind, a role.
_ADDITIONS = tuple(frozenset({(kind, 1), ("name", 2)}) for kind in KINDS) + (frozenset({("role", 2), ("name", 2)}),)


def _key(task: str, item: str | None, recipient: str | None) -> str:
    # "\0" sorts below every identifier character, so string order is (task, item, recipient) order
    # with a missing item first.
    return f"{task}\0{item or ''}\0{recipient or ''}"


def _split_atom(text: str) -> tuple[str, list[str]]:
    """Split an atom as clingo prints it into its name and top-level argument texts.

    >>> _split_atom('office(alice,(lab,"a, b"))')
    ('office', ['alice', '(lab,"a, b")'])
    """
    open_at = text.find("(")
    if open_at <= 0:
        return text, []
    name, inner = text[:open_at], text[open_at + 1 : -1]
    if '"' not in inner and "(" not in inner:
        return name, inner.split(",")
    parts: list[str] = []
    depth = 0
    quoted = False
    escaped = False
    start = 0
    for index, char in enumerate(inner):
        if quoted:
            if escaped:
                escaped = False
            elif char == "\\":
                escaped = True
            elif char == '"':
                quoted = False
        elif char == '"':
            quoted = True
        elif char == "(":
            depth += 1
        elif char == ")":
            depth -= 1
        elif char == "," and depth == 0:
            parts.append(inner[start:index])
            start = index + 1
    parts.append(inner[start:])
    return name, parts


_START = frozenset("abcdefghijklmnopqrstuvwxyz_")


def _a(noun: str) -> str:
    """``noun`` with its indefinite article: ``a room``, ``an item``."""
    return f"{'an' if noun[:1] in 'aeiou' else 'a'} {noun}"


def _first(pair: tuple[str, Request]) -> str:
    return pair[0]


def _is_constant(text: str) -> bool:
    return bool(text) and (text[0].islower() or text[0] == "_") and text.replace("_", "").replace("'", "").isalnum()


@functools.lru_cache(maxsize=16)
def _cached_analysis(unmanaged: tuple[tuple[str, str], ...]) -> Analysis:
    return analyse([Source(path, text) for path, text in unmanaged])


@dataclass(slots=True)
class _State:
    """One consistent view of the KB: its texts, program, engine and the caches read from the answer set.

    Atoms are kept as the strings clingo prints (converting clingo symbols costs
    microseconds each, which adds up to seconds at a quarter million requests).
    """

    texts: dict[str, str]
    sources: tuple[Source, ...]
    managed: tuple[Entity, ...]
    roles: tuple[Role, ...]
    analysis: Analysis
    engine: Engine | None
    groups: dict[Sig, set[str]] = field(default_factory=dict)
    names: dict[str, str] = field(default_factory=dict)
    kinds: dict[str, dict[str, None]] = field(default_factory=lambda: {kind: {} for kind in KINDS})
    buckets: dict[str, tuple[list[str], list[Request]]] = field(default_factory=dict)
    prefixes: list[str] = field(default_factory=list)
    request_set: set[str] = field(default_factory=set)
    requests_tuple: tuple[Request, ...] | None = None
    answer: frozenset[str] | None = None

    def absorb(self, atoms: Iterable[str]) -> None:
        """Add answer-set atoms (as clingo prints them) to the caches."""
        groups = self.groups
        kinds = self.kinds
        request_sig = ("request", 3)
        request_bucket = groups.get(request_sig)
        new_requests: list[tuple[str, Request]] = []
        for text in atoms:
            if text.startswith("request(") and '"' not in text and text.count("(") == 1:
                # The bulk of a large KB: take the quick path.
                parts = text[8:-1].split(",")
                if len(parts) == 3 and parts[0][:1] in _START and parts[1][:1] in _START and parts[2][:1] in _START:
                    if request_bucket is None:
                        request_bucket = groups[request_sig] = set()
                    elif text in request_bucket:
                        continue
                    request_bucket.add(text)
                    task, item, recipient = parts
                    real_item = None if item == _NONE else item
                    new_requests.append((f"{task}\0{real_item or ''}\0{recipient}", Request(task, real_item, recipient)))
                    continue
            if text.startswith("__"):
                continue
            name, arguments = _split_atom(text)
            sig = (name, len(arguments))
            bucket = groups.get(sig)
            if bucket is None:
                bucket = groups[sig] = set()
                if sig == request_sig:
                    request_bucket = bucket
            elif text in bucket:
                continue
            bucket.add(text)
            if sig[1] == 1 and name in kinds:
                if _is_constant(arguments[0]):
                    kinds[name][arguments[0]] = None
            elif sig == ("name", 2):
                owner, surface = arguments
                if _is_constant(owner) and surface.startswith('"'):
                    value = unquote_string(surface)
                    known = self.names.get(owner)
                    if known is None or value < known:
                        self.names[owner] = value
            elif sig == request_sig:
                task, item, recipient = arguments
                if _is_constant(task) and _is_constant(item) and _is_constant(recipient):
                    request = Request(task, None if item == _NONE else item, recipient)
                    new_requests.append((_key(task, request.item, recipient), request))
        if new_requests:
            self._merge_requests(new_requests)
        self.answer = None

    def _merge_requests(self, new: list[tuple[str, Request]]) -> None:
        # Requests are kept in buckets per (task, item), each sorted by recipient: adding a
        # person inserts one request into each of a few hundred short lists instead of
        # rebuilding one list of a quarter million.
        buckets = self.buckets
        request_set = self.request_set
        if not buckets:
            new.sort(key=_first)
            last_prefix = None
            bucket: tuple[list[str], list[Request]] = ([], [])
            for key, request in new:
                if key in request_set:
                    continue
                request_set.add(key)
                prefix, _, recipient = key.rpartition("\0")
                if prefix != last_prefix:
                    bucket = buckets[prefix] = ([], [])
                    self.prefixes.append(prefix)
                    last_prefix = prefix
                bucket[0].append(recipient)
                bucket[1].append(request)
            self.requests_tuple = None
            return
        for key, request in new:
            if key in request_set:
                continue
            request_set.add(key)
            prefix, _, recipient = key.rpartition("\0")
            bucket = buckets.get(prefix)  # type: ignore[assignment]
            if bucket is None:
                bucket = buckets[prefix] = ([], [])
                bisect.insort(self.prefixes, prefix)
            position = bisect.bisect_left(bucket[0], recipient)
            bucket[0].insert(position, recipient)
            bucket[1].insert(position, request)
        self.requests_tuple = None

    def request_tuple(self) -> tuple[Request, ...]:
        if self.requests_tuple is None:
            buckets = self.buckets
            self.requests_tuple = tuple(itertools.chain.from_iterable(buckets[p][1] for p in self.prefixes))
        return self.requests_tuple

    def identifiers(self) -> set[str]:
        used = {e.identifier for e in self.managed}
        used.update(role.identifier for role in self.roles)
        for members in self.kinds.values():
            used.update(members)
        used.update(self.names)
        return used


class KnowledgeBase:
    """The robot's knowledge base: an ASP program of entities and rules, run by clingo.

    A knowledge base lives in a workspace directory (``WORKSPACE/kb/``, created
    from the shipped default domain on first use) or, with :meth:`in_memory` and
    :meth:`synthetic`, in memory only. The program is every ``.lp`` file of that
    directory: ``domain.lp`` holds the entities and roles and is written by the KB,
    ``requests.lp`` the facts that describe the tasks (``carries_item/1``,
    ``destination_kind/2``) and the rules that derive ``request/3`` from them, and
    any other file the user's own facts and rules (a task of their own, say). Its meaning is the answer set of the program
    (the atoms true in every answer set, should there be several).

    Every change is made under the workspace's lock after re-reading the files,
    checked by clingo before it is written, and written atomically, so
    concurrent writers never lose each other's changes and a crash leaves the
    old or the new state. Additions ground only what is new (see
    :mod:`kb._engine`); removals and renames reload the program.

    Two knowledge bases are equal when they hold the same entities and their
    answer sets are the same atoms.

    >>> kb = KnowledgeBase.in_memory()
    >>> kb.items()
    ('apple', 'coffee', 'coke', 'hamburger', 'sandwich')
    >>> kb.add_entity("recipient", "Nate")
    Entity(kind='recipient', identifier='nate', surface='Nate')
    >>> kb.add_entity("recipient", "Nate", another=True).identifier
    'nate_2'
    >>> kb.add_entity("recipient", "i don't know")
    Traceback (most recent call last):
    kb.errors.UnsafeNameError: "i don't know" is a refusal to answer, not a name
    >>> kb.validate(Request("guidance", "coffee", "nate")).reasons
    ('task `guidance` takes no item',)
    >>> kb.add_role("nate", "night porter").identifier
    'night_porter'

    Raises (when loading):
        KBSyntaxError: a malformed ``.lp`` file (``path:line:col``, clingo's message).
        UnsatisfiableError: the program has no answer set.
    """

    __hash__ = None  # type: ignore[assignment]  # mutable

    def __init__(
        self,
        workspace: str | os.PathLike[str] | None = None,
        *,
        lock_timeout: float = 30.0,
        solve_seconds: float | None = None,
        on_added: Callable[[KnowledgeBase, Entity], object] | None = None,
    ) -> None:
        """Open (and on first use create) the knowledge base of ``workspace`` (default: ``grammars.default_workspace()``).

        ``solve_seconds`` limits each clingo solve of the program (default ``$CCGDIALOG_SOLVE_SECONDS``,
        else 20 s); a program that takes longer raises :class:`~kb.errors.SolvingTimeout`.
        ``on_added(kb, entity)`` runs after every :meth:`add_entity`, outside the lock; if it raises,
        the entity is taken back and the error goes to the caller. The dialog layer uses it to write
        the entity's word into the workspace lexicon (:func:`dialog.open_kb`), so KB and lexicon
        grow together; this package itself knows no lexicon.
        """
        self._on_added = on_added
        self._solve_seconds = None if solve_seconds is None else solve_seconds_checked(solve_seconds)
        store = FileStore(workspace if workspace is not None else grammars.default_workspace(), lock_timeout)
        store.initialise()
        self._store: FileStore | MemoryStore = store
        self._state = self._build(store.read())

    @classmethod
    def in_memory(cls, sources: Mapping[str, str] | None = None, *, solve_seconds: float | None = None) -> KnowledgeBase:
        """A knowledge base that never touches the disk, from ``{file name: text}`` (default: the shipped domain)."""
        texts = dict(sources) if sources is not None else grammars.domain_files(".lp")
        for name, text in texts.items():
            if not isinstance(name, str) or not isinstance(text, str):
                raise TypeError(f"expected {{file name: program text}} as strings, found {name!r}: {type(text).__name__}")
        texts.setdefault(ENTITY_FILE, render_entities(()))
        return cls._from_store(MemoryStore(texts), solve_seconds)

    @classmethod
    def synthetic(
        cls,
        n_items: int,
        n_recipients: int,
        tasks: Sequence[str] = ("delivery",),
        n_rooms: int = 0,
        workspace: str | os.PathLike[str] | None = None,
    ) -> KnowledgeBase:
        """A generated domain for experiments: ``item_1 … item_N``, ``person_1 … person_M``, ``room_1 …``.

        The shipped rules apply: ``delivery`` carries an item, and the shipped tasks go to people
        and rooms; a task the shipped ``requests.lp`` does not describe (no ``destination_kind/2``
        fact) has no request. In memory unless ``workspace`` is given, whose ``kb/`` directory must not hold a KB yet.

        >>> kb = KnowledgeBase.synthetic(4, 4)
        >>> len(kb.requests()), kb.requests()[0]
        (16, Request(task='delivery', item='item_1', recipient='person_1'))
        """
        counts = (n_items, n_recipients, n_rooms)
        if not all(isinstance(n, numbers.Integral) and not isinstance(n, bool) for n in counts):
            raise TypeError(f"expected whole numbers of entities, found {counts!r}")
        if n_items < 0 or n_recipients < 0 or n_rooms < 0:
            raise ValueError("entity counts must not be negative")
        entities: list[Entity] = []
        for task in tasks:
            if not is_identifier(task):
                raise UnsafeNameError(f"task {task!r} is not an identifier ([a-z][a-z0-9_]*)")
            entities.append(Entity("task", task, task.replace("_", " ")))
        entities += [Entity("item", f"item_{k}", f"item {k}") for k in range(1, n_items + 1)]
        entities += [Entity("recipient", f"person_{k}", f"person {k}") for k in range(1, n_recipients + 1)]
        entities += [Entity("room", f"room_{k}", f"room {k}") for k in range(1, n_rooms + 1)]
        texts = {name: text for name, text in grammars.domain_files(".lp").items() if name != ENTITY_FILE}
        texts[ENTITY_FILE] = render_entities(tuple(entities))
        if workspace is None:
            return cls._from_store(MemoryStore(texts))
        store = FileStore(workspace)
        if store.initialised():
            raise NotEditableError(f"{store.directory} already holds a knowledge base")
        store.initialise(texts)
        return cls(workspace)

    @classmethod
    def _from_store(cls, store: MemoryStore, solve_seconds: float | None = None) -> KnowledgeBase:
        kb = cls.__new__(cls)
        kb._solve_seconds = None if solve_seconds is None else solve_seconds_checked(solve_seconds)
        kb._store = store
        kb._state = kb._build(store.read())
        return kb

    # ----------------------------------------------------------------- loading

    def _build(self, texts: Mapping[str, str], context: str = "") -> _State:
        store = self._store
        sources = tuple(Source(store.label(name), text, managed=(name == ENTITY_FILE)) for name, text in sorted(texts.items()))
        managed: tuple[Entity, ...] = ()
        roles: tuple[Role, ...] = ()
        for source in sources:
            if source.managed:
                managed, roles = parse_managed(source.text, source.path)
        analysis = _cached_analysis(tuple((s.path, s.text) for s in sources if not s.managed))
        engine = Engine(sources, analysis, context, self._solve_seconds)
        state = _State(dict(texts), sources, managed, roles, analysis, engine)
        state.absorb(engine.atoms)
        engine.atoms = []  # the caches hold them now
        return state

    def _refresh(self) -> None:
        """Reload when another process changed the files since this object last read them."""
        if not self._store.persistent:
            return
        texts = self._store.read()
        if texts != self._state.texts:
            self._state = self._build(texts)

    def reload(self) -> None:
        """Read the program again (e.g. after editing a user ``.lp`` file)."""
        self._state = self._build(self._store.read())

    @property
    def workspace(self) -> str | None:
        """The workspace directory, or None for an in-memory KB."""
        return str(self._store.workspace) if isinstance(self._store, FileStore) else None

    @property
    def incremental(self) -> bool:
        """Whether the next addition, of an entity of any kind or of a role, is grounded incrementally
        (else it reloads the program: a rule reads what it adds through ``not``, an aggregate, a choice
        or a conditional literal; or the program is not one answer set determined by grounding)."""
        state = self._state
        engine = state.engine
        if engine is None or not engine.incremental or engine.poisoned:
            return False
        return all(state.analysis.delta_rules(sigs) is not None for sigs in _ADDITIONS)

    # ----------------------------------------------------------------- queries

    def entities(self, kind: str | None = None) -> tuple[Entity, ...]:
        """All entities of ``kind`` (default: all kinds), sorted by kind (in :data:`KINDS` order), then identifier."""
        kinds = KINDS if kind is None else (self._check_kind(kind),)
        state = self._state
        return tuple(
            Entity(k, identifier, state.names.get(identifier, identifier)) for k in kinds for identifier in sorted(state.kinds[k])
        )

    def entity(self, identifier: str) -> Entity:
        """The entity named ``identifier``.

        Raises:
            UnknownEntityError: no entity has that identifier.
        """
        state = self._state
        for kind in KINDS:
            if identifier in state.kinds[kind]:
                return Entity(kind, identifier, state.names.get(identifier, identifier))
        raise UnknownEntityError(f"no entity `{identifier}` in the knowledge base")

    def managed_entity(self, identifier: str) -> Entity:
        """The entity ``identifier`` as the entity file holds it: one this KB may remove or rename.

        Raises:
            UnknownEntityError: no such entity.
            NotEditableError: the entity comes from a user file, not from ``domain.lp``.
        """
        self._refresh()
        state = self._state
        return state.managed[self._managed_index(state, identifier)]

    def surface(self, identifier: str) -> str:
        """The surface form of ``identifier`` (its ``name/2`` string, else the identifier itself)."""
        return self.entity(identifier).surface

    def _identifiers(self, kind: str) -> tuple[str, ...]:
        return tuple(sorted(self._state.kinds[kind]))

    def tasks(self) -> tuple[str, ...]:
        """Identifiers of the tasks, sorted."""
        return self._identifiers("task")

    def items(self) -> tuple[str, ...]:
        """Identifiers of the items, sorted."""
        return self._identifiers("item")

    def recipients(self) -> tuple[str, ...]:
        """Identifiers of the recipients (people), sorted."""
        return self._identifiers("recipient")

    def rooms(self) -> tuple[str, ...]:
        """Identifiers of the rooms, sorted."""
        return self._identifiers("room")

    def counts(self) -> dict[str, int]:
        """``{kind: number of entities}`` for every kind, plus ``"roles"`` (``role/2`` atoms) and ``"requests"``."""
        result = {kind: len(self._state.kinds[kind]) for kind in KINDS}
        result["roles"] = len(self._state.groups.get(("role", 2), ()))
        result["requests"] = len(self._state.request_set)
        return result

    def __len__(self) -> int:
        """The number of entities."""
        return sum(len(members) for members in self._state.kinds.values())

    def requests(self) -> tuple[Request, ...]:
        """The valid requests derived by the program's ``request/3``, sorted by (task, item, recipient).

        ``request(T, none, R)`` becomes ``Request(T, None, R)``; a missing item sorts first.
        """
        return self._state.request_tuple()

    def carries_item(self, task: str) -> bool:
        """Whether ``task`` takes an item (``carries_item/1``)."""
        return f"carries_item({task})" in self._state.groups.get(("carries_item", 1), ())

    def destination_kinds(self, task: str) -> tuple[str, ...]:
        """The kinds of entity ``task`` goes to (the ``K`` of ``destination_kind(task, K)``), sorted.

        >>> KnowledgeBase.in_memory().destination_kinds("navigation")
        ('recipient', 'room')
        """
        kinds = []
        for text in self._state.groups.get(("destination_kind", 2), ()):
            _, (owner, kind) = _split_atom(text)
            if owner == task:
                kinds.append(kind)
        return tuple(sorted(kinds))

    def task_spec(self, task: str) -> TaskSpec:
        """What the program says ``task`` takes: an item or not, and its destination kinds.

        Raises:
            UnknownEntityError: ``task`` is not a task of the knowledge base.

        >>> KnowledgeBase.in_memory().task_spec("delivery")
        TaskSpec(task='delivery', carries_item=True, destination_kinds=('recipient', 'room'))
        """
        if task not in self._state.kinds["task"]:
            raise UnknownEntityError(f"no task `{task}` in the knowledge base")
        return TaskSpec(task, self.carries_item(task), self.destination_kinds(task))

    def task_specs(self) -> tuple[TaskSpec, ...]:
        """:meth:`task_spec` of every task, sorted by task."""
        return tuple(self.task_spec(task) for task in self.tasks())

    def validate(self, request: Request) -> Validation:
        """Whether ``request`` is valid, and if not, which facts or rules are missing.

        >>> kb = KnowledgeBase.in_memory()
        >>> print(kb.validate(Request("delivery", "pizza", "alice")))
        <delivery, pizza, alice> is not valid: unknown item `pizza` (no fact item(pizza))

        Raises ``TypeError`` if ``request`` is not a :class:`Request`.
        """
        if not isinstance(request, Request):
            raise TypeError(f"expected a kb.Request, found {type(request).__name__}")
        state = self._state
        if _key(request.task, request.item, request.recipient) in state.request_set:
            return Validation(request, True, ())
        reasons: list[str] = []
        task, item, recipient = request.task, request.item, request.recipient
        kinds: tuple[str, ...] | None = None  # the task's destination kinds, once it is known
        if task not in state.kinds["task"]:
            reasons.append(f"unknown task `{task}` (no fact task({task}))")
        else:
            carries = self.carries_item(task)
            if carries and item is None:
                reasons.append(f"task `{task}` needs an item")
            elif not carries and item is not None:
                reasons.append(f"task `{task}` takes no item")
            kinds = self.destination_kinds(task)
            if not kinds:
                reasons.append(f"task `{task}` has no destination kind (no fact destination_kind({task}, KIND))")
        if item is not None and item not in state.kinds["item"]:
            reasons.append(f"unknown item `{item}` (no fact item({item}))")
        if recipient is None:
            reasons.append(f"task `{task}` needs a destination")
        else:
            reasons.extend(self._destination_reasons(task, recipient, kinds))
        if not reasons:
            atom = f"request({task}, {item or _NONE}, {recipient})"
            excluded = f"excluded({task},{item or _NONE},{recipient})"
            if excluded in state.groups.get(("excluded", 3), ()):
                reasons.append(f"{atom} is excluded by a rule: excluded({task}, {item or _NONE}, {recipient}) holds")
            else:
                reasons.append(f"no rule derives {atom}")
        return Validation(request, False, tuple(reasons))

    def _destination_reasons(self, task: str, destination: str, kinds: tuple[str, ...] | None) -> list[str]:
        """Why ``destination`` is no destination of ``task`` (``kinds``: its destination kinds, None if unknown)."""
        state = self._state
        own = next((k for k in KINDS if destination in state.kinds[k]), None)
        if kinds is None:  # the task is unknown: only say whether the destination is known at all
            return [] if own is not None else [f"unknown destination `{destination}` (no entity `{destination}`)"]
        if not kinds or own in kinds:
            return []
        if own is not None:
            return [f"task `{task}` does not go to {_a(own)} (`{destination}`); it goes to {_a(' or '.join(kinds))}"]
        facts = " or ".join(f"{k}({destination})" for k in kinds)
        return [f"unknown {' or '.join(kinds)} `{destination}` (no fact {facts})"]

    def atoms(self, predicate: str, arity: int | None = None) -> tuple[tuple[Value, ...], ...]:
        """The arguments of every true atom of ``predicate`` (of ``arity``, default any), as typed values.

        Sorted by arity, then in clingo's term order.

        >>> KnowledgeBase.in_memory().atoms("name", 2)[:2]
        ((Identifier('alice'), 'Alice'), (Identifier('apple'), 'apple'))
        """
        sigs = sorted(sig for sig in self._state.groups if sig[0] == predicate and (arity is None or sig[1] == arity))
        result: list[tuple[Value, ...]] = []
        for sig in sigs:
            for symbol in sorted(clingo.parse_term(text) for text in self._state.groups[sig]):
                result.append(tuple(to_value(a) for a in symbol.arguments))
        return tuple(result)

    def answer_set(self) -> frozenset[str]:
        """Every atom of the answer set as clingo prints it (internal ``__`` atoms left out)."""
        state = self._state
        if state.answer is None:
            state.answer = frozenset().union(*state.groups.values())
        return state.answer

    def fingerprint(self) -> str:
        """A SHA-256 over the entities and the requests: equal for KBs the dialog cannot tell apart."""
        digest = hashlib.sha256()
        for entity in self.entities():
            digest.update(f"{entity.kind}\0{entity.identifier}\0{entity.surface}\n".encode())
        for request in self.requests():
            digest.update(f"{request.task}\0{request.item or ''}\0{request.recipient}\n".encode())
        return digest.hexdigest()

    def warnings(self) -> tuple[str, ...]:
        """clingo's warnings about the program, ``path:line:col: warning: ...`` (e.g. an atom that no rule
        defines, often a misspelt predicate in a user file). Computed on demand by a separate grounding."""
        return tuple(program_warnings(self._state.sources))

    def task_warnings(self) -> tuple[str, ...]:
        """Problems of the task facts that clingo cannot see: a task with no ``destination_kind/2`` (so no
        request), a destination kind that is not an entity kind (often a misspelt ``recipients``)."""
        found: list[str] = []
        for spec in self.task_specs():
            if not spec.destination_kinds:
                found.append(
                    f"warning: task `{spec.task}` has no destination_kind/2 fact, so no request; "
                    f"add e.g. destination_kind({spec.task}, recipient). to an .lp file"
                )
            for kind in spec.destination_kinds:
                if kind not in KINDS:
                    found.append(
                        f"warning: destination_kind({spec.task}, {kind}): `{kind}` is not an entity kind ({', '.join(KINDS)})"
                    )
        return tuple(found)

    def sources(self) -> dict[str, str]:
        """``{path: text}`` of the program's files as last read."""
        return {source.path: source.text for source in self._state.sources}

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, KnowledgeBase):
            return NotImplemented
        return self.entities() == other.entities() and self.answer_set() == other.answer_set()

    def __repr__(self) -> str:
        where = self.workspace or "memory"
        counts = ", ".join(f"{k}={v}" for k, v in self.counts().items())
        return f"<KnowledgeBase {where}: {counts}>"

    # ----------------------------------------------------------------- changes

    @staticmethod
    def _check_kind(kind: str) -> str:
        if kind not in KINDS:
            raise UnknownKindError(f"unknown entity kind {kind!r}; the kinds are {', '.join(KINDS)}")
        return kind

    @staticmethod
    def _check_name(surface: str, kind: str | None = None) -> str:
        reason = is_refused_name(surface, kind)
        if reason is not None:
            raise UnsafeNameError(reason)
        return surface

    def add_entity(self, kind: str, surface_name: str, *, another: bool = False) -> Entity:
        """Add an entity of ``kind`` named ``surface_name``; return it with its new identifier.

        The identifier is made by :func:`kb.names.make_identifier` (``Nate`` → ``nate``); the
        surface form is stored as a quoted string. A name some entity already has (compared
        by :func:`kb.names.name_key`: "Alice." and "(Bob)" are Alice's and Bob's names) is refused unless ``another`` asks for a second entity of that name
        (``Nate`` again → ``nate_2``).

        Raises:
            UnknownKindError: ``kind`` is not one of :data:`KINDS`.
            UnsafeNameError: the name cannot be a name: its characters (see :mod:`kb.names`), or
                what it says (a yes or no, a filler, "i don't know", a greeting, "to":
                :func:`kb.names.is_refused_name`).
            DuplicateNameError: an entity already has the name and ``another`` is false.
            UnsatisfiableError: the new facts would break an integrity constraint; nothing is kept.
            KBLockTimeout: another process holds the workspace lock too long.
        """
        self._check_kind(kind)
        surface = self._check_name(normalize_surface(surface_name), kind)
        with self._store.lock():
            self._refresh()
            state = self._state
            if not another:
                self._check_new_name(kind, surface)
            entity = Entity(kind, make_identifier(surface, kind, state.identifiers()), surface)
            facts = [f"{kind}({entity.identifier})", f"name({entity.identifier}, {quote_string(surface)})"]
            self._append(
                entity.facts(),
                facts,
                frozenset({(kind, 1), ("name", 2)}),
                f"adding {kind} `{entity.identifier}` ({surface!r})",
                managed=state.managed + (entity,),
            )
        hook = getattr(self, "_on_added", None)
        if hook is not None:
            try:
                hook(self, entity)
            except BaseException:
                self.remove_entity(entity.identifier)  # KB and lexicon grow together or not at all
                raise
        return entity

    def _check_new_name(self, kind: str, surface: str, *, renaming: str | None = None) -> None:
        """Refuse ``surface`` when an entity (of any kind) already has it; call with the lock held.

        Names are compared by :func:`kb.names.name_key` (case, punctuation, white space and
        look-alike letters ignored: "Alice." and "Аlice" with a Cyrillic А are Alice's name).
        ``renaming`` is the entity being renamed, whose own name does not count.
        """
        state = self._state
        wanted = name_key(surface)
        for identifier, name in state.names.items():
            if identifier == renaming or name_key(name) != wanted:
                continue
            owner = next((k for k in KINDS if identifier in state.kinds[k]), None)
            if owner is None:
                continue  # the name of a role or of something no kind holds
            same = "that name" if name == surface else f"that name ({name!r})"
            if renaming is not None:
                raise DuplicateNameError(
                    f"{surface!r} is already known: the {owner} `{identifier}` has {same}; two entities of one "
                    "name make the name ambiguous",
                    identifier,
                )
            raise DuplicateNameError(
                f"{surface!r} is already known: the {owner} `{identifier}` has {same}; to add a second "
                f"{kind} of that name ask for another (kb add --another, add_entity(..., another=True))",
                identifier,
            )

    def _append(
        self,
        line: str,
        facts: list[str],
        sigs: frozenset[Sig],
        context: str,
        *,
        managed: tuple[Entity, ...] | None = None,
        roles: tuple[Role, ...] | None = None,
    ) -> None:
        """Append ``line`` (the ``facts``, of predicates ``sigs``) to the entity file; call with the lock held.

        Grounds only the new facts where the rules allow, else reloads the program; either way
        clingo checks the change before the file is written.
        """
        state = self._state
        # Append one line: keeps whatever comments the file has, and costs nothing per existing entity.
        current = state.texts.get(ENTITY_FILE, "")
        text = (current if not current or current.endswith("\n") else current + "\n") + line + "\n"
        texts = {**state.texts, ENTITY_FILE: text}
        new_atoms = None
        engine = state.engine
        if engine is not None:
            try:
                new_atoms = engine.add_step(facts, sigs)
            except StepUnsatisfiable:
                state.engine = None
                raise self._diagnose(texts, context) from None
            if engine.poisoned:
                state.engine = None
        if new_atoms is None:
            new_state = self._build(texts, context)
            self._store.write(ENTITY_FILE, text)
            self._state = new_state
            return
        try:
            self._store.write(ENTITY_FILE, text)
        except BaseException:
            state.engine = None
            raise
        state.texts = texts
        state.sources = tuple(Source(s.path, text, True) if s.managed else s for s in state.sources)
        if managed is not None:
            state.managed = managed
        if roles is not None:
            state.roles = roles
        state.absorb(new_atoms)

    def _diagnose(self, texts: Mapping[str, str], context: str) -> Exception:
        store = self._store
        sources = tuple(Source(store.label(n), t, managed=(n == ENTITY_FILE)) for n, t in sorted(texts.items()))
        return diagnose(sources, self._state.analysis, context, self._solve_seconds)

    def _managed_index(self, state: _State, identifier: str) -> int:
        for index, entity in enumerate(state.managed):
            if entity.identifier == identifier:
                return index
        if identifier in state.identifiers():
            raise NotEditableError(
                f"`{identifier}` is not defined in {ENTITY_FILE} but by another .lp file of yours; edit that file instead"
            )
        raise UnknownEntityError(f"no entity `{identifier}` in the knowledge base")

    def _replace(self, managed: tuple[Entity, ...], context: str, roles: tuple[Role, ...] | None = None) -> None:
        text = render_entities(managed, self._state.roles if roles is None else roles)
        texts = {**self._state.texts, ENTITY_FILE: text}
        new_state = self._build(texts, context)
        self._store.write(ENTITY_FILE, text)
        self._state = new_state

    def remove_entity(self, identifier: str) -> Entity:
        """Remove the entity ``identifier`` (and so every request involving it, and its roles); return it.

        Raises:
            UnknownEntityError: no such entity.
            NotEditableError: the entity comes from a user file, not from ``domain.lp``.
        """
        with self._store.lock():
            self._refresh()
            state = self._state
            index = self._managed_index(state, identifier)
            removed = state.managed[index]
            roles = tuple(role for role in state.roles if role.person != identifier)
            self._replace(state.managed[:index] + state.managed[index + 1 :], f"removing `{identifier}`", roles)
        return removed

    def rename_entity(
        self, identifier: str, new_surface: str | None = None, *, new_identifier: str | None = None, another: bool = False
    ) -> Entity:
        """Give ``identifier`` a new surface form and/or a new identifier; return the changed entity.

        A new surface form another entity already has (compared as :meth:`add_entity` compares)
        is refused unless ``another`` allows two entities of one name.

        With a new identifier the requests and the person's roles follow (they are derived from
        or written with the facts); rules and facts in user files that name the old identifier
        are not rewritten.

        Raises:
            UnknownEntityError, NotEditableError: as for :meth:`remove_entity`; NotEditableError
                also when neither a new surface form nor a new identifier is given.
            UnsafeNameError: an unusable surface form, or a new identifier that is not
                ``[a-z][a-z0-9_]*``, reserved, or already used.
            DuplicateNameError: another entity has the new surface form and ``another`` is false.
        """
        if new_surface is None and new_identifier is None:
            raise NotEditableError(f"renaming `{identifier}` needs a new surface form, a new identifier, or both")
        surface = normalize_surface(new_surface) if new_surface is not None else None
        if new_identifier is not None and not is_identifier(new_identifier):
            raise UnsafeNameError(f"{new_identifier!r} is not an identifier ([a-z][a-z0-9_]*, not `none`/`not`)")
        with self._store.lock():
            self._refresh()
            state = self._state
            index = self._managed_index(state, identifier)
            old = state.managed[index]
            if surface is not None:
                self._check_name(surface, old.kind)
                if not another:
                    self._check_new_name(old.kind, surface, renaming=identifier)
            if new_identifier is not None and new_identifier != identifier and new_identifier in state.identifiers():
                raise UnsafeNameError(f"the identifier `{new_identifier}` is already used")
            changed = Entity(old.kind, new_identifier or old.identifier, surface if surface is not None else old.surface)
            roles = tuple(
                Role(changed.identifier, role.identifier, role.phrase) if role.person == identifier else role for role in state.roles
            )
            self._replace(state.managed[:index] + (changed,) + state.managed[index + 1 :], f"renaming `{identifier}`", roles)
        return changed

    # ----------------------------------------------------------------- roles

    def roles(self, person: str | None = None) -> tuple[Role, ...]:
        """Every ``role/2`` of the program (of ``person`` only, if given), sorted by person, then role.

        The phrase is the role's ``name/2`` string, else its identifier with spaces for ``_``.
        Roles written by :meth:`add_role` and roles of user files alike.

        >>> KnowledgeBase.in_memory().roles("bob")
        (Role(person='bob', identifier='lab_supervisor', phrase='lab supervisor'),)
        """
        state = self._state
        found: list[Role] = []
        for text in state.groups.get(("role", 2), ()):
            _, arguments = _split_atom(text)
            holder, identifier = arguments
            if not (_is_constant(holder) and _is_constant(identifier)):
                continue  # a user rule's odd role term: not a role the lexicon can name
            if person is None or holder == person:
                found.append(Role(holder, identifier, state.names.get(identifier, identifier.replace("_", " "))))
        return tuple(sorted(found))

    def add_role(self, person: str, phrase: str) -> Role:
        """Say that the person ``person`` is also called ``phrase`` ("lab supervisor"); return the role.

        The phrase must be a role phrase (letters, spaces, hyphens inside a word; see
        :func:`kb.names.normalize_role_phrase`). A phrase that another person's role already
        has (compared case-insensitively) is that role again; a new phrase gets a fresh
        identifier made like an entity's (``lab supervisor`` → ``lab_supervisor``). Adding a role
        the person already has changes nothing. The KB only records the role: the layer that
        also knows the lexicon writes the phrase as a word for the person.

        Raises:
            UnsafeNameError: the phrase is not a role phrase.
            UnknownEntityError: ``person`` is not a person (``recipient``) of the knowledge base.
            UnsatisfiableError: the new facts would break an integrity constraint; nothing is kept.
            KBLockTimeout: another process holds the workspace lock too long.

        >>> kb = KnowledgeBase.in_memory()
        >>> kb.add_role("dave", "Head of Security")
        Role(person='dave', identifier='head_of_security', phrase='Head of Security')
        >>> kb.add_role("alice", "lab supervisor").identifier
        'lab_supervisor'
        """
        text = self._check_name(normalize_role_phrase(phrase), "role")  # a description ("the boss") may be a role
        with self._store.lock():
            self._refresh()
            state = self._state
            if not isinstance(person, str) or person not in state.kinds["recipient"]:
                kind = next((k for k in KINDS if isinstance(person, str) and person in state.kinds[k]), None)
                what = f"`{person}` is {_a(kind)}, not a person" if kind else f"no person `{person}` in the knowledge base"
                raise UnknownEntityError(f"cannot give a role to {person!r}: {what}")
            existing = self.roles()
            same = next((r.identifier for r in existing if r.phrase.casefold() == text.casefold()), None)
            if same is not None:
                held = next((r for r in existing if r.identifier == same and r.person == person), None)
                if held is not None:
                    return held
                role = Role(person, same, next(r.phrase for r in existing if r.identifier == same))
            else:
                role = Role(person, make_identifier(text, "role", state.identifiers()), text)
            facts = [f"role({role.person}, {role.identifier})", f"name({role.identifier}, {quote_string(role.phrase)})"]
            self._append(
                role.facts(),
                facts,
                frozenset({("role", 2), ("name", 2)}),
                f"adding the role {role.phrase!r} of `{person}`",
                roles=state.roles + (role,),
            )
        return role

    def remove_role(self, person: str, role: str) -> Role:
        """Take the role ``role`` (its identifier or its phrase) from ``person``; return it.

        Raises:
            UnknownEntityError: ``person`` has no such role.
            NotEditableError: the role comes from another .lp file of yours, not from ``domain.lp``.
        """
        with self._store.lock():
            self._refresh()
            state = self._state
            wanted = role.casefold() if isinstance(role, str) else role

            def matches(r: Role) -> bool:
                return r.person == person and (r.identifier == role or r.phrase.casefold() == wanted)

            index = next((i for i, r in enumerate(state.roles) if matches(r)), None)
            if index is None:
                if any(matches(r) for r in self.roles(person)):
                    raise NotEditableError(
                        f"the role {role!r} of `{person}` is not defined in {ENTITY_FILE} but by another .lp file of yours; "
                        "edit that file instead"
                    )
                raise UnknownEntityError(f"`{person}` has no role {role!r}")
            removed = state.roles[index]
            self._replace(state.managed, f"removing the role {removed.phrase!r} of `{person}`", state.roles[:index] + state.roles[index + 1 :])
        return removed
