"""Why the self-organising sphere makes a spot: the growth rates of a regulator pattern on a
sphere held round (the tangential channel of `self_organised_constriction`).

A viscous surface of radius R (shear viscosity η, bulk viscosity η_b, label
``ConstitutiveEquationtij`` with t = 2η ṽ + η_b v_k^k g, ṽ the traceless strain rate),
tangential friction γ, and an active tension T(c) = ζΔμ0 f(c) of a regulator c with
diffusivity D and turnover k towards c0 (label ``ConcentrationBalanceEquation``). Held
round (the normal flow suppressed, ξ → ∞), a small pattern δc = ε Y_l(θ, ϕ) drives a
gradient flow v = ∇ψ, ψ ∝ Y_l. Its viscous force, on a sphere where the Ricci identity reads
∇^b∇_a∇_b ψ = ∇_a Δψ + K ∇_a ψ (K = 1/R²), is

    ∇_b t^{ab} = [(η + η_b) Δ + 2η K] ∇^a ψ = [2η − (η + η_b) λ_l] / R² ∇^a ψ,

λ_l = l(l + 1), checked below in spherical coordinates for l = 1 … 5 (any m follows, the
operator being rotation invariant). Force balance ∇·t − γ v + ∇T = 0 gives
ψ = P ε Y_l / r_l with the resistance

    r_l = [η_b λ_l + η (λ_l − 2)] / R² + γ,    P = c0 T'(c0),

and the regulator's balance ∂_t δc = −c0 ∇·v + D Δδc − k δc, with ∇·v = −λ_l ψ / R², the rate

    σ_l = P (λ_l / R²) / r_l − D λ_l / R² − k.

**The l = 1 pattern costs no shear**: ∇∇Y_1 is pure trace on a sphere (∇ cos θ is a
conformal Killing field), so r_1 = 2η_b/R² + γ while every l ≥ 2 pays the shear viscosity
too. With `scenes.self_organised.SPHERE` (η = η_b = γ = 1, P = 12, D = 0.05, k = 3.6, R = 1):
σ_1 = 4.30, σ_2 = 2.65, σ_3 = 2.06: one spot goes first, which is what the 3D runs from noise
make (their l = 1 amplitude grows at 4.1, `noise` seed, h = 0.4). The l = 2 active drive
exceeds the l = 1 one only when 3(2η_b + γR²) > 6η_b + 4η + γR², that is γR² > 2η: a ring
needs the friction to dominate the shear viscosity on the cell's scale (hydrodynamic length
√(η/γ) < R/√2), and then D and k to cut l = 1 and l ≥ 3 off (`ring_window`).

**Ring or caps** (the pattern's weakly nonlinear choice, same setting). For δc = a Y_2^0 the
quadratic terms of the balance, −∇·(δc v₁) with v₁ = ∇(T′δc/r_2) and −c0 ∇·v₂ with v₂ the flow
of T″δc²/2, project on Y_2^0 as

    ȧ = σ_2 a + (λ_2 / 2R² r_2) (T′ + c0 T″) ⟨(Y_2^0)³⟩ a²,    ⟨(Y_2^0)³⟩ > 0,

so T′ + c0 T″ > 0 (aggregation growing with c) favours a > 0, the regulator high at both
poles (two caps), and T′ + c0 T″ < 0 favours a < 0, high on the equator: a ring. For
T = Δμ0 cⁿ/(cⁿ + c_sⁿ), c0 (T′ + c0 T″) = Δμ0 n² x (1 − x)/(1 + x)³ with x = (c0/c_s)ⁿ
(`quadratic_coefficient`; for n = 1 that is Δμ0 c0 c_s (c_s − c0)/(c0 + c_s)³): zero for the
demo's c_s = c0, where the quadratic order does not choose; negative for c_s < c0 at any n.

**A ring that holds** (beyond the quadratic order): inside a ring at level c the drive that
would gather it into a spot along its length is c T′(c), not P (`saturation`). For
c/(c + 0.3 c0) it is still 0.73 P at 1.65 c0, and more activity broke such rings into beads
and a spot; `SPHERE_FRICTION` takes the switch-like n = 4, c_s = 0.8 c0, where it is 0.24 P
and the ring's tension is 5.9 times the poles' (1.65 against 0.53 c0, measured).

What this does not cover, measured with the 3D code (see the README's
`self_organised_constriction`): with the normal flow free (ξ = 1) a tension pattern also
moves the surface along its normal, and l = 1 grows far faster than σ_1 (the normal motion
of l = 1 is a translation, which no tension restores; l ≥ 2 shapes are held by the uniform
tension); with ξ = 200, γ = 10, P = 100, D = 2, k = 15 (σ_1, σ_2, σ_3 = −2.3, 3.0, −1.5 here)
the 3D runs let l = 1 decay (−0.96) and grow l = 2 at 2.4 (Δt ≤ 0.005), the rest the normal
channel; the pattern then settles as two polar caps, not a ring (the README).
Run: python3 sphere_regulator_modes.py
"""

import sympy as sp

th, ph, R, eta, eta_b = sp.symbols("theta phi R eta eta_b", positive=True)
X = (th, ph)


def christoffel(g):
    """Γ[a][b][c] = Γ^a_bc of the metric g (2 × 2 sympy Matrix in X)."""
    gi = g.inv()

    def gamma(a, b, c):
        terms = (
            sp.diff(g[d, b], X[c]) + sp.diff(g[d, c], X[b]) - sp.diff(g[b, c], X[d])
            for d in range(2)
        )
        return sum(gi[a, d] * term for d, term in enumerate(terms)) / 2

    return [[[gamma(a, b, c) for c in range(2)] for b in range(2)] for a in range(2)]


def viscous_divergence(psi):
    """∇_b t^{ab} of t = 2η ṽ + η_b tr v g for the gradient flow v = ∇ψ on the sphere of
    radius R: a list of the two contravariant components."""
    g = sp.diag(R**2, R**2 * sp.sin(th) ** 2)
    gi = g.inv()
    G = christoffel(g)
    grad = [sp.diff(psi, x) for x in X]
    hess = sp.Matrix(
        2, 2, lambda a, b: sp.diff(grad[b], X[a]) - sum(G[c][a][b] * grad[c] for c in range(2))
    )
    trace = sum(gi[a, b] * hess[a, b] for a in range(2) for b in range(2))
    up = gi * hess * gi  # v^{ab}
    t = 2 * eta * (up - trace * gi / 2) + eta_b * trace * gi
    return [
        sp.simplify(
            sum(sp.diff(t[a, b], X[b]) for b in range(2))
            + sum(G[a][b][c] * t[c, b] for b in range(2) for c in range(2))
            + sum(G[b][b][c] * t[a, c] for b in range(2) for c in range(2))
        )
        for a in range(2)
    ]


def check_resistance(lmax=5):
    """∇_b t^{ab} = [2η − (η + η_b) l(l+1)]/R² ∇^a ψ for ψ = Y_l^0, l = 1 … lmax."""
    gi = sp.diag(1 / R**2, 1 / (R**2 * sp.sin(th) ** 2))
    for ell in range(1, lmax + 1):
        psi = sp.legendre(ell, sp.cos(th))
        div = viscous_divergence(psi)
        factor = (2 * eta - (eta + eta_b) * ell * (ell + 1)) / R**2
        expected = [factor * gi[a, a] * sp.diff(psi, X[a]) for a in range(2)]
        assert all(sp.simplify(d - e) == 0 for d, e in zip(div, expected, strict=True)), ell
    return True


def rate(ell, P, D, k, eta=1.0, eta_b=1.0, gamma=1.0, R=1.0):
    """σ_l above (a float)."""
    lam = ell * (ell + 1) / R**2
    return P * lam / (eta_b * lam + eta * (lam - 2 / R**2) + gamma) - D * lam - k


def ring_window(P, D, eta=1.0, eta_b=1.0, gamma=1.0, R=1.0):
    """The turnover k that puts σ_2 midway above max(σ_1, σ_3), and the three rates then:
    (k, (σ_1, σ_2, σ_3)); σ_2 > 0 > σ_1, σ_3 where the window is open."""
    s = [rate(ell, P, D, 0.0, eta, eta_b, gamma, R) for ell in (1, 2, 3)]
    k = (s[1] + max(s[0], s[2])) / 2
    return k, tuple(v - k for v in s)


def quadratic_coefficient(c_sat, c0=1.0, n=1):
    """c0 (T′ + c0 T″) at c0 for T = c^n/(c^n + c_sat^n) (sympy, then a float), and
    ⟨(Y_2^0)³⟩ over the unit sphere (> 0): their product's sign picks caps (> 0) or a ring
    (< 0). Closed form n² x (1 − x)/(1 + x)³, x = (c0/c_sat)^n, asserted; P/Δμ0 = n x/(1 + x)²
    (`activity_number`)."""
    c, cs, x = sp.symbols("c c_s x", positive=True)
    T = c**n / (c**n + cs**n)
    coefficient = c0 * (sp.diff(T, c) + c * sp.diff(T, c, 2)).subs(c, c0)
    closed = n**2 * x * (1 - x) / (1 + x) ** 3
    assert sp.simplify(coefficient.subs(cs, c0 * x ** sp.Rational(-1, n)) - closed) == 0
    y20 = sp.sqrt(sp.Rational(5, 4) / sp.pi) * sp.legendre(2, sp.cos(th))
    cube = sp.integrate(sp.integrate(y20**3 * sp.sin(th), (th, 0, sp.pi)), (ph, 0, 2 * sp.pi))
    return float(coefficient.subs(cs, c_sat)), float(cube)


def saturation(c, c_sat, c0=1.0, n=1):
    """c T′(c) / (c0 T′(c0)) for T = c^n/(c^n + c_sat^n): the activity a regulator level c
    feels, relative to the uniform state's. Inside a ring (c > c0) it is what drives the
    ring's own break-up along its length; a steep saturation (large n) makes it small."""

    def drive(level):
        x = (level / c_sat) ** n
        return n * x / (1 + x) ** 2

    return drive(c) / drive(c0)


if __name__ == "__main__":
    print("resistance checked for l = 1 … 5:", check_resistance())
    print("SPHERE rates σ_1..σ_4:", [round(rate(ell, 12.0, 0.05, 3.6), 3) for ell in (1, 2, 3, 4)])
    print("ring window γ = 10, P = 100, D = 2:", ring_window(100.0, 2.0, gamma=10.0))
    print(
        "c0 (T' + c0 T''), <Y20^3> for c_sat = 1; 0.3; 0.8 with n = 4:",
        quadratic_coefficient(1.0),
        quadratic_coefficient(0.3),
        quadratic_coefficient(0.8, n=4),
    )
    print(
        "c T'(c)/P at 1.65 c0, n = 1 c_s = 0.3; n = 4 c_s = 0.8:",
        saturation(1.65, 0.3),
        saturation(1.65, 0.8, n=4),
    )
