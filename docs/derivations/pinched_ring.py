"""Crown deflection of a pinched ring (plane strain), the reference of `thin-ring`.

Quarter ring 0 ≤ θ ≤ π/2 from the load point; at the crown cut the shear is P/2, the normal
force zero (symmetry) and the moment M0 unknown. M(θ) = M0 − (P/2) R sin θ,
N(θ) = −(P/2) sin θ. The side θ = π/2 does not rotate: ∫ M dθ = 0 gives M0 = P R/π.
The complementary energy of the whole ring U = 4 ∫ (M²/2D + N²/2A) R dθ; the approach of
the load points is ∂U/∂P, and the crown moves by half of it. Run: python3 pinched_ring.py
"""

import sympy as sp

P, R, D, A, th, M0 = sp.symbols("P R D A theta M0", positive=True)
M = M0 - P / 2 * R * sp.sin(th)
N = -P / 2 * sp.sin(th)
M0_value = sp.solve(sp.integrate(M, (th, 0, sp.pi / 2)), M0)[0]
U = 4 * sp.integrate((M**2 / (2 * D) + N**2 / (2 * A)).subs(M0, M0_value) * R, (th, 0, sp.pi / 2))
crown = sp.expand(sp.diff(U, P) / 2)
assert M0_value == P * R / sp.pi
assert sp.simplify(crown - (P * R**3 / D * (sp.pi / 8 - 1 / sp.pi) + sp.pi * P * R / (8 * A))) == 0
print("M0 =", M0_value)
print("crown deflection =", crown)
