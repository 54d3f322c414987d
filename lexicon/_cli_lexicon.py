"""``ccgdialog lexicon``: inspect and grow a workspace's lexicon.

    ccgdialog lexicon list [--type T]          lexemes (of type T and its subtypes)
    ccgdialog lexicon add WORDS CONSTANT TYPE  add a lexeme, e.g. add "nate" nate pe
    ccgdialog lexicon check                    load the lexicon and report the first error

Each command works on ``--workspace DIR`` (default: the user's workspace; its
lexicon is copied from the shipped one on first use) or ``--lexicon PATH``
(a lexicon directory or file). New commands are one ``_COMMANDS`` row: a name,
a function adding its arguments and a handler ``(args) -> int``.

The lexicon package knows no knowledge base, yet a word for a person, item or room must
name one the KB has. So the layer that knows both registers this command with hooks
(:func:`register`): ``word_problem`` refuses ``lexicon add ghost ghost pe`` (no such
person), ``lexicon add to bob pe`` ("to" is no name) and ``lexicon add dave bob pe`` ("dave"
already names Dave; ``--ambiguous`` allows it), and ``drift`` lets ``lexicon
check`` report where the lexicon and the KB disagree (exit status 1).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from lexicon._cli_options import lexeme_weight

__all__ = ["DESCRIPTION", "Drift", "UNCONFIRMED", "Unconfirmed", "WordProblem", "register"]

#: What ``ccgdialog lexicon --help`` says (the module docstring above is for developers).
DESCRIPTION = """\
The words the robot understands: its lexicon, kept in the workspace. Examples:

    ccgdialog lexicon list                     every lexeme (word :: meaning); a word of a name a running
                                               dialog learned and nobody confirmed yet is marked unconfirmed
    ccgdialog lexicon list --type pe           only people (a type and its subtypes)
    ccgdialog lexicon list --learned           the words learned from dialogs (kept and tentative), with their evidence
    ccgdialog lexicon add "nate" nate pe       "nate" means the person nate (whom the knowledge base must have)
    ccgdialog lexicon add "dave" bob pe --ambiguous
                                               "dave" means bob too (without --ambiguous refused: dave's word)
    ccgdialog lexicon check                    load the lexicon and report the first error, and where it
                                               and the knowledge base disagree
    ccgdialog lexicon forget java              remove a learned word and never learn it again
    ccgdialog lexicon learn                    learn words anew from every stored training pair

Every command works on the workspace (--workspace DIR, else $CCGDIALOG_WORKSPACE,
else the default workspace; its lexicon is copied from the shipped one on first
use) or on --lexicon PATH (a lexicon directory, or one .ccg file). The words
ccgdialog lexicon add writes are what ccgparse reads for the same workspace.
"""


def _where(args: argparse.Namespace) -> Path:
    from lexicon.grammar import workspace_lexicon_dir

    if getattr(args, "lexicon", None):
        return Path(args.lexicon)
    return workspace_lexicon_dir(getattr(args, "workspace", None))


def _list_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--type", dest="type_name", metavar="T", default=None, help="only lexemes of type T (or a subtype)")
    p.add_argument("--learned", action="store_true",
                   help="list the learned words, kept (learned.ccg) and tentative (tentative.jsonl), with their evidence")


def _list(args: argparse.Namespace) -> int:
    from lexicon.grammar import load

    if getattr(args, "learned", False):  # learning's part (lexicon/_cli_learn.py)
        from lexicon._cli_learn import list_learned

        return list_learned(args)
    grammar = load(_where(args))
    lexemes = grammar.lexemes_of_type(args.type_name) if args.type_name else grammar.lexemes
    if args.type_name and args.type_name not in grammar.hierarchy.declared():
        print(f"ccgdialog lexicon: error: unknown type {args.type_name!r}", file=sys.stderr)
        return 1
    hook: Unconfirmed | None = getattr(args, "lexicon_unconfirmed", None)
    workspace = _workspace_of(args) if hook is not None else None
    unconfirmed = hook(workspace) if hook is not None and workspace is not None else frozenset()

    def pending(lx: Any) -> bool:
        return any(c.name in unconfirmed for c in lx.constants)

    if args.json:
        rows = [{"words": list(lx.words), "constants": [str(c) for c in lx.constants], "weight": lx.weight,
                 "unconfirmed": pending(lx)} for lx in lexemes]
        print(json.dumps(rows, ensure_ascii=False))
    else:
        for lx in lexemes:
            # a comment, so the line still reads as a lexicon line
            print(f"{lx}  {UNCONFIRMED}" if pending(lx) else lx)
    return 0


def _add_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("words", help='what people say, e.g. "nate" or "conference room"')
    p.add_argument("constant", help="the KB identifier, e.g. nate")
    p.add_argument("type_name", metavar="type", help="its type, e.g. pe (person) or it (item)")
    p.add_argument("--weight", type=lexeme_weight, default=0.0, help="the lexeme's weight, -10 to 10 (default 0)")
    p.add_argument("--ambiguous", action="store_true",
                   help="allow words that already name another entity of the kind (else refused: one word for two "
                        "people is ambiguous)")


#: ``word_problem(workspace, words, constant, type, ambiguous) -> reason | None``: why a word may not be
#: added (the layer that knows the KB provides it); ``ambiguous`` allows words another entity has.
WordProblem = Callable[[Path, str, str, str, bool], "str | None"]
#: ``drift(workspace) -> [(severity, message), ...]``: where the lexicon and the KB disagree.
Drift = Callable[[Path], "list[tuple[str, str]]"]
#: ``unconfirmed(workspace) -> constants``: the entities running dialogs learned and nobody confirmed yet,
#: whose words ``lexicon list`` marks (:data:`UNCONFIRMED`).
Unconfirmed = Callable[[Path], frozenset[str]]
#: How ``lexicon list`` marks a word of a name a running dialog learned and nobody has confirmed yet
#: (``"unconfirmed"`` in ``--json``): a comment, so the listed line still reads as a lexicon line.
UNCONFIRMED = "# unconfirmed: a running dialog learned it"


def _workspace_of(args: argparse.Namespace) -> Path | None:
    """The workspace whose KB the lexicon must agree with (``None`` for ``--lexicon PATH``)."""
    if getattr(args, "lexicon", None):
        return None
    from grammars import resolve_workspace

    workspace = getattr(args, "workspace", None)
    return workspace if isinstance(workspace, Path) else resolve_workspace(workspace).path


def _add(args: argparse.Namespace) -> int:
    from lexicon.writer import add_lexeme, plan_lexeme

    hook: WordProblem | None = getattr(args, "lexicon_word_problem", None)
    workspace = _workspace_of(args)
    if hook is not None and workspace is not None:
        from lexicon.errors import LexiconWriteError

        plan_lexeme(_where(args), args.words, args.constant, args.type_name, weight=args.weight)  # the lexicon's own refusals first

        problem = hook(workspace, args.words, args.constant, args.type_name, getattr(args, "ambiguous", False))
        if problem is not None:
            raise LexiconWriteError(f"refusing {args.words!r} :: {args.constant}:{args.type_name}: {problem}")

    changed = add_lexeme(_where(args), args.words, args.constant, args.type_name, weight=args.weight)
    if args.json:
        print(dump(args, {"ok": True, "changed": changed}))
    else:
        print("added" if changed else "already there")
    return 0


def _check(args: argparse.Namespace) -> int:
    from lexicon.grammar import load

    grammar = load(_where(args))
    hook: Drift | None = getattr(args, "lexicon_drift", None)
    workspace = _workspace_of(args)
    drift = hook(workspace) if hook is not None and workspace is not None else []
    if args.json:
        print(dump(args, {"ok": not drift, "entries": len(grammar.entries), "lexemes": len(grammar.lexemes),
                          "drift": [{"severity": severity, "message": message} for severity, message in drift]}))
    else:
        for severity, message in drift:
            print(f"{severity}: {message}")
        if drift:
            print(f"drift: {len(drift)} disagreement(s) between the lexicon and the knowledge base; "
                  "ccgdialog check --repair fixes what it can")
        else:
            print(f"ok: {len(grammar.entries)} entries from {len(grammar.lexemes)} lexemes and the plain entries")
    return 1 if drift else 0


#: (name, help, add-arguments, handler) of each ``lexicon`` command.
_COMMANDS: tuple[tuple[str, str, Callable[[argparse.ArgumentParser], None], Callable[[argparse.Namespace], int]], ...] = (
    ("list", "list the lexemes (words and what they mean)", _list_args, _list),
    ("add", "add a word for a person, item or room (words :: constant:type)", _add_args, _add),
    ("check", "load the lexicon and report the first error", lambda p: None, _check),
)


# Learning's commands (lexicon/_cli_learn.py). The learning experiment runs the dialog agent, so it is
# ``ccgdialog experiment learning`` (dialog/cli/experiment.py).
from lexicon._cli_learn import COMMANDS as _LEARN_COMMANDS  # noqa: E402
from lexicon._cli_learn import dump  # noqa: E402

_COMMANDS = _COMMANDS + _LEARN_COMMANDS


def _options(default: Any) -> argparse.ArgumentParser:
    options = argparse.ArgumentParser(add_help=False)
    where = options.add_mutually_exclusive_group()
    where.add_argument(
        "--workspace",
        metavar="DIR",
        default=default,
        help="the robot's workspace (default: $CCGDIALOG_WORKSPACE, else the default workspace)",
    )
    where.add_argument("--lexicon", metavar="PATH", default=default, help="a lexicon directory or .ccg file instead of a workspace")
    options.add_argument("--json", action="store_true", default=default, help="print JSON on stdout")
    return options


def _guarded(handler: Callable[[argparse.Namespace], int]) -> Callable[[argparse.Namespace], int]:
    def run(args: argparse.Namespace) -> int:
        from lexicon.errors import LexiconError

        try:
            return int(handler(args))
        except BrokenPipeError:
            raise  # the reader went away: the entry point ends quietly
        except (LexiconError, OSError) as exc:
            if getattr(args, "json", False):
                print(dump(args, {"ok": False, "error": str(exc), "type": type(exc).__name__}, ensure_ascii=False))
            print(f"ccgdialog lexicon: error: {exc}", file=sys.stderr)
            return 1

    return run


def register(
    subparsers: argparse._SubParsersAction,  # type: ignore[type-arg]
    *,
    word_problem: WordProblem | None = None,
    drift: Drift | None = None,
    unconfirmed: Unconfirmed | None = None,
) -> None:
    """Add the ``lexicon`` subcommand and its commands to ``subparsers``.

    ``word_problem`` (see :data:`WordProblem`) refuses a word ``lexicon add`` must not write;
    ``drift`` (see :data:`Drift`) makes ``lexicon check`` report disagreements with the KB;
    ``unconfirmed`` (see :data:`Unconfirmed`) lets ``lexicon list`` mark the words of names running
    dialogs learned and nobody confirmed yet. Without them the lexicon is checked on its own (as for
    ``--lexicon PATH`` always).
    """
    top = _options(None)
    common = _options(argparse.SUPPRESS)
    parser = subparsers.add_parser(
        "lexicon",
        help="the words the robot understands: list, add, check, forget and learn words",
        description=DESCRIPTION,
        parents=[top],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.set_defaults(lexicon_word_problem=word_problem, lexicon_drift=drift, lexicon_unconfirmed=unconfirmed)
    commands = parser.add_subparsers(dest="lexicon_command", metavar="LEXCOMMAND")
    for name, help_text, add_args, handler in _COMMANDS:
        p = commands.add_parser(name, help=help_text, parents=[common])
        add_args(p)
        p.set_defaults(func=_guarded(handler))

    def usage(args: argparse.Namespace) -> int:
        parser.print_help(sys.stderr)
        return 2

    parser.set_defaults(func=usage)
