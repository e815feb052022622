"""The normal torque m_n with the edge terms of the in-plane rotation's jump
(`forms.InteriorPenalty.torque`): the validation case `normal-torque` on its coarse meshes,
and Jacobians against finite differences of the residual at strongly deformed states."""

import numpy as np
import pytest
from test_variations import _jacobian_check

from fenics_active.boundary import Clamped
from fenics_active.dynamics import Flow
from fenics_active.laws import HookeanShell, ViscousSurface
from fenics_active.loads import SurfaceForce
from fenics_active.validation import load_cases, torque
from geometries import flat
from geometries.curved import cylinder_sector


def test_normal_torque_case_coarse():
    records = load_cases()["normal-torque"]("coarse")
    failed = [(r.quantity, r.value, r.reference, r.relative_error) for r in records if not r.passed]
    assert len(records) == 6 and not failed


@pytest.mark.parametrize("half", [False, True])
def test_strip_jacobian_at_a_sheared_and_bent_state(comm, half):
    """The interior terms, and with ``half`` those of the symmetry plane."""
    problem = torque.strip_problem(8, 3, half=half)  # the compiled forms of the coarse case
    problem.u.interpolate(
        lambda x: np.stack(
            [0.3 * np.sin(3 * x[1]) + 0.1 * x[0], 0.2 * x[0] * x[1], 0.1 * x[1] ** 2]
        )
    )
    for bc in problem.bcs:
        bc.set(problem.u.x.array, alpha=0.0)
    problem.u.x.scatter_forward()
    assert _jacobian_check(problem) < 1e-6


def test_flow_jacobian_with_elastic_and_viscous_torques_after_the_mesh_moved(comm):
    """H1, the odd H_PC and λ on a curved second-order mesh: the penalty on the jump against
    the rest surface and on its change over the step, with the mesh moved away from both."""
    surface = cylinder_sector(1.0, 1.0, (-0.6, 0.6), 4, 4, order=2, comm=comm)
    laws = [
        HookeanShell(E1=1.0, E2=0.5, F1=0.01, H1=0.03, H_PC=0.01),
        ViscousSurface(eta=1.0, eta_c=0.05, lam=0.02),
    ]
    flow = Flow(
        surface,
        laws,
        0.2,
        boundary=[Clamped(flat.BOTTOM)],
        loads=[SurfaceForce((0.3, 0.5, -0.4))],
    )
    for _ in range(3):
        flow.step()
    assert flow.steps == 3 and np.abs(flow.u.x.array).max() > 1e-2
    assert _jacobian_check(flow.problem) < 1e-6
