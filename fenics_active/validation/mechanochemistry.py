"""Validation of a surface whose activity is carried by its own flow (issue 12, item 4).

``mechanochemical-flat``: the active fluid of Bois, Jülicher & Grill (PRL 106, 028103, 2011)
in the paper's notation. A flat viscous surface (η, η_b) on a substrate (tangential friction
γ) has the active tension ζΔμ with Δμ = Δμ0 c/c0 set by a regulator c
(`chemistry.Species`: diffusivity D, turnover k towards c0) that the flow carries. For
c = c0 + δc cos(qx), the force balance (η + η_b) ∂_x² v − γ v + ζ ∂_x Δμ = 0 and the
transport ∂_t δc = −c0 ∂_x v + D ∂_x² δc − k δc give the growth rate

    σ(q) = P q² / ((η + η_b) q² + γ) − D q² − k,   P = ζ Δμ0

(Bois et al.'s, with their f'(c0) c0 = 1 for the linear f here and their η = η + η_b), and
the surface is unstable at some q iff P > P_c = (√(Dγ) + √(k(η + η_b)))², first at
q*² = √(kγ / (D(η + η_b))). The strip [0, π/q] × [0, w] with symmetry planes on its edges
carries the mode exactly (v_x = 0 and ∂_x c = 0 where cos qx has its extrema); a normal
friction ξ keeps the flat surface's normal direction determined (no normal flow arises).

One step of Δt from c0 (1 + 1e-3 cos qx) gives the amplitudes a0, a1 of the mode and
σ = (a1 − a0)/(Δt a1). The step is staggered (`chemistry`): the flow of the step sees the
concentration at its start, so the measured rate is (α − β)/(1 + αΔt) for the exact
σ = α − β (α = P q²/(...), β = D q² + k): a bias of αΔt ≤ 3e-3 at Δt = 1e-3, inside the
2 % asked, and none at all in the threshold (σ = 0 iff α = β), found by bisection on Δμ0.
"""

from __future__ import annotations

import numpy as np
import ufl
from mpi4py import MPI

from fenics_active import fields
from fenics_active.boundary import Symmetry
from fenics_active.chemistry import Chemistry, Species
from fenics_active.dynamics import Flow
from fenics_active.laws import ActiveSurface, ViscousSurface
from fenics_active.laws.base import as_ufl
from fenics_active.loads import NormalFriction, TangentialFriction
from fenics_active.validation import RunStats, record, register
from geometries import flat

BJG = dict(eta=1.0, eta_b=1.0, gamma=2.0, D=0.5, k=0.25, zeta=1.0, c0=1.0, xi=1.0)


def bjg_rate(q: float, P: float, p=BJG) -> float:
    """σ(q) of the module docstring."""
    eta = p["eta"] + p["eta_b"]
    return P * q**2 / (eta * q**2 + p["gamma"]) - p["D"] * q**2 - p["k"]


def bjg_threshold(p=BJG) -> tuple[float, float]:
    """(P_c, q*): the critical activity and the wavenumber that goes first."""
    eta = p["eta"] + p["eta_b"]
    P = (np.sqrt(p["D"] * p["gamma"]) + np.sqrt(p["k"] * eta)) ** 2
    return P, (p["k"] * p["gamma"] / (p["D"] * eta)) ** 0.25


class RegulatorMode:
    """One concentration mode of wavenumber q on a strip of nx × 2 second-order cells."""

    def __init__(self, q, nx, dt, dmu=0.0, amplitude=1e-3, comm=None, p=BJG):
        comm = comm or MPI.COMM_WORLD
        self.q, self.L = q, np.pi / q
        surface = flat.rectangle(self.L, 2 * self.L / nx, nx, 2, order=2, comm=comm)
        c0 = p["c0"]
        regulator = Species(
            "c",
            initial=lambda x: c0 * (1 + amplitude * np.cos(q * x[0])),
            diffusivity=p["D"],
            turnover=p["k"],
            target=c0,
        )
        self.chemistry = Chemistry(surface.mesh, [regulator])
        self.dmu = as_ufl(float(dmu), surface.mesh)
        laws = [
            ViscousSurface(eta=p["eta"], eta_b=p["eta_b"]),
            ActiveSurface(self.dmu * self.chemistry["c"] / c0, zeta=p["zeta"]),
        ]
        planes = [
            Symmetry(flat.LEFT, 0),
            Symmetry(flat.RIGHT, 0),
            Symmetry(flat.BOTTOM, 1),
            Symmetry(flat.TOP, 1),
        ]
        loads = [TangentialFriction(p["gamma"]), NormalFriction(p["xi"])]
        self.flow = Flow(surface, laws, dt, boundary=planes, loads=loads, chemistry=self.chemistry)
        X = ufl.SpatialCoordinate(surface.mesh)
        self._mode = ufl.cos(q * X[0])
        self._norm = fields.integral(self._mode**2, surface.mesh)
        self.c0 = c0

    def amplitude(self) -> float:
        """The cos qx amplitude of c − c0 (material coordinates; the same as the spatial
        one to first order, c0 being uniform)."""
        mesh = self.flow.x.function_space.mesh
        return fields.integral((self.chemistry["c"] - self.c0) * self._mode, mesh) / self._norm

    def rate(self, dmu) -> tuple[float, int]:
        """(σ, SNES iterations) of one step from the initial mode at Δμ0 = dmu."""
        self.flow.reset()
        self.dmu.value = dmu
        a0 = self.amplitude()
        step = self.flow.step()
        a1 = self.amplitude()
        return (a1 - a0) / (float(self.flow.history[-1].dt) * a1), step.iterations


def _threshold(run, lo, hi, stats, rtol=1e-6):
    """Δμ0 where σ = 0, by bisection between a stable ``lo`` and an unstable ``hi``."""
    for _ in range(40):
        mid = (lo + hi) / 2
        sigma, its = run.rate(mid)
        stats.iterations += its
        lo, hi = (mid, hi) if sigma < 0 else (lo, mid)
        if hi - lo < rtol * hi:
            break
    return (lo + hi) / 2


@register("mechanochemical-flat")
def mechanochemical_flat(level: str):
    """Growth rates at q = 0.5, 1, 2 for P = 1.5 (stable) and 6 (unstable), each ≤ 2 %, and
    the critical activity at q* against P_c (≤ 2 %; full: 16 cells along the strip,
    coarse: 8)."""
    nx = 16 if level == "full" else 8
    stats = RunStats()
    out = []
    for P, regime in ((1.5, "stable"), (6.0, "unstable")):
        for q in (0.5, 1.0, 2.0):
            run = RegulatorMode(q, nx, 1e-3)
            sigma, its = run.rate(P / BJG["zeta"])
            stats.iterations += its
            stats.dofs = run.flow.problem.solver.dofs
            out.append((f"growth rate {regime}, q = {q:g}", sigma, bjg_rate(q, P)))
    P_c, q_star = bjg_threshold()
    run = RegulatorMode(q_star, nx, 1e-3)
    threshold = _threshold(run, 0.5 * P_c, 2.0 * P_c, stats) * BJG["zeta"]
    out.append((f"critical activity zeta dmu0 at q* = {q_star:.4f}", threshold, P_c))
    stats.stop()
    return [record("mechanochemical-flat", q, v, ref, 2e-2, stats) for q, v, ref in out]
