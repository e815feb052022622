"""Distribution: every rank holds part of the mesh and sees its neighbours' values."""

import dolfinx
import numpy as np
from mpi4py import MPI

from fenics_active import fields
from geometries import sphere


def test_mesh_is_shared_and_ghosts_carry_neighbour_values(comm):
    mesh = sphere(radius=1.0, h=0.3, order=1, comm=comm).mesh
    imap = mesh.topology.index_map(2)
    owned = comm.allgather(imap.size_local)
    assert sum(owned) == imap.size_global
    assert all(n > 0 for n in owned)  # the partitioner gave every rank cells

    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
    f = dolfinx.fem.Function(V)
    nlocal = V.dofmap.index_map.size_local
    f.x.array[:nlocal] = comm.rank + 1.0
    f.x.scatter_forward()
    ghosts = f.x.array[nlocal:]
    if comm.size > 1:
        # with shared-facet ghosting every rank has ghosts, owned by another rank
        assert len(ghosts) > 0 and np.all(ghosts != comm.rank + 1.0)
        assert set(np.unique(ghosts)) <= {r + 1.0 for r in range(comm.size) if r != comm.rank}
    # the integral of f needs every rank's share: ∫ f = Σ_r (r+1) |S_r|
    total = fields.integral(f, mesh)
    assert 1.0 <= total / fields.integral(1.0, mesh) <= comm.size


def test_area_is_independent_of_rank_count(comm):
    mesh = sphere(radius=1.0, h=0.3, order=2, comm=comm).mesh
    area = fields.integral(1.0, mesh)
    serial = None
    if comm.rank == 0:
        serial = fields.integral(1.0, sphere(radius=1.0, h=0.3, order=2, comm=MPI.COMM_SELF).mesh)
    serial = comm.bcast(serial, root=0)
    assert abs(area - serial) < 1e-12 * serial


def _bent_strip_tip(comm):
    from fenics_active.boundary import Clamped
    from fenics_active.laws import HookeanShell
    from fenics_active.loads import LineMoment
    from fenics_active.problem import ShellProblem
    from geometries import flat

    surface = flat.rectangle(12.0, 1.0, 24, 2, comm=comm)
    problem = ShellProblem(
        surface,
        [HookeanShell.koiter(1.2e6, 0.0, 0.1)],
        boundary=[Clamped(flat.LEFT)],
        loads=[LineMoment(flat.RIGHT, -2 * np.pi * 100 / 12)],
        degree=2,
        quadrature_degree=4,
        prefix="ranks_",
    )
    problem.set_load_factor(0.05)
    report = problem.solve()
    assert report.converged
    return problem.evaluate((12.0, 0.5, 0.0))


def test_large_deformation_result_is_independent_of_rank_count(comm):
    tip = _bent_strip_tip(comm)
    serial = _bent_strip_tip(MPI.COMM_SELF) if comm.rank == 0 else None
    serial = comm.bcast(serial, root=0)
    assert np.linalg.norm(tip) > 1.0  # a large deflection
    assert np.linalg.norm(tip - serial) <= 1e-9 * np.linalg.norm(serial)
