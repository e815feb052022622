"""PETSc options of the shell solvers: the defaults, and how a solver sets its own."""

from __future__ import annotations

import os
import sys

from petsc4py import PETSc

DEFAULT_OPTIONS = {
    "snes_type": "newtonls",
    "snes_linesearch_type": "basic",
    # relative only: 1e-9 of the initial residual lies above the round-off floor of stiff
    # shells (~1e-10 |R_0| measured on the roll-up), where rtol 1e-10 wasted an iteration
    "snes_rtol": 1e-9,
    # no absolute test: only an exactly zero residual passes (the smallest normal double)
    "snes_atol": 2.2250738585072014e-308,
    "snes_max_it": 25,
    "ksp_type": "preonly",
    "pc_type": "lu",
    "pc_factor_mat_solver_type": "mumps",
}


def _is_value(token: str) -> bool:
    """A token after an option is its value unless it is the next option (``-1e-8`` is a
    value)."""
    if not token.startswith("-"):
        return True
    try:
        float(token)
        return True
    except ValueError:
        return False


def user_options(prefix: str) -> list[tuple[str, str]]:
    """The user's ``-PREFIX...`` options: those of the ``PETSC_OPTIONS`` environment variable,
    then those of the command line (PETSc's own order: the command line wins)."""
    found = []
    for tokens in (os.environ.get("PETSC_OPTIONS", "").split(), sys.argv[1:]):
        for i, token in enumerate(tokens):
            if token.startswith("-" + prefix):
                follows = i + 1 < len(tokens) and _is_value(tokens[i + 1])
                found.append((token[1:], tokens[i + 1] if follows else ""))
    return found


def apply_options(prefix: str, options: dict) -> None:
    """``options`` into PETSc's options database under ``prefix``, then the user's
    ``-PREFIX...`` options over them (`user_options`: petsc4py is initialised by DOLFINx
    before a script can pass sys.argv to it, so command line options would otherwise be
    ignored, and clearing the prefix below would drop those of ``PETSC_OPTIONS``). What an
    earlier solver left under the prefix is cleared first, so one problem's options never
    leak into the next problem with the same prefix."""
    db = PETSc.Options()
    for key in [k for k in db.getAll() if k.startswith(prefix)]:
        db.delValue(key)
    for key, value in options.items():
        db[prefix + key] = value
    for key, value in user_options(prefix):
        db[key] = value
