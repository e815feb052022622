"""The end-moment roll-up (benchmarks E1) as the nonlinear HHJ shell solves it
(`fenics_active.hhj_shell`): Koiter's bending measure, the covariant curvature change.

The HHJ shell pairs its moment with b_ij − B_ij in the reference coordinates, not with the
mixed C_i^j of the paper's virtual work (rollup_extensible.py). For a strip of length L
stretched by λ and rolled to physical curvature k, arc length s of the reference,
x(s) = (sin(λ k s), 0, 1 − cos(λ k s))/k, so ∂_s∂_s x = λ² k (normal) and b_11 = λ² k.
The uniform state (ν = 0, per unit width, A = E t, D = E t³/12) is stationary for

    Π(λ, k) = L [ A ε²/2 + D (λ² k)²/2 − M λ k ],   ε = (λ² − 1)/2,

that is D λ³ k = M and A λ (λ² − 1)/2 = −M²/(D λ³): here bending *compresses* the strip.
At M = M_max = 2πD/L the end turns by θ = λ L k = 2π/λ² > 2π, so the tip ends at
x = sin(θ)/k ≈ (1/λ² − 1) L ≈ 2 L M²/(A D) = 4.572e-4 L for t/L = 1/120, short of the clamp
(x = 0) by almost exactly the mixed model's gap (4.567e-4 L, where the strip lengthens and
the end turns by 2πλ²). Run: python3 rollup_covariant.py
"""

import math

import sympy as sp

lam, k, A, D, M, L = sp.symbols("lambda k A D M L", positive=True)
eps = (lam**2 - 1) / 2
energy = L * (A * eps**2 / 2 + D * (lam**2 * k) ** 2 / 2 - M * lam * k)
k_value = sp.solve(sp.diff(energy, k), k)[0]
assert sp.simplify(k_value - M / (D * lam**3)) == 0
balance = sp.simplify(sp.diff(energy, lam).subs(k, k_value) / L)
assert sp.simplify(balance - (A * lam * (lam**2 - 1) / 2 + M**2 / (D * lam**3))) == 0


def tip(m, length=12.0, t=0.1, E=1.2e6):
    """(u_x, u_z) of the free end at M = m M_max for the strip of E1 (ν = 0, width 1), the
    stretch found by sympy's nsolve on the stationarity condition above."""
    values = {A: E * t, D: E * t**3 / 12, L: length}
    values[M] = m * 2 * sp.pi * values[D] / length
    s = float(sp.nsolve(balance.subs(values), lam, 1.0, prec=30))
    curvature = float((M / (D * lam**3)).subs(values).subs(lam, s))
    theta = s * length * curvature
    return math.sin(theta) / curvature - length, (1 - math.cos(theta)) / curvature


gap = tip(1.0)[0] + 12.0
assert abs(gap / 12.0 - 4.572e-4) < 1e-7, gap / 12.0

if __name__ == "__main__":
    print("balance:", balance)
    print("tip short of the clamp at m = 1:", gap / 12.0, "L")
