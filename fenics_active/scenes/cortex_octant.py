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
length of the edge in the plane y = 0. Used by `demos/cortex_side_by_side.py` and the
validation case `cortex-octant` (`validation.cortex_octant`).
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
