"""Locking and thin-limit map: the pinched ring (plane strain) over R/t = 10 … 10⁴, and the
pinched cylinder with rigid diaphragms (R/t = 100) against dofs.

For every method (C0 interior penalty with full or reduced membrane quadrature), degree and
mesh of the plan, the crown deflection of `validation.elastic.pinched_ring` against its
exact value (Castigliano, docs/derivations/pinched_ring.py). Writes
``benchmarks/results/locking.csv`` (method, degree, cells, R/t, dofs, ranks, SNES
iterations, wall time, error, machine load) and ``locking.png`` (error against R/t, one
panel per degree, and error against dofs at the thinnest ring). The load scales with t³,
so the deflection is ~1e-5 R at every R/t: the sweep tests the method, not the solver.
The pinched cylinder (published 1.8248e-5) adds a doubly curved, bending-dominated case on
n × n cells per octant (rows with case "pinched-cylinder").

    .venv/bin/python benchmarks/locking.py [--quick]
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
SLENDERNESS = (10, 100, 1000, 10000)
METHODS = {  # name: (ShellProblem keywords as a function of the degree)
    "c0ip": lambda p: {},
    "c0ip-reduced-membrane": lambda p: {"membrane_quadrature_degree": 2 * p - 2},
}


def _row(case, method, degree, n, slender, dofs, iterations, t0, value, exact):
    return {
        "case": case,
        "method": method,
        "degree": degree,
        "cells": n,
        "slenderness": slender,
        "dofs": dofs,
        "ranks": MPI.COMM_WORLD.size,
        "snes_iterations": iterations,
        "wall_s": time.perf_counter() - t0,
        "w_over_exact": value / exact,
        "error": abs(value - exact) / exact,
        "load_1min": os.getloadavg()[0],
    }


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--replot", action="store_true", help="only redraw the PNG")
    args, _ = parser.parse_known_args()
    if args.replot:
        return replot()
    comm = MPI.COMM_WORLD
    say = solvers.root_print(comm)
    plan = {2: (8, 16, 32), 3: (8, 16), 4: (8,)} if not args.quick else {2: (8,)}
    rows = []
    for method, keywords in METHODS.items():
        for degree, meshes in plan.items():
            if method != "c0ip" and degree > 2:
                continue  # P3 and P4 do not lock here: the remedy is measured on P2 only
            for n in meshes:
                for slender in SLENDERNESS:
                    t0 = time.perf_counter()
                    w, exact, rep = elastic.pinched_ring(slender, n, degree, **keywords(degree))
                    row = _row(
                        "thin-ring",
                        method,
                        degree,
                        n,
                        slender,
                        rep.dofs,
                        rep.iterations,
                        t0,
                        w,
                        exact,
                    )
                    say(
                        "  ".join(
                            f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                            for k, v in row.items()
                        )
                    )
                    rows.append(row)
    cylinder = {2: (8, 16, 32, 48), 3: (8, 16, 24)} if not args.quick else {3: (16,)}
    for degree, meshes in cylinder.items():
        for n in meshes:
            t0 = time.perf_counter()
            w, stats = elastic.pinched_cylinder_deflection(n, degree)
            ref = elastic.PINCHED_CYLINDER["w"]
            rows.append(
                _row(
                    "pinched-cylinder",
                    "c0ip",
                    degree,
                    n,
                    100,
                    stats.dofs,
                    stats.iterations,
                    t0,
                    w,
                    ref,
                )
            )
            say(f"pinched-cylinder P{degree} n={n}: w/ref = {w / ref:.4f}, dofs {stats.dofs}")
    io.write_csv(OUT / "locking.csv", rows, comm)
    if comm.rank == 0:
        plot(rows)


def _curve(ax, rows, x, style, label):
    """Error against the column ``x`` of ``rows`` (nothing for an empty selection)."""
    if rows:
        ax.loglog([r[x] for r in rows], [r["error"] for r in rows], style, label=label)


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cylinder = [r for r in rows if r["case"] == "pinched-cylinder"]
    rows = [r for r in rows if r["case"] == "thin-ring"]
    degrees = sorted({r["degree"] for r in rows})
    fig, axes = plt.subplots(1, len(degrees) + 2, figsize=(4.5 * (len(degrees) + 2), 4))
    styles = {"c0ip": "-", "c0ip-reduced-membrane": "--"}
    for ax, p in zip(axes, degrees, strict=False):
        for method in METHODS:
            for n in sorted({r["cells"] for r in rows if r["degree"] == p}):
                sel = [r for r in rows if (r["method"], r["degree"], r["cells"]) == (method, p, n)]
                _curve(ax, sel, "slenderness", "o" + styles[method], f"{method}, {n} cells")
        ax.axhline(1e-3, color="k", lw=0.8, ls=":")
        ax.set_title(f"P{p}: crown deflection error")
        ax.set_xlabel("R/t")
        ax.set_ylabel("|w − w_exact| / w_exact")
    ax = axes[-1]
    for p in sorted({r["degree"] for r in cylinder}):
        sel = sorted((r for r in cylinder if r["degree"] == p), key=lambda r: r["dofs"])
        ax.loglog([r["dofs"] for r in sel], [r["error"] for r in sel], "o-", label=f"c0ip, P{p}")
    ax.axhline(1e-2, color="k", lw=0.8, ls=":")
    ax.set_title("pinched cylinder (R/t = 100): error against dofs")
    ax.set_xlabel("dofs")
    ax = axes[-2]
    thin = max(SLENDERNESS)
    for method in METHODS:
        for p in degrees:
            sel = sorted(
                (
                    r
                    for r in rows
                    if (r["method"], r["degree"], r["slenderness"]) == (method, p, thin)
                ),
                key=lambda r: r["dofs"],
            )
            _curve(ax, sel, "dofs", "o" + styles[method], f"{method}, P{p}")
    ax.set_title(f"R/t = {thin:g}: error against dofs")
    ax.set_xlabel("dofs")
    for a in axes:
        a.set_ylabel("relative error")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    load = np.mean([r["load_1min"] for r in rows])
    fig.suptitle(
        f"Pinched ring, plane strain: where each method locks "
        f"({rows[0]['ranks']} rank(s), mean load {load:.1f} on {os.cpu_count()} cores)"
    )
    fig.tight_layout()
    fig.savefig(OUT / "locking.png", dpi=110)


INTS = ("degree", "cells", "slenderness", "dofs", "ranks", "snes_iterations")


def replot():
    """Redraw locking.png from locking.csv (python benchmarks/locking.py --replot)."""
    import csv

    with open(OUT / "locking.csv") as f:
        rows = [
            {
                k: v if k in ("case", "method") else int(v) if k in INTS else float(v)
                for k, v in r.items()
            }
            for r in csv.DictReader(f)
        ]
    plot(rows)


if __name__ == "__main__":
    main()
