"""What the shell forms cost: compilation and run time per cell (issue 10, "profile first").

For every scene of the plan, in a child process whose JIT cache is empty
(``XDG_CACHE_HOME`` in a temporary directory), and serial:

- ``cold_s``: building the problem, which generates (FFCx) and compiles (gcc, flags
  ``FENICS_ACTIVE_CFLAGS``, default the package's, `compat.JIT_OPTIONS`) its residual
  and Jacobian;
- ``ffcx_s``: FFCx's code generation alone for the same two forms; ``gcc_s`` = cold − ffcx
  − the rest of the set-up (measured warm), the C compiler's share;
- the size of the generated C of the Jacobian per integral type and of the residual, and
  the arithmetic operations one call of each Jacobian kernel executes (counted in the
  generated source, loops multiplied out); ``flops_per_cell`` adds the facet kernels'
  share (interior facets per cell × the facet kernel);
- ``warm_s``: building the problem again in a new process with the cache filled;
- ``jacobian_us_per_cell``, ``residual_us_per_cell``: the median of five assemblies
  divided by the cells (interior-facet and boundary terms included), and the rate in
  GFlop/s the cell kernel's count implies.

Adds its rows to ``benchmarks/results/cost.csv`` (``--fresh``: starts it again) and draws
``cost.png`` from all of them, with the machine's load.

    .venv/bin/python benchmarks/cost.py [--scenes koiter-p2 ...] [--cflags "-O2 -g0"]
"""

import argparse
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile
import time

import numpy as np

OUT = pathlib.Path(__file__).parent / "results"


def scene(name):
    """(problem, description) of a scene: the problems of the validation cases."""
    import dolfinx

    from fenics_active.boundary import Clamped, Symmetry
    from fenics_active.laws import ActiveSurface, HookeanShell
    from fenics_active.loads import LineMoment
    from fenics_active.validation import elastic, snapthrough, viscous
    from geometries import flat

    if name in ("koiter-p2", "koiter-p3"):
        degree = int(name[-1])
        load = LineMoment(flat.RIGHT, -1.0)
        return elastic._cantilever(12.0, 1.0, 0.1, 1.2e6, 48, load, degree), "roll-up strip"
    if name in ("koiter-hhj-p2", "koiter-hhj-p3"):
        degree = int(name[-1])
        load = LineMoment(flat.RIGHT, -1.0)
        problem = elastic._cantilever(12.0, 1.0, 0.1, 1.2e6, 48, load, degree, bending="hhj")
        return problem, "roll-up strip, HHJ moments"
    if name in ("koiter-active-p2", "koiter-active-hhj-p2"):
        surface = flat.rectangle(10.0, 1.0, 96, 1, order=1)
        amplitude = dolfinx.fem.Constant(surface.mesh, 0.0)
        laws = [
            HookeanShell.koiter(1e4, 0.3, 0.1),
            ActiveSurface(amplitude * elastic._band(surface.mesh, 4.0, 2.0), zeta_c=1.0),
        ]
        boundary = [Clamped(flat.LEFT), Symmetry(flat.BOTTOM, 1), Symmetry(flat.TOP, 1)]
        from fenics_active.problem import shell

        bending = "hhj" if "hhj" in name else "c0ip"
        problem = shell(
            surface,
            laws,
            boundary=boundary,
            degree=2,
            quadrature_degree=4,
            membrane="plain",
            bending=bending,
        )
        return problem, "active hinge" + (", HHJ moments" if bending == "hhj" else "")
    if name == "koiter-arch-p2":
        return snapthrough.arch_problem(64)[0], "shallow arch, dead load"
    if name == "viscous-helfrich-p2":
        flow, _ = viscous.vesicle(0.5, t_end=0.0)
        return flow.problem, "vesicle: viscous + Helfrich + volume, ALE"
    raise KeyError(f"unknown scene {name!r}")


PLAN = (
    "koiter-p2",
    "koiter-active-p2",
    "viscous-helfrich-p2",
    "koiter-p3",
    "koiter-hhj-p2",
    "koiter-hhj-p3",
    "koiter-active-hhj-p2",
)


def flops(code: str, kernel: str) -> int:
    """Arithmetic operations executed by one call of the C function ``kernel`` in the
    generated ``code``: binary and compound + - * / outside array indices and the calls of
    sqrt, pow and fabs, with every ``for (...; i < N; ...)`` loop multiplied out (FFCx's
    bounds are literals). An upper bound: gcc may still fold some of them."""
    start = code.index(kernel)
    body = code[code.index("{", start) :]
    total, stack, depth, loops = 0, [1], 0, []
    for line in body.splitlines():
        loop = re.search(r"for \(int \w+ = 0; \w+ < (\d+); \+\+\w+\)", line)
        if loop:
            loops.append((depth, int(loop.group(1))))
            stack.append(stack[-1] * int(loop.group(1)))
        arithmetic = re.sub(r"\[[^\]]*\]", "", line)  # not the integer index arithmetic
        ops = len(re.findall(r" [-+*/]=? ", arithmetic))
        ops += len(re.findall(r"\b(sqrt|pow|fabs)\(", arithmetic))
        total += ops * stack[-1]
        depth += line.count("{") - line.count("}")
        while loops and depth <= loops[-1][0] and "}" in line:
            loops.pop()
            stack.pop()
        if depth <= 0:
            break
    return total


def _measure(name, cold):
    """Run in the child: build, time, assemble. Prints one JSON line."""
    import dolfinx
    import ffcx.compiler
    import ffcx.options
    import ufl

    from fenics_active import compat

    t0 = time.perf_counter()
    problem, what = scene(name)
    build_s = time.perf_counter() - t0
    u = problem.solver.u  # the unknowns: u, or (u, σ) of the HHJ shell
    J = ufl.derivative(problem.residual, u, ufl.TrialFunction(u.function_space))
    options = ffcx.options.get_options()
    ffcx_s, sizes, counts = 0.0, {}, {}
    for itype in ("cell", "interior_facet", "exterior_facet"):
        part = ufl.Form(J.integrals_by_type(itype))
        if part.empty():
            continue
        t1 = time.perf_counter()
        with compat.summed_contraction():
            source = _source(ffcx.compiler.compile_ufl_objects([part], options=options))
        ffcx_s += time.perf_counter() - t1
        sizes[itype] = len(source)
        kernels = re.findall(r"void (tabulate_tensor_integral_\w+)\(", source)
        counts[itype] = sum(flops(source, k) for k in kernels)
    t1 = time.perf_counter()
    with compat.summed_contraction():
        residual = ffcx.compiler.compile_ufl_objects([problem.residual], options=options)
    residual_source = _source(residual)
    ffcx_s += time.perf_counter() - t1
    mesh = problem.mesh
    cells = mesh.topology.index_map(mesh.topology.dim).size_local
    solver = problem.solver
    times = {"jacobian": [], "residual": []}
    for _ in range(5):
        t = time.perf_counter()
        solver.A.zeroEntries()
        compat.assemble_matrix(solver.A, solver.J, solver.bcs)
        solver.A.assemble()
        times["jacobian"].append(time.perf_counter() - t)
        t = time.perf_counter()
        with solver.b.localForm() as local:
            local.set(0.0)
        compat.assemble_vector(solver.b, solver.F)
        times["residual"].append(time.perf_counter() - t)
    jac_us = 1e6 * float(np.median(times["jacobian"])) / cells
    mesh.topology.create_connectivity(1, 2)
    facets = mesh.topology.connectivity(1, 2)
    interior = sum(len(facets.links(f)) == 2 for f in range(facets.num_nodes))
    boundary = facets.num_nodes - interior
    cell_flops = (
        counts.get("cell", 0)
        + interior / cells * counts.get("interior_facet", 0)
        + boundary / cells * counts.get("exterior_facet", 0)
    )
    row = {
        "scene": name,
        "what": what,
        "cold": cold,
        "build_s": build_s,
        "ffcx_s": ffcx_s,
        "jacobian_c_chars_cell": sizes.get("cell", 0),
        "jacobian_c_chars_interior_facet": sizes.get("interior_facet", 0),
        "jacobian_c_chars_exterior_facet": sizes.get("exterior_facet", 0),
        "residual_c_chars": len(residual_source),
        "jacobian_flops_cell_kernel": counts.get("cell", 0),
        "jacobian_flops_interior_facet_kernel": counts.get("interior_facet", 0),
        "flops_per_cell": cell_flops,
        "cells": cells,
        "dofs": solver.dofs,
        "jacobian_us_per_cell": jac_us,
        "residual_us_per_cell": 1e6 * float(np.median(times["residual"])) / cells,
        "gflops": cell_flops / (jac_us * 1e3) if jac_us > 0 else float("nan"),
        "cflags": " ".join(compat.JIT_OPTIONS["cffi_extra_compile_args"]),
        "dolfinx": dolfinx.__version__,
    }
    print("COST " + json.dumps(row), flush=True)


def _source(code) -> str:
    """The C source of FFCx's (header, source) pair."""
    return code[1] if isinstance(code, tuple) else "\n".join(code)


def _child(name, cache, cold, cflags):
    env = {**os.environ, "XDG_CACHE_HOME": cache, "OMP_NUM_THREADS": "1"}
    if cflags:
        env["FENICS_ACTIVE_CFLAGS"] = cflags
    cmd = [sys.executable, __file__, "--child", name, "--cold" if cold else "--warm"]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    rows = [json.loads(line[5:]) for line in out.stdout.splitlines() if line.startswith("COST ")]
    if not rows:
        raise RuntimeError(f"scene {name} failed:\n{out.stderr[-3000:]}")
    return rows[0]


def run(names, cflags):
    rows = []
    for name in names:
        with tempfile.TemporaryDirectory(prefix="fa-cost-") as cache:
            load = os.getloadavg()[0]
            cold = _child(name, cache, True, cflags)
            warm = _child(name, cache, False, cflags)
        row = {
            **cold,
            "cold_s": cold["build_s"],
            "warm_s": warm["build_s"],
            "gcc_s": cold["build_s"] - warm["build_s"] - cold["ffcx_s"],
            "jacobian_us_per_cell": warm["jacobian_us_per_cell"],
            "residual_us_per_cell": warm["residual_us_per_cell"],
            "gflops": warm["gflops"],
            "load_1min": load,
        }
        for key in ("cold", "build_s"):
            row.pop(key)
        print(
            f"{name}: cold {row['cold_s']:.0f} s (FFCx {row['ffcx_s']:.0f} s, gcc "
            f"{row['gcc_s']:.0f} s), warm {row['warm_s']:.1f} s, "
            f"Jacobian C {_chars(row) / 1e6:.1f} MB, "
            f"Jacobian {row['jacobian_us_per_cell']:.0f} µs/cell "
            f"({row['flops_per_cell'] / 1e6:.2f} MFlop/cell, {row['gflops']:.2f} GFlop/s), "
            f"residual {row['residual_us_per_cell']:.0f} µs/cell, load {load:.1f}",
            flush=True,
        )
        rows.append(row)
    return rows


def _chars(row) -> float:
    return sum(row[f"jacobian_c_chars_{t}"] for t in ("cell", "interior_facet", "exterior_facet"))


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = [f"{r['scene']}\n{r['cflags']}" for r in rows]
    y = np.arange(len(rows))
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 0.8 * len(rows) + 2.5), sharey=True)
    left = np.zeros(len(rows))
    for key, label in (("ffcx_s", "FFCx"), ("gcc_s", "gcc"), ("warm_s", "warm load")):
        values = np.array([max(r[key], 0.0) for r in rows])
        a.barh(y, values, left=left, label=label)
        left += values
    a.set_xlabel("building the problem from a cold cache [s]")
    a.set_yticks(y, names)
    a.legend()
    for key, label in (("jacobian_us_per_cell", "Jacobian"), ("residual_us_per_cell", "residual")):
        b.barh(y + (0.2 if key[0] == "r" else -0.2), [r[key] for r in rows], 0.4, label=label)
    b.axvline(50, color="k", ls="--", lw=1, label="issue 10 goal (Jacobian)")
    b.set_xscale("log")
    b.set_xlabel("assembly per cell, serial [µs]")
    b.legend()
    load = np.mean([r["load_1min"] for r in rows])
    fig.suptitle(f"fenics_active form cost (mean load {load:.1f} on {os.cpu_count()} cores)")
    fig.tight_layout()
    fig.savefig(OUT / "cost.png", dpi=110)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenes", nargs="*", default=list(PLAN))
    parser.add_argument("--cflags", default=None, help="e.g. '-O2 -g0' (default: the package's)")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)
    parser.add_argument("--cold", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--warm", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--fresh", action="store_true", help="replace the CSV's earlier rows")
    parser.add_argument("--replot", action="store_true", help="only redraw the PNG")
    args = parser.parse_args()
    if args.child:
        return _measure(args.child, args.cold)
    import csv

    path = OUT / "cost.csv"
    keep = not args.fresh and path.exists()
    old = list(csv.DictReader(path.open())) if keep else []
    rows = [{k: _number(v) for k, v in r.items()} for r in old]
    if not args.replot:
        rows += run(args.scenes, args.cflags)
        with path.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(rows[-1]))
            writer.writeheader()
            writer.writerows(rows)
    plot(rows)


def _number(value):
    try:
        return float(value)
    except ValueError:
        return value


if __name__ == "__main__":
    main()
