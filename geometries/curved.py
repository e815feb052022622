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
