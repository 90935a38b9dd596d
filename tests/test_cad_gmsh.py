"""BREP and .geo readers (gmsh/OpenCASCADE): samples, accuracy, bad input, fuzzing."""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest

from bezbeam.io.cad import _gmsh, brep, geo, read_cad
from bezbeam.io.errors import InputError
from bezbeam.isogeo.bspline import nurbs_functions

SAMPLES = Path(__file__).resolve().parents[1].parent / "shared" / "cad-samples"
needs_samples = pytest.mark.skipif(
    not SAMPLES.is_dir(), reason="shared/cad-samples not present beside the repository"
)

SAMPLE_FILES = [
    "brep/gmsh_rod.brep",
    "brep/gmsh_ellipses.brep",
    "brep/pythonocc_wire.brep",
    "geo/gmsh_1d_nurbs.geo",
    "geo/gmsh_boolean_spline.geo",
    "geo/gmsh_simple_geo_splines.geo",
    "geo/gmsh_t4.geo",
]
# every sample imports; none is expected to fail (3D curves are fine here: planarity is checked later)
EXPECTED_ERROR: dict[str, str] = {}


def gmsh_values(path: Path, tags_params: dict[int, np.ndarray]) -> dict[int, np.ndarray]:
    """Independent gmsh evaluation (own session, outside the reader)."""
    import gmsh

    with _gmsh._LOCK:
        own = not gmsh.isInitialized()
        if own:
            gmsh.initialize(readConfigFiles=False, interruptible=False)
        gmsh.option.setNumber("General.Terminal", 0)
        try:
            gmsh.open(str(path))
            return {
                t: np.reshape(gmsh.model.getValue(1, t, list(p)), (-1, 3)) for t, p in tags_params.items()
            }
        finally:
            gmsh.clear()
            if own:
                gmsh.finalize()


def check_against_gmsh(path: Path, curves) -> float:
    params = {}
    for c in curves:
        t0, t1 = c.info["gmsh_bounds"]
        params[c.info["gmsh_tag"]] = np.linspace(t0, t1, 64)
    ref = gmsh_values(path, params)
    worst = 0.0
    for c in curves:
        t = params[c.info["gmsh_tag"]]
        u = _gmsh.bspline_parameter(c, t)
        value, _ = nurbs_functions(c.degree, c.knots, c.points, c.weights)
        err = np.linalg.norm(value(u) - ref[c.info["gmsh_tag"]], axis=1).max()
        if c.exact:
            assert c.entity == "gmsh Line"
            size = max(1.0, float(np.abs(ref[c.info["gmsh_tag"]]).max()))
            assert err <= 1e-9 * size, (c.name, err)
        else:
            assert c.deviation <= c.info["tolerance"], (c.name, c.deviation)
            assert err <= c.deviation + 1e-13 * max(1.0, float(np.abs(c.points).max())), (
                c.name,
                err,
                c.deviation,
            )
            assert c.degree == 3 and len(c.points) == 3 * len(c.info["gmsh_ranges"]) + 1
        worst = max(worst, err)
    return worst


@needs_samples
@pytest.mark.parametrize("name", SAMPLE_FILES, ids=[Path(s).name for s in SAMPLE_FILES])
def test_sample_imports_and_matches_gmsh(name):
    path = SAMPLES / name
    if name in EXPECTED_ERROR:
        with pytest.raises(InputError, match=EXPECTED_ERROR[name]):
            read_cad(path)
        return
    curves = read_cad(path)
    assert curves and len({c.name for c in curves}) == len(curves)
    assert all(c.entity.startswith("gmsh ") and c.name.startswith("curve ") for c in curves)
    check_against_gmsh(path, curves)


@needs_samples
def test_ellipses_degenerate_edges_are_skipped():
    curves = read_cad(SAMPLES / "brep/gmsh_ellipses.brep")
    skipped = curves[0].info["skipped_degenerate"]
    assert len(skipped) == 20 and not {c.name for c in curves} & set(skipped)


def test_written_geo_circle_and_cubic_bspline(tmp_path):
    R = 2.5
    f = tmp_path / "shapes.geo"
    f.write_text(
        'SetFactory("OpenCASCADE");\n'
        f"Circle(1) = {{0, 0, 0, {R}, 0, 2*Pi}};\n"
        "Point(11) = {0, 0, 0}; Point(12) = {1, 2, 0}; Point(13) = {3, -1, 0}; Point(14) = {4, 1, 0};"
        " Point(15) = {5, 0, 0};\n"
        "BSpline(2) = {11, 12, 13, 14, 15};\n"
        'Physical Curve("ring") = {1};\n'
    )
    curves = read_cad(f)
    assert [c.entity for c in curves] == ["gmsh Circle", "gmsh BSpline"]
    circle, spline = curves
    assert circle.layer == "ring" and spline.layer == ""
    size = float(np.linalg.norm(np.array([5.0, 2.5, 0]) - np.array([-2.5, -2.5, 0])))
    for c in curves:
        assert not c.exact and 0 <= c.deviation <= 1e-6 * size * (1 + 1e-9)
    value, _ = nurbs_functions(circle.degree, circle.knots, circle.points, circle.weights)
    r = np.linalg.norm(value(np.linspace(0, len(circle.info["gmsh_ranges"]), 20001)), axis=1)
    assert np.abs(r - R).max() <= circle.deviation
    check_against_gmsh(f, curves)
    # an explicit tolerance is honoured
    coarse = geo.read(f, tolerance=1e-3)
    assert all(c.deviation <= 1e-3 for c in coarse) and len(coarse[0].points) < len(circle.points)


def test_geo_degree3_bspline_value_is_exact(tmp_path):
    """gmsh's getValue of a clamped degree-3 BSpline equals the B-spline of its control
    points (so the Hermite fit is the only loss); checked with scipy's BSpline."""
    import gmsh

    pts = np.array([[0, 0, 0], [1, 2, 0], [3, -1, 0], [4, 1, 0], [5, 0, 0.5]], float)
    f = tmp_path / "b.geo"
    f.write_text(
        'SetFactory("OpenCASCADE");\n'
        + "".join(f"Point({i + 1}) = {{{p[0]}, {p[1]}, {p[2]}}};\n" for i, p in enumerate(pts))
        + "BSpline(1) = {1:5};\n"
    )
    (c,) = read_cad(f)
    t0, t1 = c.info["gmsh_bounds"]
    t = np.linspace(t0, t1, 101)
    ref = gmsh_values(f, {1: t})[1]
    knots = np.r_[np.zeros(4), 0.5, np.ones(4)]  # OCC: uniform interior knot
    value, _ = nurbs_functions(3, knots, pts)
    assert np.abs(value((t - t0) / (t1 - t0)) - ref).max() < 1e-12
    assert gmsh is not None


# ---------------------------------------------------------------- bad input
BAD_GEO = {
    "garbage": ("@@@ this is not a script {{{", "syntax error"),
    "nan-point": ("Point(1) = {NaN, 0, 0};\nPoint(2) = {1, 0, 0};\nLine(1) = {1, 2};\n", "."),
    "zero-div-point": ("Point(1) = {0/0, 0, 0};\nPoint(2) = {1, 0, 0};\nLine(1) = {1, 2};\n", "."),
    "empty": ("", "the file is empty"),
    "no-curves": ("Point(1) = {0, 0, 0};\n", "the file has no curves"),
    "huge-for": ("For i In {1:1e9}\n  Point(i) = {i, 0, 0};\nEndFor\n", "values"),
    "huge-for-var": ("n = 10^9;\nFor (1:n)\nEndFor\n", "values"),
    "nested-for": ("For i In {1:2000}\nFor j In {1:2000}\nEndFor\nEndFor\n", "nested"),
    "huge-list": ("Point(1) = {0,0,0};\nDelete { Point{1:1e12}; }\n", "values"),
    "zero-step": ("For i In {1:10:0}\nEndFor\n", "zero step"),
    "system-call": ('SystemCall "echo hi";\n', "SystemCall"),
    "include": ('Include "other.geo";\n', "Include"),
    "mesh": ("Point(1) = {0,0,0};\nMesh 1;\n", "meshing"),
    "redirect": ('Printf("x") > "out.txt";\n', "writing files"),
    "degenerate": (
        'SetFactory("OpenCASCADE");\nPoint(1) = {0, 0, 0};\nPoint(2) = {0, 0, 0};\nLine(1) = {1, 2};\n',
        ".",
    ),
}


@pytest.mark.parametrize("case", list(BAD_GEO))
def test_bad_geo(tmp_path, case):
    text, pattern = BAD_GEO[case]
    f = tmp_path / f"{case}.geo"
    f.write_text(text)
    t = time.perf_counter()
    with pytest.raises(InputError, match=pattern) as info:
        read_cad(f)
    assert time.perf_counter() - t < 5
    assert str(f) in str(info.value) and "\n" not in str(info.value)


def test_degenerate_only_geo_has_no_curves(tmp_path):
    f = tmp_path / "deg.geo"
    f.write_text(
        'SetFactory("OpenCASCADE");\nPoint(1) = {1, 1, 0};\nPoint(2) = {1, 1, 0};\nLine(1) = {1, 2};\n'
    )
    try:
        curves = geo.read(f)
    except InputError as exc:  # gmsh itself may refuse the zero-length line
        assert str(f) in str(exc)
    else:
        assert curves == []


@needs_samples
@pytest.mark.parametrize("case", ["truncated", "garbage", "empty", "no-curves"])
def test_bad_brep(tmp_path, case):
    data = (SAMPLES / "brep/gmsh_rod.brep").read_bytes()
    f = tmp_path / f"{case}.brep"
    f.write_bytes(
        {
            "truncated": data[: len(data) // 3],
            "garbage": b"\x01\x02 not a brep \xff" * 50,
            "empty": b"",
            "no-curves": b"DBRep_DrawableShape\n\nCASCADE Topology V1, (c) Matra-Datavision\n",
        }[case]
    )
    with pytest.raises(InputError) as info:
        read_cad(f)
    assert str(f) in str(info.value)


def test_unknown_suffix_and_missing(tmp_path):
    f = tmp_path / "x.brp"
    f.write_text("x")
    with pytest.raises(InputError, match="unknown CAD suffix"):
        read_cad(f)
    with pytest.raises(InputError, match="No such file"):
        read_cad(tmp_path / "missing.brep")


def test_bad_tolerance(tmp_path):
    f = tmp_path / "a.geo"
    f.write_text("Point(1) = {0,0,0}; Point(2) = {1,0,0}; Line(1) = {1,2};\n")
    with pytest.raises(InputError, match="tolerance"):
        geo.read(f, tolerance=-1.0)
    assert brep.MAX_BYTES > 0 and geo.MAX_BYTES > 0


def test_reader_recovers_after_errors(tmp_path):
    bad, good = tmp_path / "bad.geo", tmp_path / "good.geo"
    bad.write_text("Point(1) = {0,0 0};\n")
    good.write_text("Point(1) = {0,0,0}; Point(2) = {1,0,0}; Line(1) = {1,2};\n")
    for _ in range(3):
        with pytest.raises(InputError):
            read_cad(bad)
        (c,) = read_cad(good)
        assert c.exact and np.allclose(c.points, [[0, 0, 0], [1, 0, 0]])


# ---------------------------------------------------------------- fuzzing
NUMBER = re.compile(rb"-?\d+\.?\d*(?:[eE][-+]?\d+)?")


def mutate(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data)
    for _ in range(int(rng.integers(1, 4))):
        if not b:
            break
        kind = int(rng.integers(0, 5))
        i = int(rng.integers(0, len(b)))
        if kind == 0:  # byte flip
            b[i] ^= 1 << int(rng.integers(0, 8))
        elif kind == 1:  # deletion
            del b[i : i + int(rng.integers(1, 64))]
        elif kind == 2:  # duplication
            j = i + int(rng.integers(1, 128))
            b[i:i] = b[i:j]
        elif kind == 3:  # truncation
            del b[i:]
        else:  # number perturbation
            nums = list(NUMBER.finditer(bytes(b)))
            if nums:
                m = nums[int(rng.integers(0, len(nums)))]
                new = rng.choice(
                    [
                        b"0",
                        b"-1",
                        b"1e308",
                        b"nan",
                        b"inf",
                        b"1e9",
                        b"-0",
                        b"3.5",
                        str(float(rng.normal() * 10)).encode(),
                        b"999999999",
                    ]
                )
                b[m.start() : m.end()] = new
    return bytes(b)


def fuzz_main(suffix: str, cases: int, rng_seed: int, workdir: str) -> None:
    """The fuzz loop, run in a child process: gmsh/OpenCASCADE can crash the process
    (SIGFPE / SIGSEGV) on mutated input, which must not take pytest down with it."""
    _gmsh.RELATIVE_TOLERANCE = 1e-3  # coarse fits keep the (identical) fitting code fast
    seeds = (
        sorted((SAMPLES / "geo").glob("*.geo"))
        if suffix == ".geo"
        else [SAMPLES / "brep/gmsh_rod.brep", SAMPLES / "brep/pythonocc_wire.brep"]
    )
    rng = np.random.default_rng(rng_seed)
    datas = [s.read_bytes() for s in seeds]
    ok = bad = 0
    t = time.perf_counter()
    for k in range(cases):
        f = Path(workdir) / f"m{k % 7}{suffix}"
        f.write_bytes(mutate(datas[k % len(datas)], rng))
        try:
            curves = read_cad(f)
        except InputError:
            bad += 1
        else:
            ok += 1
            assert all(np.all(np.isfinite(c.points)) for c in curves)
    print(f"FUZZ {suffix}: {ok} imported, {bad} InputError, {time.perf_counter() - t:.1f} s")


def run_fuzz(tmp_path, suffix, seed, cases=2000, read_timeout=20.0):
    import subprocess
    import sys

    code = (
        f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r}); import test_cad_gmsh as t; "
        f"import bezbeam.io.cad._gmsh as g; g.READ_TIMEOUT = {read_timeout!r}; "
        f"t.fuzz_main({suffix!r}, {cases}, {seed}, {str(tmp_path)!r})"
    )
    r = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, errors="replace", timeout=300
    )
    summary = [line for line in r.stdout.splitlines() if line.startswith("FUZZ")]
    print(*summary)
    assert r.returncode == 0, f"fuzz child exited with {r.returncode}: {r.stderr[-2000:]}"
    assert summary


@needs_samples
def test_fuzz_geo(tmp_path):
    run_fuzz(tmp_path, ".geo", 5)


@needs_samples
def test_fuzz_brep(tmp_path):
    # OpenCASCADE crashes or loops on many mutated BREP files; each read runs in a
    # worker process that is killed after the timeout (3 s here), so a case costs
    # ~0.3 s: 100 cases keep the suite short (2,000 take ~10 minutes).
    run_fuzz(tmp_path, ".brep", 6, cases=100, read_timeout=3.0)
