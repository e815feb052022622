"""Scenes: a geometry, its laws, edge conditions and constraints, and the parameter a run
ramps, built in one place for the demos, the validation cases and the benchmarks alike.

A scene builder returns the problem with the handles a run needs (the activity to ramp,
the constraint whose multiplier is reported); what a run then does with it (the targets,
the output, the pictures, the reference it is checked against) stays with the run.

- `furrow.ventral_furrow`: apical constriction of a ventral band on an ellipsoidal embryo
  at fixed volume (`demos/ventral_furrow.py`, `benchmarks/furrow_methods.py`).
- `sheet.apical_sheet`: a band of active torque folds a clamped strip in plane strain
  (`demos/apical_constriction_sheet.py`; benchmarks.md E2).
- `cortex.cortex_ring`: a viscous active sphere with an equatorial ring of tension
  constricts at fixed volume (`demos/cortex_cytokinesis.py`, case `cortex-ring`).
- `cortex_octant.cortex_octant`: the cortex problem of active-viscous-shell on an eighth
  sphere (`demos/cortex_side_by_side.py`, case `cortex-octant`).
- `self_organised.self_organised_sphere`: a viscous sphere whose tension is set by a
  regulator its own flow carries (`demos/self_organised_constriction.py`).

The validation cases keep their references (exact or published) beside the cases, in
`validation`; a scene holds no reference.
"""

from fenics_active.scenes.furrow import Furrow, ventral_furrow
from fenics_active.scenes.sheet import Sheet, apical_sheet

__all__ = ["Furrow", "Sheet", "apical_sheet", "ventral_furrow"]
