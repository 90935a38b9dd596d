"""Scenario files: schema (:mod:`.schema`), parsing (:mod:`.parse`; supports, motions,
the initial state and time values in :mod:`.motion`; the parts a scenario of beams alone
does without, curve joints, masses, section resultants, in :mod:`.parts`), writing
(:mod:`.write`)."""

from typing import TYPE_CHECKING, Any

from .motion import InitialSpec, SupportSpec, Where, time_value
from .parse import (
    OVERRIDES,
    LoadSpec,
    Scenario,
    parse_scenario,
    read_document,
    read_scenario,
)

if TYPE_CHECKING:
    from .parts import JointSpec, Resultants

__all__ = [
    "OVERRIDES",
    "InitialSpec",
    "JointSpec",
    "LoadSpec",
    "Resultants",
    "Scenario",
    "SupportSpec",
    "Where",
    "parse_scenario",
    "read_document",
    "read_scenario",
    "time_value",
]


def __getattr__(name: str) -> Any:
    # .parts on first use: a scenario of beams alone makes none of its classes
    if name in ("JointSpec", "Resultants"):
        from . import parts

        return getattr(parts, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
