"""gmsh builders: areas against the exact surfaces, boundary tags, outward normals, patches."""

import dolfinx
import numpy as np
import pytest
import ufl

from fenics_active import fields, meshes
from geometries import closed, ellipsoid, occ

RIM = 2 * np.pi * np.sin(np.pi / 3)


@pytest.mark.parametrize(
    "build, area, edges",
    [
        (lambda c: occ.disc(1.0, 0.25, order=2, comm=c), np.pi, {occ.EDGE: 2 * np.pi}),
        (
            lambda c: occ.tube(1.0, 2.0, 0.25, order=2, comm=c),
            4 * np.pi,
            {occ.BOTTOM: 2 * np.pi, occ.TOP: 2 * np.pi},
        ),
        (
            lambda c: occ.spherical_cap(1.0, np.pi / 3, 0.25, order=2, comm=c),
            np.pi,
            {occ.EDGE: RIM},
        ),
    ],
)
def test_open_surfaces_have_their_area_and_tags(comm, build, area, edges):
    surface = build(comm)
    mesh = surface.mesh
    assert fields.integral(1.0, mesh) == pytest.approx(area, rel=1e-4)
    ds = ufl.ds(domain=mesh, subdomain_data=surface.facet_tags)
    for tag, length in edges.items():
        assert fields.integral(1.0, mesh, ds(tag)) == pytest.approx(length, rel=1e-4)


def test_ellipsoid_area_and_named_patch(comm):
    a, c = 1.0, 1.4
    surface = ellipsoid(a, a, c, h=0.2, order=2, comm=comm)
    e = np.sqrt(1 - a**2 / c**2)
    exact = 2 * np.pi * a**2 * (1 + c / (a * e) * np.arcsin(e))
    assert fields.integral(1.0, surface.mesh) == pytest.approx(exact, rel=1e-4)
    banded = meshes.mark_patch(surface, 7, lambda x: np.abs(x[2]) < 0.3)
    dx = ufl.dx(domain=surface.mesh, subdomain_data=banded.cell_tags)
    band = fields.integral(1.0, surface.mesh, dx(7))
    assert 0 < band < fields.integral(1.0, surface.mesh)
    with pytest.raises(meshes.MeshError, match="no cell midpoint"):
        meshes.mark_patch(surface, 8, lambda x: x[2] > 10)


def test_rectangle_diagonals_are_mirror_symmetric_and_checked(comm):
    from geometries import flat

    mesh = flat.rectangle(2.0, 1.0, 2, 2, comm=comm).mesh
    x = mesh.geometry.x
    cells = mesh.geometry.dofmap
    # mirror symmetry about y = 1/2: the set of cell centroids maps onto itself
    c = np.round(x[cells].mean(axis=1)[:, :2], 9)
    local = {tuple(p) for p in c.tolist()}
    every = set().union(*comm.allgather(local))
    assert {(px, round(1.0 - py, 9)) for px, py in every} == every
    with pytest.raises(ValueError, match="diagonals"):
        flat.rectangle(2.0, 1.0, 2, 2, comm=comm, diagonals="crossed")


def test_sphere_zone_area_and_outward_normal(comm):
    from geometries.curved import sphere_zone

    R, top = 10.0, np.deg2rad(72.0)
    mesh = sphere_zone(R, top, 8, order=2, comm=comm).mesh
    area = fields.integral(1.0, mesh)
    assert abs(area - 0.5 * np.pi * R**2 * np.sin(top)) < 1e-4 * area
    x, n = ufl.SpatialCoordinate(mesh), ufl.CellNormal(mesh)
    assert fields.integral(ufl.dot(x, n) / R, mesh) > 0.999 * area  # n = x/R, outward


def test_sine_arch_nodes_lie_on_the_arch_and_normal_is_up_at_the_crown(comm):
    from geometries import sine_arch

    span, rise = 2.0, 0.1
    surface = sine_arch(span, 0.25, rise, 16, 1, order=2, comm=comm)
    x = surface.mesh.geometry.x
    assert np.allclose(x[:, 2], rise * np.sin(np.pi * x[:, 0] / span), atol=1e-14)
    # arc length of the arch times the width, to the accuracy of P2 geometry
    s = np.linspace(0, span, 20001)
    slope = rise * np.pi / span * np.cos(np.pi * s / span)
    f = np.sqrt(1 + slope**2)
    length = np.sum((f[1:] + f[:-1]) / 2 * np.diff(s))
    assert fields.integral(1.0, surface.mesh) == pytest.approx(0.25 * length, rel=1e-7)
    N = meshes.reference_normal(surface.mesh)
    assert fields.integral(N[2], surface.mesh) > 0.99 * 0.25 * span


def test_sphere_graded_by_a_size_function(comm):
    """``size``: cells of about 0.08 + |z| in the band |z| < 0.1 (median diameter 0.16),
    0.4 near the poles (median 0.41; without ``size`` 0.39 everywhere)."""
    surface = closed.sphere(1.0, h=0.4, order=1, comm=comm, size=lambda x, y, z: 0.08 + abs(z))
    mesh = surface.mesh
    cells = np.arange(mesh.topology.index_map(2).size_local, dtype=np.int32)
    diameter = mesh.h(2, cells)
    z = np.abs(dolfinx.mesh.compute_midpoints(mesh, 2, cells)[:, 2])
    band = np.concatenate(comm.allgather(diameter[z < 0.1]))
    caps = np.concatenate(comm.allgather(diameter[z > 0.8]))
    assert np.median(band) < 0.2 and np.median(caps) > 0.3


def test_sphere_octant_area_edges_and_grading(comm):
    """The eighth sphere of the cortex side by side: area π R²/2, three quarter-circle edges
    tagged by their plane, the anchor's 1,246 cells from its point sizes."""
    from geometries import curved

    surface = curved.sphere_octant(1.0, 0.1, 0.04, order=2, comm=comm)
    mesh = surface.mesh
    assert fields.integral(1.0, mesh) == pytest.approx(np.pi / 2, rel=1e-5)
    ds = ufl.ds(domain=mesh, subdomain_data=surface.facet_tags)
    for tag in (curved.PLANE_X, curved.PLANE_Y, curved.PLANE_Z):
        assert fields.integral(1.0, mesh, ds(tag)) == pytest.approx(np.pi / 2, rel=1e-6)
    cells = mesh.comm.allreduce(mesh.topology.index_map(2).size_local)
    assert 1100 < cells < 1400
    with pytest.raises(ValueError, match="positive"):
        curved.sphere_octant(1.0, 0.1, 0.0, comm=comm)
