"""The ventral furrow: a Koiter shell on an ellipsoidal embryo whose ventral band carries
the active moment of apical constriction, at fixed enclosed volume.

The embryo is the ellipsoid of semi-axes ``A`` = 250 µm (x, anterior–posterior) and ``B`` =
90 µm (y, z), the ventral side z < 0, on second-order triangles of size h. The epithelium is
Koiter's shell (label ``ElasticConstitutiveEquationmij``) with E = 1 (the unit of stress),
ν = 0.4 and t = 8 µm. The mesoderm is the band |y| < 30 µm, |x| < 200 µm on the ventral side
(edges smoothed over 6 and 20 µm), which carries m̄_a = ζ_c Δμ g (class UD, label
``ConstitutiveEquationmij``) with ζ_c = 6 (F1 + F2)/B: at Δμ = 1 the moment that would bend a
flat strip of the shell to the radius B/6. Six pinned displacement components (both poles
and the dorsal point) remove the rigid motions and carry no load; the yolk is
incompressible (`constraints.EnclosedVolume`, its multiplier the pressure difference).
"""

from __future__ import annotations

from dataclasses import dataclass

from mpi4py import MPI

from fenics_active.boundary import Pinned
from fenics_active.constraints import EnclosedVolume
from fenics_active.laws import ActiveSurface, HookeanShell
from fenics_active.patterns import Activity, Band, smooth_step
from fenics_active.problem import shell
from geometries import ellipsoid

A, B = 250.0, 90.0  # the ellipsoid's semi-axes [µm]


@dataclass
class Furrow:
    problem: object  # `problem.ShellProblem` or `hhj_shell.HHJShell`
    activity: Activity  # Δμ, ramped by its amplitude (``activity.set``)
    volume: EnclosedVolume  # ``volume.pressure``: the pressure difference

    def depth(self) -> float:
        """The inward displacement of the ventral midline point (0, 0, −B) [µm]."""
        return float(self.problem.evaluate((0.0, 0.0, -B))[2])


def mesoderm(X):
    """The ventral band's profile (0 … 1) at the reference points X."""
    ventral = smooth_step(X[2] + 0.5 * B, 0.1 * B)  # z < -B/2, smoothly
    return Band((0, 1, 0), 30.0, edge=6.0)(X) * Band((1, 0, 0), 200.0, edge=20.0)(X) * ventral


def ventral_furrow(h=15.0, bending=None, degree=None, measure=None, comm=None) -> Furrow:
    """The scene on cells of size ``h`` µm with Δμ = 0, by ``bending`` "c0ip" (default: P3,
    the Regge membrane) or "hhj" (P2; ``measure`` its bending measure, default the paper's
    mixed one); ``degree`` the displacements' (default the method's)."""
    surface = ellipsoid(A, B, B, h=h, order=2, comm=comm or MPI.COMM_WORLD)
    law = HookeanShell.koiter(1.0, 0.4, 8.0)
    activity = Activity(mesoderm, amplitude=0.0)
    laws = [law, ActiveSurface(activity, zeta_c=6 * law.bending_scale() / B)]
    pins = [Pinned((A, 0, 0)), Pinned((-A, 0, 0), (1, 2)), Pinned((0, 0, B), (1,))]
    volume = EnclosedVolume()
    method = {"measure": measure} if measure else {}
    problem = shell(
        surface, laws, bending=bending, degree=degree, boundary=pins, constraints=[volume],
        prefix="furrow_", **method,
    )  # fmt: skip
    return Furrow(problem, activity, volume)
