"""The validation registry on coarse meshes, at the coarse tolerances each case states.

The issue's tolerances are checked at the "full" level by `fenics-active validate` (CTest
entry ``validate``)."""

import pytest

from fenics_active import validation

PASSING = ["rollup-moment", "active-hinge", "end-shear", "scordelis-lo", "slit-annular"]


@pytest.mark.parametrize("case", PASSING)
def test_case_at_coarse_level(case):
    records = validation.run([case], level="coarse", log=lambda *a: None)
    assert records
    for r in records:
        why = f"{r.quantity}: {r.value} vs {r.reference}, error {r.relative_error:.2e}"
        assert r.passed, f"{why} > {r.tolerance:.1e}"
        assert r.dofs > 0 and r.snes_iterations > 0 and r.wall_s > 0


def test_unknown_case_is_named():
    with pytest.raises(KeyError, match="no-such-case"):
        validation.run(["no-such-case"])
