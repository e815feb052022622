"""Every DOLFINx-version-specific call of fenics_active, in one place.

fenics_active targets DOLFINx 0.9.0 (basix 0.9.0, FFCx 0.9.0, UFL 2024.2.0). When a later
DOLFINx changes an API used here (gmshio's return value, the SNES helpers, ...), the change
belongs in this module and nowhere else.
"""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile

import dolfinx
import dolfinx.fem.petsc
import dolfinx.io.gmshio
import ufl
from mpi4py import MPI

SUPPORTED = ("0.9",)

_major_minor = ".".join(dolfinx.__version__.split(".")[:2])
if _major_minor not in SUPPORTED:
    raise ImportError(
        f"fenics_active needs DOLFINx {' or '.join(SUPPORTED)}.x, found {dolfinx.__version__} "
        f"at {dolfinx.__file__}. Run `make test` (or scripts/setup.sh) to set up DOLFINx 0.9.0."
    )

DOLFINX_VERSION = dolfinx.__version__


def model_to_mesh(model, comm: MPI.Comm, rank: int, gdim: int = 3):
    """Mesh, cell tags and facet tags from a gmsh model held on ``rank``.

    The mesh is ghosted by shared facets: the edge terms of the bending work are interior
    facet integrals, which DOLFINx can only assemble across ranks on such a mesh.
    """
    partitioner = dolfinx.mesh.create_cell_partitioner(dolfinx.mesh.GhostMode.shared_facet)
    mesh, cell_tags, facet_tags = dolfinx.io.gmshio.model_to_mesh(
        model, comm, rank, gdim=gdim, partitioner=partitioner
    )
    return mesh, cell_tags, facet_tags


def petsc_vec(u: dolfinx.fem.Function):
    """The PETSc vector that shares memory with a Function's dofs."""
    return u.x.petsc_vec


def create_matrix(form):
    return dolfinx.fem.petsc.create_matrix(form)


def create_vector(form):
    return dolfinx.fem.petsc.create_vector(form)


def assemble_vector(b, form):
    dolfinx.fem.petsc.assemble_vector(b, form)


def assemble_matrix_once(ufl_form, bcs=()):
    """Compile and assemble a bilinear form into a new PETSc matrix."""
    A = dolfinx.fem.petsc.assemble_matrix(form(ufl_form), bcs=list(bcs))
    A.assemble()
    return A


def assemble_scalar(form) -> float:
    """The rank-local part of a scalar form (sum it over ranks)."""
    return dolfinx.fem.assemble_scalar(form)


def assemble_matrix(A, form, bcs):
    dolfinx.fem.petsc.assemble_matrix(A, form, bcs=bcs)


def apply_lifting(b, forms, bcs, x0, alpha):
    dolfinx.fem.petsc.apply_lifting(b, forms, bcs=bcs, x0=x0, alpha=alpha)


def set_bc(b, bcs, x0, alpha):
    dolfinx.fem.petsc.set_bc(b, bcs, x0, alpha)


def cell_sizes(mesh, cells):
    """Diameters of the given cells (longest distance between their vertices)."""
    return dolfinx.cpp.mesh.h(mesh._cpp_object, mesh.topology.dim, cells)


def create_surface_mesh(comm: MPI.Comm, cells, points, degree: int = 1):
    """A triangle mesh in 3D from vertex arrays given on rank 0 (empty on other ranks)."""
    import basix.ufl
    import numpy as np

    element = basix.ufl.element("Lagrange", "triangle", degree, shape=(3,))
    partitioner = dolfinx.mesh.create_cell_partitioner(dolfinx.mesh.GhostMode.shared_facet)
    if comm.rank != 0:
        cells = np.empty((0, cells.shape[1]), dtype=np.int64)
        points = np.empty((0, 3))
    return dolfinx.mesh.create_mesh(comm, cells, points, ufl.Mesh(element), partitioner=partitioner)


# Shell residuals and Jacobians are long straight-line C kernels. gcc -O2 spends minutes on
# them, -O1 a third of that for kernels within a few percent as fast; at -O1 two RTL passes,
# the instruction combiner and dead-store elimination, take three quarters of gcc's time on
# the edge kernels and buy nothing measurable at run time (benchmarks/cost.py --cflags, its
# CSV keeps the comparison), so they are switched off where the compiler is gcc.
_GCC_FLAGS = "-O1 -g0 -fdisable-rtl-combine -fno-dse"


def _default_cflags() -> str:
    """The JIT's compiler flags: ``FENICS_ACTIVE_CFLAGS`` if set, else ``_GCC_FLAGS`` when
    the C compiler Python builds extensions with is gcc, else ``-O1 -g0``."""
    import sysconfig

    if "FENICS_ACTIVE_CFLAGS" in os.environ:
        return os.environ["FENICS_ACTIVE_CFLAGS"]
    cc = os.environ.get("CC") or sysconfig.get_config_var("CC") or ""
    compiler = os.path.basename(cc.split()[0]) if cc.split() else ""
    return _GCC_FLAGS if "gcc" in compiler else "-O1 -g0"


JIT_OPTIONS = {
    "cffi_extra_compile_args": _default_cflags().split(),
    # a process that finds another compiling the same form waits for it (DOLFINx's default,
    # 10 s, is shorter than one shell kernel takes to compile)
    "timeout": 1800,
}


def clear_orphaned_compilations(max_age_s: float = JIT_OPTIONS["timeout"]) -> list:
    """Remove the C files of compilations that a killed process left unfinished.

    FFCx claims a form by creating its ``.c`` file and marks it done with ``.c.cached``; a
    process killed in between leaves the claim, and every later process that needs the same
    form waits the whole JIT timeout for it and then fails (seen here: a test run idle for
    30 minutes behind a benchmark killed mid-compile). A claim older than the timeout
    cannot belong to a compilation that is still allowed to finish, so it is removed.
    Runs once on rank 0 at import. Returns the removed paths.
    """
    import time

    cache = dolfinx.jit.get_options()["cache_dir"]
    removed = []
    if MPI.COMM_WORLD.rank != 0 or not os.path.isdir(cache):
        return removed
    now = time.time()
    for name in os.listdir(cache):
        path = os.path.join(cache, name)
        if not name.endswith(".c") or os.path.exists(path + ".cached"):
            continue
        try:
            if now - os.path.getmtime(path) > max_age_s:
                for stale in (path, path[:-2] + ".o"):
                    if os.path.exists(stale):
                        os.remove(stale)
                removed.append(path)
        except FileNotFoundError:  # another process finished or removed it meanwhile
            continue
    return removed


clear_orphaned_compilations()


_PASS_NOTE = b"cc1: note: disable pass rtl-combine"


@contextlib.contextmanager
def _without_pass_note():
    """gcc announces ``-fdisable-rtl-combine`` with one note per compilation on stderr
    ("disable pass rtl-combine for functions in the range of ..."): the same line for every
    form, and nothing a user can act on. Drop that line; replay everything else written to
    stderr meanwhile (compiler errors, DOLFINx's messages) once the compilation is over."""
    if "-fdisable-rtl-combine" not in JIT_OPTIONS["cffi_extra_compile_args"]:
        yield
        return
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as captured:
        os.dup2(captured.fileno(), 2)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            captured.seek(0)
            kept = [line for line in captured.readlines() if not line.startswith(_PASS_NOTE)]
            if kept:
                os.write(2, b"".join(kept))


def expression_at(expr, points) -> dolfinx.fem.Expression:
    """A compiled UFL expression at the reference ``points``, with the project's options."""
    with _without_pass_note():
        return dolfinx.fem.Expression(expr, points, jit_options=JIT_OPTIONS)


def expression(expr, target: dolfinx.fem.Function):
    """A compiled UFL expression at the interpolation points of ``target``'s space."""
    return expression_at(expr, target.function_space.element.interpolation_points())


def form(ufl_form):
    """Compile a UFL form with the project's JIT options."""
    with _without_pass_note():
        return dolfinx.fem.form(ufl_form, jit_options=JIT_OPTIONS)
