"""Cross-section and material data."""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material (SI units)."""

    E: float
    nu: float
    rho: float

    @property
    def G(self) -> float:
        """Shear modulus ``E / (2 (1 + nu))``."""
        return self.E / (2.0 * (1.0 + self.nu))


@dataclass(frozen=True)
class Section:
    """Rectangular cross-section ``height x width`` (an area + inertia pair maps to one).

    ``shear_coefficient=None`` means Cowper's rectangle value ``10(1+nu)/(12+11nu)``.
    """

    height: float
    width: float
    shear_coefficient: float | None = None

    @classmethod
    def from_area_inertia(
        cls, area: float, inertia: float, shear_coefficient: float | None = None
    ) -> Section:
        """The rectangle with the same area and second moment of area."""
        height = math.sqrt(12.0 * inertia / area)
        return cls(height=height, width=area / height, shear_coefficient=shear_coefficient)

    @property
    def area(self) -> float:
        return self.height * self.width

    @property
    def inertia(self) -> float:
        return self.width * self.height**3 / 12.0

    def shear_factor(self, nu: float) -> float:
        """Shear coefficient ``k``: the given one, else Cowper's for a rectangle."""
        if self.shear_coefficient is not None:
            return self.shear_coefficient
        return 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu)
