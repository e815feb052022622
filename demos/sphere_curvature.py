# ---
# jupytext:
#   text_representation:
#     extension: .py
#     format_name: percent
# ---

# %% [markdown]
# # Curvature of a gmsh sphere
#
# The shell residual of fenics_active pairs the bending moment with the variation of the
# curvature tensor $C_{ij} = -(\partial_i\partial_j \mathbf{X})\cdot\mathbf{n}$
# (Salbreux & Jülicher 2017, label `MetricAndCurvature`). This demo computes that tensor in
# UFL on gmsh spheres of radius $R$ and compares it with the exact $C_{ij} = g_{ij}/R$:
#
# - on **second-order** (curved) triangles the curvature lives inside each cell;
# - on **first-order** (flat) triangles it lives on the edges, as the angle $\theta_E$ between
#   neighbouring normals, and $\sum_E \theta_E |E|$ must approach $\int C_k{}^k\,dS = 8\pi R$.
#
# Run it as `mpirun -n 2 python demos/sphere_curvature.py` (add `--quick` for a short run).
# It writes `output/sphere_curvature/` with an XDMF file for ParaView (the mean curvature
# and the Cartesian curvature tensor $e^i C_{ij} e^j$), a CSV of the errors against the
# mesh size, and a PNG of the convergence.

# %%
import argparse
import time

import numpy as np
import ufl
from mpi4py import MPI

from fenics_active import fields, io, meshes
from fenics_active.geometry import SurfaceGeometry, edge_angle
from geometries import sphere

parser = argparse.ArgumentParser(description=__doc__)
parser.add_argument("--quick", action="store_true", help="two coarse meshes only")
parser.add_argument("--out", default="output/sphere_curvature")
args, _ = parser.parse_known_args()
comm = MPI.COMM_WORLD
R = 1.5
sizes = [0.6, 0.4] if args.quick else [0.6, 0.4, 0.27, 0.18, 0.12]

# %% [markdown]
# ## The errors measured on each mesh
# For the curved mesh we measure the $L^2$ error of $C_{ij} - g_{ij}/R$ (a scalar via
# $g^{ik}g^{jl}$) and of the mean curvature $H = C_k{}^k/2$ against $1/R$. For the flat mesh
# we measure the relative error of the total edge curvature against $8\pi R$.


# %%
def measure(h: float, order: int) -> dict:
    t0 = time.perf_counter()
    surface = sphere(radius=R, h=h, order=order, comm=comm)
    mesh = surface.mesh
    geom = SurfaceGeometry(mesh, meshes.position(mesh))
    area = fields.integral(1.0, mesh)
    row = {
        "order": order,
        "h": h,
        "cells": mesh.topology.index_map(2).size_global,
        "ranks": comm.size,
    }
    if order == 2:
        D = geom.C - geom.g / R
        err = ufl.sqrt(ufl.inner(geom.raise_both(D), D))
        row["C_error_L2_rel"] = fields.norm(err, mesh) / (np.sqrt(2.0) / R * area**0.5)
        row["H_error_L2_rel"] = fields.norm(geom.mean_curvature - 1 / R, mesh) * R / area**0.5
    total = fields.integral(ufl.tr(geom.C_mixed), mesh)
    total += fields.integral(
        edge_angle(geom, meshes.reference_normal(mesh)), mesh, ufl.dS(domain=mesh)
    )
    row["total_curvature_rel"] = abs(total - 8 * np.pi * R) / (8 * np.pi * R)
    row["wall_s"] = time.perf_counter() - t0
    return row, surface, geom


rows = []
for order in (1, 2):
    for h in sizes:
        row, surface, geom = measure(h, order)
        rows.append(row)
        if comm.rank == 0:
            print(
                "  ".join(
                    f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()
                ),
                flush=True,
            )

# %% [markdown]
# ## Output for ParaView
# The last curved mesh, with $H$ and the Cartesian curvature tensor projected onto the
# geometry's Lagrange space (what XDMF can store).

# %%
mesh = surface.mesh
H = fields.project(geom.mean_curvature, fields.output_space(mesh), "mean_curvature")
C = fields.project(geom.ambient(geom.C), fields.output_space(mesh, (3, 3)), "curvature_tensor")
with io.XDMFSeries(mesh, f"{args.out}/sphere.xdmf") as xdmf:
    xdmf.write([H, C], 0.0)
io.write_csv(f"{args.out}/errors.csv", rows, comm)

# %% [markdown]
# ## Convergence
# Second-order geometry converges at second order in $h$ for the curvature tensor; the edge
# curvature of flat triangles converges at second order in total.

# %%
orders = {}
for key, order in (("C_error_L2_rel", 2), ("total_curvature_rel", 1), ("total_curvature_rel", 2)):
    hs = np.array([r["h"] for r in rows if r["order"] == order])
    es = np.array([r[key] for r in rows if r["order"] == order])
    orders[f"{key} (P{order} geometry)"] = (hs, es, np.polyfit(np.log(hs), np.log(es), 1)[0])
if comm.rank == 0:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 4))
    for label, (hs, es, rate) in orders.items():
        ax.loglog(hs, es, "o-", label=f"{label}: rate {rate:.2f}")
        print(f"observed rate {rate:.2f} for {label}")
    ax.set_xlabel("mesh size h")
    ax.set_ylabel("relative error")
    ax.set_title(f"gmsh sphere R={R}, {comm.size} rank(s)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(f"{args.out}/convergence.png", dpi=120)
    print(f"wrote {args.out}/sphere.xdmf, errors.csv, convergence.png")
