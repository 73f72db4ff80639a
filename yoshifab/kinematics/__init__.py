"""The paper's kinematic model (sections 2-3, appendix A). Closed forms first.

* ``folded``: the 0 pop-out state, any n (equations 2-3).
* ``popout``: the 1 and 2 pop-out modules, n = 3, any admissible beta.
* ``table1``: Table 1 for any beta, the module transform, the chain.
* ``module``: every vertex of a module in each state (rigid facets).
* ``space``: all 8^m configurations at once; ``gray``: actuation paths.
"""

from .folded import FoldedState, folded_positions, folded_state
from .popout import golden_closed_forms, lower_bound_roots, one_popout, two_popout
from .table1 import STATES, StateParams, chain, curvature, module_transform, stack_length, state_transform, table1

__all__ = [
    "FoldedState", "STATES", "StateParams", "chain", "curvature", "folded_positions", "folded_state",
    "golden_closed_forms", "lower_bound_roots", "module_transform", "one_popout", "stack_length",
    "state_transform", "table1", "two_popout",
]
