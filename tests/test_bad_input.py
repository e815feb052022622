"""Malformed input is refused before any solve, with one line naming the problem (issue 11).

Each row of `CASES` is one malformed input: what a user gets wrong, the call, the error and
the words the message must contain. Refusals tested beside the feature they guard (mesh
dimension, degenerate and NaN cells, orientation, missing tags, bad moduli and viscosities,
Δt, volume constraints on open surfaces, P1 displacements, missing checkpoints) stay in
their own files; these are the rest.
"""

import os

import dolfinx
import numpy as np
import pytest
from mpi4py import MPI

from fenics_active import compat, constraints, io, meshes, patterns, validation
from fenics_active.boundary import Clamped
from fenics_active.kinematics import ShellState
from fenics_active.laws import Helfrich, HookeanShell, ViscousSurface
from fenics_active.laws.base import CoefficientError
from fenics_active.loads import LineForce, LineMoment, PointForce
from fenics_active.problem import ShellProblem
from geometries import flat, sphere

KOITER = HookeanShell.koiter(1.0, 0.3, 0.1)


@pytest.fixture(scope="module")
def plate():
    return flat.rectangle(1.0, 1.0, 4, 4, comm=MPI.COMM_WORLD)


def _function(plate, value):
    f = dolfinx.fem.Function(dolfinx.fem.functionspace(plate.mesh, ("DG", 0)), name="modulus")
    f.x.array[:] = value
    return f


def _constant(plate, value):
    return dolfinx.fem.Constant(plate.mesh, dolfinx.default_scalar_type(value))


def _problem(plate, **kw):
    args = {"laws": [KOITER], "boundary": [Clamped(flat.LEFT)], "degree": 2, "membrane": "plain"}
    args.update(kw)
    return ShellProblem(plate, **args)


def _octahedron(outward: bool):
    points = np.array(
        [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float
    )
    top = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]
    bottom = [[1, 0, 5], [2, 1, 5], [3, 2, 5], [0, 3, 5]]
    cells = np.array(top + bottom, dtype=np.int64)
    if not outward:
        cells = cells[:, ::-1].copy()
    return compat.create_surface_mesh(MPI.COMM_WORLD, cells, points)


def _quads():
    """Two quadrilaterals in 3D (a surface, but not of triangles)."""
    import basix.ufl
    import ufl

    comm = MPI.COMM_WORLD
    points = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0], [1, 1, 0], [2, 1, 0.0]])
    cells = np.array([[0, 1, 3, 4], [1, 2, 4, 5]], dtype=np.int64)
    if comm.rank != 0:
        points, cells = np.empty((0, 3)), np.empty((0, 4), dtype=np.int64)
    element = basix.ufl.element("Lagrange", "quadrilateral", 1, shape=(3,))
    return dolfinx.mesh.create_mesh(comm, cells, points, ufl.Mesh(element))


CASES = [
    # meshes
    ("quadrilateral cells", lambda p: meshes.check(_quads()), meshes.MeshError, "triangle"),
    (
        "closed surface with inward normals",
        lambda p: meshes.check(_octahedron(outward=False)),
        meshes.MeshError,
        "point inwards",
    ),
    ("edge tag given as a name", lambda p: p.facets("left"), meshes.MeshError, "integers"),
    (
        "edge condition on a tag the mesh lacks",
        lambda p: _problem(p, boundary=[Clamped(9)]),
        meshes.MeshError,
        "physical tag 9",
    ),
    ("sphere of negative radius", lambda p: sphere(-1.0, 0.5), ValueError, "positive"),
    ("rectangle with no cells", lambda p: flat.rectangle(1.0, 1.0, 0, 2), ValueError, "positive"),
    # loads
    (
        "line force on a tag the mesh lacks",
        lambda p: _problem(p, loads=[LineForce(9, (0.0, 0.0, 1.0))]),
        meshes.MeshError,
        "physical tag 9",
    ),
    (
        "line force with a NaN component",
        lambda p: _problem(p, loads=[LineForce(flat.RIGHT, (0.0, np.nan, 1.0))]),
        ValueError,
        "force .* not finite",
    ),
    (
        "line force that is not a 3-vector",
        lambda p: _problem(p, loads=[LineForce(flat.RIGHT, (0.0, 1.0))]),
        ValueError,
        "3-vector",
    ),
    (
        "infinite line moment",
        lambda p: _problem(p, loads=[LineMoment(flat.RIGHT, np.inf)]),
        ValueError,
        "moment .* not finite",
    ),
    (
        "point force at a NaN position",
        lambda p: _problem(p, loads=[PointForce((np.nan, 0.0, 0.0), (0.0, 0.0, 1.0))]),
        ValueError,
        "point .* not finite",
    ),
    # discretisation
    (
        "non-integer quadrature degree",
        lambda p: _problem(p, quadrature_degree=2.5),
        ValueError,
        "quadrature_degree must be a positive integer",
    ),
    (
        "zero membrane quadrature degree",
        lambda p: _problem(p, membrane_quadrature_degree=0),
        ValueError,
        "membrane_quadrature_degree must be a positive integer",
    ),
    # coefficients given as Constants and Functions
    (
        "membrane modulus: an infinite Constant",
        lambda p: HookeanShell(E1=_constant(p, np.inf)),
        CoefficientError,
        "E1 = inf is not finite",
    ),
    (
        "bending modulus: a Function with a NaN",
        lambda p: HookeanShell(F1=_function(p, np.nan)),
        CoefficientError,
        "F1 .* not finite",
    ),
    (
        "bending modulus: a negative Function",
        lambda p: HookeanShell(F1=_function(p, -1.0)),
        CoefficientError,
        "F1 > 0",
    ),
    (
        "shear viscosity: a negative Constant",
        lambda p: ViscousSurface(eta=_constant(p, -1.0)),
        CoefficientError,
        "eta = -1.0 < 0",
    ),
    (
        "bending viscosity: a negative Function",
        lambda p: ViscousSurface(eta=1.0, eta_c=_function(p, -2.0)),
        CoefficientError,
        "eta_c = -2.0 < 0",
    ),
    (
        "coupling viscosity too large, as Constants",
        lambda p: ViscousSurface(
            eta=_constant(p, 1.0), eta_c=_constant(p, 1.0), eta_bar=_constant(p, 2.0)
        ),
        CoefficientError,
        "eta eta_c > eta_bar",
    ),
    ("Helfrich modulus NaN", lambda p: Helfrich(kappa=np.nan), CoefficientError, "not finite"),
    # activity patterns
    ("band of negative width", lambda p: patterns.Band((1, 0, 0), -0.1), ValueError, "half_width"),
    ("disc of NaN radius", lambda p: patterns.Disc((0, 0, 0), np.nan), ValueError, "radius"),
    ("Gaussian of zero width", lambda p: patterns.Gaussian((0, 0, 0), 0.0), ValueError, "sigma"),
    (
        "ring with a negative edge",
        lambda p: patterns.Ring((0, 0, 1), 0.1, edge=-1.0),
        ValueError,
        "edge",
    ),
    (
        "band narrower than a cell",
        lambda p: patterns.Activity(patterns.Band((1, 0, 0), 0.02))(_state(p)),
        ValueError,
        "narrower than the cells",
    ),
    # constraints, runs, output
    (
        "volume target NaN",
        lambda p: constraints.EnclosedVolume(np.nan),
        constraints.ConstraintError,
        "not finite",
    ),
    (
        "unknown validation level",
        lambda p: validation.run(["end-shear"], "fine"),
        ValueError,
        "level",
    ),
    (
        "output folder below a file",
        lambda p: io.XDMFSeries(p.mesh, _file_path(p) / "run" / "shell.xdmf"),
        io.OutputError,
        "cannot create the output folder",
    ),
]


def _state(plate):
    V = meshes.vector_space(plate.mesh, 2)
    return ShellState(plate.mesh, dolfinx.fem.Function(V))


_FILES = []


def _file_path(plate):
    """A path that is a regular file (same on every rank), so nothing can be made below it."""
    import pathlib
    import tempfile

    name = None
    if plate.comm.rank == 0:
        handle, name = tempfile.mkstemp(prefix="fa-not-a-folder-")
        os.close(handle)
    name = plate.comm.bcast(name, root=0)
    _FILES.append(name)
    return pathlib.Path(name)


@pytest.mark.parametrize(
    ("make", "error", "message"),
    [case[1:] for case in CASES],
    ids=[case[0].replace(" ", "-") for case in CASES],
)
def test_malformed_input_is_refused_with_a_message(plate, make, error, message):
    with pytest.raises(error, match=message) as raised:
        make(plate)
    assert "\n" not in str(raised.value).strip(), "one line"


def test_the_catalogue_is_long_enough():
    assert len(CASES) >= 25


def test_refused_output_leaves_nothing_behind(plate):
    path = _file_path(plate)
    with pytest.raises(io.OutputError):
        io.XDMFSeries(plate.mesh, path / "run" / "shell.xdmf")
    plate.comm.barrier()
    assert path.is_file() and path.stat().st_size == 0
    assert not list(path.parent.glob(path.name + "*.h5"))


def test_outward_closed_surface_passes():
    meshes.check(_octahedron(outward=True))
    assert meshes.enclosed_volume(_octahedron(outward=True)) == pytest.approx(4 / 3)


def teardown_module():
    if MPI.COMM_WORLD.rank == 0:
        for name in _FILES:
            if os.path.exists(name):
                os.remove(name)
