"""railviz: vertical dynamic interaction of railway vehicles and a discretely supported track.

The model is a 10-degree-of-freedom vehicle (or a train of them) on a modal Euler–Bernoulli
rail over discrete pads, sleepers, ballast with shear coupling and subgrade, coupled by
nonlinear Hertz contact with loss of contact, excited by random or measured track
irregularity and isolated defects, and integrated with Newmark's average-acceleration rule.

Examples
--------
>>> import railviz
>>> from railviz import presets
>>> from railviz.units import kmh_to_m_s
>>> result = railviz.simulate(presets.vehicle("ALn688"), presets.track("alcamo-marsala"),
...                           speed=kmh_to_m_s(90))
>>> result.n_dof
410
"""

from importlib.metadata import PackageNotFoundError, version as _version

from railviz import presets
from railviz.frequency_response import (
    DecayRate,
    Receptance,
    decay_rate,
    receptance,
    resonances,
    track_position,
)
from railviz.rail import RailModes, RailSection, rail_modes
from railviz.result import MAXIMA_KEYS, Result, SolverReport
from railviz.simulation import SimulationDivergedError, fit_track, max_time_step, simulate
from railviz.track import Track, hertz_constant
from railviz.vehicle import Train, Vehicle

try:
    __version__ = _version("railviz")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.1.0"

__all__ = [
    "simulate",
    "Result",
    "SolverReport",
    "SimulationDivergedError",
    "Vehicle",
    "Train",
    "Track",
    "hertz_constant",
    "max_time_step",
    "fit_track",
    "presets",
    "receptance",
    "decay_rate",
    "resonances",
    "track_position",
    "Receptance",
    "DecayRate",
    "rail_modes",
    "RailModes",
    "RailSection",
    "MAXIMA_KEYS",
    "__version__",
]
