"""Accuracy against cost for the rollup-moment (E1) and Scordelis–Lo (L1) cases.

Runs each case on a sequence of meshes and writes, into ``benchmarks/results/``:
``convergence.csv`` (case, mesh, h, dofs, ranks, SNES iterations, wall time, error, status)
and ``convergence.png`` (error against wall time, and against mesh size, with the fitted
rates). A run that fails (for example a continuation that cannot reach m = 1) is written
with its status, not dropped.

    mpirun -n 2 .venv/bin/python benchmarks/convergence.py [--quick]
"""

import argparse
import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import io, solvers
from fenics_active.boundary import Clamped, SimplySupported, Symmetry
from fenics_active.laws import HookeanShell
from fenics_active.loads import LineMoment, SurfaceForce
from fenics_active.problem import ShellProblem
from geometries import flat
from geometries.curved import cylinder_sector

OUT = pathlib.Path(__file__).parent / "results"


def rollup(nx):
    L, b, t, E = 12.0, 1.0, 0.1, 1.2e6
    M_max = 2 * np.pi * (E * t**3 / 12) / L
    surface = flat.rectangle(L, b, nx, 2, order=1)
    problem = ShellProblem(
        surface,
        [HookeanShell.koiter(E, 0.0, t)],
        boundary=[Clamped(flat.LEFT)],
        loads=[LineMoment(flat.RIGHT, -M_max)],
        quadrature_degree=4,
    )
    errors = []

    def check(m, _):
        u = problem.evaluate((L, b / 2, 0.0))
        a = 2 * np.pi * m
        exact = np.array([L * (np.sin(a) / a - 1), 0.0, L * (1 - np.cos(a)) / a])
        errors.append(np.linalg.norm(u - exact) / L)

    cont = problem.continuation(control=solvers.StepControl(initial=0.05, maximum=0.1))
    history = cont.run([0.25, 0.5, 0.75, 1.0], on_target=check)
    return L / nx, problem.solver.dofs, solvers.total_iterations(history), max(errors)


def scordelis(n):
    R, t, E = 25.0, 0.25, 4.32e8
    surface = cylinder_sector(R, 25.0, (0.0, np.deg2rad(40.0)), n, n, order=2)
    boundary = [
        Symmetry(flat.LEFT, 0),
        Symmetry(flat.BOTTOM, 1),
        SimplySupported(flat.TOP, components=(0, 2)),
    ]
    problem = ShellProblem(
        surface,
        [HookeanShell.koiter(E, 0.0, t)],
        boundary=boundary,
        loads=[SurfaceForce((0.0, 0.0, -90.0))],
        quadrature_degree=4,
    )
    lam = 1e-6  # the reference is linear: solve at a small load factor and scale back
    history = problem.continuation(control=solvers.StepControl(initial=lam)).run([lam])
    phi = np.deg2rad(40.0)
    w = -problem.evaluate((R * np.sin(phi), 0.0, R * np.cos(phi)))[2] / lam
    return (
        25.0 / n,
        problem.solver.dofs,
        solvers.total_iterations(history),
        abs(w - 0.3024) / 0.3024,
    )


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    args, _ = parser.parse_known_args()
    comm = MPI.COMM_WORLD
    say = solvers.root_print(comm)
    plans = {
        "rollup-moment": (rollup, [48, 96] if args.quick else [24, 48, 96, 192]),
        "scordelis-lo": (scordelis, [4, 8] if args.quick else [4, 8, 16, 32]),
    }
    rows = []
    for case, (run, meshes) in plans.items():
        for n in meshes:
            t0 = time.perf_counter()
            try:
                h, dofs, its, err = run(n)
                status = "ok"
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
        a1.loglog(w, e, "o-", label=case)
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
