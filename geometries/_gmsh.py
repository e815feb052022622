"""The gmsh session shared by the builders: started once, model built on one rank."""

from __future__ import annotations

import contextlib

from mpi4py import MPI

from fenics_active import meshes


@contextlib.contextmanager
def session(name: str, comm: MPI.Comm, rank: int = 0):
    """A fresh gmsh model called ``name``; yields True on the rank that builds it."""
    import gmsh

    with meshes.gmsh_initialised():
        gmsh.model.add(name)
        try:
            yield comm.rank == rank
        finally:
            gmsh.model.remove()


def finish(comm: MPI.Comm, order: int, rank: int = 0, mapping=None) -> meshes.Surface:
    """Mesh the model (on ``rank``) to the given geometric order and distribute it.

    ``mapping(x, y) -> (X, Y, Z)`` moves every node of a mesh made in the plane z = 0.
    """
    import gmsh
    import numpy as np

    if order not in (1, 2):
        raise ValueError(f"geometric order must be 1 or 2, got {order}")
    if comm.rank == rank:
        gmsh.model.mesh.generate(2)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        if mapping is not None:
            tags, coords, _ = gmsh.model.mesh.getNodes()
            xyz = np.reshape(coords, (-1, 3))
            mapped = np.stack(mapping(xyz[:, 0], xyz[:, 1]), axis=1)
            for tag, p in zip(tags, mapped, strict=True):
                gmsh.model.mesh.setNode(int(tag), p.tolist(), [])
    return meshes.from_gmsh(gmsh.model, comm, rank)


def physical_group(dim: int, entities: list[int], tag: int, name: str) -> None:
    """A named physical group (written for gmsh 4.8, Debian 12's, and later)."""
    import gmsh

    gmsh.model.addPhysicalGroup(dim, entities, tag)
    gmsh.model.setPhysicalName(dim, tag, name)


def size_callback(size) -> None:
    """Element sizes from ``size(x, y, z)`` (gmsh's mesh size callback, whose arguments
    differ across gmsh versions; the size sources of points and boundaries are switched off
    so that it alone decides)."""
    import gmsh

    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.model.mesh.setSizeCallback(lambda dim, tag, x, y, z, *lc: size(x, y, z))
