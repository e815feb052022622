"""Output for ParaView: XDMF time series written step by step, and CSV/JSON records.

An output folder is created only after the inputs have been checked, and every step is
flushed as it is written, so ParaView can open the series while a run goes on.
"""

from __future__ import annotations

import csv
import json
import os
import pathlib
from typing import TYPE_CHECKING, Protocol

import dolfinx
import numpy as np
from mpi4py import MPI

if TYPE_CHECKING:
    from fenics_active.kinematics import ShellState
    from fenics_active.laws.base import Stresses


class OutputError(OSError):
    """An output location that cannot be written."""


def prepare_folder(filename, comm: MPI.Comm) -> None:
    """Create the folder of ``filename`` (rank 0) and check that it can be written; an
    `OutputError` naming the path on every rank otherwise, before anything is written."""
    folder = pathlib.Path(filename).parent
    error = None
    if comm.rank == 0:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            if not os.access(folder, os.W_OK):
                error = f"output folder {folder} is not writable"
        except OSError as exc:
            error = f"cannot create the output folder {folder}: {exc.strerror or exc}"
    error = comm.bcast(error, root=0)
    if error:
        raise OutputError(error)


def _last_time(filename) -> float:
    """The largest <Time Value="..."> of an XDMF file (-inf if none)."""
    import re

    times = re.findall(r'<Time Value="([^"]+)"', pathlib.Path(filename).read_text())
    return max((float(t) for t in times), default=-np.inf)


class XDMFSeries:
    """An XDMF file holding the mesh once and a set of fields at each written time.

    Each `write` appends in a file opened and closed for that step, so the HDF5 data is
    complete on disk after every step and ParaView can open the series while a run goes on
    (DOLFINx 0.9 flushes HDF5 only on close).
    """

    def __init__(self, mesh, filename: str | pathlib.Path, append: bool = False):
        """``append``: continue the series a killed run left (a restart) instead of
        starting a new one."""
        self.filename = pathlib.Path(filename)
        self.comm = mesh.comm
        self.last = -np.inf  # the series' last time: a restart skips the times it has
        prepare_folder(self.filename, self.comm)
        if append:
            if not self.comm.bcast(self.filename.exists() if self.comm.rank == 0 else None):
                raise OutputError(f"no series {self.filename} to continue (run without restart)")
            self.last = self.comm.bcast(_last_time(self.filename) if self.comm.rank == 0 else None)
            return
        with dolfinx.io.XDMFFile(self.comm, str(self.filename), "w") as f:
            f.write_mesh(mesh)

    def write(self, fields, t: float) -> None:
        """The fields at time t; a time the series already holds is skipped (a run restarted
        from a checkpoint older than its last output: HDF5 refuses to write it twice)."""
        if t <= self.last + 1e-12 * max(1.0, abs(t)):
            return
        self.last = t
        with dolfinx.io.XDMFFile(self.comm, str(self.filename), "a") as f:
            for field in fields:
                f.write_function(field, t)

    def close(self) -> None:
        """Nothing is held open between steps; kept for use as a context manager."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class Shell(Protocol):
    """What `ShellOutput` reads of a quasi-static problem (`problem.ShellProblem`,
    `hhj_shell.HHJShell`)."""

    mesh: dolfinx.mesh.Mesh
    state: ShellState  # its ``cur`` geometry: the mean curvature

    @property
    def u(self) -> dolfinx.fem.Function: ...  # the displacement, a Lagrange Function

    @property
    def output_stresses(self) -> Stresses: ...  # every law's t̄^{ij}, m̄^i_j, cell basis

    @property
    def measures(self): ...  # its ``dx``: the rule of the problem's forms


class ShellOutput:
    """XDMF time series of a quasi-static shell (`Shell`: `problem.ShellProblem` or
    `hhj_shell.HHJShell`): displacement, mean curvature and the Cartesian tensors of t̄
    (e_i t̄^{ij} e_j) and m̄ (e_i m̄^i_j e^j), plus Δμ when given.

    Fields live in the Lagrange space of the mesh's geometric degree (what XDMF stores):
    the displacement is interpolated, the cell-wise quantities are L2-projected.
    """

    def __init__(self, problem: Shell, filename, delta_mu=None, append=False):
        from fenics_active import fields as fl

        mesh, cur = problem.mesh, problem.state.cur
        self.problem, self.delta_mu = problem, delta_mu
        self.vector = fl.output_space(mesh, (3,))
        self.scalar = fl.output_space(mesh)
        self.tensor = fl.output_space(mesh, (3, 3))
        st = problem.output_stresses
        self.expressions = {"mean_curvature": (cur.mean_curvature, self.scalar)}
        if st.tension is not None:
            self.expressions["tension"] = (cur.e * st.tension * cur.e.T, self.tensor)
        if st.moment is not None:
            self.expressions["moment"] = (cur.e * st.moment * cur.dual_basis().T, self.tensor)
        if delta_mu is not None:
            self.expressions["delta_mu"] = (delta_mu, self.scalar)
        dx = problem.measures.dx  # the problem's rule (see `FlowOutput`)
        self.projectors = [
            fl.Projector(e, V, name, dx) for name, (e, V) in self.expressions.items()
        ]
        self.u_out = dolfinx.fem.Function(self.vector, name="displacement")
        self.series = XDMFSeries(mesh, filename, append)

    def write(self, t: float) -> None:
        self.u_out.interpolate(self.problem.u)
        self.series.write([self.u_out] + [project() for project in self.projectors], t)


def write_csv(filename, rows: list[dict], comm: MPI.Comm = MPI.COMM_WORLD) -> None:
    """Rows of numbers to CSV, written by rank 0 (to a ``.part`` file, then renamed)."""
    if comm.rank != 0 or not rows:
        return
    path = pathlib.Path(filename)
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(path.name + ".part")
    with part.open("w", newline="") as f:
        names = list(dict.fromkeys(k for row in rows for k in row))
        w = csv.DictWriter(f, fieldnames=names, restval="")
        w.writeheader()
        w.writerows(rows)
    os.replace(part, path)  # never a half-written file under the final name


def read_csv(filename, comm: MPI.Comm = MPI.COMM_WORLD) -> list[dict]:
    """The rows `write_csv` wrote, numbers as floats, on every rank ([] if no file)."""
    rows = None
    if comm.rank == 0:
        path = pathlib.Path(filename)
        rows = []
        if path.exists():
            with path.open(newline="") as f:
                rows = [
                    {k: float(v) for k, v in row.items() if v != ""} for row in csv.DictReader(f)
                ]
    return comm.bcast(rows, root=0)


def write_json(filename, data, comm: MPI.Comm = MPI.COMM_WORLD) -> None:
    """Data to JSON (numpy scalars converted), written by rank 0."""
    if comm.rank != 0:
        return
    path = pathlib.Path(filename)
    path.parent.mkdir(parents=True, exist_ok=True)
    part = path.with_name(path.name + ".part")
    part.write_text(json.dumps(data, indent=1, default=lambda o: np.asarray(o).tolist()) + "\n")
    os.replace(part, path)


def read_json(filename, comm: MPI.Comm = MPI.COMM_WORLD):
    """What `write_json` wrote, on every rank (None if no file)."""
    data = None
    if comm.rank == 0 and pathlib.Path(filename).exists():
        data = json.loads(pathlib.Path(filename).read_text())
    return comm.bcast(data, root=0)


class FlowOutput:
    """XDMF time series of a `dynamics.Flow`: the displacement x - X of the mesh (for
    ParaView's Warp By Vector), the velocity Δx/Δt, the mean curvature, the entropy production
    density Tπ (`entropy.production`) and any extra scalar UFL expressions in ``extra``;
    ``append`` continues the series of a killed run (`XDMFSeries`)."""

    def __init__(self, flow, filename, extra=None, append=False):
        from fenics_active import entropy
        from fenics_active import fields as fl

        mesh, state = flow.problem.mesh, flow.problem.state
        self.flow = flow
        self.vector = fl.output_space(mesh, (3,))
        self.scalar = fl.output_space(mesh)
        production = entropy.production(state, flow.laws)
        self.expressions = {"mean_curvature": state.ref.mean_curvature}
        if production:
            self.expressions["entropy_production"] = sum(production.values())
        self.expressions.update(extra or {})
        # with the problem's quadrature rule: UFL's estimate for the entropy production of a
        # viscous law with thickness-dependent coefficients is degree 146, whose projection
        # took 2.3 s per write on 1,246 cells (4.5 ms with the problem's degree 4)
        dx = flow.problem.measures.dx
        self.projectors = [fl.Projector(e, self.scalar, n, dx) for n, e in self.expressions.items()]
        self.displacement = dolfinx.fem.Function(self.vector, name="displacement")
        self.velocity = dolfinx.fem.Function(self.vector, name="velocity")
        self._start = dolfinx.fem.Function(self.vector)
        self._start.interpolate(lambda p: p)
        self.series = XDMFSeries(mesh, filename, append=append)

    def write(self, t: float) -> None:
        self.displacement.interpolate(self.flow.x)
        self.displacement.x.array[:] -= self._start.x.array
        self.velocity.interpolate(self.flow.u)
        self.velocity.x.array[:] /= float(self.flow.dt.value)
        out = [self.displacement, self.velocity]
        self.series.write(out + [project() for project in self.projectors], t)


def resume(
    flow, out, name: str, restart: bool, extra=None, needs=(), comm: MPI.Comm = MPI.COMM_WORLD
):
    """(output, rows) of a flow run writing ``name``.xdmf (`FlowOutput`) and ``name``.csv
    in ``out``. A new run starts both afresh. With ``restart`` the flow goes back to its last
    checkpoint (``out``/checkpoint), the series goes on after the times it holds, and the
    rows are those up to the checkpoint's time: a killed run wrote rows after it, which the
    restarted run writes again. Before anything is read or written, a restart checks that
    these files and ``needs`` (the caller's own, e.g. its frames) are all in ``out``, and
    otherwise stops with `FileNotFoundError` naming the missing ones."""
    out = pathlib.Path(out)
    if restart:
        _check_restart_files(out, (f"{name}.xdmf", f"{name}.csv", "checkpoint.npz", *needs), comm)
    output = FlowOutput(flow, out / f"{name}.xdmf", extra=extra, append=restart)
    if not restart:
        return output, []
    flow.restart(out / "checkpoint")
    rows = read_csv(out / f"{name}.csv", comm)
    return output, [row for row in rows if row["time"] <= flow.time + 1e-9]


def _check_restart_files(out: pathlib.Path, names, comm: MPI.Comm) -> None:
    """FileNotFoundError naming the files of ``names`` missing in ``out`` (rank 0 looks)."""
    missing = [n for n in names if not (out / n).exists()] if comm.rank == 0 else None
    missing = comm.bcast(missing, root=0)
    if missing:
        raise FileNotFoundError(
            f"cannot restart from {out}: {', '.join(missing)} missing (a run that never "
            "reached its first checkpoint, another output folder, or one written by an "
            "earlier version of the script); run without --restart to start afresh"
        )
