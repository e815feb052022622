"""A strip in plane shear whose answer depends on the normal-torque modulus H1: the exact
solution of `normal-torque`.

The flat strip 0 ≤ y ≤ W (any length in x) of a Hookean shell with E1, H1 carries the dead
in-plane body force f e_x per unit area. Its edges y = 0, W are pinned (u = 0, rotation
free), its ends x = const hold u_y = 0 and leave u_x free, so the displacement is
u = U(y) e_x. To first order in u (label ``Work``; `kinematics`):

- membrane strain u_xy = U'/2, the other components vanish: energy (E1/2) u:u = E1 U'²/4
  per unit area (E2 does not enter, tr u = 0);
- in-plane rotation φ = (∂_x u_y − ∂_y u_x)/2 = −U'/2 about the normal, and the rotation
  gradient Ω_i = ∂_i φ (what `kinematics.ShellState.rotation_gradient` gives: checked by
  interpolating u = (a y², 0, 0) and u = (0, a x², 0), Ω = (0, −a) and (a, 0)); the law
  m_n^i = H1 Ω^i (label ``ElasticConstitutiveEquationmn``) has the energy (H1/2) Ω·Ω =
  H1 U''²/8 per unit area.

Stationarity of ∫ (E1 U'²/4 + H1 U''²/8 − f U) dy gives the fourth-order equation

    −(E1/2) U'' + (H1/4) U'''' = f,

with U = 0 at the pinned edges and the natural condition of a rotation left free there,
zero normal torque m_n·ν = H1 Ω_y = −H1 U''/2 = 0. At the ends x = const the natural
conditions also hold: m_n·ν = H1 Ω_x = 0, and the x traction t^{xx} = 0 (the y traction
is the reaction of u_y = 0). With ℓ = √(H1/(2 E1)), the length over which the torque
relaxes the rotation,

    U(y) = f y (W − y)/E1 − (2 f ℓ²/E1) [1 − cosh((y − W/2)/ℓ) / cosh(W/(2ℓ))]:

the parabola of a membrane without H1 minus a boundary layer of width ℓ (not a polynomial,
so the discretisation's error shows). At W = 1, ℓ = 1/8 the mid-line displacement is 12 %
below the parabola's, and 18 % at y = ℓ (`SENSITIVITY` below).
Run: python3 normal_torque.py
"""

import sympy as sp

y, W, E1, H1, f, ell = sp.symbols("y W E1 H1 f ell", positive=True)
U = sp.Function("U")

# the energy per unit area of u = U(y) e_x, from the strain and the rotation of the field
X, Y = sp.symbols("x y_", real=True)
ux, uy = U(Y), sp.Integer(0)
strain = sp.Matrix(
    [
        [sp.diff(ux, X), (sp.diff(ux, Y) + sp.diff(uy, X)) / 2],
        [(sp.diff(ux, Y) + sp.diff(uy, X)) / 2, sp.diff(uy, Y)],
    ]
)
phi = (sp.diff(uy, X) - sp.diff(ux, Y)) / 2
Omega = sp.Matrix([sp.diff(phi, X), sp.diff(phi, Y)])
density = E1 / 2 * sum(strain[i, j] ** 2 for i in range(2) for j in range(2))
density += H1 / 2 * Omega.dot(Omega) - f * ux
density = density.subs(Y, y)
expected = E1 * U(y).diff(y) ** 2 / 4 + H1 * U(y).diff(y, 2) ** 2 / 8 - f * U(y)
assert sp.simplify(density - expected) == 0

# Euler–Lagrange equation of the energy: the fourth-order ODE
euler = sp.euler_equations(density, U(y), y)[0].lhs
ode = -E1 / 2 * U(y).diff(y, 2) + H1 / 4 * U(y).diff(y, 4) - f
assert sp.simplify(euler + ode) == 0 or sp.simplify(euler - ode) == 0

# the exact solution and its conditions
exact = f * y * (W - y) / E1 - 2 * f * ell**2 / E1 * (
    1 - sp.cosh((y - W / 2) / ell) / sp.cosh(W / (2 * ell))
)
on_law = {H1: 2 * E1 * ell**2}
residual = ode.subs(U(y), exact).doit().subs(on_law)
assert sp.simplify(residual.rewrite(sp.exp)) == 0
for edge in (0, W):
    assert sp.simplify(exact.subs(y, edge)) == 0  # pinned
    assert sp.simplify(sp.diff(exact, y, 2).subs(y, edge)) == 0  # no normal torque

# sensitivity to H1 at W = 1, ℓ = 1/8: relative change of U against the parabola
values = {W: 1, E1: 1, f: 1, ell: sp.Rational(1, 8)}
parabola = f * y * (W - y) / E1
SENSITIVITY = {
    float(p): float((exact / parabola - 1).subs(values).subs(y, p))
    for p in (sp.Rational(1, 2), sp.Rational(1, 8))
}
assert -0.13 < SENSITIVITY[0.5] < -0.11 and -0.19 < SENSITIVITY[0.125] < -0.17
print("U(y) =", exact)
print("relative change against the parabola:", SENSITIVITY)

# --- the same strip as a viscous flow: the rotation-rate viscosity λ -----------------------
# A viscous surface (`laws.ViscousSurface`: t̄ = 2η ṽ + η_b tr v g⁻¹, m_n = λ ω, ω the gradient
# of the in-plane rotation rate) under the same body force flows with v = V(y) e_x. Its entropy
# production (label ``EntropyProduction``, as written in `laws.viscous`) is
# Tπ = 2η |ṽ|² + η_b (tr v)² + λ |ω|², and the flow makes Tπ/2 − f·v stationary (Rayleigh's
# principle for a linear viscous law). With the rates of the field v in place of the strain
# and rotation of u, that density is the elastic one with E1 → 2η and H1 → λ (η_b, like E2,
# does not enter: tr v = 0), so V(y) is U(y) with those substitutions, and the boundary layer
# has the width ℓ = √(λ/(4η)). η = E1/2 and λ = H1 give V = U: the validation case flows the
# elastic strip's own answer.
eta, eta_b, lam = sp.symbols("eta eta_b lam", positive=True)
vx = U(Y)
rate = strain  # the strain of u = U e_x is the rate of v = V e_x
omega = Omega
dev = rate - rate.trace() / 2 * sp.eye(2)
production = 2 * eta * sum(dev[i, j] ** 2 for i in range(2) for j in range(2))
production += eta_b * rate.trace() ** 2 + lam * omega.dot(omega)
flow_density = (production / 2 - f * vx).subs(Y, y)
elastic_density = density.subs({E1: 2 * eta, H1: lam})
assert sp.simplify(flow_density - elastic_density) == 0
width = sp.sqrt(H1 / (2 * E1)).subs({E1: 2 * eta, H1: lam})
assert sp.simplify(width - sp.sqrt(lam / (4 * eta))) == 0
print("flow: V(y) = U(y) with E1 -> 2 eta, H1 -> lam; ell = sqrt(lam / (4 eta))")
