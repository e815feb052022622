"""δg, δC and δΓ are Gateaux derivatives of the discrete geometry: they agree with finite
differences of g, C_i^j and ΔΓ, and the Jacobian agrees with finite differences of the residual."""

import dolfinx
import numpy as np
import pytest
import ufl
from petsc4py import PETSc

from fenics_active import fields
from fenics_active.boundary import Clamped
from fenics_active.kinematics import ShellState
from fenics_active.laws import ActiveSurface, HookeanShell
from fenics_active.problem import ShellProblem
from geometries import flat, sphere


def _random_field(V, seed, scale):
    rng = np.random.default_rng(seed + V.mesh.comm.rank)
    f = dolfinx.fem.Function(V)
    f.x.array[:] = scale * rng.standard_normal(f.x.array.shape)
    f.x.scatter_forward()
    return f


def _smooth_field(V, amplitude):
    f = dolfinx.fem.Function(V)
    f.interpolate(
        lambda x: amplitude * np.stack([np.sin(x[1] + 0.3), x[0] * x[2], np.cos(x[0] - x[1])])
    )
    return f


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("quantity", ["g", "C_mixed", "christoffel_change"])
def test_variation_matches_finite_difference(comm, order, quantity):
    mesh = sphere(radius=1.0, h=0.5, order=order, comm=comm).mesh
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 2, (3,)))
    u = _smooth_field(V, 0.1)
    v = _smooth_field(V, 1.0)
    v.x.array[:] = v.x.array[::-1].copy()  # a direction different from u
    v.x.scatter_forward()
    state = ShellState(mesh, u)
    Q = getattr(state if quantity == "christoffel_change" else state.cur, quantity)
    dQ = ufl.derivative(Q, u, v)
    eps = 1e-6
    base = u.x.array.copy()
    # as L2 norms over the surface: ‖(Q(u+εv) - Q(u-εv))/2ε - δQ‖ / ‖δQ‖
    plus = _frozen(Q, u, base + eps * v.x.array)
    minus = _frozen(Q, u, base - eps * v.x.array)
    u.x.array[:] = base
    exact = fields.norm(dQ, mesh)
    fd = fields.norm((plus - minus) / (2 * eps) - dQ, mesh)
    assert exact > 1e-3
    assert fd < 1e-6 * exact


def _frozen(Q, u, values):
    """Q evaluated with u = values, as a constant Function copy (so u can change after)."""
    u_copy = dolfinx.fem.Function(u.function_space)
    u_copy.x.array[:] = values
    u_copy.x.scatter_forward()
    return ufl.replace(Q, {u: u_copy})


def _jacobian_check(problem, seed=3):
    """|J δ - (R(u+εδ) - R(u-εδ))/2ε| / |J δ| for a random direction δ."""
    solver, u = problem.solver, problem.u
    d = _random_field(problem.V, seed, 1.0)
    for bc in problem.bcs:
        bc.set(d.x.array, alpha=0.0)
    d.x.scatter_forward()
    x = solver.b.duplicate()
    x.array[:] = u.x.petsc_vec.array_r
    solver._jacobian(solver.snes, x, solver.A, solver.A)
    Jd = solver.b.duplicate()
    dvec = d.x.petsc_vec
    solver.A.mult(dvec, Jd)
    eps = 1e-6 * max(1.0, u.x.petsc_vec.norm(PETSc.NormType.INFINITY))  # the same on every rank
    r = []
    for s in (1, -1):
        xs = x.duplicate()  # keeps the ghost layout, which Vec.copy() does not
        x.copy(xs)
        xs.axpy(s * eps, dvec)
        b = solver.b.duplicate()
        solver._residual(solver.snes, xs, b)
        r.append(b)
    fd = (r[0] - r[1]) / (2 * eps)
    solver._update(x)
    return (fd - Jd).norm() / Jd.norm()


def test_jacobian_matches_finite_difference_of_residual(comm):
    surface = flat.rectangle(4.0, 1.0, 8, 2, comm=comm)
    mesh = surface.mesh
    amplitude = dolfinx.fem.Constant(mesh, 3.0)
    laws = [
        HookeanShell.koiter(1e3, 0.3, 0.05),
        HookeanShell(G1=0.2, K1=0.1, H1=0.01),
        ActiveSurface(
            amplitude,
            zeta=0.5,
            zeta_prime=0.1,
            zeta_tilde=0.2,
            zeta_c=0.05,
            zeta_c_prime=0.01,
            zeta_c_tilde=0.02,
        ),
    ]
    problem = ShellProblem(
        surface, laws, [Clamped(flat.LEFT)], degree=2, quadrature_degree=4, membrane="plain"
    )
    # a strongly deformed state: bent, stretched and twisted
    problem.u.interpolate(
        lambda x: np.stack(
            [0.1 * x[0] * x[1], 0.05 * x[0] ** 2, 0.2 * x[0] ** 2 + 0.1 * x[0] * x[1]]
        )
    )
    for bc in problem.bcs:
        bc.set(problem.u.x.array, alpha=0.0)
    problem.u.x.scatter_forward()
    assert _jacobian_check(problem) < 1e-6
