"""Cost of one Newton step against dofs, per linear solver and rank count (issue 10, item 4).

The linear Scordelis–Lo roof (`validation.elastic.scordelis_problem`, P2 C0-IP, plain
membrane: the forms of the validation case) on n × n cells per quarter, one Newton step
(SNES ksponly). For every size, solver and rank count of the plan: the wall time of the
residual assembly, the Jacobian assembly, the factorisation (or preconditioner set-up) and
the solve, each once more after the timed SNES step (so they are warm); the peak resident
memory of the process (summed over ranks; a maximum over its whole life, so it only grows
within one run); MUMPS' own factor memory (INFOG(22), MB, charted); the answer −u_z at the
mid free edge (the solvers must agree). Solvers:

* ``mumps``: MUMPS LU (the default of nonlinear problems).
* ``mumps-ldlt``: MUMPS' symmetric LDLᵀ (the default of ``linear=True`` since stop 33).
* ``mumps-blr``: MUMPS LU with block low-rank compression (ICNTL(35) = 1, CNTL(7) = 1e-8)
  as the preconditioner of GMRES to rtol 1e-10: an approximate factorisation, corrected by
  Krylov iterations.

Writes ``benchmarks/results/scaling.csv`` (rows of earlier runs with other rank counts are
kept) and ``scaling.png`` (time per step and memory against dofs, log–log, with the fitted
growth exponent of each curve; the 2-rank speed-up at the largest common size).

    .venv/bin/python benchmarks/scaling.py [--sizes 16 32 64] [--solvers mumps mumps-blr]
    mpirun -n 2 .venv/bin/python benchmarks/scaling.py --sizes 132
"""

import argparse
import csv
import os
import pathlib
import resource
import time

import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import io, solvers
from fenics_active.validation import elastic

OUT = pathlib.Path(__file__).parent / "results"
SOLVERS = {
    "mumps": {"pc_type": "lu"},
    "mumps-ldlt": {"pc_type": "cholesky"},
    "mumps-blr": {
        "pc_type": "lu",
        "ksp_type": "gmres",
        "ksp_rtol": 1e-10,
        "mat_mumps_icntl_35": 1,
        "mat_mumps_cntl_7": 1e-8,
    },
}
FIELDS = (
    "solver",
    "ranks",
    "n",
    "dofs",
    "cells",
    "step_s",
    "residual_s",
    "jacobian_s",
    "factor_s",
    "solve_s",
    "krylov_its",
    "peak_rss_mb",
    "factor_mb",
    "value",
    "load_1min",
)


def _timed(f):
    t0 = time.perf_counter()
    f()
    return time.perf_counter() - t0


def measure(n, solver):
    """One row: the step of `scordelis_problem(n)` with ``solver`` and its pieces."""
    comm = MPI.COMM_WORLD
    problem = elastic.scordelis_problem(n, options=SOLVERS[solver], membrane="plain")
    problem.set_load_factor(1.0)
    report = problem.solve()
    if not report.converged:
        raise RuntimeError(f"{solver} n={n}: {report.line()}")
    value = -problem.evaluate(elastic.SCORDELIS_PROBE)[2]
    s = problem.solver
    x = s.b.duplicate()
    x.array[:] = problem.u.x.petsc_vec.array_r
    comm.barrier()
    residual = _timed(lambda: s._residual(s.snes, x, s.b))
    jacobian = _timed(lambda: s._jacobian(s.snes, x, s.A, s.A))
    ksp = s.snes.getKSP()
    ksp.setOperators(s.A)
    y = s.b.duplicate()
    factor = _timed(ksp.setUp)
    solve = _timed(lambda: ksp.solve(s.b, y))
    factor_mb = 0.0
    if ksp.getPC().getFactorSolverType() == "mumps":
        factor_mb = float(ksp.getPC().getFactorMatrix().getMumpsInfog(22))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    cells = problem.mesh.topology.index_map(2).size_global
    row = {
        "solver": solver,
        "ranks": comm.size,
        "n": n,
        "dofs": report.dofs,
        "cells": cells,
        "step_s": comm.allreduce(report.wall_s, op=MPI.MAX),
        "residual_s": comm.allreduce(residual, op=MPI.MAX),
        "jacobian_s": comm.allreduce(jacobian, op=MPI.MAX),
        "factor_s": comm.allreduce(factor, op=MPI.MAX),
        "solve_s": comm.allreduce(solve, op=MPI.MAX),
        "krylov_its": ksp.getIterationNumber(),
        "peak_rss_mb": comm.allreduce(rss, op=MPI.SUM),
        "factor_mb": factor_mb,
        "value": value,
        "load_1min": os.getloadavg()[0],
    }
    # each size is on a new mesh, whose dropped objects no later solve releases: close
    for obj in (x, y):
        obj.destroy()
    problem.close()
    return row


def read_rows():
    path = OUT / "scaling.csv"
    if not path.exists():
        return []
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("ranks", "n", "dofs", "cells", "krylov_its"):
            r[k] = int(r[k])
        for k in FIELDS:
            if k not in ("solver", "ranks", "n", "dofs", "cells", "krylov_its"):
                r[k] = float(r[k])
    return rows


def exponent(rows, key):
    """The least-squares slope of log(key) against log(dofs) over the rows with ≥ 1e4 dofs
    (below that fixed costs dominate); NaN with fewer than two."""
    big = [r for r in rows if r["dofs"] >= 1e4]
    if len(big) < 2:
        return float("nan")
    return float(np.polyfit(np.log([r["dofs"] for r in big]), np.log([r[key] for r in big]), 1)[0])


def _slope(rows, key):
    value = exponent(rows, key)
    return "" if np.isnan(value) else f", slope {value:.2f}"


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(11, 4.2))
    for solver, ranks in sorted({(r["solver"], r["ranks"]) for r in rows}):
        sel = sorted(
            (r for r in rows if (r["solver"], r["ranks"]) == (solver, ranks)),
            key=lambda r: r["dofs"],
        )
        dofs = [r["dofs"] for r in sel]
        label = f"{solver}, {ranks} rank(s)"
        style = "o-" if ranks == 1 else "s"
        ax_t.loglog(
            dofs, [r["step_s"] for r in sel], style, label=f"{label}: step{_slope(sel, 'step_s')}"
        )
        if ranks == 1:
            for key, mark in (("jacobian_s", ":"), ("factor_s", "-.")):
                ax_t.loglog(
                    dofs,
                    [r[key] for r in sel],
                    mark,
                    label=f"{label}: {key[:-2]}{_slope(sel, key)}",
                )
        ax_m.loglog(
            dofs, [r["factor_mb"] for r in sel], style, label=f"{label}{_slope(sel, 'factor_mb')}"
        )
    loads = [r["load_1min"] for r in rows]
    ax_t.set_title(
        f"Scordelis–Lo P2, one Newton step (1-min load {min(loads):.1f}–{max(loads):.1f})",
        fontsize=9,
    )
    ax_m.set_title("MUMPS factor memory, INFOG(22) (all ranks)", fontsize=9)
    for ax, label in ((ax_t, "wall time [s]"), (ax_m, "MB")):
        ax.set_xlabel("dofs")
        ax.set_ylabel(label)
        ax.grid(True, which="both", lw=0.3)
        ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(OUT / "scaling.png", dpi=120)


def save(row, comm):
    """Merge ``row`` into scaling.csv (replacing the same solver, ranks and size) and
    redraw the chart."""
    key = (row["solver"], row["ranks"], row["n"])
    rows = [r for r in read_rows() if (r["solver"], r["ranks"], r["n"]) != key] + [row]
    io.write_csv(OUT / "scaling.csv", [{k: r[k] for k in FIELDS} for r in rows], comm)
    if comm.rank == 0:
        plot(rows)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--sizes", nargs="+", type=int, default=[16, 32, 64, 128, 181, 256])
    parser.add_argument("--solvers", nargs="+", choices=list(SOLVERS), default=list(SOLVERS))
    parser.add_argument("--replot", action="store_true")
    args, _ = parser.parse_known_args()
    if args.replot:
        return plot(read_rows())
    comm = MPI.COMM_WORLD
    say = solvers.root_print(comm)
    for solver in args.solvers:
        for n in args.sizes:
            row = measure(n, solver)
            say(
                "  ".join(
                    f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()
                )
            )
            save(row, comm)  # after every row: a long run that is stopped keeps what it measured
    PETSc.Sys.Print("wrote benchmarks/results/scaling.{csv,png}")


if __name__ == "__main__":
    main()
