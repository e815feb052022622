"""Passive Helfrich membrane in the convention of Salbreux & Jülicher (2017), appendix
``PassiveMembrane``: free energy per area

    f = γ + κ (C_k^k)² - 4κ C0 C_k^k + 2κ_g det C_i^j,

(note: the usual κ_H/2 (2H - c0)² has κ_H = 2κ). Its equilibrium stresses follow from
δ∫ f dS = ∫ (f g^{ij} δg_ij/2 + ∂f/∂C_i^j δC_i^j) dS, because f depends on the mixed
curvature only:

    t̄_e^{ij} = f g^{ij},
    m̄_e^i_j = (2(κ + κ_g) C_k^k - 4κ C0) δ^i_j - 2κ_g C_j^i,

which is the paper's pair (text above ``ConstitutiveEquationtij2``), derived here and checked
in tests/test_laws.py against the derivative of the energy. m̄ is linear in C: with
κ = C − C⁰ it is m̄(C⁰) + a κᵀ + b tr(κ) δ, (a, b) = (−2κ_g, 2(κ + κ_g))
(`curvature_moduli`, `laws.base.CurvatureMoment`), which is how the HHJ shell takes κ and
κ_g into its compliance (`hhj_shell`).
"""

from __future__ import annotations

import ufl

from fenics_active.laws.base import CoefficientError, Stresses, as_ufl, finite
from fenics_active.laws.symmetry import declare

_NAMES = ("gamma", "kappa", "kappa_g", "C0")


class Helfrich:
    """Tension γ, bending modulus κ ≥ 0, Gaussian modulus κ_g, spontaneous curvature C0
    (class UD: a preferred side). ``symmetry`` as in `laws.symmetry.declare`."""

    kind = "equilibrium"

    def __init__(self, gamma=0.0, kappa=0.0, kappa_g=0.0, C0=0.0, symmetry=None):
        values = {"gamma": gamma, "kappa": kappa, "kappa_g": kappa_g, "C0": C0}
        for k, v in values.items():
            finite(k, v)
        if isinstance(kappa, (int, float)) and kappa < 0:
            raise CoefficientError(f"bending modulus kappa = {kappa} < 0 (energy unbounded)")
        self.coefficients = {
            k: v for k, v in values.items() if not (isinstance(v, (int, float)) and v == 0)
        }
        self.symmetry = declare("Helfrich", self.coefficients, symmetry)

    def bending_scale(self) -> float:
        return 2.0 * float(self.coefficients.get("kappa", 0.0))

    def curvature_moduli(self, state):
        """(a, b) = (−2κ_g, 2(κ + κ_g)) of `laws.base.CurvatureMoment` (m̄ − m̄(C⁰) =
        a κᵀ + b tr(κ) δ, from the moment in the module docstring), or None without κ and
        κ_g."""
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        if "kappa" not in c and "kappa_g" not in c:
            return None
        kappa, kappa_g = c.get("kappa", 0.0), c.get("kappa_g", 0.0)
        return -2 * kappa_g, 2 * (kappa + kappa_g)

    def energy_density(self, state):
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        C = state.cur.C_mixed
        terms = [c["gamma"] + 0 * ufl.tr(C)] if "gamma" in c else []
        if "kappa" in c:
            terms.append(c["kappa"] * ufl.tr(C) ** 2)
            if "C0" in c:
                terms.append(-4 * c["kappa"] * c["C0"] * ufl.tr(C))
        if "kappa_g" in c:
            terms.append(2 * c["kappa_g"] * ufl.det(C))
        return sum(terms[1:], terms[0]) if terms else None

    def stresses(self, state) -> Stresses:
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        f = self.energy_density(state)
        if f is None:
            return Stresses()
        C, I2 = state.cur.C_mixed, ufl.Identity(2)
        moment = []
        if "kappa" in c:
            moment.append(2 * c["kappa"] * ufl.tr(C) * I2)
            if "C0" in c:
                moment.append(-4 * c["kappa"] * c["C0"] * I2)
        if "kappa_g" in c:
            moment.append(2 * c["kappa_g"] * (ufl.tr(C) * I2 - C.T))
        return Stresses(
            tension=f * state.cur.g_inv,
            moment=sum(moment[1:], moment[0]) if moment else None,
        )
