"""A band of active torque folds a flat sheet (benchmarks.md E2, the simplest picture of
apical constriction).

A strip ``L`` × ``W`` = 10 × 1 (lengths in cell heights, say), t = 0.1, E = 10⁴, ν = 0.3, clamped
at x = 0, with symmetry planes on its long edges (plane strain). The band a ≤ x ≤ a + w
(4 ≤ x ≤ 6) carries the active moment ζ_c Δμ g (label ``ConstitutiveEquationmij``) and
optionally an active tension ζ Δμ g. In plane strain the band bends into an arc of radius
(F1 + F2)/|ζ_c Δμ| and the flat parts meet at the fold angle θ = w |ζ_c Δμ|/(F1 + F2).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from mpi4py import MPI

from fenics_active.boundary import Clamped, Symmetry
from fenics_active.laws import ActiveSurface, HookeanShell
from fenics_active.patterns import Activity, Band
from fenics_active.problem import shell
from geometries import flat

L, W, THICKNESS, E, NU = 10.0, 1.0, 0.1, 1.0e4, 0.3
BAND_START, BAND_WIDTH = 4.0, 2.0


@dataclass
class Sheet:
    problem: object  # `problem.ShellProblem` or `hhj_shell.HHJShell`
    activity: Activity  # Δμ, ramped by its amplitude (``activity.set``)
    bending_stiffness: float  # F1 + F2

    def fold_angle(self) -> float:
        """The slope angle of the flat part beyond the band, from two points on it."""
        p0, p1 = np.array([L - 1.0, W / 2, 0.0]), np.array([L, W / 2, 0.0])
        d = (p1 + self.problem.evaluate(p1)) - (p0 + self.problem.evaluate(p0))
        if d[0] > 0:
            return float(np.arctan2(abs(d[2]), d[0]))
        return float(np.pi - np.arctan2(abs(d[2]), -d[0]))

    def exact_fold(self, torque: float) -> float:
        """θ = w ζ_c Δμ/(F1 + F2) of the inextensible hinge."""
        return BAND_WIDTH * torque / self.bending_stiffness


def apical_sheet(nx=40, tension=0.0, bending=None, comm=None) -> Sheet:
    """The sheet on nx × 1 cells with Δμ = 0; ``tension`` is ζ/ζ_c of the band (ζ_c = 1);
    ``bending`` "c0ip" (default) or "hhj"."""
    surface = flat.rectangle(L, W, nx, 1, order=1, comm=comm or MPI.COMM_WORLD)
    band = Band((1, 0, 0), BAND_WIDTH / 2, center=BAND_START + BAND_WIDTH / 2)
    activity = Activity(band, amplitude=0.0)
    active = {"zeta_c": 1.0} if not tension else {"zeta_c": 1.0, "zeta": tension}
    laws = [HookeanShell.koiter(E, NU, THICKNESS), ActiveSurface(activity, **active)]
    boundary = [Clamped(flat.LEFT), Symmetry(flat.BOTTOM, 1), Symmetry(flat.TOP, 1)]
    problem = shell(surface, laws, boundary=boundary, prefix="sheet_", bending=bending)
    F = E * THICKNESS**3 / (12 * (1 - NU**2))
    return Sheet(problem, activity, F)
