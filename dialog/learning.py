"""Learning from a dialog that ended well: store the training pair, align its new words at once.

The agent calls :func:`learn_from_dialog` after a dialog that ended with a
confirmed or executed request. It turns the request into its logical form
(``<delivery, coffee, bob>`` -> ``(delivery:<it,<pe,ta>> coffee:it bob:pe)``, with
the constants' types taken from the workspace lexicon), appends the pair (the
user's first utterance, that form, the transcript) to ``WORKSPACE/pairs/``, and
runs :func:`lexicon.learn.learn` on the workspace lexicon with that pair as the
new one: the words the line's reading could not read are aligned with the gap of
the confirmed request they fill, and start tentative; a statement two dialogs
aligned the same way (or that the person confirmed) is kept, so the next dialog
loads the grown lexicon and "scoot to the lab" needs fewer turns.

It never raises for learning's own reasons: a request the lexicon cannot
express, a corrupt pair store, a write that would break the lexicon — each comes
back in the report's ``problems`` and the dialog's result stands.
"""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

from ccgparse.errors import CCGParseError
from ccgparse.logic import Application, AtomicType, Constant, FunctionType, Term, TypeHierarchy, constants, normalize, type_of
from grammars import default_workspace
from kb.request import Request
from lexicon.errors import LexiconError
from lexicon.grammar import Grammar, workspace_lexicon, workspace_lexicon_dir
from lexicon.learn import LearnParams, LearnReport, contradict, learn, read_learned
from lexicon.pairs import PairStore

__all__ = ["entity_constant", "learn_from_dialog", "request_meaning"]

_DEFAULT_TYPES = {"item": "it", "recipient": "pe"}


def _constants_by_name(grammar: Grammar) -> dict[str, list[Constant]]:
    out: dict[str, list[Constant]] = {}
    for e in grammar.entries:
        for c in constants(e.semantics):
            if c not in out.setdefault(c.name, []):
                out[c.name].append(c)
    return out


def _entity(name: str, slot: str, known: dict[str, list[Constant]], h: TypeHierarchy) -> Constant:
    """The lexicon's constant for the entity ``name`` with its own type (a room stays ``ro``, never
    ``pe``); a name the lexicon lacks gets the slot's default type."""
    want = AtomicType(_DEFAULT_TYPES[slot])
    entities = [c for c in known.get(name, ()) if not isinstance(c.type, FunctionType)]
    for c in entities:
        if h.is_subtype(c.type, want):
            return c
    if entities:  # a destination that is a room: the action's argument type decides if it fits
        return entities[0]
    return Constant(name, want)


def entity_constant(name: str, slot: str, grammar: Grammar) -> Constant:
    """The constant of ``grammar`` for the entity ``name`` filling ``slot`` ("item" or "recipient"),
    with the entity's own type (a room stays ``ro``); a name the lexicon lacks gets the slot's type."""
    return _entity(name, slot, _constants_by_name(grammar), grammar.hierarchy)


def request_meaning(request: Request, grammar: Grammar) -> Term:
    """The logical form of ``request`` in ``grammar``'s constants.

    The task is the action constant of that name whose result is a task (``ta``);
    its arguments are the item and the recipient, each put where its type fits the
    action's argument types (``delivery:<it,<pe,ta>>`` takes item then recipient,
    ``guidance:<th,ta>`` the recipient alone).

    Raises:
        ValueError: the lexicon has no such task, or the request does not fit its type.
    """
    h = grammar.hierarchy
    known = _constants_by_name(grammar)
    actions = [c for c in known.get(request.task, ()) if isinstance(c.type, FunctionType)]
    if not actions:
        raise ValueError(f"the lexicon has no action constant {request.task!r} for the request {request}")
    values = [("item", request.item), ("recipient", request.recipient)]
    fillers = [_entity(v, slot, known, h) for slot, v in values if v is not None]
    for action in actions:
        args: list[Constant] = []
        t = action.type
        left = list(fillers)
        while isinstance(t, FunctionType):
            pick = next((c for c in left if h.is_subtype(c.type, t.arg)), None)
            if pick is None:
                break
            args.append(pick)
            left.remove(pick)
            t = t.result
        if left or isinstance(t, FunctionType):
            continue
        term = normalize(Application(action, tuple(args)))
        try:
            type_of(term, h)
        except CCGParseError:
            continue
        return term
    raise ValueError(f"the request {request} does not fit the type of {request.task!r} in the lexicon")


def learn_from_dialog(
    workspace: str | os.PathLike[str] | None,
    first_utterance: str,
    request: Request,
    transcript_ref: str | os.PathLike[str] | None = None,
    *,
    params: LearnParams | None = None,
    corrected: bool = False,
    unnamed: frozenset[str] = frozenset(),
) -> LearnReport:
    """Store the pair of a confirmed dialog and learn from it at once.

    The line's aligned statements start tentative (:attr:`LearnReport.tentative`); those
    that now have enough evidence (another dialog aligned them the same way) are kept
    (:attr:`LearnReport.added`) and parsed by every later dialog.

    Args:
        workspace: the robot's workspace (default :func:`grammars.default_workspace`).
        first_utterance: the user's first line of the dialog.
        request: the confirmed or executed request.
        transcript_ref: the dialog's transcript file (stored relative to the workspace).
        params: learning parameters (default :class:`lexicon.learn.LearnParams`).
        corrected: a later answer of the dialog contradicted what the first line said (the
            person took back a value of it): the line is no example of the request, so it is
            not stored and teaches nothing (the report's ``reasons`` says so).
        unnamed: the slots ("item", "recipient") whose value the person said they could not name
            in the dialog ("i don't know his name"): what the first line said of them is someone
            or something the robot was not told, so the line is not stored and teaches nothing
            ("the new intern" is not Bob because the dialog ended with Bob).

    Returns:
        the :class:`lexicon.learn.LearnReport`: what became kept, what is tentative, what was
        pruned, how many stored pairs parse right before and after, and any problems (skipped
        pair-store lines, a request that could not be stored). Never raises for those.
    """
    root = Path(workspace) if workspace is not None else default_workspace()
    problems: list[str] = []
    try:
        directory = workspace_lexicon_dir(root)
        grammar = workspace_lexicon(root)
        meaning = request_meaning(request, grammar)
        # A kept word that nobody confirmed and that reads this line as something the confirmed request
        # does not have is wrong: the person's outcome contradicts it ("treat" kept as the apple, the
        # person wanted the sandwich). It is refused before the line is learned from.
        refused = contradict(directory, first_utterance, meaning)
        if corrected or unnamed:
            why = ("the person corrected this line later in the dialog" if corrected
                   else f"the person could not name the {' or the '.join(sorted(unnamed))} of this line")
            return LearnReport(removed=refused, learned=read_learned(directory).statements, reasons=(("", why),))
        store = PairStore(root)
        pair = store.append(first_utterance, meaning, transcript=transcript_ref, source="dialog", hierarchy=grammar.hierarchy)
        loaded = store.load(grammar.hierarchy)
        report = learn(directory, loaded.pairs, new=[pair], params=params, problems=[str(p) for p in loaded.problems])
        return replace(report, removed=refused + report.removed) if refused else report
    except (LexiconError, ValueError, OSError) as exc:
        problems.append(f"not learned: {exc}")
        return LearnReport(problems=tuple(problems))
