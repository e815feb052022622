"""Active tension, active torque and normal torque of Salbreux & Jülicher (2017), every
symmetry class (section "Constitutive relations for an active elastic shell"; fluid analogue
``ConstitutiveEquationtij``, ``ConstitutiveEquationmij``, ``ConstitutiveEquationmn``):

    t̄_a^{ij} = [(ζ + ζ' C_k^k) g^{ij} + 2 ζ̃ C̃^{ij} + ζ_C P(C)^{ij}] Δμ
    m̄_a^{ij} = [(ζ_c + ζ'_c C_k^k) g^{ij} + 2 ζ̃_c C̃^{ij} + ζ_PC P(C)^{ij}] Δμ
    m_n,a^i  = (χ ε^{ij} + χ_C C^{ij} + χ_PC g^{ij}) ∂_j Δμ

with C̃^{ij} = C^{ij} - (C_k^k/2) g^{ij} the traceless curvature, P(C)^{ij} = ε^i_k C^{kj} +
ε^j_k C^{ki}, ∂_j Δμ the derivative along the convected coordinate, all in the deformed
configuration. m̄ enters the virtual work as the mixed tensor m̄^i_j = m̄^{ik} g_kj.
Classes (`laws.symmetry`): ζ', ζ̃, ζ_c need UD, ζ_C and χ_C need C, ζ_PC and χ_PC need PC.
Active terms are reactive: they need no sign condition, and their power on the rates is
returned by the fuel: with the reaction rate r of label ``ConstitutiveEquationr`` (without
the dissipative Λ Δμ) and the fuel flux j^i of label ``ConstitutiveEquationj`` (without the
dissipative L),

    t̄_a^{ij} v_ij + m̄_a^i_j Ċ_i^j + m_n,a^i ω_i − (∂_i Δμ) j^i + r Δμ = 0

(`reaction_rate`, `fuel_flux`). A departure from the paper: its j^i has + χ ε^{ij} ω_j, with
which the χ terms produce the entropy −2χ ∂_iΔμ ε^{ij} ω_j of either sign, although the
paper calls χ reactive; j^i here has χ ε^{ji} ω_j (the Onsager partner of m_n's χ ε^{ij}
∂_jΔμ), with which they cancel pointwise like every other active term (tests/test_viscous.py).
"""

from __future__ import annotations

import ufl

from fenics_active.laws.base import Stresses, as_ufl, finite
from fenics_active.laws.symmetry import declare

_NAMES = (
    "zeta",
    "zeta_prime",
    "zeta_tilde",
    "zeta_c",
    "zeta_c_prime",
    "zeta_c_tilde",
    "zeta_C",
    "zeta_PC",
    "chi",
    "chi_C",
    "chi_PC",
)


class ActiveSurface:
    """Active stresses proportional to Δμ (a number, Constant, Function or UFL expression).

    Coefficients not given are zero and do not enter the form. ``set(delta_mu=...)`` changes a
    Constant Δμ between steps without recompiling. ``symmetry`` as in
    `laws.symmetry.declare`.
    """

    def __init__(self, delta_mu, symmetry=None, **coefficients):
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
        self.symmetry = declare("ActiveSurface", self.coefficients, symmetry)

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

    def curvature_moduli(self, state):
        """(2 ζ̃_c Δμ, (ζ'_c − ζ̃_c) Δμ) of `laws.base.CurvatureMoment`, or None without ζ'_c
        and ζ̃_c: m̄ = m^{ik} g_kj holds (ζ_c + (ζ'_c − ζ̃_c) C_k^k) Δμ I + 2 ζ̃_c Δμ g⁻¹C, and
        g⁻¹C is the transpose of C_i^j (`geometry`'s ``C_mixed``)."""
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        if "zeta_c_prime" not in c and "zeta_c_tilde" not in c:
            return None
        dmu = self.delta_mu_of(state)
        tilde = c.get("zeta_c_tilde", 0.0)
        return 2 * tilde * dmu, (c.get("zeta_c_prime", 0.0) - tilde) * dmu

    def odd_curvature_modulus(self, state):
        """ζ_PC Δμ of `laws.base.OddCurvatureMoment`, or None without ζ_PC: m̄ holds
        ζ_PC Δμ (ε^i_k C^{kj} + ε^j_k C^{ki}) g_jl, linear in C at the current metric."""
        if "zeta_PC" not in self.coefficients:
            return None
        return as_ufl(self.coefficients["zeta_PC"], state.mesh) * self.delta_mu_of(state)

    def reaction_rate(self, state):
        """r = -(ζ + ζ' C_k^k) v_k^k - 2ζ̃ C̃^{ij} v_ij - 2ζ_C ε^i_k C^{kj} v_ij
        - (ζ_c + ζ'_c C_k^k) Ċ_k^k - 2ζ̃_c C̃^{ij} Ċ_ij - 2ζ_PC ε^i_k C^{kj} Ċ_ij (label
        ``ConstitutiveEquationr``, Λ = 0), with the rates of `kinematics.ShellState.rates`."""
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
            ("zeta_C", 2 * ufl.inner(self._eps_C(state), v)),
            ("zeta_PC", 2 * ufl.inner(self._eps_C(state), Cl)),
        ]
        terms = [-c[k] * t for k, t in pairs if k in c]
        return sum(terms[1:], terms[0]) if terms else None

    def fuel_flux(self, state):
        """The reactive part of j^i (label ``ConstitutiveEquationj`` without L, with the sign
        of the χ term mended, see the module): (χ ε^{ji} + χ_C C^{ij} + χ_PC g^{ij}) ω_j, or
        None without χ terms."""
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        _, _, omega = state.rates()
        g_inv = state.cur.g_inv
        eps_up = g_inv * state.cur.epsilon * g_inv
        pairs = [
            ("chi", eps_up.T * omega),
            ("chi_C", g_inv * state.cur.C * g_inv * omega),
            ("chi_PC", g_inv * omega),
        ]
        terms = [c[k] * t for k, t in pairs if k in c]
        return sum(terms[1:], terms[0]) if terms else None

    def fuel_gradient(self, state):
        """∂_i Δμ, the derivative of Δμ along the convected coordinates (zero for a Constant)."""
        E = ufl.Jacobian(state.mesh)
        return E.T * ufl.grad(self.delta_mu_of(state))

    @staticmethod
    def _eps_C(state):
        """ε^i_k C^{kj} in the deformed configuration."""
        g_inv = state.cur.g_inv
        return g_inv * state.cur.epsilon * g_inv * state.cur.C * g_inv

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

        def part(iso, iso_curv, aniso, chiral):
            terms = []
            if iso in c:
                terms.append(c[iso] * g_inv)
            if iso_curv in c:
                terms.append(c[iso_curv] * trC * g_inv)
            if aniso in c:
                terms.append(2 * c[aniso] * C_tilde)
            if chiral in c:
                terms.append(c[chiral] * (eps_C + eps_C.T))
            return sum(terms[1:], terms[0]) * dmu if terms else None

        eps_C = self._eps_C(state)
        t = part("zeta", "zeta_prime", "zeta_tilde", "zeta_C")
        m = part("zeta_c", "zeta_c_prime", "zeta_c_tilde", "zeta_PC")
        return Stresses(
            tension=t, moment=None if m is None else m * g, normal_torque=self._torque(state, c)
        )

    def _torque(self, state, c):
        """m_n^i = (χ ε^{ij} + χ_C C^{ij} + χ_PC g^{ij}) ∂_j Δμ, or None without χ terms."""
        if not any(k in c for k in ("chi", "chi_C", "chi_PC")):
            return None
        g_inv = state.cur.g_inv
        d = self.fuel_gradient(state)
        pairs = [
            ("chi", g_inv * state.cur.epsilon * g_inv * d),
            ("chi_C", g_inv * state.cur.C * g_inv * d),
            ("chi_PC", g_inv * d),
        ]
        terms = [c[k] * t for k, t in pairs if k in c]
        return sum(terms[1:], terms[0])
