"""One heating set-up for ``mitsuba-ir heat`` and the sequences (mitsuba_ir.config.heating, mitsuba_ir.analysis.heat):
one set of defaults, the same model built from the same spec, the scenario's values where the spec says None."""
import dataclasses

import numpy as np
import pytest

from mitsuba_ir.analysis import sequence as Q
from mitsuba_ir.analysis.heat import heat_inputs, heat_setup, resolved, run_heat
from mitsuba_ir.config.heating import HEAT_DEFAULTS, HeatSpec
from mitsuba_ir.config.scenario import DEFAULT


def test_the_sequence_takes_the_heating_fields_and_defaults_of_the_one_spec():
    seq = Q.SequenceSpec()
    shared = [f.name for f in dataclasses.fields(HeatSpec) if hasattr(seq, f.name)]
    assert len(shared) >= 14  # laser, skin, time stepping, grid, jitter, seed
    assert {n: getattr(seq, n) for n in shared} == {n: getattr(HEAT_DEFAULTS, n) for n in shared}
    assert seq.heat_spec() == dataclasses.replace(HEAT_DEFAULTS, **{n: getattr(seq, n) for n in shared})


def test_none_means_the_scenarios_and_the_skin_has_no_default_of_its_own():
    """The skin's emissivity is the scene's 1 - rho_spec - rho_diff (0.5 at the default scenario, the scene's
    thermal emitter), the air, surroundings and start at the body temperature; another scenario moves them."""
    from mitsuba_ir.physics import heating as H

    r = resolved(HEAT_DEFAULTS, DEFAULT)
    assert r.emissivity == pytest.approx(1 - DEFAULT.rho_spec - DEFAULT.rho_diff) == pytest.approx(0.5)
    assert r.air_k == r.environment_k == DEFAULT.body_temperature_k
    warm = dataclasses.replace(DEFAULT, body_temperature_k=320.0, rho_diff=0.1)
    grid, skin, beam = heat_setup(HEAT_DEFAULTS, warm)
    assert skin.emissivity == pytest.approx(0.7) and skin.air_k == skin.environment_k == 320.0
    assert beam.power_w == HEAT_DEFAULTS.power_w and grid.radius_m == DEFAULT.target_radius_m
    with pytest.raises(TypeError):
        H.Skin()  # a third default is not possible: the set-up gives the emissivity


def test_the_heat_command_and_a_sequence_run_the_same_model():
    """A sequence's heating (frame-aligned steps) and run_heat of its spec at that step are the same run, bit for
    bit; the inputs the netCDF records are the resolved ones; --no-losses keeps the laser (Kirchhoff's absorptivity
    from the kept emissivity) and only removes the losses, so it ends hotter."""
    seq = Q.SequenceSpec(frames=4, dwell_s=0.4, dt_s=0.05, spacing_m=0.02, length_m=0.6)
    heat, _ = Q.heat_frames(seq, DEFAULT)
    direct = run_heat(dataclasses.replace(seq.heat_spec(), dt_s=0.05), DEFAULT, save_every=2)
    assert np.array_equal(heat.T, direct.T) and np.array_equal(heat.times_s, direct.times_s)
    rec = heat_inputs(seq.heat_spec())
    assert rec["emissivity"] == pytest.approx(0.5) and rec["air_k"] == 300.0 and rec["radiating_faces"] == 1
    off = run_heat(dataclasses.replace(seq.heat_spec(), losses=False), DEFAULT)
    on = run_heat(seq.heat_spec(), DEFAULT)
    assert off.peak_temperature_k[-1] > on.peak_temperature_k[-1] > 310.0
    assert np.all(off.ledger["lost_j"] == 0) and np.allclose(off.ledger["absorbed_j"], on.ledger["absorbed_j"])
