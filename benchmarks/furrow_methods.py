"""The ventral furrow's scene by both bending methods, in one window: the invagination depth
against activity, and what each run costs.

The scene is that of `demos/ventral_furrow.py`, `fenics_active.scenes.furrow` (the ellipsoid
250 × 90 × 90 µm, Koiter's shell E = 1, ν = 0.4, t = 8 µm, the active moment ζ_c Δμ in the
mesodermal band, three pins and the volume held), with ``bending`` "c0ip" (P3, Regge membrane:
the demo's method) or "hhj" (`hhj_shell.HHJShell`, P2, Regge; with this law of moments its
default, the paper's mixed bending measure, or "hhj-covariant", Koiter's), and ramped to Δμ = 3 in
the demo's steps (initial 0.1, at most 0.25, targets every 0.3; a run whose step falls
below 1e-3 stops there, and its last row says so: ``stalled`` = 1). Each run is a child
process under ``mpirun -n 2`` (one thread per rank), timed after its forms are built (JIT
excluded, warm).

    .venv/bin/python benchmarks/furrow_methods.py            # every run of RUNS
    .venv/bin/python benchmarks/furrow_methods.py --only hhj-P2-h30

writes ``benchmarks/results/furrow_methods.{csv,png}`` (one row per run and target: depth,
pressure, unknowns, ranks, SNES iterations so far, wall time since the build, the machine's
1-minute load at the end of the run).
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import time

RESULTS = pathlib.Path(__file__).parent / "results"
# name: (bending, degree, h [µm], `hhj_shell.HHJShell`'s measure)
RUNS = {
    "c0ip-P3-h15": ("c0ip", 3, 15.0, None),
    "c0ip-P3-h30": ("c0ip", 3, 30.0, None),
    "hhj-P2-h30": ("hhj", 2, 30.0, None),  # the default with a moment: the mixed measure
    "hhj-P2-h15": ("hhj", 2, 15.0, None),
    "hhj-covariant-P2-h30": ("hhj", 2, 30.0, "covariant"),
    "hhj-covariant-P2-h15": ("hhj", 2, 15.0, "covariant"),
}
FINAL = 3.0


def child(name, out):
    """One run, its rows as JSON in ``out`` (rank 0)."""
    import numpy as np
    from mpi4py import MPI

    from fenics_active import solvers
    from fenics_active.scenes import ventral_furrow

    comm = MPI.COMM_WORLD
    say = solvers.root_print(comm)
    bending, degree, h, measure = RUNS[name]
    furrow = ventral_furrow(h, bending, degree, measure, comm)
    problem, activity, volume = furrow.problem, furrow.activity, furrow.volume
    rows, start = [], time.perf_counter()
    iterations = [0]

    def on_target(value, report):
        rows.append(
            {
                "run": name,
                "activity": value,
                "depth_um": furrow.depth(),
                "pressure": volume.pressure,
                "unknowns": problem.solver.dofs,
                "ranks": comm.size,
                "snes_iterations": iterations[0],
                "wall_s": time.perf_counter() - start,
            }
        )
        say(f"{name}: activity {value:.3g}, depth {rows[-1]['depth_um']:.5g} µm")

    def log(line):
        if "SNES iterations" in line:
            iterations[0] += int(line.split(" in ")[1].split()[0])
        say(line)

    continuation = problem.continuation(
        set_parameter=activity.set,
        log=log,
        control=solvers.StepControl(initial=0.1, maximum=0.25, minimum=1e-3),
    )
    try:
        continuation.run(FINAL * np.linspace(0.1, 1.0, 10), on_target=on_target)
    except solvers.ContinuationError as error:  # the failure is a result: its row says so
        say(f"{name}: {error}")
        on_target(float(activity.amplitude.value), None)
        rows[-1]["stalled"] = 1.0
    for row in rows:
        row["load_1min"] = os.getloadavg()[0]
        row.setdefault("stalled", 0.0)
    if comm.rank == 0:
        pathlib.Path(out).write_text(json.dumps(rows))


def plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_d, ax_t) = plt.subplots(1, 2, figsize=(11, 4))
    for name in dict.fromkeys(r["run"] for r in rows):
        mine = [r for r in rows if r["run"] == name]
        label = f"{name} ({int(mine[0]['unknowns'])} unknowns)"
        ax_d.plot([0] + [r["activity"] for r in mine], [0] + [r["depth_um"] for r in mine],
                  "o-", label=label)  # fmt: skip
        ax_t.plot([r["wall_s"] for r in mine], [r["depth_um"] for r in mine], "o-", label=name)
    ax_d.set(xlabel="activity Δμ", ylabel="invagination depth [µm]", title="depth against activity")
    ax_t.set(xlabel="wall time after the build [s], 2 ranks", ylabel="depth [µm]", xscale="log",
             title="what it costs")  # fmt: skip
    ax_d.legend(fontsize=8)
    ax_t.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def _read(path):
    """The rows of an earlier CSV (``run`` a name, the rest numbers)."""
    import csv

    with path.open(newline="") as f:
        return [{k: v if k == "run" else float(v) for k, v in r.items()} for r in csv.DictReader(f)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", nargs="*", default=list(RUNS), choices=list(RUNS))
    parser.add_argument("--child", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        return child(args.child, args.out)
    from fenics_active.io import write_csv

    csv = RESULTS / "furrow_methods.csv"
    rows = [r for r in _read(csv) if r["run"] not in args.only] if csv.exists() else []
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    for name in args.only:
        out = RESULTS / f".furrow_{name}.json"
        command = ["mpirun", "-n", "2", sys.executable, __file__, "--child", name, "--out", out]
        subprocess.run([str(c) for c in command], check=True, env=env)
        rows += json.loads(out.read_text())
        out.unlink()
        write_csv(csv, rows)
    plot(rows, RESULTS / "furrow_methods.png")


if __name__ == "__main__":
    main()
