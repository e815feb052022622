"""Bad meshes are refused with an error naming the problem."""

import dolfinx
import numpy as np
import pytest
from conftest import grid_surface
from mpi4py import MPI

from fenics_active import compat, meshes
from geometries import sphere


def test_planar_mesh_in_2d_is_refused(comm):
    mesh = dolfinx.mesh.create_unit_square(comm, 2, 2)
    with pytest.raises(meshes.MeshError, match="geometric dimension 2"):
        meshes.check(mesh)


def test_volume_mesh_is_refused(comm):
    mesh = dolfinx.mesh.create_unit_cube(comm, 1, 1, 1)
    with pytest.raises(meshes.MeshError, match="topological dimension 3"):
        meshes.check(mesh)


def test_degenerate_cell_is_refused(comm):
    # collapse one grid point onto its neighbour: two cells get zero area
    def shape(s, t):
        s = np.where((np.abs(s - 0.5) < 1e-12) & (np.abs(t - 0.5) < 1e-12), 0.25, s)
        return s, t, 0 * s

    mesh, _, _ = grid_surface(comm, shape, n=4)
    with pytest.raises(meshes.MeshError, match="degenerate cell"):
        meshes.check(mesh)


def test_nan_coordinates_are_refused(comm):
    mesh, _, _ = grid_surface(comm, lambda s, t: (s, t, np.where(s > 0.9, np.nan, 0 * s)), n=4)
    with pytest.raises(meshes.MeshError, match="non-finite"):
        meshes.check(mesh)


def test_inconsistent_orientation_is_refused(comm):
    _, cells, points = grid_surface(MPI.COMM_SELF, lambda s, t: (s, t, s * t), n=4)
    cells = cells.copy()
    cells[3] = cells[3][[0, 2, 1]]  # reverse one triangle
    mesh = compat.create_surface_mesh(comm, cells, points)
    with pytest.raises(meshes.MeshError, match="not consistently oriented"):
        meshes.check(mesh)


def test_consistent_surfaces_pass(comm):
    mesh, _, _ = grid_surface(comm, lambda s, t: (s, t, np.sin(3 * s) * t), n=4)
    meshes.check(mesh)
    sphere(radius=2.0, h=0.8, order=2, comm=comm)  # checked by its builder


def test_missing_tag_names_the_tags_present(comm):
    surface = sphere(radius=1.0, h=0.8, comm=comm)
    cells = surface.mesh.topology.index_map(2)
    owned = surface.cells(1) < cells.size_local  # the tags also hold ghost cells
    assert comm.allreduce(int(owned.sum())) == cells.size_global
    with pytest.raises(meshes.MeshError, match=r"physical tag 7; the mesh has cell tags \[1\]"):
        surface.cells(7)
    with pytest.raises(meshes.MeshError, match=r"no facet tags|no facet carries"):
        surface.facets(3)
