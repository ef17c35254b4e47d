"""Timings of the sensitivity analyses.

    python benchmarks/bench_sensitivity.py                 # the full sizes of the targets
    python benchmarks/bench_sensitivity.py --quick         # small sizes (CI)
    python benchmarks/bench_sensitivity.py --study DIR     # ANN on a real study folder
    python benchmarks/bench_sensitivity.py --simulator     # Sobol on the simulator (slow)

Targets on the 2-core machine: the ANN analysis of the six outputs, 60 networks each at the
paper's 100k-200k iterations, within 60 s of wall time (the calibration ensembles, about as many
networks again, are timed separately); the Sobol analysis on the simulator with 512 base samples
of the eight inputs (5 120 runs) under 10 minutes. Without ``--simulator`` the Sobol part runs a
cheap stand-in model, which times the design, the bookkeeping and SALib's analysis only.

Prints wall and CPU time and the load average; the CPU time shows how much of the machine the
run got (other processes on a shared machine inflate the wall time), and CPU time / 2 is what
the run would take on two idle cores.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from railviz.sensitivity import (  # noqa: E402
    ann_sensitivity,
    factorial_sobol,
    paper_input_bounds,
    sobol_on_simulator,
)
from railviz.testing import synthetic_study_table  # noqa: E402


def _response(x):
    # a smooth stand-in with interactions, depending on all five factors
    return (1.0 + 2.0 * x["speed_m_s"] ** 2 + 0.8 * x["subgrade_stiffness_N_m"]
            + 0.5 * x["rail_pad_stiffness_N_m"] * x["speed_m_s"] + 0.3 * x["vehicle_mass_kg"]
            + 0.2 * x["irregularity_code"])


def _stand_in_model(X):
    """Cheap analytic stand-in for the simulator: (n, 8) SI inputs -> dict of six maxima."""
    v, cp, kp, mv, ks2, kf, cf, irr = X.T
    base = (v / 40) ** 2 * (1 + 0.3 * np.log10(kp / 1e8)) * (mv / 84000) ** 0.5 + 0.2 * irr
    base = base * (1 + 0.1 * np.log10(cp / 1e5)) * (230e6 / kf) ** 0.3 * (1 + 0.05 * np.log10(ks2 / 7e5))
    from railviz.sensitivity import OUTPUTS

    return {name: base * (k + 1) for k, name in enumerate(OUTPUTS)}


def _clock():
    return time.perf_counter(), time.process_time()


def _since(t0):
    w, c = _clock()
    return w - t0[0], c - t0[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="small sizes (CI)")
    ap.add_argument("--study", default=None, help="study folder (results.csv) instead of a synthetic table")
    ap.add_argument("--networks", type=int, default=None, help="networks per output (60)")
    ap.add_argument("--iterations", type=int, nargs=2, default=None, metavar=("MIN", "MAX"),
                    help="training epochs (100000 200000)")
    ap.add_argument("--sobol-base", type=int, default=None, help="Sobol base samples (512)")
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--precision", choices=("float32", "float64"), default="float32",
                    help="arithmetic of the ANN training passes (float32)")
    ap.add_argument("--simulator", action="store_true",
                    help="time the Sobol analysis on the simulator (railviz.sensitivity.simulator_sobol)")
    ap.add_argument("--jobs", type=int, default=-1, help="parallel simulator runs (-1: all cores)")
    args = ap.parse_args(argv)

    n_net = args.networks or (6 if args.quick else 60)
    iters = tuple(args.iterations) if args.iterations else ((1000, 2000) if args.quick else (100_000, 200_000))
    n_base = args.sobol_base or (64 if args.quick else 512)
    cpus = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"railviz sensitivity benchmark on {platform.processor() or platform.machine()}, "
          f"{cpus} CPUs, load average {os.getloadavg()[0]:.2f}" if hasattr(os, "getloadavg") else "")

    if args.study:
        from railviz.studies import load_results

        table = load_results(args.study)
        source = args.study
    else:
        table = synthetic_study_table(_response, noise=0.05, seed=0)
        source = "synthetic 64-case factorial"

    # compile the kernels first, so that the timing is the training itself
    t0 = _clock()
    ann_sensitivity(table, outputs=("contact_force_increment_N",), n_networks=2,
                    iterations=(2, 2), calibrate=False, precision=args.precision)
    w, _ = _since(t0)
    print(f"numba kernels ready (compile or cache load): {w:.1f} s")

    for label, calibrate in (("six outputs", False), ("one output + the five calibration ensembles", True)):
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        t0 = _clock()
        outputs = None if not calibrate else ("contact_force_increment_N",)
        ann = ann_sensitivity(table, outputs=outputs, n_networks=n_net, iterations=iters, seed=0,
                              progress=not args.quick, n_threads=args.threads, calibrate=calibrate,
                              precision=args.precision)
        w, c = _since(t0)
        nets = ann.networks
        n_trained = len(nets) * (6 if calibrate else 1)  # one output and 5 calibration ensembles
        epochs = int(nets["iterations"].sum()) * (6 if calibrate else 1)
        print(f"ANN {label} ({source}, {args.precision}): {n_trained} networks, {iters[0]}-"
              f"{iters[1]} iterations (~{epochs:.3g} network-epochs): wall {w:.1f} s, CPU {c:.1f} s "
              f"(two idle cores: ~{c / 2:.0f} s; the run got {c / max(w, 1e-9):.2f} cores), "
              f"{1e6 * c / max(epochs, 1):.2f} us CPU per network-epoch; load average at start "
              f"{load:.1f}, at end {os.getloadavg()[0]:.1f}; admissible {100 * ann.share_kept:.0f} %")
        if not calibrate and not args.quick and iters == (100_000, 200_000) and n_net == 60:
            print(f"  target <= 60 s wall: {'met' if w <= 60 else 'NOT met'} (wall), "
                  f"{'met' if c / 2 <= 60 else 'NOT met'} (CPU / 2)")

    t0 = _clock()
    fac = factorial_sobol(table, n_bootstrap=1000, seed=0)
    w, c = _since(t0)
    print(f"factorial Sobol (exact, 1000 bootstrap replicates): wall {w:.2f} s")
    del fac

    t0 = _clock()
    res = sobol_on_simulator(_stand_in_model, paper_input_bounds(), n_base=n_base, seed=0)
    w, c = _since(t0)
    n_runs = int(res.summary["n_runs"].iloc[0])
    print(f"Sobol on a stand-in model, {n_base} base samples ({n_runs} runs): wall {w:.2f} s "
          f"(design + bookkeeping + SALib analysis of six outputs)")

    if args.simulator:
        import tempfile

        from railviz.sensitivity import simulator_sobol

        t0 = _clock()
        with tempfile.TemporaryDirectory() as folder:  # the runs as a study, thrown away after
            res = simulator_sobol(folder, n_base, seed=0, n_jobs=args.jobs, progress=True)
        w, c = _since(t0)
        n_runs = int(res.summary["n_runs"].iloc[0])
        print(f"Sobol on the simulator, {n_base} base samples ({n_runs} runs): wall {w:.1f} s, "
              f"{1e3 * w / n_runs:.1f} ms per run")
        if n_base == 512:
            print(f"  target < 600 s wall: {'met' if w < 600 else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
