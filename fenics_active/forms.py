"""The residual of the covariant virtual work (Salbreux & Jülicher 2017, label ``VirtualWork2``).

R(u; δu) = ∫_S ( t̄^{ij} δg_ij/2 + m̄^i_j δC_i^j + m_n^i ε^j_k δΓ^k_ij/2 ) dS
           + edge terms of the C0 interior penalty method − external work.

δg, δC_i^j and δΓ are Gateaux derivatives of the discrete geometry in the direction of the
test function. The builder knows nothing about which laws exist: it takes the summed
`laws.Stresses`; a term no law supplies is left out of the form.

Bending with continuous elements (C0 interior penalty, Engel et al. 2002; Noels & Radovitzky
2008 for nonlinear shells). Inside a cell the curvature is C_i^j of the cell; on an interior
edge the surface has a kink of angle θ (`geometry.edge_angle`), a curvature θ μ_i μ_j δ_E
across the edge with unit conormal μ. The edge terms, per reference edge length ds0, are

    {m̄_μμ λ} δθ  +  δ{m̄_μμ λ} (θ - θ0)  +  β D / h_E (θ - θ0) δθ

with {·} the average of the two cells, λ = dl/ds0 the stretch of the edge, θ0 the edge angle
of the reference surface (a curved first-order mesh has θ0 ≠ 0: the jump is measured against
the reference jump, never against zero), D the bending stiffness of the laws and h_E the
mean diameter of the two cells. The first term is the work of the moment on the edge's
curvature (consistency); the second makes the method symmetric for laws derived from an
energy and vanishes at the exact solution (θ = θ0); the third is the penalty. Edges whose
rotation is prescribed (clamped, symmetry planes) carry the same three terms with the
prescribed normal in place of the missing neighbour. Each side's m̄_μμ λ is written in its
metric alone, r·m̄ adj(g) r/λ with r the rotated edge direction (`geometry.conormal_moment`):
the same number as μ_i m̄^i_j μ^j λ with μ = t × n, but without the normal, whose second
variation made the symmetrising term's Jacobian the largest part of the method's kernels
(active hinge, P2, per edge: that part alone 3.7 → 2.7 × 10⁵ operations; the whole edge
kernel 4.2 → 3.7 × 10⁵ and its C 4.9 → 4.1 MB).

In time-dependent runs the penalty has up to three parts: β D/h_E (θ − θ0) δθ for laws with
a rest surface, β (η_c + η_cb)/(Δt h_E) (θ − θ_ref) δθ on the kink's change over the step
(bending viscosities; θ_ref of `ShellState.kink_ref`, under ALE the surface before the
nodes slid: `dynamics`), and β D_f/a_E θ δθ for laws without a rest state (a fluid membrane:
Helfrich, D_f = 2κ). A fluid has no rest shape, and the smooth surface it approximates has
no kinks, so its penalty pulls θ towards zero; penalising only their change over the step
left kink modes unstabilised (a Helfrich tube, validation case ``helfrich-bending``, drifted
through its exact radius with a growing grid-scale ripple and its flow stalled at t ≈ 10).
A fluid has no in-plane shear stiffness either, so its penalty is scaled by the cells'
smallest altitudes a_E = 2|T|/(longest edge), which follow the cells as they shrink and
flatten (`dynamics.Flow`); the other two keep the diameters they are validated with, scaled
by the change of a_E.

The normal torque with continuous elements (the same method for the in-plane rotation). The
rotation gradient Ω_i pairs with m_n^i; inside a cell Ω_i = ∂_i φ to first order, with φ the
in-plane rotation about the normal (`kinematics`), but φ ~ curl u/2 of a C0 field jumps
across the edges, so the C0 field's rotation gradient has the edge part −[φ] μ_i δ_E, μ the
conormal from '+' into '-'. Without it H1 and λ form a non-conforming operator that is not
consistent: on the strip of validation case ``normal-torque`` the answer converged to that
of H1 = 0 (the mid-line displacement 14 % off on every mesh, P2 and P3). The edge terms,
per reference edge length, are

    {m_n·μ λ} δ[φ]  +  δ{m_n·μ λ} ([φ] − [φ]_0)  +  β H / h_E ([φ] − [φ]_0) δ[φ]

with [φ] = ψ⁻ − ψ⁺ the jump of the cells' polar rotations about the normal measured in the
deformed edge frame (`geometry.edge_rotation_jump`: zero where ∇x is continuous across the
edge, whatever the deformation; the jump of φ to first order), [φ]_0 the jump of the rest
surface and H the laws' torque stiffness (``torque_scale()``, H1 of a Hookean shell). In
time-dependent runs the penalty β H_rate/h_E ([φ] − [φ]_ref) δ[φ] on the jump's change over
the step has H_rate = λ/Δt (``rate_torque_scale``), and the symmetrising term then uses that
change. The terms exist only where some law supplies m_n: the forms of other problems are
unchanged. A symmetry plane holds the in-plane rotation: the mirror image of a cell turns by
−ψ (a rotation about a normal lying in the plane changes sign under the reflection), so a
field continuous with its image has φ = 0 there, and such edges (``holds_in_plane_rotation``)
carry half the terms of an interior edge between the cell and its image, [φ] = −2ψ and
{m_n·μ} = m_n·μ (`InteriorPenalty.torque_mirrored`). Other edges leave φ free (a clamped
edge fixes u and the normal only), with the natural condition m_n·ν = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import ufl

from fenics_active.geometry import (
    angle_between,
    boundary_edge_rotation,
    conormal_moment,
    conormal_torque,
    edge_angle,
    edge_rotation_jump,
)


def _sum(terms):
    terms = [t for t in terms if t is not None]
    return sum(terms[1:], terms[0]) if terms else None


def internal_work_density(state, stresses, v, membrane=True):
    """t̄^{ij} δg_ij/2 + m̄^i_j δC_i^j + m_n^i ε^j_k δΓ^k_ij/2, per unit deformed area
    (without the membrane term t̄^{ij} δg_ij/2 if ``membrane`` is False)."""
    u, cur = state.u, state.cur
    terms = [membrane_work_density(state, stresses, v) if membrane else None]
    if stresses.moment is not None:
        terms.append(ufl.inner(stresses.moment, ufl.derivative(cur.C_mixed, u, v)))
    if stresses.normal_torque is not None:
        i, j, k = ufl.indices(3)
        eps_mixed = cur.g_inv * cur.epsilon  # ε^j_k
        dGamma = ufl.derivative(state.christoffel_change, u, v)
        rot = ufl.as_vector(eps_mixed[j, k] * dGamma[k, i, j] / 2, i)
        terms.append(ufl.dot(stresses.normal_torque, rot))
    return _sum(terms)


def membrane_work_density(state, stresses, v):
    """t̄^{ij} δg_ij/2 per unit deformed area (None without tension)."""
    if stresses.tension is None:
        return None
    return ufl.inner(stresses.tension, ufl.derivative(state.cur.g, state.u, v)) / 2


def _kink(jump, rate, angle, D, D_smooth):
    """The kink measure of the symmetrising term, zero at the exact solution: the change over
    the step with bending viscosities, the kink itself for laws without a rest state only,
    else the jump against the rest surface."""
    if rate is not None:
        return rate
    return angle if D is None and D_smooth is not None else jump


@dataclass
class InteriorPenalty:
    """Edge terms of the C0 interior penalty method (see the module docstring).

    beta: the dimensionless penalty β (the method is consistent for any β; β must be large
    enough for stability: 10 is the common choice for quadratic elements and is not tuned).
    symmetric: include the symmetrising terms δ{m̄_μμ λ}(θ - θ0) and δ{m_n·μ λ}([φ] − [φ]_0).
    """

    beta: float = 10.0
    symmetric: bool = True
    cell_diameter: object = None  # a DG0 Function (`meshes.cell_diameter`), set by the problem
    cell_height: object = None  # DG0 smallest altitudes (`meshes.cell_heights`), flows only

    def interior(self, state, moment, v, D, N, dS, D_rate=None, D_smooth=None, vary=None):
        """Terms on the interior edges; ``N``: reference cell normal (`meshes.reference_normal`).

        ``D`` scales the penalty of the jump against the rest surface; in time-dependent
        runs ``D_rate`` (bending viscosities, `problem.ShellProblem.rate_bending_scale`)
        that of its change over the step and ``D_smooth`` (laws without a rest state,
        `problem.ShellProblem.smooth_bending_scale`) that of the kink θ itself. ``vary``: a
        state whose geometry the variations and the edge's frame are taken on, the moment
        and the jump staying those of ``state`` (`problem.ShellProblem`'s linear response:
        the reference; default ``state`` itself, the residual).
        """
        geo = vary or state
        g, u = geo.cur, state.u
        mean_moment = None
        if moment is not None:  # {m̄_μμ λ}, each side in its own frame (`conormal_moment`)
            side = conormal_moment(g, moment, N)
            mean_moment = (side("+") + side("-")) / 2
        angle = edge_angle(state.cur, N)
        jump = angle - edge_angle(state.rest, N)
        rate = None if D_rate is None else angle - edge_angle(state.kink_ref, N)
        h, a = ((f("+") + f("-")) / 2 for f in self._sizes())
        penalties = [(D, jump, h), (D_rate, rate, h), (D_smooth, angle, a)]
        kink = _kink(jump, rate, angle, D, D_smooth)
        varied = None if vary is None else (vary.u, edge_angle(g, N) - edge_angle(state.rest, N))
        return self._terms(mean_moment, kink, u, v, penalties, varied) * dS

    def constrained(
        self, state, moment, v, D, N, target, ds, D_rate=None, D_smooth=None, vary=None
    ):
        """Terms on boundary edges whose normal is prescribed: ``target(geom)`` gives the unit
        normal required of the surface ``geom``; the jump is the angle from n to it, minus the
        same angle on the reference surface. ``vary`` as in `interior`."""
        cur, u = state.cur, state.u
        tau0 = ufl.cross(N, ufl.FacetNormal(state.mesh))

        def frame_angle(geom):  # the angle from n to the target about the edge's tangent
            t_raw = ufl.dot(ufl.grad(geom.x), tau0)
            return angle_between(geom.n, target(geom), t_raw / ufl.sqrt(ufl.dot(t_raw, t_raw)))

        angle = frame_angle(cur)
        rest_angle = angle_between(state.rest.n, target(state.rest), tau0)
        g = cur if vary is None else vary.cur
        angle_g = angle if vary is None else frame_angle(g)
        mean_moment = None if moment is None else conormal_moment(g, moment, N)
        jump = angle - rest_angle
        rate = None
        if D_rate is not None:
            rate = angle - angle_between(state.kink_ref.n, target(state.kink_ref), tau0)
        h, a = self._sizes()
        penalties = [(D, jump, h), (D_rate, rate, h), (D_smooth, angle, a)]
        kink = _kink(jump, rate, angle, D, D_smooth)
        varied = None if vary is None else (vary.u, angle_g - rest_angle)
        return self._terms(mean_moment, kink, u, v, penalties, varied) * ds

    def torque(self, state, torque, v, H, N, dS, H_rate=None):
        """Terms of the in-plane rotation's jump on the interior edges (module docstring):
        ``torque`` m_n^i, ``H`` the torque stiffness of the jump against the rest surface
        (`problem.ShellProblem.torque_scale`), ``H_rate`` that of its change over the step
        (`problem.ShellProblem.rate_torque_scale`)."""
        cur, u = state.cur, state.u
        side = conormal_torque(cur, torque, N)  # λ m_n·μ, μ out of each side's cell
        mean = (side("+") - side("-")) / 2  # {m_n·μ λ} with μ from '+' into '-'
        jump = edge_rotation_jump(cur, N)
        elastic = jump - edge_rotation_jump(state.rest, N)
        rate = None if H_rate is None else jump - edge_rotation_jump(state.ref, N)
        h = (self.cell_diameter("+") + self.cell_diameter("-")) / 2
        penalties = [(H, elastic, h), (H_rate, rate, h)]
        measure = elastic if rate is None else rate
        return self._terms(mean, measure, u, v, penalties) * dS

    def torque_mirrored(self, state, torque, v, H, N, ds, H_rate=None):
        """The terms of `torque` on boundary edges in a symmetry plane, against the mirror
        image of the cell (module docstring), halved: the image turns by −ψ."""
        cur, u = state.cur, state.u
        mean = conormal_torque(cur, torque, N)  # λ m_n·μ, μ the outward conormal
        psi = boundary_edge_rotation(cur, N)
        elastic = -2 * (psi - boundary_edge_rotation(state.rest, N))
        rate = None if H_rate is None else -2 * (psi - boundary_edge_rotation(state.ref, N))
        penalties = [(H, elastic, self.cell_diameter), (H_rate, rate, self.cell_diameter)]
        measure = elastic if rate is None else rate
        return self._terms(mean, measure, u, v, penalties) / 2 * ds

    def torque_terms(self, state, torque, v, H, N, dS, ds, boundary, H_rate=None):
        """`torque` on the interior edges and `torque_mirrored` on the ``boundary``
        conditions that hold the in-plane rotation (``ds(tag)`` their edges)."""
        terms = self.torque(state, torque, v, H, N, dS, H_rate)
        for c in boundary:
            if getattr(c, "holds_in_plane_rotation", False):
                terms += self.torque_mirrored(state, torque, v, H, N, ds(c.tag), H_rate)
        return terms

    def _sizes(self):
        """(h_T, a_T): the diameters of the elastic and viscous penalties, and the smallest
        altitudes of the fluid's (the diameters where no altitudes are set)."""
        return self.cell_diameter, self.cell_height or self.cell_diameter

    def _terms(self, mean_moment, jump, u, v, penalties, varied=None):
        """``jump`` (`_kink`) enters the symmetrising term; ``penalties``: (D, angle, h)
        triples, a triple whose D is None or zero left out; ``varied``: (a displacement, the
        jump on its geometry) for δθ, default (u, jump)."""
        u_varied, jump_varied = varied or (u, jump)
        dtheta = ufl.derivative(jump_varied, u_varied, v)
        terms = []
        if mean_moment is not None:
            terms.append(mean_moment * dtheta)
            if self.symmetric:
                terms.append(ufl.derivative(mean_moment, u, v) * jump)
        for D, angle, h in penalties:
            if D is not None and not (isinstance(D, (int, float)) and D <= 0):
                terms.append(self.beta * D / h * angle * dtheta)
        return _sum(terms) if terms else 0 * dtheta
