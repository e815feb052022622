"""Pseudo-arc-length continuation (Keller 1977): equilibrium paths through limit points.

Load control fails at a limit point, where the load passes through a maximum and the
tangent stiffness becomes singular: past it the path turns back in the load, and a shell
that snaps through jumps to a distant branch. Here the path y(s) = (u(s), λ(s)) of
R(u, λ) = 0 is followed by its arc length s in the scaled norm

    ⟨y, y'⟩ = u·u'/U² + λ λ'        (U: |u| of the linear response to λ = 1),

so that displacement and load weigh alike at the start. From a converged point y0 with
unit tangent τ the next point solves, from the predictor y0 + Δs τ,

    R(u, λ) = 0,    ⟨τ, y − y0⟩ − Δs = 0,

by the bordered Newton solver with p = λ: B = ∂R/∂λ, C = τ_u/U², D = τ_λ (the bordered
system stays regular at a limit point, where A alone is singular). The tangent at the new
point solves A z = ∂R/∂λ, τ ∝ (−z, 1), oriented along the previous tangent. The load
vector ∂R/∂λ = R(u, λ + 1) − R(u, λ) is exact for residuals affine in λ (every load of
`loads`, active amplitudes). Convergence is judged against the load's residual:
|R| ≤ rtol max(|λ ∂R/∂λ|, |R_0|).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import dolfinx
import numpy as np

from fenics_active import compat
from fenics_active.solvers.bordered import BorderedNewtonSolver
from fenics_active.solvers.continuation import ContinuationError
from fenics_active.solvers.report import SolveReport


class ArcLengthSolver(BorderedNewtonSolver):
    """The bordered Newton solver on (u, λ) with the arc-length condition.

    ``set_parameter(λ)`` puts λ into the residual (a problem's load factor); ``parameter``
    is its present value. `ArcLength` drives it; `start`, `predict` and `advance_tangent`
    are its steps."""

    def __init__(
        self,
        residual,
        u,
        set_parameter,
        parameter=0.0,
        bcs=(),
        prefix="arc_",
        options=None,
        nodal_loads=None,
        operators=(),
    ):
        self.set_parameter, self.lam = set_parameter, float(parameter)
        super().__init__(residual, u, 1, bcs, prefix, options, nodal_loads, operators)
        V = u.function_space
        self.tau_u = dolfinx.fem.Function(V)  # the tangent's displacement part
        self.origin = dolfinx.fem.Function(V)  # u0 of the step
        self.tau_lam, self.lam0, self.ds, self.U = 1.0, self.lam, 0.0, 1.0
        self.f = self.b.duplicate()

    # --- the hooks of the bordered solver ----------------------------------------------
    def extras(self) -> np.ndarray:
        return np.array([self.lam])

    def set_extras(self, p) -> None:
        self.lam = float(p[0])
        self.set_parameter(self.lam)

    def extra_residual(self) -> np.ndarray:
        u, u0, tau = (compat.petsc_vec(w) for w in (self.u, self.origin, self.tau_u))
        du = (u.dot(tau) - u0.dot(tau)) / self.U**2
        return np.array([du + self.tau_lam * (self.lam - self.lam0) - self.ds])

    def border(self):
        self.load_vector()
        tau = compat.petsc_vec(self.tau_u).copy()
        tau.scale(1.0 / self.U**2)
        return [self.f.copy()], [tau], np.array([[self.tau_lam]])

    # --- the path ------------------------------------------------------------------------
    def load_vector(self):
        """∂R/∂λ at the present u into ``self.f``."""
        x = self.b.duplicate()
        x.array[:] = compat.petsc_vec(self.u).array_r
        r1 = self.b.duplicate()
        self.set_parameter(self.lam + 1.0)
        self._residual(self.snes, x, r1)
        self.set_parameter(self.lam)
        self._residual(self.snes, x, self.f)
        self.f.aypx(-1.0, r1)  # f = r1 - f
        self.f.array[self.bc_owned] = 0.0
        return self.f

    def _tangent_direction(self):
        """z with A z = ∂R/∂λ at the present state (A assembled here)."""
        self._assemble_jacobian(self.A)
        self.inner.setOperators(self.A)
        self.inner.setUp()
        z = self.f.duplicate()
        self.inner.solve(self.load_vector(), z)
        return z

    def start(self):
        """Scale and first tangent at the present (converged) state."""
        z = self._tangent_direction()
        size = z.norm()
        if not (np.isfinite(size) and size > 0):
            raise ValueError("the parameter does not load the problem: ∂R/∂λ = 0")
        self.U = size
        self._set_tangent(z, orientation=1.0)

    def advance_tangent(self):
        """The tangent at the new point, oriented along the previous one."""
        old_u = compat.petsc_vec(self.tau_u).copy()
        old_lam = self.tau_lam
        z = self._tangent_direction()
        # ⟨(−z, 1), τ_old⟩ decides the orientation
        self._set_tangent(z, orientation=np.sign(-z.dot(old_u) / self.U**2 + old_lam) or 1.0)

    def _set_tangent(self, z, orientation):
        norm = np.sqrt((z.norm() / self.U) ** 2 + 1.0)
        tau = compat.petsc_vec(self.tau_u)
        tau.array[:] = -orientation * z.array_r / norm
        self.tau_u.x.scatter_forward()
        self.tau_lam = orientation / norm

    def predict(self, ds):
        """Set up the step of length ``ds`` from the present state; move to the predictor."""
        self.origin.x.array[:] = self.u.x.array
        self.lam0, self.ds = self.lam, ds
        self.u.x.array[:] += ds * self.tau_u.x.array
        self.set_extras([self.lam + ds * self.tau_lam])
        self.scale = max(abs(self.lam) * self.load_vector().norm(), self.residual_norm())


@dataclass
class ArcLengthControl:
    initial: float = 0.05  # Δs in the scaled norm (the first tangent has length 1)
    minimum: float = 1e-6
    maximum: float = 0.5
    grow: float = 1.5
    easy_iterations: int = 5


@dataclass
class PathPoint:
    parameter: float
    arclength: float
    report: SolveReport
    slope: float = float("nan")  # dλ/ds at the point (the tangent's λ part)


def limit_points(history) -> list[tuple[float, float]]:
    """(s, λ) of the limit points of a path: where dλ/ds changes sign between two points,
    the extremum of the cubic Hermite interpolant of λ(s) with its slopes there (error
    O(Δs⁴), against O(Δs²) for the largest λ of the points)."""
    found = []
    for p, q in itertools.pairwise(history):
        if np.sign(p.slope) == np.sign(q.slope) or p.slope == 0:
            continue
        h = q.arclength - p.arclength
        m0, m1 = p.slope * h, q.slope * h
        # λ(τ) = h00 λ0 + h10 m0 + h01 λ1 + h11 m1; its derivative in τ is a quadratic
        d = p.parameter - q.parameter
        coeffs = [3 * (2 * d + m0 + m1), 2 * (-3 * d - 2 * m0 - m1), m0]
        roots = [t.real for t in np.roots(coeffs) if abs(t.imag) < 1e-12 and 0 <= t.real <= 1]
        tau = min(roots, key=lambda t: abs(t - 0.5))
        value = (
            (2 * tau**3 - 3 * tau**2 + 1) * p.parameter
            + (tau**3 - 2 * tau**2 + tau) * m0
            + (-2 * tau**3 + 3 * tau**2) * q.parameter
            + (tau**3 - tau**2) * m1
        )
        found.append((p.arclength + tau * h, float(value)))
    return found


@dataclass
class ArcLength:
    """Follow the path of ``solver`` from its present (converged) state until
    ``done(λ)`` or ``max_steps``; a diverged step is undone and halved, an easy one lets
    the next grow. ``on_point(point)`` runs at every converged point."""

    solver: ArcLengthSolver
    control: ArcLengthControl = field(default_factory=ArcLengthControl)
    log: callable = None
    history: list = field(default_factory=list)

    def run(self, done, max_steps: int = 200, on_point=None):
        s, c = self.solver, self.control
        s.start()
        ds, length = c.initial, 0.0
        for _ in range(max_steps):
            saved, tangent = s.save(), (s.tau_u.x.array.copy(), s.tau_lam)
            s.predict(ds)
            report = s.solve()
            s.scale = None
            self._say(report)
            if not report.converged:
                s.restore(saved)
                s.tau_u.x.array[:], s.tau_lam = tangent
                ds /= 2
                if ds < c.minimum:
                    raise ContinuationError(
                        f"arc-length step below {c.minimum:g} at parameter {s.lam:g} "
                        f"(last attempt: {report.line()})"
                    )
                continue
            length += ds
            s.advance_tangent()
            point = PathPoint(s.lam, length, report, s.tau_lam)
            self.history.append(point)
            if on_point is not None:
                on_point(point)
            if done(s.lam):
                return self.history
            if report.iterations <= c.easy_iterations:
                ds = min(ds * c.grow, c.maximum)
        raise ContinuationError(f"the path did not end within {max_steps} arc-length steps")

    def _say(self, report):
        if self.log is not None:
            self.log(f"  arc-length λ = {self.solver.lam:.6g}: {report.line()}")
            self.log("    " + report.tail().replace("\n", "\n    "))
