"""Concentration fields on a moving surface (`fenics_active.chemistry`): pure transport
conserves the total on a deforming surface in the material and ALE frames, turnover relaxes
at the backward-Euler rate, bad species are refused, and checkpoints carry the fields."""

import numpy as np
import pytest
from mpi4py import MPI

from fenics_active import fields
from fenics_active.boundary import SimplySupported, Symmetry
from fenics_active.chemistry import Chemistry, Species
from fenics_active.dynamics import Flow
from fenics_active.laws import ActiveSurface, Helfrich, ViscousSurface
from fenics_active.laws.base import CoefficientError
from fenics_active.loads import NormalFriction, TangentialFriction
from geometries import flat, occ
from geometries.curved import cylinder_sector


def _tube(comm, species, mesh_motion):
    """A quarter Helfrich tube relaxing from r = 1 towards r* = 0.5 (validation case
    helfrich-bending's scene, 8 cells around): its area shrinks as it goes."""
    surface = cylinder_sector(1.0, np.pi / 16, (0.0, np.pi / 2), 8, 1, order=2, comm=comm)
    chemistry = Chemistry(surface.mesh, species)
    planes = [
        Symmetry(flat.LEFT, 0),
        Symmetry(flat.RIGHT, 2),
        Symmetry(flat.BOTTOM, 1),
        Symmetry(flat.TOP, 1),
    ]
    laws = [ViscousSurface(eta=1.0, eta_b=1.0, eta_c=0.1), Helfrich(gamma=1.0, kappa=0.25)]
    flow = Flow(surface, laws, 0.2, boundary=planes, mesh_motion=mesh_motion, chemistry=chemistry)
    return flow, chemistry


@pytest.mark.parametrize("mesh_motion", ["lagrangian", "ale"])
def test_pure_transport_conserves_the_total_on_a_deforming_surface(comm, mesh_motion):
    species = Species("c", initial=lambda x: 1 + x[0] * x[2] + x[1], diffusivity=0.05)
    flow, chemistry = _tube(comm, [species], mesh_motion)
    mesh = flow.x.function_space.mesh
    area0 = fields.integral(flow.problem.state.ref.area_ratio, mesh)
    total0 = chemistry.total("c", flow.problem.state)
    for _ in range(4):
        flow.step()
    area = fields.integral(flow.problem.state.ref.area_ratio, mesh)
    total = chemistry.total("c", flow.problem.state)
    assert area < 0.9 * area0  # the surface deformed
    assert abs(total - total0) <= 1e-10 * total0
    assert all(report.converged for _, report in chemistry.history)


def test_turnover_relaxes_at_the_backward_euler_rate(comm):
    """A uniform c on a disc at rest: c^{n+1} = (c^n + kΔt c0)/(1 + kΔt), to round-off."""
    surface = occ.disc(1.0, 0.5, order=2, comm=comm)
    k, c0, dt = 2.0, 3.0, 0.1
    chemistry = Chemistry(surface.mesh, [Species("c", 1.0, turnover=k, target=c0)])
    laws = [ViscousSurface(eta=1.0, eta_c=0.1), ActiveSurface(chemistry["c"], zeta=0.0)]
    flow = Flow(surface, laws, dt, boundary=[SimplySupported(occ.EDGE)], chemistry=chemistry)
    c = 1.0
    for _ in range(3):
        flow.step()
        c = (c + k * dt * c0) / (1 + k * dt)
        assert np.allclose(chemistry["c"].x.array, c, rtol=1e-12)


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Species("2c"), "not a Python identifier"),
        (lambda: Species("c", diffusivity=-1.0), "diffusivity = -1.0 < 0"),
        (lambda: Species("c", turnover=float("nan")), "not finite"),
        (lambda: TangentialFriction(-1.0), "tangential friction xi must be finite and >= 0"),
        (lambda: NormalFriction(float("inf")), "normal friction xi must be finite and >= 0"),
    ],
)
def test_bad_species_and_frictions_are_refused(make, message):
    with pytest.raises((ValueError, CoefficientError), match=message):
        make()


def test_species_must_match_the_flow(comm):
    surface = occ.disc(1.0, 0.5, order=2, comm=comm)
    with pytest.raises(ValueError, match="species names must differ"):
        Chemistry(surface.mesh, [Species("c"), Species("c")])
    with pytest.raises(ValueError, match="initial concentration is not finite"):
        Chemistry(surface.mesh, [Species("c", initial=lambda x: np.full(x.shape[1], np.nan))])
    chemistry = Chemistry(surface.mesh, [Species("c")], degree=3)
    with pytest.raises(ValueError, match="species are of degree 3, the flow of degree 2"):
        Flow(surface, [ViscousSurface(eta=1.0)], 0.1, chemistry=chemistry)


def test_a_flow_with_species_restarts_from_its_checkpoint(comm, tmp_path):
    species = Species("c", initial=lambda x: 1 + x[0] * x[2] + x[1], diffusivity=0.05)
    flow, chemistry = _tube(comm, [species], "lagrangian")
    path = comm.bcast(str(tmp_path / "chem"), root=0)
    flow.step()
    flow.checkpoint(path)
    flow.step()
    expected = chemistry["c"].x.array.copy()
    flow.reset()
    assert not np.allclose(chemistry["c"].x.array, expected)
    flow.restart(path)
    flow.step()
    assert np.allclose(chemistry["c"].x.array, expected, rtol=1e-12, atol=1e-14)
    assert comm.allreduce(np.abs(expected - 1).max(), op=MPI.MAX) > 0.1


def test_mechanochemical_case_coarse():
    from fenics_active.validation import load_cases

    records = load_cases()["mechanochemical-flat"]("coarse")
    failed = [(r.quantity, r.value, r.reference, r.relative_error) for r in records if not r.passed]
    assert len(records) == 7 and not failed


def test_mechanochemical_jacobian_after_the_mesh_has_moved(comm):
    from test_variations import _jacobian_check

    from fenics_active.validation.mechanochemistry import RegulatorMode

    run = RegulatorMode(1.0, 4, 0.05, dmu=6.0, amplitude=0.05, comm=comm)
    for _ in range(3):
        run.flow.step()
    assert np.abs(run.flow.u.x.array).max() > 1e-5
    assert _jacobian_check(run.flow.problem) < 1e-6


def test_a_viscosity_that_depends_on_the_concentration(comm):
    """η = η0 (1 + c) with c carried by the flow: the Jacobian (mechanics at fixed c)
    matches finite differences after the mesh and the concentration have moved."""
    import ufl
    from test_variations import _jacobian_check

    surface = occ.disc(1.0, 0.5, order=2, comm=comm)
    chemistry = Chemistry(surface.mesh, [Species("c", lambda x: 1 + x[0], diffusivity=0.1)])
    c = chemistry["c"]
    X = ufl.SpatialCoordinate(surface.mesh)
    laws = [
        ViscousSurface(eta=1 + c, eta_b=0.5, eta_c=0.1),
        ActiveSurface(X[0] ** 2 + X[1] ** 2, zeta=1.0),
    ]
    flow = Flow(surface, laws, 0.1, boundary=[SimplySupported(occ.EDGE)], chemistry=chemistry)
    for _ in range(3):
        flow.step()
    assert comm.allreduce(np.abs(c.x.array - 1).max(), op=MPI.MAX) > 0.1
    assert _jacobian_check(flow.problem) < 1e-6
