"""Off-screen pictures of a surface: pyvista (VTK's OSMesa/EGL back end, no screen) for the
3D views, matplotlib (Agg) for cross-sections, curves and composite figures.

`surface_grid` gathers the current position and a scalar field from every rank to rank 0 as
one pyvista grid; `render` draws it to a PNG and `snapshot` does both. `section` cuts the
gathered surface with a plane, `plot_section` draws the cut, and `film` puts a few frames
side by side above curves against time. Everything that draws runs on rank 0 only; the
window type is set before VTK is imported so that no X server is looked for.
"""

from __future__ import annotations

import itertools
import os
import pathlib

import dolfinx
import numpy as np

from fenics_active import compat

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")
AMBIENT = 0.3  # light in the shadows, so that colours stay readable on the far side


def _local_grid(position, scalar, reference=None):
    """Topology (VTK cells, types), current points, values and reference points of this
    rank's owned cells, all on the scalar Lagrange space of the position's degree."""
    V = position.function_space
    Q = dolfinx.fem.functionspace(V.mesh, ("Lagrange", V.ufl_element().degree))
    topology, cell_types, _ = dolfinx.plot.vtk_mesh(Q)
    ncells = V.mesh.topology.index_map(2).size_local
    per_cell = topology.size // max(len(cell_types), 1)
    topology = topology[: ncells * per_cell].reshape(ncells, per_cell)

    def components(vector):
        points = []
        for k in range(3):
            f = dolfinx.fem.Function(Q)
            f.interpolate(vector.sub(k))
            points.append(f.x.array.copy())
        return np.stack(points, axis=1)

    values = None
    if scalar is not None:
        f = dolfinx.fem.Function(Q)
        if isinstance(scalar, dolfinx.fem.Function):
            f.interpolate(scalar)
        else:
            f.interpolate(compat.expression(scalar, f))
        values = f.x.array.copy()
    ref = components(reference) if reference is not None else None
    return topology, cell_types[:ncells], components(position), values, ref


def surface_grid(position, scalar=None, name="value", reference=None):
    """The whole surface at ``position`` (a vector Lagrange Function of the positions) as one
    pyvista UnstructuredGrid on rank 0, None on the others: the ranks' pieces gathered and
    their shared nodes merged. ``scalar`` (a Function or UFL expression) becomes the point
    data ``name``; with ``reference`` (a Function of the reference positions) the point data
    "displacement" holds position - reference. Collective: every rank must call it."""
    comm = position.function_space.mesh.comm
    parts = comm.gather(_local_grid(position, scalar, reference), root=0)
    if comm.rank != 0:
        return None
    import pyvista as pv

    cells, types, points, values, refs, offset = [], [], [], [], [], 0
    for topo, ctypes, pts, vals, ref in parts:
        conn = topo.copy()
        conn[:, 1:] += offset
        cells.append(conn.ravel())
        types.append(ctypes)
        points.append(pts)
        if vals is not None:
            values.append(vals)
        if ref is not None:
            refs.append(ref)
        offset += pts.shape[0]
    points = np.vstack(points)
    grid = pv.UnstructuredGrid(np.concatenate(cells), np.concatenate(types), points)
    if values:
        grid.point_data[name] = np.concatenate(values)
    if refs:
        grid.point_data["displacement"] = points - np.vstack(refs)
    # the ranks' pieces share their interface nodes: merge them, or shading shows seams
    return grid.clean(tolerance=1e-12 * max(1.0, float(np.ptp(grid.points))))


def render(
    grid,
    filename,
    name="",
    title="",
    camera=None,
    clim=None,
    cmap="viridis",
    scalar_bar=True,
    window_size=(1200, 800),
):
    """Draw ``grid`` (from `surface_grid`; rank 0) to the PNG ``filename``, coloured by its
    point data ``name`` if it has it (over ``clim``, default the values' range; fix it to
    compare frames) and seen from ``camera`` (a pyvista camera position; default
    isometric). ``scalar_bar=False`` leaves the colour bar to the caller (see `film`)."""
    import pyvista as pv

    plotter = pv.Plotter(off_screen=True, window_size=window_size)
    if name and name in grid.point_data:
        plotter.add_mesh(
            grid,
            scalars=name,
            cmap=cmap,
            smooth_shading=True,
            ambient=AMBIENT,
            scalar_bar_args={"title": name},
            show_scalar_bar=scalar_bar,
            clim=clim,
        )
    else:
        plotter.add_mesh(grid, color="lightsteelblue", smooth_shading=True, ambient=AMBIENT)
    if title:
        plotter.add_text(title, font_size=12)
    if camera:
        plotter.camera_position = camera
    else:
        plotter.view_isometric()
    filename = pathlib.Path(filename)
    filename.parent.mkdir(parents=True, exist_ok=True)
    plotter.screenshot(str(filename))
    plotter.close()
    return filename


def snapshot(position, filename, scalar=None, name="", title="", camera=None, clim=None, **kw):
    """Render the surface at ``position`` (a vector Lagrange Function of the positions),
    coloured by ``scalar`` (a Function or UFL expression, or None) over the range ``clim``
    (default: the values'; fix it to compare frames); rank 0 writes the PNG and returns its
    path, the other ranks None. Further keywords go to `render`."""
    grid = surface_grid(position, scalar, name or "value")
    if grid is None:
        return None
    return render(grid, filename, name or "value", title, camera, clim, **kw)


def flat_surface(grid, subdivision=3):
    """``grid``'s curved cells cut into flat triangles (``subdivision`` times per edge) as
    pyvista PolyData: what VTK's cutting and clipping filters follow faithfully."""
    return grid.extract_surface(nonlinear_subdivision=subdivision, algorithm="dataset_surface")


def section(grid, normal=(1.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0), name=None):
    """The cut of the surface ``grid`` by the plane through ``origin`` with ``normal``:
    segments (n, 2, 3) and, with ``name``, that point data at the segments' midpoints (n,)
    (else None). Curved cells are subdivided first, so the cut follows them."""
    cut = flat_surface(grid).slice(normal=normal, origin=origin)
    lines, pairs, k = np.asarray(cut.lines), [], 0
    while k < lines.size:  # VTK's lines: [n, i0 .. i(n-1), n, ...], polylines into pairs
        n = lines[k]
        ids = lines[k + 1 : k + 1 + n]
        pairs.extend(itertools.pairwise(ids))
        k += n + 1
    pairs = np.asarray(pairs, dtype=int).reshape(-1, 2)
    segments = np.asarray(cut.points)[pairs]
    values = None
    if name is not None:
        values = np.asarray(cut.point_data[name])[pairs].mean(axis=1)
    return segments, values


def plot_section(ax, segments, axes=(1, 2), **style):
    """Draw ``segments`` (from `section`) on the matplotlib ``ax`` in the plane of the
    coordinates ``axes`` (default y, z), equal aspect; ``style`` goes to LineCollection
    (color, linewidth, label, ...). Returns the collection."""
    from matplotlib.collections import LineCollection

    lines = LineCollection(segments[:, :, list(axes)], **style)
    ax.add_collection(lines)
    ax.set_aspect("equal")
    ax.autoscale_view()
    return lines


def crop_box(images, margin=10):
    """The (rows, columns) slices that hold every non-white pixel of all ``images`` (arrays
    as matplotlib reads PNGs), plus ``margin`` pixels: ``image[box]`` cuts the white away
    and keeps frames rendered from one camera at one scale."""
    ink = np.zeros(images[0].shape[:2], dtype=bool)
    for image in images:
        ink |= image[..., :3].min(axis=2) < 0.97
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if rows.size == 0:
        return slice(None), slice(None)
    r0, c0 = max(rows[0] - margin, 0), max(cols[0] - margin, 0)
    return (slice(r0, rows[-1] + margin + 1), slice(c0, cols[-1] + margin + 1))


def film(
    frames,
    curves,
    filename,
    title="",
    xlabel="time",
    ylabel="",
    colorbar=None,
    markers=None,
    right=None,
    right_label="",
):
    """A composite PNG (rank 0): the frames ``[(png, label), ...]`` side by side, all cut
    to the same box (so their scale is the same if their cameras are), above one plot of
    ``curves`` ``[(x, y, label), ...]`` against ``xlabel`` (a fourth item: keywords of
    ``plot``). ``colorbar`` = (name, clim, cmap) adds one colour bar for all frames (render
    them with ``scalar_bar=False``); ``markers`` (the frames' times) marks them on the plot;
    ``right`` (curves like ``curves``) go on a second axis on the right, labelled
    ``right_label``. Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    import matplotlib.pyplot as plt

    images = [mpimg.imread(str(name)) for name, _ in frames]
    box = crop_box(images)
    n = len(frames)
    fig = plt.figure(figsize=(max(3.2 * n, 8.0), 7.5))
    grid = fig.add_gridspec(2, n + 1, width_ratios=[1] * n + [0.06], height_ratios=[1.1, 1])
    for k, (image, (_, label)) in enumerate(zip(images, frames, strict=True)):
        ax = fig.add_subplot(grid[0, k])
        ax.imshow(image[box])
        ax.set_title(f"({k + 1}) {label}", fontsize=10)
        ax.axis("off")
    if colorbar is not None:
        cname, clim, cmap = colorbar
        mappable = matplotlib.cm.ScalarMappable(matplotlib.colors.Normalize(*clim), cmap)
        fig.colorbar(mappable, cax=fig.add_subplot(grid[0, n]), label=cname)
    ax = fig.add_subplot(grid[1, :n])
    for x, y, label, *style in curves:
        ax.plot(x, y, label=label, **(style[0] if style else {}))
    handles = ax.get_legend_handles_labels()
    if right:
        twin = ax.twinx()
        for x, y, label in right:
            twin.plot(x, y, ":", color="tab:green", label=label)
        twin.set_ylabel(right_label)
        more = twin.get_legend_handles_labels()
        handles = (handles[0] + more[0], handles[1] + more[1])
    for k, t in enumerate(markers or []):
        ax.axvline(t, color="0.6", lw=0.8, ls="--")
        ax.annotate(
            f"({k + 1})",
            (t, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(2, -12),
            textcoords="offset points",
            fontsize=9,
            color="0.4",
        )
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if right:  # below the plot: on it, the second axis would draw over the legend
        twin.legend(
            *handles,
            fontsize=9,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.16),
            ncols=len(handles[0]),
        )
    else:
        ax.legend(*handles, fontsize=9)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    filename = pathlib.Path(filename)
    fig.savefig(filename, dpi=90)
    plt.close(fig)
    return filename
