"""Results of a simulation: time histories with units, the solver's report, summary numbers."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from railviz.units import m_s_to_kmh

__all__ = ["Result", "SolverReport", "PointResponse", "MAXIMA_KEYS", "ABSOLUTE_OUTPUTS",
           "DYNAMIC_OUTPUTS"]

#: The six maxima of the paper's sensitivity study (section 3), as absolute values: the wheel
#: displacement contains the irregularity under it, the forces the static wheel load, the rail
#: displacement the track's settlement under its own weight.
ABSOLUTE_OUTPUTS = (
    "wheel_displacement_m",
    "wheel_acceleration_m_s2",
    "contact_force_N",
    "rail_displacement_m",
    "rail_acceleration_m_s2",
    "rail_sleeper_force_N",
)
#: The same six quantities with the parts that exist without dynamics taken out: wheel
#: displacement relative to the profile under it, rail displacement relative to the unloaded
#: track, forces as increments over their static values. Accelerations are dynamic already.
DYNAMIC_OUTPUTS = (
    "wheel_displacement_relative_m",
    "wheel_acceleration_m_s2",
    "contact_force_increment_N",
    "rail_displacement_relative_m",
    "rail_acceleration_m_s2",
    "rail_sleeper_force_increment_N",
)
#: Keys of :meth:`Result.maxima`: the absolute maxima, then the dynamic ones not among them.
MAXIMA_KEYS = ABSOLUTE_OUTPUTS + tuple(k for k in DYNAMIC_OUTPUTS if k not in ABSOLUTE_OUTPUTS)


@dataclass(frozen=True)
class SolverReport:
    """What the integrator did.

    Attributes
    ----------
    steps : int
        Time steps taken.
    dt : float
        Time step [s].
    n_modes : int
        Rail modes used.
    contact_iterations : int
        Newton iterations on the contact forces, summed over all steps.
    max_iterations_per_step : int
        Most Newton iterations in one step.
    steps_with_loss_of_contact : int
        Steps at whose end at least one wheel was off the rail (``P = 0``).
    steps_not_converged : int
        Steps whose contact iteration reached the iteration limit.
    converged : bool
        True if every step's contact iteration converged.
    wall_time : float
        Wall-clock time of the whole call, set-up included [s].
    integration_time : float
        Wall-clock time of the time-stepping loop alone [s].
    pivoted_contact_solves : int
        Contact Newton iterations, summed over all time steps, whose linear system met a
        pivot below 1/2 without pivoting (which a positive definite flexibility never gives)
        and was solved again with partial pivoting.
    """

    steps: int
    dt: float
    n_modes: int
    contact_iterations: int
    max_iterations_per_step: int
    steps_with_loss_of_contact: int
    steps_not_converged: int
    converged: bool
    wall_time: float
    integration_time: float
    pivoted_contact_solves: int = 0

    @property
    def time_per_step(self) -> float:
        """Integration time per step [s]."""
        return self.integration_time / max(self.steps, 1)


@dataclass(frozen=True)
class PointResponse:
    """The track's response at one observation point.

    Attributes
    ----------
    position : float
        Observation point along the rail [m].
    sleeper : int
        Index of the sleeper nearest to it.
    sleeper_position : float
        That sleeper's position [m].
    rail_displacement : ndarray, shape (n,)
        Rail displacement at the point [m].
    rail_acceleration, rail_acceleration_raw : ndarray, shape (n,)
        Rail acceleration at the point, filtered and raw [m/s^2].
    sleeper_displacement : ndarray, shape (n,)
        Displacement of the nearest sleeper [m].
    sleeper_acceleration, sleeper_acceleration_raw : ndarray, shape (n,)
        Its acceleration, filtered and raw [m/s^2].
    rail_sleeper_force : ndarray, shape (n,)
        Rail–sleeper (pad) force of that sleeper [N] (compression positive).
    rail_sleeper_force_quasi_static : ndarray, shape (n,)
        The same under the static wheel loads at the same positions [N].
    rail_displacement_self_weight, sleeper_displacement_self_weight : float
        Values in the self-weight state (track without vehicle) [m].
    rail_sleeper_force_self_weight : float
        Pad force in the self-weight state [N].
    """

    position: float
    sleeper: int
    sleeper_position: float
    rail_displacement: np.ndarray
    rail_acceleration: np.ndarray
    rail_acceleration_raw: np.ndarray
    sleeper_displacement: np.ndarray
    sleeper_acceleration: np.ndarray
    sleeper_acceleration_raw: np.ndarray
    rail_sleeper_force: np.ndarray
    rail_sleeper_force_quasi_static: np.ndarray
    rail_displacement_self_weight: float
    sleeper_displacement_self_weight: float
    rail_sleeper_force_self_weight: float

    def __repr__(self) -> str:
        # a line, not pages of arrays: where the point is and how long its histories are
        return (f"PointResponse(at {self.position:g} m, sleeper {self.sleeper} at "
                f"{self.sleeper_position:g} m, {len(self.rail_displacement)} samples)")

    @property
    def rail_displacement_relative(self) -> np.ndarray:
        """Rail displacement relative to the unloaded track [m]."""
        return self.rail_displacement - self.rail_displacement_self_weight

    @property
    def sleeper_displacement_relative(self) -> np.ndarray:
        """Sleeper displacement relative to the unloaded track [m]."""
        return self.sleeper_displacement - self.sleeper_displacement_self_weight


def _of_first_point(name: str) -> property:
    """A :class:`Result` attribute read from its first observation point."""
    return property(lambda self: getattr(self.points[0], name),
                    doc=f"``points[0].{name}``: see :class:`PointResponse`.")


@dataclass(frozen=True)
class Result:
    """Time histories of one run (paper, section 2.4: responses at mid-track).

    Arrays with a wheel axis have shape ``(n_times, n_wheels)``, wheels numbered front first,
    vehicle by vehicle. Displacements are positive downward.

    Attributes
    ----------
    time : ndarray, shape (n,)
        Time [s].
    contact_force : ndarray, shape (n, n_wheels)
        Wheel–rail contact forces ``P_j`` [N] (compression positive).
    contact_compression : ndarray, shape (n, n_wheels)
        Contact compression ``Z_wj - Z_r(x_wj) - Z_0`` [m]; negative while the wheel is off the
        rail (then ``P_j = 0``).
    wheel_displacement : ndarray, shape (n, n_wheels)
        Wheelset displacements ``Z_wj`` [m].
    wheel_acceleration : ndarray, shape (n, n_wheels)
        Wheelset accelerations [m/s^2], low-pass filtered at ``filter_cutoff``.
    wheel_acceleration_raw : ndarray, shape (n, n_wheels)
        Unfiltered wheelset accelerations [m/s^2].
    wheel_position : ndarray, shape (n, n_wheels)
        Position of each wheel along the track [m].
    vehicle_displacement : ndarray, shape (n, n_vehicles, 10)
        All vehicle DOFs ``[Z_c, phi_c, Z_t1, phi_t1, Z_t2, phi_t2, Z_w1..Z_w4]`` [m, rad].
    vehicle_acceleration : ndarray, shape (n, n_vehicles, 10)
        Their accelerations, unfiltered [m/s^2, rad/s^2].
    irregularity : ndarray, shape (n, n_wheels)
        Vertical deviation ``Z_0`` under each wheel [m] (positive = rail lower).
    static_wheel_loads : ndarray, shape (n_wheels,)
        Static wheel loads on the modelled rail [N].
    n_dof : int
        Degrees of freedom of the model, ``10 V + K + 2 N``.
    speed : float
        Vehicle speed [m/s].
    filter_cutoff : float or None
        Cut-off of the zero-phase low-pass filter applied to the accelerations [Hz].
    report : SolverReport
    description : dict
        Labels of the vehicle, track and irregularity used; ``"resolution"``: what the run
        cannot resolve of its irregularity's band, in sentences, and ``"resolution_limits"``:
        the same as :class:`railviz.irregularity.ResolutionLimit` numbers (both empty when all
        is resolved).
    points : tuple of PointResponse
        The track's response at each observation point (at least one: mid-track by default).
    window : tuple of int or None
        First and last row of the measuring window (see :meth:`maxima`).

    Notes
    -----
    The track's histories of the first observation point (mid-length by default, the
    paper's) are also attributes of the result itself, read from ``points[0]``:
    ``rail_displacement`` [m], ``rail_acceleration`` and ``rail_acceleration_raw`` [m/s^2],
    ``sleeper_displacement`` [m] (central sleeper), ``sleeper_acceleration`` and
    ``sleeper_acceleration_raw`` [m/s^2], ``rail_sleeper_force`` ``F_rs`` [N],
    ``rail_sleeper_force_quasi_static`` [N], and the self-weight values
    ``rail_displacement_self_weight``, ``sleeper_displacement_self_weight`` [m] and
    ``rail_sleeper_force_self_weight`` [N]; see :class:`PointResponse`.
    """

    time: np.ndarray
    contact_force: np.ndarray
    contact_compression: np.ndarray
    wheel_displacement: np.ndarray
    wheel_acceleration: np.ndarray
    wheel_acceleration_raw: np.ndarray
    wheel_position: np.ndarray
    vehicle_displacement: np.ndarray
    vehicle_acceleration: np.ndarray
    irregularity: np.ndarray
    static_wheel_loads: np.ndarray
    n_dof: int
    speed: float
    filter_cutoff: float | None
    report: SolverReport
    points: tuple
    description: dict = field(default_factory=dict)
    window: tuple | None = None
    end_distance: float = 0.0

    def __repr__(self) -> str:
        d = self.description
        where = ", ".join(f"{p.position:g}" for p in self.points) or "mid-track"
        return (f"Result({d.get('vehicle', '?')} on {d.get('track', '?')} at "
                f"{m_s_to_kmh(self.speed):.4g} km/h, {len(self.time)} steps of "
                f"{self.report.dt:g} s, "
                f"{self.n_wheels} wheels, observed at {where} m)")

    def at(self, position: float) -> PointResponse:
        """The response at an observation point of the run (``simulate(observe=...)``).

        Parameters
        ----------
        position : float
            One of the run's observation points [m] (within 1 mm).
        """
        for p in self.points:
            if abs(p.position - float(position)) <= 1e-3:
                return p
        known = ", ".join(f"{p.position:g}" for p in self.points)
        raise ValueError(f"position must be one of the observation points [{known}] m, "
                         f"got {position!r}")

    def _rows(self, whole_run: bool) -> slice:
        if whole_run or self.window is None:
            return slice(None)
        return slice(self.window[0], self.window[1] + 1)

    @property
    def measuring_window(self) -> tuple:
        """Start and end time of the measuring window [s] (see :meth:`maxima`)."""
        rows = self.time[self._rows(False)]
        return float(rows[0]), float(rows[-1])

    @property
    def n_wheels(self) -> int:
        """Number of wheels."""
        return self.contact_force.shape[1]

    @property
    def car_body_displacement(self) -> np.ndarray:
        """Car body bounce ``Z_c`` of each vehicle [m], shape (n, n_vehicles)."""
        return self.vehicle_displacement[:, :, 0]

    @property
    def car_body_acceleration(self) -> np.ndarray:
        """Car body vertical acceleration at its centre [m/s^2], shape (n, n_vehicles)."""
        return self.vehicle_acceleration[:, :, 0]

    @property
    def static_wheel_load(self) -> float:
        """Mean static wheel load on the modelled rail [N]."""
        return float(np.mean(self.static_wheel_loads))

    @property
    def dynamic_factor(self) -> float:
        """Peak contact force over the static wheel load of that wheel [-], in the window."""
        rows = self._rows(False)
        return float(np.max(self.contact_force[rows] / self.static_wheel_loads[None, :]))

    @property
    def dynamic_factor_whole_run(self) -> float:
        """The dynamic factor over the whole run, end effects included [-]."""
        return float(np.max(self.contact_force / self.static_wheel_loads[None, :]))

    @property
    def wheel_displacement_relative(self) -> np.ndarray:
        """Wheel displacement relative to the irregularity under it, ``Z_w - Z_0`` [m]."""
        return self.wheel_displacement - self.irregularity

    @property
    def contact_force_increment(self) -> np.ndarray:
        """Contact force over the static wheel load of each wheel, ``P_j - P_static,j`` [N]."""
        return self.contact_force - self.static_wheel_loads[None, :]

    def maxima(self, position: float | None = None, whole_run: bool = False) -> dict:
        """Maxima of the paper's sensitivity outputs, absolute and dynamic.

        Taken over the measuring window: the steps at which every wheel is at least
        ``end_distance`` [m] from both rail ends, so the pinned rail ends do not show (the
        whole run if it has no such step).

        Parameters
        ----------
        position : float, optional
            Observation point for the track outputs [m]; default the first.
        whole_run : bool, optional
            Take the maxima over the whole run instead, end effects included.

        Returns
        -------
        dict
            Keys :data:`MAXIMA_KEYS`. The absolute maxima (:data:`ABSOLUTE_OUTPUTS`, largest
            absolute value over time): ``wheel_displacement_m`` [m],
            ``wheel_acceleration_m_s2`` (filtered) [m/s^2], ``contact_force_N`` [N],
            ``rail_displacement_m`` [m], ``rail_acceleration_m_s2`` (filtered) [m/s^2],
            ``rail_sleeper_force_N`` [N]. The dynamic maxima (:data:`DYNAMIC_OUTPUTS`):
            ``wheel_displacement_relative_m``, the largest ``|Z_w - Z_0|`` [m];
            ``rail_displacement_relative_m``, the largest rail displacement from the
            self-weight state [m]; ``contact_force_increment_N``, the largest
            ``P_j - P_static,j`` [N]; ``rail_sleeper_force_increment_N``, the peak pad force
            over the peak of the quasi-static passage [N].
        """
        r = self._rows(whole_run)
        p = self.points[0] if position is None else self.at(position)
        rd, ra, frs = p.rail_displacement, p.rail_acceleration, p.rail_sleeper_force
        frs_qs, rd_sw = p.rail_sleeper_force_quasi_static, p.rail_displacement_self_weight
        return {
            "wheel_displacement_m": float(np.max(np.abs(self.wheel_displacement[r]))),
            "wheel_acceleration_m_s2": float(np.max(np.abs(self.wheel_acceleration[r]))),
            "contact_force_N": float(np.max(self.contact_force[r])),
            "rail_displacement_m": float(np.max(np.abs(rd[r]))),
            "rail_acceleration_m_s2": float(np.max(np.abs(ra[r]))),
            "rail_sleeper_force_N": float(np.max(np.abs(frs[r]))),
            "wheel_displacement_relative_m": float(
                np.max(np.abs(self.wheel_displacement_relative[r]))),
            "contact_force_increment_N": float(np.max(self.contact_force_increment[r])),
            "rail_displacement_relative_m": float(np.max(np.abs(rd[r] - rd_sw))),
            "rail_sleeper_force_increment_N": float(np.max(frs[r]) - np.max(frs_qs[r])),
        }

    def summary(self) -> dict:
        """Key numbers of the run, each as ``(value, unit)``."""
        r = self._rows(False)
        t0, t1 = self.measuring_window
        return {
            "degrees of freedom": (self.n_dof, "-"),
            "static wheel load": (self.static_wheel_load, "N"),
            "measuring window": (f"{t0:.4g}-{t1:.4g}", "s"),
            "peak contact force": (float(self.contact_force[r].max()), "N"),
            "minimum contact force": (float(self.contact_force[r].min()), "N"),
            "dynamic factor": (self.dynamic_factor, "-"),
            "dynamic factor, whole run": (self.dynamic_factor_whole_run, "-"),
            "peak rail acceleration": (float(np.abs(self.rail_acceleration[r]).max()), "m/s^2"),
            "peak sleeper acceleration": (float(np.abs(self.sleeper_acceleration[r]).max()),
                                          "m/s^2"),
            "steps with loss of contact": (self.report.steps_with_loss_of_contact, "-"),
            "run time": (self.report.wall_time, "s"),
        }

    def to_dataframe(self):
        """All time histories as a :class:`pandas.DataFrame`, columns named with units.

        Columns: ``time_s``, ``contact_force_1_N`` …, ``contact_compression_1_m`` …,
        ``wheel_displacement_1_m`` …,
        ``wheel_acceleration_1_m_s2`` …, ``irregularity_1_m`` …, ``rail_displacement_m``,
        ``rail_acceleration_m_s2``, ``rail_acceleration_raw_m_s2``, ``sleeper_displacement_m``,
        ``sleeper_acceleration_m_s2``, ``sleeper_acceleration_raw_m_s2``,
        ``rail_sleeper_force_N``, ``rail_sleeper_force_quasi_static_N`` (these track columns
        are the first observation point's). When observation points were given, also for each
        point ``x``: ``rail_displacement_at_{x}m_m``, ``rail_acceleration_at_{x}m_m_s2``,
        ``sleeper_displacement_at_{x}m_m``, ``sleeper_acceleration_at_{x}m_m_s2``,
        ``rail_sleeper_force_at_{x}m_N``.
        """
        import pandas as pd  # only for a table: `import railviz` does not load pandas

        cols = {"time_s": self.time}
        for name, arr, unit in (
            ("contact_force", self.contact_force, "N"),
            ("contact_compression", self.contact_compression, "m"),
            ("wheel_displacement", self.wheel_displacement, "m"),
            ("wheel_acceleration", self.wheel_acceleration, "m_s2"),
            ("irregularity", self.irregularity, "m"),
        ):
            for j in range(arr.shape[1]):
                cols[f"{name}_{j + 1}_{unit}"] = arr[:, j]
        cols.update(
            {
                "rail_displacement_m": self.rail_displacement,
                "rail_acceleration_m_s2": self.rail_acceleration,
                "rail_acceleration_raw_m_s2": self.rail_acceleration_raw,
                "sleeper_displacement_m": self.sleeper_displacement,
                "sleeper_acceleration_m_s2": self.sleeper_acceleration,
                "sleeper_acceleration_raw_m_s2": self.sleeper_acceleration_raw,
                "rail_sleeper_force_N": self.rail_sleeper_force,
                "rail_sleeper_force_quasi_static_N": self.rail_sleeper_force_quasi_static,
            }
        )
        if self.description.get("observe_given") or len(self.points) > 1:
            for p in self.points:
                at = f"at_{p.position:g}m"
                for name, unit in (("rail_displacement", "m"), ("rail_acceleration", "m_s2"),
                                   ("sleeper_displacement", "m"), ("sleeper_acceleration", "m_s2"),
                                   ("rail_sleeper_force", "N")):
                    cols[f"{name}_{at}_{unit}"] = getattr(p, name)
        return pd.DataFrame(cols)


#: The track histories of the first observation point that a :class:`Result` offers as its own
#: attributes (see its Notes), read from ``points[0]``.
FIRST_POINT_ATTRIBUTES = (
    "rail_displacement", "rail_acceleration", "rail_acceleration_raw", "sleeper_displacement",
    "sleeper_acceleration", "sleeper_acceleration_raw", "rail_sleeper_force",
    "rail_sleeper_force_quasi_static", "rail_displacement_self_weight",
    "sleeper_displacement_self_weight", "rail_sleeper_force_self_weight",
    "rail_displacement_relative", "sleeper_displacement_relative",
)
for _name in FIRST_POINT_ATTRIBUTES:
    setattr(Result, _name, _of_first_point(_name))
del _name
