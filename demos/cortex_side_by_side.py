# ---
# jupytext:
#   text_representation:
#     extension: .py
#     format_name: percent
# ---

# %% [markdown]
# # The cortex problem side by side with active-viscous-shell
#
# Cytokinesis as da Rocha, Bleyer & Turlier (JMPS 2022) pose it in their legacy-FEniCS code
# active-viscous-shell: an eighth of a spherical cell, a viscous cortex of thickness T that
# turns over, and an active tension peaked in a Gaussian band at the division plane y = 0.
# The same problem in fenics_active (`scenes.cortex_octant`, whose docstring lists
# what is included and what is left out: their nematic order is not modelled, so their code
# is run with it switched off), stepped with their time step, until the furrow has closed to
# 0.3 R0. Paper labels: `ConstitutiveEquationtij` (viscous and active tension),
# `ConcentrationBalanceEquation` (the thickness).
#
# Their run comes from `benchmarks/anchors/active_viscous_shell.sh` (Debian 12, where
# legacy FEniCS installs; never a dependency of this project), as a CSV of furrow radius,
# volume and wall time against time; this script reads it and draws both codes in one
# picture, with the problem's axisymmetric solution by an independent 1D code
# (docs/derivations/cortex_octant_axisymmetric.py) stepped as each code steps: backward
# Euler as here, forward Euler in the geometry as theirs. The runs that produced the
# committed table:
#
#     ANCHOR_SET="nematics.coupling_parameter=0 nematics.inverse_susceptibility=1e6" \
#       benchmarks/anchors/active_viscous_shell.sh CHECKOUT \
#       benchmarks/results/anchor_cortex_isotropic.csv &
#     python demos/cortex_side_by_side.py          # in the same window, one core each
#     cd docs/derivations && python cortex_octant_axisymmetric.py 800 0.02 \
#       --csv ../../benchmarks/results/cortex_octant_axisymmetric_dt0.02.csv   # and with
#       --explicit, ..._dt0.02_explicit.csv
#
# Run: `mpirun -n 2 python demos/cortex_side_by_side.py [--quick] [--dt DT] [--restart]`.
# Output in `output/cortex_side_by_side/`: XDMF (displacement, velocity, curvature,
# entropy production, thickness), CSV (furrow radius, volume, SNES iterations and wall
# time against time), the picture `cortex_side_by_side.png` and the table
# `cortex_side_by_side.md`. A checkpoint every 25 steps; `--restart` continues a killed run.

# %%
import argparse
import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import compat, io, solvers
from fenics_active.dynamics import MeshQualityError, TimeStepError
from fenics_active.scenes import cortex_octant
from fenics_active.scenes.cortex_octant import ANCHOR_CORTEX

RESULTS = pathlib.Path(__file__).resolve().parents[1] / "benchmarks" / "results"
parser = argparse.ArgumentParser(description="the cortex problem side by side")
parser.add_argument("--quick", action="store_true", help="a coarse mesh, to t = 0.1")
parser.add_argument("--dt", type=float, default=ANCHOR_CORTEX["dt"])
parser.add_argument("--t-end", type=float, default=20.0, help="stop here if 0.3 R0 is not reached")
parser.add_argument("--anchor", default=str(RESULTS / "anchor_cortex_isotropic.csv"))
parser.add_argument("--nematic", default=str(RESULTS / "anchor_cortex.csv"))
parser.add_argument(
    "--reference",
    default=str(RESULTS / "cortex_octant_axisymmetric_dt{dt:g}{scheme}.csv"),
    help="the 1D axisymmetric solution's CSV ({dt}: the time step; {scheme}: '' for backward "
    "Euler, '_explicit' for the anchor's forward Euler in the geometry)",
)
parser.add_argument(
    "--h-scale", type=float, default=1.0, help="multiply their mesh sizes (a convergence study)"
)
parser.add_argument("--restart", action="store_true", help="continue from the last checkpoint")
parser.add_argument("--out", default="output/cortex_side_by_side")
args, _ = parser.parse_known_args()
comm = MPI.COMM_WORLD
say = solvers.root_print(comm)
out = pathlib.Path(args.out)
t_start = time.perf_counter()
h_scale, t_end = (2.0, 0.1) if args.quick else (args.h_scale, args.t_end)

# %% [markdown]
# ## The scene
# Their mesh (gmsh, sizes 0.1 at the pole and 0.04 on the rim: 1,246 second-order cells
# here), their coefficients (`ANCHOR_CORTEX`), a fixed time step. The Newton matrix is
# reused across iterations and steps (`cortex_octant.REUSED_JACOBIAN`) until an iteration
# contracts the residual by less than 4, and a matrix kept from earlier steps that makes
# the residual grow is dropped and the step started again with a fresh one: the flow
# changes the matrix little from one step to the next, so the chord iterations converge to
# the same tolerance at a fraction of the cost of assembling it every time.

# %%
flow, chemistry = cortex_octant.cortex_octant(
    h_scale=h_scale, dt=args.dt, options=cortex_octant.REUSED_JACOBIAN
)
thickness = chemistry["T"]
volume = flow.problem.constraints[0]
volume_form = compat.form(volume.value)
output, rows = io.resume(
    flow,
    out,
    "cortex_side_by_side",
    args.restart,
    {"thickness": thickness},
    needs=("outlines.npz",),
)
if args.restart:
    say(f"restarted at t = {flow.time:.4g} (step {flow.steps})")
t_setup = time.perf_counter() - t_start
say(f"set up in {t_setup:.1f} s: {flow.problem.solver.dofs} dofs on {comm.size} rank(s)")

# %% [markdown]
# ## What to measure
# The furrow radius as they measure it (`cortex_octant.furrow_radius`), the enclosed volume
# of the eighth (closed by the symmetry planes) against the start, the largest thickness.

# %%


def outline():
    """The cell's outline in the plane z = 0 (the edge on it), as (x, y) in angular order."""
    x = flow.x.x.array.reshape(-1, 3)
    owned = flow.x.function_space.dofmap.index_map.size_local
    on = x[:owned][np.abs(x[:owned, 2]) < 1e-12]
    pts = np.concatenate(comm.allgather(on))
    return pts[np.argsort(np.arctan2(pts[:, 1], pts[:, 0]))][:, :2]


def record(entry=None):
    saved = flow.u.x.array.copy()
    flow.u.x.array[:] = 0.0  # the present surface: the start of the next step
    vol = comm.allreduce(compat.assemble_scalar(volume_form), op=MPI.SUM)
    flow.u.x.array[:] = saved
    rows.append(
        {
            "time": flow.time,
            "furrow_radius": cortex_octant.furrow_radius(flow),
            "volume_change": vol / volume.target - 1,
            "thickness_max": comm.allreduce(float(thickness.x.array.max()), op=MPI.MAX),
            "pressure": volume.pressure,
            "snes_iterations": entry.iterations if entry else 0,
            "step_wall_s": entry.wall_s if entry else 0.0,
            "wall_s": time.perf_counter() - t_start,
            "dofs": flow.problem.solver.dofs,
            "ranks": comm.size,
        }
    )
    io.write_csv(out / "cortex_side_by_side.csv", rows, comm)
    output.write(flow.time)


# %% [markdown]
# ## Run
# Until the furrow radius is 0.3 R0 (their stopping radius for the comparison), or t = 0.1
# with `--quick`. Outlines are kept at the start and whenever the radius has fallen by
# another 0.1 R0.

# %%


def keep_outline(outlines):
    """Add the present outline and save them all (`outlines.npz`, written whole and renamed
    into place, read back by `--restart`)."""
    outlines.append((flow.time, outline()))
    if comm.rank == 0:
        part = out / "outlines.part.npz"
        np.savez(
            part,
            times=[t for t, _ in outlines],
            **{f"o{k}": xy for k, (_, xy) in enumerate(outlines)},
        )
        part.replace(out / "outlines.npz")


if args.restart:
    with np.load(out / "outlines.npz") as saved:
        outlines = [
            (t, saved[f"o{k}"]) for k, t in enumerate(saved["times"]) if t <= flow.time + 1e-9
        ]
else:
    record()
    outlines = []
    keep_outline(outlines)
try:
    while flow.time < t_end - 1e-9 and rows[-1]["furrow_radius"] > ANCHOR_CORTEX["stop"]:
        entry = flow.step()
        record(entry)
        if flow.steps % 25 == 0:
            flow.checkpoint(out / "checkpoint")
            say(entry.line() + f", furrow radius {rows[-1]['furrow_radius']:.4f}")
        if rows[-1]["furrow_radius"] < 1.0 - 0.1 * len(outlines):
            keep_outline(outlines)
except (MeshQualityError, TimeStepError) as error:
    say(f"stopped: {error}")
if outlines[-1][0] < flow.time:
    keep_outline(outlines)
flow.checkpoint(out / "checkpoint")  # the end too: `--restart --t-end` goes on from here
say(f"stopped at t = {flow.time:.3f}, furrow radius {rows[-1]['furrow_radius']:.4f}")

# %% [markdown]
# ## Side by side
# Their CSV, if present, gives their furrow radius, volume and wall time at the same times
# (both codes step by Δt = 0.02). The two runs are compared up to the time t* at which
# theirs reaches 0.3 R0 (or the end of the shorter run): the radius at the same times, the
# wall time of stepping to t* (with and without the first step, which holds each code's
# form compilation), steps and nonlinear iterations, the volume drift.

# %%


def anchor_rows(path):
    path = pathlib.Path(path)
    if not path.exists():
        return None
    lines = [line for line in path.read_text().splitlines() if not line.startswith("#")]
    data = np.genfromtxt(lines, delimiter=",", names=True)
    return {k: np.atleast_1d(data[k]) for k in data.dtype.names}


def crossing(t, r):
    """The time at which r first falls to the stopping radius (linear in between), or None."""
    below = np.flatnonzero(r <= ANCHOR_CORTEX["stop"])
    if not below.size or below[0] == 0:
        return None
    k = below[0]
    return t[k - 1] + (r[k - 1] - ANCHOR_CORTEX["stop"]) / (r[k - 1] - r[k]) * (t[k] - t[k - 1])


def largest_gap(t, r, t_other, r_other, until):
    """The largest |r/r_other − 1| at the times t ≤ ``until`` (the other run interpolated),
    as "x % at t = …"."""
    at = t[t <= until + 1e-9]
    gap = np.abs(np.interp(at, t, r) / np.interp(at, t_other, r_other) - 1)
    return f"{gap.max():.2%} at t = {at[np.argmax(gap)]:.2f}"


def summary(t, r, wall, iterations, volume, t_star):
    """What a run did up to t_star: wall time (all, after the first step), steps, iterations,
    the largest volume change."""
    k = int(np.searchsorted(t, t_star - 1e-9))
    return {
        "wall": wall[k],
        "after_first": wall[k] - wall[1],
        "steps": k,
        "iterations": int(iterations[1 : k + 1].sum()),
        "volume": float(np.abs(volume[: k + 1]).max()),
    }


ours = {k: np.array([row[k] for row in rows]) for k in rows[0]}
ours["solve_wall_s"] = np.cumsum(ours["step_wall_s"])
theirs, nematic = anchor_rows(args.anchor), anchor_rows(args.nematic)
axisymmetric = {
    name: anchor_rows(args.reference.format(dt=args.dt, scheme=scheme))
    for name, scheme in (("implicit", ""), ("explicit", "_explicit"))
}
if comm.rank == 0 and theirs is not None and len(rows) > 2:
    t_ours, t_theirs = (
        crossing(ours["time"], ours["furrow_radius"]),
        crossing(theirs["t"], theirs["furrow_radius"]),
    )
    t_star = min(t_theirs or theirs["t"][-1], ours["time"][-1])
    mine = summary(
        ours["time"],
        ours["furrow_radius"],
        ours["solve_wall_s"],
        ours["snes_iterations"],
        ours["volume_change"],
        t_star,
    )
    their = summary(
        theirs["t"],
        theirs["furrow_radius"],
        theirs["wall_s"] - theirs["wall_s"][0],
        theirs["newton_its"],
        theirs["volume_over_sphere"] / theirs["volume_over_sphere"][0] - 1,
        t_star,
    )
    cells = theirs["mesh_cells"][: their["steps"] + 1]
    their["cells"] = (int(cells.min()), int(cells.max()))

    def reached(t):
        return "not reached" if t is None else f"t = {t:.3f}"

    def off_reference(t, r, scheme):
        """The largest |r/r_1D − 1| up to t*, against the 1D solution stepped the same way."""
        ref = axisymmetric[scheme]
        if ref is None:
            return "(no 1D run)"
        return largest_gap(t, r, ref["time"], ref["furrow_radius"], min(t_star, ref["time"][-1]))

    table = [
        ("", "fenics_active", "active-viscous-shell"),
        (f"furrow radius {ANCHOR_CORTEX['stop']} R0", reached(t_ours), reached(t_theirs)),
        (f"wall time of stepping to t* = {t_star:.2f}, s", f"{mine['wall']:.0f}",
         f"{their['wall']:.0f}"),
        ("the same after the first step, s", f"{mine['after_first']:.0f}",
         f"{their['after_first']:.0f}"),
        ("steps, nonlinear iterations", f"{mine['steps']}, {mine['iterations']}",
         f"{their['steps']}, {their['iterations']}"),
        ("largest volume change", f"{mine['volume']:.1e}", f"{their['volume']:.1e}"),
        ("unknowns, ranks", f"{int(ours['dofs'][0])} dofs, {comm.size}",
         f"{their['cells'][0]}–{their['cells'][1]} cells, 1"),
        ("largest radius difference to theirs", largest_gap(ours["time"],
         ours["furrow_radius"], theirs["t"], theirs["furrow_radius"], t_star), ""),
        ("speed-up after the first step", f"{their['after_first'] / mine['after_first']:.1f}×",
         ""),
        ("largest radius difference to the 1D solution stepped alike (to t*)",
         off_reference(ours["time"], ours["furrow_radius"], "implicit"),
         off_reference(theirs["t"], theirs["furrow_radius"], "explicit")),
    ]  # fmt: skip
    lines = [f"| {' | '.join(row)} |" for row in table]
    lines.insert(1, "|---|---|---|")
    (out / "cortex_side_by_side.md").write_text("\n".join(lines) + "\n")
    say("\n".join(lines))

# %% [markdown]
# ## The picture
# Left, the cell's outline in the plane through the division axis at several times
# (mirrored from the eighth to the whole cell); middle, the furrow radius against time,
# both codes, the 1D solution stepped as each code steps (thin) and their run with its
# nematic order (not modelled here, dotted); right, the furrow radius against the wall
# time of stepping.

# %%
if comm.rank == 0:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.8))
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(outlines)))
    for (t, xy), colour in zip(outlines, colours, strict=True):
        for sx in (1, -1):
            for sy in (1, -1):
                label = f"t = {t:.2f}" if sx == sy == 1 else None
                axes[0].plot(sx * xy[:, 0], sy * xy[:, 1], color=colour, label=label)
    axes[0].set_aspect("equal")
    axes[0].set_xlabel("x / R0")
    axes[0].set_ylabel("y / R0 (division axis)")
    axes[0].set_title("the cell's outline (fenics_active)")
    axes[0].legend(fontsize=7, loc="upper right")
    axes[1].plot(ours["time"], ours["furrow_radius"], color="C0", label="fenics_active")
    stop = ANCHOR_CORTEX["stop"]
    if theirs is not None:
        axes[1].plot(
            theirs["t"], theirs["furrow_radius"], "--", color="C1", label="active-viscous-shell"
        )
        axes[2].plot(theirs["wall_s"] - theirs["wall_s"][0], theirs["furrow_radius"], "--",
                     color="C1", label="active-viscous-shell")  # fmt: skip
    styles = {"implicit": ("k", "backward Euler"), "explicit": ("C3", "forward Euler")}
    for scheme, ref in axisymmetric.items():
        if ref is not None:
            colour, name = styles[scheme]
            axes[1].plot(ref["time"], ref["furrow_radius"], lw=0.8, color=colour,
                         label=f"axisymmetric 1D solution, {name}")  # fmt: skip
    if nematic is not None:
        axes[1].plot(nematic["t"], nematic["furrow_radius"], ":", color="grey",
                     label="active-viscous-shell with nematic order")  # fmt: skip
    axes[2].plot(ours["solve_wall_s"], ours["furrow_radius"], color="C0", label="fenics_active")
    for ax in axes[1:]:
        ax.axhline(stop, color="k", lw=0.5)
        ax.set_ylabel("furrow radius / R0")
        ax.legend(fontsize=8)
    axes[1].set_xlabel("time (μ/ζ_b)")
    axes[2].set_xlabel(f"wall time of stepping, s (1 core each; {comm.size} rank(s) here)")
    axes[1].set_title(f"the furrow closing (Δt = {args.dt:g})")
    axes[2].set_title("against wall time")
    fig.tight_layout()
    fig.savefig(out / "cortex_side_by_side.png", dpi=110)
say(f"done in {time.perf_counter() - t_start:.1f} s: {out}")
