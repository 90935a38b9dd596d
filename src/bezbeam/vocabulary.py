"""The words and defaults of bezbeam, in one place (no numpy, imported by every layer).

Every name a scenario file, the command line or the Python API accepts for a choice,
and every default value, is defined here once; the parser, the solver and the CLI
import them from here. Exit codes of the ``bezbeam`` command are here too.
"""

from __future__ import annotations

# -- choices -----------------------------------------------------------------------
ELEMENTS = ("bezier", "ancf")
"""Beam elements: the Bézier control-net form (Guo et al.) and ANCF (Omar & Shabana)."""
CONTINUITIES = ("C1", "C0")
"""Continuity between elements; C0 (free tangent handles) is Bézier-only."""
MODELS = ("structural", "continuum")
"""Elastic force models: the elastic line (shear beam) and plane-stress St. Venant-Kirchhoff."""
CURVATURES = ("mean", "gauss")
"""Bending measure of the structural model."""
AXIAL_STRAINS = ("mean", "gauss")
"""Axial strain of the structural model: the element mean (with a small fraction of the
pointwise strain against hourglass modes; no membrane locking of curved beams), or the
pointwise strain at the Gauss points (the model before 2026-12-16)."""
SUPPORT_TYPES = ("pin", "clamp", "fixed", "slider")
"""Supports: position; position and cross-section; every coordinate of the node; the
position on a line (``direction``), free to slide along it and to turn."""
MOTION_KEYS = ("x", "y", "angle")
"""A support's prescribed motion: displacement of the node (m) and rotation of the held
cross-section (rad, counter-clockwise); each a number or a formula in ``t``, missing = 0."""
TURNING_SUPPORTS = ("clamp", "fixed")
"""Supports that hold the cross-section, so that a motion may turn it (``angle``)."""
JOINT_TYPES = ("rigid", "pin")
"""Joints where beams meet."""
CURVE_JOINT_ALIASES = {"fixed": "rigid", "revolute": "pin"}
"""The body-joint words a curve joint (a ``[[joint]]`` without ``connects``) also takes."""
BODY_JOINT_TYPES = ("revolute", "prismatic", "fixed")
"""Joints with ``connects = [A, B]``: positions equal and rotations free; relative motion
along ``direction`` with rotations equal; a rigid connection."""
GROUND = "ground"
"""A joint or spring side that is fixed in space."""
BEAM = "beam"
"""A joint or spring side that is the beam node at the joint's point."""
CONTOUR_JOINTS = ("revolute", "fixed")
"""``[[body]] joints``: the joint made where a beam touches a ``from`` body's contour."""
LOAD_TYPES = ("gravity", "point", "distributed", "torque")
"""Loads: gravity, a point force and/or moment at a node, a distributed load (``q`` per
reference length, fixed direction, and/or a follower ``pressure``) on all or one curve, a
torque on a rigid body."""
TIME_TYPES = ("constant", "ramp", "sine", "table", "expression")
"""Time functions of a load (``expression``: a formula in ``t``, see below)."""
FORMULA_VARIABLE = "t"
"""The variable of a formula (time, s)."""
FORMULA_CONSTANTS = ("pi", "e")
FORMULA_FUNCTIONS = {
    "sin": 1,
    "cos": 1,
    "tan": 1,
    "exp": 1,
    "log": 1,
    "sqrt": 1,
    "abs": 1,
    "tanh": 1,
    "sinh": 1,
    "cosh": 1,
    "arctan": 1,
    "arctan2": 2,
    "min": 2,
    "max": 2,
    "where": 3,
}
"""The functions of a formula and their number of arguments (``log`` is natural,
``arctan2(y, x)`` the angle of ``(x, y)``, ``where(cond, a, b)`` is ``a`` where ``cond``
holds, else ``b``)."""
FORMULA_COMPARISONS = ("<", "<=", ">", ">=")
"""The comparisons of a formula, allowed only as the condition of ``where``."""
ANALYSES = ("dynamic", "static", "modes", "buckling")
STATIC_PATHS = ("load", "arc-length")
"""How a static analysis follows the equilibrium path: equal load steps up to the full load,
or arc-length continuation (through limit points and snap-backs)."""
CRITICAL_KINDS = ("limit", "bifurcation")
"""Critical points found on a static path: the load factor turns, or the tangent loses
definiteness while the load goes on rising."""
INTEGRATORS = ("generalized-alpha", "radau", "bdf")
ENGINES = ("auto", "compiled", "numpy")
"""Implementations of a generalized-alpha step: ``auto`` takes ``compiled`` where it covers
the problem."""
SECTION_RESULTANTS = ("EA", "kGA", "EI", "rhoA", "rhoI")
"""The section resultants: axial, shear and bending stiffness, mass and rotary inertia per length."""
LOCATIONS = ("start", "end")
"""Named places on a structure (else an ``[x, y]`` reference point)."""

# -- defaults ----------------------------------------------------------------------
ELEMENT = "bezier"
ELEMENT_COUNT = 8
CONTINUITY = "C1"
MODEL = "structural"
CURVATURE = "mean"
AXIAL_STRAIN = "mean"
AXIAL_HOURGLASS = 1000.0
"""The structural model's ``axial_strain = "mean"`` keeps the fraction
``min(1, AXIAL_HOURGLASS (EI/EA) / L0^2)`` of the pointwise axial energy of an element of
reference length ``L0`` (hourglass control of the nodal tangent lengths)."""
POISSON_SPLIT = True
PENALTY = 1.0
"""Scale of the cross-section penalty of the structural model."""
NU = 0.3
RETARDATION = 0.0
"""``[material] retardation``: Kelvin-Voigt retardation time (s) of the material damping (0: none)."""
MASS_INERTIA = 0.0
"""``[[mass]] inertia``: rotary inertia of an attached mass about its node (kg m^2)."""
BODY_ANGLE = 0.0
"""``[[body]] angle``: the body's angle at the reference (rad)."""
BODY_RADIUS = 0.02
"""The circle drawn for a body without ``outline`` or ``radius``, times the structure's size."""
OUTLINE_SAMPLES = 16
"""Points per cubic segment of a ``from`` body's drawn outline."""
CIRCLE_SAMPLES = 48
"""Points of a circular body's drawn outline."""
JOINT_TOLERANCE = 1e-6
"""A joint's point is on a beam (or a beam touches a contour) within this distance, times the
structure's size (its bounding box's largest side)."""
GRAVITY = (0.0, -9.81)
INITIAL_CENTER = (0.0, 0.0)
"""The point an initial angular velocity turns about, unless ``center`` says."""
ANALYSIS = "dynamic"
T_END = 1.0
DT = 1e-3
INTEGRATOR = "generalized-alpha"
RHO_INF = 0.8
"""Spectral radius at infinity of the generalized-alpha method."""
ENGINE = "auto"
STATIC_STEPS = 10
"""Load steps (``path = "load"``) or the most continuation steps (``"arc-length"``)."""
STATIC_PATH = "load"
ARC_LENGTH_ITERATIONS = 5
"""Newton iterations per continuation step that the step-length control aims at."""
ARC_LENGTH_MAX_ITER = 15
"""Newton iterations after which a continuation step is halved."""
ARC_LENGTH_GROWTH = 10.0
"""The longest continuation step, in units of the first."""
BUCKLING_AMPLITUDE = 0.1
"""Largest control-point displacement of a buckling mode in its VTK file, times the
structure's size."""
MODE_COUNT = 6
SENSORS = ("end",)
EVERY = 10
"""Write the VTK series (and energies) every n-th step."""
SAMPLES = 8
"""Stations per element of the sampled beam body (VTK, frames)."""
VTK = True
RENDER = False
ENERGIES = False
PLOT = True
"""Write the pictures of a run (``sensors.png``, static runs ``load_path.png``; drawn with
aggdraw, about 0.02 s of CPU in a run); off saves that (benchmarks/time_to_result.py)."""
NEWTON_TOL = 1e-10
"""Newton tolerance relative to the structure's size, measured on the control nets."""
NEWTON_MAX_ITER = 12
CONSTRAINT_TOL = 1e-12
"""A quadratic constraint of rigid bodies (a unit rotation vector, a section aligned with
a body) counts as held when ``|g|`` is below this (a slide between bodies: this times the
structure's size); Newton iterates on until it is."""
MAX_HALVINGS = 8
FORMULA_MAX_LENGTH = 2000
"""The longest formula (characters)."""
FORMULA_MAX_DEPTH = 64
"""The deepest nesting of a formula (parentheses, operators, function calls)."""
CAD_TOLERANCE = 1e-5
"""Default largest deviation of an imported curve's cubic segments from the file's curve,
relative to the drawing's size (bounding-box diagonal): a full circle in 8 segments."""

# -- exit codes of the bezbeam command ----------------------------------------------
EXIT_OK = 0
EXIT_INPUT = 2
"""Bad input or usage: one line ``bezbeam: error: FILE: WHERE: WHAT``, nothing written."""
EXIT_SOLVER = 3
"""A solver gave up; every converged step is kept."""
EXIT_INTERRUPTED = 130
"""Ctrl-C (or SIGTERM); what was written stays valid."""
EXIT_OUTPUT = 4
"""An output file could not be written (disk full, file-size limit, read-only, the folder
in use by another run): one line ``bezbeam: error: FILE: WHAT``; what was written stays
consistent."""

STATUS_EXIT = {
    "ok": EXIT_OK,
    "failed": EXIT_SOLVER,
    "interrupted": EXIT_INTERRUPTED,
    "write-failed": EXIT_OUTPUT,
}
"""Exit code of a run by its status."""

# -- the warm server (bezbeam serve) -------------------------------------------------
SERVER_IDLE_MINUTES = 30.0
"""``bezbeam serve`` exits after this many minutes without a command."""
SERVER_START_TIMEOUT = 120.0
"""Seconds ``bezbeam serve`` waits for the server's warm-up (a cold numba cache compiles)."""

# -- limits: every input whose size sets the work is bounded up front ----------------
# An input beyond one is refused at once with a one-line InputError naming the file, the
# key and the limit (docs/scenario.md, "Limits").
MAX_ELEMENTS = 10_000
"""Elements of a mesh (set-up about 0.08 ms an element: 10,000 in about 0.8 s; COST_SETUP_S)."""
MAX_SEGMENTS = 10_000
"""Cubic segments of a scenario's curves (all curves together)."""
MAX_TIME_STEPS = 10_000_000
"""Time steps of a dynamic run, ``t_end / dt``."""
MIN_DT = 1e-12
"""The shortest time step (s)."""
MAX_STATIC_STEPS = 100_000
"""Load steps (or continuation steps) of a static run."""
MAX_SENSORS = 1_000
MAX_SUPPORTS = 1_000
MAX_LOADS = 1_000
MAX_JOINTS = 10_000
MAX_BODIES = 1_000
"""Rigid bodies of a scenario (and springs)."""
MAX_OUTLINE = 10_000
"""Points of a body's outline."""
MAX_MODES = 1_000
"""Modes or buckling modes of one run (and never more than the free coordinates)."""
MAX_STRING = 1_000
"""Characters of a string value (a title, a file name)."""
MAX_SCENARIO_BYTES = 16 * 2**20
"""Size of a scenario or sweep file."""
MAX_NESTING = 32
"""Depth of nested arrays and inline tables in a TOML file."""
MAX_TABLE_BYTES = 64 * 2**20
"""Size of a tabulated time function's CSV file."""
MAX_TABLE_ROWS = 1_000_000
"""Rows of a tabulated time function."""
MAX_CAD_BYTES = 32 * 2**20
"""Size of a CAD file (``geometry.file``, ``bezbeam import``): imports take up to about
3 s a MB (the corpus' largest, 2.7 MB, 9 s)."""
MAX_DOF_BYTES = 256 * 2**20
"""Size of a DOF file (``bezbeam convert``, ``bezbeam info``)."""
MAX_CASES = 100_000
"""Cases of one sweep (grid, ``[[case]]`` tables or random samples)."""
# -- the cost model of long work (study/estimate.py), announced before it starts ------
# Each ``(a, b)``: seconds = a + b N for N elements, fitted by benchmarks/cost_model.py
# on the 2-core development machine at a load of 0.5 (2026-12-17: setup a = 5.0e-3, b =
# 7.7e-5; compiled step 4.6e-4, 7.7e-6; NumPy step 1.8e-3, 2.5e-5; static step 4.3e-3,
# 9.1e-5; mode 2.4e-4, 6.5e-6), then taken 1.5 times and rounded up: a loaded machine
# runs 2-3 times slower. (The fits before, at a load of 6 to 8 and before issue 17's
# kernels, were 4-27 times these.)
COST_SETUP_S = (0.01, 1.2e-4)
"""The set-up (meshing, assembly, the engine, its first factorisation; numba cache warm)."""
COST_STEP_S = {"compiled": (7.0e-4, 1.2e-5), "numpy": (3.0e-3, 4.0e-5)}
"""A time step of generalized-alpha by engine, in a run writing its files (energies each
step, the VTK series every 10, which is most of it from a few thousand elements on); the
NumPy figure also for radau / bdf."""
COST_STATIC_STEP_S = (7.0e-3, 1.4e-4)
"""A static load step (or continuation step), its stability check included."""
COST_MODE_S = (4.0e-4, 1.0e-5)
"""A mode of a modes or buckling analysis."""
COST_IMPORT_S = {
    "svg": (2.3, 6.5),
    "dxf": (2.9, 1.3),
    "iges": (1.1, 6.3),
    "step": (0.4, 2.9),
    "brep": (2.5, 15.0),
    "geo": (2.0, 26.0),
}
"""``bezbeam import`` of a CAD file by reader (:data:`bezbeam.io.cad.READERS`): seconds
``a + b M`` for a file of ``M`` MB (MiB), the whole command in a fresh process, fitted
on drawings of 500 to 8,000 curves (SVG and DXF padded with text entities)."""
ANNOUNCE_S = 30.0
"""Work estimated at this many seconds or more is announced in one line before it starts."""
MAX_NUMBER = 1e30
"""The largest magnitude of any number in a scenario (nothing in SI units comes near)."""
RANGES = {
    "size": (1e-6, 1e6),
    "height": (1e-9, 1e6),
    "width": (1e-9, 1e6),
    "area": (1e-18, 1e12),
    "inertia": (1e-36, 1e24),
    "E": (1e-3, 1e15),
    "rho": (1e-6, 1e6),
    "EA": (1e-12, 1e24),
    "kGA": (1e-12, 1e24),
    "EI": (1e-40, 1e30),
    "rhoA": (1e-20, 1e12),
    "rhoI": (1e-40, 1e12),
    "penalty": (1e-6, 1e6),
}
"""Physical ranges (SI) outside which a value can only give overflow, a singular matrix
or NaN: ``size`` is the structure's (its bounding box's diagonal, in m), the others the
``[section]``, ``[material]`` and ``[model]`` keys of that name."""
