"""What the dashboard's worker processes run (no Panel, no HoloViews here).

Each worker process holds one slot of a shared array of cancel flags; the run's progress
callback checks its flag and the run's wall-time budget between chunks of steps, so a
superseded or over-long run stops within one chunk.
"""

from __future__ import annotations

import collections
import os
import threading
import time
import warnings

import numpy as np
from numba.core.errors import NumbaPerformanceWarning
from threadpoolctl import threadpool_limits

import railviz

from railviz.app.plots import run_series
from railviz.app.state import (
    DEFAULT_BUDGET, RunBudget, RunCancelled, RunOutcome, RunTimedOut, SIMULATION_PARAMETERS, SimulationControls,
    build_inputs, peaks, run_settings,
)

_CANCEL = None  # multiprocessing.RawArray of int8, one flag per job slot
_WARM_UP_BARRIER = None  # multiprocessing.Barrier, one party per worker process
_WARMED = False  # this process has run warm_up


def init(cancel_flags, warm_up_barrier=None) -> None:
    """Worker initializer: keep the shared cancel flags and the warm-up barrier.

    Parameters
    ----------
    cancel_flags : multiprocessing.RawArray
        One int8 flag per job slot; a run stops at its next progress callback once its
        slot's flag is set.
    warm_up_barrier : multiprocessing.Barrier, optional
        One party per worker process (see :func:`warm_up_held`).
    """
    global _CANCEL, _WARM_UP_BARRIER
    _CANCEL = cancel_flags
    _WARM_UP_BARRIER = warm_up_barrier
    # numba's hints for its developers (shown while it compiles) are no message for the
    # server's console.
    warnings.simplefilter("ignore", NumbaPerformanceWarning)


def _callback(slot: int | None, budget: RunBudget):
    start = time.monotonic()

    def check(fraction):
        if slot is not None and _CANCEL is not None and _CANCEL[slot]:
            raise RunCancelled
        if time.monotonic() - start > budget.max_seconds:
            raise RunTimedOut
    return check


# The last full Results of this process, for a CSV download of a run it computed.
_FULL: collections.OrderedDict = collections.OrderedDict()
_FULL_SIZE = 3


def run_job(slot: int | None, settings: dict, budget: RunBudget = DEFAULT_BUDGET) -> RunOutcome | None:
    """Simulate ``settings`` (display units) for the dashboard.

    The outcome handed back is the compact one (key numbers and plot-ready curves, a few
    hundred kB): handing the whole Result (8 MB) to the server took some 60 ms on a loaded
    machine, the compact form about 1 ms. The Result stays in this process for :func:`csv_job`.

    Parameters
    ----------
    slot : int or None
        This job's cancel flag in the shared array (None: the run cannot be cancelled).
    settings : dict
        The controls of the run, in display units
        (:meth:`~railviz.app.state.SimulationControls.settings`).
    budget : RunBudget, optional
        The server's limits on a run (its wall time [s] above all).

    Returns
    -------
    RunOutcome or None
        The compact outcome (or one with the error message); None if the run was cancelled.
    """
    outcome = _run(slot, settings, budget)
    if outcome is None or not outcome.ok:
        return outcome
    _FULL[_key(settings)] = outcome.result
    while len(_FULL) > _FULL_SIZE:
        _FULL.popitem(last=False)
    return outcome.compact(run_series(outcome.result, outcome.settings))


def csv_job(slot: int | None, settings: dict, budget: RunBudget = DEFAULT_BUDGET) -> str:
    """Every time step of the run of ``settings`` as CSV text.

    The text is that of :meth:`railviz.Result.to_dataframe` (SI units, one row per step), from
    the Result this process kept of its last runs, else from the run made again (same
    settings, same seed: the same numbers).

    Parameters
    ----------
    slot : int or None
        This job's cancel flag in the shared array (None: the run cannot be cancelled).
    settings : dict
        The controls of the run, in display units
        (:meth:`~railviz.app.state.SimulationControls.settings`).
    budget : RunBudget, optional
        The server's limits on a run made again (its wall time [s] above all).

    Returns
    -------
    str
        The CSV text, with a header row; empty if a run made again was cancelled, timed out
        or failed.
    """
    result = _FULL.get(_key(settings))
    if result is None:
        outcome = _run(slot, settings, budget)
        if outcome is None or not outcome.ok:
            return ""
        result = outcome.result
    return result.to_dataframe().to_csv(index=False)


def _key(settings: dict) -> tuple:
    return tuple(sorted(settings.items()))


def _run(slot: int | None, settings: dict, budget: RunBudget) -> RunOutcome | None:
    """The full outcome (with its Result) of ``settings``; None if cancelled."""
    try:
        return run_settings(settings, callback=_callback(slot, budget), budget=budget)
    except RunTimedOut:
        return RunOutcome(settings=dict(settings), error=(
            f"Stopped after {budget.max_seconds:g} s, this server's limit per run: raise the speed or "
            "the time step, or use fewer vehicles."))
    except RunCancelled:
        return None


def peak_job(slot: int | None, settings: dict, budget: RunBudget = DEFAULT_BUDGET):
    """Peaks of one sweep point in display units.

    Parameters
    ----------
    slot : int or None
        This job's cancel flag in the shared array (None: the run cannot be cancelled).
    settings : dict
        The controls of the run, in display units
        (:meth:`~railviz.app.state.SimulationControls.settings`).
    budget : RunBudget, optional
        The server's limits on a run (its wall time [s] above all).

    Returns
    -------
    dict, str or None
        The peaks (:func:`~railviz.app.state.peaks`), the run's error message, or None if
        the run was cancelled.
    """
    outcome = _run(slot, settings, budget)
    if outcome is None:
        return None
    if not outcome.ok:
        return outcome.error
    return peaks(outcome.result)


def warm_up() -> RunOutcome:
    """Load the compiled kernels (numba's cache) by running the default case, and the
    receptance code by a small receptance; returns the default case's outcome."""
    global _WARMED
    settings = {name: getattr(SimulationControls(), name) for name in SIMULATION_PARAMETERS}
    outcome = run_job(None, settings)
    receptance_job(None, dict(settings, position="midspan", fmin_Hz=20.0, fmax_Hz=3000.0, points=20))
    _WARMED = True
    return outcome


def warm_up_held(timeout: float) -> tuple[int, RunOutcome | None]:
    """:func:`warm_up` unless this process ran it already, then wait until every worker has
    reached this point.

    The pool submits one of these per worker at once: a process waiting here cannot take a
    second one, so each lands in a process of its own (a process that takes none would leave
    its first visitor waiting for the kernels to load and the default track to be assembled).

    Parameters
    ----------
    timeout : float
        Longest wait for the other workers [s]; past it (or if the barrier is broken) this
        process returns anyway. 0: do not wait (the first worker's warm-up, alone).

    Returns
    -------
    tuple of (int, RunOutcome or None)
        This process's id, and the default case's outcome if this call ran :func:`warm_up`.
    """
    outcome = None if _WARMED else warm_up()
    if _WARM_UP_BARRIER is not None and timeout > 0:
        try:
            _WARM_UP_BARRIER.wait(timeout)
        except threading.BrokenBarrierError:
            pass
    return os.getpid(), outcome


def receptance_job(slot: int | None, settings: dict, budget: RunBudget = DEFAULT_BUDGET):
    """Point receptance (Euler and Timoshenko rail), named resonances and decay rate of the
    track in ``settings``.

    Parameters
    ----------
    slot : int or None
        This job's cancel flag in the shared array (None: the run cannot be cancelled).
    settings : dict
        The track controls in display units, with ``position``, ``fmin_Hz``, ``fmax_Hz``
        [Hz] and ``points``
        (:meth:`~railviz.app.state.SimulationControls.settings`).
    budget : RunBudget, optional
        Unused (the receptance is small); kept so that every job has the same signature.

    Returns
    -------
    dict or str
        Frequencies [Hz], receptance magnitudes [m/N] and phases [deg] per rail model, the
        named resonances and the decay rate [dB/m]; or an error message.
    """
    try:
        # One BLAS thread: these small dense products are several times slower on many threads
        # (and each worker shares the machine with the others).
        with threadpool_limits(limits=1, user_api="blas"):
            return _receptance(settings)
    except ValueError as exc:
        return f"Invalid input: {exc}"


def _receptance(settings: dict) -> dict:
    track = build_inputs(settings).track
    frequency = np.geomspace(settings["fmin_Hz"], settings["fmax_Hz"], int(settings["points"]))
    out = {"frequency": frequency, "track": track.name, "curves": {}, "resonances": {}}
    for model in ("euler", "timoshenko"):
        r = railviz.receptance(track, frequency, settings["position"], rail_model=model)
        out["curves"][model] = (r.magnitude, np.degrees(r.phase))
        out["resonances"][model] = railviz.resonances(track, rail_model=model)
    decay = railviz.decay_rate(track, fmin=max(100.0, settings["fmin_Hz"]),
                               fmax=min(5000.0, settings["fmax_Hz"]), points_per_band=3)
    out["decay"] = (decay.band_centre, decay.decay_rate, decay.lower_limit)
    return out
