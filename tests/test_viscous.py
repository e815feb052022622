"""Viscous surfaces: admissibility, entropy production, Helfrich stresses from the energy,
flow Jacobians after the mesh has moved, growth rates (coarse S1/S2), rank independence."""

import dolfinx
import numpy as np
import pytest
import ufl
from mpi4py import MPI
from petsc4py import PETSc
from test_variations import _jacobian_check, _random_field
from ufl.algorithms.analysis import extract_constants

from fenics_active import entropy, meshes
from fenics_active.dynamics import Flow
from fenics_active.forms import internal_work_density
from fenics_active.kinematics import ShellState
from fenics_active.laws import ActiveSurface, Helfrich, ViscousSurface
from fenics_active.laws.base import CoefficientError
from fenics_active.validation import viscous
from geometries import flat, sphere


@pytest.mark.parametrize(
    "coefficients, message",
    [
        ({"eta": -1.0}, "eta = -1.0 < 0"),
        ({"eta_c": -0.1}, "eta_c = -0.1 < 0"),
        ({"lam": -2.0}, "lam = -2.0 < 0"),
        ({"eta_b": -1.0, "eta_cb": 1.0}, "eta_b = -1.0 < 0"),
        ({"eta": 1.0, "eta_c": 1.0, "eta_bar": 1.0}, "eta eta_c > eta_bar"),
        ({"eta_b": 1.0, "eta_cb": 0.5, "eta_bar_b": 0.8}, "eta_b eta_cb > eta_bar_b"),
        ({"eta": float("nan")}, "not finite"),
    ],
)
def test_inadmissible_viscosities_are_refused(coefficients, message):
    with pytest.raises(CoefficientError, match=message):
        ViscousSurface(**coefficients)


def test_non_positive_time_step_is_refused(comm):
    surface = flat.rectangle(1.0, 1.0, 2, 2, comm=comm)
    for dt in (0.0, -1e-3, float("nan")):
        with pytest.raises(ValueError, match="time step must be a positive number"):
            Flow(surface, [ViscousSurface(eta=1.0)], dt)


def _curved_state(comm, dt=0.1):
    mesh = sphere(radius=1.0, h=0.5, order=2, comm=comm).mesh
    V = meshes.vector_space(mesh, 2)
    u = _random_field(V, 5, 0.02)
    return ShellState(mesh, u, dt=dolfinx.fem.Constant(mesh, dt)), V


def _pointwise(expr, mesh):
    """expr at the quadrature-like points of a DG2 space (min over all ranks)."""
    Q = dolfinx.fem.functionspace(mesh, ("DG", 2))
    f = dolfinx.fem.Function(Q)
    f.interpolate(dolfinx.fem.Expression(expr, Q.element.interpolation_points()))
    return f.x.array


def test_entropy_production_is_non_negative_and_active_terms_do_not_dissipate(comm):
    """Dissipative viscosities of every class (η_C with η η_c > η̄² + η_C²) produce Tπ ≥ 0,
    the odd ones none at all, and active terms of every class (with the fuel's r and j)
    none: each pointwise, on a curved state with random rates."""
    state, _ = _curved_state(comm)
    mesh = state.mesh
    names = ("eta", "eta_b", "eta_bar", "eta_bar_b", "eta_c", "eta_cb", "lam", "eta_C")
    const = {k: dolfinx.fem.Constant(mesh, 1.0) for k in names}
    for k in ("eta_bar", "eta_bar_b", "eta_C"):
        const[k].value = 0.5  # admissible when built
    odd = {k: dolfinx.fem.Constant(mesh, 1.0) for k in ("eta_PC", "eta_cPC", "lam_PC")}
    viscous_law = ViscousSurface(**const, **odd)
    Q = dolfinx.fem.functionspace(mesh, ("Lagrange", 2))
    dmu = dolfinx.fem.Function(Q)
    dmu.interpolate(lambda x: 1.0 + 0.5 * np.sin(2 * x[0]) * x[1] + x[2] ** 2)
    chiral = ("zeta_C", "zeta_PC", "chi", "chi_C", "chi_PC")
    active = ActiveSurface(
        dmu, **{k: dolfinx.fem.Constant(mesh, 1.0) for k in (*viscous.ACTIVE, *chiral)}
    )
    assert viscous_law.symmetry == active.symmetry == "UD+C"
    dissipation = entropy.production(state, [viscous_law, Helfrich(gamma=1.0, kappa=0.5)])
    total = sum(dissipation.values())
    odd_only = sum(entropy.production(state, [ViscousSurface(**odd)]).values())
    reactive = sum(entropy.production(state, [active]).values())
    scale = sum(abs(t) for t in entropy.production(state, [active]).values())
    assert set(entropy.production(state, [active])) == {
        "tension",
        "moment",
        "normal_torque",
        "diffusion",
        "reaction",
    }
    rng = np.random.default_rng(11)
    for _ in range(4):
        eta, eta_c, eta_b, eta_cb = rng.uniform(0.1, 2.0, 4)
        radius, phase = 0.99 * np.sqrt(eta * eta_c) * rng.uniform(), rng.uniform(0, 2 * np.pi)
        values = dict(
            eta=eta,
            eta_c=eta_c,
            eta_b=eta_b,
            eta_cb=eta_cb,
            eta_bar=radius * np.cos(phase),
            eta_C=radius * np.sin(phase),
            eta_bar_b=0.99 * np.sqrt(eta_b * eta_cb) * rng.uniform(-1, 1),
            lam=rng.uniform(0.1, 2.0),
        )
        for k, v in values.items():
            const[k].value = v
        for c in odd.values():
            c.value = rng.uniform(-2.0, 2.0)
        produced = _pointwise(total, mesh)
        assert comm.allreduce(produced.min(), op=MPI.MIN) >= -1e-12
        assert comm.allreduce(produced.max(), op=MPI.MAX) > 1e-6
        largest = comm.allreduce(produced.max(), op=MPI.MAX)
        assert (
            comm.allreduce(np.abs(_pointwise(odd_only, mesh)).max(), op=MPI.MAX) < 1e-12 * largest
        )
        big = comm.allreduce(_pointwise(scale, mesh).max(), op=MPI.MAX)
        small = comm.allreduce(np.abs(_pointwise(reactive, mesh)).max(), op=MPI.MAX)
        assert big > 1e-3 and small < 1e-12 * big


def test_the_paper_fuel_flux_would_produce_entropy_of_either_sign(comm):
    """The slip mended in `laws.active`: with the paper's j^i ∋ + χ ε^{ij} ω_j the χ terms'
    entropy is −2χ ∂_iΔμ ε^{ij} ω_j (here: m_n's power doubled), not zero."""
    state, _ = _curved_state(comm)
    mesh = state.mesh
    Q = dolfinx.fem.functionspace(mesh, ("Lagrange", 2))
    dmu = dolfinx.fem.Function(Q)
    dmu.interpolate(lambda x: x[0] + x[1] * x[2])
    law = ActiveSurface(dmu, chi=1.0)
    _, _, omega = state.rates()
    g_inv = state.cur.g_inv
    paper_j = g_inv * state.cur.epsilon * g_inv * omega
    power = ufl.dot(law.stresses(state).normal_torque, omega)
    paper = power - ufl.dot(law.fuel_gradient(state), paper_j)
    largest = comm.allreduce(np.abs(_pointwise(power, mesh)).max(), op=MPI.MAX)
    excess = comm.allreduce(np.abs(_pointwise(paper - 2 * power, mesh)).max(), op=MPI.MAX)
    assert largest > 1e-3 and excess < 1e-12 * largest


def test_helfrich_stresses_are_the_derivative_of_the_energy(comm):
    state, V = _curved_state(comm)
    law = Helfrich(gamma=0.7, kappa=0.3, kappa_g=-0.2, C0=0.4)
    v = ufl.TestFunction(V)
    dx = ufl.dx(domain=state.mesh, metadata={"quadrature_degree": 4})
    residual = internal_work_density(state, law.stresses(state), v) * state.cur.area_ratio * dx
    energy = law.energy_density(state) * state.cur.area_ratio * dx
    a = dolfinx.fem.petsc.assemble_vector(dolfinx.fem.form(residual))
    b = dolfinx.fem.petsc.assemble_vector(dolfinx.fem.form(ufl.derivative(energy, state.u, v)))
    for vec in (a, b):
        vec.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
    assert (a - b).norm() <= 1e-10 * b.norm()


@pytest.mark.parametrize("kind", ["fluid", "elastic"])
def test_flow_jacobian_after_the_mesh_has_moved(comm, kind):
    run = viscous.ModeRun(kind, 2.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=comm)
    for _ in range(3):
        run.flow.step()
    assert run.flow.steps == 3 and np.abs(run.flow.u.x.array).max() > 0
    assert _jacobian_check(run.flow.problem) < 1e-6


@pytest.mark.parametrize(
    "case, count",
    [
        ("flat-fluid-dispersion", 11),
        ("flat-elastic-dispersion", 11),
        ("cortex-ring", 6),
        ("helfrich-bending", 2),
    ],
)
def test_viscous_cases_coarse(case, count):
    from fenics_active.validation import load_cases

    records = load_cases()[case]("coarse")
    failed = [(r.quantity, r.value, r.reference, r.relative_error) for r in records if not r.passed]
    assert len(records) == count and not failed


def test_growth_rate_is_independent_of_rank_count(comm):
    def rate(c):
        return viscous.ModeRun("fluid", 2.0, 8, 0.01, dmu=0.5, comm=c).rate(0.5)[0]

    here = rate(comm)
    serial = comm.bcast(rate(MPI.COMM_SELF) if comm.rank == 0 else None, root=0)
    assert abs(here - serial) <= 1e-9 * abs(serial)


def test_flow_restarts_from_a_checkpoint(comm, tmp_path):
    path = comm.bcast(str(tmp_path / "ckpt" / "flow"), root=0)
    straight = viscous.ModeRun("fluid", 2.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=comm)
    for _ in range(4):
        straight.flow.step()
    split = viscous.ModeRun("fluid", 2.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=comm)
    for _ in range(2):
        split.flow.step()
    split.flow.checkpoint(path)
    resumed = viscous.ModeRun("fluid", 2.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=comm)
    resumed.flow.restart(path)
    for _ in range(2):
        resumed.flow.step()
    assert resumed.flow.time == pytest.approx(straight.flow.time, rel=1e-14)
    assert np.allclose(resumed.flow.x.x.array, straight.flow.x.x.array, rtol=0, atol=1e-13)
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        resumed.flow.restart(path + "-missing")
    # another mesh of the same size (a longer wavelength, the same cells): refused by name
    other = viscous.ModeRun("fluid", 1.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=comm)
    assert other.flow.x.x.array.shape == resumed.flow.x.x.array.shape
    with pytest.raises(ValueError, match="another mesh"):
        other.flow.restart(path)


def _by_node(flow):
    """Positions gathered to every rank and ordered by rest position (partition-free)."""
    comm = flow.x.function_space.mesh.comm
    n = flow.x.function_space.dofmap.index_map.size_local * 3
    key = np.concatenate(comm.allgather(flow.x0.x.array[:n])).reshape(-1, 3)
    x = np.concatenate(comm.allgather(flow.x.x.array[:n])).reshape(-1, 3)
    return x[np.lexsort(np.round(key, 9).T[::-1])]  # rounded: partitions differ in round-off


def test_flow_restarts_on_another_number_of_ranks(comm, tmp_path):
    """A checkpoint of a run on all ranks restarts on one, and one written on one rank
    restarts on all (on two ranks under pytest-mpi2: 2 → 1 and 1 → 2); the result is that
    of the uninterrupted run to round-off (the factorisations differ with the partition)."""

    def run(c):
        return viscous.ModeRun("fluid", 2.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=c)

    path = comm.bcast(str(tmp_path / "nm" / "flow"), root=0)
    straight = run(comm)
    for _ in range(4):
        straight.flow.step()
    reference = _by_node(straight.flow)
    first = run(comm)
    for _ in range(2):
        first.flow.step()
    first.flow.checkpoint(path + "-all")
    error = None
    if comm.rank == 0:  # all ranks -> one rank, and one rank writes for the next part
        alone = run(MPI.COMM_SELF)
        alone.flow.restart(path + "-all")
        alone.flow.checkpoint(path + "-one")  # the state after step 2 again, on one rank
        for _ in range(2):
            alone.flow.step()
        error = np.abs(_by_node(alone.flow) - reference).max()
    error = comm.bcast(error, root=0)  # asserted on every rank: no rank left waiting
    print(f"all -> one rank: {error:.2e}")
    assert error < 1e-10
    resumed = run(comm)  # one rank -> all ranks
    resumed.flow.restart(path + "-one")
    assert resumed.flow.steps == 2
    for _ in range(2):
        resumed.flow.step()
    error = np.abs(_by_node(resumed.flow) - reference).max()
    print(f"one -> all ranks: {error:.2e}")
    assert error < 1e-10


def test_growth_rate_uses_the_step_taken_and_reset_restores_it():
    """A halved step (here forced) must not halve the measured growth rate σ: `ModeRun.rate`
    divides by the step the flow took, and `Flow.reset` restores the initial Δt (it used
    to keep a halved one, and the rate divided by the nominal Δt: off by 2)."""
    run = viscous.ModeRun("fluid", 1.0, 8, 0.01)
    sigma, _, _ = run.rate(0.0)
    reset = run.flow.reset

    def reset_to_half_step():
        reset()
        run.flow.dt.value = 0.005

    run.flow.reset = reset_to_half_step
    half, _, _ = run.rate(0.0)
    run.flow.reset = reset
    assert abs(half - sigma) < 0.05 * abs(sigma)  # backward Euler: O(Δt) apart
    run.flow.dt.value = 0.005
    run.flow.reset()
    assert float(run.flow.dt.value) == 0.01


def test_fluid_edge_penalty_has_no_memory_of_the_first_mesh(comm):
    """Issue 11: in a flow, Helfrich's edge stiffness 2κ penalised the kinks' departure from
    the first mesh (an elastic memory a fluid does not have). It penalises the kinks
    themselves (a smooth surface has none; penalising only their change over the step left
    kink modes unstable: `helfrich-bending`); η_c/Δt stays on the change over the step and
    elastic laws keep theirs on the rest surface."""
    fluid = viscous.ModeRun("fluid", 2.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=comm).flow
    kappa = viscous.FLUID["kappa"]

    def scalars(expr):
        found = extract_constants(expr) if not isinstance(expr, (int, float)) else []
        return [float(c.value) for c in found if np.asarray(c.value).size == 1]

    def has_2kappa(expr):
        return any(abs(v - 2 * kappa) <= 1e-14 * kappa for v in scalars(expr))

    assert not has_2kappa(fluid.problem.bending_scale())
    assert not has_2kappa(fluid.problem.rate_bending_scale())
    assert has_2kappa(fluid.problem.smooth_bending_scale())
    elastic = viscous.ModeRun("elastic", 1.5, 4, 0.05, comm=comm).flow
    assert elastic.problem.bending_scale() != 0


def test_a_growth_rates_resolution_bounds_rounding_its_positions():
    """`ModeRun.resolution` bounds the change of the step's σ when every position is rounded
    once more (each coordinate moved by its unit round-off, of either sign), and the bound
    is far below σ itself: the record of flat-elastic-dispersion whose ranks differ most."""
    run = viscous.ModeRun("elastic", 0.6, 32, 1e-3, dmu=-0.5)
    sigma, _, _ = run.rate(-0.5)
    rho = run.resolution(sigma)
    reset, u = run.flow.reset, np.finfo(float).eps / 2
    signs = np.random.default_rng(7).choice([-1.0, 1.0], size=run.flow.x.x.array.size)

    def reset_and_round():
        reset()
        run.flow.x.x.array[:] *= 1 + u * signs

    run.flow.reset = reset_and_round
    rounded, _, _ = run.rate(-0.5)
    run.flow.reset = reset
    print(f"σ = {sigma:.12g}, rounded {rounded:.12g}, ρ = {rho:.2e}")
    assert 0 < abs(rounded - sigma) <= rho
    assert rho < 1e-6 * abs(sigma)
