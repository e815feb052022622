"""Locking and thin-limit map: the pinched ring (plane strain) over R/t = 10 … 10⁴, and the
pinched cylinder with rigid diaphragms (R/t = 100) against dofs.

For every method (C0 interior penalty with full or reduced membrane quadrature or with the
membrane strain interpolated into Regge, `fenics_active.regge`; the linear
HHJ shell of `fenics_active.hhj` with and without Regge interpolation of the membrane
strain), degree and mesh of the plan, the crown deflection of
`validation.elastic.pinched_ring` against its exact value (Castigliano,
docs/derivations/pinched_ring.py). Writes ``benchmarks/results/locking.csv`` (method,
degree, cells, R/t, dofs, ranks, SNES iterations (1 for the linear HHJ solve), wall time,
error, machine load) and ``locking.png`` (error against R/t, one
panel per degree, and error against dofs at the thinnest ring). The load scales with t³,
so the deflection is ~1e-5 R at every R/t: the sweep tests the method, not the solver.
The pinched cylinder (published 1.8248e-5) adds a doubly curved, bending-dominated case on
n × n cells per octant (rows with case "pinched-cylinder").

    .venv/bin/python benchmarks/locking.py [--quick] [--methods c0ip-regge hhj-regge hhj]

``--methods`` runs only the named methods and replaces their rows in the existing CSV,
keeping the others (the C0-IP rows take long to recompute).
"""

import argparse
import os
import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import io, solvers
from fenics_active.hhj import LinearHHJShell
from fenics_active.validation import elastic

OUT = pathlib.Path(__file__).parent / "results"
SLENDERNESS = (10, 100, 1000, 10000)
METHODS = {  # name: (ShellProblem keywords as a function of the degree)
    "c0ip": lambda p: {},
    "c0ip-reduced-membrane": lambda p: {"membrane_quadrature_degree": 2 * p - 2},
    "c0ip-regge": lambda p: {"membrane": "regge"},
}
HHJ = {"hhj-regge": True, "hhj": False}  # name: Regge interpolation of the membrane strain
STYLES = {
    "c0ip": "-",
    "c0ip-reduced-membrane": "--",
    "c0ip-regge": "-",
    "hhj-regge": "-.",
    "hhj": ":",
}


def hhj_ring(slenderness, n, degree, regge):
    """`elastic.ring_scene` by `LinearHHJShell`: (crown w, exact w, SolveReport)."""
    R, E, nu = (elastic.RING[k] for k in ("R", "E", "nu"))
    scene = elastic.ring_scene(slenderness, n)
    shell = LinearHHJShell(
        scene.surface, E, nu, R / slenderness, scene.boundary, scene.loads, degree, regge
    )
    report = shell.solve()
    return -shell.evaluate(scene.probe)[2], elastic.ring_exact(slenderness, scene.load), report


def hhj_cylinder(n, degree, regge):
    """`elastic.cylinder_scene` by `LinearHHJShell`: (deflection under the load, report)."""
    c = elastic.PINCHED_CYLINDER
    scene = elastic.cylinder_scene(n)
    shell = LinearHHJShell(
        scene.surface, c["E"], c["nu"], c["t"], scene.boundary, scene.loads, degree, regge
    )
    report = shell.solve()
    return -shell.evaluate(scene.probe)[2], report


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
    parser.add_argument("--methods", nargs="+", choices=[*METHODS, *HHJ], default=None)
    args, _ = parser.parse_known_args()
    if args.replot:
        return replot()
    comm = MPI.COMM_WORLD
    say = solvers.root_print(comm)
    methods = args.methods or [*METHODS, *HHJ]
    rows = c0ip_rows(methods, args.quick, say) + hhj_rows(methods, args.quick, say)
    if args.methods:
        rows = [r for r in read_rows() if r["method"] not in methods] + rows
    io.write_csv(OUT / "locking.csv", rows, comm)
    if comm.rank == 0:
        plot(rows)


def _say_row(say, row):
    say("  ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()))


def c0ip_rows(methods, quick, say):
    """The ring and cylinder rows of the C0-IP methods among ``methods``."""
    plan = {2: (8, 16, 32), 3: (8, 16), 4: (8,)} if not quick else {2: (8,)}
    rows = []
    for method, keywords in METHODS.items():
        if method not in methods:
            continue
        for degree, meshes in plan.items():
            if method == "c0ip-reduced-membrane" and degree > 2:
                continue  # measured to delay P2's locking only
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
                    _say_row(say, row)
                    rows.append(row)
    cylinder = {2: (8, 16, 32, 48), 3: (8, 16, 24)} if not quick else {3: (16,)}
    plan = [(m, p) for m in ("c0ip", "c0ip-regge") if m in methods for p in cylinder]
    for method, degree in plan:
        for n in cylinder[degree]:
            t0 = time.perf_counter()
            w, stats = elastic.pinched_cylinder_deflection(n, degree, **METHODS[method](degree))
            ref = elastic.PINCHED_CYLINDER["w"]
            rows.append(
                _row(
                    "pinched-cylinder",
                    method,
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
            say(f"pinched-cylinder {method} P{degree} n={n}: w/ref {w / ref:.4f}")
    return rows


def hhj_rows(methods, quick, say):
    """The ring and cylinder rows of the HHJ methods among ``methods`` (one linear solve:
    snes_iterations 1)."""
    ring = {2: (8, 16), 3: (8, 16)} if not quick else {2: (8,)}
    cylinder = {2: (8, 16, 32), 3: (8, 16, 24)} if not quick else {}
    rows = []
    for method in (m for m in HHJ if m in methods):
        for degree, meshes in ring.items():
            for n in meshes:
                for slender in SLENDERNESS:
                    t0 = time.perf_counter()
                    w, exact, rep = hhj_ring(slender, n, degree, HHJ[method])
                    row = _row("thin-ring", method, degree, n, slender, rep.dofs, 1, t0, w, exact)
                    _say_row(say, row)
                    rows.append(row)
        for degree, meshes in cylinder.items():
            for n in meshes:
                t0 = time.perf_counter()
                w, rep = hhj_cylinder(n, degree, HHJ[method])
                ref = elastic.PINCHED_CYLINDER["w"]
                row = _row("pinched-cylinder", method, degree, n, 100, rep.dofs, 1, t0, w, ref)
                _say_row(say, row)
                rows.append(row)
    return rows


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
    for ax, p in zip(axes, degrees, strict=False):
        for method in STYLES:
            for n in sorted({r["cells"] for r in rows if r["degree"] == p}):
                sel = [r for r in rows if (r["method"], r["degree"], r["cells"]) == (method, p, n)]
                _curve(ax, sel, "slenderness", "o" + STYLES[method], f"{method}, {n} cells")
        ax.axhline(1e-3, color="k", lw=0.8, ls=":")
        ax.set_title(f"P{p}: crown deflection error")
        ax.set_xlabel("R/t")
        ax.set_ylabel("|w − w_exact| / w_exact")
    ax = axes[-1]
    for method in STYLES:
        for p in sorted({r["degree"] for r in cylinder}):
            sel = sorted(
                (r for r in cylinder if (r["method"], r["degree"]) == (method, p)),
                key=lambda r: r["dofs"],
            )
            _curve(ax, sel, "dofs", "o" + STYLES[method], f"{method}, P{p}")
    ax.axhline(1e-2, color="k", lw=0.8, ls=":")
    ax.set_title("pinched cylinder (R/t = 100): error against dofs")
    ax.set_xlabel("dofs")
    ax = axes[-2]
    thin = max(SLENDERNESS)
    for method in STYLES:
        for p in degrees:
            sel = sorted(
                (
                    r
                    for r in rows
                    if (r["method"], r["degree"], r["slenderness"]) == (method, p, thin)
                ),
                key=lambda r: r["dofs"],
            )
            _curve(ax, sel, "dofs", "o" + STYLES[method], f"{method}, P{p}")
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


def read_rows():
    """The rows of locking.csv."""
    import csv

    with open(OUT / "locking.csv") as f:
        return [
            {
                k: v if k in ("case", "method") else int(v) if k in INTS else float(v)
                for k, v in r.items()
            }
            for r in csv.DictReader(f)
        ]


def replot():
    """Redraw locking.png from locking.csv (python benchmarks/locking.py --replot)."""
    plot(read_rows())


if __name__ == "__main__":
    main()
