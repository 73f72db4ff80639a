"""The printed layer stack as stiffnesses: the laminate panel and the TPU strip of a crease.

A panel (a facet) is, from the bed up, the TPU base ``t3``, the facet body ``t1`` (nylon, or TPU in the
pure-TPU sample) and the TPU cover ``t2``: a laminate whose membrane stiffness is ``sum E_i t_i`` and
whose bending stiffness is taken about its own neutral plane (classical laminate theory for a
symmetric-in-plane, unsymmetric-through-thickness stack with the coupling removed by moving the
reference plane to the neutral one). A crease is the base alone, ``t3`` thick, bridging a channel
``d`` wide (Zhu & Filipov 2019, the compliant crease): it stretches, shears and bends. On each side of
the channel stands a TPU wall ``d3`` wide and ``t1 + t2`` tall on the base (SPEC section 2: the groove
between two nylon facets is ``d + 2 d3``): the model's panel reaches to the channel's edge, so that band
of every panel is TPU ``t3 + t1 + t2`` thick, not the laminate. A crease is therefore the channel's strip
in series with the two walls' bands, less the two laminate bands the panel already counts
(``Stack.crease_stretch`` and its neighbours); in the pure-TPU sample the wall is the laminate (TPU the
same thickness) and the correction is exactly zero. The strip lies
at the bottom of the stack, so an in-plane force across a crease acts ``eccentricity_mm`` off the
panel's neutral plane; the model carries that lever (it is what folds the creases under compression).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..params import Params


@dataclass(frozen=True)
class Stack:
    """The stiffnesses of a design's layers.

    Attributes:
        membrane_N_per_mm: the panel's in-plane stiffness ``sum E_i t_i / (1 - nu_i^2)``, N/mm.
        panel_poisson: the membrane-weighted Poisson ratio of the panel.
        bending_Nmm: the panel's bending stiffness D about its neutral plane, N*mm (per mm width).
        neutral_mm: height of the panel's neutral plane above the bed, mm.
        eccentricity_mm: from the strip's mid-plane (t3 / 2) up to the panel's neutral plane, mm.
        strip_E_MPa, strip_G_MPa, strip_poisson: the TPU of the strip.
        strip_t_mm: its thickness t3, mm.
        wall_width_mm: the wall ``d3`` along each facet edge, mm.
        wall_membrane_N_per_mm: the wall band's in-plane stiffness ``E t / (1 - nu^2)``, t = t3 + t1 + t2
            (TPU base and wall), N/mm.
        wall_bending_Nmm: its bending stiffness ``E t^3 / 12 (1 - nu^2)``, N*mm.
        wall_height_mm: from the strip's mid-plane (``t3 / 2``) up to the walls' tops (``t3 + t1 + t2``), mm.
    """

    membrane_N_per_mm: float
    panel_poisson: float
    bending_Nmm: float
    neutral_mm: float
    eccentricity_mm: float
    strip_E_MPa: float
    strip_G_MPa: float
    strip_poisson: float
    strip_t_mm: float
    wall_width_mm: float = 0.0
    wall_membrane_N_per_mm: float = 1.0
    wall_bending_Nmm: float = 1.0
    wall_height_mm: float = 0.0

    def strip_bending_Nmm(self) -> float:
        """The strip's plate bending stiffness E t^3 / 12 (1 - nu^2), N*mm."""
        nu = self.strip_poisson
        return self.strip_E_MPa * self.strip_t_mm ** 3 / (12 * (1 - nu * nu))

    def strip_stretch_N_per_mm2(self) -> float:
        """The strip's plane-strain membrane stiffness E t / (1 - nu^2), N/mm (per mm of crease)."""
        nu = self.strip_poisson
        return self.strip_E_MPa * self.strip_t_mm / (1 - nu * nu)

    def strip_shear_N_per_mm2(self) -> float:
        """The strip's membrane shear stiffness G t, N/mm (per mm of crease)."""
        return self.strip_G_MPa * self.strip_t_mm


    def _walls(self, walls: int, wall_k: float, panel_k: float) -> float:
        """The compliance (per mm of crease) the ``walls`` wall bands add over the laminate bands the
        panel already counts there: ``walls d3 (1 / wall - 1 / panel)`` (0 when the wall is the laminate)."""
        return walls * self.wall_width_mm * (1.0 / wall_k - 1.0 / panel_k)

    def crease_stretch(self, d_mm: float, walls: int = 2) -> float:
        """Across stiffness of a crease per mm of its length, N/mm^2: the strip ``d_mm`` wide in series
        with ``walls`` wall bands (``d / E t3 + walls d3 (1 / A_wall - 1 / A_panel)``, inverted)."""
        c = d_mm / self.strip_stretch_N_per_mm2() + self._walls(walls, self.wall_membrane_N_per_mm,
                                                                 self.membrane_N_per_mm)
        return 1.0 / max(c, 1e-3 * d_mm / self.strip_stretch_N_per_mm2())

    def crease_shear(self, d_mm: float, walls: int = 2) -> float:
        """In-plane shear stiffness of a crease per mm of its length, N/mm^2 (as ``crease_stretch``,
        with ``G t`` for the strip and the wall and ``A (1 - nu) / 2`` for the laminate)."""
        g_wall = self.wall_membrane_N_per_mm * (1 - self.strip_poisson) / 2
        g_panel = self.membrane_N_per_mm * (1 - self.panel_poisson) / 2
        c = d_mm / self.strip_shear_N_per_mm2() + self._walls(walls, g_wall, g_panel)
        return 1.0 / max(c, 1e-3 * d_mm / self.strip_shear_N_per_mm2())

    def crease_bending(self, d_mm: float, walls: int = 2) -> float:
        """Fold stiffness of a crease per mm of its length, N*mm/rad per mm: the strip bent over its
        width, ``D_s / d``, in series with the wall bands (``walls d3 (1 / D_wall - 1 / D_panel)``)."""
        c = d_mm / self.strip_bending_Nmm() + self._walls(walls, self.wall_bending_Nmm, self.bending_Nmm)
        return 1.0 / max(c, 1e-3 * d_mm / self.strip_bending_Nmm())

    def wall_contact(self, d_mm: float) -> tuple[float, float] | None:
        """Where a crease folded with its walls inside stops, and how hard: ``(fold rad, N*mm/rad per mm)``.

        The strip bends as a circular arc of its width ``d`` (``kinematics.hinge``'s strip model), so
        the walls' inner faces, standing normal to it at its ends, are radii of the arc: their tops
        meet when the radius ``d / rho`` comes down to the walls' height ``h`` over the strip's
        mid-plane, at the fold ``rho_c = d / h`` (1 rad across the 1 mm inclined channel of the
        default design, 1.5 across the 1.5 mm horizontal one). Beyond it the two panels turn about
        the touching tops: the strip, ``h`` below, stretches (``crease_stretch``) and the two walls
        are pressed across their width ``d3`` over their height ``t1 + t2`` above the base
        (``E (t1 + t2) / 2 d3 (1 - nu^2)``), in series, on a lever ``h``: ``h^2 / (1/k_strip + 1/k_walls)``
        (full-face contact: the stiff bound of a contact that starts at the walls' corners).
        None when the design has no walls (``d3 = 0``).
        """
        h = self.wall_height_mm
        above = h - self.strip_t_mm / 2  # the wall above the base, t1 + t2
        if self.wall_width_mm <= 0 or above <= 0:
            return None
        e = self.strip_E_MPa / (1 - self.strip_poisson ** 2)
        k_walls = e * above / (2 * self.wall_width_mm)
        return d_mm / h, h * h / (1.0 / self.crease_stretch(d_mm) + 1.0 / k_walls)


def layer_stack(p: Params) -> Stack:
    """The stiffnesses of ``p``'s stack from the materials' moduli (the facet body is ``p.nylon``)."""
    tpu, body = p.tpu, p.nylon
    layers = [(0.0, p.t3_mm, tpu), (p.t3_mm, p.t3_mm + p.t1_mm, body),
              (p.t3_mm + p.t1_mm, p.t3_mm + p.t1_mm + p.t2_mm, tpu)]
    q = [(z0, z1, m.youngs_modulus_MPa / (1 - m.poisson_ratio ** 2), m.poisson_ratio) for z0, z1, m in layers]
    a = sum(e * (z1 - z0) for z0, z1, e, _ in q)
    t_wall = p.t3_mm + p.t1_mm + p.t2_mm  # a wall stands t1 + t2 tall on the base, all TPU
    zn = sum(e * (z1 ** 2 - z0 ** 2) / 2 for z0, z1, e, _ in q) / a
    d = sum(e * ((z1 - zn) ** 3 - (z0 - zn) ** 3) / 3 for z0, z1, e, _ in q)
    nu = sum(e * (z1 - z0) * v for z0, z1, e, v in q) / a
    return Stack(membrane_N_per_mm=a, panel_poisson=nu, bending_Nmm=d, neutral_mm=zn,
                 eccentricity_mm=zn - p.t3_mm / 2, strip_E_MPa=tpu.youngs_modulus_MPa,
                 strip_G_MPa=tpu.youngs_modulus_MPa / (2 * (1 + tpu.poisson_ratio)),
                 strip_poisson=tpu.poisson_ratio, strip_t_mm=p.t3_mm, wall_width_mm=p.d3_mm,
                 wall_membrane_N_per_mm=q[0][2] * t_wall, wall_bending_Nmm=q[0][2] * t_wall ** 3 / 12,
                 wall_height_mm=t_wall - p.t3_mm / 2)
