"""The validation registry: named cases with exact or published answers.

A case is a function ``case(level) -> list[Record]`` registered with `register`. ``level`` is
"full" (the resolution at which the issue's tolerance is checked; the CLI's default) or
"coarse" (the same case on coarser meshes, run by pytest, with its own stated tolerance).
`fenics-active validate` runs cases and prints a table; ``--json`` writes the records.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable

import numpy as np
from mpi4py import MPI

CASES: dict[str, Callable] = {}
LEVELS = ("full", "coarse")


@dataclasses.dataclass
class Record:
    case: str
    quantity: str
    value: float
    reference: float
    relative_error: float
    tolerance: float
    passed: bool
    dofs: int
    ranks: int
    snes_iterations: int
    wall_s: float
    # the value's absolute round-off sensitivity where the case measures it (eigenvalues:
    # `stability.solve_pencil`); `compare` allows it on top of its rtol
    resolution: float = 0.0


def register(name: str):
    def decorate(fn):
        CASES[name] = fn
        return fn

    return decorate


def record(case, quantity, value, reference, tolerance, run, scale=None, resolution=0.0) -> Record:
    """A Record; the relative error is |value - reference| / scale (default |reference|);
    ``resolution``: the value's round-off sensitivity, where measured (`Record`)."""
    scale = abs(reference) if scale is None else scale
    err = abs(value - reference) / scale
    return Record(
        case,
        quantity,
        float(value),
        float(reference),
        float(err),
        float(tolerance),
        bool(err <= tolerance),
        run.dofs,
        run.ranks,
        run.iterations,
        run.wall_s,
        float(resolution),
    )


def bound(case, quantity, value, limit, run) -> Record:
    """A Record for an upper bound: passed if value ≤ limit; the relative error is the
    relative excess max(0, value/limit - 1) and the tolerance 0."""
    excess = max(0.0, value / limit - 1.0) if np.isfinite(value) else np.inf
    return Record(
        case,
        quantity,
        float(value),
        float(limit),
        float(excess),
        0.0,
        bool(value <= limit),
        run.dofs,
        run.ranks,
        run.iterations,
        run.wall_s,
    )


@dataclasses.dataclass
class RunStats:
    """DOFs, ranks, total SNES iterations and wall time of one case's solves."""

    dofs: int = 0
    ranks: int = MPI.COMM_WORLD.size
    iterations: int = 0
    wall_s: float = 0.0
    solve_s: float = 0.0  # the SNES solves alone (no set-up, no JIT)
    steps: int = 0  # accepted continuation steps
    _t0: float = dataclasses.field(default_factory=time.perf_counter)

    def add(self, history, dofs):
        self.dofs = dofs
        self.iterations += sum(r.report.iterations for r in history)
        self.solve_s += sum(r.report.wall_s for r in history)
        self.steps += len(history)

    def stop(self):
        self.wall_s = time.perf_counter() - self._t0
        return self


def load_cases() -> dict[str, Callable]:
    """Import the modules that register cases; the registry."""
    from fenics_active.validation import (  # noqa: F401
        chiral,
        cortex_octant,
        elastic,
        mechanochemistry,
        snapthrough,
        stability,
        torque,
        viscous,
    )

    return CASES


def run(names=None, level="full", log=print, membrane=None, bending=None) -> list[Record]:
    """Run the cases ``names`` (default all) at ``level``; problems that do not choose
    their membrane discretisation use ``membrane``, and those built by `problem.shell`
    without a bending method ``bending`` (`problem.method_defaults`; None: the package's
    defaults)."""
    from fenics_active.problem import defaults, method_defaults

    load_cases()
    names = names if names else list(CASES)
    unknown = [n for n in names if n not in CASES]
    if unknown:
        raise KeyError(f"unknown case(s) {unknown}; known: {sorted(CASES)}")
    if level not in LEVELS:
        raise ValueError(f"level must be one of {LEVELS}, got {level!r}")
    records = []
    with method_defaults(membrane, bending=bending):
        chosen = defaults()
        for name in names:
            log(
                f"== {name} ({level}, membrane {chosen['membrane']}, bending {chosen['bending']}"
                " where the case does not choose)"
            )
            records += CASES[name](level)
    return records


def table(records) -> str:
    head = (
        f"{'case':<14} {'quantity':<36} {'value':>11} {'reference':>11} {'rel.err':>9} "
        f"{'tol':>8}  ok    dofs ranks  its  wall_s"
    )
    lines = [head, "-" * len(head)]
    for r in records:
        ok = "yes" if r.passed else "NO "
        lines.append(
            f"{r.case:<14} {r.quantity:<36} {r.value:11.5g} {r.reference:11.5g} "
            f"{r.relative_error:9.2e} {r.tolerance:8.1e}  {ok} {r.dofs:7d} {r.ranks:5d} "
            f"{r.snes_iterations:4d} {r.wall_s:7.1f}"
        )
    return "\n".join(lines)


def _scale(r: dict) -> float:
    """The scale a record's error is measured in: recovered from its relative error, else
    |reference|, else |value| (1 if all vanish)."""
    if r["relative_error"] > 0 and np.isfinite(r["relative_error"]) and r["tolerance"] > 0:
        return abs(r["value"] - r["reference"]) / r["relative_error"]
    return abs(r["reference"]) or abs(r["value"]) or 1.0


def compare(files, rtol: float = 1e-9, log=print) -> int:
    """0 if every record of the first JSON file (`validate --json`) has the same value in
    every other file to ``rtol`` of its scale (`_scale`) plus the larger of the two
    records' round-off resolutions (`Record.resolution`: 0 where not measured), and the
    same records exist in all; 1 otherwise. Prints the largest difference per case (over
    the scale) and the ranks of each file, and how many records needed their resolution."""
    import json
    import pathlib

    runs = [json.loads(pathlib.Path(f).read_text()) for f in files]
    keyed = [{(r["case"], r["quantity"]): r for r in run} for run in runs]
    first, failed, worst, resolved = keyed[0], [], {}, 0
    for other, name in zip(keyed[1:], files[1:], strict=True):
        missing = set(first) ^ set(other)
        if missing:
            failed.append(f"{name}: records differ from {files[0]}: {sorted(missing)[:3]}")
        for key in set(first) & set(other):
            a, b = first[key], other[key]
            gap, scale = abs(a["value"] - b["value"]), _scale(a)
            allowed = max(a.get("resolution", 0.0), b.get("resolution", 0.0))
            worst[key[0]] = max(worst.get(key[0], 0.0), gap / scale)
            resolved += rtol * scale < gap <= rtol * scale + allowed
            if not gap <= rtol * scale + allowed:
                failed.append(f"{key[0]} / {key[1]}: {a['value']!r} vs {b['value']!r} ({name})")
    ranks = ", ".join(
        f"{f}: {run[0]['ranks'] if run else '?'} ranks" for f, run in zip(files, runs, strict=True)
    )
    log(f"compared {len(first)} records ({ranks})")
    for case, diff in sorted(worst.items()):
        log(f"  {case:<24} largest relative difference {diff:.2e}")
    if resolved:
        log(f"  {resolved} comparisons beyond {rtol:g} of the scale, within the resolution")
    for line in failed:
        log("DIFFERS " + line)
    log(f"{'agree' if not failed else 'differ'} to {rtol:g}")
    return 1 if failed else 0
