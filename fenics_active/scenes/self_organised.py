"""The self-organising sphere of `demos/self_organised_constriction.py` (issue 12, item 5):
a viscous active sphere whose tension is set by a regulator its own flow carries (Mietke,
Jülicher & Sbalzarini, PNAS 116, 29, 2019), in two parameter sets, `SPHERE` and the
friction-dominated `SPHERE_FRICTION` (docs/derivations/sphere_regulator_modes.py).
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from fenics_active.chemistry import Chemistry, Species
from fenics_active.dynamics import Flow
from fenics_active.laws import ActiveSurface, ViscousSurface
from fenics_active.loads import NormalFriction, TangentialFriction

# The self-organised ring of demos/self_organised_constriction.py (Mietke, Jülicher &
# Sbalzarini, PNAS 116, 29, 2019, with friction in place of their surrounding fluid): a
# viscous sphere whose tension ζΔμ0 f(c), f = c/(c + c0), is set by a regulator of diffusivity
# D and turnover k; volume held. On the flat surface's σ(q) with q² = l(l+1)/R² and
# P = ζΔμ0 f'(c0) c0 = ζΔμ0/4 these parameters put l = 2 first (σ_1, σ_2, σ_3 ≈ 1.1, 1.6,
# 1.6 at P = 12), ahead of the uniform state's stability limit P_c = 8.4.
SPHERE = dict(R=1.0, eta=1.0, eta_b=1.0, eta_c=0.01, kappa=0.01, gamma=1.0, xi=1.0)
SPHERE.update(D=0.05, k=3.6, c0=1.0, dmu0=48.0, noise=0.02, seed=7)


# The friction-dominated sphere (docs/derivations/sphere_regulator_modes.py): γR² > 2η and a
# normal friction ξ that holds the shape make l = 2 far the fastest (held round: σ_1, σ_2,
# σ_3 = 0.7, 6.0, 1.5 at P = c0 T'(c0) = 100; rates of 30 cancel there, so Δt ≤ 0.005), and
# a switch-like tension c⁴/(c⁴ + c_sat⁴) with c_sat < c0 (T' + c0 T'' < 0 at c0) makes the
# l = 2 pattern settle as a ring, not as two polar caps, which its saturation (c T'(c) a
# quarter of P inside the ring) keeps from gathering into a spot along its length.
SPHERE_FRICTION = dict(SPHERE, gamma=10.0, xi=200.0, D=2.0, k=12.0, c_sat=0.8, hill=4)
SPHERE_FRICTION.update(dmu0=100.0 * (1.0 + 0.8**4) ** 2 / (4 * 0.8**4))


def tension_shape(c, p):
    """f(c) of the tension T = Δμ0 f(c): c^n/(c^n + c_sat^n), n = p["hill"] (1 unless given),
    c_sat = c0 unless given; ``c`` a number, an array or UFL."""
    cs, n = p.get("c_sat", p["c0"]), p.get("hill", 1)
    if n == 1:
        return c / (c + cs)
    return c**n / (c**n + cs**n)


def activity_number(p):
    """P = c0 T'(c0) = Δμ0 n (c0 c_sat)^n/(c0^n + c_sat^n)² of `tension_shape`: the activity
    the growth rates of `docs/derivations/sphere_regulator_modes.py` take."""
    c0, cs, n = p["c0"], p.get("c_sat", p["c0"]), p.get("hill", 1)
    return p["dmu0"] * n * (c0 * cs) ** n / (c0**n + cs**n) ** 2


def noise(x, p=SPHERE):
    """A fixed smooth random field of unit size (plane waves of random directions and
    phases, |k| 2 … 4 / R): the same on any rank count, no pattern prescribed."""
    rng = np.random.default_rng(p["seed"])
    total = np.zeros(x.shape[1])
    for _ in range(12):
        k = rng.normal(size=3)
        k *= rng.uniform(2.0, 4.0) / (np.linalg.norm(k) * p["R"])
        total += np.cos(k @ x + rng.uniform(0, 2 * np.pi))
    return total / np.sqrt(6.0)


def _seed(x, kind, p):
    if kind == "ring":
        z = x[2] / np.linalg.norm(x, axis=0)
        return -(3 * z**2 - 1) / 2
    return noise(x, p)


def self_organised_sphere(h, comm=None, dt=0.02, max_dt=0.05, p=SPHERE, seed="noise"):
    """(flow, chemistry) of the self-organising sphere (above), not yet stepped. ``seed``:
    "noise" (`noise`) or "ring", the axisymmetric l = 2 seed −P2(z/R) of an axisymmetric
    computation such as Mietke et al.'s."""
    from fenics_active.constraints import EnclosedVolume
    from fenics_active.laws import Helfrich
    from geometries import closed

    comm = comm or MPI.COMM_WORLD
    surface = closed.sphere(p["R"], h=h, order=2, comm=comm)
    c0 = p["c0"]
    regulator = Species(
        "c",
        initial=lambda x: c0 * (1 + p["noise"] * _seed(x, seed, p)),
        diffusivity=p["D"],
        turnover=p["k"],
        target=c0,
    )
    chemistry = Chemistry(surface.mesh, [regulator])
    c = chemistry["c"]
    laws = [
        ViscousSurface(eta=p["eta"], eta_b=p["eta_b"], eta_c=p["eta_c"]),
        Helfrich(kappa=p["kappa"]),
        ActiveSurface(p["dmu0"] * tension_shape(c, p), zeta=1.0),
    ]
    loads = [TangentialFriction(p["gamma"]), NormalFriction(p["xi"])]
    flow = Flow(
        surface,
        laws,
        dt,
        loads=loads,
        constraints=[EnclosedVolume()],
        max_dt=max_dt,
        mesh_motion="ale",
        chemistry=chemistry,
    )
    return flow, chemistry
