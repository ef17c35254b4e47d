"""``simulate()``: run a vehicle or a train over a track section.

Choices the paper leaves open, made here (see also docs/conventions.md):

- The train starts fully on the track, its last wheel one sleeper spacing from the start of the
  rail, and runs at constant speed until its first wheel is one sleeper spacing from the far
  end. The simply supported rail ends are thus never crossed.
- ``initial="static"`` (default) starts from the static equilibrium of vehicle and track under
  gravity at the start position, with the velocities of that equilibrium carried along at the
  train's speed and the displacements shifted so the springs balance the dampers at that
  velocity (see docs/model.md), so there is no start-up transient. ``initial="rest"`` starts
  at rest with every spring unstretched and the wheels just touching the rail, the paper's
  null initial conditions (its Fig. 7b shows the ~0.2 s transient this causes).
- Responses are read at mid-length: rail displacement and acceleration at ``l/2``, the
  sleeper nearest ``l/2`` and its rail pad force. Accelerations are also given low-pass
  filtered (4th-order Butterworth, applied forward and backward so without phase shift) at
  ``filter_cutoff``, because their peaks are carried by kHz rail modes that neither converge
  in the mode count nor pass through an accelerometer's bandwidth.
"""

from __future__ import annotations

import functools
import math
import time as _time
from dataclasses import dataclass
from typing import Any

import numpy as np

from railviz import newmark, presets, solver
from threadpoolctl import ThreadpoolController

from railviz._validation import (
    MAX_MODES,
    check_in_range,
    check_integer,
    check_positive,
)
from railviz._warnings import warn
from railviz.irregularity import (
    CombinedIrregularity,
    RandomProfile,
    excitation_frequency,
    limit_in_words,
    resolution_limits,
)
from railviz.parameters import SPEED
from railviz.result import PointResponse, Result, SolverReport
from railviz.solver import SimulationDivergedError
from railviz.solver.operators import MAX_DENSE_DOF, on_sleeper_grid
from railviz.track import Track
from railviz.units import m_s_to_kmh
from railviz.vehicle import STANDARD_GRAVITY, as_train

# SimulationDivergedError (railviz.solver) is importable from here too.
__all__ = [
    "simulate", "max_time_step", "run_layout", "fit_track", "shortest_section",
    "initial_state", "measuring_window", "check_run", "run_memory", "RunPlan",
    "band_time_step", "default_time_step", "default_filter_cutoff", "SectionTooShortError",
]

#: Fewest time steps per period of the fastest mode that must be resolved (see max_time_step).
STEPS_PER_PERIOD = 6
#: Fewest time steps per period of the highest frequency the irregularity excites,
#: ``v / lambda_min`` (Newmark's average acceleration then shifts it by under 1 %).
STEPS_PER_WAVELENGTH = 10
#: Time step of a run when none is given and the irregularity needs no shorter one [s].
DEFAULT_TIME_STEP = 1e-4
#: Cut-off of the accelerations' low-pass filter by default [Hz], raised when the irregularity
#: excites higher frequencies (see :func:`default_filter_cutoff`).
DEFAULT_FILTER_CUTOFF = 500.0
#: The default cut-off sits this factor above ``v / lambda_min`` when it would cut the band:
#: the zero-phase 4th-order Butterworth then passes that frequency at 96 % of its amplitude.
FILTER_MARGIN = 1.5
#: The raised default cut-off stays at most this fraction of the sampling rate [-].
MAX_FILTER_FRACTION = 0.45
#: Most time steps one run may take.
MAX_STEPS = 5_000_000


def _pinned_pinned_frequency(track: Track) -> float:
    """Angular frequency of the rail bending between sleepers, ``(pi/l_s)^2 sqrt(EI/m_r)``."""
    return (math.pi / track.sleeper_spacing) ** 2 * math.sqrt(
        track.rail_bending_stiffness / track.rail_mass
    )


def _excited_frequency(irregularity, speed: float) -> float:
    """``V / lambda_min`` [Hz] of an irregularity or of a sequence of parts (0: none)."""
    if isinstance(irregularity, (list, tuple)):
        return max((excitation_frequency(part, speed) for part in irregularity), default=0.0)
    return excitation_frequency(irregularity, speed)


def band_time_step(irregularity, speed: float) -> float:
    """Largest time step that resolves the irregularity's band at a speed [s].

    The shortest wavelength ``lambda_min`` excites ``f = V / lambda_min`` [Hz]; the step gives
    it :data:`STEPS_PER_WAVELENGTH` steps a period: ``dt = lambda_min / (10 V)``.

    Parameters
    ----------
    irregularity : Irregularity, sequence of them, or None
        The run's irregularity (its ``shortest_wavelength`` [m] is read; none: no limit).
    speed : float
        Running speed ``V`` [m/s], > 0.

    Returns
    -------
    float
        [s]; ``math.inf`` for a smooth rail or an irregularity without a shortest wavelength.
    """
    f_max = _excited_frequency(irregularity, speed)
    return math.inf if f_max == 0.0 else 1.0 / (STEPS_PER_WAVELENGTH * f_max)


def max_time_step(train, track: Track, gravity: float = STANDARD_GRAVITY, *,
                  irregularity=None, speed: float | None = None) -> float:
    """Largest time step for this train and track [s] (and this irregularity at this speed).

    The step must resolve, with at least :data:`STEPS_PER_PERIOD` steps a period, the rail's
    pinned–pinned mode (bending between sleepers, the shortest wave the default mode count
    represents) and the wheelset bouncing on the linearised Hertz spring at the static load:
    :func:`simulate` refuses a longer step. Higher rail modes are integrated stably but not
    accurately (average acceleration), which is why accelerations are also reported low-pass
    filtered.

    Parameters
    ----------
    train : Vehicle or Train
        The vehicle or train.
    track : Track
        The track section.
    gravity : float, optional
        Acceleration of gravity [m/s^2] (sets the static wheel load of the Hertz spring).
    irregularity : Irregularity, optional
        With ``speed``: the limit also resolves the highest frequency the irregularity
        excites, ``V / lambda_min``, with :data:`STEPS_PER_WAVELENGTH` steps a period
        (:func:`band_time_step`). A longer step is accepted by :func:`simulate` (it is stable)
        but noted in ``Result.description["resolution"]``.
    speed : float, optional
        Running speed ``V`` [m/s].

    Returns
    -------
    float
        The largest time step [s].
    """
    limit = _mode_time_step(train, track, gravity)
    if irregularity is not None and speed is not None:
        limit = min(limit, band_time_step(irregularity, speed))
    return limit


def default_time_step(irregularity, speed: float, train=None, track: Track | None = None,
                      gravity: float = STANDARD_GRAVITY) -> float:
    """The time step of a run when none is given [s].

    :data:`DEFAULT_TIME_STEP` (1e-4 s, the paper's), or the step that resolves the
    irregularity's band at the speed (:func:`band_time_step`; with a train and a track, the
    whole :func:`max_time_step`) rounded down to two significant digits when that is shorter.
    The paper's runs keep 1e-4 s: their irregularity's shortest wavelength (1 m) excites at
    most 40 Hz at 144 km/h.

    Parameters
    ----------
    irregularity : Irregularity, sequence of them, or None
        The run's irregularity.
    speed : float
        Running speed ``V`` [m/s], > 0.
    train : Vehicle or Train, optional
        With ``track``: the modes' limit counts too.
    track : Track, optional
        The track section.
    gravity : float, optional
        Acceleration of gravity [m/s^2].

    Returns
    -------
    float
        The time step [s].
    """
    if train is not None and track is not None:
        limit = max_time_step(train, track, gravity, irregularity=irregularity, speed=speed)
    else:
        limit = band_time_step(irregularity, speed)
    if limit >= DEFAULT_TIME_STEP:
        return DEFAULT_TIME_STEP
    digits = 10.0 ** (1 - math.floor(math.log10(limit)))  # two significant digits
    return min(math.floor(limit * digits) / digits, limit)


def default_filter_cutoff(irregularity, speed: float, dt: float) -> float:
    """The cut-off of the accelerations' low-pass filter when none is given [Hz].

    :data:`DEFAULT_FILTER_CUTOFF` (500 Hz), raised to :data:`FILTER_MARGIN` times the highest
    frequency the irregularity excites, ``V / lambda_min``, when that band reaches above it, so
    the filter does not cut what the user asked to excite; at most
    :data:`MAX_FILTER_FRACTION` of the sampling rate ``1 / dt``.

    Parameters
    ----------
    irregularity, speed
        As in :func:`default_time_step`: the run's irregularity and running speed [m/s].
    dt : float
        Time step [s], > 0.

    Returns
    -------
    float
        The cut-off [Hz].
    """
    f_max = _excited_frequency(irregularity, speed)
    cutoff = max(DEFAULT_FILTER_CUTOFF, FILTER_MARGIN * f_max)
    return min(cutoff, MAX_FILTER_FRACTION / check_positive("dt", dt, "s"))


def _mode_time_step(train, track: Track, gravity: float) -> float:
    """Time step limit of the pinned–pinned and wheel-on-Hertz-spring modes [s]."""
    train = as_train(train)
    omegas = [_pinned_pinned_frequency(track)]
    for v in train.vehicles:
        load = float(v.static_wheel_loads(gravity)[0])
        ch = track.contact_constant(v.wheel_radius)
        k_hertz = 1.5 * ch ** (2.0 / 3.0) * load ** (1.0 / 3.0)
        omegas.append(math.sqrt(k_hertz / (v.rail_share * v.wheelset_mass)))
    return 2.0 * math.pi / max(omegas) / STEPS_PER_PERIOD


def run_layout(train, track: Track, speed: float, dt: float, start: float | None = None,
               stop: float | None = None):
    """Start positions of the wheels [m], number of steps, and the run's duration [s].

    Parameters
    ----------
    train : Vehicle or Train
    track : Track
    speed : float
        [m/s].
    dt : float
        [s].
    start, stop : float, optional
        Position of the front wheel at the start and at the end of the run [m]. By default the
        train starts with its last wheel one sleeper spacing from the start of the rail and
        stops with its front wheel one sleeper spacing from the far end.

    Returns
    -------
    x0 : ndarray, shape (n_wheels,)
        Wheel positions at t = 0 [m], front first.
    n_steps : int
    duration : float
        [s].
    """
    train = as_train(train)
    margin = track.sleeper_spacing
    span = train.wheel_span
    if start is None and stop is None and track.length - 2.0 * margin - span <= 0.0:
        need = span + 2.0 * margin
        raise ValueError(
            f"track length must be > {need:g} m to hold the train ({train.name}, wheel span "
            f"{span:g} m) plus one sleeper spacing at each end [m], got {track.length!r}"
        )
    if start is None:
        start = margin + span
    else:
        start = check_in_range("start", start, span, track.length, "m")
    if stop is None:
        stop = track.length - margin
    else:
        stop = check_in_range("stop", stop, span, track.length, "m")
    if stop <= start:
        raise ValueError(
            f"stop must be > start = {start:g} m (front wheel positions, the train runs towards "
            f"larger x) [m], got {stop!r}")
    offsets = train.wheel_offsets
    x0 = start + (offsets - offsets[0])
    n_steps = int(math.floor((stop - start) / (speed * dt) + 1e-9))
    return x0, n_steps, n_steps * dt


def _irregularity_under_wheels(irregularity, positions, travelled):
    """Evaluate ``Z0`` for every wheel along its path, shape (n, n_wheels) [m]."""
    n, nw = positions.shape
    z0 = np.zeros((n, nw))
    if irregularity is None:
        return z0
    if not hasattr(irregularity, "deviation"):
        raise ValueError(
            "irregularity must be None or an object with a deviation(position, travelled, "
            f"wheel_index) method (see railviz.irregularity), got {type(irregularity).__name__}"
        )
    for j in range(nw):
        z0[:, j] = irregularity.deviation(positions[:, j], travelled, j)
    if not np.all(np.isfinite(z0)):
        raise ValueError("irregularity gave non-finite values under the wheels")
    return z0


def _irregularity_along_paths(irregularity, x0, spacing, count):
    """``Z0`` under wheels starting at ``x0`` [m] and rolling ``spacing`` [m] per step, shape
    (count, n_wheels): the irregularity's own ``deviation_along`` where it has one (sums of
    sines are evaluated much faster so), else :func:`_irregularity_under_wheels`."""
    along = getattr(irregularity, "deviation_along", None)
    if along is None:
        rolled = spacing * np.arange(count)
        return _irregularity_under_wheels(irregularity, x0[None, :] + rolled[:, None], rolled)
    z0 = np.array(along(x0, spacing, count), dtype=float)  # a copy: the run writes its row 0
    if not np.all(np.isfinite(z0)):
        raise ValueError("irregularity gave non-finite values under the wheels")
    return z0


def _resolve_wheel_defects(irregularity, train):
    """Fill in wheel radii of wheel flats from the train and check the flats' wheels.

    Returns the irregularity to use: the same object, or a copy whose flats without a radius
    take that of the wheel they sit on.
    """
    parts = getattr(irregularity, "components", None) or (irregularity,)
    radii = [v.wheel_radius for v in train.vehicles for _ in range(4)]
    resolved, changed = [], False
    for part in parts:
        wheel = getattr(part, "wheel", None)
        if wheel is None or not hasattr(part, "wheel_radius"):
            resolved.append(part)
            continue
        if wheel >= train.n_wheels:
            raise ValueError(
                f"wheel of the wheel flat must be in [0, {train.n_wheels - 1}] for "
                f"{train.name}, got {wheel!r}"
            )
        if part.wheel_radius is None:
            part = part.with_wheel_radius(radii[wheel])
            changed = True
        elif abs(part.wheel_radius / radii[wheel] - 1.0) > 0.01:
            warn(
                f"the wheel flat's wheel_radius ({part.wheel_radius:g} m) differs from wheel "
                f"{wheel}'s rolling radius ({radii[wheel]:g} m): its impacts repeat every "
                f"{2 * math.pi * part.wheel_radius:.4g} m of travel",
                stacklevel=4,
            )
        resolved.append(part)
    if not changed:
        return irregularity
    if len(resolved) == 1:
        return resolved[0]
    return CombinedIrregularity(components=tuple(resolved))


def _reach(track: Track, train, clearance, lead):
    """(end distance, lead, reach) of :func:`fit_track`: the reach is the wheel span plus the
    lead and the end distance [m]."""
    e = (solver.end_distance(track) if clearance is None
         else check_positive("clearance", clearance, "m"))
    e = max(e, track.sleeper_spacing)
    lead = e if lead is None else check_in_range("lead", lead, 0.0, 1e4, "m")
    return e, lead, train.wheel_span + lead + e


def shortest_section(track: Track, vehicle, clearance: float | None = None, *,
                     lead: float | None = None, observe=None) -> float:
    """The shortest length of the section on which the whole train passes the observation
    points inside the measuring window [m] (:func:`fit_track`'s condition).

    ``2 (wheel span + lead + clearance)`` for the default observation point, mid-length;
    ``max(observe) + wheel span + lead + clearance`` for given points. :func:`fit_track`
    rounds it up to whole sleeper bays.

    Parameters
    ----------
    track : Track
    vehicle : Vehicle or Train
    clearance, lead, observe
        As in :func:`fit_track` ([m]).

    Returns
    -------
    float
        [m].
    """
    train = as_train(vehicle)
    e, lead, reach = _reach(track, train, clearance, lead)
    if observe is None:
        return 2.0 * reach
    xs = [float(x) for x in np.atleast_1d(observe)]
    if min(xs) < reach:
        raise ValueError(
            f"observe positions must be >= {reach:g} m (wheel span {train.wheel_span:g} m + "
            f"lead {lead:g} m + clearance {e:g} m) for the whole train to pass them, "
            f"got {min(xs)!r}")
    return max(xs) + reach


def fit_track(track: Track, vehicle, clearance: float | None = None, *,
              lead: float | None = None, observe=None) -> Track:
    """The track section lengthened, if needed, so that the whole train passes the observation
    points inside the measuring window.

    With the section returned, a run with the default start and stop takes every wheel of the
    train over every observation point, from ``lead`` before it to ``lead`` after it, while
    every wheel stays at least ``clearance`` from both rail ends (the measuring window of
    :meth:`Result.maxima`). Whole sleeper bays are added with the same build-up; the sleeper
    count returns to its default for the new length; a set ``mode_count`` is scaled with the
    length, so the shortest modal wavelength stays the same. A section already long enough is
    returned as it is.

    Parameters
    ----------
    track : Track
    vehicle : Vehicle or Train
    clearance : float, optional
        Distance every wheel keeps from the rail ends in the measuring window [m]; default
        :func:`railviz.solver.end_distance` (``2 pi`` characteristic lengths).
    lead : float, optional
        Lead-in and lead-out of every wheel at every observation point [m]; default the
        clearance.
    observe : sequence of float, optional
        Observation points [m]; default mid-length of the returned section.

    Returns
    -------
    Track
    """
    need = shortest_section(track, vehicle, clearance, lead=lead, observe=observe)
    if track.length >= need - 1e-9:
        return track
    n_bays = int(math.ceil(need / track.sleeper_spacing - 1e-9))
    length = n_bays * track.sleeper_spacing
    modes = None
    if track.mode_count is not None:
        modes = int(round(track.mode_count * length / track.length))
    return track.replace(length=length, mode_count=modes, sleeper_count=None)


class SectionTooShortError(ValueError):
    """A section set too short for every wheel to pass mid-track inside the measuring window,
    refused by a run with the default start and stop.

    Parameters
    ----------
    requirement : str
        The length needed, why, and the length given, in words.
    shortest : float
        The shortest length that works [m] (:func:`shortest_section`).
    fitted : float
        That length rounded up to whole sleeper bays, what :func:`fit_track` gives [m].
    remedy : str
        What the caller can do, appended to the message.
    """

    def __init__(self, requirement: str, shortest: float, fitted: float, remedy: str):
        super().__init__(f"{requirement}; {remedy}")
        self.requirement, self.shortest, self.fitted = requirement, shortest, fitted


def _section_for_run(track: Track, train, fit_length, observe, end_distance):
    """The section a run with the default start and stop uses, and the length it had if it
    was lengthened (see ``fit_length`` of :func:`simulate`)."""
    if fit_length is not None and not isinstance(fit_length, (bool, np.bool_)):
        raise ValueError(f"fit_length must be None, True or False, got {fit_length!r}")
    fit_length = None if fit_length is None else bool(fit_length)
    clearance = end_distance or None
    if fit_length is True:
        fitted = fit_track(track, train, clearance, observe=observe)
    elif observe is not None:
        return track, None  # every wheel must pass the points: checked with the layout
    elif fit_length is None and presets.is_preset_length(track) and _fits(train, track):
        # A preset's section is its source's: lengthened by whole bays with the same build-up
        # until every wheel passes mid-track, with lead-in and lead-out, in the window (a
        # train that does not even fit on it is refused by the layout).
        fitted = fit_track(track, train, clearance)
    else:
        need = shortest_section(track, train, clearance)
        if _fits(train, track) and track.length < need - 1e-9:
            e, lead, _ = _reach(track, train, clearance, None)
            longer = fit_track(track, train, clearance)
            raise SectionTooShortError(
                f"length must be >= {need:.4g} m for every wheel of {train.name} to pass "
                f"mid-track inside the measuring window (2 x (wheel span "
                f"{train.wheel_span:.4g} m + lead {lead:.4g} m + end distance {e:.4g} m)) [m], "
                f"got {track.length!r}", need, longer.length,
                f"fit_length=True lengthens the section by whole sleeper bays (to "
                f"{longer.length:g} m), start/stop or observe run it as it is")
        return track, None
    return fitted, (None if fitted is track else track.length)


def measuring_window(positions: np.ndarray, length: float, distance: float):
    """First and last step at which every wheel is at least ``distance`` from both rail ends.

    Parameters
    ----------
    positions : ndarray, shape (n_steps + 1, n_wheels)
        Wheel positions at every step [m].
    length : float
        Rail length ``l`` [m].
    distance : float
        Least distance from both rail ends [m].

    Returns
    -------
    tuple of int or None
        ``(first, last)`` step, or ``None`` if there is no such step.
    """
    inside = np.all((positions >= distance - 1e-12) & (positions <= length - distance + 1e-12),
                    axis=1)
    rows = np.flatnonzero(inside)
    if len(rows) == 0:
        return None
    return int(rows[0]), int(rows[-1])


def _start_state(problem, initial, speed, x0, z0_start, irregularity):
    """Displacements and velocities of all DOFs at t = 0 (see the module docstring)."""
    if initial == "static":
        # Velocity of the equilibrium carried along at the train's speed: a forward difference
        # over a fixed small travel (independent of dt; forward so that a measured profile
        # covering exactly the wheels' path is enough).
        eps = 1e-4 * problem.track.sleeper_spacing
        xs = x0 + eps
        zs = _irregularity_under_wheels(irregularity, xs[None, :], np.array([eps]))[0]
        # Moving at V, the dampers carry C v0; shift the state so that the springs balance it
        # (the steady moving-load state to first order in V, contact linearised at the static
        # load). Without this the unbalanced damper forces give the light rail a spurious
        # acceleration proportional to V at the start. Inertia of the moving deflection
        # (order V^2) is left out: balancing it too disturbs the wheel loads more than it helps.
        # Both are linear in V, so the problem keeps them per unit speed for the next run.
        u_static, slope, balance = problem.moving_static_state(x0, z0_start, zs, eps)
        return u_static + speed * balance, speed * slope
    # At rest with every spring unstretched and the wheels just touching the (irregular) rail:
    # the paper's "null initial conditions", made consistent with the profile.
    u0 = np.zeros(problem.n_dof)
    for i, veh in enumerate(problem.train.vehicles):
        zw = z0_start[4 * i: 4 * i + 4]
        lc, lt = veh.half_bogie_spacing, veh.half_wheelbase
        zt = np.array([zw[0] + zw[1], zw[2] + zw[3]]) / 2.0
        pitch_t = np.array([zw[0] - zw[1], zw[2] - zw[3]]) / (2.0 * lt)
        u0[10 * i: 10 * i + 10] = [
            zt.mean(), (zt[0] - zt[1]) / (2.0 * lc), zt[0], pitch_t[0], zt[1], pitch_t[1], *zw,
        ]
    return u0, np.zeros(problem.n_dof)


def initial_state(vehicle, track: Track, speed: float, irregularity=None, *,
                  initial: str = "static", gravity: float = STANDARD_GRAVITY,
                  start: float | None = None, problem=None):
    """The state ``simulate`` starts from: displacements and velocities of all DOFs.

    For checking or for driving another integrator on the same equations
    (:func:`railviz.assembly.system_matrices` gives the matrices, in the same DOF order).

    Parameters
    ----------
    vehicle : Vehicle or Train
    track : Track
    speed : float
        [m/s].
    irregularity : object, optional
    initial : {"static", "rest"}, optional
    gravity : float, optional
        [m/s^2].
    start : float, optional
        Front wheel position at t = 0 [m] (see :func:`run_layout`).
    problem : railviz.solver.Problem, optional
        The assembled problem, if already built (then ``vehicle``, ``track`` and ``gravity``
        must be those it was built from).

    Returns
    -------
    u0, v0 : ndarray, shape (n_dof,)
        Displacements [m, rad] and velocities [m/s, rad/s].
    x0 : ndarray, shape (n_wheels,)
        Start positions of the wheels [m].
    """
    train = as_train(vehicle)
    x0, _, _ = run_layout(train, track, speed, 1e-4, start=start,
                          stop=track.length if start is not None else None)
    if irregularity is not None:
        irregularity = _resolve_wheel_defects(irregularity, train)
    z0 = _irregularity_under_wheels(irregularity, x0[None, :], np.zeros(1))[0]
    problem = problem or solver.assemble(train, track, None, gravity)
    u0, v0 = _start_state(problem, initial, speed, x0, z0, irregularity)
    return u0, v0, x0


def _fits(train, track) -> bool:
    """True if the train fits on the section with the default layout (else
    :func:`run_layout` reports it)."""
    try:
        run_layout(train, track, 1.0, 1.0)
    except ValueError:
        return False
    return True


def _check_observation(points, x0, travel, train):
    """Refuse a run in which some wheel never reaches an observation point."""
    last = x0 + travel
    for x in points.positions:
        for j in range(len(x0)):
            if not (x0[j] - 1e-9 <= x <= last[j] + 1e-9):
                raise ValueError(
                    f"observe position {x:g} m is never reached by wheel {j} of {train.name} "
                    f"(it runs from {x0[j]:.4g} to {last[j]:.4g} m): every wheel must pass "
                    f"every observation point; lengthen the section with fit_track(track, "
                    f"train, observe=...) or move start/stop")


def _check_conditioning(problem, integrator):
    """Refuse inputs that make the equations numerically singular, naming the parameter."""
    b2, g1 = integrator.settings.beta * integrator.dt**2, integrator.settings.gamma * integrator.dt
    for v, vm in zip(problem.train.vehicles, problem.vehicles):
        eff = np.diag(vm.mass) + g1 * vm.damping + b2 * vm.stiffness
        cond = np.linalg.cond(eff) if np.all(np.isfinite(eff)) else math.inf
        rest = vm.stiffness[:6, :6]
        cond_static = np.linalg.cond(rest) if np.all(np.isfinite(rest)) else math.inf
        if cond > 1e13 or cond_static > 1e13:
            raise ValueError(
                f"vehicle {v.name}: primary_stiffness = {v.primary_stiffness:g} N/m, "
                f"secondary_stiffness = {v.secondary_stiffness:g} N/m with damping "
                f"{v.primary_damping:g}, {v.secondary_damping:g} N s/m make its equations "
                f"numerically singular (condition number {cond:.3g}); use stiffnesses and "
                f"dampings within a few orders of magnitude of the presets'")
    op = problem.operator(integrator.coefficients())
    for name in ("d", "h", "inv11", "inv22", "end_inv", "sqrt_tau", "dense_inv", "e_small"):
        if not np.all(np.isfinite(getattr(op, name))):
            raise ValueError(
                f"track {problem.track.name}: its stiffness, damping and mass values make the "
                f"track's equations numerically singular ({name} not finite)")


def _divergence_cause(problem, integrator, res_stats) -> str:
    """A likely cause of a diverged run, in words."""
    s, dt = integrator.settings, integrator.dt
    vehicle = 0.0
    for vm in problem.vehicles:
        eig = np.linalg.eigvals(np.linalg.solve(np.diag(vm.mass), vm.stiffness))
        vehicle = max(vehicle, float(np.sqrt(np.max(np.abs(eig)))))
    rail_top = float(problem.modes.angular_frequency.max())
    fastest, what = max((vehicle, "vehicle suspension"), (rail_top, "rail"))
    if s.beta < 0.25 and fastest * dt > 2.0:
        return (f"beta = {s.beta:g} < 1/4 is only conditionally stable and the fastest {what} "
                f"mode ({fastest / 2 / math.pi:.4g} Hz) needs dt < {2.0 / fastest:.3g} s; use "
                f"beta = 1/4 or fewer modes, or try a smaller time step (dt < "
                f"{2.0 / fastest:.3g} s)")
    if vehicle * dt > 10.0:
        return (f"the fastest vehicle suspension mode ({vehicle / 2 / math.pi:.4g} Hz) is far "
                f"above what dt = {dt:g} s resolves: check the suspension stiffnesses")
    return (f"a contact force beyond 1000 times the static wheel load or an overflow; check the "
            f"irregularity's amplitude or try a smaller time step (e.g. dt = {dt / 2:g} s)")


@functools.lru_cache(maxsize=1)
def _blas_libraries():
    """The loaded BLAS libraries, found once (looking them up costs ~10 ms)."""
    return ThreadpoolController()


@functools.lru_cache(maxsize=16)
def _butterworth(cutoff: float, dt: float) -> np.ndarray:
    from scipy.signal import butter  # scipy.signal only when a run filters

    return butter(4, cutoff, btype="low", fs=1.0 / dt, output="sos")


def _lowpass(signal: np.ndarray, cutoff, dt: float) -> np.ndarray:
    """Zero-phase 4th-order Butterworth low-pass along time (``None``: a copy, unfiltered)."""
    n = signal.shape[0]
    if cutoff is None or n < 4:
        return signal.copy()
    from scipy.signal import sosfiltfilt  # scipy.signal only when a run filters

    sos = _butterworth(float(cutoff), float(dt))
    return sosfiltfilt(sos, signal, axis=0, padlen=min(3 * (2 * len(sos) + 1), n - 1))


#: Lowest low-pass cut-off [Hz]: a lower one removes the dynamic response itself, and far
#: below it (about 1e-7 of the sampling rate) the filter's design becomes singular.
MIN_FILTER_CUTOFF = 1.0
#: Largest memory one run may ask for [bytes]: the dense assembled matrices and the time
#: histories of a run beyond this would take a shared machine's memory.
MAX_RUN_MEMORY = 2 * 1024**3


@dataclass(frozen=True)
class RunPlan:
    """A run checked by :func:`check_run`: the validated inputs and the run's layout.

    Attributes
    ----------
    train : Train
    track : Track
        The section the run uses (lengthened if ``lengthened`` is set).
    speed : float
        [m/s].
    dt : float
        Time step [s].
    gravity : float
        [m/s^2].
    filter_cutoff : float or None
        Low-pass cut-off of the accelerations [Hz].
    initial : str
        ``"static"`` or ``"rest"``.
    settings : NewmarkSettings
    x0 : ndarray, shape (n_wheels,)
        Start positions of the wheels [m].
    n_steps : int
        Time steps.
    duration : float
        [s].
    memory : int
        Estimated peak memory [bytes].
    irregularity : object
        The irregularity, wheel-flat radii filled in.
    points : ObservationPoints
        The observation points.
    end_distance : float or None
        The measuring window's distance from the rail ends [m] (``None``: the track's
        default).
    lengthened : float or None
        The section's length before the run lengthened it [m] (``None``: not lengthened).
    """

    train: Any
    track: Track
    speed: float
    dt: float
    gravity: float
    filter_cutoff: float | None
    initial: str
    settings: Any
    x0: np.ndarray
    n_steps: int
    duration: float
    memory: int
    irregularity: Any
    points: Any = None
    end_distance: float | None = None
    lengthened: float | None = None


def run_memory(train, track: Track, n_steps: int) -> int:
    """Estimated peak memory of a run [bytes]: track operators, tables and time histories.

    On sleepers at ``i l_s`` the structured solve keeps ``O(K + N)`` numbers and a few tables
    of ``64 K`` points; other layouts need the dense inverse and matrices, ``3 n^2``.

    Parameters
    ----------
    train : Vehicle or Train
    track : Track
    n_steps : int
        Time steps of the run.

    Returns
    -------
    int
        [bytes].
    """
    train = as_train(train)
    nk, ns, nw = track.n_modes, track.n_sleepers, train.n_wheels
    n = nk + (1 if track.two_layer else 2) * ns
    if on_sleeper_grid(track.sleeper_positions, track.length):
        operators = 2 * (20 * n + 2 * 6 * 64 * nk) + nk * ns  # dynamic and static; shapes
    else:
        operators = 3 * n * n + nk * ns
    histories = (n_steps + 1) * (5 * nw + 20 * train.n_vehicles + 12)
    return 8 * (operators + histories)


def _check_irregularity_covers(irregularity, x0: np.ndarray, travel: float) -> None:
    """The irregularity is defined and finite along the run: rear wheel at the start, front
    wheel at the end (wheel-specific parts are checked by :func:`_resolve_wheel_defects`)."""
    if not hasattr(irregularity, "deviation"):
        _irregularity_under_wheels(irregularity, x0[None, :], np.zeros(1))  # raises
    parts = getattr(irregularity, "components", None) or (irregularity,)
    for part in parts:
        if isinstance(part, RandomProfile):  # a sum of sines: defined everywhere
            continue
        for wheel, x, travelled in ((int(np.argmin(x0)), float(x0.min()), 0.0),
                                    (int(np.argmax(x0)), float(x0.max()) + travel, travel)):
            z = part.deviation(np.array([x]), np.array([travelled]), wheel)
            if not np.all(np.isfinite(z)):
                raise ValueError("irregularity gave non-finite values under the wheels")


def _time_step_and_filter(train, track, speed, irregularity, dt, filter_cutoff, gravity):
    """The run's time step and filter cut-off: the defaults chosen, given ones checked."""
    if dt is None:
        dt = default_time_step(irregularity, speed, train, track, gravity)
    dt_max = _mode_time_step(train, track, gravity)
    if dt > dt_max:
        raise ValueError(
            f"dt must be in (0, {dt_max:.3g}] [s] to resolve the pinned-pinned rail mode and "
            f"the wheel-on-Hertz-spring mode with {STEPS_PER_PERIOD} steps a period, got {dt!r}"
        )
    if isinstance(filter_cutoff, str):
        if filter_cutoff != "auto":
            raise ValueError(f"filter_cutoff must be a frequency [Hz], None or 'auto', "
                             f"got {filter_cutoff!r}")
        filter_cutoff = default_filter_cutoff(irregularity, speed, dt)
    if filter_cutoff is not None:
        filter_cutoff = check_in_range(
            "filter_cutoff", filter_cutoff, MIN_FILTER_CUTOFF, 0.5 / dt, "Hz",
            high_inclusive=False,
        )
    return dt, filter_cutoff


def check_run(vehicle, track: Track, speed: float, irregularity=None, *,
              dt: float | None = None, n_modes: int | None = None, initial: str = "static",
              filter_cutoff: float | str | None = "auto", gravity: float = STANDARD_GRAVITY,
              settings: newmark.NewmarkSettings | None = None, observe=None,
              start: float | None = None, stop: float | None = None,
              end_distance: float | None = None, fit_length: bool | None = None) -> RunPlan:
    """Check a run's inputs as :func:`simulate` does, without running it.

    Also lays out the run: with the default layout, a section too short for the whole train to
    pass mid-track inside the measuring window is lengthened (``RunPlan.lengthened``) or
    refused as ``fit_length`` says; every wheel must pass every observation point. Chooses the time step and the filter's cut-off when they are not given
    (:func:`default_time_step`, :func:`default_filter_cutoff`). Checks the ranges, the time step
    against :func:`max_time_step`, that the train fits on the track, the step count and memory limits
    (:data:`MAX_STEPS`, :data:`MAX_RUN_MEMORY`), the wheels of wheel flats and that the
    irregularity is defined (and finite) along the whole run, evaluated at its first and last
    steps. Allocates nothing in proportion to the run.

    Parameters
    ----------
    vehicle, track, speed, irregularity, dt, n_modes, initial, filter_cutoff, gravity
        As in :func:`simulate` (speed [m/s], dt [s], filter_cutoff [Hz], gravity [m/s^2]).
    settings, observe, start, stop, end_distance, fit_length
        As in :func:`simulate` (observe, start, stop, end_distance [m]).

    Returns
    -------
    RunPlan

    Raises
    ------
    ValueError
        Naming the parameter, its value and the valid range.
    """
    train = as_train(vehicle)
    if not isinstance(track, Track):
        raise ValueError(f"track must be a Track, got {type(track).__name__}")
    speed = SPEED.check(speed)
    if dt is not None:
        dt = check_positive("dt", dt, "s")
    gravity = check_positive("gravity", gravity, "m/s^2")
    if n_modes is not None:
        track = track.replace(mode_count=check_integer("n_modes", n_modes, 1, MAX_MODES))
    elif track.n_modes > MAX_MODES:
        raise ValueError(
            f"n_modes must be <= {MAX_MODES}: the track's default 2 l / l_s gives "
            f"{track.n_modes} for length {track.length:g} m; give n_modes or a shorter track")
    if initial not in ("static", "rest"):
        raise ValueError(f"initial must be 'static' or 'rest', got {initial!r}")
    settings = settings or newmark.NewmarkSettings()
    if not isinstance(settings, newmark.NewmarkSettings):
        raise ValueError(f"settings must be a NewmarkSettings, got {type(settings).__name__}")
    if irregularity is not None and hasattr(irregularity, "deviation"):
        irregularity = _resolve_wheel_defects(irregularity, train)
    dt, filter_cutoff = _time_step_and_filter(train, track, speed, irregularity, dt,
                                              filter_cutoff, gravity)
    if end_distance is not None:
        end_distance = check_in_range("end_distance", end_distance, 0.0, 0.5 * track.length,
                                      "m")
    lengthened = None
    if start is None and stop is None:
        track, lengthened = _section_for_run(track, train, fit_length, observe, end_distance)
    x0, n_steps, duration = run_layout(train, track, speed, dt, start=start, stop=stop)
    if n_steps < 2:
        raise ValueError(f"dt must be well below the run's duration, got {dt!r} [s]")
    if n_steps > MAX_STEPS:
        v_min = speed * n_steps / MAX_STEPS
        raise ValueError(
            f"speed must be >= {v_min:.3g} m/s with dt = {dt:g} s, so that the run takes at most "
            f"{MAX_STEPS} steps [m/s], got {speed!r}"
        )
    points = solver.ObservationPoints.on(
        track, [0.5 * track.length] if observe is None else np.atleast_1d(observe))
    _check_observation(points, x0, speed * n_steps * dt, train)
    memory = run_memory(train, track, n_steps)
    if memory > MAX_RUN_MEMORY:
        raise ValueError(
            f"the run would need about {memory / 1024**3:.1f} GiB (track {track.length:g} m, "
            f"{track.n_modes} modes, {n_steps} steps), more than the limit of "
            f"{MAX_RUN_MEMORY / 1024**3:g} GiB; shorten the track or use fewer modes or steps")
    n_track = track.n_modes + (1 if track.two_layer else 2) * track.n_sleepers
    if not on_sleeper_grid(track.sleeper_positions, track.length) and n_track > MAX_DENSE_DOF:
        raise ValueError(
            f"track must have its sleepers at x_i = i l_s from 0 to the rail length (length a "
            f"whole number of sleeper spacings, first_sleeper 0) or at most {MAX_DENSE_DOF} "
            f"degrees of freedom, got length {track.length:g} m with {n_track}")
    if irregularity is not None:
        _check_irregularity_covers(irregularity, x0, speed * n_steps * dt)
    return RunPlan(train=train, track=track, speed=speed, dt=dt, gravity=gravity,
                   filter_cutoff=filter_cutoff, initial=initial, settings=settings, x0=x0,
                   n_steps=n_steps, duration=duration, memory=memory, irregularity=irregularity,
                   points=points, end_distance=end_distance, lengthened=lengthened)


def simulate(
    vehicle,
    track: Track,
    speed: float,
    irregularity=None,
    *,
    dt: float | None = None,
    n_modes: int | None = None,
    initial: str = "static",
    filter_cutoff: float | str | None = "auto",
    gravity: float = STANDARD_GRAVITY,
    progress: bool = False,
    callback=None,
    settings: newmark.NewmarkSettings | None = None,
    observe=None,
    start: float | None = None,
    stop: float | None = None,
    end_distance: float | None = None,
    fit_length: bool | None = None,
) -> Result:
    """Run a vehicle (or a train) over a track at constant speed.

    Parameters
    ----------
    vehicle : Vehicle or Train
        One vehicle, or a train of them.
    track : Track
        The track section.
    speed : float
        Running speed ``V`` [m/s], in (0, 200].
    irregularity : object, optional
        Vertical track irregularity and/or wheel defects, from :mod:`railviz.irregularity`
        (anything with ``deviation(position, travelled, wheel_index)``); ``None`` for a perfect
        track and wheels.
    dt : float, optional
        Time step [s]; at most :func:`max_time_step` for this train and track. Default
        :func:`default_time_step`: 1e-4 s, or shorter when the irregularity's shortest
        wavelength needs it at this speed (10 steps a period of ``V / lambda_min``). A given
        step that does not resolve that band runs, with a note in
        ``Result.description["resolution"]`` naming the step it needs.
    n_modes : int, optional
        Number of rail modes ``K``; default the track's (``2 l / l_s``).
    initial : {"static", "rest"}, optional
        Start from the static equilibrium under gravity (default) or from rest with zero
        displacements, as in the paper.
    filter_cutoff : float, "auto" or None, optional
        Cut-off frequency of the low-pass filter applied to the accelerations [Hz], in
        [1, 1/(2 dt)); ``None`` leaves them unfiltered. ``"auto"`` (default,
        :func:`default_filter_cutoff`): 500 Hz, or 1.5 ``V / lambda_min`` when the
        irregularity excites higher frequencies.
    gravity : float, optional
        Acceleration of gravity [m/s^2].
    progress : bool, optional
        Show a progress bar in the terminal.
    callback : callable, optional
        Called as ``callback(fraction_done)`` between chunks of steps; raise an exception in it
        to abandon the run (the dashboard does so when a newer request arrives).
    settings : NewmarkSettings, optional
        Integrator settings.
    observe : sequence of float, optional
        Observation points along the rail [m]; default mid-length. Every wheel must pass each.
        The result's track attributes (``rail_displacement`` ...) are the first point's; all
        are in ``result.at(x)``.
    start, stop : float, optional
        Front wheel position at the start and at the end of the run [m] (default: the train
        starts one sleeper spacing from the start of the rail and stops one from its end).
    end_distance : float, optional
        Least distance of every wheel from the rail ends in the measuring window of the
        maxima [m]; default :func:`railviz.solver.end_distance` (``2 pi`` characteristic
        lengths of the track).
    fit_length : bool or None, optional
        What a run with the default start and stop does with a section too short for every
        wheel to pass mid-track (or the ``observe`` points) from a lead-in before to a lead-out
        after it, inside the measuring window (:func:`shortest_section`). ``None`` (default):
        a track preset's section at the preset's own length (the source's section,
        :func:`railviz.presets.is_preset_length`) is lengthened by whole sleeper bays with the
        same build-up (:func:`fit_track`; ``Result.description["track"]`` says so); a length
        you set is run as given, and refused with a ``ValueError`` naming the shortest length
        that works when it is too short for mid-track. ``True``: any section is lengthened so
        (also for ``observe`` points). ``False``: no section is lengthened; one too short is
        refused.

    Returns
    -------
    Result

    Raises
    ------
    ValueError
        If any parameter is out of range; the message names it, its value and the range.
    SimulationDivergedError
        If the integration produces non-finite values; the message names a likely cause. A
        failed contact iteration (:class:`railviz.solver.ContactSolveError`, a subclass)
        names the time, the wheel and what failed; the run stops at that step.
    """
    # Multi-threaded BLAS is far slower than one thread for these small products.
    with _blas_libraries().limit(limits=1, user_api="blas"):
        run, points, integrator, options = _prepare(
            vehicle, track, speed, irregularity, dt=dt, n_modes=n_modes, initial=initial,
            filter_cutoff=filter_cutoff, gravity=gravity, callback=callback,
            settings=settings, observe=observe, start=start, stop=stop,
            end_distance=end_distance, fit_length=fit_length)
        bar = None
        if progress:
            from tqdm.auto import tqdm  # only with a progress bar (tqdm.auto probes for Jupyter)

            bar = tqdm(total=run.n_steps, unit="step",
                       desc=f"{run.problem.train.name} @ {m_s_to_kmh(run.speed):.0f} km/h")
        try:
            rec = integrator.integrate(run, points, callback=callback, progress=bar)
        except SimulationDivergedError as err:
            cause = _divergence_cause(run.problem, integrator, None)
            if isinstance(err, solver.ContactSolveError):  # keeps the time, wheel, what failed
                raise solver.ContactSolveError(f"{err}; likely cause: {cause}", err.time,
                                               err.step, err.wheel, err.what) from None
            raise SimulationDivergedError(f"{err}; likely cause: {cause}") from None
        finally:
            if bar is not None:
                bar.close()
        return _result(run, points, integrator, rec, options)


def _prepare(vehicle, track, speed, irregularity, *, dt, n_modes, initial, filter_cutoff,
             gravity, callback, settings, observe, start, stop, end_distance, fit_length):
    """Check the inputs, lay out the run, assemble the problem and its start state."""
    t_start = _time.perf_counter()
    if callback is not None and not callable(callback):
        raise ValueError(f"callback must be callable or None, got {callback!r}")
    plan = check_run(vehicle, track, speed, irregularity, dt=dt, n_modes=n_modes,
                     initial=initial, filter_cutoff=filter_cutoff, gravity=gravity,
                     settings=settings, observe=observe, start=start, stop=stop,
                     end_distance=end_distance, fit_length=fit_length)
    train, track, speed, dt = plan.train, plan.track, plan.speed, plan.dt
    x0, n_steps, irregularity = plan.x0, plan.n_steps, plan.irregularity
    z0 = _irregularity_along_paths(irregularity, x0, speed * dt, n_steps + 1)
    # The start state is kept per problem, keyed on Z0 under the wheels at the start: that row
    # evaluated directly, as initial_state does, does not move with the speed (a chirp-z
    # evaluation of the rows depends on their spacing in the last bits), so a change of speed
    # finds it again.
    z0[0] = _irregularity_under_wheels(irregularity, x0[None, :], np.zeros(1))[0]
    problem = solver.assemble(train, track, None, plan.gravity)
    integrator = solver.Integrator(dt, plan.settings)
    _check_conditioning(problem, integrator)
    u0, v0 = _start_state(problem, plan.initial, speed, x0, z0[0], irregularity)
    run = solver.Run(problem, x0, speed, z0, u0, v0)
    options = {"filter_cutoff": plan.filter_cutoff, "initial": plan.initial,
               "t_start": t_start, "irregularity": irregularity,
               "end_distance": plan.end_distance, "observe_given": observe is not None,
               "lengthened": plan.lengthened}
    return run, plan.points, integrator, options


def _point_responses(run, points, rec, filter_cutoff, dt):
    """Per observation point: filtered accelerations and the static reference values."""
    pr = run.problem
    n = rec.contact_force.shape[0]
    positions = run.x0[None, :] + run.speed * dt * np.arange(n)[:, None]
    out = []
    for o, (x, i) in enumerate(zip(points.positions, points.sleepers)):
        ref = solver.track_reference(pr, x, i)
        out.append(PointResponse(
            position=x, sleeper=i, sleeper_position=float(pr.supports.x[i]),
            rail_displacement=rec.rail_displacement[:, o].copy(),
            rail_acceleration=_lowpass(rec.rail_acceleration[:, o], filter_cutoff, dt),
            rail_acceleration_raw=rec.rail_acceleration[:, o].copy(),
            sleeper_displacement=rec.sleeper_displacement[:, o].copy(),
            sleeper_acceleration=_lowpass(rec.sleeper_acceleration[:, o], filter_cutoff, dt),
            sleeper_acceleration_raw=rec.sleeper_acceleration[:, o].copy(),
            rail_sleeper_force=rec.rail_sleeper_force[:, o].copy(),
            rail_sleeper_force_quasi_static=ref.quasi_static_rail_sleeper_force(positions,
                                                                                pr.loads),
            rail_displacement_self_weight=ref.rail_displacement,
            sleeper_displacement_self_weight=ref.sleeper_displacement,
            rail_sleeper_force_self_weight=ref.rail_sleeper_force))
    return tuple(out), positions


def _result(run, points, integrator, rec, options) -> Result:
    """Assemble the :class:`Result` of a finished run."""
    pr, dt = run.problem, integrator.dt
    train, track = pr.train, pr.track
    nw, n_out = len(run.x0), rec.contact_force.shape[0]
    cutoff = options["filter_cutoff"]
    pts, positions = _point_responses(run, points, rec, cutoff, dt)
    distance = options["end_distance"]
    window = measuring_window(positions, track.length,
                              solver.end_distance(track) if distance is None else distance)
    if window is None and distance is not None:
        raise ValueError(
            f"end_distance must leave a measuring window: no step of the run has every wheel "
            f"{distance:g} m or more from the rail ends [m], got {distance!r}")
    out_zw = np.ascontiguousarray(rec.vehicle_displacement[:, :, 6:10].reshape(n_out, nw))
    out_aw = np.ascontiguousarray(rec.vehicle_acceleration[:, :, 6:10].reshape(n_out, nw))
    stats = rec.stats
    report = SolverReport(
        steps=run.n_steps, dt=dt, n_modes=pr.modes.n_modes,
        contact_iterations=int(stats[0]), max_iterations_per_step=int(stats[1]),
        steps_with_loss_of_contact=int(stats[2]), steps_not_converged=int(stats[3]),
        converged=bool(stats[3] == 0),
        wall_time=_time.perf_counter() - options["t_start"],
        integration_time=rec.integration_time,
        pivoted_contact_solves=int(stats[8]),
    )
    irregularity = options["irregularity"]
    describe = getattr(irregularity, "describe", None)
    limits = resolution_limits(irregularity, run.speed, dt, rail_modes=pr.modes, filter_cutoff=cutoff,
                               steps_per_period=STEPS_PER_WAVELENGTH)
    return Result(
        time=dt * np.arange(n_out),
        contact_force=rec.contact_force,
        contact_compression=rec.contact_compression,
        wheel_displacement=out_zw,
        wheel_acceleration=_lowpass(out_aw, cutoff, dt),
        wheel_acceleration_raw=out_aw,
        wheel_position=positions,
        vehicle_displacement=rec.vehicle_displacement,
        vehicle_acceleration=rec.vehicle_acceleration,
        irregularity=run.z0,
        static_wheel_loads=pr.loads.copy(),
        n_dof=pr.n_dof,
        speed=run.speed,
        filter_cutoff=cutoff,
        report=report,
        description={
            "vehicle": train.name,
            "track": track.name if options["lengthened"] is None else (
                f"{track.name} (lengthened from {options['lengthened']:g} to {track.length:g} m "
                f"for every wheel to pass "
                f"{'the observation points' if options['observe_given'] else 'mid-track'} in "
                f"the measuring window)"),
            "irregularity": describe() if callable(describe) else (
                "none" if irregularity is None else type(irregularity).__name__),
            "initial": options["initial"],
            "observe_given": options["observe_given"],
            # What the time step, the modes or the filter cannot follow of the irregularity's
            # band at this speed, in plain sentences and as numbers (empty when all is resolved).
            "resolution": tuple(limit_in_words(limit) for limit in limits),
            "resolution_limits": tuple(limits),
        },
        points=pts,
        window=window,
        end_distance=float(solver.end_distance(track) if distance is None else distance),
    )
