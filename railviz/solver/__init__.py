"""The solver: assembled problem, structured track solves, the Newmark integrator, probes.

- :func:`assemble` builds a :class:`Problem` (a train on a track) once;
- :class:`Integrator` holds the time-integration settings and advances a :class:`Run`;
- :class:`ObservationPoints` describe what is recorded along the rail.

Assembled problems, track operators, start states and static references are kept between runs
(bounded, thread safe, keyed on their inputs; :func:`clear_caches` forgets them), so a run that
changes only the speed repeats none of them.

The track solve costs ``O(K + N)`` per step on sleepers at ``x_i = i l / M`` (see
:mod:`railviz.solver.operators` and docs/model.md).
"""

from railviz.solver.integrator import (ContactSolveError, Integrator, ObservationPoints,
                                       Recording, Run, SimulationDivergedError)
from railviz.solver.problem import (BoundedCache, Problem, assemble, characteristic_length,
                                    clear_caches, end_distance, track_reference)

__all__ = ["Integrator", "ObservationPoints", "Recording", "Run", "SimulationDivergedError",
           "ContactSolveError",
           "Problem", "assemble", "characteristic_length", "end_distance", "track_reference",
           "clear_caches", "BoundedCache"]
