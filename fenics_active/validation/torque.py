"""The normal torque m_n of an elastic shell (H1, label ``ElasticConstitutiveEquationmn``)
against an exact solution: a strip in plane shear (docs/derivations/normal_torque.py).

The strip [0, L] × [0, W] of a Hookean shell (E1, E2, H1, and F1 to hold the flat sheet's
normal direction) carries the dead body force f e_x. Its edges y = 0, W are pinned, its ends
x = 0, L hold u_y = u_z = 0 (u_x free), and the linear response (one Newton step from the
flat sheet) is u = U(y) e_x with the boundary layer of width ℓ = √(H1/(2 E1)) of `strip_exact`.

Relative L2 errors of u (of φ in brackets) on (ny/4) × ny cells, h = W/ny, measured with
and without the edge terms of `forms.InteriorPenalty.torque` (the plain and the Regge
membrane give these errors to two digits):

    ny   P2 with             P2 without          P3 with             P3 without
    8    1.4e-3 (5.8e-3)     0.147 (0.19)        4.2e-5 (5.2e-4)     0.147 (0.19)
    16   3.5e-4 (1.5e-3)     0.154 (0.18)        2.5e-6 (6.5e-5)     0.154 (0.18)
    32   8.7e-5 (3.9e-4)     0.156 (0.18)        1.3e-7 (7.7e-6)     0.156 (0.18)
    64   2.2e-5 (9.9e-5)     0.156 (0.18)        7.3e-9 (9.3e-7)     0.156 (0.18)

Without them the answer converges to that of H1 = 0 (the parabola, u_x = 0.25 at the
mid-line against 0.2199); with them u converges at h² (P2) and h⁴ (P3), φ at h² and h³.
β = 3 and 100 instead of 10 change the P2 errors by less than a factor 2. The lower half
with `boundary.Symmetry` at y = W/2 gives the same errors with the mirrored edge terms
(`forms.InteriorPenalty.torque_mirrored`); without them, which leaves φ free on the plane,
P3 converges to u_x = 0.25 there (L2 error of u 6.7e-2 on every mesh).

The same strip as a viscous surface (label ``ConstitutiveEquationmn``: m_n = λ ω, ω the
gradient of the in-plane rotation rate) checks the rotation-rate viscosity λ: with η = E1/2
and λ = H1 its flow under the same force is v = U(y) e_x, the elastic answer
(docs/derivations/normal_torque.py, last part: the Rayleigh function of the flow is the
elastic energy with E1 → 2η, H1 → λ). `strip_flow` takes one backward-Euler step of
Δt = 1e-5 from rest (the geometry moves by 2e-6 W) and compares v = Δx/Δt.
"""

from __future__ import annotations

import numpy as np
import ufl

from fenics_active import fields, solvers
from fenics_active.boundary import SimplySupported, Symmetry
from fenics_active.dynamics import Flow
from fenics_active.laws import HookeanShell, ViscousSurface
from fenics_active.loads import SurfaceForce
from fenics_active.problem import defaults, shell
from fenics_active.validation import RunStats, bound, record, register
from geometries import flat

STRIP = {"L": 0.25, "W": 1.0, "E1": 1.0, "E2": 0.5, "F1": 0.01, "ell": 0.125, "f": 1.0}
LINEAR = {"snes_type": "ksponly"}


def strip_exact(y, p=STRIP, cosh=np.cosh):
    """U(y) of docs/derivations/normal_torque.py (``cosh``: numpy's, or UFL's)."""
    W, E1, f, ell = p["W"], p["E1"], p["f"], p["ell"]
    return f * y * (W - y) / E1 - 2 * f * ell**2 / E1 * (
        1 - cosh((y - W / 2) / ell) / np.cosh(W / (2 * ell))
    )


def strip_rotation(y, p=STRIP, sinh=np.sinh):
    """The in-plane rotation φ = −U'/2 of `strip_exact`."""
    W, E1, f, ell = p["W"], p["E1"], p["f"], p["ell"]
    slope = f * (W - 2 * y) / E1 + 2 * f * ell / E1 * sinh((y - W / 2) / ell) / np.cosh(
        W / (2 * ell)
    )
    return -slope / 2


def _strip_edges(half: bool):
    """Pinned long edges (or a symmetry plane on top with ``half``), ends holding u_y, u_z."""
    return [
        SimplySupported(flat.BOTTOM),
        Symmetry(flat.TOP, 1) if half else SimplySupported(flat.TOP),
        SimplySupported(flat.LEFT, (1, 2)),
        SimplySupported(flat.RIGHT, (1, 2)),
    ]


def _strip_surface(ny: int, p=STRIP, half=False):
    width, cells = (p["W"] / 2, ny // 2) if half else (p["W"], ny)
    return flat.rectangle(p["L"], width, ny // 4, cells, order=1)


def strip_problem(ny: int, degree: int, p=STRIP, half=False, **method):
    """The strip on (ny/4) × ny cells (ny divisible by 4), or with ``half`` its lower half
    on (ny/4) × (ny/2) cells with a symmetry plane at y = W/2, where U' = 0 (the in-plane
    rotation vanishes: `boundary.Symmetry`); ``method``: `problem.shell` keywords (``bending``)."""
    H1 = 2 * p["E1"] * p["ell"] ** 2
    law = HookeanShell(E1=p["E1"], E2=p["E2"], F1=p["F1"], H1=H1)
    return shell(
        _strip_surface(ny, p, half),
        [law],
        boundary=_strip_edges(half),
        loads=[SurfaceForce((p["f"], 0.0, 0.0))],
        degree=degree,
        prefix="torque_",
        options=LINEAR,
        **method,
    )


def strip_solve(ny: int, degree: int, p=STRIP, half=False, **method):
    """(problem, RunStats) after the linear solve of `strip_problem`."""
    stats = RunStats()
    problem = strip_problem(ny, degree, p, half, **method)
    cont = problem.continuation(
        control=solvers.StepControl(initial=1.0, predictor=False),
        log=solvers.root_print(problem.mesh.comm),
    )
    stats.add(cont.run([1.0]), problem.solver.dofs)
    return problem, stats.stop()


def strip_flow(ny: int, degree: int = 3, p=STRIP, dt=1e-5):
    """(flow, RunStats) after one step of the strip as a viscous surface: η = E1/2,
    η_b = E2/2, λ = H1, and a bending viscosity η_c = F1 that the in-plane flow does not
    excite, to hold the normal direction (module docstring)."""
    stats = RunStats()
    H1 = 2 * p["E1"] * p["ell"] ** 2
    law = ViscousSurface(eta=p["E1"] / 2, eta_b=p["E2"] / 2, eta_c=p["F1"], lam=H1)
    flow = Flow(
        _strip_surface(ny, p),
        [law],
        dt,
        boundary=_strip_edges(False),
        loads=[SurfaceForce((p["f"], 0.0, 0.0))],
        degree=degree,
        prefix="torque_flow_",
        max_dt=dt,
    )
    step = flow.step()
    solvers.root_print(flow.problem.mesh.comm)(step.line())
    stats.iterations, stats.dofs = step.iterations, flow.problem.solver.dofs
    return flow, stats.stop()


def strip_errors(problem, p=STRIP) -> dict:
    """Relative L2 errors of u against U e_x (``u``) and of the in-plane rotation
    φ = (∂_x u_y − ∂_y u_x)/2 against −U'/2 (``phi``)."""
    import dolfinx

    y = ufl.SpatialCoordinate(problem.mesh)[1]
    U, phi_exact = strip_exact(y, p, ufl.cosh), strip_rotation(y, p, ufl.sinh)
    u = problem.u
    grad = ufl.grad(u)
    phi = (grad[1, 0] - grad[0, 1]) / 2
    exact = ufl.as_vector((U, 0.0, 0.0))

    def integral(e):
        value = dolfinx.fem.assemble_scalar(dolfinx.fem.form(e * ufl.dx(degree=10)))
        return problem.mesh.comm.allreduce(value)

    return {
        "u": np.sqrt(integral(ufl.dot(u - exact, u - exact)) / integral(U**2)),
        "phi": np.sqrt(integral((phi - phi_exact) ** 2) / integral(phi_exact**2)),
    }


@register("normal-torque")
def normal_torque(level: str):
    """The strip of `strip_problem`, P3 (the default method): u_x at the mid-line and at
    y = ℓ against U (full: 16 cells across, ≤ 1e-3; coarse: 8, 1e-2), both 12–18 % away from
    the answer without H1, and the L2 error of the in-plane rotation φ (≤ 1e-3, 1e-2); the
    lower half with a symmetry plane at y = W/2: u_x there; the strip as a viscous flow with
    λ = H1 (`strip_flow`, P3): v_x at the mid-line and at y = ℓ against the same U. With
    ``--bending hhj`` the two strips are `hhj_shell.HHJShell` (H1 and its edge terms in the
    displacement rows) and the flow, C0-IP only, is left out."""
    ny, tol = (16, 1e-3) if level == "full" else (8, 1e-2)
    problem, stats = strip_solve(ny, 3)
    p = STRIP
    out = []
    for y, name in ((p["W"] / 2, "mid-line"), (p["ell"], "y = ell")):
        value = problem.evaluate((p["L"] / 2, y, 0.0))[0]
        quantity = f"u_x at the {name} (exact U(y))"
        out.append(record("normal-torque", quantity, value, strip_exact(y), tol, stats))
    error = strip_errors(problem)["phi"]
    out.append(bound("normal-torque", "relative L2 error of the rotation phi", error, tol, stats))
    half, stats = strip_solve(ny, 3, half=True)
    value = half.evaluate((p["L"] / 2, p["W"] / 2, 0.0))[0]
    quantity = "half strip: u_x at the symmetry plane"
    out.append(record("normal-torque", quantity, value, strip_exact(p["W"] / 2), tol, stats))
    if defaults()["bending"] != "c0ip":  # a flow (`dynamics.Flow`) has C0-IP bending only
        return out
    flow, stats = strip_flow(ny)
    for y, name in ((p["W"] / 2, "mid-line"), (p["ell"], "y = ell")):
        value = fields.evaluate(flow.u, (p["L"] / 2, y, 0.0))[0] / float(flow.dt.value)
        quantity = f"flow, lambda = H1: v_x at the {name} (exact U(y))"
        out.append(record("normal-torque", quantity, value, strip_exact(y), tol, stats))
    return out
