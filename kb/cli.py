"""``ccgdialog kb``: list, add, remove, rename entities and roles, list tasks and requests, check the program.

    ccgdialog kb add recipient "Nate"              a person (also item, room, task)
    ccgdialog kb add recipient "Nate" --another    a second person called Nate (nate_2, the word "nate 2")
    ccgdialog kb add role bob "lab supervisor"     bob is also "the lab supervisor"
    ccgdialog kb remove role bob "lab supervisor"  take the role away again
    ccgdialog kb list role                         every role (``kb list KIND``: entities)
    ccgdialog kb tasks                             what each task takes and where it goes

A name is checked before it is kept: what is no name ("yes", "i don't know",
"bye", "to") is refused with the reason, and so is a name the KB already has.

Every subcommand takes ``--workspace DIR`` (default by the one rule, :func:`grammars.resolve_workspace`),
``--json`` and ``--solve-seconds S`` (each clingo solve's time limit; default
``$CCGDIALOG_SOLVE_SECONDS``, else 20 s: a program that runs out of it is a
``SolvingTimeout`` naming the user files). Errors print one line (file errors: ``path:line:col: message``
and the source line) on stderr and exit with status 1, never a traceback.

``ccgdialog kb --help`` shows :data:`DESCRIPTION`, written for users, not this docstring.
The ``--json`` objects carry the workspace the command used (``workspace``, ``workspace_from``).

A role phrase is also a word of the workspace lexicon. The kb package knows no
lexicon, so the layer that knows both registers this command with a
``role_words`` hook (:func:`register`) that writes the phrase; the role is
taken back if the hook refuses it. Likewise the :class:`NameHooks` remove and
rename an entity together with the words that name it (``kb remove ellen`` takes
the word "ellen" too; ``kb rename dave David`` teaches "david", and ``--keep-word``
keeps "dave" beside it), and let ``kb check`` report where the KB and the lexicon
disagree (exit status 1).
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from kb.entity import KINDS, Entity
from kb.errors import KBError

if TYPE_CHECKING:  # clingo is loaded by the handlers, not by building the parser (``--help``)
    from kb.knowledge import KnowledgeBase
    from kb.request import Request
    from kb.role import Role, TaskSpec

__all__ = [
    "DESCRIPTION",
    "NameHooks",
    "OpenKB",
    "ROLE",
    "RoleWords",
    "UNCONFIRMED",
    "register",
]

#: What ``ccgdialog kb --help`` says (the module docstring above is for developers).
DESCRIPTION = """\
The robot's knowledge base: the people, items, rooms and tasks it knows, and the
requests they make possible. Examples:

    ccgdialog kb list                              everything the robot knows
    ccgdialog kb list recipient                    only the people (also item, room, task)
    ccgdialog kb add recipient "Nate"              a person (also item, room, task)
    ccgdialog kb add recipient "Nate" --another    a second person called Nate (nate_2, the word "nate 2")
    ccgdialog kb add role bob "lab supervisor"     bob is also "the lab supervisor"
    ccgdialog kb remove role bob "lab supervisor"  take the role away again
    ccgdialog kb list role                         every role
    ccgdialog kb tasks                             what each task takes and where it goes
    ccgdialog kb check                             load the knowledge base and report problems
    ccgdialog kb remove ellen                      remove a person and the words that name her
    ccgdialog kb remove cleaning --task            remove a task (and every request it makes)
    ccgdialog kb rename dave "David"               a new name: the word "david" replaces "dave"
    ccgdialog kb rename dave "David" --keep-word   ... and "dave" stays a word for him too
    ccgdialog kb rename zoe --identifier zoey      a new identifier; the words follow it

A new name is also added to the parser's lexicon, so the robot understands it at once.
A name is checked before it is kept: what is no name ("yes", "i don't know", "bye",
"to") is refused with the reason, and so is a name the knowledge base already has
(unless a running dialog learned it and nobody confirmed it yet: then your add keeps it).
kb list marks such a name "(unconfirmed)": it goes again if that dialog ends unconfirmed.
kb remove of such a name wins over the dialog (its yes does not bring the name back);
kb rename of it waits until the dialog has ended. A name has at most as many words as
the dialog's name prompt takes (max_name_words of agent.yaml, 3 by default).

Every command takes --workspace DIR (default: $CCGDIALOG_WORKSPACE, else the default
workspace), --json and --solve-seconds S (the time limit of each solve of the
knowledge base; default $CCGDIALOG_SOLVE_SECONDS, else 20 s). An error is one message
on stderr (for a broken file: path:line:column, the line and a caret) and exit
status 1.
"""

#: How ``kb list`` marks a name a running dialog learned and nobody has confirmed yet (``"unconfirmed"``
#: in ``--json``): it is in the files for now, and goes again if that dialog ends unconfirmed.
UNCONFIRMED = "(unconfirmed)"

#: The pseudo-kind of ``kb add role`` / ``kb list role`` / ``kb remove role``.
ROLE = "role"

#: ``role_words(kb, role) -> note``: writes the role's phrase as a word for its person (the layer that
#: knows the lexicon provides it); returns a line to show, or raises to have the role taken back.
RoleWords = Callable[["KnowledgeBase", "Role"], str]

#: ``open_kb(workspace, solve_seconds=...) -> KnowledgeBase``: how the command opens the KB (the layer
#: that knows the lexicon gives one whose ``add_entity`` writes the entity's word too).
OpenKB = Callable[..., "KnowledgeBase"]


@dataclass(frozen=True, slots=True)
class NameHooks:
    """How ``kb remove``, ``kb rename`` and ``kb check`` keep the lexicon in step (the layer that knows
    the lexicon provides them).

    Attributes:
        remove: ``remove(kb, identifier) -> (entity, note)`` removes the entity and its words.
        rename: ``rename(kb, identifier, new_surface, new_identifier, keep_word) -> (entity, note)``.
        drift: ``drift(kb) -> [(severity, message), ...]``: where the KB and the lexicon disagree.
        add: ``add(kb, kind, name, another) -> (entity, note)`` adds the entity with its word (a name a
            running dialog learned unconfirmed is kept instead of refused); ``None``: the KB's own add.
    """

    remove: Callable[[KnowledgeBase, str], tuple[Entity, str]]
    rename: Callable[[KnowledgeBase, str, "str | None", "str | None", bool], tuple[Entity, str]]
    drift: Callable[[KnowledgeBase], list[tuple[str, str]]]
    add: Callable[[KnowledgeBase, str, str, bool], tuple[Entity, str]] | None = None


def _entity_json(entity: Entity) -> dict[str, str]:
    return {"kind": entity.kind, "identifier": entity.identifier, "surface": entity.surface}


def _role_json(role: Role) -> dict[str, str]:
    return {"kind": ROLE, "person": role.person, "identifier": role.identifier, "phrase": role.phrase}


def _task_json(spec: TaskSpec) -> dict[str, Any]:
    return {"task": spec.task, "carries_item": spec.carries_item, "destination_kinds": list(spec.destination_kinds)}


def _request_json(request: Request) -> dict[str, str | None]:
    return {"task": request.task, "item": request.item, "recipient": request.recipient}


def _emit(args: argparse.Namespace, data: Any, text: str) -> None:
    if args.json:
        print(json.dumps(_with_workspace(args, data), ensure_ascii=False, sort_keys=True))
    elif text:
        print(text)


def _with_workspace(args: argparse.Namespace, data: Any) -> Any:
    """``data`` with the workspace the command used, when ``data`` is an object (a list stays a list)."""
    workspace = getattr(args, "workspace", None)
    if isinstance(data, dict) and workspace is not None:
        return {**data, "workspace": str(workspace), "workspace_from": getattr(args, "workspace_from", "--workspace")}
    return data


def _open(args: argparse.Namespace) -> KnowledgeBase:
    opener = getattr(args, "kb_opener", None)
    if opener is None:
        from kb.knowledge import KnowledgeBase

        opener = KnowledgeBase
    return opener(args.workspace, solve_seconds=getattr(args, "solve_seconds", None))


def _list(args: argparse.Namespace) -> int:
    kb = _open(args)
    if args.kind == ROLE:
        roles = kb.roles()
        lines = [f"{r.person:<24} {r.identifier:<24} {r.phrase}" for r in roles]
        _emit(args, [_role_json(r) for r in roles], "\n".join(lines))
        return 0
    from kb._store import unconfirmed_entities

    entities = kb.entities(args.kind)
    # a name a running dialog learned and nobody confirmed yet goes again if that dialog ends unconfirmed
    unconfirmed = set(unconfirmed_entities(entities, kb.workspace))
    lines = [f"{e.kind:<10} {e.identifier:<24} {e.surface}" + (f"  {UNCONFIRMED}" if e in unconfirmed else "") for e in entities]
    _emit(args, [{**_entity_json(e), "unconfirmed": e in unconfirmed} for e in entities], "\n".join(lines))
    return 0


def _add(args: argparse.Namespace, role_words: RoleWords | None = None) -> int:
    if args.kind == ROLE:
        if args.phrase is None:
            raise KBError('`kb add role` needs the person and the phrase, e.g. kb add role bob "lab supervisor"')
        kb = _open(args)
        had = set(kb.roles(args.name))
        role = kb.add_role(args.name, args.phrase)
        if role in had:
            note = "nothing changed"
        elif role_words is None:
            note = "no lexicon word written: this kb command was registered without the lexicon layer"
        else:
            try:
                note = role_words(kb, role)
            except Exception as exc:
                # KB and lexicon grow together or not at all
                kb.remove_role(role.person, role.identifier)
                raise KBError(f"the role {role.phrase!r} of {role.person} was not kept: {exc}") from exc
        data = {**_role_json(role), "note": note}
        if role in had:
            _emit(args, data, f"{role.person} already has the role {role.identifier} ({role.phrase}); {note}")
        else:
            _emit(args, data, f"added role {role.identifier} ({role.phrase}) of {role.person}; {note}")
        return 0
    if args.phrase is not None:
        raise KBError(f"`kb add {args.kind}` takes one name, found also {args.phrase!r} (quote a name of several words)")
    hooks: NameHooks | None = getattr(args, "kb_names", None)
    if hooks is not None and hooks.add is not None:
        entity, note = hooks.add(_open(args), args.kind, args.name, args.another)
        data = {**_entity_json(entity), "note": note} if note else _entity_json(entity)
        _emit(args, data, f"added {entity.kind} {entity.identifier} ({entity.surface})" + (f"; {note}" if note else ""))
        return 0
    entity = _open(args).add_entity(args.kind, args.name, another=args.another)
    words = "" if getattr(args, "kb_opener", None) is None or entity.kind == "task" else "; the lexicon knows its name"
    _emit(args, _entity_json(entity), f"added {entity.kind} {entity.identifier} ({entity.surface}){words}")
    return 0


def _remove(args: argparse.Namespace) -> int:
    if args.identifier == ROLE and len(args.rest) == 2:
        role = _open(args).remove_role(*args.rest)
        note = f'the lexicon keeps the phrase; ccgdialog lexicon forget "{role.phrase}" removes it'
        _emit(args, {**_role_json(role), "note": note}, f"removed role {role.identifier} ({role.phrase}) of {role.person}; {note}")
        return 0
    if args.rest:
        raise KBError('`kb remove` takes one identifier, or `role PERSON PHRASE`, e.g. kb remove role bob "lab supervisor"')
    hooks: NameHooks | None = getattr(args, "kb_names", None)
    kb = _open(args)
    _check_removable(kb, args.identifier, task=getattr(args, "task", False))
    if hooks is None:
        entity = kb.remove_entity(args.identifier)
        note = ""
    else:
        entity, note = hooks.remove(kb, args.identifier)
    data = {**_entity_json(entity), "note": note} if note else _entity_json(entity)
    _emit(args, data, f"removed {entity.kind} {entity.identifier} ({entity.surface})" + (f"; {note}" if note else ""))
    return 0


def _check_removable(kb: KnowledgeBase, identifier: str, *, task: bool) -> None:
    """Refuse ``kb remove IDENTIFIER`` of what is no person, item or room: a role's identifier (say how
    to remove the role) and, unless ``task`` says it is meant, a task (it takes every request it makes)."""
    from kb.errors import UnknownEntityError

    try:
        entity: Entity | None = kb.entity(identifier)
    except UnknownEntityError:
        entity = None
    if entity is None:
        role = next((r for r in kb.roles() if r.identifier == identifier), None)
        if role is not None:
            raise KBError(
                f"`{identifier}` is a role of {role.person} ({role.phrase!r}), not a person, item or room; "
                f"to take the role away: ccgdialog kb remove role {role.person} {identifier}"
            )
        return  # the KB's own error names what is missing
    if entity.kind == "task" and not task:
        made = sum(r.task == identifier for r in kb.requests())
        raise KBError(
            f"`{identifier}` is a task, not a person, item or room: removing it takes away every request it makes "
            f"({made} of them) and the words that ask for it stay in the lexicon; to remove it all the same: "
            f"ccgdialog kb remove {identifier} --task"
        )


def _tasks(args: argparse.Namespace) -> int:
    specs = _open(args).task_specs()
    _emit(args, [_task_json(s) for s in specs], "\n".join(s.describe() for s in specs))
    return 0


def _rename(args: argparse.Namespace) -> int:
    hooks: NameHooks | None = getattr(args, "kb_names", None)
    kb = _open(args)
    before = kb.managed_entity(args.identifier)
    if _same_name(before, args.new, args.identifier_to):
        # "Ｂｏｂ" (fullwidth) is "Bob" once normalised: say so, and change nothing
        spelled = "" if args.new == before.surface else f" ({args.new!r} is that name once normalised)"
        _emit(args, {**_entity_json(before), "note": "nothing changed"},
              f"nothing changed: the {before.kind} {before.identifier} is already called {before.surface!r}{spelled}")
        return 0
    if hooks is None:
        entity = kb.rename_entity(args.identifier, args.new, new_identifier=args.identifier_to)
        note = ""
    else:
        entity, note = hooks.rename(kb, args.identifier, args.new, args.identifier_to, args.keep_word)
    data = {**_entity_json(entity), "note": note} if note else _entity_json(entity)
    _emit(args, data, f"renamed {args.identifier} to {entity.identifier} ({entity.surface})" + (f"; {note}" if note else ""))
    return 0


def _same_name(entity: Entity, new: str | None, new_identifier: str | None) -> bool:
    """Whether renaming ``entity`` to ``new`` (and ``new_identifier``) changes nothing: the identifier stays
    and the new name is the stored one once normalised (:func:`kb.names.normalize_surface`)."""
    from kb.errors import UnsafeNameError
    from kb.names import normalize_surface

    if new is None or new_identifier not in (None, entity.identifier):
        return False
    try:
        return normalize_surface(new) == entity.surface
    except UnsafeNameError:
        return False  # the rename itself says why the name is refused


_NO_REQUESTS = "no valid requests: no rule derives request/3 (are the shipped requests.lp rules missing?)"


def _requests(args: argparse.Namespace) -> int:
    requests = _open(args).requests()
    if not requests:  # a valid state, but never a silent empty answer
        print(f"ccgdialog kb: {_NO_REQUESTS}", file=sys.stderr)
    _emit(args, [_request_json(r) for r in requests], "\n".join(str(r) for r in requests))
    return 0


def _check(args: argparse.Namespace) -> int:
    kb = _open(args)
    counts = kb.counts()
    summary = ", ".join(f"{v} {k}" for k, v in counts.items())
    warnings = kb.warnings() + kb.task_warnings()
    hooks: NameHooks | None = getattr(args, "kb_names", None)
    drift = hooks.drift(kb) if hooks is not None else []
    if not kb.requests():
        # the robot cannot run on it at all (what chat and serve refuse at start): an error, first
        from kb.readiness import no_request_reason

        drift = [("error", f"the knowledge base allows no request, so the robot cannot run: {no_request_reason(kb) or _NO_REQUESTS}"),
                 *drift]
    data = {"ok": not drift, "files": sorted(kb.sources()), "counts": counts, "incremental": kb.incremental, "warnings": list(warnings),
            "drift": [{"severity": severity, "message": message} for severity, message in drift]}
    if drift and not kb.requests():
        tail = "not ok: the robot cannot run on this knowledge base"
    elif drift:
        tail = f"drift: {len(drift)} disagreement(s) between the knowledge base and the lexicon; ccgdialog check --repair fixes what it can"
    else:
        tail = f"ok: {len(kb.sources())} files; {summary}"
    _emit(args, data, "\n".join([*warnings, *(f"{severity}: {message}" for severity, message in drift), tail]))
    return 1 if drift else 0


def _run(handler: Any) -> Any:
    def run(args: argparse.Namespace) -> int:
        try:
            return int(handler(args))
        except BrokenPipeError:
            # the reader (e.g. `| head`) went away: stop quietly; nothing more can be written there
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            return 1
        except (KBError, OSError) as exc:
            message = str(exc)
            if getattr(args, "json", False):
                failure = {"ok": False, "error": message, "type": type(exc).__name__}
                print(json.dumps(_with_workspace(args, failure), ensure_ascii=False))
            print(f"ccgdialog kb: error: {message}", file=sys.stderr)
            return 1

    return run


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"expected a positive number of seconds, found {text!r}")
    return value


def _options(workspace_default: Any, json_default: Any, seconds_default: Any = None) -> argparse.ArgumentParser:
    options = argparse.ArgumentParser(add_help=False)
    options.add_argument(
        "--workspace",
        metavar="DIR",
        default=workspace_default,
        help="the robot's workspace (default: $CCGDIALOG_WORKSPACE, else the default workspace)",
    )
    options.add_argument("--json", action="store_true", default=json_default, help="print JSON on stdout")
    options.add_argument(
        "--solve-seconds",
        type=_seconds,
        metavar="S",
        default=seconds_default,
        help="time limit of each solve of the knowledge base (default: $CCGDIALOG_SOLVE_SECONDS, else 20)",
    )
    return options


def register(
    subparsers: argparse._SubParsersAction,  # type: ignore[type-arg]
    *,
    role_words: RoleWords | None = None,
    open_kb: OpenKB | None = None,
    names: NameHooks | None = None,
) -> None:
    """Add the ``kb`` subcommand and its own subcommands to ``subparsers``.

    ``role_words`` (see :data:`RoleWords`) writes a new role's phrase into the workspace
    lexicon; without it ``kb add role`` records the role in the KB only and says so.
    ``open_kb`` (see :data:`OpenKB`) opens the KB, e.g. one that writes new names into the lexicon.
    ``names`` (see :class:`NameHooks`) removes and renames entities with their words and reports
    drift in ``kb check``; without it those commands change the KB only.
    """
    top = _options(None, False)
    # The subcommands accept the options too; SUPPRESS keeps them from resetting what was given before.
    common = _options(argparse.SUPPRESS, argparse.SUPPRESS, argparse.SUPPRESS)
    parser = subparsers.add_parser(
        "kb",
        help="the knowledge base: list, add, remove and rename people, items, rooms and roles",
        description=DESCRIPTION,
        parents=[top],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.set_defaults(kb_opener=open_kb, kb_names=names)
    commands = parser.add_subparsers(dest="kb_command", metavar="KBCOMMAND")

    p = commands.add_parser("list", help="list the people, items, rooms and tasks (or the roles)", parents=[common])
    p.add_argument("kind", nargs="?", choices=(*KINDS, ROLE), help="only this kind (role: the roles)")
    p.set_defaults(func=_run(_list))

    p = commands.add_parser("add", help="add a person, item, room or task, or a role of a person", parents=[common])
    p.add_argument("kind", choices=(*KINDS, ROLE), help="what to add: an entity of this kind, or a role")
    p.add_argument("name", help="its surface name, any text (for a role: the person's identifier)")
    p.add_argument("phrase", nargs="?", default=None, help='for a role only: the phrase, e.g. "lab supervisor"')
    p.add_argument(
        "--another",
        action="store_true",
        help="add a second entity with a name the KB already has (else a known name is refused: nate_2 is never made by mistake)",
    )
    p.set_defaults(func=_run(functools.partial(_add, role_words=role_words)))

    p = commands.add_parser("remove", help="remove a person, item, room or task, or (role PERSON PHRASE) a role", parents=[common])
    p.add_argument("identifier", help="the entity's identifier, e.g. nate (or the word 'role')")
    p.add_argument("rest", nargs="*", metavar="PERSON PHRASE", help="after 'role': the person and the role's phrase or identifier")
    p.add_argument("--task", action="store_true",
                   help="remove a task (else refused: a task takes every request it makes with it)")
    p.set_defaults(func=_run(_remove))

    p = commands.add_parser("tasks", help="what each task takes and where it goes", parents=[common])
    p.set_defaults(func=_run(_tasks))

    p = commands.add_parser("rename", help="give a person, item, room or task a new name and/or identifier", parents=[common])
    p.add_argument("identifier", help="the entity's identifier, e.g. nate")
    p.add_argument("new", nargs="?", default=None, help="the new surface name")
    p.add_argument("--identifier", dest="identifier_to", metavar="ID", default=None, help="a new identifier")
    p.add_argument(
        "--keep-word",
        action="store_true",
        help="keep the old name as a word for the entity beside the new one (default: the new name's word replaces it)",
    )
    p.set_defaults(func=_run(_rename))

    p = commands.add_parser("requests", help="list the requests the robot can carry out", parents=[common])
    p.set_defaults(func=_run(_requests))

    p = commands.add_parser("check", help="load the knowledge base and report errors and warnings", parents=[common])
    p.set_defaults(func=_run(_check))

    def _help(args: argparse.Namespace) -> int:
        parser.print_help(sys.stderr)
        return 2

    parser.set_defaults(func=_help)
