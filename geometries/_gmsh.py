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


def finish(comm: MPI.Comm, order: int, rank: int = 0) -> meshes.Surface:
    """Mesh the model (on ``rank``) to the given geometric order and distribute it."""
    import gmsh

    if order not in (1, 2):
        raise ValueError(f"geometric order must be 1 or 2, got {order}")
    if comm.rank == rank:
        gmsh.model.mesh.generate(2)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
    return meshes.from_gmsh(gmsh.model, comm, rank)


def physical_group(dim: int, entities: list[int], tag: int, name: str) -> None:
    """A named physical group (written for gmsh 4.8, Debian 12's, and later)."""
    import gmsh

    gmsh.model.addPhysicalGroup(dim, entities, tag)
    gmsh.model.setPhysicalName(dim, tag, name)
