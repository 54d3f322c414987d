"""POMDP dialog management: models from the KB, solving, belief tracking and the dual-track agent."""

from dialog.policy import AlphaVectorPolicy
from dialog.pomdp import POMDP, POMDPError

__all__ = ["AlphaVectorPolicy", "POMDP", "POMDPError"]
