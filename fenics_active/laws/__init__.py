"""Constitutive laws: plain objects that return the stresses of the virtual work.

A law has a method ``stresses(state) -> Stresses`` (state: `kinematics.ShellState`), which
returns UFL expressions for any of t̄^{ij}, m̄^i_j and m_n^i (label ``VirtualWork2``), and
``bending_scale()``, the bending stiffness that scales the edge penalty of the C0 interior
penalty method (0 for laws without bending stiffness). Laws combine by `combine`: only the
terms some law supplies enter the residual.
"""

from fenics_active.laws.active import ActiveSurface
from fenics_active.laws.base import Stresses, combine
from fenics_active.laws.helfrich import Helfrich
from fenics_active.laws.hookean import HookeanShell
from fenics_active.laws.viscous import ViscousSurface

__all__ = ["ActiveSurface", "Helfrich", "HookeanShell", "Stresses", "ViscousSurface", "combine"]
