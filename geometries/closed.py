"""Closed surfaces: sphere and torus, outward normals."""

from __future__ import annotations

from mpi4py import MPI

from geometries import _gmsh

SURFACE = 1  # physical tag of the whole sphere


def sphere(radius: float = 1.0, h: float = 0.2, order: int = 1, comm: MPI.Comm = MPI.COMM_WORLD):
    """Triangulated sphere with element size ``h``, tagged `SURFACE`."""
    if not radius > 0 or not h > 0:
        raise ValueError(f"radius and h must be positive, got radius={radius}, h={h}")
    import gmsh

    with _gmsh.session("sphere", comm) as builder:
        if builder:
            gmsh.model.occ.addSphere(0, 0, 0, radius)
            gmsh.model.occ.synchronize()
            surfaces = [tag for dim, tag in gmsh.model.getEntities(2)]
            _gmsh.physical_group(2, surfaces, SURFACE, "sphere")
            gmsh.option.setNumber("Mesh.MeshSizeMin", h)
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        return _gmsh.finish(comm, order)


def torus(
    major: float = 2.0,
    minor: float = 0.5,
    h: float = 0.2,
    order: int = 1,
    comm: MPI.Comm = MPI.COMM_WORLD,
):
    """Torus about the z axis, tube radius ``minor`` at distance ``major``, tagged `SURFACE`."""
    if not (major > minor > 0 and h > 0):
        raise ValueError(f"need major > minor > 0 and h > 0, got {major}, {minor}, {h}")
    import gmsh

    with _gmsh.session("torus", comm) as builder:
        if builder:
            gmsh.model.occ.addTorus(0, 0, 0, major, minor)
            gmsh.model.occ.synchronize()
            surfaces = [tag for dim, tag in gmsh.model.getEntities(2)]
            _gmsh.physical_group(2, surfaces, SURFACE, "torus")
            gmsh.option.setNumber("Mesh.MeshSizeMin", h)
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        return _gmsh.finish(comm, order)
