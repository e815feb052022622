"""Closed surfaces: sphere and torus, outward normals."""

from __future__ import annotations

from mpi4py import MPI

from geometries import _gmsh

SURFACE = 1  # physical tag of the whole surface


def sphere(
    radius: float = 1.0,
    h: float = 0.2,
    order: int = 1,
    comm: MPI.Comm = MPI.COMM_WORLD,
    size=None,
):
    """Triangulated sphere with element size ``h``, tagged `SURFACE`; with ``size`` (a
    function of x, y, z) the element size is min(h, size(x, y, z)), e.g. finer at a furrow."""
    if not radius > 0 or not h > 0:
        raise ValueError(f"radius and h must be positive, got radius={radius}, h={h}")
    return _occ_boundary("sphere", lambda occ: occ.addSphere(0, 0, 0, radius), h, order, comm, size)


def ellipsoid(
    a: float,
    b: float,
    c: float,
    h: float = 0.2,
    order: int = 1,
    comm: MPI.Comm = MPI.COMM_WORLD,
):
    """Ellipsoid x²/a² + y²/b² + z²/c² = 1 (a unit sphere dilated), tagged `SURFACE`."""
    if not (min(a, b, c) > 0 and h > 0):
        raise ValueError(f"semi-axes and h must be positive, got {a}, {b}, {c}, h={h}")

    def add(occ):
        tag = occ.addSphere(0, 0, 0, 1.0)
        occ.dilate([(3, tag)], 0, 0, 0, a, b, c)

    return _occ_boundary("ellipsoid", add, h, order, comm)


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
    return _occ_boundary("torus", lambda occ: occ.addTorus(0, 0, 0, major, minor), h, order, comm)


def _occ_boundary(name, add_solid, h, order, comm, size=None):
    """The boundary surface of an OpenCASCADE solid, meshed with element size ``h`` (or
    min(h, size(x, y, z)))."""
    import gmsh

    with _gmsh.session(name, comm) as builder:
        if builder:
            add_solid(gmsh.model.occ)
            gmsh.model.occ.synchronize()
            surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
            _gmsh.physical_group(2, surfaces, SURFACE, name)
            gmsh.option.setNumber("Mesh.MeshSizeMax", h)
            if size is None:
                gmsh.option.setNumber("Mesh.MeshSizeMin", h)
            else:
                _gmsh.size_callback(lambda x, y, z: min(h, size(x, y, z)))
        return _gmsh.finish(comm, order)
