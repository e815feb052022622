"""The sympy derivations beside the references run, and agree with the formulas the
validation cases use."""

import pathlib
import runpy

import numpy as np
import pytest

from fenics_active.validation import elastic

DERIVATIONS = pathlib.Path(__file__).parents[1] / "docs" / "derivations"


def test_pinched_ring_reference_is_the_derived_formula():
    sp = pytest.importorskip("sympy")
    ns = runpy.run_path(str(DERIVATIONS / "pinched_ring.py"))  # asserts the closed form
    R, E, nu = (elastic.RING[k] for k in ("R", "E", "nu"))
    for slenderness in (10.0, 1e4):
        t, P = R / slenderness, 1.0
        values = {
            ns["P"]: P,
            ns["R"]: R,
            ns["D"]: E * t**3 / (12 * (1 - nu**2)),
            ns["A"]: E * t / (1 - nu**2),
        }
        derived = float(sp.N(ns["crown"].subs(values)))
        assert np.isclose(elastic.ring_exact(slenderness, P), derived, rtol=1e-13)


def test_shallow_arch_reference_is_the_derived_curve():
    pytest.importorskip("sympy")
    ns = runpy.run_path(str(DERIVATIONS / "shallow_arch.py"))  # asserts the closed form
    from fenics_active.validation import snapthrough

    for alpha in (3.0, 1.2, -0.7, -2.5):
        assert np.isclose(snapthrough.arch_load(alpha), ns["lam"](alpha), rtol=1e-14)
    assert np.allclose(snapthrough.LIMITS, (ns["lam_max"], ns["lam_min"]), rtol=1e-12)


def test_extensible_rollup_closes_short_by_twice_the_bending_strain():
    """The roll-up floor of the Koiter shell (docs/derivations/rollup_extensible.py):
    the tip gap 2 L M²/(A D) to first order, 4.567e-4 L for E1."""
    pytest.importorskip("sympy")
    ns = runpy.run_path(str(DERIVATIONS / "rollup_extensible.py"))
    L, t, E = (elastic.ROLLUP[k] for k in ("L", "t", "E"))
    gap = ns["tip"](1.0, L, t, E)[0] + L
    D, A = E * t**3 / 12, E * t
    assert np.isclose(gap, 2 * L * (2 * np.pi * D / L) ** 2 / (A * D), rtol=1e-3)
    # small moments: the inextensible circle of E1
    assert np.allclose(ns["tip"](1e-3, L, t, E), elastic.rollup_exact(1e-3)[[0, 2]], atol=1e-8)
    for m in (0.25, 0.5, 1.0):  # the reference of the work-precision chart's C0-IP rows
        exact = elastic.rollup_mixed_exact(m)
        assert np.allclose(exact[[0, 2]], ns["tip"](m, L, t, E), rtol=0, atol=1e-12 * L)


def test_odd_viscosity_reference_is_the_derived_flow():
    pytest.importorskip("sympy")
    ns = runpy.run_path(str(DERIVATIONS / "odd_viscosity_disc.py"))  # asserts the solution
    from fenics_active.validation import chiral

    p = chiral.ODD
    for eta_PC in (0.8, -0.3, 0.0):
        derived = ns["exact"](p["R"], p["eta"], p["eta_b"], eta_PC, p["zeta"], p["dmu0"])
        assert np.allclose(chiral.odd_exact(eta_PC), derived, rtol=1e-14)


def test_normal_torque_reference_is_the_derived_strip():
    sp = pytest.importorskip("sympy")
    ns = runpy.run_path(str(DERIVATIONS / "normal_torque.py"))  # asserts the exact solution
    from fenics_active.validation import torque

    p = torque.STRIP
    values = {ns["W"]: p["W"], ns["E1"]: p["E1"], ns["f"]: p["f"], ns["ell"]: p["ell"]}
    U = ns["exact"].subs(values)
    phi = -sp.diff(U, ns["y"]) / 2
    for y in (0.0, 0.05, p["ell"], 0.4, 0.5, 0.9):
        assert np.isclose(torque.strip_exact(y), float(U.subs(ns["y"], y)), rtol=1e-13)
        assert np.isclose(
            torque.strip_rotation(y), float(phi.subs(ns["y"], y)), rtol=1e-12, atol=1e-15
        )
    assert np.isclose(2 * p["E1"] * p["ell"] ** 2, 1 / 32)  # H1 of the case


def test_covariant_rollup_reference_is_the_derived_state():
    pytest.importorskip("sympy")
    ns = runpy.run_path(str(DERIVATIONS / "rollup_covariant.py"))  # asserts the gap
    for m in (0.25, 0.5, 1.0):
        exact = elastic.rollup_covariant_exact(m)
        assert np.allclose(exact[[0, 2]], ns["tip"](m), rtol=0, atol=1e-12 * elastic.ROLLUP["L"])


def test_cortex_reference_is_the_axisymmetric_solution():
    """`cortex-ring`'s table (N = 240) against ten steps of the 1D solver at N = 60, which
    differs from it by ≤ 1.6e-4 (radius) and 3.6e-4 (pressure); Δμ at the end of the step
    instead would put the pressure 2.3 % off at t = 0.5."""
    from fenics_active.validation.viscous import CORTEX_AXISYMMETRIC

    axi = runpy.run_path(str(DERIVATIONS / "cortex_axisymmetric.py"))
    shell = axi["Axi"](60)
    for _ in range(10):
        shell.step(0.05)
    radius, pressure = CORTEX_AXISYMMETRIC[0.5]
    assert np.isclose(shell.x[30, 0], radius, rtol=3e-4, atol=0.0)
    assert np.isclose(shell.P, pressure, rtol=5e-4, atol=0.0)


def test_cortex_octant_reference_is_the_axisymmetric_solution(monkeypatch):
    """`cortex-octant`'s table (N = 800) against 25 steps of the 1D solver at N = 100; its
    remap keeps the mass of the thickness to round-off; forward Euler in the geometry (the
    anchor's stepping) differs from backward Euler at first order in Δt."""
    from fenics_active.validation.cortex_octant import CORTEX_OCTANT_AXISYMMETRIC

    monkeypatch.syspath_prepend(str(DERIVATIONS))  # it imports cortex_axisymmetric
    axi = runpy.run_path(str(DERIVATIONS / "cortex_octant_axisymmetric.py"))
    shell = axi["Meridian"](100)
    for _ in range(25):
        shell.step(0.02)
    assert np.isclose(shell.x[-1, 0], CORTEX_OCTANT_AXISYMMETRIC[0.5], rtol=3e-4, atol=0.0)
    shell.x[20:40, 1] *= 1.01  # a slide over a bumped surface: only the nodes move
    mass = shell.mass()
    shell.redistribute()
    assert abs(shell.mass() / mass - 1) < 1e-13
    # the first step's mean closing rate: forward Euler takes the initial one (0.5585 at
    # N = 50, whatever Δt; the anchor's first step 0.5580), backward Euler the end's, and
    # the rate falls fast at first (0.458, 0.501, 0.527 at Δt = 0.02, 0.01, 0.005)
    rates = {}
    for dt in (0.01, 0.005):
        for explicit in (False, True):
            s = axi["Meridian"](50, explicit=explicit)
            s.step(dt)
            rates[dt, explicit] = (1 - s.x[-1, 0]) / dt
    assert np.isclose(rates[0.01, True], rates[0.005, True], rtol=1e-9)
    gaps = [rates[dt, True] - rates[dt, False] for dt in (0.01, 0.005)]
    assert gaps[1] > 0 and 1.6 < gaps[0] / gaps[1] < 2.2


def test_sphere_regulator_modes_make_the_spot_go_first():
    """The held-round sphere's rates (docs/derivations/sphere_regulator_modes.py): the viscous
    resistance is checked in spherical coordinates; l = 1 costs no shear, so with
    `self_organised.SPHERE` the spot (l = 1) outgrows the ring (l = 2), and only a friction
    above 2η/R² opens a window where l = 2 alone grows."""
    pytest.importorskip("sympy")
    ns = runpy.run_path(str(DERIVATIONS / "sphere_regulator_modes.py"))
    assert ns["check_resistance"](3)
    from fenics_active.scenes import self_organised

    p = self_organised.SPHERE
    P = self_organised.activity_number(p)
    viscous = dict(eta=p["eta"], eta_b=p["eta_b"], R=p["R"])
    rates = [ns["rate"](ell, P, p["D"], p["k"], gamma=p["gamma"], **viscous) for ell in (1, 2, 3)]
    assert np.allclose(rates, (4.3, 2.6455, 2.0609), atol=1e-4)
    assert np.argmax(rates) == 0
    shear_free = [ns["rate"](1, P, p["D"], p["k"], eta=eta, eta_b=p["eta_b"]) for eta in (1, 5)]
    assert shear_free[0] == shear_free[1]
    _, (s1, s2, s3) = ns["ring_window"](100.0, 2.0, gamma=10.0)
    assert s2 > 0 > max(s1, s3)
    assert ns["ring_window"](100.0, 2.0, gamma=1.5)[1][1] < 0  # γR² < 2η: no window
    # SPHERE_FRICTION: l = 2 the fastest, the quadratic order picks a ring (SPHERE's
    # c_sat = c0 leaves the choice to higher orders), and inside a ring at 1.65 c0 (measured)
    # the switch-like tension's drive is a quarter of P, against 0.73 for c/(c + 0.3 c0)
    f = self_organised.SPHERE_FRICTION
    P = self_organised.activity_number(f)
    viscous = dict(eta=f["eta"], eta_b=f["eta_b"], R=f["R"], gamma=f["gamma"])
    rates = [ns["rate"](ell, P, f["D"], f["k"], **viscous) for ell in (1, 2, 3)]
    assert np.argmax(rates) == 1 and rates[1] > 3 * max(rates[0], rates[2])
    at_c0, cube = ns["quadratic_coefficient"](1.0)
    friction, _ = ns["quadratic_coefficient"](f["c_sat"], n=f["hill"])
    assert cube > 0 and abs(at_c0) < 1e-15 and friction < 0
    assert abs(ns["quadratic_coefficient"](0.3)[0] - 0.3 * (0.3 - 1) / 1.3**3) < 1e-12
    x = (1 / f["c_sat"]) ** f["hill"]  # P/Δμ0 = n x/(1 + x)², the closed form
    assert abs(P / f["dmu0"] - f["hill"] * x / (1 + x) ** 2) < 1e-12
    inside = ns["saturation"](1.65, f["c_sat"], n=f["hill"])
    assert inside < 0.25 < 0.7 < ns["saturation"](1.65, 0.3) < 0.75
