"""What every solve reports: DOFs, ranks, SNES iterations, residual history, wall time."""

from __future__ import annotations

from dataclasses import dataclass

from mpi4py import MPI
from petsc4py import PETSc

STALL = 5  # iterations without progress that `SolveReport.stall` explains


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
    abandoned: int = 0  # iterations of attempts given up and started again (`NewtonSolver`)
    jacobians: int | None = None  # Jacobians assembled (None: one per iteration)
    linear: bool = False  # one step from the reference (SNES ksponly): the linear response
    target: float | None = None  # the |R| that counts as converged (rtol × the scale)
    floor: float | None = None  # a bound of the residual's round-off, after a failed solve

    def line(self) -> str:
        state = "converged" if self.converged else f"DIVERGED ({reason_name(self.reason)})"
        if not self.moved and self.converged:
            state = "did not move: no Newton step (the initial residual is exactly zero)"
        elif not self.moved:  # e.g. a failed first linear solve
            state += " before any Newton step"
        start = f" from |R0| = {self.history[0]:.2e}" if self.history else ""
        if self.linear and self.moved:
            # |R| is the nonlinear residual at the linear solution: the model's nonlinearity
            # (large on a thin shell under point loads), not an error of the linear solve
            state = "linear response" + ("" if self.converged else f" {state}")
            return (
                f"{state}: one step from the reference{start}; the nonlinear residual at it "
                f"|R| = {self.residual:.3e} measures the model's nonlinearity, not the "
                f"solve; {self.wall_s:.2f} s, {self.dofs} dofs on {self.ranks} rank(s)"
            )
        if self.abandoned:
            start += f" ({self.abandoned} of the iterations in an abandoned attempt)"
        return (
            f"{state} in {self.iterations} SNES iterations, |R| = {self.residual:.3e}{start}, "
            f"{self.wall_s:.2f} s, {self.dofs} dofs on {self.ranks} rank(s){self.stall()}"
        )

    def stall(self) -> str:
        """Why a failed solve failed, where it made no progress in its last `STALL`
        iterations (none of them below half the smallest |R| before): the range it stalled
        in against the tolerance, and whether that range lies within the residual's
        round-off (``floor``, `solvers.NewtonSolver.round_off_floor`: an upper bound, the
        change of |R| when the surface is translated by about its size, which no iteration
        can get below). Then the load is too small against the moduli for double
        precision. Empty otherwise."""
        last = self._stalled()
        if last is None:
            return ""
        text = f"; |R| stalled in [{min(last):.1e}, {max(last):.1e}] over {STALL} iterations"
        if self.target:
            text += f" above the tolerance {self.target:.1e}"
        if self.below_round_off():
            text += (
                f", within the residual's round-off (|R| changes by {self.floor:.1e} when the "
                "surface is translated by its size): the load is too small against the "
                "moduli for double precision; scale the load, or the moduli, up"
            )
        return text

    def below_round_off(self) -> bool:
        """Whether a failed solve stalled within the residual's round-off (`stall`): no
        smaller step or other start gets it to converge."""
        last = self._stalled()
        return last is not None and bool(self.floor) and min(last) <= self.floor

    def _stalled(self):
        """The last `STALL` |R_k| of a failed solve that made no progress in them, or None."""
        h = self.history
        if self.converged or len(h) <= STALL:
            return None
        last = h[-STALL:]
        return None if min(last) < 0.5 * min(h[:-STALL]) else last

    def tail(self) -> str:
        """|R_k| and the ratios |R_k+1|/|R_k|^2 (bounded in Newton's quadratic tail); a
        linear response's |R_k| alone (its one step is no Newton iteration of the model)."""
        h = self.history
        if self.linear:
            return "|R_k|: " + " ".join(f"{r:.2e}" for r in h)
        ratios = [h[k + 1] / h[k] ** 2 if h[k] > 0 else float("nan") for k in range(len(h) - 1)]
        return (
            "|R_k|: "
            + " ".join(f"{r:.2e}" for r in h)
            + "\n|R_k+1|/|R_k|^2: "
            + " ".join(f"{r:.2e}" for r in ratios)
        )


def reason_name(reason: int) -> str:
    names = {v: k for k, v in vars(PETSc.SNES.ConvergedReason).items() if isinstance(v, int)}
    return f"{names.get(reason, 'reason')} {reason}"


def root_print(comm: MPI.Comm):
    """A print that only rank 0 executes, flushed (progress of long runs)."""
    return (lambda *a: print(*a, flush=True)) if comm.rank == 0 else (lambda *a: None)
