"""A dashboard case as a study definition (TOML) and as a Python script that reproduces it.

Both are built from the same :func:`railviz.app.state.build_inputs` the run used, so the
exported case is the case on display: the same (possibly lengthened) track, the same
irregularity, time step and start. Wheels are numbered from 1 in the dashboard and from 0 in
Python, TOML and the command line; the exported files say so where it matters.
"""

from __future__ import annotations

import re

from railviz import presets
from railviz import studies
from railviz.app.state import NO_IRREGULARITY, OFF, TRACK_PARAMETERS, UM_PER_M, _spectrum_name, \
    build_inputs, describe_settings
from railviz.units import MM

__all__ = ["case_of", "study_toml", "python_script", "file_stem"]


def case_of(settings: dict) -> studies.Case:
    """The :class:`railviz.studies.Case` of dashboard settings.

    Parameters
    ----------
    settings : dict
        The dashboard's controls in display units (km/h, mm, MN/m, µs, ...), as
        :meth:`~railviz.app.state.SimulationControls.settings` gives them.

    Returns
    -------
    railviz.studies.Case
        The case in SI units: the (possibly lengthened) track, the irregularity, time step,
        start and filter the run used, labelled with the settings in one line.

    Raises
    ------
    ValueError
        For settings the dashboard would refuse (:func:`~railviz.app.state.build_inputs`).
    """
    inputs = build_inputs(settings)
    return studies.Case.from_kmh(settings["vehicle"], inputs.track, float(settings["speed_kmh"]),
                                 inputs.irregularity, n_vehicles=int(settings["n_vehicles"]),
                                 dt=inputs.options["dt"], initial=settings["initial"],
                                 filter_cutoff=inputs.options["filter_cutoff"],
                                 labels={"dashboard": describe_settings(settings)})


def study_toml(settings: dict) -> str:
    """The case as a one-case study (``railviz study run FILE.toml --out DIR``).

    Parameters
    ----------
    settings : dict
        The dashboard's controls in display units (km/h, mm, MN/m, µs, ...), as
        :meth:`~railviz.app.state.SimulationControls.settings` gives them.

    Returns
    -------
    str
        The study's TOML text, headed by comments: the settings in one line, the command that
        runs it and the wheel numbering (from 0).

    Raises
    ------
    ValueError
        For settings the dashboard would refuse.
    """
    study = studies.Study([case_of(settings)], name="dashboard case")
    head = ("# Exported from the railviz dashboard: " + describe_settings(settings) + "\n"
            "# Run it with: railviz study run THIS_FILE.toml --out studies/dashboard_case\n"
            "# Wheel numbers here count from 0 (the dashboard counts from 1).\n")
    return head + study.to_toml()


def _float(value: float) -> str:
    return repr(float(value))


def python_script(settings: dict) -> str:
    """A Python script that runs the case with the public railviz API and prints its maxima.

    Parameters
    ----------
    settings : dict
        The dashboard's controls in display units (km/h, mm, MN/m, µs, ...), as
        :meth:`~railviz.app.state.SimulationControls.settings` gives them.

    Returns
    -------
    str
        The script's text, in SI units: the preset track with the changed values, the
        irregularity, and ``railviz.simulate`` with the run's time step, start and filter.

    Raises
    ------
    ValueError
        For settings the dashboard would refuse.
    """
    s = settings
    inputs = build_inputs(s)
    preset = presets.track(s["track"])
    changes = {attr: getattr(inputs.track, attr) for attr, _ in TRACK_PARAMETERS.values()
               if getattr(inputs.track, attr) != getattr(preset, attr)}
    changes["mode_count"] = int(s["n_modes"])
    if inputs.track.rail_model != preset.rail_model:
        changes["rail_model"] = inputs.track.rail_model
    change_text = ", ".join(f"{k}={_float(v)}" if isinstance(v, float) else f"{k}={v!r}" for k, v in changes.items())
    lines = [
        f'"""{describe_settings(s)} (exported from the railviz dashboard)."""',
        "import railviz",
        "from railviz import presets",
        "from railviz.irregularity import Corrugation, DippedJoint, RandomProfile, RoughnessProfile, WheelFlat",
        "from railviz.units import kmh_to_m_s",
        "",
        f"vehicle = presets.vehicle({s['vehicle']!r})",
        f"train = railviz.Train.of(vehicle, {int(s['n_vehicles'])})",
        f"track = presets.track({s['track']!r}).replace({change_text})",
    ]
    if int(s["n_vehicles"]) > 1:
        lines.append("track = railviz.fit_track(track, train)  # lengthened so every wheel passes mid-track")
    parts = []
    spectrum = _spectrum_name(s["spectrum"], s["spectrum_class"]) if s["spectrum"] != NO_IRREGULARITY else None
    if spectrum is not None:
        parts.append(f"RandomProfile({spectrum!r}, seed={int(s['seed'])})")
    if s["roughness"] != OFF:
        parts.append(f"RoughnessProfile(rail={s['roughness']!r}, seed={int(s['seed'])}, "
                     f"level_offset={_float(s['roughness_level_dB'])}, "
                     f"wavelength_min={_float(s['roughness_shortest_mm'] * MM)})")
    if s["corrugation"] != OFF:
        where = (f", length={_float(s['corrugation_length_m'])}, position={_float(s['corrugation_position_m'])}"
                 if s["corrugation"] == "isolated" else "")
        parts.append(f"Corrugation(wavelength={_float(s['corrugation_wavelength_mm'] * MM)}, "
                     f"depth={_float(s['corrugation_depth_um'] / UM_PER_M)}{where})")
    if s["defect"] == "dipped joint":
        parts.append(f"DippedJoint(depth={_float(s['joint_depth_mm'] * MM)}, length={_float(s['joint_length_m'])}, "
                     f"position={_float(s['joint_position_m'])})")
    elif s["defect"] == "wheel flat":
        parts.append(f"WheelFlat(depth={_float(s['flat_depth_mm'] * MM)}, length={_float(s['flat_length_mm'] * MM)}, "
                     f"wheel={int(s['flat_wheel']) - 1}, wheel_radius=vehicle.wheel_radius)"
                     f"  # wheel {int(s['flat_wheel'])} of the dashboard: Python counts from 0")
    if parts:
        lines.append("irregularity = " + " + ".join(p.split("  #")[0] for p in parts)
                     + ("  #" + parts[-1].split("  #")[1] if "  #" in parts[-1] else ""))
    else:
        lines.append("irregularity = None  # smooth rail")
    lines += [
        f"result = railviz.simulate(train, track, speed=kmh_to_m_s({_float(s['speed_kmh'])}), "
        f"irregularity=irregularity,",
        f"                          dt={_float(inputs.options['dt'])}, initial={s['initial']!r}, "
        f"filter_cutoff={_float(inputs.options['filter_cutoff'])})",
        "for name, value in result.maxima().items():",
        "    print(f\"{name:28s} {value:.6g}\")",
        "",
    ]
    return "\n".join(lines)


def file_stem(settings: dict) -> str:
    """A file name stem for the case: 'railviz_ALn688_alcamo-marsala_90kmh'.

    Parameters
    ----------
    settings : dict
        The dashboard's controls; only the vehicle, the track and the speed [km/h] are used
        (missing ones are left empty).

    Returns
    -------
    str
        Letters, digits, ``_``, ``.`` and ``-`` only: safe as a file name.
    """
    raw = f"railviz_{settings.get('vehicle', '')}_{settings.get('track', '')}_{settings.get('speed_kmh', 0):g}kmh"
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", raw)
