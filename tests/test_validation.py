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


def test_the_report_page_lists_every_record_and_marks_failures(tmp_path):
    import json

    from fenics_active.validation import report

    base = dict(reference=1.0, tolerance=1e-3, dofs=10, ranks=2, snes_iterations=3, wall_s=0.5)
    records = [
        dict(case="a", quantity="x | y", value=1.0, relative_error=0.0, passed=True, **base),
        dict(case="b", quantity="z", value=2.0, relative_error=1.0, passed=False, **base),
    ]
    path = tmp_path / "records.json"
    path.write_text(json.dumps(records))
    out = report.write([path], tmp_path / "docs" / "validation.md", charts=tmp_path)
    text = out.read_text()
    assert "2 records, 1 failed" in text and "**NO**" in text and "x \\| y" in text
    assert text.count("\n| `") == 2 and not list(out.parent.glob("*.partial"))


def test_compare_allows_a_records_resolution_and_nothing_more(tmp_path):
    """Records from runs on different rank counts agree to rtol of their scale, plus the
    larger round-off resolution either states (`Record.resolution`); older JSON without the
    field compares at rtol alone."""
    import json

    base = dict(case="c", reference=1.0, tolerance=1e-2, dofs=10, snes_iterations=1, wall_s=0.1)

    def write(name, value, resolution=None, ranks=1):
        r = dict(quantity="q", value=value, relative_error=abs(value - 1.0), passed=True, **base)
        if resolution is not None:
            r["resolution"] = resolution
        path = tmp_path / name
        path.write_text(json.dumps([dict(r, ranks=ranks)]))
        return str(path)

    one = write("1.json", 1.001, 1e-7)
    quiet = lambda *a: None  # noqa: E731
    assert validation.compare([one, write("2.json", 1.001 + 5e-8, 1e-7, 2)], 1e-9, quiet) == 0
    assert validation.compare([one, write("3.json", 1.001 + 5e-7, 1e-7, 2)], 1e-9, quiet) == 1
    bare = write("4.json", 1.001)
    assert validation.compare([bare, write("5.json", 1.001 + 5e-8, ranks=2)], 1e-9, quiet) == 1
