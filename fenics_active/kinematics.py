"""Kinematics of a shell: reference and deformed geometry, strains, and their variations.

The deformed surface is x = X + u with X the mesh position (`meshes.position`). The measures
that carry Koiter's linear theory (Salbreux & Jülicher 2017, label ``Work``) to large
deformation are, in the convected coordinates of each cell:

- membrane strain u_ij = (g_ij - G_ij)/2 (Green–Lagrange), exactly Δg_ij/2 of the paper;
- bending strain κ_i^j = C_i^j - C0_i^j, the change of the *mixed* curvature tensor, which is
  what the virtual work pairs with m̄^i_j (label ``VirtualWork2``); its lowered, symmetrised
  form c_ij = (G_ik κ_j^k + G_jk κ_i^k)/2 is the paper's c_ij to first order in u;
- rotation gradient Ω_i = ε^j_k ΔΓ^k_ij / 2, with ΔΓ^k_ij = e^k·(∇_s∇_s x)(E_i, E_j): the
  Christoffel symbols of x minus those of X (the derivative of the cell basis E_i cancels in
  the difference, see `christoffel_change`).

Variations δg, δC_i^j and δΓ are Gateaux derivatives of these discrete expressions in the
direction of the test function (``ufl.derivative``), so they are exact for the discrete
geometry and need no hand-written formula.
"""

from __future__ import annotations

import ufl

from fenics_active import meshes
from fenics_active.geometry import SurfaceGeometry


def christoffel_change(geom: SurfaceGeometry):
    """ΔΓ^k_ij = Γ^k_ij(x) - Γ^k_ij(X) as a 2×2×2 tensor [k, i, j].

    ∂_i e_j = (∇_s∇_s x)(E_i, E_j) + (∇_s x) ∂_i E_j and ∂_i E_j = Γ0^l_ij E_l + B_ij N, with
    (∇_s x) N = 0; so Γ^k_ij = e^k·(∇_s∇_s x)(E_i, E_j) + Γ0^k_ij, and for x = X the first
    term vanishes (∇_s∇_s X maps tangents to the normal).
    """
    E = ufl.Jacobian(geom.mesh)
    hess = ufl.grad(ufl.grad(geom.x))
    dual = geom.dual_basis()
    a, b, c, i, j, k = ufl.indices(6)
    return ufl.as_tensor(dual[a, k] * hess[a, b, c] * E[b, i] * E[c, j], (k, i, j))


class ShellState:
    """Everything a constitutive law may use, for displacement ``u`` (a Function).

    ``ref`` and ``cur`` are the SurfaceGeometry of X and x = X + u; ``strain`` is u_ij,
    ``bending_strain`` κ (the matrix [i, j] = κ_i^j), ``rotation_gradient`` Ω_i, and
    ``area_ratio`` J = dS/dS_0. Parameters such as Δμ are held by the laws themselves.
    """

    def __init__(self, mesh, u, X=None):
        self.mesh = mesh
        self.u = u
        self.X = meshes.position(mesh) if X is None else X
        self.ref = SurfaceGeometry(mesh, self.X)
        self.cur = SurfaceGeometry(mesh, self.X + u)
        self.strain = (self.cur.g - self.ref.g) / 2
        self.bending_strain = self.cur.C_mixed - self.ref.C_mixed
        self.christoffel_change = christoffel_change(self.cur)
        j, k = ufl.indices(2)
        eps_mixed = self.cur.g_inv * self.cur.epsilon  # [j, k] = ε^j_k
        i = ufl.Index()
        self.rotation_gradient = ufl.as_vector(
            eps_mixed[j, k] * self.christoffel_change[k, i, j] / 2, i
        )
        self.area_ratio = self.cur.sqrt_g / self.ref.sqrt_g

    def lowered_bending_strain(self):
        """c_ij = (G_ik κ_j^k + G_jk κ_i^k)/2, the paper's c_ij to first order."""
        Gk = self.ref.g * self.bending_strain.T
        return (Gk + Gk.T) / 2
