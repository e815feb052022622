"""What a second rank buys, measured as alternated pairs (issue 10, item 4: "two ranks against
one on ≥ 200k dofs: speed-up ≥ 1.7").

One timing of a step on this machine varies by ±20 % (another tenant of the VM, MUMPS' own
scheduling): a single pair of runs, as `scaling.py` makes, measured 1.45× and 2.05× ten
minutes apart on the same code. This script runs the step of `scaling.measure` (the linear
Scordelis–Lo roof, P2, one Newton step, 2.0e5 dofs at n = 128) on one rank and then on two,
``--pairs`` times, each in a new process, one after the other so that both ranks of a pair
see the same machine, and reports every pair's speed-up of the step and of its pieces
(Jacobian, factorisation), their median and range, with the 1-min load before each pair.

Writes ``benchmarks/results/speedup.{csv,png}`` (this run's rows only).

    .venv/bin/python benchmarks/speedup.py [--n 128] [--pairs 5] [--solvers mumps mumps-ldlt]
    .venv/bin/python benchmarks/speedup.py --replot
"""

import argparse
import csv
import json
import os
import pathlib
import statistics
import subprocess
import sys

OUT = pathlib.Path(__file__).parent / "results"
PIECES = ("step_s", "jacobian_s", "factor_s")


def child(n, solver):
    """One row of `scaling.measure` as JSON on rank 0's stdout."""
    sys.path.insert(0, str(pathlib.Path(__file__).parent))
    import scaling
    from mpi4py import MPI

    row = scaling.measure(n, solver)
    if MPI.COMM_WORLD.rank == 0:
        print("ROW " + json.dumps(row), flush=True)


def run(ranks, n, solver):
    """The child on ``ranks`` ranks (mpirun for two); its row."""
    command = [sys.executable, __file__, "--child", "--n", str(n), "--solvers", solver]
    if ranks > 1:
        command = ["mpirun", "-n", str(ranks), *command]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    out = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    rows = [line[4:] for line in out.stdout.splitlines() if line.startswith("ROW ")]
    if out.returncode != 0 or not rows:
        raise RuntimeError(f"{' '.join(command)} failed:\n{out.stdout[-2000:]}{out.stderr[-2000:]}")
    return json.loads(rows[-1])


def pairs(n, solver, count):
    """``count`` alternated (1 rank, 2 ranks) pairs: one CSV row per pair."""
    rows = []
    for i in range(count):
        load = os.getloadavg()[0]
        one, two = run(1, n, solver), run(2, n, solver)
        row = {"solver": solver, "pair": i, "n": n, "dofs": one["dofs"], "load_1min": load}
        for key in PIECES:
            row[f"{key}_1"], row[f"{key}_2"] = one[key], two[key]
            row[f"speedup_{key[:-2]}"] = one[key] / two[key]
        print(
            f"{solver} pair {i}: step {one['step_s']:.2f} s -> {two['step_s']:.2f} s "
            f"({row['speedup_step']:.2f}x), Jacobian {row['speedup_jacobian']:.2f}x, "
            f"factorisation {row['speedup_factor']:.2f}x, load {load:.2f}",
            flush=True,
        )
        rows.append(row)
    return rows


def write_csv(path, rows):
    """The rows to ``path`` through a ``.part`` file (the parent imports no MPI: it starts
    mpirun itself)."""
    part = path.with_name(path.name + ".part")
    with part.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    os.replace(part, path)


def read_rows():
    with (OUT / "speedup.csv").open() as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in r:
            if k != "solver":
                r[k] = float(r[k])
    return rows


def summary(rows, key):
    values = [r[key] for r in rows]
    return statistics.median(values), min(values), max(values)


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    solvers = sorted({r["solver"] for r in rows})
    fig, axes = plt.subplots(1, len(solvers), figsize=(5 * len(solvers), 3.8), squeeze=False)
    for ax, solver in zip(axes[0], solvers, strict=True):
        sel = [r for r in rows if r["solver"] == solver]
        for key, mark in (
            ("speedup_step", "o-"),
            ("speedup_jacobian", "s:"),
            ("speedup_factor", "^:"),
        ):
            med = summary(sel, key)[0]
            ax.plot(
                [r["pair"] for r in sel],
                [r[key] for r in sel],
                mark,
                label=f"{key[8:]} (median {med:.2f})",
            )
        ax.axhline(1.7, color="k", lw=0.8, ls="--", label="issue 10: 1.7")
        ax.axhline(2.0, color="grey", lw=0.5)
        loads = [r["load_1min"] for r in sel]
        ax.set_title(
            f"{solver}: 1 → 2 ranks, {int(sel[0]['dofs'])} dofs "
            f"(load {min(loads):.1f}–{max(loads):.1f})",
            fontsize=9,
        )
        ax.set_xlabel("pair (alternated runs)")
        ax.set_ylabel("speed-up")
        top = max(r[k] for r in sel for k in ("speedup_step", "speedup_jacobian", "speedup_factor"))
        ax.set_ylim(1.0, max(2.3, 1.05 * top))
        ax.legend(fontsize=7)
        ax.grid(True, lw=0.3)
    fig.tight_layout()
    fig.savefig(OUT / "speedup.png", dpi=120)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=128)
    parser.add_argument("--pairs", type=int, default=5)
    parser.add_argument("--solvers", nargs="+", default=["mumps", "mumps-ldlt"])
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--replot", action="store_true", help="only redraw the PNG")
    args = parser.parse_args()
    if args.child:
        return child(args.n, args.solvers[0])
    if args.replot:
        return plot(read_rows())
    rows = [r for solver in args.solvers for r in pairs(args.n, solver, args.pairs)]
    write_csv(OUT / "speedup.csv", rows)
    plot(rows)
    for solver in args.solvers:
        sel = [r for r in rows if r["solver"] == solver]
        med, lo, hi = summary(sel, "speedup_step")
        print(
            f"{solver}: step speed-up median {med:.2f} (range {lo:.2f}–{hi:.2f}) "
            f"over {len(sel)} pairs"
        )
    print("wrote benchmarks/results/speedup.{csv,png}")


if __name__ == "__main__":
    main()
