"""Edge conditions of a shell: clamped, simply supported, symmetry plane; free is the default.

Each condition gives Dirichlet conditions on the displacement and, where the rotation of
the edge is prescribed (``prescribes_rotation``), ``target_normal(state, geom)``: the unit
normal that the surface ``geom`` (deformed or reference) must keep there. The normal is
imposed weakly by the edge terms of `forms.InteriorPenalty.constrained`, since rotations
are not degrees of freedom of a C0 displacement method; the angle to the target is
measured against the same angle on the reference mesh, whose discrete normal is not
exactly in a symmetry plane.
"""

from __future__ import annotations

from dataclasses import dataclass

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI


def _dofs(V, surface, tag, component=None):
    facets = surface.facets(tag)
    fdim = surface.mesh.topology.dim - 1
    if component is None:
        return dolfinx.fem.locate_dofs_topological(V, fdim, facets)
    Vc = V.sub(component)
    return dolfinx.fem.locate_dofs_topological(Vc, fdim, facets)


def _fix(V, surface, tag, components):
    bcs = []
    for c in components:
        dofs = _dofs(V, surface, tag, c)
        bcs.append(dolfinx.fem.dirichletbc(dolfinx.default_scalar_type(0.0), dofs, V.sub(c)))
    return bcs


@dataclass
class Clamped:
    """u = 0 and n = N (the reference normal) on the edges tagged ``tag``."""

    tag: int
    prescribes_rotation = True

    def dirichlet(self, V, surface):
        return _fix(V, surface, self.tag, (0, 1, 2))

    def target_normal(self, state, geom):
        return state.rest.n


@dataclass
class SimplySupported:
    """The listed displacement ``components`` vanish (default all: a pinned edge); rotation free."""

    tag: int
    components: tuple = (0, 1, 2)
    prescribes_rotation = False

    def dirichlet(self, V, surface):
        return _fix(V, surface, self.tag, self.components)

    def target_normal(self, state, geom):
        return None


@dataclass
class Symmetry:
    """A symmetry plane with normal along coordinate ``axis``: u_axis = 0 and n·e_axis = 0.

    The surface must meet the plane at right angles in the reference configuration. The
    in-plane rotation about the normal vanishes there too (``holds_in_plane_rotation``: a
    mirror image turns the other way), imposed weakly by
    `forms.InteriorPenalty.torque_mirrored` where a law supplies a normal torque.
    """

    tag: int
    axis: int
    prescribes_rotation = True
    holds_in_plane_rotation = True

    @property
    def slide_plane(self) -> int:
        """ALE may slide this edge's nodes within the plane x_axis = 0 (`dynamics.Flow`)."""
        return self.axis

    def dirichlet(self, V, surface):
        return _fix(V, surface, self.tag, (self.axis,))

    def target_normal(self, state, geom):
        n = geom.n
        p = ufl.as_vector(np.eye(3)[self.axis].tolist())
        in_plane = n - ufl.dot(n, p) * p
        return in_plane / ufl.sqrt(ufl.dot(in_plane, in_plane))


@dataclass
class Pinned:
    """The listed displacement ``components`` vanish at the mesh node nearest to ``point``.

    Closed or free surfaces need six such components chosen to remove the rigid motions, for
    example on a sphere of radius R: (0, 0, R) all three, (0, 0, -R) x and y, (R, 0, 0) y.
    """

    point: tuple
    components: tuple = (0, 1, 2)
    tag = None
    prescribes_rotation = False

    def dirichlet(self, V, surface):
        node = nearest_node(V, self.point)
        bcs = []
        for c in self.components:
            Vc, _ = V.sub(c).collapse()
            dofs = dolfinx.fem.locate_dofs_geometrical(
                (V.sub(c), Vc), lambda y: np.linalg.norm(y.T - node, axis=1) < 1e-12
            )
            bcs.append(dolfinx.fem.dirichletbc(dolfinx.default_scalar_type(0.0), dofs[0], V.sub(c)))
        return bcs

    def target_normal(self, state, geom):
        return None


def nearest_node(V, point) -> np.ndarray:
    """The dof coordinate of ``V`` nearest to ``point`` (the same on every rank)."""
    p = np.asarray(point, dtype=float)
    space = V.collapse()[0] if V.component() else V  # a sub-space of a mixed space
    x = space.tabulate_dof_coordinates()
    d = np.linalg.norm(x - p, axis=1) if len(x) else np.array([np.inf])
    i = int(np.argmin(d))
    best = V.mesh.comm.allreduce((float(d[i]), V.mesh.comm.rank), op=MPI.MINLOC)
    return V.mesh.comm.bcast(x[i] if len(x) else None, root=best[1])
