"""The cortex problem of active-viscous-shell (da Rocha, Bleyer & Turlier, JMPS 2022), as
fenics_active states it (issue 13, item 3; the anchor's problem is written down in
docs/derivations/cortex_side_by_side.md, whose section numbers are cited here).

An eighth of the unit sphere (x, y, z ≥ 0, `geometries.curved.sphere_octant`, the anchor's
gmsh geometry and point sizes: 1,246 cells), symmetry planes on its three edges, the
division plane y = 0. A viscous cortex of thickness T (a field), 3D viscosity μ:

* membrane viscosities η = 2μT, η_b = 6μT and bending viscosities η_c = μT³/6,
  η_cb = μT³/2 (`laws.ViscousSurface`; the anchor's stationarity of its functional doubles
  the 4μT 𝒜:Δ it writes, section 2.1, and likewise (μT³/3) 𝒜:Ω, section 2.2);
* an isotropic tension ζ(y) T/2 + 2μ(k_d T − v_p) (`laws.ActiveSurface`, ζ = 1): the
  active tension with the Gaussian band ζ(y) = ζ_b + (ζ_p − ζ_b) exp(−y²/2σ²) fixed in space
  (evaluated at the step's start, as the anchor does) and the turnover tension (sections
  2.3, 2.4);
* the thickness carried by the flow (its dilution exact, `chemistry.Species`) with turnover
  k_d (T* = v_p/k_d) and the anchor's curvature term: d(T dS)/dt = [v_p − k_d T + v_p H T] dS,
  H the mean curvature, 1/R on a sphere with outward normal (section 2.4: the anchor writes
  −v_p H T with its H = −1/R);
* the enclosed volume held by a pressure (`constraints.EnclosedVolume(planes=(0, 1, 2))`,
  exact in the new position; the anchor linearises it, section 4).

Left out, and why: the anchor's nematic order (section 2.5) — fenics_active has no nematic
field; the comparison is with the anchor run with its nematic coupling ν = 0 and its inverse
susceptibility χ = 10⁶ (the order then stays below 10⁻⁶ and its stresses vanish), which
the anchor script takes as ``ANCHOR_SET``; the O(T³) thick-shell couplings and active
moment (section 2.2: ≈10⁻⁵ against the membrane terms); the transverse-shear penalty
(fenics_active's shell is Kirchhoff–Love, the limit the penalty approximates); the
confinement (section 2.6: it acts beyond r = 2.2, never reached). Discretisation
differences: P2 geometry (the anchor moves flat triangles), backward Euler in the
position (the anchor moves the mesh by forward Euler after the solve), no remeshing: the
nodes slide in the surface (ALE, `ale.TangentialSmoothing`; those of the symmetry edges
along their edges) where the anchor remeshes every 2 steps. Moving the nodes with the
material instead (``mesh_motion="lagrangian"``) degenerates the cells by t = 2.3 (quality
0.1, furrow 0.70).

`cortex_octant` builds the scene; `furrow_radius` measures as the anchor does, (2/π) × the
length of the edge in the plane y = 0.
"""

from __future__ import annotations

import numpy as np
import ufl
from mpi4py import MPI

from fenics_active.boundary import Symmetry
from fenics_active.chemistry import Chemistry, Species
from fenics_active.constraints import EnclosedVolume
from fenics_active.dynamics import Flow
from fenics_active.laws import ActiveSurface, ViscousSurface
from fenics_active.patterns import Activity
from fenics_active.validation import RunStats, record, register
from geometries import curved

# The anchor's Examples/Cytokinesis/config.conf (section 2), R0 = 1; Δt its time step; h its
# mesh sizes at the pole and on the rim; `stop` the furrow radius the comparison runs to.
ANCHOR_CORTEX = dict(
    mu=1.0, T0=0.02, kd=4.0, vp=0.08, zeta_peak=20.0, zeta_basal=1.0, sigma=0.15,
    dt=0.02, h_pole=0.1, h_rim=0.04, stop=0.3,
)  # fmt: skip

# Newton's matrix and its factorisation kept across iterations and steps until an iteration
# contracts the residual by less than 4 (`solvers.NewtonSolver`, "jacobian_reuse").
REUSED_JACOBIAN = {"jacobian_reuse": 0.25}


def cortex_octant(
    comm=None, p=ANCHOR_CORTEX, mesh_motion="ale", h_scale=1.0, dt=None, options=None
):
    """(flow, chemistry) of the module docstring's problem, not yet stepped; ``h_scale``
    multiplies both mesh sizes; ``dt`` (default the anchor's) is the fixed time step."""
    comm = comm or MPI.COMM_WORLD
    surface = curved.sphere_octant(
        1.0, p["h_pole"] * h_scale, p["h_rim"] * h_scale, order=2, comm=comm
    )
    mu, kd, vp = p["mu"], p["kd"], p["vp"]
    thickness = Species(
        "T",
        initial=p["T0"],
        turnover=kd,
        target=vp / kd,
        reaction=lambda c, state: vp * state.cur.mean_curvature * c,
    )
    chemistry = Chemistry(surface.mesh, [thickness])
    T = chemistry["T"]

    def tension(X):
        band = ufl.exp(-(X[1] ** 2) / (2 * p["sigma"] ** 2))
        zeta = p["zeta_basal"] + (p["zeta_peak"] - p["zeta_basal"]) * band
        return zeta * T / 2 + 2 * mu * (kd * T - vp)

    laws = [
        ViscousSurface(eta=2 * mu * T, eta_b=6 * mu * T, eta_c=mu * T**3 / 6, eta_cb=mu * T**3 / 2),
        ActiveSurface(Activity(tension, frame="current"), zeta=1.0),
    ]
    planes = [
        Symmetry(curved.PLANE_X, 0),
        Symmetry(curved.PLANE_Y, 1),
        Symmetry(curved.PLANE_Z, 2),
    ]
    flow = Flow(
        surface,
        laws,
        dt or p["dt"],
        boundary=planes,
        constraints=[EnclosedVolume(planes=(0, 1, 2))],
        max_dt=dt or p["dt"],
        mesh_motion=mesh_motion,
        chemistry=chemistry,
        options=options,
    )
    return flow, chemistry


def furrow_radius(flow) -> float:
    """(2/π) × the length of the surface's edge in the plane y = 0 (the anchor's measure),
    from the polyline through its nodes (P2: vertices and mid-edge nodes) in angular order."""
    x = flow.x.x.array.reshape(-1, 3)
    owned = flow.x.function_space.dofmap.index_map.size_local
    scale = float(np.abs(x).max()) if x.size else 1.0
    on = x[:owned][np.abs(x[:owned, 1]) < 1e-12 * max(scale, 1.0)]
    pts = np.concatenate(flow.x.function_space.mesh.comm.allgather(on))
    pts = pts[np.argsort(np.arctan2(pts[:, 2], pts[:, 0]))]
    return float(2 / np.pi * np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


# The axisymmetric solution of the same problem (docs/derivations/cortex_octant_axisymmetric.py:
# the meridian from the pole to the division plane, backward Euler, Δt = 0.02, N = 800
# elements): {t: furrow radius}. N = 400 moves them by ≤ 2.0e-4 (relative), N = 100 by
# ≤ 4.0e-3.
CORTEX_OCTANT_AXISYMMETRIC = {
    0.5: 0.8783006, 1.0: 0.8060084, 2.0: 0.7178794, 3.0: 0.6644101, 4.0: 0.6249831,
}  # fmt: skip


@register("cortex-octant")
def cortex_octant_case(level: str):
    """The furrow radius of the cortex side by side's problem (`cortex_octant`, ALE, the
    anchor's time step Δt = 0.02) against its axisymmetric solution with the same scheme
    and Δt (`CORTEX_OCTANT_AXISYMMETRIC`), an independent 1D code: full, the anchor's mesh,
    the Jacobian kept across steps as the demo runs it, at t = 1, 2, 3, 4; coarse, both
    mesh sizes doubled and Newton's matrix fresh in every iteration (its records are
    compared across rank counts), at t = 0.5 and 1. Measured (2026-12-23): full ≤ 3.4e-4
    (tolerance 2e-3), and up to t = 10 ≤ 3.1e-3, 1.4e-2 at t = 14 (where the 1D solution's
    own N = 400 → 800 change is 5.1e-3); coarse ≤ 1.2e-5 (tolerance 1e-3). The anchor's own
    run is 4.0 % below this reference at t = 4; the 1D solution stepped as the anchor steps
    (forward Euler in the geometry) 1.4 % (README, the cortex side by side). Sensitivity
    (coarse, t = 1): ζ_p 10 % larger moves the radius by −2.2 %, k_d 10 % larger by +0.48 %."""
    h_scale, times, tol, options = (
        (1.0, (1.0, 2.0, 3.0, 4.0), 2e-3, REUSED_JACOBIAN)
        if level == "full"
        else (2.0, (0.5, 1.0), 1e-3, None)
    )
    stats = RunStats()
    flow, _ = cortex_octant(h_scale=h_scale, options=options)
    radius = {}
    while flow.time < times[-1] - 1e-9:
        flow.step()
        radius[round(flow.time, 9)] = furrow_radius(flow)
    stats.iterations = sum(r.iterations for r in flow.history)
    stats.dofs = flow.problem.solver.dofs
    stats.stop()
    return [
        record(
            "cortex-octant",
            f"furrow radius at t = {t:g} (axisymmetric reference)",
            radius.get(t, np.nan),
            CORTEX_OCTANT_AXISYMMETRIC[t],
            tol,
            stats,
        )
        for t in times
    ]
