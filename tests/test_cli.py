"""The public surface: `packings simulate/inspect`, read_series/read_frame, scene errors."""

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from packings.cli import main
from packings.config import ConfigError
from packings.dem.scene import load_scene
from packings.io import read_frame, read_series

SCENES = Path(__file__).parent / "scenes"
SERIES = ["t", "L", "phi", "p", "ek", "er", "ep_n", "ep_t", "ea", "c", "p_slide"]


def test_version_and_help(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0
    assert "packings" in capsys.readouterr().out
    assert main([]) == 2  # no command: the help, as a usage error
    assert "usage: packings" in capsys.readouterr().err


def test_pair_scene_runs_as_is(tmp_path, capsys):
    scene = tmp_path / "pair.yaml"
    shutil.copy(SCENES / "pair.yaml", scene)
    shutil.copy(SCENES / "pair.csv", tmp_path / "pair.csv")
    out = tmp_path / "pair.h5"
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 0
    s = read_series(out)
    assert set(SERIES) <= set(s.columns)
    assert s["t"].iloc[-1] == pytest.approx(3.0, abs=0.02)
    fr = read_frame(out, -1)
    assert fr["x"].shape == (2, 3) and fr["v"].shape == (2, 3) and fr["omega"].shape == (2, 3)
    assert {"i", "j", "fn", "ft", "sliding"} <= set(fr["contacts"].columns)
    # the pair collided: energy was lost, and the oblique impact spun both spheres
    assert s["ek"].iloc[-1] < s["ek"].iloc[0]
    assert np.abs(fr["omega"]).max() > 0
    assert (s["ep_n"] > 0).any()
    assert main(["inspect", str(out)]) == 0
    text = capsys.readouterr().out
    assert "tangential=coulomb_spring" in text and "frames" in text


@pytest.mark.parametrize(
    "patch, fragment",
    [
        ({"contact": {"mu": -0.1}}, "'contact.mu' has value -0.1; allowed: >= 0"),
        ({"contact": {"mu": "high"}}, "'contact.mu' has value 'high'"),
        ({"contakt": {}}, "unknown key 'contakt'"),
        ({"time_step": {"fraction_of_tc": 0.5}}, "above the stability limit"),
        ({"protocol": [{"strain_rate": 0.0, "until": {"phi": 0.6}}]}, "cannot reach"),
    ],
)
def test_bad_scene_is_one_line_naming_the_key(patch, fragment):
    raw = yaml.safe_load((SCENES / "pair.yaml").read_text())
    for key, value in patch.items():
        if isinstance(value, dict) and isinstance(raw.get(key), dict):
            raw[key].update(value)
        else:
            raw[key] = value
    with pytest.raises(ConfigError) as info:
        load_scene(raw, base_dir=SCENES)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_cli_error_is_one_line_and_nonzero(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("protocol: []\n")
    proc = subprocess.run([sys.executable, "-m", "packings.cli", "simulate", str(bad), "-o",
                           str(tmp_path / "x.h5")], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "protocol" in proc.stderr
    assert not (tmp_path / "x.h5").exists()


@pytest.mark.slow
def test_random_start_scene_runs_as_is(tmp_path):
    out = tmp_path / "random.h5"
    assert main(["simulate", str(SCENES / "random_start.yaml"), "-o", str(out), "-q"]) == 0
    s = read_series(out)
    at_pz = s[s["stage"] == 0].iloc[-1]
    assert at_pz["p"] >= 0.022 and s["phi"].iloc[-1] >= 0.72
    assert 0.6 < at_pz["phi"] < 0.72


def test_export_extended_xyz(tmp_path):
    shutil.copy(SCENES / "pair.yaml", tmp_path / "pair.yaml")
    shutil.copy(SCENES / "pair.csv", tmp_path / "pair.csv")
    out = tmp_path / "pair.h5"
    assert main(["simulate", str(tmp_path / "pair.yaml"), "-o", str(out), "-q"]) == 0
    xyz = tmp_path / "frame.xyz"
    assert main(["export", str(out), "--frame", "0", "-o", str(xyz)]) == 0
    lines = xyz.read_text().splitlines()
    assert lines[0] == "2" and 'pbc="T T T"' in lines[1] and "contacts:I:1" in lines[1]
    first = lines[2].split()
    fr = read_frame(out, 0)
    assert float(first[1]) == fr["x"][0, 0] and float(first[4]) == fr["d"][0]
    assert main(["export", str(out), "--frame", "99999", "-o", str(xyz)]) == 2


def test_blown_up_run_keeps_its_frames_as_failed_not_part(tmp_path, capsys):
    (tmp_path / "crash.csv").write_text("x,y,z,d,vx\n5.0,5,5,1.0,3.0\n6.5,5,5,1.0,-3.0\n")
    raw = yaml.safe_load((SCENES / "pair.yaml").read_text())
    raw["box"] = {"length": 10.0}
    raw["initial"] = {"file": "crash.csv"}
    raw["contact"]["gamma_n"] = 0.0
    (tmp_path / "crash.yaml").write_text(yaml.safe_dump(raw))
    out = tmp_path / "crash.h5"
    assert main(["simulate", str(tmp_path / "crash.yaml"), "-o", str(out), "-q"]) == 2
    assert not out.exists() and not (tmp_path / "crash.h5.part").exists()
    failed = tmp_path / "crash.h5.failed"
    assert str(failed) in capsys.readouterr().err
    fr = read_frame(failed, -1)
    assert fr["n_frames"] >= 1 and np.isfinite(fr["x"]).all()


def test_killed_run_leaves_a_readable_file_up_to_its_last_frame(tmp_path):
    import os
    import signal
    import time

    raw = yaml.safe_load((SCENES / "random_start.yaml").read_text())
    raw["particles"]["count"] = 300
    raw["protocol"] = [{"strain_rate": 1e-5, "until": {"phi": 0.7}}]
    raw["output"] = {"series_every": {"steps": 20}, "frames_every": {"steps": 200}}
    (tmp_path / "long.yaml").write_text(yaml.safe_dump(raw))
    out = tmp_path / "long.h5"
    proc = subprocess.Popen([sys.executable, "-m", "packings.cli", "simulate",
                             str(tmp_path / "long.yaml"), "-o", str(out), "-q"])
    part = tmp_path / "long.h5.part"
    deadline = time.time() + 120
    frames = 0
    while time.time() < deadline and frames < 3:
        time.sleep(0.5)
        try:
            frames = read_frame(part, -1)["n_frames"]
        except (OSError, FileNotFoundError, KeyError, IndexError):
            frames = 0
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert frames >= 3, "the run did not get far enough before the deadline"
    fr = read_frame(part, -1)
    assert fr["n_frames"] >= 3 and np.isfinite(fr["x"]).all() and not out.exists()
    assert len(read_series(part)) >= 10 * (fr["n_frames"] - 1)


def test_kernel_prints_the_generated_kernel_a_scene_runs(capsys):
    """`packings kernel SCENE.yaml`: the source `compile_kernels` imports for the scene's
    effects and size, as valid Python; without friction no tangential code."""
    from packings.dem import kernels
    from packings.dem.scene import load_scene

    scene_path = SCENES / "pair.yaml"
    assert main(["kernel", str(scene_path)]) == 0
    out = capsys.readouterr().out
    head, source = out.split("\n", 2)[:2], out.split("\n", 2)[2]
    assert "N = 2" in head[0] and "prm = [kn, gamma_n, kt, gamma_t, mu]" in head[0]
    scene = load_scene(scene_path)
    assert source == kernels.generate_source(scene.effects, split_rows=False)[0]
    compile(source, "kernel.py", "exec")
    assert "coulomb_limit(" in source
    assert main(["kernel", str(SCENES / "random_start.yaml"), "--preparation"]) == 0
    prep = capsys.readouterr().out
    assert "coulomb_limit" not in prep and "N = 1000" in prep
