"""Flow of a flat active disc with an odd (planar-chiral) viscosity: the exact solution of
validation case ``odd-viscosity`` (Salbreux & Jülicher 2017, label ``ConstitutiveEquationtij``:
t̄ = 2η ṽ + η_b tr v g + η_PC P(v) + ζ Δμ g, P(v)^{ij} = ε^i_k v^{kj} + ε^j_k v^{ki}).

A disc of radius R in the plane with normal n = e_z (ε_xy = +1), its edge held (v = 0 at
r = R), driven by the active tension ζΔμ with Δμ = Δμ0 r²/R². Without η_PC the flow is radial;
the odd viscosity turns part of it azimuthal. Ansatz, checked here in Cartesian components
(no polar algebra to trust): v = f(r) (p e_r + q e_θ) with f = r³ − R² r, e_θ = n × e_r.
Force balance ∂_j t̄_ij = 0 holds identically iff

    p = −ζΔμ0 / (4 R² (η + η_b + η_PC²/η)),   q = (η_PC/η) p,

so v_θ = (η_PC/η) v_r exactly, the radial flow is slowed by η_PC²/η, and the entropy
production 2η|ṽ|² + η_b (tr v)² does not see η_PC (P(v):v = 0). Integrals over the disc
(dS = r dr dθ): ∫ f dS = −(4π/15) R⁵. Run: python3 odd_viscosity_disc.py (asserts).
"""

import sympy as sp

x, y = sp.symbols("x y", real=True)
R, eta, eta_b, eta_PC, zeta, dmu0 = sp.symbols("R eta eta_b eta_PC zeta dmu0", positive=True)
p, q = sp.symbols("p q")
r2 = x**2 + y**2
f_over_r = r2 - R**2  # f(r)/r, so that v = (f/r) (p (x, y) + q (-y, x))
v = sp.Matrix([f_over_r * (p * x - q * y), f_over_r * (p * y + q * x)])
X = (x, y)
grad = sp.Matrix(2, 2, lambda i, j: sp.diff(v[i], X[j]))
rate = (grad + grad.T) / 2
tr = rate.trace()
eps = sp.Matrix([[0, 1], [-1, 0]])
P = eps * rate + (eps * rate).T
dmu = dmu0 * r2 / R**2
t = 2 * eta * (rate - tr / 2 * sp.eye(2)) + eta_b * tr * sp.eye(2) + eta_PC * P
t += zeta * dmu * sp.eye(2)
div = [sp.expand(sum(sp.diff(t[i, j], X[j]) for j in range(2))) for i in range(2)]
equations = sp.Poly(div[0], x, y).coeffs() + sp.Poly(div[1], x, y).coeffs()
solution = sp.solve(equations, [p, q], dict=True)
assert len(solution) == 1
p_exact = sp.simplify(solution[0][p])
q_exact = sp.simplify(solution[0][q])
assert sp.simplify(p_exact + zeta * dmu0 / (4 * R**2 * (eta + eta_b + eta_PC**2 / eta))) == 0
assert sp.simplify(q_exact - eta_PC / eta * p_exact) == 0

# the odd stress does no work on the flow: P(v):v = 0 pointwise
assert sp.simplify(sum(P[i, j] * rate[i, j] for i in range(2) for j in range(2))) == 0

rr = sp.symbols("r", positive=True)
disc_integral = sp.integrate((rr**3 - R**2 * rr) * 2 * sp.pi * rr, (rr, 0, R))
assert sp.simplify(disc_integral + sp.Rational(4, 15) * sp.pi * R**5) == 0


def exact(R_, eta_, eta_b_, eta_PC_, zeta_, dmu0_):
    """(∫ v_r dS, ∫ v_θ dS) over the disc, floats."""
    values = {R: R_, eta: eta_, eta_b: eta_b_, eta_PC: eta_PC_, zeta: zeta_, dmu0: dmu0_}
    integral = float(disc_integral.subs(R, R_))
    return float(p_exact.subs(values)) * integral, float(q_exact.subs(values)) * integral


if __name__ == "__main__":
    print("p =", p_exact, "  q =", q_exact)
