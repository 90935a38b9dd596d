"""Off-screen frames and animations of a run (PyVista through EGL), and the render CLI."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bezbeam.viz.render as render
from bezbeam.cli import main

imageio = pytest.importorskip("imageio.v2")

PENDULUM = Path(__file__).resolve().parents[1] / "samples" / "pendulum.toml"
STEPS = 6  # t = 0, 0.01, ..., 0.05 with every = 10


@pytest.fixture(scope="session")
def gl():
    reason = render.gl_probe()
    if reason:
        pytest.skip(f"no off-screen OpenGL context on this machine: {reason}")


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("render") / "out"
    code = main(["run", str(PENDULUM), "--t-end", "0.05", "--elements", "4", "-q", "-o", str(out)])
    assert code == 0
    return out


@pytest.fixture(scope="module")
def rendered(gl, run_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("frames")
    result = render.render_series(run_dir / "beam.pvd", out, progress=False)
    return out, result


def foreground(image):
    """Share of pixels that are not the white background."""
    return float((image.min(axis=2) < 250).mean())


def test_frames_are_drawn(rendered):
    out, result = rendered
    frames = sorted((out / "frames").glob("frame_*.png"))
    assert [f.name for f in frames] == [f"frame_{i:04d}.png" for i in range(STEPS)]
    assert result.frames == frames
    images = [imageio.imread(f) for f in frames]
    for image in images:
        assert image.shape == (608, 800, 3)
        assert 10.0 < image.std() < 120.0
        assert 0.005 < foreground(image) < 0.5  # beam, colour bar and label on white
    first, last = images[0].astype(int), images[-1].astype(int)
    assert (np.abs(first - last).max(axis=2) > 30).mean() > 0.002  # the beam moved
    # the colour scale is fixed over all frames
    assert result.clim[0] == 0.0 and result.clim[1] > 0.01


def test_mp4_has_one_frame_per_step(rendered):
    out, result = rendered
    assert result.mp4 == out / "animation.mp4" and result.gif is None
    reader = imageio.get_reader(out / "animation.mp4")
    try:
        frames = [frame for frame in reader]
    finally:
        reader.close()
    assert len(frames) == STEPS
    assert frames[0].shape == (608, 800, 3)
    assert not list(out.glob(".*"))  # no temporary left


def test_progress_line(gl, run_dir, tmp_path, capsys):
    render.render_series(run_dir / "beam.pvd", tmp_path, size=(320, 240), mp4=False, progress=True)
    err = capsys.readouterr().err
    assert f"rendering frame {STEPS}/{STEPS}" in err and err.endswith("\n")
    assert not (tmp_path / "animation.mp4").exists()
    assert imageio.imread(tmp_path / "frames" / "frame_0000.png").shape == (240, 320, 3)


def test_cli_gif_with_control_polygon_and_field(gl, run_dir, tmp_path, capsys):
    plain, control = tmp_path / "plain", tmp_path / "control"
    args = ["render", str(run_dir / "beam.pvd"), "--gif", "--size", "400x304", "-q", "--field", "curvature"]
    assert main(args + ["-o", str(plain)]) == 0
    assert main(args + ["-o", str(control), "--control"]) == 0
    assert capsys.readouterr().err == ""
    for out in (plain, control):
        assert not (out / "animation.mp4").exists()
        gif = imageio.mimread(out / "animation.gif")
        assert len(gif) == STEPS and gif[0].shape[:2] == (304, 400)
    # the polygon (with its director legs) adds ink to every frame
    for i in (0, STEPS - 1):
        a = imageio.imread(plain / "frames" / f"frame_{i:04d}.png")
        b = imageio.imread(control / "frames" / f"frame_{i:04d}.png")
        assert foreground(b) > foreground(a) + 0.001


def test_run_with_render_flag(gl, tmp_path):
    out = tmp_path / "out"
    code = main(
        ["run", str(PENDULUM), "--t-end", "0.02", "--elements", "2", "-q", "-o", str(out), "--render"]
    )
    assert code == 0
    assert len(list((out / "frames").glob("frame_*.png"))) == 3
    assert (out / "animation.mp4").stat().st_size > 0
    assert (out / "sensors.png").exists()


def test_rendering_again_replaces_old_frames(gl, run_dir, tmp_path):
    (tmp_path / "frames").mkdir()
    (tmp_path / "frames" / "frame_0099.png").write_bytes(b"old")
    render.render_series(run_dir / "beam.pvd", tmp_path, size=(160, 128), mp4=False, progress=False)
    assert len(list((tmp_path / "frames").iterdir())) == STEPS


def one_error_line(capsys):
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("bezbeam: error: "), err
    return err[0]


BAD = {
    "missing-file": (["{missing}"], "no such collection file"),
    "size-not-16": (
        ["{pvd}", "--size", "800x600"],
        "--size: 800x600: MP4 needs width and height that are multiples of 16 (e.g. 800x608)",
    ),
    "size-syntax": (["{pvd}", "--size", "big"], "--size: must be WIDTHxHEIGHT"),
    "size-tiny": (["{pvd}", "--size", "8x8"], "16..8192"),
    "unknown-field": (["{pvd}", "--field", "stress"], "field: unknown field 'stress'; fields: displacement,"),
    "not-a-collection": (["{toml}"], "not XML"),
    "missing-control": (["{copy}", "--control"], "control.pvd: no such control collection file"),
    "fps": (["{pvd}", "--fps", "0"], "--fps: must be positive"),
    "missing-step": (["{broken}"], "DataSet 1: missing file"),
    "empty-step": (["{empty}"], "empty.vtu is not a VTK XML file"),
}


@pytest.mark.parametrize("case", BAD.values(), ids=BAD.keys())
def test_render_cli_bad_input(run_dir, tmp_path, capsys, case):
    args, fragment = case
    names = {
        "pvd": run_dir / "beam.pvd",
        "missing": tmp_path / "nope.pvd",
        "toml": PENDULUM,
        "copy": tmp_path / "copy.pvd",
        "broken": tmp_path / "broken.pvd",
        "empty": tmp_path / "empty.pvd",
    }
    text = (run_dir / "beam.pvd").read_text().replace('file="beam/', f'file="{run_dir}/beam/')
    names["copy"].write_text(text)  # beside no control.pvd
    names["broken"].write_text(text.replace("_000010.vtu", "_000011.vtu"))
    (tmp_path / "empty.vtu").write_text("")
    names["empty"].write_text(text.replace(f"{run_dir}/beam/beam_000000.vtu", "empty.vtu"))
    out = tmp_path / "out"
    argv = ["render"] + [a.format(**names) for a in args] + ["-o", str(out), "-q"]
    assert main(argv) == 2
    assert fragment in one_error_line(capsys)
    assert not out.exists()


def test_no_gl_context_is_one_line_and_writes_nothing(run_dir, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(render, "gl_probe", lambda: "eglInitialize failed")
    out = tmp_path / "out"
    assert main(["render", str(run_dir / "beam.pvd"), "-o", str(out)]) == 2
    line = one_error_line(capsys)
    assert "cannot render off-screen: no OpenGL context" in line and "eglInitialize failed" in line
    assert not out.exists()
    # bezbeam run --render checks before solving
    assert (
        main(["run", str(PENDULUM), "--t-end", "0.01", "--elements", "2", "-q", "-o", str(out), "--render"])
        == 2
    )
    assert "no OpenGL context" in one_error_line(capsys)
    assert not out.exists()


def test_probe_survives_a_broken_egl():
    """A broken EGL crashes VTK; the probe runs in a child, so it reports instead."""
    env = dict(
        os.environ,
        __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent/egl_vendor.json",
        VTK_DEFAULT_OPENGL_WINDOW="vtkEGLRenderWindow",
    )
    code = "from bezbeam.viz.render import gl_probe; print(repr(gl_probe()))"
    child = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120, check=False
    )
    assert child.returncode == 0, child.stderr
    reason = eval(child.stdout.strip())
    if not reason:
        pytest.skip("another OpenGL back end (e.g. OSMesa) took over from the broken EGL")
    assert "\n" not in reason and len(reason) > 5


def test_no_pyvista_at_import():
    code = (
        "import sys, bezbeam.viz.render, bezbeam.io.vtk, bezbeam.cli.render; print('pyvista' in sys.modules)"
    )
    child = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert child.stdout.strip() == "False", child.stderr


def test_bodies_are_drawn_filled_beside_the_beam(gl, tmp_path):
    """A run with rigid bodies: its frames show the bodies' fill colour (lightsteelblue,
    unlit) where the moved outlines are, and none without the bodies series."""
    linkage = PENDULUM.parent / "linkage.toml"
    out = tmp_path / "out"
    assert main(["run", str(linkage), "--t-end", "0.04", "-q", "-o", str(out), "--render"]) == 0
    frames = sorted((out / "frames").glob("frame_*.png"))
    assert len(frames) == 3  # t = 0, 0.02, 0.04 (every = 20)
    fill = np.array([176, 196, 222])  # lightsteelblue

    def filled(path):
        image = imageio.imread(path)[..., :3].astype(int)
        return float((np.abs(image - fill).max(axis=2) <= 2).mean())

    assert all(filled(f) > 0.02 for f in frames)  # the plate and the crank: a few percent
    bare = render.render_series(out / "beam.pvd", tmp_path / "bare", mp4=False, progress=False, bodies=None)
    assert filled(bare.frames[0]) == 0.0
