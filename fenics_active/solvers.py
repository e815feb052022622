"""PETSc SNES for the shell residual, and load/parameter continuation with step control.

`NewtonSolver` drives petsc4py's SNES directly (newtonls with MUMPS LU by default); every
option can be overridden through PETSc's options database under the solver's prefix, for
example ``-shell_snes_linesearch_type bt`` or ``-shell_ksp_type gmres``.
`continuation` walks a parameter to its targets, cutting the step back on divergence and
growing it after easy steps. Every solve reports DOFs, ranks, SNES iterations, residual and
wall time.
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
    "snes_rtol": 1e-10,
    "snes_atol": 1e-12,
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

    def line(self) -> str:
        state = "converged" if self.converged else f"DIVERGED (reason {self.reason})"
        return (
            f"{state} in {self.iterations} SNES iterations, |R| = {self.residual:.3e}, "
            f"{self.wall_s:.2f} s, {self.dofs} dofs on {self.ranks} rank(s)"
        )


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
        self.x = self.b.duplicate()

    def _set_options(self, options):
        """Defaults under the prefix, without overriding what the user set already, either
        in the options database or on the command line (``-PREFIXkey value``)."""
        db = PETSc.Options()
        _insert_command_line(db, self.prefix)
        for key, value in options.items():
            if not db.hasName(self.prefix + key):
                db[self.prefix + key] = value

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

    def residual_norm(self) -> float:
        """|R| at the current u (with the Dirichlet rows)."""
        self.x.array[:] = compat.petsc_vec(self.u).array_r
        self._residual(self.snes, self.x, self.b)
        return self.b.norm()

    def solve(self) -> SolveReport:
        t0 = time.perf_counter()
        self.x.array[:] = compat.petsc_vec(self.u).array_r
        self.snes.solve(None, self.x)
        self._update(self.x)
        reason = self.snes.getConvergedReason()
        return SolveReport(
            converged=reason > 0,
            iterations=self.snes.getIterationNumber(),
            residual=self.snes.getFunctionNorm(),
            wall_s=time.perf_counter() - t0,
            dofs=self.dofs,
            ranks=self.ranks,
            reason=reason,
        )


def _insert_command_line(db, prefix: str) -> None:
    """Copy ``-PREFIX...`` arguments of sys.argv into PETSc's options database.

    petsc4py is initialised by DOLFINx before a script can pass sys.argv to it, so command
    line options would otherwise be ignored.
    """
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
        u = self.solver.u.x.array
        lam, step = start, self.control.initial
        prev = None  # (parameter, u) of the previous converged state, for the predictor
        for target in targets:
            while lam < target - 1e-14 * max(1.0, abs(target)):
                trial = min(lam + step, target)
                saved = u.copy()
                if self.control.predictor and prev is not None:
                    u[:] += (trial - lam) / (lam - prev[0]) * (saved - prev[1])
                self.set_parameter(trial)
                report = self.solver.solve()
                self._say(trial, report)
                if report.converged:
                    prev = (lam, saved)
                    lam = trial
                    self.history.append(ContinuationRecord(lam, report))
                    if report.iterations <= self.control.easy_iterations:
                        step = min(step * self.control.grow, self.control.maximum)
                else:
                    u[:] = saved
                    self.solver.u.x.scatter_forward()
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


def total_iterations(history) -> int:
    return int(np.sum([r.report.iterations for r in history]))


def root_print(comm: MPI.Comm):
    """A print that only rank 0 executes, flushed (progress of long runs)."""
    return (lambda *a: print(*a, flush=True)) if comm.rank == 0 else (lambda *a: None)
