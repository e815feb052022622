"""Limit points and snap-through, followed by pseudo-arc-length continuation.

`snap-arch`: a pinned shallow sinusoidal arch under a sinusoidal dead load, in plane
strain, whose exact load–deflection curve (shallow-arch theory) is an S with two limit
points (docs/derivations/shallow_arch.py):

    λ(α) = (ε − α) + α (ε² − α²)/4,   λ = q0 / (D (π/L)⁴ r),  α = a / r,  ε = e / r = 3,

a the mid-span height, e the rise, r = t/√12. Under load control the arch snaps through
at λ_max = 4.0758 (α = 1.291) to the inverted branch; the arc-length path runs through
both limit points (λ_min = 1.9242 at α = −1.291). Shallow-arch theory is the thin,
shallow limit of the Koiter shell: its error is of relative size (πe/L)², measured
~1e-3 at t = L/100 and below 5e-5 at t = L/400 (e/L = 2.2e-3, R/t ≈ 4700 at the crown),
which is the case's thickness.
"""

from __future__ import annotations

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI

from fenics_active import solvers
from fenics_active.boundary import SimplySupported, Symmetry
from fenics_active.laws import HookeanShell
from fenics_active.loads import SurfaceForce
from fenics_active.problem import shell
from fenics_active.validation import RunStats, record, register
from geometries import flat
from geometries.curved import sine_arch

ARCH = {"L": 10.0, "slenderness": 400.0, "E": 1.2e6, "rise": 3.0}  # rise e in units of r


def arch_load(alpha, rise=ARCH["rise"]):
    """λ of the shallow arch at mid-span height α (both in units of r; see the module)."""
    return (rise - alpha) + alpha * (rise**2 - alpha**2) / 4


LIMITS = (4.075828707279838, 1.924171292720162)  # λ at α = ±sqrt((ε² − 4)/3), ε = 3


def arch_problem(n: int, degree: int = 2):
    """The arch on n × 1 square cells (plane strain: u_y = 0, n·e_y = 0 on both long
    edges), pinned at both supports; the load factor is λ. Returns (problem, height),
    height() the mid-span height α = a/r, the same on every rank."""
    L, E = ARCH["L"], ARCH["E"]
    t = L / ARCH["slenderness"]
    r = t / np.sqrt(12)
    e, b = ARCH["rise"] * r, L / n
    surface = sine_arch(L, b, e, n, 1, order=2)
    x = ufl.SpatialCoordinate(surface.mesh)
    unit = dolfinx.fem.Constant(surface.mesh, E * t**3 / 12 * (np.pi / L) ** 4 * r)
    weight = ufl.as_vector((0.0, 0.0, -unit * ufl.sin(ufl.pi * x[0] / L)))
    problem = shell(
        surface,
        [HookeanShell.koiter(E, 0.0, t)],
        boundary=[
            SimplySupported(flat.LEFT),
            SimplySupported(flat.RIGHT),
            Symmetry(flat.BOTTOM, 1),
            Symmetry(flat.TOP, 1),
        ],
        loads=[SurfaceForce(weight)],
        degree=degree,
        quadrature_degree=2 * degree,
    )
    crown = (L / 2, b / 2, e)
    return problem, lambda: (e + problem.evaluate(crown)[2]) / r


def arch_path(n: int, degree: int = 2, control=None, end=-3.0, log=None):
    """The path from the unloaded arch until α < ``end``: an array of rows (arc length s,
    λ, α, SNES iterations), the limit points [(s, λ), ...] and the RunStats."""
    stats = RunStats()
    problem, height = arch_problem(n, degree)
    rows = []
    arc = problem.arclength(control=control or solvers.ArcLengthControl(maximum=1.0), log=log)
    arc.run(
        lambda lam: height() < end,
        on_point=lambda p: rows.append((p.arclength, p.parameter, height(), p.report.iterations)),
    )
    stats.add(arc.history, problem.solver.dofs)
    return np.array(rows), solvers.limit_points(arc.history), stats.stop()


@register("snap-arch")
def snap_arch(level: str):
    """Snap-through of a shallow arch by pseudo-arc-length continuation: the two limit
    loads and the largest deviation of the whole path from the exact curve λ(α)."""
    n, tol = (64, 1e-3) if level == "full" else (32, 3e-3)
    path, limits, stats = arch_path(n, log=solvers.root_print(MPI.COMM_WORLD))
    if len(limits) != 2:
        raise RuntimeError(f"the arch path has {len(limits)} limit points, not 2: {limits}")
    (_, upper), (_, lower) = limits
    deviation = np.max(np.abs(path[:, 1] - arch_load(path[:, 2]))) / LIMITS[0]
    return [
        record("snap-arch", "upper limit load λ_max", upper, LIMITS[0], tol, stats),
        record("snap-arch", "lower limit load λ_min", lower, LIMITS[1], tol, stats),
        record(
            "snap-arch",
            "max |λ − λ(α)| / λ_max along the path",
            deviation,
            0.0,
            tol,
            stats,
            scale=1.0,
        ),
    ]
