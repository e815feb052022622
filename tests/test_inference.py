"""Activity from shapes (`fenics_active.inference`): the adjoint gradient of the reduced
misfit against central finite differences, the adjoint solve against finite differences of
the residual (Jᵀ consistency), ∂R/∂Δμ likewise, on one and two ranks."""

import numpy as np
import pytest

from fenics_active import inference

P_TRUE = np.array([0.5, 1.0, 5.0])  # amplitude, half-width, centre of the band
P_TEST = np.array([0.45, 1.15, 4.8])


@pytest.fixture(scope="module")
def sheet(comm):
    """A coarse folding sheet (the demo's forms), observed at P_TRUE without noise."""
    problem, delta_mu = inference.folding_sheet(nx=10, comm=comm, prefix="inference_test_")
    band = inference.BandProfile(edge=0.5)
    misfit = inference.NodalMisfit(problem, np.zeros(3 * problem.V.dofmap.index_map.size_local))
    inversion = inference.Inversion(problem, delta_mu, band, misfit)
    inversion.solve_state(P_TRUE)
    misfit.observed = inference.owned_positions(problem)
    return inversion


def _same_on_every_rank(comm, value):
    values = comm.allgather(np.asarray(value))
    assert all(np.array_equal(v, values[0]) for v in values)


def _central(f, p, k, h):
    e = np.zeros_like(p)
    e[k] = h
    return (f(p + e) - f(p - e)) / (2 * h)


def test_misfit_vanishes_at_the_observed_parameters(sheet):
    assert sheet.value(P_TRUE) < 1e-20
    assert np.allclose(sheet.gradient(P_TRUE), 0.0, atol=1e-10)


def test_adjoint_gradient_matches_central_differences(sheet, comm):
    gradient = sheet.gradient(P_TEST)
    _same_on_every_rank(comm, gradient)
    fd = np.array([_central(sheet.value, P_TEST, k, 1e-4) for k in range(3)])
    error = np.abs(fd - gradient) / np.abs(gradient)
    assert np.all(error <= 1e-5), (gradient, fd, error)


def test_coarse_field_gradient_matches_central_differences(sheet, comm):
    field = inference.HatField(knots=(2.0, 4.0, 6.0, 8.0))
    band = sheet.pattern
    sheet.pattern = field
    try:
        p = np.array([0.0, 0.3, 0.2, 0.0])
        gradient = sheet.gradient(p)
        _same_on_every_rank(comm, gradient)
        fd = np.array([_central(sheet.value, p, k, 1e-4) for k in range(4)])
        assert np.linalg.norm(fd - gradient) <= 1e-5 * np.linalg.norm(gradient)
    finally:
        sheet.pattern = band
        sheet.solve_state(P_TEST)


def _direction(problem, seed):
    """A random displacement direction, zero on the Dirichlet dofs (owned entries)."""
    z = inference.position_noise(problem.V, 1e-2, seed)
    for bc in problem.bcs:
        dofs, ghost_start = bc._cpp_object.dof_indices()
        z[dofs[:ghost_start]] = 0.0
    return z


def test_adjoint_solves_the_transposed_jacobian(sheet):
    """λ from Jᵀλ = w satisfies λ·(J z) = w·z, J z by fourth-order central differences of R
    (second order: its truncation error, 8e-5 at h = 1e-4, meets round-off, 1.3e-5 at 1e-6)."""
    problem = sheet.problem
    sheet.solve_state(P_TEST)
    w, z = _direction(problem, 1), _direction(problem, 2)
    n = len(z)
    lam = sheet.solve_adjoint(w).x.array[:n].copy()
    u0, h = problem.u.x.array.copy(), 1e-4

    def residual_at(step):
        problem.u.x.array[:n] = u0[:n] + step * z
        problem.u.x.scatter_forward()
        return inference.residual(problem)

    Jz = (8 * (residual_at(h) - residual_at(-h)) - residual_at(2 * h) + residual_at(-2 * h)) / (
        12 * h
    )
    problem.u.x.array[:] = u0
    comm = problem.mesh.comm
    lhs, rhs = (comm.allreduce(float(a @ b)) for a, b in ((lam, Jz), (w, z)))
    _same_on_every_rank(comm, [lhs, rhs])
    # measured 2.3e-7 (1 rank), 1.1e-7 (2); once 1.28e-6 on 2 ranks inside a whole make
    # test (stop 27; the same clone's next run 1.1e-7 again: the differences of R at h = 1e-4
    # are at their round-off)
    assert lhs == pytest.approx(rhs, rel=1e-5)


def test_sensitivity_matches_differences_of_the_residual(sheet):
    """λᵀ ∂R/∂Δμ q (the new form) against λ·(R(Δμ + h q) − R(Δμ − h q))/2h."""
    problem, dmu = sheet.problem, sheet.delta_mu
    sheet.solve_state(P_TEST)
    n = len(sheet.misfit.observed)
    lam = sheet.solve_adjoint(_direction(problem, 3)).x.array[:n].copy()
    q = np.sin(sheet.X[:, 0])  # owned and ghost nodes alike
    d0, h = dmu.x.array.copy(), 1e-6
    exact = sheet.sensitivity() @ q[: sheet.n_owned]

    def residual_at(step):
        dmu.x.array[:] = d0 + step * q
        return inference.residual(problem)

    fd = lam @ ((residual_at(h) - residual_at(-h)) / (2 * h))
    dmu.x.array[:] = d0
    comm = problem.mesh.comm
    exact, fd = comm.allreduce(float(exact)), comm.allreduce(float(fd))
    assert exact == pytest.approx(fd, rel=1e-6)


def test_noise_is_gaussian_and_reproducible(sheet, comm):
    V = sheet.problem.V
    a, b = (inference.position_noise(V, 0.1, seed=7) for _ in range(2))
    assert np.array_equal(a, b)
    count = comm.allreduce(a.size)
    std = np.sqrt(comm.allreduce(float(a @ a)) / count)
    assert std == pytest.approx(0.1, rel=0.15)


def test_band_jacobian_matches_differences():
    band = inference.BandProfile(edge=0.3)
    X = np.stack([np.linspace(0, 10, 41), np.zeros(41), np.zeros(41)], 1)
    J = band.jacobian(X, P_TEST)
    fd = np.stack([_central(lambda p: band.values(X, p), P_TEST, k, 1e-6) for k in range(3)], 1)
    assert np.allclose(J, fd, atol=1e-8)


def test_refusals(sheet):
    with pytest.raises(ValueError, match="edge"):
        inference.BandProfile(edge=0.0)


def test_lbfgsb_recovers_the_band_without_noise(sheet, comm):
    """The observed shape made by the same model (no noise): L-BFGS-B with the adjoint
    gradient, amplitude and width as logarithms, finds the parameters that made it."""
    sheet.costs = inference.Costs()
    bounds = [(0.05, 2.0), (0.3, 3.0), (1.5, 8.5)]
    result = inference.minimise(sheet, P_TEST, bounds, log=(0, 1), options={"maxiter": 40})
    _same_on_every_rank(comm, result.x)
    assert np.allclose(result.x, P_TRUE, rtol=1e-4), result
    assert sheet.costs.adjoint == len(sheet.costs.evaluations) == result.nfev


def test_sensitivities_match_differences_of_the_state(sheet, comm):
    """du/dp (for the standard errors) against central differences of the state."""
    S = sheet.sensitivities(P_TEST)
    n = S.shape[0]

    def state(p):
        sheet.solve_state(p)
        return sheet.problem.u.x.array[:n].copy()

    fd = np.stack([_central(state, P_TEST, k, 1e-5) for k in range(3)], 1)
    sheet.solve_state(P_TEST)
    error = comm.allreduce(float(np.sum((fd - S) ** 2))) / comm.allreduce(float(np.sum(S**2)))
    assert np.sqrt(error) <= 1e-6
