"""Newton's method on a residual bordered by k scalar equations and k scalar unknowns.

    R(u, p) = 0   (the shell residual, n equations),
    c(u, p) = 0   (k scalar equations: constraints, or the arc-length condition).

SNES iterates on (u, p) in one PETSc vector (the p_a are owned by rank 0). The Jacobian
[[A, B], [Cᵀ, D]] with A = ∂R/∂u, B = ∂R/∂p (k vectors), C = ∂c/∂u (k vectors) and
D = ∂c/∂p (k × k) is a shell matrix, and its inverse is applied exactly by block
elimination with one LU factorisation of A:

    Z = A⁻¹ B,  S = D − Cᵀ Z,  δp = S⁻¹ (r_p − Cᵀ A⁻¹ r_u),  δu = A⁻¹ r_u − Z δp.

A must be invertible: rigid motions have to be removed by the edge or point conditions.
The inner LU takes its options under the prefix ``PREFIX inner_``.
"""

from __future__ import annotations

import abc
import weakref

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import compat
from fenics_active.solvers.newton import NewtonSolver, weakly
from fenics_active.solvers.options import DEFAULT_OPTIONS, apply_options


class BorderedNewtonSolver(NewtonSolver, abc.ABC):
    """The bordered Newton solver; subclasses say what p, c, B, C and D are.

    Hooks: ``extras()`` and ``set_extras(p)`` (p, the same on every rank),
    ``extra_residual()`` (c at the current state, the same on every rank) and ``border()``
    (B, C as lists of PETSc vectors of the displacement layout and D as a k × k array, at
    the current state, after A is assembled there)."""

    def __init__(
        self, residual, u, k, bcs=(), prefix="shell_", options=None, nodal_loads=None, operators=()
    ):
        self.k = k
        options = self._take_reuse(options)
        self._inner_options(prefix, options)
        super().__init__(residual, u, bcs, prefix, {}, nodal_loads, operators)
        imap = u.function_space.dofmap.index_map
        self.n_owned = imap.size_local * u.function_space.dofmap.index_map_bs
        self.comm = u.function_space.mesh.comm
        self.k_local = k if self.comm.rank == 0 else 0
        size = (self.n_owned + self.k_local, PETSc.DECIDE)
        self.X = PETSc.Vec().createMPI(size, comm=self.comm)
        self.Fbig = self.X.duplicate()
        self.dofs += k
        self.bc_owned = np.concatenate(
            [bc.dof_indices()[0][: bc.dof_indices()[1]] for bc in self.bcs] or [np.zeros(0, int)]
        ).astype(np.int32)
        self.inner = PETSc.KSP().create(self.comm)
        self.inner.setOptionsPrefix(prefix + "inner_")
        self.inner.setOperators(self.A)
        self.inner.setFromOptions()
        shell = PETSc.Mat().createPython(
            (self.X.getSizes(), self.X.getSizes()), _BorderedMatrix(self), comm=self.comm
        )
        shell.setUp()
        self.snes.destroy()  # the parent's, on the unbordered system
        self.snes = PETSc.SNES().create(self.comm)
        self.snes.setOptionsPrefix(prefix)
        self.snes.setFunction(weakly(self._bordered_residual), self.Fbig)
        self.snes.setJacobian(weakly(self._bordered_jacobian), shell, shell)
        self.snes.setFromOptions()
        self._watch_residuals()
        ksp = self.snes.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("python")
        ksp.getPC().setPythonContext(_BorderedInverse(self))

    def _owned(self) -> tuple[str, ...]:
        return (*super()._owned(), "inner", "X", "Fbig")

    def _inner_options(self, prefix, options):
        merged = {**DEFAULT_OPTIONS, **(options or {})}
        apply_options(prefix, {k: v for k, v in merged.items() if k.startswith("snes")})
        apply_options(
            prefix + "inner_", {k: v for k, v in merged.items() if not k.startswith("snes")}
        )

    def _set_options(self, options):  # the options were set by _inner_options
        pass

    def _factor_prefix(self) -> str:
        return self.prefix + "inner_"

    # --- the hooks ---------------------------------------------------------------------
    @abc.abstractmethod
    def extras(self) -> np.ndarray:
        """p, the same on every rank."""

    @abc.abstractmethod
    def set_extras(self, p) -> None:
        """Put p into the problem."""

    @abc.abstractmethod
    def extra_residual(self) -> np.ndarray:
        """c(u, p), the same on every rank."""

    @abc.abstractmethod
    def border(self):
        """(B, C, D) at the present state, A assembled there."""

    # --- the (u, p) vector -------------------------------------------------------------
    def _split(self, X):
        """Set u and p from the big vector X (p broadcast from rank 0)."""
        u_vec = compat.petsc_vec(self.u)
        u_vec.array[:] = X.array_r[: self.n_owned]
        self.u.x.scatter_forward()
        self.set_extras(self._bcast_tail(X))

    def _join(self, X):
        X.array[: self.n_owned] = compat.petsc_vec(self.u).array_r
        if self.k_local:
            X.array[self.n_owned :] = self.extras()

    def _bcast_tail(self, x):
        tail = x.array_r[self.n_owned :].copy() if self.comm.rank == 0 else None
        return self.comm.bcast(tail, root=0)

    def _bordered_residual(self, snes, X, F):
        self._split(X)
        self.x.array[:] = compat.petsc_vec(self.u).array_r
        self._residual(snes, self.x, self.b)
        F.array[: self.n_owned] = self.b.array_r
        values = self.extra_residual()
        if self.k_local:
            F.array[self.n_owned :] = values

    def _bordered_jacobian(self, snes, X, J, P):
        if self._keeps_jacobian():
            return
        self._split(X)
        self._assemble_jacobian(self.A)
        self.B, self.C, self.D = self.border()
        for g in (*self.B, *self.C):
            g.array[self.bc_owned] = 0.0
        self.inner.setOperators(self.A)
        self.inner.setUp()
        self.Z = [b.duplicate() for b in self.B]
        for b, z in zip(self.B, self.Z, strict=True):
            self.inner.solve(b, z)
        k = self.k
        CZ = np.array([[self.C[a].dot(self.Z[b]) for b in range(k)] for a in range(k)])
        self.S = np.asarray(self.D, dtype=float).reshape(k, k) - CZ.reshape(k, k)

    # --- the shell matrix: y = [[A, B], [Cᵀ, D]] x --------------------------------------
    def mult(self, mat, x, y):
        p = self._bcast_tail(x)
        xu, yu = self.b.duplicate(), self.b.duplicate()
        xu.array[:] = x.array_r[: self.n_owned]
        self.A.mult(xu, yu)
        for b, value in zip(self.B, p, strict=True):
            yu.axpy(value, b)
        y.array[: self.n_owned] = yu.array_r
        Cx = np.array([c.dot(xu) for c in self.C])  # collective
        if self.k_local:
            y.array[self.n_owned :] = Cx + np.asarray(self.D).reshape(self.k, self.k) @ p

    def save(self) -> np.ndarray:
        return np.concatenate([self.u.x.array, self.extras()])

    def restore(self, saved) -> None:
        self.u.x.array[:] = saved[: saved.size - self.k]
        self.set_extras(saved[saved.size - self.k :])

    def residual_norm(self) -> float:
        self._join(self.X)
        self._bordered_residual(self.snes, self.X, self.Fbig)
        return self.Fbig.norm()

    def _unknowns(self):
        self._join(self.X)
        return self.X

    def _take(self, x):
        self._split(x)


class _BorderedMatrix:
    """The shell matrix's context: its solver's ``mult``, through a weak reference (the
    matrix is the solver's own: `newton.weakly`)."""

    def __init__(self, solver: BorderedNewtonSolver):
        self.solver = weakref.ref(solver)

    def mult(self, mat, x, y):
        self.solver().mult(mat, x, y)


class _BorderedInverse:
    """PCApply of the bordered Jacobian by block elimination (see the module docstring)."""

    def __init__(self, solver: BorderedNewtonSolver):
        self.solver = weakref.ref(solver)  # the PC is the solver's own (`newton.weakly`)

    def apply(self, pc, r, z):
        s = self.solver()
        r_p = s._bcast_tail(r)
        ru, z1 = s.b.duplicate(), s.b.duplicate()
        ru.array[:] = r.array_r[: s.n_owned]
        s.inner.solve(ru, z1)
        rhs = np.asarray(r_p) - np.array([c.dot(z1) for c in s.C])
        dp = np.linalg.solve(s.S, rhs) if len(rhs) else rhs
        for zk, value in zip(s.Z, dp, strict=True):
            z1.axpy(-value, zk)
        z.array[: s.n_owned] = z1.array_r
        if s.k_local:
            z.array[s.n_owned :] = dp


class ConstrainedNewtonSolver(BorderedNewtonSolver):
    """Newton's method on k scalar constraints c_a(u) = 0 with multipliers p_a:

        R(u; v) − Σ_a p_a δc_a(u; v) = 0,   c_a(u) = 0

    (for an enclosed volume, p is the pressure): the bordered system with B = −G, C = G,
    D = 0, G the constraint gradients, so S = Gᵀ A⁻¹ G.

    ``constraints`` are objects with ``value`` (a UFL scalar form of u whose assembled value
    minus ``target`` is c) and ``multiplier`` (the Constant p that ``residual`` uses).
    """

    def __init__(
        self,
        residual,
        u,
        constraints,
        bcs=(),
        prefix="shell_",
        options=None,
        nodal_loads=None,
        operators=(),
    ):
        self.constraints = list(constraints)
        k = len(self.constraints)
        super().__init__(residual, u, k, bcs, prefix, options, nodal_loads, operators)
        self.c_forms = [compat.form(c.value) for c in self.constraints]
        self.g_forms = [
            compat.form(ufl.derivative(c.value, u, ufl.TestFunction(u.function_space)))
            for c in self.constraints
        ]
        self.G = [compat.create_vector(f) for f in self.g_forms]

    def multipliers(self) -> np.ndarray:
        return self.extras()

    def extras(self) -> np.ndarray:
        return np.array([float(c.multiplier.value) for c in self.constraints])

    def set_extras(self, p) -> None:
        for c, value in zip(self.constraints, p, strict=True):
            c.multiplier.value = value

    def constraint_values(self) -> np.ndarray:
        return np.array(
            [
                self.comm.allreduce(compat.assemble_scalar(f), op=MPI.SUM) - c.target
                for f, c in zip(self.c_forms, self.constraints, strict=True)
            ]
        )

    def extra_residual(self) -> np.ndarray:
        return self.constraint_values()

    def border(self):
        for g, form in zip(self.G, self.g_forms, strict=True):
            with g.localForm() as local:
                local.set(0.0)
            compat.assemble_vector(g, form)
            g.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        minus = [g.copy() for g in self.G]
        for g in minus:
            g.scale(-1.0)
        return minus, self.G, np.zeros((self.k, self.k))
