"""`cortex-ring` solved axisymmetrically: an independent 1D reference (numpy only).

The 3D case (`fenics_active.scenes.cortex.cortex_ring`): a viscous active sphere,
R0 = 1, η = η_b = 1, η_c = 0.01, Helfrich κ = 0.01, active tension ζΔμ with Δμ = 1 + 4 ring(z)
fixed in space (ring: (1 − tanh((|z| − 0.15)/0.05))/2), enclosed volume held by a pressure P.
Here the whole meridian, pole to pole, is a polyline of N + 1 nodes whose middle node is held
at z = 0 (the 3D run pins three equatorial nodes), moved by backward Euler with the 3D code's
rates: per element v_s = (ℓ² − ℓₙ²)/(2Δt ℓ²), v_φ = (r² − rₙ²)/(2Δt r²) and tensions
T_s = η(v_s − v_φ) + η_b(v_s + v_φ), T_φ = η(v_φ − v_s) + η_b(v_s + v_φ); node curvatures (κ_s
from the turning angle over the dual length, κ_φ = n_r/r) carry the Helfrich energy
κ(κ_s + κ_φ)² A and the bending viscosity's moment m_s = −m_φ = η_c(κ̇_s − κ̇_φ). The residual
is the virtual work, each term the derivative of a local measure (log ℓ, log r, area,
curvatures, volume) at frozen stresses, taken by complex step; the Jacobian by central
differences, colored (entries reach ±5 nodes). After each step the nodes of each half slide
to equal arc length (the 3D run's ALE). ``seed`` tilts the start up–down by seed cos θ sin² θ.

Δμ is evaluated at the start of each step, where `patterns.Activity(frame="current")` takes
it in the 3D run (until 2026-12-21 this reference took it at the end of the step, which is
another first-order scheme: the two differ by O(Δt) because the flow carries material
through the fixed pattern, and comparing them had put a spurious 2 % between the 3D run's
pressure and this one's). With the same scheme and Δt the 3D run at h = 0.15 meets this
reference to ≤ 8.8e-4 in the pressure and ≤ 2.1e-3 in the equator radius up to t = 2 (1.7e-4
and 5.3e-3 while the ALE kinks' change was measured from the slid surface, before stop 22;
validation case `cortex-ring`, `CORTEX_AXISYMMETRIC`: N = 240; N = 120 differs by ≤ 3e-5 in
the radius and 6e-5 in the pressure, N = 60 by ≤ 1.6e-4 and 3.6e-4).

Measured (N = 60, Δt = 0.05, seed 1e-4, 2026-12-21): the furrow first stalls at
r(equator) = 0.8598 (t = 4 … 9, P = 2.990). The stall depends on Δt at first order: 0.8566 at
Δt = 0.0125 (0.8513 and 0.8544 with Δμ at the end of the step), so its limit is 0.855 for
both schemes; the pressure's Δt-error is larger, 2.990 and 3.051 at Δt = 0.05 and 0.0125
(end of step: 3.069 at 0.0125), limit ≈ 3.07. That symmetric state is unstable: the poles'
height difference grows ×2.9 from t = 8 to 10 (rate ≈ 0.53), the furrow narrows as it grows
(0.848 at t = 13.5, 0.707 at 16, 0.450 at 17), and by t = 18.5 the upper half has drained
into the lower one (north pole at z = 0.002, r(equator) = 0.080); Newton needs 16 iterations
per step by t = 19.95 (r = 0.015). The furrow closes by one side emptying, not by a
symmetric division. The 3D run leaves the symmetric path earlier (t ≈ 4 at h = 0.15, t ≈ 2
at h = 0.25: its mesh seeds the mode far above 1e-4), the same way (poles at z = −1.49 and
0.64 at t = 4.95, h = 0.25), with a cross-section that is not axisymmetric either
(equatorial ρ 0.29 … 1.36).

Run: python3 cortex_axisymmetric.py [N] [dt] [t_end] [seed]
"""

import sys
import time

import numpy as np

P = dict(R0=1.0, eta=1.0, eta_b=1.0, eta_c=0.01, kappa=0.01, ring=4.0, width=0.15, edge=0.05)


def dmu(z):
    return 1.0 + P["ring"] * (1 - np.tanh((np.abs(z) - P["width"]) / P["edge"])) / 2


def pad(x):
    """x with mirror nodes beyond both poles (-r, z)."""
    return np.vstack([[-x[1, 0], x[1, 1]], x, [-x[-2, 0], x[-2, 1]]])


def geometry(x):
    """element lengths, element mid radii, node curvatures (ks, kp), node areas."""
    d = x[1:] - x[:-1]
    length = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    re = (x[1:, 0] + x[:-1, 0]) / 2
    xp = pad(x)
    dp = xp[1:] - xp[:-1]
    lp = np.sqrt(dp[:, 0] ** 2 + dp[:, 1] ** 2)
    t = dp / lp[:, None]
    a, b = t[:-1], t[1:]  # tangents before and after each node
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    dual = (lp[:-1] + lp[1:]) / 2
    ks = np.arctan(cross / dot) / dual  # a sphere (outward normal) has ks = kp = 1/R > 0
    tn = (a + b) / 2
    tn = tn / np.sqrt(tn[:, 0] ** 2 + tn[:, 1] ** 2)[:, None]
    n_r = tn[:, 1]  # outward normal (t_z, -t_r) rotated: n = (t_z, -t_r)
    r = x[:, 0]
    kp = np.empty_like(ks)
    kp[1:-1] = n_r[1:-1] / r[1:-1]
    kp[0], kp[-1] = ks[0], ks[-1]  # poles
    area = np.empty(len(x), dtype=x.dtype)
    area[1:-1] = 2 * np.pi * r[1:-1] * (length[:-1] + length[1:]) / 2
    area[0] = np.pi * (length[0] / 2) ** 2
    area[-1] = np.pi * (length[-1] / 2) ** 2
    return length, re, ks, kp, area


def strain_rates(length, re, length_n, ren, dt):
    """(v_s, v_φ) per element: (g − gₙ)/(2Δt g) along the meridian and around the axis."""
    return (length**2 - length_n**2) / (2 * dt * length**2), (re**2 - ren**2) / (2 * dt * re**2)


def volume(x):
    r, z = x[:, 0], x[:, 1]
    return np.sum(np.pi / 3 * (z[1:] - z[:-1]) * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2))


def _even(x):
    """The polyline x with its nodes moved to equal arc length (quadratic interpolation in
    arc length through each node's neighbours), its ends kept."""
    length = np.linalg.norm(np.diff(x, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(length)])
    target = np.linspace(0.0, s[-1], len(x))
    new = np.empty_like(x)
    for q, st in enumerate(target):
        k = min(max(np.searchsorted(s, st) - 1, 1), len(x) - 2)
        ss, xs = s[k - 1 : k + 2], x[k - 1 : k + 2]
        w = [
            np.prod([(st - ss[j]) / (ss[i] - ss[j]) for j in range(3) if j != i]) for i in (0, 1, 2)
        ]
        new[q] = w[0] * xs[0] + w[1] * xs[1] + w[2] * xs[2]
    new[0], new[-1] = x[0], x[-1]
    return new


class Axi:
    def __init__(self, N, seed=0.0):
        th = np.linspace(np.pi, 0, N + 1)
        self.x = np.stack([np.sin(th), np.cos(th)], axis=1) * P["R0"]
        self.x[-1, 0] = self.x[0, 0] = 0.0
        self.x[N // 2, 1] = 0.0  # N even: the middle node is on the equator
        self.x[:, 1] += seed * np.sin(th) ** 2 * np.cos(th)  # zero at the poles and the middle
        self.V0 = volume(self.x)
        self.N = N
        self.P = 0.0
        self.ale = True
        # free coordinates: r_0..r_{N-1}, z_1..z_N
        self.free = [(k, 0) for k in range(1, N)] + [(k, 1) for k in range(N + 1) if k != N // 2]

    def terms(self, y, c):
        """The functional's contributions, attributed to nodes (element e -> its first node)."""
        length, re, ks, kp, area = geometry(y)
        Ae = 2 * np.pi * re * length
        r, z = y[:, 0], y[:, 1]
        vol = np.pi / 3 * (z[1:] - z[:-1]) * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2)
        f = P["kappa"] * (ks + kp) ** 2 * area + c["m"] * (ks - kp)
        f[:-1] += c["Ts"] * np.log(length) + c["Tp"] * np.log(re) + c["act"] * Ae - c["P"] * vol
        return f

    def coefficients(self, x, xn, dt, Pm):
        length, re, ks, kp, area = geometry(x)
        length_n, ren, ksn, kpn, _ = geometry(xn)
        Ae = 2 * np.pi * re * length
        vs, vp = strain_rates(length, re, length_n, ren, dt)
        Ts = P["eta"] * (vs - vp) + P["eta_b"] * (vs + vp)
        Tp = P["eta"] * (vp - vs) + P["eta_b"] * (vs + vp)
        ze = (xn[1:, 1] + xn[:-1, 1]) / 2  # Δμ at the start of the step, as the 3D run's
        m = area * P["eta_c"] * ((ks - ksn) - (kp - kpn)) / dt
        return {"Ts": Ae * Ts, "Tp": Ae * Tp, "act": dmu(ze), "m": m, "P": Pm}

    COLORS = 13  # residual entries reach ±5 nodes

    def _color(self, j, color):
        """The free coordinates j (0: r, 1: z) of the nodes k with k ≡ color (mod COLORS)."""
        return [i for i, (k, jj) in enumerate(self.free) if jj == j and k % self.COLORS == color]

    def residual(self, x, xn, dt, Pm):
        c = self.coefficients(x, xn, dt, Pm)
        R = np.empty(len(self.free))
        h = 1e-30
        N = self.N
        for j in (0, 1):
            for color in range(self.COLORS):
                idx = [
                    i for i, (k, jj) in enumerate(self.free) if jj == j and k % self.COLORS == color
                ]
                y = x.astype(complex)
                for i in idx:
                    y[self.free[i][0], j] += 1j * h
                d = self.terms(y, c).imag / h
                for i in idx:
                    k = self.free[i][0]
                    R[i] = d[max(0, k - 3) : min(N + 1, k + 4)].sum()
        return np.append(R, volume(x) - self.V0)

    def step(self, dt, tol=1e-8, max_it=30):
        xn = self.x.copy()
        x, Pm = self.x.copy(), self.P
        n = len(self.free)
        history = []
        for it in range(max_it):
            R = self.residual(x, xn, dt, Pm)
            if it == 0:
                R0 = np.linalg.norm(R)
            history.append(np.linalg.norm(R))
            if np.linalg.norm(R) <= tol * max(R0, 1.0) and it > 0:
                break
            J = np.zeros((n + 1, n + 1))
            eps = 1e-5
            node = np.array([k for k, _ in self.free])
            for jj in (0, 1):
                for color in range(self.COLORS):
                    idx = [
                        i
                        for i, (k, j) in enumerate(self.free)
                        if j == jj and k % self.COLORS == color
                    ]
                    y, w = x.copy(), x.copy()
                    for i in idx:
                        y[self.free[i][0], jj] += eps
                        w[self.free[i][0], jj] -= eps
                    dR = (self.residual(y, xn, dt, Pm) - self.residual(w, xn, dt, Pm)) / (2 * eps)
                    for i in idx:
                        near = np.abs(node - self.free[i][0]) <= 6
                        J[:n][near, i] = dR[:n][near]
                    # the volume row: dV/dx_i, local
                    for i in idx:
                        z = x.astype(complex)
                        z[self.free[i][0], jj] += 1e-30j
                        J[n, i] = volume(z).imag / 1e-30
            J[:, n] = (self.residual(x, xn, dt, Pm + eps) - self.residual(x, xn, dt, Pm - eps)) / (
                2 * eps
            )
            delta = np.linalg.solve(J, -R)
            for i, (k, j) in enumerate(self.free):
                x[k, j] += delta[i]
            Pm += delta[n]
        else:
            raise RuntimeError(f"the 1D step did not converge: |R| = {history}")
        self.x, self.P = x, Pm
        if self.ale:
            self.redistribute()
        return it

    def redistribute(self):
        """Each half (pole to the pinned middle node) to equal arc length."""
        m = self.N // 2
        self.x = np.vstack([_even(self.x[: m + 1])[:-1], _even(self.x[m:])])
        self.x[0, 0] = self.x[-1, 0] = 0.0


def main():
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 60
    dt = float(sys.argv[2]) if len(sys.argv) > 2 else 0.05
    t_end = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
    seed = float(sys.argv[4]) if len(sys.argv) > 4 else 1e-4
    shell, t, start = Axi(n, seed), 0.0, time.perf_counter()
    while t < t_end - 1e-9:
        its = shell.step(dt)
        t += dt
        x = shell.x
        print(
            f"t = {t:.3f}: equator radius {x[n // 2, 0]:.7f}, poles at z = {x[0, 1]:.4f}, "
            f"{x[-1, 1]:.4f}, P = {shell.P:.7f}, {its} its",
            flush=True,
        )
    print(f"{time.perf_counter() - start:.1f} s for {n} nodes")


if __name__ == "__main__":
    main()
