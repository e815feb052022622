"""The stress triple of the virtual work, and how laws combine."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import dolfinx
import numpy as np
import ufl
from mpi4py import MPI


class CoefficientError(ValueError):
    """A constitutive coefficient that is not finite or not thermodynamically admissible."""


@dataclass
class Stresses:
    """t̄^{ij} (2×2 contravariant), m̄^i_j (2×2, [i, j]) and m_n^i (2-vector); None = absent.

    All are per unit length of the deformed surface, in the convected coordinates of the cell
    (label ``VirtualWork2``).
    """

    tension: ufl.core.expr.Expr | None = None
    moment: ufl.core.expr.Expr | None = None
    normal_torque: ufl.core.expr.Expr | None = None

    def __add__(self, other: Stresses) -> Stresses:
        def add(a, b):
            return b if a is None else a if b is None else a + b

        return Stresses(
            add(self.tension, other.tension),
            add(self.moment, other.moment),
            add(self.normal_torque, other.normal_torque),
        )


@runtime_checkable
class ElasticMembrane(Protocol):
    """A law whose tension contains an elastic membrane energy (E1, E2) that a problem may
    discretise itself (`regge.ReggeMembrane`): ``membrane_moduli()`` gives (E1, E2), or None
    if this instance has none, and ``without_membrane()`` the rest of the law (or None)."""

    def membrane_moduli(self): ...

    def without_membrane(self): ...


class Law(Protocol):
    """What every law supplies: its stresses at a state (`Stresses`: t̄, m̄, m_n, any of
    them None) and the bending stiffness of the edge penalty (0 without one)."""

    def stresses(self, state) -> Stresses: ...

    def bending_scale(self): ...


# What a law may supply besides (`problem.ShellProblem` asks for each by isinstance):


@runtime_checkable
class CurvatureStiffening(Protocol):
    """Moments that depend on the curvature inside cells and must stiffen the edge penalty
    (`laws.ActiveSurface`): their stiffness at ``state``, or None."""

    def curvature_stiffness(self, state): ...


@runtime_checkable
class CurvatureMoment(Protocol):
    """Moments linear in the current curvature C_i^j (`laws.ActiveSurface`'s ζ'_c, ζ̃_c):
    (a, b) at ``state`` such that the law's m̄ (the matrix [i, j] = m̄^i_j) is its value with
    the rest curvature in place of the current one plus a κᵀ + b tr(κ) I, κ the
    `kinematics.ShellState.bending_strain` C_i^j − C⁰_i^j; or None. A mixed method
    (`hhj_shell`) moves that part into its compliance, so that it sees the edge kinks."""

    def curvature_moduli(self, state): ...


@runtime_checkable
class OddCurvatureMoment(Protocol):
    """An odd moment linear in the current curvature (`laws.ActiveSurface`'s ζ_PC): c at
    ``state`` such that the law's m̄ is its value with the rest curvature in place of the
    current one plus c Q(κ), Q(K) = (A + Aᵀ) g with A = g⁻¹ ε g⁻¹ K for the mixed κ of
    `CurvatureMoment` (the paper's P(X)^{ij} = ε^i_k X^{kj} + ε^j_k X^{ki} of κ, lowered);
    or None. `hhj_shell` moves c into its compliance, beside the odd Hookean modulus F_PC."""

    def odd_curvature_modulus(self, state): ...


@runtime_checkable
class Hyperelastic(Protocol):
    """A law whose stresses derive from an energy of its strains where ``hyperelastic()``
    says so: its share of a quasi-static Jacobian is then symmetric
    (`problem.ShellProblem.symmetric_jacobian`; its linear response, ``linear=True``)."""

    def hyperelastic(self) -> bool: ...


@runtime_checkable
class RateBending(Protocol):
    """A bending viscosity: the stiffness of the penalty on the kinks' change over a step."""

    def rate_bending_scale(self, state): ...


@runtime_checkable
class TorqueStiff(Protocol):
    """A normal-torque modulus: the stiffness of the penalty on the in-plane rotation's jump."""

    def torque_scale(self): ...


@runtime_checkable
class RateTorque(Protocol):
    """A normal-torque viscosity: the stiffness of that penalty on the jump's change."""

    def rate_torque_scale(self, state): ...


@runtime_checkable
class FuelCoupled(Protocol):
    """A reactive law driven by Δμ (`laws.ActiveSurface`): the fuel's reaction rate r and
    flux j^i that return the power of its stresses (labels ``ConstitutiveEquationr``,
    ``ConstitutiveEquationj``), each None where the law has no such term, and ∂_i Δμ."""

    def delta_mu_of(self, state): ...

    def reaction_rate(self, state): ...

    def fuel_flux(self, state): ...

    def fuel_gradient(self, state): ...


def membrane_moduli(law):
    """(E1, E2) of ``law``'s elastic membrane, or None (laws without one, see
    `ElasticMembrane`)."""
    return law.membrane_moduli() if isinstance(law, ElasticMembrane) else None


def combine(laws: Iterable[Law], state) -> Stresses:
    """Sum of the stresses of ``laws`` at ``state``."""
    total = Stresses()
    for law in laws:
        total = total + law.stresses(state)
    return total


def finite(name: str, value) -> None:
    """Refuse a NaN or infinite coefficient given as a number, a Constant or a Function
    (every dof, on all ranks: call it collectively). UFL expressions are taken as given:
    they can only be checked where they are evaluated."""
    if isinstance(value, dolfinx.fem.Function):
        comm = value.function_space.mesh.comm
        if not comm.allreduce(bool(np.all(np.isfinite(value.x.array))), op=MPI.LAND):
            raise CoefficientError(f"coefficient {name} (Function {value.name!r}) is not finite")
        return
    if isinstance(value, dolfinx.fem.Constant):
        values = value.value.ravel().tolist()
    elif isinstance(value, (int, float)):
        values = [value]
    else:
        return
    if not all(math.isfinite(v) for v in values):
        shown = values[0] if len(values) == 1 else values
        raise CoefficientError(f"coefficient {name} = {shown!r} is not finite")


def smallest(value):
    """The smallest value a coefficient takes: a number, a Constant's smallest entry, a
    Function's smallest dof over all ranks (a sufficient admissibility check); None for a
    UFL expression."""
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, dolfinx.fem.Constant):
        return float(np.min(value.value))
    if isinstance(value, dolfinx.fem.Function):
        local = np.min(value.x.array) if value.x.array.size else np.inf
        return float(value.function_space.mesh.comm.allreduce(local, op=MPI.MIN))
    return None


def as_ufl(value, mesh):
    """A number as a dolfinx Constant on ``mesh`` (so it can change without recompiling)."""
    if isinstance(value, (int, float)):
        return dolfinx.fem.Constant(mesh, dolfinx.default_scalar_type(value))
    return value
