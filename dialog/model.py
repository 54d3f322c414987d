"""The dialog-track and knowledge-track POMDPs of the paper (section III-A/B), built from requests.

Both tracks are built from whatever requests the KB derives (``request/3``),
with no task names of their own: any number of tasks, with or without an item,
and in the ``recipient`` slot whatever the task goes to, a person or a room
(``<delivery, sandwich, kitchen>``, ``<navigation, -, dave>``).

The **dialog track** has one state per valid request ``<task, item, recipient>``
plus an absorbing terminal state; one wh-question per slot, one confirming
question per slot value and one report per request; observations are the slot
values, ``yes``, ``no`` and ``none``. Questions keep the state, reports go to the
terminal state (reward 0 there for ever).

The **knowledge track** adds, for every known ``(task, item)`` pair, the state
whose recipient is unknown (an item-less task's pair is ``(task, none)``), and
for every known ``(task, recipient)`` pair of a task that carries an item, the
state whose item is unknown (with ``both_unknown``, as in the chat agent, also for every
task that carries an item the state whose item and recipient are both unknown); the
unknown entity is one more value of its slot
(:data:`UNKNOWN`), so the track also has a confirming question and an observation
for it and a report for every state.

All numbers come from :class:`ModelParams` (shipped in
``grammars/default/dialog.yaml``, section ``pomdp``). Matrices are built with
array operations per kind of action, never cell by cell.

>>> from kb import Request
>>> m = build_dialog_model(synthetic_requests(2, 2))
>>> m.pomdp.n_states, m.pomdp.n_actions, m.pomdp.n_observations
(5, 10, 8)
>>> m.pomdp.actions[:3]
('ask-item', 'ask-recipient', 'confirm-item-item1')
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import scipy.sparse as sp

from dialog._yaml import read_workspace_yaml_text, read_yaml
from dialog.pomdp.belief import marginal
from dialog.errors import ModelParamsError
from dialog.pomdp import POMDP, POMDPError
from grammars import domain_file
from kb.request import Request

if TYPE_CHECKING:  # the solver (scipy.sparse.linalg) is imported only by dialog_symmetry
    from dialog.pomdp import PermutationSymmetry

__all__ = [
    "DialogAction",
    "DialogModel",
    "DialogObservation",
    "ImplicitDialogPOMDP",
    "KnowledgeModel",
    "MAX_OBSERVATION_CELLS",
    "ModelParams",
    "SLOTS",
    "SlotNoise",
    "UNKNOWN",
    "build_dialog_model",
    "build_knowledge_model",
    "dialog_symmetry",
    "fitted_noise",
    "load_params",
    "synthetic_requests",
    "transfer_belief",
]

#: The slots of a request, in the order used for actions and observations.
SLOTS: tuple[str, ...] = ("task", "item", "recipient")

#: The value standing for an entity the KB does not know. ASP constants start
#: with a lower-case letter, so it can never be a real entity's identifier.
UNKNOWN = "UNKNOWN"

_NONE_NAME = "NONE"  # the name of an absent slot (the item of a task that carries none) in state names


# --------------------------------------------------------------------------- parameters


@dataclass(frozen=True, slots=True)
class SlotNoise:
    """The wh-answer noise of one slot, estimated from transcripts (``dialog.yaml``'s ``fitted`` section).

    Attributes:
        slot: ``task``, ``item`` or ``recipient``.
        right: P(the answer names the true value | the true entity is known).
        unknown_when_known: P(the answer is an unknown word, ``ẑ`` | the true entity is known): how
            often a known name comes out as a word the robot does not know (a typo nothing corrects).
        unknown_when_unknown: P(``ẑ`` | the true entity is unknown); ``None``: no dialog showed one.

    Whatever is left goes to the slot's other known values, evenly. In the dialog track, which has
    no unknown entity and ignores ``ẑ``, a known value is right with ``right / (1 − unknown_when_known)``.
    """

    slot: str
    right: float
    unknown_when_known: float
    unknown_when_unknown: float | None = None

    def __post_init__(self) -> None:
        if self.slot not in SLOTS:
            raise ModelParamsError(f"fitted noise for an unknown slot {self.slot!r} (known: {', '.join(SLOTS)})")
        for name in ("right", "unknown_when_known", "unknown_when_unknown"):
            value = getattr(self, name)
            if value is not None and not 0.0 <= value <= 1.0:
                raise ModelParamsError(f"fitted {self.slot} {name} must be in [0, 1], found {value}")
        if self.right + self.unknown_when_known > 1.0 + 1e-9:
            raise ModelParamsError(
                f"fitted {self.slot}: right ({self.right}) and unknown_when_known ({self.unknown_when_known}) "
                "add up to more than 1"
            )


@dataclass(frozen=True, slots=True)
class ModelParams:
    """The numbers of both POMDPs; see ``grammars/default/dialog.yaml`` for their meaning.

    Build it with :func:`load_params` (the shipped values, optionally overridden);
    the constructor checks every range.

    Raises:
        ModelParamsError: for a value out of range.
    """

    discount: float
    reward_confirm: float
    reward_wh: float
    reward_correct_report: float
    reward_wrong_report: float
    yes_no_accuracy: float
    wh_accuracy: float
    wh_reference_size: int
    wh_accuracy_decay: float
    wh_accuracy_min: float
    none_when_absent: float
    unknown_accuracy: float | None = None
    wh_accuracy_exponent: float | None = None
    confirm_yes_when_unknown: float | None = None
    slot_noise: tuple[SlotNoise, ...] = ()

    def __post_init__(self) -> None:
        if not 0.0 < self.discount <= 1.0:
            raise ModelParamsError(f"discount must be in (0, 1], found {self.discount}")
        for name in ("yes_no_accuracy", "wh_accuracy", "wh_accuracy_min", "none_when_absent"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ModelParamsError(f"{name} must be a probability in [0, 1], found {value}")
        for name in ("unknown_accuracy", "confirm_yes_when_unknown"):
            value = getattr(self, name)
            if value is not None and not 0.0 <= value <= 1.0:
                raise ModelParamsError(f"{name} must be null or in [0, 1], found {value}")
        if self.wh_accuracy_exponent is not None and not 0.0 <= self.wh_accuracy_exponent <= 10.0:
            raise ModelParamsError(f"wh_accuracy_exponent must be null or in [0, 10], found {self.wh_accuracy_exponent}")
        if self.wh_accuracy_min > self.wh_accuracy:
            raise ModelParamsError(
                f"wh_accuracy_min ({self.wh_accuracy_min}) must not exceed wh_accuracy ({self.wh_accuracy})"
            )
        if self.wh_reference_size < 1:
            raise ModelParamsError(f"wh_reference_size must be at least 1, found {self.wh_reference_size}")
        if self.wh_accuracy_decay < 0:
            raise ModelParamsError(f"wh_accuracy_decay must be non-negative, found {self.wh_accuracy_decay}")
        slots = [n.slot for n in self.slot_noise]
        if len(set(slots)) != len(slots):
            raise ModelParamsError(f"fitted noise given twice for a slot: {', '.join(slots)}")

    def wh_noise(self, slot: str, n_values: int, knowledge: bool, has_unknown: bool) -> tuple[float, float | None, float]:
        """A wh-answer's noise for ``slot`` with ``n_values`` values (the unknown entity counted):
        ``(p, e, u)`` = P(the true value | it is known), P(``ẑ`` | it is known) — ``None`` when the
        unknown entity is just one more wrong value, as in the paper — and P(``ẑ`` | it is unknown).

        Without fitted noise for the slot: ``(p(n), None, unknown_accuracy or p(n))``
        (:meth:`wh_accuracy_for`). With it (:class:`SlotNoise`), in the knowledge track (``knowledge``
        and ``has_unknown``) the fitted numbers as they are; in the dialog track, which hears no
        ``ẑ``, ``right / (1 − unknown_when_known)``.

        >>> fit = load_params({"slot_noise": [{"slot": "recipient", "right": 0.9, "unknown_when_known": 0.02,
        ...                                    "unknown_when_unknown": 0.85}]})
        >>> fit.wh_noise("recipient", 6, True, True), round(fit.wh_noise("recipient", 5, False, False)[0], 4)
        ((0.9, 0.02, 0.85), 0.9184)
        """
        noise = next((x for x in self.slot_noise if x.slot == slot), None)
        if noise is None:
            p = self.wh_accuracy_for(n_values)
            u = self.unknown_accuracy if self.unknown_accuracy is not None else p
            return p, None, u
        if knowledge and has_unknown:
            fitted_u = noise.unknown_when_unknown
            if fitted_u is None:
                fitted_u = self.unknown_accuracy if self.unknown_accuracy is not None else noise.right
            return noise.right, noise.unknown_when_known, fitted_u
        p = noise.right / (1.0 - noise.unknown_when_known) if noise.unknown_when_known < 1.0 else noise.right
        return min(1.0, p), None, p

    def wh_accuracy_for(self, n_values: int) -> float:
        """P(a wh-answer names the true value) for a slot with ``n_values`` values.

        ``p(n) = min(p0, max(p_min, p0 - k * (n - n0)))`` with ``p0 = wh_accuracy``,
        ``n0 = wh_reference_size``, ``k = wh_accuracy_decay``, ``p_min = wh_accuracy_min``;
        with ``wh_accuracy_exponent`` ``e`` set, the authors' public simulator's ``p(n) = 1 / n^e``
        instead (the linear parameters are then unused).

        >>> p = load_params()
        >>> [round(p.wh_accuracy_for(n), 2) for n in (2, 4, 5, 6, 10, 20)]
        [0.8, 0.8, 0.78, 0.76, 0.68, 0.5]
        >>> [round(load_params({"wh_accuracy_exponent": 0.3}).wh_accuracy_for(n), 4) for n in (1, 5, 6)]
        [1.0, 0.617, 0.5842]
        """
        if self.wh_accuracy_exponent is not None:
            return float(max(n_values, 1) ** -self.wh_accuracy_exponent)
        p = self.wh_accuracy - self.wh_accuracy_decay * (n_values - self.wh_reference_size)
        return float(min(self.wh_accuracy, max(self.wh_accuracy_min, p)))

    def to_dict(self) -> dict[str, Any]:
        """The parameters as a plain ``{name: value}`` dict (the ``pomdp`` section of ``dialog.yaml``)."""
        return dataclasses.asdict(self)


_PARAM_FIELDS = {f.name: f for f in dataclasses.fields(ModelParams)}


def _slot_noise(value: Any, origin: str) -> tuple[SlotNoise, ...]:
    if isinstance(value, tuple) and all(isinstance(x, SlotNoise) for x in value):
        return value
    if not isinstance(value, (list, tuple)):
        raise ModelParamsError(f"{origin}: parameter 'slot_noise' must be a list of slots' noise, found {value!r}")
    out = []
    for x in value:
        if isinstance(x, SlotNoise):
            out.append(x)
            continue
        if not isinstance(x, Mapping) or set(x) - {"slot", "right", "unknown_when_known", "unknown_when_unknown"}:
            raise ModelParamsError(f"{origin}: a slot's noise must have slot, right, unknown_when_known "
                                   f"(and unknown_when_unknown), found {x!r}")
        try:
            out.append(SlotNoise(str(x["slot"]), float(x["right"]), float(x["unknown_when_known"]),
                                 None if x.get("unknown_when_unknown") is None else float(x["unknown_when_unknown"])))
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelParamsError(f"{origin}: a slot's noise {x!r}: {exc}") from None
    return tuple(out)


def _coerce(name: str, value: Any, origin: str) -> Any:
    if name == "slot_noise":
        return _slot_noise(value, origin)
    kind = _PARAM_FIELDS[name].type
    if value is None and "None" in str(kind):
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelParamsError(f"{origin}: parameter {name!r} must be a number, found {value!r}")
    if str(kind) == "int":
        if float(value) != int(value):
            raise ModelParamsError(f"{origin}: parameter {name!r} must be an integer, found {value!r}")
        return int(value)
    if not math.isfinite(float(value)):
        raise ModelParamsError(f"{origin}: parameter {name!r} must be finite, found {value!r}")
    return float(value)


def _merge(values: dict[str, Any], section: Mapping[str, Any], origin: str) -> None:
    if not isinstance(section, Mapping):
        raise ModelParamsError(f"{origin}: the pomdp parameters must be a mapping, found {type(section).__name__}")
    for name, value in section.items():
        if name not in _PARAM_FIELDS:
            known = ", ".join(sorted(_PARAM_FIELDS))
            raise ModelParamsError(f"{origin}: unknown parameter {name!r} (known: {known})")
        values[name] = _coerce(name, value, origin)


_SHIPPED = "grammars/default/dialog.yaml"


def _parsed(text: str, origin: str) -> Mapping[str, Any]:
    """A ``dialog.yaml`` read once: its sections (``{}`` for an empty file)."""
    data = read_yaml(text, origin, ModelParamsError)
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise ModelParamsError(f"{origin}: expected a mapping with a 'pomdp' section, found {type(data).__name__}")
    return data


def _yaml_section(data: Mapping[str, Any]) -> Mapping[str, Any]:
    section = data.get("pomdp", {})
    return section if section is not None else {}


def _files(workspace: str | os.PathLike[str] | None) -> list[tuple[Mapping[str, Any], str]]:
    """The parsed shipped ``dialog.yaml`` and, if there is one, the workspace's, in that order."""
    files = [(_parsed(domain_file("dialog.yaml"), _SHIPPED), _SHIPPED)]
    found = _read_workspace_yaml(workspace)
    if found is not None:
        files.append((_parsed(*found), found[1]))
    return files


def _read_workspace_yaml(workspace: str | os.PathLike[str] | None) -> tuple[str, str] | None:
    """``(text, path)`` of ``WORKSPACE/dialog.yaml``, ``None`` when there is none."""
    if workspace is None:
        return None
    path = Path(workspace) / "dialog.yaml"
    if not path.exists():
        return None
    # a directory, an unreadable file, a link out of the workspace, bytes that are not UTF-8: an
    # error, never silently the defaults
    return read_workspace_yaml_text(path, workspace, ModelParamsError), str(path)


def _estimate(section: Any, origin: str, *keys: str) -> float | None:
    node = section
    for key in keys:
        if not isinstance(node, Mapping) or key not in node:
            return None
        node = node[key]
    value = node.get("estimate") if isinstance(node, Mapping) else node
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(float(value)):
        raise ModelParamsError(f"{origin}: fitted {'.'.join(keys)} must have a finite estimate, found {node!r}")
    return float(value)


def fitted_noise(workspace: str | os.PathLike[str] | None = None) -> tuple[dict[str, Any], str] | None:
    """The noise model fitted from transcripts (``ccgdialog model fit``) as parameter overrides, and
    where it came from: the ``fitted`` section of ``WORKSPACE/dialog.yaml`` if it has one, else the
    shipped domain's; ``None`` when neither has one.

    The overrides are ``yes_no_accuracy`` and ``slot_noise`` (one :class:`SlotNoise` per slot with a
    fitted ``known`` condition); a condition the transcripts never showed keeps the formula's value.

    Raises:
        ModelParamsError: a ``fitted`` section that is not the shape ``model fit`` writes.

    >>> overrides, origin = fitted_noise()
    >>> sorted(overrides), origin
    (['slot_noise', 'yes_no_accuracy'], 'grammars/default/dialog.yaml')
    """
    return _fitted(_files(workspace))


def _fitted(files: Sequence[tuple[Mapping[str, Any], str]]) -> tuple[dict[str, Any], str] | None:
    """:func:`fitted_noise` of the parsed files (:func:`_files`): the last one with a fitted section wins."""
    for data, origin in reversed(files):
        section = data.get("fitted")
        if section is None:
            continue
        if not isinstance(section, Mapping) or not isinstance(section.get("slots", {}), Mapping):
            raise ModelParamsError(f"{origin}: the fitted section must be a mapping with 'slots' (see ccgdialog model fit)")
        overrides: dict[str, Any] = {}
        accuracy = _estimate(section, origin, "yes_no_accuracy")
        if accuracy is not None:
            overrides["yes_no_accuracy"] = accuracy
        noise = []
        for slot in SLOTS:
            right = _estimate(section, origin, "slots", slot, "known", "right")
            if right is None:
                continue
            unknown = _estimate(section, origin, "slots", slot, "known", "unknown") or 0.0
            noise.append({"slot": slot, "right": right, "unknown_when_known": unknown,
                          "unknown_when_unknown": _estimate(section, origin, "slots", slot, "unknown", "unknown")})
        overrides["slot_noise"] = noise
        return overrides, origin
    return None


def load_params(
    overrides: Mapping[str, Any] | None = None, *, workspace: str | os.PathLike[str] | None = None,
    fitted: bool = False,
) -> ModelParams:
    """The model parameters: shipped defaults, then ``WORKSPACE/dialog.yaml``, then (with ``fitted``)
    the noise model fitted from transcripts (:func:`fitted_noise`), then ``overrides``.

    Args:
        overrides: ``{parameter: value}`` taking precedence over both files.
        workspace: a workspace directory whose ``dialog.yaml`` (section ``pomdp``), if present,
            overrides the shipped values. ``None``: the shipped values only.
        fitted: use the fitted noise model (the workspace's ``fitted`` section, else the shipped one).

    Raises:
        ModelParamsError: for an unknown parameter name, a wrong type, a value out of range,
            a workspace file that is not valid YAML, or ``fitted`` with no fitted section anywhere.

    >>> load_params({"discount": 0.9}).discount
    0.9
    """
    values: dict[str, Any] = {}
    files = _files(workspace)  # each file read and parsed once, for both sections
    changed_by: list[str] = []
    for data, origin in files:
        _merge(values, _yaml_section(data), origin)
        if origin != _SHIPPED:
            changed_by.append(origin)
    if fitted:
        noise = _fitted(files)
        if noise is None:
            raise ModelParamsError("no fitted noise model: neither the workspace's dialog.yaml nor the shipped one "
                                   "has a 'fitted' section (write one with: ccgdialog model fit --workspace W)")
        _merge(values, noise[0], noise[1])
        changed_by.append(noise[1])
    if overrides:
        _merge(values, overrides, "overrides")
        changed_by.append("overrides")
    missing = sorted(set(_PARAM_FIELDS) - set(values)
                     - {"unknown_accuracy", "wh_accuracy_exponent", "confirm_yes_when_unknown", "slot_noise"})
    if missing:
        raise ModelParamsError(f"missing parameters: {', '.join(missing)}")
    try:
        return ModelParams(**values)
    except ModelParamsError as exc:
        if not changed_by:
            raise
        # say where the out-of-range value came from
        raise ModelParamsError(f"{' or '.join(changed_by)}: {exc}") from None


def _as_params(params: ModelParams | Mapping[str, Any] | None) -> ModelParams:
    if isinstance(params, ModelParams):
        return params
    return load_params(params)


# --------------------------------------------------------------------------- values


@dataclass(frozen=True, slots=True)
class DialogAction:
    """One action of a dialog or knowledge POMDP.

    ``kind`` is ``"ask"`` (a wh-question about ``slot``), ``"confirm"`` (is ``slot`` equal to
    ``value``? ``value`` may be :data:`UNKNOWN`) or ``"report"`` (the robot reports ``request``).
    """

    kind: Literal["ask", "confirm", "report"]
    slot: str | None = None
    value: str | None = None
    request: Request | None = None

    @property
    def name(self) -> str:
        """The action's name in the POMDP (also its Cassandra identifier)."""
        if self.kind == "ask":
            return f"ask-{self.slot}"
        if self.kind == "confirm":
            return f"confirm-{self.slot}-{self.value}"
        assert self.request is not None
        return f"report-{_request_name(self.request)}"


@dataclass(frozen=True, slots=True)
class DialogObservation:
    """One observation: a slot value (``kind="value"``), ``"yes"``, ``"no"`` or ``"none"``."""

    kind: Literal["value", "yes", "no", "none"]
    slot: str | None = None
    value: str | None = None

    @property
    def name(self) -> str:
        """The observation's name in the POMDP (also its Cassandra identifier)."""
        if self.kind == "value":
            return f"{self.slot}-{self.value}"
        return self.kind


def _request_name(request: Request) -> str:
    return "-".join(_NONE_NAME if v is None else v for v in (request.task, request.item, request.recipient))


def _sort_key(request: Request) -> tuple[Any, ...]:
    # Unknown entities sort after the known ones, absent slots before them.
    def part(v: str | None) -> tuple[int, str]:
        return (0, "") if v is None else ((2, "") if v == UNKNOWN else (1, v))

    return (part(request.task), part(request.item), part(request.recipient))


def synthetic_requests(n_items: int, n_recipients: int, tasks: Sequence[str] = ("delivery",)) -> tuple[Request, ...]:
    """Requests of a synthetic domain: every task with every item ``item1..`` and recipient ``person1..``.

    A task named ``guidance`` has no item, so it gives one request per recipient.

    >>> [str(r) for r in synthetic_requests(1, 2, ("delivery", "guidance"))]
    ['<delivery, item1, person1>', '<delivery, item1, person2>', '<guidance, -, person1>', '<guidance, -, person2>']
    """
    if n_items < 0 or n_recipients < 1:
        raise ValueError(f"need n_items >= 0 and n_recipients >= 1, found {n_items} and {n_recipients}")
    items = [f"item{i + 1}" for i in range(n_items)]
    people = [f"person{j + 1}" for j in range(n_recipients)]
    out: list[Request] = []
    for task in tasks:
        if task == "guidance":
            out.extend(Request(task, None, r) for r in people)
        else:
            out.extend(Request(task, i, r) for i in items for r in people)
    return tuple(out)


#: The largest dense observation array (|A| x |S| x |Z| cells, 8 bytes each) a model builder makes.
MAX_OBSERVATION_CELLS = 2**27


def _wh_matrix(params: ModelParams, slot: str, n: int, knowledge: bool, has_unknown: bool, truth: np.ndarray) -> np.ndarray:
    """``O(value | ask slot, s')`` for states whose true values of ``slot`` are ``truth`` (indices, the
    unknown entity last when ``has_unknown``): an array ``(len(truth), n)``, each row summing to one
    (:meth:`ModelParams.wh_noise`; the unknown entity's column gets ``e`` from a known truth when the
    noise is fitted, else what every other wrong value gets)."""
    p, e, u = params.wh_noise(slot, n, knowledge, has_unknown)
    rows = np.arange(truth.size)
    out = np.empty((truth.size, n))
    unknown_truth = (truth == n - 1) if has_unknown else np.zeros(truth.size, dtype=bool)
    if e is None or not has_unknown:
        q = np.where(unknown_truth, u, p) if has_unknown else np.full(truth.size, p)
        out[:] = ((1.0 - q) / (n - 1))[:, None]
        out[rows, truth] = q
        return out
    rest = (1.0 - p - e) / (n - 2) if n > 2 else 0.0
    out[:] = rest
    out[:, n - 1] = e if n > 2 else 1.0 - p
    out[rows, truth] = p
    out[unknown_truth] = (1.0 - u) / (n - 1)
    out[unknown_truth, n - 1] = u
    return out


def _wh_column(params: ModelParams, slot: str, n: int, knowledge: bool, has_unknown: bool, truth: np.ndarray, k: int) -> np.ndarray:
    """Column ``k`` of :func:`_wh_matrix` in ``O(len(truth))``."""
    p, e, u = params.wh_noise(slot, n, knowledge, has_unknown)
    unknown_truth = (truth == n - 1) if has_unknown else np.zeros(truth.size, dtype=bool)
    if e is None or not has_unknown:
        q = np.where(unknown_truth, u, p) if has_unknown else np.full(truth.size, p)
        return np.where(truth == k, q, (1.0 - q) / (n - 1))
    if k == n - 1:
        wrong = e if n > 2 else 1.0 - p
        return np.where(unknown_truth, u, wrong)
    rest = (1.0 - p - e) / (n - 2) if n > 2 else 0.0
    return np.where(unknown_truth, (1.0 - u) / (n - 1), np.where(truth == k, p, rest))


# --------------------------------------------------------------------------- implicit models


class ImplicitDialogPOMDP:
    """A dialog- or knowledge-track POMDP too large for dense arrays, computed from its slots on demand.

    A domain of 50 items x 200 people has 10,000 requests: its dense observation array
    ``|A| x |S| x |Z|`` would hold 2.8e10 cells and its rewards 1e8. Every number of the model
    follows from each state's slot values (:attr:`DialogModel.state_values`) and the parameters,
    so this class gives what belief tracking and the lookahead read, one action at a time and in
    ``O(|S|)``: :meth:`likelihood`, :meth:`observation_block`, :meth:`reward_rows` and the
    transitions (two shared sparse matrices). The numbers are those of the dense model built
    from the same requests (rounded to 12 decimals alike; a test compares every cell). It cannot
    be solved or written to a file: :attr:`observation_probs` and :attr:`rewards` raise
    :class:`~dialog.pomdp.POMDPError`; such a domain is planned by the summary policy
    (:mod:`dialog.summary`).
    """

    def __init__(self, *, states: tuple[str, ...], actions: tuple[str, ...], observations: tuple[str, ...],
                 transitions: tuple[sp.csr_array, ...], discount: float, start: np.ndarray, terminal: int,
                 params: ModelParams, knowledge: bool, asked: Sequence[str], slot_values: Mapping[str, tuple[str, ...]],
                 state_values: Mapping[str, np.ndarray], offset: Mapping[str, int],
                 action_info: Sequence[DialogAction], z_yes: int) -> None:
        self.states, self.actions, self.observations = states, actions, observations
        self.transitions = transitions
        self.discount = discount
        self.start = start
        self.terminal = (terminal,)
        self._term = terminal
        self._params = params
        self._knowledge = knowledge
        self._z_yes, self._z_no, self._z_none = z_yes, z_yes + 1, z_yes + 2
        self._live = np.arange(len(states)) != terminal
        self._n_ask = len(asked)
        self._n_report = sum(1 for a in action_info if a.kind == "report")
        n_conf = len(action_info) - self._n_ask - self._n_report
        self._asked = tuple(asked)
        self._values = {slot: state_values[slot] for slot in asked}
        self._n_values = {slot: len(slot_values[slot]) for slot in asked}
        self._offset = {slot: offset[slot] for slot in asked}
        self._has_unknown = {slot: slot_values[slot][-1] == UNKNOWN for slot in asked}
        # confirm action -> (slot, the confirmed value's index)
        self._confirms = [
            (str(a.slot), slot_values[str(a.slot)].index(str(a.value)))
            for a in action_info[self._n_ask : self._n_ask + n_conf]
        ]
        self._first_report = self._n_ask + n_conf
        self._fingerprint: str | None = None

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def n_actions(self) -> int:
        return len(self.actions)

    @property
    def n_observations(self) -> int:
        return len(self.observations)

    @property
    def observation_probs(self) -> np.ndarray:
        raise POMDPError(
            f"this model ({self.n_states:,} states) is implicit: it has no dense observation array, so it cannot "
            "be solved or written to a file; its dialogs are planned by the summary policy"
        )

    @property
    def rewards(self) -> np.ndarray:
        raise POMDPError(f"this model ({self.n_states:,} states) is implicit: it has no dense reward array")

    # -- the views of dialog.pomdp.POMDP -------------------------------------------

    def _kind(self, action: int) -> str:
        if not 0 <= action < self.n_actions:
            raise POMDPError(f"action index {action} out of range 0..{self.n_actions - 1}")
        if action < self._n_ask:
            return "ask"
        return "confirm" if action < self._first_report else "report"

    def _ask_columns(self, slot: str) -> tuple[np.ndarray, np.ndarray]:
        """The wh-question's observations (the slot's values, then none) and their ``(|S|, n + 1)`` matrix."""
        p0 = self._params
        v = self._values[slot]
        n = self._n_values[slot]
        has = v >= 0
        absent = ~has & self._live
        out = np.zeros((v.size, n + 1))
        out[has, :n] = _wh_matrix(p0, slot, n, self._knowledge, self._has_unknown[slot], v[has])
        out[absent, :n] = (1.0 - p0.none_when_absent) / n
        out[absent, n] = p0.none_when_absent
        out[self._term] = 0.0
        out[self._term, n] = 1.0
        cols = np.append(np.arange(self._offset[slot], self._offset[slot] + n), self._z_none)
        return cols, np.round(out, 12)

    def _ask_column(self, slot: str, k: int | None) -> np.ndarray:
        """One column of :meth:`_ask_columns` (value ``k`` of the slot, ``None`` for none) in ``O(|S|)``."""
        p0 = self._params
        v = self._values[slot]
        n = self._n_values[slot]
        has = v >= 0
        absent = ~has & self._live
        out = np.zeros(v.shape)
        if k is None:
            out[absent] = round(p0.none_when_absent, 12)
            out[self._term] = 1.0
            return out
        out[absent] = round((1.0 - p0.none_when_absent) / n, 12)
        out[has] = np.round(_wh_column(p0, slot, n, self._knowledge, self._has_unknown[slot], v[has], k), 12)
        return out

    def _p_yes(self, action: int) -> np.ndarray:
        slot, wanted = self._confirms[action - self._n_ask]
        v = self._values[slot]
        q = self._params.yes_no_accuracy
        p_yes = np.where(v == wanted, q, 1.0 - q) * self._live
        unknown = self._n_values[slot] - 1
        c = self._params.confirm_yes_when_unknown
        if self._knowledge and c is not None and self._has_unknown[slot] and wanted != unknown:
            p_yes = np.where(v == unknown, c, p_yes) * self._live
        return p_yes

    def observation_block(self, action: int) -> tuple[np.ndarray, np.ndarray]:
        """The observations ``action`` can give and their probabilities, ``(indices, matrix (|S|, k))``:
        a wh-question's slot values and none, a confirmation's yes, no and none, a report's none."""
        kind = self._kind(action)
        if kind == "ask":
            return self._ask_columns(self._asked[action])
        if kind == "confirm":
            p_yes = self._p_yes(action)
            block = np.stack([p_yes, (1.0 - p_yes) * self._live, (~self._live).astype(np.float64)], axis=1)
            return np.array([self._z_yes, self._z_no, self._z_none]), np.round(block, 12)
        return np.array([self._z_none]), np.ones((self.n_states, 1))

    def observation_row(self, action: int, state: int) -> tuple[np.ndarray, np.ndarray]:
        """``O(· | a, s')`` at one state: the indices and probabilities of :meth:`observation_block`'s row
        ``state``, without the block (``O(values)`` for a wh-question)."""
        kind = self._kind(action)
        if not 0 <= state < self.n_states:
            raise POMDPError(f"state index {state} out of range 0..{self.n_states - 1}")
        if kind == "confirm":
            p_yes = float(self._p_yes(action)[state])
            live = state != self._term
            row = np.round([p_yes, (1.0 - p_yes) * live, float(not live)], 12)
            return np.array([self._z_yes, self._z_no, self._z_none]), row
        if kind == "report":
            return np.array([self._z_none]), np.ones(1)
        slot = self._asked[action]
        p0 = self._params
        n = self._n_values[slot]
        value = int(self._values[slot][state])
        cols = np.append(np.arange(self._offset[slot], self._offset[slot] + n), self._z_none)
        row = np.zeros(n + 1)
        if state == self._term:
            row[n] = 1.0
        elif value >= 0:
            row[:n] = _wh_matrix(p0, slot, n, self._knowledge, self._has_unknown[slot], np.array([value]))[0]
        else:
            row[:n] = (1.0 - p0.none_when_absent) / n
            row[n] = p0.none_when_absent
        return cols, np.round(row, 12)

    def likelihood(self, action: int, observation: int) -> np.ndarray:
        """``O(z | a, s')`` for every state ``s'``: array ``(|S|,)``, in ``O(|S|)``."""
        if not 0 <= observation < self.n_observations:
            raise POMDPError(f"observation index {observation} out of range 0..{self.n_observations - 1}")
        kind = self._kind(action)
        if kind == "confirm":
            p_yes = self._p_yes(action)
            if observation == self._z_yes:
                return np.round(p_yes, 12)
            if observation == self._z_no:
                return np.round((1.0 - p_yes) * self._live, 12)
        if kind == "ask":
            slot = self._asked[action]
            off, n = self._offset[slot], self._n_values[slot]
            if off <= observation < off + n or observation == self._z_none:
                return self._ask_column(slot, None if observation == self._z_none else observation - off)
        if observation == self._z_none:
            return (~self._live).astype(np.float64) if kind != "report" else np.ones(self.n_states)
        return np.zeros(self.n_states)

    def reward_rows(self, actions: np.ndarray | list[int]) -> np.ndarray:
        """``R(a, s)`` for the given actions: array ``(len(actions), |S|)``."""
        p = self._params
        actions = [int(a) for a in np.asarray(actions, dtype=np.int64).ravel()]
        out = np.zeros((len(actions), self.n_states))
        for row, a in enumerate(actions):
            kind = self._kind(a)
            if kind == "ask":
                out[row] = p.reward_wh
            elif kind == "confirm":
                out[row] = p.reward_confirm
            else:
                out[row] = p.reward_wrong_report
                out[row, a - self._first_report] = p.reward_correct_report
            out[row, self._term] = 0.0
        return out


# --------------------------------------------------------------------------- models


@dataclass(frozen=True, eq=False, slots=True)
class DialogModel:
    """A dialog-track POMDP together with what each index means.

    Attributes:
        pomdp: the POMDP (an :class:`ImplicitDialogPOMDP` for a domain too large for dense arrays); states
            ``0 .. len(requests)-1`` are ``requests``, the last state is the terminal.
        params: the parameters it was built with.
        requests: the request of each non-terminal state, in state order (sorted, duplicates removed).
        slot_values: for each slot present in some state, its values in observation order
            (the knowledge track ends the item and recipient lists with :data:`UNKNOWN`).
        state_values: for each slot of ``slot_values``, an int array ``(|S|,)``: the index in
            ``slot_values[slot]`` of the state's value, ``-1`` where the slot is absent and for the terminal.
        action_info, observation_info: the :class:`DialogAction` / :class:`DialogObservation` of each index.
        terminal: the terminal state's index.
    """

    pomdp: POMDP | ImplicitDialogPOMDP
    params: ModelParams
    requests: tuple[Request, ...]
    slot_values: Mapping[str, tuple[str, ...]]
    state_values: Mapping[str, np.ndarray]
    action_info: tuple[DialogAction, ...]
    observation_info: tuple[DialogObservation, ...]
    terminal: int
    _state_index: dict[Request, int] = field(repr=False)
    _action_index: dict[DialogAction, int] = field(repr=False)
    _observation_index: dict[DialogObservation, int] = field(repr=False)

    track = "dialog"

    # -- lookups -------------------------------------------------------------

    def state_index(self, request: Request) -> int:
        """The state of ``request``. Raises ``KeyError`` if the model has no such state."""
        return self._state_index[request]

    def request_of(self, state: int) -> Request | None:
        """The request of state ``state``, ``None`` for the terminal state."""
        return None if state == self.terminal else self.requests[state]

    def action_index(self, action: DialogAction) -> int:
        """The index of ``action``. Raises ``KeyError`` if the model has no such action."""
        return self._action_index[action]

    def ask(self, slot: str) -> int | None:
        """The wh-question about ``slot``, or ``None`` if the model asks no such question."""
        return self._action_index.get(DialogAction("ask", slot))

    def confirm(self, slot: str, value: str) -> int:
        """The confirming question "is ``slot`` ``value``?" (``value`` may be :data:`UNKNOWN`)."""
        return self._action_index[DialogAction("confirm", slot, value)]

    def report(self, request: Request) -> int:
        """The action reporting ``request``."""
        return self._action_index[DialogAction("report", request=request)]

    def observation_index(self, observation: DialogObservation) -> int:
        """The index of ``observation``. Raises ``KeyError`` if the model has no such observation."""
        return self._observation_index[observation]

    def value_observation(self, slot: str, value: str) -> int:
        """The observation "the answer names ``value`` for ``slot``"."""
        return self._observation_index[DialogObservation("value", slot, value)]

    @property
    def yes(self) -> int:
        """The index of the ``yes`` observation."""
        return self._observation_index[DialogObservation("yes")]

    @property
    def no(self) -> int:
        """The index of the ``no`` observation."""
        return self._observation_index[DialogObservation("no")]

    @property
    def none(self) -> int:
        """The index of the ``none`` observation (nothing applicable heard; also after a report)."""
        return self._observation_index[DialogObservation("none")]

    def actions_of_kind(self, kind: str) -> np.ndarray:
        """The indices of the actions of ``kind`` (``"ask"``, ``"confirm"`` or ``"report"``)."""
        return np.array([i for i, a in enumerate(self.action_info) if a.kind == kind], dtype=np.int64)

    def report_state(self, action: int) -> int | None:
        """The state a report action names (``None`` for questions)."""
        info = self.action_info[action]
        return None if info.request is None else self._state_index[info.request]

    # -- beliefs ---------------------------------------------------------------

    def uniform_belief(self) -> np.ndarray:
        """The uniform belief over the non-terminal states (the paper's initial belief)."""
        return self.pomdp.start.copy()

    def marginal(self, belief: np.ndarray, slot: str) -> dict[str, float]:
        """``{value: P(slot = value)}`` under ``belief`` (absent slot and terminal mass left out)."""
        values = self.slot_values[slot]
        probs = marginal(belief, self.state_values[slot], len(values))
        return {v: float(p) for v, p in zip(values, probs)}


@dataclass(frozen=True, eq=False, slots=True)
class KnowledgeModel(DialogModel):
    """The knowledge-track POMDP (S+, A+, Z+) with the indices of its unknown-entity states.

    Attributes (besides :class:`DialogModel`'s):
        unknown_item_states, unknown_recipient_states: int arrays of the states whose item /
            recipient is :data:`UNKNOWN`.
        dialog_state_of: int array ``(|S+|,)``; for each state the index of the same request in the
            dialog model built from the same requests with the same parameters (the terminal maps
            to its terminal), ``-1`` for the unknown-entity states.
    """

    unknown_item_states: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    unknown_recipient_states: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    dialog_state_of: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    track = "knowledge"

    def unknown_item_marginal(self, belief: np.ndarray) -> float:
        """``P(item is unknown)`` under ``belief`` (the paper's sum over ``s^I = ŝ^I``)."""
        return float(np.sum(belief[self.unknown_item_states]))

    def unknown_recipient_marginal(self, belief: np.ndarray) -> float:
        """``P(recipient is unknown)`` under ``belief`` (the paper's sum over ``s^R = ŝ^R``)."""
        return float(np.sum(belief[self.unknown_recipient_states]))


# --------------------------------------------------------------------------- construction


def _canonical(requests: Iterable[Request]) -> tuple[Request, ...]:
    unique = set()
    for r in requests:
        if not isinstance(r, Request):
            raise TypeError(f"expected kb.Request values, found {type(r).__name__}")
        unique.add(r)
    if not unique:
        raise ValueError("a dialog model needs at least one request")
    return tuple(sorted(unique, key=_sort_key))


def _build(requests: tuple[Request, ...], params: ModelParams, knowledge: bool, implicit: bool | None = None) -> dict[str, Any]:
    n_req = len(requests)
    n_s = n_req + 1
    term = n_req

    # Slot values (sorted; UNKNOWN last) and each state's value index per slot.
    slot_values: dict[str, tuple[str, ...]] = {}
    state_values: dict[str, np.ndarray] = {}
    for slot in SLOTS:
        raw = [getattr(r, slot) for r in requests]
        present = sorted({v for v in raw if v is not None and v != UNKNOWN})
        if any(v == UNKNOWN for v in raw):
            present.append(UNKNOWN)
        if not present:
            continue
        index = {v: i for i, v in enumerate(present)}
        values = np.full(n_s, -1, dtype=np.int64)
        values[:n_req] = [index.get(v, -1) if v is not None else -1 for v in raw]
        slot_values[slot] = tuple(present)
        state_values[slot] = values

    # Actions: asks, confirms (slots with at least two values), reports.
    asked = [s for s in SLOTS if s in slot_values and len(slot_values[s]) >= 2]
    action_info: list[DialogAction] = [DialogAction("ask", s) for s in asked]
    action_info += [DialogAction("confirm", s, v) for s in asked for v in slot_values[s]]
    action_info += [DialogAction("report", request=r) for r in requests]
    n_ask = len(asked)
    n_conf = len(action_info) - n_ask - n_req
    n_a = len(action_info)

    # Observations: every slot value, then yes, no, none.
    observation_info: list[DialogObservation] = []
    offset: dict[str, int] = {}
    for s in SLOTS:
        if s in slot_values:
            offset[s] = len(observation_info)
            observation_info += [DialogObservation("value", s, v) for v in slot_values[s]]
    z_yes = len(observation_info)
    observation_info += [DialogObservation("yes"), DialogObservation("no"), DialogObservation("none")]
    z_no, z_none = z_yes + 1, z_yes + 2
    n_z = len(observation_info)

    # Transitions: questions keep the state, reports (and the terminal) go to the terminal.
    stay = sp.csr_array(sp.eye(n_s, format="csr"))
    to_term = sp.csr_array((np.ones(n_s), (np.arange(n_s), np.full(n_s, term))), shape=(n_s, n_s))
    transitions = (stay,) * (n_ask + n_conf) + (to_term,) * n_req

    cells = n_a * n_s * n_z
    if implicit is None:
        implicit = cells > MAX_OBSERVATION_CELLS
    if cells > MAX_OBSERVATION_CELLS and not implicit:
        # POMDP.observation_probs is dense (A, S', Z): refuse before numpy fails deep inside
        raise ValueError(
            f"the model is too large: its observation array would have |A| {n_a} x |S| {n_s} x |Z| {n_z} = "
            f"{cells:,} cells ({cells * 8 / 2**30:.1f} GiB); at most {MAX_OBSERVATION_CELLS:,} are built"
        )
    states = tuple(_request_name(r) for r in requests) + ("TERMINAL",)
    start = np.where(np.arange(n_s) != term, 1.0 / n_req, 0.0)
    indices = dict(
        params=params,
        requests=requests,
        slot_values=slot_values,
        state_values=state_values,
        action_info=tuple(action_info),
        observation_info=tuple(observation_info),
        terminal=term,
        _state_index={r: i for i, r in enumerate(requests)},
        _action_index={a: i for i, a in enumerate(action_info)},
        _observation_index={o: i for i, o in enumerate(observation_info)},
    )
    if implicit:
        pomdp: POMDP | ImplicitDialogPOMDP = ImplicitDialogPOMDP(
            states=states, actions=tuple(a.name for a in action_info), observations=tuple(o.name for o in observation_info),
            transitions=transitions, discount=params.discount, start=start, terminal=term, params=params,
            knowledge=knowledge, asked=asked, slot_values=slot_values, state_values=state_values, offset=offset,
            action_info=action_info, z_yes=z_yes,
        )
        return dict(pomdp=pomdp, **indices)
    obs = np.zeros((n_a, n_s, n_z))
    live = np.arange(n_s) != term

    # Wh-questions: the true value with p(n), another value of the slot otherwise; "none" mostly
    # when the slot is absent from the true request.
    for a, slot in enumerate(asked):
        v = state_values[slot]
        n = len(slot_values[slot])
        off = offset[slot]
        has = np.flatnonzero(v >= 0)
        absent = np.flatnonzero((v < 0) & live)
        obs[a, has, off : off + n] = _wh_matrix(params, slot, n, knowledge, slot_values[slot][-1] == UNKNOWN, v[has])
        obs[a, absent, off : off + n] = (1.0 - params.none_when_absent) / n
        obs[a, absent, z_none] = params.none_when_absent

    # Confirming questions: yes/no right with yes_no_accuracy, all confirms in one array operation.
    if n_conf:
        conf = action_info[n_ask : n_ask + n_conf]
        slot_row = {s: i for i, s in enumerate(asked)}
        table = np.stack([state_values[s] for s in asked])  # (slots asked, |S|)
        rows = np.array([slot_row[c.slot] for c in conf])  # type: ignore[index]
        wanted = np.array([slot_values[c.slot].index(c.value) for c in conf])  # type: ignore[index, arg-type]
        match = table[rows] == wanted[:, None]  # (confirms, |S|)
        q = params.yes_no_accuracy
        p_yes = np.where(match, q, 1.0 - q) * live
        if knowledge and params.confirm_yes_when_unknown is not None:
            # Confirming a known value while the true entity is the unknown one (the authors' public
            # simulator: never a yes, so every "no" to a known value moves b+ towards the unknown).
            slots = [str(c.slot) for c in conf]
            unknown_there: np.ndarray = np.stack([state_values[s] == len(slot_values[s]) - 1 for s in slots])
            asks_known = np.array([slot_values[s][-1] == UNKNOWN and c.value != UNKNOWN for s, c in zip(slots, conf)])
            unknown_there &= asks_known[:, None]
            p_yes = np.where(unknown_there, params.confirm_yes_when_unknown, p_yes) * live
        obs[n_ask : n_ask + n_conf, :, z_yes] = p_yes
        obs[n_ask : n_ask + n_conf, :, z_no] = (1.0 - p_yes) * live
    # After a report (and in the terminal) nothing applicable is heard.
    obs[:, term, :] = 0.0
    obs[:, term, z_none] = 1.0
    obs[n_ask + n_conf :, :, z_none] = 1.0
    # 1 - 0.8 is 0.19999999999999996 in binary; rounding keeps files and printouts readable
    # (each row still sums to one within 1e-11).
    obs = np.round(obs, 12)

    rewards = np.zeros((n_a, n_s))
    rewards[:n_ask] = params.reward_wh
    rewards[n_ask : n_ask + n_conf] = params.reward_confirm
    rewards[n_ask + n_conf :, :] = params.reward_wrong_report
    rewards[n_ask + n_conf + np.arange(n_req), np.arange(n_req)] = params.reward_correct_report
    rewards[:, term] = 0.0

    pomdp = POMDP(
        states=states,
        actions=tuple(a.name for a in action_info),
        observations=tuple(o.name for o in observation_info),
        transitions=transitions,
        observation_probs=obs,
        rewards=rewards,
        discount=params.discount,
        start=start,
        terminal=(term,),
    )
    return dict(pomdp=pomdp, **indices)


def build_dialog_model(
    requests: Iterable[Request], params: ModelParams | Mapping[str, Any] | None = None, *, implicit: bool | None = None
) -> DialogModel:
    """The dialog-track POMDP (paper section III-A) over ``requests``.

    Args:
        requests: the valid requests (e.g. ``KnowledgeBase.requests()``); order and duplicates
            do not matter, states are sorted.
        params: a :class:`ModelParams`, a dict of overrides of the shipped parameters, or
            ``None`` for the shipped ones.
        implicit: ``True`` builds an :class:`ImplicitDialogPOMDP` (no dense arrays; belief tracking
            only, for the summary policy), ``False`` the dense POMDP, ``None`` the dense one unless
            its observation array would exceed :data:`MAX_OBSERVATION_CELLS`.

    Raises:
        ValueError: for no requests, or a dense model too large to build; ModelParamsError for bad parameters.
    """
    known = tuple(r for r in _canonical(requests) if UNKNOWN not in (r.item, r.recipient))
    if not known:
        raise ValueError("a dialog model needs at least one request without unknown entities")
    return DialogModel(**_build(known, _as_params(params), knowledge=False, implicit=implicit))


def build_knowledge_model(
    requests: Iterable[Request], params: ModelParams | Mapping[str, Any] | None = None, *, both_unknown: bool = False,
    implicit: bool | None = None,
) -> KnowledgeModel:
    """The knowledge-track POMDP (paper section III-B) over ``requests`` and their unknown-entity variants.

    S+ = the requests, ``(task, item, UNKNOWN)`` for every known ``(task, item)`` pair of a request
    that has a recipient (the item may be absent: navigation to an unknown person), and
    ``(task, UNKNOWN, recipient)`` for every known ``(task, recipient)`` pair of a request that has
    an item (the recipient may be a room: an unknown item for the kitchen),
    with ``both_unknown`` also ``(task, UNKNOWN, UNKNOWN)`` for every task whose requests carry an
    item and a recipient (both unknown at once: "bring a latte to priya" with neither known; the
    chat agent's track; the paper's S+ has none, so experiments keep it off), plus the terminal
    state. A both-unknown state counts in both unknown marginals. Arguments (``implicit`` too) and
    errors as :func:`build_dialog_model`.
    """
    known = tuple(r for r in _canonical(requests) if UNKNOWN not in (r.item, r.recipient))
    if not known:
        raise ValueError("a knowledge model needs at least one request without unknown entities")
    extra = {Request(r.task, r.item, UNKNOWN) for r in known if r.recipient is not None}
    extra |= {Request(r.task, UNKNOWN, r.recipient) for r in known if r.item is not None}
    # Both unknown at once ("bring a latte to priya" with neither known): one state per task
    # that carries an item and has a recipient.
    if both_unknown:
        extra |= {Request(r.task, UNKNOWN, UNKNOWN) for r in known if r.item is not None and r.recipient is not None}
    states = tuple(sorted(set(known) | extra, key=_sort_key))
    parts = _build(states, _as_params(params), knowledge=True, implicit=implicit)
    reqs = parts["requests"]
    item_unknown = np.array([r.item == UNKNOWN for r in reqs] + [False])
    recipient_unknown = np.array([r.recipient == UNKNOWN for r in reqs] + [False])
    # The dialog model sorts the same known requests the same way, so known states keep their rank.
    dialog_of = np.full(len(reqs) + 1, -1, dtype=np.int64)
    known_mask = ~(item_unknown | recipient_unknown)
    known_mask[-1] = False
    dialog_of[np.flatnonzero(known_mask)] = np.arange(int(known_mask.sum()))
    dialog_of[-1] = int(known_mask.sum())
    return KnowledgeModel(
        **parts,
        unknown_item_states=np.flatnonzero(item_unknown),
        unknown_recipient_states=np.flatnonzero(recipient_unknown),
        dialog_state_of=dialog_of,
    )


def transfer_belief(
    belief: np.ndarray,
    source: DialogModel,
    target: DialogModel,
    *,
    new_item: str | None = None,
    new_recipient: str | None = None,
) -> np.ndarray:
    """Map ``belief`` over ``source``'s states onto ``target``'s states, by request.

    Used after an augmentation: ``b := b+`` mapped onto the new dialog state space. A source
    state whose unknown item (recipient) is named by ``new_item`` (``new_recipient``) becomes that
    request; requests the target lacks (e.g. the other unknown slot) lose their mass, and the
    result is renormalised. The terminal's mass is dropped too. If nothing is left, the target's
    uniform belief is returned.

    >>> k = build_knowledge_model(synthetic_requests(1, 1))
    >>> d = build_dialog_model(synthetic_requests(1, 2))
    >>> b = np.zeros(k.pomdp.n_states); b[k.unknown_recipient_states] = 1.0
    >>> transfer_belief(b, k, d, new_recipient="person2").tolist()
    [0.0, 1.0, 0.0]
    """
    if belief.shape != (source.pomdp.n_states,):
        raise ValueError(f"belief has shape {belief.shape}, the source model has {source.pomdp.n_states} states")
    out = np.zeros(target.pomdp.n_states)
    for s, request in enumerate(source.requests):
        if belief[s] == 0.0:
            continue
        item = new_item if (request.item == UNKNOWN and new_item is not None) else request.item
        recipient = new_recipient if (request.recipient == UNKNOWN and new_recipient is not None) else request.recipient
        t = target._state_index.get(Request(request.task, item, recipient))
        if t is not None:
            out[t] += belief[s]
    total = out.sum()
    if total <= 0.0:
        return target.uniform_belief()
    return out / total


def dialog_symmetry(model: DialogModel | KnowledgeModel) -> PermutationSymmetry | None:
    """The renaming symmetry of a dialog or knowledge model's items and recipients, if exact.

    Same as :func:`dialog.pomdp.detect_symmetry` on ``model.pomdp`` (the model's names carry the slots).
    """
    from dialog.pomdp.solver import detect_symmetry

    if not isinstance(model.pomdp, POMDP):
        return None  # an implicit model is never solved, so it needs no symmetry
    return detect_symmetry(model.pomdp)
