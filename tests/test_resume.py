"""Checkpoints: a killed or terminated run, rerun, gives the uninterrupted run's data bit for bit."""

import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
import yaml

from packings.dem.run import simulate

SCENE = {
    "particles": {"count": 200, "seed": 5},
    "initial": {"phi": 0.6, "strain_rate": 5e-3},
    "contact": {"mu": 0.3},
    "protocol": [{"strain_rate": 1e-4, "until": {"strain": 0.05}},
                 {"strain_rate": 0.0, "until": {"steps": 20000}}],
    "output": {"series_every": {"steps": 50}, "frames_every": {"steps": 500},
               "checkpoint_every_s": 0.3},
}


def _datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f.visititems(visit)
    return out


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    d = tmp_path_factory.mktemp("ref")
    (d / "scene.yaml").write_text(yaml.safe_dump(SCENE))
    simulate(d / "scene.yaml", d / "ref.h5", progress=False)
    return _datasets(d / "ref.h5")


def _start(tmp_path):
    (tmp_path / "scene.yaml").write_text(yaml.safe_dump(SCENE))
    out = tmp_path / "run.h5"
    proc = subprocess.Popen([sys.executable, "-m", "packings.cli", "simulate",
                             str(tmp_path / "scene.yaml"), "-o", str(out), "-q"],
                            stderr=subprocess.PIPE, text=True)
    ckpt = tmp_path / "run.h5.ckpt"
    deadline = time.time() + 120
    while time.time() < deadline and not ckpt.exists() and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(0.2)  # let it run on past the checkpoint, so that work is redone on resume
    return proc, out, ckpt


def _compare(reference, path):
    got = _datasets(path)
    assert set(got) == set(reference)
    for name, ref in reference.items():
        assert np.array_equal(got[name], ref), name


@pytest.mark.parametrize("how", ["SIGKILL", "SIGTERM"])
def test_interrupted_run_resumes_bit_for_bit(tmp_path, reference, how):
    proc, out, ckpt = _start(tmp_path)
    if proc.poll() is not None:
        pytest.skip("the run finished before it could be interrupted")
    os.kill(proc.pid, getattr(signal, how))
    _, err = proc.communicate(timeout=60)
    if how == "SIGTERM":
        assert proc.returncode == 75 and "interrupted" in err and err.count("\n") == 1
    assert ckpt.exists() and not out.exists()
    summary = simulate(tmp_path / "scene.yaml", out, progress=False)
    assert summary["steps"] > 0
    assert out.exists() and not ckpt.exists()
    assert not (tmp_path / "run.h5.part").exists()
    _compare(reference, out)


def _workflow_copies(tmp_path, names, **preset_changes):
    """Copies of the repository's tracked files with a small one-rule preset, one per name."""
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    files = subprocess.run(["git", "ls-files"], cwd=root, capture_output=True, text=True,
                           check=True).stdout.split()
    preset = {"preset": "resume", "particles": {"count": 150}, "mu": [0.1],
              "checkpoint_every_s": 0.3, "preparation": {"strain_rate": 1e-2},
              "loading": {"strain_rate": 1e-4, "phi_max": 0.72,
                          "series_every_strain": 1e-4, "frames_every_strain": 5e-3}}
    preset.update(preset_changes)
    copies = {}
    for name in names:
        d = tmp_path / name
        for f in files:
            if (root / f).is_file():
                (d / f).parent.mkdir(parents=True, exist_ok=True)
                (d / f).write_bytes((root / f).read_bytes())
        (d / "resume.yaml").write_text(yaml.safe_dump(preset))
        copies[name] = d
    return copies


SNAKEMAKE_TARGET = "results/resume/seed2024/sim/load_mu0.1.h5"
SNAKEMAKE_CMD = ["snakemake", "--cores", "1", SNAKEMAKE_TARGET, "--configfile", "resume.yaml"]


def _start_rule(d):
    """Start Snakemake on the rule; returns the process once the rule has checkpointed."""
    proc = subprocess.Popen(SNAKEMAKE_CMD, cwd=d, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    ckpt = d / (SNAKEMAKE_TARGET + ".ckpt")
    deadline = time.time() + 180
    while time.time() < deadline and not ckpt.exists() and proc.poll() is None:
        time.sleep(0.05)
    if proc.poll() is not None:
        pytest.skip("the rule finished before it could be stopped")
    time.sleep(0.2)
    return proc, ckpt


@pytest.mark.skipif(__import__("shutil").which("snakemake") is None, reason="snakemake not on PATH")
def test_killed_snakemake_rule_resumes_bit_for_bit(tmp_path):
    """kill -9 a Snakemake DEM rule mid-way, rerun Snakemake: same bits as an uninterrupted run."""
    copies = _workflow_copies(tmp_path, ("ref", "killed"))
    subprocess.run(SNAKEMAKE_CMD, cwd=copies["ref"], check=True, capture_output=True)
    d = copies["killed"]
    proc, ckpt = _start_rule(d)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()
    assert not (d / SNAKEMAKE_TARGET).exists() and ckpt.exists()
    # a killed Snakemake leaves its lock behind: unlock, then the same command again
    subprocess.run([*SNAKEMAKE_CMD, "--unlock"], cwd=d, check=True, capture_output=True)
    subprocess.run(SNAKEMAKE_CMD, cwd=d, check=True, capture_output=True)
    _compare(_datasets(copies["ref"] / SNAKEMAKE_TARGET), d / SNAKEMAKE_TARGET)


@pytest.mark.skipif(__import__("shutil").which("snakemake") is None, reason="snakemake not on PATH")
def test_a_terminated_snakemake_job_exits_75_with_its_reason_in_the_log(tmp_path):
    """SIGTERM to a DEM job under Snakemake (as SLURM sends it): the job exits 75 and says why
    in the rule's log; the same command then finishes the run."""
    from pathlib import Path

    from packings.lock import lock_path

    d = _workflow_copies(tmp_path, ("terminated",))["terminated"]
    proc, ckpt = _start_rule(d)
    holder = lock_path(d / SNAKEMAKE_TARGET).read_text()  # "pid N on HOST, since ..."
    os.kill(int(holder.split()[1]), signal.SIGTERM)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode != 0
    assert "exit status 75" in out, out[-3000:]
    log = Path(d / "results/resume/seed2024/logs/load_mu0.1.log").read_text().strip().splitlines()
    assert log[-1].startswith("packings simulate: interrupted: stopped at step"), log[-5:]
    assert ckpt.exists() and (d / (SNAKEMAKE_TARGET + ".part")).exists()
    subprocess.run(SNAKEMAKE_CMD, cwd=d, check=True, capture_output=True)
    assert (d / SNAKEMAKE_TARGET).exists() and not ckpt.exists()


@pytest.mark.skipif(__import__("shutil").which("snakemake") is None, reason="snakemake not on PATH")
def test_a_rule_longer_than_the_job_limit_runs_as_jobs_in_turn(tmp_path):
    """--config max_job_minutes=0.1 (6 s): the loading rule (~15 s of DEM) stops in time at each
    job's budget (exit 75) and the rule's retries continue it from its checkpoints: the run file
    is bit for bit that of one uninterrupted job."""
    loading = {"strain_rate": 3e-5, "phi_max": 0.70, "series_every_strain": 5e-4,
               "frames_every_strain": 2e-2}
    copies = _workflow_copies(tmp_path, ("one", "limited"), particles={"count": 250},
                              loading=loading, checkpoint_every_s=300)
    subprocess.run(SNAKEMAKE_CMD, cwd=copies["one"], check=True, capture_output=True)
    proc = subprocess.run([*SNAKEMAKE_CMD, "--config", "max_job_minutes=0.1"],
                          cwd=copies["limited"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "exit status 75" in proc.stdout + proc.stderr
    limited = copies["limited"] / SNAKEMAKE_TARGET
    with h5py.File(limited, "r") as f:
        assert int(f.attrs["summary_attempts"]) >= 3
    _compare(_datasets(copies["one"] / SNAKEMAKE_TARGET), limited)
