"""Concentration fields on a moving surface (Salbreux & Jülicher 2017, label
``ConcentrationBalanceEquation``; fluxes and rates of ``ConstitutiveEquationj``,
``ConstitutiveEquationr``).

A species has a concentration c per unit current area, carried by the surface flow, with a
flux j^i relative to the material, D∇c of diffusion and any law's (`laws.ActiveSurface.
fuel_flux`: the χ couplings), a turnover k(c0 − c) towards c0 and a user-given rate r(c):

    d/dt (c dS) = [∇_i(D ∂^i c) − ∇_i j^i + k (c0 − c) + r] dS    (per material element)

In the material (Lagrangian) frame of `dynamics.Flow` advection is exact: a mesh node is a
material point and c dS moves with it. Backward Euler over the step from x^n to x^{n+1},
per area of the mesh (J = dS/dS_mesh) and for every test function q:

    ∫ (c J − c^n J^n) q / Δt + J [D g^{ij} ∂_i c ∂_j q − j^i ∂_i q + k (c − c0) q − r q] = 0

With q = 1 the total ∫ c dS changes only by the turnover and the rate (diffusion and j
integrate to zero on a closed surface or with no flux through the edge), to round-off:
`Chemistry.total` (tests/test_chemistry.py: 1e-10 on a deforming surface). With
``mesh_motion="ale"`` the nodes then slide by δ in the surface, and c is remapped
conservatively: c is fixed in space while the mesh moves, d/dτ ∫ c q dS = −∫ c w·∇q dS for
nodes moving at w (with w = 0 on the boundary, where `dynamics.Flow` holds its nodes), so
over the slide

    ∫ c J q − ∫ c' J' q + ∫ c J δ^i ∂_i q = 0

(primes: before the slide, δ^i the convected components of δ on the new surface), again
exact for q = 1.

Coupling (a choice from the structure, stated in the note): staggered. The mechanics of a
step sees the concentrations at its start (the species' Functions, which laws use in their
coefficients: Δμ = f(c), η(c), ...), and the species then move with that step's flow. The
force balance of a viscous surface has no time derivative, so the coupling is explicit in
c and first order in Δt: on `mechanochemical-flat` the one-step growth rate
(a1 − a0)/(Δt a1) is (α − β)/(1 + αΔt) for the exact α − β (α the advective gain, β the
diffusion and turnover), and the threshold α = β is exact.
"""

from __future__ import annotations

import keyword
from collections.abc import Callable
from dataclasses import dataclass

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI

from fenics_active import compat
from fenics_active.geometry import SurfaceGeometry
from fenics_active.laws.base import CoefficientError, finite
from fenics_active.solvers import NewtonSolver


@dataclass
class Species:
    """A concentration field: ``name``, its ``initial`` value (a number or a function of the
    mesh position x, shape (3, N), as for ``Function.interpolate``), diffusivity D ≥ 0,
    turnover rate k ≥ 0 towards ``target`` c0, a rate ``reaction(c, state)`` (UFL, per unit
    area and time; None: none) and an extra flux ``flux(c, state)`` (contravariant
    components j^i in the cell's convected coordinates, e.g. a law's ``fuel_flux(state)``;
    None: none)."""

    name: str
    initial: float | Callable = 0.0
    diffusivity: float = 0.0
    turnover: float = 0.0
    target: float = 0.0
    reaction: Callable | None = None
    flux: Callable | None = None

    def __post_init__(self):
        if not (self.name.isidentifier() and not keyword.iskeyword(self.name)):
            raise ValueError(f"species name {self.name!r} is not a Python identifier")
        for k in ("diffusivity", "turnover", "target"):
            finite(f"{self.name}.{k}", getattr(self, k))
        for k in ("diffusivity", "turnover"):
            if getattr(self, k) < 0:
                raise CoefficientError(
                    f"species {self.name}: {k} = {getattr(self, k)} < 0 (it must dissipate)"
                )


def _covariant_gradient(f, mesh):
    """∂_i f along the cell's convected coordinates."""
    return ufl.Jacobian(mesh).T * ufl.grad(f)


class Chemistry:
    """The species' fields on ``mesh`` (Lagrange of ``degree``, the flow's): build it first,
    use ``chemistry[name]`` (a Function) in the laws' coefficients, then pass it to
    `dynamics.Flow`, which calls `bind`, `advance` after each converged mechanical step and
    `remap` after each ALE slide."""

    def __init__(self, mesh, species, degree: int = 2):
        names = [s.name for s in species]
        if len(set(names)) != len(names):
            raise ValueError(f"species names must differ, got {names}")
        self.species = list(species)
        self.degree = degree
        self.V = dolfinx.fem.functionspace(mesh, ("Lagrange", degree))
        self.fields, self.previous = {}, {}
        for s in self.species:
            f = dolfinx.fem.Function(self.V, name=s.name)
            self.fields[s.name], self.previous[s.name] = f, f.copy()
        self.reset()
        self._solvers, self._remaps, self._dx = {}, {}, ufl.dx(domain=mesh)
        self.history = []  # (species, SolveReport) of every solve

    def __getitem__(self, name) -> dolfinx.fem.Function:
        return self.fields[name]

    def reset(self) -> None:
        """Every field back to its initial value."""
        for s in self.species:
            f = self.fields[s.name]
            if callable(s.initial):
                f.interpolate(s.initial)
            else:
                finite(f"{s.name}.initial", s.initial)
                f.x.array[:] = s.initial
            if not self.V.mesh.comm.allreduce(bool(np.isfinite(f.x.array).all()), op=MPI.LAND):
                raise ValueError(f"species {s.name}: the initial concentration is not finite")
            self.previous[s.name].x.array[:] = f.x.array

    def bind(self, problem, x_lagrangian=None, x=None) -> None:
        """Build the transport solves on ``problem``'s state (the step from ref to cur) and,
        for ALE, the remap from the Function ``x_lagrangian`` to ``x``."""
        dx = self._dx = problem.measures.dx
        for s in self.species:
            self._solvers[s.name] = NewtonSolver(
                self._transport(s, problem.state, dx), self.fields[s.name], prefix=f"chem_{s.name}_"
            )
            if x is not None:
                self._remaps[s.name] = NewtonSolver(
                    self._remap_form(s.name, x_lagrangian, x, dx),
                    self.fields[s.name],
                    prefix=f"remap_{s.name}_",
                )

    def _constant(self, value):
        return dolfinx.fem.Constant(self.V.mesh, dolfinx.default_scalar_type(value))

    def _transport(self, s: Species, state, dx):
        """The residual of the module docstring for species ``s``."""
        c, c_n = self.fields[s.name], self.previous[s.name]
        q = ufl.TestFunction(self.V)
        J, J_n = state.cur.area_ratio, state.ref.area_ratio
        dq = _covariant_gradient(q, self.V.mesh)
        form = (c * J - c_n * J_n) * q / state.dt
        rate = []
        if s.diffusivity:
            dc = _covariant_gradient(c, self.V.mesh)
            rate.append(self._constant(s.diffusivity) * ufl.dot(dc, state.cur.g_inv * dq))
        if s.flux is not None:
            rate.append(-ufl.dot(s.flux(c, state), dq))
        if s.turnover:
            rate.append(self._constant(s.turnover) * (c - self._constant(s.target)) * q)
        if s.reaction is not None:
            rate.append(-s.reaction(c, state) * q)
        for r in rate:
            form = form + J * r
        return form * dx

    def _remap_form(self, name, x_lagrangian, x, dx):
        """The conservative remap of the module docstring, from x_lagrangian to x."""
        mesh = self.V.mesh
        c, c_old = self.fields[name], self.previous[name]
        q = ufl.TestFunction(self.V)
        new, old = SurfaceGeometry(mesh, x), SurfaceGeometry(mesh, x_lagrangian)
        delta = new.dual_basis().T * (x - x_lagrangian)  # δ^i
        slide = ufl.dot(delta, _covariant_gradient(q, mesh))
        return (c * new.area_ratio * (q + slide) - c_old * old.area_ratio * q) * dx

    def advance(self, log=None) -> None:
        """Solve every species over the mechanical step just converged; c^n ← c^{n+1}
        follows in `accept` (after an ALE remap, if any)."""
        for s in self.species:
            self._solve(s.name, self._solvers[s.name], log)

    def remap(self, log=None) -> None:
        """After an ALE slide: the concentrations on the moved nodes (conservative)."""
        for s in self.species:
            self.previous[s.name].x.array[:] = self.fields[s.name].x.array
            self._solve(s.name, self._remaps[s.name], log)

    def accept(self) -> None:
        """The step's concentrations become the start of the next."""
        for s in self.species:
            self.previous[s.name].x.array[:] = self.fields[s.name].x.array

    def undo(self) -> None:
        """Back to the step's start (a failed step)."""
        for s in self.species:
            self.fields[s.name].x.array[:] = self.previous[s.name].x.array

    def _solve(self, name, solver, log):
        report = solver.solve()
        self.history.append((name, report))
        if not report.converged:
            raise RuntimeError(f"species {name}: the transport solve failed ({report.line()})")
        if log:
            log(f"  {name}: {report.line()}")

    def total(self, name: str, state) -> float:
        """∫ c dS over the surface ``state.ref`` (after a step of `dynamics.Flow`: its
        present surface), on all ranks, with the quadrature of the transport (another rule
        integrates the non-polynomial J differently: 1e-9 on a shrinking tube)."""
        local = dolfinx.fem.assemble_scalar(
            compat.form(self.fields[name] * state.ref.area_ratio * self._dx)
        )
        return self.V.mesh.comm.allreduce(local, op=MPI.SUM)

    def functions(self) -> dict:
        """The fields and their step-start copies, for checkpoints."""
        return {
            **{f"c_{k}": f for k, f in self.fields.items()},
            **{f"c0_{k}": f for k, f in self.previous.items()},
        }
