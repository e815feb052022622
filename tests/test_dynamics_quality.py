"""The shape quality a flow checks after every step (`fields.CellMinimum`)."""

import basix.ufl
import dolfinx
import numpy as np
import pytest
import ufl
from mpi4py import MPI

from fenics_active.fields import CellMinimum
from fenics_active.geometry import SurfaceGeometry, quality

# an equilateral P2 triangle in the plane z = 0: corners, then the middle nodes of the edges
# opposite corner 0, 1, 2 (basix's order); the last one is the middle of edge (0, 1)
NODES = np.array(
    [[0, 0, 0], [1, 0, 0], [0.5, 0.75**0.5, 0], [0.75, 0.75**0.5 / 2, 0],
     [0.25, 0.75**0.5 / 2, 0], [0.5, 0, 0]],
    dtype=float,
)  # fmt: skip


def _min_quality(drift):
    """The smallest quality of the triangle with the middle node of edge (0, 1) slid along
    the edge by ``drift`` edge lengths: (CellMinimum, the barycentre's alone)."""
    x = NODES.copy()
    x[5, 0] += drift
    element = basix.ufl.element("Lagrange", "triangle", 2, shape=(3,))
    mesh = dolfinx.mesh.create_mesh(
        MPI.COMM_SELF, np.arange(6, dtype=np.int64).reshape(1, 6), x, ufl.Mesh(element)
    )
    q = quality(SurfaceGeometry(mesh, ufl.SpatialCoordinate(mesh)))
    barycentre = dolfinx.fem.Function(dolfinx.fem.functionspace(mesh, ("DG", 0)))
    barycentre.interpolate(dolfinx.fem.Expression(q, np.array([[1 / 3, 1 / 3]])))
    return CellMinimum(q, mesh)(), float(barycentre.x.array[0])


def test_quality_sees_a_p2_cell_fold_at_its_corner():
    """A middle node slid by ¼ of its edge folds the cell at a corner (the map's Jacobian
    vanishes there): the quality's minimum over corners and barycentre falls to 0, while the
    barycentre alone still reads 0.93 (measured: 1.000 / 0.849 / 0.319 / 0.000 at drifts 0,
    0.1, 0.2, 0.25; barycentre 1.000 … 0.931)."""
    assert _min_quality(0.0)[0] == pytest.approx(1.0, abs=1e-12)
    q1, _ = _min_quality(0.1)
    q2, _ = _min_quality(0.2)
    folded, barycentre = _min_quality(0.25)
    assert 1.0 > q1 > q2 > folded
    assert folded < 1e-6
    assert barycentre > 0.9
