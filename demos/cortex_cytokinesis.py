# ---
# jupytext:
#   text_representation:
#     extension: .py
#     format_name: percent
# ---

# %% [markdown]
# # Cytokinesis of a viscous active cortex
#
# The cell cortex as a viscous active surface (Salbreux & Jülicher 2017, labels
# `ConstitutiveEquationtij`, `ConstitutiveEquationmij`): a sphere of radius R0 with shear and
# bulk viscosities η, η_b, a small bending viscosity η_c and bending rigidity κ (Helfrich),
# a uniform active tension ζΔμ and, in an equatorial ring, five times that tension. The
# enclosed volume (the cytoplasm) is conserved by a pressure. The ring constricts a furrow,
# but not symmetrically: the axisymmetric solution of this problem stalls at 0.855 R0 with
# both halves alike, that state is unstable to an up–down asymmetric mode, and the furrow
# closes only as one half drains into the other (`docs/derivations/cortex_axisymmetric.py`).
# This run leaves the symmetric stall the same way, seeded by its mesh.
#
# Time stepping is backward Euler on the velocity (`dynamics.Flow`); the mesh follows the
# normal motion and slides tangentially (ALE, `ale.TangentialSmoothing`), so the triangles
# keep their shape while the material flows into the furrow. This is the `cortex-ring` case
# of the validation registry. With `--lagrangian` the mesh moves with the material instead,
# and the run shows where that fails (the solver stops with a clear message when a cell
# degenerates, leaving the last good state on disk).
#
# Run: `mpirun -n 2 python demos/cortex_cytokinesis.py [--quick] [--lagrangian]`.
# Output in `output/cortex_cytokinesis/`: XDMF (displacement, velocity, mean curvature,
# entropy production), CSV (furrow radius against time), `cortex_cytokinesis.png` (side views
# at a few times above the furrow radius against time) and `cortex_cytokinesis_final.png`
# (the last shape alone).

# %%
import argparse
import pathlib
import time

from mpi4py import MPI

from fenics_active import io, plotting, solvers
from fenics_active.dynamics import MeshQualityError, TimeStepError
from fenics_active.scenes import cortex

parser = argparse.ArgumentParser(description="cytokinesis of a viscous active cortex")
parser.add_argument("--quick", action="store_true")
parser.add_argument("--lagrangian", action="store_true")
parser.add_argument("--out", default="output/cortex_cytokinesis")
args, _ = parser.parse_known_args()
comm = MPI.COMM_WORLD
say = solvers.root_print(comm)
out = pathlib.Path(args.out)
t_start = time.perf_counter()

# %% [markdown]
# ## Run, writing every step
# `scenes.cortex.cortex_ring` builds the sphere (second-order triangles of size h), the laws, the
# pins that remove rigid motions and the volume constraint, then steps until the furrow
# radius is 0.3 R0 (`--quick`: h = 0.3 and only to t = 1; otherwise h = 0.15). Each step's
# fields go to the XDMF file and the CSV. Frames (side views, coloured by the mean
# curvature on one scale): the start, the furrow at 0.87 R0 (on the symmetric stall; the
# `--quick` run stops before it) and at 0.5 R0, and the end.

# %%
rows, state, frames = [], {}, []
thresholds = [0.87, 0.5]
side = [(0.0, -6.0, 1.0), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)]
CURVATURE = (-3.0, 3.0)  # R0⁻¹: the sphere is at 1; the neck's saddle goes negative


def frame(flow, label):
    """A side view of the surface now, coloured by its mean curvature (rank 0 writes it)."""
    name = out / f"frame_{len(frames)}.png"
    plotting.snapshot(
        flow.x,
        name,
        scalar=flow.problem.state.ref.mean_curvature,
        name="mean curvature",
        camera=side,
        clim=CURVATURE,
        cmap="coolwarm",
        scalar_bar=False,
    )
    frames.append((name, label, flow.time))


def on_step(flow, entry):
    t, radius, dv = entry.time, entry.furrow_radius, entry.volume_change
    if "output" not in state:
        state["output"] = io.FlowOutput(flow, out / "cortex_cytokinesis.xdmf")
        frame(flow, "t = 0: the sphere")
    state["output"].write(t)
    state["flow"] = flow
    last = flow.history[-1] if flow.history else None
    rows.append(
        {
            "time": t,
            "furrow_radius": radius,
            "volume_change": dv,
            "snes_iterations": last.iterations if last else 0,
            "dofs": flow.problem.solver.dofs,
            "ranks": comm.size,
            "wall_s": time.perf_counter() - t_start,
        }
    )
    io.write_csv(out / "cortex_cytokinesis.csv", rows, comm)
    if thresholds and radius < thresholds[0]:
        frame(flow, f"t = {t:.2f}: furrow {radius:.2f} R0")
        thresholds.pop(0)


try:
    flow, history = cortex.cortex_ring(
        0.3 if args.quick else 0.15,
        mesh_motion="lagrangian" if args.lagrangian else "ale",
        t_end=1.0 if args.quick else 20.0,
        log=say,
        on_step=on_step,
    )
except (MeshQualityError, TimeStepError) as error:
    say(f"stopped: {error}")
    flow = state["flow"]

# %% [markdown]
# ## The pictures
# The last frame, and the frames side by side above the furrow radius against time, with
# the axisymmetric stall (0.855 R0, its limit as Δt → 0) for reference.

# %%
last = rows[-1]
if frames[-1][2] < last["time"]:
    frame(flow, f"t = {last['time']:.2f}: furrow {last['furrow_radius']:.2f} R0")
plotting.snapshot(
    flow.x,
    out / "cortex_cytokinesis_final.png",
    scalar=flow.problem.state.ref.mean_curvature,
    name="mean curvature",
    title=f"t = {last['time']:.2f}, furrow radius {last['furrow_radius']:.3f} R0",
    camera=[(4.0, -4.0, 1.5), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)],
    clim=CURVATURE,
    cmap="coolwarm",
)
if comm.rank == 0:
    t = [r["time"] for r in rows]
    plotting.film(
        [(name, label) for name, label, _ in frames],
        [
            (t, [r["furrow_radius"] for r in rows], "furrow radius (min distance from the axis)"),
            ([t[0], t[-1]], [0.855] * 2, "axisymmetric stall, 0.855 R0", {"ls": "--", "c": "k"}),
        ],
        out / "cortex_cytokinesis.png",
        title="cytokinesis of a viscous active cortex: an equatorial ring of 5× tension",
        xlabel="time (viscous units η/ζΔμ)",
        ylabel="furrow radius / R0",
        colorbar=("mean curvature × R0", CURVATURE, "coolwarm"),
        markers=[t_frame for _, _, t_frame in frames],
    )
say(f"done in {time.perf_counter() - t_start:.1f} s: {out}")
