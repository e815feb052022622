"""Linear stability (fenics_active.stability): the pencil of a flow, eigenvalues against
formulas and exact pencils, the geometric stiffness, mode output and the CLI's refusals."""

import numpy as np
import pytest
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import stability
from fenics_active.validation.stability import Strip, _threshold
from fenics_active.validation.viscous import elastic_rate

L = 5 * np.pi


@pytest.fixture(scope="module")
def strip():
    """The S2 strip of stability-elastic (forms shared with flat-elastic-dispersion)."""
    return Strip("elastic", L, 80, 0.1)


def test_step_jacobian_is_affine_in_one_over_dt(strip):
    """J(Δt) = K + D/Δt exactly at Δx = 0: a third step size is predicted to round-off."""
    flow, dt = strip.flow, float(strip.flow.dt.value)
    K, D = stability.flow_pencil(flow)
    flow.dt.value = 4 * dt
    try:
        J = stability.tangent(flow.problem.solver)
    finally:
        flow.dt.value = dt
    predicted = K.copy()
    predicted.axpy(1 / (4 * dt), D)
    predicted.axpy(-1.0, J)
    assert predicted.norm() <= 1e-10 * J.norm()
    assert D.norm() / (4 * dt) > 1e-3 * J.norm()  # the check sees the friction


def test_growth_rates_follow_s2(strip):
    """The slowest modes of the strip against the formula, nearest the target first."""
    rates = strip.rates(6)
    assert sorted(rates) == [1, 2, 3, 4, 5, 6]
    for m, sigma in rates.items():
        q = strip.wavenumber(m)
        assert sigma == pytest.approx(elastic_rate(q, 0.1), rel=2e-2)
    spectrum = stability.growth_rates(strip.flow, n=5, target=-0.01)
    distance = np.abs(spectrum.values - (-0.01))
    assert np.all(np.diff(distance) >= 0)
    assert np.all(spectrum.residuals < 1e-8)
    assert "eigenvalues" in spectrum.line()


def test_threshold_formula_is_a_root():
    for q in (0.3, 2.0):
        assert abs(elastic_rate(q, _threshold(q))) < 1e-12 * abs(elastic_rate(q, 0.0))


def _diagonal(values):
    n = len(values)
    A = PETSc.Mat().createAIJ([n, n], nnz=1, comm=MPI.COMM_SELF)
    for i, v in enumerate(values):
        A.setValue(i, i, v)
    A.assemble()
    return A


def test_critical_factors_of_a_diagonal_pencil():
    """K₀ + λ K₁ singular at λ = −k₀/k₁: the nearest to the target come first."""
    K0, K1 = _diagonal([1.0, 2.0, 3.0, 4.0, 5.0]), _diagonal([-1.0, -1.0, -1.0, -1.0, -1.0])
    spectrum = stability.critical_factors(K0, K1, n=3, target=2.2)
    assert np.allclose(spectrum.values.real, [2.0, 3.0, 1.0])
    with pytest.raises(RuntimeError, match="converged"):
        stability.solve_pencil(_diagonal([1.0, 2.0]), _diagonal([1.0, 1.0]), 3, 0.0)


def test_resolution_of_a_diagonal_pencil_is_its_round_off():
    """A = diag(a), B = diag(b): λ = a/b, ψ = φ = e_i, so ρ = u (|a| + |λ||b|)/|b| = 2u|λ|
    exactly (`stability.solve_pencil`)."""
    A, B = _diagonal([1.0, -3.0, 8.0]), _diagonal([2.0, 1.0, 0.5])
    spectrum = stability.solve_pencil(A, B, 3, 0.1, resolution=True)
    u = np.finfo(float).eps / 2
    assert np.allclose(spectrum.values.real, [0.5, -3.0, 16.0])
    assert np.allclose(spectrum.resolution, 2 * u * np.abs(spectrum.values), rtol=1e-12)
    assert stability.solve_pencil(A, B, 3, 0.1).resolution is None


def test_the_strips_exact_zero_rate_lies_within_its_resolution(strip):
    """The free vertical translation of the S2 strip has σ = 0 exactly; computed, it is
    round-off of the stiff pencil's size, and within the resolution ρ that the spectrum
    states for it (ρ is the same for every slow mode: the bending rows of K dominate)."""
    spectrum = stability.growth_rates(strip.flow, n=4, target=-0.01, resolution=True)
    zero = int(np.argmin(np.abs(spectrum.values)))
    value, rho = abs(spectrum.values[zero]), spectrum.resolution[zero]
    assert 0 < value <= rho
    assert rho < 1e-6 * np.abs(spectrum.values).max()  # …and far below the modes' rates
    assert np.all(spectrum.resolution > 1e3 * np.finfo(float).eps * np.abs(spectrum.values))


def test_geometric_stiffness_of_a_uniform_tension(strip):
    """K_σ[w, w] = ζΔμ ∫ |∇w|² dS on the flat S2 strip at rest, whose only tension is the
    uniform active ζΔμ; a law without tension is refused."""
    import dolfinx

    from fenics_active.laws import HookeanShell
    from fenics_active.validation.viscous import ELASTIC

    problem = strip.flow.problem
    K = stability.geometric_stiffness(problem)
    w = dolfinx.fem.Function(problem.V)
    w.interpolate(lambda x: np.stack([0 * x[0], np.cos(x[0]), np.sin(2 * x[0]) * x[1]]))
    for bc in problem.bcs:  # K_σ has zero Dirichlet rows and columns
        bc.set(w.x.array, alpha=0.0)
    w.x.scatter_forward()
    y = w.x.petsc_vec.duplicate()
    K.mult(w.x.petsc_vec, y)
    tension = ELASTIC["zeta"] * 0.1
    form = dolfinx.fem.form(tension * ufl.inner(ufl.grad(w), ufl.grad(w)) * ufl.dx)
    exact = MPI.COMM_WORLD.allreduce(dolfinx.fem.assemble_scalar(form), op=MPI.SUM)
    assert exact > 0
    assert w.x.petsc_vec.dot(y) == pytest.approx(exact, rel=1e-10)
    with pytest.raises(ValueError, match="no tension"):
        stability.geometric_stiffness(problem, [HookeanShell(F1=0.05)])


def test_modes_are_written_scaled(strip, tmp_path):
    spectrum = stability.growth_rates(strip.flow, n=2, target=-0.01)
    V = strip.flow.problem.V
    f = stability.as_function(spectrum.vectors[1], V)
    assert V.mesh.comm.allreduce(np.abs(f.x.array).max(), op=MPI.MAX) == pytest.approx(1.0)
    path = MPI.COMM_WORLD.bcast(str(tmp_path / "modes.xdmf"))
    stability.write_modes(path, spectrum, V, count=2)
    if MPI.COMM_WORLD.rank == 0:
        import h5py

        with h5py.File(path.replace(".xdmf", ".h5")) as h5:
            assert sorted(h5["Function/mode"].keys()) == ["0", "1"]


def test_cli_refuses_an_unknown_scene(capsys):
    from fenics_active.cli import main

    assert main(["stability", "no-such-scene"]) == 2
    if MPI.COMM_WORLD.rank == 0:  # the CLI prints on rank 0
        assert "scene one of" in capsys.readouterr().out


def test_mode_picture(strip, tmp_path):
    spectrum = stability.growth_rates(strip.flow, n=2, target=-0.01)
    path = MPI.COMM_WORLD.bcast(tmp_path / "modes.png")
    written = stability.picture(path, spectrum, strip.flow.problem.V, count=2, what="σ")
    if MPI.COMM_WORLD.rank == 0:
        assert written == path and path.stat().st_size > 10_000
        assert sorted(p.name for p in tmp_path.iterdir()) == ["modes.png"]  # no frames left


def test_validate_skip_names_unknown_cases(capsys):
    from fenics_active.cli import main

    assert main(["validate", "--skip", "no-such-case"]) == 2
    if MPI.COMM_WORLD.rank == 0:
        assert "no-such-case" in capsys.readouterr().out
    assert main(["validate", "scordelis-lo", "no-such-case"]) == 2  # before any case runs
    if MPI.COMM_WORLD.rank == 0:
        out = capsys.readouterr().out
        assert out.startswith("fenics-active validate: unknown case(s) ['no-such-case']")
        assert "scordelis-lo (" not in out


def test_constrained_problems_are_refused():
    """A volume constraint's multiplier is not in the pencil: refused, not ignored (the
    sphere of test_constraints: its forms are cached)."""
    from fenics_active.boundary import Pinned
    from fenics_active.constraints import EnclosedVolume
    from fenics_active.laws import ActiveSurface, HookeanShell
    from fenics_active.problem import ShellProblem
    from geometries import closed

    surface = closed.sphere(1.0, h=0.6, order=2, comm=MPI.COMM_WORLD)
    laws = [HookeanShell.koiter(1.0, 0.3, 0.05), ActiveSurface(delta_mu=0.02, zeta=1.0)]
    pins = [Pinned((0, 0, 1.0)), Pinned((0, 0, -1.0), (0, 1)), Pinned((1.0, 0, 0), (1,))]
    problem = ShellProblem(
        surface, laws, pins, constraints=[EnclosedVolume()], degree=2, membrane="plain"
    )
    with pytest.raises(ValueError, match="constrained problems"):
        stability.tangent(problem.solver)


def test_a_growth_rate_solve_destroys_what_it_made(strip, monkeypatch):
    """K, D, the eigensolver with its shifted factorisation and the vectors not returned
    are destroyed on return (dropped, they waited in PETSc's garbage: 12 MB per call on
    this strip, measured); the returned modes live until `Spectrum.close`."""
    made = {}
    pencil, pairs = stability.flow_pencil, stability._eigenpairs

    def spy_pencil(flow):
        made["pencil"] = pencil(flow)
        return made["pencil"]

    def spy_pairs(eps, A, n, target):
        out = pairs(eps, A, n, target)
        made["eps"], made["vectors"] = eps, list(out[1])
        return out

    monkeypatch.setattr(stability, "flow_pencil", spy_pencil)
    monkeypatch.setattr(stability, "_eigenpairs", spy_pairs)
    spectrum = stability.growth_rates(strip.flow, n=2, target=-0.01, resolution=True)
    assert not any(made["pencil"]) and not made["eps"]
    assert len(made["vectors"]) >= 2
    alive = [v for v in made["vectors"] if v]
    assert [v.handle for v in alive] == [v.handle for v in spectrum.vectors]
    assert np.all(np.isfinite(spectrum.resolution))
    spectrum.close()
    assert not any(made["vectors"]) and spectrum.vectors == []
