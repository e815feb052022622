"""Validation of the chiral and odd terms of the laws (issue 12; paper labels
``ConstitutiveEquationtij``, ``ConstitutiveEquationmij``, ``ConstitutiveEquationmn``).

``chiral-flow``: a cylinder of radius a and length L, ends held, with shear and bulk
viscosities η, η_b and the chiral active tension ζ_C P(C) Δμ (class C), P(C)^{ij} = ε^i_k C^{kj}
+ ε^j_k C^{ki}, driven by Δμ = Δμ0 (1 + cos 2πz/L)/2. In the frame (e_z, e_b = n × e_z), where
ε_zb = 1 and C = diag(0, c_b), c_b = (n·e_r)/a, P(C) is the shear c_b (e_z e_b + e_b e_z): it
pushes neither along n (P(C):C = 0) nor along e_z, and the e_b balance ∂_z(η ∂_z v_b +
ζ_C Δμ c_b) = 0 with v_b = 0 at both ends gives η v_b' = −ζ_C c_b (Δμ − ⟨Δμ⟩), so

    v = v_θ(z) e_θ,   v_θ = ζ_C Δμ0 L / (4π η a) sin(2πz/L),

the same for either orientation of n (c_b and e_b flip together). The two halves turn in
opposite directions, and the flow flips with the handedness of ζ_C. A normal friction ξ
(which a tangential flow does not feel) keeps the inextensional bending modes of the tube,
which no in-plane viscosity resists, determined; bending viscosity is left out, because
the twist changes C_zθ at first order (in the paper through the corotational term of
DC_ij/Dt, label ``DefinitionCorotationalCurvatureTensor``) and would resist it.

``odd-viscosity``: a flat active disc of radius R, edge held, driven by the active tension
ζΔμ with Δμ = Δμ0 r²/R², with shear and bulk viscosities η, η_b and the odd viscosity η_PC
(class PC). Exact flow (docs/derivations/odd_viscosity_disc.py, sympy): v = f(r) (p e_r +
q e_θ) with f = r³ − R² r, e_θ = n × e_r,

    p = −ζΔμ0 / (4 R² (η + η_b + η_PC²/η)),   q = (η_PC/η) p,

so η_PC turns the radial flow: an azimuthal part of its sign, and a radial part slowed by
η_PC²/η, while the entropy production does not see it. One backward-Euler step of
Δt = 1e-5 from the flat disc gives the flow at t = 0 (the geometry moves by 1e-6 R; at
Δt = 1e-6 the residual's floor, the round-off of (g − g_ref)/Δt, rises to 2e-8 of its
first value on 36k dofs and Newton cannot meet rtol = 1e-8); a
bending viscosity η_c, which an in-plane flow of a flat disc does not excite, keeps the
normal direction determined.
"""

from __future__ import annotations

import numpy as np
import ufl
from mpi4py import MPI

from fenics_active import entropy, fields, solvers
from fenics_active.boundary import SimplySupported
from fenics_active.dynamics import Flow
from fenics_active.laws import ActiveSurface, ViscousSurface
from fenics_active.laws.base import as_ufl
from fenics_active.loads import NormalFriction
from fenics_active.validation import RunStats, record, register
from geometries import occ

ODD = dict(R=1.0, eta=1.0, eta_b=0.5, eta_PC=0.8, eta_c=0.1, zeta=1.0, dmu0=1.0)


def odd_exact(eta_PC: float, p=ODD) -> tuple[float, float]:
    """(∫ v·e_r dS, ∫ v·e_θ dS) of the exact flow (module docstring)."""
    radial = (
        -p["zeta"] * p["dmu0"] / (4 * p["R"] ** 2 * (p["eta"] + p["eta_b"] + eta_PC**2 / p["eta"]))
    )
    integral = -4 * np.pi / 15 * p["R"] ** 5
    return radial * integral, eta_PC / p["eta"] * radial * integral


def odd_disc(h: float, comm=None, dt=1e-5, p=ODD):
    """(flow, η_PC Constant, laws): the disc of the module docstring, not yet stepped."""
    comm = comm or MPI.COMM_WORLD
    surface = occ.disc(p["R"], h, order=2, comm=comm)
    x = ufl.SpatialCoordinate(surface.mesh)
    eta_PC = as_ufl(p["eta_PC"], surface.mesh)
    laws = [
        ViscousSurface(eta=p["eta"], eta_b=p["eta_b"], eta_c=p["eta_c"], eta_PC=eta_PC),
        ActiveSurface(p["dmu0"] * (x[0] ** 2 + x[1] ** 2) / p["R"] ** 2, zeta=p["zeta"]),
    ]
    flow = Flow(surface, laws, dt, boundary=[SimplySupported(occ.EDGE)], max_dt=dt)
    return flow, eta_PC, laws


def _flow_integrals(flow) -> tuple[float, float]:
    """(∫ v·e_r dS, ∫ v·e_θ dS) of the last step's velocity Δx/Δt, e_θ = n × e_r with the
    surface's own normal (so the answer does not depend on the mesh's orientation)."""
    mesh = flow.x.function_space.mesh
    state = flow.problem.state
    v = flow.u / flow.dt
    x = ufl.SpatialCoordinate(mesh)
    e_r = ufl.as_vector([x[0], x[1], 0.0]) / ufl.sqrt(x[0] ** 2 + x[1] ** 2)
    e_theta = ufl.cross(state.ref.n, e_r)
    dS = ufl.dx(domain=mesh, metadata={"quadrature_degree": 6})
    return (
        fields.integral(ufl.dot(v, e_r), mesh, dS),
        fields.integral(ufl.dot(v, e_theta), mesh, dS),
    )


@register("odd-viscosity")
def odd_viscosity(level: str):
    """The odd-viscosity disc (module docstring): ∫ v_r and ∫ v_θ against the exact flow
    for η_PC and −η_PC (full: h = 0.1, 1e-4; coarse: h = 0.2, 5e-4), and the entropy
    production of the computed flow with η_PC against the same without it (1e-10)."""
    h, tol = (0.1, 1e-4) if level == "full" else (0.2, 5e-4)
    stats = RunStats()
    flow, eta_PC, laws = odd_disc(h)
    log = solvers.root_print(MPI.COMM_WORLD)
    records = []
    for sign, name in ((1, "+eta_PC"), (-1, "-eta_PC")):
        flow.reset()
        eta_PC.value = sign * ODD["eta_PC"]
        step = flow.step()
        log(step.line())
        stats.iterations += step.iterations
        radial, azimuthal = _flow_integrals(flow)
        exact_r, exact_theta = odd_exact(sign * ODD["eta_PC"])
        records += [
            (f"int v_theta dS, {name} (exact)", azimuthal, exact_theta),
            (f"int v_r dS, {name} (exact)", radial, exact_r),
        ]
    dx = flow.problem.measures.dx
    without = [ViscousSurface(eta=ODD["eta"], eta_b=ODD["eta_b"], eta_c=ODD["eta_c"]), laws[1]]
    dissipation = entropy.total(flow.problem.state, laws, dx)["total"]
    reference = entropy.total(flow.problem.state, without, dx)["total"]
    stats.dofs = flow.problem.solver.dofs
    stats.stop()
    out = [record("odd-viscosity", q, value, exact, tol, stats) for q, value, exact in records]
    out.append(
        record(
            "odd-viscosity",
            "entropy production, with / without eta_PC",
            dissipation,
            reference,
            1e-10,
            stats,
        )
    )
    return out


CHIRAL = dict(a=1.0, L=4.0, eta=1.0, eta_b=1.0, zeta_C=0.5, dmu0=1.0, xi=1.0)


def chiral_amplitude(zeta_C: float, p=CHIRAL) -> float:
    """The exact v_θ amplitude ζ_C Δμ0 L / (4π η a) (module docstring)."""
    return zeta_C * p["dmu0"] * p["L"] / (4 * np.pi * p["eta"] * p["a"])


def chiral_tube(h: float, comm=None, dt=1e-5, p=CHIRAL):
    """(flow, ζ_C Constant): the tube of the module docstring, not yet stepped."""
    comm = comm or MPI.COMM_WORLD
    surface = occ.tube(p["a"], p["L"], h, order=2, comm=comm)
    z = ufl.SpatialCoordinate(surface.mesh)[2]
    zeta_C = as_ufl(p["zeta_C"], surface.mesh)
    dmu = p["dmu0"] * (1 + ufl.cos(2 * np.pi * z / p["L"])) / 2
    laws = [
        ViscousSurface(eta=p["eta"], eta_b=p["eta_b"]),
        ActiveSurface(dmu, zeta_C=zeta_C, symmetry="C"),
    ]
    ends = [SimplySupported(occ.BOTTOM), SimplySupported(occ.TOP)]
    loads = [NormalFriction(p["xi"])]
    flow = Flow(surface, laws, dt, boundary=ends, loads=loads, max_dt=dt)
    return flow, zeta_C


def _swirl(flow, p=CHIRAL) -> tuple[float, float]:
    """(A, B): the least-squares amplitude A of v·e_θ = A sin(2πz/L), e_θ right-handed about
    +z, and B = √(∫|v - A sin e_θ|²/∫|A sin e_θ|²), what is not that flow."""
    mesh = flow.x.function_space.mesh
    v = flow.u / flow.dt
    x = ufl.SpatialCoordinate(mesh)
    e_theta = ufl.as_vector([-x[1], x[0], 0.0]) / ufl.sqrt(x[0] ** 2 + x[1] ** 2)
    mode = ufl.sin(2 * np.pi * x[2] / p["L"])
    dS = ufl.dx(domain=mesh, metadata={"quadrature_degree": 6})
    A = fields.integral(ufl.dot(v, e_theta) * mode, mesh, dS) / fields.integral(mode**2, mesh, dS)
    rest = v - A * mode * e_theta
    B = np.sqrt(
        fields.integral(ufl.dot(rest, rest), mesh, dS) / fields.integral((A * mode) ** 2, mesh, dS)
    )
    return A, B


@register("chiral-flow")
def chiral_flow(level: str):
    """The chiral tube (module docstring): the v_θ amplitude for ζ_C and −ζ_C against the
    exact one (full: h = 0.15, 2e-3; coarse: h = 0.3, 1e-2), and the rest of the flow
    relative to it (≤ the same tolerance). Measured (Δt = 1e-5): amplitude errors 3.4e-3,
    1.6e-3, 9.4e-4, 4.4e-4 at h = 0.3, 0.2, 0.15, 0.1, second order in h (the curvature of
    the quadratic geometry, on which P(C) depends, converges no faster)."""
    h, tol = (0.15, 2e-3) if level == "full" else (0.3, 1e-2)
    stats = RunStats()
    flow, zeta_C = chiral_tube(h)
    log = solvers.root_print(MPI.COMM_WORLD)
    out = []
    for sign, name in ((1, "+zeta_C"), (-1, "-zeta_C")):
        flow.reset()
        zeta_C.value = sign * CHIRAL["zeta_C"]
        step = flow.step()
        log(step.line())
        stats.iterations += step.iterations
        stats.dofs = flow.problem.solver.dofs
        amplitude, rest = _swirl(flow)
        exact = chiral_amplitude(sign * CHIRAL["zeta_C"])
        out.append((f"v_theta amplitude, {name} (exact)", amplitude, exact))
        out.append((f"flow other than v_theta, {name}", rest, 0.0))
    stats.stop()
    return [
        record("chiral-flow", q, value, exact, tol, stats)
        if exact
        else record("chiral-flow", q, value, exact, tol, stats, scale=1.0)
        for q, value, exact in out
    ]
