"""The base round a vertex as a plane-stress membrane (``mechanics.web``) and its element in the model."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from scipy.spatial.transform import Rotation

from yoshifab.errors import ParamError
from yoshifab.mechanics import web
from yoshifab.mechanics.elements import Model, internal
from yoshifab.mechanics.model import build
from yoshifab.params import default_params

E, NU, T = 17.1, 0.45, 0.4


def test_cst_stiffness_is_the_closed_form_of_a_right_triangle():
    """Unit right triangle, nu = 0: the (x1, x1) entry t A (b1^2 E + c1^2 G) with b1 = c1 = -1, A = 1/2."""
    K = web.cst_stiffness(np.array([[0, 0], [1, 0], [0, 1]]), web.plane_stress(2.0, 0.0), 0.5)
    assert K[0, 0] == pytest.approx(0.5 * 0.5 * (2.0 + 1.0))
    assert np.allclose(K, K.T)
    # Rigid motions (two translations, a small rotation) store nothing; a stretch does.
    rigid = np.array([[1, 0] * 3, [0, 1] * 3, [0, 0, 0, 1, -1, 0]], float)
    assert np.allclose(rigid @ K, 0.0)
    assert np.linalg.matrix_rank(K) == 3


def _rectangle(length: float, width: float, h: float):
    region = shapely.box(0, 0, length, width)
    nodes, tris = web.mesh(region, h)
    return nodes, tris, web.assemble(nodes, tris, web.plane_stress(E, NU), T)


def test_patch_test_interior_nodes_reproduce_a_uniform_strain():
    """The patch test: boundary nodes moved by a linear field, the interior solved: it is the same field."""
    nodes, tris, K = _rectangle(2.0, 1.0, 0.2)
    g = np.array([[0.01, 0.004], [-0.003, 0.02]])                  # displacement gradient
    u_exact = (nodes @ g.T).ravel()
    on_rim = (np.isclose(nodes[:, 0], 0) | np.isclose(nodes[:, 0], 2) | np.isclose(nodes[:, 1], 0)
              | np.isclose(nodes[:, 1], 1))
    assert (~on_rim).sum() > 10
    rim = np.repeat(on_rim, 2)
    u = u_exact.copy()
    u[~rim] = np.linalg.solve(K[np.ix_(~rim, ~rim)], -K[np.ix_(~rim, rim)] @ u_exact[rim])
    assert np.allclose(u, u_exact, atol=1e-12)


def test_uniaxial_strip_condensed_onto_its_ends_is_e_t_w_over_l():
    """A strip pulled by rigid end plates, its sides free: plane stress, F / delta = E t W / L exactly."""
    L, W = 3.0, 1.0
    nodes, tris, K = _rectangle(L, W, 0.25)
    n = len(nodes)
    left, right = np.isclose(nodes[:, 0], 0), np.isclose(nodes[:, 0], L)
    # Left edge held in x (free to contract), one node held in y; right edge moves together in x.
    free = [q for q in range(n) if not (left[q] or right[q])]
    anchor = int(np.flatnonzero(left)[0])
    cols = 1 + 2 * len(free) + sum(1 for q in range(n) if (left[q] or right[q]) and q != anchor)
    Tm = np.zeros((2 * n, cols))
    c = 1 + 2 * len(free)
    for q in range(n):
        if right[q]:
            Tm[2 * q, 0] = 1.0
        for j, f in enumerate(free):
            if f == q:
                Tm[2 * q:2 * q + 2, 1 + 2 * j:3 + 2 * j] = np.eye(2)
        if (left[q] or right[q]) and q != anchor:
            Tm[2 * q + 1, c] = 1.0
            c += 1
    k = web.condense(K, Tm, 1)[0, 0]
    assert k == pytest.approx(E * T * W / L, rel=1e-9)


def test_pair_coupling_carries_the_condensed_stiffness_exactly():
    rng = np.random.default_rng(3)
    pts = rng.uniform(-2, 2, size=(6, 2))
    A = rng.normal(size=(12, 12))
    # A stiffness rigid motions do not load: project them out of a random PSD matrix.
    rig = np.zeros((12, 3))
    rig[0::2, 0], rig[1::2, 1] = 1, 1
    rig[0::2, 2], rig[1::2, 2] = -pts[:, 1], pts[:, 0]
    P = np.eye(12) - rig @ np.linalg.pinv(rig)
    K = P @ A @ A.T @ P
    pairs, Q = web.pair_coupling(pts, K)
    B = np.zeros((len(pairs), 12))
    for r, (i, j) in enumerate(pairs):
        e = (pts[j] - pts[i]) / np.linalg.norm(pts[j] - pts[i])
        B[r, 2 * i:2 * i + 2], B[r, 2 * j:2 * j + 2] = -e, e
    assert np.allclose(B.T @ Q @ B, K, atol=1e-9 * np.abs(K).max())
    assert np.linalg.eigvalsh(Q).min() > -1e-9 * np.abs(Q).max()


@pytest.fixture(scope="module")
def boom():
    """The default design's 3-module 111 with the vertex membranes."""
    return build(default_params(), ("111",) * 3, vertex_web="membrane")


def test_the_model_has_a_membrane_at_every_vertex_and_no_web_bars_there(boom):
    m = boom.model
    # 3 x 3 mid vertices and 2 x 3 interface vertices (eight strip ends each), 2 x 3 end-ring vertices
    # (six: four strip ends and the two half channels' ground nodes).
    counts = sorted(len(set(w.tolist())) for w in m.webs)
    assert counts == [6] * 6 + [8] * 15
    assert len(boom.patches) == 21
    # The only web bars left are at the base middles of the horizontal creases (no vertex there).
    old = build(default_params(), ("111",) * 3)
    assert 0 < len(boom.groups["web"][0]) < len(old.groups["web"][0]) / 3
    assert set(np.unique(m.webs)) <= set(np.flatnonzero(~boom.panel_node))


def test_the_mid_vertex_patch_is_its_outline_less_two_holes(boom):
    """A mid vertex: the decagon of its eight strip ends and two apex corners (every facet shrunk by
    half a channel, ``d1 / 2`` and ``d2 / 2``), less two holes of diameter r1 centred ``s`` either side."""
    p = default_params()
    beta = math.radians(p.beta_deg)
    h1, h2 = p.d1_mm / 2, p.d2_mm / 2
    acute_x = (h1 + h2 * math.cos(beta)) / math.sin(beta)          # the rhombus facets' shrunk corner
    apex_y = h1 / math.sin(math.pi / 2 - beta)                     # the apex facets' shrunk corner
    s0 = acute_x * math.cos(beta) + h2 * math.sin(beta)            # where both panels of a strip begin
    leg = s0 * np.array([math.cos(beta), -math.sin(beta)]) + h1 * np.array([-math.sin(beta), -math.cos(beta)])
    quarter = [(acute_x, -h2), tuple(leg), (0.0, -apex_y)]
    outline = np.array(quarter + [(-x, y) for x, y in quarter[1::-1]]
                       + [(-x, -y) for x, y in quarter] + [(x, -y) for x, y in quarter[1::-1]])
    closed = shapely.Polygon(outline).area - 2 * math.pi * (p.r1_mm / 2) ** 2
    mid = [pt for pt in boom.patches if len(pt.masters) == 8 and pt.area_mm2 < closed * 1.01]
    assert mid and mid[0].area_mm2 == pytest.approx(closed, rel=5e-3)
    ev = np.linalg.eigvalsh(mid[0].stiffness)
    assert np.abs(ev[:3]).max() < 1e-6 * ev[-1]                     # three rigid motions (round-off)
    assert ev[3] > 1e-3 * ev[-1]                                    # and nothing else is free
    # The mirror through the vertex's vertical line swaps its left and right halves alike.
    K, xy = mid[0].stiffness, mid[0].masters
    perm = [int(np.argmin(np.linalg.norm(xy - [-x, y], axis=1))) for x, y in xy]
    P = np.zeros((16, 16))
    for i, j in enumerate(perm):
        P[2 * j, 2 * i], P[2 * j + 1, 2 * i + 1] = -1.0, 1.0
    assert np.allclose(P @ K @ P.T, K, atol=2e-2 * np.abs(K).max())


def test_the_membrane_element_force_and_tangent_are_its_energy_derivatives(boom):
    m = boom.model
    only = Model(x0=m.x0, bars=m.bars[:0], bar_k=m.bar_k[:0], hinges=m.hinges[:0], hinge_k=m.hinge_k[:0],
                 hinge_rest=m.hinge_rest[:0], fixed=[], webs=m.webs, web_pairs=m.web_pairs, web_q=m.web_q)
    rng = np.random.default_rng(0)
    u = 0.05 * rng.normal(size=only.n_dofs)
    v = rng.normal(size=only.n_dofs)
    e, f, K = internal(only, u)
    h = 1e-6
    ep, fp, _ = internal(only, u + h * v)
    em, fm, _ = internal(only, u - h * v)
    assert (ep - em) / (2 * h) == pytest.approx(f @ v, rel=1e-6)
    assert np.linalg.norm((fp - fm) / (2 * h) - K @ v) < 1e-5 * np.linalg.norm(K @ v)
    # A rigid motion in 3-D stores nothing.
    R = Rotation.from_rotvec([0.4, -0.7, 0.2]).as_matrix()
    x = m.x0 @ R.T + np.array([3.0, -1.0, 2.0])
    assert internal(only, (x - m.x0).ravel())[0] < 1e-10


def test_a_flat_membrane_in_3d_has_the_condensed_stiffness_in_plane():
    """A square's patch condensed onto its four corners, set in a tilted plane: the model's tangent
    in the plane is the condensed matrix, and nothing resists motion out of the plane (a membrane)."""
    sq = np.array([[0, 0], [2, 0], [2, 1.5], [0, 1.5]], float)
    pt = web.patch(sq, [0, 1, 2, 3], [0, 1, 2, 3], [(1.0, 0.75, 0.6)], E, NU, T, h_mm=0.15)
    assert pt.area_mm2 == pytest.approx(3.0 - math.pi * 0.09, rel=2e-3)
    R = Rotation.from_rotvec([0.3, 0.2, 0.9]).as_matrix()
    x3 = np.c_[sq, np.zeros(4)] @ R.T
    wm = web.membrane_arrays([([0, 1, 2, 3], pt.pairs, pt.coupling)])
    m = Model(x0=x3, bars=np.zeros((0, 2)), bar_k=[], hinges=np.zeros((0, 4)), hinge_k=[], hinge_rest=[],
              fixed=[], **wm)
    K = internal(m, np.zeros(12))[2].toarray()
    inplane = np.kron(np.eye(4), R[:, :2])                             # (12, 8): flat motion -> 3-D
    assert np.allclose(inplane.T @ K @ inplane, pt.stiffness, atol=1e-9 * np.abs(pt.stiffness).max())
    normal = np.kron(np.eye(4), R[:, 2:])
    assert np.allclose(K @ normal, 0.0, atol=1e-9 * np.abs(K).max())


def test_vertex_web_is_checked():
    with pytest.raises(ParamError, match="vertex_web"):
        build(default_params(), ("111",) * 3, vertex_web="plate")


class _Reached(Exception):
    """Raised by a stand-in solver to hand back what the test under it was given."""


def test_compression_hands_its_model_options_on_to_the_model(monkeypatch):
    """``compression``'s ``vertex_web``, ``wall_contact`` and ``facet_contact`` reach the model the plate
    presses (the stroke itself stood in for, stress free: only what it is handed is looked at)."""
    from yoshifab.mechanics import loadtests

    def grab(model, *args, **kwargs):
        raise _Reached(model)

    monkeypatch.setattr(loadtests, "plate_stroke", grab)
    p = default_params()

    def model_of(**options):
        with pytest.raises(_Reached) as got:
            loadtests.compression(p, "110,110,110", stroke_mm=0.1, annealed=False, **options)
        return got.value.args[0]

    plain = model_of()
    assert len(plain.webs) == 0 and len(plain.stops) == 0
    membrane = model_of(vertex_web="membrane")
    assert len(membrane.webs) == 21 and len(membrane.stops) == 0     # a membrane at each of the 21 vertices
    walls = model_of(wall_contact=True)
    assert len(walls.webs) == 0 and len(walls.stops) == 66           # one stop per interior crease segment
    faces = model_of(facet_contact=True)
    assert len(faces.stops) == 9                                      # per folded rhombus: 2 strip segments + apex
    both = model_of(vertex_web="membrane", wall_contact=True, facet_contact=True)
    assert len(both.webs) == 21 and len(both.stops) == 66 + 9


def test_bending_hands_the_vertex_web_on_to_the_rig(monkeypatch):
    import importlib

    bending = importlib.import_module("yoshifab.mechanics.bending")  # the module, not the function

    def grab(*args, **kwargs):
        raise _Reached(kwargs)

    monkeypatch.setattr(bending, "deploy", grab)
    with pytest.raises(_Reached) as got:
        bending.bending(default_params(), "111", "valley", vertex_web="membrane", wall_contact=True)
    assert got.value.args[0]["vertex_web"] == "membrane" and got.value.args[0]["wall_contact"] is True
    with pytest.raises(_Reached) as got:
        bending.bending(default_params(), "111", "valley")
    assert got.value.args[0]["vertex_web"] == "bars" and got.value.args[0]["wall_contact"] is False


def test_a_patch_is_no_stiffer_than_a_uniform_strain_allows(boom):
    """The condensed stiffness is the least energy over the patch's motions with the strip ends given:
    moved as a uniform dilation (an admissible field: the panels' edges and the strips' end lines carry
    it exactly), each patch stores at most ``t A 2 E / (1 - nu)`` (the uniform field's energy), and, its
    holes and free rims relaxing, less. (The bars' web, ``E t3 d / gap`` between every two strip ends,
    stores 13x this bound at the default design's mid vertex: benchmarks/mechanics_vertex_web.py.)"""
    p = default_params()
    E_, nu = p.tpu.youngs_modulus_MPa, p.tpu.poisson_ratio
    for pt in boom.patches:
        u = pt.masters.ravel()
        bound = p.t3_mm * pt.area_mm2 * 2 * E_ / (1 - nu)
        assert 0.2 * bound < u @ pt.stiffness @ u < bound


@pytest.mark.slow
def test_the_pure_tpu_111_does_not_hold_the_annealing_prestress_on_the_membrane():
    """The fifth round's finding (docs/mechanics.md): on the membrane, the pure-TPU 111 folds by itself
    before the full annealing prestress (at ~48 % of it), for any TPU modulus (every stiffness and the
    prestress scale with it), so the membrane cannot be the default while the anneal is the folded state's."""
    from yoshifab.errors import GeometryError
    from yoshifab.mechanics.prestress import deploy
    from yoshifab.params import load_profile, make_params

    with pytest.raises(GeometryError, match="does not settle"):
        deploy(make_params(load_profile("table2-tpu")), ("111",) * 3, vertex_web="membrane")
    # The nylon + TPU sample holds it.
    dep = deploy(default_params(), ("111",) * 3, vertex_web="membrane")
    assert dep.settle_mm < 0


def test_settle_by_is_checked_and_changes_nothing_where_the_continuation_holds():
    from yoshifab.mechanics.prestress import deploy

    with pytest.raises(ParamError, match="settle_by"):
        deploy(default_params(), ("111",) * 3, settle_by="jump")
    plain = deploy(default_params(), ("111",) * 3)
    descent = deploy(default_params(), ("111",) * 3, settle_by="descent")
    assert plain.held_fraction == descent.held_fraction == 1.0
    assert np.array_equal(plain.u, descent.u)


@pytest.mark.slow
def test_the_pure_tpu_111_on_the_membrane_lands_in_a_stable_111_past_its_branch():
    """The sixth round's finding (docs/mechanics.md): where the continuation's symmetric branch loses
    stability (~49 % of the prestress), a stable equilibrium at the whole prestress lies downhill, and it
    is still a 111 (every module within 1 mm of its kinematic height), not a folded boom."""
    from yoshifab.mechanics.elements import free_dofs
    from yoshifab.mechanics.newton import Space
    from yoshifab.mechanics.prestress import deploy
    from yoshifab.params import load_profile, make_params

    p = make_params(load_profile("table2-tpu"))
    dep = deploy(p, ("111",) * 3, vertex_web="membrane", wall_contact=True, settle_by="descent")
    assert 0.3 < dep.held_fraction < 0.7
    m = dep.boom.model
    _, f, K = internal(m, np.asarray(dep.u))
    free = free_dofs(m)                                               # the top ring stands free along z
    assert 3 * dep.boom.top[0] + 2 in free
    assert np.abs(f[free]).max() < 1e-5 * np.abs(f).max() + 1e-6    # an equilibrium
    assert Space(m.n_dofs, free).factorize(K).negative == 0           # a stable one
    x = m.x0 + dep.u.reshape(-1, 3)
    height = x[dep.boom.top, 2].mean() - x[dep.boom.bottom, 2].mean()
    kinematic = m.x0[dep.boom.top, 2].mean() - m.x0[dep.boom.bottom, 2].mean()
    assert 0 < kinematic - height < 3.0                               # settled a little, still a 111
