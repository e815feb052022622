"""Δμ patterns: values inside, outside and on the edge; Activity ramps; the README example."""

import pathlib
import re

import dolfinx
import numpy as np
import pytest
import ufl

from fenics_active import fields, meshes
from fenics_active.kinematics import ShellState
from fenics_active.patterns import Activity, Band, Disc, Gaussian, Ring, smooth_step
from geometries import flat


@pytest.fixture(scope="module")
def plate(comm):
    return flat.rectangle(4.0, 2.0, 8, 4, comm=comm)


def _value(expr, mesh, point):
    Q = dolfinx.fem.functionspace(mesh, ("Lagrange", 1))
    f = fields.interpolate(expr, Q, "pattern")
    return fields.evaluate(f, point)


@pytest.mark.parametrize(
    "pattern, inside, edge, outside",
    [
        (Band((1, 0, 0), 0.5, center=2.0, edge=0.05), (2.0, 1.0, 0), (2.5, 1.0, 0), (3.5, 1.0, 0)),
        (Disc((2.0, 1.0, 0.0), 0.75, edge=0.05), (2.0, 1.0, 0), (2.75, 1.0, 0), (3.5, 1.5, 0)),
        (
            Ring((0, 1, 0), 0.5, center=(0, 1, 0), edge=0.05),
            (1.0, 1.0, 0),
            (1.0, 1.5, 0),
            (1.0, 0.0, 0),
        ),
    ],
)
def test_pattern_is_one_inside_half_on_the_edge_zero_outside(plate, pattern, inside, edge, outside):
    X = meshes.position(plate.mesh)
    expr = pattern(X)
    assert _value(expr, plate.mesh, inside) == pytest.approx(1.0, abs=1e-6)
    assert _value(expr, plate.mesh, edge) == pytest.approx(0.5, abs=1e-9)
    assert _value(expr, plate.mesh, outside) == pytest.approx(0.0, abs=1e-6)


def test_gaussian_and_activity_ramp(plate):
    mesh = plate.mesh
    V = meshes.vector_space(mesh, 1)
    state = ShellState(mesh, dolfinx.fem.Function(V))
    activity = Activity(Gaussian((2.0, 1.0, 0.0), 0.5), amplitude=2.0)
    dmu = activity(state)
    assert _value(dmu, mesh, (2.0, 1.0, 0.0)) == pytest.approx(2.0, rel=1e-12)
    activity.set(3.0)
    assert _value(dmu, mesh, (2.5, 1.0, 0.0)) == pytest.approx(3.0 * np.exp(-0.5), rel=1e-12)
    with pytest.raises(ValueError, match="not finite"):
        activity.set(float("nan"))
    with pytest.raises(ValueError, match="edge width"):
        smooth_step(ufl.as_ufl(0.0), -1.0)


def test_readme_custom_geometry_example_runs(comm, tmp_path, monkeypatch):
    readme = (pathlib.Path(__file__).parents[1] / "README.md").read_text()
    section = readme.split("## Your own geometry", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert len(code.strip().splitlines()) <= 30
    where = pathlib.Path(comm.bcast(str(tmp_path), root=0))  # one folder for all ranks
    monkeypatch.chdir(where)
    namespace = {}
    exec(compile(code, "README.md", "exec"), namespace)
    depth = namespace["problem"].evaluate((0, 0, -namespace["R"]))[2]
    assert depth > 1.0  # the patch invaginates (inwards is +z at the south pole)
    assert (where / "output/mine/mine.h5").exists()
