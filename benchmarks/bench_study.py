"""Benchmark: the paper's 64-case study (section 3.1) at the paper's settings.

Prints wall time and cases per second with one process and with the parallel runner, the
speed-up, and the time of a rerun (which recomputes nothing). Target: the whole 64-case
study in under 20 s on a 2-core machine.

    python benchmarks/bench_study.py [--jobs 2] [--repeat 1] [--dask] [--cli]

Figures:
- ``serial``: ``run_study(..., n_jobs=1)`` in this process, after one warm-up simulation (so
  numba's compiled kernel is loaded once, as in any session that has simulated before).
- ``parallel (cold pool)``: first parallel run in this process; includes starting the worker
  processes, importing railviz and loading the compiled kernel in each.
- ``parallel (warm pool)``: a second parallel run into a fresh folder; joblib reuses workers.
- ``cli``: ``railviz study paper --out DIR --jobs N`` as a new process, from interpreter start
  to exit: what a user waits for.
- ``rerun``: the same study again into the finished folder (nothing is computed).
- ``dask local cluster``: ``local_cluster=True`` (includes starting the cluster).
The machine's load average is printed too: other processes on a shared machine slow the
figures down.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from railviz import studies  # noqa: E402


def _run(study, folder, **kw):
    shutil.rmtree(folder, ignore_errors=True)
    t0 = time.perf_counter()
    run = studies.run_study(study, folder, progress=False, **kw)
    wall = time.perf_counter() - t0
    if run.failed or run.computed != len(study.tasks()):
        raise RuntimeError(f"benchmark run incomplete: {run}")
    return wall, run


def _line(label, wall, n):
    print(f"{label:<28s} {wall:7.2f} s   {n / wall:6.2f} cases/s")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="parallel worker processes [all cores]")
    parser.add_argument("--repeat", type=int, default=1,
                        help="repeat the serial and warm parallel runs, report the best")
    parser.add_argument("--dask", action="store_true", help="also time a Dask LocalCluster")
    parser.add_argument("--cli", action="store_true",
                        help="also time `railviz study paper` as a new process")
    args = parser.parse_args(argv)

    study = studies.Study(tuple(studies.paper_factorial()), name="paper")
    n = len(study.tasks())
    print(f"paper study: {n} cases, dt = {study.cases[0].dt:g} s, "
          f"{os.cpu_count()} cores, load average before: "
          + " ".join(f"{x:.2f}" for x in os.getloadavg()))

    tmp = Path(tempfile.mkdtemp(prefix="railviz-bench-"))
    try:
        t0 = time.perf_counter()
        studies.simulate_case(study.cases[0])  # load the compiled kernel in this process
        print(f"{'warm-up (one case)':<28s} {time.perf_counter() - t0:7.2f} s")

        wall_cold, run = _run(study, tmp / "cold", n_jobs=args.jobs)
        _line(f"parallel (cold pool, {args.jobs} jobs)", wall_cold, n)
        par = min(_run(study, tmp / "warm", n_jobs=args.jobs)[0] for _ in range(args.repeat))
        _line(f"parallel (warm pool, {args.jobs} jobs)", par, n)
        ser = min(_run(study, tmp / "serial", n_jobs=1)[0] for _ in range(args.repeat))
        _line("serial (1 process)", ser, n)

        t0 = time.perf_counter()
        again = studies.run_study(study, tmp / "cold", n_jobs=args.jobs, progress=False)
        rerun = time.perf_counter() - t0
        print(f"{'rerun (nothing to compute)':<28s} {rerun:7.2f} s   computed {again.computed}")

        if args.dask:
            wall, _ = _run(study, tmp / "dask", n_jobs=args.jobs, local_cluster=True)
            _line(f"dask local cluster ({args.jobs} w.)", wall, n)
        if args.cli:
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "railviz.cli", "study", "paper",
                            "--out", str(tmp / "cli"), "--jobs", str(args.jobs),
                            "--no-progress"], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
            _line("cli, new process", time.perf_counter() - t0, n)

        print(f"speed-up of {args.jobs} jobs over 1 process: {ser / par:.2f} (warm pool), "
              f"{ser / wall_cold:.2f} (cold pool, including worker start-up)")
        print(f"target: whole 64-case study < 20 s: {'met' if wall_cold < 20 else 'NOT met'} "
              f"(cold pool {wall_cold:.1f} s, warm pool {par:.1f} s)")
        print("load average after: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
