"""What every load test's document carries: the fitted figure, the checked states, the inputs, the model.

Shared by ``loadtests`` (compression, stiffness) and ``bending`` (the 3-point bending rig), so neither
imports the other's private helpers.
"""

from __future__ import annotations

from ..errors import ParamError
from ..params import Params

#: What the one fitted figure is, where it came from (docs/mechanics.md): every document carries it.
FITTED = {
    "figure": "tpu.youngs_modulus_MPa",
    "fitted_on": "tests/data/mechanics/TPU_Full_Expand_Test_1..7.csv (the pure-TPU 3-module sample, 111)",
    "target": "its initial stiffness, 19.0 N/mm (mean of 7, 20-60 % of the first peak)",
    "how": "the pure-TPU model is linear in E (every layer TPU), so E = E0 * 19.0 / k_model(E0)",
}


def check_states(p: Params, states, default: str = "111") -> tuple[str, ...]:
    """``states`` as a tuple of checked module states (one per module of ``p`` by default).

    Raises:
        ParamError: a state is not three binary digits.
    """
    from ..kinematics.table1 import check_states as table_states

    if states is None:
        states = (default,) * p.modules
    if isinstance(states, str):
        states = tuple(s.strip() for s in states.split(","))
    try:
        return table_states(states)
    except ValueError as exc:
        raise ParamError("states", str(exc), "give one state per module, e.g. 111,111,111") from None


def inputs(p: Params, **extra) -> dict:
    """The design's figures and materials a document records, with ``extra`` test inputs."""
    return {"design": {k: getattr(p, k) for k in ("n", "beta_deg", "length_mm", "modules", "d1_mm", "d2_mm",
                                                    "d3_mm", "t1_mm", "t2_mm", "t3_mm")},
            "materials": {k: {"name": m.name, "youngs_modulus_MPa": m.youngs_modulus_MPa,
                              "poisson_ratio": m.poisson_ratio} for k, m in (("tpu", p.tpu), ("facets", p.nylon))},
            **extra}


def describe(boom, annealed: bool) -> dict:
    """The model a document was computed on: its elements, sizes, prestress and what it leaves out."""
    m, s = boom.model, boom.stack
    return {"kind": "bar and hinge (Liu & Paulino 2017; compliant creases after Zhu & Filipov 2019; "
                    "panels after Filipov et al. 2017)",
            "resolution": boom.resolution, "nodes": len(m.x0), "bars": len(m.bars), "hinges": len(m.hinges),
            "panel_membrane_N_per_mm": s.membrane_N_per_mm, "panel_bending_Nmm": s.bending_Nmm,
            "strip_eccentricity_mm": s.eccentricity_mm,
            "prestress": ("crease strips at rest in the folded state 000 (annealed folded, paper 4.1)"
                          if annealed else "none: the tested state is stress free"),
            "leaves_out": ["viscoelasticity (rate, relaxation, the drift between repeats)",
                           "contact between facets (channels closing, facets passing through each "
                           "other) beyond each module's folded height",
                           "plasticity and damage of the TPU", "gravity"]}


__all__ = ["FITTED", "check_states", "describe", "inputs"]
