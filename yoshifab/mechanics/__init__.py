"""The mechanics of the printed boom: a bar-and-hinge model of its layers and the paper's load tests.

Public entry points (the CLI, sweeps and build call these):

* ``compression(p, states, stroke_mm)``, ``bending(p, center_state, load_side)``, ``stiffness(p)``:
  documents (dicts) of the paper's tests (``loadtests``; the bending rig in ``bending``, whose name the
  package binds to its function: import the module's other names as ``from .bending import rig``);
* ``files(document, measured=None) -> {name: bytes}`` and ``compare(document, csv_path)``;
* ``fast_stiffness(p, cases)`` and ``fast_states(p)``: the linear stiffness of many designs or of all
  states at sweep speed (``linear``); ``mass_g(p)``;
* ``build(p, states)``: the model itself (``model``); ``layer_stack(p)`` its stiffnesses.

The elements and the solvers (``elements``, ``solvers``) are the bar-and-hinge machinery underneath.
"""

from .linear import fast_states, fast_stiffness, mass_g, state_stiffness
from .loadtests import bending, compare, compression, files, stiffness
from .model import build
from .stack import layer_stack

__all__ = ["bending", "build", "compare", "compression", "fast_states", "fast_stiffness", "files", "layer_stack",
           "mass_g", "state_stiffness", "stiffness"]
