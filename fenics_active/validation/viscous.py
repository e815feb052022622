"""Validation of time-dependent surfaces: growth rates of flat-membrane instabilities
(benchmarks.md S1, S2; paper labels ``FluidInstability1``, ``FluidInstability2``, appendix
``LinearStability``).

A half wavelength [0, π/q] × [0, w] of a flat surface carries the height mode h = A cos(qx)
(A = 1e-3 π/q, the linear regime); symmetry planes on all four edges make the mode exact
(periodic conditions would need dolfinx_mpc) and one pinned u_z at x = π/(2q), where the mode
vanishes, removes the free vertical translation. One backward-Euler step gives the amplitude
a1 from a0 = (z(0) - z(π/q))/2; the growth rate of the discrete linear system is then
σ = (a1 - a0)/(Δt a1), exact for a single mode whatever Δt (the naive ln(a1/a0)/Δt has an
O(σΔt) error; see benchmarks/dispersion.py). Thresholds: bisection on Δμ for σ = 0 at a
fixed q, against the root of the formula at that q.
"""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from fenics_active import compat, fields, solvers, stability
from fenics_active.boundary import Pinned, Symmetry
from fenics_active.dynamics import Flow
from fenics_active.laws import ActiveSurface, Helfrich, HookeanShell, ViscousSurface
from fenics_active.loads import NormalFriction
from fenics_active.scenes.cortex import CORTEX, cortex_ring
from fenics_active.validation import RunStats, bound, record, register
from geometries import flat

ACTIVE = ("zeta", "zeta_prime", "zeta_tilde", "zeta_c", "zeta_c_prime", "zeta_c_tilde")

# S1: every coefficient of the formula is present and non-zero
FLUID = dict(
    gamma=1.0,
    kappa=0.1,
    eta=1.0,
    eta_c=1.0,
    eta_bar=0.5,
    zeta=1.0,
    zeta_prime=0.3,
    zeta_tilde=0.2,
    zeta_c=-0.6,
    zeta_c_prime=0.1,
    zeta_c_tilde=-0.3,
)
# S2: all Hookean moduli of classes 0 and UD. The formula is the linear theory about a
# stress-free sheet, and Δμ stays ≤ 3 here ((ζ' + ζ̃)Δμ ≤ 0.1 E) for this reason, measured
# on 32 cells at A = 1e-3 L, Δμ = 150 (ζΔμ = 2E, the earlier choice that was 7 % off): a
# uniform tension adds no in-plane stiffness (ζ alone: σ within 1e-5 of the formula at
# q = 1, 2, 3). The curvature-dependent tensions ζ', ζ̃ turn curvature into in-plane strain,
# ε ≈ (ζ' + ζ̃)Δμ C/E, with a gain of 3 at ζ'Δμ = 3E: 2 % strain for a height mode that is
# itself linear, so the rate is off by O(ε) (ζ' alone, q = 2: 12 %, 4.1 %, 0.6 % at
# A = 3e-3, 1e-3, 1e-4 L; at 1e-4 L, 0.2–1.0 % at q = 3 … 1 on 64 cells).
ELASTIC = dict(
    E1=10.0,
    E2=5.0,
    F1=0.05,
    F2=0.02,
    G1=0.03,
    G2=0.01,
    K1=0.2,
    K2=0.1,
    xi=1.0,
    zeta=0.2,
    zeta_prime=0.3,
    zeta_tilde=0.2,
    zeta_c=-0.6,
    zeta_c_prime=0.1,
    zeta_c_tilde=-0.3,
)


def fluid_rate(q, dmu, p=FLUID):
    """σ(q) of S1 (η_b = η_cb = η̄_b = 0)."""
    bracket = (
        2 * p["kappa"]
        + (p["zeta_c_tilde"] + p["zeta_c_prime"]) * dmu
        + p["eta_bar"] * (p["zeta_c"] - p["zeta_prime"] - p["zeta_tilde"]) * dmu / p["eta"]
    )
    num = (p["gamma"] + p["zeta"] * dmu) * q**2 + bracket * q**4
    return -num / ((p["eta_c"] - p["eta_bar"] ** 2 / p["eta"]) * q**4)


def elastic_rate(q, dmu, p=ELASTIC):
    """σ(q) of S2: ξσ = -ζΔμ q² - [F + (ζ'_c + ζ̃_c)Δμ - (K/E)(G + (ζ' + ζ̃ - ζ_c)Δμ)] q⁴."""
    F, K = p["F1"] + p["F2"], p["K1"] + p["K2"]
    E, G = p["E1"] + p["E2"], p["G1"] + p["G2"]
    bracket = (
        F
        + (p["zeta_c_prime"] + p["zeta_c_tilde"]) * dmu
        - K / E * (G + (p["zeta_prime"] + p["zeta_tilde"] - p["zeta_c"]) * dmu)
    )
    return -(p["zeta"] * dmu * q**2 + bracket * q**4) / p["xi"]


class ModeRun:
    """One height mode of wavenumber q on a strip of nx × 2 second-order cells."""

    def __init__(self, kind, q, nx, dt, dmu=0.0, amplitude=1e-3, comm=None):
        self.q, self.dt = q, dt
        self.L = np.pi / q
        self.W = 2 * self.L / nx
        A, L = amplitude * self.L, self.L
        comm = comm or MPI.COMM_WORLD
        height = lambda x: A * np.cos(q * x)  # noqa: E731
        bcs = [
            Symmetry(flat.LEFT, 0),
            Symmetry(flat.RIGHT, 0),
            Symmetry(flat.BOTTOM, 1),
            Symmetry(flat.TOP, 1),
            Pinned((L / 2, 0.0, 0.0), (2,)),
        ]
        p = FLUID if kind == "fluid" else ELASTIC
        self.active = ActiveSurface(float(dmu), **{k: p[k] for k in ACTIVE})
        if kind == "fluid":
            surface = flat.rectangle(
                L, self.W, nx, 2, order=2, comm=comm, mapping=lambda x, y: (x, y, height(x))
            )
            laws = [
                ViscousSurface(eta=p["eta"], eta_c=p["eta_c"], eta_bar=p["eta_bar"]),
                Helfrich(gamma=p["gamma"], kappa=p["kappa"]),
                self.active,
            ]
            self.flow = Flow(surface, laws, dt, boundary=bcs)
        else:  # flat rest surface, perturbed start
            # one-way diagonals, the mesh S2 was validated on: alternating ones put the
            # coarse tension threshold at 6.8 % from the formula instead of 2.2 % (32 cells)
            surface = flat.rectangle(L, self.W, nx, 2, order=1, comm=comm, diagonals="left")
            moduli = {k: p[k] for k in ("E1", "E2", "F1", "F2", "G1", "G2", "K1", "K2")}
            self.flow = Flow(
                surface,
                [HookeanShell(**moduli), self.active],
                dt,
                boundary=bcs,
                loads=[NormalFriction(p["xi"])],
                initial=lambda x: np.stack([x[0], x[1], height(x[0])]),
            )

    def amplitude(self, field=None) -> float:
        """Half the height difference of ``field`` (default the position) between the ends."""
        field = self.flow.x if field is None else field
        z = [fields.evaluate(field, (x, self.W / 2, 0.0))[2] for x in (0.0, self.L)]
        return (z[0] - z[1]) / 2

    def rate(self, dmu):
        """(σ from one backward-Euler step, naive ln(a1/a0)/Δt, SNES iterations), with Δt
        the step the flow took (halved if a solve failed), not the nominal one."""
        self.flow.reset()
        self.active.set(dmu)
        a0 = self.amplitude()
        rec = self.flow.step()
        a1 = self.amplitude()
        return (a1 - a0) / (rec.dt * a1), np.log(a1 / a0) / rec.dt, rec.iterations

    def resolution(self, sigma) -> float:
        """The change of the step's σ that rounding the positions x can cause, to first
        order: the step solves (K + D/Δt) Δx = −R(x) with R's error δR = K δx,
        |δx| ≤ u|x|, and with the mode's left and right eigenvectors ψ, φ (−Kφ = σDφ, φ of
        unit amplitude; `stability.left_vector`) its amplitude moves by
        δa = −Δt ψᵀδR / ((1 − σΔt) ψᵀDφ), so

            ρ = u |ψ|ᵀ|K||x| / (|1 − σΔt| |a₁| |ψᵀDφ|).

        The amplitude is 1e-3 L and grows by |σ|Δt of itself in a step of positions of
        size L: on the coarse S2 strip ρ ≈ 1e-7 of σ (measured gaps between 1 and 3 ranks
        up to 0.025 ρ). Call after `rate`, at the state it reached."""
        K, D = stability.flow_pencil(self.flow)
        K.scale(-1.0)
        spectrum = stability.solve_pencil(K, D, 1, sigma)
        value = spectrum.values[0].real
        mode = stability.as_function(spectrum.vectors[0], self.flow.problem.V)
        phi = compat.petsc_vec(mode)
        psi = stability.left_vector(K, D, value, phi)
        dissipation = abs(stability.bilinear_form(D, psi, phi) / self.amplitude(mode))
        psi.abs()
        x = compat.petsc_vec(self.flow.x).copy()
        x.abs()
        stiffness = stability.absolute_form(K, psi, x)
        dt, a1 = float(self.flow.dt.value), abs(self.amplitude())
        return float(stability.ROUNDOFF * stiffness / (abs(1 - sigma * dt) * a1 * dissipation))


def _bisect(run, lo, hi, rtol, stats):
    """Δμ in [lo, hi] where the numerical σ changes sign, to rtol of the bracket end."""
    s_lo = run.rate(lo)[0]
    for _ in range(60):
        mid = (lo + hi) / 2
        s_mid, _, its = run.rate(mid)
        stats.iterations += its
        if np.sign(s_mid) == np.sign(s_lo):
            lo, s_lo = mid, s_mid
        else:
            hi = mid
        if abs(hi - lo) < rtol * abs(mid):
            break
    return (lo + hi) / 2


def _dispersion(kind, level, regimes, thresholds, exact, tol, dt=0.01, cells=(16, 8)):
    """Growth rates in each regime and thresholds; records against the formula."""
    nx = cells[0] if level == "full" else cells[1]
    case = f"flat-{kind}-dispersion"
    records = []
    log = solvers.root_print(MPI.COMM_WORLD)
    for name, dmu, qs in regimes:
        for q in qs:
            stats = RunStats()
            run = ModeRun(kind, q, nx, dt, dmu)
            sigma, _, its = run.rate(dmu)
            assert abs(exact(q, dmu)) * dt < 0.5, "backward Euler needs |σ| Δt < 1"
            stats.iterations, stats.dofs = its, run.flow.problem.solver.dofs
            stats.stop()
            log(f"  {name}: q = {q}, Δμ = {dmu}: σ = {sigma:.6g} (exact {exact(q, dmu):.6g})")
            rho = run.resolution(sigma)
            quantity, reference = f"sigma {name} q={q:g}", exact(q, dmu)
            records.append(record(case, quantity, sigma, reference, tol, stats, resolution=rho))
    for name, q, lo, hi, root in thresholds:
        stats = RunStats()
        run = ModeRun(kind, q, nx, dt)
        found = _bisect(run, lo, hi, 1e-3, stats)
        stats.dofs = run.flow.problem.solver.dofs
        stats.stop()
        log(f"  threshold {name} at q = {q}: Δμ* = {found:.6g} (exact {root:.6g})")
        records.append(record(case, f"threshold {name} q={q:g}", found, root, tol, stats))
    return records


def _root(rate, q, lo, hi):
    """Δμ with rate(q, Δμ) = 0 (the formula is linear in Δμ at fixed q)."""
    a, b = rate(q, lo), rate(q, hi)
    return lo - a * (hi - lo) / (b - a)


@register("flat-fluid-dispersion")
def flat_fluid_dispersion(level: str):
    """S1 growth rates at three q per regime, thresholds by bisection; ≤ 2 % (coarse 3 %)."""
    regimes = [
        ("stable", 0.0, (1.0, 2.0, 3.0)),
        ("tension-unstable", -2.0, (0.25, 0.4, 0.55)),
        ("bending-unstable", 1.5, (2.0, 3.0, 4.0)),
    ]
    thresholds = [
        ("tension", 0.5, -3.0, 0.0, _root(fluid_rate, 0.5, -3.0, 0.0)),
        ("bending", 2.0, 0.0, 3.0, _root(fluid_rate, 2.0, 0.0, 3.0)),
    ]
    return _dispersion(
        "fluid", level, regimes, thresholds, fluid_rate, 0.02 if level == "full" else 0.03
    )


@register("flat-elastic-dispersion")
def flat_elastic_dispersion(level: str):
    """S2 growth rates at three q per regime, thresholds by bisection; ≤ 2 % (coarse 3 %).

    What it checks: a flat mode sees the moduli and active coefficients only through the
    sums of the formula (`elastic_rate`), E1 + E2, F1 + F2, G1 + G2, K1 + K2, ζ' + ζ̃ and
    ζ'_c + ζ̃_c (and ζ, ζ_c, ξ), never one member of a sum alone: ζ' + 0.1, ζ̃ − 0.1 leaves
    every rate unchanged. Within the sums G is weakly seen: K G/E = 8e-4 against F = 0.07
    in the q⁴ bracket, and flipping the sign of G1 and G2 moves the rates by 0.2–3.3 % (most in
    the stable regime, 2.4–3.3 %, just above the tolerance). Separating E1 from E2 or ζ'
    from ζ̃ needs another base state (a curved shell, an in-plane mode), not done here."""
    regimes = [
        ("stable", 0.1, (1.0, 2.0, 3.0)),
        ("tension-unstable", -0.5, (0.3, 0.45, 0.6)),
        ("bending-unstable", 3.0, (1.5, 2.0, 3.0)),
    ]
    thresholds = [
        ("tension", 0.5, -1.0, 0.05, _root(elastic_rate, 0.5, -1.0, 0.05)),
        ("bending", 2.0, 0.05, 3.0, _root(elastic_rate, 2.0, 0.05, 3.0)),
    ]
    return _dispersion(
        "elastic",
        level,
        regimes,
        thresholds,
        elastic_rate,
        0.02 if level == "full" else 0.03,
        dt=1e-3,
        cells=(64, 32),
    )


# The axisymmetric solution of the same problem (docs/derivations/cortex_axisymmetric.py,
# N = 240 nodes on the meridian, Δt = 0.05 as the 3D run's first phase, Δμ at the start of
# each step as `patterns.Activity(frame="current")`): {t: (equator radius, pressure)}.
# N = 120 moves them by ≤ 3e-5 (radius) and 6e-5 (pressure).
CORTEX_AXISYMMETRIC = {
    0.5: (0.9030506, 3.0495390),
    1.0: (0.8773802, 3.0135461),
    1.5: (0.8676047, 2.9998641),
    2.0: (0.8634022, 2.9939766),
}


@register("cortex-ring")
def cortex_ring_case(level: str):
    """The ALE run reaches a furrow radius ≤ 0.3 R0 without a mesh failure (coarse: h = 0.25,
    full: h = 0.15). The volume is exact after each material step; the tangential
    redistribution changes it at second order (bound 1e-3, measured in the note).

    Against the axisymmetric solution of the same problem (docs/derivations/
    cortex_axisymmetric.py, `CORTEX_AXISYMMETRIC`), with the same time steps (Δt = 0.05 up
    to the last time compared, then growing): the equator radius and the pressure at
    t = 0.5, 1, 1.5, 2, each ≤ 1 % (full; coarse: t = 0.5 and 1, ≤ 2 %, for its mesh seeds
    the mode below earlier: at t = 2 its radius is 2.5 % off). That solution stalls at
    0.860 R0 with this Δt (0.855 as Δt → 0) with the two halves alike; the state is unstable
    to an up–down asymmetric mode (rate ≈ 0.5), and the furrow closes only as one half
    drains into the other. This run leaves the symmetric path the same way but earlier (its
    mesh seeds the mode, t ≈ 4 at h = 0.15) and with a cross-section that is not
    axisymmetric, so the bound is reached after a symmetry breaking whose onset depends on
    the mesh: no reference is compared after t = 2."""
    from fenics_active.dynamics import MeshQualityError, TimeStepError

    h, tol, times = (
        (0.15, 1e-2, (0.5, 1.0, 1.5, 2.0)) if level == "full" else (0.25, 2e-2, (0.5, 1.0))
    )
    stats = RunStats()
    try:
        log = solvers.root_print(MPI.COMM_WORLD)
        flow, history = cortex_ring(h, log=log, fixed_dt_until=times[-1])
        radius = history[-1].furrow_radius
    except (MeshQualityError, TimeStepError) as error:
        flow, history, radius = None, [], np.inf
        solvers.root_print(MPI.COMM_WORLD)(f"  cortex-ring failed: {error}")
    if flow is not None:
        stats.iterations = sum(r.iterations for r in flow.history)
        stats.dofs = flow.problem.solver.dofs
    stats.stop()
    drift = max((abs(s.volume_change) for s in history), default=np.inf)
    out = [
        bound("cortex-ring", "furrow radius / R0 (bound 0.3)", radius, CORTEX["target"], stats),
        bound("cortex-ring", "max relative volume change (bound 1e-3)", drift, 1e-3, stats),
    ]
    at = {round(s.time, 9): s for s in history}
    for t in times:
        r_axi, p_axi = CORTEX_AXISYMMETRIC[t]
        state = at.get(t)
        r, pressure = (state.equator_radius, state.pressure) if state else (np.nan, np.nan)
        name = f"at t = {t:g} (axisymmetric reference)"
        out.append(record("cortex-ring", f"equator radius {name}", r, r_axi, tol, stats))
        out.append(record("cortex-ring", f"pressure {name}", pressure, p_axi, tol, stats))
    return out


# The vesicle of `benchmarks/cost.py`: a passive viscous vesicle (Helfrich γ, κ; viscosities
# η, η_b, η_c) started as a prolate ellipsoid at fixed enclosed volume, moved by ALE.
VESICLE = dict(a=1.0, c=1.4, gamma=1.0, kappa=1.0, eta=1.0, eta_b=1.0, eta_c=0.1)


def vesicle(h, comm=None, dt=0.05, t_end=10.0, log=None):
    """(flow, [(t, bending energy / 16πκ, area / sphere area)]) of the relaxing vesicle."""
    from fenics_active import compat
    from fenics_active.constraints import EnclosedVolume
    from geometries import closed

    p = VESICLE
    comm = comm or MPI.COMM_WORLD
    surface = closed.ellipsoid(p["a"], p["a"], p["c"], h=h, order=2, comm=comm)
    pins = [
        Pinned((p["a"], 0, 0), (1, 2)),
        Pinned((-p["a"], 0, 0), (1, 2)),
        Pinned((0, p["a"], 0), (0, 2)),
    ]
    laws = [
        ViscousSurface(eta=p["eta"], eta_b=p["eta_b"], eta_c=p["eta_c"]),
        Helfrich(gamma=p["gamma"], kappa=p["kappa"]),
    ]
    volume = EnclosedVolume()
    flow = Flow(
        surface, laws, dt, boundary=pins, constraints=[volume], max_dt=1.0, mesh_motion="ale"
    )
    state, dx = flow.problem.state, flow.problem.measures.dx
    area_form = compat.form(state.ref.area_ratio * dx)
    sphere_area = 4 * np.pi * (3 * volume.target / (4 * np.pi)) ** (2 / 3)
    history = []

    def measure(flow, record=None):
        area = comm.allreduce(compat.assemble_scalar(area_form), op=MPI.SUM)
        energy = p["kappa"] * fields.curvature_energy(state.ref)
        history.append((flow.time, energy / (16 * np.pi * p["kappa"]), area / sphere_area))
        if log:
            log(
                f"  t = {flow.time:.4g}: E/16πκ = {history[-1][1]:.6f}, "
                f"area / sphere's = {history[-1][2]:.6f}"
            )

    measure(flow)
    flow.run(t_end, on_step=measure, log=log)
    return flow, history


# helfrich-bending: a tube of Helfrich fluid (paper's f = γ + κ (C_k^k)², appendix
# ``PassiveMembrane``) held at fixed length. Per unit length its energy is
# e(r) = 2π (γ r + κ / r), so the equilibrium radius is r* = √(κ/γ) (the tether radius
# √(κ_H / 2σ) of the usual convention, κ_H = 2κ, σ = γ) and the tether force is
# e(r*) = 4π √(γκ). A uniform radial rate ṙ dissipates 2πr [(η + η_b)(ṙ/r)² +
# (η_c + η_cb)(ṙ/r²)²] per length (v_θ^θ = ṙ/r, Ċ_θ^θ = ∓ṙ/r²), so the radius relaxes by
# ṙ = −(γ − κ/r²) / ((η + η_b)/r + (η_c + η_cb)/r³), at the rate
# λ = (2κ/r*³) / ((η + η_b)/r* + (η_c + η_cb)/r*³) near r*.
# κ_g and C0 do not move r*: the Gaussian curvature of a tube vanishes and C0 adds the
# constant −8πκC0 to e(r) (it changes the tether force, not the radius). The rate checks
# the sums η + η_b and η_c + η_cb, not each viscosity.
TUBE = dict(gamma=1.0, kappa=0.25, eta=1.0, eta_b=1.0, eta_c=0.1, r0=1.0)


def tube_exact() -> tuple[float, float]:
    """(r*, λ) of the tube (see above)."""
    p = TUBE
    r = np.sqrt(p["kappa"] / p["gamma"])
    return r, (2 * p["kappa"] / r**3) / ((p["eta"] + p["eta_b"]) / r + p["eta_c"] / r**3)


def tube_radius(n: int, t_end: float, comm=None, log=None, dt=0.1, max_dt=0.1, mesh_motion="ale"):
    """(flow, [(t, mean radius over the nodes)]) of the quarter tube of initial radius r0
    on ``n`` cells around, one cell long: symmetry planes on all four edges make the uniform
    tube exact. Before the fluid's kinks were penalised against zero, with the penalty's cell
    size taken from the present cells' altitudes (`forms`, `dynamics.Flow`), this flow failed
    where a long one should not (8 cells): from 1.2 r* it drifted through r* with a ripple
    and stalled at t ≈ 9.8 (ALE) or 11 (Lagrangian); from 1.5 r* Newton failed at t = 3.8.
    Now it runs from 2 r* with Lagrangian nodes or ALE, Δt = 0.1 or growing to 2; from
    4 r* (cells flattened 4 : 1 on the way) it still stalls, at t = 8."""
    from geometries.curved import cylinder_sector

    p = TUBE
    comm = comm or MPI.COMM_WORLD
    length = p["r0"] * np.pi / 2 / n
    surface = cylinder_sector(p["r0"], length, (0.0, np.pi / 2), n, 1, order=2, comm=comm)
    planes = [
        Symmetry(flat.LEFT, 0),
        Symmetry(flat.RIGHT, 2),
        Symmetry(flat.BOTTOM, 1),
        Symmetry(flat.TOP, 1),
    ]
    laws = [
        ViscousSurface(eta=p["eta"], eta_b=p["eta_b"], eta_c=p["eta_c"]),
        Helfrich(gamma=p["gamma"], kappa=p["kappa"]),
    ]
    flow = Flow(
        surface,
        laws,
        dt,
        boundary=planes,
        max_dt=max_dt,
        mesh_motion=mesh_motion,
    )
    owned = flow.x.function_space.dofmap.index_map.size_local
    count = comm.allreduce(owned, op=MPI.SUM)
    history = []

    def measure(flow, record=None):
        x = flow.x.x.array.reshape(-1, 3)[:owned]
        radius = comm.allreduce(np.hypot(x[:, 0], x[:, 2]).sum(), op=MPI.SUM) / count
        history.append((flow.time, radius))

    measure(flow)
    flow.run(t_end, on_step=measure, log=log)
    return flow, history


def _relaxation_rate(history, final):
    """λ of backward Euler from three successive radii, without r_∞: with e = r − r_∞,
    e_{n+1} = e_n / (1 + λ Δt_n), so d_n = r_n − r_{n+1} = λ Δt_n e_{n+1} and
    λ = (d_n Δt_{n+1} / (d_{n+1} Δt_n) − 1) / Δt_{n+1} (exact for a linear relaxation,
    whatever Δt); taken at the first step within 1e-3 r_∞ of the final radius."""
    for (t0, r0), (t1, r1), (t2, r2) in zip(history, history[1:], history[2:], strict=False):
        if abs(r1 - final) < 1e-3 * final:
            dt0, dt1 = t1 - t0, t2 - t1
            return ((r0 - r1) * dt1 / ((r1 - r2) * dt0) - 1) / dt1
    return np.nan


@register("helfrich-bending")
def helfrich_bending(level: str):
    """The Helfrich tube (above): relaxed radius against √(κ/γ) (full: 16 cells around,
    ≤ 1e-3; coarse: 8 cells, 5e-3) and the relaxation rate near it against λ (5e-3: the
    rate is taken at an amplitude of 1e-3 r*, and at the discrete radius). The tube starts
    at twice r*, so its cells shrink to half their width on the way."""
    n, tol = (16, 1e-3) if level == "full" else (8, 5e-3)
    stats = RunStats()
    flow, history = tube_radius(n, 15.0, log=solvers.root_print(MPI.COMM_WORLD))
    stats.iterations = sum(r.iterations for r in flow.history)
    stats.dofs = flow.problem.solver.dofs
    stats.stop()
    radius, rate = tube_exact()
    final = history[-1][1]
    return [
        record(
            "helfrich-bending", "tube radius (exact sqrt(kappa/gamma))", final, radius, tol, stats
        ),
        record(
            "helfrich-bending",
            "relaxation rate near r* (exact linear rate)",
            _relaxation_rate(history, final),
            rate,
            5e-3,
            stats,
        ),
    ]
