"""Curvature of meshed sphere, cylinder and torus converges to the exact values, for first-
and second-order geometry.

Second order: C_k^k inside the cells, L2 error against the exact mean curvature (expected
order 1 = degree - 1; the sphere superconverges). Both orders: the total curvature
Σ_T ∫ C_k^k + Σ_E θ_E |E| against ∫ C_k^k dS (expected order 2 on closed surfaces; on the
open cylinder sector the edges along its boundary carry no angle, which costs order 1).
The edge terms' moment and torque in the metric alone equal their frame definitions.
"""

import dolfinx
import numpy as np
import pytest
import ufl
from mpi4py import MPI

from fenics_active import fields, meshes
from fenics_active.geometry import (
    SurfaceGeometry,
    conormal_moment,
    conormal_torque,
    edge_angle,
)
from geometries import sphere, torus
from geometries.curved import cylinder_sector

R_TORUS, r_TORUS, R_CYL = 2.0, 0.5, 1.5


def _sphere(h, order, comm):
    return sphere(radius=1.5, h=h, order=order, comm=comm), lambda X: 2 / 1.5, 8 * np.pi * 1.5


def _torus(h, order, comm):
    def exact(X):
        cos_v = (ufl.sqrt(X[0] ** 2 + X[1] ** 2) - R_TORUS) / r_TORUS
        return 1 / r_TORUS + cos_v / (R_TORUS + r_TORUS * cos_v)

    s = torus(R_TORUS, r_TORUS, h, order, comm=comm)
    return s, exact, 4 * np.pi**2 * R_TORUS


def _cylinder(h, order, comm):
    n = round(np.pi / 2 * R_CYL / h)
    s = cylinder_sector(
        R_CYL, 1.0, (0.0, np.pi / 2), n, max(1, round(1 / h)), order=order, comm=comm
    )
    return s, lambda X: 1 / R_CYL, np.pi / 2 * 1.0


CASES = {
    "sphere": (_sphere, (0.6, 0.3, 0.15)),
    "torus": (_torus, (0.4, 0.2, 0.1)),
    "cylinder": (_cylinder, (0.4, 0.2, 0.1)),
}


def _errors(make, sizes, order, comm):
    total, pointwise = [], []
    for h in sizes:
        surface, exact, exact_total = make(h, order, comm)
        mesh = surface.mesh
        geom = SurfaceGeometry(mesh, meshes.position(mesh))
        trC = ufl.tr(geom.C_mixed)
        edges = edge_angle(geom, meshes.reference_normal(mesh))
        t = fields.integral(trC, mesh) + fields.integral(edges, mesh, ufl.dS(domain=mesh))
        total.append(abs(t - exact_total) / exact_total)
        H = exact(meshes.position(mesh))
        pointwise.append(fields.norm(trC - H, mesh) / fields.norm(H + 0 * trC, mesh))
    return np.array(total), np.array(pointwise)


def _rate(sizes, errors):
    return np.polyfit(np.log(sizes), np.log(errors), 1)[0]


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("order", [1, 2])
def test_curvature_converges(comm, name, order):
    make, sizes = CASES[name]
    total, pointwise = _errors(make, sizes, order, comm)
    closed = name != "cylinder"
    assert _rate(sizes, total) > (1.5 if closed else 0.9)
    assert total[-1] < (2e-3 if closed else 0.1)
    if order == 2:
        assert _rate(sizes, pointwise) > 0.9
        assert pointwise[-1] < 0.03


def _frame_definitions(geom, moment, torque, N, side):
    """λ m̄_μμ and λ m_n·μ of one side of the edges from their definitions: t = F τ_0/λ with
    that side's own τ_0 = N × ν_0, μ = t × n, μ_i = e_i·μ, μ^j = e^j·μ."""
    tau0 = ufl.cross(N(side), ufl.FacetNormal(geom.mesh)(side))
    T = ufl.dot(ufl.grad(geom.x)(side), tau0)
    lam = ufl.sqrt(ufl.dot(T, T))
    mu = ufl.cross(T / lam, geom.n(side))
    m = moment(side)
    normal_moment = ufl.dot(geom.e(side).T * mu, m * (geom.dual_basis()(side).T * mu))
    return lam * normal_moment, lam * ufl.dot(geom.e(side) * torque(side), mu)


@pytest.mark.parametrize("order", [1, 2])
def test_edge_moment_and_torque_in_the_metric_are_their_frame_definitions(comm, order):
    """`geometry.conormal_moment` and `conormal_torque` (no normal, no cross product) equal
    λ μ_i m̄^i_j μ^j and λ m_n·μ, μ the deformed conormal, on both sides of the edges of a
    kinked (order 1) and a curved (order 2) sphere, deformed, for a non-symmetric m̄."""
    surface = sphere(radius=1.5, h=0.6, order=order, comm=comm)
    mesh = surface.mesh
    V = meshes.vector_space(mesh, 2)
    u = dolfinx.fem.Function(V)
    u.interpolate(lambda x: np.array([0.2 * np.sin(x[1]), 0.1 * x[0] * x[2], 0.3 * np.cos(x[0])]))
    X = meshes.position(mesh)
    geom = SurfaceGeometry(mesh, X + u)
    moment = ufl.as_matrix(((1 + X[0], 0.3 * X[1]), (-0.7 + X[2], 2 - X[1] * X[0])))
    torque = ufl.as_vector((0.5 + X[2], -1.2 * X[0]))
    N, dS = meshes.reference_normal(mesh), ufl.dS(domain=mesh)
    compact = conormal_moment(geom, moment, N), conormal_torque(geom, torque, N)
    for side in "+-":
        frames = _frame_definitions(geom, moment, torque, N, side)
        for new, old in zip((c(side) for c in compact), frames, strict=True):
            scale = fields.integral(old**2, mesh, dS)
            assert scale > 1e-2
            assert fields.integral((new - old) ** 2, mesh, dS) < 1e-24 * scale


def test_a_projection_destroys_its_solver_and_keeps_its_answer(comm, monkeypatch):
    """`fields.project` (the mean curvature of a sphere, as `demos/sphere_curvature.py`
    writes it) destroys its PETSc objects on return: dropped, they waited in PETSc's
    garbage (3 MB per call on 3,600 P2 cells, measured), and the Function it returns is
    the projection: H = 1/R at every node to 5 % (measured 2.4 % at h = R/5)."""
    made = []
    real = fields.Projector.__init__

    def spy(self, *args, **kwargs):
        real(self, *args, **kwargs)
        made.append(self)

    monkeypatch.setattr(fields.Projector, "__init__", spy)
    surface = sphere(radius=1.5, h=0.3, order=2, comm=comm)
    mesh = surface.mesh
    geom = SurfaceGeometry(mesh, meshes.position(mesh))
    H = fields.project(geom.mean_curvature, fields.output_space(mesh), "mean_curvature")
    (projector,) = made
    assert not any((projector.ksp, projector.A, projector.b, projector.rhs, projector.sol))
    error = comm.allreduce(float(np.abs(H.x.array - 1 / 1.5).max(initial=0.0)), op=MPI.MAX)
    assert error < 5e-2 / 1.5
