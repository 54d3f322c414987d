"""Alpha-vector policies: the value of a belief and the action to take, by one matrix product."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the policy itself needs only numpy
    from dialog.pomdp._symmetry import RenamedVectors

__all__ = ["AlphaVectorPolicy"]


@dataclass(frozen=True, eq=False, slots=True)
class AlphaVectorPolicy:
    """A set of alpha vectors, each tagged with the action it recommends.

    Attributes:
        vectors: array ``(K, |S|)``; the value of belief ``b`` is ``max_k vectors[k] @ b``.
        actions: array ``(K,)`` of action indices.
        n_actions: the number of actions of the model the policy was made for.
        renamed: the same vectors in compact form (a symmetric solve's few canonical vectors and
            the renamings that unfold them, see :class:`dialog.pomdp._symmetry.RenamedVectors`),
            which the policy cache writes instead of ``vectors``; ``None`` when there is none. It
            must expand exactly to ``vectors``; :func:`dialog.pomdp.solver.solve` checks that.
    """

    vectors: np.ndarray
    actions: np.ndarray
    n_actions: int
    renamed: RenamedVectors | None = None

    def __post_init__(self) -> None:
        if self.vectors.ndim != 2 or self.actions.shape != (self.vectors.shape[0],):
            raise ValueError(
                f"alpha vectors {self.vectors.shape} and actions {self.actions.shape} do not fit"
            )
        if self.vectors.shape[0] == 0:
            raise ValueError("a policy needs at least one alpha vector")
        if self.actions.size and not (0 <= self.actions.min() and self.actions.max() < self.n_actions):
            raise ValueError("an alpha vector names an action outside the model")
        if self.renamed is not None and self.renamed.n_vectors != self.vectors.shape[0]:
            raise ValueError(f"the compact form has {self.renamed.n_vectors} vectors, the policy {self.vectors.shape[0]}")

    @property
    def n_states(self) -> int:
        return int(self.vectors.shape[1])

    def value(self, belief: np.ndarray) -> float:
        """The policy's value (lower bound) at ``belief``."""
        return float(np.max(self.vectors @ belief))

    def best(self, belief: np.ndarray) -> int:
        """Index of the alpha vector that is maximal at ``belief``."""
        if belief.shape != (self.n_states,):
            raise ValueError(f"belief has shape {belief.shape}, the policy expects ({self.n_states},)")
        return int(np.argmax(self.vectors @ belief))

    def action(self, belief: np.ndarray) -> int:
        """The action index the policy takes at ``belief``."""
        return int(self.actions[self.best(belief)])
