"""Nothing lost, nothing hung: one writer per output, write errors (a full disk) that keep the
work, stops that cannot be reached refused or ended, memory checked before allocation."""

import hashlib
import os
import subprocess
import sys
import time
import uuid
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml

from packings.cli import main
from packings.config import ConfigError
from packings.lock import OutputBusy, OutputLock, lock_path

# a run of ~4.7 MB in ~4 s (2 s with cached kernels): enough frames to fill a small disk
SCENE = {
    "particles": {"count": 300, "seed": 5},
    "initial": {"phi": 0.6, "strain_rate": 5e-3},
    "contact": {"mu": 0.3},
    "protocol": [{"strain_rate": 1e-4, "until": {"strain": 0.05}}],
    "output": {"series_every": {"steps": 50}, "frames_every": {"steps": 1100},
               "checkpoint_every_s": 0.2},
}


def _cli(*args, cwd=None, env=None):
    proc = subprocess.run([sys.executable, "-m", "packings.cli", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, env=env)
    return proc.returncode, proc.stdout, proc.stderr


def _datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()])
                     if isinstance(obj, h5py.Dataset) else None)
    return out


def _same_data(a, b) -> bool:
    da, db = _datasets(a), _datasets(b)
    return set(da) == set(db) and all(np.array_equal(da[k], db[k]) for k in da)


def _digests(folder: Path) -> dict:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.iterdir()) if p.is_file()}


def _write_scene(folder: Path, name="scene.yaml", **changes) -> Path:
    raw = yaml.safe_load(yaml.safe_dump(SCENE))
    for key, value in changes.items():
        raw[key] = value
    path = folder / name
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("reference")
    assert main(["simulate", str(_write_scene(d)), "-o", str(d / "ref.h5"), "-q"]) == 0
    return d / "ref.h5"


# ---- one writer per output -------------------------------------------------------------------

def test_a_second_writer_is_refused_at_once_and_touches_nothing(tmp_path, reference):
    a = _write_scene(tmp_path, "a.yaml")
    b = _write_scene(tmp_path, "b.yaml", particles={"count": 300, "seed": 8})
    out = tmp_path / "x.h5"
    first = subprocess.Popen([sys.executable, "-m", "packings.cli", "simulate", str(a), "-o",
                              str(out), "-q"], stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    part = tmp_path / "x.h5.part"
    while time.time() < deadline and not part.exists() and first.poll() is None:
        time.sleep(0.02)
    if first.poll() is not None:
        pytest.skip("the first run ended before the second could start")
    before = {p.name for p in tmp_path.iterdir()}
    lock_text = lock_path(out).read_text()
    for scene in (b, a):  # another scene, and the same scene twice
        t0 = time.monotonic()
        rc, _, err = _cli("simulate", scene, "-o", out, "-q")
        assert rc == 2 and err.count("\n") == 1, err
        assert f"output {out} is being written by another run" in err
        assert f"pid {first.pid}" in err
        assert time.monotonic() - t0 < 30  # refused at once, not after a preparation
    # the first run goes on meanwhile: its output and its checkpoints (written through a .tmp
    # and kept with a .prev) may appear; nothing else may
    its_own = {"x.h5", "x.h5.ckpt", "x.h5.ckpt.tmp", "x.h5.ckpt.prev"}
    assert {p.name for p in tmp_path.iterdir()} <= before | its_own
    assert lock_path(out).read_text() == lock_text or not lock_path(out).exists()
    assert first.wait(timeout=300) == 0, first.stderr.read()
    assert not lock_path(out).exists()
    assert yaml.safe_load(h5py.File(out, "r").attrs["scene"])["particles"]["seed"] == 5
    assert _same_data(out, reference)  # nothing of the refused runs in it


def test_a_lock_left_by_a_killed_process_is_taken_over(tmp_path):
    out = tmp_path / "run.h5"
    lock_path(out).write_text("pid 999999 on a-node, since 2000-01-01 00:00:00\n")  # nobody holds it
    with OutputLock(out) as held:
        assert f"pid {os.getpid()}" in held.path.read_text()
        with pytest.raises(OutputBusy, match=f"pid {os.getpid()}"):
            OutputLock(out).acquire()
    assert not lock_path(out).exists()


def test_the_lock_survives_its_file_being_replaced(tmp_path):
    """A writer that locked a lock file removed meanwhile locks the new one instead."""
    out = tmp_path / "run.h5"
    first = OutputLock(out)
    first.acquire()
    first.release()
    second, third = OutputLock(out), OutputLock(out)
    second.acquire()
    with pytest.raises(OutputBusy):
        third.acquire()
    second.release()
    third.acquire()
    third.release()


# ---- write errors keep the work --------------------------------------------------------------

def test_an_injected_full_disk_keeps_the_work_and_resumes_bit_for_bit(tmp_path, reference,
                                                                     monkeypatch, capsys):
    import packings.io as run_io

    scene = _write_scene(tmp_path)
    out = tmp_path / "run.h5"
    frames = []
    real_frame = run_io.HDF5Sink._frame

    def count_frames(self, fr):
        frames.append(1)
        return real_frame(self, fr)

    monkeypatch.setattr(run_io.HDF5Sink, "_frame", count_frames)
    # the disk "fills" after 5 frames: free space is then 1 kB
    monkeypatch.setattr(run_io, "free_bytes",
                        lambda folder: 1 << 40 if len(frames) < 5 else 1000)
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 74
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cannot write" in err and "run.h5.part" in err
    assert "no space left on device" in err
    kept = _digests(tmp_path)
    assert {"run.h5.part", "run.h5.ckpt"} <= set(kept) and "run.h5" not in kept
    # the disk still full: the same refusal, nothing deleted or changed
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 74
    assert "no space left on device" in capsys.readouterr().err
    assert _digests(tmp_path) == kept
    monkeypatch.setattr(run_io, "free_bytes", lambda folder: 1 << 40)  # room again
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 0
    assert out.exists() and not (tmp_path / "run.h5.part").exists()
    assert not (tmp_path / "run.h5.ckpt").exists()
    assert _same_data(out, reference)


@pytest.fixture()
def small_disk(tmp_path):
    """A 3 MB tmpfs (root only), grown to 40 MB by calling the returned function."""
    where = tmp_path / f"disk-{uuid.uuid4().hex[:8]}"
    where.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=3m", "tmpfs", str(where)],
                          capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {proc.stderr.strip()}")

    def grow():
        subprocess.run(["mount", "-o", "remount,size=40m", str(where)], check=True)

    yield where, grow
    subprocess.run(["umount", "-l", str(where)], capture_output=True)


# `hdf5`: the space check is disabled, so that HDF5's own write fails (as when another process
# fills the disk between two checks): its failure, reported by h5py only while freeing buffers,
# still ends the run with one line and exit 74
@pytest.mark.parametrize("who_fails", ["check", "hdf5"])
def test_a_full_disk_keeps_the_work_and_resumes_bit_for_bit(small_disk, reference, who_fails):
    disk, grow = small_disk
    scene = _write_scene(disk)
    out = disk / "run.h5"
    if who_fails == "check":
        cmd = [sys.executable, "-m", "packings.cli"]
    else:
        cmd = [sys.executable, "-c", "import sys, packings.io as io; "
               "io.free_bytes = lambda folder: 1 << 40; from packings.cli import main; "
               "sys.exit(main())"]
    run = [*cmd, "simulate", str(scene), "-o", str(out), "-q"]
    proc = subprocess.run(run, capture_output=True, text=True)
    assert proc.returncode == 74, proc.stderr[-2000:]
    assert proc.stderr.count("\n") == 1 and "run.h5" in proc.stderr, proc.stderr[-2000:]
    assert "o space left on device" in proc.stderr
    kept = _digests(disk)
    assert {"run.h5.part", "run.h5.ckpt"} <= set(kept) and "run.h5" not in kept
    proc = subprocess.run(run, capture_output=True, text=True)  # still full
    assert proc.returncode == 74 and proc.stderr.count("\n") == 1, proc.stderr[-2000:]
    assert _digests(disk) == kept
    grow()
    proc = subprocess.run(run, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert sorted(p.name for p in disk.iterdir()) == ["run.h5", "scene.yaml"]
    assert _same_data(out, reference)


# ---- stops checked before work, and given up when moved away from ----------------------------

def _random_scene(tmp_path, protocol, **changes):
    raw = {"particles": {"count": 60, "seed": 3}, "initial": {"phi": 0.35},
           "contact": {"mu": 0.1}, "protocol": protocol}
    raw.update(changes)
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.mark.parametrize("protocol, fragment", [
    ([{"strain_rate": -1e-3, "until": {"pressure": 0.01}}],
     "key 'protocol.0.strain_rate' = -0.001 cannot reach 'until: pressure = 0.01'"),
    ([{"strain_rate": 0.0, "until": {"pressure": 0.01}}],
     "key 'protocol.0.strain_rate' = 0 cannot reach 'until: pressure'"),
    ([{"strain_rate": 1e-3, "until": {"steps": 10}},
      {"strain_rate": -1e-3, "until": {"pressure": 0.01}}],
     "only compression (strain_rate > 0) raises the pressure"),
    ([{"strain_rate": 1e-3, "until": {"phi": 0.2}}],
     "protocol.0: 'until: phi = 0.2' cannot be reached from phi = 0.35000"),
])
def test_unreachable_stops_of_a_random_start_are_refused_before_the_preparation(
        tmp_path, protocol, fragment):
    scene = _random_scene(tmp_path, protocol)
    out = tmp_path / "out" / "run.h5"  # a folder that does not exist yet
    rc, _, err = _cli("simulate", scene, "-o", out, "-q")
    assert rc == 2 and fragment in err and err.count("\n") == 1, err
    assert "preparing" not in err
    assert not out.parent.exists() or not any(out.parent.iterdir())


def test_a_compression_start_below_its_placement_is_named(tmp_path):
    scene = _random_scene(tmp_path, [{"strain_rate": 1e-3, "until": {"steps": 10}}],
                          initial={"phi": 0.3, "phi_start": 0.3})
    rc, _, err = _cli("simulate", scene, "-o", tmp_path / "run.h5", "-q")
    assert rc == 2 and "key 'initial.phi' = 0.3 must be above initial.phi_start = 0.3" in err


def test_a_restart_cannot_decompress_to_a_pressure(tmp_path, reference):
    scene = {"initial": {"restart": str(reference)},
             "protocol": [{"strain_rate": -1e-3, "until": {"pressure": 1e-3}}]}
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(scene))
    rc, _, err = _cli("simulate", tmp_path / "scene.yaml", "-o", tmp_path / "run.h5", "-q")
    assert rc == 2 and "cannot reach 'until: pressure = 0.001'" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]


def test_a_missing_output_folder_is_made_before_the_work(tmp_path):
    scene = _random_scene(tmp_path, [{"strain_rate": 1e-3, "until": {"steps": 50}}])
    out = tmp_path / "deep" / "er" / "run.h5"
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 0
    assert out.exists()


def test_a_pressure_stop_moved_away_from_ends_the_run(tmp_path):
    """A hot gas compressed slowly cools faster than compression heats it: p falls for a long
    stretch of strain, below a target just above its start. The run ends there (exit 2), with
    its frames kept as evidence and no checkpoint left to resume a hopeless run from."""
    from packings.dem.prepare import overlap_free_placement

    state, _ = overlap_free_placement(60, 0.5, 1.5, 0.2, 4)
    rng = np.random.default_rng(1)
    v = rng.normal(0.0, 0.3, (state.n, 3))
    rows = np.column_stack([state.x, state.d, v, np.zeros((state.n, 3))])
    header = "x,y,z,d,vx,vy,vz,wx,wy,wz"
    np.savetxt(tmp_path / "hot.csv", rows, delimiter=",", header=header, comments="")
    mass = np.pi * state.d**3 / 6.0
    p0 = float(np.sum(mass * np.sum(v**2, axis=1))) / (3.0 * state.box**3)
    scene = {"box": {"length": float(state.box)}, "initial": {"file": "hot.csv"},
             "contact": {"mu": 0.1},
             "protocol": [{"strain_rate": 1e-3, "until": {"pressure": float(1.5 * p0)}}],
             "output": {"frames_every": {"strain": 0.02}}}
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(scene))
    out = tmp_path / "run.h5"
    rc, _, err = _cli("simulate", tmp_path / "scene.yaml", "-o", out, "-q")
    assert rc == 2 and "is not being approached" in err and err.count("\n") == 1, err
    assert "for a strain of 0.1" in err and "run.h5.failed" in err
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["hot.csv", "run.h5.failed", "scene.yaml"]


# ---- memory, and the smaller refusals --------------------------------------------------------

def test_a_scene_too_big_for_the_machine_is_refused_before_allocating(tmp_path):
    scene = _random_scene(tmp_path, [{"strain_rate": 1e-3, "until": {"steps": 10}}],
                          particles={"count": 10**8, "seed": 1})
    t0 = time.monotonic()
    rc, _, err = _cli("simulate", scene, "-o", tmp_path / "run.h5", "-q")
    assert rc == 2 and err.count("\n") == 1, err
    assert "100000000 particles need about 112.0 GiB of memory, but" in err
    assert "GiB is available here" in err
    assert time.monotonic() - t0 < 60
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]


def test_available_memory_is_read_from_the_machine():
    from packings.dem.runtime import available_memory_bytes, check_memory

    have = available_memory_bytes()
    assert have is not None and 1e8 < have < 1e14
    check_memory(1000)
    with pytest.raises(ConfigError, match="particles need about"):
        check_memory(int(have / 1000))


def test_an_unreadable_restart_says_so(tmp_path, reference, monkeypatch):
    import packings.io as run_io

    real_access = os.access
    monkeypatch.setattr(run_io.os, "access",
                        lambda p, mode: False if Path(p) == reference else real_access(p, mode))
    with pytest.raises(run_io.RunFileError, match="permission denied"):
        run_io.read_meta(reference)


def test_an_empty_csv_is_named(tmp_path):
    from packings.dem.prepare import state_from_csv

    (tmp_path / "empty.csv").write_text("")
    with pytest.raises(ConfigError, match=r"empty\.csv: the file is empty"):
        state_from_csv(tmp_path / "empty.csv", 10.0)
    (tmp_path / "header.csv").write_text("x,y,z,d\n")
    with pytest.raises(ConfigError, match=r"header\.csv: no particles"):
        state_from_csv(tmp_path / "header.csv", 10.0)


def test_a_restart_refuses_a_contradicting_particle_count(tmp_path, reference):
    scene = {"particles": {"count": 301}, "initial": {"restart": str(reference)},
             "protocol": [{"strain_rate": 1e-3, "until": {"steps": 10}}]}
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(scene))
    rc, _, err = _cli("simulate", tmp_path / "scene.yaml", "-o", tmp_path / "run.h5", "-q")
    assert rc == 2 and "'particles.count' = 301 but initial.restart" in err
    assert "has 300 particles" in err


def test_inspect_after_a_resume_counts_every_attempt(tmp_path, reference, monkeypatch, capsys):
    """An interrupted run resumed: the summary's steps are those of the whole run (as the
    uninterrupted run's) and its wall time adds the attempts."""
    import packings.io as run_io

    output = {**SCENE["output"], "checkpoint_every_s": 0.01}  # a checkpoint every call
    scene = _write_scene(tmp_path, output=output)
    out = tmp_path / "run.h5"
    frames = []
    real_frame = run_io.HDF5Sink._frame
    monkeypatch.setattr(run_io.HDF5Sink, "_frame",
                        lambda self, fr: (frames.append(1), real_frame(self, fr))[1])
    monkeypatch.setattr(run_io, "free_bytes", lambda f: 1 << 40 if len(frames) < 20 else 0)
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 74
    monkeypatch.setattr(run_io, "free_bytes", lambda f: 1 << 40)
    assert main(["simulate", str(scene), "-o", str(out), "-q"]) == 0
    capsys.readouterr()
    meta, ref = run_io.read_meta(out), run_io.read_meta(reference)
    assert meta["summary_steps"] == ref["summary_steps"] and meta["summary_attempts"] == 2
    assert main(["inspect", str(out)]) == 0
    text = capsys.readouterr().out
    assert f"steps         {ref['summary_steps']}" in text and "over 2 attempts" in text
