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
# but not symmetrically: the axisymmetric solution of this problem stalls at 0.851 R0 with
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
# entropy production, Δμ), CSV (furrow radius against time), PNG.

# %%
import argparse
import pathlib
import time

from mpi4py import MPI

from fenics_active import io, plotting, solvers
from fenics_active.dynamics import MeshQualityError, TimeStepError
from fenics_active.validation import viscous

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
# `viscous.cortex_ring` builds the sphere (second-order triangles of size h), the laws, the
# pins that remove rigid motions and the volume constraint, then steps until the furrow
# radius is 0.3 R0. Each step's fields go to the XDMF file and the CSV.

# %%
rows, state = [], {}


def on_step(flow, entry):
    t, radius, dv = entry
    if "output" not in state:
        state["output"] = io.FlowOutput(flow, out / "cortex_cytokinesis.xdmf")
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


try:
    flow, history = viscous.cortex_ring(
        0.3 if args.quick else 0.15,
        mesh_motion="lagrangian" if args.lagrangian else "ale",
        t_end=1.0 if args.quick else 20.0,
        log=say,
        on_step=on_step,
    )
except (MeshQualityError, TimeStepError) as error:
    say(f"stopped: {error}")
    flow = state["flow"]

# %%
plotting.snapshot(
    flow.x,
    out / "cortex_cytokinesis.png",
    scalar=flow.problem.state.ref.mean_curvature,
    name="mean curvature",
    title=f"t = {rows[-1]['time']:.2f}, furrow radius {rows[-1]['furrow_radius']:.3f} R0",
    camera=[(4.0, -4.0, 1.5), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)],
)
say(f"done in {time.perf_counter() - t_start:.1f} s: {out}")
