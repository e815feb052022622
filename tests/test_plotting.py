"""Off-screen PNG snapshots: written on rank 0, from the pieces of every rank."""

import numpy as np
from PIL import Image

from fenics_active import meshes, plotting
from geometries import sphere


def test_snapshot_writes_a_png_of_the_surface(comm, tmp_path):
    mesh = sphere(radius=1.0, h=0.5, order=2, comm=comm).mesh
    X = meshes.position(mesh)
    path = comm.bcast(str(tmp_path), root=0)
    written = plotting.snapshot(X, f"{path}/s.png", scalar=X[2], name="z", title="sphere")
    if comm.rank == 0:
        image = np.asarray(Image.open(written))
        assert image.shape[0] > 100 and image.std() > 10  # not blank
    else:
        assert written is None
