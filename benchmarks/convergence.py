"""Accuracy against cost for the rollup-moment (E1) and Scordelis–Lo (L1) cases.

Runs each case of the validation registry on a sequence of meshes and writes, into
``benchmarks/results/``: ``convergence.csv`` (case, mesh, h, dofs, ranks, SNES iterations,
wall time including JIT, error, status, the machine's 1-minute load) and
``convergence.png`` (error against wall time and against mesh size, with fitted rates).
A run that fails (for example a continuation that cannot reach m = 1) is written with its
status, not dropped.

    mpirun -n 2 .venv/bin/python benchmarks/convergence.py [--quick]
"""

import argparse
import os
import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import io, solvers
from fenics_active.validation import elastic

OUT = pathlib.Path(__file__).parent / "results"


def rollup(nx):
    """Largest tip error over m = 1/4 ... 1, relative to L."""
    tips, stats = elastic.rollup_tips(nx)
    err = max(np.linalg.norm(u - elastic.rollup_exact(m)) for m, u in tips.items())
    return elastic.ROLLUP["L"] / nx, stats, err / elastic.ROLLUP["L"]


def scordelis(n):
    w, stats = elastic.scordelis_displacement(n)
    return 25.0 / n, stats, abs(w - 0.3024) / 0.3024


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args, _ = parser.parse_known_args()
    comm = MPI.COMM_WORLD
    say = solvers.root_print(comm)
    plans = {
        "rollup-moment": (rollup, [48, 96] if args.quick else [24, 48, 96, 192]),
        "scordelis-lo": (scordelis, [8, 16] if args.quick else [4, 8, 16, 32, 48]),
    }
    rows = []
    for case, (run, sizes) in plans.items():
        for n in sizes:
            t0 = time.perf_counter()
            try:
                h, stats, err = run(n)
                dofs, its, status = stats.dofs, stats.iterations, "ok"
            except solvers.ContinuationError as e:
                h, dofs, its, err, status = np.nan, 0, 0, np.nan, f"failed: {e}"
            row = {
                "case": case,
                "mesh": n,
                "h": h,
                "dofs": dofs,
                "ranks": comm.size,
                "snes_iterations": its,
                "wall_s": time.perf_counter() - t0,
                "error": err,
                "status": status,
                "load_1min": os.getloadavg()[0],
            }
            say("  ".join(f"{k}={v}" for k, v in row.items()))
            rows.append(row)
    io.write_csv(OUT / "convergence.csv", rows, comm)
    if comm.rank == 0:
        plot(rows)


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for case in dict.fromkeys(r["case"] for r in rows):
        ok = [r for r in rows if r["case"] == case and r["status"] == "ok"]
        h = np.array([r["h"] for r in ok])
        e = np.array([r["error"] for r in ok])
        w = np.array([r["wall_s"] for r in ok])
        rate = np.polyfit(np.log(h), np.log(e), 1)[0] if len(ok) > 1 else np.nan
        failed = len([r for r in rows if r["case"] == case]) - len(ok)
        note = f", {failed} run(s) failed" if failed else ""
        a1.loglog(w, e, "o-", label=f"{case}{note}")
        a2.loglog(h, e, "o-", label=f"{case}: rate {rate:.2f}")
    a1.set_xlabel(f"wall time per run [s] (incl. JIT, {rows[0]['ranks']} rank(s))")
    a2.set_xlabel("mesh size h")
    for a in (a1, a2):
        a.set_ylabel("relative error")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle("fenics_active: P2 C0 interior penalty, accuracy against cost")
    fig.tight_layout()
    fig.savefig(OUT / "convergence.png", dpi=120)


if __name__ == "__main__":
    main()
