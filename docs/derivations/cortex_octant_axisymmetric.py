"""The cortex side by side's problem solved axisymmetrically: an independent 1D reference
(numpy only) for `fenics_active.validation.cortex_octant` (issue 13, item 3).

The 3D problem (that module's docstring; the anchor's, docs/derivations/cortex_side_by_side.md)
is symmetric about the y axis: the band ζ(y), the thickness T and the sphere are. Here the
meridian from the pole (r = 0, y = 1) to the division plane (y = 0) is a polyline of N + 1
nodes — the pole node stays on the axis, the last node in the plane y = 0 — moved by
backward Euler with the 3D code's rates and laws, element by element:

* rates v_s = (ℓ² − ℓₙ²)/(2Δt ℓ²), v_φ = (r² − rₙ²)/(2Δt r²) (r the element's mid radius);
  tensions T_s = η(v_s − v_φ) + η_b(v_s + v_φ) + γ, T_φ = η(v_φ − v_s) + η_b(v_s + v_φ) + γ,
  with η = 2μT, η_b = 6μT and the isotropic γ = ζ(y) T/2 + 2μ(k_d T − v_p), T and ζ(y) of the
  step's start (the 3D run's staggered coupling and `Activity(frame="current")`);
* node curvatures κ_s (turning angle over the dual length) and κ_φ = n_r/r carry the bending
  viscosities' moments m_s = η_c(κ̇_s − κ̇_φ) + η_cb(κ̇_s + κ̇_φ), m_φ = −η_c(κ̇_s − κ̇_φ) +
  η_cb(κ̇_s + κ̇_φ), η_c = μT³/6, η_cb = μT³/2 (≈ 1e-6: kept for fidelity, they do not
  matter at these scales);
* the volume of the half body y ≥ 0 (four octants) held by a pressure P.

The residual is the virtual work, each term the derivative of a local measure (log ℓ, log r,
area, curvatures, volume) at frozen stresses, taken by complex step; the Jacobian by central
differences, colored. Then the thickness, one value per element, moves with its element:
(T A − Tₙ Aₙ)/Δt = [v_p − k_d T + v_p H T] A with H = (κ_s + κ_φ)/2 of the new element
(backward Euler, as `chemistry.Species`). Last, the nodes slide to equal arc length (the 3D
run's ALE; the anchor remeshes) and T is remapped conservatively: the mass from the pole up
to each new node is the old cumulative mass at that arc length, so ∫ T dS is unchanged.

Departures from the 3D run, all of the discretisation: P1 meridian and P0 thickness against
P2 fields; a uniform node spacing against the 3D mesh's sizes 0.1 at the pole and 0.04 on
the rim; the remap (first order) against the 3D run's conservative transport.

Measured (2026-12-23, Δt = 0.02, backward Euler): the furrow radius reaches 0.3 at
t = 17.80, 16.18, 15.58, 15.34, 15.26 for N = 50, 100, 200, 400, 800 (the 3D run: 15.46);
N = 400 and 800 differ by ≤ 2.0e-4 up to t = 4, 1.3e-3 at t = 10, 5.1e-3 at t = 14; the 3D
run meets N = 800 to ≤ 3.4e-4 up to t = 4, 3.1e-3 at t = 10, 1.4e-2 at t = 14 (table
`CORTEX_OCTANT_AXISYMMETRIC`, case `cortex-octant`). The first step closes the furrow at
0.458 R0 per unit time with backward Euler and 0.5585 with ``--explicit``, the initial rate,
whatever Δt (N = 50); the anchor's first step: 0.558. N = 800 runs to 0.3 in 542 s (a
loaded machine). Histories in benchmarks/results/cortex_octant_axisymmetric_dt*.csv,
compared in the README's cortex side by side.

Run: python3 cortex_octant_axisymmetric.py [N] [dt] [--stop R] [--csv F] [--explicit]
"""

import argparse
import sys
import time

import numpy as np
import scipy.linalg
from cortex_axisymmetric import _even, strain_rates

P = dict(mu=1.0, T0=0.02, kd=4.0, vp=0.08, zeta_peak=20.0, zeta_basal=1.0, sigma=0.15)
SPAN = 3  # a term attributed to node i depends on nodes i - 1 ... i + 1


def zeta(y):
    band = np.exp(-(y**2) / (2 * P["sigma"] ** 2))
    return P["zeta_basal"] + (P["zeta_peak"] - P["zeta_basal"]) * band


def pad(x):
    """x with its mirror nodes: beyond the pole (−r, y), beyond the plane y = 0 (r, −y)."""
    return np.vstack([[-x[1, 0], x[1, 1]], x, [x[-2, 0], -x[-2, 1]]])


def geometry(x):
    """Element lengths and mid radii, node curvatures (κ_s, κ_φ; 1/R on a sphere) and node
    (dual) areas of the meridian x (pole first)."""
    d = np.diff(x, axis=0)
    length = np.sqrt(d[:, 0] ** 2 + d[:, 1] ** 2)
    re = (x[1:, 0] + x[:-1, 0]) / 2
    dp = np.diff(pad(x), axis=0)
    t = dp / np.sqrt(dp[:, 0] ** 2 + dp[:, 1] ** 2)[:, None]
    a, b = t[:-1], t[1:]  # the tangents before and after each node
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1]
    lp = np.sqrt(dp[:, 0] ** 2 + dp[:, 1] ** 2)
    ks = -np.arctan(cross / dot) / ((lp[:-1] + lp[1:]) / 2)  # the meridian turns clockwise
    tn = (a + b) / 2
    n_r = -tn[:, 1] / np.sqrt(tn[:, 0] ** 2 + tn[:, 1] ** 2)  # outward normal (−t_y, t_r)
    r = x[:, 0]
    kp = np.empty_like(ks)
    kp[1:] = n_r[1:] / r[1:]
    kp[0] = ks[0]  # the pole
    area = np.empty(len(x), dtype=x.dtype)
    area[1:-1] = 2 * np.pi * r[1:-1] * (length[:-1] + length[1:]) / 2
    area[0] = np.pi * (length[0] / 2) ** 2
    area[-1] = 2 * np.pi * r[-1] * length[-1] / 2
    return length, re, ks, kp, area


def areas(x):
    """The elements' areas (frusta: 2π × mid radius × length)."""
    return np.pi * (x[1:, 0] + x[:-1, 0]) * np.linalg.norm(np.diff(x, axis=0), axis=1)


def half_volume(x):
    r, y = x[:, 0], x[:, 1]
    return np.sum(np.pi / 3 * (y[:-1] - y[1:]) * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2))


def element_curvature(x):
    """H = (κ_s + κ_φ)/2 per element: κ_s the mean of its nodes', κ_φ = n_r/r of its chord."""
    length, re, ks, _, _ = geometry(x)
    d = np.diff(x, axis=0)
    return ((ks[:-1] + ks[1:]) / 2 - d[:, 1] / length / re) / 2


class Meridian:
    def __init__(self, N, explicit=False):
        th = np.linspace(0, np.pi / 2, N + 1)  # from the pole
        self.x = np.stack([np.sin(th), np.cos(th)], axis=1)
        self.x[0, 0] = self.x[-1, 1] = 0.0
        self.T = np.full(N, P["T0"])
        self.V0 = half_volume(self.x)
        self.N, self.P, self.lu, self.explicit = N, 0.0, None, explicit
        self._colorings = {}
        # the free coordinates: r of nodes 1..N, y of nodes 0..N-1
        self.free = [(k, 0) for k in range(1, N + 1)] + [(k, 1) for k in range(N)]

    def coefficients(self, x, xn, dt, Pm):
        length, re, ks, kp, area = geometry(x)
        length_n, ren, ksn, kpn, _ = geometry(xn)
        A = 2 * np.pi * re * length
        vs, vp = strain_rates(length, re, length_n, ren, dt)
        T, mu = self.T, P["mu"]
        eta, eta_b = 2 * mu * T, 6 * mu * T
        yn = (xn[1:, 1] + xn[:-1, 1]) / 2
        gamma = zeta(yn) * T / 2 + 2 * mu * (P["kd"] * T - P["vp"])
        # the bending viscosities at the nodes, from their elements' thickness
        Tn = np.concatenate([[T[0]], (T[:-1] + T[1:]) / 2, [T[-1]]])
        dev, bulk = ((ks - ksn) - (kp - kpn)) / dt, ((ks - ksn) + (kp - kpn)) / dt
        return {
            "Ts": A * (eta * (vs - vp) + eta_b * (vs + vp)),
            "Tp": A * (eta * (vp - vs) + eta_b * (vs + vp)),
            "act": gamma,
            "m_dev": area * mu * Tn**3 / 6 * dev,
            "m_bulk": area * mu * Tn**3 / 2 * bulk,
            "P": Pm,
        }

    def terms(self, y, c):
        """The functional at frozen stresses, its terms attributed to nodes (element e to its
        first node)."""
        length, re, ks, kp, _ = geometry(y)
        r, z = y[:, 0], y[:, 1]
        vol = np.pi / 3 * (z[:-1] - z[1:]) * (r[:-1] ** 2 + r[:-1] * r[1:] + r[1:] ** 2)
        f = c["m_dev"] * (ks - kp) + c["m_bulk"] * (ks + kp)
        A = 2 * np.pi * re * length
        f[:-1] += c["Ts"] * np.log(length) + c["Tp"] * np.log(re) + c["act"] * A - c["P"] * vol
        return f

    def _colored(self, colors):
        """[(coordinate j, indices into `free`, their nodes)] of the nodes k ≡ color (mod
        ``colors``), kept per ``colors``."""
        if colors not in self._colorings:
            out = []
            for j in (0, 1):
                for color in range(colors):
                    idx = [
                        i for i, (k, jj) in enumerate(self.free) if jj == j and k % colors == color
                    ]
                    if idx:
                        out.append((j, idx, [self.free[i][0] for i in idx]))
            self._colorings[colors] = out
        return self._colorings[colors]

    def residual(self, x, xn, dt, Pm):
        """The virtual work at x (``explicit``: on the surface xn of the step's start) with
        the rates from xn to x, and the volume's misfit."""
        c = self.coefficients(x, xn, dt, Pm)
        R = np.empty(len(self.free))
        h = 1e-30
        at = xn if self.explicit else x
        for j, idx, nodes in self._colored(2 * SPAN + 1):
            y = at.astype(complex)
            y[nodes, j] += 1j * h
            d = self.terms(y, c).imag / h
            for i, k in zip(idx, nodes, strict=True):
                R[i] = d[max(0, k - SPAN) : k + SPAN + 1].sum()
        return np.append(R, half_volume(x) - self.V0)

    def jacobian(self, x, xn, dt, Pm, eps=1e-6):
        n = len(self.free)
        J = np.zeros((n + 1, n + 1))
        node = np.array([k for k, _ in self.free])
        for j, idx, nodes in self._colored(4 * SPAN + 1):  # residuals reach ±2·SPAN nodes
            y, w = x.copy(), x.copy()
            y[nodes, j] += eps
            w[nodes, j] -= eps
            dR = (self.residual(y, xn, dt, Pm) - self.residual(w, xn, dt, Pm)) / (2 * eps)
            for i, k in zip(idx, nodes, strict=True):
                near = np.abs(node - k) <= 2 * SPAN
                J[:n][near, i] = dR[:n][near]
                z = x.astype(complex)
                z[k, j] += 1e-30j
                J[n, i] = half_volume(z).imag / 1e-30
        J[:, n] = (self.residual(x, xn, dt, Pm + eps) - self.residual(x, xn, dt, Pm - eps)) / (
            2 * eps
        )
        return J

    def step(self, dt, rtol=1e-9, max_it=40):
        """One step; its iterations. Backward Euler: converged when |R| has fallen by
        ``rtol`` from the residual of no motion, or by 1e-6 with an increment below 1e-9 of
        the step's motion (the round-off floor of the differenced Jacobian: N = 800 stalls
        at 1.2e-9); chord iterations, the Jacobian kept (across steps too) until an
        iteration contracts |R| by less than 4. ``explicit``: the
        velocity of the surface at the step's start, one Newton iteration of the problem
        linearised there (exact: it is linear in the velocity), the nodes moved by Δt times
        it — forward Euler in the geometry, as the anchor steps."""
        xn = self.x.copy()
        x, Pm = xn.copy(), self.P
        R = self.residual(x, xn, dt, Pm)
        scale = last = np.linalg.norm(R)
        if self.explicit:
            self.lu, max_it = None, 1
        iterations = 0
        while True:
            iterations += 1
            if self.lu is None:
                self.lu = scipy.linalg.lu_factor(self.jacobian(x, xn, dt, Pm))
            delta = scipy.linalg.lu_solve(self.lu, -R)
            for i, (k, j) in enumerate(self.free):
                x[k, j] += delta[i]
            Pm += delta[-1]
            R = self.residual(x, xn, dt, Pm)
            settled = np.abs(delta[:-1]).max() <= 1e-9 * np.abs(x - xn).max()
            if np.linalg.norm(R) <= (1e-6 if settled else rtol) * scale or self.explicit:
                break
            if iterations == max_it:
                raise RuntimeError(f"the 1D step did not converge: |R| = {np.linalg.norm(R):.3e}")
            if np.linalg.norm(R) > last / 4:
                self.lu = None
            last = np.linalg.norm(R)
        H = element_curvature(x)
        self.T = (self.T * areas(xn) / areas(x) + dt * P["vp"]) / (1 + dt * (P["kd"] - P["vp"] * H))
        self.x, self.P = x, Pm
        self.redistribute()
        return iterations

    def mass(self):
        return float(self.T @ areas(self.x))

    def redistribute(self):
        """The nodes to equal arc length along the meridian, the thickness remapped so that
        the mass from the pole to every node is the old one at its arc length."""
        x = self.x
        length = np.linalg.norm(np.diff(x, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(length)])
        M = np.concatenate([[0.0], np.cumsum(self.T * areas(x))])
        new = _even(x)
        target = np.linspace(0.0, s[-1], len(x))
        e = np.clip(np.searchsorted(s, target) - 1, 0, len(length) - 1)
        part = target - s[e]  # the frustum of element e from its first node to arc length s
        r0, r1 = x[e, 0], x[e + 1, 0]
        M_new = M[e] + self.T[e] * np.pi * part * (2 * r0 + (r1 - r0) * part / length[e])
        M_new[0], M_new[-1] = 0.0, M[-1]
        self.x, self.T = new, np.diff(M_new) / areas(new)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("N", type=int, nargs="?", default=100, help="elements")
    parser.add_argument("dt", type=float, nargs="?", default=0.02)
    parser.add_argument("--stop", type=float, default=0.3, help="furrow radius to stop at")
    parser.add_argument("--csv", help="write the history here")
    parser.add_argument("--explicit", action="store_true", help="forward Euler in the geometry")
    args = parser.parse_args()
    n, dt, r_stop, out = args.N, args.dt, args.stop, args.csv
    shell, t, start = Meridian(n, args.explicit), 0.0, time.perf_counter()
    rows = [(0.0, 1.0, 0.0, P["T0"], 0.0, 0)]
    while shell.x[-1, 0] > r_stop and t < 40:
        its = shell.step(dt)
        t += dt
        dv = half_volume(shell.x) / shell.V0 - 1
        rows.append((t, shell.x[-1, 0], shell.P, shell.T.max(), dv, its))
        if len(rows) % 50 == 0:
            print(
                f"t = {t:.3f}: furrow radius {shell.x[-1, 0]:.6f}, P = {shell.P:.6f}, "
                f"T max {shell.T.max():.5f}, volume {dv:.1e}, {its} its",
                flush=True,
            )
    print(f"radius {r_stop} at t = {t:.3f}; {time.perf_counter() - start:.1f} s for {n} elements")
    if out:
        header = "time,furrow_radius,pressure,thickness_max,volume_change,newton_its"
        command = " ".join(["cortex_octant_axisymmetric.py", *sys.argv[1:]])
        with open(out, "w") as f:
            f.write(f"# {command}: {time.perf_counter() - start:.0f} s\n")
            np.savetxt(f, rows, delimiter=",", header=header, comments="")


if __name__ == "__main__":
    main()
