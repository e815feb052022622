"""Off-screen PNG snapshots of a surface with pyvista (VTK's OSMesa/EGL back end, no screen).

`snapshot` gathers the current position and a scalar field from every rank to rank 0 and
renders the surface coloured by the field. The window type is set before VTK is imported so
that no X server is looked for.
"""

from __future__ import annotations

import os
import pathlib

import dolfinx
import numpy as np

from fenics_active import compat

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkOSOpenGLRenderWindow")


def _local_grid(position, scalar):
    """Topology (VTK cells, types), current points and values of this rank's owned cells,
    all on the scalar Lagrange space of the position's degree."""
    V = position.function_space
    Q = dolfinx.fem.functionspace(V.mesh, ("Lagrange", V.ufl_element().degree))
    topology, cell_types, _ = dolfinx.plot.vtk_mesh(Q)
    ncells = V.mesh.topology.index_map(2).size_local
    per_cell = topology.size // max(len(cell_types), 1)
    topology = topology[: ncells * per_cell].reshape(ncells, per_cell)
    points = []
    for k in range(3):
        f = dolfinx.fem.Function(Q)
        f.interpolate(position.sub(k))
        points.append(f.x.array.copy())
    values = None
    if scalar is not None:
        f = dolfinx.fem.Function(Q)
        if isinstance(scalar, dolfinx.fem.Function):
            f.interpolate(scalar)
        else:
            f.interpolate(compat.expression(scalar, f))
        values = f.x.array.copy()
    return topology, cell_types[:ncells], np.stack(points, axis=1), values


def snapshot(position, filename, scalar=None, name="", title="", camera=None, clim=None):
    """Render the surface at ``position`` (a vector Lagrange Function of the positions),
    coloured by ``scalar`` (a Function or UFL expression, or None) over the range ``clim``
    (default: the values'; fix it to compare frames); rank 0 writes the PNG."""
    comm = position.function_space.mesh.comm
    parts = comm.gather(_local_grid(position, scalar), root=0)
    if comm.rank != 0:
        return None
    import pyvista as pv

    cells, types, points, values, offset = [], [], [], [], 0
    for topo, ctypes, pts, vals in parts:
        conn = topo.copy()
        conn[:, 1:] += offset
        cells.append(conn.ravel())
        types.append(ctypes)
        points.append(pts)
        if vals is not None:
            values.append(vals)
        offset += pts.shape[0]
    grid = pv.UnstructuredGrid(np.concatenate(cells), np.concatenate(types), np.vstack(points))
    if values:
        grid.point_data[name or "value"] = np.concatenate(values)
    # the ranks' pieces share their interface nodes: merge them, or shading shows seams
    grid = grid.clean(tolerance=1e-12 * max(1.0, float(np.ptp(grid.points))))
    plotter = pv.Plotter(off_screen=True, window_size=(1200, 800))
    if values:
        plotter.add_mesh(
            grid,
            scalars=name or "value",
            cmap="viridis",
            smooth_shading=True,
            scalar_bar_args={"title": name},
            clim=clim,
        )
    else:
        plotter.add_mesh(grid, color="lightsteelblue", smooth_shading=True)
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
