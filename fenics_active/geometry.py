"""Differential geometry of a deformed surface x = X + u, as UFL expressions.

Conventions are those of Salbreux & Jülicher (2017), appendix ``AppendixDifferentialGeometry``
(label ``MetricAndCurvature``): e_i = ∂_i x, g_ij = e_i·e_j, n = e_1×e_2/|e_1×e_2|,
C_ij = -(∂_i∂_j x)·n (a sphere with outward normal has C_ij = g_ij/R), ε_ij = n·(e_i×e_j).

The surface coordinates s^i are the reference coordinates ξ of each cell, so that the
coordinates are convected with the material: X(ξ) is the mesh geometry and x(ξ) = X(ξ) + u(ξ).
All tensors below are 2×2 component matrices in these coordinates, and scalar contractions
of them are independent of the cell's parametrisation.

Derivatives are taken with UFL's tangential calculus on the mesh: with the mesh Jacobian
E_i = ∂X/∂ξ^i, e_i = (∇_s x) E_i, and for the normal component of the second derivatives,
n·∂_i∂_j x = n_a (∇_s∇_s x_a)(E_i, E_j): the remaining term (∇_s x)(∂_i E_j) is tangent to
the deformed surface because ∇_s x annihilates the reference normal. The identity holds on
curved (second-order) cells, where ∂_i E_j ≠ 0, so the reference curvature of a curved mesh
is computed, not assumed zero. On first-order (flat) cells C_ij vanishes inside each cell and
the curvature sits on the edges, as the angle between neighbouring normals (`edge_angle`).
"""

from __future__ import annotations

import ufl

# ε^{ij} √g in any coordinates: the 2×2 rotation by +90°
_LEVI_CIVITA = ufl.as_matrix(((0.0, 1.0), (-1.0, 0.0)))


class SurfaceGeometry:
    """Geometry of the surface with position ``x`` (a UFL vector on ``mesh``).

    Attributes are UFL expressions: ``e`` (3×2, columns e_i), ``g``, ``g_inv``, ``sqrt_g``,
    ``n``, ``C`` (C_ij), ``C_mixed`` (C_i^j as the matrix [i, j]), ``epsilon`` (ε_ij),
    ``mean_curvature`` H = C_k^k / 2 and ``gaussian_curvature`` K = det C_i^j, and
    ``area_ratio`` = dS / dS_mesh, the current area element per area element of the mesh.
    """

    def __init__(self, mesh, x):
        self.mesh = mesh
        self.x = x
        E = ufl.Jacobian(mesh)  # 3×2: ∂X/∂ξ^i
        F = ufl.grad(x)  # 3×3 tangential gradient on the mesh
        self.e = F * E
        self.g = self.e.T * self.e
        self.g_inv = ufl.inv(self.g)
        self.sqrt_g = ufl.sqrt(ufl.det(self.g))
        cr = ufl.cross(self.e[:, 0], self.e[:, 1])
        self.n = cr / ufl.sqrt(ufl.dot(cr, cr))
        hess = ufl.grad(F)  # hess[a, b, c] = ∂_c ∂_b x_a
        a, b, c, i, j = ufl.indices(5)
        self.C = ufl.as_matrix(-self.n[a] * hess[a, b, c] * E[b, i] * E[c, j], (i, j))
        self.C_mixed = self.C * self.g_inv  # [i, j] = C_ik g^kj = C_i^j
        self.epsilon = self.sqrt_g * _LEVI_CIVITA  # ε_ij = n·(e_i × e_j)
        self.mean_curvature = ufl.tr(self.C_mixed) / 2
        self.gaussian_curvature = ufl.det(self.C_mixed)
        sqrt_G = ufl.sqrt(ufl.det(E.T * E))
        self.area_ratio = self.sqrt_g / sqrt_G

    def dual_basis(self):
        """e^i = g^{ij} e_j (3×2, columns e^i)."""
        return self.e * self.g_inv

    def ambient(self, T):
        """The 3×3 Cartesian tensor e^i T_ij e^j of a covariant 2×2 tensor T_ij."""
        d = self.dual_basis()
        return d * T * d.T

    def raise_both(self, T):
        """T^{ij} = g^{ik} T_kl g^{lj}."""
        return self.g_inv * T * self.g_inv

    def trace(self, T):
        """T_k^k = g^{ij} T_ij of a covariant tensor."""
        return ufl.inner(self.g_inv, T)


def edge_tangent(geom: SurfaceGeometry, reference_normal):
    """Unit tangent of an interior edge in the deformed surface, seen from side '+'.

    The reference tangent τ_0 = N × ν_0 (reference cell normal N, in-plane conormal ν_0 of
    the mesh) is mapped by ∇_s x, which is continuous along the edge since x is continuous.
    """
    nu0 = ufl.FacetNormal(geom.mesh)
    tau0 = ufl.cross(reference_normal("+"), nu0("+"))
    t = ufl.dot(ufl.grad(geom.x)("+"), tau0)
    return t / ufl.sqrt(ufl.dot(t, t))


def edge_stretch(geom: SurfaceGeometry, reference_normal):
    """λ = dl/ds0 of an interior edge: the length of the mapped reference tangent τ_0."""
    nu0 = ufl.FacetNormal(geom.mesh)
    t = ufl.dot(ufl.grad(geom.x)("+"), ufl.cross(reference_normal("+"), nu0("+")))
    return ufl.sqrt(ufl.dot(t, t))


def edge_direction(geom: SurfaceGeometry, reference_normal):
    """a = K τ_0: the reference edge tangent τ_0 = N × ν_0 of a cell's edge in the cell's
    coordinates ξ (K = ∂ξ/∂X, the mesh's pseudo-inverse Jacobian; τ_0 lies in the cell's
    tangent plane), so that the mapped tangent F τ_0 = e_i a^i and λ² = a^i g_ij a^j.
    Unrestricted: each side of an interior edge sees its own a, and a⁻ = −a⁺ on a
    consistently oriented mesh (the two cells run along their common edge in opposite
    directions)."""
    tau0 = ufl.cross(reference_normal, ufl.FacetNormal(geom.mesh))
    return ufl.JacobianInverse(geom.mesh) * tau0


def conormal_moment(geom: SurfaceGeometry, moment, reference_normal):
    """λ m̄_μμ of one cell at its edge, in the metric alone: m̄_μμ = m̄^i_j μ_i μ^j with μ the
    deformed conormal t × n and λ = |F τ_0| the edge's stretch (`edge_direction`).

    With t = e_k a^k/λ and e_i·(e_k × n) = ε_ik = √g L_ik (L the 2×2 rotation by +90° of
    `_LEVI_CIVITA`), μ_i = √g r_i/λ with r = L a, and μ^j = g^{jl} μ_l. Since det g g⁻¹ =
    adj g, λ m̄_μμ = r·m̄ adj(g) r / λ: no normal, no cross product and no inverse metric,
    which is what the edge's second variation (the Jacobian of the symmetrising term of
    `forms.InteriorPenalty`) has to differentiate. Even in a, so either orientation of
    the edge gives it. ``moment``: the matrix [i, j] = m̄^i_j."""
    a = edge_direction(geom, reference_normal)
    g = geom.g
    adj = ufl.as_matrix(((g[1, 1], -g[0, 1]), (-g[1, 0], g[0, 0])))
    r = _LEVI_CIVITA * a
    return ufl.dot(r, moment * (adj * r)) / ufl.sqrt(ufl.dot(a, g * a))


def conormal_torque(geom: SurfaceGeometry, torque, reference_normal):
    """λ m_n·μ of one cell at its edge (μ = t × n, `conormal_moment`): m_n^i e_i·(F τ_0 × n)
    = m_n^i ε_ik a^k = √g m_n·(L a). Odd in a: with each side's own a (`edge_direction`),
    μ points out of the cell on either side. ``torque``: the vector m_n^i."""
    return geom.sqrt_g * ufl.dot(torque, _LEVI_CIVITA * edge_direction(geom, reference_normal))


def _rotation_in_edge_frame(F, c, t, stretch, n):
    """ψ = atan2(a, b + λ) of F c = b m + a t, m = t × n (`edge_rotation_jump`)."""
    Fc = ufl.dot(F, c)
    return ufl.atan2(ufl.dot(t, Fc), ufl.dot(ufl.cross(t, n), Fc) + stretch)


def _cell_rotation(geom: SurfaceGeometry, reference_normal, side):
    """ψ of one side of an interior edge (`edge_rotation_jump`)."""
    nu0 = ufl.FacetNormal(geom.mesh)
    c = nu0("+") if side == "+" else -nu0("-")  # the reference conormal from '+' into '-'
    t, stretch = edge_tangent(geom, reference_normal), edge_stretch(geom, reference_normal)
    return _rotation_in_edge_frame(ufl.grad(geom.x)(side), c, t, stretch, geom.n(side))


def _boundary_edge_frame(geom: SurfaceGeometry, reference_normal):
    """(F τ_0, |F τ_0|) of a boundary edge: the mapped reference tangent and its length."""
    nu0 = ufl.FacetNormal(geom.mesh)
    t = ufl.dot(ufl.grad(geom.x), ufl.cross(reference_normal, nu0))
    return t, ufl.sqrt(ufl.dot(t, t))


def boundary_edge_tangent(geom: SurfaceGeometry, reference_normal):
    """Unit tangent of a boundary edge in the deformed surface, τ_0 = N × ν_0 mapped by ∇_s x
    (the boundary counterpart of `edge_tangent`)."""
    t, stretch = _boundary_edge_frame(geom, reference_normal)
    return t / stretch


def boundary_edge_rotation(geom: SurfaceGeometry, reference_normal):
    """ψ of the cell of a boundary edge (`edge_rotation_jump`), c the outward conormal."""
    t, stretch = _boundary_edge_frame(geom, reference_normal)
    F = ufl.grad(geom.x)
    return _rotation_in_edge_frame(F, ufl.FacetNormal(geom.mesh), t / stretch, stretch, geom.n)


def edge_rotation_jump(geom: SurfaceGeometry, reference_normal):
    """Jump [φ] = ψ⁻ − ψ⁺ of the in-plane rotation about the normal across an interior edge.

    On each side the cell's tangent map F = ∇_s x takes the reference edge frame (c, τ_0),
    c the reference conormal pointing from '+' into '-' and τ_0 = N × c the edge tangent, to
    F c = b m + a t and F τ_0 = λ t, with t = F τ_0/λ the deformed edge tangent (common to
    both sides: x is continuous) and m = t × n, the deformed conormal in that cell's tangent
    plane. In these frames F = [[b, 0], [a, λ]], whose polar rotation is by the angle
    ψ = atan2(a, b + λ) about n. The frames (c, τ_0, N) and (m, t, n) of the two sides
    differ only by rotations about the edge (the kinks θ0, θ of `edge_angle`), so ψ⁻ − ψ⁺ is
    the jump of the cells' in-plane rotations, a polar rotation about n that no rotation
    about the edge contributes to. It is invariant under rigid motions, vanishes wherever
    F is continuous across the edge (a smooth field, whatever its deformation) and, to first
    order in u on a flat sheet, is the jump of φ = (∂_x u_y − ∂_y u_x)/2 along c, whose
    gradient is the rotation gradient Ω_i of `kinematics`: ψ = (∂_c u_τ + ∂_τ u_c)/2, and the
    frame turns by −∂_τ u_c, the same on both sides.
    """
    return _cell_rotation(geom, reference_normal, "-") - _cell_rotation(geom, reference_normal, "+")


def curvature_by_area(geom: SurfaceGeometry):
    """C_ij = −(e_1 × e_2)·∂_i∂_j x / |e_1 × e_2|: ``geom.C`` written without the unit normal.
    The same tensor; its second variation in x is smaller: the HHJ shell's P2 cell Jacobian
    13,003 scalar statements per quadrature point against 16,375 with −n·∂_i∂_j x (FFCx 0.9,
    counted in its C)."""
    E = ufl.Jacobian(geom.mesh)
    area = ufl.cross(geom.e[:, 0], geom.e[:, 1])
    hess = ufl.grad(ufl.grad(geom.x))  # hess[a, b, c] = ∂_c ∂_b x_a
    a, b, c, i, j = ufl.indices(5)
    C = ufl.as_matrix(-area[a] * hess[a, b, c] * E[b, i] * E[c, j], (i, j))
    return C / ufl.sqrt(ufl.dot(area, area))


def edge_angle(geom: SurfaceGeometry, reference_normal):
    """Signed angle θ between the normals of the two cells of an interior edge.

    θ = atan2((n⁺ × n⁻)·t, n⁺·n⁻) with t the edge tangent seen from '+' (`edge_tangent`);
    it does not depend on which cell is '+'. Its sign is that of the curvature C_νν across the
    edge, so the edge carries the distributional curvature θ ν_i ν_j δ_E: on a convex surface
    with outward normals θ > 0, and Σ_E θ_E |E| approximates ∫ C_k^k dS.
    """
    return angle_between(geom.n("+"), geom.n("-"), edge_tangent(geom, reference_normal))


def angle_between(a, b, axis):
    """Signed angle from unit vector ``a`` to unit vector ``b`` about ``axis`` (⊥ to both)."""
    return ufl.atan2(ufl.dot(ufl.cross(a, b), axis), ufl.dot(a, b))


def quality(geom: SurfaceGeometry):
    """Shape quality 2√det M / tr M ∈ (0, 1] of each cell of ``geom`` (1: equilateral,
    0: degenerate), with M = Wᵀ g W the metric in coordinates where the reference triangle is
    equilateral (W maps the unit equilateral triangle onto the reference right triangle)."""
    s3 = 3.0**0.5
    W = ufl.as_matrix(((1.0, -1.0 / s3), (0.0, 2.0 / s3)))
    M = W.T * geom.g * W
    return 2 * ufl.sqrt(ufl.det(M)) / ufl.tr(M)
