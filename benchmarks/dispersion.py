"""Accuracy against cost, mesh size and time step for the flat-fluid-dispersion case (S1).

For the stable mode q = 2 (Δμ = 0.5) and the bending-unstable mode q = 3 (Δμ = 1.5) of
`fenics_active.validation.viscous`, writes into ``benchmarks/results/``:
``dispersion.csv`` (study, q, nx, dt, dofs, ranks, SNES iterations, wall time, the growth rate
from the backward-Euler inversion and the naive ln(a1/a0)/Δt, their errors) and
``dispersion.png`` (error against h, against Δt and against wall time).

    mpirun -n 2 .venv/bin/python benchmarks/dispersion.py
"""

import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import io
from fenics_active.validation import viscous

OUT = pathlib.Path(__file__).parent / "results"
MODES = [(2.0, 0.5), (3.0, 1.5)]


def measure(study, q, dmu, nx, dt):
    t0 = time.perf_counter()
    run = viscous.ModeRun("fluid", q, nx, dt, dmu)
    sigma, naive, its = run.rate(dmu)
    exact = viscous.fluid_rate(q, dmu)
    return {
        "study": study,
        "q": q,
        "delta_mu": dmu,
        "nx": nx,
        "h": np.pi / q / nx,
        "dt": dt,
        "dofs": run.flow.problem.solver.dofs,
        "ranks": MPI.COMM_WORLD.size,
        "snes_iterations": its,
        "wall_s": time.perf_counter() - t0,
        "sigma_be": sigma,
        "sigma_naive": naive,
        "sigma_exact": exact,
        "error_be": abs(sigma / exact - 1),
        "error_naive": abs(naive / exact - 1),
    }


def main():
    comm = MPI.COMM_WORLD
    rows = []
    for q, dmu in MODES:
        rows += [measure("mesh", q, dmu, nx, 0.01) for nx in (4, 8, 16, 32, 64)]
        rows += [measure("dt", q, dmu, 16, dt) for dt in (0.4, 0.2, 0.1, 0.05, 0.02, 0.01)]
    for r in rows:
        if comm.rank == 0:
            print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in r.items()})
    io.write_csv(OUT / "dispersion.csv", rows, comm)
    if comm.rank == 0:
        plot(rows)


def plot(rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    for q, dmu in MODES:
        mesh = [r for r in rows if r["study"] == "mesh" and r["q"] == q]
        step = [r for r in rows if r["study"] == "dt" and r["q"] == q]
        h = np.array([r["h"] for r in mesh])
        e = np.array([r["error_be"] for r in mesh])
        rate = np.polyfit(np.log(h), np.log(e), 1)[0]
        axes[0].loglog(h, e, "o-", label=f"q={q:g}, Δμ={dmu:g} (rate {rate:.2f})")
        dts = [r["dt"] for r in step]
        axes[1].loglog(dts, [r["error_naive"] for r in step], "s--", label=f"q={q:g}: ln(a1/a0)/Δt")
        axes[1].loglog(
            dts, [max(r["error_be"], 1e-16) for r in step], "o-", label=f"q={q:g}: (a1-a0)/(Δt a1)"
        )
        axes[2].loglog([r["wall_s"] for r in mesh], e, "o-", label=f"q={q:g}")
    axes[0].set(xlabel="h", ylabel="relative error of σ", title="mesh (Δt = 0.01)")
    axes[1].set(xlabel="Δt", ylabel="relative error of σ", title="time step (nx = 16)")
    axes[2].set(
        xlabel="wall time per run [s]",
        ylabel="relative error of σ",
        title="accuracy against cost (mesh study)",
    )
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "dispersion.png", dpi=120)


if __name__ == "__main__":
    main()
