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


def test_section_of_a_sphere_is_its_great_circle(comm):
    """The cut at x = 0 of the gathered sphere: points at radius 1, length 2π, and the
    displacement from a reference that is the position itself is zero."""
    mesh = sphere(radius=1.0, h=0.5, order=2, comm=comm).mesh
    X = meshes.position(mesh)
    grid = plotting.surface_grid(X, reference=X)
    if comm.rank != 0:
        assert grid is None
        return
    assert np.abs(grid.point_data["displacement"]).max() == 0.0
    segments, values = plotting.section(grid, normal=(1, 0, 0))
    assert values is None and segments.shape[1:] == (2, 3)
    assert np.abs(segments[..., 0]).max() < 1e-12
    assert np.abs(np.linalg.norm(segments, axis=2) - 1.0).max() < 0.02
    length = np.linalg.norm(segments[:, 1] - segments[:, 0], axis=1).sum()
    assert abs(length - 2 * np.pi) < 0.02 * 2 * np.pi


def test_film_puts_frames_above_a_curve(tmp_path):
    """`crop_box` finds the ink of every frame; `film` writes one PNG of frames and curves."""
    frames = []
    for k in range(3):
        image = np.full((200, 300, 3), 255, dtype=np.uint8)
        image[50 + 10 * k : 120, 100:180] = (30 * k, 80, 160)
        Image.fromarray(image).save(tmp_path / f"f{k}.png")
        frames.append((tmp_path / f"f{k}.png", f"frame {k}"))
    images = [np.asarray(Image.open(name), dtype=float) / 255 for name, _ in frames]
    rows, cols = plotting.crop_box(images, margin=0)
    assert (rows.start, rows.stop, cols.start, cols.stop) == (50, 120, 100, 180)
    t = np.linspace(0, 1, 5)
    written = plotting.film(
        frames,
        [(t, 1 - t, "radius")],
        tmp_path / "film.png",
        title="test",
        colorbar=("c", (0, 1), "viridis"),
        markers=[0.0, 0.5, 1.0],
        right=[(t, t**2, "regulator")],
        right_label="regulator",
    )
    image = np.asarray(Image.open(written))
    assert image.shape[0] > 300 and image.std() > 10
