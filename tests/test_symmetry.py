"""Symmetry classes (paper's tables SymmetryGroupTable, SignatureSymmetryTable): the classes
and each coefficient's class follow from the tables as the paper's decomposition prints them,
a coefficient the declared class forbids is refused, and an elastic shell with the chiral
moduli of equilibrium (G_C = K_C) has a symmetric tangent, which the odd ones break."""

import dolfinx
import numpy as np
import pytest
import ufl
from petsc4py import PETSc

from fenics_active.forms import internal_work_density
from fenics_active.kinematics import ShellState
from fenics_active.laws import ActiveSurface, Helfrich, HookeanShell, ViscousSurface, symmetry
from fenics_active.laws.base import CoefficientError
from geometries import sphere

# the class in which the paper first lists each coefficient (labels ConstitutiveEquationtij,
# ...mij, ...mn, ElasticConstitutiveEquationtij, ...mij, ...mn, the active elastic shell and
# the Helfrich membrane): the smallest class that allows it
PAPER = {
    **dict.fromkeys(("eta", "eta_b", "eta_c", "eta_cb", "lam", "zeta", "chi"), "0"),
    **dict.fromkeys(("zeta_c_prime", "zeta_c_tilde"), "0"),
    **dict.fromkeys(("eta_bar", "eta_bar_b", "zeta_prime", "zeta_tilde", "zeta_c"), "UD"),
    **dict.fromkeys(("eta_C", "zeta_C", "chi_C"), "C"),
    **dict.fromkeys(("eta_PC", "eta_cPC", "lam_PC", "zeta_PC", "chi_PC"), "PC"),
    **dict.fromkeys(("E1", "E2", "F1", "F2", "H1"), "0"),
    **dict.fromkeys(("G1", "G2", "K1", "K2"), "UD"),
    **dict.fromkeys(("G_C", "K_C", "H_C", "H_bar_C"), "C"),
    **dict.fromkeys(("E_PC", "F_PC", "H_PC"), "PC"),
    **dict.fromkeys(("gamma", "kappa", "kappa_g"), "0"),
    "C0": "UD",
}

# the paper's other terms of a coefficient: they must need the same broken symmetries
SECOND_TERMS = {
    "eta_bar": ("mbar", ("v_ij",)),
    "eta_bar_b": ("mbar", ("v_ij",)),
    "eta_C": ("mbar", ("epsilon", "v_ij")),
    "chi": ("j", ("epsilon", "grad", "omega_n")),
    "chi_C": ("j", ("C", "grad", "omega_n")),
    "chi_PC": ("j", ("grad", "omega_n")),
}


def test_the_five_classes_follow_from_the_group_table():
    broken = {k: sorted(v) for k, v in symmetry.CLASSES.items()}
    assert broken == {
        "0": [],
        "UD": ["M_n", "R_t"],
        "C": ["M_n", "M_t"],
        "PC": ["M_t", "R_t"],
        "UD+C": ["M_n", "M_t", "R_t"],
    }


def test_each_coefficient_belongs_where_the_paper_lists_it():
    assert set(PAPER) == set(symmetry.TERMS)
    for k, cls in PAPER.items():
        assert symmetry.allowed(k)[0] == cls and symmetry.allowed(k)[-1] == "UD+C", k
    # the fuel flux j^i (label ConstitutiveEquationj) is a vector in the surface
    for k, term in SECOND_TERMS.items():
        assert symmetry.term_requires(*term) == symmetry.required(k), k


def test_every_law_coefficient_has_a_class():
    from fenics_active.laws import active, helfrich, hookean, viscous

    names = set(viscous._NAMES) | set(active._NAMES) | set(hookean._NAMES)
    assert names | set(helfrich._NAMES) == set(symmetry.TERMS)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: ViscousSurface(symmetry="0", eta=1.0, eta_PC=0.1), "eta_PC is forbidden in "),
        (lambda: ViscousSurface(symmetry="C", eta=1.0, eta_c=1.0, eta_bar=0.1), "class C "),
        (lambda: ViscousSurface(symmetry="UD", eta=1.0, eta_c=1.0, eta_C=0.1), "class C or"),
        (lambda: ActiveSurface(1.0, symmetry="PC", zeta_C=1.0), "zeta_C is forbidden"),
        (lambda: ActiveSurface(1.0, symmetry="0", zeta_c=1.0), "breaks M_n, R_t"),
        (lambda: HookeanShell(symmetry="UD", E1=1.0, G_C=0.1), "G_C is forbidden"),
        (lambda: HookeanShell(symmetry="C", E1=1.0, E_PC=0.1), "E_PC is forbidden"),
        (lambda: ViscousSurface(symmetry="chiral", eta=1.0), "unknown symmetry class"),
        (lambda: ViscousSurface(eta=1.0, eta_c=1.0, eta_C=1.0), "eta_c > eta_C\\^2"),
        (lambda: ViscousSurface(eta=1, eta_c=1, eta_bar=0.6, eta_C=0.8), "eta_C = 0.8"),
    ],
)
def test_a_coefficient_the_class_forbids_is_refused(make, message):
    with pytest.raises(CoefficientError, match=message):
        make()


def test_without_a_declaration_the_smallest_class_is_taken():
    assert ViscousSurface(eta=1.0).symmetry == "0"
    assert ViscousSurface(eta=1.0, eta_PC=-2.0).symmetry == "PC"
    assert ViscousSurface(eta=1.0, eta_c=1.0, eta_bar=0.1, eta_C=0.1).symmetry == "UD+C"
    assert ViscousSurface(eta=1.0, eta_c=1.0, eta_C=-0.9).symmetry == "C"
    assert ActiveSurface(1.0, zeta=1.0, zeta_c_tilde=1.0).symmetry == "0"
    assert HookeanShell(E1=1.0, K_C=0.1, F_PC=0.1).symmetry == "UD+C"
    assert ViscousSurface(symmetry="UD+C", eta=1.0).symmetry == "UD+C"


def _assembled(form):
    out = dolfinx.fem.petsc.assemble_vector(dolfinx.fem.form(form))
    out.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    return out


def test_chiral_shell_tangent_is_symmetric_at_equilibrium_and_the_fd_derivative(comm):
    """With only G_C and K_C the stresses derive from the energy 2 G_C ε^i_k c^{kj} u_ji per
    rest area when G_C = K_C (the paper's equilibrium relation): the tangent is symmetric
    then, and not for K_C = -G_C or with the odd E_PC, F_PC. Each tangent matches the finite
    difference of the residual."""
    mesh = sphere(radius=1.0, h=0.5, order=2, comm=comm).mesh
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 2, (3,)))
    u = dolfinx.fem.Function(V)
    u.interpolate(lambda x: 0.05 * np.stack([x[1] * x[2], np.sin(x[0]), x[0] * x[1] + x[2] ** 2]))
    moduli = {k: dolfinx.fem.Constant(mesh, 0.0) for k in ("G_C", "K_C", "E_PC", "F_PC")}
    state = ShellState(mesh, u)
    law = HookeanShell(**moduli)
    v = ufl.TestFunction(V)
    dx = ufl.dx(domain=mesh, metadata={"quadrature_degree": 4})
    residual = internal_work_density(state, law.stresses(state), v) * state.cur.area_ratio * dx
    jacobian = dolfinx.fem.form(ufl.derivative(residual, u))
    d = dolfinx.fem.Function(V)
    d.x.array[:] = np.random.default_rng(comm.rank).uniform(-1, 1, d.x.array.size)
    d.x.scatter_forward()
    asymmetry = {}
    for name, values in {
        "equilibrium": (1.0, 1.0, 0.0, 0.0),
        "K_C = -G_C": (1.0, -1.0, 0.0, 0.0),
        "odd": (1.0, 1.0, 0.7, 0.3),
    }.items():
        for c, value in zip(moduli.values(), values, strict=True):
            c.value = value
        A = dolfinx.fem.petsc.assemble_matrix(jacobian)
        A.assemble()
        asymmetry[name] = (A - A.copy().transpose()).norm() / A.norm()
        Ad = A.createVecLeft()
        A.mult(d.x.petsc_vec, Ad)
        eps, base = 1e-6, u.x.array.copy()
        fd = []
        for s in (1, -1):
            u.x.array[:] = base + s * eps * d.x.array
            fd.append(_assembled(residual))
        u.x.array[:] = base
        assert ((fd[0] - fd[1]) / (2 * eps) - Ad).norm() < 1e-6 * Ad.norm(), name
    assert asymmetry["equilibrium"] < 1e-12
    assert asymmetry["K_C = -G_C"] > 0.1 and asymmetry["odd"] > 0.1


def test_helfrich_is_class_0_unless_it_has_a_spontaneous_curvature():
    """C0 breaks up-down symmetry (a preferred side); γ, κ, κ_g do not."""
    assert Helfrich(gamma=1.0, kappa=0.1, kappa_g=0.1).symmetry == "0"
    assert Helfrich(kappa=0.1, C0=0.5).symmetry == "UD"
    with pytest.raises(CoefficientError, match="C0 is forbidden in symmetry class 0"):
        Helfrich(kappa=0.1, C0=0.5, symmetry="0")


@pytest.mark.parametrize("case, count", [("odd-viscosity", 5), ("chiral-flow", 4)])
def test_chiral_cases_coarse(case, count):
    from fenics_active.validation import load_cases

    records = load_cases()[case]("coarse")
    failed = [(r.quantity, r.value, r.reference, r.relative_error) for r in records if not r.passed]
    assert len(records) == count and not failed


@pytest.mark.parametrize("scene", ["disc", "tube"])
def test_chiral_flow_jacobian_after_the_mesh_has_moved(comm, scene):
    from test_variations import _jacobian_check

    from fenics_active.validation import chiral

    if scene == "disc":
        flow = chiral.odd_disc(0.3, comm=comm, dt=0.05)[0]
    else:
        flow = chiral.chiral_tube(0.5, comm=comm, dt=0.05)[0]
    for _ in range(3):
        flow.step()
    assert flow.steps == 3 and np.abs(flow.u.x.array).max() > 1e-4
    assert _jacobian_check(flow.problem) < 1e-6


def test_the_readme_lists_every_coefficient_with_its_class():
    import pathlib
    import re

    readme = (pathlib.Path(__file__).parents[1] / "README.md").read_text()
    section = readme.split("## The laws and their coefficients")[1].split("\n## ")[0]
    listed = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 4 and cells[0].startswith("`"):
            for name in re.findall(r"`(\w+)`", cells[0]):
                listed[name] = cells[2]
    unimplemented = {"L", "Lambda"}
    assert set(listed) == set(symmetry.TERMS) | unimplemented
    for name, cls in listed.items():
        if name not in unimplemented:
            assert symmetry.allowed(name)[0] == cls, name
