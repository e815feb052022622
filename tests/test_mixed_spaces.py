"""The spaces of the mixed (HHJ) bending method exist on surface meshes in 3D under
DOLFINx 0.9: the double Piola maps give tangential, symmetric 3×3 fields whose normal–normal
(HHJ) or tangential–tangential (Regge) components are continuous across the kinked edges of
a faceted sphere. This is the platform check for the bending method of issue 9."""

import dolfinx
import numpy as np
import pytest
import ufl
from basix.ufl import element

from geometries import sphere


def _integral(expr, measure):
    mesh = measure.ufl_domain().ufl_cargo()
    return mesh.comm.allreduce(dolfinx.fem.assemble_scalar(dolfinx.fem.form(expr * measure)))


@pytest.mark.parametrize("family, continuous", [("HHJ", "nn"), ("Regge", "tt")])
def test_double_piola_spaces_on_a_faceted_sphere(comm, family, continuous):
    mesh = sphere(radius=1.0, h=0.5, order=1, comm=comm).mesh
    V = dolfinx.fem.functionspace(mesh, element(family, mesh.basix_cell(), 1))
    assert V.value_shape == (3, 3)
    f = dolfinx.fem.Function(V)
    rng = np.random.default_rng(7)
    f.x.array[:] = rng.standard_normal(f.x.array.size)
    f.x.scatter_forward()  # a field with arbitrary dofs, the same on every rank count
    n = ufl.CellNormal(mesh)
    dx, dS = ufl.dx(domain=mesh), ufl.dS(domain=mesh)
    size = _integral(ufl.inner(f, f), dx)
    assert size > 1.0
    assert _integral(ufl.inner(f * n, f * n), dx) < 1e-20 * size  # tangential
    assert _integral(ufl.inner(f - f.T, f - f.T), dx) < 1e-20 * size  # symmetric
    nu = ufl.FacetNormal(mesh)
    t = ufl.cross(n, nu)

    def jump(a):
        return (ufl.dot(a("+"), f("+") * a("+")) - ufl.dot(a("-"), f("-") * a("-"))) ** 2

    kept, broken = (nu, t) if continuous == "nn" else (t, nu)
    assert _integral(jump(kept), dS) < 1e-20 * size
    assert _integral(jump(broken), dS) > 1e-3 * size  # the other component does jump
