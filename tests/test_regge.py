"""Regge interpolation of the membrane strain (`regge.ReggeMembrane`, ``membrane="regge"``):
exact on strains it can represent, its residual the derivative of its energy, its Jacobian
the derivative of its residual on a curved mesh, and the thin ring no longer locked."""

import dolfinx
import numpy as np
import pytest
from mpi4py import MPI
from test_variations import _jacobian_check

from fenics_active.kinematics import ShellState
from fenics_active.regge import ReggeMembrane
from fenics_active.validation import elastic
from geometries import flat

RING_SLENDERNESS = 1e4


def test_uniform_dilation_energy_is_exact(comm):
    """x = (1 + a) X on a flat rectangle: the strain s G, s = ((1 + a)² − 1)/2, is constant
    and so interpolated exactly; W = (E1 + 2 E2) s² × area, on any number of ranks."""
    surface = flat.rectangle(2.0, 1.0, 4, 2, comm=comm)
    V = dolfinx.fem.functionspace(surface.mesh, ("Lagrange", 2, (3,)))
    u = dolfinx.fem.Function(V)
    a, E1, E2 = 0.1, 3.0, 0.7
    u.interpolate(lambda x: a * x)
    op = ReggeMembrane(ShellState(surface.mesh, u), V, E1, E2, 4)
    energy = comm.allreduce(op.energy(), op=MPI.SUM)
    s = ((1 + a) ** 2 - 1) / 2
    assert energy == pytest.approx((E1 + 2 * E2) * s**2 * 2.0, rel=1e-12)


@pytest.fixture(scope="module")
def ring():
    """The thin ring's scene with the Regge membrane, P2 on 16 cells (forms shared with the
    locking benchmark)."""
    return elastic.ring_problem(RING_SLENDERNESS, 16, 2, membrane="regge")


def _deform(problem):
    problem.u.interpolate(lambda x: np.stack([0.02 * x[2] ** 2, 0.0 * x[0], 0.05 * x[0] * x[2]]))
    for bc in problem.bcs:
        bc.set(problem.u.x.array, alpha=0.0)
    problem.u.x.scatter_forward()


def test_residual_is_the_derivative_of_the_energy(ring, comm):
    """d/dε W(u + ε δ) at ε = 0 by central differences against δ · r at a deformed state."""
    problem, _ = ring
    _deform(problem)
    op = problem.operators[0]
    rng = np.random.default_rng(5)
    delta = rng.standard_normal(problem.u.x.array.size) * 1e-2
    local = np.zeros_like(problem.u.x.array)
    op.add_residual(local)
    V = problem.V
    n_owned = V.dofmap.index_map.size_local * V.dofmap.index_map_bs
    # r is summed over ranks at shared dofs; δ is taken from the owner's values
    vec = dolfinx.fem.Function(V)
    vec.x.array[:] = local
    vec.x.scatter_reverse(dolfinx.la.InsertMode.add)
    d = dolfinx.fem.Function(V)
    d.x.array[:] = delta
    d.x.scatter_forward()
    dr = comm.allreduce(float(vec.x.array[:n_owned] @ d.x.array[:n_owned]), op=MPI.SUM)
    base, eps, w = problem.u.x.array.copy(), 1e-5, []
    for sign in (1, -1):
        problem.u.x.array[:] = base + sign * eps * d.x.array
        w.append(comm.allreduce(op.energy(), op=MPI.SUM))
    problem.u.x.array[:] = base
    assert (w[0] - w[1]) / (2 * eps) == pytest.approx(dr, rel=1e-6)


def test_jacobian_matches_finite_differences_on_a_curved_mesh(ring):
    problem, _ = ring
    _deform(problem)
    assert _jacobian_check(problem) < 1e-6


def test_mixed_stress_is_the_strain_linearised_at_the_last_iterate(ring):
    """Inside a solve the Jacobian's membrane stress comes from ê = e(u₀) + B(u₀) δ at
    u₀ + δ (mixed Newton, `regge`): against the central difference (e(u₀ + δ) − e(u₀ − δ))/2
    + e(u₀), exact for the quadratic ε̂; the same ê again at the same point; the exact e
    outside solves."""
    problem, _ = ring
    _deform(problem)
    op = problem.operators[0]
    op._anchor = None  # no converged state before this solve
    op.begin_solve()
    e0, base = op.coefficients(), problem.u.x.array.copy()
    assert np.array_equal(op._mixed_coefficients(e0, op._derivative()), e0)
    delta = np.random.default_rng(3).standard_normal(base.size) * 1e-2
    for bc in problem.bcs:
        bc.set(delta, alpha=0.0)
    shifted = []
    for sign in (1, -1):
        problem.u.x.array[:] = base + sign * delta
        shifted.append(op.coefficients())
    problem.u.x.array[:] = base + delta
    e1, B1 = shifted[0], op._derivative()
    hat = op._mixed_coefficients(e1, B1)
    expected = (shifted[0] - shifted[1]) / 2 + e0
    assert np.abs(hat - expected).max() <= 1e-10 * np.abs(expected).max()
    assert np.abs(hat - e1).max() > 1e-3 * np.abs(e1).max()  # the quadratic part is gone
    assert np.array_equal(op._mixed_coefficients(e1, B1), hat)
    op.end_solve(False)
    assert np.array_equal(op._mixed_coefficients(e1, B1), e1)
    problem.u.x.array[:] = base


def test_a_restart_rebuilds_the_anchor_of_the_converged_state(ring):
    """The linearisation a converged solve leaves for the next one (`ReggeMembrane.anchor`)
    is what `NewtonSolver.anchor()` rebuilds from the state alone (a continuation restarted
    from its checkpoint starts its next step as the run that wrote it); ``anchor(False)``
    drops it and the next solve, from the exact Jacobian, finds the same state."""
    problem, _ = ring
    op, solver = problem.operators[0], problem.solver
    problem.u.x.array[:] = 0.0
    problem.set_load_factor(0.5)
    assert problem.solve().converged
    left = op._anchor
    solver.anchor()
    for a, b in zip(left, op._anchor, strict=True):
        assert np.array_equal(a, b)
    problem.set_load_factor(1.0)
    saved = solver.save()
    assert problem.solve().converged
    anchored = problem.u.x.array.copy()
    solver.restore(saved)
    solver.anchor(False)
    assert op._anchor is None
    assert problem.solve().converged
    # measured: identical (the ring's few steps are nearly linear)
    assert np.abs(problem.u.x.array - anchored).max() <= 1e-12 * np.abs(anchored).max()


def test_thin_ring_is_not_locked(ring):
    """R/t = 10⁴ on 16 P2 cells: the Regge membrane finds the crown deflection within 0.5 %
    (measured 3.9e-3, h² with 1.4e-2 on 8 and 9.5e-4 on 32 cells), where the plain membrane
    finds 0.17 of it (benchmarks/results/locking.csv)."""
    problem, scene = ring
    problem.u.x.array[:] = 0.0
    problem.set_load_factor(1.0)
    report = problem.solve()
    assert report.converged and report.moved
    w = -problem.evaluate(scene.probe)[2]
    exact = elastic.ring_exact(RING_SLENDERNESS, scene.load)
    assert abs(w / exact - 1) < 5e-3


def test_regge_needs_an_elastic_membrane_and_excludes_reduced_integration():
    surface = flat.rectangle(1.0, 1.0, 2, 2, comm=MPI.COMM_SELF)
    from fenics_active.laws import Helfrich, HookeanShell
    from fenics_active.problem import ShellProblem

    with pytest.raises(ValueError, match="elastic membrane"):
        ShellProblem(surface, [Helfrich(1.0)], membrane="regge")
    with pytest.raises(ValueError, match="exclude each other"):
        ShellProblem(
            surface,
            [HookeanShell.koiter(1.0, 0.3, 0.1)],
            membrane="regge",
            membrane_quadrature_degree=2,
        )
    with pytest.raises(ValueError, match="'plain' or 'regge'"):
        ShellProblem(surface, [HookeanShell.koiter(1.0, 0.3, 0.1)], membrane="hhj")


def _ring_crown(comm_self: bool):
    problem, scene = elastic.ring_problem(
        RING_SLENDERNESS, 16, 2, membrane="regge", **({"comm": MPI.COMM_SELF} if comm_self else {})
    )
    problem.set_load_factor(1.0)
    problem.solve()
    return problem.evaluate(scene.probe)


def test_regge_ring_is_independent_of_rank_count(comm):
    crown = _ring_crown(False)
    serial = _ring_crown(True) if comm.rank == 0 else None
    serial = comm.bcast(serial, root=0)
    assert np.linalg.norm(crown - serial) <= 1e-9 * np.linalg.norm(serial)


def test_regge_problems_share_the_plain_forms(ring):
    """The Regge problem's residual is the plain problem's UFL with zero membrane moduli,
    so both use one compiled form (it once compiled a second, membrane-free set); and the
    zero membrane is no membrane: its law offers none to interpolate again."""
    from fenics_active.laws.base import membrane_moduli

    problem, _ = ring
    plain, _ = elastic.ring_problem(RING_SLENDERNESS, 16, 2, membrane="plain")
    assert problem.residual.signature() == plain.residual.signature()
    assert [membrane_moduli(law) for law in problem.laws] == [None]


def test_method_defaults_reach_problems_that_do_not_choose():
    """The default method (P3, Regge membrane) and `problem.method_defaults`
    (``fenics-active validate --membrane plain``): a problem without a ``membrane`` keyword
    gets the default where its laws have an elastic membrane, and stays plain where they
    have none or it asks for reduced integration; the degree likewise (P2 without one)."""
    from fenics_active.laws import Helfrich, HookeanShell
    from fenics_active.problem import _default_membrane, default_degree, method_defaults

    koiter = HookeanShell.koiter(1.0, 0.3, 0.1)
    assert _default_membrane([Helfrich(1.0)], None) == "plain"
    assert _default_membrane([koiter], 2) == "plain"
    assert _default_membrane([koiter], None) == "regge"
    assert (default_degree([koiter]), default_degree([Helfrich(1.0)])) == (3, 2)
    with method_defaults("plain", degree=4):
        problem, _ = elastic.ring_problem(RING_SLENDERNESS, 16, 2)
        assert problem.operators == []
        assert _default_membrane([koiter], None) == "plain"
        assert default_degree([koiter]) == 4
    assert _default_membrane([koiter], None) == "regge"
