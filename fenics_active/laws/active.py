"""Active tension and active torque of Salbreux & Jülicher (2017), classes 0 and UD
(section "Constitutive relations for an active elastic shell"; fluid analogue
``ConstitutiveEquationtij``, ``ConstitutiveEquationmij``):

    t̄_a^{ij} = [(ζ + ζ' C_k^k) g^{ij} + 2 ζ̃ C̃^{ij}] Δμ
    m̄_a^{ij} = [(ζ_c + ζ'_c C_k^k) g^{ij} + 2 ζ̃_c C̃^{ij}] Δμ

with C̃^{ij} = C^{ij} - (C_k^k/2) g^{ij} the traceless curvature, all in the deformed
configuration. m̄ enters the virtual work as the mixed tensor m̄^i_j = m̄^{ik} g_kj.
Active terms are reactive: they need no sign condition.
"""

from __future__ import annotations

import ufl

from fenics_active.laws.base import Stresses, as_ufl, finite

_NAMES = ("zeta", "zeta_prime", "zeta_tilde", "zeta_c", "zeta_c_prime", "zeta_c_tilde")


class ActiveSurface:
    """Active stresses proportional to Δμ (a number, Constant, Function or UFL expression).

    Coefficients not given are zero and do not enter the form. ``set(delta_mu=...)`` changes a
    Constant Δμ between steps without recompiling.
    """

    def __init__(self, delta_mu, **coefficients):
        unknown = set(coefficients) - set(_NAMES)
        if unknown:
            raise TypeError(f"unknown active coefficients {sorted(unknown)}; known: {_NAMES}")
        finite("delta_mu", delta_mu)
        for k, v in coefficients.items():
            finite(k, v)
        self.delta_mu = delta_mu
        self.coefficients = {
            k: v for k, v in coefficients.items() if not (isinstance(v, (int, float)) and v == 0)
        }

    def bending_scale(self) -> float:
        return 0.0

    def set(self, delta_mu: float) -> None:
        finite("delta_mu", delta_mu)
        if hasattr(self.delta_mu, "value"):
            self.delta_mu.value = delta_mu
        else:
            self.delta_mu = delta_mu

    def stresses(self, state) -> Stresses:
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        self.delta_mu = as_ufl(self.delta_mu, state.mesh)
        g, g_inv = state.cur.g, state.cur.g_inv
        C_up = g_inv * state.cur.C * g_inv  # C^{ij}
        trC = ufl.tr(state.cur.C_mixed)
        C_tilde = C_up - trC / 2 * g_inv

        def part(iso, iso_curv, aniso):
            terms = []
            if iso in c:
                terms.append(c[iso] * g_inv)
            if iso_curv in c:
                terms.append(c[iso_curv] * trC * g_inv)
            if aniso in c:
                terms.append(2 * c[aniso] * C_tilde)
            return sum(terms[1:], terms[0]) * self.delta_mu if terms else None

        t = part("zeta", "zeta_prime", "zeta_tilde")
        m = part("zeta_c", "zeta_c_prime", "zeta_c_tilde")
        return Stresses(tension=t, moment=None if m is None else m * g)
