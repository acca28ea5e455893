"""The inverse retrieval's normal equations from the texel modes' Grams (analysis.inversion.texel_modes): the
whitened texel Jacobian is J_u = W sum_j Phi_j diag(c_j) with c = U^T a, so J_u^T J_u = sum_jl diag(c_j) G_jl
diag(c_l) with G_jl = Phi_j^T W^2 Phi_l, and J_u^T V = sum_j diag(c_j) Phi_j^T W V; checked against J_u built
explicitly from the modes (an independent dense computation), with every mode and with the leading ones."""
import numpy as np
import pytest

from mitsuba_ir.analysis.inversion import texel_modes as TM


def _operator(q=300, n=40, K=6, p=4, seed=1, fall=20.0):
    """A TexelOperator of random modes whose norms fall by ``fall`` from one to the next (as the PSF's spectral
    modes do) and an orthonormal random basis."""
    rng = np.random.default_rng(seed)
    modes = tuple((rng.standard_normal((q, n)) * fall ** -j).astype(np.float32) for j in range(p))
    basis = np.linalg.qr(rng.standard_normal((K, K)))[0][:, :p]
    return TM.TexelOperator(modes, basis, np.zeros((K, q)), np.arange(n), 0.0), rng


def _dense_jacobian(op, a, w, modes=None):
    """W sum_j Phi_j diag(c_j) over ``modes`` (default all), in float64 from the stored float32 modes."""
    c = op.basis.T @ a
    js = range(op.n_modes) if modes is None else range(modes)
    return w[:, None] * sum(op.modes[j].astype(float) * c[j][None, :] for j in js)


def test_transpose_apply_is_each_modes_transpose_product():
    op, rng = _operator()
    y = rng.standard_normal((op.modes[0].shape[0], 3))
    got = op.transpose_apply(y)
    assert got.shape == (op.n_modes, op.modes[0].shape[1], 3)
    for j in range(op.n_modes):
        np.testing.assert_allclose(got[j], op.modes[j].astype(float).T @ y, rtol=1e-12, atol=1e-12)


def test_transpose_apply_spans_several_row_blocks(monkeypatch):
    """Row blocks of the float64 copies: every block counted once (a window of 1000 rows, blocks of 256)."""
    monkeypatch.setattr(TM, "_ROWS", 256)
    op, rng = _operator(q=1000)
    y = rng.standard_normal((1000, 2))
    got = op.transpose_apply(y)
    for j in range(op.n_modes):
        np.testing.assert_allclose(got[j], op.modes[j].astype(float).T @ y, rtol=1e-12, atol=1e-12)
    b = rng.uniform(1, 2, (op.basis.shape[0], op.modes[0].shape[1]))
    c = op.coefficients(b)
    ref = sum(op.modes[j].astype(float) @ c[j] for j in range(op.n_modes))
    np.testing.assert_allclose(op.apply(b), ref, rtol=1e-12)


def test_gram_hessian_with_every_mode_is_the_dense_normal_matrix():
    op, rng = _operator()
    a = rng.uniform(0.5, 2.0, (op.basis.shape[0], op.modes[0].shape[1]))
    w = rng.uniform(0.1, 1.0, op.modes[0].shape[0])
    w[::7] = 0.0  # pixels outside the mask
    J = _dense_jacobian(op, a, w)
    H = op.gram_hessian(a, w, n_modes=op.n_modes)
    assert H.dtype == np.float64 and H.shape == (J.shape[1],) * 2
    np.testing.assert_allclose(H, J.T @ J, rtol=2e-5, atol=2e-5 * np.abs(J.T @ J).max())
    np.testing.assert_allclose(H, H.T, rtol=1e-6, atol=1e-6 * np.abs(H).max())  # to float32 rounding


def test_gram_hessian_from_the_leading_modes_is_their_jacobians_normal_matrix():
    """With the leading two of four modes: exactly J'^T J' of the two-mode Jacobian, and off the full one by the
    neglected modes' share (norms falling 20x per mode: ~2 x 20^-2 of the Frobenius norm)."""
    op, rng = _operator()
    a = rng.uniform(0.5, 2.0, (op.basis.shape[0], op.modes[0].shape[1]))
    w = rng.uniform(0.1, 1.0, op.modes[0].shape[0])
    H2 = op.gram_hessian(a, w, n_modes=2)
    J2 = _dense_jacobian(op, a, w, modes=2)
    np.testing.assert_allclose(H2, J2.T @ J2, rtol=2e-5, atol=2e-5 * np.abs(J2.T @ J2).max())
    J = _dense_jacobian(op, a, w)
    err = np.linalg.norm(H2 - J.T @ J) / np.linalg.norm(J.T @ J)
    assert 1e-4 < err < 2e-2
    assert np.linalg.eigvalsh(H2).min() > -1e-6 * np.abs(H2).max()  # J'^T J': positive semi-definite
    # the default count
    np.testing.assert_array_equal(op.gram_hessian(a, w), op.gram_hessian(a, w, n_modes=TM.GRAM_MODES))


def test_grams_are_kept_for_the_same_weights_and_rebuilt_for_others():
    op, rng = _operator()
    w = rng.uniform(0.1, 1.0, op.modes[0].shape[0])
    g1 = op.grams(w)
    assert op.grams(w.copy()) is g1  # the same weights: no second product
    assert sorted(g1) == [(0, 0), (0, 1), (1, 1)]
    assert all(g.dtype == np.float32 and g.shape == (40, 40) for g in g1.values())  # n^2 float32 each (memory)
    w2 = w.copy()
    w2[3] *= 2
    g2 = op.grams(w2)
    assert g2 is not g1
    x = [op.modes[j] * w2[:, None].astype(np.float32) for j in range(2)]
    np.testing.assert_allclose(g2[0, 1], x[0].T @ x[1], rtol=1e-5, atol=1e-5 * np.abs(g2[0, 1]).max())
    assert sorted(op.grams(w2, n_modes=9)) == [(j, k) for j in range(4) for k in range(j, 4)]  # at most every mode


@pytest.mark.parametrize("seed", [2, 3])
def test_the_iterations_gradient_is_exact(seed):
    """The step's gradient J_u^T r from the modes' transposes equals the dense Jacobian's (to 1e-10): the optimum
    the iterations find is the exact misfit's; only the curvature is approximated."""
    op, rng = _operator(seed=seed)
    a = rng.uniform(0.5, 2.0, (op.basis.shape[0], op.modes[0].shape[1]))
    w = rng.uniform(0.1, 1.0, op.modes[0].shape[0])
    r = rng.standard_normal(op.modes[0].shape[0])
    c = op.coefficients(a)
    g = np.einsum("jn,jnm->nm", c, op.transpose_apply((w * r)[:, None]))[:, 0]
    np.testing.assert_allclose(g, _dense_jacobian(op, a, w).T @ r, rtol=1e-10, atol=1e-10)
