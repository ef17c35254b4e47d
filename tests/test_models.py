import dataclasses

import numpy as np
import pytest

import railviz
from railviz import Train, Track, Vehicle, hertz_constant, presets
from reference import winkler_deflection


def test_presets_listed_and_named_after_tables():
    assert presets.vehicle_names() == ["ALn688", "C62A", "ETR500"]
    assert set(presets.track_names()) == {
        "alcamo-marsala", "uic60-rigid-sand", "uic60-rigid-clay", "uic60-elastic-sand",
        "uic60-elastic-clay"}
    assert "Table 1" in presets.vehicle("ALn688").source
    assert "Table 3" in presets.vehicle("C62A").source
    assert "Table 2" in presets.track("alcamo-marsala").source
    assert "Table 4" in presets.track("uic60-rigid-sand").source


def test_preset_values_match_paper_tables():
    etr = presets.vehicle("etr500")
    assert etr.car_body_mass == 29670 and etr.secondary_stiffness == 722200
    c62 = presets.vehicle("C62A")
    assert c62.car_body_pitch_inertia == 1.2e6 and c62.primary_damping == 49000
    clay = presets.track("uic60-elastic-clay")
    assert clay.rail_pad_stiffness == 100.42e6 and clay.subgrade_stiffness == 76.85e6
    sand = presets.track("uic60-rigid-sand")
    assert sand.rail_pad_stiffness == 1000e6 and sand.subgrade_damping == 48.52e3


def test_validation_case_has_410_dof(alcamo):
    assert alcamo.n_sleepers == 100
    assert alcamo.n_modes == 200
    assert 10 + alcamo.n_dof == 410


def test_static_wheel_load_is_weight_share(aln688):
    g = 9.81
    loads = aln688.static_wheel_loads(g)
    expected = g * (28800 / 8 + 3600 / 4 + 500 / 2)
    np.testing.assert_allclose(loads, expected)
    # total on the modelled rail = share x whole weight
    np.testing.assert_allclose(loads.sum(), 0.5 * g * aln688.total_mass)


def test_hertz_constant_typical_magnitude():
    ch = hertz_constant(0.46, 0.3)
    assert 0.8e11 < ch < 1.2e11
    # cylindrical limit of eq. 26
    assert hertz_constant(0.46, 0.3, wheel_profile_radius=1e9) == pytest.approx(ch, rel=1e-6)


def test_replace_revalidates(alcamo):
    longer = dataclasses.replace(alcamo, length=130.0, mode_count=None)
    assert longer.n_sleepers == 201
    with pytest.raises(ValueError, match="rail_pad_stiffness"):
        dataclasses.replace(alcamo, rail_pad_stiffness=-1.0)


@pytest.mark.parametrize(
    "field, value, pattern",
    [
        ("car_body_mass", -1.0, r"car_body_mass must be > 0 \[kg\], got -1.0"),
        ("primary_damping", -5.0, r"primary_damping must be >= 0 \[N s/m\]"),
        ("wheel_radius", float("nan"), r"wheel_radius must be finite"),
        ("rail_share", 1.5, r"rail_share must be in \(0, 1\]"),
        ("half_wheelbase", 9.0, r"half_wheelbase must be < half_bogie_spacing"),
    ],
)
def test_vehicle_rejects_bad_values(aln688, field, value, pattern):
    with pytest.raises(ValueError, match=pattern):
        aln688.replace(**{field: value})


@pytest.mark.parametrize(
    "field, value, pattern",
    [
        ("rail_bending_stiffness", 0.0, r"rail_bending_stiffness must be > 0 \[N m\^2\]"),
        ("ballast_damping", -1.0, r"ballast_damping must be >= 0"),
        ("sleeper_count", 1000, r"sleeper_count must be an integer in \[3, 100\]"),
        ("mode_count", 0, r"mode_count must be an integer in"),
        ("sleeper_spacing", 40.0, r"sleeper_spacing must be <= length / 2"),
        ("hertz_constant", 5.0, r"hertz_constant must be in"),
    ],
)
def test_track_rejects_bad_values(alcamo, field, value, pattern):
    with pytest.raises(ValueError, match=pattern):
        alcamo.replace(**{field: value})


def test_two_layer_track_expressible(alcamo):
    two = alcamo.replace(ballast_mass=None, ballast_shear_stiffness=0.0,
                         ballast_shear_damping=0.0, subgrade_stiffness=0.0,
                         subgrade_damping=0.0)
    assert two.two_layer and two.n_dof == two.n_modes + two.n_sleepers
    with pytest.raises(ValueError, match="must be 0 for a two-layer track"):
        alcamo.replace(ballast_mass=None)


def test_train_geometry(aln688):
    train = Train.of(aln688, 3)
    assert train.n_wheels == 12 and train.n_dof == 30
    offs = train.wheel_offsets
    assert np.all(np.diff(offs) < 0)  # front first, strictly behind each other
    np.testing.assert_allclose(offs[4] - offs[0], -aln688.length)
    with pytest.raises(ValueError, match=r"spacing\[0\] must be >"):
        Train(vehicles=(aln688, aln688), spacing=(5.0,))


def test_describe_lists_units():
    d = presets.describe("ALn688")
    assert d["car_body_mass"] == (28800.0, "kg")
    assert d["static_wheel_load"][1] == "N"
    t = presets.describe("alcamo-marsala")
    assert t["n_dof"][0] == 400


def test_derived_values_of_the_validation_case():
    vehicle = presets.derived("ALn688")
    # half of the 38 t railcar on the modelled rail, by hand: 9.81 (28800/8 + 3600/4 + 500/2)
    assert vehicle["total_mass"][:2] == (38000.0, "kg")
    assert vehicle["static_wheel_load"][0] == pytest.approx(46597.5)
    assert vehicle["wheel_span"][0] == pytest.approx(15.95 + 2.45)
    # eqs. 25-26 with a cylindrical wheel: C_H = 4 G (r R_t)^(1/4) / (3 (1 - nu)), steel
    ch = 4 * (210e9 / 2.6) * (0.455 * 0.3) ** 0.25 / (3 * 0.7)
    assert vehicle["hertz_constant"][0] == pytest.approx(ch, rel=1e-12)
    assert ch == pytest.approx(9.35e10, rel=1e-3)
    compression = vehicle["static_contact_compression"][0]
    assert ch * compression**1.5 == pytest.approx(46597.5, rel=1e-12)  # Hertz's law holds
    track = presets.derived("alcamo-marsala")
    assert track["n_dof"][0] + 10 == 410  # the paper's count, section 2.4
    assert track["n_sleepers"][0] == 100 and track["n_modes"][0] == 200
    # pad, ballast and subgrade in series, by hand: 1 / (1/265e6 + 1/240e6 + 1/76.85e6)
    assert track["support_stiffness"][0] == pytest.approx(4.7727e7, rel=1e-4)
    assert track["hertz_constant[ALn688]"][0] == pytest.approx(ch, rel=1e-12)
    assert all(value is not None for value, _, _ in track.values())


def test_characteristic_length_is_that_of_hetenyis_beam():
    track = presets.track("uic60-rigid-sand")
    derived = presets.derived(track)
    length = derived["characteristic_length"][0]
    modulus = derived["foundation_modulus"][0]
    assert modulus == pytest.approx(derived["support_stiffness"][0] / track.sleeper_spacing)
    # the deflection line of a point load first crosses zero at 3 pi / 4 characteristic lengths
    def w(x):
        return winkler_deflection(np.array(x), [1e5], [0.0], modulus,
                                  track.rail_bending_stiffness)
    assert abs(w(0.75 * np.pi * length)) < 1e-9 * w(0.0)
    assert w(0.7 * np.pi * length) > 0 > w(0.8 * np.pi * length)


def test_derived_values_of_a_two_layer_track_and_a_given_hertz_constant(alcamo):
    two = alcamo.replace(ballast_mass=None, ballast_shear_stiffness=0.0,
                         ballast_shear_damping=0.0, subgrade_stiffness=0.0,
                         subgrade_damping=0.0, hertz_constant=1.2e11)
    derived = presets.derived(two)
    assert derived["support_stiffness"][0] == pytest.approx(1 / (1 / 265e6 + 1 / 240e6))
    assert derived["hertz_constant"][0] == 1.2e11
    assert not any(key.startswith("hertz_constant[") for key in derived)
    assert derived["n_dof"][0] == two.n_modes + two.n_sleepers


def test_preset_get_finds_vehicles_and_tracks():
    assert presets.get("etr500") is presets.ETR500 and presets.get("ALn688") is presets.ALN688
    assert presets.get("UIC60_elastic_clay") is presets.UIC60_ELASTIC_CLAY
    with pytest.raises(ValueError, match=r"preset must be one of .*'alcamo-marsala'.*got 'TGV'"):
        presets.get("TGV")


def test_unknown_preset_names_choices():
    with pytest.raises(ValueError, match=r"vehicle must be one of .*'ALn688'"):
        presets.vehicle("TGV")
