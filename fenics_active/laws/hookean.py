"""Hookean elastic shell of Salbreux & Jülicher (2017), labels ``ElasticConstitutiveEquationtij``,
``ElasticConstitutiveEquationmij``, ``ElasticConstitutiveEquationmn`` (every symmetry class).

Linear law of the paper (indices moved with g):
    t̄^{ij} = E1 u^{ij} + E2 u_k^k g^{ij} + G1 c^{ij} + G2 c_k^k g^{ij} + G_C P(c) + E_PC P(u)
    m̄^{ij} = K1 u^{ij} + K2 u_k^k g^{ij} + F1 c^{ij} + F2 c_k^k g^{ij} − K_C P(u) + F_PC P(c)
    m_n^i  = H1 Ω^i + H_C ε^{ik} C_kj Ω^j + H̄_C ε_jk C^{ki} Ω^j + H_PC ε^{ij} Ω_j
with P(X)^{ij} = ε^i_k X^{kj} + ε^j_k X^{ki}. Classes (`laws.symmetry`): G, K need UD; G_C,
K_C, H_C, H̄_C need C; E_PC, F_PC, H_PC need PC. A shell at equilibrium has G_C = K_C and
H_C = H̄_C (then its stresses derive from an energy; tests/test_symmetry.py checks that the
tangent is symmetric then and not otherwise); E_PC, F_PC, H_PC are odd moduli, which do no
work on a deformation of their own kind (P(u):u = 0) and exist only out of equilibrium. The
normal torques share H1's discretisation (the rotation gradient of the cell, with the edge
terms of the in-plane rotation's jump of `forms.InteriorPenalty.torque`, penalised by H1
alone; validated for H1 by case ``normal-torque``), and E_PC uses the displacement strain
also where a problem discretises the E1, E2 membrane in the Regge space. The chiral and odd
moduli take either sign; no admissibility is checked for them.

Large deformation (a departure from the paper, which states the law to first order in u):
the same expressions are taken as Lagrangian stresses of the Green–Lagrange strain u_ij, the
mixed curvature change κ_i^j = C_i^j - C0_i^j and Ω_i (`kinematics.ShellState`), with
indices moved by the *reference* metric G and divided by the area ratio J = dS/dS_0 to give
stresses per deformed length:
    t̄ = S/J,  S^{ij} = E1 U^{ij} + E2 (G^{kl}u_kl) G^{ij} + G1 c^{ij}_G + G2 κ_k^k G^{ij}
    m̄^i_j = M^{ik} G_kj / J,
    M^{ij} = K1 U^{ij} + K2 (G^{kl}u_kl) G^{ij} + F1 c^{ij}_G + F2 κ_k^k G^{ij}
    m_n^i = H1 G^{ij} Ω_j / J
with U = G⁻¹ u G⁻¹ and c_G = G⁻¹ c G⁻¹, and likewise for the chiral terms (P with the rest
ε, C_kj the rest curvature). To first order in u, J = 1 + O(u) and G = g + O(u),
so this is the paper's law (tested in tests/test_laws.py). With K = G = H = 0 the elastic
part derives from the energy (E1/2) u:u + (E2/2)(tr u)² + (F1/2) κ:κ + (F2/2)(tr κ)² per
reference area, a Saint Venant–Kirchhoff membrane with a Koiter bending energy.
"""

from __future__ import annotations

import ufl

from fenics_active.laws.base import CoefficientError, Stresses, as_ufl, finite, smallest
from fenics_active.laws.symmetry import declare

_NAMES = (
    "E1",
    "E2",
    "F1",
    "F2",
    "G1",
    "G2",
    "K1",
    "K2",
    "H1",
    "G_C",
    "K_C",
    "H_C",
    "H_bar_C",
    "E_PC",
    "F_PC",
    "H_PC",
)


class _Zero(float):
    """E1, E2 of `HookeanShell.without_membrane`: a zero that stays in the UFL (a Constant)."""


_NO_MEMBRANE = _Zero(0.0)


class HookeanShell:
    """Hookean shell with moduli E1, E2 (membrane), F1, F2 (bending), G1, G2, K1, K2
    (up-down couplings, class UD), H1 (normal torque), G_C, K_C, H_C, H_bar_C (chiral, C) and
    E_PC, F_PC, H_PC (odd, PC). Moduli that are zero cost nothing. ``symmetry`` as in
    `laws.symmetry.declare`."""

    needs_rest = True  # strains are measured from a rest surface

    def __init__(self, symmetry=None, **moduli):
        unknown = set(moduli) - set(_NAMES)
        if unknown:
            raise TypeError(f"unknown moduli {sorted(unknown)}; the Hookean shell has {_NAMES}")
        self.moduli = {
            k: v for k, v in moduli.items() if not (isinstance(v, (int, float)) and v == 0)
        }
        for k, v in self.moduli.items():
            finite(k, v)
        self._check_admissible()
        self.symmetry = declare("HookeanShell", self.moduli, symmetry)

    @classmethod
    def koiter(cls, E: float, nu: float, thickness: float):
        """Koiter's moduli of an isotropic plate of Young's modulus E, Poisson ratio ν."""
        for name, value in (("E", E), ("nu", nu), ("thickness", thickness)):
            finite(name, value)
        if not E > 0 or not thickness > 0:
            raise CoefficientError(
                f"Young's modulus and thickness must be positive, got E={E}, thickness={thickness}"
            )
        if not -1 < nu < 0.5 + 1e-15:
            raise CoefficientError(f"Poisson ratio must lie in (-1, 1/2], got nu={nu}")
        h = thickness
        return cls(
            E1=E * h / (1 + nu),
            E2=E * h * nu / (1 - nu**2),
            F1=E * h**3 / (12 * (1 + nu)),
            F2=E * h**3 * nu / (12 * (1 - nu**2)),
        )

    def _check_admissible(self):
        """Positive energy for moduli given as numbers, Constants or Functions (a Function by
        its smallest dof value over all ranks, a sufficient check); UFL expressions are
        taken as given."""
        m = {k: v for k, v in ((k, smallest(v)) for k, v in self.moduli.items()) if v is not None}
        get = lambda k: m.get(k, 0.0)  # noqa: E731
        for shear, bulk, what in (("E1", "E2", "membrane"), ("F1", "F2", "bending")):
            given = shear in m or bulk in m
            if given and not (get(shear) > 0 and get(shear) + 2 * get(bulk) > 0):
                raise CoefficientError(
                    f"{what} moduli violate positive energy: need {shear} > 0 and "
                    f"{shear} + 2 {bulk} > 0, got {shear}={get(shear)}, {bulk}={get(bulk)}"
                )
        if get("H1") < 0:
            raise CoefficientError(f"H1 must be non-negative, got {get('H1')}")

    def hyperelastic(self) -> bool:
        """True for the isotropic moduli E1, E2, F1, F2 alone, whose quasi-static C0-IP
        Jacobian is measured symmetric to round-off on deformed states (4e-16 of its norm:
        tests/test_solvers.py). The other moduli are not claimed: not checked."""
        return set(self.moduli) <= {"E1", "E2", "F1", "F2"}

    def bending_scale(self):
        """F1 + F2: a number, or a UFL expression when a modulus is a Constant or Function
        (the edge penalty must not vanish then)."""
        m = self.moduli
        return m.get("F1", 0.0) + m.get("F2", 0.0)

    def torque_scale(self):
        """H1: the stiffness of the edge penalty on the in-plane rotation's jump
        (`forms.InteriorPenalty.torque`)."""
        return self.moduli.get("H1", 0.0)

    def membrane_moduli(self):
        """(E1, E2) of the membrane energy (zeros where absent), for a problem that
        discretises that energy itself (`regge.ReggeMembrane`), or None without one (also
        for the zero membrane `without_membrane` leaves)."""
        E1, E2 = self.moduli.get("E1"), self.moduli.get("E2")
        if all(m is None or isinstance(m, _Zero) for m in (E1, E2)):
            return None
        return E1 or 0.0, E2 or 0.0

    def without_membrane(self):
        """The same law with its membrane moduli set to zero, not removed: its residual then
        has the very UFL of the law itself, so the problem that discretises the membrane
        elsewhere (`regge`) shares the compiled forms of the plain one (one form per law
        combination) and pays for the zero membrane terms (≈ 24 of 236 kFlop per P2 cell)."""
        rest = HookeanShell(**{k: v for k, v in self.moduli.items() if k not in ("E1", "E2")})
        rest.moduli = {k: _NO_MEMBRANE if k in ("E1", "E2") else v for k, v in self.moduli.items()}
        return rest

    def stresses(self, state) -> Stresses:
        mod = {k: as_ufl(v, state.mesh) for k, v in self.moduli.items()}
        G_inv, G = state.rest.g_inv, state.rest.g
        u = state.strain
        U, tr_u = G_inv * u * G_inv, ufl.inner(G_inv, u)
        cG = G_inv * state.lowered_bending_strain() * G_inv
        tr_k = ufl.tr(state.bending_strain)
        J = state.area_ratio

        eps_up = G_inv * state.rest.epsilon * G_inv

        def turn(X):  # P(X) of the docstring, X contravariant
            A = G_inv * state.rest.epsilon * X
            return A + A.T

        def combo(pairs):
            present = [mod[k] * t for k, t in pairs if k in mod]
            return sum(present[1:], present[0]) if present else None

        S = combo(
            [
                ("E1", U),
                ("E2", tr_u * G_inv),
                ("G1", cG),
                ("G2", tr_k * G_inv),
                ("G_C", turn(cG)),
                ("E_PC", turn(U)),
            ]
        )
        M = combo(
            [
                ("K1", U),
                ("K2", tr_u * G_inv),
                ("F1", cG),
                ("F2", tr_k * G_inv),
                ("K_C", -turn(U)),
                ("F_PC", turn(cG)),
            ]
        )
        omega = state.rotation_gradient
        C_up = G_inv * state.rest.C * G_inv
        torques = [
            ("H_C", eps_up * state.rest.C * G_inv * omega),
            ("H_bar_C", C_up * state.rest.epsilon.T * G_inv * omega),
            ("H_PC", eps_up * omega),
        ]
        mn = mod["H1"] * G_inv * omega / J if "H1" in mod else None
        chiral = combo(torques)
        if chiral is not None:
            mn = chiral / J if mn is None else mn + chiral / J
        return Stresses(
            tension=None if S is None else S / J,
            moment=None if M is None else M * G / J,
            normal_torque=mn,
        )
