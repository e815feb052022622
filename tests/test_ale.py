"""ALE mesh motion: tangential redistribution repairs a distorted sphere mesh without
changing the shape (to second order), flow Jacobians after ALE steps, refusal with elastic
laws."""

import dolfinx
import numpy as np
import pytest
import ufl
from mpi4py import MPI
from test_variations import _jacobian_check

from fenics_active import fields, meshes
from fenics_active.ale import TangentialSmoothing
from fenics_active.dynamics import Flow
from fenics_active.geometry import SurfaceGeometry, quality
from fenics_active.laws import HookeanShell
from fenics_active.validation import viscous
from geometries import sphere


def _min_quality(x):
    Q = dolfinx.fem.functionspace(x.function_space.mesh, ("DG", 0))
    q = fields.interpolate(quality(SurfaceGeometry(x.function_space.mesh, x)), Q, "q")
    return x.function_space.mesh.comm.allreduce(q.x.array.min(), op=MPI.MIN)


def _volume(x):
    g = SurfaceGeometry(x.function_space.mesh, x)
    return fields.integral(ufl.dot(x, g.n) / 3 * g.area_ratio, x.function_space.mesh)


def _smooth_twisted_sphere(comm, amplitude):
    """(quality before, after, |volume change|, max |radius - 1|) of one redistribution of a
    sphere mesh twisted tangentially by the angle amplitude·z² about z."""
    mesh = sphere(radius=1.0, h=0.3, order=2, comm=comm).mesh
    x = dolfinx.fem.Function(meshes.vector_space(mesh, 2))

    def twisted(p):
        a = amplitude * p[2] ** 2
        return np.stack(
            [np.cos(a) * p[0] - np.sin(a) * p[1], np.sin(a) * p[0] + np.cos(a) * p[1], p[2]]
        )

    x.interpolate(twisted)
    q0, v0 = _min_quality(x), _volume(x)
    TangentialSmoothing(x).apply()
    q1, v1 = _min_quality(x), _volume(x)
    radius = np.linalg.norm(x.x.array.reshape(-1, 3), axis=1)
    return q0, q1, abs(v1 / v0 - 1), comm.allreduce(np.abs(radius - 1).max(), op=MPI.MAX)


def test_tangential_smoothing_repairs_a_twisted_sphere_mesh(comm):
    big = _smooth_twisted_sphere(comm, 0.8)
    small = _smooth_twisted_sphere(comm, 0.4)
    print("amplitude 0.8:", big, "amplitude 0.4:", small)
    assert big[1] > big[0] + 0.01 and small[1] > small[0] - 1e-3
    # the shape error falls faster than the square of the move (measured: volume 4.6x,
    # radius 6.2x when the twist is halved; without the normal correction it is second order)
    assert big[2] / small[2] > 4 and big[3] / small[3] > 4


def test_ale_refuses_laws_with_a_rest_state(comm):
    surface = sphere(radius=1.0, h=0.6, order=1, comm=comm)
    with pytest.raises(ValueError, match="rest state"):
        Flow(surface, [HookeanShell.koiter(1.0, 0.3, 0.1)], 0.1, mesh_motion="ale")


def test_flow_jacobian_after_ale_steps(comm):
    flow, history = viscous.cortex_ring(0.4, comm=comm, dt=0.05, t_end=0.1)
    assert flow.steps == 2 and history[-1][1] < history[0][1]  # the ring constricts
    assert _jacobian_check(flow.problem) < 1e-6


def test_ale_leaves_constrained_and_boundary_nodes_in_place(comm):
    """Issue 11: the redistribution slid symmetry-plane and boundary nodes along the
    surface. Distort a strip's nodes in its plane and redistribute: the nodes of its edge
    conditions and edges stay exactly where they are, the others move."""
    flow = viscous.ModeRun("fluid", 2.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=comm).flow
    held = flow._held_nodes()
    x = flow.x.x.array.reshape(-1, 3)
    x[:, 0] += 0.05 * np.sin(7.0 * x[:, 0]) * np.sin(np.pi * x[:, 1] / x[:, 1].max(initial=1.0))
    flow.x.x.scatter_forward()
    before = flow.x.x.array.copy()
    TangentialSmoothing(flow.x, fixed=held).apply()
    moved = np.linalg.norm((flow.x.x.array - before).reshape(-1, 3), axis=1)
    n_own = flow.x.function_space.dofmap.index_map.size_local
    own_held = held[held < n_own]
    free = np.setdiff1d(np.arange(n_own), own_held)
    assert comm.allreduce(len(own_held), op=MPI.SUM) > 0
    assert comm.allreduce(float(moved[own_held].max(initial=0.0)), op=MPI.MAX) == 0.0
    assert comm.allreduce(float(moved[free].max(initial=0.0)), op=MPI.MAX) > 1e-4
