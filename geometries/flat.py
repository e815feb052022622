"""Flat surfaces in the plane z = 0: rectangles and strips, with tagged edges."""

from __future__ import annotations

from mpi4py import MPI

from geometries import _gmsh

# physical tags of a rectangle's edges and face
LEFT, RIGHT, BOTTOM, TOP, FACE = 1, 2, 3, 4, 10


def rectangle(
    length: float,
    width: float,
    nx: int,
    ny: int,
    order: int = 1,
    structured: bool = True,
    comm: MPI.Comm = MPI.COMM_WORLD,
    mapping=None,
    diagonals: str = "alternate",
):
    """[0, length] × [0, width] in z = 0 with ``nx × ny`` divisions.

    Edges are tagged `LEFT` (x = 0), `RIGHT` (x = length), `BOTTOM` (y = 0), `TOP`
    (y = width), the face `FACE`. ``structured`` gives a transfinite (right-triangle) mesh,
    otherwise a frontal Delaunay mesh of size length/nx. Normals point to +z.

    ``diagonals``: "alternate" (default: the mesh is mirror-symmetric about both mid-lines),
    "left" or "right" (every diagonal one way). Why alternate: with one-way diagonals a
    planar deformation couples into the soft twisting modes of a long strip, and the
    end-moment roll-up (nx = 24) left the plane at 81 % of the moment and Newton diverged;
    with alternating diagonals it rolls up to the closed circle (tests/test_solvers.py).

    ``mapping(x, y) -> (X, Y, Z)`` (vectorised), if given, moves every node, including the
    edge nodes of second-order meshes, so curved surfaces that are images of a rectangle
    (cylinder sectors, slit annuli) are meshed with their nodes on the exact surface.
    """
    if not (length > 0 and width > 0 and nx >= 1 and ny >= 1):
        raise ValueError(f"need positive sizes and divisions, got {length}, {width}, {nx}, {ny}")
    if diagonals not in _ARRANGEMENTS:
        raise ValueError(f"diagonals must be one of {sorted(_ARRANGEMENTS)}, got {diagonals!r}")
    import gmsh

    with _gmsh.session("rectangle", comm) as builder:
        if builder:
            geo = gmsh.model.geo
            corners = [
                geo.addPoint(x, y, 0) for x, y in ((0, 0), (length, 0), (length, width), (0, width))
            ]
            edges = {
                BOTTOM: geo.addLine(corners[0], corners[1]),
                RIGHT: geo.addLine(corners[1], corners[2]),
                TOP: geo.addLine(corners[2], corners[3]),
                LEFT: geo.addLine(corners[3], corners[0]),
            }
            face = geo.addPlaneSurface(
                [geo.addCurveLoop([edges[k] for k in (BOTTOM, RIGHT, TOP, LEFT)])]
            )
            if structured:
                for tag, curve in edges.items():
                    geo.mesh.setTransfiniteCurve(curve, (nx if tag in (BOTTOM, TOP) else ny) + 1)
                geo.mesh.setTransfiniteSurface(face, _ARRANGEMENTS[diagonals])
            geo.synchronize()
            for tag, curve in edges.items():
                _gmsh.physical_group(1, [curve], tag, _NAMES[tag])
            _gmsh.physical_group(2, [face], FACE, "face")
            if not structured:
                gmsh.option.setNumber("Mesh.MeshSizeMax", length / nx)
        return _gmsh.finish(comm, order, mapping=mapping)


_ARRANGEMENTS = {"alternate": "Alternate", "left": "Left", "right": "Right"}
_NAMES = {LEFT: "left", RIGHT: "right", BOTTOM: "bottom", TOP: "top"}
