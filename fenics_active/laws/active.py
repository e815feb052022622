"""Active tension and active torque of Salbreux & Jülicher (2017), classes 0 and UD
(section "Constitutive relations for an active elastic shell"; fluid analogue
``ConstitutiveEquationtij``, ``ConstitutiveEquationmij``):

    t̄_a^{ij} = [(ζ + ζ' C_k^k) g^{ij} + 2 ζ̃ C̃^{ij}] Δμ
    m̄_a^{ij} = [(ζ_c + ζ'_c C_k^k) g^{ij} + 2 ζ̃_c C̃^{ij}] Δμ

with C̃^{ij} = C^{ij} - (C_k^k/2) g^{ij} the traceless curvature, all in the deformed
configuration. m̄ enters the virtual work as the mixed tensor m̄^i_j = m̄^{ik} g_kj.
Active terms are reactive: they need no sign condition, and their power on the rates is
returned by the fuel: with the reaction rate r of label ``ConstitutiveEquationr`` (without
the dissipative Λ Δμ), t̄_a^{ij} v_ij + m̄_a^i_j Ċ_i^j + r Δμ = 0 (`reaction_rate`).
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

    kind = "reactive"

    def bending_scale(self) -> float:
        return 0.0

    def curvature_stiffness(self, state):
        """(|ζ'_c| + |ζ̃_c|) |Δμ|: the bending stiffness, of either sign, that the
        curvature-dependent active moments add. The edge penalty adds it to the laws' D,
        because these moments see the curvature inside cells but not the kinks on edges;
        measured on S2 (flat-elastic-dispersion, ζ̃_c Δμ = -0.9 against F = 0.07): without
        it the growth rate at q = 4 was 6.6 % off on 32 cells. None if neither is present."""
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        terms = [abs(c[k]) for k in ("zeta_c_prime", "zeta_c_tilde") if k in c]
        if not terms:
            return None
        return sum(terms[1:], terms[0]) * abs(self.delta_mu_of(state))

    def reaction_rate(self, state):
        """r = -(ζ + ζ' C_k^k) v_k^k - 2ζ̃ C̃^{ij} v_ij - (ζ_c + ζ'_c C_k^k) Ċ_k^k
        - 2ζ̃_c C̃^{ij} Ċ_ij (label ``ConstitutiveEquationr``, classes 0 and UD, Λ = 0),
        with the rates of `kinematics.ShellState.rates`."""
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        v, Cdot, _ = state.rates()
        g_inv = state.cur.g_inv
        Cl = Cdot * state.cur.g
        Cl = (Cl + Cl.T) / 2
        trC = ufl.tr(state.cur.C_mixed)
        C_tilde = g_inv * state.cur.C * g_inv - trC / 2 * g_inv
        pairs = [
            ("zeta", ufl.inner(g_inv, v)),
            ("zeta_prime", trC * ufl.inner(g_inv, v)),
            ("zeta_tilde", 2 * ufl.inner(C_tilde, v)),
            ("zeta_c", ufl.tr(Cdot)),
            ("zeta_c_prime", trC * ufl.tr(Cdot)),
            ("zeta_c_tilde", 2 * ufl.inner(C_tilde, Cl)),
        ]
        terms = [-c[k] * t for k, t in pairs if k in c]
        return sum(terms[1:], terms[0]) if terms else None

    def set(self, delta_mu: float) -> None:
        """Change Δμ (a number) or, for a `patterns.Activity`, its amplitude."""
        finite("delta_mu", delta_mu)
        if hasattr(self.delta_mu, "set"):
            self.delta_mu.set(delta_mu)
        elif hasattr(self.delta_mu, "value"):
            self.delta_mu.value = delta_mu
        else:
            self.delta_mu = delta_mu

    def delta_mu_of(self, state):
        """Δμ as a UFL expression on ``state`` (a `patterns.Activity` is evaluated there)."""
        if hasattr(self.delta_mu, "set") and callable(self.delta_mu):
            return self.delta_mu(state)
        self.delta_mu = as_ufl(self.delta_mu, state.mesh)
        return self.delta_mu

    def stresses(self, state) -> Stresses:
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        dmu = self.delta_mu_of(state)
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
            return sum(terms[1:], terms[0]) * dmu if terms else None

        t = part("zeta", "zeta_prime", "zeta_tilde")
        m = part("zeta_c", "zeta_c_prime", "zeta_c_tilde")
        return Stresses(tension=t, moment=None if m is None else m * g)
