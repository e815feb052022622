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

    Three configurations, all on the same mesh (the parameter domain):
    - ``ref``: the start of the solve, x0 = X (``X``, default the mesh position);
    - ``cur``: x = X + u;
    - ``rest``: the stress-free surface of elastic laws (default ``ref``);
    - ``kink_ref``: the surface the edge kinks' change over the step is measured from
      (default ``ref``; ``kink_reference``, see `dynamics.Flow` under ALE).

    Elastic measures are taken from ``rest``: ``strain`` u_ij = (g - g_rest)/2,
    ``bending_strain`` κ = C_i^j - C_rest_i^j (the matrix [i, j]), ``rotation_gradient`` Ω_i,
    ``area_ratio`` J = dS/dS_rest. With a time step ``dt`` (a Constant) the state also has
    `rates`: the same measures between ``ref`` and ``cur``, divided by dt (backward Euler), so a
    viscous law pairs with exactly the δg, δC, δΓ of the virtual work with δX → v dt.
    Parameters such as Δμ are held by the laws themselves.
    """

    def __init__(self, mesh, u, X=None, rest=None, dt=None, kink_reference=None):
        self.mesh, self.u, self.dt = mesh, u, dt
        self._ref_is_mesh = X is None
        self.X = meshes.position(mesh) if X is None else X
        self.ref = SurfaceGeometry(mesh, self.X)
        # the surface the edge kinks' change over a step is measured from (`forms`): ``ref``,
        # or under ALE the surface before the step's nodes slid (`dynamics.Flow`)
        kinks = kink_reference
        self.kink_ref = self.ref if kinks is None else SurfaceGeometry(mesh, kinks)
        self.rest = self.ref if rest is None else SurfaceGeometry(mesh, rest)
        self.cur = SurfaceGeometry(mesh, self.X + u)
        self.christoffel_change = self._christoffel_from(self.rest, X is None and rest is None)
        self.strain = (self.cur.g - self.rest.g) / 2
        self.bending_strain = self.cur.C_mixed - self.rest.C_mixed
        self.rotation_gradient = self._rotation(self.christoffel_change)
        self.area_ratio = self.cur.sqrt_g / self.rest.sqrt_g

    def _christoffel_from(self, geom, is_mesh):
        """Γ(x) - Γ(geom); Γ of the mesh position itself is zero (see christoffel_change)."""
        change = christoffel_change(self.cur)
        return change if is_mesh else change - christoffel_change(geom)

    def _rotation(self, dGamma):
        """Ω_i = ε^j_k ΔΓ^k_ij / 2 in the current configuration."""
        i, j, k = ufl.indices(3)
        eps_mixed = self.cur.g_inv * self.cur.epsilon  # [j, k] = ε^j_k
        return ufl.as_vector(eps_mixed[j, k] * dGamma[k, i, j] / 2, i)

    def rates(self):
        """(v_ij, Ċ_i^j, ω_i): the changes from ``ref`` to ``cur`` over ``dt``.

        v_ij = (g - g_ref)/(2 dt) (label ``DefinitionSymmetricVelocityGradient``); Ċ_i^j, the
        convected rate of the mixed curvature, stands for DC_ij/Dt (``DefinitionCorotational
        CurvatureTensor``): they agree on a flat surface and differ by terms of order C·v_ij
        on a curved one (a departure from the paper, required for one code path with the
        virtual work, which pairs m̄^i_j with δC_i^j); ω_i the rate of Ω_i.
        """
        if self.dt is None:
            raise ValueError("a rate-dependent (viscous) law needs a time step: use dynamics.Flow")
        dt = self.dt
        rotation = self._rotation(self._christoffel_from(self.ref, self._ref_is_mesh))
        return (
            (self.cur.g - self.ref.g) / (2 * dt),
            (self.cur.C_mixed - self.ref.C_mixed) / dt,
            rotation / dt,
        )

    def lowered_bending_strain(self):
        """c_ij = (G_ik κ_j^k + G_jk κ_i^k)/2 with G the rest metric: the paper's c_ij to
        first order."""
        Gk = self.rest.g * self.bending_strain.T
        return (Gk + Gk.T) / 2
