"""Continuation in a load or parameter: walk it to its targets with step control."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import dolfinx
import numpy as np

from fenics_active import checkpoint
from fenics_active.solvers.newton import NewtonSolver
from fenics_active.solvers.report import SolveReport


class ContinuationError(RuntimeError):
    """The continuation could not reach its target: the step fell below its minimum."""


@dataclass
class StepControl:
    initial: float = 0.25
    minimum: float = 1e-4
    maximum: float = 1.0
    grow: float = 1.5
    easy_iterations: int = 6
    # True (or "secant"), False, or "tangent" (`Continuation`)
    predictor: bool | str = True

    def __post_init__(self):
        if self.predictor not in PREDICTORS:
            raise ValueError(
                f"unknown predictor {self.predictor!r}: one of True, False, 'secant', 'tangent'"
            )


PREDICTORS = (True, False, "secant", "tangent")


class ByNode(Protocol):
    """How a continuation's unknowns are written by node (`checkpoint` names each node of a
    Lagrange space by its rest position, which no partition changes)."""

    def key(self) -> dolfinx.fem.Function:
        """A Function of that Lagrange space holding its nodes' rest positions."""
        ...

    def to_nodes(self, unknowns: np.ndarray, target: dolfinx.fem.Function) -> None:
        """Fill ``target`` (of the key's space) from a copy of the unknowns (``save``)."""
        ...

    def from_nodes(self, nodal: dolfinx.fem.Function) -> np.ndarray:
        """The unknowns of that nodal state at the present parameter (a `save` copy)."""
        ...


class LagrangeNodes:
    """`ByNode` for unknowns that are one Function of a Lagrange space (`problem.
    ShellProblem`'s displacement): written as they are."""

    def __init__(self, u: dolfinx.fem.Function):
        self.u = u

    def key(self) -> dolfinx.fem.Function:
        key = dolfinx.fem.Function(self.u.function_space)
        key.interpolate(lambda x: x[: key.function_space.dofmap.index_map_bs])
        return key

    def to_nodes(self, unknowns, target) -> None:
        target.x.array[:] = unknowns

    def from_nodes(self, nodal) -> np.ndarray:
        return nodal.x.array.copy()


@dataclass
class ContinuationRecord:
    parameter: float
    report: SolveReport


@dataclass
class Continuation:
    """Walk a parameter from ``start`` through ``targets`` (increasing) with ``solver``.

    ``set_parameter(value)`` updates the problem (load factor, Δμ, ...). Each target is hit
    exactly; ``on_target(value, report)`` runs there. A diverged step is undone and halved; a
    step that converged within ``easy_iterations`` lets the next one grow. The predictor
    (``control.predictor``) starts each step but the first: the secant (True) extrapolates
    u linearly from the last two converged states u_p, u_n; "tangent" takes the Newton step
    δ from u_n at the new parameter on the last factorised Jacobian (`NewtonSolver.
    newton_step`: one residual and one back-substitution, not counted as an SNES
    iteration) as the slope and extrapolates along the parabola through an earlier state u_p
    with that slope, u_n + (1 + q) δ + q² (u_p − u_n), q = Δλ/(λ_n − λ_p), u_p the one of the
    last three nearest λ_n − Δλ (a restart has only the last; it then also assembles the
    Jacobian for δ, and ends where the uninterrupted run ends to the solver's tolerance, not
    bit for bit). Measured on the HHJ roll-up, 24 cells, steps 1/8, 1/8, 1/4, 1/4, 1/4: 38
    SNES iterations with the tangent predictor (and 4 back-substitutions), 66 with the secant
    (8 steps: 3 halved), 82 with none; on the C0-IP roll-up, 96 cells, 47 against 98 (4 equal
    steps, none): large rotations bend the path, which a chord misses.

    With ``checkpoint`` (a path) the state is written there at every target (`checkpoint`:
    any number of ranks may read it); ``run(..., restart=True)`` continues from it, skipping
    the targets reached (their ``on_target`` ran in the run that wrote it), with the same
    step and predictor, so it ends where an uninterrupted run ends. ``nodes`` (`ByNode`)
    says how the unknowns are written by node: by default they are one Lagrange Function
    (`LagrangeNodes`); the HHJ shell writes its displacement and recovers σ from it
    (`hhj_shell.HHJShell.recover_moment`).
    """

    solver: NewtonSolver
    set_parameter: callable
    control: StepControl = field(default_factory=StepControl)
    log: callable = None
    history: list = field(default_factory=list)
    checkpoint: str | None = None
    nodes: ByNode | None = None
    _ckpt: tuple | None = field(default=None, init=False, repr=False)  # key, nodal Functions

    def run(self, targets, start: float = 0.0, on_target=None, restart: bool = False):
        solver = self.solver
        lam, step = start, self.control.initial
        earlier = []  # (parameter, u) of up to three converged states before lam (predictor)
        resumed = None
        if restart:
            lam, step, prev = self._restart()
            earlier = [prev] if prev is not None else []
            resumed = lam
        for target in targets:
            if resumed is not None and target <= resumed + 1e-14 * max(1.0, abs(target)):
                continue  # reached, with its on_target, by the run that wrote the checkpoint
            while lam < target - 1e-14 * max(1.0, abs(target)):
                trial = min(lam + step, target)
                saved = solver.save()
                self.set_parameter(trial)
                # rtol refers to the residual of the increment itself, before the predictor
                solver.scale = solver.residual_norm() if self.control.predictor else None
                if self.control.predictor and earlier:
                    solver.restore(self._predict(saved, earlier, lam, trial))
                report = self.solver.solve()
                solver.scale = None
                self._say(trial, report)
                if report.converged:
                    earlier = [*earlier[-2:], (lam, saved)]
                    lam = trial
                    self.history.append(ContinuationRecord(lam, report))
                    if report.iterations <= self.control.easy_iterations:
                        step = min(step * self.control.grow, self.control.maximum)
                else:
                    solver.restore(saved)
                    step /= 2
                    stalled = report.below_round_off()  # a smaller step does not help
                    if step < self.control.minimum or stalled:
                        self.set_parameter(lam)
                        why = f"step below {self.control.minimum:g}"
                        if stalled:
                            why = "the residual stalled at its round-off"
                        raise ContinuationError(
                            f"{why} at parameter {lam:g} (last attempt {trial:g}: {report.line()})"
                        )
            if on_target is not None:
                on_target(lam, self.history[-1].report if self.history else None)
            if self.checkpoint is not None:
                self._write(lam, step, earlier[-1] if earlier else None)
        return self.history

    def _predict(self, u_n, earlier, lam, trial):
        """The predictor's start for the step from (lam, u_n) to ``trial`` (class docstring)
        from the ``earlier`` converged states: the secant's u_p is the last of them, the
        tangent's the one nearest λ_n − Δλ (q near 1: a parabola is trusted no further out
        than it was fitted)."""
        if self.control.predictor == "tangent":
            lam_p, u_p = min(earlier, key=lambda e: abs(e[0] - (2 * lam - trial)))
            q = (trial - lam) / (lam - lam_p)
            delta = self.solver.newton_step() - u_n
            return u_n + (1 + q) * delta + q**2 * (u_p - u_n)
        lam_p, u_p = earlier[-1]
        return u_n + (trial - lam) / (lam - lam_p) * (u_n - u_p)

    # --- checkpoints: u and the predictor's previous state, by node (`checkpoint`) ---------
    def _functions(self):
        if self._ckpt is None:
            self.nodes = self.nodes or LagrangeNodes(self.solver.u)
            key = self.nodes.key()
            V = key.function_space
            self._ckpt = key, {"u": dolfinx.fem.Function(V), "previous": dolfinx.fem.Function(V)}
        return self._ckpt

    def _write(self, lam, step, prev):
        key, functions = self._functions()
        n = self.solver.u.x.array.size
        state = self.solver.save()
        before = prev[1] if prev is not None else state
        self.nodes.to_nodes(state[:n], functions["u"])
        self.nodes.to_nodes(before[:n], functions["previous"])
        numbers = {
            "parameter": lam,
            "step": step,
            "extras": state[n:],
            "has_previous": prev is not None,
            "previous_parameter": prev[0] if prev else lam,
            "previous_extras": before[n:],
        }
        checkpoint.write(self.checkpoint, key, functions, numbers)

    def _restart(self):
        """(parameter, step, previous state) from the checkpoint, the solver's unknowns
        restored there; each state's unknowns are rebuilt at its own parameter."""
        if self.checkpoint is None:
            raise ValueError("restart=True needs the continuation's checkpoint path")
        key, functions = self._functions()
        numbers = checkpoint.read(self.checkpoint, key, functions)
        prev = None
        if bool(numbers["has_previous"]):
            lam_p = float(numbers["previous_parameter"])
            self.set_parameter(lam_p)
            unknowns = self.nodes.from_nodes(functions["previous"])
            prev = (lam_p, np.concatenate([unknowns, numbers["previous_extras"]]))
        self.set_parameter(float(numbers["parameter"]))
        unknowns = self.nodes.from_nodes(functions["u"])
        self.solver.restore(np.concatenate([unknowns, numbers["extras"]]))
        self.solver.anchor()  # a converged state, as in the run that wrote it
        return float(numbers["parameter"]), float(numbers["step"]), prev

    def _say(self, value, report):
        if self.log is not None:
            self.log(f"  parameter {value:.6g}: {report.line()}")
            self.log("    " + report.tail().replace("\n", "\n    "))


def total_iterations(history) -> int:
    return int(np.sum([r.report.iterations for r in history]))
