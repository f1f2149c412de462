"""What a user meets around a run: progress output, refusals before any work, nothing silently
overwritten or left behind, error messages that say what to change."""

import io
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml

from packings.cli import main
from packings.config import ConfigError
from packings.dem import protocol as protocol_module
from packings.dem.protocol import Progress
from packings.dem.run import simulate

SCENES = Path(__file__).parent / "scenes"
STAMP = r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d"


def _cli(*args):
    proc = subprocess.run([sys.executable, "-m", "packings.cli", *map(str, args)],
                          capture_output=True, text=True)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture()
def pair(tmp_path):
    shutil.copy(SCENES / "pair.yaml", tmp_path / "pair.yaml")
    shutil.copy(SCENES / "pair.csv", tmp_path / "pair.csv")
    return tmp_path


def _random_scene(tmp_path, protocol, count=60, every_s=0.001):
    raw = yaml.safe_load((SCENES / "random_start.yaml").read_text())
    raw["particles"]["count"] = count
    raw["initial"] = {"phi": 0.45, "strain_rate": 5e-3}
    raw["protocol"] = protocol
    raw["output"] = {"progress_every_s": every_s}
    path = tmp_path / "random.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


# ---- progress ------------------------------------------------------------------------------

def test_progress_lines_name_each_stage_with_timestamps_and_no_doubles(tmp_path):
    scene = _random_scene(tmp_path, [{"strain_rate": 5e-3, "until": {"phi": 0.5}},
                                     {"strain_rate": 0.0, "until": {"steps": 300}}])
    log = io.StringIO()  # not a terminal: plain lines
    simulate(scene, None, log=log)
    lines = [ln for ln in log.getvalue().splitlines() if re.match(STAMP, ln)]
    names = {re.match(STAMP + r" (\S+ \d/\d)", ln).group(1) for ln in lines}
    assert names == {"preparation 1/1", "run 1/2", "run 2/2"}
    assert any("(to phi = 0.5 at strain rate 0.005)" in ln and "run 1/2" in ln for ln in lines)
    assert sum("done:" in ln for ln in lines) == 3  # one closing line per stage
    # never the same line twice (the last interval line and the closing line of a stage)
    assert len(lines) == len(set(ln[20:] for ln in lines))
    ends = [ln for ln in lines if "run 2/2" in ln]
    assert "100.0 %" in ends[-1] and "300 steps" in ends[-1]


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_bar_on_a_terminal(tmp_path):
    scene = _random_scene(tmp_path, [{"strain_rate": 5e-3, "until": {"pressure": 1e-4}}])
    term = _Terminal()
    simulate(scene, None, log=term)
    text = term.getvalue()
    assert "\r" in text and "run 1/1" in text and "preparation 1/1" in text
    assert "100.0%|" in text and "to p = 0.0001" in text
    assert not re.search(STAMP, text)  # bars, not lines


def test_eta_follows_the_recent_rate(monkeypatch):
    """A stage that ran fast for 100 s and then slowly: the ETA is the rest at the slow rate,
    not at the average rate since the start."""
    clock = [0.0]
    monkeypatch.setattr(protocol_module.time, "perf_counter", lambda: clock[0])
    state = SimpleNamespace(step=0, n=100, phi=lambda: 0.6)
    sim = SimpleNamespace(state=state, pressure=lambda: (0.0, 0.0))
    out = io.StringIO()
    prog = Progress(every_s=10.0, stream=out, bar=False, window_s=30.0)
    prog.start_stage(sim, 0, 1, {"strain_rate": 0.0, "until": {"steps": 10000}}, 10000)
    for _ in range(10):  # 500 steps per 10 s
        clock[0] += 10.0
        state.step += 500
        prog.update(sim, state.step)
    for _ in range(6):  # then 50 steps per 10 s
        clock[0] += 10.0
        state.step += 50
        prog.update(sim, state.step)
    last = out.getvalue().splitlines()[-1]
    eta = re.search(r"ETA (?:(\d+):)?(\d+):(\d\d)", last)
    seconds = 3600 * int(eta.group(1) or 0) + 60 * int(eta.group(2)) + int(eta.group(3))
    left = 10000 - state.step  # 4700 steps at 5 steps/s
    assert seconds == pytest.approx(left / 5.0, rel=0.05)
    assert "50 particle-steps/s" in last or "500 particle-steps/s" in last


def _eta_seconds(line: str) -> float | None:
    eta = re.search(r"ETA (?:(\d+):)?(\d+):(\d\d)", line)
    if eta is None:
        return None
    return 3600 * int(eta.group(1) or 0) + 60 * int(eta.group(2)) + int(eta.group(3))


def test_the_closing_line_times_the_whole_stage(monkeypatch):
    """A stage that ran fast for 100 s and then slowly for 60 s: its closing line gives 2:40
    and the stage's mean speed, not those of the last window."""
    clock = [0.0]
    monkeypatch.setattr(protocol_module.time, "perf_counter", lambda: clock[0])
    state = SimpleNamespace(step=0, n=100, phi=lambda: 0.6, strain=0.0)
    sim = SimpleNamespace(state=state, pressure=lambda: (0.0, 0.0))
    out = io.StringIO()
    prog = Progress(every_s=10.0, stream=out, bar=False, window_s=30.0)
    prog.start_stage(sim, 0, 1, {"strain_rate": 0.0, "until": {"steps": 53000}}, 53000)
    for seconds, steps in ((100, 500), (60, 50)):
        for _ in range(seconds // 10):
            clock[0] += 10.0
            state.step += steps * 10
            prog.update(sim, state.step)
    assert state.step == 53000
    prog.end_stage(sim, state.step)
    last = out.getvalue().splitlines()[-1]
    assert "done: 53000 steps in 2:40" in last
    assert f"{53000 * 100 / 160:.3g} particle-steps/s" in last


def test_the_eta_of_a_pressure_stop_follows_the_runs_own_p_of_phi(monkeypatch):
    """A gas compressed to jamming and on to its target pressure, its steps 2.5 times dearer
    once jammed: every ETA is within a factor 2.5 of the true rest (the stage lasts ~2.3 min),
    and within 30 % once the window (30 s) has passed jamming."""
    clock = [0.0]
    monkeypatch.setattr(protocol_module.time, "perf_counter", lambda: clock[0])
    phi0, phi_j, target = 0.5, 0.64, 0.022
    per_step = 1e-6  # strain per step

    def phi(strain):
        return phi0 * math.exp(3.0 * strain)

    def pressure(strain):
        f = phi(strain)
        return 1e-9 * math.exp(20 * (f - phi0)) + (0.5 * (f - phi_j) if f > phi_j else 0.0)

    state = SimpleNamespace(step=0, n=1000, strain=0.0)
    state.phi = lambda: phi(state.strain)
    sim = SimpleNamespace(state=state, pressure=lambda: (pressure(state.strain), 0.0))
    out = io.StringIO()
    prog = Progress(every_s=1.0, stream=out, bar=False, window_s=30.0)
    prog.start_stage(sim, 0, 1, {"strain_rate": 1e-5, "until": {"pressure": target}}, None)
    trace, jammed_at = [], None
    while pressure(state.strain) < target:
        steps_per_s = 1000 if phi(state.strain) < phi_j else 400
        clock[0] += 1.0
        state.step += steps_per_s
        state.strain += steps_per_s * per_step
        prog.update(sim, state.step)
        if jammed_at is None and phi(state.strain) > phi_j:
            jammed_at = clock[0]
        trace.append((clock[0], phi(state.strain)))
    end = clock[0]
    lines = [ln for ln in out.getvalue().splitlines() if "ETA" in ln]
    assert len(lines) == len(trace) and end > 120
    for line, (now, _) in zip(lines, trace, strict=True):
        eta, rest = _eta_seconds(line), end - now
        assert eta is not None, line
        if rest > 5:
            assert rest / 2.5 <= eta <= 2.5 * rest, (line, rest)
        if now > jammed_at + 30.0 and rest > 5:  # the window holds jammed samples only
            assert abs(eta - rest) <= 0.3 * rest, (line, rest)


# ---- nothing silently overwritten, nothing left behind ---------------------------------------

def test_a_finished_run_is_not_overwritten_without_force(pair):
    out = pair / "run.h5"
    assert main(["simulate", str(pair / "pair.yaml"), "-o", str(out), "-q"]) == 0
    before = out.read_bytes()
    rc, _, err = _cli("simulate", pair / "pair.yaml", "-o", out, "-q")
    assert rc == 2 and "already holds a finished run of this scene" in err and "--force" in err
    raw = yaml.safe_load((pair / "pair.yaml").read_text())
    raw["contact"]["mu"] = 0.2
    (pair / "other.yaml").write_text(yaml.safe_dump(raw))
    rc, _, err = _cli("simulate", pair / "other.yaml", "-o", out, "-q")
    assert rc == 2 and "another scene" in err and "contact" in err and err.count("\n") == 1
    assert out.read_bytes() == before
    assert main(["simulate", str(pair / "other.yaml"), "-o", str(out), "-q", "--force"]) == 0
    from packings.io import read_meta

    assert yaml.safe_load(read_meta(out)["scene"])["contact"]["mu"] == 0.2


def test_a_checkpoint_of_another_scene_is_refused(pair):
    from packings.dem.engine import Simulation
    from packings.dem.run import _read_resume, initial_state
    from packings.dem.scene import load_scene
    from packings.io import write_checkpoint

    scene = load_scene(pair / "pair.yaml")
    sim = Simulation(scene, initial_state(scene))
    ckpt = pair / "run.h5.ckpt"
    write_checkpoint(ckpt, sim.frame(-1, "checkpoint"), sim.state.d,
                     {"stage": 0, "done": 0, "n_steps": 0, "preparation": 1}, {},
                     "digest-of-another-scene")
    with pytest.raises(ConfigError, match="another scene.*--force"):
        _read_resume(ckpt, pair / "run.h5.part", "this-scene", None)
    assert _read_resume(ckpt, pair / "run.h5.part", "this-scene", None, force=True) is None


def _overlapping_csv(path: Path) -> None:
    path.write_text("x,y,z,d\n5.0,5.0,5.0,1.0\n5.3,5.0,5.0,1.0\n")


@pytest.mark.parametrize("case", ["overlap", "directory", "count", "unreachable", "missing"])
def test_checks_come_before_the_output_is_opened(pair, case):
    raw = yaml.safe_load((pair / "pair.yaml").read_text())
    out = pair / "run.h5"
    expect = {"overlap": "overlap of particles 0 and 1", "directory": "is a folder",
              "count": "'particles.count' = 500 but initial.file 'pair.csv' has 2 particles",
              "unreachable": "protocol.1: 'until: phi = 0.0001' cannot be reached",
              "missing": "key 'initial.file': no such file 'absent.csv'"}[case]
    if case == "overlap":
        _overlapping_csv(pair / "overlap.csv")
        raw["initial"] = {"file": "overlap.csv"}
    elif case == "directory":
        out = pair / "results"
        out.mkdir()
    elif case == "count":
        raw["particles"] = {"count": 500}
    elif case == "unreachable":  # phi ~ 1.4e-4 after the fixed strain: 1e-4 lies behind
        raw["protocol"] = [{"strain_rate": 1e-3, "until": {"strain": 0.01}},
                           {"strain_rate": 1e-3, "until": {"phi": 1.0e-4}}]
    elif case == "missing":
        raw["initial"] = {"file": "absent.csv"}
    (pair / "case.yaml").write_text(yaml.safe_dump(raw))
    rc, _, err = _cli("simulate", pair / "case.yaml", "-o", out, "-q")
    assert rc == 2 and expect in err and err.count("\n") == 1, err
    assert not (pair / "run.h5.part").exists() and not (pair / "run.h5").exists()
    assert not (pair / "results.part").exists()


def test_a_failed_run_leaves_no_partial_file(pair, monkeypatch):
    from packings import io as run_io

    calls = []

    def fail_late(self, fr):
        calls.append(1)
        if len(calls) > 3:
            raise ValueError("a bug in writing a frame")
        return original(self, fr)

    original = run_io.HDF5Sink.frame
    monkeypatch.setattr(run_io.HDF5Sink, "frame", fail_late)
    out = pair / "run.h5"
    assert main(["simulate", str(pair / "pair.yaml"), "-o", str(out), "-q"]) == 2
    assert len(calls) > 3  # it failed with the partial file open
    assert not out.exists() and not (pair / "run.h5.part").exists()


# ---- messages --------------------------------------------------------------------------------

@pytest.mark.parametrize("text, fragment", [
    ("protocol:\n  - {strain_rate: 0.0, until: {steps: 5}\n", "line 4, column 5"),  # unclosed {
    ("protocol: [\n  {strain_rate: 1e-5, until: {steps: 5}}]\n",
     "'protocol.0.strain_rate' has value '1e-5', which YAML reads as text"),
    ("protocol:\n  - {strain_rate: 0.0, until: {steps: 50, phi: 0.7}}\n",
     "'protocol.0.until' takes exactly one of duration, phi, pressure, steps, strain "
     "(got steps, phi)"),
])
def test_scene_errors_say_where_and_what_to_write(pair, text, fragment):
    body = "box: {length: 20.0}\ninitial: {file: pair.csv}\n" + text
    (pair / "bad.yaml").write_text(body)
    rc, _, err = _cli("simulate", pair / "bad.yaml", "-o", pair / "x.h5", "-q")
    assert rc == 2 and fragment in err and err.count("\n") == 1, err
    if "1e-5" in text:
        assert "write 1.0e-5" in err


def test_yaml_error_names_line_and_column(pair):
    (pair / "bad.yaml").write_text("box: {length: 20.0}\ninitial: {file: pair.csv\nprotocol: []\n")
    with pytest.raises(ConfigError) as e:
        from packings.dem.scene import load_scene

        load_scene(pair / "bad.yaml")
    assert re.search(r"bad\.yaml:\d+:\d+: not valid YAML", str(e.value))


def test_a_closed_pipe_is_quiet(pair):
    out = pair / "run.h5"
    assert main(["simulate", str(pair / "pair.yaml"), "-o", str(out), "-q"]) == 0
    cmd = f"{sys.executable} -m packings.cli inspect {out} | head -1"
    proc = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], capture_output=True, text=True)
    assert proc.stdout.startswith("run file") and proc.stdout.count("\n") == 1
    assert proc.stderr == "" and proc.returncode == 0


def test_no_subcommand_prints_help_and_fails():
    rc, out, err = _cli()
    assert rc == 2 and "usage: packings" in err and "simulate" in err and out == ""
    rc, _, err = _cli("simulate", "x.yaml", "-o", "x.h5", "--threads", "0")
    assert rc == 2 and "must be >= 1" in err


def test_a_rule_log_records_the_process_cpu_over_its_whole_life(tmp_path):
    """The usage line (workflow wrappers) counts the CPU Snakemake's sampling misses: a busy
    process shows a load near 100 %, and the line reads back."""
    import time

    from packings.workflow.usage import read_usage, usage, usage_line

    before = usage()
    t0 = time.process_time()
    while time.process_time() - t0 < 0.3:
        pass
    after = usage()
    assert after["cpu_s"] - before["cpu_s"] >= 0.25
    log = tmp_path / "rule.log"
    log.write_text("topology: frame 1/1\n" + usage_line() + "\n")
    got = read_usage(log)
    assert got is not None and got["cpu_s"] >= 0.25 and got["wall_s"] >= got["cpu_s"] * 0.5
    assert read_usage(tmp_path / "missing.log") is None
