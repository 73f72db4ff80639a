"""The element kernels' numerics (yoshifab.mechanics.elements) against the formulas they replace.

``dihedral_derivatives`` writes the Jacobians of the wings' normals out block by block, and
``internal`` spreads each bar's six distinct tangent entries into the CSR slots by one sparse product:
both must give what the plain formulas give (Liu & Paulino's product rule through constant
selection matrices and ``np.cross``; a COO sum of every element's full block), to rounding, on
random configurations, and the force and tangent must be the energy's derivatives (central
differences), stops and membranes included.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from yoshifab.mechanics.elements import (Model, dihedral, dihedral_derivatives, energy, internal, rows_cross,
                                         rows_dot, rows_norm)


def _cross_matrix(v):
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1), np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def _reference_derivatives(x, hinges):
    """The dihedral angle, gradient and Hessian by the product rule through selection matrices."""
    i, j, k, l = hinges.T
    a, b, c = x[i] - x[j], x[k] - x[j], x[k] - x[l]
    m, n = np.cross(a, b), np.cross(b, c)
    dot = lambda p, q: np.einsum("ij,ij->i", p, q)  # noqa: E731
    theta = np.mod(np.where(dot(m, c) < 0, -1.0, 1.0)
                   * np.arccos(np.clip(dot(m, n) / np.linalg.norm(m, axis=1) / np.linalg.norm(n, axis=1), -1, 1)),
                   2 * np.pi)
    mm, nn, bb = dot(m, m), dot(n, n), dot(b, b)
    lb = np.sqrt(bb)
    A, B = dot(a, b) / bb, dot(c, b) / bb
    gi, gl = (lb / mm)[:, None] * m, -(lb / nn)[:, None] * n
    gj, gk = (A - 1)[:, None] * gi - B[:, None] * gl, (B - 1)[:, None] * gl - A[:, None] * gi
    eye, zero = np.eye(3), np.zeros((3, 3))
    Da, Db, Dc = (np.hstack([eye, -eye, zero, zero]), np.hstack([zero, -eye, eye, zero]),
                  np.hstack([zero, zero, eye, -eye]))
    Dm = -_cross_matrix(b) @ Da + _cross_matrix(a) @ Db
    Dn = -_cross_matrix(c) @ Db + _cross_matrix(b) @ Dc
    Dlb = (b @ Db) / lb[:, None]
    Dmm, Dnn = 2 * np.einsum("hi,hij->hj", m, Dm), 2 * np.einsum("hi,hij->hj", n, Dn)
    outer = lambda p, q: p[:, :, None] * q[:, None, :]  # noqa: E731
    Dgi = (outer(m, Dlb) + lb[:, None, None] * Dm) / mm[:, None, None] - outer(gi, Dmm / mm[:, None])
    Dgl = -(outer(n, Dlb) + lb[:, None, None] * Dn) / nn[:, None, None] - outer(gl, Dnn / nn[:, None])
    Dbb = 2 * (b @ Db)
    DA = ((b @ Da) + (a @ Db)) / bb[:, None] - (A / bb)[:, None] * Dbb
    DB = ((b @ Dc) + (c @ Db)) / bb[:, None] - (B / bb)[:, None] * Dbb
    Dgj = outer(gi, DA) + (A - 1)[:, None, None] * Dgi - outer(gl, DB) - B[:, None, None] * Dgl
    Dgk = outer(gl, DB) + (B - 1)[:, None, None] * Dgl - outer(gi, DA) - A[:, None, None] * Dgi
    hess = np.concatenate([Dgi, Dgj, Dgk, Dgl], axis=1).reshape(-1, 12, 12)
    return theta, np.concatenate([gi, gj, gk, gl], axis=1), 0.5 * (hess + hess.transpose(0, 2, 1))


def _random_hinges(rng, count=200):
    """Random hinges (wings well off their axes) on random nodes, each hinge its own four nodes."""
    x = rng.normal(size=(4 * count, 3)) * rng.uniform(0.1, 30.0, size=(4 * count, 1))
    return x, np.arange(4 * count).reshape(count, 4)


def test_row_kernels_are_numpys():
    rng = np.random.default_rng(0)
    p, q = rng.normal(size=(500, 3)), rng.normal(size=(500, 3))
    np.testing.assert_allclose(rows_cross(p, q), np.cross(p, q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(rows_dot(p, q), np.einsum("ij,ij->i", p, q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(rows_norm(p), np.linalg.norm(p, axis=1), rtol=1e-15, atol=0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_dihedral_derivatives_equal_the_product_rule_through_selection_matrices(seed):
    x, hinges = _random_hinges(np.random.default_rng(seed))
    theta, grad, hess = dihedral_derivatives(x, hinges)
    t0, g0, h0 = _reference_derivatives(x, hinges)
    np.testing.assert_allclose(theta, t0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(dihedral(x, hinges), t0, rtol=0, atol=1e-12)
    scale = np.abs(g0).max(axis=1, keepdims=True)
    assert np.all(np.abs(grad - g0) <= 1e-10 * scale)
    hscale = np.abs(h0).reshape(len(h0), -1).max(axis=1)[:, None, None]
    assert np.all(np.abs(hess - h0) <= 1e-10 * hscale)
    assert np.array_equal(hess, hess.transpose(0, 2, 1))


def test_dihedral_hessian_is_the_gradients_central_difference():
    rng = np.random.default_rng(4)
    x, hinges = _random_hinges(rng, 40)
    _, _, hess = dihedral_derivatives(x, hinges)
    h = 1e-6
    for dof in range(12):
        node, axis = divmod(dof, 3)
        xp, xm = x.copy(), x.copy()
        xp[hinges[:, node], axis] += h
        xm[hinges[:, node], axis] -= h
        fd = (dihedral_derivatives(xp, hinges, hessian=False)[1] - dihedral_derivatives(xm, hinges, hessian=False)[1]) / (2 * h)
        scale = np.abs(hess).reshape(len(hess), -1).max(axis=1)[:, None]
        assert np.all(np.abs(hess[:, :, dof] - fd) <= 1e-5 * scale + 1e-9)


def _reference_tangent(model, u):
    """Every bar's and hinge's full block summed by a COO -> CSR conversion (the plain assembly)."""
    x = model.x0 + u.reshape(-1, 3)
    rows, cols, vals = [], [], []
    p, q = model.bars.T
    d = x[q] - x[p]
    L = np.linalg.norm(d, axis=1)
    e = d / L[:, None]
    t = model.bar_k * (L - model.bar_rest_mm)
    kb = (model.bar_k - t / L)[:, None, None] * e[:, :, None] * e[:, None, :] + (t / L)[:, None, None] * np.eye(3)
    blocks = np.block([[kb, -kb], [-kb, kb]])
    dofs = (3 * model.bars[:, :, None] + np.arange(3)).reshape(-1, 6)
    for blk, dd in ((blocks, dofs),):
        rows.append(np.repeat(dd, dd.shape[1], axis=1).ravel())
        cols.append(np.tile(dd, (1, dd.shape[1])).ravel())
        vals.append(blk.ravel())
    theta, grad, hess = _reference_derivatives(x, model.hinges)
    k = model.hinge_k[:, None, None] * grad[:, :, None] * grad[:, None, :] + \
        (model.hinge_k * (theta - model.hinge_rest))[:, None, None] * hess
    dofs = (3 * model.hinges[:, :, None] + np.arange(3)).reshape(-1, 12)
    rows.append(np.repeat(dofs, 12, axis=1).ravel())
    cols.append(np.tile(dofs, (1, 12)).ravel())
    vals.append(k.ravel())
    n = model.n_dofs
    return sp.csr_array(sp.coo_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)))


def _boom(**kw):
    from yoshifab.mechanics.model import build
    from yoshifab.params import default_params

    return build(default_params(), ("111",) * 3, **kw).model


def test_slotted_assembly_equals_the_coo_sum_of_full_blocks():
    m = _boom()
    rng = np.random.default_rng(5)
    for scale in (0.0, 0.05, 0.3):
        u = scale * rng.normal(size=m.n_dofs)
        _, _, K = internal(m, u)
        want = _reference_tangent(m, u).toarray()
        assert np.abs(K.toarray() - want).max() <= 1e-12 * np.abs(want).max()
        assert K.has_canonical_format and abs(K - K.T).max() <= 1e-13 * np.abs(want).max()


def test_force_and_tangent_are_the_energys_derivatives_with_stops_and_membranes():
    """On the boom with its walls' stops and vertex membranes (every element kind), pressed so that
    stops are engaged: the force against central differences of ``energy``, and the tangent against
    central differences of the force, along random directions."""
    m = _boom(wall_contact=True, vertex_web="membrane")
    assert len(m.stops) and len(m.webs)
    rng = np.random.default_rng(6)
    from yoshifab.mechanics.elements import stop_folds

    u = 0.4 * rng.normal(size=m.n_dofs)
    u[m.fixed] = 0.0
    x = m.x0 + u.reshape(-1, 3)
    assert np.any(stop_folds(m, x) > m.stop_angle)          # some stops are engaged
    e, f, K = internal(m, u)
    assert e == pytest.approx(energy(m, u), rel=1e-12)
    h = 1e-6
    for _ in range(4):
        v = rng.normal(size=m.n_dofs)
        v /= np.linalg.norm(v)
        de = (energy(m, u + h * v) - energy(m, u - h * v)) / (2 * h)
        assert de == pytest.approx(float(f @ v), rel=1e-5, abs=1e-6 * np.linalg.norm(f))
        df = (internal(m, u + h * v)[1] - internal(m, u - h * v)[1]) / (2 * h)
        assert np.linalg.norm(df - K @ v) <= 1e-5 * np.linalg.norm(K @ v) + 1e-6


def test_a_model_without_bars_or_hinges_assembles():
    x0 = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    hinge_only = Model(x0, np.zeros((0, 2)), [], [[2, 0, 1, 3]], [1.0], dihedral(x0, np.array([[2, 0, 1, 3]])), [])
    e, f, K = internal(hinge_only, np.zeros(12))
    assert e == 0.0 and not f.any() and K.shape == (12, 12)
    bar_only = Model(x0, [[0, 1]], [2.0], np.zeros((0, 4)), [], [], [])
    u = np.zeros(12)
    u[3] = 0.1                                               # the bar stretched by 0.1 along x
    e, f, K = internal(bar_only, u)
    assert e == pytest.approx(0.5 * 2.0 * 0.01) and f[3] == pytest.approx(0.2) and K[[3], [3]][0] == pytest.approx(2.0)
