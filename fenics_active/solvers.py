"""PETSc SNES for the shell residual, and load/parameter continuation with step control.

`NewtonSolver` drives petsc4py's SNES directly (newtonls with MUMPS LU by default); every
option can be overridden by the problem's ``options`` or on the command line under the
solver's prefix, for example ``-shell_snes_linesearch_type bt`` or ``-shell_ksp_type gmres``
(the command line wins). A solver clears what earlier solvers left under its prefix in
PETSc's options database, so one problem's options never reach the next.
`continuation` walks a parameter to its targets, cutting the step back on divergence and
growing it after easy steps. Every solve reports DOFs, ranks, SNES iterations, residual,
wall time and the residual history |R_k|.

Convergence is judged relative to the problem, never by an absolute residual: a solve has
converged when |R_k| ≤ rtol |R_0| (|R_0| is the residual of the load or parameter increment
at the start of the solve) or when the Newton correction is below stol of the unknowns
(PETSc's tests; ``snes_atol`` is the smallest normal double, so only an exactly zero
residual passes it). An absolute tolerance of 1e-12 let thin shells, whose stiffness and
loads scale as t³, "converge" at u = 0 without a single Newton step. A solve that takes no
Newton step says so (``moved=False``, and its report line).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import compat

DEFAULT_OPTIONS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",
    # relative only: 1e-9 of the initial residual lies above the round-off floor of stiff
    # shells (~1e-10 |R_0| measured on the roll-up), where rtol 1e-10 wasted an iteration
    "snes_rtol": 1e-9,
    # no absolute test: only an exactly zero residual passes (the smallest normal double)
    "snes_atol": 2.2250738585072014e-308,
    "snes_max_it": 25,
    "ksp_type": "preonly",
    "pc_type": "lu",
    "pc_factor_mat_solver_type": "mumps",
}


@dataclass
class SolveReport:
    converged: bool
    iterations: int
    residual: float
    wall_s: float
    dofs: int
    ranks: int
    reason: int
    history: tuple = ()  # |R_0|, |R_1|, ... of the SNES iterations
    moved: bool = True  # False: the initial state was already a solution, no step taken

    def line(self) -> str:
        state = "converged" if self.converged else f"DIVERGED ({_reason_name(self.reason)})"
        if not self.moved:
            state = "did not move: no Newton step (the initial residual is exactly zero)"
        start = f" from |R0| = {self.history[0]:.2e}" if self.history else ""
        return (
            f"{state} in {self.iterations} SNES iterations, |R| = {self.residual:.3e}{start}, "
            f"{self.wall_s:.2f} s, {self.dofs} dofs on {self.ranks} rank(s)"
        )

    def tail(self) -> str:
        """|R_k| and the ratios |R_k+1|/|R_k|^2 (bounded in Newton's quadratic tail)."""
        h = self.history
        ratios = [h[k + 1] / h[k] ** 2 if h[k] > 0 else float("nan") for k in range(len(h) - 1)]
        return (
            "|R_k|: "
            + " ".join(f"{r:.2e}" for r in h)
            + "\n|R_k+1|/|R_k|^2: "
            + " ".join(f"{r:.2e}" for r in ratios)
        )


def _reason_name(reason: int) -> str:
    names = {v: k for k, v in vars(PETSc.SNES.ConvergedReason).items() if isinstance(v, int)}
    return f"{names.get(reason, 'reason')} {reason}"


class NewtonSolver:
    """Newton's method on F(u; v) = 0 with Dirichlet conditions ``bcs``.

    ``residual`` is a UFL form linear in the test function; the Jacobian is its Gateaux
    derivative (``ufl.derivative``), never an energy's Hessian. ``nodal_loads`` is an
    optional callable returning a PETSc vector subtracted from the residual (point forces).
    """

    def __init__(self, residual, u, bcs=(), prefix="shell_", options=None, nodal_loads=None):
        self.u, self.bcs, self.prefix = u, list(bcs), prefix
        V = u.function_space
        self.F = compat.form(residual)
        self.J = compat.form(ufl.derivative(residual, u, ufl.TrialFunction(V)))
        self.b = compat.create_vector(self.F)
        self.A = compat.create_matrix(self.J)
        self.nodal_loads = nodal_loads
        comm = V.mesh.comm
        self.dofs = V.dofmap.index_map.size_global * V.dofmap.index_map_bs
        self.ranks = comm.size
        self._set_options({**DEFAULT_OPTIONS, **(options or {})})
        self.snes = PETSc.SNES().create(comm)
        self.snes.setOptionsPrefix(prefix)
        self.snes.setFunction(self._residual, self.b)
        self.snes.setJacobian(self._jacobian, self.A)
        self.snes.setFromOptions()
        self._watch_residuals()
        self.x = self.b.duplicate()

    def _watch_residuals(self):
        self._history = []
        self.scale = None  # |R| that rtol refers to (None: |R_0|); see `Continuation`
        self.snes.setMonitor(lambda snes, it, fnorm: self._history.append(float(fnorm)))
        self.snes.setConvergenceTest(self._converged)

    def _converged(self, snes, it, norms):
        """PETSc's tests, with rtol relative to ``scale`` when it is set: a predictor that
        lands far from the solution inflates |R_0|, and rtol |R_0| then stopped the roll-up
        before Newton's quadratic tail (|R| 1e-5 against a floor of 3e-9)."""
        xnorm, step, fnorm = norms
        rtol, atol, stol, max_it = snes.getTolerances()
        reason = PETSc.SNES.ConvergedReason
        if it == 0:
            self._r0 = fnorm
        if not np.isfinite(fnorm):
            return reason.DIVERGED_FNORM_NAN
        if fnorm < atol:
            return reason.CONVERGED_FNORM_ABS
        if it > 0 and fnorm <= rtol * (self.scale or self._r0):
            return reason.CONVERGED_FNORM_RELATIVE
        if it > 0 and step <= stol * xnorm:
            return reason.CONVERGED_SNORM_RELATIVE
        if it >= max_it:
            return reason.DIVERGED_MAX_IT
        return reason.CONVERGED_ITERATING

    def _set_options(self, options):
        """The defaults merged with ``options``, under the prefix; the command line
        (``-PREFIXkey value``) wins over both. Every solver sets all of its options, so one
        problem's options never leak into the next problem with the same prefix."""
        _apply_options(self.prefix, options)

    def _update(self, x):
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        x.copy(compat.petsc_vec(self.u))
        self.u.x.scatter_forward()

    def _residual(self, snes, x, b):
        self._update(x)
        with b.localForm() as b_local:
            b_local.set(0.0)
        compat.assemble_vector(b, self.F)
        if self.nodal_loads is not None:
            b.axpy(-1.0, self.nodal_loads())
        compat.apply_lifting(b, [self.J], [self.bcs], x0=[x], alpha=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        compat.set_bc(b, self.bcs, x, -1.0)

    def _jacobian(self, snes, x, A, P):
        A.zeroEntries()
        compat.assemble_matrix(A, self.J, self.bcs)
        A.assemble()

    def save(self) -> np.ndarray:
        """A copy of the unknowns (for continuation's undo and predictor)."""
        return self.u.x.array.copy()

    def restore(self, saved) -> None:
        self.u.x.array[:] = saved

    def residual_norm(self) -> float:
        """|R| at the current u (with the Dirichlet rows)."""
        self.x.array[:] = compat.petsc_vec(self.u).array_r
        self._residual(self.snes, self.x, self.b)
        return self.b.norm()

    def _unknowns(self):
        """The SNES vector, filled from u."""
        self.x.array[:] = compat.petsc_vec(self.u).array_r
        return self.x

    def _take(self, x):
        """u (and any multipliers) from the SNES vector."""
        self._update(x)

    def solve(self) -> SolveReport:
        t0 = time.perf_counter()
        self._history.clear()
        x = self._unknowns()
        self.snes.solve(None, x)
        self._take(x)
        reason = self.snes.getConvergedReason()
        iterations = self.snes.getIterationNumber()
        return SolveReport(
            converged=reason > 0,
            iterations=iterations,
            residual=self.snes.getFunctionNorm(),
            wall_s=time.perf_counter() - t0,
            dofs=self.dofs,
            ranks=self.ranks,
            reason=reason,
            history=tuple(self._history),
            moved=iterations > 0,
        )


class ConstrainedNewtonSolver(NewtonSolver):
    """Newton's method on the bordered system of k scalar constraints c_a(u) = 0:

        R(u; v) − Σ_a p_a δc_a(u; v) = 0,   c_a(u) = 0,

    with multipliers p_a (for an enclosed volume, the pressure). SNES iterates on (u, p) in
    one PETSc vector (the p_a are owned by rank 0); the Jacobian [[A, −G], [Gᵀ, 0]] with
    A = ∂R/∂u (including the p_a terms) and G the constraint gradients is a shell matrix, and
    its inverse is applied exactly by block elimination with one LU factorisation of A:
    A Z = G, (Gᵀ Z) δp = r_p − Gᵀ A⁻¹ r_u, δu = A⁻¹ r_u + Z δp.
    A must be invertible: rigid motions have to be removed by the edge or point conditions.

    ``constraints`` are objects with ``value`` (a UFL scalar form of u whose assembled value
    minus ``target`` is c) and ``multiplier`` (the Constant p that ``residual`` uses).
    The inner LU takes its options under the prefix ``PREFIX inner_``.
    """

    def __init__(
        self, residual, u, constraints, bcs=(), prefix="shell_", options=None, nodal_loads=None
    ):
        self.constraints = list(constraints)
        self._inner_options(prefix, options)
        super().__init__(residual, u, bcs, prefix=prefix, options={}, nodal_loads=nodal_loads)
        k = len(self.constraints)
        self.c_forms = [compat.form(c.value) for c in self.constraints]
        self.g_forms = [
            compat.form(ufl.derivative(c.value, u, ufl.TestFunction(u.function_space)))
            for c in self.constraints
        ]
        self.G = [compat.create_vector(f) for f in self.g_forms]
        self.Z = [g.duplicate() for g in self.G]
        imap = u.function_space.dofmap.index_map
        self.n_owned = imap.size_local * u.function_space.dofmap.index_map_bs
        comm = u.function_space.mesh.comm
        self.k_local = k if comm.rank == 0 else 0
        size = (self.n_owned + self.k_local, PETSc.DECIDE)
        self.X = PETSc.Vec().createMPI(size, comm=comm)
        self.Fbig = self.X.duplicate()
        self.dofs += k
        self.bc_owned = np.concatenate(
            [bc.dof_indices()[0][: bc.dof_indices()[1]] for bc in self.bcs] or [np.zeros(0, int)]
        ).astype(np.int32)
        self.inner = PETSc.KSP().create(comm)
        self.inner.setOptionsPrefix(prefix + "inner_")
        self.inner.setOperators(self.A)
        self.inner.setFromOptions()
        shell = PETSc.Mat().createPython((self.X.getSizes(), self.X.getSizes()), self, comm=comm)
        shell.setUp()
        self.snes = PETSc.SNES().create(comm)
        self.snes.setOptionsPrefix(prefix)
        self.snes.setFunction(self._bordered_residual, self.Fbig)
        self.snes.setJacobian(self._bordered_jacobian, shell, shell)
        self.snes.setFromOptions()
        self._watch_residuals()
        ksp = self.snes.getKSP()
        ksp.setType("preonly")
        ksp.getPC().setType("python")
        ksp.getPC().setPythonContext(_BorderedInverse(self))

    def _inner_options(self, prefix, options):
        merged = {**DEFAULT_OPTIONS, **(options or {})}
        _apply_options(prefix, {k: v for k, v in merged.items() if k.startswith("snes")})
        _apply_options(
            prefix + "inner_", {k: v for k, v in merged.items() if not k.startswith("snes")}
        )

    def _set_options(self, options):  # the options were set by _inner_options
        pass

    # --- the (u, p) vector -------------------------------------------------------------
    def multipliers(self) -> np.ndarray:
        return np.array([float(c.multiplier.value) for c in self.constraints])

    def _split(self, X):
        """Set u and the multipliers from the big vector X (p broadcast from rank 0)."""
        comm = self.u.function_space.mesh.comm
        u_vec = compat.petsc_vec(self.u)
        u_vec.array[:] = X.array_r[: self.n_owned]
        self.u.x.scatter_forward()
        p = comm.bcast(X.array_r[self.n_owned :].copy() if comm.rank == 0 else None, root=0)
        for c, value in zip(self.constraints, p, strict=True):
            c.multiplier.value = value

    def _join(self, X):
        X.array[: self.n_owned] = compat.petsc_vec(self.u).array_r
        if self.k_local:
            X.array[self.n_owned :] = self.multipliers()

    def constraint_values(self) -> np.ndarray:
        comm = self.u.function_space.mesh.comm
        return np.array(
            [
                comm.allreduce(compat.assemble_scalar(f), op=MPI.SUM) - c.target
                for f, c in zip(self.c_forms, self.constraints, strict=True)
            ]
        )

    def _bordered_residual(self, snes, X, F):
        self._split(X)
        self.x.array[:] = compat.petsc_vec(self.u).array_r
        self._residual(snes, self.x, self.b)
        F.array[: self.n_owned] = self.b.array_r
        values = self.constraint_values()
        if self.k_local:
            F.array[self.n_owned :] = values

    def _bordered_jacobian(self, snes, X, J, P):
        self._split(X)
        self._jacobian(snes, self.x, self.A, self.A)
        for g, form in zip(self.G, self.g_forms, strict=True):
            with g.localForm() as local:
                local.set(0.0)
            compat.assemble_vector(g, form)
            g.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
            g.array[self.bc_owned] = 0.0
        self.inner.setOperators(self.A)
        self.inner.setUp()
        for g, z in zip(self.G, self.Z, strict=True):
            self.inner.solve(g, z)
        k = len(self.G)
        self.S = np.array([[self.G[a].dot(self.Z[b]) for b in range(k)] for a in range(k)])

    # --- the shell matrix: y = [[A, −G], [Gᵀ, 0]] x -------------------------------------
    def mult(self, mat, x, y):
        p = self._bcast_tail(x)
        xu, yu = self.b.duplicate(), self.b.duplicate()
        xu.array[:] = x.array_r[: self.n_owned]
        self.A.mult(xu, yu)
        for g, value in zip(self.G, p, strict=True):
            yu.axpy(-value, g)
        y.array[: self.n_owned] = yu.array_r
        if self.k_local:
            y.array[self.n_owned :] = [g.dot(xu) for g in self.G]
        else:
            [g.dot(xu) for g in self.G]  # collective

    def _bcast_tail(self, x):
        comm = self.u.function_space.mesh.comm
        tail = x.array_r[self.n_owned :].copy() if comm.rank == 0 else None
        return comm.bcast(tail, root=0)

    def save(self) -> np.ndarray:
        return np.concatenate([self.u.x.array, self.multipliers()])

    def restore(self, saved) -> None:
        k = len(self.constraints)
        self.u.x.array[:] = saved[: saved.size - k]
        for c, value in zip(self.constraints, saved[saved.size - k :], strict=True):
            c.multiplier.value = value

    def residual_norm(self) -> float:
        self._join(self.X)
        self._bordered_residual(self.snes, self.X, self.Fbig)
        return self.Fbig.norm()

    def _unknowns(self):
        self._join(self.X)
        return self.X

    def _take(self, x):
        self._split(x)


class _BorderedInverse:
    """PCApply of the bordered Jacobian by block elimination (see ConstrainedNewtonSolver)."""

    def __init__(self, solver: ConstrainedNewtonSolver):
        self.s = solver

    def apply(self, pc, r, z):
        s = self.s
        r_p = s._bcast_tail(r)
        ru, z1 = s.b.duplicate(), s.b.duplicate()
        ru.array[:] = r.array_r[: s.n_owned]
        s.inner.solve(ru, z1)
        rhs = np.asarray(r_p) - np.array([g.dot(z1) for g in s.G])
        dp = np.linalg.solve(s.S, rhs) if len(rhs) else rhs
        for zk, value in zip(s.Z, dp, strict=True):
            z1.axpy(value, zk)
        z.array[: s.n_owned] = z1.array_r
        if s.k_local:
            z.array[s.n_owned :] = dp


def _apply_options(prefix: str, options: dict) -> None:
    """``options`` into PETSc's options database under ``prefix``, then the command line's
    ``-PREFIX...`` arguments over them (petsc4py is initialised by DOLFINx before a script
    can pass sys.argv to it, so command line options would otherwise be ignored)."""
    db = PETSc.Options()
    for key in [k for k in db.getAll() if k.startswith(prefix)]:
        db.delValue(key)  # what an earlier problem with this prefix set
    for key, value in options.items():
        db[prefix + key] = value
    args = sys.argv[1:]
    for i, arg in enumerate(args):
        if arg.startswith("-" + prefix):
            value = args[i + 1] if i + 1 < len(args) and not args[i + 1].startswith("-") else ""
            db[arg[1:]] = value


class ContinuationError(RuntimeError):
    """The continuation could not reach its target: the step fell below its minimum."""


@dataclass
class StepControl:
    initial: float = 0.25
    minimum: float = 1e-4
    maximum: float = 1.0
    grow: float = 1.5
    easy_iterations: int = 6
    predictor: bool = True


@dataclass
class ContinuationRecord:
    parameter: float
    report: SolveReport


@dataclass
class Continuation:
    """Walk a parameter from ``start`` through ``targets`` (increasing) with ``solver``.

    ``set_parameter(value)`` updates the problem (load factor, Δμ, ...). Each target is hit
    exactly; ``on_target(value, report)`` runs there. A diverged step is undone and halved; a
    step that converged within ``easy_iterations`` lets the next one grow. A secant predictor
    extrapolates u from the last two converged states.
    """

    solver: NewtonSolver
    set_parameter: callable
    control: StepControl = field(default_factory=StepControl)
    log: callable = None
    history: list = field(default_factory=list)

    def run(self, targets, start: float = 0.0, on_target=None):
        solver = self.solver
        lam, step = start, self.control.initial
        prev = None  # (parameter, u) of the previous converged state, for the predictor
        for target in targets:
            while lam < target - 1e-14 * max(1.0, abs(target)):
                trial = min(lam + step, target)
                saved = solver.save()
                self.set_parameter(trial)
                # rtol refers to the residual of the increment itself, before the predictor
                solver.scale = solver.residual_norm() if self.control.predictor else None
                if self.control.predictor and prev is not None:
                    solver.restore(saved + (trial - lam) / (lam - prev[0]) * (saved - prev[1]))
                report = self.solver.solve()
                solver.scale = None
                self._say(trial, report)
                if report.converged:
                    prev = (lam, saved)
                    lam = trial
                    self.history.append(ContinuationRecord(lam, report))
                    if report.iterations <= self.control.easy_iterations:
                        step = min(step * self.control.grow, self.control.maximum)
                else:
                    solver.restore(saved)
                    step /= 2
                    if step < self.control.minimum:
                        self.set_parameter(lam)
                        raise ContinuationError(
                            f"step below {self.control.minimum:g} at parameter {lam:g} "
                            f"(last attempt {trial:g}: {report.line()})"
                        )
            if on_target is not None:
                on_target(lam, self.history[-1].report if self.history else None)
        return self.history

    def _say(self, value, report):
        if self.log is not None:
            self.log(f"  parameter {value:.6g}: {report.line()}")
            self.log("    " + report.tail().replace("\n", "\n    "))


def total_iterations(history) -> int:
    return int(np.sum([r.report.iterations for r in history]))


def root_print(comm: MPI.Comm):
    """A print that only rank 0 executes, flushed (progress of long runs)."""
    return (lambda *a: print(*a, flush=True)) if comm.rank == 0 else (lambda *a: None)
