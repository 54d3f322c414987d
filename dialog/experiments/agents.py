"""The agent variants of the experiments, behind one interface: a name, a trigger and parameters.

Every variant runs the same :class:`~dialog.manager.DialogManager` (Algorithm 1) with
the same models, policies and belief-update rules — those of the run's profile
(:mod:`dialog.experiments.profiles`: ``paper`` or ``tuned``); what differs is *when it
adds an entity to the KB*, the augmentation trigger:

=================  ==========================================================================
``dual-track``     the paper's dual test: the unknown marginal of ``b+`` above ``τ_b``, else
                   the EF count above ``Δ``.
``baseline-1``     Baseline I: only the marginal test (``τ_b``).
``baseline-2``     Baseline II: only the EF test (``Δ``).
``static``         a static KB: never augments.
``fixed-8``        augments once, at turn N = 8 (the paper's MTurk baseline), adding the kind
                   whose unknown marginal under ``b+`` is larger (recipient on a tie).
=================  ==========================================================================

Add your own with :func:`register_agent`::

    register_agent(AgentSpec("eager", "augments at turn 2", lambda: fixed_turns(2)))
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

from dialog.experiments.profiles import PROFILES
from dialog.manager import (
    Augment,
    AugmentationTrigger,
    ManagerParams,
    TriggerState,
    dual_track,
    ef_test,
    marginal_test,
    never,
)

__all__ = [
    "ALL",
    "AgentSpec",
    "OURS",
    "agent_names",
    "fixed_turns",
    "get_agent",
    "register_agent",
    "resolve_agents",
]


@dataclass(frozen=True, slots=True)
class AgentSpec:
    """One agent variant.

    Attributes:
        name: the registry name (``--agents`` on the command line).
        description: one line for tables and ``--help``.
        trigger_factory: returns the augmentation trigger (called once per dialog, so a
            trigger may be a fresh closure).
        params: the manager's parameters; ``None`` (the built-in agents): the run's profile's, so
            every agent shares the belief-update rules (the turn cap is set by the experiment).
        label: the name in tables and plots (default: ``name``).
    """

    name: str
    description: str
    trigger_factory: Callable[[], AugmentationTrigger]
    params: ManagerParams | None = None
    label: str = ""

    @property
    def display(self) -> str:
        """The label shown in tables and plots."""
        return self.label or self.name


def fixed_turns(n: int = 8) -> AugmentationTrigger:
    """A trigger that adds one entity at turn ``n`` exactly: the kind more likely under ``b+``.

    It fires only when the manager has answered ``n`` turns and added nothing yet, so a
    dismissed request for a name (the user named a known entity) is not repeated.

    Raises:
        ValueError: for ``n < 0``.
    """
    if n < 0:
        raise ValueError(f"N must be non-negative, found {n}")

    def trigger(state: TriggerState) -> Augment | None:
        if state.turn == n and state.augmentations == 0:
            return Augment(state.more_likely(), "other")
        return None

    trigger.__name__ = f"fixed_turns_{n}"
    return trigger


#: Our manager parameters, the ``tuned`` profile's (tuned on the observation-level simulation):
#: b+ also learns from wh-answers and full requests (where an unknown name shows up as the
#: unknown-entity observation); τ_b = 0.8 at every size; ask for the whole request again
#: while H(b) > 0.5 nats (one answer observes both slots for the cost of one wh-question);
#: Δ from the paper's formula.
OURS: ManagerParams = PROFILES["tuned"].manager

_REGISTRY: dict[str, AgentSpec] = {}


def register_agent(spec: AgentSpec, *, replace: bool = False) -> AgentSpec:
    """Add ``spec`` to the registry under ``spec.name``.

    Raises:
        ValueError: if the name is taken and ``replace`` is false, or the name is empty or "all".
    """
    if not spec.name or spec.name == "all" or "," in spec.name:
        raise ValueError(f"bad agent name {spec.name!r}")
    if spec.name in _REGISTRY and not replace:
        raise ValueError(f"an agent named {spec.name!r} is already registered")
    _REGISTRY[spec.name] = spec
    return spec


def get_agent(name: str) -> AgentSpec:
    """The registered agent ``name``.

    Raises:
        KeyError: with the known names, for an unknown name.
    """
    try:
        return _REGISTRY[name]
    except KeyError:
        raise KeyError(f"unknown agent {name!r} (known: {', '.join(agent_names())})") from None


def agent_names() -> tuple[str, ...]:
    """The registered names, in registration order."""
    return tuple(_REGISTRY)


#: What ``--agents all`` runs: ours, the two baselines, the static KB and fixed N = 8.
ALL: tuple[str, ...] = ("dual-track", "baseline-1", "baseline-2", "static", "fixed-8")


def resolve_agents(names: str | Iterable[str]) -> tuple[AgentSpec, ...]:
    """Agent specs for a comma-separated list or an iterable of names; ``all`` is :data:`ALL`.

    Raises:
        KeyError: for an unknown name.
    """
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    out: list[str] = []
    for n in names:
        for m in (ALL if n == "all" else (n,)):
            if m not in out:
                out.append(m)
    return tuple(get_agent(n) for n in out)


register_agent(AgentSpec("dual-track", "the dual test: unknown marginal of b+ above tau_b, else EF count above Delta", lambda: dual_track, None, "Dual track"))
register_agent(AgentSpec("baseline-1", "Baseline I: unknown marginal of b+ above tau_b", lambda: marginal_test, None, "Baseline I"))
register_agent(AgentSpec("baseline-2", "Baseline II: EF count above Delta", lambda: ef_test, None, "Baseline II"))
register_agent(AgentSpec("static", "static KB: never augments", lambda: never, None, "Static KB"))
register_agent(AgentSpec("fixed-8", "augments the more likely kind at turn 8", lambda: fixed_turns(8), None, "Fixed N=8"))
