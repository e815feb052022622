"""Elastic Koiter shells with exact or published answers (shared/reference/benchmarks.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import ufl
from mpi4py import MPI

from fenics_active import solvers
from fenics_active.boundary import Clamped, Pinned, SimplySupported, Symmetry
from fenics_active.laws import ActiveSurface, HookeanShell
from fenics_active.loads import LineForce, LineMoment, PointForce, SurfaceForce
from fenics_active.problem import defaults, shell
from fenics_active.validation import RunStats, record, register
from geometries import flat
from geometries.curved import cylinder_sector, slit_annulus, sphere_zone

QUADRATURE = 4  # exact for the P2 mass terms, standard for P2 shells
LINEAR = {"snes_type": "ksponly"}  # one Newton step from the reference: the linear response


def _linear(method) -> dict:
    """The keyword that makes a C0-IP problem of a linear case its linear response
    (`problem.ShellProblem`'s ``linear``: the same step, a smaller kernel); none for HHJ."""
    bending = method.get("bending") or defaults()["bending"]
    return {"linear": True} if bending == "c0ip" else {}


def _solve(problem, targets, control, stats, set_parameter=None, on_target=None):
    log = solvers.root_print(problem.mesh.comm)
    cont = problem.continuation(set_parameter=set_parameter, control=control, log=log)
    history = cont.run(targets, on_target=on_target)
    stats.add(history, problem.solver.dofs)
    return history


def _cantilever(L, b, t, E, nx, load, degree=2, **method):
    """A strip L × b (nx × 2 cells) of a Koiter shell (ν = 0), clamped at x = 0; ``method``:
    keywords of `ShellProblem` (e.g. ``membrane="regge"``)."""
    return shell(
        flat.rectangle(L, b, nx, 2, order=1),
        [HookeanShell.koiter(E, 0.0, t)],
        boundary=[Clamped(flat.LEFT)],
        loads=[load],
        degree=degree,
        quadrature_degree=2 * degree,
        **method,
    )


ROLLUP = {"L": 12.0, "b": 1.0, "t": 0.1, "E": 1.2e6}


def rollup_tips(nx: int, degree: int = 2, steps: int = 4, tangent: bool = False, **method):
    """E1 on an nx × 2 strip: {m: tip displacement} at m = 1/4 ... 1 in ``steps`` equal load
    steps (a multiple of 4) from the last converged state, or with ``tangent`` in steps of
    1/8, 1/8, 1/4, 1/4, 1/4 started by the tangent predictor (`solvers.Continuation`), and
    the run's stats."""
    L, b, t, E = ROLLUP["L"], ROLLUP["b"], ROLLUP["t"], ROLLUP["E"]
    M_max = 2 * np.pi * (E * t**3 / 12) / L
    stats = RunStats()
    # the moment about -y curls the strip upwards (u_z > 0), as in the reference solution
    problem = _cantilever(L, b, t, E, nx, LineMoment(flat.RIGHT, -M_max), degree, **method)
    tips = {}
    # load steps from the last converged state: a secant predictor moves material along
    # chords and stretches the membrane (12 instead of 11 iterations per step), and with
    # the standard Newton iteration small steps cost more in all (Δm = 0.125: 96
    # iterations; 0.25: 84, 96 cells)
    _solve(
        problem,
        [0.25, 0.5, 0.75, 1.0],
        solvers.StepControl(
            initial=1 / 8, maximum=1 / 4, grow=2.0, predictor="tangent", easy_iterations=25
        )
        if tangent
        else solvers.StepControl(
            initial=1 / steps, maximum=1 / steps, predictor=False, easy_iterations=25
        ),
        stats,
        on_target=lambda m, _: tips.__setitem__(m, problem.evaluate((L, b / 2, 0.0))),
    )
    return tips, stats.stop()


def rollup_exact(m: float) -> np.ndarray:
    """Tip displacement of the rolled-up strip (benchmarks.md, E1)."""
    L, a = ROLLUP["L"], 2 * np.pi * m
    return np.array([L * (np.sin(a) / a - 1), 0.0, L * (1 - np.cos(a)) / a])


@register("rollup-moment")
def rollup_moment(level: str):
    """E1: cantilever rolled into a circle by an end moment (Sze, Liu & Lo 2004)."""
    nx, tol = (96, 1e-3) if level == "full" else (48, 5e-3)
    # the tangent predictor: 47 SNES iterations on 96 cells (73 on 48) where 4 equal steps
    # from the last state take 98 (96), to the same tips (2e-10 L apart)
    tips, stats = rollup_tips(nx, tangent=True)
    return _tip_records("rollup-moment", tips, rollup_exact, tol, stats)


def _tip_records(case, tips, exact, tol, stats):
    """Records of the tip's u_x and u_z at every m of ``tips`` against ``exact(m)``."""
    out = []
    for m, u in tips.items():
        reference = exact(m)
        for k, name in ((0, "u_x"), (2, "u_z")):
            quantity = f"tip {name} at m={m:g} (err/L)"
            out.append(record(case, quantity, u[k], reference[k], tol, stats, scale=ROLLUP["L"]))
    return out


def rollup_covariant_exact(m: float) -> np.ndarray:
    """Tip displacement of E1 for Koiter's covariant bending measure, which the HHJ shell
    solves (docs/derivations/rollup_covariant.py): curvature k = M/(D λ³), the stretch λ from
    A λ (λ² − 1)/2 + M²/(D λ³) = 0, the end turned by θ = λ L k."""
    L, t, E = ROLLUP["L"], ROLLUP["t"], ROLLUP["E"]
    D, A = E * t**3 / 12, E * t
    M = m * 2 * np.pi * D / L
    s = 1.0
    for _ in range(50):  # Newton from the unstretched strip; converges in 3 steps
        f = A * s * (s**2 - 1) / 2 + M**2 / (D * s**3)
        s -= f / (A * (3 * s**2 - 1) / 2 - 3 * M**2 / (D * s**4))
    k = M / (D * s**3)
    return _arc_tip(k, s * L * k)


def _arc_tip(k: float, theta: float) -> np.ndarray:
    """The free end's displacement of E1's strip rolled uniformly to curvature k, the end
    turned by θ (the clamp at the origin, the strip along x before)."""
    return np.array([np.sin(theta) / k - ROLLUP["L"], 0.0, (1 - np.cos(theta)) / k])


def rollup_mixed_exact(m: float) -> np.ndarray:
    """Tip displacement of E1 for the paper's mixed bending measure C_i^j, which the C0-IP
    shell solves (docs/derivations/rollup_extensible.py): the stretch λ² = 1 + 2M²/(A D),
    the curvature k = M λ/D, the end turned by θ = λ L k; the tip stops 4.567e-4 L short
    of E1's inextensible circle at m = 1."""
    L, t, E = ROLLUP["L"], ROLLUP["t"], ROLLUP["E"]
    D, A = E * t**3 / 12, E * t
    M = m * 2 * np.pi * D / L
    s = np.sqrt(1 + 2 * M**2 / (A * D))
    k = M * s / D
    return _arc_tip(k, s * L * k)


@register("rollup-hhj")
def rollup_hhj(level: str):
    """E1 by the nonlinear HHJ shell (Regge membrane, P2), against the exact uniform state of
    its own model (`rollup_covariant_exact`, 4.572e-4 L from E1's inextensible circle at
    m = 1)."""
    # the model's error falls as h⁴ (P2: 1.6e-3 L on 12 cells, 9.7e-5 on 24, 6.2e-6 on 48).
    # With the mixed Newton iteration of the Regge membrane and the tangent predictor:
    # 38 SNES iterations on 24 and on 48 cells (steps 1/8, 1/8, 1/4, 1/4, 1/4); without a
    # predictor 8 steps of Δm = 1/8 cost 55 and 62, and 4 steps of 1/4 diverge twice (84
    # iterations with the standard iteration, 21 in every step of 1/4)
    nx, tol = (48, 1e-4) if level == "full" else (24, 5e-4)
    tips, stats = rollup_tips(nx, 2, tangent=True, bending="hhj")
    return _tip_records("rollup-hhj", tips, rollup_covariant_exact, tol, stats)


def _band(mesh, a, w):
    x = ufl.SpatialCoordinate(mesh)
    return ufl.conditional(ufl.And(ufl.ge(x[0], a - 1e-9), ufl.le(x[0], a + w + 1e-9)), 1.0, 0.0)


@register("active-hinge")
def active_hinge(level: str):
    """E2: a band of active torque ζ_c Δμ folds a plate in plane strain; and, with the band
    over the whole plate, rolls it into a full circle at |ζ_c Δμ| = 2π (F1 + F2)/L."""
    import dolfinx

    L, b, t, E, nu = 10.0, 1.0, 0.1, 1.0e4, 0.3
    F = E * t**3 / (12 * (1 - nu**2))  # F1 + F2 of Koiter's moduli
    full = level == "full"
    # (nx, tolerance): the fold converges fast; the roll-up needs the resolution of E1.
    # At nx = 80 Newton stalls in the fold case at 82 % of the torque (see the issue note).
    plan = {
        "fold": (40, 1e-3) if full else (20, 3e-2),
        "roll-up": (96, 1e-3) if full else (40, 1e-2),
    }
    out = []
    for label, (a, w), torque in (
        ("fold", (4.0, 2.0), 0.5 * F),
        ("roll-up", (0.0, L), 2 * np.pi * F / L),
    ):
        nx, tol = plan[label]
        stats = RunStats()
        surface = flat.rectangle(L, b, nx, 1, order=1)
        amplitude = dolfinx.fem.Constant(surface.mesh, 0.0)
        laws = [
            HookeanShell.koiter(E, nu, t),
            ActiveSurface(amplitude * _band(surface.mesh, a, w), zeta_c=1.0),
        ]
        plane_strain = [Symmetry(flat.BOTTOM, 1), Symmetry(flat.TOP, 1)]
        problem = shell(
            surface,
            laws,
            boundary=[Clamped(flat.LEFT), *plane_strain],
            degree=2,
            quadrature_degree=QUADRATURE,
        )
        _solve(
            problem,
            [1.0],
            solvers.StepControl(initial=0.1, maximum=0.25, easy_iterations=8),
            stats,
            set_parameter=lambda lam, A=amplitude, T=torque: setattr(A, "value", lam * T),
        )
        stats.stop()
        if label == "fold":
            # the part beyond the band stays flat: its slope is the fold angle
            p0 = np.array([L - 1.0, b / 2, 0.0])
            p1 = np.array([L, b / 2, 0.0])
            x0, x1 = p0 + problem.evaluate(p0), p1 + problem.evaluate(p1)
            angle = np.arctan2(x1[2] - x0[2], x1[0] - x0[0])
            out.append(
                record(
                    "active-hinge",
                    "fold angle θ = w|ζcΔμ|/(F1+F2)",
                    angle,
                    w * torque / F,
                    tol,
                    stats,
                )
            )
        else:
            # a full circle of circumference L: the free end returns to the clamp
            tip = problem.evaluate((L, b / 2, 0.0))
            out.append(
                record(
                    "active-hinge",
                    "roll-up: tip gap |x(L)-x(0)| / L",
                    np.linalg.norm(tip + np.array([L, 0, 0])) / L,
                    0.0,
                    tol,
                    stats,
                    scale=1.0,
                )
            )
    return out


def end_shear_tip(nx: int, degree: int = 2, **method):
    """N1 on an nx × 2 strip of degree ``degree``: ((−u_x, u_z) of the tip at P_max, stats)."""
    L, b, t, E, P = 10.0, 1.0, 0.1, 1.2e6, 4.0
    stats = RunStats()
    load = LineForce(flat.RIGHT, (0.0, 0.0, P / b))
    problem = _cantilever(L, b, t, E, nx, load, degree, **method)
    # large steps from the last converged state: 3 steps, 31 SNES iterations (with the
    # secant predictor and steps ≤ 0.25: 6 steps, 51)
    control = solvers.StepControl(initial=0.25, maximum=1.0, easy_iterations=12, predictor=False)
    _solve(problem, [1.0], control, stats)
    tip = problem.evaluate((L, b / 2, 0.0))
    return (-tip[0], tip[2]), stats.stop()


@register("end-shear")
def end_shear(level: str):
    """N1: cantilever under a dead end shear force P (Sze et al. 2004, S4R reference)."""
    nx, tol = (64, 1e-2) if level == "full" else (16, 3e-2)
    (ux, uz), stats = end_shear_tip(nx)
    return [
        record("end-shear", "tip -u_x at P_max", ux, 3.286, tol, stats),
        record("end-shear", "tip u_z at P_max", uz, 6.698, tol, stats),
    ]


SLIT_LIPS = (13.891, 17.528)  # u_z at R = 6 and 10 on the loaded lip at P_max (Sze et al.)


def slit_lips(nr: int, nt: int, degree: int = 2, **method):
    """N2 on nr × nt cells: ((u_z at R = 6, at R = 10) on the loaded lip at P_max, stats)."""
    t, E, q = 0.03, 2.1e7, 0.8
    stats = RunStats()
    problem = shell(
        slit_annulus(6.0, 10.0, nr, nt, order=2),
        [HookeanShell.koiter(E, 0.0, t)],
        boundary=[Clamped(flat.BOTTOM)],
        loads=[LineForce(flat.TOP, (0.0, 0.0, q))],
        degree=degree,
        quadrature_degree=2 * degree,
        **method,
    )
    # large steps from the last converged state: 8 steps, 110 SNES iterations at 16 × 100
    # with the standard Newton iteration (with the secant predictor and steps ≤ 0.2: 190)
    control = solvers.StepControl(initial=0.1, maximum=0.5, easy_iterations=12, predictor=False)
    _solve(problem, [1.0], control, stats)
    lip = _lip_displacement(problem)
    return (lip(6.0), lip(10.0)), stats.stop()


@register("slit-annular")
def slit_annular(level: str):
    """N2: slit annular plate lifted by a line force on one lip of the slit (Sze et al. 2004)."""
    (nr, nt), tol = ((16, 100), 1e-2) if level == "full" else ((6, 40), 6e-2)
    (inner, outer), stats = slit_lips(nr, nt)
    return [
        record("slit-annular", "u_z at R=6 on the loaded lip", inner, SLIT_LIPS[0], tol, stats),
        record("slit-annular", "u_z at R=10 on the loaded lip", outer, SLIT_LIPS[1], tol, stats),
    ]


def _lip_displacement(problem):
    """u_z at radius r on the loaded lip (θ = 2π), which coincides in space with the clamped one."""
    import dolfinx

    V, u = problem.V, problem.u
    lip = problem.surface.facets(flat.TOP)
    dofs = dolfinx.fem.locate_dofs_topological(V, 1, lip)
    x = V.tabulate_dof_coordinates()

    def at(r):
        owned = dofs[dofs < V.dofmap.index_map.size_local]
        near = owned[np.abs(np.linalg.norm(x[owned, :2], axis=1) - r) < 1e-8]
        values = [float(u.x.array[3 * d + 2]) for d in near]
        values = [v for vs in problem.mesh.comm.allgather(values) for v in vs]
        if not values:
            raise RuntimeError(f"no dof at r={r} on the loaded lip")
        return values[0]

    return at


def scordelis_problem(
    n: int, degree: int = 2, options=None, comm=None, quadrature_degree=None, **method
):
    """L1 on an n × n quarter as a linear `ShellProblem` (one Newton step from the
    reference; ``options`` are added to SNES ksponly; ``quadrature_degree`` default 2k)."""
    R, length, t, E = 25.0, 50.0, 0.25, 4.32e8
    # φ from the crown (x = 0) to the free edge at 40°, y from the mid-section to a diaphragm
    surface = cylinder_sector(
        R, length / 2, (0.0, np.deg2rad(40.0)), n, n, order=2, comm=comm or MPI.COMM_WORLD
    )
    boundary = [
        Symmetry(flat.LEFT, 0),  # crown line φ = 0: symmetry plane x = 0
        Symmetry(flat.BOTTOM, 1),  # mid-section y = 0: symmetry plane y = 0
        SimplySupported(flat.TOP, components=(0, 2)),  # rigid diaphragm: u_x = u_z = 0
    ]
    return shell(
        surface,
        [HookeanShell.koiter(E, 0.0, t)],
        boundary=boundary,
        loads=[SurfaceForce((0.0, 0.0, -90.0))],
        degree=degree,
        quadrature_degree=quadrature_degree or 2 * degree,
        **method,
        **_linear(method),
        prefix="linear_",
        options={**LINEAR, **(options or {})},
    )


SCORDELIS_PROBE = (25.0 * np.sin(np.deg2rad(40.0)), 0.0, 25.0 * np.cos(np.deg2rad(40.0)))


def scordelis_displacement(n: int, degree: int = 2, **method):
    """L1 on an n × n quarter: the linear vertical displacement at the mid free edge."""
    stats = RunStats()
    problem = scordelis_problem(n, degree, **method)
    # The reference is a linear one: at the full self-weight the free edge sags by more than
    # the thickness and the nonlinear solution is 16 % stiffer (0.253 on fine meshes). The
    # linear response is one Newton step from the reference state (SNES "ksponly").
    _solve(problem, [1.0], solvers.StepControl(initial=1.0), stats)
    w = -problem.evaluate(SCORDELIS_PROBE)[2]
    return w, stats.stop()


@register("scordelis-lo")
def scordelis_lo(level: str):
    """L1: Scordelis–Lo roof under self-weight, a quarter with two symmetry planes."""
    n, tol = (24, 1e-2) if level == "full" else (12, 3e-2)
    w, stats = scordelis_displacement(n)
    return [record("scordelis-lo", "-u_z at mid free edge (linear)", w, 0.3024, tol, stats)]


RING = {"R": 1.0, "E": 1.0, "nu": 0.3}


def ring_exact(slenderness: float, P: float) -> float:
    """Crown deflection of a ring (plane strain) pinched by two opposite line loads P.

    Castigliano on the quarter ring (derivation: docs/derivations/pinched_ring.py), with the
    crown moment M0 = P R/π fixed by the zero rotation at the side:
        w = P R³/D (π/8 − 1/π) + π P R/(8 A),
    D = E t³/(12(1−ν²)), A = E t/(1−ν²): Koiter's plane-strain moduli, so the reference holds
    for the Koiter ring at every R/t (bending and stretching; shear-free).
    """
    R, E, nu = RING["R"], RING["E"], RING["nu"]
    t = R / slenderness
    D, A = E * t**3 / (12 * (1 - nu**2)), E * t / (1 - nu**2)
    return P * R**3 / D * (np.pi / 8 - 1 / np.pi) + np.pi * P * R / (8 * A)


@dataclass
class Scene:
    """A geometry with its edge conditions and loads (and where to read the answer), for
    every method to solve alike: the C0-IP `ShellProblem` here, `hhj.LinearHHJShell`."""

    surface: object
    boundary: list
    loads: list
    probe: tuple  # the point whose displacement is the answer
    load: float = 0.0  # the load magnitude the reference is for


def ring_scene(slenderness: float, n: int, comm=None) -> Scene:
    """The quarter ring of R/t = ``slenderness`` on ``n`` square cells.

    A cylinder sector 0 ≤ φ ≤ π/2 one cell long (plane strain: u_y = 0 and n·e_y = 0 on both
    arcs), symmetry planes x = 0 at the crown and z = 0 at the side; the crown line carries
    half the ring's load P = 1e-4 D/R² (deflection ~ 1e-5 R: the linear regime). The load
    scales with t³, so the residual of a thin ring is tiny in absolute terms.
    """
    R, E, nu = RING["R"], RING["E"], RING["nu"]
    t = R / slenderness
    P = 1e-4 * E * t**3 / (12 * (1 - nu**2)) / R**2
    b = R * np.pi / 2 / n
    planes = [Symmetry(flat.LEFT, 0), Symmetry(flat.RIGHT, 2)]
    plane_strain = [Symmetry(flat.BOTTOM, 1), Symmetry(flat.TOP, 1)]
    return Scene(
        cylinder_sector(R, b, (0.0, np.pi / 2), n, 1, order=2, comm=comm or MPI.COMM_WORLD),
        planes + plane_strain,
        [LineForce(flat.LEFT, (0.0, 0.0, -P / 2))],
        (0.0, b / 2, R),
        P,
    )


def ring_problem(slenderness: float, n: int, degree: int = 2, comm=None, **method):
    """`ring_scene` as a `ShellProblem` of ``degree`` (``method``: its keywords, e.g.
    ``membrane="regge"``): (problem, scene)."""
    R, E, nu = RING["R"], RING["E"], RING["nu"]
    scene = ring_scene(slenderness, n, comm)
    problem = shell(
        scene.surface,
        [HookeanShell.koiter(E, nu, R / slenderness)],
        boundary=scene.boundary,
        loads=scene.loads,
        degree=degree,
        quadrature_degree=2 * degree,
        **method,
    )
    return problem, scene


def pinched_ring(slenderness: float, n: int, degree: int = 2, **method):
    """`ring_problem` solved: (crown w, exact w, SolveReport)."""
    problem, scene = ring_problem(slenderness, n, degree, **method)
    problem.set_load_factor(1.0)
    report = problem.solve()
    w = -problem.evaluate(scene.probe)[2]
    return w, ring_exact(slenderness, scene.load), report


@register("thin-ring")
def thin_ring(level: str):
    """Pinched ring over R/t = 10 … 10⁴ on fixed meshes, by the two methods that do not lock
    (benchmarks/locking.py): P3 cells with the Regge membrane on 8 cells (within 1.7e-5 at
    R/t ≥ 100) and plain P4 C0-IP on 8 cells (8.3e-4); plain P2 finds 0.17–0.21 of the
    answer at R/t = 10⁴. At R/t = 10 the Koiter shell measures bending by the mixed
    curvature C_i^j, the ring theory of the reference by C_ij; the two differ by a
    membrane-strain term of relative size ~π t²/(24 R²), 1.3e-3 here, which is the 8e-4 left
    at R/t = 10 on every mesh and degree. Coarse: P2 with the Regge membrane on 16 cells
    (3.9e-3 at every R/t; h²).

    With ``--bending hhj`` the HHJ shell measures bending as C0-IP's Koiter law does, by the
    mixed curvature (``measure="mixed"``): −8.3e-4 at R/t = 10 and ≤ 6.7e-6 from 100 on,
    both runs (2.5e-3 at R/t = 10 with its covariant C_ij − C⁰_ij, which pairs with the
    moment differently: `hhj_shell`)."""
    if level == "full":
        runs, tol = [(3, 8, "regge"), (4, 8, "plain")], 1e-3
    else:
        runs, tol = [(2, 16, "regge")], 5e-3
    method = {"measure": "mixed"} if defaults()["bending"] == "hhj" else {}
    out = []
    for degree, n, membrane in runs:
        for slenderness in (10, 100, 1000, 10000):
            stats = RunStats()
            w, exact, report = pinched_ring(slenderness, n, degree, membrane=membrane, **method)
            stats.dofs, stats.iterations = report.dofs, report.iterations
            stats.stop()
            quantity = f"crown w, R/t = {slenderness:g} (P{degree} {membrane})"
            out.append(record("thin-ring", quantity, w, exact, tol, stats))
    return out


PINCHED_CYLINDER = {"R": 300.0, "L": 600.0, "t": 3.0, "E": 3.0e6, "nu": 0.3, "w": 1.8248e-5}


def cylinder_scene(n: int) -> Scene:
    """The pinched cylinder with rigid end diaphragms (MacNeal & Harder 1985; Belytschko
    et al. 1985), two opposite unit loads at mid-length: one octant of n × n cells on
    second-order geometry, symmetry planes x = 0, z = 0 and y = 0, the diaphragm at
    y = L/2 holding u_x = u_z = 0; the answer is the radial deflection under the load."""
    c = PINCHED_CYLINDER
    boundary = [
        Symmetry(flat.LEFT, 0),
        Symmetry(flat.RIGHT, 2),
        Symmetry(flat.BOTTOM, 1),
        SimplySupported(flat.TOP, components=(0, 2)),
    ]
    return Scene(
        cylinder_sector(c["R"], c["L"] / 2, (0.0, np.pi / 2), n, n, order=2),
        boundary,
        [PointForce((0.0, 0.0, c["R"]), (0.0, 0.0, -0.25))],  # a quarter of P = 1
        (0.0, 0.0, c["R"]),
        1.0,
    )


def pinched_cylinder_deflection(
    n: int, degree: int = 3, options=None, quadrature_degree=None, **method
):
    """`cylinder_scene` by cells of ``degree``: (radial deflection under the load, RunStats);
    ``options`` are added to SNES ksponly, ``quadrature_degree`` default 2k."""
    c = PINCHED_CYLINDER
    stats = RunStats()
    scene = cylinder_scene(n)
    problem = shell(
        scene.surface,
        [HookeanShell.koiter(c["E"], c["nu"], c["t"])],
        boundary=scene.boundary,
        loads=scene.loads,
        degree=degree,
        quadrature_degree=quadrature_degree or 2 * degree,
        **method,
        **_linear(method),
        prefix="linear_",
        options={**LINEAR, **(options or {})},
    )
    _solve(problem, [1.0], solvers.StepControl(initial=1.0, predictor=False), stats)
    w = -problem.evaluate(scene.probe)[2]
    return w, stats.stop()


@register("pinched-cylinder")
def pinched_cylinder(level: str):
    """The pinched cylinder of issue 9 (R/t = 100), P3 C0-IP: 0.59 % on 16 × 16 cells per
    octant, 0.09 % on 24 × 24 (P2 locks on this case: benchmarks/locking.py). The HHJ shell
    (``--bending hhj``) converges to the point load's deflection from above and more slowly
    (P3: +2.8 %, +1.37 %, +0.71 % on 8², 16², 24²: benchmarks/results/locking.csv), so it is
    run on 24 × 24 (31,683 unknowns against C0-IP's 7,203 on 16 × 16)."""
    n, tol = (16, 1e-2) if level == "full" else (12, 3e-2)
    if level == "full" and defaults()["bending"] == "hhj":
        n = 24
    w, stats = pinched_cylinder_deflection(n)
    ref = PINCHED_CYLINDER["w"]
    return [record("pinched-cylinder", "radial deflection under the load (P3)", w, ref, tol, stats)]


HEMISPHERE = {"R": 10.0, "t": 0.04, "E": 6.825e7, "nu": 0.3, "hole": np.deg2rad(18.0)}


def pinched_hemisphere_deflection(n: int, degree: int = 3, **method):
    """Linear pinched hemisphere with an 18° hole (MacNeal & Harder 1985): a quarter, n × n
    cells of degree ``degree``, symmetry planes y = 0 and x = 0, unit loads outward at
    (R, 0, 0) and inward at (0, R, 0) (the quarter of ±2), u_z held at one node of the rim
    of the hole (the free vertical translation). Returns (u_x at the load, RunStats)."""
    c = HEMISPHERE
    R, top = c["R"], np.pi / 2 - c["hole"]
    stats = RunStats()
    surface = sphere_zone(R, top, n, order=2)
    rim = (R * np.cos(top) / np.sqrt(2), R * np.cos(top) / np.sqrt(2), R * np.sin(top))
    problem = shell(
        surface,
        [HookeanShell.koiter(c["E"], c["nu"], c["t"])],
        boundary=[Symmetry(flat.LEFT, 1), Symmetry(flat.RIGHT, 0), Pinned(rim, (2,))],
        loads=[
            PointForce((R, 0.0, 0.0), (1.0, 0.0, 0.0)),
            PointForce((0.0, R, 0.0), (0.0, -1.0, 0.0)),
        ],
        degree=degree,
        quadrature_degree=2 * degree,
        **method,
        **_linear(method),
        prefix="linear_",
        options=LINEAR,
    )
    _solve(problem, [1.0], solvers.StepControl(initial=1.0, predictor=False), stats)
    return problem.evaluate((R, 0.0, 0.0))[0], stats.stop()


@register("pinched-hemisphere")
def pinched_hemisphere(level: str):
    """Pinched hemisphere, R/t = 250, P3 C0-IP on 16 × 16 cells per quarter (the default
    method: Regge membrane 0.093514; plain 0.093467, 32 × 32 plain 0.093520). The
    literature quotes 0.094 (MacNeal & Harder) and 0.0924 (the Kirchhoff–Love value of later
    studies); the converged P3 value 0.0935 lies 0.5 % below the first and 1.2 % above the
    second, so the check is against 0.094."""
    n, tol = (16, 1e-2) if level == "full" else (12, 3e-2)
    w, stats = pinched_hemisphere_deflection(n)
    return [record("pinched-hemisphere", "u_x under the load (P3)", w, 0.094, tol, stats)]
