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
