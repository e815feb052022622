"""Where C0 interior penalty loses coercivity: the unloaded Koiter stiffness K₀ of the
quarter cylinder of `stability-buckling` (R/t = 300, P3, β = 10) on cells of growing aspect
ratio, and the critical strain its spectrum gives.

C0-IP scales its edge penalty β D / h by the cell diameter h (the long side). On elongated
cells the penalty is too weak across the short side, K₀ gets negative-energy modes, and
the buckling spectrum K₀ φ = −ε K_σ φ turns meaningless (spurious ε of order 1e-5 of both
signs against the classical 1.92e-3). For each mesh this writes the unloaded stiffness
along the first critical mode, φᵀK₀φ/φᵀφ (per unit nodal norm; ≤ 0 or tiny where the
penalty fails), the smallest positive critical strain and its error.

    python benchmarks/penalty_coercivity.py   # → benchmarks/results/penalty_coercivity.{csv,png}
"""

from __future__ import annotations

import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from mpi4py import MPI

from fenics_active.io import write_csv
from fenics_active.validation.stability import BUCKLING, cylinder_buckling

RESULTS = pathlib.Path(__file__).parent / "results"
MESHES = [(40, 10), (30, 10), (20, 10), (15, 10), (40, 20), (40, 27)]  # (around, along)


def aspect(n_angle, n_length):
    """Long over short side of the parameter cells on the quarter (arc π R/2, length 4 λ)."""
    c = BUCKLING
    t = c["R"] / c["R_over_t"]
    length = c["half_waves"] * np.pi / (12**0.25 / np.sqrt(c["R"] * t))
    sides = (np.pi * c["R"] / 2 / n_angle, length / n_length)
    return max(sides) / min(sides)


def mode_energy(K0, spectrum):
    """φᵀK₀φ / φᵀφ of the first critical mode: the unloaded stiffness along the mode the
    spectrum says buckles first (negative: K₀ is indefinite)."""
    phi = spectrum.vectors[0]
    y = phi.duplicate()
    K0.mult(phi, y)
    return phi.dot(y) / phi.dot(phi)


def chart(rows, path):
    """Both panels against the aspect ratio (every elongated mesh here has its long side
    around the cylinder)."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    a = np.array([float(r["aspect"]) for r in rows])
    mu = np.array([float(r["mode_energy"]) for r in rows])
    err = np.array([float(r["relative_error"]) for r in rows])
    ax1.semilogy(a[mu > 0], mu[mu > 0], "o", color="C0", label="φᵀK₀φ/φᵀφ > 0")
    ax1.semilogy(a[mu < 0], -mu[mu < 0], "x", color="C3", ms=9, label="−φᵀK₀φ/φᵀφ (negative)")
    ax1.set(
        xlabel="cell aspect ratio",
        ylabel="|φᵀK₀φ| / φᵀφ",
        title="unloaded stiffness along the first critical mode",
    )
    ax1.legend(fontsize=8)
    ax2.semilogy(a, err, "o", color="C1")
    ax2.axhline(1e-2, color="grey", ls="--", lw=0.8)
    ax2.set(
        xlabel="cell aspect ratio",
        ylabel="relative error",
        title="smallest critical strain vs t/(R√3)",
    )
    fig.suptitle("C0 interior penalty (β = 10, P3, penalty by cell diameter), R/t = 300")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None):
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--replot", action="store_true", help="redraw the PNG from the CSV")
    args = parser.parse_args(argv)
    if args.replot:
        from fenics_active.io import read_csv

        chart(read_csv(RESULTS / "penalty_coercivity.csv"), RESULTS / "penalty_coercivity.png")
        return
    exact = 1 / (BUCKLING["R_over_t"] * np.sqrt(3))
    rows = []
    for n_angle, n_length in MESHES:
        t0 = time.perf_counter()
        _, classical, _, stats, K0 = cylinder_buckling(n_angle, n_length, with_stiffness=True)
        positive = classical.values.real[classical.values.real > 0]
        strain = float(positive.min()) if positive.size else np.nan
        rows.append(
            dict(
                around=n_angle,
                along=n_length,
                aspect=aspect(n_angle, n_length),
                dofs=stats.dofs,
                mode_energy=mode_energy(K0, classical),
                critical_strain=strain,
                relative_error=abs(strain - exact) / exact,
                wall_s=time.perf_counter() - t0,
            )
        )
        print(rows[-1], flush=True)
    RESULTS.mkdir(exist_ok=True)
    write_csv(RESULTS / "penalty_coercivity.csv", rows)
    if MPI.COMM_WORLD.rank == 0:
        chart(rows, RESULTS / "penalty_coercivity.png")


if __name__ == "__main__":
    main()
