"""A run says when its time step, modes or filter cannot follow the irregularity's band."""

import railviz
from railviz.irregularity import Corrugation


def test_short_waves_beyond_dt_and_filter_are_named(short_section):
    vehicle = railviz.presets.vehicle("C62A")
    speed = 20.0  # a 10 mm corrugation then excites 2 kHz: 5 steps a period at dt = 1e-4 s
    res = railviz.simulate(vehicle, short_section, speed, Corrugation(0.01, 2e-6), dt=1e-4,
                           filter_cutoff=500.0)  # given: the defaults would follow the band
    notes = res.description["resolution"]
    assert any("dt" in n and "2000 Hz" in n for n in notes), notes
    assert any("filter" in n for n in notes), notes
    # a 0.5 m wave (40 Hz) is resolved by everything
    calm = railviz.simulate(vehicle, short_section, speed, Corrugation(0.5, 2e-6))
    assert calm.description["resolution"] == ()
    assert railviz.simulate(vehicle, short_section, speed).description["resolution"] == ()
