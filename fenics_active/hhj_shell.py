"""The nonlinear Koiter shell by Hellan–Herrmann–Johnson moments: no interior penalty, no
membrane locking, any number of ranks.

Neunteufel & Schöberl, "The Hellan-Herrmann-Johnson method for nonlinear shells", Computers &
Structures 225 (2019) 106109, with the membrane strain interpolated into Regge ("Avoiding
membrane locking with Regge interpolation", CMAME 373 (2021) 113524). `hhj.LinearHHJShell`
is its linearisation about the reference surface (tested: the Jacobian of this module at
u = 0 is that matrix).

Unknowns on a triangulated surface (geometry order g ≤ 2), degree k ≥ 2: the displacement
u ∈ [P_k]³ (C0) and the moment σ ∈ HHJ_{k−1} (tangential symmetric tensors of the reference
surface whose normal–normal component σ_μμ is single-valued on every edge), solved for as
σ = D s with D = F1 + F2 so that all blocks scale alike. The solution is a
stationary point of

    Π(u, σ) = W_m(u) + b(σ, u) − ½ ∫ σ : 𝒞⁻¹ σ dS − λ W_ext(u),
    b(σ, u) = Σ_T ∫_T σ : κ_T(u) dS + Σ_E ∫_E σ_μμ (θ_E(u) − θ_E(0)) ds,

on the reference surface (dS, ds its area and length), with
- κ_T = E^i (C_ij − C⁰_ij) E^j inside each cell: C_ij = −n·∂_i∂_j x the curvature tensor
  (`geometry.SurfaceGeometry`, the paper's sign: a sphere with outward normal has C = g/R) in
  the cell's reference coordinates, C⁰ that of the reference surface, E^i the reference dual
  basis (a tangential tensor of the reference surface);
- θ_E the signed angle between the normals of the two cells of an interior edge
  (`geometry.edge_angle`, the sign of C_μμ: the distributional curvature θ μ⊗μ δ_E that a
  C0 surface carries on its edges), and on a clamped or symmetry edge the angle from the cell
  normal to the prescribed one (`boundary`), minus its value on the reference surface;
- 𝒞 κ = F1 κ + F2 tr(κ) P, P = I − N ⊗ N the reference projector: the bending law of
  `laws.HookeanShell` (label ``ElasticConstitutiveEquationmij``; Koiter's F1 = D(1 − ν),
  F2 = D ν), so that σ = 𝒞 κ in the smooth limit, the bending moment; with other laws of
  moments (the active torque ζ_c Δμ of `laws.ActiveSurface`, label
  ``ConstitutiveEquationmij``) the σ rows get + ∫ ŝ : 𝒞⁻¹σ_a, so that σ = 𝒞 κ + σ_a, with
  σ_a = J e_i m^{ij} e_j their moment m̄^i_j with its index raised (m^{ij} = m̄^i_k g^{kj}
  by the current metric with the covariant measure, by the rest metric G with the mixed one,
  below) on the reference tangents e_i, per reference area (J = dS/dS_0). σ_a is not
  varied in the u rows: active moments have no potential, the residual is not a
  derivative there, and the Jacobian is the residual's;
- W_m the Hookean membrane energy of the Green–Lagrange strain, E1/2 |ε|² + E2/2 (tr ε)² (the
  same law's E1, E2; `laws.HookeanShell.koiter`: E1 = E t/(1 + ν), E2 = E t ν/(1 − ν²)), by
  default with ε
  interpolated cell by cell into Regge_{k−1} (`regge.ReggeMembrane`; ``membrane="plain"``
  keeps ε itself, which locks on thin curved shells);
- the tensions t̄ and normal torques m_n of the other laws (an active tension ζ Δμ, the
  Hookean law's own H1, Helfrich's γ) enter the u rows as in `forms`, ∫ (t̄^{ij} δg_ij/2 +
  m_n^i ε^j_k δΓ^k_ij/2) dS with the displacement's own strain, and m_n with the C0 edge
  terms of the in-plane rotation's jump (`forms.InteriorPenalty.torque`, penalised by H1;
  mirrored on symmetry edges): the in-plane rotation is a displacement field here as there,
  so only the bending moments change discretisation (case normal-torque by either method:
  the same displacements to 1e-12, 13.6 % off without the edge terms).

Stationarity in σ gives 𝒞⁻¹σ = κ(u) in the HHJ sense (cell curvature and edge kinks
together, tested against every σ), in u the virtual work of the moment on the distributional
curvature: no penalty, no mesh-dependent parameter. The edge angle is an atan2 of the two
normals, smooth through any rotation, so the end of a strip may roll through 2π.

Edge conditions: the displacement conditions of `boundary` hold strongly. Where the rotation
is prescribed (Clamped, Symmetry) the edge term is kept, which imposes the normal weakly, and
σ_μμ is free. A `loads.LineMoment` M on an edge is σ_μμ = λ M there (essential), its edge
term the angle from the reference normal: its work is then M times the edge's rotation, as in
`loads.LineMoment`. On every other boundary edge σ_μμ = 0 and the term drops out.

Up-down coupling (the Hookean moduli of class UD, label ``ElasticConstitutiveEquationtij``
and ``ElasticConstitutiveEquationmij``): K1, K2 make a moment of the strain, K1 U + K2 tr(u)
G⁻¹, which enters σ_a like an active moment (σ rows), and G1, G2 a tension of the curvature
change, which enters the u rows at the curvature the moment carries, κ = 𝒞⁻¹(σ − σ_a)
(`_MomentCurvature`): the HHJ curvature of cells and kinks together, where the cells' own
curvature would miss the kinks. With G = K this is the derivative of
Π = W_m + b(σ, u) − ½ (σ − K u) : 𝒞⁻¹ (σ − K u) − λ W_ext, with −½ (σ − K u) : 𝒞⁻¹ (σ − K u)
the partial Legendre transform in κ of ½ F κ² + G u κ (in one dimension: its σ row gives
σ = F κ + K u, its u row the tension E u + K (σ − K u)/F = E u + G κ). The default measure
is then "mixed", the law's own (tests/test_hhj_shell.py: a pulled free sheet curls by the
exact curvature, by either method, and the Jacobian against finite differences).

Moments linear in the curvature (`laws.base.CurvatureMoment`: the active ζ'_c, ζ̃_c of
label ``ConstitutiveEquationmij``, m̄ = Δμ [(ζ'_c − ζ̃_c) C_k^k I + 2 ζ̃_c g⁻¹C]): the
law's m̄ at the rest curvature stays in σ_a (m̄ less a κᵀ + b tr(κ) I at the cells' κ,
an identity, since m̄ is linear in C), and the rest, a stiffness (a, b) = (2 ζ̃_c Δμ,
(ζ'_c − ζ̃_c) Δμ), goes into the compliance: 𝒞' has the moduli F1 + J a, F2 + J b, and the
σ rows read b(ŝ, u) − ∫ ŝ : 𝒞'⁻¹(σ − σ_a) (`_curvature_moduli`), so that the stiffness sees
the edge kinks. With the mixed measure this is the law itself: J e (a κᵀ + b tr κ I) G⁻¹ eᵀ
is J (a ambient(c) + b tr(c) P) up to an antisymmetric part that no symmetric moment sees;
with the covariant measure it is refused. 𝒞' must stay positive (F1 + 2 ζ̃_c Δμ > 0,
F1 + 2 F2 + 2 ζ'_c Δμ > 0: checked where Δμ is a number or Constant at construction, not
after it changes); where it is not, the shell has no stable state for a mixed method. Not
varied in u, like every active moment: the Jacobian is the residual's derivative
(tests/test_hhj_shell.py: a free plate bends by the exact stiffened moduli by either method;
a sphere holding its volume balances ζ'_c's moment, 0.962 of −2M/R² at h = R/4, where its
coarse cells miss the curvature in the kinks, as C0-IP's do). Helfrich's κ and κ_g take the
same path ((a, b) = (−2κ_g, 2(κ + κ_g)), `laws.Helfrich.curvature_moduli`; C0's moment
−4κ C0 δ and the moment at the rest curvature in σ_a), its tension f g⁻¹ enters the
displacement rows at the cells' curvature, as in `forms` (tests: the plate by the exact
stiffened moduli to 2.4e-10; a sphere holding its volume has p = −8κ C0/R², whatever κ_g,
to 5.1e-3 of 8κ/R³ at h = R/4). Helfrich alone (a fluid membrane, no Hookean F1 > 0) is
refused: HHJ needs one HookeanShell, and a stable compliance (F1 − 2κ_g > 0).

Chiral and odd Hookean moduli (classes C and PC, stop 35) take the up-down moduli's paths:
K_C's moment of the strain −K_C P(u) in σ_a, G_C's tension G_C P(c) at the moment's
curvature, E_PC's tension at the displacement's strain and H_C, H̄_C, H_PC's normal torques
beside H1 in the displacement rows, as in `forms`; the odd bending modulus F_PC, which does
no work on a curvature of its own kind and so cannot be in the Lagrangian, is in the σ rows'
compliance 𝒞'⁻¹ (`_compliance`: P(κ) = κR − Rκ, R = [n]×, inverted in closed form). Tests:
a free sheet under an end moment and tension shears and twists by the exact uniform state
of the linear law (1.4e-5 of the corner displacement at loads of 1e-6, ∝ the loads, by HHJ
and C0-IP alike; F_PC alone turns 98 % of it into a twist); the Jacobian against finite
differences with all seven on a curved sector.

The active odd moment ζ_PC Δμ P(C) is linear in C too (`laws.base.OddCurvatureMoment`):
its value at the rest curvature stays in σ_a and its stiffness J ζ_PC Δμ joins F_PC in the
compliance (the chiral sheet with ζ_PC in place of F_PC: the same 1.4e-5, by either method).

Departures from `forms` (the C0-IP residual of every law): this is the Hookean shell of
every symmetry class with tensions, normal torques and moments of other laws that add no
bending stiffness of their own beyond the ones above (ζ_c validated, case active-hinge;
refused: laws with a bending stiffness of their own that is not linear in the curvature and
viscous laws).

Bending measure (``measure``): "covariant" is Koiter's C_ij − C⁰_ij (that of Neunteufel &
Schöberl 2019), σ^{ij} paired with δC_ij; "mixed" is the paper's c_ij = (G_ik κ_j^k +
G_jk κ_i^k)/2 of κ_i^j = C_i^j − C⁰_i^j (label ``ElasticConstitutiveEquationmij``, the
measure of `laws.HookeanShell` by C0-IP), which pairs σ_a with δC_i^j as the paper's
virtual work pairs m̄^i_j (`_cell_measure`; the kinks keep their angle: their share of the
difference, a curvature times the strain, vanishes with h). The difference
m̄^i_j C_ik δg^{kj} is a membrane term of order curvature × moment: of relative order t²/L²
for the elastic moment F κ, but not for an active moment, which does not scale with t: a
sphere holding its volume under a uniform active moment M has the pressure −2M/R² with the
mixed measure (the paper's) and +2M/R² with the covariant one (tests/test_hhj_shell.py).
The default is therefore "mixed" where other laws supply a moment and "covariant" for the
Hookean shell alone (every HHJ number of the README before stop 27). On the ventral
furrow's scene (benchmarks/furrow_methods.py) the mixed measure agrees with C0-IP to 0.03 %
in depth at Δμ = 0.3 and 0.24 % at 0.9 on the same cells. On a flat reference the two
measures agree to first order in the strain and differ by O(t²/L²) at large rotation:
rolled up by an end moment, a strip shortens with the covariant measure and lengthens with
the mixed one, and either way its end turns by slightly more than 2π at m = 1: the covariant
tip stops 4.572e-4 L short of the clamp (docs/derivations/rollup_covariant.py; mixed: 4.567e-4 L,
docs/derivations/rollup_extensible.py), against E1's inextensible reference. The measure
b_ij/J − B_ij of the anchor's repository (J the area ratio) was tried: on a strip with free
long edges it widens the strip instead (ε_yy = D k²/A, measured 2.24e-4) and misses E1 by as
much (4.56e-4 L); the anchor holds its long edges (u_y = 0), where it is exact.
"""

from __future__ import annotations

import copy
import numbers

import basix
import basix.ufl
import dolfinx
import numpy as np
import ufl
from petsc4py import PETSc
from ufl.corealg.traversal import traverse_unique_terminals

from fenics_active import compat, fields, meshes, solvers
from fenics_active.forms import InteriorPenalty, internal_work_density
from fenics_active.geometry import (
    angle_between,
    boundary_edge_tangent,
    curvature_by_area,
    edge_angle,
)
from fenics_active.hhj import measures
from fenics_active.kinematics import ShellState
from fenics_active.laws import HookeanShell
from fenics_active.laws.base import (
    CurvatureMoment,
    CurvatureStiffening,
    OddCurvatureMoment,
    Stresses,
    TorqueStiff,
    combine,
)
from fenics_active.loads import LineForce, LineMoment, PointForce, SurfaceForce, check
from fenics_active.problem import Closes, defaults, edge_stiffness
from fenics_active.regge import ReggeMembrane

_LOADS = (SurfaceForce, LineForce, PointForce, LineMoment)
# the Hookean moduli HHJ hands to parts of their own (`_part`, module docstring): moments of
# the strain (up-down K1, K2 and chiral K_C: σ_a), tensions of the curvature change (G1, G2,
# G_C: at the moment's curvature), normal torques and the odd tension of the strain (the
# displacement rows, as `forms`)
_STRAIN_MOMENT, _CURVATURE_TENSION = ("K1", "K2", "K_C"), ("G1", "G2", "G_C")
_TORQUE, _STRAIN_TENSION = ("H1", "H_C", "H_bar_C", "H_PC"), ("E_PC",)


def _part(law: HookeanShell, names) -> HookeanShell | None:
    """``law`` with only its moduli among ``names`` (None if it has none), its symmetry
    class kept (as `laws.HookeanShell.without_membrane`)."""
    moduli = {k: v for k, v in law.moduli.items() if k in names}
    if not moduli:
        return None
    part = copy.copy(law)
    part.moduli = moduli
    return part


def _number(expr) -> float | None:
    """The value of a UFL scalar made of numbers and scalar Constants, or None if it has
    other terminals (a Function, a coordinate)."""
    expr = ufl.as_ufl(expr)
    terminals = list(traverse_unique_terminals(expr))
    constants = [t for t in terminals if isinstance(t, ufl.Constant)]
    numbers_only = all(
        isinstance(t, (ufl.Constant, ufl.constantvalue.ConstantValue)) for t in terminals
    )
    if not numbers_only or any(np.size(c.value) != 1 for c in constants):
        return None
    return float(expr((), {c: float(c.value) for c in constants}))


class _MomentCurvature:
    """``state`` with the curvature change that the moment carries in place of the cells'
    own: c_ij = e_i · 𝒞⁻¹(σ − σ_a) · e_j (``lowered``, e_i the reference tangents), the
    inverse of `_cell_measure`'s ``rest.ambient``; κ_i^j = c_ik G^{kj}. For laws of the
    curvature that must see the edge kinks too (G1, G2)."""

    def __init__(self, state, lowered):
        self._state, self._lowered = state, lowered
        self.bending_strain = lowered * state.rest.g_inv

    def __getattr__(self, name):
        return getattr(self._state, name)

    def lowered_bending_strain(self):
        return self._lowered


class HHJShell(Closes):
    """The nonlinear HHJ Koiter shell on ``surface`` (a `meshes.Surface` of triangles).

    ``laws``: one `laws.HookeanShell` with moduli E1, E2, F1, F2 given as numbers (e.g.
    ``HookeanShell.koiter(E, nu, t)``) and optionally H1, G1, G2, K1, K2, and laws of
    tensions, normal torques and moments that do not depend on the curvature (e.g.
    ``ActiveSurface(dmu, zeta=..., zeta_c=...)``); ``boundary``: Clamped, SimplySupported,
    Symmetry, Pinned; ``loads``: SurfaceForce, LineForce, PointForce (dead) and LineMoment,
    all scaled by the load factor; ``membrane``: "regge" (default) or "plain"; ``measure``:
    "covariant" or "mixed" (module docstring; default: "mixed" where other laws supply a
    moment, else "covariant"); ``constraints``: as `problem.ShellProblem`'s. The interface
    of `problem.ShellProblem` that continuation, the demos and the validation cases use:
    ``solver`` (a `solvers.NewtonSolver` under ``prefix``), ``set_load_factor``, ``solve``,
    ``continuation`` (with checkpoints: u by node, σ recovered, `recover_moment`),
    ``evaluate``, ``position``, ``state`` and ``output_stresses`` (`io.ShellOutput`);
    `problem.shell` chooses between the two.
    """

    def __init__(
        self, surface, laws, boundary=(), loads=(), degree=None, membrane=None,
        quadrature_degree=None, prefix="hhj_", options=None, mixed_newton=True, constraints=(),
        measure=None,
    ):  # fmt: skip
        degree = 2 if degree is None else degree
        membrane = membrane or defaults()["membrane"]  # `problem.method_defaults`
        if measure not in (None, "covariant", "mixed"):
            raise ValueError(f"bending='hhj': measure 'covariant' or 'mixed', not {measure!r}")
        hookean, self.active = self._split(laws)
        self.moduli = self._moduli(hookean)
        self._hookean = _part(hookean, ("E1", "E2", "F1", "F2", "F_PC"))
        for names in (_TORQUE, _STRAIN_MOMENT, _STRAIN_TENSION):
            part = _part(hookean, names)
            self.active += [part] if part is not None else []
        self._curvature_tension = _part(hookean, _CURVATURE_TENSION)
        self._check(surface, degree, membrane, loads)
        self.mesh, self.surface, self.degree = surface.mesh, surface, degree
        self.boundary, self.loads = list(boundary), list(loads)
        # the moduli as Constants, so that problems that differ only in them (a thickness
        # sweep) share their compiled forms; D = F1 + F2 is the scale of σ (Koiter:
        # E t³/(12(1 − ν²)))
        self._k = {k: dolfinx.fem.Constant(surface.mesh, v) for k, v in self.moduli.items()}
        self.D = self._k["F1"] + self._k["F2"]
        self.quadrature_degree = quadrature_degree or 2 * degree
        cell = self.mesh.basix_cell()
        elements = [
            basix.ufl.element("Lagrange", cell, degree, shape=(3,)),
            basix.ufl.element("HHJ", cell, degree - 1),
        ]
        self.W = dolfinx.fem.functionspace(self.mesh, basix.ufl.mixed_element(elements))
        self.w = dolfinx.fem.Function(self.W, name="u_s")
        self.V = dolfinx.fem.functionspace(self.mesh, ("Lagrange", degree, (3,)))  # of `u`
        self.load_factor = dolfinx.fem.Constant(self.mesh, 0.0)
        self.state = ShellState(self.mesh, ufl.split(self.w)[0])
        self.N = meshes.reference_normal(self.mesh)
        self.other_stresses = self._other_stresses()
        coupled = self.other_stresses.moment is not None or self._curvature_tension is not None
        self.measure = measure or ("mixed" if coupled else "covariant")
        self._moment_moduli = self._curvature_moduli()
        self._odd_moment = self._odd_curvature_modulus()
        self._sigma_bcs = self._moment_bcs()
        self.bcs = self._displacement_bcs() + self._sigma_bcs
        self._held = None  # every displacement dof at its value (`recover_moment`)
        E1, E2 = self._k["E1"], self._k["E2"]
        self.operators = []
        if membrane == "regge":
            self.operators.append(
                ReggeMembrane(
                    self.state, self.W, E1, E2, self.quadrature_degree, self.bcs,
                    unknown=self.w, degree=degree, mixed=mixed_newton,
                )
            )  # fmt: skip
        self.residual = ufl.derivative(self._lagrangian(membrane == "plain"), self.w)
        extras = [e for e in (self._active_moment_residual(), self._other_work()) if e is not None]
        for extra in extras:
            self.residual += extra
        v = self.displacement_of(ufl.TestFunction(self.W))
        self.constraints = [c.bind(self.state, self._measures().dx) for c in constraints]
        for c in self.constraints:
            self.residual += c.work(self.state, v)
        self._points = self._point_dofs()
        options = {**self._factorisation(symmetric=not extras), **(options or {})}
        self._options = options
        args = (self.bcs, prefix, options, self._nodal, self.operators)
        if self.constraints:
            self.solver = solvers.ConstrainedNewtonSolver(
                self.residual, self.w, self.constraints, *args
            )
        else:
            self.solver = solvers.NewtonSolver(self.residual, self.w, *args)
        # quasi-static: the residual does not change when u translates the surface
        # (`solvers.NewtonSolver.round_off_floor`)
        self._u_dofs = np.asarray(self.W.sub(0).collapse()[1], dtype=np.int32)  # u's in w
        self.solver.position_dofs = self._u_dofs
        self.solver.invariant = True

    @staticmethod
    def _factorisation(symmetric):
        """MUMPS' symmetric indefinite LDLᵀ where the Jacobian is symmetric: the derivative
        of the Lagrangian alone (Hookean law, dead loads, LineMoment's σ values, a volume
        constraint's bordered system; the mixed Newton Jacobian of the Regge membrane is
        symmetric too). It factorises in 0.6–0.85 of LU's time (P3 pinched cylinder, P2
        roll-up). Other laws' tensions and the active moments are not assumed symmetric."""
        return {"pc_type": "cholesky"} if symmetric else {}

    @staticmethod
    def _split(laws):
        """(the one HookeanShell, the other laws), refused unless there is exactly one."""
        laws = list(laws)
        hookean = [law for law in laws if isinstance(law, HookeanShell)]
        if len(hookean) != 1:
            names = [type(law).__name__ for law in laws]
            raise ValueError(
                f"bending='hhj' takes one HookeanShell law (and laws of moments), got {names}"
            )
        return hookean[0], [law for law in laws if law is not hookean[0]]

    @staticmethod
    def _moduli(law):
        """E1, E2, F1, F2 and the odd bending modulus F_PC of the Hookean law, numbers (the
        compliance's); the others are taken apart (`_part`: the up-down and chiral
        couplings, the normal torques, the odd tension E_PC)."""
        parts = _STRAIN_MOMENT + _CURVATURE_TENSION + _TORQUE + _STRAIN_TENSION
        moduli = {k: v for k, v in law.moduli.items() if k not in parts}
        for name in ("E1", "E2", "F1", "F2"):
            moduli.setdefault(name, 0.0)
        for name, value in moduli.items():
            if not isinstance(value, numbers.Real):
                raise ValueError(
                    f"bending='hhj': {name} must be a number, got {type(value).__name__}"
                )
        if not moduli["F1"] > 0 or not moduli["F1"] + 2 * moduli["F2"] > 0:
            raise ValueError(f"bending='hhj' needs F1 > 0 and F1 + 2 F2 > 0, got {moduli}")
        return {k: float(v) for k, v in moduli.items()}

    @staticmethod
    def _check(surface, degree, membrane, loads):
        mesh = surface.mesh
        if mesh.basix_cell() != basix.CellType.triangle:
            raise ValueError("bending='hhj' needs a triangle mesh (HHJ and Regge are on triangles)")
        if mesh.geometry.cmap.degree > 2:
            raise ValueError("bending='hhj': geometry order > 2 (the edge rule is not exact)")
        if int(degree) != degree or degree < 2:
            raise ValueError(f"bending='hhj' needs displacements of degree >= 2, got {degree}")
        if membrane not in ("regge", "plain"):
            raise ValueError(
                f"bending='hhj': membrane must be 'regge' or 'plain', got {membrane!r}"
            )
        for load in loads:
            if not isinstance(load, _LOADS):
                names = ", ".join(c.__name__ for c in _LOADS)
                raise ValueError(f"bending='hhj': unsupported load {type(load).__name__} ({names})")
            check(load, surface)

    # the functional ---------------------------------------------------------------------
    def _measures(self):
        return measures(self.surface, self.quadrature_degree)

    def _lagrangian(self, plain_membrane):
        m = self._measures()
        sigma = self.D * ufl.split(self.w)[1]
        E1, E2 = self._k["E1"], self._k["E2"]
        Pi = self._coupling(sigma, m) - ufl.inner(self._compliance(sigma), sigma) / 2 * m.dx
        if plain_membrane:
            eps, G_inv = self.state.strain, self.state.rest.g_inv
            energy = (
                E1 / 2 * ufl.inner(G_inv * eps, eps * G_inv) + E2 / 2 * ufl.inner(G_inv, eps) ** 2
            )
            Pi += energy * m.dx
        return Pi - self.load_factor * self._external(m)

    def _coupling(self, sigma, m):
        """b(σ, u): the moment on the cell curvature change and on the edge kinks."""
        cur, rest, N = self.state.cur, self.state.rest, self.N
        mu = ufl.FacetNormal(self.mesh)

        def nn(side):
            return ufl.dot(mu(side), sigma(side) * mu(side))

        cells = ufl.inner(sigma, rest.ambient(self._cell_measure())) * m.dx
        kink = edge_angle(cur, N) - edge_angle(rest, N)
        # σ_μμ is single-valued on an edge (the HHJ space; with each cell's own conormal on a
        # faceted surface: tests/test_mixed_spaces.py), so one side's value is the average
        # of both, with half the σ columns in the edge kernel (P2: 9,030 against 9,202
        # scalar statements per edge point and 240 against 336 updates of the element
        # matrix; the Jacobian the same to 1e-16 of its largest entry)
        b = cells + nn("+") * kink * m.dS
        # angles about the edge's deformed tangent t (as in `forms` and `loads.LineMoment`),
        # to which the current normal is orthogonal; about the reference tangent τ a symmetry
        # edge's angle shrank by the cosine of the edge's own rotation, and a band folded in
        # plane strain (active-hinge) bent 9-68 % too far
        tau, t = ufl.cross(N, mu), boundary_edge_tangent(cur, N)
        for c in self.boundary:
            if c.prescribes_rotation:
                angle = angle_between(cur.n, c.target_normal(self.state, cur), t)
                angle -= angle_between(rest.n, c.target_normal(self.state, rest), tau)
                b += ufl.dot(mu, sigma * mu) * angle * m.ds(c.tag)
        for load in self.loads:
            if isinstance(load, LineMoment):
                b += ufl.dot(mu, sigma * mu) * angle_between(cur.n, rest.n, t) * m.ds(load.tag)
        return b

    def _cell_measure(self):
        """The curvature change inside cells, a covariant tensor of the cell coordinates:
        Koiter's C_ij − C⁰_ij (``measure="covariant"``, Neunteufel & Schöberl), or the
        paper's c_ij = (G_ik κ_j^k + G_jk κ_i^k)/2 of the mixed κ_i^j = C_i^j − C⁰_i^j,
        lowered by the rest metric G (``"mixed"``: the measure of `laws.HookeanShell` by
        C0-IP; the kinks keep their angle, whose share of the difference, a curvature times
        the strain, vanishes with h)."""
        if self.measure == "mixed":
            return self.state.lowered_bending_strain()
        return curvature_by_area(self.state.cur) - self.state.rest.C

    def _external(self, m):
        """W_ext at load factor 1 (dead forces; moments enter through σ_μμ, point forces
        as nodal values)."""
        u = ufl.split(self.w)[0]
        work = ufl.dot(dolfinx.fem.Constant(self.mesh, np.zeros(3)), u) * m.dx
        for load in self.loads:
            if isinstance(load, (SurfaceForce, LineForce)):
                work += load.work(self.state, u, m)  # f·u: the force is dead
        return work

    def _other_stresses(self):
        """The summed `laws.Stresses` of the laws beside the Hookean moduli E1, E2, F1, F2.
        Refused: viscous laws (a flow, `dynamics.Flow`, has C0-IP bending only), laws with
        a bending stiffness of their own that is not linear in the curvature (not a
        `laws.base.CurvatureMoment`: Helfrich's κ, κ_g and ζ'_c, ζ̃_c are, and go into the
        compliance, `_curvature_moduli`) and other moments that depend on the curvature
        (`laws.base.CurvatureStiffening`): these would see the cells' curvature and not the
        edge kinks."""
        for law in self.active:
            name = type(law).__name__
            if getattr(law, "kind", None) == "dissipative":
                raise ValueError(f"bending='hhj' is quasi-static: {name} needs a flow (c0ip)")
            scale = law.bending_scale()
            compliant = isinstance(law, CurvatureMoment) and law.curvature_moduli(self.state)
            if not (compliant or (isinstance(scale, numbers.Real) and scale == 0)):
                raise ValueError(
                    f"bending='hhj': {name} has a bending stiffness of its own; use bending='c0ip'"
                )
            stiffening = isinstance(law, CurvatureStiffening) and not isinstance(
                law, CurvatureMoment
            )
            if stiffening and law.curvature_stiffness(self.state) is not None:
                raise ValueError(
                    f"bending='hhj': {name} has moments that depend on the curvature in a way "
                    "HHJ cannot take (laws.base.CurvatureMoment); use bending='c0ip'"
                )
        return combine(self.active, self.state)

    def _curvature_moduli(self):
        """(a, b) of the laws' moments linear in the curvature (`laws.base.
        CurvatureMoment`: ζ'_c, ζ̃_c), summed, or None: the compliance's share of them
        (`_moment_compliance`). Needs the mixed measure, in which that share is exact
        (module docstring); refused with the covariant one, and where the compliance is
        not positive at the moduli's present values."""
        found = self._linear_in_curvature(
            CurvatureMoment, "curvature_moduli", "zeta_c_prime, zeta_c_tilde, Helfrich's kappa"
        )
        if not found:
            return None
        a, b = found[0]
        for da, db in found[1:]:
            a, b = a + da, b + db
        self._check_compliance(a, b)
        return a, b

    def _odd_curvature_modulus(self):
        """c of the laws' odd moments linear in the curvature (`laws.base.
        OddCurvatureMoment`: ζ_PC Δμ), summed, or None: the compliance's share of them,
        beside F_PC (`_compliance`). Needs the mixed measure, as `_curvature_moduli`."""
        found = self._linear_in_curvature(OddCurvatureMoment, "odd_curvature_modulus", "zeta_PC")
        return sum(found[1:], found[0]) if found else None

    def _linear_in_curvature(self, protocol, method, names):
        """The values of ``method`` (not None) of the laws that are ``protocol``; with any,
        the mixed measure, in which their split is exact (module docstring), or refused."""
        laws = [law for law in self.active if isinstance(law, protocol)]
        found = [v for v in (getattr(law, method)(self.state) for law in laws) if v is not None]
        if found and self.measure != "mixed":
            raise ValueError(
                f"bending='hhj': moments linear in the curvature ({names}, ...) need "
                "measure='mixed'"
            )
        return found

    def _check_compliance(self, a, b):
        """F1 + a > 0 and F1 + 2 F2 + a + 2 b > 0 where a and b evaluate to numbers now
        (Constants and numbers; Δμ may change later, which is not checked)."""
        a, b = _number(a), _number(b)
        if a is None or b is None:
            return
        F1, F2 = self.moduli["F1"], self.moduli["F2"]
        if not (F1 + a > 0 and F1 + 2 * F2 + a + 2 * b > 0):
            raise ValueError(
                "bending='hhj': the moments linear in the curvature (zeta_c_prime, "
                "zeta_c_tilde, Helfrich's kappa, kappa_g) make the bending compliance "
                f"singular or negative (F1 + a = {F1 + a:.3g}, F1 + 2 F2 + a + 2 b = "
                f"{F1 + 2 * F2 + a + 2 * b:.3g}; active: a = 2 zeta_c_tilde dmu, b = "
                "(zeta_c_prime - zeta_c_tilde) dmu; Helfrich: a = -2 kappa_g, b = 2 (kappa + "
                "kappa_g)): no stable flat state for HHJ to solve; use bending='c0ip'"
            )

    def _active_moment(self):
        """σ_a = J e_i m^{ij} e_j, the other laws' moment m̄^i_j as a tensor of the
        reference surface per reference area (e_i its tangents, m^{ij} = m̄^i_k g^{kj} with
        the current metric, J the area ratio), or None without one."""
        moment = self.other_stresses.moment
        if moment is None:
            return None
        moduli = self._moment_moduli
        if moduli is not None:  # the part linear in κ is the compliance's: `_curvature_moduli`
            a, b = moduli
            kappa = self.state.bending_strain
            moment = moment - a * kappa.T - b * ufl.tr(kappa) * ufl.Identity(2)
        if self._odd_moment is not None:  # likewise its odd part, c Q(κ) (`_odd_turn`)
            moment = moment - self._odd_moment * self._odd_turn(self.state.bending_strain)
        rest = self.state.rest
        metric = self.state.cur if self.measure == "covariant" else rest
        return self.state.area_ratio * rest.e * (moment * metric.g_inv) * rest.e.T

    def _odd_turn(self, kappa):
        """Q(κ) = (A + Aᵀ) g, A = g⁻¹ ε g⁻¹ κ, of `laws.base.OddCurvatureMoment` at the
        current metric: the part of an odd moment linear in the mixed curvature change κ."""
        cur = self.state.cur
        A = cur.g_inv * cur.epsilon * cur.g_inv * kappa
        return (A + A.T) * cur.g

    def _active_moment_residual(self):
        """+∫ D ŝ : 𝒞⁻¹ σ_a dS: the σ rows of the complementary energy
        −½ (σ − σ_a) : 𝒞⁻¹ (σ − σ_a), so that σ = 𝒞 κ + σ_a. σ_a is not varied in u:
        active moments do virtual work on δC and have no potential (`forms`)."""
        sigma_a = self._active_moment()
        s_hat = ufl.split(ufl.TestFunction(self.W))[1]
        if self._moment_moduli is not None or self._odd() is not None:
            # 𝒞⁻¹σ − 𝒞'⁻¹(σ − σ_a) (`_moment_compliance`: the moduli of the moments linear in
            # the curvature, and F_PC, which the Lagrangian cannot hold)
            sigma = self.D * ufl.split(self.w)[1]
            carried = sigma if sigma_a is None else sigma - sigma_a
            rows = self._compliance(sigma) - self._moment_compliance(carried)
            return self.D * ufl.inner(rows, s_hat) * self._measures().dx
        if sigma_a is None:
            return None
        return self.D * ufl.inner(self._compliance(sigma_a), s_hat) * self._measures().dx

    def _other_work(self):
        """The other laws' tensions t̄ and normal torques m_n in the u rows, as in `forms`:
        ∫ (t̄^{ij} δg_ij/2 + m_n^i ε^j_k δΓ^k_ij/2) J dS with the displacement's own strain
        (the Regge interpolation is the Hookean membrane's), and where m_n is present the
        C0 edge terms of the in-plane rotation's jump (`forms.InteriorPenalty.torque`,
        penalised by the laws' torque stiffness, H1), mirrored on symmetry edges; None
        without either."""
        st = self.other_stresses
        st = Stresses(tension=st.tension, normal_torque=st.normal_torque)
        st = st + Stresses(tension=self._moment_curvature_tension())
        v = self.displacement_of(ufl.TestFunction(self.W))
        density = internal_work_density(self.state, st, v)
        if density is None:
            return None
        m = self._measures()
        work = density * self.state.cur.area_ratio * m.dx
        if st.normal_torque is None:
            return work
        scales = [law.torque_scale() for law in self.active if isinstance(law, TorqueStiff)]
        H = edge_stiffness(self.mesh, scales)
        penalty = InteriorPenalty(cell_diameter=meshes.cell_diameter(self.mesh))
        return work + penalty.torque_terms(
            self.state, st.normal_torque, v, H, self.N, m.dS, m.ds, self.boundary
        )

    def _moment_curvature_tension(self):
        """t̄ of G1, G2 at the curvature change the moment carries, 𝒞⁻¹(σ − σ_a)
        (`_MomentCurvature`), or None without them. σ is the curvature's HHJ representative,
        cells and kinks together: with the cells' own curvature G would miss the kinks, as
        the refused ζ'_c would."""
        law = self._curvature_tension
        if law is None:
            return None
        sigma = self.D * ufl.split(self.w)[1]
        sigma_a = self._active_moment()
        kappa = self._moment_compliance(sigma if sigma_a is None else sigma - sigma_a)
        e = self.state.rest.e
        return law.stresses(_MomentCurvature(self.state, e.T * kappa * e)).tension

    def _moment_compliance(self, sigma):
        """𝒞'⁻¹ σ, 𝒞' = 𝒞 with the moduli of the moments linear in the curvature added,
        J (a, b) (`_curvature_moduli`), and the odd F_PC (`_compliance`): the curvature
        change κ that a moment σ − σ_a carries. 𝒞 itself without them."""
        added = None
        if self._moment_moduli is not None:
            J = self.state.area_ratio
            added = tuple(J * m for m in self._moment_moduli)
        return self._compliance(sigma, added, self._odd())

    def _odd(self):
        """The odd bending modulus of the compliance: F_PC + J c (`_odd_curvature_modulus`,
        per current area as the active moduli), or None without either."""
        terms = [self._k["F_PC"]] if "F_PC" in self._k else []
        if self._odd_moment is not None:
            terms.append(self.state.area_ratio * self._odd_moment)
        return sum(terms[1:], terms[0]) if terms else None

    def _compliance(self, sigma, added=None, odd=None):
        """𝒞⁻¹ σ of 𝒞κ = F1 κ + F2 tr(κ) P + F_PC P(κ), with ``added`` = (dF1, dF2) added to
        F1, F2 and ``odd`` = F_PC (None: 0).

        P(κ) is the law's P(X)^{ij} = ε^i_k X^{kj} + ε^j_k X^{ki} (`laws.hookean`) carried to
        the ambient tensors of the reference surface, σ = e M eᵀ for M^{ij}: there ε^i_k e_i
        ⊗ e^k is −R, R b = n × b with the rest normal n (ε_ij = n·(e_i × e_j)), so P(κ) = κR −
        Rκ. It maps the traceless part of a symmetric tangential tensor into itself with
        P² = −4 and the trace part to zero, so 𝒞⁻¹σ = (F1 σ_d − F_PC P(σ_d))/(F1² + 4 F_PC²)
        + tr(σ)/(2 (F1 + 2 F2)) P, σ_d = σ − tr(σ)/2 P: odd, it does no work on its own
        kind (σ : P(σ) = 0), so it cannot be in the Lagrangian's −½ σ : 𝒞⁻¹σ and enters the
        σ rows (`_active_moment_residual`)."""
        F1, F2 = self._k["F1"], self._k["F2"]
        if added is not None:
            F1, F2 = F1 + added[0], F2 + added[1]
        P = ufl.Identity(3) - ufl.outer(self.N, self.N)
        if odd is None:
            return (sigma - F2 / (F1 + 2 * F2) * ufl.tr(sigma) * P) / F1
        n = self.state.rest.n
        R = ufl.as_matrix([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
        deviator = sigma - ufl.tr(sigma) / 2 * P
        turned = deviator * R - R * deviator
        trace = ufl.tr(sigma) / (2 * (F1 + 2 * F2)) * P
        return (F1 * deviator - odd * turned) / (F1**2 + 4 * odd**2) + trace

    # edge conditions ----------------------------------------------------------------------
    def _displacement_bcs(self):
        return [bc for c in self.boundary for bc in c.dirichlet(self.W.sub(0), self.surface)]

    def _moment_bcs(self):
        """σ_μμ = λ M on the edges of a LineMoment M (set by `_set_moments`) and 0 on the
        other edges whose rotation is free."""
        top = self.mesh.topology
        top.create_connectivity(1, 2)
        facets = dolfinx.mesh.exterior_facet_indices(top)
        held = [self.surface.facets(c.tag) for c in self.boundary if c.prescribes_rotation]
        moments = [f for f in self.loads if isinstance(f, LineMoment)]
        loaded = [self.surface.facets(f.tag) for f in moments]
        taken = np.concatenate(held + loaded) if held or loaded else np.zeros(0, np.int32)
        free = np.setdiff1d(facets, taken).astype(np.int32)
        S = self.W.sub(1)
        Sc, _ = S.collapse()

        def on(edges):  # the σ dofs of these boundary edges
            return dolfinx.fem.locate_dofs_topological((S, Sc), 1, np.asarray(edges, np.int32))

        bcs = [dolfinx.fem.dirichletbc(dolfinx.fem.Function(Sc), on(free), S)]
        self._moment_values, self._moment_load_bcs = [], []
        D = self.moduli["F1"] + self.moduli["F2"]
        P = ufl.Identity(3) - ufl.outer(self.N, self.N)
        for load, edges in zip(moments, loaded, strict=True):
            value = dolfinx.fem.Function(Sc)
            scale = dolfinx.fem.Constant(self.mesh, 0.0)  # λ M/D, set by `_set_moments`
            expr = compat.expression(scale * P, value)  # compiled once, not per load step
            self._moment_values.append((value, float(load.moment) / D, scale, expr))
            self._moment_load_bcs.append(dolfinx.fem.dirichletbc(value, on(edges), S))
        return bcs + self._moment_load_bcs

    def _set_moments(self, lam):
        """s = λ M/D P on the moment edges' dofs: its σ_μμ is λ M on every edge."""
        for value, ratio, scale, expr in self._moment_values:
            scale.value = lam * ratio
            value.interpolate(expr)

    # point forces ---------------------------------------------------------------------------
    def _point_dofs(self):
        """[(W dofs owned here, value)] of every point force component (`loads.PointForce`
        locates the node, on every rank)."""
        out = []
        for load in (f for f in self.loads if isinstance(f, PointForce)):
            for c, value in enumerate(load.force):
                Vc, to_w = self.W.sub(0).sub(c).collapse()
                dofs, _ = load.nodal(Vc)
                owned = dofs[dofs < Vc.dofmap.index_map.size_local]
                out.append((np.asarray(to_w)[owned], value))
        return out

    def _nodal_vector(self):
        b = self.solver.b.duplicate()
        b.set(0.0)
        lam = float(self.load_factor.value)
        for dofs, value in self._points:
            b.setValuesLocal(
                dofs.astype(np.int32), np.full(dofs.size, lam * value), PETSc.InsertMode.ADD_VALUES
            )
        b.assemble()
        return b

    # solving ------------------------------------------------------------------------------
    def set_load_factor(self, lam: float) -> None:
        """λ for the loads; the moment edges' σ_μμ = λ M is written into the unknowns at
        once, so that the residual of the increment is that of the load alone. (Left to
        Newton's Dirichlet rows, g − x — a curvature, not a force — dominated |R_0| of a
        soft shell: with E scaled by 1e-12 the roll-up "converged" in 5 iterations at
        rtol 1e-9 of the rows' 5e-2 while its force residual had fallen by a third.)"""
        self.load_factor.value = lam
        self._set_moments(lam)
        for bc in self._moment_load_bcs:
            bc.set(self.w.x.array)
        self.w.x.scatter_forward()

    @property
    def _nodal(self):
        return solvers.weakly(self._nodal_vector) if self._points else None  # `problem`

    def solve(self) -> solvers.SolveReport:
        return self.solver.solve()

    def arclength(self, control=None, log=None, prefix=None, options=None) -> solvers.ArcLength:
        """A `solvers.ArcLength` on the load factor from the present state (`problem.
        ShellProblem.arclength`): the path through limit points, u and σ together. Refused
        with a `loads.LineMoment`, whose σ_μμ = λ M are Dirichlet values that move with λ,
        which the bordered system does not see."""
        if self._moment_values:
            raise ValueError("bending='hhj': arc-length continuation with a LineMoment")
        solver = solvers.ArcLengthSolver(
            self.residual,
            self.w,
            self.set_load_factor,
            float(self.load_factor.value),
            self.bcs,
            prefix or self.solver.prefix + "arc_",
            {**self._options, **(options or {})},
            self._nodal,
            self.operators,
        )
        return solvers.ArcLength(solver, control or solvers.ArcLengthControl(), log=log)

    def continuation(
        self, set_parameter=None, control=None, log=None, checkpoint=None
    ) -> solvers.Continuation:
        """The load factor (or ``set_parameter``) walked with `solvers.Continuation`; with
        ``checkpoint`` (a path) it writes u there by node at every target and
        ``run(..., restart=True)`` continues from it on any number of ranks, σ recovered
        from u (`recover_moment`)."""
        return solvers.Continuation(
            self.solver,
            set_parameter or self.set_load_factor,
            control=control or solvers.StepControl(),
            log=log,
            checkpoint=checkpoint,
            nodes=_Nodes(self),
        )

    def recover_moment(self) -> None:
        """σ of the present u, in place. The σ rows of the residual are linear in σ at fixed
        u (b(ŝ, u) − ∫ ŝ : 𝒞⁻¹σ dS, plus the active moment's term, which does not contain
        σ), so one Newton step with every displacement dof held at its value solves them
        exactly: one assembly of the compiled Jacobian (no new form) and one LU. The u rows
        are not touched. A checkpoint stores u by node only: σ's dofs are moments on edges
        and cells, which no node names (`checkpoint`); a restart rebuilds σ so, at the
        parameter it was written at (tests/test_hhj_shell.py: the converged σ to 3.4e-13)."""
        if self._held is None:
            self._held = dolfinx.fem.dirichletbc(self.w, self._u_dofs)
        bcs = [self._held, *self._sigma_bcs]
        J, F = self.solver.J, self.solver.F
        A = compat.create_matrix(J)
        compat.assemble_matrix(A, J, bcs)
        A.assemble()
        b = compat.create_vector(F)
        with b.localForm() as local:
            local.set(0.0)
        compat.assemble_vector(b, F)
        x = compat.petsc_vec(self.w)
        compat.apply_lifting(b, [J], [bcs], x0=[x], alpha=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        compat.set_bc(b, bcs, x, -1.0)
        ksp = PETSc.KSP().create(self.mesh.comm)
        ksp.setOperators(A)
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType("mumps")
        dw = b.duplicate()
        ksp.solve(b, dw)
        x.axpy(-1.0, dw)
        self.w.x.scatter_forward()
        for obj in (ksp, A, b, dw):
            obj.destroy()

    def position(self) -> dolfinx.fem.Function:
        """The deformed position x = X + u as a Function of the displacement space."""
        x = dolfinx.fem.Function(self.V, name="position")
        x.interpolate(lambda p: p)
        x.x.array[:] += self.u.x.array
        return x

    @property
    def u(self) -> dolfinx.fem.Function:
        """The displacement now, in its own space ``V`` (interpolated from the mixed
        solution: forms on a collapsed sub-space of a mixed element are wrong on gmsh meshes
        in DOLFINx 0.9, `hhj.LinearHHJShell.displacement`)."""
        u = dolfinx.fem.Function(self.V, name="u")
        u.interpolate(self.w.sub(0))
        return u

    def set_displacement(self, f) -> None:
        """Interpolate ``f`` into the displacement part of the unknowns (σ untouched)."""
        self.w.sub(0).interpolate(f)
        self.w.x.scatter_forward()

    def displacement_of(self, w):
        """The displacement part of ``w``, a function or argument of the mixed space."""
        return ufl.split(w)[0]

    @property
    def output_stresses(self) -> Stresses:
        """t̄ and m̄ of the present state in the paper's form (2 × 2 in the cell basis, as
        `problem.ShellProblem.output_stresses`), for output (`io.ShellOutput`). t̄: every law's
        tension at the displacement's own strain; the solver's Hookean membrane works with
        its Regge interpolation (`regge`), which differs from it by the interpolation
        error. m̄: from σ, m̄^i_j = Σ^{ik} G_kj / J with Σ^{ij} = E^i·σ·E^j on the reference
        dual basis (G → g with the covariant measure), the inverse of `_active_moment`'s
        map, so the whole moment, elastic and active."""
        laws = combine([self._hookean, *self.active], self.state)
        tension = (laws + Stresses(tension=self._moment_curvature_tension())).tension
        rest = self.state.rest
        dual = rest.dual_basis()
        sigma = self.D * ufl.split(self.w)[1]
        metric = self.state.cur if self.measure == "covariant" else rest
        moment = dual.T * sigma * dual * metric.g / self.state.area_ratio
        return Stresses(tension=tension, moment=moment)

    @property
    def measures(self):
        """The measures of the forms (`hhj.measures`: dx, ds, dS, reference_normal)."""
        return self._measures()

    def evaluate(self, point) -> np.ndarray:
        """u at the point of the surface nearest to ``point`` (every rank gets it)."""
        return fields.evaluate(self.u, point)


class _Nodes:
    """`solvers.ByNode` for the HHJ shell: u by node in its own space V; σ recovered from
    it (`HHJShell.recover_moment`)."""

    def __init__(self, shell: HHJShell):
        self.shell = shell
        self._w = dolfinx.fem.Function(shell.W)

    def key(self) -> dolfinx.fem.Function:
        key = dolfinx.fem.Function(self.shell.V)
        key.interpolate(lambda x: x)
        return key

    def to_nodes(self, unknowns, target) -> None:
        self._w.x.array[:] = unknowns
        target.interpolate(self._w.sub(0))

    def from_nodes(self, nodal) -> np.ndarray:
        self.shell.set_displacement(nodal)
        self.shell.recover_moment()
        return self.shell.w.x.array.copy()
