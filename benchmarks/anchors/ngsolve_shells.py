"""Anchor runs of the nonlinear Koiter shell with the HHJ moment field, in NGSolve.

Method (Neunteufel & Schöberl, "The Hellan–Herrmann–Johnson method for nonlinear shells",
Computers & Structures 225 (2019) 106109): the displacement u is continuous (vector H1 of
order k), the moment tensor σ is normal–normal continuous (HDivDivSurface of order k − 1,
broken here and glued by a hybrid multiplier α on the edges, NormalFacetSurface of order
k − 1), and the solution is a saddle point of the Lagrangian

    L(u, σ, α) = t/2 ‖E(u)‖²_M − 6/t³ ‖σ‖²_{M⁻¹}
                 + Σ_T ∫_T (H_ν(u) + (J − ν̂·ν) ∇ν̂) : σ / J
                 + Σ_T ∫_∂T (∢(μ, ν̄) − ∢(μ̂, ν̄̂) + α·μ̂) σ_μ̂μ̂ − ⟨f, u⟩,

E = ½(FᵀF − P) the surface Green strain, J = |cof(F) ν̂| the area ratio, H_ν = Σ_i ν_i ∇²u_i
the Hessian of u weighted by the deformed unit normal ν, μ the deformed co-normal of the
element edge, ν̄ the averaged normal of the edge (from the last load step, projected
orthogonal to the deformed edge tangent; the reference normal on clamped edges), hats the
reference configuration. The element term is the paper's H_ν + (1 − ν̂·ν)∇ν̂ up to the area
weight 1/J (one at small strain): with the unweighted term Newton's method stalls on the
first roll-up step (measured), with it the roll-up converges as published. σ is condensed
element by element; the Schur complement in (u, α) is factorised by a sparse Cholesky
solver; Newton's method on the first variation, the second as the tangent (``Variation``).

Membrane strain: interpolated into the broken Regge space of order k − 1 against membrane
locking (Neunteufel & Schöberl, CMAME 373 (2021) 113524) on the nonlinear strips (method
"hhj-regge", the default on the nonlinear strips) or plain (method "hhj", the 2019 paper's
method; the default on the linear cylinders, ``--membrane`` chooses). In NGSolve 6.2.2608 the
tangent through ``Interpolate`` at the reference state is not the second variation of the
energy (measured on a flat 4 × 4 quad mesh, for a field whose strain the Regge space holds
exactly: vᵀKv = 1.48 × 2W(v)); the one-step linear response with the interpolation is twice
too soft (Scordelis–Lo 0.584 at n = 8), while Newton's method on the same residual converges
quadratically from the second iteration to 0.30036 (plain: 0.296). `_linear` works around it
for "hhj-regge". The roll-up with the interpolation reproduces the published numbers (1.0e-5
L, 79 Newton iterations at order 2 on 16 quads); without it P2 locks there (0.16 L).

Written for benchmarks/work_precision.py, run by the NGSolve venv's python
(benchmarks/anchors/ngsolve_env.sh), one thread, no task manager:

    python ngsolve_shells.py --problem rollup --order 2 --mesh 16

prints one JSON line (code, method, problem, order, mesh, dofs, newton_iterations,
load_steps, solve_wall_s, value, reference, error, threads). ``solve_wall_s`` times the
Newton loop only, after a warm-up assembly of the tangent (mesh generation, space setup and
the first evaluation of the coefficient trees are excluded). ``dofs`` is the total number
of unknowns (u, σ, α); ``global_dofs`` those of the condensed system actually factorised.
"""

import argparse
import json
import math
import os
import time

import netgen.meshing as meshing
import ngsolve as ngs
from ngsolve import BND, Cof, Cross, Id, InnerProduct, Norm, OuterProduct, Trace

# ---------------------------------------------------------------- meshes -----------------


def surface_mesh(mapping, nx, ny, order, points=()):
    """A structured quad mesh of the image of [0, 1]² under ``mapping`` (edges "left": s = 0,
    "right": s = 1, "bottom": t = 0, "top": t = 1), curved to ``order``; named corner points
    ``points`` (name, (s, t)) become point boundaries (BBBoundaries) for point loads."""
    geometry = meshing.SurfaceGeometry(lambda s, t, _z: mapping(s, t))
    extra = {}
    if points:
        extra = {
            "bbbpts": [list(mapping(*st)) for _, st in points],
            "bbbnames": [name for name, _ in points],
        }
    mesh = ngs.Mesh(geometry.GenerateMesh(quads=True, nx=nx, ny=ny, **extra))
    mesh.Curve(order)
    return mesh


# ---------------------------------------------------------------- material ---------------


def energy_norm(A, E, nu):
    """‖A‖²_M of a tangential tensor for the plane-stress Hooke law (E, ν)."""
    return E / (1 - nu**2) * ((1 - nu) * InnerProduct(A, A) + nu * Trace(A) ** 2)


def compliance_norm(S, E, nu):
    """‖S‖²_{M⁻¹}, the inverse of `energy_norm`."""
    return (1 + nu) / E * (InnerProduct(S, S) - nu / (1 + nu) * Trace(S) ** 2)


# ---------------------------------------------------------------- discretisation ---------


def spaces(mesh, order, fixed, rotation_fixed):
    """Product space u × σ × α. ``fixed`` maps a displacement component (0, 1, 2) to the
    regex of edges where it vanishes; ``rotation_fixed`` the edges whose moment σ_μμ is a
    reaction (clamped and symmetry edges: α is removed there)."""
    keywords = {f"dirichlet{'xyz'[i]}_bbnd": regex for i, regex in fixed.items()}
    U = ngs.VectorH1(mesh, order=order, **keywords)
    S = ngs.HDivDivSurface(mesh, order=order - 1, discontinuous=True)
    H = ngs.NormalFacetSurface(mesh, order=order - 1, dirichlet_bbnd=rotation_fixed)
    return ngs.FESpace([U, S, H])


def kinematics(mesh, u):
    """Reference and deformed frames of a surface displacement u (trial function)."""
    nu0 = ngs.specialcf.normal(3)
    tau0 = ngs.specialcf.tangential(3)
    P = Id(3) - OuterProduct(nu0, nu0)
    F = ngs.Grad(u).Trace() + P
    cof_n = Cof(F) * nu0
    nu = cof_n / Norm(cof_n)
    tau = F * tau0
    tau = tau / Norm(tau)
    hesse = u.Operator("hesseboundary")  # ∇²u_i, i = 0, 1, 2, flattened row by row
    H_nu = (hesse.trans * nu).Reshape((3, 3))
    return {
        "P": P,
        "F": F,
        "E": 0.5 * (F.trans * F - P),
        "nu0": nu0,
        "mu0": Cross(nu0, tau0),
        "nu": nu,
        "J": Norm(cof_n),
        "tau": tau,
        "mu": Cross(nu, tau),
        "H_nu": H_nu,
    }


def lagrangian(fes, mesh, order, t, E, nu, averaged, averaged0, membrane_regge=False):
    """The HHJ Lagrangian (module docstring) as a BilinearForm of Variations, σ condensed.
    ``averaged`` / ``averaged0``: GridFunctions of the averaged edge normal now and in the
    reference configuration."""
    u, sigma, alpha = fes.TrialFunction()
    sigma, alpha = sigma.Trace(), alpha.Trace()
    k = kinematics(mesh, u)
    strain = k["E"]
    if membrane_regge:
        strain = ngs.Interpolate(strain, ngs.HCurlCurl(mesh, order=order - 1, discontinuous=True))
    bent = (k["H_nu"] + (k["J"] - k["nu0"] * k["nu"]) * ngs.Grad(k["nu0"])) / k["J"]
    nbar = averaged - (k["tau"] * averaged) * k["tau"]
    nbar = nbar / Norm(nbar)
    nbar0 = averaged0 / Norm(averaged0)
    angle = ngs.acos(k["mu"] * nbar) - ngs.acos(k["mu0"] * nbar0)
    s_mm = sigma[k["mu0"], k["mu0"]]
    a = ngs.BilinearForm(fes, symmetric=True, condense=True)
    a += ngs.Variation((0.5 * t * energy_norm(strain, E, nu)) * ngs.ds).Compile()
    a += ngs.Variation(
        (-6 / t**3 * compliance_norm(sigma, E, nu) + InnerProduct(bent, sigma)) * ngs.ds
    ).Compile()
    a += ngs.Variation(
        ((angle + alpha * k["mu0"]) * s_mm) * ngs.ds(element_boundary=True)
    ).Compile()
    return a, (u, sigma, alpha), k


def edge_normals(mesh, order):
    """GridFunctions of the averaged normal on the edges (now, reference)."""
    space = ngs.VectorFacetSurface(mesh, order=order - 1)
    now, ref = ngs.GridFunction(space), ngs.GridFunction(space)
    for g in (now, ref):
        g.Set(ngs.specialcf.normal(3), dual=True, definedon=mesh.Boundaries(".*"))
    return now, ref


def update_edge_normals(mesh, averaged, gfu, clamped, symmetric):
    """Average the current normal onto the edges; the reference normal on ``clamped``
    edges, the current one without its co-normal part on ``symmetric`` edges."""
    nu0 = ngs.specialcf.normal(3)
    mu0 = Cross(nu0, ngs.specialcf.tangential(3))
    P = Id(3) - OuterProduct(nu0, nu0)
    c = Cof(P + ngs.Grad(gfu)) * nu0
    now = c / Norm(c)
    on_clamped = _edge_indicator(mesh, clamped)
    on_symmetric = _edge_indicator(mesh, symmetric)
    free = 1 - on_clamped - on_symmetric
    averaged.Set(
        free * now + on_symmetric * (now - (now * mu0) * mu0) + on_clamped * nu0,
        dual=True,
        definedon=mesh.Boundaries(".*"),
    )


def _edge_indicator(mesh, regex):
    g = ngs.GridFunction(ngs.FacetSurface(mesh, order=0))
    if regex:
        g.Set(1, definedon=mesh.BBoundaries(regex))
    return g


def newton(a, gf, f=None, rtol=1e-10, atol=1e-5, maxit=60, steps=None, damp=None):
    """Newton's method on a condensed BilinearForm (residual a(gf) − f). Stops when the
    energy norm √|δ·r| of the increment is below ``atol`` (the published runs' 1e-5; the
    round-off floor of this norm is ~1e-7 on the roll-up) or ``rtol`` times the largest one.
    The factorisation's symbolic phase is reused across iterations. Returns iterations;
    appends the wall time of each iteration to the list ``steps`` if given. ``damp``: the
    k-th increment is scaled by min(damp k, 1) (NGSolve's ``dampfactor``)."""
    fes = a.space
    r, w = gf.vec.CreateVector(), gf.vec.CreateVector()
    free = fes.FreeDofs(True)
    first, inverse = None, None
    for it in range(1, maxit + 1):
        t0 = time.perf_counter()
        # the tangent first: with the condensed form and the Regge interpolation, Apply
        # before AssembleLinearization returned a different residual (measured: Newton
        # then stalls near convergence)
        a.AssembleLinearization(gf.vec)
        a.Apply(gf.vec, r)
        if f is not None:
            r.data -= f.vec
        if inverse is None:
            inverse = a.mat.Inverse(free, inverse="sparsecholesky")
        else:
            inverse.Update()
        r.data += a.harmonic_extension_trans * r
        w.data = inverse * r
        w.data += a.harmonic_extension * w
        w.data += a.inner_solve * r
        err = math.sqrt(abs(ngs.InnerProduct(w, r)))
        gf.vec.data -= (1.0 if damp is None else min(damp * it, 1.0)) * w
        if steps is not None:
            steps.append(time.perf_counter() - t0)
        first = max(first or 0.0, err)
        if err <= rtol * first or err <= atol:
            return it
    raise RuntimeError(f"Newton did not converge in {maxit} iterations (last {err:.3e})")


def global_dofs(fes):
    return sum(1 for b in fes.FreeDofs(True) if b)


# ---------------------------------------------------------------- problems ---------------

# Strips: clamped at x = 0; the long edges y = 0, b are symmetry edges (u_y = 0, σ_μμ a
# reaction), as in the published runs. With ν = 0 the exact solutions are those of free
# long edges; with free long edges the averaged normal of those edges (the reference one in
# the first step) becomes parallel to their deformed tangent once the tip has turned by 90°
# in a step, the edge angle is singular and Newton's method diverges (measured, 4 steps).
STRIP = ({0: "left", 1: "left|top|bottom", 2: "left"}, "left|top|bottom")


def load_steps(
    a, fes, mesh, averaged, level, steps, clamped="left", symmetric="top|bottom", damp=None
):
    """Walk ``level`` to 1 in ``steps`` equal steps from the reference state, updating the
    averaged edge normals before each (edges by regex: ``clamped``, ``symmetric``; the
    strips' by default): (solution, Newton iterations in all, wall time of the steps). The
    tangent is assembled once before the clock starts (coefficient trees, sparsity)."""
    gf = ngs.GridFunction(fes)
    a.AssembleLinearization(gf.vec)
    t0 = time.perf_counter()
    its = 0
    for i in range(1, steps + 1):
        level.Set(i / steps)
        update_edge_normals(mesh, averaged, gf.components[0], clamped, symmetric)
        its += newton(a, gf, damp=damp)
    return gf, its, time.perf_counter() - t0


def rollup(order, n, regge=True, steps=4):
    """E1: strip L × b = 12 × 1 (n × 1 quads, `STRIP` edges), t = 0.1, E = 1.2e6, ν = 0,
    clamped at x = 0, end moment M = m · 2π EI/L in ``steps`` equal steps to m = 1 (order 3
    needs more than 4: with 4 Newton's method diverges in the first step). Error: the
    larger of the tip |u_x − exact| and |u_z − exact| at (L, b/2, 0) over L, at m = 1."""
    L, b, t, E = 12.0, 1.0, 0.1, 1.2e6
    mesh = surface_mesh(lambda s, r: (L * s, b * r, 0.0), n, 1, order)
    fes = spaces(mesh, order, *STRIP)
    averaged, averaged0 = edge_normals(mesh, order)
    a, (_, _, alpha), k = lagrangian(fes, mesh, order, t, E, 0.0, averaged, averaged0, regge)
    M = 2 * math.pi * (E * t**3 / 12) / L
    level = ngs.Parameter(0.0)
    right = ngs.IfPos(ngs.x - L + 1e-8, 1.0, 0.0)
    # the moment about −y lifts the tip (u_z > 0), work against the edge rotation α_μ
    a += ngs.Variation(-level * M * right * (alpha * k["mu0"]) * ngs.ds(element_boundary=True))
    gf, its, wall = load_steps(a, fes, mesh, averaged, level, steps)
    tip = gf.components[0](mesh(L, b / 2, 0.0, BND))
    aa = 2 * math.pi
    exact = (L * (math.sin(aa) / aa - 1), 0.0, L * (1 - math.cos(aa)) / aa)
    error = max(abs(tip[0] - exact[0]), abs(tip[2] - exact[2])) / L
    return _result(
        "rollup",
        order,
        n,
        fes,
        its,
        steps,
        wall,
        [tip[0], tip[2]],
        [exact[0], exact[2]],
        error,
        regge,
    )


def end_shear(order, n, regge=True, steps=8):
    """N1: strip 10 × 1 (n × 1 quads), t = 0.1, E = 1.2e6, ν = 0, clamped, dead end shear
    P = 4 in ``steps`` equal steps; reference tip −u_x = 3.286, u_z = 6.698 (Sze et al.
    2004). Error: the larger relative error of the two."""
    L, b, t, E, P = 10.0, 1.0, 0.1, 1.2e6, 4.0
    mesh = surface_mesh(lambda s, r: (L * s, b * r, 0.0), n, 1, order)
    fes = spaces(mesh, order, *STRIP)
    averaged, averaged0 = edge_normals(mesh, order)
    a, (u, _, _), _ = lagrangian(fes, mesh, order, t, E, 0.0, averaged, averaged0, regge)
    level = ngs.Parameter(0.0)
    a += ngs.Variation(-level * (P / b) * u[2] * ngs.ds(definedon=mesh.BBoundaries("right")))
    gf, its, wall = load_steps(a, fes, mesh, averaged, level, steps)
    tip = gf.components[0](mesh(L, b / 2, 0.0, BND))
    value, reference = [-tip[0], tip[2]], [3.286, 6.698]
    error = max(abs(v - r) / r for v, r in zip(value, reference, strict=True))
    return _result("end-shear", order, n, fes, its, steps, wall, value, reference, error, regge)


SLIT_GAP = 1e-4  # rad: the slit's lips apart, so that the mesh does not join them


def slit_annular(order, n, regge=True, steps=20):
    """N2: annulus R = 6 … 10 slit along one radius (round(0.16 n) × n quads, as
    work_precision.slit_rings), t = 0.03, E = 2.1e7, ν = 0, clamped on one lip (θ = 0), a
    line force 0.8 along z on the other (θ = 2π − `SLIT_GAP`) in ``steps`` equal steps;
    reference u_z there at R = 6 and 10: 13.891, 17.528 (Sze et al. 2004). Error: the larger
    relative error of the two. Newton's increments are damped as in the authors' notebook
    (min(k/3, 1) in iteration k; undamped, 10 steps diverge in the first)."""
    t, E, q = 0.03, 2.1e7, 0.8
    end = 2 * math.pi - SLIT_GAP

    def mapping(s, r):
        radius, angle = 6.0 + 4.0 * s, end * r
        return (radius * math.cos(angle), radius * math.sin(angle), 0.0)

    mesh = surface_mesh(mapping, max(2, round(0.16 * n)), n, order)
    fixed = {0: "bottom", 1: "bottom", 2: "bottom"}
    fes = spaces(mesh, order, fixed, "bottom")
    averaged, averaged0 = edge_normals(mesh, order)
    a, (u, _, _), _ = lagrangian(fes, mesh, order, t, E, 0.0, averaged, averaged0, regge)
    level = ngs.Parameter(0.0)
    a += ngs.Variation(-level * q * u[2] * ngs.ds(definedon=mesh.BBoundaries("top")))
    gf, its, wall = load_steps(a, fes, mesh, averaged, level, steps, "bottom", "", 1 / 3)
    inside = end - 1e-7  # on the loaded lip's side of the slit
    value = [
        gf.components[0](mesh(r * math.cos(inside), r * math.sin(inside), 0.0, BND))[2]
        for r in (6.0, 10.0)
    ]
    reference = [13.891, 17.528]
    error = max(abs(v - r) / r for v, r in zip(value, reference, strict=True))
    return _result("slit-annular", order, n, fes, its, steps, wall, value, reference, error, regge)


LINEAR_SCALE = 1e-5


REPEAT = 1  # timed linear solves (``--repeat``): the fastest is reported


def _linear(fes, a, f, regge):
    """The linear response: (solution, iterations, solve time). Plain membrane: one Newton
    step from the reference configuration, timed. With the Regge interpolation the tangent
    at the reference state is wrong in NGSolve 6.2.2608 (module docstring), so Newton's
    method runs to convergence under the load × `LINEAR_SCALE` (the response is linear to
    that order) and the solution is scaled back; the time reported is that of the first
    Newton step (assembly, symbolic and numeric factorisation, solve: what one linear solve
    costs), not of the workaround's further iterations. Solved `REPEAT` times from the
    reference, the fastest time reported. With the Regge interpolation a repeated solve on
    the same forms can stall (the pinched cylinder, P2 8²: 5e-11 against rtol 1e-3 of its
    first increment), which since stop 33 had dropped those rows from the chart (found at
    stop 37): the repeats then end at the first that fails, and the first must succeed."""
    best = result = None
    for k in range(REPEAT):
        try:
            gf, its, wall = _linear_once(fes, a, f, regge)
        except RuntimeError:
            if k == 0:
                raise
            break
        result = (gf, its)
        best = wall if best is None else min(best, wall)
    return (*result, best)


def _linear_once(fes, a, f, regge):
    gf = ngs.GridFunction(fes)
    a.AssembleLinearization(gf.vec)
    if not regge:
        t0 = time.perf_counter()
        newton(a, gf, f, maxit=1, rtol=1.0)
        return gf, 1, time.perf_counter() - t0
    steps = []
    # the energy norm of the increment has a round-off floor ~1e-4 of its largest value;
    # at 1e-3 the value has settled to ~1e-6 (measured)
    f.vec.data *= LINEAR_SCALE
    its = newton(a, gf, f, rtol=1e-3, atol=0.0, maxit=20, steps=steps)
    f.vec.data *= 1 / LINEAR_SCALE
    gf.vec.data *= 1 / LINEAR_SCALE
    return gf, its, steps[0]


def scordelis_lo(order, n, regge=False):
    """L1 (linear): the quarter φ ∈ [0, 40°], y ∈ [0, 25] of the roof R = 25, length 50,
    t = 0.25, E = 4.32e8, ν = 0, self-weight 90 per area downward; diaphragm at y = 25
    (u_x = u_z = 0), symmetry planes x = 0 and y = 0, free edge φ = 40°. Value: −u_z at
    the mid free edge, reference 0.3024."""
    R, half, t, E, phi = 25.0, 25.0, 0.25, 4.32e8, math.radians(40.0)
    mesh = surface_mesh(
        lambda s, r: (R * math.sin(phi * s), half * r, R * math.cos(phi * s)), n, n, order
    )
    # left: crown φ = 0 (u_x = 0), bottom: y = 0 (u_y = 0), top: diaphragm, right: free
    fes = spaces(mesh, order, {0: "left|top", 1: "bottom", 2: "top"}, "left|bottom")
    averaged, averaged0 = edge_normals(mesh, order)
    a, _, _ = lagrangian(fes, mesh, order, t, E, 0.0, averaged, averaged0, regge)
    f = ngs.LinearForm(fes)
    f += -90.0 * fes.TestFunction()[0][2] * ngs.ds
    f.Assemble()
    gf, its, wall = _linear(fes, a, f, regge)
    w = -gf.components[0](mesh(R * math.sin(phi), 0.0, R * math.cos(phi), BND))[2]
    return _result(
        "scordelis-lo", order, n, fes, its, 1, wall, w, 0.3024, abs(w - 0.3024) / 0.3024, regge
    )


def pinched_cylinder(order, n, regge=False):
    """Linear pinched cylinder R = 300, L = 600, t = 3, E = 3e6, ν = 0.3, rigid diaphragms,
    two opposite unit loads at mid-length: the octant θ ∈ [0, 90°] from the loaded crown,
    y ∈ [0, 300]; symmetry x = 0, z = 0, y = 0, diaphragm at y = 300 (u_x = u_z = 0), a
    quarter of the load at (0, 0, R). Value: radial deflection under the load, reference
    1.8248e-5."""
    R, half, t, E, nu = 300.0, 300.0, 3.0, 3.0e6, 0.3
    mesh = surface_mesh(
        lambda s, r: (R * math.sin(0.5 * math.pi * s), half * r, R * math.cos(0.5 * math.pi * s)),
        n,
        n,
        order,
        points=[("load", (0.0, 0.0))],
    )
    # left: θ = 0 (x = 0), right: θ = 90° (z = 0), bottom: y = 0, top: diaphragm
    fes = spaces(mesh, order, {0: "left|top", 1: "bottom", 2: "right|top"}, "left|right|bottom")
    averaged, averaged0 = edge_normals(mesh, order)
    a, _, _ = lagrangian(fes, mesh, order, t, E, nu, averaged, averaged0, regge)
    f = ngs.LinearForm(fes)
    f += -0.25 * fes.TestFunction()[0][2] * ngs.dx(definedon=mesh.BBBoundaries("load"))
    f.Assemble()
    gf, its, wall = _linear(fes, a, f, regge)
    w = -gf.components[0](mesh(0.0, 0.0, R, BND))[2]
    ref = 1.8248e-5
    return _result(
        "pinched-cylinder", order, n, fes, its, 1, wall, w, ref, abs(w - ref) / ref, regge
    )


def _result(problem, order, n, fes, its, steps, wall, value, reference, error, regge):
    return {
        "code": "ngsolve",
        "method": "hhj-regge" if regge else "hhj",
        "problem": problem,
        "order": order,
        "mesh": n,
        "dofs": fes.ndof,
        "global_dofs": global_dofs(fes),
        "newton_iterations": its,
        "load_steps": steps,
        "solve_wall_s": wall,
        "value": value,
        "reference": reference,
        "error": error,
        "threads": 1,
    }


PROBLEMS = {
    "rollup": rollup,
    "end-shear": end_shear,
    "slit-annular": slit_annular,
    "scordelis-lo": scordelis_lo,
    "pinched-cylinder": pinched_cylinder,
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", choices=sorted(PROBLEMS), required=True)
    parser.add_argument("--order", type=int, default=2)
    parser.add_argument("--mesh", type=int, default=16)
    parser.add_argument("--steps", type=int, help="load steps of the nonlinear strips")
    parser.add_argument(
        "--repeat", type=int, default=1, help="linear problems: timed solves, the fastest kept"
    )
    parser.add_argument(
        "--membrane",
        choices=("regge", "plain"),
        help="membrane strain: Regge-interpolated or plain (default: regge for the "
        "nonlinear strips, plain for the linear cylinders; see the module docstring)",
    )
    args = parser.parse_args()
    global REPEAT
    REPEAT = max(1, args.repeat)
    keywords = {} if args.membrane is None else {"regge": args.membrane == "regge"}
    if args.steps:
        keywords["steps"] = args.steps
    ngs.SetNumThreads(1)
    ngs.ngsglobals.msg_level = 0
    print(json.dumps(PROBLEMS[args.problem](args.order, args.mesh, **keywords)), flush=True)
    os._exit(0)  # skip the interpreter teardown, which aborts in this NGSolve build


if __name__ == "__main__":
    main()
