# ---
# jupytext:
#   text_representation:
#     extension: .py
#     format_name: percent
# ---

# %% [markdown]
# # A contractile ring that makes itself
#
# A cell cortex whose active tension is set by a regulator (myosin, say) that the cortex's
# own flow carries (Mietke, Jülicher & Sbalzarini, PNAS 116, 29, 2019; Bois, Jülicher &
# Grill 2011 on a flat surface). Nothing prescribes where the tension is high: regions of
# high tension pull cortex, and regulator with it, towards themselves, diffusion and
# turnover smooth the regulator out, and above a critical activity the uniform state breaks
# up. Here a viscous sphere (η, η_b, a small bending viscosity and rigidity), friction with
# its surroundings (γ tangential, ξ normal: a stand-in for the cytoplasm and medium that
# Mietke et al. resolve), its volume held, and the tension ζΔμ0 c/(c + c0) of a regulator
# c with diffusivity D and turnover k (`chemistry.Species`), carried by the flow on an ALE
# mesh (`dynamics.Flow(..., chemistry=...)`). Paper labels: `ConstitutiveEquationtij`
# (ζΔμ), `ConcentrationBalanceEquation`.
#
# The regulator starts uniform up to 1 %: `--seed ring` (default) a slight equatorial
# excess, the axisymmetric setting of Mietke et al.'s computations; `--seed noise` random
# smooth noise. What happens (measured, see the README): from the ring seed the excess
# grows into a ring at the equator and the ring contracts, but as it contracts it slides
# towards a pole and closes there, not at the equator (in 3D nothing holds it in the
# middle: the furrow-position instability of Sedzinski et al., Nature 476, 462, 2011, and
# the up-down mode of the `cortex-ring` case); from noise the regulator gathers into one
# spot instead: the l = 1 pattern costs no shear on a sphere and outgrows the ring's l = 2
# (`docs/derivations/sphere_regulator_modes.py`). With `--regime friction` (friction
# dominating the shear viscosity, a normal friction that holds the shape, a switch-like
# tension c⁴/(c⁴ + c_s⁴) that saturates inside the ring) noise makes a ring, which holds
# and contracts while the cell lengthens into a capsule, from 0.92 R to 0.67 R by t ≈ 4,
# and stalls there (see the README): the ring constricts by a third, and the cell does not
# divide.
#
# Run: `mpirun -n 2 python demos/self_organised_constriction.py [--quick] [--seed noise]
# [--regime friction] [--restart]`. Output in `output/self_organised_constriction/`: XDMF
# (displacement, velocity, curvature, entropy production, regulator), CSV (ring radius and
# height, regulator, volume against time), PNG (frames and the ring radius against time). A
# checkpoint every 10 steps; `--restart` continues a killed run.

# %%
import argparse
import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import compat, io, plotting, solvers
from fenics_active.dynamics import MeshQualityError, TimeStepError
from fenics_active.scenes import self_organised

parser = argparse.ArgumentParser(description="a contractile ring that makes itself")
parser.add_argument("--quick", action="store_true", help="coarse mesh, the ring's formation")
parser.add_argument("--seed", choices=("ring", "noise"), default="ring")
parser.add_argument(
    "--regime",
    choices=("viscous", "friction"),
    default="viscous",
    help="self_organised.SPHERE, or SPHERE_FRICTION: l = 2 first and a ring from noise",
)
parser.add_argument(
    "--t-end", type=float, help="end time (1.5 with --quick, else 4 viscous, 6 friction)"
)
parser.add_argument("--restart", action="store_true", help="continue from the last checkpoint")
parser.add_argument("--out", default="output/self_organised_constriction")
args, _ = parser.parse_known_args()
comm = MPI.COMM_WORLD
say = solvers.root_print(comm)
out = pathlib.Path(args.out)
t_start = time.perf_counter()
h, t_end = (0.4, 1.5) if args.quick else (0.25, 4.0 if args.regime == "viscous" else 6.0)
t_end = args.t_end or t_end

# %% [markdown]
# ## The sphere, its laws and its regulator
# `scenes.self_organised.self_organised_sphere` builds the scene (parameters in
# `self_organised.SPHERE`: P = ζΔμ0 f'(c0) c0 = 12 against the flat surface's critical
# 8.4; on the sphere the l = 1 spot goes first, `docs/derivations/sphere_regulator_modes.py`).
# `--regime friction` takes `SPHERE_FRICTION` instead: friction γ = 10 ≫ 2η/R² and a
# normal friction ξ = 200 that holds the shape make l = 2 the fastest; a tension
# c⁴/(c⁴ + c_s⁴) with c_s = 0.8 c0 makes that pattern a ring rather than two polar caps, and
# its saturation keeps the ring from gathering into a spot along its length.

# %%
if args.regime == "friction":
    flow, chemistry = self_organised.self_organised_sphere(
        h, seed=args.seed, dt=0.002, max_dt=0.005, p=self_organised.SPHERE_FRICTION
    )
else:
    flow, chemistry = self_organised.self_organised_sphere(h, seed=args.seed)
c = chemistry["c"]
volume = flow.problem.constraints[0]
volume_form = compat.form(volume.value)
output, rows = io.resume(
    flow, out, "self_organised_constriction", args.restart, {"regulator": c}, needs=("frames.json",)
)
if args.restart:
    say(f"restarted at t = {flow.time:.4g} (step {flow.steps})")

# %% [markdown]
# ## What to measure
# The ring is where the regulator is high: the nodes above the middle of its range. Its
# axis is z for the ring seed; from noise it is the direction along which the regulator is
# lowest (the eigenvector of the smallest eigenvalue of the regulator's quadrupole
# Σ (c − c̄) n nᵀ about the centre of the surface's bounding box). The ring's radius is the
# high nodes' mean distance from that axis, its height their mean position along it (0 for
# a ring at the equator). Whether the high regulator is a ring at all: its quadrupole's
# ring-likeness (1 for a ring, 0 for two polar caps).

# %%


def quadrupole(xs, cs, centre):
    """The eigenvectors of Σ (c − c̄) n nᵀ (n the unit directions from the centre; columns,
    eigenvalues λ₁ ≤ λ₂ ≤ λ₃) and its ring-likeness (λ₂ − λ₁)/(λ₃ − λ₁): 1 for a ring
    (−1, ½, ½), 0 for two polar caps (−½, −½, 1), ½ for a saddle (−1, 0, 1)."""
    n = xs - centre
    n /= np.linalg.norm(n, axis=1)[:, None]
    values, vectors = np.linalg.eigh(np.einsum("k,ki,kj->ij", cs - cs.mean(), n, n))
    return vectors, (values[1] - values[0]) / (values[2] - values[0])


def ring_axis(vectors):
    if args.seed == "ring":
        return np.array([0.0, 0.0, 1.0])
    axis = vectors[:, 0]  # where the regulator is lowest
    return axis * np.sign(axis[np.argmax(abs(axis))])  # the same on every rank


def measures():
    x = flow.x.x.array.reshape(-1, 3)
    owned = flow.x.function_space.dofmap.index_map.size_local
    x, cv = x[:owned], c.x.array[:owned]
    xs, cs = np.concatenate(comm.allgather(x)), np.concatenate(comm.allgather(cv))
    centre = (xs.max(axis=0) + xs.min(axis=0)) / 2  # of the bounding box (nodes cluster)
    high = cs > (cs.max() + cs.min()) / 2
    vectors, ring_likeness = quadrupole(xs, cs, centre)
    axis = ring_axis(vectors)
    along = (xs - centre) @ axis
    rho = np.linalg.norm(xs - centre - along[:, None] * axis, axis=1)
    saved = flow.u.x.array.copy()
    flow.u.x.array[:] = 0.0
    vol = comm.allreduce(compat.assemble_scalar(volume_form), op=MPI.SUM)
    flow.u.x.array[:] = saved
    return {
        "time": flow.time,
        "ring_radius": float(rho[high].mean()),
        "ring_height": float(along[high].mean()),
        "ring_likeness": float(ring_likeness),
        "view": (centre, axis),
        "regulator_max": float(cs.max()),
        "regulator_min": float(cs.min()),
        "volume_change": vol / volume.target - 1,
    }


def record(entry=None):
    row = measures()
    view = row.pop("view")
    row.update(
        snes_iterations=entry.iterations if entry else 0,
        dofs=flow.problem.solver.dofs,
        ranks=comm.size,
        wall_s=time.perf_counter() - t_start,
    )
    rows.append(row)
    io.write_csv(out / "self_organised_constriction.csv", rows, comm)
    output.write(flow.time)
    return row, view


# %% [markdown]
# ## Run
# Backward Euler with step control; the run stops when the ring has contracted to 0.3 R,
# when the regulator exceeds 20 c0 (a collapsing spot), at `t_end`, or where the solver
# cannot go on (the step falls below its minimum; the last
# good state is on disk). Frames: the start, the ring when the regulator has doubled, the
# ring half contracted, the end (`--regime friction`, whose tension saturates: the start,
# the ring formed, the ring at 0.7 R, the end).

# %%
frames = []
REGULATOR = (0.5, 3.0)  # c / c0, one scale for every frame


def frame(label, view):
    """A side view centred on the surface, across the ring's axis, the regulator on one
    colour scale throughout."""
    centre, axis = view
    name = out / f"frame_{len(frames)}.png"
    side = np.cross([0.0, 1.0, 0.0] if abs(axis[1]) < 0.9 else [1.0, 0.0, 0.0], axis)
    side /= np.linalg.norm(side)
    camera = [tuple(centre + 6.0 * side), tuple(centre), tuple(axis)]
    plotting.snapshot(
        flow.x, name, scalar=c, name="regulator", camera=camera, clim=REGULATOR, scalar_bar=False
    )
    frames.append((str(name), label, flow.time))
    io.write_json(out / "frames.json", frames, comm)  # read back by `--restart`


triggers = [
    ("regulator doubled", lambda r: r["regulator_max"] > 2.0),
    ("ring half contracted", lambda r: r["ring_radius"] < 0.6),
]
if args.regime == "friction":  # its tension saturates: the regulator stays below 2 c0
    triggers = [
        ("ring formed", lambda r: r["ring_likeness"] > 0.95),
        ("ring at 0.7 R", lambda r: r["ring_radius"] < 0.7),
    ]
if args.restart:  # the frames up to the checkpoint, and the triggers not yet fired
    frames = [tuple(f) for f in io.read_json(out / "frames.json", comm) if f[2] <= flow.time + 1e-9]
    triggers = [t for t in triggers if not any(f[1].endswith(t[0]) for f in frames)]
    view = measures()["view"]
else:
    row, view = record()
    frame("t = 0", view)
try:
    # a spot instead of a ring (--seed noise) collapses: stop at 20 c0, the steps crawl there
    while (
        flow.time < t_end - 1e-9
        and rows[-1]["ring_radius"] > 0.3
        and rows[-1]["regulator_max"] < 20.0
    ):
        entry = flow.step()
        row, view = record(entry)
        say(
            entry.line() + f", ring radius {row['ring_radius']:.3f} at height "
            f"{row['ring_height']:.3f}, regulator {row['regulator_max']:.2f}"
        )
        if flow.steps % 10 == 0:
            flow.checkpoint(out / "checkpoint")
        if triggers and triggers[0][1](row):
            frame(f"t = {flow.time:.2f}: {triggers.pop(0)[0]}", view)
except (MeshQualityError, TimeStepError) as error:
    say(f"stopped: {error}")
if not frames or frames[-1][2] < flow.time:  # the end, unless a frame is of it already
    frame(f"t = {flow.time:.2f}: ring {rows[-1]['ring_radius']:.2f} R", view)

# %% [markdown]
# ## The picture
# The frames side by side (`plotting.film`), coloured by the regulator on one scale, above
# the ring's radius and height against time and, on the right axis, the regulator's maximum;
# dashed lines mark the frames' times.

# %%
if comm.rank == 0:
    t = [r["time"] for r in rows]
    plotting.film(
        [(name, label) for name, label, _ in frames],
        [
            (t, [r["ring_radius"] for r in rows], "ring radius / R"),
            (t, [r["ring_height"] for r in rows], "ring height above the centre / R"),
        ],
        out / "self_organised_constriction.png",
        title=f"a ring that makes itself (seed: {args.seed}, {args.regime}), side views",
        xlabel="time (viscous units)",
        ylabel="ring radius, height / R",
        colorbar=("regulator c / c0", REGULATOR, "viridis"),
        markers=[t_frame for _, _, t_frame in frames],
        right=[(t, [r["regulator_max"] for r in rows], "max regulator / c0")],
        right_label="max regulator / c0",
    )
say(f"done in {time.perf_counter() - t_start:.1f} s: {out}")
