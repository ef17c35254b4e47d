"""``railviz study ...``: run the paper's factorial or a TOML study, and report progress.

::

    railviz study paper  --out DIR [--jobs N] [--scheduler ADDRESS [--scheduler-security FILE]
                         | --local-cluster] [--samples N] [--seed S] [--dt DT] [--modes K]
                         [--fra-class C] [--force]
    railviz study run    STUDY.toml --out DIR [same running options]
    railviz study resume DIR          (rerun DIR/study.toml into DIR)
    railviz study status DIR          (done, failed, left; reads only)

Exit status: 0 all tasks ok, 1 some failed or were lost, 2 bad input (one-line message,
nothing computed), 130 interrupted by Ctrl-C or SIGTERM (what finished is kept; rerun to
resume).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from railviz import _argtypes as argtypes
from railviz.studies.design import PAPER_FRA_CLASS, PAPER_N_MODES, Study, paper_factorial
from railviz.studies.folder import FolderBusyError, load_results, study_status
from railviz.studies.runner import StudyInterrupted, run_study
from railviz.studies.store import CaseStore
from railviz.studies.studyfile import load_study

__all__ = ["register"]


def _add_backend(g, with_help: bool = True) -> None:
    h = (lambda text: text) if with_help else (lambda text: argparse.SUPPRESS)
    g.add_argument("--jobs", type=argtypes.jobs, default=-1, metavar="N",
                   help=h("local worker processes (-1: all cores, 1: this process)"))
    where = g.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help=h("run on this Dask scheduler (tcp://HOST:PORT or tls://HOST:PORT); "
                              "a scheduler can run code in this process: use only one you "
                              "trust"))
    where.add_argument("--local-cluster", action="store_true",
                       help=h("run on a Dask LocalCluster of --jobs workers"))
    g.add_argument("--scheduler-security", metavar="FILE", default=None,
                   help=h("YAML file of TLS settings for --scheduler (tls_ca_file, "
                          "tls_client_cert, tls_client_key); default: the Dask configuration"))
    g.add_argument("--retry-failed", action="store_true", help=h("compute failed cases again"))
    g.add_argument("--no-progress", action="store_true", help=h("no progress bar"))


def _add_running(p) -> None:
    g = p.add_argument_group("running")
    g.add_argument("--out", required=True, metavar="DIR", type=argtypes.out_path,
                   help="study folder (created; resumed if it holds the same study)")
    _add_backend(g)
    g.add_argument("--samples", type=argtypes.samples, metavar="N", default=None,
                   help="Monte Carlo irregularity samples per case (default: the study's)")
    g.add_argument("--seed", type=argtypes.nonnegative_int, metavar="S", default=None,
                   help="study seed of the samples (default: the study's)")
    g.add_argument("--force", action="store_true",
                   help="replace the definition of a folder holding a different study")


def register(subparsers) -> None:
    """Add ``study`` with its sub-commands to an argparse ``subparsers`` object."""
    study = subparsers.add_parser(
        "study", help="parameter studies (paper factorial, TOML studies, status)",
        description="Run parameter studies into a folder that survives interruptions.")
    sub = study.add_subparsers(dest="study_command", metavar="{paper,run,resume,status}")
    sub.required = True
    study.set_defaults(func=lambda args: (study.print_help(), 2)[1])

    p = sub.add_parser("paper", help="the paper's 64-case factorial (section 3.1)",
                       formatter_class=argtypes.DefaultsHelpFormatter)
    _add_running(p)
    p.add_argument("--dt", type=argtypes.positive_float, default=1e-4, help="time step [s]")
    p.add_argument("--modes", type=argtypes.modes, default=None, metavar="K", dest="modes",
                   help=f"rail modes (default: {PAPER_N_MODES} = 3 l/l_s, the paper's section)")
    p.add_argument("--n-modes", type=argtypes.modes, dest="modes", help=argparse.SUPPRESS)
    p.add_argument("--fra-class", type=int, choices=range(1, 7), default=PAPER_FRA_CLASS, metavar="C",
                   help="FRA class of the 'ordinary speed' spectrum")
    p.set_defaults(func=_cmd_paper)

    p = sub.add_parser("run", help="run a study defined in a TOML file",
                       formatter_class=argtypes.DefaultsHelpFormatter)
    p.add_argument("study_file", metavar="STUDY.toml")
    _add_running(p)
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("resume", help="resume the study in a folder (its study.toml)",
                       formatter_class=argtypes.DefaultsHelpFormatter)
    p.add_argument("folder", metavar="DIR", type=argtypes.out_path)
    _add_backend(p.add_argument_group("running"))
    p.set_defaults(func=_cmd_resume)

    p = sub.add_parser("status", help="done, failed and left tasks of a study folder",
                       formatter_class=argtypes.DefaultsHelpFormatter)
    p.add_argument("folder", metavar="DIR", type=argtypes.out_path)
    p.add_argument("--errors", type=argtypes.nonnegative_int, default=5, metavar="N",
                   help="show the errors of up to N failed tasks")
    p.add_argument("--refresh", action="store_true",
                   help="also rewrite DIR/results.csv from the records (needs write access)")
    p.set_defaults(func=_cmd_status)


def _err(msg) -> int:
    print(f"railviz: error: {' '.join(str(msg).split())}", file=sys.stderr)
    return 2


def _run(study, out, args) -> int:
    overrides = {}
    if getattr(args, "samples", None) is not None:
        overrides["n_samples"] = args.samples
    if getattr(args, "seed", None) is not None:
        overrides["seed"] = args.seed
    try:
        if overrides:
            study = study.replace(**overrides)
        run = run_study(study, out, n_jobs=args.jobs, scheduler=args.scheduler,
                        scheduler_security=args.scheduler_security,
                        local_cluster=args.local_cluster, progress=not args.no_progress,
                        retry_failed=args.retry_failed, force=getattr(args, "force", False))
    except StudyInterrupted as exc:
        print(f"\nrailviz: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("\nrailviz: interrupted; rerun to resume", file=sys.stderr)
        return 130
    except (ConnectionError, FolderBusyError, ValueError, OSError) as exc:
        return _err(exc)
    except MemoryError:  # what is done is on disk; say so in one line, not a traceback
        _err("out of memory; rerun with fewer workers (--jobs) to resume")
        return 1
    print(f"{out}: {run}")
    print(f"table: {Path(out) / 'results.csv'}")
    _print_resolution_notes(out, run.table)
    if run.failed:
        for _, row in run.table[run.table["status"] == "failed"].head(5).iterrows():
            print(f"  failed {row['case_id']} sample {row['sample']}: {row['error']}",
                  file=sys.stderr)
    return 0 if not (run.failed or run.lost) else 1


def _print_resolution_notes(out, table) -> None:
    """One line: how many cases cannot resolve their irregularity's band, and the first note."""
    store = CaseStore(out)
    notes = {}
    for case_id in dict.fromkeys(table["case_id"]):
        rec = store.read(case_id) or {}
        first = ((rec.get("report") or {}).get("resolution") or [None])[0]
        if first:
            notes[case_id] = first
    if notes:
        print(f"  note: {len(notes)} case(s) do not resolve their irregularity's band, e.g. "
              f"{next(iter(notes))}: {next(iter(notes.values()))}")


def _cmd_paper(args) -> int:
    try:
        modes = {} if args.modes is None else {"n_modes": args.modes}
        study = Study(tuple(paper_factorial(dt=args.dt, **modes, fra_class=args.fra_class)),
                      name="paper")
    except ValueError as exc:
        return _err(exc)
    return _run(study, args.out, args)


def _load(path: Path, what: str) -> Study:
    if not path.is_file():
        raise FileNotFoundError(f"{what}: no such file" if what else f"{path}: no such file")
    return load_study(path)


def _cmd_run(args) -> int:
    try:
        study = _load(Path(args.study_file), args.study_file)
    except (OSError, ValueError) as exc:
        return _err(exc)
    return _run(study, args.out, args)


def _cmd_resume(args) -> int:
    path = Path(args.folder) / "study.toml"
    if not path.is_file():
        return _err(f"{args.folder} is not a study folder (no study.toml)")
    try:
        study = load_study(path)
    except (OSError, ValueError) as exc:
        return _err(exc)
    return _run(study, args.folder, args)


def _cmd_status(args) -> int:
    try:
        status = study_status(args.folder, write=args.refresh)
        print(f"{args.folder}: {status}")
        if status.failed and args.errors > 0:
            table = load_results(args.folder)
            for _, row in table[table["status"] == "failed"].head(args.errors).iterrows():
                print(f"  failed {row['case_id']} sample {row['sample']}: {row['error']}")
    except (OSError, ValueError, FolderBusyError) as exc:
        return _err(exc)
    return 0
