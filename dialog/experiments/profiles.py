"""Experiment profiles: the model, the belief-update rules and the turn cap every agent of a run shares.

Within one run every agent has the same POMDPs, the same policies and the same rules
for updating ``b`` and ``b+``; only the augmentation trigger differs
(:mod:`dialog.experiments.agents`). A profile fixes those shared parts:

``paper``
    The authors' own experiment code (the simulation behind the paper's section IV,
    :mod:`dialog.experiments.authors`) with our solver in place of their SARSOP policies:
    rewards ±40 for a report, -1.5 for a wh-question and -1 for a confirming one, discount
    0.999, a wh-answer right with ``1 / n^0.3`` for a slot of ``n`` values (wrong answers spread
    evenly), a yes/no right with 0.8 and a yes with 0.2 to "is it X?" for a known ``X`` when the
    entity is the unknown one (their knowledge-track model is the ordinary model of one more item
    and recipient), S+ with the both-unknown state, a 50-turn cap; their dialog cycle
    (``cycle="authors"``): ``τ_b = 1/(1+e^n) + 1/n`` (1 − the printed formula), ``h`` quadratic
    in ``|I|·|R|``, the EF count of sign changes (``sign(0) = +1``) before the trigger, the
    trigger asked after a question is chosen, adding the item and the recipient at once.
``paper-printed``
    The paper's Algorithm 1 as printed, on the authors' public simulator's model: rewards ±100,
    a known value never confirmed when the entity is unknown, ``b+`` updated only after
    confirming questions, ``τ_b`` and ``Δ`` by the printed formulas of ``|KB|``, ``h`` by the
    authors' linear fit, the trigger first in every iteration, one kind added after a naming turn.
``tuned``
    Ours (the shipped ``dialog.yaml``): reports ±30, discount 0.99, wh-answers right
    with 0.8 falling 0.02 per value past 4, a 30-turn cap; ``b+`` also updated after
    wh-answers and full requests, ``τ_b = 0.8`` at every size, ``h = 0.5`` nats, and the trigger
    is asked once more before a report (``report_check``: when ``b+`` gives the request less than
    one half, :func:`dialog.manager.report_test`, the dual track asks that slot once more, and adds
    the entity if ``b+`` still doubts at the next report); after a name is learned both beliefs
    are rebuilt from the dialog's evidence (``augment_belief="evidence"``, as in chat, so the other
    slot's unknown word still counts); the dual track's EF test adds only a kind whose unknown
    marginal under ``b+`` is at least 0.1 (``ef_gate``).
``fitted``
    ``tuned`` with the observation noise fitted from transcripts instead of guessed
    (:func:`dialog.model.fitted_noise`: the shipped domain's ``fitted`` section, written by
    ``ccgdialog model fit``): per slot how often an answer names the true value, and how often
    an unknown word comes for a known and for an unknown entity; the fitted yes/no accuracy.

:func:`differences` lists every parameter in which a profile departs from ``paper``,
for the summary's table.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from dialog.manager import ManagerParams
from dialog.model import ModelParams, load_params

__all__ = ["PROFILES", "Difference", "Profile", "differences", "get_profile"]


@dataclass(frozen=True, slots=True)
class Profile:
    """What every agent of a run shares.

    Attributes:
        name: ``paper`` or ``tuned`` (or a name of your own).
        description: one line for the summary.
        model: overrides of the shipped POMDP parameters (``dialog.yaml``'s ``pomdp`` section).
        manager: the manager's parameters: belief-update rules and thresholds (the turn cap is
            the experiment's).
        max_turns: the turn cap; a dialog reaching it costs the wrong-report penalty.
        fitted: the observation noise is the fitted one (:func:`dialog.model.fitted_noise`), with
            ``model`` on top.
        cycle: ``"algorithm1"``: the dialog loop of :func:`dialog.experiments.runner.run_trial` over
            :meth:`dialog.manager.DialogManager.decide`; ``"authors"``: the authors' experiment
            code's cycle (:func:`dialog.experiments.authors.run_authors_trial`).
    """

    name: str
    description: str
    model: tuple[tuple[str, Any], ...]
    manager: ManagerParams
    max_turns: int
    fitted: bool = False
    cycle: str = "algorithm1"

    def __post_init__(self) -> None:
        if self.cycle not in ("algorithm1", "authors"):
            raise ValueError(f"profile {self.name}: cycle must be 'algorithm1' or 'authors', found {self.cycle!r}")

    def model_params(self, overrides: Mapping[str, Any] | None = None) -> ModelParams:
        """The profile's POMDP parameters, with ``overrides`` on top."""
        return load_params({**dict(self.model), **dict(overrides or {})}, fitted=self.fitted)


#: The authors' experiment code's POMDP numbers (the generator writes every model, the knowledge
#: track's too, as an ordinary model: ±40, and a wrong "is it X?" is a yes with 0.2 whatever the truth).
_AUTHORS_MODEL: tuple[tuple[str, Any], ...] = (
    ("discount", 0.999),
    ("reward_confirm", -1.0),
    ("reward_wh", -1.5),
    ("reward_correct_report", 40.0),
    ("reward_wrong_report", -40.0),
    ("yes_no_accuracy", 0.8),
    ("wh_accuracy_exponent", 0.3),
    ("confirm_yes_when_unknown", 0.2),
)

#: The authors' public simulator's POMDP numbers (its generator and simulator scripts on a later branch).
_PAPER_MODEL: tuple[tuple[str, Any], ...] = (
    ("discount", 0.999),
    ("reward_confirm", -1.0),
    ("reward_wh", -1.5),
    ("reward_correct_report", 100.0),
    ("reward_wrong_report", -100.0),
    ("yes_no_accuracy", 0.8),
    ("wh_accuracy_exponent", 0.3),
    ("confirm_yes_when_unknown", 0.0),
)

#: The manager of ``tuned`` and ``fitted``: b+ hears wh-answers and full requests, beliefs are rebuilt
#: from the dialog's evidence after a name is learned (the other slot's unknown word still speaks for
#: b+), the report check asks the doubted slot again before it adds, and the dual track's EF test adds
#: only what b+ gives at least 0.1.
_OURS = ManagerParams(update_plus_on_wh=True, tau_b=0.8, entropy_threshold=0.5, report_check=True,
                      augment_belief="evidence", report_doubt="ask", ef_gate=0.1)

PROFILES: dict[str, Profile] = {
    "paper": Profile(
        "paper",
        "the authors' experiment code: their model (+-40), thresholds (tau_b = 1 - the printed formula, h quadratic "
        "in |I|*|R|), EF count and dialog cycle (item and recipient added at once), with our solver's policies",
        _AUTHORS_MODEL,
        ManagerParams(),
        50,
        cycle="authors",
    ),
    "paper-printed": Profile(
        "paper-printed",
        "the paper's Algorithm 1 as printed (tau_b by the printed formula) on its authors' public simulator's model",
        _PAPER_MODEL,
        ManagerParams(),
        50,
    ),
    "tuned": Profile(
        "tuned",
        "ours: the shipped model, b+ updated on every answer, tau_b 0.8, h 0.5, the report check, EF gated by b+",
        (),
        _OURS,
        30,
    ),
    "fitted": Profile(
        "fitted",
        "tuned, with the observation noise fitted from transcripts (ccgdialog model fit)",
        (),
        _OURS,
        30,
        fitted=True,
    ),
}


def get_profile(name: str | Profile) -> Profile:
    """The profile ``name`` (a :class:`Profile` is returned as it is).

    Raises:
        KeyError: for an unknown name, with the known ones.
    """
    if isinstance(name, Profile):
        return name
    try:
        return PROFILES[name]
    except KeyError:
        raise KeyError(f"unknown profile {name!r} (known: {', '.join(sorted(PROFILES))})") from None


@dataclass(frozen=True, slots=True)
class Difference:
    """One parameter in which a profile departs from the paper's setting."""

    parameter: str
    paper: str
    value: str


def _show(value: Any) -> str:
    if value is None or value == ():
        return "–"
    if isinstance(value, (list, tuple)) and all(isinstance(x, Mapping) and "slot" in x for x in value):
        # fitted slot noise: right / unknown word when known / unknown word when unknown, per slot
        return "; ".join(f"{x['slot']} {x['right']:.3g}/{x['unknown_when_known']:.3g}/"
                         f"{'–' if x['unknown_when_unknown'] is None else format(x['unknown_when_unknown'], '.3g')}"
                         for x in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def differences(profile: str | Profile, model_overrides: Mapping[str, Any] | None = None,
                max_turns: int | None = None) -> tuple[Difference, ...]:
    """Every model, manager and run parameter in which ``profile`` (with the overrides) differs from ``paper``.

    The paper's ``τ_b``, ``Δ`` and ``h`` are formulas of the domain: a fixed value shows as a
    difference against "formula of |KB|". The dialog cycle (``paper``: the authors', with their
    formulas of ``τ_b`` and ``h``; the others: Algorithm 1 with the printed ones) shows as ``cycle``.

    >>> [d.parameter for d in differences("paper")]
    []
    >>> ("tau_b", "formula of |KB|", "0.8") in [(d.parameter, d.paper, d.value) for d in differences("tuned")]
    True
    """
    mine = get_profile(profile)
    paper = PROFILES["paper"]
    out: list[Difference] = []
    a = dataclasses.asdict(paper.model_params())
    b = dataclasses.asdict(mine.model_params(model_overrides))
    for name in a:
        if a[name] != b[name]:
            out.append(Difference(name, _show(a[name]), _show(b[name])))
    formulas = {"tau_b": "formula of |KB|", "ef_threshold": "formula of |KB|", "entropy_threshold": "formula of |items|",
                "kb_size": "|S| of the dialog model"}
    pa, pb = dataclasses.asdict(paper.manager), dataclasses.asdict(mine.manager)
    for name in pa:
        if name == "max_turns" or pa[name] == pb[name]:
            continue
        shown = formulas.get(name) if pa[name] is None else _show(pa[name])
        out.append(Difference(name, shown or "–", _show(pb[name])))
    turns = mine.max_turns if max_turns is None else max_turns
    if turns != paper.max_turns:
        out.append(Difference("max_turns", str(paper.max_turns), str(turns)))
    if mine.cycle != paper.cycle:
        out.append(Difference("cycle", paper.cycle, mine.cycle))
    return tuple(out)
