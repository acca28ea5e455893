"""The sky profile's weighted sums (physics.analytic.profile_weights) against the radiances they stand for; the
shipped atmosphere read once (physics.atmosphere.default)."""
import numpy as np
import pytest

from mitsuba_ir.physics import analytic as an

PZ = (0.0, 20.0, 45.0, 80.0, 90.0, 100.0, 150.0, 180.0)


@pytest.mark.parametrize("interpolate", [True, False])
def test_profile_weights_give_the_weighted_sum_of_the_interpolated_radiances(interpolate):
    rng = np.random.default_rng(3)
    P = rng.uniform(0.1, 2.0, (len(PZ), 7))
    z = np.concatenate([rng.uniform(-5.0, 185.0, 200), PZ, [10.0, 30.0, 60.0, 150.0]])  # clamped ends, nodes, edges
    w = rng.normal(size=z.size)
    edges = (10.0, 30.0, 60.0, 90.0, 150.0, 170.0, 175.0)
    want = w @ an.profile_at(z, PZ, P, interpolate, edges)
    got = an.profile_weights(w, z, len(PZ), PZ, interpolate, edges) @ P
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)


def test_irradiance_of_a_sky_linear_in_cos_zenith_is_the_closed_form():
    # L = a + b cos z on the profile nodes, linear between them in z (not in cos z): the quadrature integrates the
    # interpolated sky; on a fine grid of nodes that converges to pi a + (2 pi / 3) b for the upward normal
    pz = np.linspace(0.0, 180.0, 721)
    a, b = 1.0, 0.5
    P = (a + b * np.cos(np.radians(pz)))[:, None]
    e = an.irradiance(pz, P, 0.0, nodes=4)[0]
    assert e == pytest.approx(np.pi * a + 2 * np.pi / 3 * b, rel=1e-5)


def test_the_shipped_atmosphere_is_read_once_and_cannot_be_changed_by_a_caller():
    from mitsuba_ir.physics import atmosphere as atm

    a = atm.default()
    assert atm.default() is a
    tau0 = a.tau.copy()
    with pytest.raises(ValueError):
        a.tau[:] = 0.0
    with pytest.raises(ValueError):
        a.incident[0, 0] = 1.0
    np.testing.assert_array_equal(atm.default().tau, tau0)
    assert atm.default("none") is not a
