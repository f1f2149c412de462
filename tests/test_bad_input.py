"""Bad input ends with a one-line message naming the file, key or value, a non-zero exit, and
no damaged earlier result."""

import errno
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from packings.cli import main

SCENES = Path(__file__).parent / "scenes"


def _cli(*args):
    proc = subprocess.run([sys.executable, "-m", "packings.cli", *map(str, args)],
                          capture_output=True, text=True)
    return proc.returncode, proc.stderr


@pytest.fixture()
def pair(tmp_path):
    shutil.copy(SCENES / "pair.yaml", tmp_path / "pair.yaml")
    shutil.copy(SCENES / "pair.csv", tmp_path / "pair.csv")
    return tmp_path


def test_truncated_and_corrupt_run_files(pair):
    out = pair / "good.h5"
    assert main(["simulate", str(pair / "pair.yaml"), "-o", str(out), "-q"]) == 0
    data = out.read_bytes()
    (pair / "truncated.h5").write_bytes(data[: len(data) // 3])
    (pair / "garbage.h5").write_bytes(b"not an hdf5 file at all" * 100)
    for name in ("truncated.h5", "garbage.h5"):
        rc, err = _cli("inspect", pair / name)
        assert rc == 2 and err.count("\n") == 1 and name in err, err
    rc, err = _cli("inspect", pair / "missing.h5")
    assert rc == 2 and "not found" in err and err.count("\n") == 1
    rc, err = _cli("export", out, "--frame", "100000", "-o", pair / "f.xyz")
    assert rc == 2 and "out of range" in err and not (pair / "f.xyz").exists()


def test_restart_from_a_corrupt_file_is_refused(pair):
    (pair / "garbage.h5").write_bytes(b"\x89HDF\r\n" + b"\0" * 500)
    raw = yaml.safe_load((pair / "pair.yaml").read_text())
    raw["initial"] = {"restart": "garbage.h5", "frame": -1}
    (pair / "restart.yaml").write_text(yaml.safe_dump(raw))
    rc, err = _cli("simulate", pair / "restart.yaml", "-o", pair / "x.h5", "-q")
    assert rc == 2 and "garbage.h5" in err and err.count("\n") == 1


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_unwritable_results_folder_non_root(pair):
    ro = pair / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    rc, err = _cli("simulate", pair / "pair.yaml", "-o", ro / "x.h5", "-q")
    assert rc == 2 and err.count("\n") == 1


def test_output_under_a_file_is_refused(pair):
    (pair / "blocker").write_text("a file, not a folder")
    rc, err = _cli("simulate", pair / "pair.yaml", "-o", pair / "blocker" / "x.h5", "-q")
    assert rc == 2 and "blocker" in err and err.count("\n") == 1


def test_phi_targets_out_of_order(pair):
    raw = yaml.safe_load((SCENES / "random_start.yaml").read_text())
    raw["particles"]["count"] = 60
    raw["protocol"] = [{"strain_rate": 1e-3, "until": {"phi": 0.55}},
                       {"strain_rate": 1e-3, "until": {"phi": 0.52}}]
    (pair / "order.yaml").write_text(yaml.safe_dump(raw))
    rc, err = _cli("simulate", pair / "order.yaml", "-o", pair / "o.h5", "-q")
    assert rc == 2 and "protocol.1" in err and "out of order" in err and err.count("\n") == 1
    assert not (pair / "o.h5").exists()


def test_full_disk_keeps_earlier_result(pair, monkeypatch):
    out = pair / "run.h5"
    assert main(["simulate", str(pair / "pair.yaml"), "-o", str(out), "-q"]) == 0
    before = out.read_bytes()
    from packings import io

    def full(self, fr):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(io.HDF5Sink, "frame", full)
    assert main(["simulate", str(pair / "pair.yaml"), "-o", str(out), "-q", "--force"]) == 2
    assert out.read_bytes() == before  # the earlier result is untouched
    assert not (pair / "run.h5.part").exists()  # and the failed run left nothing
