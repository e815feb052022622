"""Linear Kirchhoff–Love (Koiter) shell by Hellan–Herrmann–Johnson moments, membrane-locking
free through Regge interpolation of the membrane strain.

The method (Neunteufel & Schöberl, "The Hellan-Herrmann-Johnson method for nonlinear shells",
Computers & Structures 225 (2019) 106109; "Avoiding membrane locking with Regge
interpolation", CMAME 373 (2021) 113524), here in its LINEAR form: the Koiter shell linearised
about the reference surface, isotropic Hookean moduli (E, ν, thickness t), serial only.

Spaces on a triangulated surface in 3D (geometry order g ≤ 2), degree k ≥ 2:
  u ∈ [P_k]³ (Cartesian displacement, C0), σ ∈ HHJ_{k−1} (tangential symmetric moment tensors
  whose normal–normal component σ_μμ is single-valued on every edge).

Saddle point: find (u, σ) with, for all (v, τ),
  a_m(u, v) + b(σ, v) = f(v),    b(τ, u) − ∫ C⁻¹σ : τ = 0,
  a_m(u, v) = ∫ A Π ε(u) : Π ε(v),   ε(u) = sym(P ∇u P),   P = I − N ⊗ N,
  A e = E t/(1 − ν²) ((1 − ν) e + ν tr(e) P),   C⁻¹ m = 12/(E t³) ((1 + ν) m − ν tr(m) P),
  b(τ, u) = Σ_T ∫_T τ : H_N(u) − Σ_E ∫_E τ_μμ [[(∇u μ)·N]],   H_N(u)_ij = N_k ∂_i ∂_j u_k,
with N = J₀ × J₁/|J₀ × J₁| the normal of each cell (the mesh must be consistently oriented),
μ each cell's own outward conormal and [[·]] the sum over the two cells of an edge. σ is the
bending moment: σ = C H_N(u) in the smooth limit, with C m = D((1 − ν) m + ν tr(m) P) and
D = E t³/(12(1 − ν²)); it is solved for as D s̃ (s̃ the unknown) so that all blocks scale alike.

Regge interpolation: Π maps ε(u) cell by cell into discontinuous Regge_{k−1} by the canonical
Regge interpolant: tangential–tangential moments on each edge against P_{k−1}(E) and cell
moments against P_{k−2} symmetric tensors. Without Π (``regge=False``) P2 locks in membrane on
thin curved shells. The cell moments must be integrated EXACTLY: basix's Regge element uses a
rule exact only on affine cells (for Regge_1 the centroid), and on curved cells that
interpolant is not the canonical one and P2 locks again. On the reference cell the pulled-back
strain J^T ε(u) J = sym(J^T ∂û/∂ξ) is a polynomial of degree k + g − 2, so a rule of degree
2k + g − 4 is exact; basix's edge rule (k Gauss points) is exact for g ≤ 2. The membrane
operator is K = Πᵀ M_R Π, M_R the mass matrix of A on discontinuous Regge_{k−1}; Π is
assembled from an Expression of ε(TrialFunction) at the Regge points of every cell.

Edge conditions (`fenics_active.boundary`): the displacement conditions of each class hold
strongly. Where the rotation is prescribed (Clamped, Symmetry: ``prescribes_rotation``) the edge
term of b is kept on the boundary, which imposes (∇u μ)·N = 0 weakly, and σ_μμ is free; on
every other boundary edge (free, SimplySupported) σ_μμ = 0 is essential and the edge term
drops out.
"""

from __future__ import annotations

import time
from types import SimpleNamespace

import basix
import basix.ufl
import dolfinx
import dolfinx.fem.petsc
import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import compat, fields
from fenics_active.loads import LineForce, PointForce, SurfaceForce
from fenics_active.solvers import SolveReport


def _rule(cell, points):
    """The weights of the basix quadrature rule whose points are ``points``."""
    for degree in range(30):
        for kind in (basix.QuadratureType.default, basix.QuadratureType.gauss_jacobi):
            q, w = basix.make_quadrature(cell, degree, rule=kind)
            if q.shape == points.shape and np.allclose(q, points):
                return w
    raise RuntimeError("no basix rule has the interpolation points of the Regge element")


def regge_exact(degree: int, quadrature_degree: int, cell=basix.CellType.triangle):
    """basix's Regge element of ``degree`` with its cell moments taken by a rule of
    ``quadrature_degree`` (same functionals on polynomials, so the same basis; different,
    exact, interpolation of the non-polynomial pulled-back strain of a curved cell)."""
    e = basix.create_element(basix.ElementFamily.Regge, cell, degree)
    x = [[np.array(a) for a in xs] for xs in e.x]
    M = [[np.array(a) for a in ms] for ms in e.M]
    old, moments = x[2][0], M[2][0]
    if old.shape[0]:
        q = moments[:, :, :, 0] / _rule(cell, old)[None, None, :]  # test functions at old points
        poly = basix.PolynomialType.legendre
        basis = basix.tabulate_polynomials(poly, cell, degree - 1, old)
        coef = np.linalg.lstsq(basis.T, q.reshape(-1, q.shape[2]).T, rcond=None)[0]
        new, w = basix.make_quadrature(cell, quadrature_degree)
        q_new = (basix.tabulate_polynomials(poly, cell, degree - 1, new).T @ coef).T
        x[2][0] = new
        M[2][0] = (q_new.reshape(q.shape[0], q.shape[1], -1) * w)[:, :, :, None]
    x = [[np.ascontiguousarray(a, dtype=np.float64) for a in xs] for xs in x]
    M = [[np.ascontiguousarray(a, dtype=np.float64) for a in ms] for ms in M]
    return basix.create_custom_element(
        cell, list(e.value_shape), e.wcoeffs, x, M, 0, e.map_type, e.sobolev_space, False,
        e.embedded_subdegree, e.embedded_superdegree, e.polyset_type,
    )  # fmt: skip


def measures(surface, quadrature_degree) -> SimpleNamespace:
    """dx, dS and ds (by the surface's facet tags) with the rule of ``quadrature_degree``."""
    md = {"quadrature_degree": quadrature_degree}
    mesh = surface.mesh
    return SimpleNamespace(
        dx=ufl.dx(domain=mesh, metadata=md),
        dS=ufl.dS(domain=mesh, metadata=md),
        ds=ufl.ds(domain=mesh, subdomain_data=surface.facet_tags, metadata=md),
    )


def _node_dof(V, point) -> int:
    """The dof of the scalar sub-space ``V`` at the mesh node ``point``."""
    p = np.asarray(point, dtype=float)

    def near(x):
        return np.linalg.norm(x.T - p, axis=1) < 1e-8 * max(1.0, np.linalg.norm(p))

    dofs = dolfinx.fem.locate_dofs_geometrical((V, V.collapse()[0]), near)[0]
    if len(dofs) != 1:
        raise ValueError(f"point force at {tuple(point)}: no mesh node there")
    return int(dofs[0])


class LinearHHJShell:
    """The linear HHJ Koiter shell on ``surface`` (a `meshes.Surface` of triangles, geometry
    order ≤ 2).

    ``boundary``: conditions of `fenics_active.boundary` (Clamped, SimplySupported, Symmetry,
    Pinned); ``loads``: SurfaceForce, LineForce and PointForce of `fenics_active.loads`
    (dead, load factor 1). ``regge=False`` gives the plain membrane term (which locks).
    """

    def __init__(
        self, surface, E, nu, t, boundary=(), loads=(), degree=2, regge=True,
        quadrature_degree=None,
    ):  # fmt: skip
        if surface.comm.size > 1:
            raise ValueError("LinearHHJShell is serial: run it on one rank")
        if degree < 2:
            raise ValueError(f"LinearHHJShell needs degree >= 2, got {degree}")
        if surface.mesh.basix_cell() != basix.CellType.triangle:
            raise ValueError("LinearHHJShell needs a triangle mesh")
        self.mesh, self.surface, self.degree, self.regge = surface.mesh, surface, degree, regge
        self.geometry_order = self.mesh.geometry.cmap.degree
        if self.geometry_order > 2:
            raise ValueError("LinearHHJShell: geometry order > 2 (the edge rule is not exact)")
        # Constants: a new thickness or modulus reuses the compiled forms
        self.E, self.nu, self.t = (dolfinx.fem.Constant(self.mesh, float(c)) for c in (E, nu, t))
        self.boundary, self.loads = list(boundary), list(loads)
        self.quadrature_degree = quadrature_degree or 2 * degree
        self.times = {"compile": 0.0, "assemble": 0.0, "solve": 0.0}
        cell = self.mesh.basix_cell()
        elements = [
            basix.ufl.element("Lagrange", cell, degree, shape=(3,)),
            basix.ufl.element("HHJ", cell, degree - 1),
        ]
        self.W = dolfinx.fem.functionspace(self.mesh, basix.ufl.mixed_element(elements))
        self.bcs = self._displacement_bcs() + self._moment_bcs()
        self.solution = dolfinx.fem.Function(self.W)

    # geometry and constitutive pieces -------------------------------------------------
    def _normal(self):
        J = ufl.Jacobian(self.mesh)
        c = ufl.cross(J[:, 0], J[:, 1])
        return c / ufl.sqrt(ufl.dot(c, c))

    def _eps(self, u):
        N = self._normal()
        P = ufl.Identity(3) - ufl.outer(N, N)
        G = P * ufl.grad(u) * P
        return (G + G.T) / 2

    def _membrane_law(self, e):
        N = self._normal()
        P = ufl.Identity(3) - ufl.outer(N, N)
        E, nu, t = self.E, self.nu, self.t
        return E * t / (1 - nu**2) * ((1 - nu) * e + nu * ufl.tr(e) * P)

    def _measures(self):
        return measures(self.surface, self.quadrature_degree)

    # boundary conditions ----------------------------------------------------------------
    def _displacement_bcs(self):
        return [bc for c in self.boundary for bc in c.dirichlet(self.W.sub(0), self.surface)]

    def _rotation_tags(self):
        return sorted({c.tag for c in self.boundary if c.prescribes_rotation})

    def _moment_bcs(self):
        """σ_μμ = 0 on the boundary edges whose rotation is free."""
        top = self.mesh.topology
        top.create_connectivity(1, 2)
        facets = dolfinx.mesh.exterior_facet_indices(top)
        held = [self.surface.facets(tag) for tag in self._rotation_tags()]
        free = np.setdiff1d(facets, np.concatenate(held) if held else []).astype(np.int32)
        S = self.W.sub(1)
        Sc, _ = S.collapse()
        dofs = dolfinx.fem.locate_dofs_topological((S, Sc), 1, free)
        return [dolfinx.fem.dirichletbc(dolfinx.fem.Function(Sc), dofs, S)]

    # forms ---------------------------------------------------------------------------------
    def _bending(self, tau, w, m):
        """b(τ, w): cell Hessian term minus the conormal rotation jumps (and the boundary
        edges whose rotation is prescribed)."""
        N, mu = self._normal(), ufl.FacetNormal(self.mesh)
        i, j, k = ufl.indices(3)
        H = ufl.as_tensor(N[k] * ufl.grad(ufl.grad(w))[k, i, j], (i, j))

        def edge(side=None):
            s = (lambda f: f(side)) if side else (lambda f: f)
            return ufl.dot(s(mu), s(tau) * s(mu)) * ufl.dot(s(ufl.grad(w)) * s(mu), s(N))

        form = ufl.inner(tau, H) * m.dx - (edge("+") + edge("-")) * m.dS
        for tag in self._rotation_tags():
            form -= edge() * m.ds(tag)
        return form

    def _bilinear(self):
        (u, s), (v, r) = ufl.split(ufl.TrialFunction(self.W)), ufl.split(ufl.TestFunction(self.W))
        m = self._measures()
        N = self._normal()
        P = ufl.Identity(3) - ufl.outer(N, N)
        E, nu, t = self.E, self.nu, self.t
        D = E * t**3 / (12 * (1 - nu**2))
        s, r = D * s, D * r
        compliance = 12 / (E * t**3) * ((1 + nu) * s - nu * ufl.tr(s) * P)
        a = self._bending(s, v, m) + self._bending(r, u, m) - ufl.inner(compliance, r) * m.dx
        if not self.regge:
            a += ufl.inner(self._membrane_law(self._eps(u)), self._eps(v)) * m.dx
        return a

    def _linear(self):
        v = ufl.split(ufl.TestFunction(self.W))[0]
        m = self._measures()
        L = ufl.inner(dolfinx.fem.Constant(self.mesh, np.zeros(3)), v) * m.dx
        for load in self.loads:
            if isinstance(load, PointForce):
                continue
            if not isinstance(load, (SurfaceForce, LineForce)):
                raise ValueError(f"LinearHHJShell: unsupported load {type(load).__name__}")
            f = dolfinx.fem.Constant(self.mesh, np.asarray(load.force, dtype=float))
            L += ufl.dot(f, v) * (m.dx if isinstance(load, SurfaceForce) else m.ds(load.tag))
        return L

    def _point_loads(self, b):
        for load in (f for f in self.loads if isinstance(f, PointForce)):
            for c, value in enumerate(load.force):
                b.array[_node_dof(self.W.sub(0).sub(c), load.point)] += value

    # Regge membrane operator ---------------------------------------------------------------
    def _interpolation(self):
        """Π (PETSc, discontinuous Regge_{k−1} dofs × W dofs), columns of Dirichlet dofs zero."""
        r = self.degree - 1
        element = regge_exact(r, 2 * self.degree + self.geometry_order - 4)
        J = ufl.Jacobian(self.mesh)
        strain = J.T * self._eps(ufl.split(ufl.TrialFunction(self.W))[0]) * J
        t0 = time.perf_counter()
        expr = compat.expression_at(strain, element.points)
        self._tic("compile", t0)
        R = dolfinx.fem.functionspace(
            self.mesh, basix.ufl.element("Regge", self.mesh.basix_cell(), r, discontinuous=True)
        )
        ncells = self.mesh.topology.index_map(2).size_local
        nw = self.W.dofmap.index_map.size_local
        npts, ndw = element.points.shape[0], self.W.element.space_dimension
        values = expr.eval(self.mesh, np.arange(ncells, dtype=np.int32))
        values = values.reshape(ncells, npts, 4, ndw).transpose(0, 2, 1, 3)
        values = values.reshape(ncells, -1, ndw)  # value-major, as basix's interpolation matrix
        local = np.einsum("ij,cjd->cid", element.interpolation_matrix, values)
        keep = np.ones(nw)
        keep[np.concatenate([bc.dof_indices()[0] for bc in self.bcs])] = 0.0
        Pi = PETSc.Mat().createAIJ((R.dofmap.index_map.size_local, nw), nnz=ndw, comm=MPI.COMM_SELF)
        for c in range(ncells):
            cols = self.W.dofmap.cell_dofs(c)
            Pi.setValues(R.dofmap.cell_dofs(c), cols, local[c] * keep[cols])
        Pi.assemble()
        return R, Pi

    def _membrane(self):
        """K = Πᵀ M_R Π on the dofs of W."""
        R, Pi = self._interpolation()
        e, f = ufl.TrialFunction(R), ufl.TestFunction(R)
        t0 = time.perf_counter()
        mass = compat.form(ufl.inner(self._membrane_law(e), f) * self._measures().dx)
        self._tic("compile", t0)
        M = dolfinx.fem.petsc.assemble_matrix(mass)
        M.assemble()
        K = M.PtAP(Pi)
        M.destroy()
        Pi.destroy()
        return K

    # solution ------------------------------------------------------------------------------
    def matrix(self):
        """The assembled saddle-point matrix (Dirichlet rows and columns identity)."""
        t0 = time.perf_counter()
        a = compat.form(self._bilinear())
        self._tic("compile", t0)
        t0 = time.perf_counter()
        A = dolfinx.fem.petsc.assemble_matrix(a, bcs=self.bcs)
        A.assemble()
        if self.regge:
            compiled = self.times["compile"]
            K = self._membrane()
            A.axpy(1.0, K, structure=PETSc.Mat.Structure.SUBSET_NONZERO_PATTERN)
            K.destroy()
            t0 += self.times["compile"] - compiled  # the membrane's compile time is not assembly
        self._tic("assemble", t0)
        return A, a

    def solve(self) -> SolveReport:
        start = time.perf_counter()
        A, a = self.matrix()
        t0 = time.perf_counter()
        L = compat.form(self._linear())
        self._tic("compile", t0)
        b = dolfinx.fem.petsc.assemble_vector(L)
        self._point_loads(b)
        dolfinx.fem.petsc.apply_lifting(b, [a], bcs=[self.bcs])
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        dolfinx.fem.petsc.set_bc(b, self.bcs)
        t0 = time.perf_counter()
        ksp = PETSc.KSP().create(self.mesh.comm)
        ksp.setOperators(A)
        ksp.setType("preonly")
        ksp.getPC().setType("lu")
        ksp.getPC().setFactorSolverType("mumps")
        x = self.solution.x.petsc_vec
        ksp.solve(b, x)
        self.solution.x.scatter_forward()
        self._tic("solve", t0)
        r = A.createVecLeft()
        A.mult(x, r)
        r.axpy(-1.0, b)
        # backward error: a thin shell's |A| |x| >> |b| (stiffness ratio ~ (R/t)²), so |r|/|b|
        # stays ~1e-6 at R/t = 1e4 however exact the factorisation (refinement does not help)
        backward = r.norm() / (A.norm(PETSc.NormType.INFINITY) * x.norm() + b.norm())
        relative = r.norm() / max(b.norm(), np.finfo(float).tiny)
        reason = ksp.getConvergedReason()
        for obj in (ksp, A, b, r):  # now: dropped, they would wait in PETSc's garbage
            obj.destroy()
        return SolveReport(
            converged=reason > 0 and backward < 1e-12,
            iterations=1,
            residual=relative,
            wall_s=time.perf_counter() - start,
            dofs=self.W.dofmap.index_map.size_global * self.W.dofmap.index_map_bs,
            ranks=self.mesh.comm.size,
            reason=reason,
        )

    @property
    def displacement(self) -> dolfinx.fem.Function:
        """u in its own P_k space (interpolated: forms on the collapsed P3 sub-space of the
        mixed element are wrong on gmsh meshes in DOLFINx 0.9)."""
        V = dolfinx.fem.functionspace(self.mesh, ("Lagrange", self.degree, (3,)))
        u = dolfinx.fem.Function(V)
        u.interpolate(self.solution.sub(0))
        return u

    def evaluate(self, point) -> np.ndarray:
        """u at the point of the surface nearest to ``point``."""
        return fields.evaluate(self.displacement, point)

    def _tic(self, name, t0):
        self.times[name] += time.perf_counter() - t0
