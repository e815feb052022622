"""Newton as it should be: relative convergence, a quadratic tail, options that do not leak
between problems, and a solve that did not move saying so."""

import numpy as np
import pytest
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import solvers
from fenics_active.boundary import Clamped
from fenics_active.laws import HookeanShell
from fenics_active.loads import FollowerPressure, LineForce, LineMoment
from fenics_active.problem import ShellProblem
from fenics_active.regge import ReggeMembrane
from fenics_active.validation import elastic
from geometries import flat


def _superlinear_finish(history):
    """One of the last three Newton iterations cut the residual by 1e3 or more: the
    quadratic tail (a linearly converging iteration cuts it by a fixed factor, 0.1–0.9
    here; the very last one may sit at the round-off floor, ~3e-9 on the roll-up)."""
    h = np.asarray(history[-4:])
    return len(h) >= 2 and np.min(h[1:] / h[:-1]) <= 1e-3


def test_rollup_on_24_cells_closes_the_circle_with_a_quadratic_tail(comm):
    """The 24-cell strip used to leave the plane at 81 % of the moment (one-way diagonals
    coupled the roll-up to twisting); on the mirror-symmetric mesh it rolls up to m = 1."""
    L, b, t, E = (elastic.ROLLUP[k] for k in ("L", "b", "t", "E"))
    M_max = 2 * np.pi * (E * t**3 / 12) / L
    # the standard Newton iteration: the mixed one (`regge`) converges in steps of 1/16 of
    # the C0-IP roll-up (6 iterations each) but grows from m ≈ 0.25 on in steps of 1/8
    # and 1/4, where it is abandoned for the standard one (96 iterations in 4 steps)
    problem = elastic._cantilever(
        L, b, t, E, 24, LineMoment(flat.RIGHT, -M_max), mixed_newton=False
    )
    # four load steps, as NGSolve's HHJ needs for the same roll-up (79 Newton iterations)
    control = solvers.StepControl(initial=0.25, maximum=0.25, predictor=False)
    history = problem.continuation(control=control).run([1.0])
    assert len(history) == 4  # no cut-back
    assert solvers.total_iterations(history) <= 90  # measured 84
    assert history[-1].parameter == pytest.approx(1.0)
    assert all(_superlinear_finish(h.report.history) for h in history)
    tip = problem.evaluate((L, b / 2, 0.0))
    # 24 P2 cells: 3.8e-2 L from the closed circle (96 cells: 6.6e-4 L, validation)
    assert np.abs(tip - elastic.rollup_exact(1.0)).max() / L < 5e-2
    assert abs(tip[1]) < 1e-8 * L  # it stayed in its plane


def test_mixed_newton_reaches_the_same_end_shear_in_fewer_iterations():
    """N1 on 16 P2 cells with the Regge membrane: the mixed Newton iteration (`regge`) takes
    17 SNES iterations in the same three steps where the standard one takes 31, to the same
    tip (measured 1e-14 apart): the residual, and so the solution, is the same."""
    (ux, uz), mixed = elastic.end_shear_tip(16)
    (ux0, uz0), standard = elastic.end_shear_tip(16, mixed_newton=False)
    assert mixed.iterations <= 20 and standard.iterations >= 28
    assert abs(ux - ux0) < 1e-10 and abs(uz - uz0) < 1e-10


def test_user_options_reach_the_solver_and_the_command_line_wins(monkeypatch):
    """PETSC_OPTIONS and the command line's -PREFIX options override a solver's own (the
    prefix is cleared first, which once dropped PETSC_OPTIONS: it was silently ignored)."""
    from fenics_active.solvers.options import apply_options

    monkeypatch.setenv("PETSC_OPTIONS", "-envtest_snes_max_it 7 -envtest_snes_rtol -1 -x 1")
    monkeypatch.setattr("sys.argv", ["demo.py", "-envtest_snes_rtol", "1e-6", "-envtest_a"])
    apply_options("envtest_", {"snes_max_it": 25, "snes_rtol": 1e-9})
    db = PETSc.Options()
    assert db.getInt("envtest_snes_max_it") == 7
    assert db.getReal("envtest_snes_rtol") == 1e-6  # the command line after the environment
    assert db.hasName("envtest_a") and not db.hasName("x")


def test_explicit_options_do_not_leak_into_the_next_problem(comm):
    surface = flat.rectangle(2.0, 1.0, 2, 1, comm=comm)
    law = [HookeanShell.koiter(1.0, 0.0, 0.1)]
    load = [LineForce(flat.RIGHT, (0.0, 0.0, 1e-3))]
    extra = {"snes_type": "ksponly", "snes_linesearch_type": "bt"}
    p2 = {"degree": 2, "membrane": "plain", "prefix": "leak_"}
    linear = ShellProblem(surface, law, [Clamped(flat.LEFT)], load, options=extra, **p2)
    assert linear.solver.snes.getType() == "ksponly"
    nonlinear = ShellProblem(surface, law, [Clamped(flat.LEFT)], load, **p2)
    assert nonlinear.solver.snes.getType() == "newtonls"
    db = PETSc.Options()
    assert db.getString("leak_snes_linesearch_type") == "basic"  # not the earlier bt
    assert nonlinear.solver.snes.getTolerances()[1] < 1e-300  # no absolute test


def test_a_solve_that_does_not_move_says_so(comm):
    """Also the default method of an elastic shell: P3 with the Regge membrane."""
    surface = flat.rectangle(2.0, 1.0, 2, 1, comm=comm)
    problem = ShellProblem(
        surface,
        [HookeanShell.koiter(1.0, 0.0, 0.1)],
        [Clamped(flat.LEFT)],
        [LineForce(flat.RIGHT, (0.0, 0.0, 1e-3))],
    )
    assert problem.V.ufl_element().degree == 3
    assert isinstance(problem.operators[0], ReggeMembrane)
    problem.set_load_factor(0.0)  # u = 0 is the exact solution
    report = problem.solve()
    assert report.converged and not report.moved
    assert "did not move" in report.line() and not report.linear
    problem.set_load_factor(1.0)
    report = problem.solve()
    assert report.converged and report.moved and report.iterations >= 1


def test_an_abandoned_mixed_attempt_is_retried_and_counted(comm):
    """One step to a load whose linear response is 16 plate lengths: the mixed Newton
    iterate of the Regge membrane explodes (4.6e2 → 1.4e13), the attempt is abandoned after
    its second iteration, and the standard iteration from the same state finds the standard
    iteration's solution; the report counts and names both attempts."""
    solutions, reports = [], []
    for mixed in (True, False):
        problem = ShellProblem(
            flat.rectangle(2.0, 1.0, 2, 1, comm=comm),
            [HookeanShell.koiter(1.0, 0.0, 0.1)],
            [Clamped(flat.LEFT)],
            [LineForce(flat.RIGHT, (0.0, 0.0, 1e-3))],
            mixed_newton=mixed,
        )
        problem.set_load_factor(1.0)
        reports.append(problem.solve())
        solutions.append(problem.evaluate((2.0, 0.5, 0.0)))
    mixed, standard = reports
    assert mixed.converged and standard.converged and standard.abandoned == 0
    assert mixed.abandoned == 2 and mixed.iterations == standard.iterations + 2
    assert "abandoned attempt" in mixed.line()
    assert np.abs(solutions[0] - solutions[1]).max() < 1e-10


def test_a_serial_jacobian_is_assembled_into_dolfinx_csr_to_every_bit(comm):
    """On one rank the Jacobian's values live in a DOLFINx CSR matrix (`compat.
    shared_matrix`, faster to add into than PETSc's AIJ): at a deformed state, with the
    Regge membrane operator added and the Dirichlet rows, it is DOLFINx's own PETSc matrix
    to every bit; an entry outside the pattern is refused, not moved to arrays of its own.
    On two ranks (BAIJ, LU) the same to round-off."""
    from fenics_active import compat

    problem = ShellProblem(
        flat.rectangle(2.0, 1.0, 2, 1, comm=comm),
        [HookeanShell.koiter(1.0, 0.0, 0.1)],
        [Clamped(flat.LEFT)],
        [LineForce(flat.RIGHT, (0.0, 0.0, 1e-3))],
    )
    s = problem.solver
    assert s.operators  # the Regge membrane adds its K_T by blocks
    x = problem.u.x.array
    x[:] = 0.05 * np.sin(np.arange(x.size))
    s._assemble_jacobian(s.A)
    reference = compat.create_matrix(s.J, None)  # DOLFINx's AIJ, as before stop 37
    s._assemble_jacobian(reference)
    assert (s.A.getAttr("fenics_active_csr") is not None) == (comm.size == 1)
    difference = s.A.copy()
    difference.axpy(-1.0, reference)
    # on more ranks BAIJ and AIJ sum the ghost rows' contributions in orders of their own
    tolerance = 0.0 if comm.size == 1 else 1e-14
    assert difference.norm() <= tolerance * reference.norm() and reference.norm() > 0.0
    if comm.size == 1:
        indptr, indices, _ = s.A.getValuesCSR()
        row = int(np.argmin(np.diff(indptr)))  # a row with columns outside the pattern
        col = int(
            np.setdiff1d(np.arange(s.A.getSize()[1]), indices[indptr[row] : indptr[row + 1]])[0]
        )
        with pytest.raises(PETSc.Error):
            s.A.setValue(row, col, 1.0, addv=PETSc.InsertMode.ADD_VALUES)


def test_thin_ring_is_solved_not_stopped_at_zero(comm):
    """R/t = 1e4 with a load ∝ t³: |R_0| ~ 1e-19 lies far below the old absolute tolerance
    1e-12, which stopped SNES at u = 0. Judged relatively, Newton solves it. The answer is
    not the reference: P2 C0-IP membrane-locks at this slenderness (w = 0.17 of the exact
    crown deflection on 16 cells; benchmarks/results/locking.csv), shown here too."""
    w, exact, report = elastic.pinched_ring(1e4, 16, membrane="plain")
    assert report.history[0] < 1e-12
    assert report.converged and report.moved
    # the round-off floor of the membrane terms (~1e-20 here) lies at 2e-2 |R_0|: Newton
    # stops on its relative step (stol), after the quadratic drop 6e-18 -> 8e-21
    assert report.residual < 0.05 * report.history[0]
    assert 0.1 < w / exact < 0.3  # locked: a locking-free method must move this to 1


def test_thin_ring_deflects_to_the_reference_with_quartic_elements(comm):
    """The same R/t = 1e4 ring with P4 cells, which do not lock: Newton, judged relatively,
    reaches the exact crown deflection (measured 7.4e-6 off)."""
    w, exact, report = elastic.pinched_ring(1e4, 8, degree=4, membrane="plain")
    assert report.history[0] < 1e-12 and report.converged and report.moved
    assert abs(w - exact) / exact < 1e-4


def test_thick_ring_matches_the_exact_crown_deflection(comm):
    w, exact, _ = elastic.pinched_ring(10, 16, membrane="plain")
    assert abs(w - exact) / exact < 5e-3  # measured 4.5e-3 (P2, 16 cells)


def test_a_small_step_counts_only_where_the_residual_has_not_grown(comm):
    """SNES types that compute no step (NGMRES) pass step = 0: that once read as converged
    at |R| = 2000 |R_0|. A zero step, or a small step with a grown residual, is not
    convergence; a small step with a smaller residual is (the thin ring's floor, above)."""
    solver = elastic.ring_problem(1e4, 16, 2, membrane="plain")[0].solver
    reason = PETSc.SNES.ConvergedReason
    snes = solver.snes
    assert solver._converged(snes, 0, (1.0, 0.0, 1.0)) == reason.CONVERGED_ITERATING
    assert solver._converged(snes, 3, (1.0, 0.0, 2000.0)) == reason.CONVERGED_ITERATING
    assert solver._converged(snes, 3, (1.0, 1e-12, 2000.0)) == reason.CONVERGED_ITERATING
    assert solver._converged(snes, 3, (1.0, 1e-12, 0.5)) == reason.CONVERGED_SNORM_RELATIVE


def test_a_small_step_of_an_accelerated_iteration_is_not_convergence(comm):
    """Anderson over Newton once "converged" the roll-up on a small step at |R| = 0.12 |R_0|:
    only Newton's own small steps (newtonls, newtontr) count."""
    solver = elastic.ring_problem(1e4, 16, 2, membrane="plain")[0].solver
    reason = PETSc.SNES.ConvergedReason
    snes = solver.snes
    snes.setType("anderson")
    try:
        assert solver._converged(snes, 0, (1.0, 0.0, 1.0)) == reason.CONVERGED_ITERATING
        assert solver._converged(snes, 3, (1.0, 1e-12, 0.12)) == reason.CONVERGED_ITERATING
    finally:
        snes.setType("newtonls")
    assert solver._converged(snes, 3, (1.0, 1e-12, 0.12)) == reason.CONVERGED_SNORM_RELATIVE


@pytest.mark.parametrize("degree", [1, 0, 2.5])
def test_displacement_degree_below_two_is_refused(degree):
    surface = flat.rectangle(1.0, 1.0, 1, 1)
    with pytest.raises(ValueError, match="degree must be an integer >= 2"):
        ShellProblem(surface, [HookeanShell.koiter(1.0, 0.3, 0.1)], degree=degree)


def test_newton_step_is_the_first_snes_iterate_and_leaves_u_alone(comm):
    """`NewtonSolver.newton_step` before any solve (it assembles the Jacobian) gives the
    iterate that one SNES iteration reaches, and leaves u where it was."""
    L, b, t, E = (elastic.ROLLUP[k] for k in ("L", "b", "t", "E"))
    M_max = 2 * np.pi * (E * t**3 / 12) / L
    problem = elastic._cantilever(L, b, t, E, 8, LineMoment(flat.RIGHT, -M_max / 8))
    problem.set_load_factor(1.0)
    solver = problem.solver
    start = solver.save()
    step = solver.newton_step()
    assert np.array_equal(solver.save(), start)
    assert np.abs(step - start).max() > 1e-3 * L  # it moved
    solver.snes.setTolerances(max_it=1)
    solver.solve()
    assert np.abs(solver.save() - step).max() < 1e-10 * np.abs(step - start).max()


def test_tangent_predictor_cuts_the_rollups_iterations_and_ends_at_the_same_tips(comm):
    """The C0-IP roll-up on 48 cells: 73 SNES iterations with the tangent predictor (steps
    1/8, 1/8, 1/4, 1/4, 1/4) against 96 in 4 equal steps with none, to the same tips."""
    tips, stats = elastic.rollup_tips(48, tangent=True)
    plain, plain_stats = elastic.rollup_tips(48)
    assert stats.iterations <= 76 and plain_stats.iterations >= 90
    for m, u in tips.items():
        assert np.abs(u - plain[m]).max() < 1e-9 * elastic.ROLLUP["L"]


def test_an_unknown_predictor_is_refused():
    with pytest.raises(ValueError, match="unknown predictor 'Tangent'"):
        solvers.StepControl(predictor="Tangent")


def test_symmetric_jacobians_may_be_factorised_by_ldlt_and_give_the_same_answer(comm):
    """A quasi-static Koiter shell under dead loads and line moments has the Hessian of an
    energy for its Jacobian (`ShellProblem.symmetric_jacobian`): measured on the rolled
    24-cell strip (P2, Regge membrane, m = 1/2) symmetric to 2.1e-16 of its norm; factorised
    by MUMPS' LDLᵀ (``pc_type cholesky``, asked for) and by LU it gives the same
    displacements (8.5e-14 apart). An active law (no energy) is not symmetric."""
    from fenics_active.laws import ActiveSurface

    L, b, t, E = (elastic.ROLLUP[k] for k in ("L", "b", "t", "E"))
    M_max = 2 * np.pi * (E * t**3 / 12) / L
    runs = {}
    for pc in ("cholesky", "lu"):
        options = {"pc_type": pc}
        problem = elastic._cantilever(
            L, b, t, E, 24, LineMoment(flat.RIGHT, -M_max), options=options
        )
        assert problem.symmetric_jacobian()
        problem.set_load_factor(0.25)
        assert problem.solve().converged
        assert problem.solver.snes.getKSP().getPC().getType() == pc
        runs[pc] = problem.u.x.array.copy()
    A = problem.solver.A
    problem.solver._assemble_jacobian(A)
    asymmetry = A.copy()
    asymmetry.transpose()
    asymmetry.axpy(-1.0, A)
    assert asymmetry.norm() <= 1e-12 * A.norm()
    gap = comm.allreduce(np.abs(runs["cholesky"] - runs["lu"]).max(), op=MPI.MAX)
    assert gap <= 1e-12 * comm.allreduce(np.abs(runs["lu"]).max(), op=MPI.MAX)
    active = ShellProblem(
        flat.rectangle(4.0, 1.0, 8, 2, comm=comm),
        [HookeanShell.koiter(1e3, 0.3, 0.1), ActiveSurface(0.0, zeta_c=1.0)],
        [Clamped(flat.LEFT)],
        degree=2,
        membrane="plain",
    )  # the forms of tests/test_io.py
    assert not active.symmetric_jacobian()


def _p2_cylinder(scene, linear, options=None):
    """The pinched cylinder's Koiter shell by P2 C0-IP (Regge membrane, quadrature degree 4),
    one step (SNES ksponly) with ``options``."""
    c = elastic.PINCHED_CYLINDER
    return ShellProblem(
        scene.surface,
        [HookeanShell.koiter(c["E"], c["nu"], c["t"])],
        scene.boundary,
        scene.loads,
        degree=2,
        quadrature_degree=4,
        options={**elastic.LINEAR, **(options or {})},
        linear=linear,
    )


def test_the_linear_response_has_the_jacobian_at_rest_from_a_smaller_kernel(comm):
    """``linear=True`` (`ShellProblem._tangent_at_rest`): one Newton step from u = 0 with J₀,
    built without the terms that vanish at a stress-free reference. On the curved pinched
    cylinder (P2, Regge, second-order geometry: C0 and θ0 nonzero, symmetry and diaphragm
    edges) J₀ is the Jacobian at u = 0 to round-off (measured: bit for bit, P3 too, until
    `compat`'s summed contraction sums the two kernels' products in their own orders: 2.7e-23
    of the norm at P2) and
    the step gives the same deflection. Measured on P3 16 × 16: 483 against 729 µs per
    cell, the solve 0.45 against 0.56 s. Refused where the reference is not stress-free or
    a load has a stiffness."""
    c = elastic.PINCHED_CYLINDER
    runs = {}
    for linear in (False, True):
        scene = elastic.cylinder_scene(4)
        problem = _p2_cylinder(scene, linear=linear)
        problem.solver._assemble_jacobian(problem.solver.A)
        runs[linear] = problem, problem.solver.A.copy()
    (nonlinear, J), (linear, J0) = runs[False], runs[True]
    J0.axpy(-1.0, J)
    assert J0.norm() <= 1e-13 * J.norm()
    w, reports = [], []
    for problem in (nonlinear, linear):
        problem.set_load_factor(1.0)
        reports.append(problem.solve())
        assert reports[-1].converged
        w.append(problem.evaluate(scene.probe)[2])
    assert abs(w[1] - w[0]) <= 1e-12 * abs(w[0])
    assert reports[1].iterations == 1
    for report, problem in zip(reports, (nonlinear, linear), strict=True):
        # both ksponly: the line says |R| is not the linear solve's error
        assert report.linear and report.line().startswith("linear response: one step")
        # |R| is the nonlinear residual at the solution (SNES' own norm was 0 before stop 36)
        assert report.residual == pytest.approx(problem.solver.residual_norm(), rel=1e-12)
        assert report.residual > 1e-6 * report.history[0]
        assert report.tail().startswith("|R_k|: ") and "|R_k+1|" not in report.tail()
    with pytest.raises(ValueError, match="stress-free reference"):
        ShellProblem(
            scene.surface, [HookeanShell.koiter(c["E"], c["nu"], c["t"])], scene.boundary,
            [FollowerPressure(1.0)], degree=2, linear=True,
        )  # fmt: skip


def _global_dense(A):
    """The whole of a (small) distributed PETSc matrix on every rank."""
    lo, hi = A.getOwnershipRange()
    rows = A.getValues(range(lo, hi), range(A.getSize()[1]))
    return np.vstack(A.getComm().tompi4py().allgather(rows))


def test_the_at_rest_energys_own_rule_adds_no_zero_energy_mode(comm):
    """Quadrature degree 2k − 2 (the work-precision benchmark's "c0ip-reduced") integrates
    the at-rest energy of P3 exactly on flat affine cells: the membrane strain has degree
    k − 1, and its square 2k − 2. On the free curved cylinder patch (second-order geometry,
    no conditions) J₀ keeps the six rigid motions as its only zero-energy modes, with the
    seventh eigenvalue 8e-7 of the largest (8.1e-7 measured; degree 2k: 4.6e-7 on 3 × 3
    cells). One degree fewer under-integrates: degree 3 gives the pinched cylinder 4.6 %
    error on 16 × 16 cells against 0.50 % (benchmarks/work_precision.py, FENICS_METHODS)."""
    c = elastic.PINCHED_CYLINDER
    surface = elastic.cylinder_sector(
        c["R"], c["L"] / 2, (0.0, np.pi / 2), 2, 2, order=2, comm=comm
    )
    problem = ShellProblem(
        surface, [HookeanShell.koiter(c["E"], c["nu"], c["t"])], [], degree=3,
        quadrature_degree=4, membrane="plain", options=elastic.LINEAR, linear=True,
    )  # fmt: skip
    A = problem.solver.A
    problem.solver._assemble_jacobian(A)
    K = _global_dense(A)
    eigenvalues = np.linalg.eigvalsh(0.5 * (K + K.T)) / np.abs(K).max()
    scale = eigenvalues.max()
    assert np.sum(np.abs(eigenvalues) <= 1e-10 * scale) == 6
    assert eigenvalues[6] >= 1e-7 * scale


def test_a_failed_factorisation_is_retried_by_lu_and_not_by_smaller_steps(comm, capfd):
    """MUMPS failing to factorise the Jacobian (here forced: LDLᵀ under a 1 MB memory cap on
    the P2 cylinder's 12² cells, INFOG(1) = −19) is a fact about the matrix, which a smaller
    load step would not change: the solver factorises again by
    `newton.ROBUST_FACTORISATION` (LU, more workspace, no cap), says so, keeps it for later
    solves, and gives LDLᵀ's answer. (Seen once without forcing: the HHJ pinched cylinder on
    2 ranks, whose continuation then halved its step to 1e-4 and failed.)"""
    from fenics_active.solvers import newton

    w = {}
    capped = {"mat_mumps_icntl_23": 1}
    for name, options in (("ldlt", {}), ("capped", capped)):  # linear=True: LDLᵀ by default
        scene = elastic.cylinder_scene(12)  # 1,875 dofs: over 1 MB on 2 ranks too
        problem = _p2_cylinder(scene, linear=True, options=options)
        problem.set_load_factor(1.0)
        assert problem.solver.snes.getKSP().getPC().getType() == "cholesky"
        report = problem.solve()
        assert report.converged and report.iterations == 1
        w[name] = problem.evaluate(scene.probe)[2]
    said = capfd.readouterr().out
    if comm.rank == 0:
        assert "MUMPS could not factorise the Jacobian (cholesky: INFOG(1) = -19" in said
    pc = problem.solver.snes.getKSP().getPC()
    assert pc.getType() == newton.ROBUST_FACTORISATION["pc_type"]
    assert abs(w["capped"] - w["ldlt"]) <= 1e-12 * abs(w["ldlt"])
    problem.set_load_factor(0.5)  # a later solve keeps the robust factorisation, silently
    assert problem.solve().converged
    assert "MUMPS" not in capfd.readouterr().out


def test_a_dropped_problem_frees_its_factorisation(comm):
    """A process that builds problem after problem (a sweep) must not keep each one's MUMPS
    factor. Two causes kept it (measured: +45 MB per 12,675-dof problem, a 1-rank sweep
    killed at 24 GB): the SNES held its solver's bound methods in a dict owned by the C
    object, a cycle Python's collector cannot see (`solvers.newton.weakly`), and petsc4py
    ≥ 3.18 puts a dropped object into PETSc's garbage instead of destroying it. Now a
    solver on one rank destroys its objects when it is dropped; on more ranks the next
    solver or solve on the same mesh empties the garbage (`release_garbage`); ``with`` (or
    `close`) destroys at once, also where the next problem is on a new mesh."""
    scene = elastic.cylinder_scene(12)

    def factor(problem):
        problem.set_load_factor(1.0)
        assert problem.solve().converged
        return problem.solver.snes.getKSP().getPC().getFactorMatrix()

    problem = _p2_cylinder(scene, linear=True)
    F = factor(problem)
    assert F.getRefCount() == 2  # the PC's and ours
    del problem  # no cycle is left: freed by its reference count, without gc
    if comm.size == 1:
        assert F.getRefCount() == 1
    with _p2_cylinder(scene, linear=True) as again:
        assert F.getRefCount() == 1  # the dropped problem's PC is gone
        G = factor(again)
        assert G.getRefCount() == 2
    assert G.getRefCount() == 1


def test_a_callback_that_outlives_its_solver_says_so():
    """`solvers.weakly`: a PETSc callback holds its solver weakly (the cycle it made kept
    every dropped problem alive); called after the solver is gone it says what happened
    instead of failing on None."""

    class Holder:
        def residual(self, snes, x, b):
            return "called"

    holder = Holder()
    callback = solvers.weakly(holder.residual)
    assert callback(None, None, None) == "called"
    del holder
    with pytest.raises(RuntimeError, match="outlived its solver"):
        callback(None, None, None)


def test_a_failed_report_explains_a_stall_and_only_a_stall():
    """`SolveReport.stall`: a failure still making progress gets no explanation; a stall
    above the round-off bound is named with its range and the tolerance, not blamed on the
    round-off; one within the bound is (the solver's side: test_hhj_shell)."""
    base = dict(converged=False, iterations=8, residual=1.0, wall_s=0.1, dofs=9, ranks=1)
    base |= dict(reason=-5, target=1e-9, floor=1e-14)
    progressing = (1.0, 0.5, 0.2, 0.1, 0.05, 0.03, 0.02, 0.01)
    assert solvers.SolveReport(**base, history=progressing).stall() == ""
    stalled = (1.0, 0.5, 0.2, 0.3, 0.25, 0.2, 0.3, 0.22)
    text = solvers.SolveReport(**base, history=stalled).stall()
    assert "stalled in [2.0e-01, 3.0e-01]" in text and "1.0e-09" in text
    assert "round-off" not in text
    at_floor = tuple(h * 1e-14 for h in stalled)
    assert "round-off" in solvers.SolveReport(**base, history=at_floor).stall()
    converged = {**base, "converged": True}
    assert solvers.SolveReport(**converged, history=stalled).stall() == ""
