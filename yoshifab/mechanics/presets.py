"""The mechanics models a load test can be run on, by name (``yoshifab mechanics --model``).

A model is its elements and how its prestress is settled, and the one fitted figure fitted on it:
the TPU's modulus, fitted on the pure-TPU sample's data by the same procedure for every model
(``documents.FITTED``), since its value depends on the model it is fitted on. ``bars`` is the default
(resolution 1, the bars' web round each vertex: every linear figure, sweep and benchmark uses it; the
nylon sample's first peak is missed on it). ``membrane`` is the sixth round's (docs/mechanics.md): the
vertex membrane, the walls' contact, resolution 2, the prestress settled past the relaxation's branch by
a descent, E refit on it — both compression samples within the brief's tolerances, but ~40 s of CPU for
3 mm, and its bending order broken on the valley (2 pop-out 1.46 < 000 1.70 N/mm), so not the default.
(The break is the 2 pop-out's folded rhombus sprung open by the prestress: with its facets bearing,
``bending.linear_response(..., facets_bearing=True)``, the order holds, 1.70 < 6.54 < 10.84.)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..errors import ParamError
from ..params import Params


@dataclass(frozen=True)
class Preset:
    """A named model: the keywords ``compression`` and ``bending`` take, and its fitted modulus.

    Attributes:
        options: the load tests' model keywords (``resolution``, ``vertex_web``, ``wall_contact``,
            ``settle_by``, ``facet_contact``, ``facet_onset_mm``).
        tpu_E_MPa: the TPU's modulus fitted on this model (None: the profile's, fitted on ``bars``).
        compression_only: keywords only ``compression`` takes (the plates' stroke: ``membrane_floor``).
    """

    options: dict
    tpu_E_MPa: float | None = None
    compression_only: dict = field(default_factory=dict)


PRESETS = {
    "bars": Preset({}),
    # E = 17.1 x 18.97 / 13.34 (the seven repeats' initial stiffness over this model's at 17.1 MPa, both
    # read by curves.summary): tests/test_mechanics_paper.py's sixth_round tests refit it and hold it.
    # The facets' contact with a layer-height onset: a 2 pop-out's folded rhombus, sprung open by the
    # prestress, shuts under a valley load and then bears, on a path the solver can follow (a 111 has
    # no folded rhombus: its figures are the same).
    "membrane": Preset({"resolution": 2, "vertex_web": "membrane", "wall_contact": True, "settle_by": "descent",
                        "facet_contact": True, "facet_onset_mm": 0.1}, tpu_E_MPa=24.32,
                       # no membrane pair pressed through another over the stroke (web8: past the 2.8 mm stop
                       # to 19.9 mm; the first 1.8 mm and the pure-TPU curve, so its fit, unchanged)
                       compression_only={"membrane_floor": True}),
}


def preset(p: Params, name: str, test: str = "bending") -> tuple[Params, dict]:
    """``p`` with the model ``name``'s fitted modulus (on every TPU layer: the pure-TPU profile prints
    its facets in TPU too), and the keywords to run the load test ``test`` with (``compression`` adds
    the model's ``compression_only``).

    Raises:
        ParamError: an unknown model.
    """
    if name not in PRESETS:
        raise ParamError("model", f"{name!r} is not a model", f"use one of {', '.join(PRESETS)}")
    m = PRESETS[name]
    options = {**m.options, **(m.compression_only if test == "compression" else {})}
    if m.tpu_E_MPa is None:
        return p, options
    tpu_E = p.tpu.youngs_modulus_MPa
    p = dataclasses.replace(p, tpu=dataclasses.replace(p.tpu, youngs_modulus_MPa=m.tpu_E_MPa))
    if p.nylon.youngs_modulus_MPa == tpu_E and p.nylon.name.startswith("TPU"):
        p = dataclasses.replace(p, nylon=dataclasses.replace(p.nylon, youngs_modulus_MPa=m.tpu_E_MPa))
    return p, options


__all__ = ["PRESETS", "Preset", "preset"]
