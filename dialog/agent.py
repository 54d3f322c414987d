"""The dialog agent: Algorithm 1 at the language level, with KB and lexicon growing together.

:class:`Agent` is what a robot's own loop talks to::

    agent = Agent(workspace, seed=0)
    print(agent.start())                      # "How can I help you?"
    while True:
        r = agent.respond(input())            # a Response (frozen)
        print(r.text)
        if r.done:
            break                             # r.request, r.learned

Each answer is parsed with the workspace's grammar, turned into observations
(:mod:`dialog.observe`) for the question just asked, and given to the
:class:`~dialog.manager.DialogManager`, whose decision becomes the next line
(:mod:`dialog.nlg`). When the manager decides that the KB lacks an entity, the
robot asks for its name; the answer is read by :func:`dialog.names.read_name_answer`
(the grammar's answer frames, "his name is X", "it's called X", leave the unknown
words of the name), and the name is added to the KB (safely: the KB makes the ASP identifier and escapes the surface
form), inserted into the workspace lexicon as a lexeme of type ``pe`` / ``it``,
and the grammar is reloaded. Both POMDPs are rebuilt from the KB, the dialog
track is re-solved (policy cache, warm start from the previous policy — the
knowledge track is only tracked, never solved, as in the paper) and the
manager switches to the new models. Every later session on the workspace parses
the new word — if the dialog's request was confirmed: after the report the robot
asks "Is that right?" (``confirm_report``); a yes keeps what the dialog taught
(entities, the training pair, learned words), a no reopens the dialog, and a dialog
that ends unconfirmed has its entities removed from the KB and the lexicon again.
An answer at the name prompt that is a sentence about a known thing ("joe means
coffee") teaches no name: the robot asks "Is 'joe' another word for coffee?"
(:class:`AliasQuestion`); a yes is remembered, and the word is kept as a word of the
known thing (a statement a person confirmed, :func:`lexicon.learn.teach`) only when the
dialog ends confirmed with that value: nothing is written before.

The agent keeps no global state and prints nothing; it may write a JSON-lines
transcript to ``WORKSPACE/transcripts/``.
"""

from __future__ import annotations

import copy
import dataclasses
import datetime as _dt
import functools
import json
import os
import re
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from dialog import _agent_backends as backends
from dialog._yaml import read_workspace_yaml_text, read_yaml
from dialog.errors import DialogError
from dialog.growth import give_words_to_entities, give_words_to_roles
from dialog.manager import (
    Ask,
    AugmentationTrigger,
    Augment,
    Decision,
    DialogManager,
    ManagerParams,
    Observation,
    Report,
    Reword,
    Stop,
    TurnRecord,
    dual_track,
    report_policy,
)
from dialog.model import UNKNOWN, DialogModel, KnowledgeModel, build_dialog_model, build_knowledge_model, load_params
from dialog.names import DECLINED, TITLES, NameAnswer, display_name, extract_name, read_name_answer, written
from dialog.nlg import Templates
from dialog.observe import (
    ANSWER_WORDS,
    Interpretation,
    interpret,
    name_problem,
    slot_values_of,
    utterance_act,
)
from dialog.ready import BackgroundSolve
from grammars import Journal, Recovery, Undo, atomic_write, crash_point, default_workspace, domain_file, recover_workspace
from kb.readiness import require_requests
from kb.request import Request

__all__ = [
    "Agent",
    "AgentError",
    "AliasQuestion",
    "AgentParams",
    "Learned",
    "NOISE_MODELS",
    "POLICIES",
    "ReportCheck",
    "Response",
    "SpeakerQuestion",
    "SpellingCheck",
    "WordCheck",
    "extract_name",
    "load_agent_params",
    "policy_kind",
]


#: Words after which a yes says more than yes ("yes but bring a coke"): the rest is read as an answer.
_RESERVATIONS = frozenset({"but", "except", "although", "though", "however", "only"})


def _answer_word(token: str) -> bool | None:
    """Whether the parser token ``token`` says yes (``True``) or no (``False``) by itself: an answer
    word (:data:`dialog.observe.ANSWER_WORDS`) or a slip in one ("yse", "yess", "yesss", "nopr"),
    else ``None``. A slip is one edit from an answer word of three letters or more, after repeated
    letters are taken as one, in a token that is no English word itself ("yet" is not "yes").

    >>> [_answer_word(w) for w in ("yes", "yse", "yesss", "nope", "yet", "coffee", "to")]
    [True, True, True, False, None, None, None]
    """
    for answer in (False, True):
        if token in ANSWER_WORDS[answer]:
            return answer
    from ccgparse.correction import edit_distance, word_zipf

    if len(token) < 2 or not token.isalpha() or word_zipf(token) >= 3.0:
        return None
    squeezed = re.sub(r"(.)\1+", r"\1", token)
    for answer in (False, True):
        for word in sorted(ANSWER_WORDS[answer]):
            if len(word) >= 3 and (squeezed == word or edit_distance(squeezed, word, 1) <= 1 or edit_distance(token, word, 1) <= 1):
                return answer
    return None


#: Words that join two people in one request ("to nate and ines", "alice or bob").
_JOINING = frozenset({"and", "or", "&", "plus"})

#: Words of a sentence that gives a name ("his name is Nathan", "it is called a latte", "call her
#: Ines"): said to "Is that right?", such a sentence corrects a name just learned.
_NAMING_WORDS = frozenset({"name", "named", "called", "call"})


class AgentError(DialogError, RuntimeError):
    """The agent cannot go on (e.g. ``respond`` after the dialog ended, or a broken workspace)."""


# --------------------------------------------------------------------------- parameters


_DEFAULT_MAX_TURNS = 30

#: The agent's dialog policies: ``auto`` (by the domain's size: ``solve`` up to
#: :data:`dialog.summary.AUTO_FLAT_MAX_REQUESTS` requests, ``summary`` above), ``solve`` (the flat
#: POMDP solved, cached per model), ``summary`` (planned in the summary space, any size, on an
#: implicit model) and ``report`` (no solving: the reports' values and the lookahead).
POLICIES = ("auto", "solve", "summary", "report")

#: The observation noise the models are built with (``agent.yaml``'s ``noise_model``, ``chat --profile``):
#: ``fitted`` from transcripts (``ccgdialog model fit``), ``tuned`` the ``pomdp`` section's numbers.
NOISE_MODELS = ("fitted", "tuned")


@dataclass(frozen=True, slots=True)
class AgentParams:
    """The agent's parameters (``grammars/default/agent.yaml``, section ``agent``) and the manager's.

    See the YAML file for each field's meaning.
    """

    solve_seconds: float = 5.0
    augment_solve_seconds: float = 1.0
    knowledge_solve_seconds: float = 0.3
    solve_iterations: int | None = None
    augment_solve_iterations: int | None = None
    confirm_report: bool = True
    policy: str = "auto"
    max_turns: int = _DEFAULT_MAX_TURNS
    max_input_chars: int = 400
    max_name_words: int = 3
    max_name_attempts: int = 3
    n_best: int = 5
    background_solve: bool = False
    ask_heard_min: float = 0.5
    typed_weight: float = 1.0
    noise_model: str = "tuned"
    transcript: bool = True
    learn_words: bool = True
    ask_new_words: bool = True
    name_fillers: tuple[str, ...] = ()
    name_trailers: tuple[str, ...] = ()
    manager: ManagerParams = field(default_factory=ManagerParams)


def _section(data: Any, name: str, origin: str) -> dict[str, Any]:
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise AgentError(f"{origin}: expected a mapping with sections 'agent' and 'manager'")
    section = data.get(name) or {}
    if not isinstance(section, Mapping):
        raise AgentError(f"{origin}: section {name!r} must be a mapping")
    return dict(section)


def load_agent_params(
    overrides: Mapping[str, Any] | None = None, *, workspace: str | os.PathLike[str] | None = None
) -> AgentParams:
    """The shipped agent parameters, then ``WORKSPACE/agent.yaml``, then ``overrides``.

    ``overrides`` may set agent fields directly (``{"max_turns": 10}``) and manager fields
    under ``"manager"`` (``{"manager": {"tau_b": 0.5}}``).

    Raises:
        AgentError: for an unknown name, a bad value or a file that is not YAML.
    """
    sources = [(read_yaml(domain_file("agent.yaml"), "grammars/default/agent.yaml", AgentError), "grammars/default/agent.yaml")]
    if workspace is not None:
        path = Path(workspace) / "agent.yaml"
        if path.exists():  # a directory of that name is an error, never silently the shipped parameters
            sources.append((read_yaml(read_workspace_yaml_text(path, workspace, AgentError), str(path), AgentError), str(path)))
    agent: dict[str, Any] = {}
    manager: dict[str, Any] = {}
    for data, origin in sources:
        stray = sorted(str(k) for k in (data or {}) if k not in ("agent", "manager")) if isinstance(data, dict) else []
        if stray:
            # "policy: report" at the top is not read: say so, never ignore it
            raise AgentError(f"{origin}: unknown section(s) {', '.join(stray)}: the parameters go under 'agent:' "
                             "or 'manager:', indented")
        agent.update(_section(data, "agent", origin))
        manager.update(_section(data, "manager", origin))
    if overrides:
        extra = dict(overrides)
        manager.update(dict(extra.pop("manager", None) or {}))
        agent.update(extra)
    known = {f.name for f in dataclasses.fields(AgentParams)} - {"manager"}
    unknown = sorted(set(agent) - known)
    if unknown:
        raise AgentError(f"unknown agent parameter(s) {', '.join(unknown)} (known: {', '.join(sorted(known))})")
    for key in ("name_fillers", "name_trailers"):
        if key in agent:
            agent[key] = tuple(str(w).lower() for w in agent[key] or ())
    manager.setdefault("max_turns", agent.get("max_turns", _DEFAULT_MAX_TURNS))
    if agent.get("noise_model", "tuned") not in NOISE_MODELS:
        raise AgentError(f"noise_model must be one of {', '.join(NOISE_MODELS)}, found {agent.get('noise_model')!r}")
    if agent.get("policy", "auto") not in POLICIES:
        raise AgentError(f"policy must be one of {', '.join(POLICIES)}, found {agent.get('policy')!r}")
    if agent.get("policy") == "report":
        manager["lookahead"] = True  # the report policy acts only through the lookahead
    try:
        return AgentParams(**agent, manager=ManagerParams.from_mapping(manager))
    except (TypeError, ValueError) as exc:
        raise AgentError(f"bad agent parameters: {exc}") from None


# --------------------------------------------------------------------------- values


def _line_words(line: str) -> tuple[str, ...]:
    """The words of a line as the name heuristics see them: lower case, apostrophes and hyphens kept
    inside a word ("o'brien", "jean-luc")."""
    return tuple(_WORD.findall(line.lower()))


_WORD = re.compile(r"[\w'-]+")


@dataclass(frozen=True, slots=True)
class Learned:
    """An entity the robot learned in this dialog: KB kind, ASP identifier, surface form, lexicon words."""

    kind: str
    identifier: str
    surface: str
    words: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class SpeakerQuestion:
    """The robot asks who is talking ("Who are you?"): a request was for the speaker ("get me a
    coffee") and the session has no known speaker. The answer is read as the recipient."""


@dataclass(frozen=True, slots=True)
class AliasQuestion:
    """The robot asks "Is 'joe' another word for coffee?": the answer at the name prompt (``augment``)
    was a sentence about a known thing ("joe means coffee", "it's a kind of coffee").

    A yes counts as the answer and remembers ``words`` as a word for the known ``value`` of slot
    ``kind``, kept only if the dialog ends confirmed with that value (nothing is written before); a
    no asks for the name again. ``named``: the person answered the name prompt with the known
    ``value`` itself ("it is coffee", after "a latte to ellen"), and the question is about the word
    the robot did not know; a no then takes ``value`` as the answer and keeps no word.
    """

    augment: Augment
    kind: str
    value: str
    surface: str
    words: tuple[str, ...]
    named: bool = False

    @property
    def slot(self) -> str:
        """The slot the word would be a value of (the kind asked for)."""
        return self.kind


@dataclass(frozen=True, slots=True)
class SpellingCheck:
    """The robot reads a spoken spelling back at the name prompt: "Nate, N-A-T-E — is that right?"
    (:meth:`Agent.respond_heard` with ``spelled``). Letters are easily misheard (m for n, b for e),
    so a heard spelling is learned only after a yes; a no asks for the spelling again.

    Attributes:
        augment: the name prompt it answers.
        name: the letters heard, as one word ("nate").
    """

    augment: Augment
    name: str


@dataclass(frozen=True, slots=True)
class ReportCheck:
    """The robot has said its report and asks "Is that right?" (``confirm_report``).

    A yes ends the dialog with ``request`` confirmed (its words, pairs and entities are kept);
    a no reopens the dialog (:meth:`dialog.manager.DialogManager.reopen`).
    """

    request: Request
    action: int


@dataclass(frozen=True, slots=True)
class WordCheck:
    """A confirmed dialog taught a new tentative statement, and the robot asks the person about it
    ("I did not know 'scoot'. Does it mean go?"; agent.yaml ``ask_new_words``).

    The dialog's request is decided already: a yes keeps the statement at once
    (:func:`lexicon.learn.confirm`), a no refuses it for good (:func:`lexicon.learn.refuse`),
    anything else (a bye, the input ending) ends the dialog with the statement still tentative.

    Attributes:
        words: the word or phrase the robot did not know.
        slot: what it would fill: ``"task"``, ``"item"`` or ``"recipient"``.
        value: what it would mean there: the task's name or the entity's identifier.
        request: the dialog's confirmed request.
        statement: the tentative :class:`lexicon.learn.LearnedStatement` asked about.
    """

    words: tuple[str, ...]
    slot: str
    value: str
    request: Request
    statement: Any = field(default=None, compare=False)


@dataclass(frozen=True, slots=True)
class Response:
    """The robot's reply to one user line.

    Attributes:
        text: what the robot says.
        done: the dialog is over (a report, or the turn cap).
        action: the robot's move: ``"reword"``, an action name of the dialog POMDP
            (``ask-item``, ``confirm-recipient-bob``, ``report-...``), ``"augment-recipient"`` /
            ``"augment-item"`` (asking for a name), ``"ask-speaker"`` ("Who are you?"), ``"word-check"``
            ("Does 'scoot' mean go?", :class:`WordCheck`), ``"stop"`` (the turn cap) or ``"quit"``
            (the user ended the dialog). After "help" it is the
            pending question's, asked again.
        observations: ``(action, observation)`` names applied for the user's line.
        note: how the line was understood (reading used, random observations, unknown words).
        entropies: ``(H(b), H(b+))`` after the turn.
        request: the reported request, once ``done`` (``None`` after the turn cap).
        learned: entities added to the KB and lexicon so far in this dialog (once ``done``:
            those kept).
        words_learned: lexicon statements learned from this dialog's first request once it
            ended with a confirmed report (new ways of referring to known things; see
            :mod:`dialog.learning`).
        confirmed: the dialog ended with a request the user confirmed (a yes to "Is that
            right?", or with ``confirm_report`` off a yes to every slot's value during the dialog).
        undone: entities learned in this dialog and removed again from the KB and lexicon
            because it ended unconfirmed.
    """

    text: str
    done: bool
    action: str
    observations: tuple[tuple[str, str], ...] = ()
    note: str = ""
    entropies: tuple[float, float] = (0.0, 0.0)
    request: Request | None = None
    learned: tuple[Learned, ...] = ()
    words_learned: tuple[str, ...] = ()
    confirmed: bool = False
    undone: tuple[Learned, ...] = ()


# --------------------------------------------------------------------------- names
# The name prompt's answers are read by dialog.names (one reader, through the grammar's frames);
# extract_name stays importable from here for the callers that strip words themselves.


# --------------------------------------------------------------------------- the agent


#: Solved policies of the shipped domain (package data ``grammars/default/policies/``): a fresh
#: workspace takes its first policies from here when the model's fingerprint and the solve's recipe
#: match (see :mod:`dialog.pomdp.cache`); ``python benchmarks/ship_policies.py`` regenerates them.
SHIPPED_POLICIES = resources.files("grammars").joinpath("default", "policies")


def solve_recipe(iterations: int | None, seconds: float) -> str:
    """The recipe of the agent's solve from scratch: counted (``iterations`` trials; ``seconds`` is a
    cap that does not change the policy) or timed (``seconds``)."""
    return f"solve(max_iterations={iterations})" if iterations is not None else f"solve(time_limit={seconds:g})"


def policy_kind(policy: str, n_requests: int) -> str:
    """The policy an agent with parameter ``policy`` uses for a domain of ``n_requests`` dialog requests:
    ``auto`` resolves by size (:func:`dialog.summary.choose_policy`), the others stand.

    >>> policy_kind("auto", 63), policy_kind("auto", 10_000), policy_kind("report", 10_000)
    ('solve', 'summary', 'report')
    """
    if policy != "auto":
        return policy
    from dialog.summary import choose_policy

    return "solve" if choose_policy(n_requests) == "flat" else "summary"


#: Models built lately, by what they are built from: agents of one domain (a web service's dialogs)
#: share them instead of a copy each (models are values: frozen, never changed once built).
_BUILT: dict[tuple[Any, ...], tuple[DialogModel, KnowledgeModel]] = {}
_BUILT_LOCK = threading.Lock()
_BUILT_KEPT = 8


def _models(requests: tuple[Request, ...], workspace: Path, policy: str, noise_model: str = "tuned") -> tuple[DialogModel, KnowledgeModel, str]:
    """Both tracks' models and the policy kind they are planned with (see :func:`policy_kind`).

    ``noise_model`` ``"fitted"`` takes the observation noise fitted from transcripts
    (:func:`dialog.model.fitted_noise`), ``"tuned"`` the ``pomdp`` section's numbers as they are.
    Under the summary policy both are implicit (no dense arrays: an office building's 10,000
    requests cost a second, not gigabytes). Models of the same requests and parameters are built
    once and shared (the last few kept)."""
    params = load_params(workspace=workspace, fitted=noise_model == "fitted")
    n_requests = len({r for r in requests if UNKNOWN not in (r.item, r.recipient)})
    kind = policy_kind(policy, n_requests)
    implicit = True if kind == "summary" else None
    key = (tuple(requests), params, implicit)
    with _BUILT_LOCK:
        built = _BUILT.pop(key, None)
        if built is not None:
            _BUILT[key] = built  # the most recently used last
            return built[0], built[1], kind
    # Item and person may both be unknown in one request ("bring a latte to priya").
    built = (build_dialog_model(requests, params, implicit=implicit),
             build_knowledge_model(requests, params, both_unknown=True, implicit=implicit))
    with _BUILT_LOCK:
        _BUILT[key] = built
        while len(_BUILT) > _BUILT_KEPT:
            del _BUILT[next(iter(_BUILT))]
    return built[0], built[1], kind


def _without_surrogates(text: str) -> str:
    """``text`` with lone surrogates replaced by U+FFFD: bytes that were not UTF-8 (carried as
    ``surrogateescape`` code points, or sent as ``"\\udcff"`` in JSON) cannot be written to a
    transcript or the study's store, and the dialog should go on rather than fail there. One U+FFFD
    per surrogate, as decoding with ``errors="replace"`` gives one per bad byte."""
    return "".join("\ufffd" if "\ud800" <= c <= "\udfff" else c for c in text) if not text.isascii() else text


class Agent:
    """A dialog agent on a workspace (see the module docstring).

    Args:
        workspace: the robot's workspace directory (default :func:`grammars.default_workspace`).
        seed: seeds the random observations made for answers that do not parse.
        params: overrides of the agent's parameters (see :func:`load_agent_params`), or an
            :class:`AgentParams`.
        trigger: the augmentation strategy (default: the paper's dual-track test).
        progress: called with a short plain-words line for the person ("learning Nate ...": a step
            under way ends in "...", "getting better at dialogs with Nate in the background" is a
            note), e.g. to print on stderr.
        solve_progress: called as ``solve_progress(label, p)`` while a policy is solved, with a
            label such as ``"solving the dialog policy"`` and a ``dialog.pomdp.solver.SolveProgress``
            ``p`` after every trial and once with ``p.done``; a
            ``dialog.pomdp.progress.SolveBars()`` shows a bar on stderr. Not called for a policy
            read from the cache or the shipped ones.
        shipped: take a fresh workspace's policies from the ones shipped for the shipped domain
            (:data:`SHIPPED_POLICIES`) when they are exactly what this agent would solve;
            ``False`` (or ``CCGDIALOG_NO_SHIPPED_POLICIES=1`` in the environment) always solves.
        speaker: the person talking to the robot (a known person's identifier or name, any
            case), so "get me a coffee" is a delivery to them; ``None``: the robot asks
            "Who are you?" when a request is for the speaker.
        keep_learned: for dialogs sharing one workspace (a web service): called with each
            entity an unconfirmed dialog is about to remove again; ``True`` keeps it (another
            dialog confirmed it or still uses it). Default: keep only the entities this dialog
            took over from another (a name another dialog added since this one read the KB).
        recovered: what the caller's :func:`grammars.recover_workspace` of this workspace found just
            before (``ccgdialog chat`` recovers at start, as every command does); ``None``: the agent
            recovers the workspace itself.

    Raises:
        AgentError: for bad parameters or a speaker the KB does not know; the KB's and
            lexicon's own errors for a broken workspace.
    """

    def __init__(
        self,
        workspace: str | os.PathLike[str] | None = None,
        seed: int = 0,
        params: AgentParams | Mapping[str, Any] | None = None,
        *,
        trigger: AugmentationTrigger = dual_track,
        progress: Any = None,
        speaker: str | None = None,
        solve_progress: Callable[[str, Any], None] | None = None,
        shipped: bool = True,
        keep_learned: Callable[[Learned], bool] | None = None,
        background_progress: Callable[[str, Any], None] | None = None,
        recovered: Recovery | None = None,
        solve_pool: Any = None,
    ) -> None:
        self.workspace = Path(workspace) if workspace is not None else default_workspace()
        self.workspace.mkdir(parents=True, exist_ok=True)
        # What dialogs that died unconfirmed had learned is taken back before anything reads the workspace
        # (by the caller just now, when it says so: the command line recovers every workspace it opens).
        self.recovered = recovered if recovered is not None else recover_workspace(self.workspace)
        #: How to undo each name this dialog learned, kept in the workspace until the dialog has ended.
        self.journal = Journal(self.workspace, label="dialog" if keep_learned is None else "service dialog")
        self._journal_keys: dict[str, str] = {}  # identifier -> journal key
        self.params = params if isinstance(params, AgentParams) else load_agent_params(params, workspace=self.workspace)
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self._progress = progress
        self._solve_progress = solve_progress
        self._background_progress = background_progress
        #: Where the background re-solve runs: ``None``, a thread of this process; else a process pool
        #: (:func:`dialog.ready.solve_pool`), so the solve does not slow other dialogs' turns (a server).
        self.solve_pool = solve_pool
        #: The re-solve after a learned name running in the background (``background_solve``), if any.
        self.background: BackgroundSolve | None = None
        #: Another dialog's background solve whose ready policy this agent borrowed (see ``_borrow``).
        self._lender: BackgroundSolve | None = None
        self._shipped = shipped and not os.environ.get("CCGDIALOG_NO_SHIPPED_POLICIES")
        #: The recipe of the last solve from scratch per model fingerprint (see :func:`solve_recipe`).
        self.recipes: dict[str, str] = {}
        self.kb = backends.open_kb(self.workspace)
        require_requests(self.kb)  # one clear line, not a traceback from building an empty model
        self.grammar = backends.load_grammar(self.workspace)
        # Keep KB and lexicon in step: an entity or role the KB knows but no word names (added with a
        # plain KnowledgeBase, a user .lp file, a crash between the two writes) gets its word.
        self.repaired: tuple[str, ...] = give_words_to_entities(self.workspace, self.kb, self.grammar)
        if give_words_to_roles(self.workspace, self.kb, self.grammar) or self.repaired:
            self.grammar = backends.load_grammar(self.workspace)
        #: Entities other running dialogs learned and nobody confirmed yet: this dialog neither parses
        #: nor models them (see :meth:`_load_grammar`).
        self.hidden: frozenset[str] = frozenset()
        self.grammar = self._load_grammar()
        self.templates = Templates.load(self.workspace, backends.kb_names(self.kb), backends.kb_kinds(self.kb))
        dialog, knowledge, self.policy_kind = _models(self._requests(), self.workspace, self.params.policy, self.params.noise_model)
        self._say("getting ready ...")
        policy, self.policy_origin = self._policy(dialog, self.params.solve_seconds, None, self.params.solve_iterations,
                                                  "solving the dialog policy")
        self.knowledge_policy, self.knowledge_policy_origin = self._knowledge_policy(knowledge)
        self.manager = DialogManager(dialog, knowledge, policy, self.params.manager, trigger)
        self.speaker: str | None = None if speaker is None else self._person(speaker)
        self.learned: list[Learned] = []
        self.undone: list[Learned] = []
        self.confirmed = False
        # Words kept for known things after a yes to "Is 'joe' another word for coffee?", written only
        # at a confirmed end (_keep_taught).
        self.aliases: list[tuple[str, str]] = []  # (words, identifier) a confirmed dialog kept
        self._taught: list[tuple[str, str, tuple[str, ...]]] = []  # (kind, identifier, words) said yes to
        self._alias_attempts = 0
        # Names another dialog on the workspace added while this one ran, taken over (see learn).
        self._adopted: set[str] = set()
        self._keep_learned = keep_learned
        self.turns: list[dict[str, Any]] = []
        self._pending: Decision | SpeakerQuestion | ReportCheck | AliasQuestion | SpellingCheck | WordCheck | None = None
        self._unanswered: Decision | SpeakerQuestion | None = None  # answered "i don't know" just now
        self._name_attempts = 0
        self._unnamed: set[str] = set()  # slots the person said they cannot name ("i don't know his name")
        self._renamed: set[str] = set()  # slots whose learned name the person corrected ("his name is Nathan")
        self._asked_names: set[str] = set()  # kinds the robot asked a name for
        self._asked_speaker = False
        self._speaker_reasked = False
        self._check_attempts = 0  # answers to "Is that right?" that were no yes or no, in a row
        self._last_checked: tuple[str | None, str | None] | None = None  # (slot, value) the last question named
        self._quit = False
        self._started = False
        self._done = False
        self._request: Request | None = None
        self._first_utterance: str | None = None
        self._line_now = ""  # the line being answered
        self._heard_weight: float | None = None  # a spoken line's weight, from its confidence (respond_heard)
        self._heard_alternatives: tuple[tuple[str, float], ...] = ()  # its other hypotheses, relative weights
        self._heard_spelling = False  # the spoken line is a name spelled at the name prompt (respond_heard)
        self.validation: str | None = None
        self.learning: Any = None
        self._words_learned: tuple[str, ...] = ()  # statements kept at the end, before the word question
        stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")
        self.transcript_path: Path | None = (
            self.workspace / "transcripts" / f"{stamp}-seed{seed}.jsonl" if self.params.transcript else None
        )

    #: Whether :attr:`kb` is another agent's (a :meth:`clone` reads its prototype's until it writes).
    _kb_shared = False

    def clone(
        self,
        seed: int,
        *,
        trigger: AugmentationTrigger = dual_track,
        keep_learned: Callable[[Learned], bool] | None = None,
        speaker: str | None = None,
    ) -> Agent:
        """A new dialog on what this agent read of the workspace, without reading it again.

        The clone shares this agent's values (KB snapshot, grammar, templates, models, policies,
        :attr:`hidden`) and has a dialog of its own: beliefs and history (a new manager), the
        random generator of ``seed``, a journal, and copies of every list, dict and set. It reads
        this agent's KB until it learns a name, and opens a KB of its own then, so what it writes
        never reaches the agents cloned from the same one. A web service builds one agent per
        domain and clones it for each session (about a millisecond instead of a build).

        Args:
            seed, trigger, keep_learned, speaker: as for :class:`Agent`.

        Raises:
            AgentError: this agent has started a dialog (only a fresh one is a prototype), or an
                unknown ``speaker``.
        """
        if self._started:
            raise AgentError("only an agent that has not started a dialog can be cloned")
        twin = copy.copy(self)
        for name, value in vars(self).items():
            if isinstance(value, (list, dict, set)):
                setattr(twin, name, copy.copy(value))
        twin._kb_shared = True
        twin.journal = Journal(self.workspace, label="dialog" if keep_learned is None else "service dialog")
        twin.seed = seed
        twin.rng = np.random.default_rng(seed)
        m = self.manager
        twin.manager = DialogManager(m.dialog, m.knowledge, m.policy, self.params.manager, trigger)
        twin._keep_learned = keep_learned
        twin.background = None
        twin.speaker = None if speaker is None else twin._person(speaker)
        twin.transcript_path = None
        if self.params.transcript:
            stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%S%fZ")
            twin.transcript_path = self.workspace / "transcripts" / f"{stamp}-seed{seed}.jsonl"
        return twin

    def _own_kb(self) -> None:
        """Before a clone writes to the KB: a KB of its own, read from the workspace now."""
        if self._kb_shared:
            self.kb = backends.open_kb(self.workspace)
            self._kb_shared = False

    # -- helpers -----------------------------------------------------------------

    def _say(self, text: str) -> None:
        if self._progress is not None:
            self._progress(text)

    @property
    def done(self) -> bool:
        """True once the dialog has ended."""
        return self._done

    @property
    def _full_weight(self) -> float:
        """The weight of a typed answer read in full (``typed_weight``). The shipped fitted model was
        fitted on simulated people who mishear and mistype more than a person typing does, so it is
        applied over either noise model. A spoken line's comes from its confidence instead (:meth:`respond_heard`)."""
        return self.params.typed_weight if self._heard_weight is None else self._heard_weight

    @property
    def pending(self) -> Decision | SpeakerQuestion | ReportCheck | AliasQuestion | SpellingCheck | WordCheck | None:
        """The decision (or "Who are you?", "Is that right?", "Is 'joe' another word for coffee?", "Does
        'scoot' mean go?") whose answer the agent is waiting for."""
        return self._pending

    def _person(self, name: str) -> str:
        """The identifier of the known person ``name`` (identifier or surface name, any case)."""
        kinds = self.templates.kinds
        # A destination may be a room; only a person can be talking.
        people = [
            p for p in self.manager.dialog.slot_values.get("recipient", ())
            if p != UNKNOWN and kinds.get(p, "recipient") == "recipient"
        ]
        names = backends.kb_names(self.kb)
        wanted = name.strip().casefold()
        for person in people:
            if wanted in (person.casefold(), names.get(person, person).casefold()):
                return person
        raise AgentError(f"unknown speaker {name!r} (known people: {', '.join(people)})")

    def _likely_task(self) -> str | None:
        dialog = self.manager.dialog
        if "task" not in dialog.slot_values:
            return dialog.requests[0].task if dialog.requests else None
        marg = dialog.marginal(self.manager.belief, "task")
        return max(marg.items(), key=lambda kv: kv[1])[0]

    def _action_name(self, decision: Decision | SpeakerQuestion | ReportCheck | AliasQuestion | SpellingCheck | WordCheck) -> str:
        if isinstance(decision, WordCheck):
            return "word-check"
        if isinstance(decision, ReportCheck):
            return self.manager.dialog.pomdp.actions[decision.action]
        if isinstance(decision, (Ask, Report)):
            return self.manager.dialog.pomdp.actions[decision.action]
        if isinstance(decision, Reword):
            return "reword"
        if isinstance(decision, Augment):
            return f"augment-{decision.kind}"
        if isinstance(decision, SpeakerQuestion):
            return "ask-speaker"
        if isinstance(decision, AliasQuestion):
            return f"ask-alias-{decision.kind}"
        if isinstance(decision, SpellingCheck):
            return f"check-spelling-{decision.augment.kind}"
        return "quit" if self._quit else "stop"

    @staticmethod
    def _fill(text: str, **values: str) -> str:
        return text.format_map({k: values.get(k, "") for k in ("task", "item", "recipient", "name", "kind_noun", "turns", "max_words", "letters")})

    def _line(self, key: str, default: str, **values: str) -> str:
        """The template ``key`` of ``nlg.yaml`` (``default`` if a template file lacks it), filled."""
        text = self.templates.data.get(key, default)
        return self._fill(text if isinstance(text, str) else default, **values)

    def _again(self, decision: Decision | SpeakerQuestion) -> str:
        """The question ``decision`` asked another way (it was just answered "i don't know")."""
        if isinstance(decision, Reword):
            return self._line("reword_again", "Tell me in one sentence what you need, for example: bring coffee to alice.")
        if isinstance(decision, Ask):
            task = self.templates.say(self._likely_task())
            if decision.kind == "ask":
                again = self.templates.data.get("ask_again")
                if isinstance(again, Mapping) and isinstance(again.get(decision.slot), str):
                    return self._fill(str(again[decision.slot]), task=task)
            prefix = self._line("confirm_again", "Please just say yes or no.")
            return f"{prefix} {self.templates.render(decision, task=self._likely_task())}"
        if isinstance(decision, SpeakerQuestion):
            return self._who()
        return self.templates.render(decision, task=self._likely_task())

    def _who(self) -> str:
        return self._line("who_are_you", "Who are you?")

    def _help(self) -> str:
        """What the robot can do: its tasks and the items and people it knows (a few of each)."""
        d = self.manager.dialog

        def listing(values: list[str], limit: int = 8) -> str:
            said = [self.templates.say(v) for v in values if v != UNKNOWN]
            shown = ", ".join(said[:limit])
            return shown + (f" and {len(said) - limit} more" if len(said) > limit else "")

        kinds = self.templates.kinds
        # The recipient slot may hold people and places (a delivery to a room): say them apart.
        groups: dict[str, list[str]] = {}
        for value in d.slot_values.get("recipient", ()):
            groups.setdefault(kinds.get(value, "recipient"), []).append(value)
        recipients = listing(groups.pop("recipient", []))
        for kind, values in groups.items():
            recipients += f"; {kind}s: {listing(values)}"
        tasks = listing(list(d.slot_values.get("task", ()))) or ", ".join(dict.fromkeys(r.task for r in d.requests))
        return self._line(
            "help", "I can do these tasks: {task}. Items I know: {item}. People I know: {recipient}.",
            task=tasks, item=listing(list(d.slot_values.get("item", ()))), recipient=recipients,
        )

    def _next(self, prefix: str = "") -> str:
        """Ask the manager for the next decision and phrase it."""
        decision = self.manager.decide()
        last = self._unanswered
        repeated = last is not None and (decision == last or (isinstance(decision, Reword) and isinstance(last, Reword)))
        # the same wh-question twice in a row is put another way, so it does not sound like a loop
        previous = self._pending
        repeated = repeated or (isinstance(decision, Ask) and decision.kind == "ask" and decision == previous)
        self._unanswered = None
        self._pending = decision
        if isinstance(decision, Augment):
            self._name_attempts = 0
            self._asked_names.add(decision.kind)
        if isinstance(decision, Report):
            # The report is checked against the KB (clingo); the states come from it, so a
            # failure means the KB changed under the dialog, and the transcript says so.
            try:
                self.validation = str(self.kb.validate(decision.request))
            except Exception as exc:  # never lose the report over a check
                self.validation = f"not checked: {exc}"
        if isinstance(decision, Report) and self.params.confirm_report:
            # Learning only from confirmed outcomes: the person says whether the report is right.
            self._pending = ReportCheck(decision.request, decision.action)
            text = f"{self.templates.render(decision, task=self._likely_task())} {self._check_line()}"
            return f"{prefix} {text}".strip() if prefix else text
        if isinstance(decision, (Report, Stop)):
            self._done = True
            self._request = decision.request if isinstance(decision, Report) else None
        if repeated:
            text = self._again(decision)
        elif isinstance(decision, Augment) and (said := self._heard_name(decision.kind)) is not None:
            # The word the robot did not know, said back: "I don't know Nate yet. Please write their name ..."
            text = self._line(f"augment_heard_{decision.kind}", self.templates.augment(decision.kind), name=said)
        else:
            heard = self._heard(decision)
            text = self.templates.render(decision, task=self._likely_task(), heard=heard)
            if isinstance(decision, Ask) and decision.kind == "confirm" and self._last_checked == (decision.slot, decision.value):
                # The value the last question named ("Should I bring the coke, or another item?"),
                # confirmed right after it: say why it is asked twice.
                text = f"{self._line('confirm_to_be_sure', 'Just to be sure:')} {text[:1].lower()}{text[1:]}"
            self._last_checked = (decision.slot, heard) if isinstance(decision, Ask) and heard is not None else None
        return f"{prefix} {text}".strip() if prefix else text

    def _heard(self, decision: Decision) -> str | None:
        """The value a wh-question's slot has been heard as: its single most likely value, holding
        at least ``ask_heard_min`` of the belief (``None`` for other decisions and unheard slots)."""
        if not isinstance(decision, Ask) or decision.kind != "ask" or decision.slot is None:
            return None
        value = self.manager.top_values().get(decision.slot)
        if value is None or value == UNKNOWN:
            return None
        share = self.manager.dialog.marginal(self.manager.belief, decision.slot).get(value, 0.0)
        return value if share >= self.params.ask_heard_min else None

    def _check_line(self) -> str:
        return self._line("report_check", "Is that right?")

    def _response(self, text: str, interpretation: Interpretation | None = None, note: str = "", observations: tuple[Observation, ...] = ()) -> Response:
        d = self.manager.dialog
        k = self.manager.knowledge

        def name(o: Observation) -> str:
            if o.weight == 0.0 and o.plus_observation is not None:
                weaker = ", weaker" if o.plus_weight < 1.0 else ""
                return f"{k.pomdp.observations[o.plus_observation]} (b+ only{weaker})"
            return d.pomdp.observations[o.observation]

        pairs = tuple((d.pomdp.actions[o.action], name(o)) for o in observations)
        assert self._pending is not None
        return Response(
            text=text,
            done=self._done,
            action=self._action_name(self._pending),
            observations=pairs,
            note=note or (interpretation.note if interpretation else ""),
            entropies=(self.manager.entropy, self.manager.entropy_plus),
            request=self._request if self._done else None,
            learned=tuple(self.learned),
            confirmed=self.confirmed if self._done else False,
            undone=tuple(self.undone),
        )

    def _log(self, entry: dict[str, Any]) -> None:
        self.turns.append(entry)
        if self.transcript_path is None:
            return
        lines = "".join(json.dumps(t, ensure_ascii=False, sort_keys=True) + "\n" for t in self.turns)
        atomic_write(self.transcript_path, lines)

    def _state(self) -> dict[str, Any]:
        m = self.manager
        ts = m.trigger_state()
        return {
            "entropy": round(m.entropy, 6),
            "entropy_plus": round(m.entropy_plus, 6),
            "entropy_threshold": round(m.entropy_threshold, 6),
            "ef_count": m.ef_count,
            "ef_threshold": m.ef_threshold,
            "tau_b": round(m.tau_b, 6),
            "unknown_item": round(ts.unknown_item, 6),
            "unknown_recipient": round(ts.unknown_recipient, 6),
            "top": [[str(r), round(p, 6)] for r, p in m.top_beliefs(3)],
        }

    def explain(self) -> str:
        """A few lines on the manager's state: top beliefs, entropies, EF count, unknown marginals."""
        s = self._state()
        top = ", ".join(f"{r} {p:.2f}" for r, p in s["top"])
        return (
            f"belief: {top}\n"
            f"H(b) = {s['entropy']:.3f} (h = {s['entropy_threshold']:.3f})  H(b+) = {s['entropy_plus']:.3f}  "
            f"EF = {s['ef_count']} (Δ = {s['ef_threshold']})  "
            f"P+(unknown recipient) = {s['unknown_recipient']:.3f}  P+(unknown item) = {s['unknown_item']:.3f}  "
            f"(τ_b = {s['tau_b']:.3f})"
        )

    # -- the dialog ----------------------------------------------------------------

    def start(self) -> str:
        """The robot's opening line (the first decision of Algorithm 1; "How can I help you?").

        Raises:
            AgentError: if the dialog was already started.
        """
        if self._started:
            raise AgentError("the dialog has already started")
        self._started = True
        text = self._next()
        self._log({"turn": 0, "robot": text, "action": self._action_name(self._pending), **self._state()})  # type: ignore[arg-type]
        return text

    def respond(self, text: str | None) -> Response:
        """The robot's reply to the user's line ``text`` (any string; ``None`` counts as empty).

        Raises:
            AgentError: before :meth:`start` or after the dialog ended.
        """
        if not self._started:
            raise AgentError("call start() first")
        if self._done:
            raise AgentError("the dialog has ended; start a new agent")
        # A policy solved in the background since the last turn takes over now, between turns.
        replaced = self._take_background()
        raw = "" if text is None else _without_surrogates(str(text))
        line = raw[: self.params.max_input_chars]
        truncated = len(raw) > len(line)
        self._line_now = line
        asked = self._pending
        act = utterance_act(line)
        if isinstance(asked, Reword) and self._first_utterance is None and line.strip() and act is None:
            self._first_utterance = line
        if not line.strip() and not isinstance(asked, WordCheck):
            response, extra = self._answer_empty(asked)
        elif isinstance(asked, WordCheck):  # the request is decided; any answer ends the dialog
            response, extra = self._answer_word_check(asked, line, act)
        elif act == "quit":
            response, extra = self._goodbye()
        elif act == "help":
            response, extra = self._answer_help(asked)
        elif isinstance(asked, ReportCheck):
            response, extra = self._answer_check(asked, line, act)
        elif isinstance(asked, AliasQuestion):
            response, extra = self._answer_alias(asked, line, act)
        elif isinstance(asked, SpellingCheck):
            response, extra = self._answer_spelling(asked, line, act)
        elif isinstance(asked, Augment) and self._heard_spelling and act is None:
            response, extra = self._read_back(asked, line)
        elif isinstance(asked, Augment):
            response, extra = self._answer_name(asked, line, act == "no_information")
        elif isinstance(asked, SpeakerQuestion):
            response, extra = self._answer_speaker(line, act == "no_information")
        elif act == "no_information":
            assert isinstance(asked, (Ask, Reword))
            response, extra = self._no_answer(asked)
        elif act == "greeting":
            text = f"{self._line('greet_back', 'Hello!')} {self._pending_text(asked)}".strip()
            response, extra = self._response(text, note="a greeting"), {"kb_changes": []}
        else:
            assert isinstance(asked, (Ask, Reword))
            response, extra = self._answer_one_at_a_time(asked, line)
        if response.done and not isinstance(asked, WordCheck):
            response, extra = self._finish(response, extra)
        if self._done and not self.confirmed:
            self._cancel_background()  # nothing of an unconfirmed dialog is kept, nor solved for
        if replaced is not None:
            extra = {**extra, "policy_replaced": replaced}
        self._log(
            {
                "turn": len(self.turns),
                "user": line,
                "truncated": truncated,
                "asked": self._action_name(asked) if asked is not None else None,
                "robot": response.text,
                "action": response.action,
                "observations": [list(p) for p in response.observations],
                "note": response.note,
                "done": response.done,
                "request": str(response.request) if response.request else None,
                "validation": self.validation if response.done else None,
                "readings": [],
                "unknown_words": [],
                "random_slots": [],
                "kb_changes": [],
                **extra,
                **self._state(),
            }
        )
        return response

    def respond_heard(self, hypotheses: Sequence[tuple[str, float]], *, trust: float = 0.9, spelled: bool = False) -> Response:
        """The robot's reply to a spoken line: the recognizer's n-best ``hypotheses``, ``(text,
        confidence)`` pairs, best first (after rescoring), confidences summing to at most 1.

        The best hypothesis is answered as :meth:`respond` answers a typed line, but its
        observations weigh ``min(1, confidence / trust)`` instead of ``typed_weight``: at full
        confidence the dialog model's own observation accuracy (which is speech-grade; typed
        words are trusted more), below ``trust`` weaker evidence, and a value heard only so is
        confirmed before it is reported (a misheard name costs a confirming question, not a
        wrong report). Where the robot asked for the request or a slot,
        the other hypotheses' readings are observed too, each at its confidence relative to the
        best's (``b'(s) ∝ b(s) · Π O(s, a, z_i)^w_i``): a runner-up keeps some belief on what it
        heard. No hypothesis is the empty line.

        ``spelled``: at the name prompt, the best hypothesis is a name spelled letter by letter
        (:func:`dialog.speech.listen.spelled_name`). Spelled or not, a name heard at the name prompt
        is read back ("Nate, N-A-T-E — is that right?", :class:`SpellingCheck`) and learned only
        after a yes; one of fewer than three letters ("yes" heard as "b s") is refused.

        Raises:
            AgentError: before :meth:`start` or after the dialog ended.
            ValueError: for a confidence outside ``[0, 1]`` or a ``trust`` outside ``(0, 1]``.
        """
        if not 0 < trust <= 1:
            raise ValueError(f"trust: expected a number in (0, 1], found {trust}")
        for text, confidence in hypotheses:
            if not 0 <= confidence <= 1:
                raise ValueError(f"hypothesis {text!r}: confidence expected in [0, 1], found {confidence}")
        if not hypotheses:
            return self.respond("")
        best, confidence = hypotheses[0]
        self._heard_weight = min(1.0, confidence / trust)
        if confidence > 0:
            self._heard_alternatives = tuple((t, min(1.0, c / confidence)) for t, c in hypotheses[1:] if c > 0 and t.strip())
        # at the name prompt a heard name is always read back before it is learned ("Nate, N-A-T-E —
        # is that right?"): spelled or not, a name the recognizer made up must not be kept unasked
        self._heard_spelling = spelled or isinstance(self._pending, Augment)
        try:
            return self.respond(best)
        finally:
            self._heard_weight, self._heard_alternatives = None, ()
            self._heard_spelling = False

    def _alternative_observations(self, asked: Ask | Reword) -> tuple[Observation, ...]:
        """The observations of a spoken line's other hypotheses (:meth:`respond_heard`), each weight
        times the hypothesis's confidence relative to the best's; random draws are left out (a
        hypothesis that reads as nothing is no evidence)."""
        out: list[Observation] = []
        for text, scale in self._heard_alternatives:
            result, problem = self._parse(text)
            if result is None or problem is not None:
                continue
            found = interpret(
                asked, result, self.manager.dialog, self.rng, knowledge=self.manager.knowledge,
                top_values=self.manager.top_values(), speaker=self.speaker, hierarchy=getattr(self.grammar, "hierarchy", None),
                full_weight=self._full_weight,
            )
            out.extend(
                dataclasses.replace(o, weight=o.weight * scale, plus_observation=None)
                for o in found.observations
                if not o.random and o.weight > 0
            )
        return tuple(out)

    def _parse(self, line: str) -> tuple[Any, str | None]:
        if not line.strip():
            return None, "empty line"
        try:
            return self.grammar.parse(line, n=self.params.n_best), None
        except Exception as exc:  # the dialog must go on whatever the parser does with odd input
            return None, f"parser failed: {type(exc).__name__}: {exc}"

    # -- the end: confirmed or not ---------------------------------------------------

    def _all_confirmed(self, request: Request) -> bool:
        """Every slot of ``request`` that had a choice was confirmed with a yes during the dialog."""
        d = self.manager.dialog
        confirmed = self.manager.confirmed
        for slot, values in d.slot_values.items():
            value = getattr(request, slot, None)
            if value is not None and len(values) > 1 and (slot, value) not in confirmed:
                return False
        return True

    def _finish(self, response: Response, extra: dict[str, Any]) -> tuple[Response, dict[str, Any]]:
        """The dialog ended: keep what it taught only when its request was confirmed.

        Confirmed (a yes to "Is that right?", or with ``confirm_report`` off a yes to every
        slot's value during the dialog): the pair is stored and words are learned from it, the
        learned entities the confirmed request holds stay (any other is removed again). Otherwise the entities learned in this dialog are removed from
        the KB and the lexicon again, and nothing is learned from it.
        """
        request = response.request
        if request is not None and not self.params.confirm_report:
            self.confirmed = self._all_confirmed(request)
        kept: tuple[Learned, ...] = ()
        words: tuple[str, ...] = ()
        removed: tuple[Learned, ...] = ()
        if self.confirmed and request is not None:
            # A name learned in the dialog that the confirmed request does not hold ("Else", taken
            # from "someone else", then Carol confirmed) was confirmed by nobody: taken back.
            unused = [lr for lr in self.learned if lr.identifier not in (request.item, request.recipient)]
            if unused:
                self._undo(unused)
            removed = self._removed_meanwhile()
            if self.learned:
                self._keep_confirmed()
                crash_point("finish:kept")
                for lr in self.learned:
                    key = self._journal_keys.pop(lr.identifier, None)
                    if key is not None:
                        self.journal.keep(key)
            if not {lr.identifier for lr in removed} & {request.item, request.recipient}:
                words = self._learn_words(request) + self._keep_taught(request)
            else:  # the request names what the KB no longer has: say so where the check of it is kept
                try:
                    self.validation = str(self.kb.validate(request))
                except Exception as exc:
                    self.validation = f"not checked: {exc}"
            kept = tuple(self.learned)
        elif self.learned:
            self._undo()
        if self._adopted:
            # A name taken over from a dialog that died unconfirmed is taken back now that this one,
            # which held it, has ended (unless this one confirmed it).
            self.recovered = recover_workspace(self.workspace)
        extra = {
            **extra,
            "confirmed": self.confirmed,
            "kept": [lr.identifier for lr in kept],
            "undone": [lr.identifier for lr in self.undone],
        }
        if removed:
            extra["removed_meanwhile"] = [lr.identifier for lr in removed]
        if words:
            extra["words_learned"] = list(words)
        note = response.note
        if self.undone:
            note = f"{note}; not confirmed, so undone: {', '.join(lr.identifier for lr in self.undone)}".lstrip("; ")
        elif request is not None and not self.confirmed:
            note = f"{note}; not confirmed, so nothing is learned".lstrip("; ")
        if removed:
            note = (f"{note}; removed from the knowledge base during the dialog, so neither kept nor learned from: "
                    f"{', '.join(lr.identifier for lr in removed)}").lstrip("; ")
        response = dataclasses.replace(
            response, words_learned=words, learned=tuple(self.learned), undone=tuple(self.undone),
            confirmed=self.confirmed, note=note,
        )
        check = self._word_check(request) if self.confirmed and request is not None else None
        if check is not None:
            # The request stands; one more question about a word this dialog taught, the way people
            # teach. The dialog ends with its answer (whatever it is).
            self._pending = check
            self._done = False
            self._words_learned = words
            question = self._word_line("word_check", "I did not know '{name}'. Does it mean {item}?", check)
            # Like every turn before the end, this one carries no request: the answer's turn does.
            response = dataclasses.replace(
                response, text=f"{response.text} {question}", done=False, action=self._action_name(check),
                request=None, confirmed=False,
                note=f"{response.note}; asks about the new word {' '.join(check.words)!r}".lstrip("; "),
            )
            extra = {**extra, "word_check": {"words": list(check.words), "slot": check.slot, "value": check.value}}
        return response, extra

    def _undo(self, which: Sequence[Learned] | None = None) -> None:
        """Remove the entities learned in this dialog (``which`` of them; all by default) from the KB
        and the lexicon (newest first)."""
        chosen = list(self.learned if which is None else which)
        for learned in reversed(chosen):
            if self._undo_one(learned):
                self.undone.append(learned)
        self.learned = [lr for lr in self.learned if lr not in chosen]
        try:
            self.grammar = self._load_grammar()
        except Exception:  # the workspace is what later sessions read; this session has ended
            pass

    def _removed_meanwhile(self) -> tuple[Learned, ...]:
        """The names this dialog learned that an operator removed since (``ccgdialog kb remove``,
        :func:`grammars.remove_name`) and that the KB does not have again: a confirmation does not
        bring them back. They leave :attr:`learned` and the journal (nothing of them is this dialog's
        to keep or take back any more)."""
        marked = [lr for lr in self.learned if self.journal.removed_since(self._journal_keys.get(lr.identifier))]
        if not marked:
            return ()
        try:
            self.kb.reload()
            present = {e.identifier for e in self.kb.entities()}
        except Exception:  # the KB cannot be read: bring nothing back
            present = set()
        gone = tuple(lr for lr in marked if lr.identifier not in present)
        for learned in gone:
            key = self._journal_keys.pop(learned.identifier, None)
            if key is not None:
                self.journal.settle(key)
        self.learned = [lr for lr in self.learned if lr not in gone]
        return gone

    def _undo_one(self, learned: Learned) -> bool:
        """Take one lesson of this dialog out of the KB and the lexicon; ``False`` (and nothing
        removed) when it is not this dialog's alone to take back (another dialog adopted the name,
        or an operator kept or removed it since: what is there under that name is theirs)."""
        keep = self._keep_learned(learned) if self._keep_learned is not None else learned.identifier in self._adopted
        key = self._journal_keys.pop(learned.identifier, None)
        # an operator's kb add or kb remove since the dialog learned the name won
        keep = keep or self.journal.kept_since(key) or self.journal.removed_since(key)
        if keep:
            if key is not None:
                self.journal.settle(key)
            return False
        # The KB entity and every word that names it go together (the word this dialog wrote, or the
        # one another dialog wrote for a name this one took over), or a word would outlive it.
        from dialog.growth import take_back_entity
        from kb import Entity

        try:
            take_back_entity(self.workspace, Entity(learned.kind, learned.identifier, learned.surface), self.kb,
                             label=self.journal.label)
        except Exception as exc:  # a broken lexicon file, an entity of a user's own file: the rest of the undo goes on
            self.validation = f"{self.validation or ''} (not removed: {learned.identifier}: {exc})".strip()
        if key is not None:
            self.journal.settle(key)
        return True

    def _keep_taught(self, request: Request) -> tuple[str, ...]:
        """After a confirmed dialog: keep the words the person said yes to ("Is 'joe' another word for
        coffee?") whose value the confirmed request has, as statements a person confirmed
        (:func:`lexicon.learn.teach`); one whose value the person changed later ("soda" for coffee,
        then the coke confirmed) is not kept. Returns the statements kept."""
        from dialog.learning import entity_constant
        from lexicon.format import Lexeme
        from lexicon.grammar import workspace_lexicon_dir
        from lexicon.learn import LearnParams, teach

        out: list[str] = []
        for kind, value, words in self._taught:
            if getattr(request, kind, None) != value:
                continue
            # The entity's own type (a room named as a recipient stays a room), at a new word's weight.
            lexeme = Lexeme(words, (entity_constant(value, kind, self.grammar),), LearnParams().initial_weight)
            try:
                kept = teach(workspace_lexicon_dir(self.workspace), lexeme)
            except Exception as exc:  # the request stands whatever the word does
                self.validation = f"{self.validation or ''} (not kept: {' '.join(words)}: {type(exc).__name__}: {exc})".strip()
                continue
            if kept:
                self.aliases.append((" ".join(words), value))
                out += [str(k.statement) for k in kept]
        self._taught = []
        if out:
            try:
                self.grammar = self._load_grammar()
            except Exception:
                pass
        return tuple(out)

    @staticmethod
    def _yes_no(line: str) -> bool | None:
        """A yes (True) or a no (False) in ``line`` by its words (a slip in one counts,
        :func:`_answer_word`); a no word wins ("not right").

        Neither (``None``) when the yes is asked back ("yes?") or comes with a reservation that says
        more ("yes but bring a coke", "yes, except to carol"): what follows is read on its own."""
        words = backends.tokenize(line)
        answers = {_answer_word(w) for w in words}
        if False in answers:
            return False
        if True in answers:
            if line.rstrip().endswith("?"):
                return None
            cut = next((i for i, w in enumerate(words) if w in _RESERVATIONS), None)
            if cut is not None and cut + 1 < len(words):
                return None
            return True
        return None

    def _answer_check(self, asked: ReportCheck, line: str, act: str | None) -> tuple[Response, dict[str, Any]]:
        """The answer to "Is that right?": yes ends the dialog confirmed, no reopens it."""
        corrected = self._name_corrected(asked, line) if act is None else None
        if corrected is not None:
            return corrected
        answer = None if act is not None else self._yes_no(line)
        # What the answer says as a whole request: "no, it is for bob" corrects the report, and
        # "a coke" names another request (a no and a correction). Only a yes word is a yes: a line
        # that says again what the report says ("coffee", "to", "bring") is asked about again.
        said = self._as_request(line) if act is None and answer is not True else None
        restated = ""
        if answer is None and said is not None:
            if self._same_request(asked.request, said) is False:
                answer, restated = False, "; the answer names another request"
        if answer is None:
            self._check_attempts += 1
            if self._check_attempts >= self.params.max_name_attempts or len(self.turns) + 1 >= self.params.max_turns:
                # no yes after several tries: nothing is done, and nothing from this dialog is kept
                self._done = True
                self._request = None
                self._pending = Stop(self.manager.turn)
                text = self._line("report_unanswered", "I am not sure that is what you want, so I will not do it. Goodbye.")
                return self._response(text, note="no yes or no to the report after several tries"), {"kb_changes": []}
            text = f"{self._line('confirm_again', 'Please just say yes or no.')} {self._check_line()}"
            return self._response(text, note="no yes or no to the report"), {"kb_changes": []}
        self._check_attempts = 0
        if answer:
            self.confirmed = True
            self._done = True
            self._request = asked.request
            text = self._line("report_confirmed", "Great, I will do that.")
            return self._response(text, note=f"the user confirmed {asked.request}{restated}"), {"kb_changes": []}
        kept = self._uncorrected(asked.request, said)
        self.manager.reopen(asked.request, kept=kept)
        note = f"the user said {asked.request} is not right{restated}; the dialog goes on"
        if kept:
            note += f"; {', '.join(kept)} as reported"
        observations: tuple[Observation, ...] = ()
        if said is not None and said.reading is not None and said.observations:
            observations = said.observations
            self.manager.observe(observations, unknown_words=said.unknown_words)
            note += f"; {said.note}"
        text = self._next(self._line("report_denied", "Sorry, let me get it right."))
        return self._response(text, note=note, observations=observations), {"kb_changes": []}

    def _name_corrected(self, asked: ReportCheck, line: str) -> tuple[Response, dict[str, Any]] | None:
        """ "no wait, his name is Nathan" to the report of a request for Nate, learned in this dialog and
        not yet confirmed: the name was wrong, not the request. The unconfirmed Nate is taken back (KB
        and lexicon), Nathan learned in his place (kept only if this report is confirmed), and the
        request is reported again with him. ``None`` when the report holds no name learned in this
        dialog, or the line says no new name in a naming frame ("his name is", "it is called", "call
        her"): it is answered as any answer to the report."""
        old = next((lr for lr in reversed(self.learned) if getattr(asked.request, lr.kind, None) == lr.identifier), None)
        if old is None or not _NAMING_WORDS & set(backends.tokenize(line)):
            return None
        p = self.params
        read = read_name_answer(line, self.grammar, kind=old.kind, fillers=p.name_fillers, trailers=p.name_trailers,
                                max_words=p.max_name_words)
        if read.kind != "name" or read.how not in ("frame", "stripped") or tuple(read.words) == tuple(old.words):
            return None
        try:
            vocabulary = frozenset(self.grammar.words())
        except Exception:
            return None
        if self._entity_named(read.words) is not None or name_problem(read.words, vocabulary) is not None:
            return None  # a known one or no name: not a new spelling of this one
        if read.how == "stripped" and not any(w not in vocabulary for w in read.words):
            return None  # only words the grammar knows: no new name
        at = line.casefold().rfind(read.surface.casefold())
        rest = " ".join(re.findall(r"[^\W\d_]+", line[at + len(read.surface):].casefold())) if at >= 0 else None
        if rest is None or (rest and rest not in p.name_trailers):
            return None  # "no, the name is fine but bring a coke": the sentence goes on; no name ends it
        from dialog.observe import could_be_name as _could_be_name

        tokens = backends.tokenize(line)
        if not any(_could_be_name(w, old.kind, tokens, line) for w in read.words if w not in vocabulary):
            return None  # "no, the name is fine": an English word in lower case, no name
        surface = display_name(read.surface, old.kind)
        kept = tuple(slot for slot in ("task", "item", "recipient")
                     if slot != old.kind and getattr(asked.request, slot, None) is not None)
        self.manager.reopen(asked.request, kept=kept)
        self._take_back(old)
        note = f"the person corrected the name {old.surface} to {surface}: {old.identifier} taken back"
        try:
            new = self.learn(old.kind, surface, tuple(read.words))
        except Exception as exc:  # the KB or the lexicon refused it: ask for the name as before
            text = self._next(self._line("report_denied", "Sorry, let me get it right."))
            return self._response(text, note=f"{note}; could not learn {surface!r}: {type(exc).__name__}: {exc}"), {"kb_changes": []}
        if self.speaker == old.identifier:
            self.speaker = new.identifier
        # the first line's word for the slot was the wrong name: no word to learn for Nathan
        self._renamed.add(new.kind)
        # the correction says whom the request is for, as a typed answer to the slot's question does
        ask = self.manager.dialog.ask(new.kind)
        if ask is not None:
            value = self.manager.dialog.value_observation(new.kind, new.identifier)
            self.manager.observe([Observation(ask, value, weight=self._full_weight)])
        text = self._next(self._line("name_corrected", "Sorry, I had the name wrong: {name}, not {recipient}.",
                                     name=new.surface, recipient=old.surface))
        change = {"kind": new.kind, "identifier": new.identifier, "surface": new.surface, "words": list(new.words)}
        return (self._response(text, note=f"{note}; learned {new.kind} {new.identifier}"),
                {"kb_changes": [change], "name_corrected": old.identifier})

    def _uncorrected(self, request: Request, said: Interpretation | None) -> tuple[str, ...]:
        """The slots of the denied ``request`` that the correction ``said`` leaves as they were: "no
        wait, a coke" corrects the item, so the task and the person stand; "no, I meant bob" corrects
        the person. Empty when the answer names no other value (a plain "no": every value is doubted)."""
        values = said.values if said is not None and said.reading is not None else None
        if values is None:
            return ()
        named = dict(values.slots())
        if values.speaker and values.recipient is None and self.speaker is not None:
            named["recipient"] = self.speaker
        if not any(getattr(request, slot, None) != value for slot, value in named.items()):
            return ()
        return tuple(slot for slot in ("task", "item", "recipient")
                     if getattr(request, slot, None) is not None and slot not in named)

    def _as_request(self, line: str) -> Interpretation | None:
        """``line`` read as an answer to the whole request (``None``: it does not parse)."""
        result, _ = self._parse(line)
        if result is None:
            return None
        return interpret(
            Reword(), result, self.manager.dialog, self.rng, knowledge=self.manager.knowledge,
            speaker=self.speaker, hierarchy=getattr(self.grammar, "hierarchy", None), full_weight=self._full_weight,
        )

    def _same_request(self, request: Request, said: Interpretation) -> bool | None:
        """Whether an answer read as a whole request (``said``) says ``request`` again (``True``:
        every slot it names has the reported value), says another (``False``) or names nothing
        (``None``)."""
        values = said.values
        if said.reading is None or values is None or said.unknown_words:
            return None
        named = values.slots()
        if values.speaker and values.recipient is None and self.speaker is not None:
            named = {**named, "recipient": self.speaker}
        if not named:
            return None
        return all(getattr(request, slot) == value for slot, value in named.items())

    def abandon(self) -> Response | None:
        """End the dialog as "bye" does, for a person who left without ending it (the input ended, the
        program was interrupted or told to stop): nothing it taught is kept (:attr:`undone` lists the
        entities removed again). ``None`` when the dialog had ended already."""
        if self.done:
            return None
        return self.respond("bye")

    def _goodbye(self) -> tuple[Response, dict[str, Any]]:
        """The user ends the dialog ("bye"): a polite goodbye, no report, nothing learned from it."""
        self._quit = True
        self._done = True
        self._request = None
        self._pending = Stop(self.manager.turn)
        text = self._line("goodbye", "Goodbye.")
        return self._response(text, note="the user ended the dialog"), {"kb_changes": []}

    def _pending_text(self, asked: Decision | SpeakerQuestion | ReportCheck | AliasQuestion | SpellingCheck | None) -> str:
        if isinstance(asked, SpeakerQuestion):
            return self._who()
        if isinstance(asked, AliasQuestion):
            return self._alias_line("alias_question", "Is '{word}' another word for {known}?", asked)
        if isinstance(asked, SpellingCheck):
            return self._spelling_line(asked)
        if isinstance(asked, ReportCheck):
            report = Report(asked.action, asked.request)
            return f"{self.templates.render(report, task=self._likely_task())} {self._check_line()}"
        if asked is None:
            return ""
        return self.templates.render(asked, task=self._likely_task())

    def _answer_help(self, asked: Decision | SpeakerQuestion | ReportCheck | AliasQuestion | SpellingCheck | None) -> tuple[Response, dict[str, Any]]:
        """ "help": what the robot can do, then the pending question again (no turn, no belief update)."""
        text = f"{self._help()} {self._pending_text(asked)}".strip()
        return self._response(text, note="help"), {"kb_changes": []}

    def _answer_empty(self, asked: Decision | SpeakerQuestion | ReportCheck | AliasQuestion | SpellingCheck | None) -> tuple[Response, dict[str, Any]]:
        """An empty line (or only spaces): nothing was said, so nothing is observed; the robot says so
        and asks its question again (no turn of the manager, no change of either belief)."""
        text = f"{self._line('empty_line', 'Sorry, I did not get that.')} {self._pending_text(asked)}".strip()
        return self._response(text, note="an empty line: nothing heard"), {"kb_changes": []}

    def _no_answer(self, asked: Ask | Reword) -> tuple[Response, dict[str, Any]]:
        """ "i don't know": no observation; the manager asks something else (or the same, reworded)."""
        record = self.manager.observe([], answered=False)
        if isinstance(asked, Ask) and asked.slot in ("item", "recipient"):
            self._unnamed.add(asked.slot)
        self._unanswered = asked
        text = self._next(self._line("no_answer", "No problem."))
        return self._response(text, note="no information in the answer"), {"kb_changes": [], "skipped": len(record.skipped)}

    def _answer_speaker(self, line: str, no_information: bool) -> tuple[Response, dict[str, Any]]:
        """The answer to "Who are you?": read as the recipient; a known person becomes the speaker."""
        if no_information:
            text = self._next(self._line("no_answer", "No problem."))
            return self._response(text, note="the speaker did not say who they are"), {"kb_changes": []}
        d = self.manager.dialog
        ask = d.ask("recipient")
        if ask is None:
            return self._response(self._next(), note="no recipient to ask for"), {"kb_changes": []}
        question = Ask(ask, "ask", "recipient")
        result, problem = self._parse(line)
        interpretation = interpret(
            question, result, d, self.rng, knowledge=self.manager.knowledge, hierarchy=getattr(self.grammar, "hierarchy", None),
            full_weight=self._full_weight,
        )
        if interpretation.no_information and not self._speaker_reasked:
            # "yes" to "Who are you?": ask once more, saying what is wanted.
            self._speaker_reasked = True
            text = f"{self._line('yes_no_to_who', 'Sorry, I need your name.')} {self._who()}"
            return self._response(text, interpretation, interpretation.note), {"kb_changes": []}
        named = interpretation.values.recipient if interpretation.values is not None else None
        if named is not None and named in d.slot_values.get("recipient", ()):
            self.speaker = named
        self.manager.observe(interpretation.observations, unknown_words=interpretation.unknown_words)
        note = interpretation.note if problem is None else f"{problem}; {interpretation.note}"
        if self.speaker is not None:
            note += f"; the speaker is {self.speaker}"
        text = self._next()
        extra = {"unknown_words": list(interpretation.unknown_words), "random_slots": list(interpretation.random_slots), "kb_changes": []}
        introduced = self._introduced(line, interpretation) if self.speaker is None else None
        if introduced is not None:
            return introduced
        return self._response(text, interpretation, note, interpretation.observations), extra

    def _introduced(self, line: str, interpretation: Interpretation) -> tuple[Response, dict[str, Any]] | None:
        """ "i'm nate" (or "it's nate", "this is nate", "my name is nate") to "Who are you?", where the
        robot does not know Nate and asks for a person's name next: the introduction gave the name, so
        it is the answer to that prompt (learned as any answer to it is, and the speaker is Nate) rather
        than asked for again. ``None`` when the robot asks no name or the line gives none of the words
        it did not know."""
        asked = self._pending
        if not isinstance(asked, Augment) or asked.kind != "recipient":
            return None
        p = self.params
        read = read_name_answer(line, self.grammar, kind="recipient", fillers=p.name_fillers, trailers=p.name_trailers,
                                max_words=p.max_name_words)
        if read.kind != "name" or not read.words or not set(read.words) <= set(interpretation.unknown_words):
            return None
        before = len(self.learned)
        response, extra = self._answer_name(asked, line)
        if len(self.learned) == before:
            return response, extra  # no name after all: the prompt says why and asks again
        learned = self.learned[-1]
        self.speaker = learned.identifier
        thanks = self.templates.learned(learned.surface)
        if response.text.startswith(thanks):
            greeting = self._line("introduced", "Nice to meet you, {name}.", name=learned.surface)
            response = dataclasses.replace(response, text=greeting + response.text[len(thanks):])
        return dataclasses.replace(response, note=f"{response.note}; the speaker is {learned.identifier}"), extra

    def _answer(self, asked: Ask | Reword, line: str) -> tuple[Response, dict[str, Any]]:
        result, problem = self._parse(line)
        interpretation = interpret(
            asked, result, self.manager.dialog, self.rng, knowledge=self.manager.knowledge,
            top_values=self.manager.top_values(), speaker=self.speaker, hierarchy=getattr(self.grammar, "hierarchy", None),
            full_weight=self._full_weight,
        )
        if interpretation.no_information:
            # "yes" to a wh-question: nothing heard; the question again, put another way.
            record: TurnRecord = self.manager.observe([], answered=False)
            self._unanswered = asked
            text = self._next(self._line("yes_no_to_wh", "Sorry, a yes or no does not tell me that."))
            return self._response(text, interpretation, interpretation.note), {"kb_changes": [], "skipped": len(record.skipped)}
        # An answer to a question that gives nothing to observe ("a latte" to "Do you want a delivery?")
        # counts as unanswered: the manager asks another question next, not the same one for ever.
        answered = bool(interpretation.observations) or not isinstance(asked, Ask)
        # a spoken line's other hypotheses first: the best's values are the ones left to confirm
        heard = self._alternative_observations(asked) + interpretation.observations
        record = self.manager.observe(heard, answered=answered, unknown_words=interpretation.unknown_words)
        note = interpretation.note if problem is None else f"{problem}; {interpretation.note}"
        if isinstance(asked, Ask) and asked.kind == "confirm" and not any(o.weight > 0 for o in interpretation.observations):
            # "latte" to "Do you want a delivery?": no yes or no was heard; if the robot asks the
            # same again, it says a yes or no is wanted
            self._unanswered = asked
        given_up = self._names_given_up(interpretation)
        if given_up is not None and self._may_be_a_name(interpretation):
            # a name after all ("priya", after "i don't know"): the robot may ask for it again
            self.manager.resume(given_up)
            given_up = None
        if interpretation.needs_speaker and self.speaker is None and not self._asked_speaker:
            # "get me a coffee": the recipient is the person talking; ask who that is.
            self._asked_speaker = True
            self._pending = SpeakerQuestion()
            text = self._who()
        elif given_up is not None:
            # the one the person could not name, again: say what the robot can do instead
            text = self._next_given_up(given_up)
        else:
            text = self._next()
        readings = []
        if result is not None:
            readings = [str(r.semantics) for r in getattr(result, "readings", ())[: self.params.n_best]]
        extra = {
            "readings": readings,
            "unknown_words": list(interpretation.unknown_words),
            "random_slots": list(interpretation.random_slots),
            "skipped": len(record.skipped),
            "kb_changes": [],
        }
        return self._response(text, interpretation, note, interpretation.observations), extra

    def _answer_one_at_a_time(self, asked: Ask | Reword, line: str) -> tuple[Response, dict[str, Any]]:
        """An answer that names two people joined by "and" or "or" ("bring a coffee to nate and ines",
        "give alice and bob a coffee"): the robot serves one person a dialog, so it reads the line
        with the first of them only and says so ("... so I will start with Nate; ask me again for
        Ines"), rather than dropping the other without a word. Any other line is answered as it is."""
        joined = self._people_joined(line)
        if joined is None:
            return self._answer(asked, line)
        first, second, shorter = joined
        if self._first_utterance == line:
            self._first_utterance = shorter  # "and ines" is no word to learn for the request's gaps
        self._line_now = shorter
        response, extra = self._answer(asked, shorter)
        prefix = self._line("one_at_a_time", "I can do that for one person at a time, so I will start with {name}; "
                            "ask me again for {recipient} after that.", name=first, recipient=second)
        note = f"two people named ({first}, {second}): read as {shorter!r}; {response.note}"
        return dataclasses.replace(response, text=f"{prefix} {response.text}", note=note), {**extra, "set_aside": second}

    def _people_joined(self, line: str) -> tuple[str, str, str] | None:
        """``(first, second, line without the second)`` when ``line`` names two people joined by a
        word of :data:`_JOINING` ("nate and ines", "alice or to bob"), each a person the robot knows or
        a word that can be a new person's name there; the names as the robot says them. Else ``None``."""
        from dialog.observe import could_be_name as _could_be_name

        tokens = backends.tokenize(line)
        try:
            vocabulary = frozenset(self.grammar.words())
        except Exception:
            return None
        people = {w: p for p, w in self._person_words().items()}

        def person(word: str) -> str | None:
            if word in people:
                return self.templates.say(people[word])
            if word in vocabulary or not _could_be_name(word, "recipient", ("to", word), line):
                return None
            typed = next((w for w in re.findall(r"[^\W\d_]+", line) if w.casefold() == word), word)
            return display_name(typed)

        for i, token in enumerate(tokens):
            if token not in _JOINING or i == 0 or i + 1 >= len(tokens):
                continue
            j = i + 2 if tokens[i + 1] in ("to", "for") and i + 2 < len(tokens) else i + 1
            first, second = person(tokens[i - 1]), person(tokens[j])
            if first is None or second is None or tokens[i - 1] == tokens[j]:
                continue
            cut = re.compile(rf"\s*(?:,\s*)?(?:{'|'.join(map(re.escape, sorted(_JOINING)))})\s+(?:(?:to|for)\s+)?"
                             rf"{re.escape(tokens[j])}(?![\w'’-])", re.IGNORECASE)
            shorter, n = cut.subn("", line, count=1)
            if n == 1 and shorter.strip():
                return first, second, shorter
        return None

    def _person_words(self) -> dict[str, str]:
        """The known people (not rooms) of the dialog, each with the one-word name the grammar reads."""
        kinds = self.templates.kinds
        out: dict[str, str] = {}
        for value in self.manager.dialog.slot_values.get("recipient", ()):
            if value == UNKNOWN or kinds.get(value, "recipient") != "recipient":
                continue
            said = self.templates.say(value).casefold()
            if " " not in said:
                out[value] = said
        return out

    def _answer_name(self, asked: Augment, line: str, no_information: bool = False) -> tuple[Response, dict[str, Any]]:
        """The answer to "Please write their name": learn it, take a known entity, ask about an alias,
        or refuse with a reason.

        The answer is read by :func:`dialog.names.read_name_answer` (the grammar's answer frames:
        "her name is Priya", "it is called latte", "it's Priya", "Priya please", "call her Priya",
        "Priya, I think"). Refused, with the reason said and the name asked again (after
        ``max_name_attempts`` the robot goes on without it; after a second "i don't know" at once):
        "i don't know" and the like, a never-name (a yes or no, a greeting, a filler, a lone letter),
        only words of the grammar, a known entity of the other kind ("Bob" when an item is asked
        for). A known entity of the asked kind is the answer (nothing is learned). A sentence
        about a known thing ("joe means coffee") is no name: the robot asks whether the word is
        another word for it (:class:`AliasQuestion`).
        """
        kind = asked.kind
        p = self.params
        if no_information:
            return self._name_refused(kind, "you do not know the name", dont_know=True)
        # A bare "yes" to "I don't know Nate yet. Please write their name ..." is no name: the robot's
        # guess of it may be any unknown words of the request ("apporte un café"), so only a name
        # the person writes is learned.
        read = read_name_answer(line, self.grammar, kind=kind, fillers=p.name_fillers, trailers=p.name_trailers,
                                max_words=p.max_name_words)
        if read.kind == "dont_know":
            if read.reason == DECLINED:
                # "not telling": asking again would only nag; the dialog goes on without the name
                self._name_attempts = max(self._name_attempts, 1)
            return self._name_refused(kind, read.reason or "you do not know the name", dont_know=True)
        if read.kind == "refused" and kind in self._unnamed:
            # after "i don't know" the robot said "if not, say so": "no", "i can't", "who knows" say so
            return self._name_refused(kind, read.reason or "you do not know the name", dont_know=True)
        if read.kind == "refused":
            return self._name_refused(kind, read.reason)
        if read.kind == "alias":
            return self._alias_asked(asked, read)
        surface, words = read.surface, read.words
        beside = self._beside_name(line, words)
        if kind == "recipient" and "the" in beside[:1]:
            # "the lounge", "the new guy": a place or a description, not a person's name
            return self._name_refused(kind, self._line(
                "name_with_article", "a person's name comes without 'the' (I can learn people and items, not rooms)"))
        for word in filter(None, beside):
            known = self._entity_named((word,))
            if known is not None:  # "bob jr", "Coffee Smith": part of it names what the robot knows
                return self._name_refused(kind, self._line(
                    "name_with_known", "it holds '{name}', a name I already know for something else",
                    name=word))
        # a name typed in lower case or in capitals is kept as a name is written ("nate", "NATE": Nate)
        surface = display_name(surface, kind)
        try:
            vocabulary: frozenset[str] | None = frozenset(self.grammar.words())
        except Exception:
            vocabulary = None
        named = self._entity_named(words)
        if named is None:
            twin = self._look_alike(kind, surface)
            if twin is not None:
                # "Воb" in Cyrillic letters is Bob's name to the KB's duplicate check: the known Bob,
                # and no word of look-alike letters for him (which would read like "bob" and is not)
                named = (kind, twin)
        if named is None:
            # "forget it, bring it to carol instead": the answer names a known one of this kind
            # elsewhere in the line; that is the answer, and no word of it a new name
            elsewhere = self._entity_in_line(line, kind, words)
            if elsewhere is not None:
                named = (kind, elsewhere)
                words = self._alias_words(kind) or words
        if named is not None and named[0] != kind:
            other, value = named
            noun = "a person" if other == "recipient" else ("an item" if other == "item" else f"a {other}")
            wanted = "a person" if kind == "recipient" else "an item"
            return self._name_refused(kind, f"{self.templates.say(value)} is {noun} I know, not {wanted}")
        if named is not None:
            # The user named a known entity of this kind: no new entity; take it as the answer.
            value = named[1]
            unknown = self._alias_words(kind)
            if unknown:
                # "a latte to ellen" ... "it is coffee": is the word the robot did not know another
                # word for coffee? Only a yes keeps it (an intern is not always Bob).
                question = AliasQuestion(asked, kind, value, " ".join(unknown), unknown, named=True)
                self._pending = question
                self._alias_attempts = 0
                text = self._alias_line("alias_question", "Is '{word}' another word for {known}?", question)
                return self._response(text, note=f"{surface} is the known {kind} {value}; asked about {question.surface!r}"), {"kb_changes": []}
            return self._known_answer(kind, value, self.templates.known_name(self.templates.say(value)),
                                      f"{surface} is the known {kind} {value}")
        problem = name_problem(words, vocabulary)  # with the never-name list of every kind (kb.names)
        if problem is not None:
            return self._name_refused(kind, problem)
        elsewhere_kind = self._placed_elsewhere(kind, words)
        if elsewhere_kind is not None:
            # "a latte to ines" ... "what is their name?" ... "its a latte": the word the request said
            # where an item goes is no person's name (a word learned for the wrong kind is worse
            # than none): say so and ask again
            return self._name_refused(kind, self._line(
                "name_of_other_slot", "I took '{name}' for the {kind_noun} you asked for", name=" ".join(words),
                kind_noun="person" if elsewhere_kind == "recipient" else "item"))
        t0 = time.perf_counter()
        try:
            learned = self.learn(kind, surface, words)
        except Exception as exc:  # the KB or the lexicon refused the name: nothing was kept; ask again
            return self._name_refused(kind, "I could not store it", note=f"could not learn {surface!r}: {type(exc).__name__}: {exc}")
        seconds = time.perf_counter() - t0
        text = self._next(self.templates.learned(learned.surface))
        change = {"kind": learned.kind, "identifier": learned.identifier, "surface": learned.surface, "words": list(learned.words)}
        note = f"learned {kind} {learned.identifier} ({' '.join(words)}) in {seconds:.2f} s; policy {self.policy_origin}"
        return self._response(text, note=note), {"kb_changes": [change], "augment_seconds": round(seconds, 3)}

    def _known_answer(self, kind: str, value: str, prefix: str, note: str,
                      extra: dict[str, Any] | None = None) -> tuple[Response, dict[str, Any]]:
        """The name prompt answered with the known ``value`` of slot ``kind``: no new entity; ``value``
        is observed as the answer to the slot's question and the dialog goes on after ``prefix``."""
        self.manager.dismiss(kind)
        d = self.manager.dialog
        ask = d.ask(kind)
        # a typed name read in full, as trusted as any typed answer
        obs = (Observation(ask, d.value_observation(kind, value), weight=self._full_weight),) if ask is not None else ()
        self.manager.observe(obs)
        text = self._next(prefix)
        return self._response(text, note=note, observations=obs), (extra or {"kb_changes": []})

    # -- "Is 'joe' another word for coffee?" -------------------------------------------

    def _alias_words(self, kind: str) -> tuple[str, ...]:
        """The words the robot did not know that made it ask for the ``kind``'s name, when they can be
        another word for a known thing: said together, at most ``max_name_words``, no never-name."""
        words = self._dialog_unknown_words(kind)
        if len(words) > 1 and not self._said_together(words):
            words = self._slot_run(words, kind)
        if not words or len(words) > self.params.max_name_words:
            return ()
        if self._entity_named(words) is not None or name_problem(words, None) is not None:
            return ()
        from kb.names import mixes_scripts

        if self._look_alike(kind, " ".join(words)) is not None or any(mixes_scripts(w) for w in words):
            return ()  # "воb" with Cyrillic в and о: no word of look-alike letters for Bob
        if len(words) > 1 and any(self._names_other_kind(w, kind) for w in words):
            return ()  # "bring coffe alis": "coffe" is the coffee misspelt, never part of a word for Alice
        return words

    def _names_other_kind(self, word: str, kind: str) -> bool:
        """Whether ``word`` alone is (a misspelling of) a known thing of a kind other than ``kind``."""
        named = self._entity_named((word,))
        return named is not None and named[0] != kind

    def _alias_line(self, key: str, default: str, asked: AliasQuestion) -> str:
        """The template ``key`` filled with the alias word and the known thing's name."""
        text = self.templates.data.get(key, default)
        text = text if isinstance(text, str) else default
        return text.format_map({"word": asked.surface, "known": self.templates.say(asked.value)})

    def _heard_name(self, kind: str) -> str | None:
        """The unknown word that made the robot ask for the ``kind``'s name, as it would be written
        ("Nate"), when it can be a name of that kind (:func:`dialog.observe.could_be_name`)."""
        from dialog.observe import could_be_name as _could_be_name

        words = self._dialog_unknown_words(kind)
        if len(words) > 1:
            # "bring coffe alis": the coffee misspelt is no part of the person's name
            words = tuple(w for w in words if not self._names_other_kind(w, kind))
        line = self._line_now or ""
        tokens = _line_words(line)

        def could_be_name(word: str, slot: str) -> bool:
            return _could_be_name(word, slot, tokens, line)

        if len(words) > 1 and not self._said_together(words):
            # "bring kombucha to nate": two unknown words apart are not one name; say back the one
            # said where this kind goes ("lug a latte to ellen": latte), else the one that alone can
            # be a name of this kind
            run = self._slot_run(words, kind)
            names = tuple(w for w in words if could_be_name(w, kind))
            if run and all(could_be_name(w, kind) for w in run):
                words = run
            else:
                words = names if len(names) == 1 and not all(could_be_name(w, kind) for w in words) else ()
        if words and not all(could_be_name(w, kind) for w in words):
            # Two unknown words in one request ("a latte to ines"): the one that can be a name of
            # this kind, if exactly one can.
            names = tuple(w for w in words if could_be_name(w, kind))
            words = names if len(names) == 1 else ()
        if not words or len(words) > self.params.max_name_words or name_problem(words, None) is not None:
            return None
        if any(not w.isalpha() for w in words) or any(
                w.endswith("s") and self._entity_named((w[:-1],)) is not None for w in words):
            return None  # "2 ellens": not in letters, and a known person's possessive
        return " ".join(w[:1].upper() + w[1:] if kind == "recipient" else w for w in words)

    def _slot_run(self, words: tuple[str, ...], kind: str, line: tuple[str, ...] | None = None) -> tuple[str, ...]:
        """Of the unknown ``words`` of the line (``line``'s words, else the latest line that has them
        all), the one run of them said where a ``kind`` goes: after an article or possessive, or "of",
        for an item ("lug a latte to ellen": latte); after "to", "for" or a title ("dr okonkwo") for a
        person. Empty when no run, or more than one, is so placed."""
        from lexicon.learn import DETERMINERS

        before = set(DETERMINERS) | {"of", "some"} if kind == "item" else {"to", "for"} | TITLES
        tokens = self._line_with(words) if line is None else line
        if tokens is None:
            return ()
        runs: list[tuple[str, ...]] = []
        i = 0
        while i < len(tokens):
            if tokens[i] in words:
                j = i
                while j < len(tokens) and tokens[j] in words:
                    j += 1
                if i > 0 and tokens[i - 1] in before:
                    runs.append(tuple(tokens[i:j]))
                i = j
            else:
                i += 1
        return runs[0] if len(runs) == 1 else ()

    def _said_together(self, words: tuple[str, ...]) -> bool:
        """Whether ``words`` came one after the other in the latest line that had them all (true when
        no line has them all: nothing to go on)."""
        tokens = self._line_with(words)
        if tokens is None:
            return True
        n = len(words)
        return any(tuple(tokens[i:i + n]) == words for i in range(len(tokens) - n + 1))

    def _line_with(self, words: tuple[str, ...]) -> tuple[str, ...] | None:
        """The words of the latest line (the one being answered, then earlier ones) that has all of
        ``words``; ``None`` when no line has them all."""
        for said in (self._line_now, *(turn.get("user") for turn in reversed(self.turns))):
            tokens = _line_words(str(said or ""))
            if set(words) <= set(tokens):
                return tokens
        return None

    def _placed_elsewhere(self, kind: str, words: tuple[str, ...]) -> str | None:
        """The other slot whose unknown word the request placed (after an article for an item, after
        "to" / "for" for a person) is ``words``, when the request placed a different unknown word in
        the ``kind``'s own slot: the person gave the other one's name at this prompt. Else ``None``."""
        own_all = self._dialog_unknown_words(kind)
        own = self._slot_run(own_all, kind) if len(own_all) > 1 else own_all
        for other in ("item", "recipient"):
            if other == kind:
                continue
            theirs_all = self._dialog_unknown_words(other)
            theirs = self._slot_run(theirs_all, other) if len(theirs_all) > 1 else theirs_all
            # "yusuf wants a matcha": only the item's word is placed (after "a"); the person's is the
            # rest of the unknown words, and the other way round
            if not own and theirs:
                own = tuple(w for w in own_all if w not in theirs)
            if not theirs and own:
                theirs = tuple(w for w in theirs_all if w not in own)
            if theirs and tuple(theirs) == tuple(words) and own and tuple(own) != tuple(words):
                return other
        # "could you bring some matcha for yusuf": asked for Yusuf's name, "matcha" is the word an
        # earlier line of the dialog said where an item goes, and never where a person goes
        for said in (turn.get("user") for turn in reversed(self.turns)):
            tokens = _line_words(str(said or ""))
            if said == self._line_now or not set(words) <= set(tokens):
                continue
            placed = {k for k in ("item", "recipient") if self._slot_run(tuple(words), k, tokens) == tuple(words)}
            if kind not in placed and len(placed) == 1:
                return placed.pop()
            break
        return None

    def _dialog_unknown_words(self, kind: str) -> tuple[str, ...]:
        """The words the dialog did not know that made it ask for the ``kind``'s name: the unknown
        words of the latest answer that was evidence of an unknown ``kind`` (never-names left out)."""
        from kb.names import stands_for_nothing

        for evidence in reversed(self.manager.evidence):
            plus = evidence.plus
            if plus is not None and plus.slot == kind and plus.value == UNKNOWN and evidence.words:
                return tuple(w for w in evidence.words if not stands_for_nothing(w))
        return ()

    def _alias_asked(self, asked: Augment, read: NameAnswer) -> tuple[Response, dict[str, Any]]:
        """The answer at the name prompt was a sentence about the known ``read.target`` ("joe means
        coffee"): ask whether its word is another word for it, or refuse when it cannot be."""
        kind = asked.kind
        d = self.manager.dialog
        value = read.target
        noun = "person" if kind == "recipient" else "item"
        if value not in d.slot_values.get(kind, ()) or value == UNKNOWN:
            other = next((slot for slot in ("recipient", "item") if value in d.slot_values.get(slot, ())), None)
            if other is not None:
                what = "a person" if other == "recipient" else "an item"
                wanted = "a person" if kind == "recipient" else "an item"
                return self._name_refused(kind, f"{self.templates.say(value)} is {what} I know, not {wanted}")
            return self._name_refused(kind, f"I do not know {value} as a {noun}")
        words = read.words or self._dialog_unknown_words(kind)
        if not words or len(words) > self.params.max_name_words:
            reason = self._line("alias_no_word", "it says what the {kind_noun} is like, not its name", kind_noun=noun)
            return self._name_refused(kind, reason)
        surface = read.surface or " ".join(words)
        question = AliasQuestion(asked, kind, value, surface, tuple(words))
        self._pending = question
        self._alias_attempts = 0
        text = self._alias_line("alias_question", "Is '{word}' another word for {known}?", question)
        return self._response(text, note=f"not a name: a sentence about the known {kind} {value}"), {"kb_changes": []}

    # -- "Nate, N-A-T-E — is that right?" ------------------------------------------

    def _spelling_line(self, asked: SpellingCheck) -> str:
        """The read-back of a spelling (nlg.yaml ``spelling_check``)."""
        name = asked.name[:1].upper() + asked.name[1:] if asked.augment.kind == "recipient" else asked.name
        return self._line("spelling_check", "{name}, {letters} — is that right?", name=name, letters=written(asked.name))

    def _read_back(self, asked: Augment, line: str) -> tuple[Response, dict[str, Any]]:
        """A name heard at the name prompt (spelled or said): read it back and ask
        (:class:`SpellingCheck`); nothing is learned yet. A line that is no name in letters ("yes",
        "i don't know") is answered as typed; a name of fewer than three letters is refused."""
        p = self.params
        read = read_name_answer(line, self.grammar, kind=asked.kind, fillers=p.name_fillers, trailers=p.name_trailers,
                                max_words=p.max_name_words)
        if read.kind != "name" or not all(w.isalpha() and w.isascii() for w in read.surface.split()):
            return self._answer_name(asked, line)  # "yes", "i don't know", a known thing's alias: as typed
        name = read.surface.lower()
        if len(name.replace(" ", "")) < 3:
            # "yes" heard as the letters "b s": a name of one or two letters is too easily misheard to
            # be learned by voice (it can be typed)
            return self._name_refused(asked.kind, f"I heard only {written(name)}; please spell the name, or type it")
        check = SpellingCheck(asked, name)
        self._pending = check
        return self._response(self._spelling_line(check), note=f"heard the spelling {name!r}; read back"), {"kb_changes": []}

    def _answer_spelling(self, asked: SpellingCheck, line: str, act: str | None) -> tuple[Response, dict[str, Any]]:
        """The answer to the read-back: a yes answers the name prompt with the letters; a no (or "i
        don't know") asks for the spelling again, which counts as a try of the name prompt; a
        spelling heard instead is read back in turn; anything else asks for a yes or a no."""
        if self._heard_spelling and act is None and self._yes_no(line) is None:
            return self._read_back(asked.augment, line)
        answer = False if act == "no_information" else self._yes_no(line)
        if answer is None:
            text = f"{self._line('confirm_again', 'Please just say yes or no.')} {self._spelling_line(asked)}"
            return self._response(text, note="no yes or no to the read-back"), {"kb_changes": []}
        self._pending = asked.augment
        if answer:
            return self._answer_name(asked.augment, asked.name)
        if self._name_attempts + 1 >= self.params.max_name_attempts:
            return self._name_refused(asked.augment.kind, "the spelling was not heard right")
        self._name_attempts += 1
        text = self._line("spelling_again", "Sorry, I heard it wrong. Please spell it again, one letter at a time.")
        return self._response(text, note=f"the spelling {asked.name!r} was wrong"), {"kb_changes": []}

    def _answer_alias(self, asked: AliasQuestion, line: str, act: str | None) -> tuple[Response, dict[str, Any]]:
        """The answer to "Is 'joe' another word for coffee?": a yes keeps the word for the known thing
        and takes it as the answer; a no (or "i don't know") asks for the name again."""
        answer = False if act == "no_information" else self._yes_no(line)
        if answer is None:
            self._alias_attempts += 1
            if self._alias_attempts < 2:
                text = f"{self._line('confirm_again', 'Please just say yes or no.')} {self._pending_text(asked)}"
                return self._response(text, note="no yes or no to the alias question"), {"kb_changes": []}
            answer = False  # no yes after asking twice: the word is not kept
        if not answer and asked.named:
            prefix = self._alias_line("alias_not_kept", "All right, {known} then.", asked)
            return self._known_answer(asked.kind, asked.value, prefix, f"{asked.surface!r} is not another word for {asked.value}")
        if not answer:
            self._pending = asked.augment
            text = f"{self._alias_line('alias_denied', 'All right, it is something else.', asked)} {self.templates.render(asked.augment)}"
            return self._response(text, note=f"{asked.surface!r} is not another word for {asked.value}"), {"kb_changes": []}
        type_name = backends.ENTITY_TYPES[asked.kind]
        change = {"kind": asked.kind, "alias": list(asked.words), "identifier": asked.value}
        # The word is kept when the dialog ends confirmed with this value (nothing is written before:
        # a dialog that ends otherwise, or stops, leaves nothing to take back).
        self._taught.append((asked.kind, asked.value, tuple(asked.words)))
        prefix = self._alias_line("alias_learned", "Thank you, now I know that '{word}' means {known}.", asked)
        note = f"{' '.join(asked.words)} :: {asked.value}:{type_name} (another word for the known {asked.kind})"
        return self._known_answer(asked.kind, asked.value, prefix, note, {"kb_changes": [change]})

    def _name_refused(self, kind: str, reason: str, *, dont_know: bool = False, note: str = "") -> tuple[Response, dict[str, Any]]:
        """Say why the answer is not a name and ask again, or go on without the name."""
        p = self.params
        self._name_attempts += 1
        if dont_know:
            self._unnamed.add(kind)
        noun = "person" if kind == "recipient" else "item"
        note = note or f"not a name: {reason}"
        if self._name_attempts >= p.max_name_attempts or (dont_know and self._name_attempts >= 2):
            # No entity of this kind is added in this dialog: asking for the name again would loop.
            self.manager.dismiss(kind, final=True)
            note = f"{note}; going on without adding after {self._name_attempts} tries"
            if dont_know:
                text = self._next_given_up(kind)
            else:
                text = self._next(self._line("name_unknown", "No problem, let us go on without it."))
            return self._response(text, note=note), {"kb_changes": []}
        if dont_know:
            text = self._line(
                "name_dont_know",
                "That is all right. If you can, please write the {kind_noun}'s name; if not, say so and we go on without it.",
                kind_noun=noun,
            )
        else:
            text = " ".join((
                self._line("name_refused", "Sorry, I cannot learn that as a name: {name}.", name=reason),
                self._line("name_again", "Please write only the {kind_noun}'s name (at most {max_words} words).",
                           kind_noun=noun, max_words=str(p.max_name_words)),
            ))
        return self._response(text, note=note), {"kb_changes": []}

    def _next_given_up(self, kind: str) -> str:
        """The next question after the person cannot name the new ``kind``, said with what the robot
        can do instead (nlg.yaml ``name_given_up``): "I can't take it to someone I don't know; who
        else should get it?" in place of the slot's own wh-question, else before the question."""
        text = self._next()
        decision = self._pending
        task = self._likely_task()
        if isinstance(decision, Ask) and decision.kind == "ask" and decision.slot == kind:
            return self.templates.given_up(kind, task, asking=True)
        return f"{self.templates.given_up(kind, task)} {text}"

    def _names_given_up(self, interpretation: Interpretation) -> str | None:
        """The kind of which the answer names an unknown one again after the person could not give
        its name ("bring a coke to the new intern" after "i don't know his name"), else ``None``."""
        d = self.manager.dialog
        for o in interpretation.observations:
            slot = d.action_info[o.action].slot
            if o.plus_observation is not None and slot in self.manager.given_up:
                return slot
        return None

    def _may_be_a_name(self, interpretation: Interpretation) -> bool:
        """Whether an unknown word of the answer can be a name ("priya"; not "intern", a description)."""
        try:
            vocabulary: frozenset[str] | None = frozenset(self.grammar.words())
        except Exception:
            vocabulary = None
        return any(name_problem((w,), vocabulary) is None for w in interpretation.unknown_words)

    def _not_a_name(self, words: tuple[str, ...], vocabulary: frozenset[str] | None) -> bool:
        """True for words that must never become a name (:func:`dialog.observe.name_problem`)."""
        return name_problem(words, vocabulary) is not None

    @staticmethod
    def _beside_name(line: str, words: Sequence[str]) -> tuple[str, ...]:
        """``(before, after)``: the tokens of ``line`` right before and right after the name ``words``
        (``""`` for none, or when the name is not a run of its tokens): what the reader left out."""
        tokens = [t.lower() for t in backends.tokenize(line)]
        name = [w.lower() for w in words]
        n = len(name)
        for i in range(len(tokens) - n + 1):
            if tokens[i : i + n] == name:
                return (tokens[i - 1] if i else "", tokens[i + n] if i + n < len(tokens) else "")
        return ("", "")

    def _entity_in_line(self, line: str, kind: str, words: tuple[str, ...]) -> str | None:
        """The one known entity of ``kind`` that a word of ``line`` outside ``words`` names, if any."""
        found = set()
        for token in _line_words(line):
            if token in words:
                continue
            named = self._entity_named((token,))
            if named is not None and named[0] == kind:
                found.add(named[1])
        return found.pop() if len(found) == 1 else None

    def _look_alike(self, kind: str, surface: str) -> str | None:
        """The known ``kind`` whose name ``surface`` is once look-alike letters of other scripts are
        read as Latin ones (:func:`kb.name_key`: "Воb" with a Cyrillic В and о is "bob"), but not once
        only accents are dropped ("Zoe" is Zoë: one more word for her is learned as before); else ``None``."""
        from kb.names import looks_alike

        return next((e.identifier for e in self.kb.entities(kind) if looks_alike(surface, e.surface)), None)

    def _entity_named(self, words: tuple[str, ...]) -> tuple[str, str] | None:
        """``(slot, identifier)`` when ``words`` alone parse as a known item or recipient, else ``None``.

        A reading that reads every word, a misspelt one through a correction, counts too: "hamburgr"
        or "Bobb" typed at the name prompt is the hamburger or Bob, never a new item or person (the
        parser corrects no common English word, so "Carl" is not Carol)."""
        try:
            result = self.grammar.parse(" ".join(words), n=3)
        except Exception:
            return None
        typos = bool(getattr(result, "unknown_words", ()))
        from lexicon.reading import read_meaning

        d = self.manager.dialog
        for reading in getattr(result, "readings", ()):
            if typos and (reading.skipped or not reading.corrections):
                continue
            try:
                values = slot_values_of(read_meaning(reading.semantics), d)
            except Exception:
                continue
            for slot in ("recipient", "item"):
                value = getattr(values, slot)
                if value and value in d.slot_values.get(slot, ()):
                    return slot, value
        return None

    def _learn_words(self, request: Request) -> tuple[str, ...]:
        """After a reported request: store the pair (first request, its meaning) and learn from it.

        Returns the lexicon statements added. Learning never ends or breaks a dialog: its
        problems are kept in :attr:`learning` (a :class:`lexicon.learn.LearnReport`).
        """
        if not self.params.learn_words or not self._first_utterance:
            return ()
        from dialog.learning import learn_from_dialog

        self._say("learning from this dialog ...")
        try:
            self.learning = learn_from_dialog(
                self.workspace, self._first_utterance, request, self.transcript_path,
                corrected=self._first_line_corrected(request),
                # a kind the robot asked a name for and learned none of: the first line's words for it
                # were someone or something unknown to the robot, whatever value the dialog ended with;
                # so were they when the person never named the value the dialog ended with
                unnamed=frozenset(self._unnamed | {k for k in self._asked_names if not any(x.kind == k for x in self.learned)}
                                  | self._never_named(request) | self._renamed),
            )
        except Exception as exc:  # a report must stand whatever learning does
            self.learning = None
            self.validation = f"{self.validation or ''} (not learned: {type(exc).__name__}: {exc})".strip()
            return ()
        return tuple(str(statement) for statement in getattr(self.learning, "added", ()))

    def _never_named(self, request: Request) -> frozenset[str]:
        """The entity slots of the confirmed ``request`` whose value the person never named: the dialog
        heard a word it did not know there (an unknown-entity observation of the slot), and the value
        came only from yeses to the robot's own guesses ("Is this for Dave?"). What the first line
        said there is then no word for that value: a person who says yes to everything would
        otherwise teach "ximena" as a word for Dave."""
        from dialog.model import DialogObservation

        evidence = self.manager.evidence
        out = set()
        for slot in ("item", "recipient"):
            value = getattr(request, slot, None)
            if value is None or not any(e.plus == DialogObservation("value", slot, UNKNOWN) for e in evidence):
                continue
            heard = DialogObservation("value", slot, value)
            if not any(e.weight > 0.0 and e.observation == heard for e in evidence):
                out.add(slot)
        return frozenset(out)

    def _first_line_corrected(self, request: Request) -> bool:
        """True when the first request's reading gave a task, item or recipient that the confirmed
        ``request`` does not have: a later answer corrected it, so the line teaches nothing."""
        from ccgparse.logic import parse_term
        from lexicon.reading import read_meaning

        first = next((t for t in self.turns if t.get("user") == self._first_utterance), None)
        readings = first.get("readings") if first else None
        if not readings:
            return False
        try:
            said = read_meaning(parse_term(readings[0]), getattr(self.grammar, "hierarchy", None))
        except Exception:  # a reading the transcript could not keep: nothing to compare
            return False
        for slot in ("task", "item", "recipient"):
            value = getattr(said, slot)
            if value is not None and value != getattr(request, slot):
                return True
        return False

    def _word_check(self, request: Request) -> WordCheck | None:
        """The question about a new tentative statement of this dialog (``None``: nothing to ask)."""
        if not self.params.ask_new_words or self.learning is None:
            return None
        from ccgparse.logic import FunctionType
        from lexicon.reading import read_meaning

        for statement in getattr(self.learning, "tentative", ()):
            _, meant = statement.family
            tasks = sorted(c.name for c in meant if isinstance(c.type, FunctionType))
            if tasks:
                return WordCheck(statement.words, "task", tasks[0], request, statement)
            for c in sorted(meant, key=lambda c: c.name):
                m = read_meaning(c, getattr(self.grammar, "hierarchy", None))
                if m.item:
                    return WordCheck(statement.words, "item", m.item, request, statement)
                value = m.recipient or m.room
                if value:
                    return WordCheck(statement.words, "recipient", value, request, statement)
        return None

    def _word_line(self, key: str, default: str, check: WordCheck) -> str:
        """Template ``key`` for ``check``: ``{name}`` the words, ``{item}`` what they would mean."""
        if check.slot == "task":
            glosses = self.templates.data.get("word_check_gloss")
            gloss = glosses.get(check.value) if isinstance(glosses, Mapping) else None
            meaning = str(gloss) if gloss else self.templates.say(check.value)
        else:
            meaning = self.templates.say(check.value)
        return self._line(key, default, name=" ".join(check.words), item=meaning)

    def _answer_word_check(self, check: WordCheck, line: str, act: str | None) -> tuple[Response, dict[str, Any]]:
        """The answer to "Does 'scoot' mean go?": yes keeps the statement, no refuses it, anything else
        leaves it tentative. Each ends the dialog with its request confirmed as it was."""
        from lexicon.grammar import workspace_lexicon_dir
        from lexicon.learn import confirm, refuse

        answer = self._yes_no(line) if act is None else None
        words = self._words_learned
        note = "the person did not say whether the word is right; it stays tentative"
        key, default = "word_check_other", "All right, I will keep it in mind. Goodbye!"
        if act == "quit":
            key, default = "word_check_bye", "Goodbye!"
        try:
            directory = workspace_lexicon_dir(self.workspace)
            if answer is True:
                kept = confirm(directory, check.statement)
                words = tuple(words) + tuple(str(s) for s in kept)
                key, default = "word_check_yes", "Thank you, now I know that '{name}' means {item}."
                note = f"the person confirmed {' '.join(check.words)!r}: kept"
            elif answer is False:
                refuse(directory, check.statement)
                key, default = "word_check_no", "All right, I will not take '{name}' to mean {item}."
                note = f"the person refused {' '.join(check.words)!r}: never proposed again"
        except Exception as exc:  # the request stands whatever the lexicon does
            note = f"the word's answer could not be stored: {type(exc).__name__}: {exc}"
        try:
            self.grammar = self._load_grammar()
        except Exception:  # later sessions read the workspace; this one is ending
            pass
        self._done = True
        self._request = check.request
        text = self._word_line(key, default, check)
        response = dataclasses.replace(self._response(text, note=note), words_learned=tuple(words))
        extra: dict[str, Any] = {"kb_changes": [], "confirmed": self.confirmed, "kept": [lr.identifier for lr in self.learned]}
        if words:
            extra["words_learned"] = list(words)
        return response, extra

    def learn(self, kind: str, surface: str, words: tuple[str, ...]) -> Learned:
        """Add a new ``kind`` ("recipient" or "item") named ``surface`` / ``words`` and switch models.

        KB entity, lexicon lexeme, grammar reload, both POMDPs rebuilt from the KB, the dialog
        POMDP re-solved (warm start from the current policy), the manager's beliefs mapped.
        Usable on its own (e.g. a robot that learned a name some other way).

        Raises:
            AgentError: if the words cannot be a name (a yes or no, "help", "bye", "i don't know",
                or only words the grammar already has that name nothing).
            the KB's or the lexicon writer's error if either refuses the name; a KB entity whose
            lexeme could not be written is removed again, so nothing half-learned stays.
        """
        try:
            vocabulary: frozenset[str] | None = frozenset(self.grammar.words())
        except Exception:
            vocabulary = None
        if self._not_a_name(tuple(words), vocabulary):
            raise AgentError(f"{surface!r} cannot be learned as a name")
        from kb import entity_key, entity_undo
        from lexicon.grammar import workspace_lexicon_dir
        from lexicon.writer import plan_lexeme

        self._own_kb()  # a clone's KB is its prototype's until now
        # The journal says how to take the name back before the KB or the lexicon holds it, so a
        # dialog killed at any point from here on leaves nothing unconfirmed behind (recover_workspace).
        key = entity_key(kind, surface)
        kb_undo = entity_undo(kind, surface)
        self.journal.pending(key, [kb_undo])
        crash_point("learn:journal")
        adopted = False
        try:
            identifier, stored = backends.kb_add(self.kb, kind, surface)
        except Exception as exc:
            taken = self._taken_over(exc, kind)
            if taken is None:
                self.journal.settle(key)
                raise
            (identifier, stored), adopted = taken, True
            self.journal.hold(key)
        crash_point("learn:kb")
        try:
            # Where the lexeme line goes, so an unconfirmed dialog can take it out again.
            lexicon_dir = workspace_lexicon_dir(self.workspace)
            plan = plan_lexeme(lexicon_dir, list(words), identifier, backends.ENTITY_TYPES[kind])
            if plan is not None and not adopted:
                line = Undo(str(Path(plan.path).resolve().relative_to(self.workspace.resolve())),
                            str((lexicon_dir / ".lock").resolve().relative_to(self.workspace.resolve())), line=str(plan.text))
                self.journal.pending(key, [kb_undo, line])
                crash_point("learn:journal-lexicon")
            backends.add_word(self.workspace, words, identifier, backends.ENTITY_TYPES[kind])
            crash_point("learn:lexicon")
        except Exception:
            # KB and lexicon grow together or not at all.
            if not adopted:
                self.kb.remove_entity(identifier)
                self.journal.settle(key)
            raise
        self._journal_keys[identifier] = key
        if adopted:
            self._adopted.add(identifier)
        learned = Learned(kind, identifier, stored, tuple(words))
        # From here the name is in the KB and the lexicon: it is one of this dialog's lessons at once, so
        # a dialog stopped while the models are rebuilt (Ctrl-C or a closed terminal during the re-solve)
        # takes it back like any unconfirmed name; any other failure here takes it back at once.
        self.learned.append(learned)
        try:
            self.grammar = self._load_grammar()
            self.templates = self.templates.with_names(backends.kb_names(self.kb), backends.kb_kinds(self.kb))
            old = self.manager.dialog
            dialog, knowledge, self.policy_kind = _models(self._requests(), self.workspace, self.params.policy, self.params.noise_model)
            warm = self._warm_start(old, dialog)
            self._say(f"learning {stored} ...")
            iterations = self.params.augment_solve_iterations
            if iterations is None:
                iterations = self.params.solve_iterations
            job = None
            from dialog.pomdp.cache import policy_path

            # a grown model whose policy is cached already (another session learned the name, a study's
            # warm-up) takes it at once, as before; only a solve goes to the background
            if (self.params.background_solve and self.policy_kind == "solve" and warm is not None
                    and not policy_path(dialog.pomdp, self.workspace).exists()):  # type: ignore[arg-type]  # flat here
                # The person gets the next line at once, from the old policy mapped onto the grown model;
                # the re-solve runs in the background and replaces it at the start of a later turn.
                policy, job = self._ready_policy(old, dialog, warm, iterations, kind, identifier, stored)
            else:
                policy, self.policy_origin = self._policy(dialog, self.params.augment_solve_seconds, warm, iterations,
                                                          f"learning {stored}")
                self.knowledge_policy, self.knowledge_policy_origin = self._knowledge_policy(knowledge)
            self.manager.augment(kind, identifier, dialog, knowledge, policy, words)  # type: ignore[arg-type]
            if job is not None:
                self._cancel_background()  # a solve for the model before this name is of no use now
                self.background = job.start()
                self._say(f"getting better at dialogs with {stored} in the background")
        except Exception:
            self._take_back(learned)
            raise
        return learned

    # -- names other dialogs learned and nobody confirmed ------------------------------

    def _load_grammar(self) -> Any:
        """The workspace's grammar without the names other running dialogs learned and nobody confirmed
        yet (:func:`grammars.unconfirmed_keys`); refreshes :attr:`hidden`, which :meth:`_requests` leaves
        out of the models. This dialog's own names (learned or taken over) are never hidden from it."""
        from grammars import unconfirmed_keys
        from kb import entity_key

        keys = unconfirmed_keys(self.workspace, excluding=self.journal)
        own = {lr.identifier for lr in getattr(self, "learned", ())}
        self.hidden = frozenset(
            e.identifier for e in self.kb.entities() if e.identifier not in own
            and entity_key(e.kind, e.surface) in keys
        ) if keys else frozenset()
        return backends.load_grammar(self.workspace).without_constants(self.hidden)

    def _requests(self) -> tuple[Request, ...]:
        """The KB's valid requests without those that name a :attr:`hidden` entity."""
        hidden = self.hidden
        return tuple(r for r in backends.kb_requests(self.kb) if r.item not in hidden and r.recipient not in hidden)

    # -- the re-solve in the background (background_solve) -----------------------------

    def _ready_policy(self, old: DialogModel, dialog: DialogModel, warm: Any, iterations: int | None, kind: str,
                      identifier: str, stored: str) -> tuple[Any, BackgroundSolve]:
        """The policy to answer with at once after learning ``identifier`` (the previous one mapped
        onto ``dialog``, :func:`dialog.ready.mapped_policy`) and the background re-solve (not started
        yet) that replaces it: today's warm-started solve and the knowledge track's, on models of its
        own built from the same KB, writing the policy cache as the solve in the foreground does."""
        from dialog.pomdp.errors import SolverError
        from dialog.ready import mapped_policy

        try:
            ready = mapped_policy(self.manager.policy, old, dialog, kind, identifier)  # type: ignore[arg-type]  # flat policies only here
        except SolverError:
            ready = warm
        self.policy_origin = "the previous policy mapped onto the new states (re-solving in the background)"
        self.knowledge_policy, self.knowledge_policy_origin = None, "being solved in the background"
        requests = self._requests()
        seconds = self.params.augment_solve_seconds
        label = f"in the background: solving the dialog policy with {stored}"

        def work(checkpoint: Any) -> tuple[Any, str, Any, str]:
            # Models of its own (the same KB, so the same states and actions as the manager's).
            own_dialog, own_knowledge, _ = _models(requests, self.workspace, "solve", self.params.noise_model)
            policy, origin = self._solve(own_dialog, seconds, warm, iterations, label, background=job)
            knowledge_policy, knowledge_origin = None, "not solved"
            if self.params.knowledge_solve_seconds > 0:
                knowledge_policy, knowledge_origin = self._solve(
                    own_knowledge, self.params.knowledge_solve_seconds, None, None,
                    "in the background: solving the knowledge-track policy", background=job)
            return policy, origin, knowledge_policy, knowledge_origin

        if self.solve_pool is not None:  # the same work in a worker process (it pickles: no agent in it)
            remote = functools.partial(_solve_in_worker, requests, self.workspace, self.params.noise_model, self._shipped,
                                       seconds, warm, iterations, self.params.knowledge_solve_seconds, label)
            job = BackgroundSolve(remote, dialog, name=f"background-solve-{identifier}", workspace=self.workspace,
                                  pool=self.solve_pool)
        else:
            job = BackgroundSolve(work, dialog, name=f"background-solve-{identifier}", workspace=self.workspace)
        job.ready = ready
        return ready, job

    def _borrow(self, job: BackgroundSolve, model: DialogModel | KnowledgeModel) -> tuple[Any, str] | None:
        """A policy for ``model`` lent by another dialog's background solve of the same model (a name it
        learned on this workspace), so this agent starts at once instead of waiting for that solve;
        ``None`` when ``job`` solves something else. The knowledge track's policy (never used to
        choose an action) is left to that solve too. The solved policy is taken from the cache at the
        first turn after the solve ends (:meth:`_take_lent`)."""
        if model.track == "knowledge":
            return (None, "being solved in the background by another dialog") if self._lender is not None else None
        target = job.target
        if job.ready is None or target is None or getattr(target, "track", None) != "dialog":
            return None
        from dialog.pomdp import POMDP

        if target is not model and not (isinstance(target.pomdp, POMDP) and isinstance(model.pomdp, POMDP)
                                        and target.pomdp.fingerprint() == model.pomdp.fingerprint()):
            return None
        self._lender = job
        return job.ready, "the policy of another dialog that learned the same name (being solved in the background)"

    def _take_lent(self) -> str | None:
        """At the start of a turn: once the solve this agent borrowed from has ended, its policy from the
        cache in place of the borrowed one (if still for the manager's model); the origin, or ``None``."""
        job = self._lender
        if job is None or job.running:
            return None
        from dialog.pomdp.cache import get_or_solve, policy_path

        from dialog.pomdp import POMDP

        self._lender = None
        pomdp = self.manager.dialog.pomdp
        if not isinstance(pomdp, POMDP) or job.cancelled or job.error is not None or not policy_path(pomdp, self.workspace).exists():
            return None  # that dialog's solve did not finish: the borrowed policy goes on

        def no_solve(*args: Any, **kwargs: Any) -> Any:
            raise LookupError("not cached")

        try:
            cached = get_or_solve(pomdp, self.workspace, no_solve)
        except Exception:  # a cache file that went away meanwhile: the borrowed policy goes on
            return None
        self.manager.policy = cached.policy
        self.policy_origin = "cache (after another dialog's background solve)"
        return self.policy_origin

    def _take_background(self) -> str | None:
        """At the start of a turn: put the policy the background re-solve finished in place of the ready
        one (one assignment under the solve's lock), if it is for the manager's current model.
        Returns the new policy's origin, or ``None`` when nothing changed."""
        if self._lender is not None:
            lent = self._take_lent()
            if lent is not None:
                return lent
        job = self.background
        if job is None or job.running:
            return None
        self.background = None
        if job.error is not None:
            self._say(f"could not finish getting better at dialogs in the background ({type(job.error).__name__}: {job.error})")
            return None
        origins: list[str] = []

        def use(result: tuple[Any, str, Any, str]) -> None:
            policy, origin, knowledge_policy, knowledge_origin = result
            m = self.manager
            if job.target is not m.dialog or policy.n_states != m.dialog.pomdp.n_states or policy.n_actions != m.dialog.pomdp.n_actions:
                return
            m.policy = policy
            self.policy_origin = f"{origin} in the background"
            self.knowledge_policy, self.knowledge_policy_origin = knowledge_policy, knowledge_origin
            self.recipes.update(job.recipes)
            origins.append(self.policy_origin)

        job.install(use)
        return origins[0] if origins else None

    def _cancel_background(self) -> None:
        """Cancel the background re-solve, if any (the dialog ended, or another name grew the model)."""
        job, self.background = self.background, None
        if job is not None:
            job.cancel()

    def finish_background(self, timeout: float | None = None) -> bool:
        """Wait for the background re-solve a confirmed dialog left running (it writes the solved
        policy to the workspace's policy cache, so a later session on the grown KB starts at once).
        Returns whether it ended (``True`` when there was none)."""
        job = self.background
        if job is None:
            return True
        done = job.wait(timeout)
        if done:
            self.background = None
        return done

    def _take_back(self, learned: Learned) -> None:
        """Undo one lesson of this dialog now (its KB entity and its lexeme), as :meth:`_undo` does."""
        self.learned = [x for x in self.learned if x is not learned]
        self._undo_one(learned)
        try:
            self.grammar = self._load_grammar()
        except Exception:
            pass

    def _taken_over(self, exc: Exception, kind: str) -> tuple[str, str] | None:
        """``(identifier, surface)`` of the entity of ``kind`` another dialog on this workspace added
        with the name this dialog is learning (the KB's duplicate-name error ``exc``), else ``None``."""
        from kb.errors import DuplicateNameError

        if not isinstance(exc, DuplicateNameError) or not exc.existing:
            return None
        for entity in self.kb.entities(kind):
            if entity.identifier == exc.existing:
                return entity.identifier, entity.surface
        return None

    def _keep_confirmed(self) -> None:
        """Make sure what a confirmed dialog learned is in the KB and the lexicon: on a workspace shared
        with other dialogs, one that took a name over and ended unconfirmed may have taken it back."""
        try:
            self.kb.reload()
            present = {e.identifier for e in self.kb.entities()}
            for learned in self.learned:
                if learned.identifier not in present:
                    self.kb.add_entity(learned.kind, learned.surface)
                    backends.add_word(self.workspace, learned.words, learned.identifier, backends.ENTITY_TYPES[learned.kind])
        except Exception as exc:  # the report stands; the transcript says what could not be kept
            self.validation = f"{self.validation or ''} (not kept: {type(exc).__name__}: {exc})".strip()

    def _knowledge_policy(self, knowledge: KnowledgeModel) -> tuple[Any, str]:
        """The knowledge-track POMDP's policy (policy cache, else a short solve), or ``None``.

        Algorithm 1 acts on the dialog track only, so this policy is never used to choose an
        action; it is solved and cached (``knowledge_solve_seconds``, 0 = never) so the grown
        model's policy is in the workspace for inspection, export and evaluation
        (``ccgdialog pomdp``) alongside the dialog track's.
        """
        seconds = self.params.knowledge_solve_seconds
        if self.policy_kind in ("report", "summary") or seconds <= 0:
            return None, "not solved"
        return self._solve(knowledge, seconds, None, None, "solving the knowledge-track policy")

    def _policy(self, dialog: DialogModel, seconds: float, warm: Any, iterations: int | None, label: str) -> tuple[Any, str]:
        if self.policy_kind == "report":
            from dialog.pomdp import POMDP

            if not isinstance(dialog.pomdp, POMDP):
                raise AgentError(
                    f"policy: report keeps a vector per request, too many at {len(dialog.requests):,} requests; "
                    "use policy: auto or summary"
                )
            return report_policy(dialog), "report values + lookahead (not solved)"
        if self.policy_kind == "summary":
            from dialog.summary import BoundSummaryPolicy, kept_summary_policy, solve_in_background, summary_policy, summary_slots

            start = time.perf_counter()
            kept = kept_summary_policy(dialog, self.workspace)
            current = getattr(getattr(self, "manager", None), "policy", None)
            if kept is None and isinstance(current, BoundSummaryPolicy) and current.summary.slots == summary_slots(dialog):
                # Learning a name moved a slot into a size bucket not solved yet: the person is not kept
                # waiting; the neighbouring bucket's policy goes on, and this one is solved meanwhile.
                solve_in_background(dialog, self.workspace)
                return current.summary.bind(dialog), "summary policy of the neighbouring size (this size's is being solved)"
            policy = kept if kept is not None else summary_policy(dialog, self.workspace)
            return policy.bind(dialog), f"summary policy ({time.perf_counter() - start:.2f} s)"
        return self._solve(dialog, seconds, warm, iterations, label)

    def _solve(self, model: DialogModel | KnowledgeModel, seconds: float, warm: Any, iterations: int | None,
               label: str, *, background: BackgroundSolve | None = None) -> tuple[Any, str]:
        """A policy for ``model``: the workspace's policy cache, else solved and cached.

        With ``iterations`` the solve is counted (that many search trials; the same policy on
        every run of one machine) and ``seconds`` is only a safety cap; a solve stopped by the cap says so
        in the returned origin (and so in the transcript's notes). Without: timed, ``seconds``.
        A solve from scratch (no warm start) may take the shipped policy of the same model and
        recipe instead. With ``background`` (the solve runs in that :class:`~dialog.ready.BackgroundSolve`'s
        thread) progress goes to ``background_progress``, every trial is a checkpoint where a cancel
        stops it, and what it would say and record goes to the job instead of the agent.
        """
        from dialog.pomdp import POMDP
        from dialog.pomdp.cache import get_or_solve, policy_path
        from dialog.ready import running_solves

        pomdp = model.pomdp
        if not isinstance(pomdp, POMDP):  # an implicit model (policy: solve on a domain too large for arrays)
            raise AgentError(
                f"the domain's {len(model.requests):,} requests are too many to solve as one POMDP; "
                "use policy: auto or summary (WORKSPACE/agent.yaml, or ccgdialog chat --policy summary)"
            )
        capped: list[str] = []
        report = self._solve_progress if background is None else self._background_progress
        progress = None if report is None else (lambda p: report(label, p))
        if background is not None:
            shown = progress

            def progress(p: Any) -> None:
                background.checkpoint()
                if shown is not None:
                    shown(p)

        def run(pomdp: Any, warm_start: Any = None) -> Any:
            from dialog.pomdp.solver import solve  # imported late: a cached or shipped policy needs no solver (scipy.linalg)

            if iterations is None:
                timed = solve(pomdp, time_limit=seconds, warm_start=warm_start, progress=progress)
                if background is not None:
                    background.checkpoint()
                return timed
            result = solve(pomdp, time_limit=seconds, max_iterations=iterations, warm_start=warm_start, progress=progress)
            if background is not None:
                background.checkpoint()  # cancelled during its last step: nothing goes to the cache
            if result.seconds >= 0.98 * seconds or (result.iterations < iterations and not result.converged):
                capped.append(
                    f"stopped by the {seconds:g} s safety cap after {result.iterations} of {iterations} trials "
                    "(the policy may differ on another machine)"
                )
            return result

        recipe = solve_recipe(iterations, seconds) if warm is None else None
        if recipe is not None:
            (self.recipes if background is None else background.recipes)[pomdp.fingerprint()] = recipe
        shipped = SHIPPED_POLICIES if self._shipped and recipe is not None else None
        if background is None and not policy_path(pomdp, self.workspace).exists():
            # A name learned on this workspace is being solved in the background (another dialog of
            # this process): its policy is likely the one missing here, and it comes sooner than a solve.
            for job in running_solves(self.workspace):
                lent = self._borrow(job, model)
                if lent is not None:
                    return lent
                job.wait(seconds)
        cached = get_or_solve(pomdp, self.workspace, run, warm, shipped=shipped, recipe=recipe)
        origin = cached.origin if not capped else f"{cached.origin}, {capped[0]}"
        if capped:
            if background is None:
                self._say(capped[0])
            else:
                background.notes.append(capped[0])
        return cached.policy, origin

    def _warm_start(self, old: DialogModel, new: DialogModel) -> Any:
        from dialog.pomdp.policy import AlphaVectorPolicy

        policy = self.manager.policy
        if self.policy_kind != "solve" or not isinstance(policy, AlphaVectorPolicy):
            return None
        try:
            from dialog.pomdp.solver import extend_policy
        except ImportError:
            return None
        state_map = [new._state_index.get(r, -1) for r in old.requests] + [new.terminal]
        action_map = [new._action_index.get(a, -1) for a in old.action_info]
        try:
            return extend_policy(policy, state_map, new.pomdp.n_states, action_map, new.pomdp.n_actions)
        except Exception:
            return None


class _WorkerAgent:
    """The little of an :class:`Agent` that :meth:`Agent._solve` reads, for a background solve in a
    worker process (no KB, lexicon or dialog: only the workspace and whether shipped policies count)."""

    _solve = Agent._solve

    def __init__(self, workspace: Path, shipped: bool) -> None:
        self.workspace = workspace
        self._shipped = shipped
        self._solve_progress = None
        self._background_progress = None
        self.recipes: dict[str, str] = {}


def _solve_in_worker(requests: Any, workspace: Path, noise_model: str, shipped: bool, seconds: float, warm: Any,
                     iterations: int | None, knowledge_seconds: float, label: str, checkpoint: Any) -> tuple[Any, str, Any, str]:
    """The background re-solve of :meth:`Agent._ready_policy` in a worker process of
    :func:`dialog.ready.solve_pool`: the models built from ``requests``, the dialog policy
    warm-started from ``warm`` and the knowledge track's, both written to the policy cache.
    ``checkpoint`` is the worker's side of the :class:`~dialog.ready.BackgroundSolve`."""
    own: Any = _WorkerAgent(Path(workspace), shipped)  # Agent._solve reads only what it sets
    own_dialog, own_knowledge, _ = _models(requests, own.workspace, "solve", noise_model)
    policy, origin = own._solve(own_dialog, seconds, warm, iterations, label, background=checkpoint)
    knowledge_policy, knowledge_origin = None, "not solved"
    if knowledge_seconds > 0:
        knowledge_policy, knowledge_origin = own._solve(own_knowledge, knowledge_seconds, None, None,
                                                        "in the background: solving the knowledge-track policy",
                                                        background=checkpoint)
    return policy, origin, knowledge_policy, knowledge_origin
