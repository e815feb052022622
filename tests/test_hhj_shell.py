"""The nonlinear HHJ Koiter shell (fenics_active.hhj_shell)."""

from types import SimpleNamespace

import dolfinx
import numpy as np
import pytest
import ufl
from conftest import killed_and_restarted
from mpi4py import MPI
from petsc4py import PETSc
from test_variations import _jacobian_check

from fenics_active import solvers
from fenics_active.boundary import Clamped, Pinned, SimplySupported, Symmetry
from fenics_active.hhj import LinearHHJShell
from fenics_active.hhj_shell import HHJShell
from fenics_active.laws import ActiveSurface, Helfrich, HookeanShell, ViscousSurface
from fenics_active.laws.base import Stresses
from fenics_active.loads import FollowerPressure, LineForce, LineMoment, SurfaceForce
from fenics_active.problem import shell
from fenics_active.validation import elastic
from geometries import flat
from geometries.curved import cylinder_sector

E, NU, T = 1.0e3, 0.3, 0.05


def sector(order=2):
    """A quarter cylinder (clamped at tag 1 in the tests, free elsewhere)."""
    return cylinder_sector(1.0, 1.0, (0.0, np.pi / 2), 4, 2, order=order)


def _solver_view(shell):
    return SimpleNamespace(solver=shell.solver, u=shell.w, V=shell.W, bcs=shell.bcs)


@pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="LinearHHJShell is serial")
@pytest.mark.parametrize("membrane", ["regge", "plain"])
@pytest.mark.parametrize("order", [1, 2])
def test_jacobian_at_rest_is_the_linear_hhj_matrix(membrane, order):
    """Linearised about the reference surface, the nonlinear shell is `hhj.LinearHHJShell`
    (written independently: H_N(u), the conormal rotation jumps, ε(u) = sym(P∇uP)): the
    Jacobian at u = 0 equals its matrix, σ's sign flipped, on a faceted cylinder (the sign
    and scaling of every term, the edge kinks of the reference, the clamp's rotation term,
    the Regge operator) and on a curved (order-2) one (the reference curvature)."""
    surface = sector(order=order)
    boundary = [Clamped(1)]
    shell = HHJShell(surface, [HookeanShell.koiter(E, NU, T)], boundary, membrane=membrane)
    linear, _ = LinearHHJShell(surface, E, NU, T, boundary, regge=membrane == "regge").matrix()
    x = shell.solver.b.duplicate()
    x.set(0.0)
    shell.solver._jacobian(shell.solver.snes, x, shell.solver.A, shell.solver.A)
    # the linear shell's moment is H_N(u) = −(C − C⁰) to first order: σ of the other sign
    sign = x.duplicate()
    sign.set(1.0)
    moments = np.asarray(shell.W.sub(1).collapse()[1], dtype=np.int32)
    sign.setValues(moments, -np.ones(moments.size))
    sign.assemble()
    linear.diagonalScale(sign, sign)
    scale = linear.norm(PETSc.NormType.INFINITY)
    diff = shell.solver.A.copy()
    diff.axpy(-1.0, linear, structure=PETSc.Mat.Structure.DIFFERENT_NONZERO_PATTERN)
    assert diff.norm(PETSc.NormType.INFINITY) < 1e-10 * scale


def test_jacobian_matches_finite_differences_when_deformed():
    """At a large deformation (rotations of order 1, moments nonzero), Regge membrane, on any
    number of ranks."""
    shell = HHJShell(
        sector(), [HookeanShell.koiter(E, NU, T)], [Clamped(1)], [SurfaceForce((0.0, 0.0, -1.0))]
    )
    shell.set_load_factor(1.0)
    _deform(shell)
    assert _jacobian_check(_solver_view(shell)) < 1e-6


def _deform(shell):
    """A large deformation (rotations of order 1) and nonzero moments, the conditions held."""
    shell.w.sub(0).interpolate(
        lambda x: np.stack([0.3 * x[2] ** 2, 0.2 * x[0] * x[1], -0.4 * x[0] ** 2])
    )
    shell.w.sub(1).interpolate(lambda x: np.stack([np.ones_like(x[0])] * 9) * 0.1)
    for bc in shell.bcs:
        bc.set(shell.w.x.array, alpha=0.0)
    shell.w.x.scatter_forward()


def test_rollup_reaches_the_exact_solution_of_its_model():
    """E1 on 12 × 2 P2 cells: the tip against the uniform state of the covariant model
    (docs/derivations/rollup_covariant.py): measured 1.6e-3 L at m = 1 (h⁴: 9.7e-5 on 24
    cells, 6.2e-6 on 48). The mixed Newton iteration of the Regge membrane with the tangent
    predictor takes 5 steps in 39 SNES iterations (8 steps without a predictor: 55), the
    standard one 4 steps in 84 (21 each; 8 steps: 96), to the same state (measured 1e-14 L
    apart)."""
    tips, stats = elastic.rollup_tips(12, 2, tangent=True, bending="hhj")
    errors = [np.abs(u - elastic.rollup_covariant_exact(m)).max() for m, u in tips.items()]
    assert sorted(tips) == [0.25, 0.5, 0.75, 1.0]
    assert max(errors) / elastic.ROLLUP["L"] < 2.5e-3
    assert stats.iterations <= 40
    standard, plain_stats = elastic.rollup_tips(12, 2, bending="hhj", mixed_newton=False)
    assert plain_stats.iterations >= 80
    for m, u in tips.items():
        assert np.abs(u - standard[m]).max() / elastic.ROLLUP["L"] < 1e-9


def test_newton_skips_the_lifting_only_where_x_holds_the_conditions():
    """The residual's lifting J (g − x) is left out exactly when x holds every Dirichlet
    value (its terms would be zeros); a value x misses brings it back."""
    shell = HHJShell(
        sector(), [HookeanShell.koiter(E, NU, T)], [Clamped(1)], [SurfaceForce((0.0, 0.0, -1.0))]
    )
    solver = shell.solver
    x = solver.b.duplicate()
    x.set(0.0)
    assert not solver._misses_dirichlet_values(x)
    owned = np.concatenate([bc.dof_indices()[0][: bc.dof_indices()[1]] for bc in shell.bcs])
    if owned.size:
        x.array[owned[0]] = 1e-3
    assert solver._misses_dirichlet_values(x)  # on every rank: the test is collective


def test_jacobian_matches_finite_differences_with_an_active_moment():
    """An active moment ζ_c Δμ (`laws.ActiveSurface`) enters the σ rows as 𝒞⁻¹σ_a with σ_a
    taken in the current metric and area (so it depends on u): the Jacobian still is the
    residual's derivative, deformed, on any number of ranks."""
    laws = [HookeanShell.koiter(E, NU, T), ActiveSurface(0.5, zeta_c=1.0)]
    shell = HHJShell(sector(), laws, [Clamped(1)])
    _deform(shell)
    assert _jacobian_check(_solver_view(shell)) < 1e-6


def test_jacobian_matches_finite_differences_with_the_covariant_measure():
    """``measure="covariant"`` with an active moment (σ_a raised by the current metric; the
    default with a moment is "mixed"): the Jacobian is the residual's derivative, deformed."""
    laws = [HookeanShell.koiter(E, NU, T), ActiveSurface(0.5, zeta_c=1.0)]
    shell = HHJShell(sector(), laws, [Clamped(1)], measure="covariant")
    _deform(shell)
    assert _jacobian_check(_solver_view(shell)) < 1e-6


def test_jacobian_matches_finite_differences_with_a_tension_and_a_normal_torque():
    """An active tension ζ Δμ and the normal torque of H1 enter the displacement rows as in
    `forms`, with the edge terms of the in-plane rotation's jump, mirrored on a symmetry
    edge: the Jacobian is the residual's derivative, deformed, on any number of ranks."""
    law = HookeanShell(**HookeanShell.koiter(E, NU, T).moduli, H1=0.3)
    laws = [law, ActiveSurface(0.5, zeta=2.0, zeta_c=1.0)]
    shell = HHJShell(sector(), laws, [Clamped(flat.BOTTOM), Symmetry(flat.LEFT, 0)])
    _deform(shell)
    assert _jacobian_check(_solver_view(shell)) < 1e-6


def test_jacobian_matches_finite_differences_with_chiral_and_odd_moduli():
    """Every chiral and odd Hookean modulus by HHJ on the curved sector (its rest curvature
    enters H_C's and H̄_C's torques): G_C, K_C, E_PC and F_PC as in the chiral sheet below,
    H_C, H̄_C, H_PC beside H1 in the displacement rows. F_PC's σ rows are not the derivative
    of a Lagrangian; the Jacobian is still the residual's derivative, deformed."""
    chiral = {"G_C": 0.002, "K_C": 0.003, "E_PC": 5.0, "F_PC": 0.004}
    chiral |= {"H1": 0.3, "H_C": 0.1, "H_bar_C": -0.05, "H_PC": 0.07}
    law = HookeanShell(symmetry="UD+C", **HookeanShell.koiter(E, NU, T).moduli, **chiral)
    shell = HHJShell(sector(), [law], [Clamped(flat.BOTTOM)])
    _deform(shell)
    assert _jacobian_check(_solver_view(shell)) < 1e-6


def test_active_tension_contracts_a_free_sheet_exactly():
    """A quarter of a free flat sheet (symmetry planes x = 0, y = 0) under an active tension
    γ = ζ Δμ contracts uniformly by the stretch s with (E1 + 2 E2)(s² − 1)/2 + γ = 0 (t̄ of
    the Hookean law, S/J with J = s², cancels γ g^{ij}: the state is exact for P2 and its
    Regge strain): the corner moves by (s − 1)(1, 1, 0) to round-off."""
    E1, E2, gamma = 2.0, 0.5, 0.3
    surface = flat.rectangle(1.0, 1.0, 3, 3, order=1)
    laws = [HookeanShell(E1=E1, E2=E2, F1=1e-3), ActiveSurface(1.0, zeta=gamma)]
    boundary = [Symmetry(flat.LEFT, 0), Symmetry(flat.BOTTOM, 1), SimplySupported(flat.TOP, (2,))]
    shell_ = shell(surface, laws, bending="hhj", boundary=boundary)
    shell_.set_load_factor(1.0)
    report = shell_.solve()
    assert report.converged
    s = np.sqrt(1 - 2 * gamma / (E1 + 2 * E2))
    assert np.abs(shell_.evaluate((1.0, 1.0, 0.0)) - (s - 1) * np.array([1, 1, 0])).max() < 1e-10


@pytest.mark.parametrize(
    "bending, keywords, sign, active, h",
    [
        ("c0ip", {"degree": 3}, 1, {"zeta_c": 1.0}, 0.5),
        ("hhj", {}, 1, {"zeta_c": 1.0}, 0.5),
        ("hhj", {"measure": "covariant"}, -1, {"zeta_c": 1.0}, 0.5),
        ("hhj", {}, 1, {"zeta_c_prime": 0.5, "zeta_c_tilde": 3.0}, 0.25),
    ],
)
def test_a_sphere_holding_its_volume_balances_a_uniform_active_moment(
    bending, keywords, sign, active, h
):
    """A closed sphere of radius R under a uniform isotropic active moment m̄ = M δ with its
    volume held stays a sphere, and the pressure does the work of the moment: the paper's
    pairing m̄^i_j δC_i^j = M δ(2/R) gives p = −2M/R² (C0-IP, and HHJ's default with a law
    of moments, the mixed measure); Koiter's covariant pairing M g^{ij} δC_ij = +2M δR/R²
    gives +2M/R² (`hhj_shell`'s departure, asserted). The ventral furrow's scene builder:
    pins, the volume, `problem.shell`. Measured at h = R/2 (P2 HHJ, P3 C0-IP): 0.955
    (C0-IP), 0.950 (HHJ) of −2M/R²; HHJ 0.986 at h = R/4. The same moment from the curvature
    (ζ'_c C_k^k δ with C = δ/R, ζ'_c = R/2; ζ̃_c's traceless part is zero on a sphere), by
    HHJ: the rest curvature's share of `hhj_shell._curvature_moduli`'s split, taken from the
    cells' curvature as C0-IP takes it. Measured: 0.845 at h = R/2 (ζ'_c alone 0.907, C0-IP
    P3 0.904), 0.962 at h = R/4 (0.973): the cells of a coarse sphere miss the curvature in
    its kinks."""
    from fenics_active.boundary import Pinned
    from fenics_active.constraints import EnclosedVolume
    from geometries import ellipsoid

    R, M = 1.0, 0.02
    surface = ellipsoid(R, R, R, h=h, order=2)
    moment = dolfinx.fem.Constant(surface.mesh, 0.0)
    laws = [HookeanShell.koiter(E, NU, T), ActiveSurface(moment, **active)]
    pins = [Pinned((R, 0, 0)), Pinned((-R, 0, 0), (1, 2)), Pinned((0, 0, R), (1,))]
    volume = EnclosedVolume()
    problem = shell(surface, laws, bending=bending, boundary=pins, constraints=[volume], **keywords)
    moment.value = M
    assert problem.solve().converged
    assert abs(volume.pressure / (-2 * M / R**2) - sign) < 0.06
    # the moment would bend a free shell by R² M/F ≈ 1.9: it stays a sphere to 1e-3 of that
    assert np.abs(problem.u.x.array).max() < 2 * M / (E * T)


def _band_plate(comm=MPI.COMM_WORLD):
    """E2's plate in plane strain: (shell, the band's torque, a Constant, and F1 + F2)."""
    L, t, nu = 10.0, 0.1, 0.3
    F = 1.0e4 * t**3 / (12 * (1 - nu**2))
    surface = flat.rectangle(L, 1.0, 20, 1, order=1, comm=comm)
    x = ufl.SpatialCoordinate(surface.mesh)
    band = ufl.conditional(ufl.And(ufl.ge(x[0], 4.0 - 1e-9), ufl.le(x[0], 6.0 + 1e-9)), 1, 0)
    torque = dolfinx.fem.Constant(surface.mesh, 0.0)
    laws = [HookeanShell.koiter(1.0e4, nu, t), ActiveSurface(torque * band, zeta_c=1.0)]
    boundary = [Clamped(flat.LEFT), Symmetry(flat.BOTTOM, 1), Symmetry(flat.TOP, 1)]
    return HHJShell(surface, laws, boundary), torque, F


def test_active_band_folds_a_plate_by_the_exact_angle():
    """E2 in plane strain (symmetry edges along the strip): a band of active torque folds the
    plate by θ = w ζ_c Δμ/(F1 + F2) and the rest stays flat. Measured on 20 × 1 P2 cells:
    θ 2.2e-5 off, the part next to the clamp flat to 1e-7. With the symmetry edges' angle
    taken about the reference tangent (before stop 26) θ was 9.4 % too large (ν = 0.3) and
    the part next to the clamp bent (u_z = 0.09 at x = 3): the angle shrank by the cosine of
    the edge's own rotation."""
    shell, torque, F = _band_plate()
    for lam in (0.25, 0.5, 0.75, 1.0):
        torque.value = lam * 0.5 * F
        assert shell.solve().converged
    p0, p1 = np.array([9.0, 0.5, 0.0]), np.array([10.0, 0.5, 0.0])
    x0, x1 = p0 + shell.evaluate(p0), p1 + shell.evaluate(p1)
    assert abs(np.arctan2(x1[2] - x0[2], x1[0] - x0[0]) - 1.0) < 1e-3
    assert np.abs(shell.evaluate((3.0, 0.5, 0.0))).max() < 1e-5


def test_a_continuation_restarts_from_u_alone_with_the_moment_recovered(comm, tmp_path_factory):
    """The checkpoint holds u by node; a restart rebuilds σ from it (`recover_moment`) for
    the present state and for the predictor's previous one, skips the targets done and ends
    where the uninterrupted run ends. Also: σ recovered from the converged u is the
    converged σ (the σ rows are linear in σ at fixed u)."""
    folder = comm.bcast(str(tmp_path_factory.mktemp("hhj_ckpt")) if comm.rank == 0 else None)
    targets = [0.25, 0.5, 0.75, 1.0]

    def plate(path):
        shell, torque, F = _band_plate(comm)
        set_torque = lambda s: setattr(torque, "value", s * 0.5 * F)  # noqa: E731
        control = solvers.StepControl(initial=0.25, maximum=0.25)
        return shell, shell.continuation(set_torque, control, checkpoint=path)

    straight, resumed, seen = killed_and_restarted(plate, folder, targets)
    assert seen == targets[2:]

    def gap(a, b, part):
        dofs = np.asarray(straight.W.sub(part).collapse()[1])
        local = np.abs(a.x.array[dofs] - b.x.array[dofs]).max(initial=0.0)
        scale = np.abs(b.x.array[dofs]).max(initial=0.0)
        return comm.allreduce(local, op=MPI.MAX) / comm.allreduce(scale, op=MPI.MAX)

    assert gap(resumed.w, straight.w, 0) < 1e-11
    assert gap(resumed.w, straight.w, 1) < 1e-11
    converged = straight.w.copy()
    straight.w.x.array[np.asarray(straight.W.sub(1).collapse()[1])] = 0.0
    straight.recover_moment()
    assert gap(straight.w, converged, 1) < 1e-11


def test_arclength_refuses_line_moments():
    """σ_μμ = λ M on a moment edge is a Dirichlet value that moves with λ, which the bordered
    system of the arc-length solver does not see (snap-arch, without moments, runs by HHJ)."""
    load = LineMoment(flat.RIGHT, -1.0)
    problem = elastic._cantilever(12.0, 1.0, 0.1, 1.2e6, 12, load, 2, bending="hhj")
    with pytest.raises(ValueError, match="LineMoment"):
        problem.arclength()


class _StiffLaw:
    """A user's law with a bending stiffness that is not linear in the curvature."""

    kind = "equilibrium"

    def bending_scale(self):
        return 1.0

    def stresses(self, state):
        return Stresses()


@pytest.mark.parametrize(
    "laws, keywords, message",
    [
        ([HookeanShell.koiter(E, NU, T)] * 2, {}, "one HookeanShell"),
        ([HookeanShell.koiter(E, NU, T)], {"degree": 1}, "degree >= 2"),
        ([HookeanShell.koiter(E, NU, T)], {"membrane": "reduced"}, "membrane"),
        ([HookeanShell.koiter(E, NU, T)], {"penalty": None}, "does not take"),
        ([HookeanShell.koiter(E, NU, T)], {"loads": [FollowerPressure(1.0)]}, "FollowerPressure"),
        ([HookeanShell.koiter(E, NU, T), ViscousSurface(eta=1.0)], {}, "quasi-static"),
        ([HookeanShell.koiter(E, NU, T), _StiffLaw()], {}, "bending stiffness"),
        (
            [HookeanShell.koiter(E, NU, T), Helfrich(kappa=1.0)],
            {"measure": "covariant"},
            "need measure='mixed'",
        ),
        (
            [HookeanShell.koiter(E, NU, T), Helfrich(kappa=1.0, kappa_g=1.0)],
            {},
            "compliance singular or negative",
        ),
        (
            [HookeanShell.koiter(E, NU, T), ActiveSurface(1.0, zeta_c_prime=1.0)],
            {"measure": "covariant"},
            "need measure='mixed'",
        ),
        (
            [HookeanShell.koiter(E, NU, T), ActiveSurface(-1.0, zeta_c_tilde=1.0)],
            {},
            "compliance singular or negative",
        ),
    ],
)
def test_hhj_refuses_what_it_cannot_do(laws, keywords, message):
    with pytest.raises(ValueError, match=message):
        shell(sector(order=1), laws, bending="hhj", **keywords)


def test_unknown_bending_method_is_refused():
    with pytest.raises(ValueError, match="bending must be"):
        shell(sector(order=1), [HookeanShell.koiter(E, NU, T)], bending="dkt")


def test_problems_differing_in_moduli_share_forms_and_symmetric_ones_take_ldlt():
    """The moduli are Constants: two thicknesses give one residual signature (a thickness
    sweep compiles once). The Hookean shell alone has a symmetric Jacobian, deformed too,
    and is factorised by LDLᵀ (`HHJShell._factorisation`); with an active moment it is not
    assumed symmetric."""
    thin, thick = (
        HHJShell(sector(), [HookeanShell.koiter(E, NU, t)], boundary=[Clamped(1)])
        for t in (T, 4 * T)
    )
    assert thin.residual.signature() == thick.residual.signature()
    assert thin._options["pc_type"] == "cholesky"
    _deform(thin)
    J = thin.solver.A
    thin.solver._assemble_jacobian(J)
    asymmetry = J.copy()
    asymmetry.axpy(-1.0, J.copy().transpose())
    assert asymmetry.norm() <= 1e-12 * J.norm()
    laws = [HookeanShell.koiter(E, NU, T), ActiveSurface(0.5, zeta_c=1.0)]
    assert "pc_type" not in HHJShell(sector(), laws, [Clamped(1)])._options


@pytest.mark.parametrize("bending", ["hhj", "c0ip"])
def test_output_writes_the_whole_moment_which_balances_the_end_moment(
    bending, comm, tmp_path_factory
):
    """`io.ShellOutput` by either method: m̄ from σ (`HHJShell.output_stresses`) or from the
    laws (C0-IP). A strip (ν = 0) bent by an end moment M carries m̄ = M along it and
    nothing across (statics), so the trace of the written moment tensor is λ M everywhere;
    measured on 12 × 2 P2 cells at a quarter of E1's moment (the strip turned through π/2):
    within 5.7e-4 (HHJ) and 3.0e-3 (C0-IP) of λ M at five points. The written tension
    holds the Regge membrane's (C0-IP's default hands it to `regge`; until stop 29 the
    series had t̄ = 0 there): its largest entry on these points is 16–65, E t ε with the
    strip's small stretch."""
    from fenics_active import fields, io

    folder = comm.bcast(str(tmp_path_factory.mktemp("out")) if comm.rank == 0 else None)
    L, b, t, E = (elastic.ROLLUP[k] for k in ("L", "b", "t", "E"))
    M = 2 * np.pi * (E * t**3 / 12) / L
    problem = elastic._cantilever(L, b, t, E, 12, LineMoment(flat.RIGHT, -M), bending=bending)
    for lam in (0.125, 0.25):
        problem.set_load_factor(lam)
        assert problem.solve().converged
    output = io.ShellOutput(problem, f"{folder}/strip.xdmf")
    output.write(0.25)
    fields_written = dict(zip(output.expressions, output.projectors, strict=True))
    moment, tension = (fields_written[k]() for k in ("moment", "tension"))
    largest = 0.0
    for x in (1.5, 4.0, 6.0, 8.5, 11.0):
        trace = np.trace(fields.evaluate(moment, (x, b / 2, 0.0)).reshape(3, 3))
        assert abs(abs(trace) / (0.25 * M) - 1) < (1e-3 if bending == "hhj" else 5e-3)
        largest = max(largest, np.abs(fields.evaluate(tension, (x, b / 2, 0.0))).max())
    assert largest > 1.0


UD = {"E1": 2.0, "E2": 0.5, "F1": 0.02, "F2": 0.005, "G1": 0.05, "G2": 0.01, "K1": 0.08, "K2": 0.02}


def _updown_state(m, P):
    """The uniform state of a flat sheet with up-down coupling (`laws.HookeanShell`, class
    UD) under the tension P along x, to first order: (u_xx, u_yy, c_xx, c_yy) from
    t̄_xx = P, t̄_yy = 0, m̄_xx = m̄_yy = 0 of the linear law."""
    E1, E2, F1, F2, G1, G2, K1, K2 = (
        m[k] for k in ("E1", "E2", "F1", "F2", "G1", "G2", "K1", "K2")
    )
    A = np.array(
        [
            [E1 + E2, E2, G1 + G2, G2],
            [E2, E1 + E2, G2, G1 + G2],
            [K1 + K2, K2, F1 + F2, F2],
            [K2, K1 + K2, F2, F1 + F2],
        ]
    )
    return np.linalg.solve(A, [P, 0.0, 0.0, 0.0])


def _updown_sheet(bending, P):
    """A quarter of a free flat sheet (symmetry planes x = 0 and y = 0, one node held in z)
    with the moduli `UD`, pulled along x by the dead edge force P: (problem, L, W)."""
    L, W = 1.0, 0.5
    surface = flat.rectangle(L, W, 4, 2, order=1)
    boundary = [Symmetry(flat.LEFT, 0), Symmetry(flat.BOTTOM, 1), Pinned((0.0, 0.0, 0.0), (2,))]
    laws = [HookeanShell(symmetry="UD", **UD)]
    loads = [LineForce(flat.RIGHT, (P, 0.0, 0.0))]
    problem = shell(surface, laws, bending=bending, boundary=boundary, loads=loads, degree=2)
    return problem, L, W


# chiral (class C: G_C, K_C) and odd (class PC: E_PC, F_PC) moduli beside isotropic ones;
# the normal torques H_C, H̄_C, H_PC are zero in a uniform state (Ω = 0)
CHIRAL = {"E1": 2.0, "E2": 0.5, "F1": 0.02, "F2": 0.005, "G_C": 0.03, "K_C": 0.03}
CHIRAL |= {"E_PC": 0.4, "F_PC": 0.006}


def _turn(X):
    """P(X) = εX + (εX)ᵀ on a flat sheet with n = e_z (ε_xy = 1, `laws.hookean`)."""
    A = np.array([[0.0, 1.0], [-1.0, 0.0]]) @ X
    return A + A.T


def _chiral_state(m, M, P):
    """(u, c) of the uniform state of a free flat sheet of the linear law with the moduli m,
    under the end moment M and the end tension P along x, to first order: t̄_xx = P,
    t̄_yy = t̄_xy = 0, m̄_xx = M, m̄_yy = m̄_xy = 0 (no twisting moment, so no corner
    forces)."""
    g = lambda k: m.get(k, 0.0)  # noqa: E731
    basis = [np.array([[1.0, 0], [0, 0]]), np.array([[0, 0], [0, 1.0]])]
    basis.append(np.array([[0, 1.0], [1.0, 0]]) / 2)  # u = Σ a_k basis_k: (xx, yy, xy)

    def stresses(u, c):
        I2 = np.eye(2)
        t = g("E1") * u + g("E2") * np.trace(u) * I2 + g("G_C") * _turn(c) + g("E_PC") * _turn(u)
        mm = g("F1") * c + g("F2") * np.trace(c) * I2 - g("K_C") * _turn(u) + g("F_PC") * _turn(c)
        return [t[0, 0], t[1, 1], t[0, 1], mm[0, 0], mm[1, 1], mm[0, 1]]

    columns = [stresses(b, 0 * b) for b in basis] + [stresses(0 * b, b) for b in basis]
    a = np.linalg.solve(np.array(columns).T, [P, 0.0, 0.0, M, 0.0, 0.0])
    u = sum(x * b for x, b in zip(a[:3], basis, strict=True))
    c = sum(x * b for x, b in zip(a[3:], basis, strict=True))
    return u, c


def _chiral_sheet(bending, M, P, odd="F_PC"):
    """A whole free flat sheet L × W (chirality breaks both mirror planes, so no symmetry
    edge), three pins against the rigid motions, the end moment M and the tension P on both
    ends x = 0 and x = L, the moduli `CHIRAL` with the odd bending modulus F_PC as given
    (``odd="F_PC"``) or as the active ζ_PC Δμ of `laws.ActiveSurface`, Δμ = 1
    (``odd="zeta_PC"``): (problem, L, W)."""
    L, W = 1.0, 0.5
    surface = flat.rectangle(L, W, 4, 2, order=1)
    pins = [Pinned((0.0, 0.0, 0.0)), Pinned((L, 0.0, 0.0), (1, 2)), Pinned((0.0, W, 0.0), (2,))]
    moduli = {k: v for k, v in CHIRAL.items() if odd == "F_PC" or k != "F_PC"}
    laws = [HookeanShell(symmetry="UD+C", **moduli)]
    if odd == "zeta_PC":
        laws.append(ActiveSurface(1.0, zeta_PC=CHIRAL["F_PC"], symmetry="PC"))
    loads = [LineMoment(flat.LEFT, M), LineMoment(flat.RIGHT, M)]
    loads += [LineForce(flat.LEFT, (-P, 0.0, 0.0)), LineForce(flat.RIGHT, (P, 0.0, 0.0))]
    problem = shell(surface, laws, bending=bending, boundary=pins, loads=loads, degree=2)
    return problem, L, W


def _chiral_corner(m, M, P, L, W):
    """The displacement of the corner (L, W): u = (u_xx L + 2 u_xy W, u_yy W) and w = −c_xy L W,
    the rigid motion fixed by the pins of `_chiral_sheet` (w = −(c_xx x² + 2 c_xy xy +
    c_yy y²)/2, C_ij = −n·∂_i∂_j x)."""
    u, c = _chiral_state(m, M, P)
    return np.array([u[0, 0] * L + 2 * u[0, 1] * W, u[1, 1] * W, -c[0, 1] * L * W])


@pytest.mark.parametrize("odd", ["F_PC", "zeta_PC"])
def test_jacobian_matches_finite_differences_on_the_chiral_sheet(odd):
    """The odd modulus in HHJ's σ rows, given (F_PC) or active (ζ_PC Δμ, whose σ_a part
    and compliance share depend on u through g, ε and J): the Jacobian is the residual's
    derivative, deformed (the sheets of the next test, whose forms it shares)."""
    problem, _, _ = _chiral_sheet("hhj", 1e-6, 1e-6, odd)
    _deform(problem)
    assert _jacobian_check(_solver_view(problem)) < 1e-6


@pytest.mark.parametrize("odd", ["F_PC", "zeta_PC"])
@pytest.mark.parametrize("bending", ["hhj", "c0ip"])
def test_a_chiral_sheet_twists_and_shears_by_the_exact_state(bending, odd):
    """The chiral and odd moduli of `CHIRAL` (G_C, K_C, E_PC, F_PC). HHJ: G_C's tension at
    the moment's curvature, K_C's moment of the strain in σ_a, E_PC's tension at the
    displacement's strain, F_PC in the σ rows' compliance (`hhj_shell._compliance`); C0-IP
    as `forms`. Under an end moment and an end tension the free sheet shears and twists
    uniformly (F_PC turns the bending into a twist); the corner against `_chiral_corner`.
    Measured: 1.43e-5 of its largest component by either method (1.43e-6 at a tenth of the
    loads: the nonlinear correction); without G_C the corner moves by 13 % of it, without
    K_C 10 %, E_PC 5.3 %, F_PC 98 %. The same odd modulus as the active moment ζ_PC Δμ P(C)
    (``odd="zeta_PC"``; HHJ: `laws.base.OddCurvatureMoment`, its stiffness in the
    compliance beside F_PC and its value at the rest curvature, zero here, in σ_a):
    measured 1.43e-5 by either method, the first exact check of ζ_PC's moment."""
    M, P = 1e-6, 1e-6
    problem, L, W = _chiral_sheet(bending, M, P, odd)
    problem.set_load_factor(1.0)
    assert problem.solve().converged
    exact = _chiral_corner(CHIRAL, M, P, L, W)
    got = problem.evaluate((L, W, 0.0))
    assert np.abs(got - exact).max() < 1e-4 * np.abs(exact).max()


@pytest.mark.parametrize("bending", ["hhj", "c0ip"])
def test_a_load_below_the_round_off_says_so(bending):
    """The chiral sheet with its loads at 1e-17 against moduli of order 1: |R0| = 7e-17 lies
    below the residual's round-off at positions of size 1 (|R| stalls at 4-5e-16 after the
    first step), so no iteration reaches rtol |R0|. The solve fails, and its report says why
    (`solvers.SolveReport.stall`): the stall, the tolerance, and the round-off bound by
    translation (measured 1.7e-14 by HHJ, 1.1e-13 by C0-IP). At the loads of the test above
    the same bound lies far below |R0| (a convergence test that could not fail otherwise).
    A continuation stops at the first such failure instead of halving its step."""
    problem, _, _ = _chiral_sheet(bending, 1e-17, 1e-17)
    problem.set_load_factor(1.0)
    report = problem.solve()
    assert not report.converged
    assert report.target < report.history[0] * 1e-8 < report.floor
    line = report.line()
    assert "stalled" in line and "too small against the moduli" in line
    floor = problem.solver.round_off_floor()
    assert 0.0 < floor < 1e-6 * 1e-6  # the exact test above: loads 1e-6, |R0| 7e-6
    problem.solver.invariant = False  # e.g. friction in a flow: no bound claimed
    assert problem.solver.round_off_floor() is None
    problem.solver.invariant = True
    continuation = problem.continuation(log=lambda line: None)
    with pytest.raises(solvers.ContinuationError, match="stalled at its round-off") as failed:
        continuation.run([1.0])  # at once: halving the step would not help
    assert "too small against the moduli" in str(failed.value) and not continuation.history


def test_jacobian_matches_finite_differences_with_updown_coupling():
    """The up-down moduli (class UD): K1, K2 a moment of the strain, in σ_a; G1, G2 a
    tension of the curvature change that σ carries, 𝒞⁻¹(σ − σ_a), in the u rows. The
    Jacobian is the residual's derivative, deformed (the sheet of the next test, whose
    forms it shares), on any number of ranks."""
    problem, _, _ = _updown_sheet("hhj", 1e-5)
    assert problem.measure == "mixed"
    _deform(problem)
    assert _jacobian_check(_solver_view(problem)) < 1e-6


@pytest.mark.parametrize("bending", ["hhj", "c0ip"])
def test_a_pulled_sheet_with_updown_coupling_curls_by_the_exact_curvature(bending):
    """The sheet of `_updown_sheet`: with the up-down moduli K1, K2 the stretch makes a
    moment, which the free sheet relieves by curling (c_xx = −w_xx, c_yy = −w_yy uniform),
    and with G1, G2 that curvature makes a tension. The state is uniform, exact for P2 by
    either method (HHJ: G's curvature is the moment's, 𝒞⁻¹(σ − σ_a); K's moment is σ_a):
    w = −(c_xx x² + c_yy y²)/2 and u_x = u_xx x, against `_updown_state` to first order in
    P. Without G1, G2 the curvature is 10 % smaller, without K1, K2 zero. Measured: 1.9e-4 of
    the largest displacement by either method at P = 1e-5, 1.9e-5 at 1e-6 (the nonlinear
    correction to the first-order state, ∝ P)."""
    P = 1e-5
    problem, L, W = _updown_sheet(bending, P)
    problem.set_load_factor(1.0)
    assert problem.solve().converged
    a, b, p, q = _updown_state(UD, P)
    corner = problem.evaluate((L, W, 0.0))
    exact = np.array([a * L, b * W, -(p * L**2 + q * W**2) / 2])
    assert np.abs(corner - exact).max() < 5e-4 * np.abs(exact).max()


CURVED_MOMENT = {"F1": 0.02, "F2": 0.005, "zeta_c_prime": 0.006, "zeta_c_tilde": 0.004}
# Helfrich beside the Hookean moduli: (a, b) = (−2κ_g, 2(κ + κ_g)) = (0.004, 0.002), and
# the spontaneous curvature's moment −4κ C0 = −1.2e-6, of the order of the test's M
HELFRICH = {"kappa": 0.003, "kappa_g": -0.002, "C0": 1e-4}


def _curved_moment_plate(M, helfrich=False):
    """A quarter of a free flat plate (symmetry planes x = 0 and y = 0, one node held in z)
    under the end moment M, with Hookean bending moduli F1, F2 and the curvature-dependent
    active moments ζ'_c, ζ̃_c of `CURVED_MOMENT` at Δμ = 1 (``helfrich``: the Helfrich law
    of `HELFRICH` instead): (problem, L, W)."""
    L, W, c = 1.0, 0.5, CURVED_MOMENT
    surface = flat.rectangle(L, W, 4, 2, order=1)
    boundary = [Symmetry(flat.LEFT, 0), Symmetry(flat.BOTTOM, 1), Pinned((0.0, 0.0, 0.0), (2,))]
    law = (
        Helfrich(**HELFRICH)
        if helfrich
        else ActiveSurface(1.0, zeta_c_prime=c["zeta_c_prime"], zeta_c_tilde=c["zeta_c_tilde"])
    )
    laws = [HookeanShell(E1=2.0, E2=0.5, F1=c["F1"], F2=c["F2"]), law]
    loads = [LineMoment(flat.RIGHT, M)]
    problem = shell(surface, laws, bending="hhj", boundary=boundary, loads=loads, degree=2)
    return problem, L, W


def test_curvature_dependent_active_moments_stiffen_a_plate_by_their_moduli():
    """ζ'_c and ζ̃_c on a flat plate: m̄ = Δμ [(ζ'_c − ζ̃_c) tr κ I + 2 ζ̃_c κᵀ], Hookean
    bending moduli F1' = F1 + 2 ζ̃_c Δμ and F2' = F2 + (ζ'_c − ζ̃_c) Δμ. HHJ puts them in its
    compliance (`hhj_shell._curvature_moduli`, so that they see the edge kinks). The plate
    of `_curved_moment_plate` bends uniformly with the anticlastic κ_yy = −F2'/(F1' + F2')
    κ_xx and M = [(F1' + F2') − F2'²/(F1' + F2')] κ_xx, which depends on both coefficients
    (on their sum alone in plane strain): w = −(κ_xx x² + κ_yy y²)/2 to first order in M.
    Without them w is 40 % larger. Measured: 2.9e-11 of w, and the same by C0-IP, which takes
    them from the cells' curvature (not kept: its Jacobian was a cold run's 13th dearest
    build, 93 s for 13 MB of C; C0-IP's ζ̃_c is validated by flat-elastic-dispersion)."""
    M = 1e-6
    problem, L, W = _curved_moment_plate(M)
    problem.set_load_factor(1.0)
    assert problem.solve().converged
    c = CURVED_MOMENT
    f1 = c["F1"] + 2 * c["zeta_c_tilde"]
    f2 = c["F2"] + c["zeta_c_prime"] - c["zeta_c_tilde"]
    kx = M / ((f1 + f2) - f2**2 / (f1 + f2))
    ky = -f2 / (f1 + f2) * kx
    w = -(kx * L**2 + ky * W**2) / 2
    assert abs(problem.evaluate((L, W, 0.0))[2] - w) < 1e-8 * abs(w)


def test_helfrichs_moduli_and_spontaneous_curvature_bend_a_plate_exactly():
    """Helfrich's κ, κ_g beside the Hookean moduli by HHJ (`laws.Helfrich.curvature_moduli`
    in the compliance): F1' = F1 − 2κ_g, F2' = F2 + 2(κ + κ_g), and C0's moment m0 =
    −4κ C0 δ in σ_a. The free plate of `_curved_moment_plate` bends uniformly with
    (F1' + F2') κ_xx + F2' κ_yy + m0 = M (the end moment) and F2' κ_xx + (F1' + F2') κ_yy
    + m0 = 0 (the free long edge), w = −(κ_xx x² + κ_yy y²)/2 to first order in M and C0
    (Helfrich's tension f g⁻¹ is of second order). Measured: 2.4e-10 of w. Without κ_g w
    is 3.1 % smaller, without κ 45 %, without C0 55 %."""
    M = 1e-6
    problem, L, W = _curved_moment_plate(M, helfrich=True)
    problem.set_load_factor(1.0)
    assert problem.solve().converged
    w = _helfrich_plate_deflection(M, L, W, **HELFRICH)
    assert abs(problem.evaluate((L, W, 0.0))[2] - w) < 1e-8 * abs(w)


def _helfrich_plate_deflection(M, L, W, kappa, kappa_g, C0):
    c = CURVED_MOMENT
    f1, f2, m0 = c["F1"] - 2 * kappa_g, c["F2"] + 2 * (kappa + kappa_g), -4 * kappa * C0
    kx, ky = np.linalg.solve([[f1 + f2, f2], [f2, f1 + f2]], [M - m0, -m0])
    return -(kx * L**2 + ky * W**2) / 2


def test_a_sphere_holding_its_volume_feels_helfrichs_spontaneous_curvature_alone():
    """A closed sphere of radius R with the Helfrich law beside the Hookean one, its volume
    held: f = κ (C_k^k)² − 4κ C0 C_k^k + 2κ_g det C on C = δ/R has the energy 4πR² f =
    16πκ − 32πκ C0 R + 8πκ_g, so the pressure is p = dE/dV = −8κ C0/R², whatever κ_g (Gauss–
    Bonnet) and with κ's tension κ (2/R)² and moment 4κ/R δ cancelling (each alone would
    give ±8κ/R³). By HHJ (κ, κ_g in the compliance, C0's moment and the moment at the rest
    curvature in σ_a, the tension f g⁻¹ at the cells' curvature), h = R/4, then again with
    C0 = 0 (p = 0), both against the scale 8κ/R³. Measured: 5.1e-3 and 5.1e-3 of it (h = R/2:
    2.5e-2 and 7.7e-3; C0-IP P3 there 2.5e-2 and 3.2e-3)."""
    from fenics_active.boundary import Pinned
    from fenics_active.constraints import EnclosedVolume
    from geometries import ellipsoid

    R, kappa, kappa_g, C0 = 1.0, 0.01, -0.005, 0.5
    surface = ellipsoid(R, R, R, h=0.25, order=2)
    c0 = dolfinx.fem.Constant(surface.mesh, C0)
    laws = [HookeanShell.koiter(E, NU, T), Helfrich(kappa=kappa, kappa_g=kappa_g, C0=c0)]
    pins = [Pinned((R, 0, 0)), Pinned((-R, 0, 0), (1, 2)), Pinned((0, 0, R), (1,))]
    volume = EnclosedVolume()
    problem = shell(surface, laws, bending="hhj", boundary=pins, constraints=[volume])
    scale = 8 * kappa / R**3
    for value in (C0, 0.0):
        c0.value = value
        assert problem.solve().converged
        assert abs(volume.pressure - (-8 * kappa * value / R**2)) < 2e-2 * scale


@pytest.mark.parametrize("helfrich", [False, True])
def test_jacobian_matches_finite_differences_with_curvature_dependent_moments(helfrich):
    """ζ'_c, ζ̃_c (and Helfrich's κ, κ_g, C0 with its tension f g⁻¹) by HHJ: the
    compliance's moduli J (a, b) and σ_a with the part linear in the cells' κ taken out
    depend on u; the Jacobian is the residual's derivative, deformed (the plates of the
    tests above, whose forms it shares)."""
    problem, _, _ = _curved_moment_plate(1e-6, helfrich)
    _deform(problem)
    assert _jacobian_check(_solver_view(problem)) < 1e-6
