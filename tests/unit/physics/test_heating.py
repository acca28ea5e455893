"""The laser-heating model (mitsuba_ir.physics.heating) against closed forms: the thin plate under a Gaussian source
without losses (the Green's function integrated over time), the steady state with linear losses (the Hankel
transform), energy conservation at every step, the orders of convergence in space and time, stability at any
step, and Kirchhoff's absorptivity."""
import math
import re

import numpy as np
import pytest

from mitsuba_ir.physics import heating as H

AL = H.MATERIALS["al2024-t3"]
D, W, P, ALPHA = 2e-3, 0.05, 2000.0, 0.5  # skin [m], beam 1/e^2 radius [m], power [W], absorptivity
NO_LOSS = H.Skin(material=AL, thickness_m=D, emissivity=0.0, radiating_faces=0)


def _at(res, grid, k, r):
    """Temperature rise at the cell nearest (x = r, y = 0) and that cell's distance from the spot centre."""
    i, j = int(np.argmin(np.abs(grid.y_m))), int(np.argmin(np.abs(grid.x_m - r)))
    return res.T[k, i, j] - 300.0, math.hypot(grid.x_m[j], grid.y_m[i])


def test_thin_plate_without_losses_is_the_integrated_greens_function():
    """Crank-Nicolson on a 0.5 m plate at 4 mm (w/12.5), dt 50 ms: at t = 0.5, 1, 2 s and r = 0, w/2, w the rise
    equals alpha P/(4 pi k d) [E1(r^2/(2(s^2 + 2 kappa t))) - E1(r^2/(2 s^2))] within 1e-3 (measured <= 6.8e-4),
    and within 1e-3 of the peak rise out to 2 w (the far tail, 0.1 % of the peak, is where h^2 shows)."""
    g = H.ShellGrid.plate(0.5, 4e-3)
    res = H.solve(g, NO_LOSS, H.Beam(P, W), 2.0, 0.05, alpha=ALPHA, theta=0.5, save_every=10)
    assert list(np.round(res.times_s, 9)) == [0.0, 0.5, 1.0, 1.5, 2.0]
    for k in (1, 2, 4):
        t = res.times_s[k]
        peak = float(H.plate_temperature_rise(0.0, t, ALPHA * P, W, AL, D))
        for r in (0.0, W / 2, W, 1.5 * W, 2 * W):
            got, rr = _at(res, g, k, r)
            ref = float(H.plate_temperature_rise(rr, t, ALPHA * P, W, AL, D))
            assert abs(got - ref) <= 1e-3 * peak, (t, rr, got, ref)
            if r <= W:
                assert abs(got / ref - 1) <= 1e-3, (t, rr, got, ref)
    # the closed form's own limits: r -> 0 is the logarithm; t -> 0 is no rise
    assert float(H.plate_temperature_rise(1e-9, 1.0, 1.0, W, AL, D)) == pytest.approx(
        float(H.plate_temperature_rise(0.0, 1.0, 1.0, W, AL, D)), rel=1e-6)
    assert float(H.plate_temperature_rise(0.02, 0.0, 1.0, W, AL, D)) == 0.0


def test_steady_state_with_linear_losses_is_the_hankel_transform():
    """Convection from both faces (h = 25 W m^-2 K^-1: m^-1 = sqrt(k d / 2h) = 7 cm), backward Euler at 200 s steps to
    2000 s: the plate's steady rise equals the Hankel-transform solution within 3e-3 at r = 0 ... 4 w (measured
    1.0e-3 at the centre cell, 2.1e-3 at 4 w), and the closed form at r = 0 is its quadrature's limit."""
    skin = H.Skin(material=AL, thickness_m=D, emissivity=0.0, radiating_faces=0, h_w_m2_k=25.0, convecting_faces=2)
    g = H.ShellGrid.plate(0.8, 4e-3)
    res = H.solve(g, skin, H.Beam(P, W), 2000.0, 200.0, alpha=ALPHA, theta=1.0)
    kd = AL.conductivity_w_m_k * D
    for r in (0.0, W, 2 * W, 4 * W):
        got, rr = _at(res, g, -1, r)
        ref = float(H.plate_steady_rise(rr, ALPHA * P, W, kd, 50.0)[0])
        assert abs(got / ref - 1) < 3e-3, (rr, got, ref)
    assert float(H.plate_steady_rise(1e-7, 1.0, W, kd, 50.0)[0]) == pytest.approx(
        float(H.plate_steady_rise(0.0, 1.0, W, kd, 50.0)[0]), rel=1e-5)


def test_energy_is_conserved_at_every_step_with_radiation_convection_and_jitter():
    """On the cylinder (periodic around, insulated ends) with T^4 radiation, convection and a jittering beam at an
    oblique incidence: absorbed = stored + radiated + convected + conducted out (0 here) at every step, within 1e-6
    of the step's absorbed energy (measured ~1e-13); the jitter changes the field, not the balance."""
    skin = H.Skin(material=AL, thickness_m=D, emissivity=0.8, h_w_m2_k=10.0, environment_k=250.0, air_k=280.0)
    g = H.ShellGrid.cylinder(0.5, 0.3, 1e-2)
    beam = H.Beam(20e3, W, direction=(0.0, math.cos(1.076), math.sin(1.076)), jitter_m=0.01)
    res = H.solve(g, skin, beam, 1.0, 0.05, sr_b=0.05, theta=0.5, t0_k=300.0, seed=3)
    assert np.max(np.abs(res.energy_residual())) < 1e-6
    assert np.all(res.ledger["absorbed_j"] > 0) and np.max(np.abs(res.ledger["conducted_out_j"])) < 1e-9 * \
        res.ledger["absorbed_j"].max()
    still = H.solve(g, skin, H.Beam(20e3, W, direction=beam.direction), 1.0, 0.05, sr_b=0.05, theta=0.5, t0_k=300.0)
    assert not np.allclose(still.T[-1], res.T[-1]) and res.peak_temperature_k[-1] < still.peak_temperature_k[-1]


def test_orders_of_convergence_in_space_and_time():
    """Halving the cell (16, 8, 4 mm) divides the error at the spot centre against the closed form by ~4 (second
    order); halving the step divides the change in T by ~2 with backward Euler and ~4 with Crank-Nicolson."""
    errs = []
    for h in (16e-3, 8e-3, 4e-3):
        g = H.ShellGrid.plate(0.48, h)
        res = H.solve(g, NO_LOSS, H.Beam(P, W), 1.0, 0.025, alpha=ALPHA, theta=0.5)
        # the four cells around the centre (even counts): their mean against the closed form at their distance
        got, rr = _at(res, g, -1, 0.0)
        errs.append(abs(got - float(H.plate_temperature_rise(rr, 1.0, ALPHA * P, W, AL, D))))
    assert 3.0 < errs[0] / errs[1] < 5.0 and 3.0 < errs[1] / errs[2] < 5.0, errs
    g = H.ShellGrid.plate(0.4, 8e-3)
    for theta, order in ((1.0, 2.0), (0.5, 4.0)):
        peaks = [H.solve(g, NO_LOSS, H.Beam(P, W), 1.0, dt, alpha=ALPHA, theta=theta).peak_temperature_k[-1]
                 for dt in (0.2, 0.1, 0.05)]
        ratio = (peaks[1] - peaks[0]) / (peaks[2] - peaks[1])
        assert abs(ratio / order - 1) < 0.2, (theta, ratio)


def test_any_step_is_stable_and_the_absorptivity_is_kirchhoffs():
    """Backward Euler with one 100 s step of a radiating shell stays finite, above the surroundings and below the
    radiative equilibrium of the absorbed peak irradiance (alpha I0 = eps sigma (T^4 - T_env^4)); Kirchhoff's
    absorptivity is eps g(b, theta)/G(b): eps/G(b) at normal incidence, 0 at grazing for b > 0, within [0, 1]."""
    from mitsuba_ir.physics import sandford_robertson as sr

    skin = H.Skin(material=AL, thickness_m=D, emissivity=0.5, environment_k=300.0, air_k=300.0)
    g = H.ShellGrid.plate(0.3, 1e-2)
    res = H.solve(g, skin, H.Beam(P, W), 100.0, 100.0, alpha=ALPHA, theta=1.0)
    i0 = ALPHA * 2 * P / (math.pi * W ** 2)
    t_eq = (i0 / (skin.emissivity * H.SIGMA) + 300.0 ** 4) ** 0.25
    assert np.all(np.isfinite(res.T)) and 300.0 < res.peak_temperature_k[-1] < t_eq
    a = H.absorptivity(0.11, 0.05, np.array([1.0, 0.5, 0.0]))
    assert a[0] == pytest.approx(0.11 / sr.G(0.05), rel=1e-12) and a[2] == 0.0 and np.all((a >= 0) & (a <= 1))
    with pytest.raises(ValueError, match="thickness_m"):
        H.solve(g, H.Skin(thickness_m=-1.0, emissivity=0.5), H.Beam(P, W), 1.0, 0.1)
    with pytest.raises(ValueError, match="dt_s"):
        H.solve(g, skin, H.Beam(P, W), 1.0, float("nan"))
    with pytest.raises(ValueError, match="absorptivity"):
        H.solve(g, skin, H.Beam(P, W), 1.0, 0.5, alpha=1.5)


@pytest.mark.slow
def test_a_heating_run_becomes_the_missiles_texture_where_the_beam_hit(tmp_path, mi_spectral):
    """The last frame of a cylinder run as a temperature_map over the mesh's own UVs: its hottest texel is on the
    mesh within 2.5 cells of where the beam's axis meets the wall, for a beam aimed off the axis (the mesh's
    vertices and UVs, read back with trimesh);
    outside the computed stretch it holds the stretch's end temperatures; and a scene with the texture renders:
    its emission peaks at the hot-spot pixel the header names, within one FPA pixel."""
    import trimesh

    from mitsuba_ir.config.scenario import DEFAULT
    from mitsuba_ir.render.core import render_scene
    from mitsuba_ir.scene.builder import DetecConfig, write_scene_files

    sc = DEFAULT
    skin = H.Skin(material=AL, thickness_m=D, emissivity=0.5)
    el = math.radians(sc.elevation_deg)
    g = H.ShellGrid.cylinder(sc.target_radius_m, 0.8, 1e-2)
    res = H.solve(g, skin, H.Beam(35e3, 0.1, direction=(0, math.cos(el), math.sin(el))), 2.0, 0.1, theta=0.5)
    cfg = DetecConfig(scenario=sc, oversampling=1, spp=4, skin_temperature_file="skin.npy")
    write_scene_files(tmp_path, cfg)
    tex = H.texture(res, -1, sc.target_length_m, sc.hotspot_height_m, 2048)
    np.save(tmp_path / "skin.npy", tex)
    mesh = trimesh.load(tmp_path / cfg.mesh_file, process=False)
    # aimed 0.15 m towards +X (a mirrored texture would put the spot at -X): the beam axis meets the wall at
    # x = 0.15 m, y = -sqrt(R^2 - x^2), z = (y + R) tan(el)
    b = (0, math.cos(el), math.sin(el))
    off = H.solve(g, skin, H.Beam(35e3, 0.1, direction=b, offset_m=(0.15, 0.0, 0.0)), 2.0, 0.1, theta=0.5)
    tex_off = H.texture(off, -1, sc.target_length_m, sc.hotspot_height_m, 2048)
    y_hit = -math.sqrt(sc.target_radius_m ** 2 - 0.15 ** 2)
    want = np.array([0.15, y_hit, (y_hit + sc.target_radius_m) * math.tan(el)])
    r, c = np.unravel_index(np.argmax(tex_off), tex_off.shape)
    uv = np.array([(c + 0.5) / tex.shape[1], (r + 0.5) / tex.shape[0]])
    # the side's UVs are linear in azimuth and height between its bottom (v = 0) and top (v = 1) rings
    side = np.abs(mesh.vertex_normals[:, 2]) < 0.5
    V, UV = mesh.vertices[side], mesh.visual.uv[side]
    bottom, top = V[UV[:, 1] == 0], V[UV[:, 1] == 1]
    ring = bottom[np.argmin(np.abs(UV[UV[:, 1] == 0][:, 0] - uv[0]))]
    z = bottom[0, 2] + uv[1] * (top[0, 2] - bottom[0, 2])
    near = np.array([ring[0], ring[1], z])
    assert np.linalg.norm(near - want) < 2.5 * g.dx, (near, want)
    assert tex.max() == pytest.approx(res.peak_temperature_k[-1], abs=2.0) and tex[0].max() < 301.0
    rr = render_scene(tmp_path / "detec_mwir.xml", None, {"film_size": 256}, spp=4, bins=1)
    em = rr.image.layers["emission"][0]
    y, x = np.unravel_index(np.argmax(em), em.shape)
    fx, fy = rr.image.header.hotspot_film_px
    assert math.hypot(x + 0.5 - fx, y + 0.5 - fy) <= 1.5




def test_lengths_times_and_the_beam_refuse_zero():
    """Every length, time and the beam's radius must be > 0 (zero is refused, naming it); a beam of 0 W is allowed
    (the skin cools)."""
    for make, name in ((lambda: H.ShellGrid.cylinder(0.0, 0.3, 1e-2), "radius_m"),
                       (lambda: H.ShellGrid.cylinder(0.1, 0.0, 1e-2), "length_m"),
                       (lambda: H.ShellGrid.cylinder(0.1, 0.3, 0.0), "spacing_m"),
                       (lambda: H.ShellGrid.plate(0.0, 1e-2), "size_m"),
                       (lambda: H.ShellGrid.plate(0.3, 0.0), "spacing_m")):
        with pytest.raises(ValueError, match=name):
            make()
    g = H.ShellGrid.plate(0.3, 1e-2)
    for args, name in (((H.Beam(P, W), 0.0, 0.1), "dwell_s"), ((H.Beam(P, W), 1.0, 0.0), "dt_s"),
                       ((H.Beam(P, 0.0), 1.0, 0.1), "radius_m")):
        with pytest.raises(ValueError, match=name):
            H.solve(g, NO_LOSS, *args, alpha=ALPHA)
    cold = H.solve(g, H.Skin(material=AL, thickness_m=D, emissivity=0.5), H.Beam(0.0, W), 1.0, 0.5, alpha=ALPHA,
                   t0_k=400.0)
    assert cold.peak_temperature_k[-1] < 400.0 and np.all(cold.ledger["absorbed_j"] == 0)


def test_backward_euler_takes_the_source_at_each_steps_mid_time():
    """Backward Euler samples the beam at the middle of each step (the midpoint rule in time: second order for a
    smooth source): with the beam on from 0.349 s to 0.751 s and 0.1 s steps, it is on in the steps whose mid-times
    0.35 ... 0.75 fall in that window -- five steps, 0.5 s of absorbed power, where sampling at 0.45 or 0.55 of the
    step would count four (the step ends at 0.4 ... 0.8 also count four); Crank-Nicolson averages the step's ends."""
    g = H.ShellGrid.plate(0.3, 1e-2)
    beam = H.Beam(P, W, on_s=0.349, off_s=0.751)
    be = H.solve(g, NO_LOSS, beam, 1.0, 0.1, alpha=ALPHA, theta=1.0)
    on = be.ledger["absorbed_j"] > 0
    assert np.flatnonzero(on).tolist() == [3, 4, 5, 6, 7]
    per_step = be.ledger["absorbed_j"][on]
    assert np.allclose(per_step, per_step[0], rtol=1e-12)
    assert be.ledger["absorbed_j"].sum() == pytest.approx(5 * 0.1 * per_step[0] / 0.1, rel=1e-12)
    cn = H.solve(g, NO_LOSS, beam, 1.0, 0.1, alpha=ALPHA, theta=0.5)  # on at the ends 0.4 ... 0.7: half at 0.3-0.4, 0.7-0.8
    assert cn.ledger["absorbed_j"].sum() == pytest.approx(4 * per_step[0], rel=1e-12)


@pytest.mark.parametrize("spacing_m", [2e-2, 1.5e-2])  # a texel just before the seam (31 cells), just after (42)
def test_the_texture_is_periodic_across_the_seam(spacing_m):
    """A frame of a cylinder run onto the mesh's texture: around the cylinder the columns interpolate the grid's
    cells periodically (numpy's interp with period 2 pi as the independent route), the texels between the grid's
    last and first cells across the back (phi = +-pi) included; along the axis the stretch's rows as they are."""
    from mitsuba_ir.physics import mesh_uv as UV

    g = H.ShellGrid.cylinder(0.1, 0.3, spacing_m)
    rng = np.random.default_rng(5)
    T = 300.0 + 100.0 * rng.random((g.ny, g.nx))
    res = H.HeatResult(g, np.array([0.0]), T[None])
    length, height, segments = 0.3, 0.15, 200
    tex = H.texture(res, 0, length, height, segments, rows=g.ny)
    phi = UV.azimuth_from_facing(UV.texel_centres(g.nx), segments)  # one texture column per grid cell around
    x = (phi + math.pi) % (2 * math.pi) - math.pi
    xs = g.x_m / g.radius_m
    across = np.array([np.interp(x, xs, row, period=2 * math.pi) for row in T])  # (ny, nx)
    seam = (x > xs[-1]) | (x < xs[0])
    assert seam.sum() >= 1  # a texel lies across the seam
    y = UV.texel_centres(g.ny) * length - height
    want = np.stack([np.interp(y, g.y_m, across[:, j]) for j in range(g.nx)], axis=1)
    np.testing.assert_allclose(tex, want, rtol=1e-6)
    assert tex.dtype == np.float32  # (the temperature_map's texel type)
    # a mesh longer than the computed stretch: beyond it the stretch's end rows (insulated ends), or outside_k
    long_m, rows = 0.6, 30
    y = UV.texel_centres(rows) * long_m - 0.3
    assert y.min() < g.y_m.min() and y.max() > g.y_m.max()
    for outside in (None, 290.0):
        tex = H.texture(res, 0, long_m, 0.3, segments, rows=rows, outside_k=outside)
        lo = across[0] if outside is None else np.full(g.nx, outside)
        hi = across[-1] if outside is None else np.full(g.nx, outside)
        want = np.stack([np.interp(y, g.y_m, across[:, j], left=lo[j], right=hi[j]) for j in range(g.nx)], axis=1)
        np.testing.assert_allclose(tex, want, rtol=1e-6)


def test_skin_validation_names_each_parameter_at_its_bounds():
    """Each of the skin's parameters accepted at the edge of its physical range and refused just past it (or at a
    non-finite value), the message naming the parameter and the value given."""
    import dataclasses

    mat = H.SkinMaterial("low", 0.5, 0.5, 0.5, "a test material: k, rho, c of 0.5 are physical")
    base = dict(material=AL, thickness_m=D, emissivity=0.5)
    H.Skin(**{**base, "material": mat}).validate()  # below 1 in every material constant: fine
    ok = [dict(thickness_m=1e-6), dict(emissivity=0.0), dict(emissivity=1.0), dict(h_w_m2_k=0.0),
          dict(environment_k=0.0), dict(air_k=0.0), *[dict(radiating_faces=f) for f in (0, 1, 2)],
          *[dict(convecting_faces=f) for f in (0, 1, 2)]]
    for kw in ok:
        H.Skin(**{**base, **kw}).validate()
    bad = [("thickness_m", 0.0), ("thickness_m", math.inf), ("emissivity", -0.01), ("emissivity", 1.01),
           ("emissivity", math.nan), ("h_w_m2_k", -1.0), ("environment_k", -1.0), ("air_k", -1.0),
           ("air_k", math.nan), ("radiating_faces", 3), ("convecting_faces", 3), ("convecting_faces", -1)]
    for name, v in bad:
        with pytest.raises(ValueError, match=rf"^skin {name} = {re.escape(repr(v))} is out of range$"):
            H.Skin(**{**base, name: v}).validate()
    for name in ("conductivity_w_m_k", "density_kg_m3", "heat_capacity_j_kg_k"):
        for v in (0.0, math.nan):
            with pytest.raises(ValueError, match=rf"^skin {name} = {re.escape(repr(v))} is out of range$"):
                H.Skin(**{**base, "material": dataclasses.replace(AL, **{name: v})}).validate()


def test_conduction_operator_has_the_discrete_cosine_modes():
    """The conduction operator's eigenvectors in closed form: on the cylinder (periodic around) cos(2 pi m i / nx)
    with eigenvalue -k d (dy/dx) (2 - 2 cos(2 pi m / nx)) across, on the plate (insulated edges) cos(pi m (i + 1/2)
    / n) with -k d (dy/dx) (2 - 2 cos(pi m / n)); along the axis (insulated ends) the plate's modes in j."""
    kd = AL.conductivity_w_m_k * D
    for g, m_x, m_y in ((H.ShellGrid.cylinder(0.1, 0.2, 2e-2), 3, 2), (H.ShellGrid.plate(0.2, 2e-2), 3, 2)):
        i, j = np.arange(g.nx), np.arange(g.ny)
        if g.periodic:
            vx, lx = np.cos(2 * math.pi * m_x * i / g.nx), 2 - 2 * math.cos(2 * math.pi * m_x / g.nx)
        else:
            vx, lx = np.cos(math.pi * m_x * (i + 0.5) / g.nx), 2 - 2 * math.cos(math.pi * m_x / g.nx)
        vy, ly = np.cos(math.pi * m_y * (j + 0.5) / g.ny), 2 - 2 * math.cos(math.pi * m_y / g.ny)
        v = np.outer(vy, vx).ravel()
        want = -kd * (g.dy / g.dx * lx + g.dx / g.dy * ly) * v
        np.testing.assert_allclose(g.laplacian(kd) @ v, want, atol=1e-9 * np.abs(want).max())
        assert g.laplacian(kd).shape == (g.nx * g.ny, g.nx * g.ny)


def test_a_uniform_radiating_skin_follows_the_backward_euler_ode():
    """No beam, a uniform shell: every cell follows C (T1 - T0) / dt = -(faces eps sigma (T1^4 - T_env^4) + faces h
    (T1 - T_air)), each step's root found independently (brentq) to 1e-12; at T = T_env = T_air nothing moves."""
    from scipy.optimize import brentq

    st = H.MATERIALS["steel-4130"]  # (its solidus, 1705 K, above the start)
    skin = H.Skin(material=st, thickness_m=D, emissivity=0.8, radiating_faces=2, h_w_m2_k=15.0, convecting_faces=1,
                  environment_k=250.0, air_k=280.0)
    g = H.ShellGrid.plate(0.1, 2e-2)
    res = H.solve(g, skin, H.Beam(0.0, W), 40.0, 10.0, alpha=ALPHA, theta=1.0, t0_k=1500.0)
    c = st.density_kg_m3 * st.heat_capacity_j_kg_k * D
    t, want = 1500.0, [1500.0]
    for _ in range(4):
        def f(t1, t0=t):
            return c * (t1 - t0) / 10.0 + 2 * 0.8 * H.SIGMA * (t1 ** 4 - 250.0 ** 4) + 15.0 * (t1 - 280.0)
        t = brentq(f, 1.0, 1500.0, xtol=1e-12)
        want.append(t)
    np.testing.assert_allclose(res.T.reshape(len(res.times_s), -1), np.repeat(np.array(want)[:, None], g.nx * g.ny,
                                                                              axis=1), rtol=1e-9)
    np.testing.assert_allclose(res.times_s, [0.0, 10.0, 20.0, 30.0, 40.0])
    still = H.Skin(material=AL, thickness_m=D, emissivity=0.8, h_w_m2_k=15.0, environment_k=280.0, air_k=280.0)
    eq = H.solve(g, still, H.Beam(0.0, W), 10.0, 5.0, alpha=ALPHA, t0_k=280.0)
    assert np.max(np.abs(eq.T - 280.0)) < 1e-9


def test_the_ledger_saves_and_seeds():
    """NaN in the ledger is never a zero residual; one step when the dwell is one step; every save_every-th step
    and the last saved; the jitter's draws follow the seed (the same seed the same field, another another); the
    absorptivity field returned; the solidus passed on (a run above it warns and says so)."""
    r = H.HeatResult(H.ShellGrid.plate(0.1, 2e-2), np.array([0.0, 1.0]), np.zeros((2, 5, 5)),
                     {"absorbed_j": np.array([1.0]), "stored_j": np.array([np.nan]), "lost_j": np.array([0.0]),
                      "conducted_out_j": np.array([0.0])})
    assert np.isnan(r.energy_residual()[0])
    g = H.ShellGrid.plate(0.3, 1e-2)
    one = H.solve(g, NO_LOSS, H.Beam(P, W), 0.1, 0.1, alpha=ALPHA)
    assert one.times_s.tolist() == [0.0, 0.1] and len(one.ledger["absorbed_j"]) == 1
    every3 = H.solve(g, NO_LOSS, H.Beam(P, W), 1.0, 0.1, alpha=ALPHA, save_every=3)
    np.testing.assert_allclose(every3.times_s, [0.0, 0.3, 0.6, 0.9, 1.0])
    default = H.solve(g, NO_LOSS, H.Beam(P, W), 0.3, 0.1, alpha=ALPHA)
    np.testing.assert_allclose(default.times_s, [0.0, 0.1, 0.2, 0.3])
    jb = H.Beam(P, W, jitter_m=0.01)
    a, b, c = (H.solve(g, NO_LOSS, jb, 0.5, 0.1, alpha=ALPHA, seed=s).T[-1] for s in (4, 4, 5))
    assert np.array_equal(a, b) and not np.allclose(a, c)
    np.testing.assert_allclose(one.absorptivity, ALPHA)
    hot = H.Skin(material=AL, thickness_m=D, emissivity=0.0, radiating_faces=0)
    with pytest.warns(H.MeltingWarning, match="solidus"):
        melt = H.solve(g, hot, H.Beam(50e3, W), 1.0, 0.1, alpha=ALPHA)
    assert melt.solidus_k == AL.solidus_k and melt.above_solidus[-1] and not melt.above_solidus[0]


def test_crank_nicolson_starts_from_the_beam_at_time_zero():
    """Crank-Nicolson averages the source at each step's ends, the first step's start at t = 0: a beam on over
    [0, 0.45) s in 0.1 s steps absorbs 4.5 steps' worth (the step 0.4-0.5 half)."""
    g = H.ShellGrid.plate(0.3, 1e-2)
    full = H.solve(g, NO_LOSS, H.Beam(P, W), 0.1, 0.1, alpha=ALPHA, theta=0.5).ledger["absorbed_j"][0]
    cn = H.solve(g, NO_LOSS, H.Beam(P, W, off_s=0.45), 1.0, 0.1, alpha=ALPHA, theta=0.5)
    assert cn.ledger["absorbed_j"].sum() == pytest.approx(4.5 * full, rel=1e-12)


def test_the_beam_and_its_jitter_axes():
    """The beam's direction need not be a unit vector; a pointing shift moves the spot as an offset does; the
    jitter axes are orthonormal and across the beam for any direction (near the axis too)."""
    g = H.ShellGrid.plate(0.3, 1e-2)
    pts, nrm = g.positions()
    centre = np.zeros(3)
    unit = H.Beam(P, W, direction=(0.0, 1.0, 0.0)).irradiance(pts, nrm, centre)
    cyl = H.ShellGrid.cylinder(0.1, 0.2, 1e-2)  # (points off the beam's normal plane: along-axis distances count)
    cp, cn = cyl.positions()
    d = (0.0, math.cos(0.5), math.sin(0.5))
    want = H.Beam(P, W, direction=d).irradiance(cp, cn, np.array([0.0, -0.1, 0.0]))
    assert want.max() > 0.5 * 2 * P / (math.pi * W ** 2)
    np.testing.assert_allclose(H.Beam(P, W, direction=tuple(3 * np.array(d))).irradiance(cp, cn, np.array([0.0, -0.1, 0.0])),
                               want, rtol=1e-12)
    off = H.Beam(P, W, offset_m=(0.03, 0.0, 0.02)).irradiance(pts, nrm, centre)
    np.testing.assert_allclose(H.Beam(P, W).irradiance(pts, nrm, centre, shift=(0.03, 0.0, 0.02)), off)
    np.testing.assert_allclose(H.Beam(P, W, offset_m=(0.03, 0.0, 0.02)).irradiance(pts, nrm, np.array([-0.03, 0, -0.02])),
                               unit, atol=1e-12 * unit.max())
    for d in ((0, 1, 0), (0, 2, 0.3), (0.1, 0.2, 5.0), (0, 0, -1), (1, 1, 1)):
        b = np.asarray(d, float) / np.linalg.norm(d)
        e1, e2 = H._across_beam(d)
        m = np.array([e1, e2, b])
        np.testing.assert_allclose(m @ m.T, np.eye(3), atol=1e-12)


@pytest.mark.parametrize("incidence_deg,plane", [(0.0, "yz"), (60.0, "yz"), (60.0, "xy")])
def test_a_plate_that_catches_the_whole_beam_absorbs_alpha_p_at_any_incidence(incidence_deg, plane):
    """The footprint stretches as 1/cos(theta) while the irradiance falls as cos(theta): a plate much larger than the
    spot absorbs alpha P per second at any incidence (to the grid's quadrature of the Gaussian, 1e-6), the hottest
    cell at the aim point, the plate's centre."""
    th = math.radians(incidence_deg)
    g = H.ShellGrid.plate(0.8, 1e-2)
    d = (0.0, math.cos(th), math.sin(th)) if plane == "yz" else (math.sin(th), math.cos(th), 0.0)
    res = H.solve(g, NO_LOSS, H.Beam(P, W, direction=d), 0.2, 0.1, alpha=ALPHA)
    np.testing.assert_allclose(res.ledger["absorbed_j"] / 0.1, ALPHA * P, rtol=1e-6)
    i, j = np.unravel_index(np.argmax(res.T[-1]), res.T[-1].shape)
    assert abs(g.y_m[i]) <= g.dy and abs(g.x_m[j]) <= g.dx


def test_kirchhoffs_absorptivity_by_default_and_the_beams_refusals():
    """Without alpha the absorptivity is Kirchhoff's from the emissivity with a specular-free lobe (b = 0) by
    default; alpha = 1 is allowed; a beam with power on a skin that absorbs nothing is refused, a 0 W one runs; the
    scheme's theta outside [0.5, 1] and a shell thicker than a tenth of the cylinder's radius are refused, each
    message starting with the parameter's name."""
    from mitsuba_ir.physics import sandford_robertson as sr

    g = H.ShellGrid.plate(0.3, 1e-2)
    skin = H.Skin(material=AL, thickness_m=D, emissivity=0.4, radiating_faces=0)
    res = H.solve(g, skin, H.Beam(P, W), 0.1, 0.1)
    np.testing.assert_allclose(res.absorptivity, 0.4 / sr.G(0.0), rtol=1e-12)
    d = (0.0, math.cos(0.7), math.sin(0.7))  # with a lobe (b = 0.1), cell by cell at each cell's incidence
    lobe = H.solve(g, skin, H.Beam(P, W, direction=d), 0.1, 0.1, sr_b=0.1)
    _, nrm = g.positions()
    assert lobe.absorptivity.shape == (g.ny, g.nx)
    np.testing.assert_allclose(lobe.absorptivity, H.absorptivity(0.4, 0.1, H.Beam(P, W, direction=d).cos_incidence(nrm)),
                               rtol=1e-12)
    H.solve(g, skin, H.Beam(P, W), 0.1, 0.1, alpha=1.0)
    black = H.Skin(material=AL, thickness_m=D, emissivity=0.0, radiating_faces=0)
    H.solve(g, black, H.Beam(0.0, W), 0.1, 0.1)
    for p in (0.5, P):
        with pytest.raises(ValueError, match="^absorptivity is 0 everywhere"):
            H.solve(g, black, H.Beam(p, W), 0.1, 0.1)
    with pytest.raises(ValueError, match="^theta must be in"):
        H.solve(g, skin, H.Beam(P, W), 0.1, 0.1, theta=1.5)
    for name, args in (("dwell_s", (H.Beam(P, W), -1.0, 0.1)), ("dt_s", (H.Beam(P, W), 1.0, -0.1)),
                       ("power_w", (H.Beam(-1.0, W), 1.0, 0.1)), ("radius_m", (H.Beam(P, -W), 1.0, 0.1))):
        with pytest.raises(ValueError, match=f"^{name} must be finite"):
            H.solve(g, skin, *args)
    cyl = H.ShellGrid.cylinder(0.1, 0.3, 1e-2)
    H.solve(cyl, H.Skin(material=AL, thickness_m=0.009, emissivity=0.4), H.Beam(P, W), 0.1, 0.1)
    with pytest.raises(ValueError, match=r"thick.*radius / 10 = 0\.01 m"):
        H.solve(cyl, H.Skin(material=AL, thickness_m=0.011, emissivity=0.4), H.Beam(P, W), 0.1, 0.1)
    H.solve(H.ShellGrid.plate(0.3, 0.02), skin, H.Beam(P, W), 0.1, 0.1)  # cell 2 cm <= half the 5 cm radius
    with pytest.raises(ValueError, match=r"spacing_m must be <= radius / 2 = 0\.025 m"):
        H.solve(H.ShellGrid.plate(0.3, 0.03), skin, H.Beam(P, W), 0.1, 0.1)


def test_grids_jitter_melting_and_closed_forms_keep_their_promises():
    """The cylinder's cells tile its circumference (nx dx = 2 pi R, nx the nearest whole number of cells); the
    jitter (1 cm on a 5 cm spot, a 30 cm plate) moves the spot, not the power (the absorbed energy within 1 %);
    the melting warning names the first saved time above the solidus; a ledger of zeros has residual 0; the steady
    closed form is continuous at the centre and at 1 m and returns one value per radius."""
    c = H.ShellGrid.cylinder(0.5, 0.3, 1e-2)
    assert c.nx == round(2 * math.pi * 0.5 / 1e-2) and c.nx * c.dx == pytest.approx(2 * math.pi * 0.5, rel=1e-12)
    g = H.ShellGrid.plate(0.3, 1e-2)
    still = H.solve(g, NO_LOSS, H.Beam(P, W), 1.0, 0.1, alpha=ALPHA).ledger["absorbed_j"].sum()
    jit = H.solve(g, NO_LOSS, H.Beam(P, W, jitter_m=0.01), 1.0, 0.1, alpha=ALPHA, seed=2).ledger["absorbed_j"].sum()
    assert jit == pytest.approx(still, rel=0.01) and jit != still
    with pytest.warns(H.MeltingWarning) as w:
        melt = H.solve(g, NO_LOSS, H.Beam(30e3, W), 1.0, 0.1, alpha=ALPHA)
    first = float(melt.times_s[np.argmax(melt.above_solidus)])
    assert first > 0.1 and f"from t = {first:g} s" in str(w[0].message) and str(w[0].message).endswith("there")
    zero = H.HeatResult(g, np.array([0.0, 1.0]), np.zeros((2, g.ny, g.nx)),
                        {k: np.zeros(3) for k in ("absorbed_j", "stored_j", "lost_j", "conducted_out_j")})
    assert np.array_equal(zero.energy_residual(), np.zeros(3))
    r = np.array([0.0, 1e-7, 0.02, 1.0 - 1e-7, 1.0])
    v = H.plate_steady_rise(r, 100.0, W, AL.conductivity_w_m_k * D, 20.0)
    assert v.shape == (5,) and v[0] == pytest.approx(v[1], rel=1e-5) and v[4] == pytest.approx(v[3], rel=1e-4, abs=1e-9)
    assert v[0] > v[2] > 0


def _towards(el_deg):
    """The beam's propagation from an observer at elevation ``el_deg`` (the scene's -Y half) to the target."""
    e = math.radians(el_deg)
    return (0.0, math.cos(e), math.sin(e))


def test_a_swept_beam_deposits_at_each_step_what_a_fixed_beam_along_that_steps_direction_does():
    """A beam whose elevation sweeps 30 -> 75 deg over the dwell (a moving engagement): each step's absorbed energy
    (Crank-Nicolson: the mean of the step's ends) equals that of fixed beams along the directions at the step's two
    ends, with Kirchhoff's absorptivity at each incidence (to 1e-12); a sweep that stays put is the fixed beam bit for
    bit; and the sweep matters (the absorbed power falls by > 10 % as the incidence steepens)."""
    skin = H.Skin(material=AL, thickness_m=D, emissivity=0.8, h_w_m2_k=10.0, environment_k=250.0, air_k=280.0)
    g = H.ShellGrid.cylinder(0.5, 0.3, 1e-2)
    times = (0.0, 0.4, 1.0)
    sweep = (times, tuple(_towards(e) for e in (30.0, 50.0, 75.0)))
    res = H.solve(g, skin, H.Beam(10e3, W, sweep=sweep), 1.0, 0.05, sr_b=0.05, theta=0.5, t0_k=300.0)
    pts, nrm = g.positions()
    centre = np.array([0.0, -g.radius_m, 0.0])

    def power(t):  # a fixed beam along the sweep's direction at t
        d = np.array([np.interp(t, times, [v[i] for v in sweep[1]]) for i in range(3)])
        b = H.Beam(10e3, W, direction=tuple(d / np.linalg.norm(d)))
        a = H.absorptivity(skin.emissivity, 0.05, b.cos_incidence(nrm))
        return float(np.sum(a * b.irradiance(pts, nrm, centre)) * g.cell_area_m2)

    dt = 0.05
    for n in (0, 7, 8, 12, 19):
        want = dt * 0.5 * (power(n * dt) + power((n + 1) * dt))
        assert res.ledger["absorbed_j"][n] == pytest.approx(want, rel=1e-12), n
    assert res.ledger["absorbed_j"][-1] < 0.9 * res.ledger["absorbed_j"][0]
    assert np.max(np.abs(res.energy_residual())) < 1e-6
    fixed = H.solve(g, skin, H.Beam(10e3, W, direction=_towards(40.0)), 1.0, 0.05, sr_b=0.05, theta=0.5, t0_k=300.0)
    held = H.solve(g, skin, H.Beam(10e3, W, sweep=((0.0, 1.0), (_towards(40.0),) * 2)), 1.0, 0.05, sr_b=0.05,
                   theta=0.5, t0_k=300.0)
    assert np.array_equal(fixed.T, held.T)
    at = H.Beam(10e3, W, sweep=sweep).at(0.7)
    assert at.sweep is None and at.direction == pytest.approx(at.at(0.1).direction)  # a fixed beam
    d40 = _towards(40.0)
    for bad in (((0.0, 0.0), (d40,) * 2),  # times not increasing
                ((0.0, 1.0), ((0.0, 1.0),) * 2),  # not 3-vectors
                ((0.0, 1.0), (d40,)),  # a direction short
                ((0.0, float("nan")), (d40,) * 2), ((0.0, 1.0), (d40, (0.0, float("inf"), 0.0))),  # not finite
                ((0.0, 1.0), (d40, (0.0, 0.0, 0.0))),  # zero
                (((0.0, 1.0),), (d40,))):  # times not one-dimensional
        with pytest.raises(ValueError, match=r"^beam sweep must be \(increasing finite times"):
            H.solve(g, skin, H.Beam(10e3, W, sweep=bad), 1.0, 0.05)


def test_a_swept_jittering_beam_moves_across_each_steps_own_beam_and_a_given_alpha_holds():
    """With jitter, each step's pointing offset is drawn across that step's beam (the seeded draws replayed here:
    two normals per step on the step's own across-beam axes); each step's deposit equals the fixed beams' along its
    ends' directions with those offsets (to 1e-12). A given absorptivity holds at every incidence; the run's
    absorptivity field is the one at t = 0."""
    skin = H.Skin(material=AL, thickness_m=D, emissivity=0.8, h_w_m2_k=10.0, environment_k=250.0, air_k=280.0)
    g = H.ShellGrid.cylinder(0.5, 0.3, 1e-2)
    times, els = (0.0, 1.0), (30.0, 80.0)
    sweep = (times, tuple(_towards(e) for e in els))
    beam = H.Beam(10e3, W, sweep=sweep, jitter_m=0.02)
    dt, seed = 0.05, 11
    res = H.solve(g, skin, beam, 1.0, dt, sr_b=0.05, theta=0.5, t0_k=300.0, seed=seed)
    pts, nrm = g.positions()
    centre = np.array([0.0, -g.radius_m, 0.0])

    def power(t, shift, alpha=None):
        b = beam.at(t)
        a = H.absorptivity(skin.emissivity, 0.05, b.cos_incidence(nrm)) if alpha is None else alpha
        return float(np.sum(a * b.irradiance(pts, nrm, centre, shift)) * g.cell_area_m2)

    rng = np.random.default_rng(seed)
    shifts = [np.zeros(3)]
    for n in range(20):
        e1, e2 = H._across_beam(beam.at((n + 1) * dt).direction)
        shifts.append(rng.normal(0, 0.02) * e1 + rng.normal(0, 0.02) * e2)
    for n in range(20):
        want = dt * 0.5 * (power(n * dt, shifts[n]) + power((n + 1) * dt, shifts[n + 1]))
        assert res.ledger["absorbed_j"][n] == pytest.approx(want, rel=1e-12), n
    np.testing.assert_allclose(res.absorptivity, H.absorptivity(0.8, 0.05, beam.at(0.0).cos_incidence(nrm))
                               .reshape(res.absorptivity.shape), rtol=1e-14)
    given = H.solve(g, skin, H.Beam(10e3, W, sweep=sweep), 1.0, dt, alpha=0.5, theta=0.5, t0_k=300.0)
    for n in (0, 10, 19):
        want = dt * 0.5 * (power(n * dt, 0.0, 0.5) + power((n + 1) * dt, 0.0, 0.5))
        assert given.ledger["absorbed_j"][n] == pytest.approx(want, rel=1e-12), n
