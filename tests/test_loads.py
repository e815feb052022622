"""Point forces: nodal vector and a cantilever against beam theory."""

import numpy as np

from fenics_active.boundary import Clamped
from fenics_active.laws import HookeanShell
from fenics_active.loads import PointForce
from fenics_active.problem import ShellProblem
from geometries import flat

L, B, T, E, P = 1.0, 0.1, 0.01, 1.0e4, 1.0e-6


def _strip(comm, nx=16):
    loads = [PointForce((L, 0.0, 0.0), (0, 0, P / 2)), PointForce((L, B, 0.0), (0, 0, P / 2))]
    surface = flat.rectangle(L, B, nx, 2, order=1, comm=comm)
    law = [HookeanShell.koiter(E, 0.0, T)]
    return ShellProblem(surface, law, [Clamped(flat.LEFT)], loads, degree=2, membrane="plain")


def test_point_forces_sum_to_the_applied_force(comm):
    problem = _strip(comm, 4)
    problem.set_load_factor(1.0)
    b = problem._nodal_vector()
    total = comm.allreduce(b.array.reshape(-1, 3).sum(axis=0))
    assert np.allclose(total, [0, 0, P], rtol=1e-14, atol=0)


def test_cantilever_tip_forces_match_beam_theory(comm):
    problem = _strip(comm)
    problem.set_load_factor(1.0)
    report = problem.solve()
    assert report.converged, report.line()
    w = np.mean([problem.evaluate((L, y, 0.0))[2] for y in (0.0, B / 2, B)])
    exact = P * L**3 / (3 * E * T**3 / 12 * B)
    print("tip deflection", w, exact, w / exact - 1)
    assert abs(w / exact - 1) < 1e-2
