"""Validation of `fenics_active.stability`: the S1 and S2 dispersion relations from spectra,
the critical activity of a flat active sheet, and the classical buckling load of an axially
compressed cylinder.

The flat strips are those of `validation.viscous` with the mode family built in: a strip
[0, L] × [0, W] whose edge conditions make every height mode of one family an exact
eigenmode, so that one spectrum holds the whole dispersion relation.

- Elastic (S2): symmetry planes on all four edges; the modes are cos(mπx/L), m = 1, 2, …
  (m = 0, the free vertical translation, has σ = 0 under the normal friction).
- Fluid (S1): the same planes and u_z pinned at one node at x = L/2: the vertical
  translation is neutral in K and D alike (a singular pencil), and the pin removes it where
  every odd mode cos(mπx/L), m = 1, 3, 5, …, vanishes; those stay exact (the even ones are
  perturbed by the pin and not compared). An antisymmetry plane at x = L instead (u_z = 0,
  u_x free) leaves the tension unbalanced there: the flat strip is then not at rest.

A mode is identified by its height profile: the share of the nodal u_z in one cosine of
the family (≥ 0.999) and the share of u_z in the whole eigenvector (≥ 1e-3: the fluid's
neutral in-plane modes carry none; its height modes in the bending-unstable regime carry
large in-plane flows, down to 1 % of the norm in u_z). A fluid surface has a cluster of neutral
modes at σ = 0 and a band of in-plane modes; each height mode is looked for with the
shift at its formula value (spectrum slicing: the target steers the solver, the mode shape
decides the wavenumber, the eigenvalue is the computed one). Errors are relative to the
sum of the magnitudes of the formula's two terms (the q² and the q⁴ term), the honest scale
of a rate that crosses zero between them.
"""

from __future__ import annotations

import dolfinx
import numpy as np
from mpi4py import MPI

from fenics_active import solvers, stability
from fenics_active.boundary import Pinned, Symmetry
from fenics_active.dynamics import Flow
from fenics_active.laws import ActiveSurface, Helfrich, HookeanShell, ViscousSurface
from fenics_active.loads import NormalFriction
from fenics_active.validation import Record, RunStats, record, register
from fenics_active.validation.viscous import ACTIVE, ELASTIC, FLUID, elastic_rate, fluid_rate
from geometries import flat

SHARE, HEIGHT = 0.999, 1e-3  # identification thresholds (module docstring)
NEAREST = (8, 24, 48)  # eigenvalues computed about each shift of the fluid, tried in turn
# the elastic strip's shift: its free vertical translation has σ = 0 exactly, and a shift at
# an eigenvalue would factorise a singular matrix
BESIDE_ZERO = -1e-2


class AcrossHeld:
    """u_y = 0 at every node: the strip's motion stays in the x–z plane. The exact modes
    have no u_y, and a strip two cells wide otherwise carries a band of under-resolved
    across-width modes (σ ≈ −0.7 for S1 at any nx: u_y-dominated) in which the fluid's
    height modes near that band hide."""

    tag = None
    prescribes_rotation = False

    def dirichlet(self, V, surface):
        Vy, _ = V.sub(1).collapse()
        everywhere = lambda x: np.full(x.shape[1], True)  # noqa: E731
        dofs = dolfinx.fem.locate_dofs_geometrical((V.sub(1), Vy), everywhere)
        return [dolfinx.fem.dirichletbc(dolfinx.default_scalar_type(0.0), dofs[0], V.sub(1))]


class Strip:
    """A flat strip of nx × 2 cells whose height modes of one family are exact (module
    docstring); ``kind`` "fluid" (S1 laws) or "elastic" (S2 laws)."""

    def __init__(self, kind, length, nx, dmu=0.0, comm=None, pinned=None):
        comm = comm or MPI.COMM_WORLD
        self.kind, self.L = kind, length
        W = 2 * length / nx
        pinned = kind == "fluid" if pinned is None else pinned
        self.active = ActiveSurface(float(dmu), **{k: _params(kind)[k] for k in ACTIVE})
        ends = [Symmetry(flat.LEFT, 0), Symmetry(flat.BOTTOM, 1), Symmetry(flat.TOP, 1)]
        if kind == "fluid":
            p = FLUID
            surface = flat.rectangle(length, W, nx, 2, order=2, comm=comm)
            laws = [
                ViscousSurface(eta=p["eta"], eta_c=p["eta_c"], eta_bar=p["eta_bar"]),
                Helfrich(gamma=p["gamma"], kappa=p["kappa"]),
                self.active,
            ]
            boundary = [*ends, Symmetry(flat.RIGHT, 0), AcrossHeld()]
            self.flow = Flow(surface, laws, 0.01, boundary=boundary + self._pin(pinned))
        else:
            p = ELASTIC
            surface = flat.rectangle(length, W, nx, 2, order=1, comm=comm, diagonals="left")
            moduli = {k: p[k] for k in ("E1", "E2", "F1", "F2", "G1", "G2", "K1", "K2")}
            self.flow = Flow(
                surface,
                [HookeanShell(**moduli), self.active],
                1e-3,
                boundary=[*ends, Symmetry(flat.RIGHT, 0), *self._pin(pinned)],
                loads=[NormalFriction(p["xi"])],
            )
        step = 2 if pinned else 1
        self.modes = lambda count: step * np.arange(count) + 1
        V = self.flow.problem.V
        self._x = V.tabulate_dof_coordinates()[: V.dofmap.index_map.size_local, 0]
        self.comm = comm

    def rates(self, modes, count=None, resolution=False) -> dict:
        """{m: σ} of the first ``modes`` modes among the ``count`` (default modes + 6) rates
        nearest `BESIDE_ZERO` (elastic strips: no neutral cluster); with ``resolution``
        {m: (σ, its round-off sensitivity)} (`stability.solve_pencil`)."""
        wanted, found = self.modes(modes), {}
        n = count or modes + 6
        spectrum = stability.growth_rates(self.flow, n, BESIDE_ZERO, resolution=resolution)
        rho = spectrum.resolution if resolution else [None] * len(spectrum.values)
        for value, vector, r in zip(spectrum.values, spectrum.vectors, rho, strict=True):
            m = self.identify(vector, int(wanted[-1]) + 10)
            if m in wanted and m not in found:
                found[m] = (value.real, r) if resolution else value.real
        return found

    def _pin(self, pinned):
        """u_z held at one node at x = L/2, where every odd mode vanishes: the free vertical
        translation is removed and the odd modes stay exact."""
        return [Pinned((self.L / 2, 0.0, 0.0), (2,))] if pinned else []

    def wavenumber(self, m) -> float:
        return m * np.pi / self.L

    def identify(self, vector, modes) -> int | None:
        """The mode number of the family whose cosine holds the eigenvector's height, or
        None (thresholds `SHARE`, `HEIGHT`)."""
        a = vector.array.reshape(-1, 3)
        w, comm = a[:, 2], self.comm
        basis = np.cos(np.outer(np.arange(modes), np.pi * self._x / self.L))
        # without the vertical translation (σ = 0 under friction): a mode at its threshold
        # is degenerate with it, and the eigenvector any mixture of the two
        count = comm.allreduce(w.size, op=MPI.SUM)
        w = w - comm.allreduce(float(w.sum()), op=MPI.SUM) / count
        basis = basis - comm.allreduce(basis.sum(axis=1), op=MPI.SUM)[:, None] / count
        c = comm.allreduce(basis @ w, op=MPI.SUM)
        n = comm.allreduce(np.einsum("ij,ij->i", basis, basis), op=MPI.SUM)
        ww = comm.allreduce(float(w @ w), op=MPI.SUM)
        total = comm.allreduce(float(np.sum(a * a)), op=MPI.SUM)
        if ww <= 1e-24 * total:  # no height (the translation itself, in-plane modes)
            return None
        share = np.zeros_like(c)
        share[1:] = c[1:] ** 2 / (n[1:] * ww)  # m = 0 is the translation: not a mode
        m = int(np.argmax(share))
        return m if share[m] >= SHARE and ww >= HEIGHT * total else None


def _params(kind):
    return FLUID if kind == "fluid" else ELASTIC


def _terms(kind, q, dmu):
    """The magnitudes of the q² and q⁴ terms of the formula's numerator, over its
    denominator: the scale of a rate's error."""
    if kind == "fluid":
        p = FLUID
        eff = p["eta_c"] - p["eta_bar"] ** 2 / p["eta"]
        q2 = abs(p["gamma"] + p["zeta"] * dmu) * q**2
        q4 = abs(fluid_rate(q, dmu) * eff * q**4 + (p["gamma"] + p["zeta"] * dmu) * q**2)
        return (q2 + q4) / (eff * q**4)
    p = ELASTIC
    q2 = abs(p["zeta"] * dmu) * q**2
    q4 = abs(-elastic_rate(q, dmu) * p["xi"] - p["zeta"] * dmu * q**2)
    return (q2 + q4) / p["xi"]


def _shifted(strip, K, D, count, target, m, top, log):
    """(σ, its round-off sensitivity) of mode m among the ``count`` eigenvalues of
    −Kφ = σDφ nearest ``target``, or None (not identified, or SLEPc did not converge)."""
    try:
        spectrum = stability.solve_pencil(K, D, count, target)
    except RuntimeError as err:
        log and log(f"  q = {strip.wavenumber(m):.3g}: {err}")
        return None
    for value, vector in zip(spectrum.values, spectrum.vectors, strict=True):
        if strip.identify(vector, top) == m:
            return value.real, stability.sensitivity(K, D, value, vector)
    return None


def dispersion(kind, dmu, modes, nx, length, log=None):
    """[(q, computed σ, formula σ, scale, σ's round-off sensitivity)] for the first
    ``modes`` height modes of the strip at activity ``dmu``, and the RunStats."""
    exact = fluid_rate if kind == "fluid" else elastic_rate
    stats = RunStats()
    strip = Strip(kind, length, nx, dmu)
    stats.dofs = strip.flow.problem.solver.dofs
    found, wanted = {}, strip.modes(modes)
    top = int(wanted[-1]) + 10  # the cosines an eigenvector is compared with
    if kind == "elastic":  # no neutral cluster: one spectrum about 0 holds every mode
        found = strip.rates(modes, resolution=True)
    else:  # one shift per mode, at its formula value (module docstring)
        K, D = stability.flow_pencil(strip.flow)
        K.scale(-1.0)
        for m in wanted:
            target = exact(strip.wavenumber(m), dmu)
            for count in NEAREST:  # few first (fast), more where the band crowds the mode
                shifted = _shifted(strip, K, D, count, target, m, top, log)
                if shifted is not None:
                    found[m] = shifted
                    break
    stats.stop()
    rows = []
    for m in wanted:
        q = strip.wavenumber(m)
        sigma, rho = found.get(m, (np.nan, 0.0))
        rows.append((q, sigma, exact(q, dmu), _terms(kind, q, dmu), rho))
    if log:
        count = f"{len(found)} of {len(rows)}"
        log(f"  {kind} Δμ = {dmu}: {count} modes identified, {stats.wall_s:.2f} s")
    return rows, stats


REGIMES = {
    "fluid": [("stable", 0.0), ("tension-unstable", -2.0), ("bending-unstable", 1.5)],
    "elastic": [("stable", 0.1), ("tension-unstable", -0.5), ("bending-unstable", 3.0)],
}


@register("stability-dispersion")
def stability_dispersion(level: str):
    """S1 and S2 from spectra, in each of three regimes (stable, tension- and bending-
    unstable: the regimes of flat-*-dispersion), 32 cells per π: the elastic strip's 24
    modes q = 0.2 … 4.8 (L = 5π, 48 cells per π) from one spectrum each, ≤ 2 % of the
    formula's scale; the fluid's 24 odd modes q = 0.1 … 4.7 (L = 10π) one shift each, at
    least 20 of them identified (a band of across-width modes hides the others: module
    docstring) and each identified one ≤ 2 %. Coarse: 20 elastic modes on 32 cells per π
    and the fluid's stable regime on 16, at least 16 of 20 identified, 3 %."""
    modes, tol = (24, 0.02) if level == "full" else (20, 0.03)
    log = solvers.root_print(MPI.COMM_WORLD)
    records = []
    plan = [("fluid", 10 * np.pi, 32 if level == "full" else 16)]
    plan.append(("elastic", 5 * np.pi, 48 if level == "full" else 32))
    for kind, length, cells in plan:
        regimes = REGIMES[kind] if level == "full" or kind == "elastic" else REGIMES[kind][:1]
        for name, dmu in regimes:
            nx = round(cells * length / np.pi)
            rows, stats = dispersion(kind, dmu, modes, nx, length, log)
            for q, value, exact, scale, rho in rows:
                if np.isnan(value):  # not identified: counted below, not compared
                    continue
                quantity = f"{kind} sigma {name} q={q:.3g}"
                records.append(
                    record("stability-dispersion", quantity, value, exact, tol, stats, scale, rho)
                )
            missing = sum(np.isnan(r[1]) for r in rows)
            least = modes - 4
            quantity = f"{kind} {name}: modes not identified (of {modes}, at most {modes - least})"
            records.append(
                _at_most("stability-dispersion", quantity, missing, modes - least, stats)
            )
    return records


def _at_most(case, quantity, count, limit, stats):
    """A count with an upper bound (``bound`` divides by the limit: 0 allowed here)."""
    return Record(
        case,
        quantity,
        float(count),
        float(limit),
        float(max(0, count - limit)),
        0.0,
        bool(count <= limit),
        stats.dofs,
        stats.ranks,
        stats.iterations,
        stats.wall_s,
    )


def activity_thresholds(modes, nx, length, log=None, sweeps=8, rtol=1e-9):
    """[(q, computed Δμ*, formula Δμ*, Δμ*'s round-off sensitivity)] of the S2 strip, the last
    secant correction (relative) and the RunStats. At the flat state the flow's stiffness is
    affine in Δμ (the active terms are linear in it), K(Δμ) = K₀ + Δμ K₁, and D does not
    depend on it: three assemblies give every pencil −K(Δμ) φ = σ D φ. The σ of a mode is
    nearly but not exactly affine in Δμ (the in-plane relaxation: 3e-3 over Δμ ∈ [−1, 1]),
    so each mode's σ = 0 is found by secant steps on its own eigenvalue from Δμ = 0 and 1.
    (The direct pencil K₀ φ = −Δμ K₁ φ has no friction in it: the free vertical translation
    makes it singular, and pinning one node puts a family of perturbed modes among the
    thresholds.)"""
    stats = RunStats()
    strip = Strip("elastic", length, nx)
    stats.dofs = strip.flow.problem.solver.dofs
    K0, D = stability.flow_pencil(strip.flow)
    strip.active.set(1.0)
    K1, _ = stability.flow_pencil(strip.flow)
    K1.axpy(-1.0, K0)
    wanted = [int(m) for m in strip.modes(modes)]

    def rates(dmu, count, modes):
        """{m: (σ, its round-off sensitivity)} of the identified ``modes`` at Δμ."""
        A = K0.copy()
        A.axpy(dmu, K1)
        A.scale(-1.0)
        spectrum = stability.solve_pencil(A, D, count, BESIDE_ZERO)
        found = {}
        for value, vector in zip(spectrum.values, spectrum.vectors, strict=True):
            m = strip.identify(vector, wanted[-1] + 10)
            if m in modes and m not in found:
                found[m] = (value.real, stability.sensitivity(A, D, value, vector))
        return found

    history = {m: [] for m in wanted}  # (Δμ, σ, σ's round-off sensitivity) per mode
    for dmu in (0.0, 1.0):
        for m, (sigma, rho) in rates(dmu, modes + 6, wanted).items():
            history[m].append((dmu, sigma, rho))
    # σ at its round-off floor (1e-10 of σ's scale) is zero: a secant step taken
    # on it moves Δμ* at random (by up to 1.2e-5 of the smallest |Δμ*| = 0.014 on 2 ranks)
    floor = 1e-10 * max(abs(s) for h in history.values() for _, s, _ in h if np.isfinite(s))
    correction = np.inf
    for _ in range(sweeps):
        if correction < rtol:
            break
        correction = 0.0
        for m in wanted:
            (d0, s0, _), (d1, s1, _) = history[m][-2:]
            if not np.isfinite(s1):  # lost (not identified): its threshold stays NaN
                continue
            if s1 == s0 or abs(s1) <= floor:
                continue  # converged
            if len(history[m]) > 2 and abs(d1 - d0) < rtol * abs(d1):
                continue
            d2 = d1 - s1 * (d1 - d0) / (s1 - s0)
            # σ ≈ 0 now, among the nearest (with the translation and, at large q, the modes
            # whose thresholds crowd towards the bending limit)
            history[m].append((d2, *rates(d2, 12, (m,)).get(m, (np.nan, 0.0))))
            correction = max(correction, abs(d2 - d1) / abs(d2))
    stats.stop()
    if log:
        change = f"last secant correction {correction:.1e}"
        log(f"  {len(wanted)} thresholds, {change}, {stats.wall_s:.1f} s")
    rows = []
    for m in wanted:
        q, (d0, s0, _), (dmu, sigma, rho) = strip.wavenumber(m), *history[m][-2:]
        # σ's sensitivity carried to Δμ* through the secant's slope dσ/dΔμ
        slope = abs((sigma - s0) / (dmu - d0)) if dmu != d0 else np.nan
        rows.append((q, dmu if np.isfinite(sigma) else np.nan, _threshold(q), rho / slope))
    return rows, correction, stats


def _threshold(q):
    """Δμ with σ(q, Δμ) = 0 in S2: σ is affine in Δμ at fixed q."""
    a, b = elastic_rate(q, 0.0), elastic_rate(q, 1.0)
    return -a / (b - a)


@register("stability-active-sheet")
def stability_active_sheet(level: str):
    """The critical activity of the flat active elastic sheet (S2) at 20 wavenumbers
    q = 0.2 … 4, every mode's σ = 0 from its own eigenvalue (`activity_thresholds`):
    tension-driven (Δμ* < 0, q < 0.95) and bending-driven (Δμ* > 0) thresholds against the
    roots of the formula, ≤ 1 % (coarse 2 %), the secant converged to 1e-5. (Near
    q_c = 0.95, where ζ + (ζ'_c + ζ̃_c − (K/E)(ζ' + ζ̃ − ζ_c)) q² = 0, Δμ* diverges and its
    error is the error of that bracket times |Δμ*| / 0.3: the largest, at q = 1.) The
    bisections of flat-elastic-dispersion find two thresholds with 60 time steps each."""
    modes = 20
    nx, tol = 160, 0.01 if level == "full" else 0.02  # cheap: coarse is full, looser
    log = solvers.root_print(MPI.COMM_WORLD)
    rows, correction, stats = activity_thresholds(modes, nx, 5 * np.pi, log)
    case = "stability-active-sheet"
    records = [
        record(case, f"threshold q={q:.3g}", v, ref, tol, stats, resolution=rho)
        for q, v, ref, rho in rows
    ]
    # the eigenvalues' round-off (the secant stops at σ's floor) keeps the last correction
    # near 1e-9 of Δμ* (measured 9.7e-10)
    records.append(record(case, "last secant correction", correction, 0.0, 1e-5, stats, 1.0))
    return records


# stability-buckling: the classical load of an axially compressed cylinder, Koiter shell
# with ν = 0 (then the membrane prebuckling state u = −ε y e_y is exact: no Poisson bulge
# against the held ends), N_cr = E t² / (R √3): the critical strain ε_cr = t / (R √3).
BUCKLING = dict(R=1.0, R_over_t=300.0, half_waves=4)


def cylinder_buckling(n_angle, n_length, degree=3, modes=4, with_stiffness=False):
    """(the displacement space, the spectra of critical strains ε from K₀ φ = −ε K_σ φ
    (classical) and from the nonlinear tangent's derivative, RunStats): a quarter of a
    cylinder (symmetry planes x = 0 and z = 0) of length ``half_waves`` axisymmetric
    half-waves λ = π/k, k⁴ = 12/(R t)², its ends held (u = 0: w = 0 and M = 0 for the modes
    sin(k y)); cells near square (C0-IP's penalty is scaled by the cell diameter: on cells
    of aspect 2.7 the unloaded P3 stiffness had a negative-energy mode and the spectrum
    spurious factors ~1e-5)."""
    from fenics_active.boundary import SimplySupported
    from fenics_active.problem import shell
    from geometries.curved import cylinder_sector

    c = BUCKLING
    R, t = c["R"], c["R"] / c["R_over_t"]
    k = 12**0.25 / np.sqrt(R * t)
    length = c["half_waves"] * np.pi / k
    stats = RunStats()
    surface = cylinder_sector(R, length, (0.0, np.pi / 2), n_angle, n_length, order=2)
    boundary = [
        Symmetry(flat.LEFT, 0),
        Symmetry(flat.RIGHT, 2),
        SimplySupported(flat.BOTTOM),
        SimplySupported(flat.TOP),
    ]
    law = HookeanShell.koiter(1.0, 0.0, t)
    problem = shell(
        surface, [law], boundary=boundary, degree=degree, quadrature_degree=2 * degree,
        prefix="buckling_",
    )  # fmt: skip
    stats.dofs = problem.solver.dofs

    def compressed(eps):
        problem.set_displacement(lambda x: np.stack([0 * x[0], -eps * x[1], 0 * x[0]]))

    K0 = stability.tangent(problem.solver)
    eps = 1e-6
    compressed(eps)
    Ks = stability.geometric_stiffness(problem, [law])
    Ks.scale(1 / eps)
    compressed(2 * eps)
    Kt = stability.tangent(problem.solver)
    compressed(-2 * eps)
    Kt.axpy(-1.0, stability.tangent(problem.solver))
    Kt.scale(1 / (4 * eps))
    compressed(0.0)
    classical = stability.critical_factors(K0, Ks, n=modes, target=0.0)
    tangent = stability.critical_factors(K0, Kt, n=modes, target=0.0)
    stats.stop()
    if with_stiffness:  # the unloaded K₀ too (benchmarks/penalty_coercivity.py)
        return problem.V, classical, tangent, stats, K0
    return problem.V, classical, tangent, stats


@register("stability-buckling")
def stability_buckling(level: str):
    """The classical buckling strain of an axially compressed cylinder (R/t = 300, ν = 0),
    t/(R√3), from the geometric stiffness of the prebuckling tension (≤ 1 %), and from the
    derivative of the nonlinear tangent (its initial-displacement part moves the load by the
    order of ε_cr = 0.2 %, ≤ 1 %): full 40 × 10 P3 cells, coarse 32 × 8 (2 %)."""
    cells, tol = ((40, 10), 0.01) if level == "full" else ((32, 8), 0.02)
    _, classical, tangent, stats = cylinder_buckling(*cells)
    classical, tangent = min(classical.values.real), min(tangent.values.real)
    c = BUCKLING
    exact = 1 / (c["R_over_t"] * np.sqrt(3))
    case = "stability-buckling"
    return [
        record(case, "critical strain (geometric stiffness)", classical, exact, tol, stats),
        record(case, "critical strain (tangent derivative)", tangent, exact, tol, stats),
    ]


def scene_spectrum(name, modes=6, target=None, dmu=None):
    """The problems of `fenics-active stability`: (displacement space, Spectrum, what the
    eigenvalues are). "fluid-strip" and "elastic-strip": growth rates of the S1 and S2
    strips at activity ``dmu`` (default the bending-unstable regimes' 1.5 and 3.0) nearest
    ``target`` (default −0.01 beside the translation's 0, −0.5 for the fluid, whose neutral
    tangential flows sit at 0);
    "cylinder": critical strains of the axially compressed cylinder of stability-buckling."""
    if name == "cylinder":
        V, classical, _, _ = cylinder_buckling(40, 10, modes=modes)
        return V, classical, "critical axial strain ε (classical buckling)"
    kind = {"fluid-strip": "fluid", "elastic-strip": "elastic"}.get(name)
    if kind is None:
        raise ValueError(f"no stability scene {name!r}: choose from {', '.join(SCENES)}")
    dmu = REGIMES[kind][2][1] if dmu is None else dmu
    length = 10 * np.pi if kind == "fluid" else 5 * np.pi
    strip = Strip(kind, length, 160, dmu)
    if target is None:  # a fluid's neutral tangential modes crowd σ = 0
        target = -0.5 if kind == "fluid" else BESIDE_ZERO
    spectrum = stability.growth_rates(strip.flow, n=modes, target=target)
    return strip.flow.problem.V, spectrum, f"growth rate σ at Δμ = {dmu:g}"


SCENES = ("fluid-strip", "elastic-strip", "cylinder")
