"""The cortex ring (`demos/cortex_cytokinesis.py`, case `cortex-ring`): a viscous active
spherical shell with a uniform cortical tension and an equatorial ring of extra active
tension constricts at conserved volume; `cortex_ring` builds it and runs it to its target.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from mpi4py import MPI

from fenics_active.boundary import Pinned
from fenics_active.dynamics import Flow
from fenics_active.laws import ActiveSurface, Helfrich, ViscousSurface

# cortex-ring: a viscous active spherical shell (radius R0) with a uniform cortical tension
# and an equatorial ring of extra active tension, at conserved volume, constricts. Laws:
# ViscousSurface (η, η_b, η_c), Helfrich (κ, a small bending rigidity) and ActiveSurface
# (ζ Δμ with Δμ = 1 + ring(z), fixed in space: frame "current"). Six pinned components on
# the equator remove the rigid motions and keep the furrow in the plane z = 0.
CORTEX = dict(
    R0=1.0, eta=1.0, eta_b=1.0, eta_c=0.01, kappa=0.01, ring=4.0, width=0.15, edge=0.05, target=0.3
)


class CortexState(NamedTuple):
    time: float
    furrow_radius: float  # min ρ of the nodes with |z| < R0/10
    volume_change: float  # V/V0 − 1
    equator_radius: float  # ρ of the node at (R0, 0, 0), held in the plane z = 0
    pressure: float  # the volume constraint's multiplier


def cortex_ring(
    h,
    mesh_motion="ale",
    comm=None,
    dt=0.05,
    t_end=20.0,
    log=None,
    on_step=None,
    max_dt=0.2,
    fixed_dt_until=0.0,
    options=None,
):
    """Run until the furrow radius is below CORTEX["target"] R0 or t_end, with time steps
    of ``dt`` up to ``fixed_dt_until`` and then growing up to ``max_dt`` (``options`` to the
    flow's solver); returns (flow, [`CortexState`, one per step and the start])."""
    from fenics_active import compat
    from fenics_active.constraints import EnclosedVolume
    from fenics_active.patterns import Activity, Ring
    from geometries import closed

    p = CORTEX
    R0 = p["R0"]
    comm = comm or MPI.COMM_WORLD
    surface = closed.sphere(R0, h=h, order=2, comm=comm)
    ring = Ring((0, 0, 1), p["width"], edge=p["edge"])
    activity = Activity(lambda X: 1.0 + p["ring"] * ring(X), amplitude=1.0, frame="current")
    laws = [
        ViscousSurface(eta=p["eta"], eta_b=p["eta_b"], eta_c=p["eta_c"]),
        Helfrich(kappa=p["kappa"]),
        ActiveSurface(activity, zeta=1.0),
    ]
    pins = [Pinned((R0, 0, 0), (1, 2)), Pinned((-R0, 0, 0), (1, 2)), Pinned((0, R0, 0), (0, 2))]
    volume = EnclosedVolume()
    flow = Flow(
        surface,
        laws,
        dt,
        boundary=pins,
        constraints=[volume],
        max_dt=dt if fixed_dt_until > 0 else max_dt,
        mesh_motion=mesh_motion,
        options=options,
    )
    history = []
    x = flow.x.x.array.reshape(-1, 3)
    owned = flow.x.function_space.dofmap.index_map.size_local
    equator = np.flatnonzero(np.linalg.norm(x[:owned] - (R0, 0.0, 0.0), axis=1) < 1e-10 * R0)

    def radii():
        x = flow.x.x.array.reshape(-1, 3)
        near = np.abs(x[:, 2]) < 0.1 * R0
        rho = np.sqrt(x[near, 0] ** 2 + x[near, 1] ** 2)
        furrow = comm.allreduce(float(rho.min()) if rho.size else np.inf, op=MPI.MIN)
        mine = [float(np.hypot(*x[i, :2])) for i in equator]
        found = comm.allgather(mine)
        return furrow, next((r[0] for r in found if r), np.nan)

    value = compat.form(volume.value)

    def measure(flow):
        saved = flow.u.x.array.copy()
        flow.u.x.array[:] = 0.0
        vol = comm.allreduce(compat.assemble_scalar(value), op=MPI.SUM)
        flow.u.x.array[:] = saved
        furrow, equator_radius = radii()
        pressure = flow.problem.constraints[0].pressure
        history.append(
            CortexState(flow.time, furrow, vol / volume.target - 1, equator_radius, pressure)
        )
        if on_step is not None:
            on_step(flow, history[-1])

    measure(flow)
    while flow.time < t_end and history[-1].furrow_radius > p["target"] * R0:
        record = flow.step(log)
        if flow.time >= fixed_dt_until - 1e-9 * dt:
            flow.max_dt = max_dt
        measure(flow)
        if log:
            log(record.line() + f", furrow radius {history[-1].furrow_radius:.4f}")
    return flow, history
