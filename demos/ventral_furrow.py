# ---
# jupytext:
#   text_representation:
#     extension: .py
#     format_name: percent
# ---

# %% [markdown]
# # Ventral furrow: apical constriction folds an ellipsoidal embryo
#
# A *Drosophila* embryo at gastrulation is a single-layered epithelium on an ellipsoid about
# 500 µm long and 180 µm across. Cells of a ventral band (the mesoderm) constrict their
# apical (outer) sides; the band bends inwards and the embryo invaginates a furrow.
#
# We model the epithelium as a Koiter shell (Hookean law of Salbreux & Jülicher 2017,
# label `ElasticConstitutiveEquationmij`) with an *active bending moment* in the band,
# $\bar m^{ij}_a = \zeta_c \Delta\mu\, g^{ij}$ (class UD, the torque of apical constriction),
# at fixed enclosed volume (the yolk is incompressible). Δμ is ramped from 0 to its final
# value by load continuation; each step is one SNES solve of the virtual-work residual.
# The shell is discretised by the package's default for elastic laws: P3 displacements, C0
# interior-penalty bending and the membrane strain interpolated into Regge (locking-free);
# `--bending hhj` takes P2 displacements with the moment in the Hellan–Herrmann–Johnson
# space instead (`fenics_active.hhj_shell`: no penalty, the paper's mixed bending measure).
#
# Run: `mpirun -n 2 python demos/ventral_furrow.py` (`--quick`: coarse mesh, short ramp;
# `--bending hhj`).
# Output in `output/ventral_furrow/`: `ventral_furrow.xdmf` (displacement, mean curvature,
# t̄, m̄ and Δμ per step, for ParaView: *Warp By Vector* with the displacement),
# `ventral_furrow.csv` (invagination depth against activity), `ventral_furrow.png` (the
# embryo in 3D, the mid-length cross-section before and after, the depth against activity)
# and `ventral_furrow_3d.png` (the 3D view alone). The state is checkpointed at every
# target; `--restart` continues a killed run from there, on any number of ranks (a finished
# run only redraws its pictures).

# %%
import argparse
import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import io, plotting, solvers
from fenics_active.scenes import ventral_furrow
from fenics_active.scenes.furrow import A, B

parser = argparse.ArgumentParser(description="ventral furrow invagination")
parser.add_argument("--quick", action="store_true", help="coarse mesh, short ramp")
parser.add_argument("--bending", choices=("c0ip", "hhj"), default="c0ip")
parser.add_argument("--out", default="output/ventral_furrow")
parser.add_argument(
    "--restart", action="store_true", help="continue a killed run from its last checkpoint"
)
args, _ = parser.parse_known_args()
comm = MPI.COMM_WORLD
say = solvers.root_print(comm)
out = pathlib.Path(args.out)
t_start = time.perf_counter()

# %% [markdown]
# ## The embryo, its laws and the mesodermal band
# The scene is `fenics_active.scenes.furrow` (shared with `benchmarks/furrow_methods.py`):
# an ellipsoid of semi-axes 250 µm (anterior–posterior, x) and 90 µm (y, z), the ventral
# side z < 0, on second-order triangles of size h that represent the curvature inside each
# cell. The elastic sheet has Young's modulus 1 (the unit of stress), Poisson ratio 0.4 and
# thickness 8 µm. The band is |y| < 30 µm on the ventral side, |x| < 200 µm, its edges
# smoothed over 6 and 20 µm. The active moment's scale ζ_c is the one that would bend a flat
# strip of the shell into a radius of B/6 (ζ_c = 6 (F1 + F2)/B) at Δμ = 1. The ramp goes to
# Δμ = 3 (h = 15 µm, 38,131 dofs: depth 20.15 µm, 136 s on 2 ranks; HHJ, 33,895 unknowns:
# 20.6 µm, 105 s on stop 27's slower machine, `benchmarks/furrow_methods.py`). `--quick`
# stops at Δμ = 1: its 30 µm cells do not resolve the band's 6 µm edges, and past Δμ ≈ 1.02
# its C0-IP path folds back (load control stalls there), a mesh artefact that h = 15 does
# not show. Beyond Δμ ≈ 1.5 the depth is a number of the mesh (the band bends to radii
# below its thickness, and 30 / 15 / 10 µm cells give 18.9 / 18.0 / 16.9 µm at Δμ = 2.25 by
# HHJ); up to Δμ ≈ 1 meshes and bending methods agree to 2 %.
#
# A closed surface has no edges: six pinned displacement components at the poles and on the
# dorsal side remove the rigid motions (they carry no load: the active stresses and the
# pressure are self-equilibrated). The enclosed volume is held by a Lagrange multiplier, the
# pressure difference, solved together with u.

# %%
h = 30.0 if args.quick else 15.0
furrow = ventral_furrow(h, bending=args.bending, comm=comm)
problem, activity, volume = furrow.problem, furrow.activity, furrow.volume
say(
    f"{problem.solver.dofs} dofs on {comm.size} rank(s), bending {args.bending}, "
    f"volume {volume.target:.4g} µm³"
)

# %% [markdown]
# ## Activity ramp
# Continuation on the amplitude of Δμ; at each target we record the invagination depth,
# the inward displacement of the ventral midline point (0, 0, -B), and write the fields.

# %%
final = 1.0 if args.quick else 3.0
targets = final * (np.linspace(0.25, 1.0, 4) if args.quick else np.linspace(0.1, 1.0, 10))
output = io.ShellOutput(
    problem, out / "ventral_furrow.xdmf", delta_mu=activity(problem.state), append=args.restart
)
if not args.restart:
    output.write(0.0)
rows = io.read_csv(out / "ventral_furrow.csv", comm) if args.restart else []


def on_target(value, report):
    rows[:] = [row for row in rows if row["activity"] != value]  # a killed run may have written it
    depth = furrow.depth()
    rows.append(
        {
            "activity": value,
            "depth_um": depth,
            "pressure": volume.pressure,
            "snes_iterations": report.iterations,
            "dofs": report.dofs,
            "ranks": report.ranks,
            "wall_s": time.perf_counter() - t_start,
        }
    )
    say(f"activity {value:.3g}: invagination depth {depth:.4g} µm, pressure {volume.pressure:.3g}")
    output.write(value)
    io.write_csv(out / "ventral_furrow.csv", rows, comm)


continuation = problem.continuation(
    set_parameter=activity.set,
    log=say,
    control=solvers.StepControl(initial=0.1, maximum=0.25),
    checkpoint=out / "checkpoint",
)
continuation.run(targets, on_target=on_target, restart=args.restart)

# %% [markdown]
# ## The pictures
# The whole surface is gathered on rank 0 once (`plotting.surface_grid`), with Δμ and its
# displacement from the reference ellipsoid. It is coloured by the inward displacement (the
# displacement along the inward normal of the reference ellipsoid: red sinks, blue bulges),
# so the furrow shows as the sunken ventral stripe. `ventral_furrow.png` has four panels:
#
# - (a) the ventral side seen from below (alone, with its colour bar, in
#   `ventral_furrow_3d.png`) and (b) the half x > 0 seen from the cut at mid-length, where
#   the furrow dents the cut edge;
# - (c) the cross-section at mid-length (the plane x = 0, perpendicular to the long axis),
#   before (grey) and after (red), the constricting band (Δμ above half its peak) thick;
# - (d) the depth of the ventral midline against activity, from the CSV.

# %%
grid = plotting.surface_grid(
    problem.position(), activity(problem.state), name="Δμ", reference=problem.state.X
)
if comm.rank == 0:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    disp = grid.point_data["displacement"]
    X = grid.points - disp  # the reference ellipsoid, and its inward normal there
    inward = -X / np.array([A, B, B]) ** 2
    inward /= np.linalg.norm(inward, axis=1)[:, None]
    grid.point_data["inward displacement (µm)"] = np.sum(disp * inward, axis=1)
    depth, final_mu = rows[-1]["depth_um"], rows[-1]["activity"]
    shade = dict(name="inward displacement (µm)", clim=(-depth, depth), cmap="coolwarm")
    below = [(-0.6 * A, -1.2 * A, -2.6 * A), (0.0, 0.0, 0.0), (0.0, -2.6, 1.2)]  # x across
    plotting.render(
        grid,
        out / "ventral_furrow_3d.png",
        title=f"ventral furrow at Δμ = {final_mu:.3g}: depth {depth:.1f} µm",
        camera=below,
        **shade,
    )
    # for the composite: the same view and the posterior half cut away at x = 0
    plotting.render(grid, out / "view_below.png", camera=below, scalar_bar=False, **shade)
    half = plotting.flat_surface(grid).clip(normal=(-1, 0, 0))  # keeps x > 0
    cut_view = [(-2.0 * A, -1.0 * A, -1.1 * A), (0.5 * A, 0.0, -0.2 * B), (0.0, 0.0, 1.0)]
    plotting.render(half, out / "view_cut.png", camera=cut_view, scalar_bar=False, **shade)

    fig = plt.figure(figsize=(13, 10))
    panels = fig.add_gridspec(2, 3, height_ratios=[1, 1], width_ratios=[1, 1, 0.04])
    for k, (view, label) in enumerate(
        [
            ("view_below.png", "(a) the ventral side, seen from below"),
            ("view_cut.png", "(b) cut open at mid-length: the furrow in the cut face"),
        ]
    ):
        ax = fig.add_subplot(panels[0, k])
        image = mpimg.imread(out / view)
        ax.imshow(image[plotting.crop_box([image])])
        ax.set_title(label, fontsize=11)
        ax.axis("off")
    colours = matplotlib.cm.ScalarMappable(matplotlib.colors.Normalize(-depth, depth), "coolwarm")
    fig.colorbar(colours, cax=fig.add_subplot(panels[0, 2]), label=shade["name"])

    ax = fig.add_subplot(panels[1, 0])
    before = grid.copy()
    before.points = X
    segments, _ = plotting.section(before)
    plotting.plot_section(ax, segments, color="0.6", linewidth=2, label="before (Δμ = 0)")
    segments, dmu = plotting.section(grid, name="Δμ")
    plotting.plot_section(ax, segments, color="tab:red", linewidth=2, label="after")
    band = dmu > 0.5 * dmu.max()
    plotting.plot_section(
        ax, segments[band], color="tab:red", linewidth=6, label="constricting band"
    )
    ax.annotate(
        "",
        xy=(0.0, -B + depth),
        xytext=(0.0, -B),
        arrowprops=dict(arrowstyle="<->", color="k", shrinkA=0, shrinkB=0),
    )
    ax.text(0.0, -B + depth + 4.0, f"depth {depth:.1f} µm", ha="center", fontsize=9)
    ax.set_xlabel("y (µm)")
    ax.set_ylabel("z (µm), ventral side down")
    ax.set_title("(c) cross-section at mid-length (x = 0)")
    ax.legend(loc="center", fontsize=9)
    ax.grid(alpha=0.3)

    ax = fig.add_subplot(panels[1, 1:])
    ax.plot([0.0] + [r["activity"] for r in rows], [0.0] + [r["depth_um"] for r in rows], "o-")
    ax.set_xlabel("activity Δμ (ramp amplitude)")
    ax.set_ylabel("furrow depth (µm)")
    ax.set_title("(d) depth of the ventral midline against activity")
    ax.grid(alpha=0.3)
    fig.suptitle(
        f"ventral furrow: apical constriction of a band (ellipsoid {2 * A:.0f} × {2 * B:.0f} µm,"
        f" h = {h:g} µm, bending {args.bending})"
    )
    fig.tight_layout()
    fig.savefig(out / "ventral_furrow.png", dpi=90)
    plt.close(fig)
say(f"done in {time.perf_counter() - t_start:.1f} s: {out}")
