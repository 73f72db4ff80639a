"""The paper's kinematic model (sections 2-3). Closed forms first."""

from .folded import FoldedState, folded_state

__all__ = ["FoldedState", "folded_state"]
