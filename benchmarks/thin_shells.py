"""Where C0 shells fail: membrane locking of a thin curved shell, shown, not hidden.

A pinched ring in plane strain (a quarter of a cylinder of radius R, symmetry planes at the
crown and at the equator, a line load P at the crown; Koiter shell, ν = 0.3, second-order
geometry and displacement) against the exact crown deflection of an inextensible ring
pinched by P at both poles, δ = ½(π/4 - 2/π) P R³ / D (half the change of the loaded
diameter) with D = E t³/(12(1 - ν²)). Bending dominates; a discretisation that
cannot bend without stretching (membrane locking) gives δ/δ_exact ≪ 1 as R/t grows at a
fixed mesh. Writes ``benchmarks/results/thin_shells.{csv,png}``: ratio against R/t for each
mesh, with DOFs, SNES iterations and wall time.

    mpirun -n 2 .venv/bin/python benchmarks/thin_shells.py
"""

import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import io
from fenics_active.boundary import Symmetry
from fenics_active.laws import HookeanShell
from fenics_active.loads import LineForce
from fenics_active.problem import ShellProblem
from geometries import cylinder_sector, flat

OUT = pathlib.Path(__file__).parent / "results"
R, E, NU, WIDTH = 1.0, 1.0, 0.3, 0.1


def crown_deflection(n, slenderness):
    t = R / slenderness
    D = E * t**3 / (12 * (1 - NU**2))
    P = 1e-5 * D / R**2  # linear regime: δ/R ≈ 7e-7
    surface = cylinder_sector(R, WIDTH, (0.0, np.pi / 2), n, 1, order=2)
    bcs = [Symmetry(flat.LEFT, 0), Symmetry(flat.RIGHT, 2), Symmetry(flat.BOTTOM, 1),
           Symmetry(flat.TOP, 1)]
    # the quarter carries half the load of the crown line (per unit width of the ring)
    # the residual scales with D ∝ t³: only the relative tolerance can stop Newton
    problem = ShellProblem(surface, [HookeanShell.koiter(E, NU, t)], bcs,
                           [LineForce(flat.LEFT, (0.0, 0.0, -P / 2))], prefix="ring_",
                           options={"snes_atol": 0.0, "snes_rtol": 1e-10})
    problem.set_load_factor(1.0)
    t0 = time.perf_counter()
    report = problem.solve()
    delta = -problem.evaluate((0.0, WIDTH / 2, R))[2]
    exact = 0.5 * (np.pi / 4 - 2 / np.pi) * P * R**3 / D
    return {"cells_quarter": n, "R_over_t": slenderness, "dofs": report.dofs,
            "ranks": report.ranks, "snes_iterations": report.iterations,
            "wall_s": time.perf_counter() - t0, "converged": report.converged,
            "ratio": delta / exact}


def main():
    comm = MPI.COMM_WORLD
    rows = [crown_deflection(n, s) for n in (8, 16, 32) for s in (10, 100, 1000, 10000)]
    if comm.rank == 0:
        for r in rows:
            print(r)
    io.write_csv(OUT / "thin_shells.csv", rows, comm)
    if comm.rank == 0:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4.5))
        for n in (8, 16, 32):
            sel = [r for r in rows if r["cells_quarter"] == n]
            ax.semilogx([r["R_over_t"] for r in sel], [r["ratio"] for r in sel], "o-",
                        label=f"{n} cells per quarter")
        ax.axhline(1.0, color="k", lw=0.8)
        ax.set(xlabel="R / t", ylabel="crown deflection / exact",
               title="pinched ring: membrane locking of the C0-IP Koiter shell")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        fig.savefig(OUT / "thin_shells.png", dpi=120)


if __name__ == "__main__":
    main()
