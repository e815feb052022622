"""PETSc SNES for the shell residual, and continuation: in a load with step control, or
along the equilibrium path by its arc length through limit points.

- `newton.NewtonSolver`: SNES (newtonls with MUMPS LU by default) on R(u) = 0.
- `bordered.BorderedNewtonSolver`: R(u, p) = 0 with k scalar equations c(u, p) = 0, its
  Jacobian inverted by block elimination; `bordered.ConstrainedNewtonSolver` (enclosed
  volume and other constraints with multipliers) and `arclength.ArcLengthSolver` use it.
- `continuation.Continuation`: a parameter walked to its targets, steps cut back on
  divergence and grown after easy steps; `arclength.ArcLength`: pseudo-arc-length.
- `options`: every option can be overridden by the problem's ``options`` or on the command
  line under the solver's prefix, for example ``-shell_snes_linesearch_type bt`` (the
  command line wins); a solver clears what earlier solvers left under its prefix.

Convergence is judged relative to the problem, never by an absolute residual: a solve has
converged when |R_k| ≤ rtol |R_0| (|R_0| is the residual of the load or parameter increment
at the start of the solve) or when the Newton correction is below stol of the unknowns
(PETSc's tests; ``snes_atol`` is the smallest normal double, so only an exactly zero
residual passes it). An absolute tolerance of 1e-12 let thin shells, whose stiffness and
loads scale as t³, "converge" at u = 0 without a single Newton step. A solve that takes no
Newton step says so (``moved=False``, and its report line). Every solve reports DOFs,
ranks, SNES iterations, residual, wall time and the residual history |R_k|.
"""

from fenics_active.solvers.arclength import (
    ArcLength,
    ArcLengthControl,
    ArcLengthSolver,
    PathPoint,
    limit_points,
)
from fenics_active.solvers.bordered import BorderedNewtonSolver, ConstrainedNewtonSolver
from fenics_active.solvers.continuation import (
    ByNode,
    Continuation,
    ContinuationError,
    ContinuationRecord,
    LagrangeNodes,
    StepControl,
    total_iterations,
)
from fenics_active.solvers.newton import NewtonSolver, release_garbage, weakly
from fenics_active.solvers.options import DEFAULT_OPTIONS, apply_options
from fenics_active.solvers.report import SolveReport, root_print

__all__ = [
    "DEFAULT_OPTIONS",
    "ArcLength",
    "ArcLengthControl",
    "ArcLengthSolver",
    "BorderedNewtonSolver",
    "ByNode",
    "ConstrainedNewtonSolver",
    "Continuation",
    "ContinuationError",
    "ContinuationRecord",
    "LagrangeNodes",
    "NewtonSolver",
    "PathPoint",
    "SolveReport",
    "StepControl",
    "apply_options",
    "limit_points",
    "release_garbage",
    "root_print",
    "total_iterations",
    "weakly",
]
