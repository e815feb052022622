"""Output for ParaView: XDMF time series written step by step, and CSV/JSON records.

An output folder is created only after the inputs have been checked, and every step is
flushed as it is written, so ParaView can open the series while a run goes on.
"""

from __future__ import annotations

import csv
import json
import pathlib

import dolfinx
import numpy as np
from mpi4py import MPI


class XDMFSeries:
    """An XDMF file holding the mesh once and a set of fields at each written time."""

    def __init__(self, mesh, filename: str | pathlib.Path):
        self.filename = pathlib.Path(filename)
        if mesh.comm.rank == 0:
            self.filename.parent.mkdir(parents=True, exist_ok=True)
        mesh.comm.barrier()
        self._file = dolfinx.io.XDMFFile(mesh.comm, str(self.filename), "w")
        self._file.write_mesh(mesh)

    def write(self, fields, t: float) -> None:
        for f in fields:
            self._file.write_function(f, t)

    def close(self) -> None:
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write_csv(filename, rows: list[dict], comm: MPI.Comm = MPI.COMM_WORLD) -> None:
    """Rows of numbers to CSV, written by rank 0."""
    if comm.rank != 0 or not rows:
        return
    path = pathlib.Path(filename)
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        names = list(dict.fromkeys(k for row in rows for k in row))
        w = csv.DictWriter(f, fieldnames=names, restval="")
        w.writeheader()
        w.writerows(rows)


def write_json(filename, data, comm: MPI.Comm = MPI.COMM_WORLD) -> None:
    """Data to JSON (numpy scalars converted), written by rank 0."""
    if comm.rank != 0:
        return
    path = pathlib.Path(filename)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=1, default=lambda o: np.asarray(o).tolist()) + "\n")
