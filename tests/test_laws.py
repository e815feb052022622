"""Constitutive laws: the Hookean shell reduces to the paper's linear law, the active law is
the paper's formula, and bad coefficients are refused before any form is built."""

import dolfinx
import numpy as np
import pytest
import ufl

from fenics_active import fields
from fenics_active.kinematics import ShellState
from fenics_active.laws import ActiveSurface, HookeanShell
from fenics_active.laws.base import CoefficientError
from geometries import sphere

MODULI = {
    "E1": 2.0,
    "E2": 0.7,
    "F1": 0.3,
    "F2": 0.1,
    "G1": 0.05,
    "G2": 0.02,
    "K1": 0.04,
    "K2": 0.03,
    "G_C": 0.06,
    "K_C": 0.08,
    "E_PC": 0.5,
    "F_PC": 0.2,
    "H1": 0.09,
    "H_C": 0.07,
    "H_bar_C": 0.05,
    "H_PC": 0.04,
}


def _state(comm, amplitude):
    mesh = sphere(radius=1.0, h=0.5, order=2, comm=comm).mesh
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 2, (3,)))
    u = dolfinx.fem.Function(V)
    u.interpolate(
        lambda x: amplitude * np.stack([x[1] * x[2], np.sin(x[0]), x[0] * x[1] + x[2] ** 2])
    )
    return ShellState(mesh, u)


def _paper_linear_law(state):
    """The paper's law (labels ElasticConstitutiveEquationtij, ...mij, ...mn) with indices
    moved by g and the deformed ε and C, written in index notation."""
    g_inv, g = state.cur.g_inv, state.cur.g
    eps, C = state.cur.epsilon, state.cur.C
    u = state.strain
    c = state.lowered_bending_strain()
    up, cp = g_inv * u * g_inv, g_inv * c * g_inv
    tr_u, tr_c = ufl.inner(g_inv, u), ufl.inner(g_inv, c)
    i, j, k, a, b = ufl.indices(5)

    def P(X):  # ε^i_k X^{kj} + ε^j_k X^{ki}
        return ufl.as_tensor(
            g_inv[i, a] * eps[a, k] * X[k, j] + g_inv[j, a] * eps[a, k] * X[k, i], (i, j)
        )

    m = MODULI
    t = m["E1"] * up + m["E2"] * tr_u * g_inv + m["G1"] * cp + m["G2"] * tr_c * g_inv
    t += m["G_C"] * P(cp) + m["E_PC"] * P(up)
    M = m["K1"] * up + m["K2"] * tr_u * g_inv + m["F1"] * cp + m["F2"] * tr_c * g_inv
    M += -m["K_C"] * P(up) + m["F_PC"] * P(cp)
    Om = state.rotation_gradient
    Om_up = ufl.as_vector(g_inv[j, a] * Om[a], j)
    eps_up = ufl.as_tensor(g_inv[i, a] * eps[a, b] * g_inv[b, k], (i, k))
    C_up = ufl.as_tensor(g_inv[i, a] * C[a, b] * g_inv[b, k], (i, k))
    mn = m["H1"] * Om_up
    mn += m["H_C"] * ufl.as_vector(eps_up[i, k] * C[k, j] * Om_up[j], i)
    mn += m["H_bar_C"] * ufl.as_vector(eps[j, k] * C_up[k, i] * Om_up[j], i)
    mn += m["H_PC"] * ufl.as_vector(eps_up[i, j] * Om[j], i)
    return t, M * g, mn


def _relative_difference(pairs, mesh):
    """√(Σ ∫|a - b|²) / √(Σ ∫|b|²) over (computed a, paper b) pairs: two forms in all."""
    diff = sum(ufl.inner(a - b, a - b) for a, b in pairs)
    size = sum(ufl.inner(b, b) for _, b in pairs)
    return (fields.integral(diff, mesh) / fields.integral(size, mesh)) ** 0.5


def test_hookean_reduces_to_the_linear_law(comm):
    """The large-deformation law differs from the paper's by O(|u|²) while both are O(|u|):
    halving u halves the relative difference."""
    diffs = []
    for amplitude in (1e-3, 5e-4):
        state = _state(comm, amplitude)
        s = HookeanShell(**MODULI).stresses(state)
        t_lin, m_lin, n_lin = _paper_linear_law(state)
        pairs = [(s.tension, t_lin), (s.moment, m_lin), (s.normal_torque, n_lin)]
        diffs.append(_relative_difference(pairs, state.mesh))
    assert diffs[0] < 1e-2
    assert 1.8 < diffs[0] / diffs[1] < 2.2


def test_koiter_moduli():
    E, nu, h = 1.0e4, 0.3, 0.1
    law = HookeanShell.koiter(E, nu, h)
    F = law.moduli["F1"] + law.moduli["F2"]
    assert pytest.approx(E * h**3 / (12 * (1 - nu**2)), rel=1e-14) == F
    assert law.moduli["E1"] + law.moduli["E2"] == pytest.approx(E * h / (1 - nu**2), rel=1e-14)


def test_active_law_is_the_paper_formula(comm):
    state = _state(comm, 0.05)
    x = ufl.SpatialCoordinate(state.mesh)
    dmu = 1.7 + x[0] * x[1] + 0.3 * x[2]
    c = {
        "zeta": 0.3,
        "zeta_prime": 0.2,
        "zeta_tilde": 0.4,
        "zeta_c": 0.5,
        "zeta_c_prime": 0.6,
        "zeta_c_tilde": 0.7,
        "zeta_C": 0.25,
        "zeta_PC": 0.35,
        "chi": 0.45,
        "chi_C": 0.55,
        "chi_PC": 0.65,
    }
    s = ActiveSurface(dmu, **c).stresses(state)
    g_inv, g, eps, C = state.cur.g_inv, state.cur.g, state.cur.epsilon, state.cur.C
    i, j, k, a, b = ufl.indices(5)
    C_up = ufl.as_tensor(g_inv[i, a] * C[a, b] * g_inv[b, j], (i, j))
    eps_up = ufl.as_tensor(g_inv[i, a] * eps[a, b] * g_inv[b, j], (i, j))
    PC = ufl.as_tensor(
        g_inv[i, a] * eps[a, k] * C_up[k, j] + g_inv[j, a] * eps[a, k] * C_up[k, i], (i, j)
    )
    trC = ufl.inner(g_inv, C)
    Ct = C_up - trC / 2 * g_inv
    t = (c["zeta"] + c["zeta_prime"] * trC) * g_inv + 2 * c["zeta_tilde"] * Ct + c["zeta_C"] * PC
    m = (c["zeta_c"] + c["zeta_c_prime"] * trC) * g_inv + 2 * c["zeta_c_tilde"] * Ct
    m = (m + c["zeta_PC"] * PC) * dmu * g
    # ∂_j Δμ = ∂Δμ/∂ξ^j: the mesh's Jacobian maps the reference cell to the parameter domain
    E = ufl.Jacobian(state.mesh)
    d = ufl.as_vector(ufl.grad(dmu)[a] * E[a, j], j)
    mn = ufl.as_vector(
        (c["chi"] * eps_up[i, j] + c["chi_C"] * C_up[i, j] + c["chi_PC"] * g_inv[i, j]) * d[j], i
    )
    pairs = [(s.tension, t * dmu), (s.moment, m), (s.normal_torque, mn)]
    assert _relative_difference(pairs, state.mesh) < 1e-12


def test_only_given_terms_enter(comm):
    state = _state(comm, 0.01)
    s = ActiveSurface(1.0, zeta_c=1.0).stresses(state)
    assert s.tension is None and s.normal_torque is None and s.moment is not None
    s = HookeanShell(E1=1.0).stresses(state)
    assert s.moment is None and s.normal_torque is None


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: HookeanShell.koiter(float("nan"), 0.3, 0.1), "not finite"),
        (lambda: HookeanShell.koiter(1.0, 0.6, 0.1), "Poisson ratio"),
        (lambda: HookeanShell.koiter(1.0, 0.3, -0.1), "must be positive"),
        (lambda: HookeanShell(E1=-1.0), "membrane moduli violate positive energy"),
        (lambda: HookeanShell(F1=1.0, F2=-0.6), "bending moduli violate positive energy"),
        (lambda: HookeanShell(H1=-1.0), "H1 must be non-negative"),
        (lambda: HookeanShell(E3=1.0), "unknown moduli"),
        (lambda: ActiveSurface(float("inf"), zeta=1.0), "delta_mu"),
        (lambda: ActiveSurface(1.0, zeta=float("nan")), "zeta"),
    ],
)
def test_bad_coefficients_are_refused(make, message):
    with pytest.raises((CoefficientError, TypeError), match=message):
        make()


def test_bending_scale_keeps_moduli_given_as_constants(comm):
    """The edge penalty's D = F1 + F2 used to be 0 when a modulus was a Constant."""
    mesh = sphere(radius=1.0, h=0.5, order=1, comm=comm).mesh
    F1 = dolfinx.fem.Constant(mesh, 0.3)
    law = HookeanShell(E1=1.0, F1=F1, F2=0.1)
    D = law.bending_scale()
    area = comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(1.0 * ufl.dx(mesh))))
    integral = comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(D * ufl.dx(mesh))))
    assert np.isclose(integral, 0.4 * area, rtol=1e-12)


def test_inadmissible_moduli_given_as_constants_are_refused(comm):
    mesh = sphere(radius=1.0, h=0.5, order=1, comm=comm).mesh
    with pytest.raises(CoefficientError, match="F1 > 0"):
        HookeanShell(F1=dolfinx.fem.Constant(mesh, -0.3))
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
    E1 = dolfinx.fem.Function(V)
    E1.x.array[:] = 1.0
    E1.x.array[0] = -1.0 if comm.rank == 0 else 1.0
    with pytest.raises(CoefficientError, match="membrane"):
        HookeanShell(E1=E1)
