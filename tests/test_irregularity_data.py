"""The spectrum registry, the default band rule, the plain-data form and old study files."""

from __future__ import annotations

import argparse
import json
import math
import textwrap
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import railviz.irregularity as irr
from railviz import cli
from railviz.irregularity import (
    CombinedIrregularity,
    Corrugation,
    DippedJoint,
    Irregularity,
    MeasuredProfile,
    RandomProfile,
    RoughnessProfile,
    WheelFlat,
    default_band,
    from_dict,
    spectrum_info,
)
from railviz.studies import Case, study_from_toml
from railviz.studies.case import irregularity_code

FOOT = 0.3048  # m, exact by definition

# ------------------------------------------------------------------------------- registry


def test_registry_holds_the_published_constants():
    # FRA (Hamid et al. 1983, as tabulated by Lei & Noda 2002): A_v per class, cm^2 rad/m
    published_av = {1: 1.2107, 2: 1.0181, 3: 0.6816, 4: 0.5376, 5: 0.2095, 6: 0.0339}
    for cls, a_v in published_av.items():
        info = spectrum_info(f"fra{cls}")
        assert (info.family, info.level, info.code, info.amplitude) == ("fra", str(cls), 2, a_v)
        # the PSD is k A_v Oc^2 / (O^2 (O^2 + Oc^2)) with k = 0.25, Oc = 0.8245, in m^2
        w = np.array([0.05, 0.8245, 3.0])
        expected = 0.25 * a_v * 1e-4 * 0.8245**2 / (w**2 * (w**2 + 0.8245**2))
        assert_allclose(info.psd(w), expected, rtol=1e-14)
        # stated for 5 ft to 1000 ft
        assert_allclose(info.band, (5 * FOOT, 1000 * FOOT), rtol=1e-12)
    # German high-speed spectra (ORE B176): Oc = 0.8246, Or = 0.0206 rad/m
    for level, a_v, code in (("low", 4.032e-7, 3), ("high", 1.080e-6, 4)):
        info = irr.find_spectrum("german", level)
        assert (info.name, info.code, info.amplitude) == (f"german-{level}", code, a_v)
        w = np.array([0.01, 0.5, 2.0])
        expected = a_v * 0.8246**2 / ((w**2 + 0.0206**2) * (w**2 + 0.8246**2))
        assert_allclose(info.psd(w), expected, rtol=1e-14)
    sncf = spectrum_info("sncf")
    assert (sncf.family, sncf.level, sncf.code) == ("sncf", "", 1)


def test_families_group_every_spectrum_once():
    families = irr.spectrum_families()
    assert families["fra"] == {str(c): f"fra{c}" for c in range(1, 7)}
    assert families["german"] == {"low": "german-low", "high": "german-high"}
    assert families["sncf"] == {"": "sncf"}
    names = [n for levels in families.values() for n in levels.values()]
    assert sorted(names) == sorted(irr.spectrum_names())
    assert [s.name for s in irr.spectra()] == irr.spectrum_names()
    assert irr.find_spectrum("fra", 5).name == "fra5"
    with pytest.raises(ValueError, match="level of spectrum family 'fra' must be one of"):
        irr.find_spectrum("fra", 7)
    with pytest.raises(ValueError, match="spectrum family must be one of"):
        irr.find_spectrum("ballast")


def test_irregularity_code_comes_from_the_registry():
    for name in irr.spectrum_names():
        case = Case("C62A", "uic60-rigid-sand", 20.0, name)
        assert irregularity_code(case) == spectrum_info(name).code
    rough = Case("C62A", "uic60-rigid-sand", 20.0, RoughnessProfile())
    assert irregularity_code(rough) == 0  # roughness is not the track-geometry input
    both = Case("C62A", "uic60-rigid-sand", 20.0, [RoughnessProfile(), RandomProfile("sncf")])
    assert irregularity_code(both) == 1


# ---------------------------------------------------------------------------- band rule


@pytest.mark.parametrize("name", irr.spectrum_names())
def test_one_default_band_everywhere(name):
    band = default_band(name)
    profile = RandomProfile(name)
    assert (profile.wavelength_min, profile.wavelength_max) == band
    assert profile.shortest_wavelength == band[0]
    # studies: a spectrum name in a case, and the TOML form without a band
    case = Case("C62A", "uic60-rigid-sand", 20.0, name)
    assert case.irregularity == (profile,)
    assert from_dict({"spectrum": name}) == profile
    # the command line builds the same profile

    args = argparse.Namespace(irregularity=name, seed=1, profile=None, dip=None,
                              wheel_flat=None, roughness=None, corrugation=None)
    assert cli._irregularity_from_args(args) == profile
    assert f"wavelengths {band[0]:g}-{band[1]:g} m" in profile.describe()


def test_band_rule_values():
    assert default_band("fra6") == (1.524, 304.8)  # the FRA definition
    assert default_band("sncf") == (1.0, 100.0)  # no band published: railviz's 1-100 m
    assert default_band("german-low") == (1.0, 100.0)


def test_std_within_a_section_leaves_out_what_only_shifts_it():
    # The expected variance about the mean of a window of length L is
    # int S (1 - sinc^2(Omega L / 2)) dOmega; check it on a long sample cut into windows.
    length = 64.35
    profile = RandomProfile("fra6", seed=4)
    dx = 0.5
    z = profile.sample(np.arange(0.0, 40_000.0, dx))
    m = int(round(length / dx))
    windows = z[: z.size // m * m].reshape(-1, m)
    seen = math.sqrt(windows.var(axis=1).mean())
    expected = irr.profile_std("fra6", section_length=length)
    assert seen == pytest.approx(expected, rel=0.05)
    # and it is well below the std of the whole band (long waves carry much of it)
    assert expected < 0.8 * irr.profile_std("fra6")
    # a section much longer than the longest wave sees (nearly) everything
    assert irr.profile_std("fra6", section_length=1e6) == pytest.approx(
        irr.profile_std("fra6"), rel=1e-3)
    with pytest.raises(ValueError, match="section_length"):
        irr.profile_std("fra6", section_length=0.0)


# -------------------------------------------------------------------------- plain data


def _all_kinds(tmp_path):
    path = tmp_path / "survey.csv"
    MeasuredProfile(np.linspace(0.0, 50.0, 11), np.linspace(0.0, 1e-3, 11)).to_csv(path)
    return [
        RandomProfile("fra5", seed=3),
        RandomProfile("sncf", seed=2, wavelength_min=2.0, wavelength_max=40.0, n_frequencies=300),
        DippedJoint(0.002, 0.5, 15.0),
        WheelFlat(0.0003, 0.08, wheel=1),
        WheelFlat(0.0003, 0.08, wheel=2, wheel_radius=0.46, phase=0.3),
        MeasuredProfile([0.0, 1.0, 2.0], [0.0, 1e-3, 0.0], outside="zero", source="survey 7"),
        MeasuredProfile.from_csv(path),
        RoughnessProfile(),
        RoughnessProfile(rail={"wavelengths": [0.1, 0.08, 0.063], "levels": [5.0, 3.0, 1.0]},
                         wheel="iso3095", seed=9, level_offset=-3.0, wavelength_min=0.05,
                         harmonics_per_band=16),
        Corrugation(0.05, 5e-5),
        Corrugation(0.06, 4e-5, length=3.0, position=20.0),
    ]


def test_every_kind_round_trips_through_plain_json(tmp_path):
    objects = _all_kinds(tmp_path)
    kinds = {type(o) for o in objects}
    # every registered class is covered (Combined below)
    assert kinds | {CombinedIrregularity} == {cls for cls in
                                                 (irr.base._KINDS[k] for k in irr.irregularity_kinds())}
    x = np.linspace(0.0, 40.0, 801)
    for obj in objects:
        data = json.loads(json.dumps(obj.to_dict()))  # plain JSON, nothing else
        back = from_dict(data)
        assert back == obj, data
        assert back.to_dict() == obj.to_dict()
        assert np.array_equal(back.deviation(x, x, 2), obj.deviation(x, x, 2))


def test_sums_round_trip(tmp_path):
    objects = _all_kinds(tmp_path)
    total = sum(objects)
    data = json.loads(json.dumps(total.to_dict()))
    assert data["kind"] == "combined" and len(data["components"]) == len(objects)
    back = from_dict(data)
    assert isinstance(back, CombinedIrregularity) and back == total
    x = np.linspace(0.0, 40.0, 401)
    assert np.array_equal(back.deviation(x, x, 3), total.deviation(x, x, 3))
    # a case holds the parts and writes them out the same way
    case = Case("C62A", "uic60-rigid-sand", 20.0, total)
    assert case.irregularity == total.components
    assert case.definition()["irregularity"] == data["components"]


@pytest.mark.parametrize(
    "data, match",
    [
        ({"kind": "ballast"}, "irregularity kind must be one of"),
        ({"depth": 0.002}, "irregularity needs 'kind'"),
        ({"kind": "dipped_joint", "depth": 0.002, "length": 0.5}, "missing key 'position'"),
        ({"kind": "dipped_joint", "depth": 0.002, "length": 0.5, "position": 1, "width": 2},
         "unknown key 'width'"),
        ({"spectrum": "fra7"}, "spectrum must be one of"),
        ({"kind": "roughness", "rail": "smooth"}, "roughness spectrum must be one of"),
        ({"kind": "roughness", "rail": {"wavelengths": [0.1], "levels": [1, 2]}},
         "levels must have one value per wavelength"),
        ({"kind": "roughness", "rail": {"wavelengths": [0.11], "levels": [1]}},
         "one-third-octave band centres"),
        ({"kind": "combined", "components": "fra6"}, "needs a list 'components'"),
        ({"kind": "profile", "path": "/no/such/file.csv"}, "existing profile file"),
        ({"kind": "measured_profile", "chainage": [0, 1]}, "missing key 'deviation'"),
        ("fra6", "must be a table"),
    ],
)
def test_bad_plain_data_names_the_problem(data, match):
    with pytest.raises(ValueError, match=match):
        from_dict(data)


def test_changed_profile_file_is_reported(tmp_path):
    path = tmp_path / "p.csv"
    path.write_text("0,0\n10,0.001\n")
    data = MeasuredProfile.from_csv(path).to_dict()
    assert data["path"] == str(path.resolve()) and len(data["sha256"]) == 64
    path.write_text("0,0\n10,0.002\n")
    with pytest.raises(ValueError, match="has changed since it was recorded"):
        from_dict(data)
    del data["sha256"]
    assert from_dict(data).values[1] == 0.002


def test_shortest_wavelength_of_each_kind(tmp_path):
    class Smooth(Irregularity):
        def deviation(self, position, travelled, wheel_index):
            return np.zeros(np.shape(position))

        def describe(self):
            return "smooth"

    assert Smooth().shortest_wavelength == math.inf
    assert RandomProfile("fra6", wavelength_min=2.0).shortest_wavelength == 2.0
    assert DippedJoint(0.002, 0.5, 15.0).shortest_wavelength == 0.5
    assert WheelFlat(0.0003, 0.08).shortest_wavelength == 0.08
    assert Corrugation(0.05, 5e-5).shortest_wavelength == 0.05
    assert MeasuredProfile([0.0, 0.25, 1.0], [0.0] * 3).shortest_wavelength == 0.5
    # the shortest one-third-octave band of ISO 3095 is centred on 10^-2.5 m
    assert RoughnessProfile().shortest_wavelength == pytest.approx(10 ** -2.5 / 10 ** 0.05)
    total = RandomProfile("fra6") + Corrugation(0.05, 5e-5) + Smooth()
    assert total.shortest_wavelength == 0.05


def test_seeds_of_random_parts():
    total = RandomProfile("sncf", seed=1) + DippedJoint(0.002, 0.5, 15.0) + RoughnessProfile()
    assert total.is_random and not DippedJoint(0.002, 0.5, 15.0).is_random
    reseeded = total.with_seed(40)
    assert [c.seed for c in reseeded.components] == [40, None, 41]
    case = Case("C62A", "uic60-rigid-sand", 20.0, total)
    assert case.is_random and case.seed == 1
    assert [c.seed for c in case.with_seed(7).irregularity] == [7, None, 8]


# ------------------------------------------------------------------- old study files load

# A study.toml written by railviz before the irregularity package, with the case ids that
# version gave these cases: the ids must not change, or old study folders would recompute.
# The file is kept byte for byte as written.
_OLD_STUDY = (Path(__file__).parent / "data" / "study_railviz_0.1.0.toml").read_text()
_OLD_IDS = ["6ef2de4afe97", "df85531444da", "ebbc2ceb447d"]


def test_old_study_files_load_with_their_case_ids():
    study = study_from_toml(_OLD_STUDY)
    assert [c.case_id for c in study.cases] == _OLD_IDS
    first, second, third = study.cases
    assert first.irregularity == (RandomProfile("sncf", seed=1, wavelength_min=1.0,
                                                wavelength_max=100.0),)
    assert second.factor_labels()["irregularity"] == "fra5+dipped_joint"
    flat = third.build_irregularity()
    assert isinstance(flat, WheelFlat) and flat.wheel_radius > 0.0  # the vehicle's wheel
    # written out again, the study reads back to the same cases
    again = study_from_toml(study.to_toml())
    assert [c.case_id for c in again.cases] == _OLD_IDS


# The [defaults] table of the small study files below.
_C62A_DEFAULTS = '[defaults]\nvehicle = "C62A"\ntrack = "uic60-rigid-sand"\nspeed = 20.0\n\n'


def test_old_profile_cases_resolve_their_file(tmp_path):
    (tmp_path / "m.csv").write_text("0,0\n100,0.001\n")
    text = _C62A_DEFAULTS + textwrap.dedent("""\
        [[case]]
        irregularity = [{kind = "profile", path = "m.csv"}]
        """)
    study = study_from_toml(text, base_dir=tmp_path)
    (profile,) = study.cases[0].irregularity
    assert isinstance(profile, MeasuredProfile) and profile.values[-1] == 0.001
    assert profile.to_dict()["path"] == str((tmp_path / "m.csv").resolve())


def test_unknown_kind_in_a_study_fails_clearly():
    text = _OLD_STUDY.replace('kind = "wheel_flat"', 'kind = "wheel_burn"')
    with pytest.raises(ValueError, match="irregularity kind must be one of"):
        study_from_toml(text)


def test_new_kinds_in_a_study_file():
    text = _C62A_DEFAULTS + textwrap.dedent("""\
        [[case]]
        irregularity = [{spectrum = "fra6"}, {kind = "roughness", rail = "iso3095", level_offset = 5.0},
                        {kind = "corrugation", wavelength = 0.05, depth = 5e-5, length = 2.0, position = 30.0}]
        """)
    study = study_from_toml(text)
    parts = study.cases[0].irregularity
    assert [type(p) for p in parts] == [RandomProfile, RoughnessProfile, Corrugation]
    assert study.cases[0].factor_labels()["irregularity"] == "fra6+roughness+corrugation"
    again = study_from_toml(study.to_toml())
    assert again.cases[0].case_id == study.cases[0].case_id
