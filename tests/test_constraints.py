"""Enclosed-volume constraint: exact pressure of an inflated sphere, bordered Jacobian by
finite differences, and refusal on open surfaces."""

import numpy as np
import pytest
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active.boundary import Pinned
from fenics_active.constraints import ConstraintError, EnclosedVolume
from fenics_active.laws import ActiveSurface, HookeanShell
from fenics_active.problem import ShellProblem
from geometries import closed, flat

R0, E, NU, H, T = 1.0, 1.0, 0.3, 0.05, 0.02
# the sphere checks are about the constraints: the P2 plain-membrane forms (cached)
P2_PLAIN = {"degree": 2, "membrane": "plain"}
PINS = [Pinned((0, 0, R0)), Pinned((0, 0, -R0), (0, 1)), Pinned((R0, 0, 0), (1,))]


def _problem(comm, h):
    surface = closed.sphere(R0, h=h, order=2, comm=comm)
    laws = [HookeanShell.koiter(E, NU, H), ActiveSurface(delta_mu=T, zeta=1.0)]
    return ShellProblem(surface, laws, PINS, constraints=[EnclosedVolume()], **P2_PLAIN)


def exact_pressure(stretch):
    """p(R) = (dW/dR)/(4πR²) + 2T/R for the Lagrangian Koiter law and active tension T."""
    law = HookeanShell.koiter(E, NU, H).moduli
    R = R0 * stretch
    e = (stretch**2 - 1) / 2
    k = 1 / R - 1 / R0
    dW = (
        4
        * np.pi
        * R0**2
        * (
            (law["E1"] + 2 * law["E2"]) * 2 * e * R / R0**2
            + (law["F1"] + 2 * law["F2"]) * 2 * k * (-1 / R**2)
        )
    )
    return dW / (4 * np.pi * R**2) + 2 * T / R


def _inflate(problem, ratio):
    volume = problem.constraints[0]
    volume.set_target(volume.target * ratio)
    report = problem.solve()
    assert report.converged, report.line()
    return volume.pressure, problem.solver.constraint_values()[0]


def test_inflated_sphere_pressure_converges(comm):
    errors = []
    for h in (0.5, 0.25):
        problem = _problem(comm, h)
        p0, _ = _inflate(problem, 1.0)
        p1, c = _inflate(problem, 1.05)
        assert abs(c) < 1e-10
        stretch = 1.05 ** (1 / 3)
        errors.append((abs(p0 / exact_pressure(1.0) - 1), abs(p1 / exact_pressure(stretch) - 1)))
    print("relative pressure errors", errors)
    assert errors[1][0] < 2e-3 and errors[1][1] < 2e-3
    assert errors[1][1] < errors[0][1]


def test_bordered_jacobian_matches_finite_differences(comm):
    problem = _problem(comm, 0.5)
    s = problem.solver
    rng = np.random.default_rng(3 + comm.rank)
    problem.u.x.array[:] = 0.01 * rng.standard_normal(problem.u.x.array.size)
    problem.u.x.scatter_forward()
    problem.constraints[0].multiplier.value = 0.3
    problem.constraints[0].set_target(problem.constraints[0].target * 1.01)
    for bc in s.bcs:
        bc.set(problem.u.x.array)  # u on the pinned dofs as prescribed
    s._join(s.X)
    X0 = s.X.copy()
    dX = s.X.duplicate()
    dX.setRandom(PETSc.Random().create(comm))
    dX.array[s.bc_owned] = 0.0
    J = s.snes.getJacobian()[0]
    s._bordered_jacobian(s.snes, X0, J, J)
    Jd = dX.duplicate()
    J.mult(dX, Jd)
    eps = 1e-6 * X0.norm(PETSc.NormType.INFINITY) / dX.norm(PETSc.NormType.INFINITY)
    Fp, Fm = dX.duplicate(), dX.duplicate()
    s._bordered_residual(s.snes, X0 + eps * dX, Fp)
    s._bordered_residual(s.snes, X0 - eps * dX, Fm)
    fd = (Fp - Fm) / (2 * eps)
    assert (fd - Jd).norm() / Jd.norm() < 1e-6


def test_volume_constraint_needs_closed_surface(comm):
    surface = flat.rectangle(1.0, 1.0, 2, 2, comm=comm)
    with pytest.raises(ConstraintError, match="closed surface"):
        ShellProblem(surface, [HookeanShell.koiter(E, NU, H)], constraints=[EnclosedVolume()])


def test_area_multiplier_balances_a_uniform_active_tension(comm):
    """With the area held, uniform tension T on a sphere is balanced by the multiplier alone:
    T δA - p δA = 0, so p = T and u = 0 (the same discrete δA on both sides)."""
    from fenics_active.constraints import TotalArea

    surface = closed.sphere(R0, h=0.5, order=2, comm=comm)
    laws = [HookeanShell.koiter(E, NU, H), ActiveSurface(delta_mu=T, zeta=1.0)]
    problem = ShellProblem(surface, laws, boundary=PINS, constraints=[TotalArea()])
    report = problem.solve()
    assert report.converged, report.line()
    assert abs(problem.constraints[0].pressure / T - 1) < 1e-10
    assert comm.allreduce(np.abs(problem.u.x.array).max(), op=MPI.MAX) < 1e-10


def test_an_eighth_sphere_closed_by_its_symmetry_planes_inflates_like_the_sphere(comm):
    """EnclosedVolume(planes=(0, 1, 2)) on the octant x, y, z ≥ 0 with its edges held on the
    planes: the volume is that of the eighth ball, and inflating it by 5 % needs the
    sphere's exact pressure (the planes close it; without them it is refused as open, and a
    plane missing from the list is named)."""
    from fenics_active.boundary import Symmetry
    from geometries import curved

    surface = curved.sphere_octant(R0, 0.25, 0.25, order=2, comm=comm)
    planes = [Symmetry(curved.PLANE_X, 0), Symmetry(curved.PLANE_Y, 1), Symmetry(curved.PLANE_Z, 2)]
    laws = [HookeanShell.koiter(E, NU, H), ActiveSurface(delta_mu=T, zeta=1.0)]
    for bad, match in (({}, "closed surface"), ({"planes": (0, 1)}, "are on none")):
        with pytest.raises(ConstraintError, match=match):
            ShellProblem(surface, laws, planes, constraints=[EnclosedVolume(**bad)], **P2_PLAIN)
    problem = ShellProblem(
        surface, laws, planes, constraints=[EnclosedVolume(planes=(0, 1, 2))], **P2_PLAIN
    )
    assert problem.constraints[0].target == pytest.approx(np.pi / 6 * R0**3, rel=1e-4)
    _inflate(problem, 1.0)
    p1, c = _inflate(problem, 1.05)
    assert abs(c) < 1e-10
    assert abs(p1 / exact_pressure(1.05 ** (1 / 3)) - 1) < 2e-3
