"""Static reference states of the track, against which the dynamic response is measured.

Two references separate the dynamics from what is there without it:

- the **self-weight state**: the track with no vehicle on it, settled under the weight of its
  rail, sleepers and ballast. Rail and sleeper displacements "relative to the unloaded track"
  are measured from it;
- the **quasi-static passage**: the same train's static wheel loads moved over the same
  positions infinitely slowly. The track is linear, so the rail–sleeper force of that passage
  is the self-weight value plus the influence line of the observed sleeper evaluated under
  every wheel. Its peak is the static value of the rail–sleeper force, as the static wheel
  load is that of the contact force.

The values are computed by :func:`railviz.solver.track_reference` from the assembled problem
(one structured static solve for each reference).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["TrackReference"]

#: Grid points per sleeper bay on which the influence line is tabulated (then interpolated).
_INFLUENCE_POINTS_PER_BAY = 64
#: The influence line is tabulated only this many sleeper bays either side of the observed
#: sleeper; beyond, a static load's effect has decayed by many orders of magnitude.
_INFLUENCE_HALF_WIDTH_BAYS = 40


@dataclass(frozen=True)
class TrackReference:
    """Static reference values of the track at one observation point.

    Computed by :func:`railviz.solver.track_reference`: the self-weight state and the
    quasi-static passage of the module's description.

    Attributes
    ----------
    position : float
        Observation point ``x`` along the rail [m].
    sleeper : int
        Index of the sleeper nearest to it.
    rail_displacement : float
        Rail displacement at ``x`` in the self-weight state [m].
    sleeper_displacement : float
        Displacement of the sleeper in the self-weight state [m].
    rail_sleeper_force : float
        Rail–sleeper (pad) force of the sleeper in the self-weight state [N].
    influence_position : ndarray
        Load positions of the tabulated influence line [m].
    influence_value : ndarray
        Pad force of the sleeper per newton of static load at ``influence_position`` [N/N].
    """

    position: float
    sleeper: int
    rail_displacement: float
    sleeper_displacement: float
    rail_sleeper_force: float
    influence_position: np.ndarray
    influence_value: np.ndarray

    def quasi_static_rail_sleeper_force(self, wheel_positions: np.ndarray,
                                        wheel_loads: np.ndarray) -> np.ndarray:
        """Pad force of the sleeper under static wheel loads at the given positions [N].

        Parameters
        ----------
        wheel_positions : ndarray, shape (n, n_wheels)
            Wheel positions along the rail [m].
        wheel_loads : ndarray, shape (n_wheels,)
            Static wheel loads [N].

        Returns
        -------
        ndarray, shape (n,)
            Self-weight value plus the influence of every wheel.
        """
        g = np.interp(wheel_positions, self.influence_position, self.influence_value,
                      left=0.0, right=0.0)
        return self.rail_sleeper_force + g @ np.asarray(wheel_loads, dtype=float)
