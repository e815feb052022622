# ---
# jupytext:
#   text_representation:
#     extension: .py
#     format_name: percent
# ---

# %% [markdown]
# # Apical constriction folds a flat epithelial sheet
#
# The simplest picture of apical constriction: cells in a band of a flat sheet shrink their
# apical sides, which puts an *active bending moment* $\bar m^{ij}_a = \zeta_c\Delta\mu\,g^{ij}$
# into the band (Salbreux & Jülicher 2017, label `ConstitutiveEquationmij`, class UD). In
# plane strain the band bends into an arc of radius $R = (F_1+F_2)/|\zeta_c\Delta\mu|$ and the
# flat parts on either side meet at the fold angle $\theta = w|\zeta_c\Delta\mu|/(F_1+F_2)$
# (benchmarks.md, E2). Optionally the band also carries an active tension
# $\zeta\Delta\mu\,g^{ij}$ (`--tension`), which shortens the band; in plane strain it does not
# change the fold angle of the inextensible limit, and the run shows by how much it does here.
#
# Run: `mpirun -n 2 python demos/apical_constriction_sheet.py [--quick] [--tension 0.5]
# [--bending hhj]`. Output in `output/apical_constriction_sheet/`: XDMF series, CSV (fold
# angle against activity, with the exact hinge), PNG of the final fold coloured by Δμ. The
# state is checkpointed at every target; `--restart` continues a killed run there, on any
# number of ranks. `--bending` chooses the bending discretisation: `c0ip` (default, P3 C0
# interior penalty with the Regge membrane) or `hhj` (P2 displacements with the moment in
# the Hellan–Herrmann–Johnson space, `fenics_active.hhj_shell`: no penalty; its checkpoint
# holds u and a restart recovers the moment from it).

# %%
import argparse
import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import io, plotting, solvers
from fenics_active.scenes import apical_sheet
from fenics_active.scenes.sheet import L

parser = argparse.ArgumentParser(description="a band of active torque folds a sheet")
parser.add_argument("--quick", action="store_true")
parser.add_argument("--tension", type=float, default=0.0, help="ζ/ζ_c of the band")
parser.add_argument("--bending", choices=("c0ip", "hhj"), default="c0ip")
parser.add_argument("--out", default="output/apical_constriction_sheet")
parser.add_argument(
    "--restart", action="store_true", help="continue a killed run from its last checkpoint"
)
args, _ = parser.parse_known_args()
comm = MPI.COMM_WORLD
say = solvers.root_print(comm)
out = pathlib.Path(args.out)
t_start = time.perf_counter()

# %% [markdown]
# ## The sheet and the band
# The scene (`fenics_active.scenes.sheet`): a strip 10 × 1 (lengths in cell heights, say),
# thickness 0.1, E = 10⁴, ν = 0.3, clamped at x = 0; symmetry planes on the long edges give
# plane strain. The band is 4 ≤ x ≤ 6, its torque ζ_c Δμ with ζ_c = 1.

# %%
nx = 20 if args.quick else 40
sheet = apical_sheet(nx, args.tension, args.bending, comm)
problem, activity, F = sheet.problem, sheet.activity, sheet.bending_stiffness
say(f"{problem.solver.dofs} dofs on {comm.size} rank(s), bending {args.bending}")

# %% [markdown]
# ## Ramp the activity and measure the fold
# The torque ζ_c Δμ goes up to F/2 (F = F1 + F2), a fold of w (F/2)/F = 1 rad for the band's
# width w = 2. The fold angle is the slope of the flat part beyond the band, from two points
# on it (`Sheet.fold_angle`).

# %%
torque_max = 0.5 * F
output = io.ShellOutput(
    problem,
    out / "apical_constriction_sheet.xdmf",
    delta_mu=activity(problem.state),
    append=args.restart,
)
rows = io.read_csv(out / "apical_constriction_sheet.csv", comm) if args.restart else []


def on_target(value, report):
    rows[:] = [row for row in rows if row["torque"] != value]  # a killed run may have written it
    theta, exact = sheet.fold_angle(), sheet.exact_fold(value)
    rows.append(
        {
            "torque": value,
            "fold_angle": theta,
            "exact": exact,
            "relative_error": abs(theta / exact - 1),
            "snes_iterations": report.iterations,
            "dofs": report.dofs,
            "ranks": report.ranks,
            "wall_s": time.perf_counter() - t_start,
        }
    )
    say(f"ζ_c Δμ = {value:.4g}: fold {theta:.5f} rad, exact {exact:.5f}")
    output.write(value)
    io.write_csv(out / "apical_constriction_sheet.csv", rows, comm)


targets = torque_max * np.array([0.25, 0.5, 0.75, 1.0])
continuation = problem.continuation(
    set_parameter=activity.set,
    log=say,
    control=solvers.StepControl(initial=0.1 * torque_max, maximum=0.25 * torque_max),
    checkpoint=out / "checkpoint",
)
continuation.run(targets, on_target=on_target, restart=args.restart)

# %%
plotting.snapshot(
    problem.position(),
    out / "apical_constriction_sheet.png",
    scalar=activity(problem.state),
    name="Δμ",
    title=f"fold {rows[-1]['fold_angle']:.4f} rad (exact {rows[-1]['exact']:.4f})",
    camera=[(L / 2, -3 * L, L / 4), (L / 2, 0.0, 1.0), (0.0, 0.0, 1.0)],
)
say(f"done in {time.perf_counter() - t_start:.1f} s: {out}")
