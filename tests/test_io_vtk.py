"""VTK time series of a run: beam.pvd / control.pvd read back with PyVista, XDMF with meshio."""

import os
from pathlib import Path

import numpy as np
import pytest

from bezbeam.cli import main
from bezbeam.io.results import read_sensors
from bezbeam.io.scenario import read_scenario
from bezbeam.io.vtk import SeriesWriter
from bezbeam.isogeo import evaluate
from bezbeam.study.build import build_problem

pv = pytest.importorskip("pyvista")

PENDULUM = Path(__file__).resolve().parents[1] / "samples" / "pendulum.toml"
ARCH = Path(__file__).resolve().parents[1] / "samples" / "arch.toml"
ELEMENTS, SAMPLES, EVERY = 4, 8, 10
STRUCTURAL = ["axial_strain", "shear_strain", "curvature"]
CONTINUUM = ["E11", "E22", "E12", "von_mises"]

# A curved cantilever (one cubic, split into 3 elements), clamped at the start.
CURVED = """
title = "curved cantilever"
[geometry]
bezier = [[0.0, 0.0], [0.3, 0.45], [0.8, 0.5], [1.1, 0.1]]
[section]
height = 0.02
width = 0.05
[material]
E = 2.0e7
nu = 0.3
rho = 2000.0
[mesh]
element = "{element}"
elements = 3
[model]
elastic = "{model}"
[[support]]
at = "start"
type = "clamp"
[[load]]
type = "gravity"
g = [0.0, -9.81]
[analysis]
type = "dynamic"
t_end = 0.004
dt = 1e-3
[output]
every = 2
"""


def run(out, *extra, scenario=PENDULUM):
    return main(
        ["run", str(scenario), "--t-end", "0.055", "--elements", str(ELEMENTS), "-q", "-o", str(out), *extra]
    )


def series(pvd):
    """Time values and meshes of a collection, read with PyVista."""
    reader = pv.PVDReader(str(pvd))
    meshes = []
    for i in range(reader.number_time_points):
        reader.set_active_time_point(i)
        meshes.append(reader.read()[0])
    return list(reader.time_values), meshes


def axis(mesh):
    """Axis points of the beam body: the mean of its bottom and top face points."""
    p = np.asarray(mesh.points)
    return 0.5 * (p[0::2] + p[1::2])


@pytest.fixture(scope="module")
def pendulum(tmp_path_factory):
    out = tmp_path_factory.mktemp("pendulum") / "out"
    assert run(out) == 0
    return out


def test_times_are_every_tenth_step_and_the_last(pendulum):
    t = read_sensors(pendulum / "sensors.csv")["t"]  # one row per step 0..55
    expected = list(t[::EVERY]) + [t[-1]]
    for name in ("beam", "control"):
        times, _ = series(pendulum / f"{name}.pvd")
        assert times == expected  # exact: the collection stores repr(t)
    assert np.allclose(expected, [0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.055], atol=1e-12)
    files = sorted(p.name for p in (pendulum / "beam").iterdir())
    assert files == [f"beam_{k:06d}.vtu" for k in (0, 10, 20, 30, 40, 50, 55)]
    assert not list(pendulum.glob(".*tmp")) and not list((pendulum / "beam").glob(".*"))


def test_beam_fields_and_shapes(pendulum):
    _, meshes = series(pendulum / "beam.pvd")
    m = 2 * (ELEMENTS * SAMPLES + 1)  # two faces at every station
    for mesh in meshes:
        assert mesh.n_points == m and mesh.n_cells == ELEMENTS * SAMPLES
        assert set(mesh.celltypes) == {pv.CellType.QUAD}
        assert np.all(np.asarray(mesh.points)[:, 2] == 0.0)
        for name in ("displacement", "velocity"):
            assert mesh.point_data[name].shape == (m, 3)
            assert np.all(mesh.point_data[name][:, 2] == 0.0)
        for name in STRUCTURAL:
            assert mesh.point_data[name].shape == (m,)
    assert np.abs(meshes[0].point_data["displacement"]).max() < 1e-14
    # the pin at the start does not move
    assert np.abs(axis(meshes[-1])[0]).max() < 1e-12


def test_end_displacement_equals_the_sensor_log(pendulum):
    times, meshes = series(pendulum / "beam.pvd")
    log = read_sensors(pendulum / "sensors.csv")
    rows = [int(np.flatnonzero(log["t"] == t)[0]) for t in times]
    for row, mesh in zip(rows, meshes):
        u = np.asarray(mesh.point_data["displacement"])
        end = 0.5 * (u[-2] + u[-1])  # last station: bottom and top face
        assert np.allclose(end[:2], [log["end_ux"][row], log["end_uy"][row]], rtol=0, atol=1e-12)
        # the sensor's position too
        x = axis(mesh)[-1, :2]
        assert np.allclose(x, [log["end_x"][row], log["end_y"][row]], rtol=0, atol=1e-12)


def test_control_polygon_series(pendulum):
    scenario = read_scenario(PENDULUM).with_overrides(elements=ELEMENTS)
    problem = build_problem(scenario)
    reference = problem.mesh.nets(problem.q0).reshape(-1, 2)
    _, meshes = series(pendulum / "control.pvd")
    first, last = meshes[0], meshes[-1]
    assert first.n_points == 6 * ELEMENTS and first.n_cells == 5 * ELEMENTS
    assert set(first.celltypes) == {pv.CellType.LINE}
    assert np.allclose(np.asarray(first.points)[:, :2], reference, rtol=0, atol=1e-14)
    u = np.asarray(last.point_data["displacement"])
    assert u.shape == (6 * ELEMENTS, 3)
    assert np.allclose(np.asarray(last.points)[:, :2] - reference, u[:, :2], rtol=0, atol=1e-14)
    assert np.abs(u).max() > 1e-3  # it fell


@pytest.mark.parametrize("element", ["bezier", "ancf"])
def test_reference_body_lies_on_the_curved_bezier_chain(tmp_path, element):
    scenario_file = tmp_path / "curved.toml"
    scenario_file.write_text(CURVED.format(element=element, model="structural"))
    out = tmp_path / "out"
    assert main(["run", str(scenario_file), "-q", "-o", str(out), "--samples", "5"]) == 0
    times, meshes = series(out / "beam.pvd")
    assert times[0] == 0.0
    pieces = build_problem(read_scenario(scenario_file)).reference.pieces
    xi = np.linspace(0.0, 1.0, 6)
    expected = np.concatenate([evaluate(p, xi[:-1]) for p in pieces] + [evaluate(pieces[-1], xi[-1:])])
    got = axis(meshes[0])[:, :2]
    assert got.shape == expected.shape == (3 * 5 + 1, 2)
    assert np.abs(got - expected).max() < 1e-12
    # at the nodes the faces lie half the height either side, along the unit normal
    p = np.asarray(meshes[0].points)[:, :2]
    across = (p[1::2] - p[0::2])[::5]
    tangents = np.array([evaluate(q, 0.0, 1) for q in pieces] + [evaluate(pieces[-1], 1.0, 1)])
    assert np.allclose(np.linalg.norm(across, axis=1), 0.02, rtol=1e-12)
    assert np.abs(np.einsum("ij,ij->i", across, tangents)).max() < 1e-12


def test_continuum_fields(tmp_path):
    scenario_file = tmp_path / "curved.toml"
    scenario_file.write_text(CURVED.format(element="bezier", model="continuum"))
    out = tmp_path / "out"
    assert main(["run", str(scenario_file), "-q", "-o", str(out), "--samples", "4"]) == 0
    times, meshes = series(out / "beam.pvd")
    assert times == pytest.approx([0.0, 0.002, 0.004], abs=1e-15)
    m = 2 * (3 * 4 + 1)
    for name in CONTINUUM:
        assert meshes[-1].point_data[name].shape == (m,)
    assert np.all(np.isfinite(meshes[-1].point_data["von_mises"]))
    assert not set(STRUCTURAL) & set(meshes[-1].point_data.keys())


@pytest.mark.parametrize(
    ("model", "curvature"), [("structural", "mean"), ("structural", "gauss"), ("continuum", None)]
)
def test_a_body_sampler_reused_over_states_gives_a_fresh_samplings_arrays(tmp_path, model, curvature):
    """``fields.BodySampler`` keeps what does not change from state to state (the faces'
    shapes, the reference points, the quads; the structural model's stations,
    ``StructuralModel._stations``): sampling three states one after another, and the
    first again, gives bit for bit the arrays of each state sampled on a problem built
    afresh; at the reference state the displacement and the strains are zero."""
    from bezbeam.solver.fields import BodySampler

    text = CURVED.format(element="bezier", model=model)
    if curvature is not None:
        text = text.replace("[model]\n", f'[model]\ncurvature = "{curvature}"\n')
    scenario_file = tmp_path / "curved.toml"
    scenario_file.write_text(text)
    problem = build_problem(read_scenario(scenario_file))
    rng = np.random.default_rng(5)
    states = [problem.q0 + 0.01 * rng.standard_normal(problem.q0.shape) for _ in range(3)]
    sampler = BodySampler(problem, 5)
    seen = [sampler(q, 0.5 * q) for q in [*states, states[0]]]
    for q, body in zip([*states, states[0]], seen):
        fresh = BodySampler(build_problem(read_scenario(scenario_file)), 5)(q, 0.5 * q)
        assert np.array_equal(body.points, fresh.points) and np.array_equal(body.quads, fresh.quads)
        assert body.point_data.keys() == fresh.point_data.keys()
        for name, values in fresh.point_data.items():
            assert np.array_equal(body.point_data[name], values), name
    rest = sampler(problem.q0)
    assert np.abs(rest.point_data["displacement"]).max() < 1e-12
    for name in STRUCTURAL if model == "structural" else CONTINUUM:
        scale = 2.0e7 if name == "von_mises" else 1.0  # a stress: E = 2e7 Pa
        assert np.abs(rest.point_data[name]).max() < 1e-12 * scale, name


def test_static_run_series_in_load_factor(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(ARCH), "-q", "-o", str(out)]) == 0
    factors = read_sensors(out / "sensors.csv")["t"]
    times, meshes = series(out / "beam.pvd")
    assert times == [factors[0], factors[-1]] == [0.0, 1.0]  # steps = 10 = every
    assert np.abs(meshes[-1].point_data["displacement"]).max() > 0


def test_interrupted_run_leaves_a_readable_series(tmp_path, monkeypatch, capsys):
    """A signal during the engine's first call of 64 steps is taken after that block is
    recorded (where the progress bar is updated): the series ends with its last state,
    which is no output step, as the last row of sensors.csv."""
    from bezbeam.viz.progress import Progress

    calls = {"n": 0}
    original = Progress.update

    def update(self, *args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 2:  # after the block of steps 1..64 (the first: the initial state)
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Progress, "update", update)
    out = tmp_path / "out"
    assert run(out, "--t-end", "0.1") == 130
    assert "interrupted" in capsys.readouterr().err
    t = read_sensors(out / "sensors.csv")["t"]  # steps 0..64
    assert len(t) == 65
    for name in ("beam", "control"):
        times, meshes = series(out / f"{name}.pvd")
        assert times == [*t[:61:10], t[64]]  # the last converged state is kept
        assert all(mesh.n_points > 0 for mesh in meshes)


def test_no_vtk_and_samples_options(tmp_path):
    out = tmp_path / "off"
    assert run(out, "--no-vtk") == 0
    assert (out / "sensors.csv").exists()
    assert not (out / "beam.pvd").exists() and not (out / "beam").exists()
    out = tmp_path / "three"
    assert run(out, "--samples", "3") == 0
    _, meshes = series(out / "beam.pvd")
    assert meshes[0].n_points == 2 * (ELEMENTS * 3 + 1)


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--samples", "0"], "--samples: must be at least 1"),
        (["--render", "--no-vtk"], "--render: rendering needs the VTK series"),
    ],
    ids=["samples-zero", "render-without-vtk"],
)
def test_bad_output_options(tmp_path, capsys, args, fragment):
    out = tmp_path / "out"
    assert run(out, *args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("bezbeam: error: ") and fragment in err[0]
    assert not out.exists()


def test_xdmf_series_matches_the_vtu_series(tmp_path, monkeypatch):
    import meshio

    elsewhere = tmp_path / "cwd"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    out = tmp_path / "out"
    assert run(out, "--xdmf") == 0
    assert os.getcwd() == str(elsewhere) and not list(elsewhere.iterdir())  # no .h5 left in the cwd
    times, meshes = series(out / "beam.pvd")
    with meshio.xdmf.TimeSeriesReader(out / "beam.xdmf") as reader:
        points, cells = reader.read_points_cells()
        assert reader.num_steps == len(times)
        assert np.array_equal(points, np.asarray(meshes[0].points))
        assert np.array_equal(cells[0].data, meshes[0].cells_dict[pv.CellType.QUAD])
        for k, mesh in enumerate(meshes):
            t, point_data, _ = reader.read_data(k)
            assert t == times[k]
            for name in ["displacement", "velocity"] + STRUCTURAL:
                assert np.array_equal(point_data[name], mesh.point_data[name])
    with meshio.xdmf.TimeSeriesReader(out / "control.xdmf") as reader:
        assert reader.num_steps == len(times)


def test_series_writer_keeps_the_collection_valid_after_every_step(tmp_path):
    writer = SeriesWriter(tmp_path, "s")
    (tmp_path / "s").mkdir()
    (tmp_path / "s" / "s_000099.vtu").write_text("stale")  # from an earlier run
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    quads = [("quad", np.array([[0, 1, 2, 3]]))]
    for step, t in enumerate([0.0, 0.1, 1 / 3]):
        writer.write(step, t, points * (1 + t), quads, {"u": points * t, "f": np.full(4, t)})
        times, meshes = series(tmp_path / "s.pvd")
        assert times == [0.0, 0.1, 1 / 3][: step + 1]
        assert np.allclose(np.asarray(meshes[-1].points)[:, :2], points * (1 + t), rtol=0, atol=1e-15)
        assert meshes[-1].point_data["f"].tolist() == [t] * 4
    assert sorted(p.name for p in tmp_path.rglob("*")) == [
        "s",
        "s.pvd",
        "s_000000.vtu",
        "s_000001.vtu",
        "s_000002.vtu",
    ]
    with pytest.raises(ValueError, match="written twice"):
        writer.write(2, 0.5, points, quads)


@pytest.mark.parametrize("compression", ["zlib", None])
def test_vtu_files_read_back_by_meshio_and_vtk(tmp_path, compression):
    """The VTU series read back by meshio and by VTK (PyVista); quads and lines, scalars
    and vectors, arrays larger than one zlib block."""
    import meshio

    rng = np.random.default_rng(3)
    m = 12_000  # the points alone take several of meshio's compression blocks
    points = rng.normal(size=(m, 2))
    quads = rng.integers(0, m, (m // 4, 4))
    lines = rng.integers(0, m, (5, 2))
    data = {"u": rng.normal(size=(m, 2)), "f": rng.normal(size=m)}
    writer = SeriesWriter(tmp_path, "s", compression)
    file = writer.write(0, 0.5, points, [("quad", quads), ("line", lines)], data)
    mesh = meshio.read(file)
    assert np.array_equal(mesh.points[:, :2], points) and not mesh.points[:, 2].any()
    assert [c.type for c in mesh.cells] == ["quad", "line"]
    assert np.array_equal(mesh.cells[0].data, quads) and np.array_equal(mesh.cells[1].data, lines)
    assert np.array_equal(mesh.point_data["u"][:, :2], data["u"])
    assert np.array_equal(mesh.point_data["f"], data["f"])
    times, meshes = series(tmp_path / "s.pvd")
    assert times == [0.5] and meshes[0].n_cells == len(quads) + len(lines)
    assert np.array_equal(np.asarray(meshes[0].points)[:, :2], points)
    assert np.array_equal(np.asarray(meshes[0].point_data["f"]), data["f"])
