"""Membrane strain by Regge interpolation: the cure for membrane locking of thin curved shells.

Neunteufel & Schöberl, "Avoiding membrane locking with Regge interpolation", CMAME 373 (2021)
113524. On a curved shell of low degree the membrane energy of an inextensional bending mode
is not zero in the discrete space, and the membrane (∝ t) then stiffens bending (∝ t³) by a
factor that grows like (R/t)² (benchmarks/results/locking.csv: P2 finds 0.2 of the crown
deflection of a ring at R/t = 10⁴). Interpolating the strain into the Regge space of degree
k − 1 relaxes the constraint enough that bending modes stay inextensional.

For displacements of degree k, on every cell T separately, the pulled-back Green–Lagrange strain
ε̂(u) = (g − G)/2 (covariant components in the cell coordinates ξ, `kinematics.ShellState.
strain`) is replaced by its canonical Regge interpolant Π ε̂ ∈ Regge_{k−1}(T̂): the
tangential–tangential moments on every edge against P_{k−1}(E) and the cell moments against
P_{k−2} symmetric tensors. The tangential–tangential trace of ε̂ on an edge, |∂_t x|² − |∂_t X|²,
is the same from both cells, so Π ε̂ is tt-continuous: no global Regge space is needed and
everything below is cell by cell. The membrane energy of a Hookean law (E1, E2; label
``ElasticConstitutiveEquationtij``), per rest area, is

    W = Σ_T ∫_T [E1/2 Πε̂ : G⁻¹ Πε̂ G⁻¹ + E2/2 (G⁻¹ : Πε̂)²] dS_G = Σ_T ½ e_Tᵀ M_T e_T,

with e_T the Regge coefficients of Πε̂ and M_T the cell's Regge mass matrix weighted by the
moduli and the rest metric G. Residual and Jacobian are its exact derivatives,

    r_T = B_Tᵀ M_T e_T,   K_T = B_Tᵀ M_T B_T + Σ_q c_q : sym(∂e_a ᵀ ∂e_b),   B_T = ∂e_T/∂u,

where c = Iᵀ M_T e_T are the dual stresses at the interpolation points (I: the element's
interpolation matrix) and ∂e_a = ∇φ_a E the change of the cell basis e_i = ∂_i x by the
displacement basis function φ_a (ε̂ is quadratic in u, so this is the whole second
derivative). ε̂ and ∂ε̂/∂u at the points are compiled `dolfinx.fem.Expression`s; ∂e_a is
the reference derivative of φ_a, the same on every cell, so Σ_k ∂e_a ∂e_b is taken once.
The products are batched matrix products over the rank's own cells (numpy), added to the
assembled residual and Jacobian.

Mixed Newton (Magisano, Leonetti & Garcea, CMAME 313 (2017) 986): the membrane stress of
the Jacobian's geometric term is an unknown of its own. Newton on the pair (u, s), with the
constitutive equation Πε̂(u) = M⁻¹ s written at the interpolation points, eliminates s and
leaves, in every iteration,

    (Bᵀ M B + G(ŝ)) Δu = −r(u_k),   ŝ = M ê,   ê = e(u_{k−1}) + B(u_{k−1}) (u_k − u_{k−1}),

with G(ŝ) the geometric term above at the dual stresses of ŝ: the residual is the one above,
so the solution and the convergence test are those of the displacement formulation; only
the path differs. The standard Jacobian takes ŝ = M e(u_k), in which the quadratic part of
ε̂ along a rotating step counts as stretch: a step that turns a cell by φ "stretches" it by
φ²/2 and its membrane stiffness (∝ t, against bending ∝ t³) throws the next iterate back
(measured, with the same steps: end-shear 31 → 17 SNES iterations; slit-annular, 16 × 100,
diverged at Δλ = 0.1 and took 23 at 0.05; mixed: 6 at 0.1). ê is e itself at the first
Jacobian of a solve that starts where nothing converged before; after a converged solve
the linearisation at its state carries over into the next (`end_solve`), so a predictor's
step counts as a Newton step from it. Outside a solve (stability, adjoints, finite-
difference tests) the Jacobian is the exact derivative. ``mixed=False`` keeps the standard
iteration.

The cell moments are taken with a rule exact for ε̂ (`hhj.regge_exact`): basix's own rule is
exact only on affine cells, and with it P2 locks again on curved cells (measured for the linear
HHJ shell). The edge moments use basix's k Gauss points: exact for the linearised strain on
geometry of order ≤ 2, and the same physical points from both cells, which is what keeps the
interpolant tt-continuous. For the nonlinear strain they are exact at k = 2 only (the
moment's integrand has degree 3k − 3 on an edge, the rule 2k − 1). A Gauss rule exact for it
was tried (stop 38) and not adopted: the P3 end-shear tip moved by 8e-9 of itself, the HHJ
roll-up's error against its own model went from 2.46e-6 to 3.60e-6 L on 16 P3 cells and
stayed within 3e-9 L of itself on 32 P3 and 8 P4 cells, with more points to evaluate.

Departures: only the E1, E2 energy is interpolated; every other term of the laws (couplings
K1, K2, G1, G2, active and Helfrich tensions) sees the strain and metric of u itself.
"""

from __future__ import annotations

import basix
import numpy as np
import ufl
from petsc4py import PETSc

from fenics_active import compat
from fenics_active.hhj import regge_exact


def _first_subspace_positions(W) -> np.ndarray:
    """Where the dofs of ``W.sub(0)`` sit in a cell's dof list of the mixed space ``W`` (the
    same in every cell: the element's layout)."""
    cell, sub = W.dofmap.cell_dofs(0), W.sub(0).dofmap.cell_dofs(0)
    return np.array([int(np.flatnonzero(cell == d)[0]) for d in sub])


class ReggeMembrane:
    """The Hookean membrane energy (moduli E1, E2) with the strain interpolated into Regge,
    as a cell operator of a `solvers.NewtonSolver` (``add_residual``, ``add_jacobian``).

    ``state``: the problem's `kinematics.ShellState`; ``E1``, ``E2``: numbers, Constants,
    Functions or UFL; ``bcs``: the problem's Dirichlet conditions (their rows and columns
    are left to the assembler); ``quadrature_degree``: the rule of the mass matrices.
    With a mixed space ``V`` (displacement first, e.g. `hhj_shell.HHJShell`), ``unknown`` is
    its Function, of which ``state.u`` is the first sub-function, and ``degree`` the
    displacement degree. ``mixed``: the mixed Newton iteration (module docstring); False:
    the standard one.
    """

    def __init__(
        self, state, V, E1, E2, quadrature_degree, bcs=(), unknown=None, degree=None, mixed=True
    ):
        mesh = state.mesh
        if mesh.basix_cell() != basix.CellType.triangle:
            raise ValueError("membrane='regge' needs a triangle mesh (Regge elements on triangles)")
        k, g = degree or V.ufl_element().degree, mesh.geometry.cmap.degree
        if k < 2:
            raise ValueError(f"membrane='regge' needs displacements of degree >= 2, got {k}")
        self.state, self.mesh = state, mesh
        self.mixed = bool(mixed)
        self.suspended = False  # by `solvers.NewtonSolver` for a standard attempt
        self._tracking, self._last, self._anchor = False, None, None
        # cell moments against P_{k-2} of the strain, a polynomial of degree 2 max(k, g) - 2
        self.element = regge_exact(k - 1, (k - 2) + 2 * (max(k, g) - 1))
        points = self.element.points
        self.npts = points.shape[0]
        dw = ufl.TrialFunction(V)
        du = dw if unknown is None else ufl.split(dw)[0]
        strain = state.strain
        E = ufl.Jacobian(mesh)
        self.strain = self._expression(strain, points)
        w = state.u if unknown is None else unknown
        self.unknown = w
        self.dstrain = self._expression(ufl.derivative(strain, w, dw), points)
        self._mass_setup(state, E1, E2, quadrature_degree)
        self.cells = np.arange(mesh.topology.index_map(2).size_local, dtype=np.int32)
        bs = V.dofmap.index_map_bs
        # cell dofs that carry the displacement: all of them, or those of a mixed space's
        # first sub-space (the other columns of ∂ε̂/∂w vanish)
        self.columns = slice(None) if unknown is None else _first_subspace_positions(V)
        dofmap = V.dofmap.list[: self.cells.size][:, self.columns]
        self.blocks = dofmap  # block (node) indices of every owned cell
        self.dofs = (dofmap[:, :, None] * bs + np.arange(bs)).reshape(dofmap.shape[0], -1)
        fixed = np.zeros(V.dofmap.index_map.size_local * bs + V.dofmap.index_map.num_ghosts * bs)
        for bc in bcs:
            fixed[bc.dof_indices()[0]] = 1.0
        self.keep = 1.0 - fixed[self.dofs]  # (cells, dofs): 0 at Dirichlet dofs
        self.pairs = self._basis_pairs(ufl.grad(du) * E, points)

    def _expression(self, expr, points):
        return compat.expression_at(expr, points)

    def _mass_setup(self, state, E1, E2, quadrature_degree):
        """Expression of the 4 × 4 modulus tensor A[ab, cd] = (E1 G^ac G^bd + E2 G^ab G^cd)
        √G at the points of a rule of ``quadrature_degree``, and the Regge basis there."""
        q, self.weights = basix.make_quadrature(basix.CellType.triangle, quadrature_degree)
        G_inv, sqrt_G = state.rest.g_inv, state.rest.sqrt_g
        a, b, c, d = ufl.indices(4)
        A = (E1 * G_inv[a, c] * G_inv[b, d] + E2 * G_inv[a, b] * G_inv[c, d]) * sqrt_G
        self.moduli = self._expression(ufl.as_tensor(A, (a, b, c, d)), q)
        # tabulate: (derivatives, points, basis functions, value size) -> (points, 4, basis)
        basis = self.element.tabulate(0, q)[0].transpose(0, 2, 1)
        # M_T = A_T : P with P[q, ab, i, j] = w_q basis[q, a, i] basis[q, b, j]: one product
        # of the cells' moduli at the points with a fixed matrix
        n = basis.shape[-1]
        self._mass_basis = np.einsum("q,qai,qbj->qabij", self.weights, basis, basis).reshape(
            -1, n * n
        )

    def _basis_pairs(self, dbasis, points) -> np.ndarray:
        """P[ijq, a, b] = Σ_k ∂_i e_a,k ∂_j e_b,k at the interpolation points: the product of
        the displacement basis' changes of the cell basis in the geometric term. ∂e_a =
        ∇φ_a E = ∂φ_a/∂ξ is the reference derivative of φ_a, the same on every cell and at
        every state, so P is evaluated once (and checked to be the same on every cell)."""
        de = self._at_points(self._expression(dbasis, points), (3, 2), dofs=True)
        if de.shape[0] and not np.allclose(de, de[:1], rtol=0.0, atol=1e-12 * np.abs(de).max()):
            raise RuntimeError("the reference derivatives of the basis differ between cells")
        de = de[0] if de.shape[0] else np.zeros(de.shape[1:])
        ndofs = de.shape[-1]
        return np.einsum("kiqa,kjqb->ijqab", de, de).reshape(-1, ndofs, ndofs)

    # cell arrays ------------------------------------------------------------------------
    def _at_points(self, expression, value_shape, dofs=False):
        """The values of ``expression`` on the owned cells, (cells, *value_shape, points[,
        dofs]): the point axis after the value axes, as the interpolation matrix wants."""
        n = self.cells.size
        values = expression.eval(self.mesh, self.cells)
        tail = (-1,) if dofs else ()
        values = values.reshape(n, self.npts, *value_shape, *tail)
        if dofs:
            values = values[..., self.columns]
        return np.moveaxis(values, 1, 1 + len(value_shape))

    def mass(self) -> np.ndarray:
        """M_T for every owned cell, (cells, nR, nR)."""
        A = self.moduli.eval(self.mesh, self.cells).reshape(self.cells.size, -1)
        n = self.element.dim
        return (A @ self._mass_basis).reshape(-1, n, n)

    def coefficients(self):
        """e_T = I ε̂(points) for every owned cell, (cells, nR)."""
        values = self._at_points(self.strain, (4,)).reshape(self.cells.size, -1)
        return values @ self.element.interpolation_matrix.T

    def energy(self) -> float:
        """W on this rank's cells (sum over ranks for the total)."""
        e = self.coefficients()
        return 0.5 * float(np.einsum("ci,cij,cj->", e, self.mass(), e, optimize=True))

    def _derivative(self):
        """B_T = I ∂ε̂/∂u, (cells, nR, dofs)."""
        n, ndofs = self.dofs.shape
        values = self._at_points(self.dstrain, (4,), dofs=True).reshape(n, -1, ndofs)
        return np.matmul(self.element.interpolation_matrix, values)

    # contributions to the solver's vector and matrix -------------------------------------
    def add_residual(self, local: np.ndarray) -> None:
        """Add r_T into ``local`` (the owned and ghost entries of the residual, before the
        reverse scatter)."""
        stress = np.matmul(self.mass(), self.coefficients()[:, :, None])
        r = np.matmul(self._derivative().transpose(0, 2, 1), stress)[:, :, 0]
        np.add.at(local, self.dofs.ravel(), r.ravel())

    def begin_solve(self) -> None:
        """Start a Newton solve: the mixed stress follows the iterates from the last
        converged state (`end_solve`), or from the first iterate."""
        self._tracking, self._last = True, self._anchor

    def end_solve(self, converged: bool) -> None:
        """End a solve: a converged state anchors the next solve's first step; outside
        solves `add_jacobian` is the exact derivative."""
        if converged:
            self.anchor(True)
        self._tracking, self._last = False, None

    def anchor(self, here: bool) -> None:
        """Anchor the next solve's first mixed step at the present, converged state (a
        continuation's restart), or drop the anchor (``here=False``: the reference moved)."""
        self._anchor = None
        if here and self.mixed:
            e, B = self.coefficients(), self._derivative()
            self._anchor = (self.unknown.x.array[self.dofs], e, B, e)

    def _mixed_coefficients(self, e, B):
        """ê of the mixed Newton step (module docstring): the strain linearised at the
        previous Jacobian's point, e(u_k) + B(u_k)(u − u_k) (the same ê again at the same
        point); e itself at a solve's first Jacobian without an anchor, and outside solves."""
        if not (self._tracking and self.mixed) or self.suspended:
            return e
        values = self.unknown.x.array[self.dofs]
        last, self._last = self._last, None
        if last is None:
            hat = e
        elif np.array_equal(values, last[0]):
            hat = last[3]
        else:
            hat = last[1] + np.einsum("cid,cd->ci", last[2], values - last[0])
        self._last = (values, e, B, hat)
        return hat

    def add_jacobian(self, A: PETSc.Mat) -> None:
        """Add K_T into ``A`` (after the assembler; Dirichlet rows and columns untouched)."""
        M, e, B = self.mass(), self.coefficients(), self._derivative()
        K = np.matmul(B.transpose(0, 2, 1), np.matmul(M, B))
        stress = np.matmul(M, self._mixed_coefficients(e, B)[:, :, None])[:, :, 0]
        n, ndofs = self.dofs.shape
        dual = (stress @ self.element.interpolation_matrix).reshape(n, 2, 2, self.npts)
        dual = (dual + dual.transpose(0, 2, 1, 3)) / 2
        K += (dual.reshape(n, -1) @ self.pairs.reshape(-1, ndofs * ndofs)).reshape(K.shape)
        K *= self.keep[:, :, None] * self.keep[:, None, :]
        A.assemblyBegin(PETSc.Mat.AssemblyType.FLUSH)
        A.assemblyEnd(PETSc.Mat.AssemblyType.FLUSH)
        blocks = np.ascontiguousarray(self.blocks, dtype=PETSc.IntType)
        A.setValuesBlockedLocalRCV(blocks, blocks, K, addv=PETSc.InsertMode.ADD_VALUES)
