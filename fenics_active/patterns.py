"""Spatial patterns of activity: Δμ(X) = amplitude × pattern(X) on the material surface.

A pattern is a callable of a position (a UFL 3-vector) returning a UFL scalar in [0, 1];
`Activity` turns one into a Δμ for `laws.ActiveSurface`, evaluated on the rest (material)
position of the state, so the pattern moves with the material, and scaled by an amplitude
Constant that `Activity.set` changes between steps (a load or time ramp) without
recompiling. Edges are smooth over ``edge`` (a tanh profile; 0 gives a sharp edge).

    activity = Activity(Band(axis=(0, 1, 0), half_width=30.0, edge=5.0), amplitude=0.0)
    laws = [HookeanShell.koiter(...), ActiveSurface(activity, zeta_c=1.0)]
    for a in ramp: activity.set(a); problem.solve()
"""

from __future__ import annotations

from dataclasses import dataclass

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI


def smooth_step(d, edge: float):
    """1 for d ≪ 0, 0 for d ≫ 0, 1/2 at d = 0, over the width ``edge``."""
    if edge < 0 or not np.isfinite(edge):
        raise ValueError(f"edge width must be finite and >= 0, got {edge!r}")
    if edge == 0:
        return ufl.conditional(ufl.lt(d, 0), 1.0, 0.0)
    return (1 - ufl.tanh(d / edge)) / 2


def _positive(pattern, **sizes):
    """Refuse a size of ``pattern`` that is not a finite positive number, and a bad edge."""
    for name, value in sizes.items():
        if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
            raise ValueError(
                f"{type(pattern).__name__}: {name} must be a finite positive number, got {value!r}"
            )
    edge = getattr(pattern, "edge", 0.0)
    if not (isinstance(edge, (int, float)) and np.isfinite(edge) and edge >= 0):
        raise ValueError(f"{type(pattern).__name__}: edge must be finite and >= 0, got {edge!r}")


def _unit(v):
    v = np.asarray(v, dtype=float)
    n = np.linalg.norm(v)
    if not n > 0:
        raise ValueError(f"axis must be a non-zero vector, got {v}")
    return ufl.as_vector((v / n).tolist())


@dataclass
class Band:
    """|X·axis - center| < half_width: a band across the surface (e.g. a ventral stripe)."""

    axis: tuple
    half_width: float
    center: float = 0.0
    edge: float = 0.0

    def __post_init__(self):
        _positive(self, half_width=self.half_width)

    def narrowest(self) -> float:
        """The width of the band (see `check_resolved`)."""
        return 2 * self.half_width + self.edge

    def __call__(self, X):
        d = abs(ufl.dot(X, _unit(self.axis)) - self.center) - self.half_width
        return smooth_step(d, self.edge)


@dataclass
class Disc:
    """|X - center| < radius (a patch; on a sphere a spherical cap)."""

    center: tuple
    radius: float
    edge: float = 0.0

    def __post_init__(self):
        _positive(self, radius=self.radius)

    def narrowest(self) -> float:
        return 2 * self.radius + self.edge

    def __call__(self, X):
        r = X - ufl.as_vector([float(c) for c in self.center])
        return smooth_step(ufl.sqrt(ufl.dot(r, r)) - self.radius, self.edge)


@dataclass
class Ring:
    """Distance ρ from the axis through ``center`` within half_width of ``radius``, and
    |height along the axis| < height (an equatorial ring on a sphere: radius 0, height w)."""

    axis: tuple
    height: float
    center: tuple = (0.0, 0.0, 0.0)
    edge: float = 0.0

    def __post_init__(self):
        _positive(self, height=self.height)

    def narrowest(self) -> float:
        return 2 * self.height + self.edge

    def __call__(self, X):
        r = X - ufl.as_vector([float(c) for c in self.center])
        return smooth_step(abs(ufl.dot(r, _unit(self.axis))) - self.height, self.edge)


@dataclass
class Gaussian:
    """exp(-|X - center|² / (2 sigma²))."""

    center: tuple
    sigma: float

    def __post_init__(self):
        _positive(self, sigma=self.sigma)

    def narrowest(self) -> float:
        return 2 * self.sigma

    def __call__(self, X):
        r = X - ufl.as_vector([float(c) for c in self.center])
        return ufl.exp(-ufl.dot(r, r) / (2 * self.sigma**2))


class Activity:
    """Δμ = amplitude × pattern(X); ``pattern`` may also be a UFL expression or Function
    (used as is) or None (uniform). ``frame="material"``: X is the rest (material) position,
    the pattern moves with the material; ``frame="current"``: X is the position at the start
    of the step, a pattern fixed in space (needed with ALE mesh motion)."""

    def __init__(self, pattern=None, amplitude: float = 1.0, frame: str = "material"):
        if frame not in ("material", "current"):
            raise ValueError(f"frame must be 'material' or 'current', got {frame!r}")
        self.frame = frame
        self.pattern = pattern
        self.amplitude_value = float(amplitude)
        self.amplitude = None

    def __call__(self, state):
        if self.amplitude is None:  # the first call, collective: where the problem is built
            check_resolved(self.pattern, state.mesh)
            self.amplitude = dolfinx.fem.Constant(state.mesh, self.amplitude_value)
        if self.pattern is None:
            return self.amplitude + 0 * state.rest.sqrt_g
        if callable(self.pattern) and not isinstance(self.pattern, ufl.core.expr.Expr):
            X = state.rest.x if self.frame == "material" else state.ref.x
            return self.amplitude * self.pattern(X)
        return self.amplitude * self.pattern

    def set(self, amplitude: float) -> None:
        if not np.isfinite(amplitude):
            raise ValueError(f"activity amplitude {amplitude!r} is not finite")
        self.amplitude_value = float(amplitude)
        if self.amplitude is not None:
            self.amplitude.value = amplitude


def mean_edge_length(mesh) -> float:
    """The mean length of the cells' edges (vertex to vertex), over all ranks."""
    x = mesh.geometry.x
    n = mesh.topology.index_map(mesh.topology.dim).size_local
    v = mesh.geometry.dofmap[:n, :3]
    lengths = [np.linalg.norm(x[v[:, a]] - x[v[:, b]], axis=1) for a, b in ((0, 1), (1, 2), (2, 0))]
    total = mesh.comm.allreduce(float(np.sum(lengths)), op=MPI.SUM)
    count = mesh.comm.allreduce(3 * n, op=MPI.SUM)
    return total / count


def check_resolved(pattern, mesh) -> None:
    """Refuse a pattern narrower than the cells of ``mesh``: a band (or ring, disc, Gaussian)
    whose width (`narrowest`: the width plus its edge) is below the mean edge length falls
    between quadrature points, and the activity it carries depends on where the mesh's
    nodes happen to lie. Patterns built by a user function cannot be measured: call this
    with each of their parts."""
    narrowest = getattr(pattern, "narrowest", None)
    if narrowest is None:
        return
    h = mean_edge_length(mesh)
    if narrowest() < h:
        raise ValueError(
            f"{pattern!r} is {narrowest():.3g} wide, narrower than the cells of the mesh "
            f"(mean edge {h:.3g}): refine the mesh or widen the pattern"
        )
