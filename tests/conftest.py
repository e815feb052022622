"""Shared fixtures: meshes built once per session, the same on any number of ranks."""

import numpy as np
import pytest
from mpi4py import MPI

from fenics_active import compat


@pytest.fixture(scope="session")
def comm():
    return MPI.COMM_WORLD


def grid_surface(comm, shape, n=4, degree=1):
    """Triangulated unit square mapped by ``shape(s, t) -> (x, y, z)``, built on rank 0."""
    s, t = np.meshgrid(np.linspace(0, 1, n + 1), np.linspace(0, 1, n + 1), indexing="ij")
    points = np.stack(shape(s.ravel(), t.ravel()), axis=1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = (
        idx[:-1, :-1].ravel(),
        idx[1:, :-1].ravel(),
        idx[1:, 1:].ravel(),
        idx[:-1, 1:].ravel(),
    )
    cells = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)]).astype(np.int64)
    return compat.create_surface_mesh(comm, cells, points), cells, points


def killed_and_restarted(build, folder, targets):
    """A continuation to ``targets`` three times: to the end; "killed" after the second
    target with its checkpoint in ``folder``; restarted from that checkpoint to the end.
    ``build(path)`` gives (problem, continuation) checkpointing at ``path`` (None: none).
    Returns (the uninterrupted problem, the restarted one, the targets whose on_target the
    restart ran)."""
    straight, cont = build(None)
    cont.run(targets)
    _, cont = build(f"{folder}/run")
    cont.run(targets[:2])
    resumed, cont = build(f"{folder}/run")
    seen = []
    cont.run(targets, on_target=lambda s, _: seen.append(s), restart=True)
    return straight, resumed, seen
