"""The error type of the geometry layer."""


class GeometryError(ValueError):
    """Invalid geometry: wrong counts, degenerate curves, impossible continuity."""
