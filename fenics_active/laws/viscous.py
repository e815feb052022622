"""Viscous surface of Salbreux & Jülicher (2017), every symmetry class (labels
``ConstitutiveEquationtij``, ``ConstitutiveEquationmij``, ``ConstitutiveEquationmn``):

    t̄^{ij} = 2η ṽ^{ij} + η_b v_k^k g^{ij} + 2η̄ (DC̃/Dt)^{ij} + η̄_b (DC_k^k/Dt) g^{ij}
             + η_C P(DC/Dt)^{ij} + η_PC P(v)^{ij}
    m̄^{ij} = 2η_c (DC̃/Dt)^{ij} + η_cb (DC_k^k/Dt) g^{ij} + 2η̄ ṽ^{ij} + η̄_b v_k^k g^{ij}
             − η_C P(v)^{ij} + η_cPC P(DC/Dt)^{ij}
    m_n^i  = λ ω^i + λ_PC ε^{ij} ω_j

with P(X)^{ij} = ε^{ik} X_k^j + ε^{jk} X_k^i (= ε^i_k X^{kj} + ε^j_k X^{ki}), the traceless
part of X turned by 45° in its plane. Classes (`symmetry`): η̄, η̄_b need UD, η_C needs C,
the odd (Hall) viscosities η_PC, η_cPC, λ_PC need PC; UD+C allows all.

with the rates of `kinematics.ShellState.rates` (backward Euler over the step): v_ij, the
bending rate taken as the symmetric covariant tensor Ċ_ij = sym(Ċ_i^k g_kj) of the convected
rate of C_i^j (so that m̄^{ij} Ċ_ij = m̄^i_j Ċ_i^j, the pairing of the virtual work), and ω_i
the rate of the rotation gradient (the paper's ∂_i ω_n - C_ij ω^j). A tilde is the traceless
part. Indices are moved with the metric at the end of the step.

Entropy production (label ``EntropyProduction``) of these terms is the quadratic form
2(η|ṽ|² + 2η̄ ṽ:Ċ̃ + η_c|Ċ̃|²) + η_b (tr v)² + 2η̄_b tr v tr Ċ + η_cb (tr Ċ)² + λ|ω|², which is
non-negative for all rates iff η, η_c, η_b, η_cb, λ ≥ 0, η η_c ≥ η̄² and η_b η_cb ≥ η̄_b²;
the constructor refuses coefficients outside this set (strictly where η̄ or η̄_b appear).
The chiral viscosity η_C adds 4η_C ε^{ik} (DC/Dt)_k^j ṽ_ji, which couples the traceless rates
only: with ṽ = [[a, b], [b, −a]] and DC̃/Dt = [[c, d], [d, −c]] in an orthonormal frame, the
traceless part of Tπ is 4[η(a² + b²) + η_c(c² + d²) + 2η̄(ac + bd) + 2η_C(ad − bc)], non-negative
iff η η_c ≥ η̄² + η_C² (either sign of η_C, as the paper says). The odd viscosities produce
no entropy at all: P(v)^{ij} v_ij = 2 ε^{ik} v_k^j v_ji = 0 (a trace of an antisymmetric times
a symmetric tensor), likewise P(DC/Dt):DC/Dt and ε^{ij} ω_j ω_i; they take any sign.
"""

from __future__ import annotations

import dolfinx
import ufl

from fenics_active.laws.base import CoefficientError, Stresses, as_ufl, finite, smallest
from fenics_active.laws.symmetry import declare

_NAMES = (
    "eta",
    "eta_b",
    "eta_bar",
    "eta_bar_b",
    "eta_c",
    "eta_cb",
    "lam",
    "eta_C",
    "eta_PC",
    "eta_cPC",
    "lam_PC",
)
_NONNEGATIVE = ("eta", "eta_b", "eta_c", "eta_cb", "lam")


class ViscousSurface:
    """Viscosities η (shear), η_b (bulk), η̄, η̄_b (up-down couplings), η_c, η_cb (bending),
    λ (normal torque), η_C (chiral), η_PC, η_cPC, λ_PC (odd, planar-chiral). Absent or zero
    coefficients cost nothing. ``symmetry`` (0, UD, C, PC, UD+C) refuses coefficients the
    class forbids; without it the law takes the smallest class that allows its coefficients
    (``self.symmetry``)."""

    kind = "dissipative"

    def __init__(self, symmetry=None, **coefficients):
        unknown = set(coefficients) - set(_NAMES)
        if unknown:
            raise TypeError(f"unknown viscosities {sorted(unknown)}; known: {_NAMES}")
        for k, v in coefficients.items():
            finite(k, v)
        self.coefficients = {
            k: v for k, v in coefficients.items() if not (isinstance(v, (int, float)) and v == 0)
        }
        _check_entropy(self.coefficients)
        self.symmetry = declare("ViscousSurface", self.coefficients, symmetry)

    def bending_scale(self) -> float:
        return 0.0

    def rate_bending_scale(self, state):
        c = self.coefficients
        if "eta_c" not in c and "eta_cb" not in c:
            return 0.0
        scale = [as_ufl(c[k], state.mesh) for k in ("eta_c", "eta_cb") if k in c]
        return sum(scale[1:], scale[0]) / state.dt

    def rate_torque_scale(self, state):
        """λ/dt: the stiffness of the edge penalty on the in-plane rotation's jump over a
        step (`forms.InteriorPenalty.torque`)."""
        lam = self.coefficients.get("lam")
        return 0.0 if lam is None else as_ufl(lam, state.mesh) / state.dt

    def stresses(self, state) -> Stresses:
        c = {k: as_ufl(v, state.mesh) for k, v in self.coefficients.items()}
        v, Cdot, omega = state.rates()
        g, g_inv = state.cur.g, state.cur.g_inv
        Cl = Cdot * g
        Cl = (Cl + Cl.T) / 2
        v_up, C_up = g_inv * v * g_inv, g_inv * Cl * g_inv
        tr_v, tr_C = ufl.inner(g_inv, v), ufl.tr(Cdot)
        dev_v, dev_C = v_up - tr_v / 2 * g_inv, C_up - tr_C / 2 * g_inv
        eps_up = g_inv * state.cur.epsilon * g_inv  # ε^{ij}

        def turn(X):  # P(X)^{ij} of the docstring, X covariant
            A = eps_up * X * g_inv
            return A + A.T

        def combo(pairs):
            terms = [c[k] * t for k, t in pairs if k in c]
            return sum(terms[1:], terms[0]) if terms else None

        t = combo(
            [
                ("eta", 2 * dev_v),
                ("eta_b", tr_v * g_inv),
                ("eta_bar", 2 * dev_C),
                ("eta_bar_b", tr_C * g_inv),
                ("eta_C", turn(Cl)),
                ("eta_PC", turn(v)),
            ]
        )
        m = combo(
            [
                ("eta_c", 2 * dev_C),
                ("eta_cb", tr_C * g_inv),
                ("eta_bar", 2 * dev_v),
                ("eta_bar_b", tr_v * g_inv),
                ("eta_C", -turn(v)),
                ("eta_cPC", turn(Cl)),
            ]
        )
        mn = combo([("lam", g_inv * omega), ("lam_PC", eps_up * omega)])
        return Stresses(tension=t, moment=None if m is None else m * g, normal_torque=mn)


def _check_entropy(c):
    """Positive entropy production: viscosities given as numbers, Constants or Functions
    must be non-negative (a Function by its smallest dof); the couplings' bounds
    η η_c > η̄² are checked for numbers and scalar Constants (pointwise bounds of
    Functions and UFL expressions are the user's)."""
    lowest = {k: m for k, m in ((k, smallest(v)) for k, v in c.items()) if m is not None}
    numbers = {
        k: lowest[k]
        for k, v in c.items()
        if isinstance(v, (int, float))
        or (isinstance(v, dolfinx.fem.Constant) and v.value.size == 1)
    }
    get = lambda k: numbers.get(k, 0.0)  # noqa: E731
    for k in _NONNEGATIVE:
        if lowest.get(k, 0.0) < 0:
            raise CoefficientError(
                f"viscosity {k} = {lowest[k]} < 0 (its smallest value) violates positive "
                "entropy production"
            )
    for a, b, bars in (("eta", "eta_c", ("eta_bar", "eta_C")), ("eta_b", "eta_cb", ("eta_bar_b",))):
        given = [k for k in bars if k in numbers]
        if given and not get(a) * get(b) > sum(get(k) ** 2 for k in given):
            squares = " + ".join(f"{k}^2" for k in given)
            values = ", ".join(f"{k} = {get(k)}" for k in (a, b, *given))
            raise CoefficientError(
                f"positive entropy production needs {a} {b} > {squares}, got {values}"
            )
