"""bezbeam: CAD curves to 2D shear-deformable ANCF / Bézier beam dynamics.

Layers (imports point one way): ``cli -> io -> solver -> isogeo``.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("bezbeam")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0"
