"""What the dashboard's worker processes run (no Panel, no HoloViews here).

Each worker process holds one slot of a shared array of cancel flags; the run's progress
callback checks its flag and the run's wall-time budget between chunks of steps, so a
superseded or over-long run stops within one chunk.
"""

from __future__ import annotations

import collections
import logging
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
_DEFAULT: RunOutcome | None = None  # the default case's compact outcome, from the warm-up

log = logging.getLogger("railviz.app")


def init(cancel_flags, warm_counts=None) -> None:
    """Worker initializer: keep the shared cancel flags, then :func:`warm_up`.

    Every process of the pool runs this once before it takes a job, a process started in place
    of one that died too, so no visitor's run is the first of a process (which would wait for
    the kernels to load and the default track to be assembled).

    Parameters
    ----------
    cancel_flags : multiprocessing.RawArray
        One int8 flag per job slot; a run stops at its next progress callback once its
        slot's flag is set.
    warm_counts : multiprocessing.Array, optional
        Two shared counts [-]: warm-ups ended, and of those failed; this process adds its own.
    """
    global _CANCEL
    _CANCEL = cancel_flags
    # numba's hints for its developers (shown while it compiles) are no message for the
    # server's console.
    warnings.simplefilter("ignore", NumbaPerformanceWarning)
    failed = 0
    try:
        warm_up()
    except Exception as exc:  # noqa: BLE001 - a failed warm-up only costs the first run time
        failed = 1
        log.error("a worker's warm-up failed (%s: %s); its first run loads what it needs",
                  type(exc).__name__, exc)
    finally:
        if warm_counts is not None:
            with warm_counts.get_lock():
                warm_counts[0] += 1
                warm_counts[1] += failed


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
    receptance code by a small receptance.

    Returns
    -------
    RunOutcome
        The default case's compact outcome (also kept for :func:`default_outcome`).
    """
    global _DEFAULT
    settings = {name: getattr(SimulationControls(), name) for name in SIMULATION_PARAMETERS}
    _DEFAULT = run_job(None, settings)
    receptance_job(None, dict(settings, position="midspan", fmin_Hz=20.0, fmax_Hz=3000.0, points=20))
    return _DEFAULT


def default_outcome() -> RunOutcome | None:
    """The default case's compact outcome computed by this process's warm-up.

    Returns
    -------
    RunOutcome or None
        None if the warm-up failed.
    """
    return _DEFAULT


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
    dict, str or None
        Frequencies [Hz], receptance magnitudes [m/N] and phases [deg] per rail model, the
        named resonances and the decay rate [dB/m]; an error message; or None if a newer
        request stopped it (checked between its parts).
    """
    def cancelled() -> bool:
        return slot is not None and _CANCEL is not None and bool(_CANCEL[slot])

    try:
        # One BLAS thread: these small dense products are several times slower on many threads
        # (and each worker shares the machine with the others).
        with threadpool_limits(limits=1, user_api="blas"):
            return _receptance(settings, cancelled)
    except ValueError as exc:
        return f"Invalid input: {exc}"
    except RunCancelled:
        return None


def _receptance(settings: dict, cancelled) -> dict:
    track = build_inputs(settings).track
    frequency = np.geomspace(settings["fmin_Hz"], settings["fmax_Hz"], int(settings["points"]))
    out = {"frequency": frequency, "track": track.name, "curves": {}, "resonances": {}}
    for model in ("euler", "timoshenko"):
        if cancelled():
            raise RunCancelled
        r = railviz.receptance(track, frequency, settings["position"], rail_model=model)
        out["curves"][model] = (r.magnitude, np.degrees(r.phase))
        out["resonances"][model] = railviz.resonances(track, rail_model=model)
    if cancelled():
        raise RunCancelled
    decay = railviz.decay_rate(track, fmin=max(100.0, settings["fmin_Hz"]),
                               fmax=min(5000.0, settings["fmax_Hz"]), points_per_band=3)
    out["decay"] = (decay.band_centre, decay.decay_rate, decay.lower_limit)
    return out
