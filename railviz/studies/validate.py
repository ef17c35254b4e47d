"""Check a case as :func:`railviz.simulate` would, before a study runs anything.

:func:`check_case` builds the case's vehicle, train, track and irregularity and hands them to
:func:`railviz.simulation.check_run`, the very checks ``simulate`` starts with (ranges, time
step, the train fitting on the track, every wheel passing every observation point, step count
and memory limits, wheel-flat wheels, the irregularity defined along the whole run). A study whose cases all pass runs no case that
fails on its input; a study with one bad case is refused as a whole, naming the case.
"""

from __future__ import annotations

from railviz._validation import without_file_content
from railviz.simulation import RunPlan, SectionTooShortError, check_run
from railviz.studies.case import Case

__all__ = ["check_case", "without_file_content"]

def check_case(case: Case) -> RunPlan:
    """Check that ``case`` would start: the checks of :func:`railviz.simulate`, nothing run.

    Parameters
    ----------
    case : Case

    Returns
    -------
    RunPlan
        The checked run: step count ``n_steps``, duration [s] and memory estimate [bytes].

    Raises
    ------
    ValueError
        Naming the parameter, its value and the valid range.
    """
    try:
        return check_run(case.train(), case.resolved_track(), case.speed,
                         case.build_irregularity(), dt=case.dt, n_modes=case.n_modes,
                         initial=case.initial, filter_cutoff=case.filter_cutoff,
                         observe=case.observe)
    except SectionTooShortError as exc:
        # a case cannot ask simulate to lengthen the section: say what a study can do
        raise ValueError(
            f"{exc.requirement}; raise the track's length to at least {exc.fitted:g} m (whole "
            f"sleeper bays), e.g. with railviz.fit_track(track, train) for the case's track "
            f"and train") from None
    except (ValueError, TypeError, OSError) as exc:
        raise ValueError(without_file_content(str(exc))) from None
