"""Open surfaces from OpenCASCADE: disc, tube (open cylinder) and spherical cap.

Each is meshed with element size ``h``, first or second order, on one rank and distributed;
the face is tagged `FACE` and the boundary curves `EDGE` (disc, cap) or `BOTTOM`/`TOP`
(tube). Normals: +z for the disc, outward (away from the axis / centre) for tube and cap.
"""

from __future__ import annotations

import numpy as np
import ufl
from mpi4py import MPI

from geometries import _gmsh

FACE = 10
EDGE, BOTTOM, TOP = 1, 3, 4


def _positive(name, **values):
    bad = {k: v for k, v in values.items() if not (np.isfinite(v) and v > 0)}
    if bad:
        raise ValueError(f"{name}: these must be positive: {bad}")


def _mesh_size(h):
    import gmsh

    gmsh.option.setNumber("Mesh.MeshSizeMin", h)
    gmsh.option.setNumber("Mesh.MeshSizeMax", h)


def disc(radius: float, h: float, order: int = 1, comm: MPI.Comm = MPI.COMM_WORLD):
    """The disc r ≤ radius in z = 0."""
    _positive("disc", radius=radius, h=h)
    import gmsh

    with _gmsh.session("disc", comm) as builder:
        if builder:
            occ = gmsh.model.occ
            face = occ.addDisk(0, 0, 0, radius, radius)
            occ.synchronize()
            edges = [t for _, t in gmsh.model.getBoundary([(2, face)], oriented=False)]
            _gmsh.physical_group(2, [face], FACE, "disc")
            _gmsh.physical_group(1, edges, EDGE, "edge")
            _mesh_size(h)
        return _gmsh.finish(comm, order)


def tube(radius: float, length: float, h: float, order: int = 1, comm: MPI.Comm = MPI.COMM_WORLD):
    """The open cylinder x² + y² = radius², 0 ≤ z ≤ length; BOTTOM at z = 0, TOP at z = length."""
    _positive("tube", radius=radius, length=length, h=h)
    import gmsh

    with _gmsh.session("tube", comm) as builder:
        if builder:
            occ = gmsh.model.occ
            # extruded downwards from z = length: gmsh then orients the normals outwards
            circle = occ.addCircle(0, 0, length, radius)
            out = occ.extrude([(1, circle)], 0, 0, -length)
            occ.synchronize()
            face = [t for d, t in out if d == 2]
            curves = [t for _, t in gmsh.model.getBoundary([(2, f) for f in face], oriented=False)]
            z = {c: gmsh.model.occ.getCenterOfMass(1, c)[2] for c in curves}
            _gmsh.physical_group(2, face, FACE, "tube")
            _gmsh.physical_group(1, [c for c in curves if z[c] < length / 2], BOTTOM, "bottom")
            _gmsh.physical_group(1, [c for c in curves if z[c] > length / 2], TOP, "top")
            _mesh_size(h)
        return _outward(_gmsh.finish(comm, order), lambda X: ufl.as_vector((X[0], X[1], 0 * X[2])))


def spherical_cap(
    radius: float, angle: float, h: float, order: int = 1, comm: MPI.Comm = MPI.COMM_WORLD
):
    """The part of the sphere |x| = radius within the polar angle ``angle`` of the north
    pole (0 < angle < π), its rim tagged EDGE: a unit disc mesh mapped onto the sphere by
    polar angle = angle × (distance from the centre), every node (also the mid-edge nodes
    of second-order cells) on the exact sphere."""
    _positive("spherical cap", radius=radius, h=h, angle=angle)
    if not angle < np.pi:
        raise ValueError(f"spherical cap: angle must be below pi, got {angle}")
    import gmsh

    def onto_sphere(x, y):
        rho = np.hypot(x, y)
        theta = angle * rho
        scale = np.where(rho > 0, np.sin(theta) / np.where(rho > 0, rho, 1.0), angle)
        return radius * scale * x, radius * scale * y, radius * np.cos(theta)

    with _gmsh.session("cap", comm) as builder:
        if builder:
            occ = gmsh.model.occ
            face = occ.addDisk(0, 0, 0, 1.0, 1.0)
            occ.synchronize()
            edges = [t for _, t in gmsh.model.getBoundary([(2, face)], oriented=False)]
            _gmsh.physical_group(2, [face], FACE, "cap")
            _gmsh.physical_group(1, edges, EDGE, "rim")
            _mesh_size(h / (radius * angle))
        surface = _gmsh.finish(comm, order, mapping=onto_sphere)
    return _outward(surface, lambda X: X)


def _outward(surface, direction):
    """Refuse inward normals: ∫ N · direction(X) dS must be positive."""
    from fenics_active import fields, meshes

    mesh = surface.mesh
    X = ufl.SpatialCoordinate(mesh)
    if fields.integral(ufl.dot(meshes.reference_normal(mesh), direction(X)), mesh) <= 0:
        raise RuntimeError("the surface's normals point inwards (gmsh orientation)")
    return surface
