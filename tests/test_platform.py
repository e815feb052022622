"""The platform: DOLFINx 0.9 and second derivatives on manifold meshes (FFCx #575)."""

import dolfinx
import numpy as np
import ufl
from conftest import grid_surface

from fenics_active import fields, meshes
from geometries import sphere

# a quadratic vector field u_a(x) = x·A_a x / 2 + b_a·x, with ambient Hessians A_a
HESSIANS = np.array(
    [
        [[2.0, 0.5, -1.0], [0.5, 1.0, 0.3], [-1.0, 0.3, -0.7]],
        [[0.0, 1.2, 0.4], [1.2, -2.0, 0.0], [0.4, 0.0, 1.5]],
        [[1.0, 0.0, 0.0], [0.0, 0.5, -0.8], [0.0, -0.8, 3.0]],
    ]
)


def _quadratic(x):
    return np.stack([0.5 * np.einsum("in,ij,jn->n", x, A, x) + x[0] - 2 * x[2] for A in HESSIANS])


def _hessian_energy(mesh) -> float:
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 2, (3,)))
    u = dolfinx.fem.Function(V)
    u.interpolate(_quadratic)
    H = ufl.grad(ufl.grad(u))
    return fields.integral(ufl.inner(H, H), mesh)


def _exact_energy(normals, areas) -> float:
    """Σ_cells |T| Σ_a |P A_a P|² with P = I - N⊗N the projector onto each flat cell."""
    total = 0.0
    for N, area in zip(normals, areas, strict=True):
        P = np.eye(3) - np.outer(N, N)
        total += area * sum(np.sum((P @ A @ P) ** 2) for A in HESSIANS)
    return total


def test_dolfinx_version():
    assert dolfinx.__version__ == "0.9.0"


def test_manifold_hessian_tilted_plane(comm):
    """∫ ∇∇u : ∇∇u on a tilted plane equals |S| Σ_a |P A_a P|² exactly."""
    mesh, _, _ = grid_surface(comm, lambda s, t: (s, t, 0.3 * s - 0.6 * t), n=3)
    N = np.cross([1, 0, 0.3], [0, 1, -0.6])
    N /= np.linalg.norm(N)
    area = np.linalg.norm(np.cross([1, 0, 0.3], [0, 1, -0.6]))
    exact = _exact_energy([N], [area])
    assert abs(_hessian_energy(mesh) - exact) < 1e-11 * exact


def test_manifold_hessian_polyhedral_sphere(comm):
    """The same on a flat-faceted gmsh sphere, where every cell has its own tangent plane."""
    mesh = sphere(radius=1.0, h=0.5, order=1, comm=comm).mesh
    x = mesh.geometry.x
    nowned = mesh.topology.index_map(2).size_local
    p = x[mesh.geometry.dofmap[:nowned]]
    cr = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    areas = 0.5 * np.linalg.norm(cr, axis=1)
    exact = comm.allreduce(_exact_energy(cr / (2 * areas[:, None]), areas))
    assert abs(_hessian_energy(mesh) - exact) < 1e-11 * exact


def test_position_sees_curvature_of_curved_cells(comm):
    """∇X is the tangential projector, and ∇∇X is not zero on second-order cells."""
    mesh = sphere(radius=1.0, h=0.5, order=2, comm=comm).mesh
    X = meshes.position(mesh)
    n = X / ufl.sqrt(ufl.dot(X, X))
    P = ufl.Identity(3) - ufl.outer(n, n)
    assert fields.norm(ufl.grad(X) - P, mesh) < 0.02
    assert fields.norm(ufl.grad(ufl.grad(X)), mesh) > 1.0


def test_orphaned_compilation_claims_are_cleared(tmp_path, monkeypatch):
    """A .c file without .c.cached older than the JIT timeout is a killed compilation's
    claim; a fresh one may belong to a running compilation and stays."""
    import os
    import time

    import dolfinx.jit

    from fenics_active import compat

    old, fresh, done = (tmp_path / f"libffcx_forms_{k}.c" for k in ("old", "fresh", "done"))
    for f in (old, fresh, done):
        f.write_text("/* */")
    (tmp_path / "libffcx_forms_done.c.cached").write_text("")
    stamp = time.time() - 2 * compat.JIT_OPTIONS["timeout"]
    os.utime(old, (stamp, stamp))
    os.utime(done, (stamp, stamp))
    monkeypatch.setattr(dolfinx.jit, "get_options", lambda: {"cache_dir": tmp_path})
    removed = compat.clear_orphaned_compilations()
    if compat.MPI.COMM_WORLD.rank == 0:
        assert removed == [str(old)]
        assert not old.exists() and fresh.exists() and done.exists()


def test_a_claim_with_a_compiler_on_it_is_not_orphaned(tmp_path, monkeypatch):
    """A claim is orphaned only if no process on the machine has its module on its command
    line (gcc has while it compiles) and its files are older than the grace time."""
    import os
    import subprocess
    import sys
    import time

    from fenics_active import compat

    module = f"libffcx_forms_busy{os.getpid()}"  # each rank's own: /proc is the machine's
    claim = tmp_path / f"{module}.c"
    claim.write_text("")
    stamp = time.time() - 10
    os.utime(claim, (stamp, stamp))
    monkeypatch.setattr(compat, "ORPHAN_GRACE_S", 1.0)
    cmd = [sys.executable, "-c", "import time; time.sleep(60)", f"{module}.c"]
    compiler = subprocess.Popen(cmd)
    try:
        time.sleep(0.5)
        assert not compat.orphaned(str(claim))
    finally:
        compiler.kill()
        compiler.wait()
    assert compat.orphaned(str(claim))
    monkeypatch.setattr(compat, "ORPHAN_GRACE_S", 60.0)
    assert not compat.orphaned(str(claim))  # younger than the grace: maybe FFCx at work


def test_a_compilation_waiting_on_a_killed_claim_takes_it_over(comm, tmp_path_factory, monkeypatch):
    """A claim left by a killed compilation (the .c, no .c.cached, no compiler on it) held
    every process needing that form for the JIT timeout (30 min), then failed it. The
    waiting process now finds it orphaned, removes and names it, and compiles the form."""
    import os
    import random
    import time

    from fenics_active import compat

    def folder(name):
        return comm.bcast(str(tmp_path_factory.mktemp(name)) if comm.rank == 0 else None)

    mesh = dolfinx.mesh.create_unit_square(comm, 2, 2)
    x = ufl.SpatialCoordinate(mesh)
    a = (ufl.sin(x[0]) + comm.bcast(random.random())) * ufl.dx(domain=mesh)  # in no cache
    first, cache = folder("jit-first"), folder("jit")
    dolfinx.fem.form(a, jit_options={**compat.JIT_OPTIONS, "cache_dir": first})
    (module,) = [f for f in os.listdir(first) if f.endswith(".c")]
    claim = os.path.join(cache, module)
    if comm.rank == 0:
        with open(claim, "w"):
            pass  # FFCx's claim, as a compilation killed before gcc leaves it
        stamp = time.time() - 10
        os.utime(claim, (stamp, stamp))
    comm.barrier()
    monkeypatch.setitem(compat.JIT_OPTIONS, "cache_dir", cache)
    monkeypatch.setattr(compat, "ORPHAN_GRACE_S", 1.0)
    monkeypatch.setattr(compat, "WATCH_INTERVAL_S", 0.2)
    start = time.perf_counter()
    compiled = compat.form(a)
    assert time.perf_counter() - start < 120
    assert os.path.exists(claim + ".cached")
    value = comm.allreduce(dolfinx.fem.assemble_scalar(compiled))
    assert abs(value - comm.allreduce(dolfinx.fem.assemble_scalar(compat.form(a)))) < 1e-14


def _contraction_form(comm):
    """A bilinear form in which each test derivative meets several trial derivatives under
    coefficient factors, in cells and across interior facets (the structure of the shell
    Jacobians, small)."""
    mesh = dolfinx.mesh.create_unit_square(comm, 4, 3)
    V = dolfinx.fem.functionspace(mesh, ("Lagrange", 2, (2,)))
    f = dolfinx.fem.Function(dolfinx.fem.functionspace(mesh, ("Lagrange", 1)))
    f.interpolate(lambda x: 1 + x[0] ** 2 + 0.3 * x[1])
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    K = ufl.as_matrix([[f, f**2], [1 - f, 2 * f]])
    cell = ufl.inner(K * ufl.grad(u[0]) + f * ufl.grad(u[1]), ufl.grad(v[0]) + ufl.grad(v[1]))
    edge = ufl.inner(ufl.jump(ufl.grad(u)), ufl.avg(f) * ufl.jump(ufl.grad(v)))
    return cell * ufl.dx + edge * ufl.dS


def test_summed_contraction_same_matrix_fewer_products(comm):
    """compat's forms sum the products that meet one test factor before they meet it
    (`compat._summed_licm`): the same element tensors to round-off as FFCx's own code, from
    fewer multiply-adds in the element-tensor loops."""
    import contextlib
    import re

    import ffcx.compiler
    import ffcx.options
    from dolfinx.fem.petsc import assemble_matrix

    from fenics_active import compat

    a = _contraction_form(comm)
    ours, ffcx_own = (assemble_matrix(form) for form in (compat.form(a), dolfinx.fem.form(a)))
    for A in (ours, ffcx_own):
        A.assemble()
    ours.axpy(-1.0, ffcx_own)
    assert ours.norm() < 1e-13 * ffcx_own.norm()

    def updates(summed):
        context = compat.summed_contraction() if summed else contextlib.nullcontext()
        with context:
            _, code = ffcx.compiler.compile_ufl_objects([a], options=ffcx.options.get_options())
        return len(re.findall(r"\bA\[[^\]]*\] \+=", code))

    assert updates(True) < 0.6 * updates(False)
