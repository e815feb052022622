"""XDMF output is complete on disk after every step (ParaView can read it during a run)."""

import pathlib

import h5py
import numpy as np
import pytest
from conftest import killed_and_restarted
from mpi4py import MPI

from fenics_active import io, solvers
from fenics_active.boundary import Clamped
from fenics_active.laws import ActiveSurface, HookeanShell
from fenics_active.problem import ShellProblem
from geometries import flat


def test_shell_output_is_readable_after_each_step(comm, tmp_path_factory):
    folder = comm.bcast(str(tmp_path_factory.mktemp("xdmf")) if comm.rank == 0 else None)
    surface = flat.rectangle(4.0, 1.0, 8, 2, comm=comm)
    active = ActiveSurface(0.0, zeta_c=1.0)
    laws = [HookeanShell.koiter(1e3, 0.3, 0.1), active]
    problem = ShellProblem(surface, laws, [Clamped(flat.LEFT)], degree=2, membrane="plain")
    out = io.ShellOutput(problem, f"{folder}/strip.xdmf")
    dmu = 0.5 * 1e3 * 0.1**3 / (12 * (1 - 0.09))  # half a radian of fold per unit length
    cont = problem.continuation(
        set_parameter=lambda s: active.set(s * dmu),
        control=solvers.StepControl(initial=0.5, maximum=0.5),
    )
    steps = []

    def write(s, _):
        out.write(s)
        steps.append(s)
        comm.barrier()
        if comm.rank == 0:  # readable while the "run" goes on
            with h5py.File(f"{folder}/strip.h5", "r") as h5:
                assert len(h5["Function/displacement"]) == len(steps)
                assert set(h5["Function"]) >= {
                    "displacement",
                    "mean_curvature",
                    "tension",
                    "moment",
                }
                last = h5["Function/displacement"][sorted(h5["Function/displacement"])[-1]][()]
                assert np.abs(last).max() > 0.1  # the strip has curled
        comm.barrier()

    cont.run([0.5, 1.0], on_target=write)
    assert steps == [0.5, 1.0]


def test_a_continuation_restarts_from_its_checkpoint(comm, tmp_path_factory):
    """A quasi-static continuation writes its state at every target; one killed after the
    second target and restarted from that checkpoint skips what was done (on_target runs
    only for the rest) and ends where the uninterrupted run ends (1e-12)."""
    folder = comm.bcast(str(tmp_path_factory.mktemp("ckpt")) if comm.rank == 0 else None)
    dmu = 0.5 * 1e3 * 0.1**3 / (12 * (1 - 0.09))
    targets = [0.25, 0.5, 0.75, 1.0]

    def strip(path):
        surface = flat.rectangle(4.0, 1.0, 8, 2, comm=comm)
        active = ActiveSurface(0.0, zeta_c=1.0)
        laws = [HookeanShell.koiter(1e3, 0.3, 0.1), active]
        problem = ShellProblem(surface, laws, [Clamped(flat.LEFT)], degree=2, membrane="plain")
        control = solvers.StepControl(initial=0.2, maximum=0.2)
        set_dmu = lambda s: active.set(s * dmu)  # noqa: E731
        return problem, problem.continuation(set_dmu, control, checkpoint=path)

    straight, resumed, seen = killed_and_restarted(strip, folder, targets)
    assert seen == targets[2:]
    difference = np.abs(resumed.u.x.array - straight.u.x.array).max()
    assert comm.allreduce(difference, op=MPI.MAX) <= 1e-12 * np.abs(straight.u.x.array).max()


def test_a_restarted_series_continues_the_killed_one(comm, tmp_path_factory):
    """`append=True` adds to the series a killed run left (the demos' ``--restart``), keeps
    what it holds, and refuses a series that is not there; `read_csv` gives back the rows."""
    folder = comm.bcast(str(tmp_path_factory.mktemp("append")) if comm.rank == 0 else None)
    surface = flat.rectangle(4.0, 1.0, 4, 1, comm=comm)
    laws = [HookeanShell.koiter(1e3, 0.3, 0.1), ActiveSurface(0.0, zeta_c=1.0)]  # as above
    problem = ShellProblem(surface, laws, [Clamped(flat.LEFT)], degree=2, membrane="plain")
    io.ShellOutput(problem, f"{folder}/s.xdmf").write(0.0)
    io.ShellOutput(problem, f"{folder}/s.xdmf", append=True).write(1.0)
    comm.barrier()
    if comm.rank == 0:
        with h5py.File(f"{folder}/s.h5", "r") as h5:
            assert len(h5["Function/displacement"]) == 2
    with pytest.raises(io.OutputError, match="no series"):
        io.ShellOutput(problem, f"{folder}/missing.xdmf", append=True)
    io.write_csv(f"{folder}/r.csv", [{"a": 0.5, "b": 2.0}, {"a": 1.0}], comm)
    comm.barrier()
    assert io.read_csv(f"{folder}/r.csv", comm) == [{"a": 0.5, "b": 2.0}, {"a": 1.0}]
    assert io.read_csv(f"{folder}/none.csv", comm) == []


def test_a_restart_without_its_files_is_refused_before_anything_is_written(comm, tmp_path_factory):
    """`io.resume` with ``restart`` names every file a restart needs that ``out`` lacks (the
    series, the rows, the checkpoint, the caller's own, e.g. a demo's frames.json from a
    version that did not write it) and touches nothing: the flow is not even looked at."""
    folder = comm.bcast(str(tmp_path_factory.mktemp("resume")) if comm.rank == 0 else None)
    io.write_csv(f"{folder}/run.csv", [{"time": 0.0}], comm)
    comm.barrier()
    missing = r"run\.xdmf, checkpoint\.npz, frames\.json missing"
    with pytest.raises(FileNotFoundError, match=missing):
        io.resume(None, folder, "run", True, needs=("frames.json",))
    comm.barrier()
    assert sorted(p.name for p in pathlib.Path(folder).iterdir()) == ["run.csv"]
