# ---
# jupytext:
#   text_representation:
#     extension: .py
#     format_name: percent
# ---

# %% [markdown]
# # Spherical invagination: a patch of apical constriction on a spherical epithelium
#
# A gastrulation-like fold: a spherical epithelial shell (radius 100 µm) whose cells in a
# circular patch around the vegetal (south) pole constrict apically. The patch carries the
# active moment $\bar m^{ij}_a = \zeta_c\Delta\mu\,g^{ij}$ (label `ConstitutiveEquationmij`),
# the shell is a Koiter shell, and the enclosed volume is conserved (or, with
# `--free-volume`, not). Activity is ramped by continuation; the CSV records the depth of
# the invagination (the inward displacement of the pole) against activity.
#
# Run: `mpirun -n 2 python demos/spherical_invagination.py [--quick]`.
# Output: `output/spherical_invagination/` with XDMF, CSV and PNG.

# %%
import argparse
import pathlib
import time

from mpi4py import MPI

from fenics_active import io, plotting, solvers
from fenics_active.boundary import Pinned
from fenics_active.constraints import EnclosedVolume
from fenics_active.laws import ActiveSurface, HookeanShell
from fenics_active.patterns import Activity, Disc
from fenics_active.problem import ShellProblem
from geometries import sphere

parser = argparse.ArgumentParser(description="spherical invagination")
parser.add_argument("--quick", action="store_true")
parser.add_argument("--free-volume", action="store_true")
parser.add_argument("--out", default="output/spherical_invagination")
args, _ = parser.parse_known_args()
comm = MPI.COMM_WORLD
say = solvers.root_print(comm)
out = pathlib.Path(args.out)
t_start = time.perf_counter()

# %% [markdown]
# ## Shell, patch and constraints
# Thickness 10 µm, E = 1, ν = 0.4. The patch is the cap within 45 µm (straight-line
# distance) of the south pole, its edge smoothed over 8 µm. The active moment's scale is the
# one that bends a flat strip to a radius R/6 at Δμ = 1.

# %%
R = 100.0
surface = sphere(R, h=30.0 if args.quick else 15.0, order=2, comm=comm)
shell = HookeanShell.koiter(1.0, 0.4, 10.0)
activity = Activity(Disc((0.0, 0.0, -R), 45.0, edge=8.0), amplitude=0.0)
laws = [shell, ActiveSurface(activity, zeta_c=shell.bending_scale() * 6 / R)]
pins = [Pinned((0, 0, R)), Pinned((R, 0, 0), (1, 2)), Pinned((0, R, 0), (0,))]
constraints = [] if args.free_volume else [EnclosedVolume()]
problem = ShellProblem(surface, laws, boundary=pins, constraints=constraints, prefix="cap_")
say(f"{problem.solver.dofs} dofs on {comm.size} rank(s)")

# %% [markdown]
# ## Ramp and record the depth

# %%
output = io.ShellOutput(
    problem, out / "spherical_invagination.xdmf", delta_mu=activity(problem.state)
)
rows = []


def on_target(value, report):
    depth = problem.evaluate((0.0, 0.0, -R))[2]
    rows.append(
        {
            "activity": value,
            "depth_um": depth,
            "snes_iterations": report.iterations,
            "dofs": report.dofs,
            "ranks": report.ranks,
            "wall_s": time.perf_counter() - t_start,
        }
    )
    say(f"activity {value:.3g}: invagination depth {depth:.4g} µm")
    output.write(value)
    io.write_csv(out / "spherical_invagination.csv", rows, comm)


targets = [0.5, 1.0] if args.quick else [0.1 * k for k in range(1, 11)]
problem.continuation(
    set_parameter=activity.set, log=say, control=solvers.StepControl(initial=0.1, maximum=0.25)
).run(targets, on_target=on_target)

# %%
plotting.snapshot(
    problem.position(),
    out / "spherical_invagination.png",
    scalar=activity(problem.state),
    name="Δμ",
    title=f"invagination depth {rows[-1]['depth_um']:.1f} µm",
    camera=[(3 * R, -3 * R, -2 * R), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)],
)
say(f"done in {time.perf_counter() - t_start:.1f} s: {out}")
