"""Teaching scenarios: named settings of the dashboard, each with what to look at.

A scenario sets the controls (display units) from the default case; a *comparison* scenario
also names a second setting, run first and pinned, so the two appear overlaid.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Scenario", "SCENARIOS", "scenario_names"]


@dataclass(frozen=True)
class Scenario:
    """Settings for the controls, a pinned comparison (optional) and an explanation.

    Attributes
    ----------
    name : str
        The scenario's name in the menu.
    settings : dict
        Controls the scenario sets, in display units (the others keep the default case's).
    explanation : str
        What to look at, shown above the plots.
    compare_with : dict
        Changes to ``settings`` for the run pinned beside it (empty: no comparison).
    """

    name: str
    settings: dict
    explanation: str
    compare_with: dict = field(default_factory=dict)  # changes to `settings` for the pinned run


SCENARIOS = {s.name: s for s in (
    Scenario(
        "Validation case (paper, 90 km/h)",
        {},
        "The paper's validation run: the ALn 688 railcar at 90 km/h on the Alcamo–Marsala line, FRA "
        "class 6 roughness. The contact forces stay within a few per cent of the static wheel load: "
        "a smooth track at a moderate speed."),
    Scenario(
        "Dipped joint at 120 km/h",
        {"speed_kmh": 120.0, "defect": "dipped joint", "joint_depth_mm": 2.0, "joint_length_m": 0.6},
        "A 2 mm dipped rail joint in the middle of the section. Look at the contact forces as each "
        "wheel crosses it: a short sharp peak (the wheel hitting the far side of the dip) and a "
        "slower, lower second peak as wheel and rail bounce together on the track. The rail–sleeper "
        "force and the accelerations jump at the same instants. Raise the speed and both peaks grow."),
    Scenario(
        "Wheel flat",
        {"spectrum": "none", "defect": "wheel flat", "flat_depth_mm": 0.5, "flat_length_mm": 80.0,
         "flat_wheel": 1},
        "A 0.5 mm flat on the first wheel, on a smooth rail so that only the flat excites the track. "
        "The impacts repeat once per wheel turn (about every 2.7 m). Look for the force dropping "
        "towards zero just before each impact (the wheel nearly leaves the rail) and the large rail "
        "acceleration spikes; the key numbers count the steps with loss of contact."),
    Scenario(
        "Soft clay against stiff sand",
        {"track": "uic60-elastic-clay", "vehicle": "C62A", "speed_kmh": 108.0, "spectrum": "fra",
         "spectrum_class": "5"},
        "The same wagon, speed and roughness on a UIC60 track on soft clay (shown) and on stiff sand "
        "(pinned, dashed). On clay the rail deflects much more, but the forces and accelerations "
        "change less than one might expect: the ground is far below the rail, behind the pads and "
        "the ballast.",
        compare_with={"track": "uic60-elastic-sand"}),
    Scenario(
        "Rigid against elastic fastener",
        {"track": "uic60-elastic-sand", "vehicle": "C62A", "speed_kmh": 108.0, "spectrum": "fra",
         "spectrum_class": "5"},
        "The same case with an elastic rail pad (shown, about 100 MN/m) and a rigid fastening "
        "(pinned, dashed, about 1000 MN/m). The elastic pad lets the rail deflect more and lowers "
        "the rail–sleeper force and the sleeper acceleration: it filters what reaches the sleeper.",
        compare_with={"track": "uic60-rigid-sand"}),
    Scenario(
        "Corrugation at 100 km/h: the pinned–pinned peak",
        {"speed_kmh": 100.0, "corrugation": "periodic", "corrugation_wavelength_mm": 27.0,
         "corrugation_depth_um": 20.0, "dt_us": 50.0, "filter_Hz": 2000.0},
        "Rail corrugation 27 mm long and 20 µm deep along the whole track, at 100 km/h: the wheels "
        "roll over about 1030 crests a second, the pinned–pinned frequency of this track (the rail "
        "bending between sleepers as if pinned at each). Look at the spectra: the rail acceleration "
        "peaks near 1 kHz, hundreds of times the acceleration of the long-wave irregularity alone, and "
        "the contact force swings far about the static load. The time step is 50 µs and the "
        "acceleration filter 2 kHz, so that the band is resolved. Change the speed or the wavelength "
        "and the response falls as the excitation leaves the resonance."),
    Scenario(
        "Train of 6 cars",
        {"n_vehicles": 6, "speed_kmh": 90.0},
        "Six ALn 688 cars coupled: 24 wheels (the legend lists them; click an entry to fade it). "
        "The section is lengthened to hold the train. At mid-track the rail displacement shows "
        "one dip per bogie passing; the wheels of one car see the same profile one after another."),
)}


def scenario_names() -> list[str]:
    """The scenarios in menu order."""
    return list(SCENARIOS)
