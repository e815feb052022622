"""Case `cortex-octant`: the cortex problem of active-viscous-shell (`scenes.cortex_octant`,
the scene and the anchor's coefficients) against an independent axisymmetric solution of
the same problem."""

from __future__ import annotations

import numpy as np

from fenics_active.scenes.cortex_octant import REUSED_JACOBIAN, cortex_octant, furrow_radius
from fenics_active.validation import RunStats, record, register

# The axisymmetric solution of the same problem (docs/derivations/cortex_octant_axisymmetric.py:
# the meridian from the pole to the division plane, backward Euler, Δt = 0.02, N = 800
# elements): {t: furrow radius}. N = 400 moves them by ≤ 2.0e-4 (relative), N = 100 by
# ≤ 4.0e-3.
CORTEX_OCTANT_AXISYMMETRIC = {
    0.5: 0.8783006, 1.0: 0.8060084, 2.0: 0.7178794, 3.0: 0.6644101, 4.0: 0.6249831,
}  # fmt: skip


@register("cortex-octant")
def cortex_octant_case(level: str):
    """The furrow radius of the cortex side by side's problem (`cortex_octant`, ALE, the
    anchor's time step Δt = 0.02) against its axisymmetric solution with the same scheme
    and Δt (`CORTEX_OCTANT_AXISYMMETRIC`), an independent 1D code: full, the anchor's mesh,
    the Jacobian kept across steps as the demo runs it, at t = 1, 2, 3, 4; coarse, both
    mesh sizes doubled and Newton's matrix fresh in every iteration (its records are
    compared across rank counts), at t = 0.5 and 1. Measured (2026-12-23): full ≤ 3.4e-4
    (tolerance 2e-3), and up to t = 10 ≤ 3.1e-3, 1.4e-2 at t = 14 (where the 1D solution's
    own N = 400 → 800 change is 5.1e-3); coarse ≤ 1.2e-5 (tolerance 1e-3). The anchor's own
    run is 4.0 % below this reference at t = 4; the 1D solution stepped as the anchor steps
    (forward Euler in the geometry) 1.4 % (README, the cortex side by side). Sensitivity
    (coarse, t = 1): ζ_p 10 % larger moves the radius by −2.2 %, k_d 10 % larger by +0.48 %."""
    h_scale, times, tol, options = (
        (1.0, (1.0, 2.0, 3.0, 4.0), 2e-3, REUSED_JACOBIAN)
        if level == "full"
        else (2.0, (0.5, 1.0), 1e-3, None)
    )
    stats = RunStats()
    flow, _ = cortex_octant(h_scale=h_scale, options=options)
    radius = {}
    while flow.time < times[-1] - 1e-9:
        flow.step()
        radius[round(flow.time, 9)] = furrow_radius(flow)
    stats.iterations = sum(r.iterations for r in flow.history)
    stats.dofs = flow.problem.solver.dofs
    stats.stop()
    return [
        record(
            "cortex-octant",
            f"furrow radius at t = {t:g} (axisymmetric reference)",
            radius.get(t, np.nan),
            CORTEX_OCTANT_AXISYMMETRIC[t],
            tol,
            stats,
        )
        for t in times
    ]
