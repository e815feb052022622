"""Activity inferred from shapes: the adjoint gradient of a shape misfit with respect to Δμ.

The forward problem is a `problem.ShellProblem` whose active law (`laws.ActiveSurface`)
takes Δμ as a scalar Lagrange Function ``delta_mu`` on the surface. Δμ is described by a
few parameters p through a pattern (`BandProfile`: amplitude, half-width and centre of a
band with a smooth edge; `HatField`: a coarse piecewise-linear field along an axis): the
nodal values of ``delta_mu`` are Δμ_j = f(X_j; p) at its nodes X_j, and ∂Δμ_j/∂p_k is the
pattern's ``jacobian``.

Misfit. The observed shape is a set of positions x_k^obs of the displacement nodes X_k
(material points tracked from the rest to the deformed shape):

    m(u) = 1/(2N) Σ_k |X_k + u_k − x_k^obs|²,       M(p) = m(u(p)),   R(u(p); p) = 0,

over the N nodes of the displacement space, so √(2m) is the RMS distance.

Adjoint equation. With J = ∂R/∂u the Jacobian that Newton's method assembles (the UFL
derivative of the residual, plus the operators that are not UFL forms: the Regge
membrane), Dirichlet rows and columns replaced by the identity,

    Jᵀ λ = ∂m/∂u      (∂m/∂u set to zero on the Dirichlet dofs, so λ = 0 there),

one linear solve with the transpose of the assembled matrix (MUMPS ``solveTranspose``:
active laws are not derived from an energy and J is not symmetric).

Gradient.   dM/dp_k = − Σ_j (λᵀ ∂R/∂Δμ_j) ∂Δμ_j/∂p_k,

with λᵀ ∂R/∂Δμ_j assembled as one vector on the space of Δμ from the form
``ufl.derivative(R(u; λ), delta_mu, TestFunction(Q))`` (R with its test function replaced
by λ: the only new form; the residual and Jacobian are the problem's own).

Uncertainty. `Inversion.standard_errors` gives the linearised standard deviations
σ √diag((SᵀS)⁻¹) of p fitted to positions with Gaussian noise σ, from the forward
sensitivities S = du/dp: J S = −∂R/∂Δμ ∂Δμ/∂p, where ∂R/∂Δμ q = R(u; Δμ + q) − R(u; Δμ)
exactly because R is linear in Δμ (active stresses ∝ Δμ, no curvature-dependent active
moments): two residual assemblies and one solve with J per parameter, no further form.

Where this departs from the textbook adjoint (e.g. Gunzburger 2003, ch. 2):

- discretise-then-optimise: the gradient is exact for the discrete problem, Δμ being the
  nodal interpolant of the pattern (not the pattern itself), and the misfit a nodal sum, not
  an integral over the surface;
- the observations are positions of known material points (correspondence known, as with
  tracked cell vertices); shapes from images without tracking would need a point-to-surface
  distance instead, which this misfit is not;
- there is no regularisation: the patterns have few parameters (a coarse `HatField` with
  many knots would need one);
- each state solve starts from the previous state (parameters close to the last ones), and
  only if Newton fails there from the rest shape by continuation in Δμ, so M(p) is defined
  by the branch continued from the rest shape.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import compat, solvers
from fenics_active.laws.base import CurvatureStiffening


@dataclass
class BandProfile:
    """Δμ = amplitude (1 − tanh((|X·axis − center| − half_width)/edge))/2: the band of
    `patterns.Band` (``edge`` > 0 fixed), parameters p = (amplitude, half_width, center)."""

    axis: tuple = (1.0, 0.0, 0.0)
    edge: float = 0.25
    names: tuple = ("amplitude", "half_width", "center")

    def __post_init__(self):
        if not (np.isfinite(self.edge) and self.edge > 0):
            raise ValueError(f"the band's edge must be finite and > 0, got {self.edge!r}")
        axis = np.asarray(self.axis, dtype=float)
        self._axis = axis / np.linalg.norm(axis)

    def _parts(self, X, p):
        s = np.asarray(X) @ self._axis - p[2]
        t = np.tanh((np.abs(s) - p[1]) / self.edge)
        return s, t

    def values(self, X, p) -> np.ndarray:
        """Δμ at the points X (n × 3)."""
        _, t = self._parts(X, p)
        return p[0] * (1 - t) / 2

    def jacobian(self, X, p) -> np.ndarray:
        """∂Δμ/∂p at the points X (n × 3)."""
        s, t = self._parts(X, p)
        dS = -(1 - t**2) / (2 * self.edge)  # d/dd of (1 − tanh(d/edge))/2
        return np.stack([(1 - t) / 2, -p[0] * dS, -p[0] * dS * np.sign(s)], axis=1)


@dataclass
class HatField:
    """Δμ = Σ_k p_k φ_k(X·axis): a coarse field, piecewise linear between ``knots`` along
    ``axis`` (constant beyond the first and last); linear in p."""

    knots: tuple
    axis: tuple = (1.0, 0.0, 0.0)

    @property
    def names(self):
        return tuple(f"dmu_{k}" for k in range(len(self.knots)))

    def jacobian(self, X, p=None) -> np.ndarray:
        s = np.asarray(X) @ (np.asarray(self.axis, float) / np.linalg.norm(self.axis))
        eye = np.eye(len(self.knots))
        return np.stack([np.interp(s, self.knots, eye[k]) for k in range(len(self.knots))], 1)

    def values(self, X, p) -> np.ndarray:
        return self.jacobian(X) @ np.asarray(p, dtype=float)


def position_noise(V, sigma: float, seed: int = 0) -> np.ndarray:
    """Gaussian noise of standard deviation ``sigma`` on each coordinate of the owned nodes
    of the vector space V (flat, as the owned part of a Function's array): the same at the
    same node on any number of ranks (drawn in the order of the sorted node coordinates)."""
    comm = V.mesh.comm
    n = V.dofmap.index_map.size_local
    X = V.tabulate_dof_coordinates()[:n]
    every = np.concatenate(comm.allgather(X))
    order = np.lexsort(np.round(every, 9).T[::-1])
    draws = np.random.default_rng(seed).standard_normal((len(every), 3))
    noise = np.empty_like(draws)
    noise[order] = draws
    start = comm.exscan(n) or 0
    return sigma * noise[start : start + n].ravel()


def owned_positions(problem) -> np.ndarray:
    """X + u at the owned displacement nodes, flat (x0, y0, z0, x1, ...)."""
    V = problem.V
    n = V.dofmap.index_map.size_local
    X = V.tabulate_dof_coordinates()[:n].ravel()
    return X + problem.u.x.array[: 3 * n]


@dataclass
class NodalMisfit:
    """m(u) = 1/(2N) Σ_k |X_k + u_k − x_k^obs|² over the nodes of the displacement space;
    ``observed``: x^obs at the owned nodes, flat (as `owned_positions`)."""

    problem: object
    observed: np.ndarray

    def __post_init__(self):
        V = self.problem.V
        self.comm = V.mesh.comm
        self.n_owned = V.dofmap.index_map.size_local * 3
        self.nodes = V.dofmap.index_map.size_global
        self.X = V.tabulate_dof_coordinates()[: self.n_owned // 3].ravel()

    def _difference(self):
        return self.X + self.problem.u.x.array[: self.n_owned] - self.observed

    def value(self) -> float:
        r = self._difference()
        return self.comm.allreduce(float(r @ r), op=MPI.SUM) / (2 * self.nodes)

    def gradient(self) -> np.ndarray:
        """∂m/∂u at the owned dofs."""
        return self._difference() / self.nodes


@dataclass
class Costs:
    """Counts and wall times of the solves (for the cost in forward-solve equivalents)."""

    forward: int = 0
    adjoint: int = 0
    forward_s: float = 0.0
    adjoint_s: float = 0.0
    newton_iterations: int = 0
    restarts: int = 0
    evaluations: list = field(default_factory=list)

    def equivalents(self, one_forward_s: float) -> float:
        """(forward + adjoint wall time) / the wall time of one forward solve."""
        return (self.forward_s + self.adjoint_s) / one_forward_s


class Inversion:
    """M(p) and dM/dp for a problem whose active law takes ``delta_mu`` (a scalar Function),
    ``pattern`` (`BandProfile`, `HatField`) and ``misfit`` (`NodalMisfit`)."""

    def __init__(self, problem, delta_mu, pattern, misfit, ramp=(0.25, 0.5, 0.75, 1.0)):
        if problem.constraints:
            raise ValueError("the adjoint of a constrained problem is not implemented")
        self.problem, self.delta_mu, self.pattern, self.misfit = problem, delta_mu, pattern, misfit
        self.ramp = tuple(ramp)
        Q = delta_mu.function_space
        self.X = Q.tabulate_dof_coordinates()  # owned and ghost nodes
        self.n_owned = Q.dofmap.index_map.size_local
        self.adjoint = dolfinx.fem.Function(problem.V, name="adjoint")
        self.dR = compat.form(sensitivity_form(problem, delta_mu, self.adjoint))
        self.g = compat.create_vector(self.dR)
        self.ksp = _transpose_solver(problem)
        self.rhs = problem.solver.b.duplicate()
        self.costs = Costs()
        self.p = None

    # -- the state ----------------------------------------------------------------------------
    def set_parameters(self, p) -> None:
        """Δμ = pattern(p) at every node (owned and ghost: no scatter needed)."""
        self.delta_mu.x.array[:] = self.pattern.values(self.X, np.asarray(p, dtype=float))

    def solve_state(self, p) -> solvers.SolveReport:
        """R(u; p) = 0 from the previous state, else from the rest shape by continuation."""
        p = np.array(p, dtype=float)
        t0 = time.perf_counter()
        saved = self.problem.solver.save()
        self.set_parameters(p)
        report = self.problem.solve()
        iterations = report.iterations
        if not report.converged:
            self.costs.restarts += 1
            self.problem.solver.restore(0 * saved)
            report = self._continued(p)
            iterations += report.iterations
        if not report.converged:
            self.problem.solver.restore(saved)
            raise RuntimeError(f"the state solve at p = {p} did not converge")
        self.costs.forward += 1
        self.costs.forward_s += time.perf_counter() - t0
        self.costs.newton_iterations += iterations
        self.p = p
        return report

    def _continued(self, p):
        values = self.pattern.values(self.X, p)
        iterations = 0
        for s in self.ramp:
            self.delta_mu.x.array[:] = s * values
            report = self.problem.solve()
            iterations += report.iterations
            if not report.converged:
                break
        report.iterations = iterations
        return report

    # -- the reduced misfit and its gradient --------------------------------------------------
    def value(self, p) -> float:
        """M(p) (solves the state unless it is already at p)."""
        if self.p is None or not np.array_equal(self.p, np.asarray(p, dtype=float)):
            self.solve_state(p)
        return self.misfit.value()

    def solve_adjoint(self, rhs_owned) -> dolfinx.fem.Function:
        """λ with Jᵀ λ = rhs (rhs: the owned dofs; set to zero on the Dirichlet dofs), J the
        Jacobian at the present state."""
        t0 = time.perf_counter()
        _assemble_jacobian(self.problem)
        self.rhs.array[:] = rhs_owned
        compat.set_bc(self.rhs, self.problem.bcs, None, 0.0)  # zeros on the Dirichlet rows
        lam = compat.petsc_vec(self.adjoint)
        self.ksp.setOperators(self.problem.solver.A)
        self.ksp.solveTranspose(self.rhs, lam)
        self.adjoint.x.scatter_forward()
        self.costs.adjoint += 1
        self.costs.adjoint_s += time.perf_counter() - t0
        return self.adjoint

    def sensitivity(self) -> np.ndarray:
        """λᵀ ∂R/∂Δμ_j at the owned nodes of Δμ (with the present adjoint λ)."""
        with self.g.localForm() as local:
            local.set(0.0)
        compat.assemble_vector(self.g, self.dR)
        self.g.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        return self.g.array_r[: self.n_owned].copy()

    def gradient(self, p) -> np.ndarray:
        """dM/dp = −(∂Δμ/∂p)ᵀ (λᵀ ∂R/∂Δμ), the same on every rank."""
        self.value(p)
        self.solve_adjoint(self.misfit.gradient())
        dmu_dp = self.pattern.jacobian(self.X[: self.n_owned], np.asarray(p, dtype=float))
        local = -(dmu_dp.T @ self.sensitivity())
        return self.problem.mesh.comm.allreduce(local, op=MPI.SUM)

    def sensitivities(self, p) -> np.ndarray:
        """S = du/dp at the owned dofs (n × len(p)): J S = −∂R/∂Δμ ∂Δμ/∂p, with ∂R/∂Δμ q
        = R(u; Δμ + q) − R(u; Δμ) exactly (R is linear in Δμ for the active laws here: no
        new form), one solve with the factored J per parameter."""
        if any(_nonlinear_in_activity(law, self.problem.state) for law in self.problem.laws):
            raise ValueError("sensitivities need R linear in Δμ: no ζ'_c, ζ̃_c active moments")
        self.value(p)
        _assemble_jacobian(self.problem)
        self.ksp.setOperators(self.problem.solver.A)
        dmu_dp = self.pattern.jacobian(self.X, np.asarray(p, dtype=float))
        base, d0 = residual(self.problem), self.delta_mu.x.array.copy()
        columns = []
        for q in dmu_dp.T:
            self.delta_mu.x.array[:] = d0 + q
            self.rhs.array[:] = base - residual(self.problem)
            du = self.rhs.duplicate()
            self.ksp.solve(self.rhs, du)
            columns.append(du.array_r.copy())
            du.destroy()
        self.delta_mu.x.array[:] = d0
        return np.stack(columns, axis=1)

    def standard_errors(self, p, sigma: float) -> np.ndarray:
        """The linearised standard deviations of p fitted to positions with independent
        Gaussian noise σ per coordinate: σ √diag((SᵀS)⁻¹), S = `sensitivities` (the
        discretisation's own error is not in it)."""
        S = self.sensitivities(p)
        StS = self.problem.mesh.comm.allreduce(S.T @ S, op=MPI.SUM)
        return sigma * np.sqrt(np.diag(np.linalg.inv(StS)))

    def value_and_gradient(self, p):
        """(M, dM/dp), for ``scipy.optimize.minimize(..., jac=True)``; every call recorded."""
        value = self.value(p)
        gradient = self.gradient(p)
        self.costs.evaluations.append((np.array(p, dtype=float), value))
        return value, gradient


def folding_sheet(nx: int = 20, comm=MPI.COMM_WORLD, degree: int = 2, prefix="infer_"):
    """(problem, delta_mu): the scene of ``demos/apical_constriction_sheet.py`` (a strip
    10 × 1, thickness 0.1, E = 10⁴, ν = 0.3, clamped at x = 0, plane strain by symmetry
    planes on the long edges, the default P3 Regge method) with the active moment
    m̄ = ζ_c Δμ g, ζ_c = F1 + F2 (so Δμ = 1 bends a radius of 1) and Δμ a P``degree``
    Function. The forms do not depend on ``nx``: tests and demo share them."""
    from fenics_active.boundary import Clamped, Symmetry
    from fenics_active.laws import ActiveSurface, HookeanShell
    from fenics_active.problem import ShellProblem
    from geometries import flat

    E, nu, t = 1.0e4, 0.3, 0.1
    F = E * t**3 / (12 * (1 - nu**2))
    surface = flat.rectangle(10.0, 1.0, nx, 1, order=1, comm=comm)
    Q = dolfinx.fem.functionspace(surface.mesh, ("Lagrange", degree))
    delta_mu = dolfinx.fem.Function(Q, name="delta_mu")
    laws = [HookeanShell.koiter(E, nu, t), ActiveSurface(delta_mu, zeta_c=F)]
    boundary = [Clamped(flat.LEFT), Symmetry(flat.BOTTOM, 1), Symmetry(flat.TOP, 1)]
    return ShellProblem(surface, laws, boundary=boundary, prefix=prefix), delta_mu


def transfer(u, V) -> dolfinx.fem.Function:
    """The Function ``u`` (of another mesh of the same surface) interpolated into V."""
    mesh = V.mesh
    cells = np.arange(mesh.topology.index_map(mesh.topology.dim).size_local, dtype=np.int32)
    data = dolfinx.fem.create_interpolation_data(V, u.function_space, cells, padding=1e-8)
    out = dolfinx.fem.Function(V, name=u.name)
    out.interpolate_nonmatching(u, cells, data)
    out.x.scatter_forward()
    return out


def residual(problem) -> np.ndarray:
    """The assembled residual at the present u (owned entries; Dirichlet rows as Newton's)."""
    solver = problem.solver
    solver.residual_norm()
    return solver.b.array_r.copy()


def sensitivity_form(problem, delta_mu, adjoint):
    """The linear form q ↦ ∂/∂Δμ R(u; λ)[q] on the space of Δμ: the residual with its test
    function replaced by the adjoint λ, differentiated with respect to Δμ."""
    R = ufl.replace(problem.residual, {problem.v: adjoint})
    return ufl.derivative(R, delta_mu, ufl.TestFunction(delta_mu.function_space))


def _nonlinear_in_activity(law, state) -> bool:
    """Does the law add a Δμ-dependent edge stiffness (|ζ'_c| + |ζ̃_c|) |Δμ|?"""
    return isinstance(law, CurvatureStiffening) and law.curvature_stiffness(state) is not None


def _assemble_jacobian(problem) -> None:
    """The problem's Jacobian at its present u into ``problem.solver.A``."""
    solver = problem.solver
    solver._assemble_jacobian(solver.A)


def _transpose_solver(problem):
    """A direct solver (MUMPS LU) of the problem's Jacobian, used with ``solveTranspose``."""
    ksp = PETSc.KSP().create(problem.mesh.comm)
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType("lu")
    pc.setFactorSolverType("mumps")
    return ksp


def minimise(inversion, p0, bounds, log=(), options=None, callback=None):
    """L-BFGS-B (scipy) on M(p) with the adjoint gradient; returns scipy's result (its ``x``
    in p). The parameters indexed by ``log`` (positive ones) are optimised as ln p: a band's
    fold angle fixes amplitude × width well and their ratio poorly, a curved valley in p
    that is straight in (ln amplitude, ln width) (measured: 34 iterations in p, see README)."""
    from scipy.optimize import minimize

    log = np.zeros(len(p0), dtype=bool) if not len(log) else np.isin(np.arange(len(p0)), log)

    def to_p(q):
        return np.where(log, np.exp(q), q)

    def fun(q):
        value, gradient = inversion.value_and_gradient(to_p(q))
        return value, gradient * np.where(log, to_p(q), 1.0)

    q0 = np.where(log, np.log(np.where(log, p0, 1.0)), p0)
    qb = [tuple(np.log(b) if k else b for b in pair) for k, pair in zip(log, bounds, strict=True)]
    opts = {"maxiter": 60, "ftol": 1e-12, "gtol": 1e-8, **(options or {})}
    result = minimize(
        fun,
        q0,
        jac=True,
        method="L-BFGS-B",
        bounds=qb,
        options=opts,
        callback=None if callback is None else lambda q: callback(to_p(q)),
    )
    result.x = to_p(result.x)
    return result
