"""ALE mesh motion: tangential redistribution repairs a distorted sphere mesh without
changing the shape (to second order), flow Jacobians after ALE steps, refusal with elastic
laws."""

import dolfinx
import numpy as np
import pytest
import ufl
from mpi4py import MPI
from test_variations import _jacobian_check

from fenics_active import fields, meshes
from fenics_active.ale import TangentialSmoothing
from fenics_active.dynamics import Flow
from fenics_active.geometry import SurfaceGeometry, quality
from fenics_active.laws import HookeanShell
from fenics_active.scenes import cortex
from fenics_active.validation import viscous
from geometries import sphere


def _min_quality(x):
    Q = dolfinx.fem.functionspace(x.function_space.mesh, ("DG", 0))
    q = fields.interpolate(quality(SurfaceGeometry(x.function_space.mesh, x)), Q, "q")
    return x.function_space.mesh.comm.allreduce(q.x.array.min(), op=MPI.MIN)


def _volume(x):
    g = SurfaceGeometry(x.function_space.mesh, x)
    return fields.integral(ufl.dot(x, g.n) / 3 * g.area_ratio, x.function_space.mesh)


def _smooth_twisted_sphere(comm, amplitude, keep_volume=False):
    """(quality before, after, |volume change|, max |radius - 1|) of one redistribution of a
    sphere mesh twisted tangentially by the angle amplitude·z² about z."""
    mesh = sphere(radius=1.0, h=0.3, order=2, comm=comm).mesh
    x = dolfinx.fem.Function(meshes.vector_space(mesh, 2))

    def twisted(p):
        a = amplitude * p[2] ** 2
        return np.stack(
            [np.cos(a) * p[0] - np.sin(a) * p[1], np.sin(a) * p[0] + np.cos(a) * p[1], p[2]]
        )

    x.interpolate(twisted)
    q0, v0 = _min_quality(x), _volume(x)
    TangentialSmoothing(x, keep_volume=keep_volume).apply()
    q1, v1 = _min_quality(x), _volume(x)
    radius = np.linalg.norm(x.x.array.reshape(-1, 3), axis=1)
    return q0, q1, abs(v1 / v0 - 1), comm.allreduce(np.abs(radius - 1).max(), op=MPI.MAX)


def test_tangential_smoothing_repairs_a_twisted_sphere_mesh(comm):
    big = _smooth_twisted_sphere(comm, 0.8)
    small = _smooth_twisted_sphere(comm, 0.4)
    print("amplitude 0.8:", big, "amplitude 0.4:", small)
    assert big[1] > big[0] + 0.01 and small[1] > small[0] - 1e-3
    # the shape error falls faster than the square of the move (measured: volume 4.6x,
    # radius 6.2x when the twist is halved; without the normal correction it is second order)
    assert big[2] / small[2] > 4 and big[3] / small[3] > 4


def test_ale_keeps_the_volume_where_asked(comm):
    """keep_volume: the slide's volume change (1.6e-3 at twist 1.2, above) is put back by a
    uniform normal move, to round-off; the shape stays as close to the sphere."""
    q0, q1, dv, dr = _smooth_twisted_sphere(comm, 1.2, keep_volume=True)
    _, _, dv_free, dr_free = _smooth_twisted_sphere(comm, 1.2)
    print("volume change kept / free:", dv, dv_free, "radius error", dr, dr_free)
    assert dv_free > 1e-4 and dv < 1e-12
    assert q1 > q0 and dr < 1.5 * dr_free


def test_ale_refuses_laws_with_a_rest_state(comm):
    surface = sphere(radius=1.0, h=0.6, order=1, comm=comm)
    with pytest.raises(ValueError, match="rest state"):
        Flow(surface, [HookeanShell.koiter(1.0, 0.3, 0.1)], 0.1, mesh_motion="ale")


def test_flow_jacobian_after_ale_steps(comm):
    flow, history = cortex.cortex_ring(0.4, comm=comm, dt=0.05, t_end=0.1)
    assert flow.steps == 2 and history[-1][1] < history[0][1]  # the ring constricts
    assert _jacobian_check(flow.problem) < 1e-6


def test_ale_leaves_constrained_and_boundary_nodes_in_place(comm):
    """Issue 11: the redistribution slid symmetry-plane and boundary nodes along the
    surface. Distort a strip's nodes in its plane and redistribute: the nodes of its edges
    stay exactly where they are, those of its symmetry planes stay exactly on their planes
    (they may slide along them, `Flow._held_nodes`), the others move."""
    flow = viscous.ModeRun("fluid", 2.0, 4, 0.05, dmu=0.5, amplitude=0.05, comm=comm).flow
    held, sliding = flow._held_nodes()
    x = flow.x.x.array.reshape(-1, 3)
    x[:, 0] += 0.05 * np.sin(7.0 * x[:, 0]) * np.sin(np.pi * x[:, 1] / x[:, 1].max(initial=1.0))
    flow.x.x.scatter_forward()
    before = flow.x.x.array.copy()
    TangentialSmoothing(flow.x, fixed=held, sliding=sliding).apply()
    change = (flow.x.x.array - before).reshape(-1, 3)
    moved = np.linalg.norm(change, axis=1)
    n_own = flow.x.function_space.dofmap.index_map.size_local
    own_held = held[held < n_own]
    slide = np.array([i for i in sliding if i < n_own], dtype=np.int64)
    axes = np.array([sliding[i] for i in slide], dtype=np.int64)
    free = np.setdiff1d(np.arange(n_own), np.concatenate([own_held, slide]))
    assert comm.allreduce(len(own_held), op=MPI.SUM) > 0
    assert comm.allreduce(len(slide), op=MPI.SUM) > 0
    assert comm.allreduce(float(moved[own_held].max(initial=0.0)), op=MPI.MAX) == 0.0
    off_plane = float(np.abs(change[slide, axes]).max(initial=0.0))
    assert comm.allreduce(off_plane, op=MPI.MAX) == 0.0
    assert comm.allreduce(float(moved[free].max(initial=0.0)), op=MPI.MAX) > 1e-4


def test_a_kept_jacobian_reaches_the_same_flow_with_fewer_assemblies(comm):
    """``jacobian_reuse``: the chord iterations converge to the same tolerance, so the
    furrow and the pressure after 4 steps of Δt = 0.05 agree with fresh Jacobians to well
    below it,
    with fewer assemblies; a ratio outside (0, 1) is refused."""
    runs = []
    for options in (None, {"jacobian_reuse": 0.25}):
        count = [0]

        def counted(flow, state, count=count):
            solver = flow.problem.solver
            if not hasattr(solver, "_counted"):
                assemble = solver._assemble_jacobian
                solver._counted = True
                solver._assemble_jacobian = lambda A: (
                    count.__setitem__(0, count[0] + 1),
                    assemble(A),
                )

        _, history = cortex.cortex_ring(
            0.4, comm=comm, dt=0.05, t_end=0.2, fixed_dt_until=0.2, on_step=counted, options=options
        )
        runs.append((history[-1].furrow_radius, history[-1].pressure, count[0]))
    print("fresh / kept (furrow, pressure, assemblies):", runs)
    (r0, p0, n0), (r1, p1, n1) = runs
    assert abs(r1 / r0 - 1) < 1e-8 and abs(p1 / p0 - 1) < 1e-8
    assert n1 < n0
    with pytest.raises(ValueError, match="jacobian_reuse"):
        cortex.cortex_ring(0.4, comm=comm, t_end=0.0, options={"jacobian_reuse": 1.5})


def test_a_kept_jacobian_that_makes_the_residual_grow_is_dropped(comm):
    """With ``jacobian_reuse``, an iteration on a kept Jacobian that makes |R| grow ends the
    attempt and the step starts again from the same state with a fresh Jacobian (counted in
    the report's ``abandoned``), instead of going on from the grown iterate: here the kept
    matrix is replaced by its negative after the first step, so its first iteration must
    grow; the flow then ends where the run left alone does."""
    runs = []
    for poison in (False, True):
        reports = []

        def on_step(flow, state, poison=poison, reports=reports):
            solver = flow.problem.solver
            if flow.steps == 0:
                solve = solver.solve
                solver.solve = lambda: reports.append(solve()) or reports[-1]
            if poison and flow.steps == 1:
                solver.A.scale(-1.0)

        _, history = cortex.cortex_ring(
            0.4,
            comm=comm,
            dt=0.05,
            t_end=0.1,
            fixed_dt_until=0.1,
            on_step=on_step,
            options={"jacobian_reuse": 0.25},
        )
        runs.append((history[-1].furrow_radius, history[-1].pressure, reports))
    (r0, p0, left_alone), (r1, p1, poisoned) = runs
    assert [r.abandoned for r in left_alone] == [0, 0]
    assert poisoned[0].abandoned == 0 and poisoned[1].abandoned >= 1
    assert poisoned[1].converged and "abandoned attempt" in poisoned[1].line()
    assert abs(r1 / r0 - 1) < 1e-8 and abs(p1 / p0 - 1) < 1e-8


def test_a_flow_step_is_converged_relative_to_its_forces_not_its_guess(comm):
    """The step's rtol refers to the largest force imbalance of the run (|R| at Δx = 0,
    `Flow.force_imbalance`), not to |R| at the predictor: a predictor made 100 times too
    large after the first step leaves the scale where the forces put it, and the step is
    still solved to 1e-8 of it."""
    imbalances, guesses = [], []

    def on_step(flow, state):
        imbalances.append(flow.force_imbalance())
        if flow.steps == 1:
            flow.u.x.array[:] *= 100.0
            guesses.append(flow.problem.solver.residual_norm())

    flow, _ = cortex.cortex_ring(
        0.4, comm=comm, dt=0.05, t_end=0.1, fixed_dt_until=0.1, on_step=on_step
    )
    solver = flow.problem.solver
    assert solver.scale == pytest.approx(max(imbalances[:-1]), rel=1e-12)
    assert guesses[0] > 10 * solver.scale
    assert flow.history[-1].residual <= 1e-8 * solver.scale


def _median_kink_degrees(flow):
    """The median over cells of the rms kink angle of their interior edges, in degrees."""
    from fenics_active import compat
    from fenics_active.geometry import edge_angle

    mesh = flow.x.function_space.mesh
    v = ufl.TestFunction(dolfinx.fem.functionspace(mesh, ("DG", 0)))
    dS = ufl.dS(metadata={"quadrature_degree": 4})
    theta = edge_angle(SurfaceGeometry(mesh, flow.x), meshes.reference_normal(mesh))
    kinks = dolfinx.fem.assemble_vector(compat.form(theta**2 * (v("+") + v("-")) * dS))
    length = dolfinx.fem.assemble_vector(compat.form((v("+") + v("-")) * dS))
    n = mesh.topology.index_map(2).size_local
    rms = np.sqrt(kinks.array[:n] / length.array[:n])
    everywhere = np.concatenate(mesh.comm.allgather(rms))
    return float(np.degrees(np.median(everywhere)))


def test_slides_do_not_leave_kinks_behind(comm):
    """Under ALE the kinks' change over a step is measured from the surface before the slide
    (`dynamics`): the slides' small kinks are undone by the next step instead of becoming
    its reference. On the cortex octant (no bending rigidity: nothing else resists a kink)
    the kinks after 10 steps stay near those of the Lagrangian run, which never slides
    (here, coarse: median 0.137° against 0.112°, and 0.244° measured from the slid surface
    as before; on the anchor's 1,246 cells at Δt = 0.02, t = 1: 0.030° against 0.020°, and
    0.35° as before)."""
    from fenics_active.scenes import cortex_octant

    kinks = {}
    for motion in ("ale", "lagrangian"):
        flow, _ = cortex_octant.cortex_octant(comm, mesh_motion=motion, h_scale=2.5, dt=0.05)
        start = _median_kink_degrees(flow)
        for _ in range(10):
            flow.step()
        kinks[motion] = _median_kink_degrees(flow)
    print(f"median kink: start {start:.4f}°, after 10 steps {kinks}")
    assert kinks["ale"] < 1.6 * kinks["lagrangian"]  # measured from the slid surface: 2.19


def _off_unit_sphere(x):
    """max ||x(ξ)| − 1| over a lattice of 45 points in every cell of the P2 map x."""
    P = x.x.array.reshape(-1, 3)[x.function_space.dofmap.list]
    worst = 0.0
    for u in np.linspace(0, 1, 9):
        for v in np.linspace(0, 1 - u, max(2, round(9 * (1 - u)))):
            w = 1 - u - v
            phi = [
                w * (2 * w - 1),
                u * (2 * u - 1),
                v * (2 * v - 1),
                4 * u * v,
                4 * w * v,
                4 * w * u,
            ]
            point = np.einsum("k,ckd->cd", phi, P)
            worst = max(worst, float(np.abs(np.linalg.norm(point, axis=1) - 1).max(initial=0.0)))
    return x.function_space.mesh.comm.allreduce(worst, op=MPI.MAX)


def test_middle_nodes_go_back_to_the_middle_of_their_curved_edges(comm):
    """`TangentialSmoothing.centre_edges`: middle nodes slid along their edges by a tenth of
    the chord (to the sphere arc's point there) come back to chord coordinate ½, each edge
    alike from either cell, and the surface between the nodes comes closer to the sphere (a
    slid middle node bends the P2 edge curve; a centred one is the interpolant's again)."""
    mesh = sphere(radius=1.0, h=0.3, order=2, comm=comm).mesh
    x = dolfinx.fem.Function(meshes.vector_space(mesh, 2))
    x.interpolate(lambda p: p / np.linalg.norm(p, axis=0))
    smoothing = TangentialSmoothing(x)
    centred = _off_unit_sphere(x)
    dm, X = x.function_space.dofmap.list, x.x.array.reshape(-1, 3)
    a, b = X[dm[:, 1]], X[dm[:, 2]]  # edge 0 of each cell: (1, 2), middle node 3
    arc = a + 0.6 * (b - a)
    X[dm[:, 3]] = arc / np.linalg.norm(arc, axis=1)[:, None]
    x.x.scatter_forward()  # an edge slid both ways by its two cells: the owner's value
    slid = _off_unit_sphere(x)
    drift = smoothing.centre_edges()
    assert 0.08 < drift < 0.12
    assert smoothing.centre_edges() < 1e-12  # every edge centred, from either side
    after = _off_unit_sphere(x)
    print("drift", drift, "off the sphere: interpolant", centred, "slid", slid, "after", after)
    assert after < 0.6 * slid  # measured 0.49


def test_middle_nodes_that_drifted_little_stay(comm):
    """Below `ale.CENTRE_ABOVE` (0.05 of the edge) a middle node is left where it is:
    centring changes the surface (an odd mode of 16 δ × the edge's bulge), and done after
    every slide it moved the cortex side by side's furrow off its axisymmetric solution."""
    mesh = sphere(radius=1.0, h=0.3, order=2, comm=comm).mesh
    x = dolfinx.fem.Function(meshes.vector_space(mesh, 2))
    x.interpolate(lambda p: p / np.linalg.norm(p, axis=0))
    smoothing = TangentialSmoothing(x)
    dm, X = x.function_space.dofmap.list, x.x.array.reshape(-1, 3)
    a, b = X[dm[:, 1]], X[dm[:, 2]]
    arc = a + 0.53 * (b - a)
    X[dm[:, 3]] = arc / np.linalg.norm(arc, axis=1)[:, None]
    x.x.scatter_forward()
    slid = x.x.array.copy()
    drift = smoothing.centre_edges()
    assert 0.02 < drift < 0.04
    assert np.array_equal(x.x.array, slid)
    assert smoothing.centre_edges(above=0.0) == pytest.approx(drift)
    assert smoothing.centre_edges(above=0.0) < 1e-12
