"""Linear stability of a computed state (SLEPc): growth rates of a flow, critical parameters
of an equilibrium.

**Growth rates of a flow** (`growth_rates`). A `dynamics.Flow` solves each backward-Euler
step R(Δx; xⁿ, Δt) = 0 for the step displacement Δx. About a state x* at rest (R(0; x*) = 0:
a flat or spherical membrane, any steady shape), the step's Jacobian at Δx = 0 is exactly
affine in 1/Δt,

    J(Δt) = K + D / Δt,

K the stiffness of the elastic, tension and active terms (they see the position xⁿ + Δx)
and D the dissipation of the rate terms (viscosities, frictions: Δx/Δt). Two assemblies of
the flow's own Jacobian form, at Δt/M and MΔt (M = 10⁴), give

    D = (J(Δt/M) − J(MΔt)) Δt / (M − 1/M),    K = J(MΔt) − D / (MΔt),

exactly, and no new form is compiled. The pair is far apart on purpose: at Δt/M the
dissipation dominates J and at MΔt the stiffness, so each of D and K comes out of a
difference without cancellation. (Δt and 2Δt, the pair first used, gave D as the small
difference of two matrices dominated by the stiff in-plane membrane of K: the coarse
`stability-dispersion` rates differed by 3.3e-7 of their scale between 1, 2 and 3 ranks,
1.1e-7 with this pair; what is left is the eigenproblem's own sensitivity, which
`solve_pencil` measures on request: see "Resolution" below.) Small
perturbations x = x* + φ e^{σt} obey
D σ φ = −K φ, the generalised eigenproblem

    −K φ = σ D φ,

solved by SLEPc's Krylov–Schur with shift-and-invert about a target σ₀ (the factorisation
of −K − σ₀ D by MUMPS), which returns the σ nearest σ₀: a target above the largest rate
finds the modes that go first. Rows of Dirichlet conditions are 1 in K and 0 in D (σ = ∞,
never near a finite target); so are the rows of unknowns without dissipation (the in-plane
displacements of an elastic sheet under normal friction: they relax instantly). A fluid
surface has neutral modes (σ = 0: tangential flows that keep the shape cost dissipation
and no energy): aim the target away from 0. (The pencil is not restricted to the height
unknowns even on a flat sheet: the cross viscosity η̄ couples them to the in-plane flow, and
the height block alone gave S1 rates 25 % off, the factor η_c/(η_c − η̄²/η).)

**Critical parameters of an equilibrium** (`critical_factors`). For a tangent stiffness
K(λ) = K₀ + λ K₁ affine in a parameter (a load factor, an activity, a prestrain), the
critical values where K(λ) turns singular solve K₀ φ = −λ K₁ φ; K₁ is taken from two
tangents, K₁ = (K(λ₁) − K₀)/λ₁. For the classical linear buckling load (a prebuckling state
linear in the load, u = λ u₁) K(λ) is the problem's Jacobian at u = λ u₁ and load factor λ:
its O(λ) part is the geometric stiffness of the prebuckling stress plus the initial-
displacement stiffness, which changes the load by the relative order of the prebuckling
strain (stated with each case).

**Resolution.** A pencil whose K is stiff resolves its slow eigenvalues only to u σ_max in
absolute terms (u the unit round-off, σ_max of the order of the stiffest finite rate): on
the S2 strip (bending rows of K 7e4, friction rows of D 2e-3) every slow σ, 0.003 to 11,
moves by about 1e-9 when K and D are assembled in another order, on another rank count or
factorised with another fill-reducing ordering, and the strip's free translation, σ = 0
exactly, comes out as 2.6e-9. `solve_pencil(..., resolution=True)` returns for each
eigenvalue the first-order bound ρ of that change (its docstring), from its left
eigenvector (`sensitivity`; two-sided Krylov–Schur was tried and fails on the fluid strip
in SLEPc 3.18: "invalid permutation due to a 2x2 block"); validation records carry it and
`validation.compare` allows it across rank counts.

Eigenvalues are returned sorted by distance to the target; `write_modes` writes the
leading modes (real parts) as displacement fields to XDMF. No eigenvalue needs a new form:
both analyses assemble the Jacobian the solver already compiled.
"""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import pathlib

import dolfinx
import dolfinx.fem.petsc
import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from fenics_active import compat
from fenics_active.laws import combine
from fenics_active.solvers.newton import release_garbage

_SOLVES = itertools.count()
_PENCIL_SPREAD = 1e4  # M of `flow_pencil`: the two Δt of its Jacobians are M² apart
ROUNDOFF = np.finfo(float).eps / 2  # u, the unit round-off of double precision


def _slepc():
    try:
        from slepc4py import SLEPc
    except ImportError as err:  # pragma: no cover - the set-up installs it
        raise ImportError(
            "fenics_active.stability needs slepc4py (Debian: python3-slepc4py and "
            "libslepc-real-dev; scripts/setup.sh installs both)"
        ) from err
    return SLEPc


@dataclasses.dataclass
class Spectrum:
    """Eigenvalues (complex, nearest the target first), their eigenvectors (PETSc vectors
    on the pencil's unknowns) and the cost of the solve."""

    values: np.ndarray
    vectors: list
    dofs: int
    ranks: int
    wall_s: float
    iterations: int
    residuals: np.ndarray  # backward errors |Aφ − λBφ| / ((|A| + |λ||B|) |φ|)
    resolution: np.ndarray | None = None  # round-off sensitivities (`solve_pencil`)

    def line(self) -> str:
        lead = ", ".join(f"{v.real:.6g}{v.imag:+.2g}j" for v in self.values[:4])
        return (
            f"{len(self.values)} eigenvalues (leading {lead}), {self.iterations} Krylov–Schur "
            f"restarts, {self.dofs} dofs on {self.ranks} rank(s), {self.wall_s:.2f} s"
        )

    def close(self) -> None:
        """Destroy the eigenvectors now (collective). A spectrum dropped without it leaves
        them to PETSc's garbage until the next `solve_pencil` on the same communicator."""
        _destroy(*self.vectors)
        self.vectors = []


def tangent(solver) -> PETSc.Mat:
    """The solver's Jacobian at its current unknowns, as a new assembled matrix (Dirichlet
    rows and columns identity, every operator added; the caller destroys it). Constrained
    problems (volume, area: a bordered solver) are refused: their spectrum needs the
    constraint's rows too."""
    from fenics_active.solvers.bordered import BorderedNewtonSolver

    if isinstance(solver, BorderedNewtonSolver):
        raise ValueError(
            "fenics_active.stability does not handle constrained problems yet (volume or "
            "area constraints: the bordered system's multipliers are not in the pencil)"
        )
    A = compat.create_matrix(solver.J)
    solver._assemble_jacobian(A)
    return A


def flow_pencil(flow):
    """(K, D) of a `dynamics.Flow` at its present state (see the module docstring; the
    caller destroys them); the step displacement is set to zero and restored."""
    problem = flow.problem
    saved, dt, M = problem.u.x.array.copy(), float(flow.dt.value), _PENCIL_SPREAD
    problem.u.x.array[:] = 0.0
    try:
        flow.dt.value = dt / M
        D = tangent(problem.solver)  # J(Δt/M) = K + M D/Δt
        flow.dt.value = dt * M
        K = tangent(problem.solver)  # J(MΔt) = K + D/(MΔt)
    finally:
        flow.dt.value = dt
        problem.u.x.array[:] = saved
    D.axpy(-1.0, K)
    D.scale(dt / (M - 1 / M))
    K.axpy(-1 / (M * dt), D)
    return K, D


def growth_rates(flow, n=10, target=0.0, tol=1e-12, resolution=False) -> Spectrum:
    """The ``n`` growth rates σ of small perturbations of the flow's present state nearest
    ``target`` (−K φ = σ D φ), with their modes (``resolution``: as in `solve_pencil`)."""
    K, D = flow_pencil(flow)
    try:
        K.scale(-1.0)
        return solve_pencil(K, D, n, target, tol, resolution)
    finally:
        _destroy(K, D)


def geometric_stiffness(problem, laws=None) -> PETSc.Mat:
    """K_σ[w, v] = ∫ t̄^{ab} ∂_a w · ∂_b v dS: the second variation of the membrane work
    ∫ t̄^{ab} δg_ab/2 dS at fixed t̄ (δ²g_ab = 2 ∂_a w · ∂_b v), the geometric stiffness of the
    present state's tension (the t̄ of ``laws``, default the problem's, in the mesh's cell
    coordinates), zero on Dirichlet rows. Classical linear buckling: K₀ φ = −λ K_σ φ with
    K_σ per unit load. With ``membrane="regge"`` the problem's own laws have handed their
    membrane moduli to `regge.ReggeMembrane`: pass the laws as given to the problem."""
    import ufl

    W, state = problem.solver.u.function_space, problem.state  # u, or (u, σ) of HHJ
    w = problem.displacement_of(ufl.TrialFunction(W))
    v = problem.displacement_of(ufl.TestFunction(W))
    E = ufl.Jacobian(problem.mesh)  # ∂_a = grad(·) E_a
    stresses = problem.stresses if laws is None else combine(list(laws), state)
    if stresses.tension is None:
        raise ValueError("geometric_stiffness: the laws supply no tension t̄")
    sigma = E * stresses.tension * E.T
    integrand = ufl.inner(ufl.grad(w) * sigma, ufl.grad(v)) * state.cur.area_ratio
    form = integrand * problem.measures.dx
    A = dolfinx.fem.petsc.assemble_matrix(compat.form(form), bcs=problem.bcs, diagonal=0.0)
    A.assemble()
    return A


def critical_factors(K0, K1, n=6, target=0.0, tol=1e-12) -> Spectrum:
    """The ``n`` parameters λ nearest ``target`` at which K₀ + λ K₁ is singular
    (K₀ φ = −λ K₁ φ)."""
    B = K1.copy()
    try:
        B.scale(-1.0)
        return solve_pencil(K0, B, n, target, tol)
    finally:
        B.destroy()


def solve_pencil(A, B, n, target, tol=1e-12, resolution=False) -> Spectrum:
    """A φ = λ B φ for the ``n`` eigenvalues nearest ``target`` (shift-and-invert, MUMPS).

    ``resolution``: also, per eigenvalue, its round-off sensitivity (`sensitivity`)

        ρ = u (|ψ|ᵀ|A||φ| + |λ| |ψ|ᵀ|B||φ|) / |ψᴴBφ|,   u = 2⁻⁵³,

    the first-order change of λ when every entry of A and B is perturbed by its unit
    round-off (Higham, *Accuracy and Stability of Numerical Algorithms*, §7.2's componentwise
    condition carried to the pencil): the absolute digits of λ that double precision can
    resolve. A stiff pencil resolves its small eigenvalues coarsely: on the S2 strip
    (K's bending rows 7e4 against D's friction 2e-3) ρ ≈ 1e-8 for every σ, from 0.003 to 11,
    and a different assembly order (another rank count) or fill-reducing ordering moves σ
    by 1e-9."""
    SLEPc = _slepc()
    t0 = MPI.Wtime()
    # the modes of spectra dropped without `Spectrum.close` wait in the garbage of this
    # communicator (petsc4py's, collective): a sweep frees them here, call by call
    release_garbage(A.getComm())
    eps = SLEPc.EPS().create(A.getComm())
    eps.setOperators(A, B)
    eps.setProblemType(SLEPc.EPS.ProblemType.GNHEP)
    eps.setDimensions(nev=n, ncv=max(2 * n + 16, 32))  # a wider basis: fewer restarts
    eps.setTolerances(tol, 500)
    eps.setTarget(target)
    eps.setWhichEigenpairs(SLEPc.EPS.Which.TARGET_MAGNITUDE)
    st = eps.getST()
    st.setType(SLEPc.ST.Type.SINVERT)
    st.setShift(target)
    _as_lu(st.getKSP())
    try:
        values, vectors, residuals, iterations = _eigenpairs(eps, A, n, target)
    finally:
        eps.destroy()  # with it the shifted factorisation (MUMPS), not left to PETSc's garbage
    order = np.argsort(np.abs(np.array(values) - target), kind="stable")[:n]
    _destroy(*(v for i, v in enumerate(vectors) if i not in order))
    rho = None
    if resolution:
        rho = np.array([sensitivity(A, B, values[i], vectors[i]) for i in order])
    return Spectrum(
        values=np.array(values)[order],
        vectors=[vectors[i] for i in order],
        dofs=A.getSize()[0],
        ranks=A.getComm().size,
        wall_s=MPI.Wtime() - t0,
        iterations=iterations,
        residuals=np.array(residuals)[order],
        resolution=rho,
    )


def _eigenpairs(eps, A, n, target):
    """Solve ``eps``; (values, right vectors, backward errors, iterations) of every
    converged pair."""
    SLEPc = _slepc()
    try:
        with _room(eps, "st_mat_mumps_icntl_14"):
            eps.setFromOptions()
            eps.solve()
    except PETSc.Error as err:
        raise RuntimeError(
            f"SLEPc failed near {target} ({err}): the target may be an eigenvalue (the "
            "shifted matrix is then singular, as for a free translation at σ = 0): move it"
        ) from err
    found = eps.getConverged()
    if found < n:
        raise RuntimeError(
            f"SLEPc converged {found} of the {n} eigenvalues asked for near {target} "
            f"(reason {eps.getConvergedReason()}): ask for fewer or move the target"
        )
    values, vectors, residuals = [], [], []
    for i in range(found):
        vr, vi = A.createVecs()
        values.append(eps.getEigenpair(i, vr, vi))
        vi.destroy()
        vectors.append(vr)
        residuals.append(eps.computeError(i, SLEPc.EPS.ErrorType.BACKWARD))
    return values, vectors, residuals, eps.getIterationNumber()


def _destroy(*objects) -> None:
    """Destroy PETSc objects now: petsc4py would put them into their communicator's
    garbage, which nothing here empties (`solvers.newton.release_garbage`; a growth-rate
    sweep kept 9.5 MB per call on the S2 strip, measured)."""
    for obj in objects:
        obj.destroy()


def _absolute(M) -> PETSc.Mat:
    """|M| entrywise, in M's layout."""
    rows, cols, vals = M.getValuesCSR()
    out = M.duplicate(copy=True)
    out.setValuesCSR(rows, cols, np.abs(vals))
    out.assemble()
    return out


def sensitivity(A, B, value, vector) -> float:
    """ρ of one eigenpair (λ, φ) of A φ = λ B φ (`solve_pencil`); NaN for a complex λ."""
    if abs(complex(value).imag) > 0:
        return np.nan
    lam = complex(value).real
    psi = left_vector(A, B, lam, vector)
    bilinear = bilinear_form(B, psi, vector)
    psi.abs()
    phi = vector.copy()
    phi.abs()
    bound = absolute_form(A, psi, phi) + abs(lam) * absolute_form(B, psi, phi)
    _destroy(psi, phi)
    return float(ROUNDOFF * bound / abs(bilinear))


def left_vector(A, B, value: float, vector) -> PETSc.Vec:
    """The left eigenvector ψ (ψᵀA = λψᵀB, |ψ| = 1) of the real eigenpair (λ, φ): two steps
    of inverse iteration on (A − λ̃B)ᵀ from φ, λ̃ a relative 1e-8 beside λ (MUMPS'
    transposed solve); a few digits of ψ are all a sensitivity needs."""
    C = A.copy()
    C.axpy(-(value + 1e-8 * max(abs(value), 1.0)), B)
    ksp = _lu(C)
    psi, rhs = vector.duplicate(), vector.copy()
    for _ in range(2):
        ksp.solveTranspose(rhs, psi)
        psi.scale(1.0 / psi.norm())
        psi.copy(rhs)
    _destroy(ksp, C, rhs)
    return psi


def bilinear_form(M, left, right) -> float:
    """leftᵀ M right."""
    work = M.createVecLeft()
    M.mult(right, work)
    value = left.dot(work)
    work.destroy()
    return value


def absolute_form(M, left, right) -> float:
    """leftᵀ |M| right, |M| entrywise."""
    absolute = _absolute(M)
    value = bilinear_form(absolute, left, right)
    absolute.destroy()
    return value


def _lu(C) -> PETSc.KSP:
    """A MUMPS LU of C with the workspace of `solve_pencil`."""
    ksp = PETSc.KSP().create(C.getComm())
    ksp.setOperators(C)
    _as_lu(ksp)
    with _room(ksp, "mat_mumps_icntl_14"):
        ksp.setFromOptions()
        ksp.setUp()
    return ksp


def _as_lu(ksp) -> None:
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")


@contextlib.contextmanager
def _room(obj, option):
    """MUMPS's ``option`` (its workspace, ICNTL(14)) at 400 % for ``obj`` while set up, under
    a prefix of its own, removed afterwards (nothing left in PETSc's options for the next
    solve): off-diagonal pivoting of these indefinite, non-symmetric pencils outgrows
    MUMPS's default estimate (INFOG(1) = -9 on the S2 strip)."""
    prefix = f"fa_stability_{next(_SOLVES)}_"
    obj.setOptionsPrefix(prefix)
    options = PETSc.Options()
    options[prefix + option] = 400
    try:
        yield
    finally:
        options.delValue(prefix + option)


def as_function(vector, V, name="mode") -> dolfinx.fem.Function:
    """An eigenvector as a displacement Function of V, scaled to a largest component of 1."""
    f = dolfinx.fem.Function(V, name=name)
    vector.copy(compat.petsc_vec(f))
    f.x.scatter_forward()
    peak = V.mesh.comm.allreduce(float(np.abs(f.x.array).max(initial=0.0)), op=MPI.MAX)
    if peak > 0:
        f.x.array[:] /= peak
    return f


def write_modes(path, spectrum, V, count=4) -> None:
    """The first ``count`` modes as the time steps 0, 1, … of one XDMF displacement field,
    interpolated into the mesh's geometric degree (ParaView: step through time, warp by
    vector)."""
    from fenics_active import fields
    from fenics_active.io import XDMFSeries

    out = dolfinx.fem.Function(fields.output_space(V.mesh, (3,)), name="mode")
    series = XDMFSeries(V.mesh, path)
    for i, vec in enumerate(spectrum.vectors[:count]):
        out.interpolate(as_function(vec, V))
        series.write([out], float(i))


def picture(path, spectrum, V, count=3, what="eigenvalue", amplitude=0.08, camera=None):
    """The first ``count`` modes side by side in one PNG (rank 0): the surface displaced by
    ``amplitude`` × its size along each mode, coloured by the mode's magnitude, titled by
    its eigenvalue (``what`` names it)."""
    import ufl

    from fenics_active import fields, plotting

    mesh = V.mesh
    out = fields.output_space(mesh, (3,))
    X = dolfinx.fem.Function(out)
    X.interpolate(lambda x: x)
    size = mesh.comm.allreduce(float(np.ptp(mesh.geometry.x, axis=0).max()), op=MPI.MAX)
    frames = []
    for i, vec in enumerate(spectrum.vectors[:count]):
        mode = dolfinx.fem.Function(out)
        mode.interpolate(as_function(vec, V))
        x = dolfinx.fem.Function(out)
        x.x.array[:] = X.x.array + amplitude * size * mode.x.array
        magnitude = ufl.sqrt(ufl.dot(mode, mode))
        frame = f"{path}.mode{i}.png"
        plotting.snapshot(x, frame, magnitude, name="|mode|", camera=camera, scalar_bar=False)
        frames.append(frame)
    if mesh.comm.rank != 0:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    images = [plt.imread(f) for f in frames]
    box = plotting.crop_box(images)
    images = [image[box] for image in images]
    fig, axes = plt.subplots(1, len(images), figsize=(4.2 * len(images), 3.6), squeeze=False)
    for i, (ax, image) in enumerate(zip(axes[0], images, strict=True)):
        ax.imshow(image)
        ax.set_axis_off()
        ax.set_title(f"mode {i}: {spectrum.values[i].real:.6g}", fontsize=10)
    fig.suptitle(f"{what}; colour: |mode|", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    for f in frames:
        pathlib.Path(f).unlink()
    return path
