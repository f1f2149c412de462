"""`packings export`: extended XYZ, LAMMPS dump and H5MD read back by independent readers (OVITO,
MDAnalysis) equal to `read_frame`; frame specs; one-line errors; small run files."""

import os
import re
from pathlib import Path

import h5py
import numpy as np
import pytest

from packings.cli import main
from packings.export import SPECIES, contacts_path, describe_frames, parse_frame_spec, write_extxyz_frame
from packings.io import n_frames, read_frame, read_series

SCENE = """\
particles: {count: 30, diameter_min: 0.5, diameter_max: 1.5, seed: 3}
initial: {phi: 0.6}
material: {density: 1.0}
contact: {kn: 1.0, gamma_n: 0.025, kt: 0.2, gamma_t: 0.005, mu: 0.5}
background: {gamma_b: 0.0025, gamma_br: 0.0005}
time_step: {fraction_of_tc: 0.02}
protocol:
  - {strain_rate: 1.0e-2, until: {duration: 1.5}}
output: {series_every: {duration: 0.1}, frames_every: {duration: 1.0}}
"""
N = 30


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 30-particle run with 3 frames, under compression (so the box changes between frames)."""
    folder = tmp_path_factory.mktemp("export")
    scene = folder / "small.yaml"
    scene.write_text(SCENE)
    out = folder / "small.h5"
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 0
    assert n_frames(out) == 3
    return out


def _frames(run):
    return [read_frame(run, k) for k in range(n_frames(run))]


def test_small_run_file_is_small(run):
    # 2.39 MB before chunks were fitted to the data (16384-row contact chunks, 4096-row series
    # chunks), 99 kB after
    assert os.path.getsize(run) < 150_000
    with h5py.File(run, "r") as f:
        assert f["frames/x"].chunks == (1, N, 3)
        assert f["series/t"].chunks[0] <= 256
        assert f["contacts/ft"].chunks[0] <= 16 * N
    assert len(read_series(run)) > 3 and read_frame(run, -1)["x"].shape == (N, 3)


@pytest.mark.parametrize("spec, expected", [
    ("all", list(range(10))), ("3", [3]), ("-1", [9]), ("2:5", [2, 3, 4]), ("::3", [0, 3, 6, 9]),
    ("-3:", [7, 8, 9]), ("0,5:7,-1", [0, 5, 6, 9]), ("8:2:-3", [8, 5]), (" 1 , 2 ", [1, 2]),
])
def test_frame_spec(spec, expected):
    assert parse_frame_spec(spec, 10) == expected


@pytest.mark.parametrize("spec, fragment", [
    ("10", "frame 10 out of range for 10 frame(s) (allowed -10..9)"), ("-11", "out of range"),
    ("a", "'a' is not a frame or range; allowed: all, K, A:B"), ("1:2:3:4", "not a frame"),
    ("5:2", "selects none"), ("::0", "step 0"), ("1,,2", "'' is not a frame"),
])
def test_bad_frame_spec_is_one_line(spec, fragment):
    with pytest.raises(ValueError) as info:
        parse_frame_spec(spec, 10)
    assert fragment in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("args, fragment", [
    (["-o", "{dir}/out.pdb"], "extension '.pdb' unknown; allowed: .xyz, .extxyz, .dump"),
    (["-o", "{dir}/out"], "extension '(none)' unknown"),
    (["-o", "-"], "-o - (stdout) needs --format; allowed: xyz, dump"),
    (["-o", "-", "--format", "h5md"], "'h5md' is binary and cannot go to stdout"),
    (["-o", "{dir}/out.xyz", "--frames", "0:9:0"], "step 0"),
    (["-o", "{dir}/out.xyz", "--frame", "3"], "frame 3 out of range"),
])
def test_bad_export_is_one_line_exit_2(run, tmp_path, capsys, args, fragment):
    args = [a.format(dir=tmp_path) for a in args]
    assert main(["export", str(run), *args]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())  # nothing written, not even a partial file


def test_stdout_and_single_frame(run, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["export", str(run), "-o", "-", "--format", "xyz", "--frames", "-1"]) == 0
    captured = capsys.readouterr()
    lines = captured.out.splitlines()
    assert lines[0] == str(N) and len(lines) == N + 2 and lines[2].startswith(f"{SPECIES} ")
    assert "stdout" in captured.err and not (tmp_path / "-").exists()
    # the former interface: --frame K, one frame: the block write_extxyz_frame writes
    assert main(["export", str(run), "-o", "one.xyz", "--frame", "1"]) == 0
    with open(tmp_path / "frame.xyz", "w") as fh:
        write_extxyz_frame(read_frame(run, 1), fh)
    assert (tmp_path / "one.xyz").read_text() == (tmp_path / "frame.xyz").read_text()
    # --format wins over the extension
    assert main(["export", str(run), "-o", "traj.txt", "--format", "dump"]) == 0
    assert (tmp_path / "traj.txt").read_text().startswith("ITEM: TIMESTEP")
    assert (tmp_path / "traj.contacts.txt").exists()


def _check_particles(data, frame, radius=True):
    np.testing.assert_allclose(data.particles.positions[...], frame["x"], rtol=1e-12)
    np.testing.assert_allclose(np.diag(data.cell[...][:, :3]), [frame["L"]] * 3, rtol=1e-6)
    if radius:  # OVITO stores radii as float32
        np.testing.assert_allclose(data.particles["Radius"][...], 0.5 * frame["d"], rtol=1e-6)
    np.testing.assert_allclose(data.particles["Velocity"][...], frame["v"], rtol=1e-12)
    np.testing.assert_allclose(data.particles["Force"][...], frame["force"], rtol=1e-12)
    counts = np.bincount(np.concatenate([frame["contacts"]["i"], frame["contacts"]["j"]]),
                         minlength=N)
    np.testing.assert_array_equal(data.particles["contacts"][...], counts)


def test_extxyz_trajectory_read_by_ovito(run, tmp_path):
    ovito_io = pytest.importorskip("ovito.io", reason="pip install 'packings[viewers]'")
    out = tmp_path / "run.xyz"
    assert main(["export", str(run), "-o", str(out)]) == 0
    pipeline = ovito_io.import_file(str(out))
    assert pipeline.source.num_frames == 3
    for k, frame in enumerate(_frames(run)):
        data = pipeline.compute(k)
        _check_particles(data, frame)
        assert data.attributes["step"] == frame["step"]
        types = data.particles.particle_types
        assert [t.name for t in types.types] == [SPECIES]


def _readme_python_block(containing: str) -> str:
    """The ```python block of the user docs (README.md, docs/viewers.md) that contains
    `containing`."""
    root = Path(__file__).resolve().parents[1]
    text = "".join((root / f).read_text() for f in ("README.md", "docs/viewers.md"))
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.DOTALL)
    matching = [b for b in blocks if containing in b]
    assert len(matching) == 1, f"docs: {len(matching)} python blocks with {containing!r}"
    return matching[0]


def test_lammps_dump_and_contacts_read_by_ovito_with_the_readme_recipe(run, tmp_path, monkeypatch):
    pytest.importorskip("ovito.io", reason="pip install 'packings[viewers]'")
    monkeypatch.chdir(tmp_path)
    assert main(["export", str(run), "-o", "run.dump", "--frames", "0:3"]) == 0
    assert contacts_path("run.dump").exists()
    recipe = {}
    exec(_readme_python_block("LoadTrajectoryModifier"), recipe)  # the recipe, as README gives it
    pipeline, frames = recipe["pipeline"], _frames(run)
    # the recipe's own frame 0
    assert recipe["data"].particles.bonds.count == len(frames[0]["contacts"])
    assert pipeline.source.num_frames == 3
    for k, frame in enumerate(frames):
        data = pipeline.compute(k)
        assert data.attributes["Timestep"] == frame["step"]
        _check_particles(data, frame)
        np.testing.assert_allclose(data.particles["Angular Velocity"][...], frame["omega"],
                                   rtol=1e-12)
        con = frame["contacts"]
        bonds = data.particles.bonds
        assert bonds.count == len(con) > 0
        np.testing.assert_array_equal(bonds.topology[...], con[["i", "j"]].to_numpy())
        np.testing.assert_allclose(bonds["fn"][...], con["fn"], rtol=1e-12)
        np.testing.assert_allclose(bonds["ft"][...], con["ft"], rtol=1e-12)
        np.testing.assert_array_equal(bonds["sliding"][...] != 0, con["sliding"])


# a topology built from the H5MD file alone has no names or types to guess masses from
@pytest.mark.filterwarnings("ignore:there is no reference attributes:UserWarning")
def test_h5md_opens_as_an_mdanalysis_universe_with_no_other_argument(run, tmp_path):
    mda = pytest.importorskip("MDAnalysis", reason="pip install 'packings[viewers]'")
    out = tmp_path / "run.h5md"
    assert main(["export", str(run), "-o", str(out)]) == 0
    frames = _frames(run)
    universe = mda.Universe(str(out))
    try:
        assert universe.atoms.n_atoms == N and universe.trajectory.n_frames == len(frames)
        for ts, frame in zip(universe.trajectory, frames, strict=True):
            # MDAnalysis holds coordinates as float32; the unit labels are its base units, so
            # it converts nothing
            np.testing.assert_allclose(universe.atoms.positions, frame["x"], rtol=1e-6)
            np.testing.assert_allclose(ts.velocities, frame["v"], rtol=1e-6)
            np.testing.assert_allclose(ts.forces, frame["force"], rtol=1e-5, atol=1e-9)
            np.testing.assert_allclose(universe.dimensions, [frame["L"]] * 3 + [90] * 3,
                                       rtol=1e-6)
            assert ts.time == pytest.approx(frame["t"]) and ts.data["step"] == frame["step"]
            # /observables holds one row per frame: each frame gets its own phi and strain
            assert ts.data["phi"] == frame["phi"] and ts.data["strain"] == frame["strain"]
    finally:
        universe.trajectory.close()
    _check_h5md_layout(out, run, frames)


def _check_h5md_layout(out, run, frames):
    with h5py.File(out, "r") as f:
        assert list(f["h5md"].attrs["version"]) == [1, 1]
        assert f["h5md/creator"].attrs["name"] == "packings" and "name" in f["h5md/author"].attrs
        assert "mean diameter" in f["h5md/modules/units"].attrs["system"]
        part = f["particles/trajectory"]
        assert list(f["particles"]) == ["trajectory"]
        box = part["box"]
        assert box.attrs["dimension"] == 3
        assert [b.decode() for b in box.attrs["boundary"]] == ["periodic"] * 3
        np.testing.assert_array_equal(box["edges/step"][()], [fr["step"] for fr in frames])
        np.testing.assert_array_equal(part["radius"][()], 0.5 * frames[0]["d"])
        np.testing.assert_array_equal(part["angular_velocity/value"][2], frames[2]["omega"])
        units = {name: part[f"{name}/value"].attrs["unit"]
                 for name in ("position", "velocity", "angular_velocity", "force", "torque")}
        assert units == {"position": "Angstrom", "velocity": "Angstrom ps-1",
                         "angular_velocity": "ps-1", "force": "kJ mol-1 Angstrom-1",
                         "torque": "kJ mol-1"}
        assert part["position/time"].attrs["unit"] == "ps"
        assert "1 Angstrom = 1 mean diameter" in f["h5md/modules/units"].attrs["system"]
        np.testing.assert_array_equal(f["observables/stage/value"][()],
                                      [fr["stage"] for fr in frames])
        np.testing.assert_array_equal(f["observables/phi/step"][()], [fr["step"] for fr in frames])
        series = read_series(run)
        assert f["packings/series/phi/value"].shape == (len(series),)
        np.testing.assert_array_equal(f["packings/series/p/time"][()], series["t"])
        np.testing.assert_array_equal(f["packings/series/p/value"][()], series["p"])
        con = f["packings/contacts"]
        for k, frame in enumerate(frames):
            rows = slice(con["start"][k], con["start"][k] + con["count"][k])
            expected = frame["contacts"]
            np.testing.assert_array_equal(con["i"][rows], expected["i"])
            np.testing.assert_array_equal(con["fn"][rows], expected["fn"])
            np.testing.assert_array_equal(con["ft"][rows], expected[["ftx", "fty", "ftz"]])
            np.testing.assert_array_equal(con["spring"][rows], expected[["sx", "sy", "sz"]])
            np.testing.assert_array_equal(con["sliding"][rows], expected["sliding"])

        def no_chunk_beyond_data(name, obj):
            if isinstance(obj, h5py.Dataset) and obj.chunks is not None:
                assert all(c <= s for c, s in zip(obj.chunks, obj.shape, strict=True)), name
        f.visititems(no_chunk_beyond_data)


def test_h5md_of_a_frame_selection(run, tmp_path):
    out = tmp_path / "sel.h5md"
    assert main(["export", str(run), "-o", str(out), "--frames=-1,0"]) == 0
    last, first = read_frame(run, -1), read_frame(run, 0)
    with h5py.File(out, "r") as f:
        value = f["particles/trajectory/position/value"]
        assert value.shape == (2, N, 3)
        np.testing.assert_array_equal(value[0], last["x"])
        np.testing.assert_array_equal(value[1], first["x"])
        np.testing.assert_array_equal(f["particles/trajectory/box/edges/value"][:, 0],
                                      [last["L"], first["L"]])
        assert f["packings/contacts/count"][()].tolist() == [len(last["contacts"]),
                                                              len(first["contacts"])]


@pytest.mark.parametrize("spec, listed", [
    ("0,-1", "2 frames (0, 2)"), ("all", "3 frames (0..2)"), ("2,0:2", "3 frames (2, 0..1)"),
    ("::-1", "3 frames (2, 1, 0)"), ("1", "frame 1"),
])
def test_export_summary_lists_the_frames_written(run, tmp_path, capsys, spec, listed):
    out = tmp_path / "sel.xyz"
    assert main(["export", str(run), "-o", str(out), f"--frames={spec}"]) == 0
    assert capsys.readouterr().out == f"{out}: xyz, {listed}\n"


@pytest.mark.parametrize("picks, listed", [
    ([0, 8], "0, 8"), ([0, 1, 2, 5], "0..2, 5"), ([8, 5], "8, 5"), ([4], "4"),
    (list(range(0, 30, 3)), "0, 3, 6, 9, ..., 21, 24, 27"),
])
def test_describe_frames(picks, listed):
    assert describe_frames(picks) == listed


def test_ci_has_the_viewers():
    """CI installs the `viewers` extra, so that the reader tests above run there, not skip."""
    if os.environ.get("CI") != "true":
        pytest.skip("only checked in CI")
    import MDAnalysis  # noqa: F401
    import ovito  # noqa: F401
