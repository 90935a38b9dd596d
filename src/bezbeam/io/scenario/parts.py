"""The parts of a scenario that a scenario of beams alone does without, imported by the
scenarios that have them (a class costs its module's import about 0.4 ms): joints
between curves, attached masses, a section given by its resultants."""

from __future__ import annotations

from dataclasses import dataclass

from ... import vocabulary as V
from .motion import Where


@dataclass(frozen=True)
class JointSpec:
    """A joint between curves (``rigid`` or ``pin``); ``key`` its table (``joint[3]``)."""

    at: tuple[float, float]
    type: str
    key: str = ""


@dataclass(frozen=True)
class MassSpec:
    """``[[mass]]``: ``mass`` (kg) and ``inertia`` (kg m^2 about the node) at a node."""

    at: Where
    mass: float
    inertia: float = V.MASS_INERTIA


@dataclass(frozen=True)
class Resultants:
    """``[section]`` given by its resultants (SI): axial, shear and bending stiffness,
    mass and rotary inertia per unit length."""

    EA: float
    kGA: float
    EI: float
    rhoA: float
    rhoI: float
