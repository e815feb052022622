"""Symmetry classes of a surface and the coefficients each allows (Salbreux & Jülicher 2017,
section "Mirror and rotation symmetries of surfaces", appendix ``AppendixSurfaceSymmetries``).

A surface with rotation symmetry in its plane may preserve or break three discrete
symmetries: the up-down mirror M_n, a mirror M_t in a plane normal to the surface, and the
up-down rotation R_t by π about a tangent; the rotation R_n by π about the normal is always
preserved. The preserved symmetries form a group (table ``SymmetryGroupTable``: any two of
M_n, M_t, R_t compose to the third), so a surface preserves all three, exactly one, or none:
five classes, named by what they break,

    0 (none), UD (M_n, R_t), C (M_n, M_t), PC (M_t, R_t), UD+C (all three).

A constitutive term "coefficient × factors" may appear in a stress of a surface only if, under
every symmetry the surface preserves, the factors transform as the stress does (Curie's
principle). Both transformations are products of the signatures of table
``SignatureSymmetryTable``; a term is therefore allowed in the classes that break at least
the symmetries under which the two signatures differ. `TERMS` lists each coefficient of the
paper with one term it multiplies (labels ``ConstitutiveEquationtij``, ``...mij``, ``...mn``,
``ElasticConstitutiveEquationtij``, ``...mij``, ``...mn``, the active elastic shell, and the
Helfrich membrane of appendix ``PassiveMembrane``); `allowed` derives its classes from the
tables, and tests/test_symmetry.py checks them against the decomposition printed in the paper.

The signature of m̄^{ij} = −m^{ik} ε_k^j (label ``DefinitionInPlaneTorqueTensor``) is that of
m_ij times ε_ij; rates have the signatures of the fields they are rates of (v_ij, DC_ij/Dt
that of C_ij, ∂_i ω_n − C_ij ω^j that of ∇_i ω_n), and Δμ is a scalar.
"""

from __future__ import annotations

import itertools

from fenics_active.laws.base import CoefficientError

SYMMETRIES = ("M_n", "M_t", "R_t", "R_n")

# table SignatureSymmetryTable, (M_n, M_t, R_t, R_n)
SIGNATURES = {
    "t": (1, 1, 1, 1),
    "t_n": (-1, 1, -1, -1),
    "m": (-1, -1, 1, 1),
    "m_n": (1, -1, -1, -1),
    "C": (-1, 1, -1, 1),
    "epsilon": (1, -1, -1, 1),
    "v": (1, 1, 1, -1),
    "v_n": (-1, 1, -1, 1),
    "grad": (1, 1, 1, -1),
    "v_ij": (1, 1, 1, 1),
    "omega": (-1, -1, 1, -1),
    "omega_n": (1, -1, -1, 1),
    "dmu": (1, 1, 1, 1),
}

# table SymmetryGroupTable restricted to M_n, M_t, R_t (products other than the identity)
PRODUCTS = {
    frozenset(("M_n", "M_t")): "R_t",
    frozenset(("M_n", "R_t")): "M_t",
    frozenset(("M_t", "R_t")): "M_n",
}


def _signature(*factors):
    out = (1, 1, 1, 1)
    for f in factors:
        out = tuple(a * b for a, b in zip(out, SIGNATURES[f], strict=True))
    return out


SIGNATURES["mbar"] = _signature("m", "epsilon")
SIGNATURES["j"] = SIGNATURES["v"]  # a flux in the surface: a density times a velocity


def _preserved_sets():
    """The subsets of {M_n, M_t, R_t} closed under `PRODUCTS`: the groups a surface may
    preserve (with R_n)."""
    base = SYMMETRIES[:3]
    out = []
    for n in range(len(base) + 1):
        for subset in itertools.combinations(base, n):
            s = set(subset)
            if all(PRODUCTS[frozenset(p)] in s for p in itertools.combinations(s, 2)):
                out.append(frozenset(s))
    return out


_NAMES_BY_BROKEN = {
    frozenset(): "0",
    frozenset(("M_n", "R_t")): "UD",
    frozenset(("M_n", "M_t")): "C",
    frozenset(("M_t", "R_t")): "PC",
    frozenset(("M_n", "M_t", "R_t")): "UD+C",
}

# class name -> the symmetries it breaks, derived from the group table
CLASSES = {
    _NAMES_BY_BROKEN[frozenset(SYMMETRIES[:3]) - kept]: frozenset(SYMMETRIES[:3]) - kept
    for kept in _preserved_sets()
}
ORDER = ("0", "UD", "C", "PC", "UD+C")

# coefficient -> (stress it enters, factors of its term): one term per coefficient is enough,
# the paper's other terms of the same coefficient transform alike (checked in the tests)
TERMS = {
    # viscous fluid, labels ConstitutiveEquationtij, ...mij, ...mn
    "eta": ("t", ("v_ij",)),
    "eta_b": ("t", ("v_ij",)),
    "eta_bar": ("t", ("C",)),
    "eta_bar_b": ("t", ("C",)),
    "eta_C": ("t", ("epsilon", "C")),
    "eta_PC": ("t", ("epsilon", "v_ij")),
    "eta_c": ("mbar", ("C",)),
    "eta_cb": ("mbar", ("C",)),
    "eta_cPC": ("mbar", ("epsilon", "C")),
    "lam": ("m_n", ("grad", "omega_n")),
    "lam_PC": ("m_n", ("epsilon", "grad", "omega_n")),
    # active terms
    "zeta": ("t", ("dmu",)),
    "zeta_prime": ("t", ("C", "dmu")),
    "zeta_tilde": ("t", ("C", "dmu")),
    "zeta_C": ("t", ("epsilon", "C", "dmu")),
    "zeta_c": ("mbar", ("dmu",)),
    "zeta_c_prime": ("mbar", ("C", "dmu")),
    "zeta_c_tilde": ("mbar", ("C", "dmu")),
    "zeta_PC": ("mbar", ("epsilon", "C", "dmu")),
    "chi": ("m_n", ("epsilon", "grad", "dmu")),
    "chi_C": ("m_n", ("C", "grad", "dmu")),
    "chi_PC": ("m_n", ("grad", "dmu")),
    # Hookean shell: strains u_ij like v_ij, c_ij like C_ij, Ω_i like ∇_i ω_n
    "E1": ("t", ("v_ij",)),
    "E2": ("t", ("v_ij",)),
    "G1": ("t", ("C",)),
    "G2": ("t", ("C",)),
    "G_C": ("t", ("epsilon", "C")),
    "E_PC": ("t", ("epsilon", "v_ij")),
    "F1": ("mbar", ("C",)),
    "F2": ("mbar", ("C",)),
    "K1": ("mbar", ("v_ij",)),
    "K2": ("mbar", ("v_ij",)),
    "K_C": ("mbar", ("epsilon", "v_ij")),
    "F_PC": ("mbar", ("epsilon", "C")),
    "H1": ("m_n", ("grad", "omega_n")),
    "H_C": ("m_n", ("epsilon", "C", "grad", "omega_n")),
    "H_bar_C": ("m_n", ("epsilon", "C", "grad", "omega_n")),
    "H_PC": ("m_n", ("epsilon", "grad", "omega_n")),
    # Helfrich membrane: f = γ + κ((C_k^k)² − 4 C0 C_k^k) + 2κ_g det C
    "gamma": ("t", ()),
    "kappa": ("mbar", ("C",)),
    "kappa_g": ("mbar", ("C",)),
    "C0": ("mbar", ()),  # the moment −4κ C0 g^{ij}
}


def term_requires(stress: str, factors) -> frozenset:
    """The symmetries a surface must break for a term ``factors`` in ``stress`` (keys of
    `SIGNATURES`): those under which the two transform differently."""
    a, b = SIGNATURES[stress], _signature(*factors)
    return frozenset(s for s, x, y in zip(SYMMETRIES, a, b, strict=True) if x != y)


def required(coefficient: str) -> frozenset:
    """The symmetries a surface must break for ``coefficient``'s term to be allowed."""
    differ = term_requires(*TERMS[coefficient])
    if "R_n" in differ:
        raise AssertionError(f"the term of {coefficient} breaks R_n, which no class breaks")
    return differ


def allowed(coefficient: str) -> tuple[str, ...]:
    """The classes in which ``coefficient`` may be nonzero."""
    need = required(coefficient)
    return tuple(c for c in ORDER if need <= CLASSES[c])


def smallest_class(coefficients) -> str:
    """The class with the fewest broken symmetries that allows every coefficient (unique:
    the classes form a lattice with 0 below and UD+C above)."""
    need = frozenset().union(*(required(k) for k in coefficients))
    return next(c for c in ORDER if need <= CLASSES[c])


def declare(law: str, coefficients, symmetry: str | None) -> str:
    """The class of a law with ``coefficients`` (those given nonzero): ``symmetry`` if
    given, after refusing any coefficient it forbids; otherwise the smallest that allows them."""
    if symmetry is None:
        return smallest_class(coefficients)
    if symmetry not in CLASSES:
        raise CoefficientError(f"{law}: unknown symmetry class {symmetry!r}; known: {ORDER}")
    for k in coefficients:
        if symmetry not in allowed(k):
            raise CoefficientError(
                f"{law}: coefficient {k} is forbidden in symmetry class {symmetry} (it needs "
                f"a surface that breaks {', '.join(sorted(required(k)))}: class "
                f"{' or '.join(allowed(k))}); remove it or declare the class"
            )
    return symmetry
