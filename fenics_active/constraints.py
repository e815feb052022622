"""Global scalar constraints with Lagrange multipliers: enclosed volume and total area.

A constraint is c(u) = ∫ f dS − target = 0, enforced exactly (not by a penalty) through a
multiplier p that enters the residual as − p δc (`solvers.ConstrainedNewtonSolver`). For the
enclosed volume the multiplier is the pressure difference inside − outside; for the area it
is minus an added isotropic tension.

The volume is V = (1/3) ∮ x·n dS (divergence theorem with the outward normal, label
``MetricAndCurvature`` conventions); it needs a closed surface, which `bind` checks (the
surface has no boundary facets). A symmetry-reduced piece of a closed surface (an eighth
sphere with its edges on the coordinate planes, held there by `boundary.Symmetry`) is closed
by those planes: on a plane through the origin x·n_plane = 0, so the same integral over the
piece is the volume it bounds with the planes. ``EnclosedVolume(planes=(0, 1, 2))`` accepts
such a piece once every boundary node is found on one of the listed planes x_axis = 0.
"""

from __future__ import annotations

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI

from fenics_active import compat


class ConstraintError(ValueError):
    """A constraint that cannot hold on this surface."""


class _Scalar:
    """Shared parts: the multiplier Constant, the target and the value form."""

    name = "constraint"

    def __init__(self, target: float | None = None):
        if target is not None and not np.isfinite(target):
            raise ConstraintError(f"{self.name} target {target!r} is not finite")
        self._given_target = target
        self.target = target
        self.multiplier = None
        self.value = None

    def bind(self, state, dx):
        """Build the value form for ``state``; the default target is its present value."""
        mesh = state.mesh
        self.multiplier = dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(0.0))
        self.value = self.density(state) * state.cur.area_ratio * dx
        if self._given_target is None:
            local = compat.assemble_scalar(compat.form(self.value))
            self.target = mesh.comm.allreduce(local, op=MPI.SUM)
        return self

    def work(self, state, v):
        """− p δc, to be added to the residual."""
        return -self.multiplier * ufl.derivative(self.value, state.u, v)

    def set_target(self, value: float) -> None:
        self.target = float(value)

    @property
    def pressure(self) -> float:
        return float(self.multiplier.value)


class EnclosedVolume(_Scalar):
    """V(x) = (1/3)∮ x·n dS = target (default: the volume of the initial surface).
    ``planes``: coordinate axes whose planes x_axis = 0 close an open surface (module
    docstring); its edges must lie on them and be held there."""

    name = "enclosed volume"

    def __init__(self, target: float | None = None, planes: tuple = ()):
        super().__init__(target)
        if not set(planes) <= {0, 1, 2}:
            raise ConstraintError(f"planes must be coordinate axes 0, 1, 2; got {planes!r}")
        self.planes = tuple(planes)

    def bind(self, state, dx):
        if self.planes:
            _require_on_planes(state.mesh, self.planes)
        else:
            _require_closed(state.mesh)
        return super().bind(state, dx)

    def density(self, state):
        return ufl.dot(state.cur.x, state.cur.n) / 3


class TotalArea(_Scalar):
    """A = ∫ dS = target (default: the initial area)."""

    name = "total area"

    def density(self, state):
        return 1.0 + 0.0 * state.cur.sqrt_g


def _require_closed(mesh):
    mesh.topology.create_connectivity(1, 2)
    boundary = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    count = mesh.comm.allreduce(len(boundary), op=MPI.SUM)
    if count:
        raise ConstraintError(
            f"an enclosed-volume constraint needs a closed surface; this mesh has {count} "
            "boundary edges"
        )


def _require_on_planes(mesh, planes):
    """Every node of the boundary edges on one of the planes x_axis = 0, axis in ``planes``."""
    mesh.topology.create_connectivity(1, 2)
    boundary = dolfinx.mesh.exterior_facet_indices(mesh.topology)
    nodes = dolfinx.mesh.entities_to_geometry(mesh, 1, boundary).ravel()
    x = mesh.geometry.x
    scale = mesh.comm.allreduce(float(np.abs(x).max()) if x.size else 0.0, op=MPI.MAX)
    off = np.min(np.abs(x[np.unique(nodes)][:, list(planes)]), axis=1) > 1e-8 * scale
    count = mesh.comm.allreduce(int(off.sum()), op=MPI.SUM)
    if count:
        raise ConstraintError(
            f"an enclosed volume closed by the planes x_{list(planes)} = 0 needs the surface's "
            f"edges on them; {count} boundary nodes are on none"
        )
