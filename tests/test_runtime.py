"""The runtime: a chosen threading layer, threads sized to the work, compiled calls of bounded
wall time, and stop signals answered within seconds at every phase of a run."""

import ctypes.util
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from test_resume import _compare, _datasets

from packings.config import ConfigError
from packings.dem import runtime
from packings.dem.engine import Interrupted, run_protocol
from packings.dem.prepare import random_placement
from packings.io import read_checkpoint, read_meta

TBB_PRESENT = ctypes.util.find_library("tbb") is not None


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_", "PACKINGS_"))}
    env.update(extra)
    return env


def _scene(tmp_path, count, protocol, name="scene.yaml", **initial):
    scene = {"particles": {"count": count, "seed": 3},
             "initial": {"phi": 0.5, **initial},
             "contact": {"mu": 0.1},
             "protocol": protocol,
             "output": {"series_every": {"steps": 1000}, "frames_every": {"steps": 10000}}}
    path = tmp_path / name
    path.write_text(yaml.safe_dump(scene))
    return path


def _simulate(scene, out, *args, env=None):
    return subprocess.Popen([sys.executable, "-m", "packings.cli", "simulate", str(scene), "-o",
                             str(out), *args], env=env or _env(), stderr=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)


def _wait_for(proc, text, timeout=300.0):
    """Read stderr lines until one contains `text`; returns the lines read."""
    lines = []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            raise AssertionError("process ended before printing " + repr(text) + ":\n"
                                 + "".join(lines))
        lines.append(line)
        if text in line:
            return lines
    raise AssertionError(f"no {text!r} within {timeout} s")


# --- threading layer -----------------------------------------------------------------------

def test_default_run_picks_openmp_and_exits_even_with_tbb_installed(tmp_path):
    """200 particles, 20 000 steps, no NUMBA_* variable: the run finishes and the process exits
    (with a system TBB, Numba's own choice stalled for minutes per call and at exit)."""
    scene = _scene(tmp_path, 200, [{"strain_rate": 1e-4, "until": {"steps": 20000}}])
    proc = _simulate(scene, tmp_path / "run.h5")
    try:
        _wait_for(proc, "done:", timeout=240)
    except AssertionError:
        proc.kill()
        raise
    t_done = time.monotonic()
    try:
        proc.wait(timeout=30)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the process kept running 30 s after 'done:'")
    # exits within seconds of its last line (with TBB it spun for minutes in its finalisation)
    assert time.monotonic() - t_done < 10.0
    assert proc.returncode == 0
    meta = read_meta(tmp_path / "run.h5")
    assert meta["threading_layer"] == "omp"
    assert meta["threads"] == 1  # 200 particles: below the two-thread size


def test_tbb_is_present_where_ci_runs():
    """CI installs libtbb12 so that the test above runs where Numba would have picked TBB."""
    if os.environ.get("CI") != "true":
        pytest.skip("only checked in CI")
    assert TBB_PRESENT


@pytest.mark.parametrize("variable", ["NUMBA_THREADING_LAYER", "PACKINGS_THREADING_LAYER"])
def test_a_layer_that_is_not_allowed_is_refused_by_name(tmp_path, variable):
    scene = _scene(tmp_path, 50, [{"strain_rate": 1e-4, "until": {"steps": 10}}])
    proc = _simulate(scene, tmp_path / "run.h5", env=_env(**{variable: "tbb"}))
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 2
    assert f"{variable}=tbb" in err and "omp, workqueue" in err
    assert "preparing" not in err  # refused before any work
    assert not list(tmp_path.glob("run.h5*"))


def test_every_allowed_layer_gives_the_same_bits(tmp_path):
    scene = _scene(tmp_path, 300, [{"strain_rate": 1e-4, "until": {"steps": 3000}}])
    data = {}
    for layer in runtime.ALLOWED_LAYERS:
        out = tmp_path / f"{layer}.h5"
        # two threads, so that the layer really schedules the work
        proc = _simulate(scene, out, "--threads", "2",
                         env=_env(PACKINGS_THREADING_LAYER=layer))
        _wait_for(proc, "done:", timeout=240)
        t_done = time.monotonic()
        assert proc.wait(timeout=30) == 0
        assert time.monotonic() - t_done < 10.0, f"{layer}: slow exit after 'done:'"
        meta = read_meta(out)
        assert meta["threading_layer"] == layer and meta["threads"] == min(
            2, runtime.available_threads())
        data[layer] = _datasets(out)
    first, *others = data.values()
    for other in others:
        assert set(other) == set(first)
        for name, value in first.items():
            assert np.array_equal(other[name], value), name


# --- threads and calls -----------------------------------------------------------------------

def test_threads_are_sized_to_the_work():
    avail = runtime.available_threads()
    assert runtime.choose_threads(runtime.TWO_THREADS_MIN_PARTICLES - 1) == 1
    assert runtime.choose_threads(runtime.TWO_THREADS_MIN_PARTICLES) == avail
    assert runtime.choose_threads(10, requested=2) == min(2, avail)  # asked for: kept
    assert runtime.choose_threads(10**6, requested=10**4) == avail  # capped
    with pytest.raises(ConfigError, match="threads = 0"):
        runtime.choose_threads(100, requested=0)
    runtime.limit_threads(1)
    try:
        assert runtime.choose_threads(10**6) == 1
    finally:
        runtime.limit_threads(None)
    assert runtime.choose_threads(10**6) == avail


def test_calls_are_planned_from_the_measured_step_cost():
    planner = runtime.CallPlanner(10**6, wall_s=0.5)
    first = planner.steps()
    assert first == 1  # a million particles at the assumed 1 us: one step
    planner.record(1, 0.15)  # measured: 0.15 s per step; the estimate falls 4x at most a call
    assert planner.steps() == 2
    planner.record(2, 0.30)
    assert planner.steps() == 3
    planner = runtime.CallPlanner(200, wall_s=0.5)
    start = planner.steps()
    planner.record(start, start * 1e-6)  # 200x faster than assumed: grows at most 4x a call
    assert planner.steps() == 4 * start
    for _ in range(20):
        planner.record(planner.steps(), planner.steps() * 1e-6)
    assert planner.steps() == int(0.5 / 1e-6)
    planner.record(10, 10.0)  # the machine got busy: shrinks at once
    assert planner.steps() == 1
    assert runtime.CallPlanner(1, wall_s=1e9).steps() == runtime.MAX_STEPS_PER_CALL


def test_random_placement_does_not_depend_on_its_batches(monkeypatch):
    ref = random_placement(2000, 0.5, 1.5, 0.3, 4)
    import packings.dem.prepare as prepare

    monkeypatch.setattr(prepare, "RSA_BATCH", 37)
    monkeypatch.setattr(prepare, "RSA_POOL", 3 * 11)
    got = random_placement(2000, 0.5, 1.5, 0.3, 4)
    assert np.array_equal(got.x, ref.x) and np.array_equal(got.d, ref.d)
    asked = []
    with pytest.raises(Interrupted, match="random placement"):
        random_placement(2000, 0.5, 1.5, 0.3, 4, should_stop=lambda: asked.append(1) or
                         len(asked) > 3)


# --- signals -----------------------------------------------------------------------------------

def test_sigterm_mid_run_at_4000_particles_checkpoints_and_exits_75_within_10_s(tmp_path):
    """SLURM sends SIGTERM 30 s before its kill: the run saves its state and ends in time."""
    scene = _scene(tmp_path, 4000, [{"strain_rate": 1e-5, "until": {"steps": 10**8}}])
    out = tmp_path / "run.h5"
    proc = _simulate(scene, out)
    _wait_for(proc, "effects:")
    time.sleep(25)
    assert proc.poll() is None
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    latency = time.monotonic() - t0
    assert proc.returncode == 75, err
    assert latency < 10.0, f"exited {latency:.1f} s after SIGTERM"
    ckpt = tmp_path / "run.h5.ckpt"
    state, position, _, _ = read_checkpoint(ckpt)
    assert state["x"].shape == (4000, 3) and state["step"] > 0
    assert not position.get("preparation")
    assert (tmp_path / "run.h5.part").exists() and not out.exists()


PREP_SCENE = [{"strain_rate": 1e-4, "until": {"steps": 400}}]


@pytest.fixture(scope="module")
def prepared_reference(tmp_path_factory):
    from packings.dem.run import simulate

    d = tmp_path_factory.mktemp("prep_ref")
    scene = _scene(d, 200, PREP_SCENE, strain_rate=3e-5)
    simulate(scene, d / "ref.h5", progress=False)
    return _datasets(d / "ref.h5")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_the_preparation_checkpoints_it_and_the_rerun_is_bit_for_bit(
        tmp_path, prepared_reference, sig):
    scene = _scene(tmp_path, 200, PREP_SCENE, strain_rate=3e-5)
    out = tmp_path / "run.h5"
    proc = _simulate(scene, out)
    _wait_for(proc, "frictionless compression")
    time.sleep(1.5)
    assert proc.poll() is None, "the preparation ended before the signal"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 75, err
    _, position, _, _ = read_checkpoint(tmp_path / "run.h5.ckpt")
    assert position["preparation"] == 1
    proc = _simulate(scene, out)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    assert "resuming the preparation" in err
    assert not (tmp_path / "run.h5.ckpt").exists()
    _compare(prepared_reference, out)


def test_a_signal_before_there_is_a_state_exits_75_at_once(tmp_path):
    """During the random placement there is nothing to save: the run ends without a checkpoint
    (a rerun starts again), between two compiled placement calls."""
    scene = _scene(tmp_path, 300_000, PREP_SCENE)
    proc = _simulate(scene, tmp_path / "run.h5")
    _wait_for(proc, "random placement")
    time.sleep(0.5)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 75, err
    assert time.monotonic() - t0 < 10.0
    assert "random placement" in err.splitlines()[-1]
    assert not (tmp_path / "run.h5.ckpt").exists()


def test_the_watchdog_ends_a_process_whose_main_thread_does_not_answer(tmp_path):
    """A stop request that the main thread cannot answer (held in a long call) still ends the
    process, with 75, `grace_s` after the signal."""
    script = tmp_path / "stuck.py"
    script.write_text(
        "import sys, time\n"
        "from packings.dem.run import StopSignals\n"
        "with StopSignals(grace_s=1.0) as stop:\n"
        "    stop.armed = True\n"
        "    print('ready', flush=True)\n"
        "    time.sleep(60)\n"
        "sys.exit(0)\n")
    proc = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env())
    assert proc.stdout.readline().strip() == "ready"
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 75
    assert 0.9 < time.monotonic() - t0 < 10.0
    assert "without a new checkpoint" in err


class _Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_the_governor_drops_to_one_thread_on_a_busy_machine_and_comes_back():
    runtime._last_choice.clear()
    clock = _Clock()
    gov = runtime.ThreadGovernor(2, 10_000, clock=clock)
    assert gov.threads() == 2
    gov.record(2, 100, 1.0)  # busy machine: two threads cost 10 ms a step
    clock.t = 1.0
    assert gov.threads() == 1  # a probe with one thread is due
    gov.record(1, 100, 0.4)  # 4 ms a step
    assert gov.threads() == 1 and gov.switches == 1
    clock.t += runtime.PROBE_EVERY_S[0]
    assert gov.threads() == 2  # probing the other choice again
    gov.record(2, 100, 0.6)  # still busy: 6 ms, not taken
    assert gov.threads() == 1 and gov.interval == 2 * runtime.PROBE_EVERY_S[0]
    clock.t += gov.interval
    assert gov.threads() == 2
    gov.record(2, 100, 0.25)  # the other process ended: 2.5 ms
    assert gov.threads() == 2 and gov.switches == 2
    # a count that was asked for is never changed
    fixed = runtime.ThreadGovernor(2, 10_000, adapt=False, clock=clock)
    fixed.record(2, 100, 10.0)
    clock.t += 1000
    assert fixed.threads() == 2
    runtime._last_choice.clear()


def test_switching_threads_between_calls_keeps_the_bits():
    """What the governor does (one thread, then two, then one...) gives the bits of one
    thread throughout."""
    import numba
    from dem_helpers import copy_state, scene
    from test_dem_engine import _same_bits

    from packings.dem.engine import Simulation

    dense = random_placement(300, 0.5, 1.5, 0.3, 8)
    run_protocol(Simulation(scene(), dense, threads=1),
                 [{"strain_rate": 1e-2, "until": {"phi": 0.64}}], {}, None)
    sc = scene(contact={"mu": 0.3}, background={"gamma_b": 0.0025, "gamma_br": 0.0005})
    a = Simulation(sc, copy_state(dense), threads=1)
    b = Simulation(sc, copy_state(dense), threads=1)
    for k in range(12):
        numba.set_num_threads(1)
        a.advance(250, 1e-4)
        numba.set_num_threads(min(2, numba.config.NUMBA_NUM_THREADS) if k % 2 else 1)
        b.advance(250, 1e-4)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert a.rebuilds > 0
    _same_bits(a, b)


def test_iter_frames_reads_each_frame_as_read_frame_does(tmp_path):
    from packings.dem.run import simulate
    from packings.io import iter_contact_frames, iter_frames, n_frames, read_frame

    scene = _scene(tmp_path, 60, [{"strain_rate": 1e-4, "until": {"steps": 30000}}])
    simulate(scene, tmp_path / "run.h5", progress=False)
    run = tmp_path / "run.h5"
    count = n_frames(run)
    assert count >= 3
    for picks in (None, [2, 0, -1]):
        got = list(iter_frames(run, picks))
        want = [read_frame(run, k) for k in (range(count) if picks is None else picks)]
        assert len(got) == len(want)
        for a, b in zip(got, want, strict=True):
            assert a["index"] == b["index"] and a["step"] == b["step"]
            assert np.array_equal(a["x"], b["x"]) and a["contacts"].equals(b["contacts"])
    with pytest.raises(IndexError, match="out of range"):
        list(iter_frames(run, [count]))
    lean = list(iter_contact_frames(run))  # what the force networks need, the same values
    assert len(lean) == count and len(lean[-1]["contacts"]["i"]) > 0
    for a, b in zip(lean, iter_frames(run), strict=True):
        assert (a["index"], a["step"], a["phi"], a["n_particles"]) == (
            b["index"], b["step"], b["phi"], b["x"].shape[0])
        assert len(a["contacts"]["i"]) == len(b["contacts"])
        for col in ("i", "j", "fn", "ft"):
            assert np.array_equal(a["contacts"][col], b["contacts"][col].to_numpy())


def test_stop_signals_leave_no_file_descriptor_or_handler_behind():
    import threading

    from packings.dem.run import StopSignals

    before = signal.getsignal(signal.SIGTERM)
    fds = len(os.listdir("/proc/self/fd")) if os.path.isdir("/proc/self/fd") else None
    for _ in range(20):
        with StopSignals():
            pass
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(
            t.name == "packings-stop-watchdog" for t in threading.enumerate()):
        time.sleep(0.01)
    assert not any(t.name == "packings-stop-watchdog" for t in threading.enumerate())
    assert signal.getsignal(signal.SIGTERM) is before
    if fds is not None:
        assert len(os.listdir("/proc/self/fd")) == fds
