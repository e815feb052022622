"""Arbitrary Lagrangian–Eulerian mesh motion for fluid surfaces: tangential redistribution.

After the material (Lagrangian) step x_L = x^n + v Δt, the nodes slide in their tangent
planes, x^{n+1} = x_L + d with d = T a (T: two unit tangents per node, orthogonal to the
node's normal), where a minimises the Dirichlet energy of the position on the initial mesh,

    E(a) = ½ ∫_{mesh} |∇(x_L + T a)|² dA_0,   i.e.  (Tᵀ K0 T) a = -Tᵀ K0 x_L,

with K0 the vector Laplacian of the initial mesh (fixed). The minimiser is a discrete harmonic
map of the initial mesh onto the current surface restricted to tangential moves: it keeps
the triangles as well shaped as in the initial mesh's parametrisation. A move in the tangent
plane leaves the surface by ½ C_ij ξ^i ξ^j along the normal, which is added back (C from the
L2-projected Cartesian curvature tensor). Measured on a twisted sphere (tests/test_ale.py):
the volume changed by 4.5e-2 without the correction and 1.6e-3 with it (twist 1.2 z²), and
halving the twist divides the volume change by 4.6 and the radius error by 6.2.

Only for laws without a rest state (viscous, Helfrich, active): redistributing nodes changes
which material point a node carries, which an elastic law's rest state would have to follow.
Patterns of activity then have to be spatial (`patterns.Activity(..., frame="current")`).
"""

from __future__ import annotations

import dolfinx
import numpy as np
import ufl
from petsc4py import PETSc

from fenics_active import compat
from fenics_active.fields import Projector


class TangentialSmoothing:
    """x ← x + T a for the Function ``x`` (vector Lagrange), as in the module docstring.

    ``fixed``: local node (block) indices that must not move, the nodes of edge conditions
    and of the surface's boundary (a tangential move would slide them off the place their
    condition, or the boundary curve, puts them): their a is zero."""

    def __init__(self, x: dolfinx.fem.Function, options=None, fixed=()):
        self.x = x
        V = x.function_space
        self.V = V
        u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
        self.K0 = compat.assemble_matrix_once(ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx)
        imap = V.dofmap.index_map
        self.n_own = imap.size_local
        fixed = np.unique(np.asarray(fixed, dtype=np.int64))
        self.fixed = fixed[fixed < self.n_own]
        self.ksp = PETSc.KSP().create(V.mesh.comm)
        self.ksp.setOptionsPrefix("ale_")
        self.ksp.setType("preonly")
        self.ksp.getPC().setType("lu")
        self.ksp.getPC().setFactorSolverType("mumps")
        self.ksp.setFromOptions()

    def _tangents(self):
        """Unit normal N and tangents t1, t2 at the owned nodes, from the L2 projection of the
        normal of x; and the projected Cartesian curvature tensor S = e^i C_ij e^j."""
        if not hasattr(self, "_projectors"):
            from fenics_active.geometry import SurfaceGeometry

            geom = SurfaceGeometry(self.V.mesh, self.x)
            dual = geom.dual_basis()
            self._projectors = (
                Projector(geom.n, self.V, "normal"),
                Projector(dual * geom.C * dual.T, self._tensor_space(), "curvature"),
            )
        n, S = (project() for project in self._projectors)
        self._S = S.x.array.reshape(-1, 3, 3)[: self.n_own]
        N = n.x.array.reshape(-1, 3)[: self.n_own]
        N = N / np.linalg.norm(N, axis=1)[:, None]
        self._N = N
        helper = np.where(np.abs(N[:, [0]]) < 0.9, [[1.0, 0, 0]], [[0, 1.0, 0]])
        t1 = np.cross(N, helper)
        t1 /= np.linalg.norm(t1, axis=1)[:, None]
        return t1, np.cross(N, t1)

    def _basis(self):
        """T as a (3N × 2N) AIJ matrix, rows laid out like the dofs of x."""
        t1, t2 = self._tangents()
        comm = self.V.mesh.comm
        T = PETSc.Mat().createAIJ(
            ((3 * self.n_own, None), (2 * self.n_own, None)), nnz=2, comm=comm
        )
        r0 = T.getOwnershipRange()[0]
        c0 = T.getOwnershipRangeColumn()[0]
        held = np.zeros(self.n_own, dtype=bool)
        held[self.fixed] = True
        for i in np.flatnonzero(~held):  # a held node's rows stay empty: T a = 0 there
            for k in range(3):
                T.setValues([r0 + 3 * i + k], [c0 + 2 * i, c0 + 2 * i + 1], [t1[i, k], t2[i, k]])
        T.assemble()
        return T

    def _hold(self, A, c0):
        """A held node's rows and columns of A = Tᵀ K0 T are empty: 1 on their diagonal
        (and a zero right-hand side) gives a = 0 there."""
        unit = A.createVecLeft()
        unit.set(0.0)
        held = (c0 + 2 * self.fixed[:, None] + np.arange(2)).ravel().astype(PETSc.IntType)
        unit.setValues(held, np.ones(len(held)))
        unit.assemble()
        A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, False)
        A.setDiagonal(unit, addv=PETSc.InsertMode.ADD_VALUES)
        unit.destroy()

    def _tensor_space(self):
        if not hasattr(self, "_T_space"):
            degree = self.V.ufl_element().degree
            self._T_space = dolfinx.fem.functionspace(self.V.mesh, ("Lagrange", degree, (3, 3)))
        return self._T_space

    def apply(self) -> float:
        """Redistribute; returns the largest nodal move (all ranks)."""
        T = self._basis()
        A = self.K0.PtAP(T)
        self._hold(A, T.getOwnershipRangeColumn()[0])
        rhs_full = self.K0.createVecLeft()
        xv = compat.petsc_vec(self.x)
        self.K0.mult(xv, rhs_full)
        rhs = T.createVecRight()
        T.multTranspose(rhs_full, rhs)
        rhs.scale(-1.0)
        a = rhs.duplicate()
        self.ksp.setOperators(A)
        self.ksp.solve(rhs, a)
        d = rhs_full.duplicate()
        T.mult(a, d)
        # back onto the surface to second order: x(ξ) = x + e_i ξ^i - ½ C_ij ξ^i ξ^j n
        dn = d.array.reshape(-1, 3)
        bend = np.einsum("ni,nij,nj->n", dn, self._S, dn)
        dn -= 0.5 * bend[:, None] * self._N
        xv.axpy(1.0, d)
        self.x.x.scatter_forward()
        move = d.norm(PETSc.NormType.INFINITY)
        for obj in (T, A, rhs_full, rhs, a, d):
            obj.destroy()
        return move
