"""A quasi-static shell problem: surface, laws, edge conditions and loads → residual → SNES.

    problem = ShellProblem(surface, laws=[HookeanShell.koiter(E, nu, h)],
                           boundary=[Clamped(LEFT)], loads=[LineMoment(RIGHT, M)])
    problem.solve_continuation(targets=[0.25, 0.5, 1.0])

The residual is assembled from `forms` (virtual work, label ``VirtualWork2``) and the
Jacobian is its derivative. The load factor (``problem.load_factor``) multiplies every load.
"""

from __future__ import annotations

import contextlib
import numbers
from dataclasses import dataclass

import dolfinx
import numpy as np
import ufl
from petsc4py import PETSc

from fenics_active import compat, fields, meshes, solvers
from fenics_active.forms import InteriorPenalty, internal_work_density, membrane_work_density
from fenics_active.kinematics import ShellState
from fenics_active.laws import combine
from fenics_active.laws.base import (
    CurvatureStiffening,
    Hyperelastic,
    RateBending,
    RateTorque,
    TorqueStiff,
    as_ufl,
    membrane_moduli,
)
from fenics_active.loads import LineForce, LineMoment, PointForce, SurfaceForce
from fenics_active.loads import check as check_load
from fenics_active.regge import ReggeMembrane


@dataclass
class Measures:
    dx: ufl.Measure
    ds: ufl.Measure
    reference_normal: ufl.core.expr.Expr


# The default method for laws with an elastic membrane (E1, E2), chosen from the
# work-precision chart (README, "The default method"): P3 C0-IP bending with the membrane
# strain in Regge_2. Laws without one (fluid, viscous, active only) get P2 with nothing to
# interpolate, the degree their cases are validated at.
_DEFAULTS = {"membrane": "regge", "degree": 3, "bending": "c0ip"}


@contextlib.contextmanager
def method_defaults(
    membrane: str | None = None, degree: int | None = None, bending: str | None = None
):
    """Inside, problems that do not choose get ``membrane`` and/or ``degree`` (where their
    laws have an elastic membrane and, for the membrane, no reduced integration), and the
    problems built by `shell` without a ``bending`` get ``bending``:
    ``fenics-active validate --membrane plain`` (or ``--bending hhj``) runs every case so."""
    saved = dict(_DEFAULTS)
    if membrane is not None:
        _DEFAULTS["membrane"] = membrane
    if degree is not None:
        _DEFAULTS["degree"] = degree
    if bending is not None:
        if bending not in ("c0ip", "hhj"):
            raise ValueError(f"bending must be 'c0ip' or 'hhj', got {bending!r}")
        _DEFAULTS["bending"] = bending
    try:
        yield
    finally:
        _DEFAULTS.update(saved)


def defaults() -> dict:
    """The present defaults: {"membrane": ..., "degree": ...} (see `method_defaults`)."""
    return dict(_DEFAULTS)


def shell(surface, laws, *, bending: str | None = None, **keywords):
    """A quasi-static shell problem by its bending discretisation: ``"c0ip"`` is
    `ShellProblem` (C0 interior penalty, every law and solver), ``"hhj"`` is
    `hhj_shell.HHJShell` (moments in the HHJ space: no penalty; one isotropic Hookean law,
    with H1, and laws of tensions, normal torques and moments such as active ones, load,
    constraints and arc-length continuation; ``measure``, its bending measure); None:
    the default (`method_defaults`, "c0ip"). ``keywords`` go to
    the chosen class."""
    bending = bending or _DEFAULTS["bending"]
    if bending == "c0ip":
        return ShellProblem(surface, laws, **keywords)
    if bending == "hhj":
        from fenics_active.hhj_shell import HHJShell

        unknown = set(keywords) - {
            "boundary",
            "loads",
            "degree",
            "membrane",
            "quadrature_degree",
            "prefix",
            "options",
            "mixed_newton",
            "constraints",
            "measure",
        }
        if unknown:
            raise ValueError(f"bending='hhj' does not take {sorted(unknown)}")
        return HHJShell(surface, laws, **keywords)
    raise ValueError(f"bending must be 'c0ip' or 'hhj', got {bending!r}")


def _elastic(laws) -> bool:
    return any(membrane_moduli(law) is not None for law in laws)


def default_degree(laws) -> int:
    """The displacement degree a problem of ``laws`` gets when it does not choose one."""
    return _DEFAULTS["degree"] if _elastic(laws) else 2


def _default_membrane(laws, membrane_quadrature_degree):
    if membrane_quadrature_degree is not None:
        return "plain"
    return _DEFAULTS["membrane"] if _elastic(laws) else "plain"


def _membrane_split(laws, membrane, membrane_quadrature_degree):
    """(laws, None) for ``membrane="plain"``; for ``"regge"`` the laws without their elastic
    membrane and its summed moduli (E1, E2). ``membrane=None``: see `method_defaults`."""
    laws = list(laws)
    if membrane is None:
        membrane = _default_membrane(laws, membrane_quadrature_degree)
    if membrane == "plain":
        return laws, None
    if membrane != "regge":
        raise ValueError(f"membrane must be 'plain' or 'regge', got {membrane!r}")
    if membrane_quadrature_degree is not None:
        raise ValueError("membrane='regge' and membrane_quadrature_degree exclude each other")
    kept, moduli = [], []
    for law in laws:
        split = membrane_moduli(law)
        if split is None:
            kept.append(law)
            continue
        moduli.append(split)
        rest = law.without_membrane()
        if rest is not None:
            kept.append(rest)
    if not moduli:
        raise ValueError("membrane='regge' needs a law with an elastic membrane (E1, E2)")
    E1, E2 = moduli[0]
    for a, b in moduli[1:]:
        E1, E2 = E1 + a, E2 + b
    return kept, (E1, E2)


def edge_stiffness(mesh, scales):
    """The sum of edge stiffnesses ``scales``, zeros left out: a Constant for numbers (new
    moduli reuse the compiled form), a UFL expression, or None if nothing is left."""
    scales = [s for s in scales if not (isinstance(s, (int, float)) and s == 0)]
    if not scales:
        return None
    total = sum(scales[1:], scales[0])
    if isinstance(total, (int, float)):
        return dolfinx.fem.Constant(mesh, PETSc.ScalarType(total))
    return total


class Closes:
    """``close`` and ``with`` for a problem that owns a solver (`solvers.NewtonSolver.close`):
    ``with shell(...) as problem:`` destroys its PETSc objects at the end of the block, on
    every rank at the same point of the program."""

    def close(self) -> None:
        """Destroy the solver's PETSc objects now (collective)."""
        self.solver.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class ShellProblem(Closes):
    """Displacement u in P``degree`` vectors on the surface.

    Defaults (`defaults`): for laws with an elastic membrane (E1, E2) ``degree=3`` and
    ``membrane="regge"``, the strain of that membrane energy interpolated into the Regge
    space of degree − 1 (`regge`), which removes membrane locking on triangles (the
    work-precision chart's choice, README); for other laws P2 and nothing to interpolate.
    ``membrane="plain"`` keeps the displacement strain: P2 then membrane-locks on thin curved
    shells (R/t ≳ 100, benchmarks/results/locking.csv), P3 mildly. ``membrane_quadrature_
    degree`` integrates the plain membrane work with a lower rule (reduced integration):
    measured to delay P2's locking, not to cure it. ``linear=True``: the linear response
    about the (stress-free) mesh, one Newton step with the Jacobian at rest built from a
    smaller kernel (`_tangent_at_rest`), factorised by MUMPS' LDLᵀ unless ``options`` say
    otherwise (`symmetric_jacobian`)."""

    def __init__(
        self,
        surface,
        laws,
        boundary=(),
        loads=(),
        degree=None,
        penalty=None,
        prefix="shell_",
        options=None,
        quadrature_degree=None,
        constraints=(),
        reference=None,
        rest=None,
        kink_reference=None,
        dt=None,
        membrane_quadrature_degree=None,
        membrane=None,
        mixed_newton=True,
        linear=False,
    ):
        laws = list(laws)
        if degree is None:
            degree = default_degree(laws)
        # UFL's own estimate for these nonlinear integrands is far too high (slow kernels):
        # 2 × the displacement degree is the standard choice for quadratic shells
        if not (isinstance(degree, numbers.Integral) and degree >= 2):
            raise ValueError(
                f"displacement degree must be an integer >= 2, got {degree!r}: with P1 the "
                "curvature vanishes inside cells and C0 interior penalty degenerates to a "
                "hinge penalty on the edges (use degree=2 or 3)"
            )
        for name, q in (
            ("quadrature_degree", quadrature_degree),
            ("membrane_quadrature_degree", membrane_quadrature_degree),
        ):
            if q is not None and not (isinstance(q, numbers.Integral) and q >= 1):
                raise ValueError(f"{name} must be a positive integer, got {q!r}")
        quadrature_degree = quadrature_degree or 2 * degree
        mesh = surface.mesh
        for condition in boundary:  # a missing edge tag is named before any form is built
            if getattr(condition, "tag", None) is not None:
                surface.facets(condition.tag)
        for load in loads:
            check_load(load, surface)
        given = laws
        laws, membrane_moduli = _membrane_split(laws, membrane, membrane_quadrature_degree)
        self.surface, self.mesh, self.laws = surface, mesh, laws
        self.boundary, self.loads = list(boundary), list(loads)
        self.V = meshes.vector_space(mesh, degree)
        self.u = dolfinx.fem.Function(self.V, name="displacement")
        self.v = ufl.TestFunction(self.V)
        self.state = ShellState(
            mesh, self.u, X=reference, rest=rest, dt=dt, kink_reference=kink_reference
        )
        self.load_factor = dolfinx.fem.Constant(mesh, PETSc.ScalarType(0.0))
        self.penalty = penalty or InteriorPenalty()
        if self.penalty.cell_diameter is None:
            self.penalty.cell_diameter = meshes.cell_diameter(mesh)
        if self.penalty.cell_height is None and dt is not None:
            self.penalty.cell_height = meshes.cell_heights(mesh)
        md = {"quadrature_degree": quadrature_degree}
        self._membrane_md = None
        if (
            membrane_quadrature_degree is not None
            and membrane_quadrature_degree != quadrature_degree
        ):
            self._membrane_md = {"quadrature_degree": int(membrane_quadrature_degree)}
        N = meshes.reference_normal(mesh)
        self.measures = Measures(
            ufl.dx(domain=mesh, metadata=md),
            ufl.ds(domain=mesh, subdomain_data=surface.facet_tags, metadata=md),
            N,
        )
        self.stresses = combine(self.laws, self.state)
        self.linear = bool(linear)
        # for output: every law's t̄ and m̄, the membrane handed to `regge` included (at the
        # displacement's own strain, which its Regge interpolation differs from by the
        # interpolation error); before stop 29 the written tension left that membrane out
        self.output_stresses = (
            self.stresses if membrane_moduli is None else combine(given, self.state)
        )
        self.residual = self._residual(N, md)
        tangent = None
        if self.linear:
            self._check_linear(constraints, reference, rest)
            tangent = self._tangent_at_rest(N, md)
        self.constraints = [c.bind(self.state, self.measures.dx) for c in constraints]
        for c in self.constraints:
            self.residual += c.work(self.state, self.v)
        one_step = {"snes_type": "ksponly"} if self.linear else {}
        ldlt = {"pc_type": "cholesky"} if self.linear else {}
        options = {**ldlt, **(options or {}), **one_step}
        self._options = dict(options)
        bcs = [bc for b in self.boundary for bc in b.dirichlet(self.V, surface)]
        self.bcs = bcs
        self.operators = []
        if membrane_moduli is not None:
            E1, E2 = (as_ufl(m, mesh) for m in membrane_moduli)
            self.operators.append(
                ReggeMembrane(
                    self.state, self.V, E1, E2, quadrature_degree, bcs, mixed=mixed_newton
                )
            )
        self._point = [p.nodal(self.V) for p in self.loads if hasattr(p, "nodal")]
        # weakly: the solver is the problem's own, and a cycle would outlive a `del`
        nodal = solvers.weakly(self._nodal_vector) if self._point else None
        args = (prefix, options, nodal, self.operators)
        if self.constraints:
            self.solver = solvers.ConstrainedNewtonSolver(
                self.residual, self.u, self.constraints, bcs, *args
            )
        else:
            self.solver = solvers.NewtonSolver(self.residual, self.u, bcs, *args, jacobian=tangent)
        # a quasi-static residual does not change when the surface is translated (friction
        # and the other rate terms of a flow do): `solvers.NewtonSolver.round_off_floor`
        self.solver.invariant = self.state.dt is None

    def symmetric_jacobian(self) -> bool:
        """Whether the Jacobian is the Hessian of an energy: a quasi-static problem whose
        laws are all hyperelastic (`laws.base.Hyperelastic`), with the symmetrising edge
        terms, whose loads are dead forces or line moments (the work M δφ of a moment is the
        variation of M φ). The edge terms are then the variation of {m̄_μμ λ}(θ − θ0) +
        β D/(2h) (θ − θ0)², and the Regge membrane's operator is symmetric too (measured to
        2.1e-16). Such a Jacobian may be factorised by MUMPS' LDLᵀ, ``options={"pc_type":
        "cholesky"}``: 0.61–0.63 of LU's time on the P3 pinched cylinder (7,203 and 15,987
        dofs). It is the default of ``linear=True`` (one factorisation, the cost of a large
        linear solve) since stop 33, when a factorisation that fails is done again by LU
        (`solvers.newton.ROBUST_FACTORISATION`): LDLᵀ failed twice on 2–3 ranks in some
        hundred runs (the coarse pinched cylinder, C0-IP at stop 29 and HHJ at stop 33),
        never in serial. Nonlinear problems keep LU."""
        if self.state.dt is not None or not self.penalty.symmetric:
            return False
        dead = (SurfaceForce, LineForce, PointForce, LineMoment)
        if not all(isinstance(load, dead) for load in self.loads):
            return False
        return all(isinstance(law, Hyperelastic) and law.hyperelastic() for law in self.laws)

    def _check_linear(self, constraints, reference, rest):
        if not self.symmetric_jacobian() or self.stresses.normal_torque is not None:
            raise ValueError(
                "linear=True is the response about a stress-free reference: it needs "
                "hyperelastic laws (the isotropic Hookean moduli E1, E2, F1, F2), dead loads or "
                "line moments, a quasi-static problem and the symmetrising edge terms"
            )
        if constraints or reference is not None or rest is not None:
            raise ValueError("linear=True: no constraints, and the mesh as reference and rest")

    def _tangent_at_rest(self, N, md):
        """J₀, the Jacobian at u = 0 built without the terms that vanish there: the operator
        of ``linear=True``, one Newton step from u = 0 (SNES ``ksponly``) with J₀, which is the
        linear response (the residual stays the problem's own: after the step it reports the
        nonlinear remainder, O(u²)).

        At a stress-free reference (t̄ = m̄ = 0 and θ = θ0 at u = 0: hyperelastic laws
        measured from the mesh) the exact Jacobian at u = 0 keeps only the terms in which
        u's derivative falls on a stress or an edge jump: every term in which it falls on a
        variation (δg, δC_i^j, δθ, the area and the edge frame) multiplies a stress or a jump
        that is zero there. UFL cannot see those zeros and differentiates every factor; here
        the residual is built again with its variations on a second displacement that is
        zero (`_residual`'s ``vary``), differentiated in u alone, and both are set to 0
        afterwards. The same matrix to round-off (tests/test_solvers.py) from kernels that
        evaluate the reference's geometry alone. Loads enter by their work at u = 0 (a line
        moment: M δφ at the reference, no load stiffness)."""
        zero = dolfinx.fem.Function(self.V)
        at_rest = ShellState(self.mesh, zero)
        tangent = ufl.derivative(
            self._residual(N, md, vary=at_rest), self.u, ufl.TrialFunction(self.V)
        )
        origin = ufl.zero(*self.u.ufl_shape)
        return ufl.replace(tangent, {self.u: origin, zero: origin})

    def _has_rest(self, law) -> bool:
        """Does the law's edge stiffness pull towards the rest surface? Elastic laws do;
        in a time-dependent problem a law without a rest state (a fluid membrane: Helfrich)
        does not: a fluid has no rest shape, so its D penalises the kinks themselves, the
        departure from a smooth surface (`smooth_bending_scale`), not their departure from
        the first mesh."""
        return self.state.dt is None or getattr(law, "needs_rest", False)

    def bending_scale(self):
        """D of the edge penalty on the jump against the rest surface: Σ of the bending
        stiffnesses of the laws with a rest state (`_has_rest`), plus the curvature
        stiffness of active moments (a number, or a UFL expression when active moments
        depend on the curvature)."""
        D = sum(law.bending_scale() for law in self.laws if self._has_rest(law))
        for law in self.laws:
            extra = (
                law.curvature_stiffness(self.state)
                if isinstance(law, CurvatureStiffening)
                else None
            )
            if extra is not None:
                D = D + extra
        return D

    def rate_bending_scale(self):
        """D of the edge penalty on the kinks' change over a step (None in quasi-static
        problems and without bending viscosities): Σ η_c/dt of the viscous laws."""
        scales = [
            law.rate_bending_scale(self.state) for law in self.laws if isinstance(law, RateBending)
        ]
        scales = [s for s in scales if not (isinstance(s, (int, float)) and s == 0)]
        return sum(scales[1:], scales[0]) if scales else None

    def smooth_bending_scale(self):
        """D of the edge penalty on the kinks themselves, against a smooth surface (None in
        quasi-static problems): the bending stiffness of the laws without a rest state."""
        fluid = sum(law.bending_scale() for law in self.laws if not self._has_rest(law))
        if isinstance(fluid, (int, float)):
            return dolfinx.fem.Constant(self.mesh, PETSc.ScalarType(fluid)) if fluid > 0 else None
        return fluid

    def torque_scale(self):
        """H of the edge penalty on the in-plane rotation's jump against the rest surface:
        Σ of the laws' normal-torque stiffnesses (``torque_scale()``, H1 of a Hookean shell),
        a Constant, a UFL expression or None."""
        scales = [law.torque_scale() for law in self.laws if isinstance(law, TorqueStiff)]
        return edge_stiffness(self.mesh, scales)

    def rate_torque_scale(self):
        """H of the edge penalty on the jump's change over a step (None in quasi-static
        problems): Σ λ/dt of the viscous laws (``rate_torque_scale(state)``)."""
        scales = [
            law.rate_torque_scale(self.state) for law in self.laws if isinstance(law, RateTorque)
        ]
        return edge_stiffness(self.mesh, scales)

    def _residual(self, N, md, vary=None):
        """The residual; with ``vary`` (a state) its variations, area and edge frames taken
        on ``vary``'s geometry while the stresses and edge jumps stay those of u
        (`_tangent_at_rest`)."""
        s, st, v, ms = self.state, self.stresses, self.v, self.measures
        geo = vary or s
        reduced = self._membrane_md is not None
        density = internal_work_density(geo, st, v, membrane=not reduced)
        R = density * geo.cur.area_ratio * ms.dx if density is not None else 0
        membrane = membrane_work_density(geo, st, v) if reduced else None
        if membrane is not None:
            reduced_dx = ufl.dx(domain=self.mesh, metadata=self._membrane_md)
            R += membrane * geo.cur.area_ratio * reduced_dx
        D, D_rate = self.bending_scale(), self.rate_bending_scale()
        penalties = {"D_rate": D_rate, "D_smooth": self.smooth_bending_scale()}
        if isinstance(D, (int, float)):  # a Constant: new moduli reuse the compiled form
            D = dolfinx.fem.Constant(self.mesh, PETSc.ScalarType(D)) if D > 0 else None
        dS = ufl.dS(domain=self.mesh, metadata=md)
        R += self.penalty.interior(s, st.moment, v, D, N, dS, **penalties, vary=vary)
        for b in self.boundary:
            if b.prescribes_rotation:
                target = lambda geom, b=b: b.target_normal(s, geom)  # noqa: E731
                edge = ms.ds(b.tag)
                R += self.penalty.constrained(
                    s, st.moment, v, D, N, target, edge, **penalties, vary=vary
                )
        if st.normal_torque is not None:
            H, H_rate = self.torque_scale(), self.rate_torque_scale()
            R += self.penalty.torque_terms(
                s, st.normal_torque, v, H, N, dS, ms.ds, self.boundary, H_rate
            )
        for load in self.loads:
            if hasattr(load, "work"):
                factor = self.load_factor if getattr(load, "scaled", True) else 1.0
                R -= factor * load.work(geo, v, ms)
        return R

    def _nodal_vector(self):
        b = compat.create_vector(self.solver.F)
        with b.localForm() as local:
            local.set(0.0)
        bs, nowned = self.V.dofmap.index_map_bs, self.V.dofmap.index_map.size_local
        for dofs, force in self._point:
            owned = dofs[dofs < nowned]
            for k in range(bs):
                b.array[owned * bs + k] += float(self.load_factor.value) * force[k]
        return b

    def set_load_factor(self, value: float) -> None:
        self.load_factor.value = value

    def solve(self) -> solvers.SolveReport:
        return self.solver.solve()

    def continuation(self, set_parameter=None, control=None, log=None, checkpoint=None):
        """A `solvers.Continuation` on the load factor (or on ``set_parameter``); with
        ``checkpoint`` (a path) it writes its state there at every target and
        ``run(..., restart=True)`` continues from it."""
        return solvers.Continuation(
            self.solver,
            set_parameter or self.set_load_factor,
            control or solvers.StepControl(),
            log=log,
            checkpoint=checkpoint,
        )

    def arclength(self, control=None, log=None, prefix=None, options=None):
        """A `solvers.ArcLength` on the load factor from the present state: the
        equilibrium path through limit points (snap-through). Its SNES options live under
        ``PREFIX arc_`` (default: the problem's prefix + ``arc_``)."""
        if self.constraints:
            raise ValueError("arc-length continuation of a constrained problem is not supported")
        if self.linear:
            raise ValueError("arc-length continuation of a linear problem (linear=True)")
        solver = solvers.ArcLengthSolver(
            self.residual,
            self.u,
            self.set_load_factor,
            float(self.load_factor.value),
            self.bcs,
            prefix or self.solver.prefix + "arc_",
            {**self._options, **(options or {})},
            self._nodal_vector if self._point else None,
            self.operators,
        )
        return solvers.ArcLength(solver, control or solvers.ArcLengthControl(), log=log)

    def position(self) -> dolfinx.fem.Function:
        """The deformed position x = X + u as a Function of the displacement space."""
        x = dolfinx.fem.Function(self.V, name="position")
        x.interpolate(self.state.X)
        x.x.array[:] += self.u.x.array
        return x

    def set_displacement(self, f) -> None:
        """Interpolate ``f`` (a callable of the points, as `dolfinx.fem.Function.interpolate`
        takes) into the displacement unknown: a start or a prestressed state."""
        self.u.interpolate(f)

    def displacement_of(self, w):
        """The displacement part of ``w``, a function or argument of the unknowns' space
        (here the displacement itself; `hhj_shell.HHJShell`: the first of (u, σ))."""
        return w

    def evaluate(self, point) -> np.ndarray:
        """u at ``point`` (a 3-vector on the surface), the same on every rank."""
        return fields.evaluate(self.u, point)
