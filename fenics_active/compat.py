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
import time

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


def create_matrix(form, mat_type=None):
    """DOLFINx's PETSc matrix of a bilinear form (``mat_type`` a PETSc type, None: AIJ), or
    with ``mat_type="shared"`` on one rank a PETSc AIJ whose values are those of a DOLFINx
    CSR matrix (`shared_matrix`)."""
    if mat_type == SHARED:
        return shared_matrix(form)
    return dolfinx.fem.petsc.create_matrix(form, mat_type)


SHARED = "shared"
_CSR = "fenics_active_csr"  # the attribute of a shared matrix that holds its CSR matrix


def shared_matrix(form):
    """A serial PETSc AIJ matrix of a square bilinear form that keeps its values in a DOLFINx
    CSR matrix (``dolfinx.la.MatrixCSR``, scalar layout), which `assemble_matrix` assembles
    into: the same sparsity, the same additions in the same order, so the same matrix to
    every bit. DOLFINx adds into its own CSR rows faster than PETSc's MatSetValuesLocal
    does into an AIJ matrix (the HHJ roll-up strip's Jacobian, P2, 48 cells: 116–120
    against 165–171 µs per cell; C0-IP 161 against 185, as fast as BAIJ; stop 37, the
    three alternated in one process). Its block size and local-to-global map are those of
    the form's space, so `setValuesBlockedLocal` adds into it as into DOLFINx's own matrix
    (the Regge membrane operator). One rank only: on more, PETSc's MPIAIJ keeps each row's
    diagonal and off-diagonal blocks apart."""
    import dolfinx.la
    import numpy as np
    from petsc4py import PETSc

    V = form.function_spaces[0]
    if V.mesh.comm.size != 1 or form.function_spaces[1] is not V:
        raise ValueError("a shared CSR matrix is for square forms on one rank")
    csr = dolfinx.fem.create_matrix(form, block_mode=dolfinx.la.BlockMode.expanded)
    bs = V.dofmap.index_map_bs
    n = V.dofmap.index_map.size_local * bs
    # PETSc takes the arrays as they are (no copies where the integer types agree)
    arrays = (
        csr.indptr.astype(PETSc.IntType, copy=False),
        csr.indices.astype(PETSc.IntType, copy=False),
        csr.data,
    )
    A = PETSc.Mat().createAIJWithArrays((n, n), arrays, comm=PETSc.COMM_SELF)
    A.setBlockSize(bs)
    # an entry outside the pattern would move PETSc's values to new arrays of its own,
    # away from the CSR matrix: refuse it instead
    A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
    lgmap = PETSc.LGMap().create(np.arange(n // bs, dtype=PETSc.IntType), bs, PETSc.COMM_SELF)
    A.setLGMap(lgmap, lgmap)
    A.setAttr(_CSR, csr)  # the values' owner lives as long as the matrix
    return A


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
    """Add the form into A (into its CSR matrix where A is a `shared_matrix`), with the unit
    diagonal of the Dirichlet rows."""
    csr = A.getAttr(_CSR)
    if csr is not None:
        dolfinx.fem.assemble_matrix(csr, form, bcs)
    else:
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


# FFCx's key for a compiled form includes these flags: the define names the summed
# contraction below (`summed_contraction`), so that kernels generated with it and without
# it never share a cache entry. gcc ignores it.
SUMMED_CONTRACTION_FLAG = "-DFENICS_ACTIVE_SUMMED_CONTRACTION=1"

JIT_OPTIONS = {
    "cffi_extra_compile_args": [*_default_cflags().split(), SUMMED_CONTRACTION_FLAG],
    # a process that finds another compiling the same form waits for it (DOLFINx's default,
    # 10 s, is shorter than one shell kernel takes to compile)
    "timeout": 1800,
}


# A claim (a ``.c`` file without ``.c.cached``) whose files have not changed for this long
# and whose module no process on this machine has on its command line is orphaned: FFCx
# generates code for at most ~15 s before it writes the C file, and gcc has the module's
# name on its command line while it compiles. (A cache shared with compilations on other
# machines cannot be judged so: set FENICS_ACTIVE_JIT_SHARED=1 to wait out the timeout.)
ORPHAN_GRACE_S = 120.0
WATCH_INTERVAL_S = 5.0


class StaleClaimError(RuntimeError):
    """Raised into a process that waits on a claim no process will finish."""


def _module_busy(module: str) -> bool:
    """Has any process on this machine ``module`` on its command line (True where /proc
    cannot tell)?"""
    if os.environ.get("FENICS_ACTIVE_JIT_SHARED") or not os.path.isdir("/proc"):
        return True
    key = module.encode()
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                if key in f.read():
                    return True
        except OSError:  # the process ended meanwhile, or is not ours to read
            continue
    return False


def orphaned(c_file: str) -> bool:
    """Is the claim ``c_file`` left by a killed compilation (`ORPHAN_GRACE_S`)?"""
    import glob

    if not os.path.exists(c_file) or os.path.exists(c_file + ".cached"):
        return False
    base = c_file[:-2]
    try:
        newest = max(os.path.getmtime(f) for f in glob.glob(glob.escape(base) + "*"))
    except (ValueError, FileNotFoundError):  # finished or removed meanwhile
        return False
    return time.time() - newest > ORPHAN_GRACE_S and not _module_busy(os.path.basename(base))


def _remove_claim(c_file: str) -> None:
    for stale in (c_file, c_file[:-2] + ".o"):
        with contextlib.suppress(FileNotFoundError):
            os.remove(stale)


def clear_orphaned_compilations() -> list:
    """Remove the claims that killed compilations left in the JIT cache (`orphaned`).

    FFCx claims a form by creating its ``.c`` file and marks it done with ``.c.cached``; a
    process killed in between leaves the claim, and every later process that needs the same
    form would wait the whole JIT timeout (30 min) for it and then fail (seen here: a test
    run idle for 30 minutes behind a benchmark killed mid-compile). Runs once on rank 0 at
    import; `form` and `expression_at` also watch the claim they wait on. Returns the
    removed paths."""
    cache = dolfinx.jit.get_options()["cache_dir"]
    removed = []
    if MPI.COMM_WORLD.rank != 0 or not os.path.isdir(cache):
        return removed
    for name in os.listdir(cache):
        path = os.path.join(cache, name)
        if name.endswith(".c") and orphaned(path):
            _remove_claim(path)
            removed.append(path)
    return removed


clear_orphaned_compilations()


def _waited_claim(thread_id: int) -> str | None:
    """The claim the thread waits on: the C file of FFCx's ``get_cached_module`` while in
    its waiting loop (FFCx 0.9; None elsewhere, and then DOLFINx's timeout applies)."""
    frame = sys._current_frames().get(thread_id)
    while frame is not None:
        code, local = frame.f_code, frame.f_locals
        if code.co_name == "get_cached_module" and "i" in local and "c_filename" in local:
            return str(local["c_filename"])
        frame = frame.f_back
    return None


class _ClaimWatch:
    """While the calling thread compiles, a watcher looks every `WATCH_INTERVAL_S` at the
    claim it waits on; orphaned twice running, the claim is removed and `StaleClaimError`
    raised into the waiting thread (``removed`` names the claim)."""

    def __init__(self):
        import threading

        self.removed = None
        self._target = threading.get_ident()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)

    def _watch(self):
        import ctypes

        strikes = 0
        while not self._stop.wait(WATCH_INTERVAL_S):
            claim = _waited_claim(self._target)
            strikes = strikes + 1 if claim is not None and orphaned(claim) else 0
            if strikes == 2:
                _remove_claim(claim)
                self.removed = claim
                ctypes.pythonapi.PyThreadState_SetAsyncExc(
                    ctypes.c_ulong(self._target), ctypes.py_object(StaleClaimError)
                )
                return

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()
        return False


# The form census (`benchmarks/form_census.py`): with FENICS_ACTIVE_FORM_LOG set to a file,
# every compiled form and Expression appends a line to it, from rank 0 of its communicator:
# module, "compiled" or "loaded" (from the cache), seconds, size of its C and who built it
# (the pytest test, else the command line). FFCx 0.9's `get_cached_module` says which.
FORM_LOG = os.environ.get("FENICS_ACTIVE_FORM_LOG")
_seen_modules: list = []

if FORM_LOG:
    import ffcx.codegeneration.jit as _ffcx_jit

    _get_cached_module = _ffcx_jit.get_cached_module

    def _logged_get_cached_module(module_name, object_names, cache_dir, timeout):
        found = _get_cached_module(module_name, object_names, cache_dir, timeout)
        _seen_modules.append((module_name, found[0] is not None, str(cache_dir)))
        return found

    _ffcx_jit.get_cached_module = _logged_get_cached_module


def _census(seconds: float, comm) -> None:
    """One line per module the last build asked FFCx for (`FORM_LOG`)."""
    seen = list(_seen_modules)
    _seen_modules.clear()
    if comm.rank != 0:
        return
    who = os.environ.get("PYTEST_CURRENT_TEST", "").split(" (")[0] or " ".join(sys.argv)
    with open(FORM_LOG, "a") as log:
        for module, hit, cache in seen:
            c_file = os.path.join(cache, module + ".c")
            size = os.path.getsize(c_file) if os.path.exists(c_file) else 0
            kind = "loaded" if hit else "compiled"
            log.write(f"{module}\t{kind}\t{seconds:.3f}\t{size}\t{who}\n")


def _compile(build, comm):
    """``build()`` (a DOLFINx form or Expression) with the claim it may wait on watched: a
    claim left by a killed compilation is removed, named, and the build retried once. On
    several ranks only rank 0 compiles and DOLFINx fails every rank alike, so the decision
    to retry is rank 0's."""
    for attempt in (0, 1):
        watch = _ClaimWatch()
        try:
            with _without_pass_note(), watch, summed_contraction():
                if not FORM_LOG:
                    return build()
                start = time.perf_counter()
                built = build()
                _census(time.perf_counter() - start, comm)
                return built
        except RuntimeError as e:
            # DOLFINx fails every rank of a failed compilation at once; anything else is
            # not ours to handle (and may have been raised on one rank only)
            if not isinstance(e, StaleClaimError) and "just-in-time" not in str(e):
                raise
            stale = comm.bcast(watch.removed, root=0)
            if stale is None or attempt == 1:
                raise
            if comm.rank == 0:
                print(
                    f"fenics_active: removed {stale}, a JIT claim that no process was "
                    "compiling (left by a killed compilation); compiling it here",
                    file=sys.stderr,
                    flush=True,
                )


def _summed_licm(section, quadrature_rule):
    """FFCx 0.9's loop-invariant code motion for a bilinear form's element tensor, with the
    products that share a test factor summed before they meet it.

    FFCx writes the element tensor of a block (a test and a trial component) as one
    statement per monomial, A[i, j] += T_a[i] (f_ab T_b[j]), and its ``licm`` hoists each
    f_ab T_b[j] into its own array temp[j]: (m + 1) n² multiply-adds for the m trial tables
    T_b that meet one test table T_a, n the tables' length. Here the hoisted products that
    meet the same test factor in the same entry are summed first, s[j] = Σ_b f_ab T_b[j]
    (m n), and meet it once, A[i, j] += T_a[i] s[j] (n²), each sum in a loop nest of its
    own (FFCx's single nest of every update, fed by all the sums, took gcc's register
    allocator 5× longer on an edge kernel: 43 s against 7.5 s). The same sums in another
    order: the element tensors agree to round-off (tests/test_platform.py). Measured on the
    shell Jacobians: README, "What a run costs". Anything of another shape goes
    to FFCx's own ``licm``."""
    import ffcx.codegeneration.lnodes as L  # noqa: N812 (FFCx's own name for it)
    import ffcx.codegeneration.optimizer as optimizer

    outer = section.statements[0]
    if (
        len(section.statements) != 1
        or L.depth(outer) != 2
        or len(outer.body.statements) != 1
        or not isinstance(outer.body.statements[0], L.ForRange)
    ):
        return _FFCX_LICM(section, quadrature_rule)
    inner = outer.body.statements[0]
    groups: dict = {}
    for body in inner.body.statements:
        for statement in optimizer.get_statements(body):
            if not (isinstance(statement, L.AssignAdd) and isinstance(statement.rhs, L.Product)):
                return _FFCX_LICM(section, quadrature_rule)
            args = statement.rhs.args
            varying = tuple(a for a in args if optimizer.check_dependency(a, inner.index))
            hoisted = [a for a in args if not optimizer.check_dependency(a, inner.index)]
            groups.setdefault((statement.lhs, varying), []).append(hoisted)
    size = outer.end.value - outer.begin.value
    statements = []
    for n, ((lhs, varying), products) in enumerate(groups.items()):
        terms = [L.float_product(p) for p in products]
        temp = L.Symbol(f"temp_{n}", L.DataType.SCALAR)
        value = L.Sum(terms) if len(terms) > 1 else terms[0]
        update = L.AssignAdd(lhs, L.Product([*varying, L.ArrayAccess(temp, [outer.index])]))
        statements += [
            L.ArrayDecl(temp, size, [0]),
            L.ForRange(*_range(outer), [L.Assign(L.ArrayAccess(temp, [outer.index]), value)]),
            L.ForRange(*_range(outer), [L.ForRange(*_range(inner), [update])]),
        ]
    section.statements = statements
    return section


def _range(loop):
    return loop.index, loop.begin, loop.end


_FFCX_LICM = None


@contextlib.contextmanager
def summed_contraction():
    """FFCx generates code with `_summed_licm` in place of its own ``licm`` meanwhile: around
    every compilation of this module (whose forms' cache key carries
    ``SUMMED_CONTRACTION_FLAG``), and where a benchmark generates code itself."""
    global _FFCX_LICM
    import ffcx
    import ffcx.codegeneration.optimizer as optimizer

    needed = ("licm", "get_statements", "check_dependency")
    if not ffcx.__version__.startswith("0.9.") or not all(hasattr(optimizer, n) for n in needed):
        yield  # another FFCx: its own code generation (the shapes above are 0.9's)
        return
    if _FFCX_LICM is None:
        _FFCX_LICM = optimizer.licm
    previous, optimizer.licm = optimizer.licm, _summed_licm
    try:
        yield
    finally:
        optimizer.licm = previous  # nested uses keep the outer one's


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
    comm = ufl.domain.extract_unique_domain(expr).ufl_cargo().comm
    return _compile(lambda: dolfinx.fem.Expression(expr, points, jit_options=JIT_OPTIONS), comm)


def expression(expr, target: dolfinx.fem.Function):
    """A compiled UFL expression at the interpolation points of ``target``'s space."""
    return expression_at(expr, target.function_space.element.interpolation_points())


def form(ufl_form):
    """Compile a UFL form with the project's JIT options."""
    comm = ufl_form.ufl_domain().ufl_cargo().comm
    return _compile(lambda: dolfinx.fem.form(ufl_form, jit_options=JIT_OPTIONS), comm)
