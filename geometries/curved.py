"""Open curved surfaces meshed as images of a rectangle (nodes on the exact surface).

Edge tags are those of `geometries.flat.rectangle` in the parameter rectangle: `LEFT`
(first parameter at its start), `RIGHT`, `BOTTOM` (second parameter at its start), `TOP`.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from geometries.flat import rectangle


def cylinder_sector(
    radius: float,
    length: float,
    angle: tuple,
    n_angle: int,
    n_length: int,
    order: int = 2,
    comm: MPI.Comm = MPI.COMM_WORLD,
):
    """{(R sin φ, y, R cos φ): φ in angle, 0 ≤ y ≤ length}, axis along y, normal outward.

    LEFT/RIGHT are the straight edges φ = angle[0] / angle[1], BOTTOM/TOP the arcs y = 0 / length.
    """
    phi0, phi1 = angle

    def to_cylinder(s, t):
        phi = phi0 + (phi1 - phi0) * s
        return radius * np.sin(phi), length * t, radius * np.cos(phi)

    # parameter rectangle [0, 1]²; orientation: ∂_φ × ∂_y points along +r (outward)
    return rectangle(1.0, 1.0, n_angle, n_length, order=order, comm=comm, mapping=to_cylinder)


def sine_arch(
    span: float,
    width: float,
    rise: float,
    n_span: int,
    n_width: int = 1,
    order: int = 2,
    comm: MPI.Comm = MPI.COMM_WORLD,
):
    """{(x, y, rise sin(πx/span)): 0 ≤ x ≤ span, 0 ≤ y ≤ width}: a shallow arch (or a
    corrugation when ``rise`` < 0), normal upward at the crown. Edges as in
    `geometries.flat.rectangle`: LEFT/RIGHT the supports x = 0 / span, BOTTOM/TOP y = 0 /
    width."""

    def to_arch(x, y):
        return x, y, rise * np.sin(np.pi * x / span)

    return rectangle(span, width, n_span, n_width, order=order, comm=comm, mapping=to_arch)


def slit_annulus(
    inner: float,
    outer: float,
    n_radial: int,
    n_angle: int,
    order: int = 1,
    comm: MPI.Comm = MPI.COMM_WORLD,
):
    """Annulus inner ≤ r ≤ outer in z = 0 cut along the positive x axis, normal +z.

    LEFT/RIGHT are the circles r = inner / outer, BOTTOM the slit edge at θ = 0 and TOP the
    slit edge at θ = 2π (the two coincide in space but are not connected).
    """

    def to_annulus(s, t):
        r = inner + (outer - inner) * s
        theta = 2 * np.pi * t
        return r * np.cos(theta), r * np.sin(theta), 0 * s

    return rectangle(1.0, 1.0, n_radial, n_angle, order=order, comm=comm, mapping=to_annulus)


def sphere_zone(
    radius: float,
    top_latitude: float,
    n: int,
    order: int = 2,
    comm: MPI.Comm = MPI.COMM_WORLD,
):
    """A quarter of the spherical zone between the equator and latitude ``top_latitude``
    (radians), 0 ≤ φ ≤ π/2 in azimuth, normal outward: the quarter of a hemisphere with a
    polar hole (the pinched hemisphere). n × n cells.

    LEFT is the meridian φ = 0 (plane y = 0), RIGHT the meridian φ = π/2 (plane x = 0),
    BOTTOM the equator, TOP the rim of the hole.
    """

    def to_sphere(s, t):
        phi, theta = 0.5 * np.pi * s, top_latitude * t
        c = radius * np.cos(theta)
        return c * np.cos(phi), c * np.sin(phi), radius * np.sin(theta)

    return rectangle(1.0, 1.0, n, n, order=order, comm=comm, mapping=to_sphere)


# Edge tags of `sphere_octant`: the arcs in the planes x = 0, y = 0, z = 0.
PLANE_X, PLANE_Y, PLANE_Z = 11, 12, 13


def sphere_octant(
    radius: float,
    h_pole: float,
    h_rim: float,
    order: int = 2,
    comm: MPI.Comm = MPI.COMM_WORLD,
):
    """The eighth x, y, z ≥ 0 of the sphere |x| = radius, normal outward, meshed by gmsh's
    own kernel from point sizes: ``h_pole`` at (0, R, 0), ``h_rim`` at (R, 0, 0) and
    (0, 0, R), graded in between (the geometry of da Rocha, Bleyer & Turlier's
    active-viscous-shell, whose division plane is y = 0). Its three edges are tagged
    `PLANE_X`, `PLANE_Y`, `PLANE_Z` (the arc in that plane), for `boundary.Symmetry`."""
    import gmsh

    from geometries import _gmsh

    bad = {k: v for k, v in dict(radius=radius, h_pole=h_pole, h_rim=h_rim).items() if not v > 0}
    if bad:
        raise ValueError(f"sphere octant: these must be positive: {bad}")
    with _gmsh.session("sphere_octant", comm) as builder:
        if builder:
            geo = gmsh.model.geo
            centre = geo.addPoint(0, 0, 0, h_pole)
            ex = geo.addPoint(radius, 0, 0, h_rim)
            ey = geo.addPoint(0, radius, 0, h_pole)
            ez = geo.addPoint(0, 0, radius, h_rim)
            arcs = {
                PLANE_Z: geo.addCircleArc(ex, centre, ey),
                PLANE_X: geo.addCircleArc(ey, centre, ez),
                PLANE_Y: geo.addCircleArc(ez, centre, ex),
            }
            loop = geo.addCurveLoop([arcs[PLANE_Z], arcs[PLANE_X], arcs[PLANE_Y]])
            face = geo.addSurfaceFilling([loop], sphereCenterTag=centre)
            geo.synchronize()
            _gmsh.physical_group(2, [face], 10, "octant")
            for tag, name in ((PLANE_X, "x=0"), (PLANE_Y, "y=0"), (PLANE_Z, "z=0")):
                _gmsh.physical_group(1, [arcs[tag]], tag, name)
        surface = _gmsh.finish(comm, order)
    from geometries.occ import _outward

    return _outward(surface, lambda X: X)
