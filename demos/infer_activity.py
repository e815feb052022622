# ---
# jupytext:
#   text_representation:
#     extension: .py
#     format_name: percent
# ---

# %% [markdown]
# # Activity inferred from shapes: where did the sheet constrict?
#
# The inverse of `apical_constriction_sheet.py`. There, a known band of apical constriction
# (an active bending moment $\bar m^{ij}_a = \zeta_c\Delta\mu\,g^{ij}$, Salbreux & Jülicher
# 2017, label `ConstitutiveEquationmij`) folds a flat strip. Here we are given only the folded
# shape, the positions of tracked material points, with measurement noise, and ask for the
# band: its amplitude $\Delta\mu_0$, half-width $w$ and centre $c$,
#
# $$\Delta\mu(X) = \Delta\mu_0\,\tfrac12\left(1 - \tanh\frac{|X - c| - w}{\ell}\right),
# \qquad \ell = 0.3 \text{ (known)}.$$
#
# The parameters minimise the misfit $M(p) = \frac{1}{2N}\sum_k |x_k(p) - x_k^{\rm obs}|^2$
# between the computed and the observed node positions, by L-BFGS-B (scipy) with the exact
# gradient of the discrete problem from one adjoint solve per iterate
# (`fenics_active.inference`: $J^T\lambda = \partial m/\partial u$,
# $dM/dp = -\lambda^T\,\partial R/\partial\Delta\mu\;\partial\Delta\mu/\partial p$).
#
# Run: `mpirun -n 2 python demos/infer_activity.py [--quick] [--out DIR]`.
# Output in `output/infer_activity/`: `recovery.csv` (noise level, recovered against true
# parameters, relative error, optimiser iterations, cost in forward-solve equivalents) and
# `infer_activity.png` (true against recovered Δμ; observed against fitted shape).

# %%
import argparse
import os
import pathlib
import time

import numpy as np
from mpi4py import MPI

from fenics_active import inference, io, solvers

parser = argparse.ArgumentParser(description="infer a band of apical constriction from shapes")
parser.add_argument("--quick", action="store_true", help="coarse mesh, three noise levels")
parser.add_argument("--out", default="output/infer_activity")
args, _ = parser.parse_known_args()
comm = MPI.COMM_WORLD
say = solvers.root_print(comm)
out = pathlib.Path(args.out)
io.prepare_folder(out / "recovery.csv", comm)
t_start = time.perf_counter()

# %% [markdown]
# ## The sheet
# The scene of `apical_constriction_sheet.py` (strip 10 × 1, thickness 0.1, clamped at
# x = 0, plane strain), with Δμ a P2 Function whose nodal values the pattern sets, and
# $\zeta_c = F_1 + F_2$: Δμ = 1 bends the band into a radius of 1.

# %%
nx = 10 if args.quick else 20
problem, delta_mu = inference.folding_sheet(nx=nx, comm=comm)
band = inference.BandProfile(edge=0.3)
say(f"{problem.solver.dofs} dofs on {comm.size} rank(s), {time.perf_counter() - t_start:.1f} s")

# %% [markdown]
# ## The observed shape
# The true band, Δμ₀ = 0.5 (a fold of 2wΔμ₀ = 1 rad) over 4 ≤ x ≤ 6, solved from the flat
# sheet on a mesh twice as fine as the one of the inversion (so the data are not made by
# the model that fits them: no "inverse crime"), its displacement interpolated to the
# nodes of the inversion's mesh. The observed positions are those nodes' positions plus
# Gaussian noise of standard deviation σ on each coordinate (the sheet is 10 long, its free
# end rises by about 3). The wall time of one forward solve from the flat sheet to the true
# band on the inversion's mesh is the unit of cost below.

# %%
p_true = np.array([0.5, 1.0, 5.0])
fine, fine_mu = inference.folding_sheet(nx=2 * nx, comm=comm, prefix="observed_")
zeros = np.zeros(3 * fine.V.dofmap.index_map.size_local)
inference.Inversion(fine, fine_mu, band, inference.NodalMisfit(fine, zeros)).solve_state(p_true)
observed_u = inference.transfer(fine.u, problem.V)
misfit = inference.NodalMisfit(problem, np.zeros(3 * problem.V.dofmap.index_map.size_local))
true_positions = misfit.X + observed_u.x.array[: len(misfit.X)]
inversion = inference.Inversion(problem, delta_mu, band, misfit)
t0 = time.perf_counter()
inversion.solve_state(p_true)
one_forward_s = time.perf_counter() - t0
one_forward_iterations = inversion.costs.newton_iterations
misfit.observed = true_positions
say(
    f"one forward solve: {one_forward_iterations} Newton iterations, "
    f"{one_forward_s:.2f} s; the same band on the coarse mesh is "
    f"{np.sqrt(2 * misfit.value()):.2e} (RMS) from the fine mesh's shape"
)
noise_levels = (0.0, 0.03, 0.1) if args.quick else (0.0, 0.01, 0.03, 0.1, 0.3)

# %% [markdown]
# ## Recovery at each noise level
# Every inversion starts from the flat sheet and the same wrong guess (a band half as strong,
# 1.5 times as wide, shifted by 1), inside bounds that keep the band on the sheet. The
# amplitude and the width are optimised as logarithms: the fold angle 2wΔμ₀ fixes their
# product well and their ratio poorly, a curved valley that is straight in logarithms.
# Beside each recovered parameter the table gives the error the noise alone implies (one
# standard deviation, linearised: σ√diag((SᵀS)⁻¹) with S = du/dp), and the cost: forward
# and adjoint solves, Newton iterations, and their wall time in units of one forward solve
# (the first guess is far, but each state solve starts from the last one).

# %%
p0 = np.array([0.25, 1.5, 4.0])
bounds = [(0.05, 2.0), (0.3, 3.0), (1.5, 8.5)]
rows, fits = [], {}
for k, sigma in enumerate(noise_levels):
    misfit.observed = true_positions + inference.position_noise(problem.V, sigma, seed=k)
    problem.solver.restore(0 * problem.solver.save())
    inversion.costs = inference.Costs()
    t0 = time.perf_counter()
    result = inference.minimise(inversion, p0, bounds, log=(0, 1))
    inversion.value(result.x)
    error = np.abs(result.x / p_true - 1)
    spread = inversion.standard_errors(result.x, sigma) / p_true  # relative, one s.d.
    rows.append(
        {
            "noise_sigma": sigma,
            **{f"{n}_true": v for n, v in zip(band.names, p_true, strict=True)},
            **dict(zip(band.names, result.x, strict=True)),
            **{f"{n}_rel_error": e for n, e in zip(band.names, error, strict=True)},
            **{f"{n}_rel_std": e for n, e in zip(band.names, spread, strict=True)},
            "rms_fit": float(np.sqrt(2 * result.fun)),
            "optimiser_iterations": result.nit,
            "evaluations": result.nfev,
            "forward_solves": inversion.costs.forward,
            "adjoint_solves": inversion.costs.adjoint,
            "newton_iterations": inversion.costs.newton_iterations,
            "forward_equivalents": inversion.costs.equivalents(one_forward_s),
            "forward_s": inversion.costs.forward_s,
            "adjoint_s": inversion.costs.adjoint_s,
            "one_forward_s": one_forward_s,
            "wall_s": time.perf_counter() - t0,
            "dofs": problem.solver.dofs,
            "ranks": comm.size,
        }
    )
    fits[sigma] = (misfit.observed.copy(), inference.owned_positions(problem), result.x)
    say(
        f"σ = {sigma:g}: Δμ₀ {result.x[0]:.4f}, w {result.x[1]:.4f}, c {result.x[2]:.4f} "
        f"(errors {', '.join(f'{e:.1e}' for e in error)}; expected from the noise "
        f"{', '.join(f'{e:.1e}' for e in spread)}), {result.nit} iterations, "
        f"{rows[-1]['forward_equivalents']:.1f} forward-solve equivalents"
    )
io.write_csv(out / "recovery.csv", rows, comm)

# %% [markdown]
# ## The picture
# Left: Δμ along the sheet, the first guess, the true band and the band recovered at each
# noise level. Right: the sheet seen from the side at the largest noise level, observed
# points, the fitted shape and the true one. Rank 0 gathers the node positions and writes
# the PNG (to a temporary name first).


# %%
def on_rank0(a):
    """The owned rows of every rank, (n, 3), on rank 0 (None elsewhere)."""
    parts = comm.gather(np.asarray(a).reshape(-1, 3), root=0)
    return np.concatenate(parts) if comm.rank == 0 else None


rest = on_rank0(misfit.X)
sigma = max(fits)
observed, fitted, true = (on_rank0(a) for a in (*fits[sigma][:2], true_positions))
if comm.rank == 0:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = np.linspace(0.0, 10.0, 400)
    line = np.stack([x, 0 * x, 0 * x], 1)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    left.plot(x, band.values(line, p0), ":", color="0.5", label="first guess")
    left.plot(x, band.values(line, p_true), "k-", lw=3, label="true")
    for s, (_, _, p) in fits.items():
        left.plot(x, band.values(line, p), "--", label=f"recovered, σ = {s:g}")
    left.set_xlabel("position along the sheet x")
    left.set_ylabel("activity Δμ (apical constriction)")
    left.set_title("where the sheet constricts")
    left.legend(fontsize=8)
    edge = np.flatnonzero(np.abs(rest[:, 1]) < 1e-9)  # one long edge, in material order
    edge = edge[np.argsort(rest[edge, 0])]
    right.plot(*observed[:, [0, 2]].T, ".", color="0.6", ms=3, label=f"observed, σ = {sigma:g}")
    right.plot(*true[edge][:, [0, 2]].T, "k-", lw=3, label="true")
    right.plot(*fitted[edge][:, [0, 2]].T, "r--", lw=2, label="fitted")
    right.set_aspect("equal")
    right.set_xlabel("x")
    right.set_ylabel("height z")
    right.set_title("the folded sheet, side view")
    right.legend(fontsize=8)
    fig.tight_layout()
    part = out / "infer_activity.part.png"
    fig.savefig(part, dpi=120)
    os.replace(part, out / "infer_activity.png")
say(f"done in {time.perf_counter() - t_start:.1f} s: {out}")
