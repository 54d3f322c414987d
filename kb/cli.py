"""``ccgdialog kb``: list, add, remove, rename entities, list requests, check the program.

Every subcommand takes ``--workspace DIR`` (default: ``grammars.default_workspace()``)
and ``--json``. Errors print one line (file errors: ``path:line:col: message``
and the source line) on stderr and exit with status 1, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

from kb.entity import KINDS, Entity
from kb.errors import KBError
from kb.knowledge import KnowledgeBase
from kb.request import Request

__all__ = ["register"]


def _entity_json(entity: Entity) -> dict[str, str]:
    return {"kind": entity.kind, "identifier": entity.identifier, "surface": entity.surface}


def _request_json(request: Request) -> dict[str, str | None]:
    return {"task": request.task, "item": request.item, "recipient": request.recipient}


def _emit(args: argparse.Namespace, data: Any, text: str) -> None:
    if args.json:
        print(json.dumps(data, ensure_ascii=False, sort_keys=True))
    elif text:
        print(text)


def _open(args: argparse.Namespace) -> KnowledgeBase:
    return KnowledgeBase(args.workspace)


def _list(args: argparse.Namespace) -> int:
    kb = _open(args)
    entities = kb.entities(args.kind)
    lines = [f"{e.kind:<10} {e.identifier:<24} {e.surface}" for e in entities]
    _emit(args, [_entity_json(e) for e in entities], "\n".join(lines))
    return 0


def _add(args: argparse.Namespace) -> int:
    entity = _open(args).add_entity(args.kind, args.name)
    _emit(args, _entity_json(entity), f"added {entity.kind} {entity.identifier} ({entity.surface})")
    return 0


def _remove(args: argparse.Namespace) -> int:
    entity = _open(args).remove_entity(args.identifier)
    _emit(args, _entity_json(entity), f"removed {entity.kind} {entity.identifier} ({entity.surface})")
    return 0


def _rename(args: argparse.Namespace) -> int:
    entity = _open(args).rename_entity(args.identifier, args.new, new_identifier=args.identifier_to)
    _emit(args, _entity_json(entity), f"renamed {args.identifier} to {entity.identifier} ({entity.surface})")
    return 0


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
    warnings = kb.warnings()
    if not kb.requests():
        warnings = (*warnings, f"warning: {_NO_REQUESTS}")
    data = {"ok": True, "files": sorted(kb.sources()), "counts": counts, "incremental": kb.incremental, "warnings": list(warnings)}
    _emit(args, data, "\n".join([*warnings, f"ok: {len(kb.sources())} files; {summary}"]))
    return 0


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
                print(json.dumps({"ok": False, "error": message, "type": type(exc).__name__}, ensure_ascii=False))
            print(f"ccgdialog kb: error: {message}", file=sys.stderr)
            return 1

    return run


def _options(workspace_default: Any, json_default: Any) -> argparse.ArgumentParser:
    options = argparse.ArgumentParser(add_help=False)
    options.add_argument(
        "--workspace", metavar="DIR", default=workspace_default, help="workspace directory (default: the user's data directory)"
    )
    options.add_argument("--json", action="store_true", default=json_default, help="print JSON on stdout")
    return options


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``kb`` subcommand and its own subcommands to ``subparsers``."""
    top = _options(None, False)
    # The subcommands accept the options too; SUPPRESS keeps them from resetting what was given before.
    common = _options(argparse.SUPPRESS, argparse.SUPPRESS)
    parser = subparsers.add_parser(
        "kb",
        help="the knowledge base (ASP, clingo)",
        description=__doc__,
        parents=[top],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    commands = parser.add_subparsers(dest="kb_command", metavar="KBCOMMAND")

    p = commands.add_parser("list", help="list entities", parents=[common])
    p.add_argument("kind", nargs="?", choices=KINDS, help="only this kind")
    p.set_defaults(func=_run(_list))

    p = commands.add_parser("add", help="add an entity", parents=[common])
    p.add_argument("kind", choices=KINDS)
    p.add_argument("name", help="its surface name, any text")
    p.set_defaults(func=_run(_add))

    p = commands.add_parser("remove", help="remove an entity", parents=[common])
    p.add_argument("identifier")
    p.set_defaults(func=_run(_remove))

    p = commands.add_parser("rename", help="give an entity a new surface name and/or identifier", parents=[common])
    p.add_argument("identifier")
    p.add_argument("new", nargs="?", default=None, help="the new surface name")
    p.add_argument("--identifier", dest="identifier_to", metavar="ID", default=None, help="a new identifier")
    p.set_defaults(func=_run(_rename))

    p = commands.add_parser("requests", help="list the valid requests", parents=[common])
    p.set_defaults(func=_run(_requests))

    p = commands.add_parser("check", help="load the program and report errors", parents=[common])
    p.set_defaults(func=_run(_check))

    def _help(args: argparse.Namespace) -> int:
        parser.print_help(sys.stderr)
        return 2

    parser.set_defaults(func=_help)
