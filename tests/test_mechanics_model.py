"""The bar-and-hinge model of the print: layer stack, mesh, linear stiffness, fast path, curves."""

from __future__ import annotations

import dataclasses
import glob
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sl

from yoshifab.errors import ParamError
from yoshifab.mechanics import curves, linear, loadtests
from yoshifab.mechanics.elements import free_dofs, internal
from yoshifab.mechanics.model import build
from yoshifab.mechanics.stack import layer_stack
from yoshifab.params import default_params, load_profile, make_params

DATA = Path(__file__).parent / "data" / "mechanics"


def test_laminate_of_one_material_is_a_plate():
    """All layers TPU: membrane E t / (1 - nu^2), bending E t^3 / 12 (1 - nu^2), neutral plane mid-way."""
    p = make_params(load_profile("table2-tpu"))
    s = layer_stack(p)
    E, nu, t = p.tpu.youngs_modulus_MPa, p.tpu.poisson_ratio, p.top_mm
    assert s.membrane_N_per_mm == pytest.approx(E * t / (1 - nu ** 2))
    assert s.bending_Nmm == pytest.approx(E * t ** 3 / (12 * (1 - nu ** 2)))
    assert s.neutral_mm == pytest.approx(t / 2)
    assert s.eccentricity_mm == pytest.approx(t / 2 - p.t3_mm / 2)


def test_nylon_moves_the_neutral_plane_up_into_it():
    s = layer_stack(default_params())
    p = default_params()
    assert p.t3_mm < s.neutral_mm < p.t3_mm + p.t1_mm
    assert s.bending_Nmm > 5 * layer_stack(make_params(load_profile("table2-tpu"))).bending_Nmm


def test_crease_is_its_strip_in_series_with_two_tpu_walls():
    """Closed form: 1 / k = d / (E' t3) + 2 d3 (1 / (E' (t3 + t1 + t2)) - 1 / A_panel), E' = E / (1 - nu^2);
    in the pure-TPU sample the wall is the laminate, so the crease is the bare strip."""
    p = default_params()
    s = layer_stack(p)
    q = p.tpu.youngs_modulus_MPa / (1 - p.tpu.poisson_ratio ** 2)
    tw = p.t3_mm + p.t1_mm + p.t2_mm
    want = 1 / (p.d1_mm / (q * p.t3_mm) + 2 * p.d3_mm * (1 / (q * tw) - 1 / s.membrane_N_per_mm))
    assert s.crease_stretch(p.d1_mm) == pytest.approx(want, rel=1e-12)
    assert s.crease_stretch(p.d1_mm) < s.strip_stretch_N_per_mm2() / p.d1_mm  # the walls add compliance
    want_b = 1 / (p.d2_mm / s.strip_bending_Nmm() + 2 * p.d3_mm * (12 / (q * tw ** 3) - 1 / s.bending_Nmm))
    assert s.crease_bending(p.d2_mm) == pytest.approx(want_b, rel=1e-12)
    t = layer_stack(make_params(load_profile("table2-tpu")))
    assert t.crease_stretch(p.d1_mm) == pytest.approx(t.strip_stretch_N_per_mm2() / p.d1_mm, rel=1e-9)
    assert t.crease_shear(p.d2_mm) == pytest.approx(t.strip_shear_N_per_mm2() / p.d2_mm, rel=1e-9)
    assert t.crease_bending(p.d2_mm) == pytest.approx(t.strip_bending_Nmm() / p.d2_mm, rel=1e-9)


def test_stable_state_has_symmetric_positive_definite_stiffness():
    b = build(default_params(), ("111",) * 3)
    m = b.model
    _, f, K = internal(m, np.zeros(m.n_dofs))
    assert np.abs(f).max() < 1e-9  # stress free as built
    free = free_dofs(m)
    Kf = K[free][:, free].toarray()
    assert np.abs(Kf - Kf.T).max() <= 1e-9 * np.abs(Kf).max()
    assert sl.eigvalsh(Kf, subset_by_index=[0, 0])[0] > 0


def test_free_model_has_exactly_six_rigid_body_modes():
    import dataclasses

    b = build(default_params(modules=1), ("111",))
    m = b.model
    # Free: the end rings' ground nodes (the plates' devices) and their half channels taken away.
    ground = np.union1d(b.top, b.bottom)
    keep_b = ~np.isin(m.bars, ground).any(axis=1)
    keep_h = ~np.isin(m.hinges, ground).any(axis=1)
    m = dataclasses.replace(m, bars=m.bars[keep_b], bar_k=m.bar_k[keep_b], hinges=m.hinges[keep_h],
                            hinge_k=m.hinge_k[keep_h], hinge_rest=m.hinge_rest[keep_h], fixed=np.zeros(0, int))
    _, _, K = internal(m, np.zeros(m.n_dofs))
    dofs = np.setdiff1d(np.arange(m.n_dofs), (3 * ground[:, None] + np.arange(3)).ravel())
    w = sl.eigvalsh(K.toarray()[np.ix_(dofs, dofs)])
    scale = w[-1]
    assert np.sum(np.abs(w) < 1e-10 * scale) == 6
    assert w[6] > 1e-10 * scale


def test_every_state_builds_and_matches_creases_by_name():
    """A 1 or 2 pop-out state puts two pattern vertices in one place: the mesh still closes."""
    p = default_params()
    for s in ("000", "001", "011", "101", "111"):
        b = build(p, (s,) * 3)
        assert len(b.top) == len(b.bottom) == 12


def _cantilever(nx: int, L=100.0, b=10.0, ny=2, D=10.0, A=1000.0):
    from yoshifab.mechanics.elements import Model, dihedral
    from yoshifab.mechanics.model import panel_elements
    from yoshifab.mechanics.solvers import linear_solve

    xs, ys = np.linspace(0, L, nx + 1), np.linspace(0, b, ny + 1)
    X = np.array([(x, y, 0.0) for x in xs for y in ys])
    idx = lambda i, j: i * (ny + 1) + j  # noqa: E731
    tris = np.array([t for i in range(nx) for j in range(ny)
                     for t in ((idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)), (idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)))])
    bars, bk, h, hk, _ = panel_elements(X, tris, A, D)
    fixed = np.array([3 * idx(i, j) + a for i in (0, 1) for j in range(ny + 1) for a in range(3)])
    m = Model(X, bars, bk, h, hk, dihedral(X, h), fixed)
    tip = np.array([idx(nx, j) for j in range(ny + 1)])
    f = np.zeros(3 * len(X))
    f[3 * tip + 2] = 1.0 / len(tip)
    u = linear_solve(m, f)
    span = L - xs[1]  # clamped over its first column
    return float(u[3 * tip + 2].mean()), span ** 3 / (3 * D * b)


def test_plate_strip_against_beam_theory():
    """A strip of panel triangles as a cantilever: tip deflection against F L^3 / 3 D b. The hinge
    rule is coarse (Filipov's caveat): within 30 % at 8 columns, and softer than the beam (the
    diagonal hinges add compliance), the error growing with refinement (docs/mechanics.md)."""
    d, beam = _cantilever(8)
    assert beam < d < 1.3 * beam


def test_fast_path_reproduces_the_full_model():
    p = default_params()
    full = linear.state_stiffness(p, "111")
    fast = linear.fast_stiffness(p)
    for k in ("axial_N_per_mm", "bending_y_N_per_mm", "torsion_Nmm_per_rad", "mass_g"):
        assert fast[k][0] == pytest.approx(full[k], rel=1e-6)
    # a different design on the base geometry: within the 15 % the geometry held costs
    q = default_params(t1_mm=0.8, d2_mm=1.2)
    full = linear.state_stiffness(q, "111")
    fast = linear.fast_stiffness(p, {"t1_mm": [0.8], "d2_mm": [1.2]})
    assert fast["axial_N_per_mm"][0] == pytest.approx(full["axial_N_per_mm"], rel=0.15)
    assert fast["mass_g"][0] == pytest.approx(full["mass_g"], rel=1e-9)


def test_mass_closed_form_near_the_weighed_sample():
    """The paper: 'the sample itself weighs about 23 grams'."""
    assert linear.mass_g(default_params()) == pytest.approx(23.0, rel=0.1)


def test_thicker_nylon_is_stiffer_and_heavier():
    p = default_params()
    r = linear.fast_stiffness(p, {"t1_mm": [0.6, 0.9]})
    assert r["mass_g"][1] > r["mass_g"][0]
    assert r["bending_y_N_per_mm"][1] > r["bending_y_N_per_mm"][0]


def test_reader_reads_the_authors_columns_in_newtons():
    c = curves.read_curve(DATA / "Nylon_Full_expand_Test_1.csv")
    assert c.load_N.max() == pytest.approx(5.6 * curves.KGF_N, rel=0.05)
    assert c.displacement_mm.max() == pytest.approx(70, abs=1)


def test_reader_reads_its_own_csv(tmp_path):
    f = tmp_path / "c.csv"
    f.write_bytes(curves.curve_csv([0, 1, 2], [0, 5, 3]))
    c = curves.read_curve(f)
    assert c.load_N.tolist() == [0, 5, 3]
    with pytest.raises(ParamError):
        curves.read_curve(tmp_path / "missing.csv")
    (tmp_path / "bad.csv").write_text("a,b\nx,y\n")
    with pytest.raises(ParamError):
        curves.read_curve(tmp_path / "bad.csv")


@pytest.mark.parametrize("name, peak, at, k", [("Nylon_Full_expand", 54.8, 2.86, 32.7), ("TPU_Full_Expand", 25.6, 2.27, 19.0)])
def test_data_summary_is_what_the_readme_says(name, peak, at, k):
    figs = [curves.summary(c.displacement_mm, c.load_N)
            for c in (curves.read_curve(f) for f in sorted(glob.glob(str(DATA / f"{name}_Test_*.csv"))))]
    assert len(figs) == 7
    assert np.mean([f["first_limit"]["load_N"] for f in figs]) == pytest.approx(peak, abs=0.1)
    assert np.mean([f["first_limit"]["displacement_mm"] for f in figs]) == pytest.approx(at, abs=0.01)
    assert np.mean([f["initial_stiffness_N_per_mm"] for f in figs]) == pytest.approx(k, abs=0.1)


def test_bad_input_names_the_parameter():
    p = default_params()
    with pytest.raises(ParamError, match="states"):
        build(p, ("111", "112", "111"))
    with pytest.raises(ParamError, match="states"):
        build(p, ("111",) * 2)
    with pytest.raises(ParamError, match="stroke_mm"):
        loadtests.compression(p, stroke_mm=-1)
    with pytest.raises(ParamError, match="load"):
        loadtests.bending(p, "111", "side")


def test_tpu_profile_prints_facets_in_the_tpu_it_was_fitted_with():
    p = make_params(load_profile("table2-tpu"))
    assert p.nylon.youngs_modulus_MPa == p.tpu.youngs_modulus_MPa
    assert p.nylon.density_g_cm3 == p.tpu.density_g_cm3
    assert p.tpu == default_params().tpu


def _assert_central_differences(m, u, f, K, h=1e-6):
    """``internal``'s force and tangent at ``u`` are its energy's and force's central differences, and
    the tangent is symmetric."""
    cols = [internal(m, u + h * dv)[1] - internal(m, u - h * dv)[1] for dv in np.eye(len(u))]
    grad = [internal(m, u + h * dv)[0] - internal(m, u - h * dv)[0] for dv in np.eye(len(u))]
    assert np.allclose(f, np.array(grad) / (2 * h), atol=1e-6)
    assert np.allclose(K.toarray(), np.array(cols).T / (2 * h), atol=1e-5)
    assert np.allclose(K.toarray(), K.toarray().T, atol=1e-12)


def _rotated(x, node, a, b, angle):
    """``x`` with ``node`` turned by ``angle`` about the line a-b (Rodrigues)."""
    k = (x[b] - x[a]) / np.linalg.norm(x[b] - x[a])
    v = x[node] - x[a]
    out = x.copy()
    out[node] = x[a] + v * math.cos(angle) + np.cross(k, v) * math.sin(angle) + k * (k @ v) * (1 - math.cos(angle))
    return out


def test_one_sided_stop_against_its_closed_form():
    """A strip's two edge hinges (panel A's wing 0 on 1-2, panel B's wing 5 on 3-4): turning the wings
    by alpha and beta folds it alpha + beta; the stop stores nothing up to phi_c and k/2 (phi - phi_c)^2
    beyond, its force is the energy's gradient and its tangent the force's (central differences)."""
    from yoshifab.mechanics.elements import Model, dihedral, stop_folds

    x = np.array([[-1, 0.5, 0], [0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [2, 0.5, 0.0]])
    pair = [[0, 1, 2, 4], [1, 3, 4, 5]]
    # orient each hinge so that a positive turn of its wing about the axis is a positive fold
    sign = [np.sign(dihedral(_rotated(x, w, a, b, 0.1), np.array([h]))[0] - math.pi) for h, w, a, b in
            ((pair[0], 0, 2, 1), (pair[1], 5, 3, 4))]
    k, phi_c = 7.0, 0.6
    m = Model(x, np.zeros((0, 2)), [], np.zeros((0, 4)), [], [], [], stops=[pair], stop_sign=[sign],
              stop_angle=[phi_c], stop_k=[k])
    for alpha, beta in ((0.2, 0.3), (0.4, 0.5), (-0.3, 1.2), (1.0, 0.9)):
        y = _rotated(_rotated(x, 0, 2, 1, alpha), 5, 3, 4, beta)
        assert stop_folds(m, y)[0] == pytest.approx(alpha + beta, abs=1e-12)
        u = (y - x).ravel()
        e, f, K = internal(m, u)
        assert e == pytest.approx(0.5 * k * max(0.0, alpha + beta - phi_c) ** 2, abs=1e-12)
        _assert_central_differences(m, u, f, K)


def test_walls_meet_at_d_over_h_and_stop_as_the_strip_and_walls_in_series():
    """The walls' inner faces are radii of the bent strip: they meet at rho = d / h, h = t1 + t2 + t3/2
    (1 rad at d1 = 1 mm); beyond, k = h^2 / (1 / k_strip + 2 d3 / (E' (t1 + t2)))."""
    p = default_params()
    s = layer_stack(p)
    h = p.t1_mm + p.t2_mm + p.t3_mm / 2
    q = p.tpu.youngs_modulus_MPa / (1 - p.tpu.poisson_ratio ** 2)
    for d in (p.d1_mm, p.d2_mm):
        rho, k = s.wall_contact(d)
        assert rho == pytest.approx(d / h, rel=1e-12)
        assert k == pytest.approx(h * h / (1 / s.crease_stretch(d) + 2 * p.d3_mm / (q * (p.t1_mm + p.t2_mm))), rel=1e-12)
    assert dataclasses.replace(s, wall_width_mm=0.0).wall_contact(1.0) is None  # no walls, no stop


def test_wall_stops_guard_the_nylon_side_of_every_crease():
    """Built in 000 with the walls, the horizontal creases fold ~142 deg towards their walls (the nylon
    side: ``kinematics.hinge.fold_report`` closes them there for the nylon-outside print) and the
    inclined ones ~139 deg away from them; in 111 every stop is open (flat creases) and the linear
    stiffness is the model's without the walls."""
    from yoshifab.mechanics.elements import stop_folds
    from yoshifab.kinematics.hinge import fold_report

    p = default_params(modules=1)
    assert fold_report(p.beta_deg, p.d1_mm, p.d2_mm, p.d3_mm, p.t1_mm, p.t2_mm, p.t3_mm).side_out == "nylon outside"
    b = build(p, ("000",), wall_contact=True)
    m = b.model
    fold = np.degrees(np.pi - np.mod(np.pi - stop_folds(m, m.x0), 2 * np.pi))
    horizontal = np.array([d == p.d2_mm for d in _stop_channels(b, p)])
    assert np.allclose(fold[horizontal], 142.2, atol=0.5)
    assert np.allclose(fold[~horizontal], -139.2, atol=0.5)
    flat = build(p, ("111",), wall_contact=True)
    assert len(flat.model.stops) == 18
    assert np.all(stop_folds(flat.model, flat.model.x0) < flat.model.stop_angle - 0.8)
    k_with = internal(flat.model, np.zeros(flat.model.n_dofs))[2].toarray()
    bare = build(p, ("111",)).model
    assert np.allclose(k_with, internal(bare, np.zeros(bare.n_dofs))[2].toarray(), rtol=0, atol=1e-9)


def _stop_channels(b, p):
    """The channel width of each stop: its panel-A edge hinge is one of the strip group's hinges."""
    m = b.model
    horizontal = {tuple(h) for h in m.hinges[b.groups["strip_horizontal"][1]].tolist()}
    return [p.d2_mm if tuple(a) in horizontal else p.d1_mm for a in m.stops[:, 0].tolist()]


def test_a_stop_with_an_onset_band_against_its_closed_form():
    """The same strip's stop with an onset band b: nothing until phi_c - b/2, then the moment
    k s^2 / 2b (s = phi - phi_c + b/2; energy k s^3 / 6b, tangent k s / b), and past phi_c + b/2 the
    sharp stop's moment k (phi - phi_c) and tangent k exactly (energy k/2 (phi - phi_c)^2 + k b^2 / 24);
    the energy C1 and its tangent continuous at both ends of the band; force and tangent the energy's
    derivatives (central differences) inside the band and past it; a zero band is the sharp stop to
    the bit."""
    from yoshifab.mechanics.elements import Model, dihedral, stop_response

    x = np.array([[-1, 0.5, 0], [0, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0], [2, 0.5, 0.0]])
    pair = [[0, 1, 2, 4], [1, 3, 4, 5]]
    sign = [np.sign(dihedral(_rotated(x, w, a, b, 0.1), np.array([h]))[0] - math.pi) for h, w, a, b in
            ((pair[0], 0, 2, 1), (pair[1], 5, 3, 4))]
    k, phi_c, b = 7.0, 0.6, 0.2
    fields = dict(stops=[pair], stop_sign=[sign], stop_angle=[phi_c], stop_k=[k])
    m = Model(x, np.zeros((0, 2)), [], np.zeros((0, 4)), [], [], [], stop_band=[b], **fields)
    sharp = Model(x, np.zeros((0, 2)), [], np.zeros((0, 4)), [], [], [], **fields)
    for phi in (0.3, 0.49, 0.55, 0.6, 0.68, 0.71, 0.9, 1.5):
        s = phi - phi_c + b / 2
        e, mo, t = stop_response(m, np.array([phi]))
        if s <= 0:
            want = (0.0, 0.0, 0.0)
        elif s < b:
            want = (k * s**3 / (6 * b), k * s * s / (2 * b), k * s / b)
        else:
            want = (0.5 * k * (phi - phi_c) ** 2 + k * b * b / 24, k * (phi - phi_c), k)
        assert (e, mo[0], t[0]) == pytest.approx(want, abs=1e-14)
        if s >= b:  # past the band: bears as the sharp stop
            _, mo_s, t_s = stop_response(sharp, np.array([phi]))
            assert (mo[0], t[0]) == pytest.approx((mo_s[0], t_s[0]), abs=1e-14)
    eps = 1e-9
    for edge in (phi_c - b / 2, phi_c + b / 2):  # continuous energy, moment and tangent at both ends
        lo, hi = stop_response(m, np.array([edge - eps])), stop_response(m, np.array([edge + eps]))
        assert lo[0] == pytest.approx(hi[0], abs=1e-8)
        assert lo[1][0] == pytest.approx(hi[1][0], abs=1e-7)
        assert lo[2][0] == pytest.approx(hi[2][0], abs=1e-6)
    for alpha, beta in ((0.2, 0.32), (0.3, 0.35), (0.4, 0.5), (-0.3, 1.2)):   # below, in, past the band
        y = _rotated(_rotated(x, 0, 2, 1, alpha), 5, 3, 4, beta)
        u = (y - x).ravel()
        e, f, K = internal(m, u)
        _assert_central_differences(m, u, f, K)
        zero = Model(x, np.zeros((0, 2)), [], np.zeros((0, 4)), [], [], [], stop_band=[0.0], **fields)
        for a_, b_ in zip(internal(zero, u)[1:], internal(sharp, u)[1:]):   # a zero band is the sharp stop
            assert np.array_equal(getattr(a_, "toarray", lambda: a_)(), getattr(b_, "toarray", lambda: b_)())
        assert internal(zero, u)[0] == internal(sharp, u)[0]
    with pytest.raises(ValueError):
        Model(x, np.zeros((0, 2)), [], np.zeros((0, 4)), [], [], [], stop_band=[-0.1], **fields)
