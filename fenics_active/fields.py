"""Turning UFL expressions into Functions for output (interpolation, L2 projection)."""

from __future__ import annotations

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import compat


def interpolate(expr, space, name: str) -> dolfinx.fem.Function:
    """Interpolate a UFL expression into ``space`` at its interpolation points."""
    f = dolfinx.fem.Function(space, name=name)
    f.interpolate(compat.expression(expr, f))
    return f


class CellMinimum:
    """The smallest value of a scalar UFL expression over every cell's barycentre and corners
    (its points in DG0 and DG1), on all ranks; compiled once, evaluated by calling. For the
    shape quality of curved (P2) cells the corners matter: a cell whose middle node has slid
    a quarter of the way along its edge folds at a corner (quality 0 there) while its
    barycentre still reads 0.93 (tests/test_dynamics_quality.py)."""

    def __init__(self, expr, mesh):
        self._comm = mesh.comm
        self._targets = [
            dolfinx.fem.Function(dolfinx.fem.functionspace(mesh, ("DG", k))) for k in (0, 1)
        ]
        self._exprs = [compat.expression(expr, f) for f in self._targets]

    def __call__(self) -> float:
        local = np.inf
        for f, expr in zip(self._targets, self._exprs, strict=True):
            f.interpolate(expr)
            if f.x.array.size:
                local = min(local, float(f.x.array.min()))
        return self._comm.allreduce(local, op=MPI.MIN)


def output_space(mesh, shape=()):
    """Continuous Lagrange space of the mesh's geometric degree: what XDMF stores."""
    return dolfinx.fem.functionspace(mesh, ("Lagrange", mesh.geometry.cmap.degree, shape))


class Projector:
    """L2 projection of a fixed UFL expression onto ``space``, compiled once; each call
    re-assembles (the mass matrix too: the mesh may have moved) and solves with the same
    conjugate-gradient solver, into the same Function. A vector or tensor space is solved
    component by component with the scalar mass matrix (the blocked one couples every
    component of a node with every other, 9× the work for a 3 × 3 tensor: the curvature
    projection of `ale.TangentialSmoothing` took 0.2 s per call on 1,246 P2 cells)."""

    def __init__(self, expr, space, name: str, measure=None):
        dx = measure or ufl.dx(domain=space.mesh)
        self.name = name
        self.bs = space.dofmap.index_map_bs
        scalar = space
        if self.bs > 1:
            scalar, to_blocked = space.sub(0).collapse()
            n = scalar.dofmap.index_map.size_local + scalar.dofmap.index_map.num_ghosts
            if not np.array_equal(np.asarray(to_blocked), np.arange(n) * self.bs):
                scalar, self.bs = space, 1  # an unexpected layout: solve the blocked system
        u, v = ufl.TrialFunction(scalar), ufl.TestFunction(scalar)
        self.a = compat.form(ufl.inner(u, v) * dx)
        self.L = compat.form(ufl.inner(expr, ufl.TestFunction(space)) * dx)
        self.A = compat.create_matrix(self.a)
        self.b = compat.create_vector(self.L)
        self.rhs, self.sol = self.A.createVecRight(), self.A.createVecRight()
        self.ksp = PETSc.KSP().create(space.mesh.comm)
        self.ksp.setType("cg")
        self.ksp.getPC().setType("jacobi")
        self.ksp.setTolerances(rtol=1e-12)
        self.f = dolfinx.fem.Function(space, name=name)

    def __call__(self) -> dolfinx.fem.Function:
        self.A.zeroEntries()
        compat.assemble_matrix(self.A, self.a, [])
        self.A.assemble()
        with self.b.localForm() as local:
            local.set(0.0)
        compat.assemble_vector(self.b, self.L)
        self.b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        self.ksp.setOperators(self.A)
        b = self.b.array_r.reshape(-1, self.bs)
        out = self.f.x.array
        for c in range(self.bs):
            self.rhs.array[:] = b[:, c]
            self.ksp.solve(self.rhs, self.sol)
            reason = self.ksp.getConvergedReason()
            if reason <= 0:
                raise RuntimeError(f"the projection of {self.name} failed: KSP reason {reason}")
            out[c : self.bs * self.sol.array_r.size : self.bs] = self.sol.array_r
        self.f.x.scatter_forward()
        return self.f

    def close(self) -> None:
        """Destroy the PETSc objects now (collective; the projected Function stays). Dropped
        instead, they would wait in their communicator's garbage (`solvers.newton.
        release_garbage`): `project` in a loop kept 3 MB per call on 3,600 P2 cells."""
        for obj in (self.ksp, self.A, self.b, self.rhs, self.sol):
            obj.destroy()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def project(expr, space, name: str, measure=None) -> dolfinx.fem.Function:
    """L2 projection of a (possibly discontinuous) UFL expression onto ``space`` (once; a
    `Projector` for repeated projections)."""
    with Projector(expr, space, name, measure) as projector:
        return projector()


def norm(expr, mesh, measure=None) -> float:
    """√∫ expr:expr over the mesh (all ranks)."""
    dx = measure or ufl.dx(domain=mesh)
    local = dolfinx.fem.assemble_scalar(compat.form(ufl.inner(expr, expr) * dx))
    return mesh.comm.allreduce(local, op=MPI.SUM) ** 0.5


def integral(expr, mesh, measure=None) -> float:
    """∫ expr over the mesh (all ranks)."""
    dx = measure or ufl.dx(domain=mesh)
    local = dolfinx.fem.assemble_scalar(compat.form(expr * dx))
    return mesh.comm.allreduce(local, op=MPI.SUM)


def evaluate(f, point) -> np.ndarray:
    """Value of Function ``f`` at the point of the surface nearest to ``point``.

    The nearest cell is searched on every rank (a point given on the exact surface may lie
    slightly off a curved discrete one); the rank with the nearest cell evaluates and shares.
    """
    mesh = f.function_space.mesh
    p = np.asarray(point, dtype=float).reshape(1, 3)
    tdim = mesh.topology.dim
    ncells = mesh.topology.index_map(tdim).size_local
    value, dist = None, np.inf
    if ncells:
        cells = np.arange(ncells, dtype=np.int32)
        tree = dolfinx.geometry.bb_tree(mesh, tdim, cells)
        mid = dolfinx.geometry.create_midpoint_tree(mesh, tdim, cells)
        cell = dolfinx.geometry.compute_closest_entity(tree, mid, mesh, p)
        dist = float(dolfinx.geometry.squared_distance(mesh, tdim, cell, p)[0])
        value = f.eval(p, cell).ravel()
    best = mesh.comm.allreduce((dist, mesh.comm.rank), op=MPI.MINLOC)
    return mesh.comm.bcast(value, root=best[1])


def curvature_energy(geom) -> float:
    """∫ (C_k^k)² dS of the surface ``geom`` (a `geometry.SurfaceGeometry`), with the curvature
    of each cell T taken as its total curvature including the kinks of its edges,

        Σ_T (∫_T C_k^k dS + ½ Σ_{E ⊂ ∂T} θ_E |E|)² / |T|,

    which is how a C0 discretisation carries curvature (cells and edges). The cell integrals
    alone miss the kinks: on a second-order gmsh sphere their ∫(C_k^k)² dS is 7.3e-2, 1.7e-2,
    9.8e-3 low at h = 0.4, 0.2, 0.15, this estimate 1.6e-4, 6.0e-7, 1.2e-7 off (measured)."""
    import dolfinx.fem.petsc

    from fenics_active.geometry import edge_angle
    from fenics_active.meshes import reference_normal

    mesh = geom.mesh
    N = reference_normal(mesh)
    Q = dolfinx.fem.functionspace(mesh, ("DG", 0))
    v = ufl.TestFunction(Q)
    md = {"quadrature_degree": 6}
    dx, dS = ufl.dx(domain=mesh, metadata=md), ufl.dS(domain=mesh, metadata=md)
    tangent = ufl.dot(ufl.grad(geom.x)("+"), ufl.cross(N("+"), ufl.FacetNormal(mesh)("+")))
    stretch = ufl.sqrt(ufl.dot(tangent, tangent))
    total = ufl.tr(geom.C_mixed) * v * geom.area_ratio * dx
    total += edge_angle(geom, N) * stretch * ufl.avg(v) * dS
    vectors = []
    for form in (total, v * geom.area_ratio * dx):
        b = dolfinx.fem.petsc.assemble_vector(compat.form(form))
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        vectors.append(b.array.copy())
        b.destroy()
    return mesh.comm.allreduce(float(np.sum(vectors[0] ** 2 / vectors[1])), op=MPI.SUM)
