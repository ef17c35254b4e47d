"""``railviz sensitivity STUDY_DIR --out DIR``: the sensitivity analyses of a finished study.

Registered into ``railviz.cli`` by :func:`register`. ``railviz sensitivity --out DIR --no-ann
--no-factorial --simulator-sobol-from FOLDER [--write-package-data]`` only reads the simulator
Sobol indices of a finished folder (and writes the shipped table). Writes into ``DIR``:

- ``ann_contributions.csv``, ``ann_factors.csv``, ``ann_groups.csv``, ``ann_summary.csv``,
  ``ann_networks.csv`` -- the paper's method (Garson in both forms and Olden);
- ``calibration.csv``, ``calibration_factors.csv``, ``null_floor.csv`` -- the same ensemble on
  synthetic responses with known drivers and on permuted outputs (unless ``--no-calibration``);
- ``sobol_factorial.csv`` (+ ``_summary``) -- exact indices of the factorial's factors;
  ``sobol_groups.csv`` -- exact indices of the paper's groups (Figure 12), and
  ``comparison_groups.csv`` -- the ANN's group shares beside them;
- ``sobol_simulator.csv`` (+ ``_summary``, ``_samples``) with ``--simulator-sobol N``, whose
  runs are a resumable study in ``DIR/simulator_sobol_study`` (rerun the command to resume;
  locally, or on Dask with ``--scheduler``/``--local-cluster``), or with
  ``--simulator-sobol-from FOLDER`` (a finished folder, read only); ``--estimator`` chooses
  the estimators;
- ``comparison_*.csv``, ``agreement_*.csv``, ``paper_comparison.csv``, ``report.md``;
- ``sensitivity.csv`` -- all tables in one tidy file (the format of the package's
  ``railviz/data/sensitivity_paper.csv``; ``--write-package-data`` writes the ANN and
  factorial tables there, and the simulator's, every output of its folder, to
  ``railviz/data/sobol_simulator_paper.csv``);
- ``plots/*.html`` (inline JavaScript, open offline) and ``plots/*.png``, unless ``--no-plots``.

Bad input prints one line ``railviz: error: ...`` and returns exit status 2. An output whose
networks all fail Table 6 is reported by one plain line; it gets no hierarchy.
"""

from __future__ import annotations

import dataclasses
import sys
import warnings
from pathlib import Path

from railviz import _argtypes as argtypes
from railviz._files import atomic_write_text
from railviz.studies import load_results

from . import report
from ._trainer import MAX_ITERATIONS, MAX_NETWORKS
from ._vocabulary import ABSOLUTE_OUTPUTS, DYNAMIC_OUTPUTS, OUTPUT_SETS, resolve_outputs
from .ann import ann_sensitivity
from .figures import write_figures
from .simulator import (
    SIMULATOR_OUTPUTS,
    SOBOL_SETTINGS_FILE,
    load_simulator_sobol,
    simulator_sobol,
    write_simulator_precomputed,
)
from .sobol import SOBOL_ESTIMATORS, check_sobol_sizes, factorial_sobol, group_sobol

__all__ = ["register", "run", "MAX_BOOTSTRAP"]

#: Most bootstrap replicates of the factorial Sobol indices: the intervals' percentiles are
#: stable to 0.001 long before, and each replicate costs a pass over the design.
MAX_BOOTSTRAP = 100_000
_OUTPUT_CHOICES = (*OUTPUT_SETS, *dict.fromkeys((*DYNAMIC_OUTPUTS, *ABSOLUTE_OUTPUTS, "dynamic_factor")))

#: Default outputs and training-epoch range of the command (the help text reads them here).
_DEFAULT_OUTPUTS = ("dynamic",)
_DEFAULT_ITERATIONS = (100_000, 200_000)

_positive_int = argtypes.positive_int
_nonnegative_int = argtypes.nonnegative_int


def register(subparsers) -> None:
    """Add the ``sensitivity`` sub-command to an argparse sub-parser collection."""
    p = subparsers.add_parser(
        "sensitivity",
        help="sensitivity analyses of a finished study (ANN as in the paper, and Sobol)",
        description="The paper's neural-network sensitivity analysis of a study's outputs "
                    "(60 networks per output, Table 6 filter, Garson/Olden, recurrence, groups), "
                    "calibrated on synthetic responses of the same design; exact Sobol indices "
                    "of the factorial's factors, optionally Sobol indices on the simulator, and "
                    "a report comparing them with each other and with the paper.",
    )
    # the spellings of the options shared with `railviz study` (--out, --seed, --jobs,
    # --scheduler, --local-cluster, --scheduler-security, --no-progress) are the same
    p.add_argument("study_dir", nargs="?", default=None, metavar="STUDY_DIR",
                   help="study folder with results.csv (railviz study ...); needed unless "
                        "--no-ann --no-factorial")
    p.add_argument("--out", required=True, metavar="DIR", type=argtypes.out_path,
                   help="folder for the tables, report and plots")
    p.add_argument("--outputs", nargs="+", default=list(_DEFAULT_OUTPUTS), metavar="OUTPUT",
                   choices=_OUTPUT_CHOICES,
                   help="outputs to analyse: 'dynamic' (the maxima without the static and "
                        "profile parts), 'absolute' (the paper's six maxima) or column names "
                        f"(default: {' '.join(_DEFAULT_OUTPUTS)})")
    p.add_argument("--networks", type=_positive_int, default=60, metavar="N",
                   help=f"networks per output (default: %(default)s; at most {MAX_NETWORKS})")
    p.add_argument("--iterations", type=_nonnegative_int, nargs=2, default=_DEFAULT_ITERATIONS,
                   metavar=("MIN", "MAX"),
                   help=f"range of training epochs (default: "
                        f"{' '.join(map(str, _DEFAULT_ITERATIONS))}; at most {MAX_ITERATIONS})")
    p.add_argument("--reading", choices=("acceptable", "two-sided"), default="acceptable",
                   help="reading of Table 6: 'acceptable' (RMS errors below 0.10/0.12, "
                        "correlations above 0.5) or the literal 'two-sided' ranges")
    p.add_argument("--seed", type=_nonnegative_int, default=0, metavar="S",
                   help="seed of every random draw (networks, splits, bootstrap, Sobol design; "
                        "default: %(default)s)")
    p.add_argument("--output-unit", choices=("linear", "sigmoid"), default="linear",
                   help="output unit of the networks")
    p.add_argument("--threads", type=_positive_int, default=None, metavar="N",
                   help="training threads (default: all available cores)")
    p.add_argument("--bootstrap", type=_nonnegative_int, default=1000, metavar="N",
                   help=f"bootstrap replicates of the factorial Sobol indices (default: "
                        f"%(default)s; at most {MAX_BOOTSTRAP})")
    sim = p.add_argument_group("Sobol indices on the simulator")
    source = sim.add_mutually_exclusive_group()
    source.add_argument("--simulator-sobol", type=_nonnegative_int, default=0, metavar="N_BASE",
                        help="also run Sobol indices on the simulator with N_BASE base samples "
                             "(a power of two; N_BASE x 10 runs, a resumable study in "
                             "OUT/simulator_sobol_study; rerun to resume)")
    source.add_argument("--simulator-sobol-from", metavar="FOLDER", default=None,
                        type=argtypes.out_path,
                        help="read the Sobol indices on the simulator from a finished "
                             "simulator-Sobol folder instead (nothing runs, nothing is written "
                             "into FOLDER)")
    sim.add_argument("--estimator", choices=SOBOL_ESTIMATORS, default="ratio",
                     help="estimators of the simulator's Sobol indices: 'ratio' (exact for an "
                          "input that does nothing or everything), 'janon', 'martinez' or "
                          "SALib's 'saltelli'")
    sim.add_argument("--jobs", type=argtypes.jobs, default=-1, metavar="N",
                     help="local worker processes for --simulator-sobol (-1: all cores, 1: this "
                          "process)")
    where = sim.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="run --simulator-sobol on this Dask scheduler (tcp://HOST:PORT or "
                            "tls://HOST:PORT); a scheduler can run code in this process: use "
                            "only one you trust")
    where.add_argument("--local-cluster", action="store_true",
                       help="run --simulator-sobol on a Dask LocalCluster of --jobs workers")
    sim.add_argument("--scheduler-security", metavar="FILE", default=None,
                     help="YAML file of TLS settings for --scheduler (tls_ca_file, "
                          "tls_client_cert, tls_client_key); default: the Dask configuration")
    p.add_argument("--no-ann", action="store_true", help="skip the neural-network analysis")
    p.add_argument("--no-calibration", action="store_true",
                   help="skip the calibration ensembles (synthetic drivers and the null floor)")
    p.add_argument("--no-factorial", action="store_true", help="skip the factorial Sobol indices")
    p.add_argument("--no-plots", action="store_true", help="do not write HTML and PNG charts")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")
    p.add_argument("--write-package-data", action="store_true",
                   help="also write the shipped tables that load_precomputed() and the "
                        "dashboard read: the ANN and factorial tables (all three analyses "
                        "needed) to railviz/data/sensitivity_paper.csv, the simulator Sobol "
                        "indices (every output of the simulator folder) to "
                        "railviz/data/sobol_simulator_paper.csv")
    p.set_defaults(func=run)


def _error(msg: str) -> int:
    print(f"railviz: error: {msg}", file=sys.stderr)
    return 2


def _load_table(study_dir: Path):
    if not study_dir.is_dir():
        raise ValueError(f"study folder {str(study_dir)!r} does not exist")
    csv = study_dir / "results.csv"
    if not csv.is_file():
        raise ValueError(f"{str(study_dir)!r} has no results.csv; run the study first (railviz study ...)")
    return load_results(study_dir)


def run(args) -> int:
    """Execute ``railviz sensitivity``; returns the exit status."""
    out = Path(args.out)
    fresh = not out.exists()
    try:
        return _run(args)
    except Exception as exc:
        if fresh and out.is_dir() and not any(out.iterdir()):
            out.rmdir()  # failed before anything was written: leave no empty folder behind
        if not isinstance(exc, (ValueError, FileNotFoundError)):
            raise  # railviz.cli reports the others (an unreachable scheduler, ...) in one line
        return _error(str(exc).splitlines()[0] if str(exc) else type(exc).__name__)


def _check_bounds(args) -> None:
    """Every size and combination is checked before anything is allocated, trained or run."""
    lo, hi = args.iterations
    if hi < lo:
        raise ValueError(f"--iterations MIN MAX needs MIN <= MAX, got {lo} {hi}")
    if hi > MAX_ITERATIONS:
        raise ValueError(f"--iterations must be at most {MAX_ITERATIONS} (five times the paper's "
                         f"200000; beyond, one ensemble takes hours), got {hi}")
    if args.networks > MAX_NETWORKS:
        raise ValueError(f"--networks must be at most {MAX_NETWORKS} per output (the ensemble "
                         f"statistics settle long before; more takes hours), got {args.networks}")
    if args.bootstrap > MAX_BOOTSTRAP:
        raise ValueError(f"--bootstrap must be at most {MAX_BOOTSTRAP} (the intervals settle long "
                         f"before), got {args.bootstrap}")
    simulator = bool(args.simulator_sobol or args.simulator_sobol_from)
    if args.no_ann and args.no_factorial and not simulator:
        raise ValueError("nothing to do: --no-ann and --no-factorial without --simulator-sobol "
                         "or --simulator-sobol-from")
    if not simulator:
        given = [flag for flag, on in (("--scheduler", args.scheduler),
                                       ("--local-cluster", args.local_cluster),
                                       ("--estimator", args.estimator != "ratio")) if on]
        if given:
            verb = "apply" if len(given) > 1 else "applies"
            raise ValueError(f"{' and '.join(given)} {verb} to the Sobol indices on the simulator"
                             ": add --simulator-sobol N_BASE or --simulator-sobol-from FOLDER")
    if args.study_dir is None and not (args.no_ann and args.no_factorial):
        raise ValueError("STUDY_DIR is needed for the ANN and factorial analyses (or pass "
                         "--no-ann --no-factorial for the simulator Sobol indices alone)")
    if args.simulator_sobol:
        try:
            check_sobol_sizes(args.simulator_sobol)
        except ValueError as exc:
            raise ValueError(f"--simulator-sobol N_BASE: {exc}") from None
    if args.simulator_sobol_from and not Path(args.simulator_sobol_from, SOBOL_SETTINGS_FILE).is_file():
        raise ValueError(f"--simulator-sobol-from: {args.simulator_sobol_from!r} is not a "
                         f"simulator-Sobol folder (no {SOBOL_SETTINGS_FILE})")
    if args.write_package_data:
        # the shipped tables are written whole, never with an analysis left out
        skipped = [flag for flag, on in (("--no-ann", args.no_ann),
                                         ("--no-factorial", args.no_factorial),
                                         ("--no-calibration", args.no_calibration)) if on]
        if skipped and not (args.no_ann and args.no_factorial):
            raise ValueError(f"--write-package-data writes railviz/data/sensitivity_paper.csv "
                             f"whole: it needs the ANN with its calibration and the factorial "
                             f"Sobol indices, not {' '.join(skipped)} (or pass --no-ann "
                             f"--no-factorial to write the simulator Sobol table alone)")


def _ann(args, table, outputs, progress, notes: list):
    # constant inputs etc. are reported as plain lines, not as Python warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ann = ann_sensitivity(table, outputs=outputs, n_networks=args.networks,
                              iterations=tuple(args.iterations), seed=args.seed, progress=progress,
                              output_activation=args.output_unit, n_threads=args.threads,
                              admissibility=args.reading, calibrate=not args.no_calibration)
    notes += [str(w.message) for w in caught]
    return ann


def _write_csv(out: Path, name: str, frame) -> None:
    """``out/NAME.csv``, written whole or not at all and readable (0644 under umask 022).

    The table goes to a temporary file beside it that is moved into place when complete
    (:func:`railviz._files.atomic_write_text`): a run interrupted while writing leaves the
    previous file or none, never half of one.
    """
    atomic_write_text(out / f"{name}.csv", frame.to_csv(index=False))


def _write_ann_tables(out: Path, ann) -> None:
    for name, frame in (("ann_contributions", ann.contributions), ("ann_factors", ann.factors),
                        ("ann_groups", ann.groups), ("ann_summary", ann.summary),
                        ("ann_networks", ann.networks)):
        _write_csv(out, name, frame)
    if ann.calibration is not None:
        _write_csv(out, "calibration", ann.calibration.summary)
        _write_csv(out, "calibration_factors", ann.calibration.factors)
        _write_csv(out, "null_floor", ann.calibration.null_floor)


def _simulator(args, out: Path, outputs, progress):
    """The simulator Sobol indices of ``outputs`` (run, resumed or read) and of every output.

    Every output (both sets, for the shipped table) only with ``--write-package-data``, else
    ``None``; the records are read once.
    """
    every = args.write_package_data
    if args.simulator_sobol_from:
        result = load_simulator_sobol(args.simulator_sobol_from, estimator=args.estimator,
                                      outputs=None if every else outputs)
    else:
        result = simulator_sobol(out / "simulator_sobol_study", args.simulator_sobol, args.seed,
                                 outputs=None if every else outputs, n_jobs=args.jobs,
                                 scheduler=args.scheduler,
                                 scheduler_security=args.scheduler_security,
                                 local_cluster=args.local_cluster, progress=progress,
                                 estimator=args.estimator)
    return _only(result, outputs), (result if every else None)


def _only(result, outputs):
    """``result`` restricted to ``outputs``."""
    drop = [c for c in SIMULATOR_OUTPUTS if c not in outputs and c in result.samples.columns]
    return dataclasses.replace(
        result, indices=result.indices[result.indices["output"].isin(outputs)],
        summary=result.summary[result.summary["output"].isin(outputs)],
        samples=result.samples.drop(columns=drop))


def _run(args) -> int:
    _check_bounds(args)
    out = Path(args.out)
    study_dir = None if args.study_dir is None else Path(args.study_dir)
    table = None if args.no_ann and args.no_factorial else _load_table(study_dir)
    outputs = resolve_outputs(args.outputs)
    progress = not args.no_progress
    simulator = every_output = None
    if args.simulator_sobol_from:  # read first: an unfinished folder is refused before any write
        simulator, every_output = _simulator(args, out, outputs, progress)
    out.mkdir(parents=True, exist_ok=True)

    notes: list[str] = []
    ann = factorial = groups = None
    if not args.no_ann:
        ann = _ann(args, table, outputs, progress, notes)
        _write_ann_tables(out, ann)
    if not args.no_factorial:
        factorial = factorial_sobol(table, outputs=outputs, n_bootstrap=args.bootstrap, seed=args.seed)
        _write_csv(out, "sobol_factorial", factorial.indices)
        _write_csv(out, "sobol_factorial_summary", factorial.summary)
        groups = group_sobol(table, outputs=outputs, n_bootstrap=args.bootstrap, seed=args.seed)
        _write_csv(out, "sobol_groups", groups.indices)
    if args.simulator_sobol:
        simulator, every_output = _simulator(args, out, outputs, progress)
    if simulator is not None:
        _write_csv(out, "sobol_simulator", simulator.indices)
        _write_csv(out, "sobol_simulator_summary", simulator.summary)
        _write_csv(out, "sobol_simulator_samples", simulator.samples)
    if ann is not None and not ann.contributions.empty:
        for name, res in (("factorial", factorial), ("simulator", simulator)):
            if res is None:
                continue
            cmp_ = report.compare(ann, res)
            _write_csv(out, f"comparison_{name}", cmp_)
            _write_csv(out, f"agreement_{name}", report.ranking_agreement(cmp_))
        if groups is not None:
            _write_csv(out, "comparison_groups", report.compare_groups(ann, groups))
        _write_csv(out, "paper_comparison", report.paper_comparison(ann, factorial))
    name = study_dir.name if study_dir is not None else "simulator Sobol indices"
    report.write_report(out / "report.md", ann, factorial, simulator, groups=groups,
                        title=f"railviz sensitivity report: {name}")
    report.write_precomputed(out / "sensitivity.csv", ann, factorial, simulator)
    lines = [f"wrote {out}/report.md, sensitivity.csv and the tables"]
    if args.write_package_data:
        if ann is not None:  # the simulator's indices go to their own shipped file
            lines.append(f"wrote {report.write_precomputed(report.PRECOMPUTED_PATH, ann, factorial)}")
        if every_output is not None:
            lines.append(f"wrote {write_simulator_precomputed(every_output)}")
    if not args.no_plots:
        written = write_figures(out / "plots", ann, factorial, simulator)
        lines.append(f"wrote {len(written)} charts (HTML and PNG) in {out}/plots")
    if ann is not None:
        s = ann.summary
        lines.append(f"admissible networks ({args.reading} reading of Table 6): "
                     f"{100 * ann.share_kept:.0f} % (acceptable {100 * s['share_kept_acceptable'].mean():.0f} %, "
                     f"two-sided {100 * s['share_kept_two_sided'].mean():.0f} %; paper: 42 %)")
        lines += ann.messages
    if simulator is not None:
        lines += _simulator_lines(simulator)
    lines += notes
    print("\n".join(lines))
    return 0


def _simulator_lines(simulator) -> list[str]:
    """One line on the simulator Sobol indices' precision (the largest half-width that matters)."""
    idx = simulator.indices
    big = idx[idx["value"] >= 0.1]
    if big.empty:
        return []
    worst = big.loc[big["half_width"].idxmax()]
    return [f"simulator Sobol ({simulator.settings.get('estimator', '')} estimators, "
            f"N = {simulator.settings['n_base']}): every index of at least 0.1 is known to "
            f"+-{worst['half_width']:.3f} or better (the widest: {worst['output']} "
            f"{worst['index']} of {worst['input']})"]
