"""Work–precision against the anchor code: fenics_active (C0 interior penalty Koiter shells)
and NGSolve (HHJ shells of Neunteufel & Schöberl, benchmarks/anchors/ngsolve_shells.py) in
the same run, on the same machine, one thread each.

For every problem, code, method, degree and mesh of the plan: the error of the benchmark
quantity against its exact or published value, the solve wall time and the dofs.

* rollup (E1): strip 12 × 1 rolled into a circle by an end moment, 4 load steps to m = 1
  (NGSolve orders 3 and 4: 8, its Newton method diverges in the first of 4; fenics_active's
  HHJ shell: 8, where its mixed Newton iteration converges without abandoning); error
  max(|Δu_x|, |Δu_z|)/L of the tip at m = 1 against the exact circle; and (``model_error``)
  against the exact uniform state of the model each code solves: the circle for NGSolve's
  (its P2 on 32 quads lands 1.6e-7 L from it), 4.567e-4 L short of it for C0-IP's mixed
  bending measure (`elastic.rollup_mixed_exact`) and 4.572e-4 L for the HHJ shell's
  covariant one (`elastic.rollup_covariant_exact`). The two references differ by more than
  the errors below 5e-4 that the codes reach: the first compares answers, the second
  discretisations (the chart's last row).
* scordelis-lo (L1, linear): −u_z at the mid free edge against 0.3024.
* pinched-cylinder (linear, R/t = 100): deflection under the load against 1.8248e-5.
* end-shear (N1): tip −u_x, u_z against 3.286, 6.698 (the larger relative error).
* slit-annular (N2): u_z at R = 6 and 10 on the loaded lip against 13.891, 17.528 (the larger
  relative error); mesh n: cells around the annulus, `slit_rings(n)` across it.

Solve time excludes JIT and setup (the linear problems: the fastest of `REPEAT` solves, the
roll-up the fastest of `RUNS` continuations, by both codes): for fenics_active the sum of
the SNES solve times (SolveReport.wall_s) over the continuation, after one unrecorded
warm-up run of each problem and degree on its coarsest mesh; for NGSolve the Newton loop
after a warm-up assembly (see the anchor's docstring). Threads: OMP/OPENBLAS_NUM_THREADS=1 and
ngsolve.SetNumThreads(1). fenics_active meshes: the validation cases' structured triangles
(strips: nx × 2 squares along L, two triangles each, long edges free; cylinders: n × n per
quarter / octant, second-order geometry); NGSolve: n × 1 quads along the strips (long edges
symmetry edges, the same exact solution at ν = 0), n × n quads on the cylinders, geometry
curved to the order.
dofs: fenics_active's displacement dofs; NGSolve's total (u, σ, α; the condensed system the
solver factorises is in ``global_dofs``). NGSolve methods: "hhj-regge" (membrane strain
interpolated into the Regge space, locking-free; the strips, and the cylinders with the
anchor's workaround for the tangent at the reference state) and "hhj" (plain membrane
strain, the 2019 paper's method; the cylinders).

Writes ``benchmarks/results/work_precision.csv`` (code, method, degree, problem, mesh,
dofs, global dofs, ranks, iterations, load steps, solve wall s, value, error, 1-min load
average at the row) and ``work_precision.png`` (per problem: error against solve time and
against dofs, log-log), and prints, per problem, fenics_active's time over NGSolve's at
equal error (NGSolve's Pareto front interpolated log-log). NGSolve comes from the venv of
benchmarks/anchors/ngsolve_env.sh ($NGSOLVE_VENV); without it only fenics_active is charted.

    .venv/bin/python benchmarks/work_precision.py [--quick] [--replot] [--only fenics|ngsolve]
        [--methods ...] [--problems ...]

fenics_active methods: "c0ip" (plain membrane strain), "c0ip-regge" (Regge-interpolated),
"hhj" (`hhj_shell`), and on the linear problems "c0ip-reduced" (plain, quadrature degree
2k − 2: a keyword a user sets, see FENICS_METHODS; LDLᵀ, as every ``linear=True`` problem).

``--problems`` runs those problems alone (both codes unless ``--only``) and keeps the other
problems' rows of the last run. The linear problems run C0-IP as its linear response
(`problem.ShellProblem`'s ``linear``, from the validation functions), since stop 29.
"""

import argparse
import csv
import itertools
import json
import math
import os
import pathlib
import subprocess
import sys

from mpi4py import MPI

from fenics_active import io, solvers
from fenics_active.validation import elastic

HERE = pathlib.Path(__file__).parent
OUT = HERE / "results"
ANCHOR = HERE / "anchors" / "ngsolve_shells.py"
VENV = pathlib.Path(
    os.environ.get("NGSOLVE_VENV", pathlib.Path.home() / ".cache/fenics_active/ngsolve-venv")
)
PROBLEMS = ("rollup", "scordelis-lo", "pinched-cylinder", "end-shear", "slit-annular")

# {problem: {degree: meshes}}; new P3/P4 forms of fenics_active compile once (~5 min each)
FENICS_PLAN = {
    "rollup": {2: (24, 48, 96), 3: (16, 32), 4: (8, 16)},
    "scordelis-lo": {2: (8, 16, 24), 3: (8, 16)},
    "pinched-cylinder": {2: (16, 32), 3: (8, 16, 24)},
    "end-shear": {2: (16, 32)},
    "slit-annular": {2: (40, 60, 100)},
}
NGSOLVE_PLAN = {
    "rollup": {2: (4, 8, 16, 32), 3: (4, 8, 16), 4: (4, 8)},
    "scordelis-lo": {2: (8, 16, 24), 3: (4, 8, 16)},
    "pinched-cylinder": {2: (8, 16, 24), 3: (8, 16, 24)},
    "end-shear": {2: (8, 16)},
    # 20 damped load steps (the authors' notebook); 40 around diverges at some step
    "slit-annular": {2: (10, 20, 40)},
}
# fenics_active methods: keywords of ShellProblem, and the plan of each (default FENICS_PLAN)
FENICS_METHODS = {
    "c0ip": {"membrane": "plain"},
    "c0ip-regge": {"membrane": "regge"},
    "hhj": {"bending": "hhj"},  # hhj_shell.HHJShell, Regge membrane
    # The linear problems' C0-IP on the at-rest energy's own rule, a user's choice of
    # ShellProblem keywords: quadrature degree 2k - 2 (`REDUCED`), which integrates the
    # at-rest energy exactly on flat affine cells (membrane strain of degree k - 1, squared),
    # against the default 2k; no zero-energy mode is added (the free P3 cylinder patch keeps
    # its six rigid modes, the seventh eigenvalue 4.5e-7 of the largest against 4.55e-7 on
    # 3 x 3 cells; degree 2k - 3 under-integrates: the P3 pinched cylinder 4.6 % off on 16²
    # cells, against 0.50 % at 2k - 2 and 0.59 % at 2k); factorised by MUMPS' LDLT, the
    # default of linear=True since stop 33 (`ShellProblem.symmetric_jacobian`)
    "c0ip-reduced": {"membrane": "plain"},
}
REDUCED = {"c0ip-reduced"}  # methods whose quadrature degree is 2k - 2
METHOD_PLANS = {
    "c0ip-regge": {
        "scordelis-lo": {2: (8, 16, 24), 3: (4, 8, 16)},
        "pinched-cylinder": {2: (8, 16, 32), 3: (8, 16, 24)},
        "rollup": {2: (24, 48, 96)},
        "slit-annular": {2: (40, 60, 100)},
    },
    "c0ip-reduced": {  # linear problems only (the at-rest energy)
        "scordelis-lo": {3: (4, 8, 16)},
        "pinched-cylinder": {3: (8, 16, 24)},
    },
    "hhj": {
        "rollup": {2: (12, 24, 48), 3: (8, 16, 32), 4: (8, 16)},
        "scordelis-lo": {2: (4, 8, 16), 3: (4, 8)},
        "pinched-cylinder": {2: (8, 16, 32), 3: (8, 16)},
        "end-shear": {2: (8, 16, 32)},
        "slit-annular": {2: (40, 60, 100)},
    },
}
# the roll-up's load steps: 1/8, 1/8, 1/4, 1/4, 1/4 with the tangent predictor
# (`solvers.Continuation`; HHJ 38 SNES iterations on 24 and 48 cells, C0-IP Regge 47 on 96),
# as the registry's rollup-moment and rollup-hhj
QUICK_FENICS = {"rollup": {2: (24, 48)}, "scordelis-lo": {2: (8, 16)}}
QUICK_NGSOLVE = {"rollup": {2: (8, 16)}, "scordelis-lo": {2: (8, 16)}}
# orders 3 and 4 diverge in the first of 4 roll-up steps (so does the authors' notebook)
NGSOLVE_STEPS = {("rollup", 3): 8, ("rollup", 4): 8}
# the linear problems' solves take 0.01-4 s, and one timing of them varies by up to 1.6x
# between windows: both codes solve each of them this many times and report the fastest
REPEAT = {"scordelis-lo": 3, "pinched-cylinder": 3}
# the roll-up's continuations take 0.4-16 s and one of them varies by ±20 % from run to
# run (stop 37): both codes run each this many times (NGSolve in new processes) and report
# the fastest
RUNS = {"rollup": 3}
# membrane strain of the anchor (its --membrane): both on the linear cylinders, where the
# Regge-interpolated variant needs a workaround (see the anchor's docstring)
NGSOLVE_MEMBRANES = {"scordelis-lo": ("plain", "regge"), "pinched-cylinder": ("plain", "regge")}
FIELDS = (
    "code",
    "method",
    "degree",
    "problem",
    "mesh",
    "dofs",
    "global_dofs",
    "ranks",
    "iterations",
    "load_steps",
    "solve_wall_s",
    "value",
    "error",
    "model_error",
    "load_1min",
)
# the roll-up's exact tip of the model each fenics_active method solves
MODEL_EXACT = {"hhj": elastic.rollup_covariant_exact}


def fenics_case(problem, n, degree, method="c0ip"):
    """(value, error, stats, load steps) of one fenics_active run (steps: accepted ones)."""
    kw = dict(FENICS_METHODS[method])
    if method in REDUCED:
        kw["quadrature_degree"] = 2 * degree - 2
    if problem == "rollup":
        tips, stats = elastic.rollup_tips(n, degree, tangent=True, **kw)
        value = [float(tips[1.0][0]), float(tips[1.0][2])]
        return value, _tip_error(value, elastic.rollup_exact(1.0)), stats, stats.steps
    if problem == "scordelis-lo":
        w, stats = elastic.scordelis_displacement(n, degree, **kw)
        return w, abs(w - 0.3024) / 0.3024, stats, 1
    if problem == "pinched-cylinder":
        w, stats = elastic.pinched_cylinder_deflection(n, degree, **kw)
        ref = elastic.PINCHED_CYLINDER["w"]
        return w, abs(w - ref) / ref, stats, 1
    if problem == "end-shear":
        value, stats = elastic.end_shear_tip(n, degree, **kw)
        err = max(abs(value[0] - 3.286) / 3.286, abs(value[1] - 6.698) / 6.698)
        return [float(v) for v in value], err, stats, stats.steps
    if problem == "slit-annular":
        value, stats = elastic.slit_lips(slit_rings(n), n, degree, **kw)
        err = max(abs(v - r) / r for v, r in zip(value, elastic.SLIT_LIPS, strict=True))
        return [float(v) for v in value], err, stats, stats.steps
    raise KeyError(problem)


def slit_rings(n: int) -> int:
    """Cells across the slit annulus for n around it (the validation's 16 × 100, 6 × 40)."""
    return max(2, round(0.16 * n))


def run_fenics(plan, say, methods, problems=PROBLEMS):
    """Rows of every method in ``methods`` on ``problems``: the full run uses each method's
    own plan."""
    rows = []
    for method in methods:
        own = METHOD_PLANS.get(method, plan) if plan is FENICS_PLAN else plan
        if method in REDUCED:  # the linear problems alone
            own = _select(own, METHOD_PLANS[method])
        rows += _run_method(_select(own, problems), say, method)
    return rows


def _run_method(plan, say, method):
    rows = []
    for problem, degrees in plan.items():
        for degree, meshes in degrees.items():
            say(f"fenics_active {method} {problem} P{degree}: warm-up on mesh {meshes[0]}")
            fenics_case(problem, meshes[0], degree, method)
            for n in meshes:
                value, err, stats, steps = _fastest(problem, n, degree, method)
                rows.append(
                    {
                        "code": "fenics_active",
                        "method": method,
                        "degree": degree,
                        "problem": problem,
                        "mesh": n,
                        "dofs": stats.dofs,
                        "global_dofs": stats.dofs,
                        "ranks": stats.ranks,
                        "iterations": stats.iterations,
                        "load_steps": steps,
                        "solve_wall_s": stats.solve_s,
                        "value": json.dumps(value),
                        "error": err,
                        "model_error": model_error(problem, method, value, err),
                        "load_1min": os.getloadavg()[0],
                    }
                )
                say(_line(rows[-1]))
    return rows


def model_error(problem, method, value, error):
    """The error against the exact solution of the model ``method`` solves: the roll-up's
    own uniform state (`MODEL_EXACT`, else the mixed measure's), elsewhere ``error``."""
    if problem != "rollup":
        return error
    return _tip_error(value, MODEL_EXACT.get(method, elastic.rollup_mixed_exact)(1.0))


def _tip_error(value, exact):
    """max(|Δu_x|, |Δu_z|)/L of the roll-up's tip (u_x, u_z) against ``exact`` (u_x, u_y, u_z)."""
    return max(abs(value[0] - exact[0]), abs(value[1] - exact[2])) / elastic.ROLLUP["L"]


def _fastest(problem, n, degree, method):
    """`fenics_case`, run `REPEAT` times on a linear problem, `RUNS` times on the roll-up
    (once on the others): the fastest run's row."""
    count = REPEAT.get(problem, RUNS.get(problem, 1))
    runs = [fenics_case(problem, n, degree, method) for _ in range(count)]
    return min(runs, key=lambda run: run[2].solve_s)


def ngsolve_python():
    python = VENV / "bin" / "python"
    return python if python.exists() else None


# the anchor's runs that gave no result: listed again at the end, and the exit status is 1
# (stop 37: its Regge pinched cylinder had failed unnoticed since stop 33, printed once)
FAILED = []


def run_ngsolve(plan, say):
    python = ngsolve_python()
    if python is None:
        say(
            f"no NGSolve venv at {VENV}: create it with `bash benchmarks/anchors/"
            "ngsolve_env.sh` (or set NGSOLVE_VENV); charting fenics_active only"
        )
        return []
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    rows = []
    for problem, degrees in plan.items():
        for order, meshes in degrees.items():
            for n, membrane in itertools.product(meshes, NGSOLVE_MEMBRANES.get(problem, (None,))):
                cmd = [str(python), str(ANCHOR), "--problem", problem, "--order", str(order)]
                cmd += ["--mesh", str(n)] + (["--membrane", membrane] if membrane else [])
                if problem in REPEAT:
                    cmd += ["--repeat", str(REPEAT[problem])]
                if (problem, order) in NGSOLVE_STEPS:
                    cmd += ["--steps", str(NGSOLVE_STEPS[problem, order])]
                try:
                    runs = [_anchor(cmd, env) for _ in range(RUNS.get(problem, 1))]
                    result = min(runs, key=lambda r: r["solve_wall_s"])
                except (IndexError, ValueError, subprocess.TimeoutExpired) as exc:
                    FAILED.append(f"ngsolve {problem} order {order} mesh {n} {membrane}: {exc!r}")
                    say(f"{FAILED[-1]} failed")
                    continue
                rows.append(
                    {
                        "code": "ngsolve",
                        "method": result["method"],
                        "degree": order,
                        "problem": problem,
                        "mesh": n,
                        "dofs": result["dofs"],
                        "global_dofs": result["global_dofs"],
                        "ranks": 1,
                        "iterations": result["newton_iterations"],
                        "load_steps": result["load_steps"],
                        "solve_wall_s": result["solve_wall_s"],
                        "value": json.dumps(result["value"]),
                        "error": result["error"],
                        "model_error": result["error"],  # its model's answer is E1's
                        "load_1min": os.getloadavg()[0],
                    }
                )
                say(_line(rows[-1]))
    return rows


def _anchor(cmd, env):
    """One run of the anchor script: its JSON result."""
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900).stdout
    return json.loads([s for s in out.splitlines() if s.startswith("{")][-1])


def _line(row):
    return "  ".join(
        f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
        for k, v in row.items()
        if k != "value"
    )


def _front(rows, key="error"):
    """(time, error) of the rows that no other row beats in both, by increasing time."""
    points = sorted((r["solve_wall_s"], r[key]) for r in rows)
    front, best = [], math.inf
    for t, e in points:
        if e < best:
            front.append((t, e))
            best = e
    return front


def time_at_error(rows, error, key="error"):
    """(relation, time): the solve time to reach ``error`` on the Pareto front of ``rows``,
    interpolated log-log ("="), or a bound outside the errors the front spans: "<=" the
    cheapest run's time when even that one is more accurate, ">" the most accurate run's
    time when none reaches ``error`` (the errors of column ``key``)."""
    front = _front(rows, key)
    if error >= front[0][1]:
        return "<=", front[0][0]
    for (t0, e0), (t1, e1) in itertools.pairwise(front):
        if e1 <= error <= e0:
            s = (math.log(error) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return "=", math.exp(math.log(t0) + s * (math.log(t1) - math.log(t0)))
    return ">", front[-1][0]


def panels(rows):
    """(problem, error column) of every chart row and ratio table: each problem against its
    reference, then the roll-up against each code's own model."""
    problems = [p for p in PROBLEMS if any(r["problem"] == p for r in rows)]
    return [(p, "error") for p in problems] + [("rollup", "model_error")] * ("rollup" in problems)


def ratios(rows, say=print):
    """fenics_active's solve time over NGSolve's at equal error, per fenics_active row and
    error column (`panels`)."""
    out = []
    for problem, key in panels(rows):
        ours = [r for r in rows if r["problem"] == problem and r["code"] == "fenics_active"]
        anchor = [r for r in rows if r["problem"] == problem and r["code"] == "ngsolve"]
        if not ours or not anchor:
            continue
        for r in sorted(ours, key=lambda r: r[key]):
            relation, t = time_at_error(anchor, r[key], key)
            ratio = r["solve_wall_s"] / t
            bound = {"=": "", "<=": ">= ", ">": "< "}[relation]
            out.append((problem, key, r["degree"], r["mesh"], r[key], r["solve_wall_s"], t, bound))
            say(
                f"{problem} ({key}): fenics_active {r['method']} P{r['degree']} mesh {r['mesh']} "
                f"error {r[key]:.2e} in {r['solve_wall_s']:.3g} s; NGSolve needs {relation} "
                f"{t:.3g} s: ratio {bound}{ratio:.2f}"
            )
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--replot", action="store_true", help="only redraw the PNG")
    parser.add_argument("--only", choices=("fenics", "ngsolve"))
    parser.add_argument(
        "--methods",
        nargs="+",
        choices=list(FENICS_METHODS),
        default=list(FENICS_METHODS),
        help="fenics_active methods to run (with --only fenics the others' rows are kept)",
    )
    parser.add_argument(
        "--problems",
        nargs="+",
        choices=PROBLEMS,
        default=list(PROBLEMS),
        help="problems to run (the other problems' rows of the last run are kept)",
    )
    args, _ = parser.parse_known_args()
    if args.replot:
        return replot()
    comm = MPI.COMM_WORLD
    say = solvers.root_print(comm)
    rows = []
    if args.only != "fenics" and comm.rank == 0:
        plan = _select(QUICK_NGSOLVE if args.quick else NGSOLVE_PLAN, args.problems)
        rows += run_ngsolve(plan, say)
    if args.only != "ngsolve":
        plan = QUICK_FENICS if args.quick else FENICS_PLAN
        rows += run_fenics(plan, say, args.methods, args.problems)
    if args.only or len(args.problems) < len(PROBLEMS):  # keep the other rows of the last run
        rows = [r for r in _read() if not _rerun(r, args)] + rows
    io.write_csv(OUT / "work_precision.csv", [{k: r[k] for k in FIELDS} for r in rows], comm)
    if comm.rank == 0:
        ratios(rows, say)
        plot(rows)
    if FAILED:
        lines = "\n  ".join(FAILED)
        sys.exit(f"{len(FAILED)} anchor runs gave no result (their rows are missing):\n  {lines}")


def _select(plan, problems):
    """``plan`` restricted to ``problems``."""
    return {p: degrees for p, degrees in plan.items() if p in problems}


def _rerun(row, args):
    """Whether this run recomputes ``row`` (a row of the last run)."""
    if row["problem"] not in args.problems:
        return False
    if row["code"] == "ngsolve":
        return args.only != "fenics"
    return args.only != "ngsolve" and row["method"] in args.methods


def _read():
    path = OUT / "work_precision.csv"
    if not path.exists():
        return []
    with path.open() as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("degree", "mesh", "dofs", "global_dofs", "ranks", "iterations", "load_steps"):
            r[k] = int(r[k])
        for k in ("solve_wall_s", "error", "load_1min"):
            r[k] = float(r[k])
        r["model_error"] = float(r.get("model_error") or r["error"])  # rows before stop 37
    return rows


def replot():
    rows = _read()
    ratios(rows)
    plot(rows)


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows_of_chart = panels(rows)
    if not rows_of_chart:
        return
    fig, axes = plt.subplots(
        len(rows_of_chart), 2, figsize=(11, 4 * len(rows_of_chart)), squeeze=False
    )
    markers = {"fenics_active": "o-", "ngsolve": "s--"}
    for (ax_t, ax_n), (problem, key) in zip(axes, rows_of_chart, strict=True):
        sel = [r for r in rows if r["problem"] == problem]
        for code, method, degree in sorted({(r["code"], r["method"], r["degree"]) for r in sel}):
            curve = sorted(
                (r for r in sel if (r["code"], r["method"], r["degree"]) == (code, method, degree)),
                key=lambda r: r["dofs"],
            )
            label = f"{code} {method} P{degree}"
            errors = [r[key] for r in curve]
            ax_t.loglog([r["solve_wall_s"] for r in curve], errors, markers[code], label=label)
            ax_n.loglog([r["dofs"] for r in curve], errors, markers[code], label=label)
        loads = [r["load_1min"] for r in sel]
        load = f"1-min load {min(loads):.2f}–{max(loads):.2f}"
        what = "against each code's own model" if key == "model_error" else "against reference"
        ax_t.set_title(f"{problem} ({what}): error against solve time ({load})", fontsize=9)
        ax_n.set_title(f"{problem} ({what}): error against dofs", fontsize=9)
        ax_t.set_xlabel("solve wall time [s], 1 thread, JIT excluded")
        ax_n.set_xlabel("dofs (NGSolve: u, σ, α before condensation)")
        for ax in (ax_t, ax_n):
            ax.set_ylabel("error")
            ax.grid(True, which="both", lw=0.3)
            ax.legend(fontsize=7)
    fig.tight_layout()
    OUT.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT / "work_precision.png", dpi=120)
    print(f"wrote {OUT / 'work_precision.png'}", file=sys.stderr)


if __name__ == "__main__":
    main()
