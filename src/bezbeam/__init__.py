"""bezbeam: CAD curves to 2D shear-deformable ANCF / Bézier beam dynamics.

Layers (imports point one way): ``cli -> io -> solver -> isogeo``. The public API
is small and imported lazily, so ``import bezbeam`` (and ``bezbeam --help``) stay fast::

    import bezbeam
    scenario = bezbeam.load("samples/pendulum.toml").with_overrides(t_end=0.1)
    result = bezbeam.run(scenario, "results/pendulum")   # a Result: status, summary, output
"""

from __future__ import annotations

import os
from importlib.metadata import PackageNotFoundError, version
from typing import TYPE_CHECKING, Any

try:
    __version__ = version("bezbeam")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0"

if TYPE_CHECKING:
    from .io.runner import Result
    from .io.scenario import Scenario

__all__ = ["Result", "Scenario", "__version__", "load", "run"]


def load(path: str | os.PathLike[str]) -> Scenario:
    """Read and validate a scenario file (raises ``bezbeam.io.errors.InputError``)."""
    from .io.scenario import read_scenario

    return read_scenario(path)


def run(scenario: Scenario, output: str | os.PathLike[str], quiet: bool = True, **options: Any) -> Result:
    """Solve ``scenario`` into the folder ``output`` (see ``bezbeam run --help``)."""
    from .io.runner import execute

    return execute(scenario, output, quiet=quiet, **options)


def __getattr__(name: str) -> Any:
    if name == "Scenario":
        from .io.scenario import Scenario

        return Scenario
    if name == "Result":
        from .io.runner import Result

        return Result
    raise AttributeError(f"module 'bezbeam' has no attribute {name!r}")
