"""Entropy production Tπ of a surface (Salbreux & Jülicher 2017, label ``EntropyProduction``),
split by the conjugate pairs of table ``FluxesForcesTable``:

    Tπ = t̄_d^{ij} v_ij + m̄_d^i_j Ċ_i^j + m_n^i ω_i − (∂_i Δμ) j^i + r Δμ

Only the non-equilibrium parts of the stresses count: laws of kind ``"equilibrium"``
(Hookean, Helfrich: derived from a free energy) are left out, ``"dissipative"`` laws
(viscosities) contribute their stresses times the rates of the step, and ``"reactive"``
laws (active terms, `laws.base.FuelCoupled`) contribute their stresses times the rates plus
the fuel terms −(∂_i Δμ) j^i and r Δμ, which cancel (active terms do not dissipate). The
rates are those of `kinematics.ShellState.rates`.
"""

from __future__ import annotations

import ufl
from mpi4py import MPI

from fenics_active import compat
from fenics_active.laws.base import FuelCoupled

PAIRS = ("tension", "moment", "normal_torque", "diffusion", "reaction")


def production(state, laws) -> dict:
    """{pair: UFL density per unit current area} for the pairs some law contributes to."""
    v, Cdot, omega = state.rates()
    out = {}

    def add(pair, term):
        if term is not None:
            out[pair] = term if pair not in out else out[pair] + term

    for law in laws:
        if getattr(law, "kind", "equilibrium") == "equilibrium":
            continue
        s = law.stresses(state)
        add("tension", None if s.tension is None else ufl.inner(s.tension, v))
        add("moment", None if s.moment is None else ufl.inner(s.moment, Cdot))
        add("normal_torque", None if s.normal_torque is None else ufl.dot(s.normal_torque, omega))
        if isinstance(law, FuelCoupled):
            r, j = law.reaction_rate(state), law.fuel_flux(state)
            add("diffusion", None if j is None else -ufl.dot(law.fuel_gradient(state), j))
            add("reaction", None if r is None else r * law.delta_mu_of(state))
    return out


def total(state, laws, dx) -> dict:
    """{pair: ∫ Tπ_pair dS} over the current surface (same value on every rank), and "total"."""
    comm = state.mesh.comm
    values = {
        pair: comm.allreduce(
            compat.assemble_scalar(compat.form(density * state.cur.area_ratio * dx)), op=MPI.SUM
        )
        for pair, density in production(state, laws).items()
    }
    values["total"] = sum(values.values())
    return values
