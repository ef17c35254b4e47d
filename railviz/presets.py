"""Named vehicles and tracks of the paper (Di Mino et al.), each traceable to its table.

Values the paper does not give (pitch inertias of the ALn 688, the geometry of the C62A and the
ETR500, wheel radii) are filled from published vehicle data or estimated; each preset's
``source`` says which. Vary a preset with ``preset.replace(...)`` (``dataclasses.replace``).

Examples
--------
>>> from railviz import presets
>>> presets.vehicle_names()
['ALn688', 'C62A', 'ETR500']
>>> presets.vehicle("ETR500").car_body_mass
29670.0
"""

from __future__ import annotations

import dataclasses

from railviz.parameters import field_info, fields_info
from railviz.rail import RailSection
from railviz.track import Track, hertz_constant
from railviz.vehicle import Vehicle

__all__ = [
    "ALN688",
    "C62A",
    "ETR500",
    "ALCAMO_MARSALA",
    "UIC60_RIGID_SAND",
    "UIC60_RIGID_CLAY",
    "UIC60_ELASTIC_SAND",
    "UIC60_ELASTIC_CLAY",
    "RAIL_60E1",
    "RAIL_54E1",
    "RAIL_50E5",
    "rail_names",
    "rail",
    "vehicle_names",
    "track_names",
    "vehicle",
    "track",
    "get",
    "describe",
    "derived",
    "table_4_levels",
    "is_preset_length",
    "UNITS",
]

# The vehicles are written out value by value as the paper prints them, so that every number
# can be checked against its source line by line: the ALn 688 as a column of Table 1, with the
# estimates for what the table lacks beside them; the C62A and the ETR 500 as the rows of
# Table 3, the two vehicles side by side (a single table, not two look-alike calls).

#: ALn 688 diesel railcar of the validation case (paper, Table 1).
ALN688 = Vehicle(
    name="ALn688",
    car_body_mass=28800.0,
    # Table 1 gives no inertias: thin-body estimate J_c = M_c L^2 / 12 with L = 23.54 m.
    car_body_pitch_inertia=28800.0 * 23.54**2 / 12.0,
    bogie_mass=3600.0,
    # Estimate J_t = M_t (1.5 * wheelbase)^2 / 12: a frame about 1.5 wheelbases long.
    bogie_pitch_inertia=3600.0 * (1.5 * 2.45) ** 2 / 12.0,
    wheelset_mass=500.0,
    # Table 1 prints 5e5 and 8.8e5 "kN/m"; read as N/m they match the magnitudes of the
    # other vehicles (docs/paper-corrections.md).
    primary_stiffness=5.0e5,
    primary_damping=500.0,
    secondary_stiffness=8.8e5,
    secondary_damping=41500.0,
    half_bogie_spacing=15.95 / 2.0,
    half_wheelbase=2.45 / 2.0,
    # Estimate: 0.91 m new wheel diameter, usual for Italian railcars of this family.
    wheel_radius=0.455,
    length=23.54,
    source=(
        "Paper Table 1 (masses, geometry, suspension; stiffnesses read as N/m). "
        "Estimated: J_c = M_c L^2/12, J_t = M_t (1.5 x wheelbase)^2/12, wheel radius 0.455 m."
    ),
)

#: Paper Table 3, row by row as printed: parameter -> (C62A, ETR500).
_TABLE_3 = {                                # C62A      ETR500
    "car_body_mass": (77000.0, 29670.0),    # M_c [kg]
    "bogie_mass": (1100.0, 6250.0),         # M_t [kg]
    "wheelset_mass": (1200.0, 1580.0),      # M_w [kg]
    "car_body_pitch_inertia": (1.2e6, 1.824e6),     # J_c [kg m^2]
    "bogie_pitch_inertia": (760.0, 2500.0),         # J_t [kg m^2]
    "primary_stiffness": (2.14e6, 1.6175e6),        # K_s1 [N/m]
    "primary_damping": (49000.0, 1470.0),           # C_s1 [N s/m]
    "secondary_stiffness": (5.32e6, 722200.0),      # K_s2 [N/m]
    "secondary_damping": (70000.0, 63800.0),        # C_s2 [N s/m]
}
#: The geometry Table 3 lacks, from published vehicle data: parameter -> (C62A, ETR500).
#: C62A: bogie centres 8.7 m, three-piece bogie wheelbase 1.75 m, wheel diameter 0.84 m,
#: length over couplers 13.438 m. ETR 500 power car: bogie centres 11.0 m, wheelbase 3.0 m,
#: wheel diameter 1.04 m, length 20.25 m (rounded).
_TABLE_3_GEOMETRY = {
    "half_bogie_spacing": (8.7 / 2.0, 11.0 / 2.0),
    "half_wheelbase": (1.75 / 2.0, 3.0 / 2.0),
    "wheel_radius": (0.42, 0.52),
    "length": (13.438, 20.25),
}
_TABLE_3_VEHICLES = ("C62A", "ETR500")


def _table_3_vehicle(name: str, source: str) -> Vehicle:
    """The column ``name`` of Table 3, completed with its geometry."""
    column = _TABLE_3_VEHICLES.index(name)
    values = {key: row[column] for key, row in (_TABLE_3 | _TABLE_3_GEOMETRY).items()}
    return Vehicle(name=name, source=source, **values)


#: C62A open freight wagon of the sensitivity study (paper, Table 3).
C62A = _table_3_vehicle("C62A", (
    "Paper Table 3 (masses, inertias, suspension). Geometry not in the paper: published "
    "C62A wagon data, bogie centres 8.7 m, wheelbase 1.75 m, wheel diameter 0.84 m, "
    "length 13.438 m (stated estimates where sources vary)."))

#: ETR 500 high-speed power car of the sensitivity study (paper, Table 3).
ETR500 = _table_3_vehicle("ETR500", (
    "Paper Table 3 (masses, inertias, suspension). Geometry not in the paper: ETR 500 "
    "power car data, bogie centres 11.0 m, wheelbase 3.0 m, wheel diameter 1.04 m, "
    "length 20.25 m (rounded published values; estimates)."))

# --- Rails ---------------------------------------------------------------------------------
# Profile masses, areas and second moments of area (about the horizontal axis) as tabulated for
# the EN 13674-1 profiles (Annex A); the areas are the masses over 7850 kg/m^3. The Timoshenko
# shear coefficient of a flat-bottom rail in vertical bending is near 0.4 (values of 0.34-0.4 are
# used in the track-dynamics literature, e.g. Grassie et al. 1982, Thompson 2009).
_RAIL_SOURCE = ("EN 13674-1 (Vignole rails 46 kg/m and above), Annex A profile data; "
                "E = 210 GPa, G = E/2.6, shear coefficient 0.4 (Thompson, Railway Noise and "
                "Vibration, 2009)")

#: 60E1 (formerly UIC 60) rail.
RAIL_60E1 = RailSection(
    name="60E1", mass_per_length=60.21, area=76.70e-4, second_moment=3038.3e-8,
    source=_RAIL_SOURCE + "; 60E1: 60.21 kg/m, 76.70 cm^2, I = 3038.3 cm^4.",
)
#: 54E1 (formerly UIC 54) rail.
RAIL_54E1 = RailSection(
    name="54E1", mass_per_length=54.77, area=69.77e-4, second_moment=2337.9e-8,
    source=_RAIL_SOURCE + "; 54E1: 54.77 kg/m, 69.77 cm^2, I = 2337.9 cm^4.",
)
#: 50E5 (formerly 50 UNI, the Italian 50 kg/m rail) rail.
RAIL_50E5 = RailSection(
    name="50E5", mass_per_length=49.90, area=63.57e-4, second_moment=1844.0e-8,
    source=(_RAIL_SOURCE + "; 50E5: 49.90 kg/m, 63.57 cm^2, I = 1844 cm^4 (the paper's Table 2 "
            "EI = 3.8724e6 N m^2 is this I at 210 GPa)."),
)

_RAILS = {r.name: r for r in (RAIL_60E1, RAIL_54E1, RAIL_50E5)}
# Former designations, accepted by rail().
_RAIL_ALIASES = {"UIC60": "60E1", "UIC54": "54E1", "50UNI": "50E5"}


#: Alcamo–Marsala line, km 116: ballast, wooden sleepers, K fastener (paper, Table 2).
ALCAMO_MARSALA = Track(
    name="alcamo-marsala",
    rail_bending_stiffness=3872400.0,
    rail_mass=50.0,
    length=64.35,
    sleeper_spacing=0.65,
    rail_pad_stiffness=265e6,
    rail_pad_damping=40e3,
    sleeper_mass=33.0,
    ballast_stiffness=240e6,
    ballast_damping=58.8e3,
    ballast_mass=700.0,
    ballast_shear_stiffness=78.4e6,
    ballast_shear_damping=80e3,
    subgrade_stiffness=76.85e6,
    subgrade_damping=64.6e3,
    # 100 sleepers at x = 0 .. l and 200 modes (section 2.4; the 2 l / l_s rule gives 198):
    # the paper's 410 degrees of freedom.
    mode_count=200,
    rail_head_radius=0.3,
    # The paper's EI and m_r with the section of the 50E5 rail for a Timoshenko rail.
    rail_area=RAIL_50E5.area,
    rail_second_moment=RAIL_50E5.second_moment,
    rail_shear_coefficient=RAIL_50E5.shear_coefficient,
    source=(
        "Paper Table 2 and section 2.4 (100 sleepers, 200 modes, 410 DOF). "
        "Rail head radius 0.3 m (50 E5 / UIC 50 rail) for the Hertz constant. Rail section "
        "(area, second moment, shear coefficient 0.4) of the 50E5 profile, EN 13674-1."
    ),
)


#: Paper Table 4, the rail track block (the same for the four UIC60 tracks).
_TABLE_4_TRACK = {
    "length": 30.0,                         # l [m]
    "rail_bending_stiffness": 6145500.0,    # EI [N m^2]
    "sleeper_spacing": 0.6,                 # l_s [m]
    "rail_mass": 60.0,                      # m_f [kg/m]
    "sleeper_mass": 250.0,                  # M_s [kg]
    "ballast_stiffness": 240e6,             # K_b [N/m]
    "ballast_mass": 700.0,                  # M_b [kg]
    "ballast_damping": 58.80e3,             # C_b [N s/m]
    "ballast_shear_stiffness": 78.40e6,     # K_w [N/m]
    "ballast_shear_damping": 80e3,          # C_w [N s/m]
}
#: Paper Table 4, the fastener blocks: K_p [N/m] and C_p [N s/m].
_TABLE_4_FASTENERS = {
    "rigid": {"rail_pad_stiffness": 1000e6, "rail_pad_damping": 100e3},
    # Table 4 prints C_p = 12000 x 10^3 N s/m, about a hundred times any pad's damping; read as
    # "120,00 x 10^3" with the decimal comma lost (the table's other entries carry two
    # decimals), i.e. 120e3 N s/m.
    "elastic": {"rail_pad_stiffness": 100.42e6, "rail_pad_damping": 120e3},
}
#: Paper Table 4, the ground blocks: K_f [N/m] and C_f [N s/m].
_TABLE_4_GROUNDS = {
    "sand": {"subgrade_stiffness": 230e6, "subgrade_damping": 48.52e3},
    "clay": {"subgrade_stiffness": 76.85e6, "subgrade_damping": 64.60e3},
}


def _uic60(fastener: str, ground: str) -> Track:
    """The UIC60 track of Table 4 with the given fastener and ground."""
    note = (
        " Elastic-fastener damping: the table's 12000e3 N s/m read as 120e3 N s/m "
        "(lost decimal comma)."
        if fastener == "elastic"
        else ""
    )
    return Track(
        name=f"uic60-{fastener}-{ground}",
        **_TABLE_4_TRACK, **_TABLE_4_FASTENERS[fastener], **_TABLE_4_GROUNDS[ground],
        rail_head_radius=0.3,
        # The paper's EI (E I = 6.1455e6 N m^2) and m_r with the 60E1 section.
        rail_area=RAIL_60E1.area,
        rail_second_moment=RAIL_60E1.second_moment,
        rail_shear_coefficient=RAIL_60E1.shear_coefficient,
        source=(f"Paper Table 4: UIC60 rail, concrete sleepers, {fastener} fastener, {ground}."
                f"{note} Rail section (area, second moment, shear coefficient 0.4) of the 60E1 "
                "profile, EN 13674-1."),
    )


#: UIC60 track of Table 4, rigid fastener, on sand.
UIC60_RIGID_SAND = _uic60("rigid", "sand")
#: UIC60 track of Table 4, rigid fastener, on clay.
UIC60_RIGID_CLAY = _uic60("rigid", "clay")
#: UIC60 track of Table 4, elastic fastener, on sand.
UIC60_ELASTIC_SAND = _uic60("elastic", "sand")
#: UIC60 track of Table 4, elastic fastener, on clay.
UIC60_ELASTIC_CLAY = _uic60("elastic", "clay")

#: The Table 4 levels of each UIC60 track preset: name -> (fastener, ground).
_TABLE_4_LEVELS = {f"uic60-{fastener}-{ground}": (fastener, ground)
                   for fastener in _TABLE_4_FASTENERS for ground in _TABLE_4_GROUNDS}


def table_4_levels(name: str) -> dict[str, str]:
    """The fastener and ground of a Table 4 track, by its name.

    Parameters
    ----------
    name : str
        Track name, e.g. ``"uic60-elastic-clay"`` (a preset's, also after ``replace``).

    Returns
    -------
    dict
        ``{"fastener": "elastic", "ground": "clay"}``; empty for any other track.
    """
    levels = _TABLE_4_LEVELS.get(name)
    return {} if levels is None else {"fastener": levels[0], "ground": levels[1]}


_VEHICLES = {v.name: v for v in (ALN688, C62A, ETR500)}
_TRACKS = {
    t.name: t
    for t in (ALCAMO_MARSALA, UIC60_RIGID_SAND, UIC60_RIGID_CLAY, UIC60_ELASTIC_SAND,
              UIC60_ELASTIC_CLAY)
}

#: Unit of every parameter of :class:`Vehicle` and :class:`Track` (from their declarations,
#: :func:`railviz.parameters.fields_info`; ``rail_model`` is a name, ``"-"``).
UNITS = {name: info.unit for model in (Vehicle, Track)
         for name, info in fields_info(model).items()} | {"rail_model": "-"}


def _lookup(table: dict, name: str, kind: str):
    if name in table:
        return table[name]
    folded = {k.lower().replace("_", "-").replace(" ", ""): v for k, v in table.items()}
    key = str(name).lower().replace("_", "-").replace(" ", "")
    if key in folded:
        return folded[key]
    raise ValueError(f"{kind} must be one of {sorted(table)}, got {name!r}")


def rail_names() -> list[str]:
    """Names of the rail profile presets."""
    return list(_RAILS)


def rail(name: str) -> RailSection:
    """Rail profile preset by name (``"60E1"``, ``"54E1"``, ``"50E5"``; ``"UIC60"`` etc. too).

    ``track.replace(**presets.rail("60E1").track_fields())`` puts that rail in a track.
    """
    key = str(name).upper().replace(" ", "").replace("_", "").replace("-", "")
    key = _RAIL_ALIASES.get(key, key)
    if key in _RAILS:
        return _RAILS[key]
    raise ValueError(f"rail must be one of {rail_names()} (or {sorted(_RAIL_ALIASES)}), "
                     f"got {name!r}")


def vehicle_names() -> list[str]:
    """Names of the vehicle presets."""
    return list(_VEHICLES)


def track_names() -> list[str]:
    """Names of the track presets."""
    return list(_TRACKS)


def vehicle(name: str) -> Vehicle:
    """Vehicle preset by name (case and ``-``/``_`` insensitive)."""
    return _lookup(_VEHICLES, name, "vehicle")


def track(name: str) -> Track:
    """Track preset by name (case and ``-``/``_`` insensitive)."""
    return _lookup(_TRACKS, name, "track")


def is_preset_length(track: Track) -> bool:
    """True if a section is a track preset's at that preset's own length.

    The presets' lengths are those of the sources' sections (64.35 m, 30 m), which
    :func:`railviz.simulate` lengthens by whole sleeper bays when a train needs more; a length
    set by the user (``replace(length=...)``, a track made by hand) is run as given. A Track
    does not record who set its length: one set to exactly the preset's own counts as the
    preset's (pass ``fit_length=False`` to :func:`railviz.simulate` to run it as given; the
    command line does so for any ``--track-length``).

    Parameters
    ----------
    track : Track
        The section; its ``name`` is compared with the presets' (exactly, as the presets return
        it) and its ``length`` [m] with that preset's, whatever else was changed.

    Returns
    -------
    bool
    """
    preset = _TRACKS.get(track.name)
    return preset is not None and track.length == preset.length


def get(name: str) -> Vehicle | Track:
    """Vehicle or track preset by name (case and ``-``/``_`` insensitive)."""
    for lookup in (vehicle, track):
        try:
            return lookup(name)
        except ValueError:
            pass
    raise ValueError(f"preset must be one of {vehicle_names() + track_names()}, got {name!r}")


def _model(name_or_model) -> Vehicle | Track:
    """The Vehicle or Track of a preset name, or the model itself."""
    if isinstance(name_or_model, (Vehicle, Track)):
        return name_or_model
    return get(name_or_model)


def _support_stiffness(model: Track) -> float:
    """Static stiffness of one rail support: pad, ballast and subgrade in series [N/m]."""
    layers = [model.rail_pad_stiffness, model.ballast_stiffness]
    if not model.two_layer:
        layers.append(model.subgrade_stiffness)
    return 1.0 / sum(1.0 / k for k in layers)


def _derived_track(model: Track) -> dict:
    support = _support_stiffness(model)
    modulus = support / model.sleeper_spacing
    out = {
        "n_sleepers": (model.n_sleepers, "-", "sleepers N"),
        "n_modes": (model.n_modes, "-", "rail modes K (default round(2 l / l_s))"),
        "n_modes_for_rail_acceleration": (
            int(round(3.0 * model.length / model.sleeper_spacing)), "-",
            "rail modes advised for peak rail accelerations, 3 l / l_s"),
        "n_dof": (model.n_dof, "-", "track degrees of freedom K + 2N; each vehicle adds 10"),
        "support_stiffness": (support, "N/m",
                              "one support, pad, ballast and subgrade in series (static)"),
        "foundation_modulus": (modulus, "N/m^2", "support stiffness per metre of rail, k / l_s"),
        "characteristic_length": (
            (4.0 * model.rail_bending_stiffness / modulus) ** 0.25, "m",
            "(4 EI l_s / k)^(1/4): the rail on its supports as a Winkler beam"),
    }
    if model.hertz_constant is not None:
        out["hertz_constant"] = (model.hertz_constant, "N/m^1.5", "C_H as given")
    else:
        for v in _VEHICLES.values():
            out[f"hertz_constant[{v.name}]"] = (
                model.contact_constant(v.wheel_radius), "N/m^1.5",
                f"C_H for the {v.name} wheel, r = {v.wheel_radius:g} m (eqs. 25-26)")
    return out


def _derived_vehicle(model: Vehicle) -> dict:
    load = float(model.static_wheel_loads()[0])
    out = {
        "total_mass": (model.total_mass, "kg", "M_c + 2 M_t + 4 M_w, the whole vehicle"),
        "static_wheel_load": (load, "N", f"on the modelled rail (rail_share {model.rail_share:g})"),
        "wheel_span": (model.wheel_span, "m", "first to last wheel, 2 (l_c + l_t)"),
    }
    # The Hertz constant depends on the rail head too: one value per radius of the track presets.
    radii = sorted({t.rail_head_radius for t in _TRACKS.values()})
    for radius in radii:
        ch = hertz_constant(model.wheel_radius, radius)
        suffix = "" if len(radii) == 1 else f"[R_t={radius:g}m]"
        out["hertz_constant" + suffix] = (
            ch, "N/m^1.5", f"C_H on a rail head of radius R_t = {radius:g} m (eqs. 25-26)")
        out["static_contact_compression" + suffix] = (
            (load / ch) ** (2.0 / 3.0), "m", "Hertz compression under the static wheel load")
    return out


def derived(name_or_model) -> dict:
    """Quantities derived from a preset's (or any Vehicle's or Track's) parameters.

    Parameters
    ----------
    name_or_model : str or Vehicle or Track
        A preset name (see :func:`vehicle_names`, :func:`track_names`) or a model.

    Returns
    -------
    dict
        ``{name: (value, unit, meaning)}``. For a track: sleepers, rail modes, degrees of
        freedom, the static support stiffness and foundation modulus, the characteristic
        length of the rail on its supports and the Hertz constant ``C_H`` [N/m^1.5] for the
        wheel of each vehicle preset. For a vehicle: total mass, static wheel load on the
        modelled rail, wheel span, ``C_H`` and the static Hertz compression.
    """
    model = _model(name_or_model)
    if isinstance(model, Track):
        return _derived_track(model)
    return _derived_vehicle(model)


def _unit(model, name: str) -> str:
    info = field_info(model, name)
    return info.unit if info is not None else "-"


def describe(name_or_model) -> dict:
    """Parameters of a preset (or of any Vehicle/Track) as ``{name: (value, unit)}``.

    The parameters come first, then the values :func:`derived` from them (number of sleepers
    and modes, degrees of freedom, characteristic length, Hertz constant, static wheel load),
    so a user sees the model's size.

    Parameters
    ----------
    name_or_model : str or Vehicle or Track
        A preset name or a model.

    Returns
    -------
    dict
        ``{name: (value, unit)}``; a parameter left to its default rule is ``None`` here and
        has its value among the derived entries.
    """
    model = _model(name_or_model)
    out = {}
    for f in dataclasses.fields(model):
        if f.name in ("name", "source"):
            continue
        out[f.name] = (getattr(model, f.name), _unit(model, f.name))
    for key, (value, unit, _meaning) in derived(model).items():
        out[key] = (value, unit)
    return out
