"""Surface meshes: gmsh models to distributed DOLFINx meshes, and the checks a shell mesh must pass.

A surface of fenics_active is a mesh of triangles (first- or second-order) embedded in 3D,
consistently oriented, with no degenerate cell. The checks run collectively on all ranks
before any form is built, so bad input stops with an error naming the problem.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI

from fenics_active import compat


class MeshError(ValueError):
    """A mesh that fenics_active cannot use as a surface."""


@dataclass
class Surface:
    """A surface mesh with its physical tags (cells: patches; facets: boundary curves)."""

    mesh: dolfinx.mesh.Mesh
    cell_tags: dolfinx.mesh.MeshTags | None = None
    facet_tags: dolfinx.mesh.MeshTags | None = None

    @property
    def comm(self) -> MPI.Comm:
        return self.mesh.comm

    def facets(self, tag: int) -> np.ndarray:
        """Local facet indices with physical tag ``tag``; an error if no rank has any."""
        return _tagged(self.facet_tags, tag, "facet", self.comm)

    def cells(self, tag: int) -> np.ndarray:
        """Local cell indices with physical tag ``tag``; an error if no rank has any."""
        return _tagged(self.cell_tags, tag, "cell", self.comm)


def mark_patch(surface: Surface, tag: int, inside) -> Surface:
    """A copy of ``surface`` whose cells with midpoint x where ``inside(x)`` (vectorised over
    the columns of a 3 × n array) carry the cell tag ``tag`` (a named patch: a band, a cap, a
    ring); other cells keep their tags. An error if no cell of any rank is inside."""
    mesh = surface.mesh
    tdim = mesh.topology.dim
    n = mesh.topology.index_map(tdim).size_local + mesh.topology.index_map(tdim).num_ghosts
    cells = np.arange(n, dtype=np.int32)
    mid = dolfinx.mesh.compute_midpoints(mesh, tdim, cells)
    chosen = np.asarray(inside(mid.T), dtype=bool)
    if not mesh.comm.allreduce(int(chosen.sum()), op=MPI.SUM):
        raise MeshError(f"patch {tag}: no cell midpoint satisfies the predicate")
    values = np.zeros(n, dtype=np.int32)
    if surface.cell_tags is not None:
        values[surface.cell_tags.indices] = surface.cell_tags.values
    values[chosen] = tag
    keep = np.flatnonzero(values)
    tags = dolfinx.mesh.meshtags(mesh, tdim, cells[keep], values[keep])
    return Surface(mesh, tags, surface.facet_tags)


def _tagged(tags, tag: int, what: str, comm: MPI.Comm) -> np.ndarray:
    if isinstance(tag, bool) or not isinstance(tag, (int, np.integer)):
        raise MeshError(
            f"{what} tags are integers (gmsh physical group numbers, e.g. geometries.flat.LEFT),"
            f" got {tag!r}"
        )
    if tags is None:
        raise MeshError(f"the mesh has no {what} tags, so {what} tag {tag} cannot be found")
    found = tags.find(tag)
    if comm.allreduce(len(found), op=MPI.SUM) == 0:
        known = sorted({int(t) for t in comm.allreduce(list(np.unique(tags.values)), op=MPI.SUM)})
        raise MeshError(f"no {what} carries physical tag {tag}; the mesh has {what} tags {known}")
    return found


def from_gmsh(model, comm: MPI.Comm = MPI.COMM_WORLD, rank: int = 0) -> Surface:
    """Distribute a gmsh model held on ``rank`` and check it as a surface (see `check`)."""
    mesh, cell_tags, facet_tags = compat.model_to_mesh(model, comm, rank, gdim=3)
    surface = Surface(mesh, cell_tags, facet_tags)
    check(surface.mesh)
    return surface


def read_msh(filename: str, comm: MPI.Comm = MPI.COMM_WORLD, rank: int = 0) -> Surface:
    """Read a gmsh ``.msh`` (or mesh a ``.geo``) file on ``rank`` and distribute it."""
    import gmsh

    with gmsh_initialised():
        if comm.rank == rank:
            gmsh.open(str(filename))
            if str(filename).endswith(".geo"):
                gmsh.model.mesh.generate(2)
        return from_gmsh(gmsh.model, comm, rank)


@contextlib.contextmanager
def gmsh_initialised():
    """gmsh initialised for the duration, quiet; left as found (a user's session stays open)."""
    import gmsh

    # gmsh.isInitialized is missing before gmsh 4.9 (Debian 12 ships 4.8)
    is_initialised = getattr(gmsh, "isInitialized", lambda: _gmsh_started[0])
    started = not is_initialised()
    if started:
        gmsh.initialize()
        _gmsh_started[0] = True
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        yield
    finally:
        if started:
            gmsh.finalize()
            _gmsh_started[0] = False


_gmsh_started = [False]


def check(mesh: dolfinx.mesh.Mesh, rel_area_tol: float = 1e-10) -> None:
    """Refuse a mesh that is not a consistently oriented triangle surface in 3D.

    Checks, collectively: topological dimension 2 in geometric dimension 3; triangles;
    no cell whose area is below ``rel_area_tol`` times its squared longest edge; and
    consistent orientation, tested on every interior edge: the edge tangents
    ``n × ν`` seen from the two cells (cell normal ``n`` of the vertex order, in-plane
    conormal ``ν``) must be opposite, whatever the angle between the cells; and, for a
    closed surface, outward normals (`_check_outward`).
    """
    tdim, gdim = mesh.topology.dim, mesh.geometry.dim
    if tdim != 2 or gdim != 3:
        raise MeshError(
            f"a surface in 3D is needed (topological dimension 2, geometric dimension 3); "
            f"this mesh has topological dimension {tdim} in geometric dimension {gdim}"
        )
    if mesh.topology.cell_type != dolfinx.mesh.CellType.triangle:
        raise MeshError(f"triangle cells are needed, this mesh has {mesh.topology.cell_type.name}")
    _check_cell_sizes(mesh, rel_area_tol)
    _check_orientation(mesh)
    _check_outward(mesh)


def _check_cell_sizes(mesh, rel_area_tol: float) -> None:
    x = mesh.geometry.x
    cells = mesh.geometry.dofmap[:, :3]  # the vertices come first in every Lagrange layout
    p0, p1, p2 = (x[cells[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(p1 - p0, p2 - p0), axis=1)
    longest = np.max([np.sum((a - b) ** 2, axis=1) for a, b in ((p0, p1), (p1, p2), (p2, p0))], 0)
    bad = np.flatnonzero(~(area > rel_area_tol * longest))  # also catches NaN coordinates
    nbad = mesh.comm.allreduce(len(bad), op=MPI.SUM)
    if nbad:
        where = x[cells[bad[0]]].tolist() if len(bad) else None
        raise MeshError(
            f"{nbad} degenerate cell(s) (area below {rel_area_tol:g} x squared longest edge, "
            f"or non-finite coordinates)"
            + (f"; for example the cell with vertices {where}" if where else "")
        )


def reference_normal(mesh) -> ufl.core.expr.Expr:
    """Unit normal of each cell from its vertex order, e_1 × e_2 / |e_1 × e_2|."""
    J = ufl.Jacobian(mesh)
    c = ufl.cross(J[:, 0], J[:, 1])
    return c / ufl.sqrt(ufl.dot(c, c))


def _check_orientation(mesh) -> None:
    n = reference_normal(mesh)
    nu = ufl.FacetNormal(mesh)
    tau_p, tau_m = ufl.cross(n("+"), nu("+")), ufl.cross(n("-"), nu("-"))
    # dot(tau_p, tau_m) is -1 on consistently oriented edges and +1 on flipped ones
    flipped = ufl.conditional(ufl.gt(ufl.dot(tau_p, tau_m), 0.0), 1.0, 0.0)
    form = compat.form(flipped * ufl.dS(domain=mesh))
    length = mesh.comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)
    if length > 0.0:
        raise MeshError(
            f"the surface is not consistently oriented: interior edges of total length "
            f"{length:.3g} join cells whose normals (from the vertex order) point to opposite "
            f"sides; reorient the cells (gmsh: Mesh.reverse on the offending surfaces)"
        )


def enclosed_volume(mesh) -> float:
    """V = ∫ X·N dS / 3 over the whole surface, N from the vertex order: the enclosed volume
    of a closed surface, positive when N points outwards."""
    X = ufl.SpatialCoordinate(mesh)
    form = compat.form(ufl.dot(X, reference_normal(mesh)) / 3 * ufl.dx(domain=mesh))
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)


def _check_outward(mesh) -> None:
    """A closed surface must have outward normals: an inward one flips every up-down term
    (pressure, spontaneous curvature, active torques) and the sign of the volume."""
    mesh.topology.create_connectivity(1, 2)
    boundary = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    if mesh.comm.allreduce(len(boundary), op=MPI.SUM):
        return
    volume = enclosed_volume(mesh)
    if not volume > 0:
        raise MeshError(
            f"the closed surface's normals (from the vertex order) point inwards: its signed "
            f"enclosed volume is {volume:.4g}; reverse the orientation of its cells "
            f"(gmsh: Mesh.reverse, or reverse the surface loop)"
        )


def coordinate_degree(mesh) -> int:
    """Polynomial degree of the geometry (1: flat triangles, 2: curved)."""
    return mesh.geometry.cmap.degree


def vector_space(mesh, degree: int):
    """The Lagrange space of 3-vectors on the surface."""
    return dolfinx.fem.functionspace(mesh, ("Lagrange", degree, (3,)))


def position(mesh) -> dolfinx.fem.Function:
    """The mesh position X as a Function of the coordinate element's Lagrange space.

    Use this, not ``ufl.SpatialCoordinate``, as the reference position of a shell: UFL
    differentiates SpatialCoordinate as if ∇X were the identity, so ∇∇X vanishes even on a
    curved cell, where the tangential gradient of X is the projector I - N⊗N and its
    derivative carries the reference curvature.
    """
    V = vector_space(mesh, coordinate_degree(mesh))
    X = dolfinx.fem.Function(V, name="X")
    X.interpolate(lambda x: x)
    return X


def smallest_altitudes(points: np.ndarray, cell_nodes: np.ndarray) -> np.ndarray:
    """2|T|/(longest edge) of each cell's vertex triangle: ``points`` (nodes, 3), the
    vertices being the first three of each row of ``cell_nodes``."""
    vertices = points[cell_nodes[:, :3]]
    a, b, c = vertices[:, 0], vertices[:, 1], vertices[:, 2]
    twice_area = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    return twice_area / np.linalg.norm(vertices[:, [1, 2, 0]] - vertices, axis=2).max(axis=1)


def cell_heights(mesh) -> dolfinx.fem.Function:
    """The cells' smallest altitudes (`smallest_altitudes`) as a DG0 Function."""
    Q = dolfinx.fem.functionspace(mesh, ("Discontinuous Lagrange", 0))
    a = dolfinx.fem.Function(Q, name="a")
    a.x.array[Q.dofmap.list[:, 0]] = smallest_altitudes(mesh.geometry.x, mesh.geometry.dofmap)
    return a


def cell_diameter(mesh) -> dolfinx.fem.Function:
    """Cell diameters (longest vertex distance) as a DG0 Function.

    UFL's CellDiameter is not compiled by FFCx 0.9 on second-order cells; this works for both.
    """
    Q = dolfinx.fem.functionspace(mesh, ("Discontinuous Lagrange", 0))
    h = dolfinx.fem.Function(Q, name="h")
    cells = np.arange(mesh.topology.index_map(mesh.topology.dim).size_local, dtype=np.int32)
    h.x.array[: len(cells)] = compat.cell_sizes(mesh, cells)
    h.x.scatter_forward()
    return h
