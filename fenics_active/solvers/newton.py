"""Newton's method (PETSc SNES) on the residual of a shell problem."""

from __future__ import annotations

import time
import weakref
from typing import Protocol

import numpy as np
import ufl
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import compat
from fenics_active.solvers.options import DEFAULT_OPTIONS, apply_options
from fenics_active.solvers.report import SolveReport

_NEWTON_TYPES = ("newtonls", "newtontr")  # whose small steps mean convergence
# a mixed Newton attempt whose |R| grows past this factor × max(|R_0|, |R_1|) is abandoned
# for the standard iteration. Measured: no converging attempt went above 1 × (roll-up,
# end-shear, slit-annular); where a first step lands far outside the linear range (16
# lengths on a 2 × 1 plate) the mixed iterate went from 4.6e2 to 1.4e13 in one step
MIXED_GROWTH = 10.0
# after MUMPS fails to factorise a Jacobian: LU (the failures seen were LDLᵀ's, on 2–3
# ranks: HHJ's saddle point and C0-IP's pinched cylinder; their INFOG was not recorded), a
# workspace this many percent above MUMPS' estimate (its default: 20 or 30), and no cap on
# its memory (ICNTL(23))
ROBUST_FACTORISATION = {"pc_type": "lu", "mat_mumps_icntl_14": 100, "mat_mumps_icntl_23": 0}


def weakly(method):
    """``method`` as a PETSc callback that does not keep its object alive.

    petsc4py keeps a callback in a dict owned by the C object, which Python's garbage
    collector cannot traverse: a solver whose SNES holds its own bound methods is a cycle
    that is never collected, and every dropped problem kept its SNES, its KSP and MUMPS'
    factor (+45 MB per 12,675-dof problem, measured; tests/test_solvers.py). Through a weak
    reference the solver is freed with its last Python reference, its SNES with it (on more
    than one rank into PETSc's garbage, which `release_garbage` empties)."""
    ref = weakref.WeakMethod(method)

    def call(*args):
        bound = ref()
        if bound is None:
            raise RuntimeError(
                "a PETSc callback outlived its solver: keep the problem, not only its SNES"
            )
        return bound(*args)

    return call


def release_garbage(*comms) -> None:
    """Destroy the PETSc objects on ``comms`` that Python has dropped (collective).

    petsc4py (≥ 3.18) does not destroy an object with its last Python reference: it puts it
    into its communicator's garbage, since destruction is collective and ranks may collect
    in another order (measured on Debian 12's 3.18: 200 dropped vectors of 0.8 MB kept 153
    MB). DOLFINx duplicates the communicator for a mesh and again for each index map, and
    each has a garbage of its own: pass every one the objects were made on."""
    for comm in comms:
        PETSc.garbage_cleanup(comm)


class CellOperator(Protocol):
    """A term of the residual that is not a UFL form (`regge.ReggeMembrane`)."""

    mixed: bool  # its Jacobian follows the iterates inside a solve (mixed Newton)
    suspended: bool  # the mixed iteration switched off for the present attempt

    def add_residual(self, local: np.ndarray) -> None: ...

    def add_jacobian(self, A: PETSc.Mat) -> None: ...

    def begin_solve(self) -> None: ...

    def end_solve(self, converged: bool) -> None: ...

    def anchor(self, here: bool) -> None: ...


class NewtonSolver:
    """Newton's method on F(u; v) = 0 with Dirichlet conditions ``bcs``.

    ``residual`` is a UFL form linear in the test function; the Jacobian is its Gateaux
    derivative (``ufl.derivative``), never an energy's Hessian. ``nodal_loads`` is an
    optional callable returning a new PETSc vector subtracted from the residual (point
    forces; destroyed after use).
    ``operators`` add terms that are not UFL forms: objects with ``add_residual(local)``
    (into the owned and ghost entries, before the reverse scatter) and ``add_jacobian(A)``
    (after the assembler, leaving Dirichlet rows and columns alone), e.g.
    `regge.ReggeMembrane` (`CellOperator`). Where an operator iterates mixed (its
    Jacobian's stress an unknown of its own, `regge`), an attempt whose residual grows by
    `MIXED_GROWTH` is abandoned and the solve starts again from the same state with the
    standard iteration; the report counts both attempts' iterations (``abandoned``).

    ``options["jacobian_reuse"] = ρ`` (not a PETSc option): keep the assembled Jacobian and
    its factorisation across iterations and solves until an iteration contracts |R| by less
    than ρ, then assemble afresh (a chord method with refreshes when it slows). For flows
    whose matrix changes little from step to step (`scenes.cortex_octant`). An iteration
    on a Jacobian kept from an earlier solve that makes |R| grow ends the attempt: the solve
    starts again from the same state with a fresh Jacobian (counted in ``abandoned``); one
    assembled in the same attempt is only refreshed. Continuing from the grown
    iterate was what failed: in the cortex octant at t = 5.26 a matrix kept from earlier
    steps took |R| from 0.45 to 0.57, and Newton from there, refreshing at every iteration,
    diverged to 1e27 in 25 iterations, so the step was halved.
    """

    def __init__(
        self,
        residual,
        u,
        bcs=(),
        prefix="shell_",
        options=None,
        nodal_loads=None,
        operators=(),
        jacobian=None,
    ):
        self.u, self.bcs, self.prefix = u, list(bcs), prefix
        self.operators = list(operators)
        options = self._take_reuse(options)
        V = u.function_space
        self.F = compat.form(residual)
        # ``jacobian``: a bilinear form that stands for the derivative (a linear problem's
        # tangent at rest, `problem.ShellProblem`'s ``linear``); by default the derivative
        J = jacobian if jacobian is not None else ufl.derivative(residual, u, ufl.TrialFunction(V))
        self.J = compat.form(J)
        self.b = compat.create_vector(self.F)
        self.nodal_loads = nodal_loads
        comm = V.mesh.comm
        # the SNES and KSP are on the mesh's communicator, vectors and matrices on the
        # index map's: `release_garbage` empties both after every solve
        self.comms = (comm, V.dofmap.index_map.comm)
        self.dofs = V.dofmap.index_map.size_global * V.dofmap.index_map_bs
        self.ranks = comm.size
        self._set_options({**DEFAULT_OPTIONS, **(options or {})})
        self.A = compat.create_matrix(self.J, self._matrix_type())
        release_garbage(*self.comms)  # e.g. an earlier problem's on the same mesh
        self.snes = PETSc.SNES().create(comm)
        self.snes.setOptionsPrefix(prefix)
        self.snes.setFunction(weakly(self._residual), self.b)
        self.snes.setJacobian(weakly(self._jacobian), self.A)
        self.snes.setFromOptions()
        self._watch_residuals()
        self.x = self.b.duplicate()
        self._gap = self.b.duplicate()  # g − x at the Dirichlet dofs
        self._factored = False  # whether the KSP holds a factorised Jacobian (`newton_step`)
        # the unknowns that are positions, and whether the residual is invariant under a
        # translation of them (`round_off_floor`; set by the problem)
        self.position_dofs, self.invariant = None, False
        self._robust = False  # whether a failed factorisation made it `ROBUST_FACTORISATION`

    def _matrix_type(self) -> str | None:
        """On one rank an AIJ matrix whose values DOLFINx adds into its own CSR rows
        (`compat.shared_matrix`: the HHJ roll-up strip's Jacobian 30 % faster than into
        PETSc's AIJ, C0-IP's as fast as into BAIJ; stop 37). On more ranks PETSc's BAIJ
        where u has blocks (a displacement's three components) and the Jacobian is
        factorised by MUMPS' LU, None (DOLFINx's AIJ) otherwise. The same
        matrix, inserted by 3 × 3 blocks instead of entry by entry: the roll-up strip's
        Koiter Jacobian in 185 instead of 212 µs per cell at P2, the active hinge's 223
        instead of 251, 452 instead of 586 at P3, the vesicle's 425 instead of 471 (stop 36,
        `benchmarks/cost.py`'s scenes, both in one process, the fastest of 12), the same
        matrix to every bit, factorised and solved to the same digits. PETSc 3.18's MUMPS
        takes no BAIJ for Cholesky (LDLᵀ: linear problems and HHJ, AIJ on more ranks). The
        options are read from PETSc's database under the prefix of the KSP that factorises
        (`_factor_prefix`), the command line's included."""
        if self.ranks == 1:
            return compat.SHARED
        if self.u.function_space.dofmap.index_map_bs == 1:
            return None
        db, prefix = PETSc.Options(), self._factor_prefix()
        lu = db.getString(prefix + "pc_type", "") == "lu"
        mumps = db.getString(prefix + "pc_factor_mat_solver_type", "") == "mumps"
        return "baij" if lu and mumps else None

    def _factor_prefix(self) -> str:
        """The options prefix of the KSP that factorises the Jacobian."""
        return self.prefix

    def close(self) -> None:
        """Destroy this solver's PETSc objects now (collective; the solver is unusable after,
        and so are its matrices and vectors where a caller kept them).

        A solver on one rank does so when it is dropped. On more ranks a dropped solver's
        objects wait in PETSc's garbage, since the ranks may drop it at different moments
        and destruction is collective; the next solve or solver on the same mesh empties it
        (`release_garbage`). One on a new mesh does not: a parallel run that builds problem
        after problem on new meshes closes each (``with`` on a problem, `problem.Closes`)."""
        for name in self._owned():
            obj = getattr(self, name, None)
            if obj is not None:
                obj.destroy()

    def _owned(self) -> tuple[str, ...]:
        """The attributes that hold the PETSc objects `close` destroys."""
        return ("snes", "A", "b", "x", "_gap")

    def __del__(self):
        if getattr(self, "ranks", None) == 1 and not PETSc.Sys.isFinalized():
            self.close()  # nothing collective to order between ranks (`close`)

    def _take_reuse(self, options):
        """``options`` without "jacobian_reuse", which sets ``self.reuse`` (see the class)."""
        options = dict(options or {})
        reuse = options.pop("jacobian_reuse", getattr(self, "reuse", None))
        if reuse is not None and not 0 < reuse < 1:
            raise ValueError(f"jacobian_reuse must lie in (0, 1), got {reuse!r}")
        self.reuse, self._stale, self._jacobians = reuse, True, 0
        self._kept = self._fresh = False
        return options

    def _keeps_jacobian(self) -> bool:
        """True where the last Jacobian serves this iteration too (``jacobian_reuse``);
        remembered in ``_kept`` for the iteration's convergence test."""
        self._kept = self.reuse is not None and not self._stale
        self._stale = False
        return self._kept

    def _watch_residuals(self):
        self._history = []
        self.scale = None  # |R| that rtol refers to (None: |R_0|); see `Continuation`
        self._guard = False  # abandon a growing mixed attempt (`solve`)
        self.snes.setMonitor(weakly(self._record))
        self.snes.setConvergenceTest(weakly(self._converged))

    def _record(self, snes, it, fnorm):
        self._history.append(float(fnorm))

    def _converged(self, snes, it, norms):
        """PETSc's tests, with rtol relative to ``scale`` when it is set: a predictor that
        lands far from the solution inflates |R_0|, and rtol |R_0| then stopped the roll-up
        before Newton's quadratic tail (|R| 1e-5 against a floor of 3e-9)."""
        xnorm, step, fnorm = norms
        rtol, atol, stol, max_it = snes.getTolerances()
        reason = PETSc.SNES.ConvergedReason
        if it == 0:
            self._r0 = fnorm
        if it == 1:
            self._r1 = fnorm
        if self.reuse is not None and it > 0 and fnorm > self.reuse * self._last:
            self._stale = True  # the kept Jacobian has stopped contracting: assemble anew
        # a matrix kept from an earlier solve made |R| grow: start again (`solve`); one
        # assembled in this attempt is refreshed instead (the contraction test above)
        grew_on_old = it > 0 and self._kept and not self._fresh and fnorm > self._last
        self._last = fnorm
        if not np.isfinite(fnorm):
            return reason.DIVERGED_FNORM_NAN
        if self._guard and it >= 2 and fnorm > MIXED_GROWTH * max(self._r0, self._r1):
            return reason.DIVERGED_DTOL
        if fnorm < atol:
            return reason.CONVERGED_FNORM_ABS
        if it > 0 and fnorm <= rtol * (self.scale or self._r0):
            return reason.CONVERGED_FNORM_RELATIVE
        # a small step counts only for Newton's steps and where the residual has not grown:
        # SNES types that do not compute the step pass 0 (measured, NGMRES then "converged"
        # at |R| = 2000 |R_0|), and a small step of an accelerated or Richardson iteration
        # is stagnation (Anderson over Newton "converged" the roll-up at |R| = 0.12 |R_0|)
        newton = snes.getType() in _NEWTON_TYPES
        if newton and it > 0 and 0 < step <= stol * xnorm and fnorm <= (self.scale or self._r0):
            return reason.CONVERGED_SNORM_RELATIVE
        if grew_on_old:
            self._refused = True
            return reason.DIVERGED_DTOL
        if it >= max_it:
            return reason.DIVERGED_MAX_IT
        return reason.CONVERGED_ITERATING

    def _set_options(self, options):
        """The defaults merged with ``options``, under the prefix; the command line
        (``-PREFIXkey value``) wins over both. Every solver sets all of its options, so one
        problem's options never leak into the next problem with the same prefix."""
        apply_options(self.prefix, options)

    def _update(self, x):
        x.ghostUpdate(addv=PETSc.InsertMode.INSERT, mode=PETSc.ScatterMode.FORWARD)
        x.copy(compat.petsc_vec(self.u))
        self.u.x.scatter_forward()

    def _residual(self, snes, x, b):
        self._raw_residual(x, b, accumulate=False)
        if self._misses_dirichlet_values(x):
            compat.apply_lifting(b, [self.J], [self.bcs], x0=[x], alpha=-1.0)
        b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)
        compat.set_bc(b, self.bcs, x, -1.0)

    def _raw_residual(self, x, b, accumulate=True):
        """The residual at x without its Dirichlet conditions (the ghosts' shares summed
        into their owners where ``accumulate``)."""
        self._update(x)
        with b.localForm() as b_local:
            b_local.set(0.0)
        compat.assemble_vector(b, self.F)
        if self.operators:
            with b.localForm() as local:
                for op in self.operators:
                    op.add_residual(local.array)
        if self.nodal_loads is not None:
            loads = self.nodal_loads()
            b.axpy(-1.0, loads)
            loads.destroy()
        if accumulate:
            b.ghostUpdate(addv=PETSc.InsertMode.ADD, mode=PETSc.ScatterMode.REVERSE)

    def _misses_dirichlet_values(self, x) -> bool:
        """Whether x differs from a Dirichlet value g (on any rank). Only then is the lifting
        J (g − x) of the residual nonzero: after the first Newton step of a solve x holds
        every value, and the lifting, which costs about one Jacobian assembly over the cells
        that touch a condition, would add exact zeros."""
        if not self.bcs:
            return False
        gap = self._gap
        with gap.localForm() as local:
            local.set(0.0)
        compat.set_bc(gap, self.bcs, x, 1.0)
        return gap.norm(PETSc.NormType.NORM_INFINITY) > 0.0

    def _jacobian(self, snes, x, A, P):
        if not self._keeps_jacobian():
            self._assemble_jacobian(A)

    def _assemble_jacobian(self, A):
        self._jacobians += 1
        self._fresh = True  # assembled in this attempt
        A.zeroEntries()
        compat.assemble_matrix(A, self.J, self.bcs)
        for op in self.operators:
            op.add_jacobian(A)
        A.assemble()

    def anchor(self, here: bool = True) -> None:
        """The present state is a converged one (``here``: a restart from a checkpoint, so
        that the next step starts as it would have in the run that wrote it), or the
        problem's reference has moved (False: a flow's step): operators that carry a
        linearisation from one solve into the next (`CellOperator.anchor`) take it here or
        drop it."""
        for op in self.operators:
            op.anchor(here)

    def newton_step(self) -> np.ndarray:
        """The Newton iterate from the present u, as a copy of the unknowns (`save`), on the
        last factorised Jacobian, or on one assembled here where there is none yet (the
        first solve, a restart); u is left as it was. Not an SNES iteration: one residual
        and one back-substitution (`Continuation`'s tangent predictor)."""
        x = self._unknowns()
        self._residual(self.snes, x, self.b)
        ksp = self.snes.getKSP()
        if not self._factored:
            self._assemble_jacobian(self.A)
            ksp.setOperators(self.A)
            self._factored = True
        du = self.b.duplicate()
        ksp.solve(self.b, du)
        x.axpy(-1.0, du)
        du.destroy()
        here = self.save()
        self._take(x)
        step = self.save()
        self.restore(here)
        return step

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

    def _attempt(self, x) -> int:
        """One SNES solve from x (the operators told where it starts and ends): its reason."""
        self._history.clear()
        self._refused = self._fresh = False
        for op in self.operators:
            op.begin_solve()
        try:
            self.snes.solve(None, x)
        finally:
            reason = self.snes.getConvergedReason()
            self._factored |= self.snes.getIterationNumber() > 0
            for op in self.operators:
                op.end_solve(reason > 0)
        if reason <= 0:
            self._stale = True
        return reason

    def _refactorise(self) -> bool:
        """After a failed linear solve: whether it was MUMPS failing to factorise the
        Jacobian (INFOG(1) < 0), which no smaller step would change (the continuation
        would halve the step to nothing, as it did on the HHJ pinched cylinder on 2 ranks
        once in a few dozen runs, INFOG unrecorded). If so, this and every later solve of
        this solver factorise by `ROBUST_FACTORISATION`, which is said on rank 0; once
        only."""
        ksp = self.snes.getKSP()
        pc = ksp.getPC()
        if self._robust or pc.getType() not in ("lu", "cholesky"):
            return False
        if pc.getFactorSolverType() != "mumps":
            return False
        try:
            info = [pc.getFactorMatrix().getMumpsInfog(i) for i in (1, 2)]
        except PETSc.Error:
            return False
        if info[0] >= 0:
            return False
        self._robust = True
        db = PETSc.Options()
        for key, value in ROBUST_FACTORISATION.items():
            db[self.prefix + key] = value
        PETSc.Sys.Print(
            f"  MUMPS could not factorise the Jacobian ({pc.getType()}: INFOG(1) = {info[0]}, "
            f"INFOG(2) = {info[1]}): again with LU, {ROBUST_FACTORISATION['mat_mumps_icntl_14']} "
            "% more workspace and no memory cap, for this solve and the later ones",
            comm=self.snes.getComm(),
        )
        pc.reset()
        ksp.setFromOptions()
        return True

    def solve(self) -> SolveReport:
        t0 = time.perf_counter()
        self._jacobians = 0
        x = self._unknowns()
        mixed = [op for op in self.operators if op.mixed]
        start = x.copy()
        self._guard = bool(mixed)
        reason, abandoned = self._attempt(x), 0
        diverged_linear = PETSc.SNES.ConvergedReason.DIVERGED_LINEAR_SOLVE
        if reason == diverged_linear and self._refactorise():
            abandoned = self.snes.getIterationNumber()
            start.copy(x)
            reason = self._attempt(x)
        if reason <= 0 and self._refused:  # a kept Jacobian made |R| grow: a fresh one
            abandoned = self.snes.getIterationNumber()
            start.copy(x)
            reason = self._attempt(x)
        if reason <= 0 and mixed:
            abandoned += self.snes.getIterationNumber()
            start.copy(x)
            self._guard = False
            for op in mixed:
                op.suspended = True
            try:
                reason = self._attempt(x)
            finally:
                for op in mixed:
                    op.suspended = False
        self._take(x)
        start.destroy()
        iterations = self.snes.getIterationNumber()
        failed = reason <= 0 and iterations + abandoned > 0
        floor = self.round_off_floor() if failed else None
        release_garbage(*self.comms)  # what this solve's callbacks dropped
        linear = self.snes.getType() == "ksponly"
        # ksponly evaluates |R| after its step for the monitor alone: SNES' own norm stays 0
        residual = self._history[-1] if linear and self._history else self.snes.getFunctionNorm()
        return SolveReport(
            converged=reason > 0,
            iterations=iterations + abandoned,
            residual=residual,
            wall_s=time.perf_counter() - t0,
            dofs=self.dofs,
            ranks=self.ranks,
            reason=reason,
            history=tuple(self._history),
            moved=iterations + abandoned > 0,
            abandoned=abandoned,
            jacobians=self._jacobians if self.reuse is not None else None,
            linear=linear,
            target=self.snes.getTolerances()[0] * (self.scale or getattr(self, "_r0", 0.0)),
            floor=floor,
        )

    def round_off_floor(self) -> float | None:
        """|R(u + T) − R(u)| off the Dirichlet rows, T a translation of every position
        unknown by L (the power of two at or above the mesh's largest coordinate): a
        quasi-static residual does not change when the surface is translated, so what does is
        its round-off at positions of size L (`SolveReport.stall` names it where a solve
        stalls there). The position unknowns are ``position_dofs`` (local indices; None: all
        of a displacement u's). None where the residual is not translation-invariant
        (``invariant`` False: friction, a flow's rates) or u is not a displacement."""
        V = self.u.function_space
        if not self.invariant or (self.position_dofs is None and V.dofmap.index_map_bs != 3):
            return None
        coordinates = float(np.abs(V.mesh.geometry.x).max(initial=0.0))
        size = V.mesh.comm.allreduce(coordinates, op=MPI.MAX)
        if size == 0.0:
            return None
        x = self.b.duplicate()
        x.array[:] = compat.petsc_vec(self.u).array_r
        y, before, after = x.copy(), x.duplicate(), x.duplicate()
        owned = y.getLocalSize()
        dofs = np.arange(owned) if self.position_dofs is None else self.position_dofs
        y.array[dofs[dofs < owned]] += 2.0 ** np.ceil(np.log2(size))
        self._raw_residual(x, before)
        self._raw_residual(y, after)
        after.axpy(-1.0, before)
        compat.set_bc(after, self.bcs, None, 0.0)
        floor = after.norm()
        self._update(x)
        for vec in (x, y, before, after):
            vec.destroy()
        return floor
