"""External loads; their work enters the residual with a minus sign.

Every load is scaled by the problem's load factor (a Constant), which continuation walks
from 0 to 1. Loads given per unit area or length refer to the reference surface, except the
follower pressure, which acts on the deformed area along the deformed normal.
"""

from __future__ import annotations

from dataclasses import dataclass

import dolfinx
import numpy as np
import ufl

from fenics_active.geometry import angle_between


def _constant(mesh, value):
    """A load value given as numbers becomes a Constant, so that a new magnitude reuses the
    compiled form; Constants, Functions and UFL expressions are used as they are."""
    if isinstance(value, (int, float, tuple, list, np.ndarray)):
        return dolfinx.fem.Constant(mesh, np.asarray(value, dtype=dolfinx.default_scalar_type))
    return value


def check(load, surface) -> None:
    """Refuse a load whose numbers are not finite or whose edge tag the surface lacks
    (``ds(tag)`` of a missing tag integrates nothing: the load would silently vanish)."""
    for field in ("pressure", "force", "moment", "point", "xi"):
        value = getattr(load, field, None)
        if isinstance(value, dolfinx.fem.Constant):
            value = value.value
        if isinstance(value, (int, float, tuple, list, np.ndarray)):
            array = np.asarray(value, dtype=float)
            if not np.all(np.isfinite(array)):
                raise ValueError(f"{type(load).__name__}: {field} = {value!r} is not finite")
            if field in ("force", "point") and array.shape != (3,):
                raise ValueError(
                    f"{type(load).__name__}: {field} must be a 3-vector, got {value!r}"
                )
    tag = getattr(load, "tag", None)
    if tag is not None:
        surface.facets(tag)


@dataclass
class FollowerPressure:
    """Pressure p pushing along the normal n (outward for a closed surface when p > 0)."""

    pressure: float

    def work(self, state, v, measures):
        p = _constant(state.mesh, self.pressure)
        return p * ufl.dot(state.cur.n, v) * state.cur.area_ratio * measures.dx


@dataclass
class SurfaceForce:
    """A dead force per unit reference area (for example self-weight)."""

    force: tuple

    def work(self, state, v, measures):
        return ufl.dot(_constant(state.mesh, self.force), v) * measures.dx


@dataclass
class LineForce:
    """A dead force per unit reference length on the edges tagged ``tag``."""

    tag: int
    force: tuple

    def work(self, state, v, measures):
        return ufl.dot(_constant(state.mesh, self.force), v) * measures.ds(self.tag)


@dataclass
class LineMoment:
    """A moment per unit reference length about the edge tangent t = N × ν (right hand).

    Its work is M δφ with φ the rotation of the normal about t from its reference direction.
    """

    tag: int
    moment: float

    def work(self, state, v, measures):
        N = measures.reference_normal
        t = ufl.dot(ufl.grad(state.cur.x), ufl.cross(N, ufl.FacetNormal(state.mesh)))
        phi = angle_between(state.ref.n, state.cur.n, t / ufl.sqrt(ufl.dot(t, t)))
        M = _constant(state.mesh, self.moment)
        return M * ufl.derivative(phi, state.u, v) * measures.ds(self.tag)


@dataclass
class PointForce:
    """A force on the mesh vertex at ``point`` (DOLFINx 0.9 has no point-source form).

    The vertex must be a mesh node: the force goes to the dofs located there.
    """

    point: tuple
    force: tuple

    def nodal(self, V):
        p = np.asarray(self.point, dtype=float)
        scale = np.max(np.ptp(V.mesh.geometry.x, axis=0)) if V.mesh.geometry.x.size else 1.0
        dofs = dolfinx.fem.locate_dofs_geometrical(
            V, lambda x: np.linalg.norm(x.T - p, axis=1) < 1e-8 * max(scale, 1.0)
        )
        found = V.mesh.comm.allreduce(len(dofs) > 0)
        if not found:
            raise ValueError(f"point force at {self.point}: no mesh node there")
        return dofs, np.asarray(self.force, dtype=float)


@dataclass
class _Friction:
    """An external friction of coefficient ``xi`` ≥ 0 against the surface's velocity
    v = Δx/Δt: needs a time-dependent run (`dynamics.Flow`); not scaled by the load factor."""

    xi: float
    scaled = False
    what = "friction"

    def __post_init__(self):
        if not (np.isfinite(self.xi) and self.xi >= 0):
            raise ValueError(f"{self.what} xi must be finite and >= 0, got {self.xi!r}")

    def _coefficient(self, state):
        if state.dt is None:
            raise ValueError(f"{self.what} needs a time step: use dynamics.Flow")
        return _constant(state.mesh, self.xi)


@dataclass
class NormalFriction(_Friction):
    """External normal friction f = -ξ v_n n (benchmarks S2), per unit current area."""

    what = "normal friction"

    def work(self, state, v, measures):
        xi = self._coefficient(state)
        n = state.cur.n
        vn = ufl.dot(state.u, n) / state.dt
        return -xi * vn * ufl.dot(n, v) * state.cur.area_ratio * measures.dx


@dataclass
class TangentialFriction(_Friction):
    """External tangential friction f = -ξ (v - v_n n), per unit current area (a substrate
    or the surrounding gel: Bois, Jülicher & Grill 2011's γ)."""

    what = "tangential friction"

    def work(self, state, v, measures):
        xi = self._coefficient(state)
        n = state.cur.n
        velocity = state.u / state.dt
        tangential = velocity - ufl.dot(velocity, n) * n
        return -xi * ufl.dot(tangential, v) * state.cur.area_ratio * measures.dx
