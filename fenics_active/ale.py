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
halving the twist divides the volume change by 4.6 and the radius error by 6.2. Where the
enclosed volume is held (``keep_volume``), a uniform move along the normals then puts it
back to its value before the slide (`TangentialSmoothing.restore_volume`).

On P2 surfaces each edge's middle node is then put back at the middle of its own curved edge
(`centre_edges`): the slides place the nodes in a harmonic map but do not keep a middle node
half-way between its edge's ends, and nodes carried by a shearing flow drift along their
edges. Measured on the friction sphere of `demos/self_organised_constriction.py` (h = 0.25):
by t = 1.59 the middle nodes had drifted by up to 0.15 edge lengths and the P2 map's area
element fell to 0.24 of its cell mean inside a few cells (a drift of 1/4 folds it at a corner),
where the corner-based quality still read 0.51; Newton then stopped converging there at
every Δt, its iterates differing in seven nodes. Centred, the same run steps on in 2
iterations. Only middle nodes that drifted by more than `CENTRE_ABOVE` (0.05 edge lengths)
are moved: centring changes the surface, and done everywhere after every slide it moved the
cortex side by side off its axisymmetric solution (`centre_edges`).

Nodes of the surface's boundary and of edge conditions stay in place, except those on a
symmetry plane (`boundary.Symmetry`), which slide along their edge within the plane: the
material flows along a symmetry edge, and held nodes there would collect it
(`dynamics.Flow._held_nodes`).

Only for laws without a rest state (viscous, Helfrich, active): redistributing nodes changes
which material point a node carries, which an elastic law's rest state would have to follow.
Patterns of activity then have to be spatial (`patterns.Activity(..., frame="current")`).
"""

from __future__ import annotations

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import compat
from fenics_active.fields import Projector

# the drift of a middle node along its edge (in edge lengths) above which `centre_edges`
# puts it back (see there)
CENTRE_ABOVE = 0.05


class TangentialSmoothing:
    """x ← x + T a for the Function ``x`` (vector Lagrange), as in the module docstring.

    ``fixed``: local node (block) indices that must not move, the nodes of edge conditions
    and of the surface's boundary (a tangential move would slide them off the place their
    condition, or the boundary curve, puts them): their a is zero. ``sliding``: local node
    indices → a coordinate axis, for nodes on a symmetry plane x_axis = const (an edge of
    `boundary.Symmetry`): they slide along the edge only, in the direction N × e_axis
    (tangent to the surface and in the plane), and their axis coordinate does not change.

    ``keep_volume``: the slide leaves (1/3)∮ x·n dS unchanged (`restore_volume`), for
    surfaces whose enclosed volume is held."""

    def __init__(
        self, x: dolfinx.fem.Function, options=None, fixed=(), sliding=None, keep_volume=False,
        centre_above=CENTRE_ABOVE,
    ):  # fmt: skip
        self.x, self.centre_above = x, float(centre_above)
        V = x.function_space
        self.V = V
        u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
        self.K0 = compat.assemble_matrix_once(ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx)
        imap = V.dofmap.index_map
        self.n_own = imap.size_local
        fixed = np.unique(np.asarray(fixed, dtype=np.int64))
        self.fixed = fixed[fixed < self.n_own]
        sliding = {int(i): int(a) for i, a in (sliding or {}).items() if i < self.n_own}
        self.sliding = np.array(sorted(set(sliding) - set(self.fixed.tolist())), dtype=np.int64)
        self.sliding_axis = np.array([sliding[i] for i in self.sliding], dtype=np.int64)
        self.ksp = PETSc.KSP().create(V.mesh.comm)
        self.ksp.setOptionsPrefix("ale_")
        self.ksp.setType("preonly")
        self.ksp.getPC().setType("lu")
        self.ksp.getPC().setFactorSolverType("mumps")
        self.ksp.setFromOptions()
        self._volume = self._volume_forms() if keep_volume else None

    def _volume_forms(self):
        """V(x) = (1/3)∫ x·n dS and its derivative along the Function ``self._push``."""
        from fenics_active.geometry import SurfaceGeometry

        geom = SurfaceGeometry(self.V.mesh, self.x)
        dx = ufl.dx(
            domain=self.V.mesh, metadata={"quadrature_degree": 2 * self.V.ufl_element().degree}
        )
        volume = ufl.dot(self.x, geom.n) / 3 * geom.area_ratio * dx
        self._push = dolfinx.fem.Function(self.V)
        return compat.form(volume), compat.form(ufl.derivative(volume, self.x, self._push))

    def _enclosed(self, form) -> float:
        return self.V.mesh.comm.allreduce(compat.assemble_scalar(form), op=MPI.SUM)

    def restore_volume(self, target: float) -> float:
        """Move the nodes that may move (not held; those on symmetry planes within their
        plane) by a uniform distance s along their normals so that V = ``target`` (Newton
        on s, to 1e-13 V; one or two steps after a slide). Measured on
        `scenes.cortex_octant`: without it the slides had changed the volume by 5e-6 at
        t = 2 (steadily accumulating). Returns the volume before."""
        value, rate = self._volume
        push = self._N.copy()
        push[self.fixed] = 0.0
        push[self.sliding, self.sliding_axis] = 0.0
        self._push.x.array[:] = 0.0
        self._push.x.array[: 3 * self.n_own] = push.ravel()
        self._push.x.scatter_forward()
        before = volume = self._enclosed(value)
        for _ in range(5):
            if abs(volume - target) <= 1e-13 * abs(target):
                break
            self.x.x.array[:] += (target - volume) / self._enclosed(rate) * self._push.x.array
            volume = self._enclosed(value)
        return before

    def _tangents(self):
        """Unit normal N and tangents t1, t2 at the owned nodes, from the L2 projection of the
        normal of x; and the projected Cartesian curvature tensor S = e^i C_ij e^j."""
        if not hasattr(self, "_projectors"):
            from fenics_active.geometry import SurfaceGeometry

            geom = SurfaceGeometry(self.V.mesh, self.x)
            dual = geom.dual_basis()
            # a rule exact for the mass matrix (2 × degree): UFL's estimate for the curvature
            # of a P2 position is degree 74, 0.50 s per projection on 1,246 cells
            degree = 2 * self.V.ufl_element().degree
            dx = ufl.dx(domain=self.V.mesh, metadata={"quadrature_degree": degree})
            self._projectors = (
                Projector(geom.n, self.V, "normal", dx),
                Projector(dual * geom.C * dual.T, self._tensor_space(), "curvature", dx),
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
        if self.sliding.size:  # along the edge: t1 = N × e_axis, no t2
            t1, t2 = t1.copy(), t2.copy()
            along = np.cross(self._N[self.sliding], np.eye(3)[self.sliding_axis])
            t1[self.sliding] = along / np.linalg.norm(along, axis=1)[:, None]
            t2[self.sliding] = 0.0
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
        held = (c0 + 2 * self.fixed[:, None] + np.arange(2)).ravel()
        held = np.concatenate([held, c0 + 2 * self.sliding + 1]).astype(PETSc.IntType)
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

    def centre_edges(self, above: float | None = None) -> float:
        """On a P2 triangle surface, move the middle node m of each edge whose drift |δ|
        exceeds ``above`` (default ``centre_above``) along its edge's curve
        x(s) = a + s (b − a) + 4 s (1 − s) w, w = m − (a + b)/2, to the point whose chord
        coordinate is ½: s + 4δ s(1 − s) = ½ with δ = w·(b − a)/|b − a|², the root
        s = 1/(1 + 4δ + √(1 + 16δ²)) (the same for either orientation of the edge). Held
        nodes stay; middle nodes of symmetry-plane edges stay in the plane (a, b and m are in
        it; their plane coordinate is kept exactly, as in `apply`). Other degrees: nothing.
        Returns the largest |δ| found before (all ranks).

        Why a threshold: the new quadratic through a, m, b is not the old curve (they differ
        by an odd mode of size 16 δ × the edge's bulge), so centring changes the surface. Done
        after every slide (stop 25), these changes moved the cortex side by side's furrow
        radius off its axisymmetric solution twice as fast (1.0e-2 against 4.9e-3 at
        t = 11.3), where its drift never exceeds 0.018 in 12 time units; a drift of 0.05
        costs a P2 cell 4 % of its corner quality, ¼ folds it."""
        above = self.centre_above if above is None else float(above)
        if self.V.element.basix_element.degree != 2 or self.V.mesh.topology.cell_name() != (
            "triangle"
        ):
            return 0.0
        dm = self.V.dofmap.list
        X = self.x.x.array.reshape(-1, 3)
        new = X.copy()
        drift = 0.0
        for mid, i, j in ((3, 1, 2), (4, 0, 2), (5, 0, 1)):  # basix: edge k is opposite k
            a, b, m = X[dm[:, i]], X[dm[:, j]], X[dm[:, mid]]
            chord, w = b - a, m - (a + b) / 2
            delta = np.einsum("ij,ij->i", w, chord) / np.einsum("ij,ij->i", chord, chord)
            s = 1.0 / (1 + 4 * delta + np.sqrt(1 + 16 * delta**2))
            moved = np.abs(delta) > above
            centred = a + s[:, None] * chord + (4 * s * (1 - s))[:, None] * w
            new[dm[moved, mid]] = centred[moved]
            drift = max(drift, float(np.abs(delta).max(initial=0.0)))
        new[self.fixed] = X[self.fixed]
        new[self.sliding, self.sliding_axis] = X[self.sliding, self.sliding_axis]
        self.x.x.array[:] = new.reshape(-1)
        self.x.x.scatter_forward()
        return self.V.mesh.comm.allreduce(drift, op=MPI.MAX)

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
        dn[self.sliding, self.sliding_axis] = 0.0  # exactly on the plane
        before = self._enclosed(self._volume[0]) if self._volume else None
        xv.axpy(1.0, d)
        self.x.x.scatter_forward()
        self.centre_edges()
        if before is not None:
            self.restore_volume(before)
        move = d.norm(PETSc.NormType.INFINITY)
        for obj in (T, A, rhs_full, rhs, a, d):
            obj.destroy()
        return move
