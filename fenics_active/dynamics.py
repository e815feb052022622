"""Time stepping of viscous active surfaces (backward Euler, Lagrangian mesh motion).

Each step solves for the step displacement Δx = v Δt on the current position x^n (a
Function); the laws see a `kinematics.ShellState` with ``ref`` = x^n, ``rest`` = x^0 (for
elastic laws) and ``dt``, so rates are the virtual-work variations with δX → v Δt and a
viscous law and an elastic law go through the same residual (`problem.ShellProblem`).
After a converged step x^{n+1} = x^n + Δx: material points ride on the mesh nodes
(``mesh_motion="lagrangian"``), or, with ``mesh_motion="ale"``, the nodes then slide
tangentially to keep the triangles well shaped (`ale.TangentialSmoothing`; fluid laws only).

Under ALE the edge kinks' change over a step (the bending viscosities' edge penalty,
`forms`) is measured from the surface *before* the last slide, x_L^n = x^{n-1} + Δx,
not from the slid x^n (``kink_reference``). A slide moves nodes in their tangent planes
and puts them back on the surface to second order with a projected curvature, which
changes each edge's kink a little (≈ 0.01° per step on the cortex octant); measured from
the slid surface, that change became the next step's reference and nothing undid it: the
kinks grew steadily (cortex octant, Δt = 0.02: median rms kink 0.008° at t = 0, 0.35° at
t = 1, 2.1° at t = 3.6 outside the band, the largest 42° at t = 5; a Lagrangian run: 0.02°
at t = 1), the cells then degraded and the answer depended on Δt (a slide per step: twice
the slides at half the step). Measured from x_L^n the penalty returns each kink towards its
value before the slide within the next step.

Concentration fields (`chemistry.Chemistry`, ``chemistry=``) are advanced after each
converged mechanical step with that step's flow, remapped after an ALE slide, and saved in
the checkpoints (staggered: the mechanics of a step sees the concentrations at its start).

A failed solve is undone and retried with half the step (down to ``min_dt``); the step grows
back after easy solves. After each step the shape quality of every cell (`geometry.quality`)
is checked: below ``min_quality`` the run stops with `MeshQualityError`, leaving x at the
last good state (already written by the caller's ``on_step``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import dolfinx
import numpy as np

from fenics_active import checkpoint, fields, meshes
from fenics_active.geometry import quality
from fenics_active.problem import ShellProblem

# Time steps are solved to a relative residual of 1e-8 or until the Newton correction is
# below 1e-10 of the step displacement: the viscous operators scale with 1/dt, and their
# round-off floor lies above the quasi-static solver's absolute tolerance.
FLOW_OPTIONS = {"snes_rtol": 1e-8, "snes_stol": 1e-10}


class MeshQualityError(RuntimeError):
    """The moving mesh degenerated; x holds the last good state."""


class TimeStepError(RuntimeError):
    """The step fell below its minimum without a converged solve."""


@dataclass
class StepRecord:
    step: int
    time: float
    dt: float
    iterations: int
    residual: float
    wall_s: float
    min_quality: float
    dofs: int
    ranks: int

    def line(self) -> str:
        return (
            f"step {self.step}: t = {self.time:.6g} (dt {self.dt:.3g}), {self.iterations} SNES "
            f"iterations, |R| = {self.residual:.2e}, quality ≥ {self.min_quality:.3f}, "
            f"{self.wall_s:.2f} s, {self.dofs} dofs on {self.ranks} rank(s)"
        )


class Flow:
    """Backward-Euler flow of a surface with the given laws, edge conditions, loads and
    constraints (see the module docstring). ``dt`` must be positive."""

    def __init__(
        self,
        surface,
        laws,
        dt,
        boundary=(),
        loads=(),
        constraints=(),
        degree=2,
        prefix="flow_",
        options=None,
        min_dt=None,
        max_dt=None,
        min_quality=0.1,
        initial=None,
        mesh_motion="lagrangian",
        chemistry=None,
    ):
        if not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
            raise ValueError(f"the time step must be a positive number, got dt = {dt!r}")
        mesh = surface.mesh
        V = meshes.vector_space(mesh, degree)
        self.x = dolfinx.fem.Function(V, name="position")
        self.x.interpolate(lambda p: p)
        self.x0 = self.x.copy()  # the rest surface of elastic laws: the mesh
        if initial is not None:  # start away from the rest surface, x(0) = initial(X)
            self.x.interpolate(initial)
        self.x_start = self.x.copy()
        # under ALE, the surface of the last step before its nodes slid: the kinks' change
        # over a step is measured from it (`forms`; the module docstring)
        self._x_lagrangian = self.x.copy() if mesh_motion == "ale" else None
        self.dt = dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(dt))
        self._dt0 = float(dt)
        self.problem = ShellProblem(
            surface,
            laws,
            boundary,
            loads,
            degree=degree,
            prefix=prefix,
            options={**FLOW_OPTIONS, **(options or {})},
            constraints=constraints,
            reference=self.x,
            rest=self.x0,
            kink_reference=self._x_lagrangian,
            dt=self.dt,
        )
        self.problem.set_load_factor(1.0)
        self.laws = self.problem.laws
        self.min_dt, self.max_dt = min_dt or dt / 64, max_dt or dt
        self.min_quality = min_quality
        self.time, self.steps = 0.0, 0
        self._calm = 3  # steps since the last halving of dt
        self._force = 0.0  # the largest `force_imbalance` so far (`step`)
        self._quality = fields.CellMinimum(quality(self.problem.state.ref), mesh)
        self.history: list[StepRecord] = []
        self.smoothing = self._mesh_motion(mesh_motion)
        self._altitude0 = self._diameter0 = None  # `_update_cell_sizes`
        self._update_cell_sizes()
        self.chemistry = chemistry
        if chemistry is not None:
            self._bind_chemistry(degree)

    def _bind_chemistry(self, degree):
        """The species' transport on this flow's steps (`chemistry.Chemistry`); with ALE,
        their remap from the Lagrangian step's nodes to the slid ones."""
        if self.chemistry.degree != degree:
            raise ValueError(
                f"the species are of degree {self.chemistry.degree}, the flow of degree {degree}"
            )
        self.chemistry.bind(
            self.problem, self._x_lagrangian, self.x if self.smoothing is not None else None
        )

    def _mesh_motion(self, kind):
        if kind == "lagrangian":
            return None
        if kind != "ale":
            raise ValueError(f"mesh_motion must be 'lagrangian' or 'ale', got {kind!r}")
        elastic = [type(law).__name__ for law in self.laws if getattr(law, "needs_rest", False)]
        if elastic:
            raise ValueError(
                f"ALE mesh motion redistributes material points; the laws {elastic} keep a rest "
                "state, which would have to follow them: use mesh_motion='lagrangian'"
            )
        from fenics_active.ale import TangentialSmoothing
        from fenics_active.constraints import EnclosedVolume

        held, sliding = self._held_nodes()
        keep = any(isinstance(c, EnclosedVolume) for c in self.problem.constraints)
        return TangentialSmoothing(self.x, fixed=held, sliding=sliding, keep_volume=keep)

    def _held_nodes(self):
        """(held, sliding): local nodes that ALE must leave in place — those of edge
        conditions and of the boundary of an open surface — and the nodes of symmetry planes
        (`boundary.Symmetry`, its ``slide_plane``), which slide along their edge in the plane
        (node → axis; a node on two planes, a corner, is held). Point pins
        (`boundary.Pinned`, no tag) are not held: they remove each step's rigid motions, and
        holding the three equator pins of cortex-ring stalled its furrow at R = 0.50 (steps
        halved to 7.8e-4; 0.28 reached with them free). Measured on the eighth sphere of
        `scenes.cortex_octant`: with its three symmetry edges held, the boundary cells
        degenerated as the cortex flowed along them (quality 0.1 at t = 2.3, furrow 0.70)."""
        V, bs = self.x.function_space, self.x.function_space.dofmap.index_map_bs
        surface = self.problem.surface
        held, planes = [], {}
        for b in self.problem.boundary:
            if getattr(b, "tag", None) is None:
                continue
            nodes = np.concatenate([bc.dof_indices()[0] // bs for bc in b.dirichlet(V, surface)])
            axis = getattr(b, "slide_plane", None)
            if axis is None:
                held.append(nodes)
            else:
                for i in np.unique(nodes):
                    planes.setdefault(int(i), set()).add(axis)
        mesh = V.mesh
        mesh.topology.create_connectivity(1, 2)
        edges = dolfinx.mesh.exterior_facet_indices(mesh.topology)
        tags = surface.facet_tags
        symmetric = [
            b.tag for b in self.problem.boundary if getattr(b, "slide_plane", None) is not None
        ]
        if symmetric and tags is not None:  # the other boundary edges' nodes stay
            edges = np.setdiff1d(edges, tags.indices[np.isin(tags.values, symmetric)])
        held.append(dolfinx.fem.locate_dofs_topological(V, 1, edges))
        sliding = {i: axes.pop() for i, axes in planes.items() if len(axes) == 1}
        held.append(np.array([i for i, axes in planes.items() if len(axes) > 1], dtype=np.int64))
        held = np.unique(np.concatenate([np.asarray(h, dtype=np.int64) for h in held]))
        return held, {i: a for i, a in sliding.items() if i not in set(held.tolist())}

    def reset(self) -> None:
        """Back to t = 0 with the initial position and time step (parameters are left as
        they are)."""
        self.dt.value = self._dt0
        self.x.x.array[:] = self.x_start.x.array
        if self._x_lagrangian is not None:
            self._x_lagrangian.x.array[:] = self.x_start.x.array
        self.u.x.array[:] = 0.0
        self.problem.solver.anchor(False)
        self.time, self.steps, self.history, self._calm = 0.0, 0, [], 3
        self._force = 0.0
        self._update_cell_sizes()
        if self.chemistry is not None:
            self.chemistry.reset()

    def checkpoint(self, path) -> None:
        """Write the state (positions, last step, multipliers, time, dt) to ``path``.npz
        (`checkpoint.write`: one file, nodes named by their rest position, renamed into
        place whole). `restart` reads it on any number of ranks."""
        saved = self.problem.solver.save()
        checkpoint.write(
            path,
            self.x0,
            self._state(),
            {
                "extras": saved[self.u.x.array.size :],
                "time": self.time,
                "steps": self.steps,
                "dt": float(self.dt.value),
                "force": self._force,
                "calm": self._calm,
            },
        )

    def _state(self) -> dict:
        chemistry = {} if self.chemistry is None else self.chemistry.functions()
        ale = {} if self._x_lagrangian is None else {"lagrangian": self._x_lagrangian}
        return {"x": self.x, "start": self.x_start, "step": self.u, **ale, **chemistry}

    def restart(self, path) -> None:
        """Continue from a `checkpoint` written by a run of the same set-up, on any number of
        ranks (another mesh or degree is refused by name)."""
        numbers = checkpoint.read(path, self.x0, self._state())
        self.problem.solver.restore(np.concatenate([self.u.x.array, numbers["extras"]]))
        self.time, self.steps = float(numbers["time"]), int(numbers["steps"])
        self.dt.value = float(numbers["dt"])
        self._force, self._calm = float(numbers["force"]), int(numbers["calm"])
        self.problem.solver.anchor(False)
        self._update_cell_sizes()

    def _update_cell_sizes(self) -> None:
        """The edge penalty's cell sizes follow the cells as they change (`forms`): the
        fluid's smallest altitudes a_T of the present cells, and the first mesh's diameters
        d_T⁰ scaled by the change of a_T, d_T⁰ a_T/a_T⁰, for the other penalties. Measured
        on a Helfrich tube relaxing from 2 r* to r* (`helfrich-bending`, 8 cells): with the
        first mesh's diameters Newton failed at t = 3.8 on the way from 1.5 r*; with d_T⁰
        a_T/a_T⁰ for the fluid too, steps growing to Δt = 2 left r* by 4 % by t = 30, and
        from 4 r* the flow stalled at t = 6.1."""
        penalty = self.problem.penalty
        altitude = meshes.smallest_altitudes(
            self.x.x.array.reshape(-1, 3), self.x.function_space.dofmap.list
        )
        if self._altitude0 is None:
            self._altitude0 = altitude
            self._diameter0 = penalty.cell_diameter.x.array.copy()
        cells = penalty.cell_diameter.function_space.dofmap.list[:, 0]
        penalty.cell_diameter.x.array[cells] = self._diameter0[cells] * altitude / self._altitude0
        penalty.cell_height.x.array[cells] = altitude

    @property
    def u(self):
        """The step displacement Δx = v Δt of the last step."""
        return self.problem.u

    def min_cell_quality(self) -> float:
        """The smallest shape quality (`geometry.quality`) at the cells' barycentres and
        corners (`fields.CellMinimum`; the barycentre alone, before stop 26, did not see a
        P2 cell folding at a corner)."""
        return self._quality()

    def force_imbalance(self) -> float:
        """|R| of the present state with no motion (Δx = 0): the forces that drive the step,
        the scale of its convergence test. Not |R| at the step's predictor (the last Δx),
        which measures the guess: in the cortex octant, where the nodes slide, it was 0.42
        at t = 5.2 against forces of 0.10, and as the largest so far it loosened the
        tolerance a hundredfold (1.05 by t = 5.9, from 1.05e-2 at the start)."""
        saved = self.u.x.array.copy()
        self.u.x.array[:] = 0.0
        imbalance = self.problem.solver.residual_norm()
        self.u.x.array[:] = saved
        return imbalance

    def step(self, log=None) -> StepRecord:
        """One step of the current dt (halved on failure); x advances by Δx."""
        t0 = time.perf_counter()
        solver, dt = self.problem.solver, float(self.dt.value)
        first_dt, previous = dt, solver.save()
        halved = False
        # rtol refers to the largest force imbalance of the run so far: near a steady state
        # |R_0| falls towards round-off, and rtol |R_0| below the floor (measured: 1e-8 of
        # |R_0| = 1.2e-5 against a floor of 3e-13) failed every step
        self._force = max(self._force, self.force_imbalance())
        solver.scale = self._force
        while True:
            report = self.problem.solve()
            if report.converged:
                break
            if log:
                log(f"  step at dt = {dt:.3g} failed ({report.line()}); halving")
            dt /= 2
            halved = True
            if dt < self.min_dt:
                solver.restore(previous)
                raise TimeStepError(f"time step below {self.min_dt:g} at t = {self.time:g}")
            solver.restore(previous)
            self.u.x.array[:] *= dt / first_dt  # the predictor scaled to the shorter step
            self.dt.value = dt
        if self.chemistry is not None:
            self.chemistry.advance(log)
        self.x.x.array[:] += self.u.x.array
        solver.anchor(False)  # the reference moved: no linearisation carries over
        if self.smoothing is not None:
            self._x_lagrangian.x.array[:] = self.x.x.array
            self.smoothing.apply()
            if self.chemistry is not None:
                self.chemistry.remap(log)
        if self.chemistry is not None:
            self.chemistry.accept()
        self._update_cell_sizes()
        self.time += dt
        self.steps += 1
        q = self.min_cell_quality()
        record = StepRecord(
            self.steps,
            self.time,
            dt,
            report.iterations,
            report.residual,
            time.perf_counter() - t0,
            q,
            report.dofs,
            report.ranks,
        )
        self.history.append(record)
        # grow after easy steps, but not for the next 3 steps after a failure
        self._calm = 0 if halved else self._calm + 1
        # easy: Newton in ≤ 4 iterations, or chord iterations on at most one fresh Jacobian
        # (``jacobian_reuse``: there the iterations are many and cheap)
        easy = report.iterations <= 4 if report.jacobians is None else report.jacobians <= 1
        if easy and dt < self.max_dt and self._calm >= 3:
            self.dt.value = min(2 * dt, self.max_dt)
            self.u.x.array[:] *= float(self.dt.value) / dt
        if q < self.min_quality:
            raise MeshQualityError(
                f"cell shape quality {q:.3f} < {self.min_quality} after step {self.steps} "
                f"(t = {self.time:g}): the mesh is degenerating; stopping at the last good state"
            )
        return record

    def run(self, t_end: float, on_step=None, log=None):
        """Step until ``t_end`` (the last step is shortened to land on it)."""
        while self.time < t_end - 1e-12 * max(1.0, t_end):
            remaining = t_end - self.time
            if float(self.dt.value) > remaining:
                self.dt.value = remaining
            record = self.step(log)
            if log:
                log(record.line())
            if on_step is not None:
                on_step(self, record)
        return self.history
