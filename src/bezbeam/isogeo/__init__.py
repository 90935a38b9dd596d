"""Curves and the maps between Bézier control nets and ANCF nodal coordinates.

Needs only numpy and scipy; knows nothing of the solver or of file formats. The fits
(:mod:`.fit`: ``CubicChain``, ``approximate``, ``to_cubic_chain``) are imported on first
use: a scenario of lines and Bézier curves never fits one (about 1 ms at every import).
"""

from typing import TYPE_CHECKING, Any

from ..errors import GeometryError
from .bezier import (
    arc_length,
    as_chain,
    bernstein,
    chain_from_line,
    chain_lengths,
    closest_point,
    evaluate,
    evaluate_each,
    split,
    split_chain,
    sub_segment,
    sub_segments,
    unit_normal,
    unit_normals,
)
from .bspline import (
    bezier_extraction,
    bezier_knots,
    bezier_to_spline,
    closest_parameter,
    elevate,
    extract_bezier,
    insert_knot,
    reverse_spline,
    sub_spline,
    to_cubic,
)
from .reference import ReferenceMesh, join_beams, mesh_chain, mesh_chains, reference_mesh
from .transform import (
    CONTINUITIES,
    ancf_dofs,
    ancf_gather,
    ancf_to_nets,
    bezier_dofs,
    bezier_gather,
    bezier_pick,
    block_diagonal,
    element_map,
    element_map_inverse,
    element_maps,
    element_maps_inverse,
    nets_to_ancf,
)

if TYPE_CHECKING:
    from .fit import CubicChain, approximate, to_cubic_chain

_FIT = ("CubicChain", "approximate", "to_cubic_chain")


def __getattr__(name: str) -> Any:
    if name in _FIT:
        from . import fit

        return getattr(fit, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "CONTINUITIES",
    "CubicChain",
    "approximate",
    "bezier_extraction",
    "bezier_knots",
    "bezier_to_spline",
    "closest_parameter",
    "elevate",
    "extract_bezier",
    "insert_knot",
    "reverse_spline",
    "sub_spline",
    "to_cubic",
    "to_cubic_chain",
    "GeometryError",
    "ReferenceMesh",
    "ancf_dofs",
    "ancf_gather",
    "ancf_to_nets",
    "arc_length",
    "as_chain",
    "bernstein",
    "bezier_dofs",
    "bezier_gather",
    "bezier_pick",
    "block_diagonal",
    "chain_from_line",
    "chain_lengths",
    "closest_point",
    "element_map",
    "element_map_inverse",
    "element_maps",
    "element_maps_inverse",
    "evaluate",
    "evaluate_each",
    "join_beams",
    "mesh_chain",
    "mesh_chains",
    "nets_to_ancf",
    "reference_mesh",
    "split",
    "split_chain",
    "sub_segment",
    "sub_segments",
    "unit_normal",
    "unit_normals",
]
