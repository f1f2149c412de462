"""Run a scene end to end: initial state, protocol, output file. The one place where the DEM
meets I/O (reading initial files, writing the run file)."""

from __future__ import annotations

import hashlib
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import yaml

from packings.config import ConfigError
from packings.dem import effects as fx
from packings.dem.engine import (
    SERIES_COLUMNS,
    Interrupted,
    MemorySink,
    NumericalError,
    Progress,
    Simulation,
    State,
    check_protocol,
    run_protocol,
)
from packings.dem.kernels import describe
from packings.dem.prepare import (
    overlap_free_placement,
    preparation_options,
    random_placement,
    state_from_csv,
)
from packings.dem.protocol import UnreachableStop, check_stops
from packings.dem.runtime import active_layer, check_memory, check_threading_layer
from packings.dem.scene import Scene, load_scene
from packings.dem.state import state_from_checkpoint, state_from_frame
from packings.lock import OutputLock

# steps between the checks of a relaxed start's stop (E_k/E_p, E_k per particle or its duration):
# 0.4 of the shortest contact duration at the default time step
RELAX_CHECK_STEPS = 20


def prepare_random(scene: Scene, threads: int | None = None, log=None, stop=None,
                   checkpoint=None, resume: tuple | None = None,
                   record: dict | None = None) -> State:
    """The frictionless packing at initial.phi that a run starts from (see the `initial` block
    of the scene schema): placed (initial.placement: random placement at phi_start and
    compression, or overlap-free placement directly at phi), held for initial.relax, then given
    the kinetic state initial.kinetic (as compressed, quenched to rest, or relaxed at fixed
    volume until initial.relax_until).

    `stop()` is asked between compiled calls of the placement; `checkpoint(position)` (see
    `run_protocol`) saves the compression and relaxation and may stop them; `resume` = (state,
    position) continues from such a checkpoint. `record`, a dict, receives what was done (the
    run file's `preparation` attribute)."""
    init = scene.raw["initial"]
    opts = preparation_options(init)
    rec = {"placement": opts["placement"], "kinetic": opts["kinetic"]}
    if resume is None:
        state, position = _place(scene, opts, stop, log, rec), None
    else:
        state, position = resume
        rec["resumed"] = True  # what the placement reported is not in the checkpoint
    frictionless = fx.choose_effects({**scene.contact, "mu": 0.0}, scene.background)
    sim = Simulation(scene, state, threads=threads, effects=frictionless)
    if checkpoint is not None:
        checkpoint.sim = sim
    protocol = []
    if opts["placement"] == "compress":
        protocol.append({"strain_rate": float(init["strain_rate"]),
                         "until": {"phi": float(init["phi"])}})
        if log is not None:
            print(f"preparing: frictionless compression to phi = {float(init['phi'])}",
                  file=log, flush=True)
    if float(init.get("relax", 0.0)) > 0:
        protocol.append({"strain_rate": 0.0, "until": {"duration": float(init["relax"])}})
    summary = run_protocol(sim, protocol, {}, None, Progress(enabled=log is not None,
                                                             stream=log, label="preparation"),
                           resume=position, checkpoint=checkpoint)
    if log is not None:
        print(f"prepared phi = {state.phi():.5f} in {summary['steps']} steps", file=log)
    stages = len(protocol)
    if opts["kinetic"] == "relaxed":
        rec["relax"] = _relax(sim, opts, stages, position, checkpoint, log)
        stages += 1
    elif opts["kinetic"] == "quenched":
        state.v[:] = 0.0
        if state.w is not None:
            state.w[:] = 0.0
    rec.update(_start_record(sim))
    if checkpoint is not None:  # the prepared packing is kept until the run's own checkpoint
        checkpoint.save({"stage": stages, "done": 0, "n_steps": 0})
    if record is not None:
        record.update(rec)
    # the frictional stages start from this configuration with fresh forces and springs
    return state.configuration(copy=False)


def _place(scene: Scene, opts: dict, stop, log, rec: dict) -> State:
    """The particles of a random start, before compression or relaxation."""
    init = scene.raw["initial"]
    part = scene.raw["particles"]
    count, seed = int(part["count"]), int(part["seed"])
    d_min, d_max = float(part["diameter_min"]), float(part["diameter_max"])
    if opts["placement"] == "compress":
        if log is not None:
            print(f"preparing: random placement of {count} particles at phi = "
                  f"{float(init['phi_start'])}", file=log, flush=True)
        return random_placement(count, d_min, d_max, float(init["phi_start"]), seed,
                                should_stop=stop)
    if log is not None:
        print(f"preparing: overlap-free random placement of {count} particles at phi = "
              f"{float(init['phi'])}", file=log, flush=True)
    state, info = overlap_free_placement(count, d_min, d_max, float(init["phi"]), seed,
                                         tolerance=opts["overlap_tolerance"], should_stop=stop)
    rec.update({"overlap_tolerance": opts["overlap_tolerance"],
                "placement_iterations": info["iterations"],
                "placement_max_overlap": info["max_overlap"]})
    return state


def _kinetic_energy(sim: Simulation) -> float:
    """Translational plus rotational kinetic energy (as the series' ek + er)."""
    st = sim.state
    ek = 0.5 * float(np.sum(sim.mass * np.einsum("ij,ij->i", st.v, st.v)))
    if sim.rotation:
        ek += 0.5 * float(np.sum(sim.inertia * np.einsum("ij,ij->i", sim.w, sim.w)))
    return ek


def _ratio(ek: float, ep: float) -> float:
    """E_k/E_p; with E_p = 0 (a gas between collisions) 0 when E_k = 0 too, else inf."""
    if ep > 0.0:
        return ek / ep
    return 0.0 if ek == 0.0 else math.inf


def _relax_value(sim: Simulation, kind: str) -> float:
    if kind == "ek":
        return _kinetic_energy(sim) / sim.state.n
    row = sim.observe(0.0, -1)
    return _ratio(row["ek"] + row["er"], row["ep"])


def _finite(value):
    return None if value is None or not math.isfinite(value) else float(value)


def _relax(sim: Simulation, opts: dict, stage: int, position: dict | None, checkpoint,
           log) -> dict:
    """Run at strain rate 0 (frictionless) until initial.relax_until: E_k/E_p <= X, E_k per
    particle <= X (checked every RELAX_CHECK_STEPS steps and before the first), or for a
    duration; at most initial.relax_max_duration. Resumes inside the stage from a checkpoint
    `position` of stage `stage`. Returns what happened: the stop, whether it was reached,
    steps and time, the checked value at the stop and one check earlier."""
    (kind, target), = opts["relax_until"].items()
    longest = target if kind == "duration" else opts["relax_max_duration"]
    limit = max(1, int(round(longest / sim.dt)))
    out = {"until": {kind: target}, "max_duration": longest}
    if position is not None and int(position["stage"]) > stage:
        return {**out, "done_before_the_resume": True}
    done = int(position["done"]) if position is not None and int(position["stage"]) == stage \
        else 0
    if log is not None:
        print(f"preparing: relaxing at fixed volume until {kind} = {target:g} (at most t = "
              f"{longest:g})", file=log, flush=True)
    previous = None
    value = None if kind == "duration" else _relax_value(sim, kind)
    reached = kind != "duration" and value <= target
    while not reached and done < limit:
        chunk = min(RELAX_CHECK_STEPS, limit - done)
        sim.advance(chunk, 0.0)
        done += chunk
        if kind == "duration":
            reached = done >= limit
        else:
            previous, value = value, _relax_value(sim, kind)
            reached = value <= target
        if checkpoint is not None and checkpoint({"stage": stage, "done": done, "n_steps": 0}):
            raise Interrupted(f"stopped at step {sim.state.step} (relaxing the preparation); "
                              "rerun to continue")
    sim.check_finite()
    if log is not None:
        state = "reached" if reached else "not reached (stopped at relax_max_duration)"
        print(f"relaxed for t = {done * sim.dt:.6g} ({done} steps): {kind} = {target:g} "
              f"{state}" + ("" if value is None else f", {kind} = {value:.4g}"), file=log,
              flush=True)
    return {**out, "reached": bool(reached), "steps": done, "time": done * sim.dt,
            "value": _finite(value), "previous_value": _finite(previous)}


def _start_record(sim: Simulation) -> dict:
    """Energies and overlaps of the prepared packing (the start of the frictional loading)."""
    row = sim.observe(0.0, -1)
    ek = row["ek"] + row["er"]
    return {"phi": float(row["phi"]), "ek": float(ek), "ep": float(row["ep"]),
            "ek_ep": _finite(_ratio(ek, row["ep"])), "max_overlap": float(row["max_overlap"]),
            "steps": int(sim.state.step)}


def restart_state(path: str | Path, k: int = -1) -> tuple[State, dict]:
    """(State, effects) to continue from frame k of a run file."""
    from packings.io import read_frame

    fr = read_frame(path, k)
    return state_from_frame(fr), fr["effects"]


def initial_state(scene: Scene, threads: int | None = None, log=None, stop=None,
                  checkpoint=None, resume: tuple | None = None,
                  record: dict | None = None) -> State:
    """The state a run starts from: initial.file, initial.restart or a random start
    (`prepare_random`, which fills `record`)."""
    init = scene.raw["initial"]
    preparation_options(init)  # preparation keys fit the start
    for key in ("file", "restart"):
        if key in init and not scene.resolve_path(init[key]).is_file():
            raise ConfigError(f"key 'initial.{key}': no such file {init[key]!r} (looked for "
                              f"{scene.resolve_path(init[key])})")
    if "file" in init:
        state = state_from_csv(scene.resolve_path(init["file"]), float(scene.raw["box"]["length"]))
        check_memory(state.n, f"initial.file {init['file']!r}")
        count = scene.raw.get("particles", {}).get("count")
        if count is not None and int(count) != state.n:
            raise ConfigError(f"key 'particles.count' = {count} but initial.file "
                              f"{init['file']!r} has {state.n} particles; give the file's count "
                              "or leave particles.count out")
        return state
    if "restart" in init:
        state, stored_effects = restart_state(scene.resolve_path(init["restart"]),
                                              int(init.get("frame", -1)))
        count = scene.raw.get("particles", {}).get("count")
        if count is not None and int(count) != state.n:
            raise ConfigError(f"key 'particles.count' = {count} but initial.restart "
                              f"{init['restart']!r} has {state.n} particles; give the run's "
                              "count or leave particles.count out")
        if dict(stored_effects) != dict(scene.effects):
            # forces were those of another model: let the new kernel recompute them
            state.force = None
            state.torque = None
            state.virial = None
        return state
    return prepare_random(scene, threads=threads, log=log, stop=stop, checkpoint=checkpoint,
                          resume=resume, record=record)


# Seconds a stop request may take before the process ends without a new checkpoint (the last
# one stays): compiled calls last ~runtime.CALL_WALL_S, so this is reached only when the main
# thread is held elsewhere (a cold compilation, a huge frame). SLURM's default grace is 30 s.
STOP_GRACE_S = 8.0
EXIT_INTERRUPTED = 75  # EX_TEMPFAIL: rerun the same command to continue


class StopSignals:
    """SIGTERM and SIGINT for the whole of a run. While `armed` (a state can be checkpointed)
    a signal only sets `requested`, answered by the checkpointer after the current compiled
    call; otherwise it raises Interrupted at once (nothing to save yet). A watchdog thread,
    woken through the signal wakeup fd even while compiled code holds the main thread, ends
    the process with EXIT_INTERRUPTED if it is still alive `grace_s` after the signal."""

    SIGNALS = (signal.SIGTERM, signal.SIGINT)

    def __init__(self, grace_s: float = STOP_GRACE_S, log=None, stop_after_s: float | None = None):
        self.grace_s, self.log = grace_s, log
        self.requested = False
        self.signalled = False  # by a signal, not by the budget
        self.armed = False
        self.previous: dict = {}
        self._wakeup = None
        self._done = threading.Event()
        # a wall-time budget (a job limit): when it is spent, the run stops as on SIGTERM
        self.stop_after_s = stop_after_s

    def _budget_spent(self) -> None:
        if self._done.wait(self.stop_after_s):
            return
        stream = self.log or sys.stderr
        print(f"packings: wall-time budget of {self.stop_after_s:.0f} s spent: checkpointing "
              f"and stopping (exit {EXIT_INTERRUPTED}); rerun to continue", file=stream, flush=True)
        self.requested = True
        if self._done.wait(self.grace_s):
            return
        print(f"packings: still running {self.grace_s:.0f} s after the budget: exiting without "
              "a new checkpoint (the last one is kept)", file=stream, flush=True)
        os._exit(EXIT_INTERRUPTED)

    def __call__(self) -> bool:
        return self.requested

    def _handler(self, signum, frame):
        self.requested = self.signalled = True
        if not self.armed:
            raise Interrupted(f"{signal.Signals(signum).name} before there was a state to "
                              "save; rerun to start again")

    def _watch(self, fd: int) -> None:
        try:
            self._wait_for_signal(fd)
        finally:
            os.close(fd)

    def _wait_for_signal(self, fd: int) -> None:
        while True:
            try:
                data = os.read(fd, 64)
            except OSError:
                return
            if not data:
                return
            if any(b in {int(s) for s in self.SIGNALS} for b in data):
                if self._done.wait(self.grace_s):
                    return
                stream = self.log or sys.stderr
                print(f"packings: still running {self.grace_s:.0f} s after the stop signal: "
                      "exiting without a new checkpoint (the last one is kept)", file=stream,
                      flush=True)
                os._exit(EXIT_INTERRUPTED)

    def __enter__(self):
        if self.stop_after_s is not None:
            threading.Thread(target=self._budget_spent, daemon=True,
                             name="packings-wall-budget").start()
        if threading.current_thread() is not threading.main_thread():
            return self  # signals reach the main thread only
        for sig in self.SIGNALS:
            self.previous[sig] = signal.signal(sig, self._handler)
        r, w = os.pipe()
        os.set_blocking(w, False)
        self._pipe = (r, w)
        self._wakeup = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
        threading.Thread(target=self._watch, args=(r,), daemon=True,
                         name="packings-stop-watchdog").start()
        return self

    def __exit__(self, *exc):
        if self._wakeup is not None:
            signal.set_wakeup_fd(self._wakeup)
        self._done.set()
        if self._wakeup is not None:
            os.close(self._pipe[1])  # the watchdog reads EOF, closes its end and ends
            self._wakeup = None
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        self.previous = {}
        return False


class Checkpointer:
    """Saves the full state every `every_s` seconds of wall time and when a stop is requested
    (SLURM sends SIGTERM before its kill); asks the protocol to stop after a request. Without a
    sink it checkpoints the preparation (position marked `preparation`)."""

    def __init__(self, sim: Simulation | None, sink, path: Path, every_s: float, digest: str,
                 stop: StopSignals, log=None, totals: dict | None = None):
        self.sim, self.sink, self.path = sim, sink, path
        self.every_s, self.digest, self.log, self.stop = every_s, digest, log, stop
        self.last = time.monotonic()
        # the run's totals over its attempts (see RunTotals), kept with every checkpoint
        self.totals = totals

    def __call__(self, position: dict) -> bool:
        if self.stop.requested or time.monotonic() - self.last >= self.every_s:
            self.save(position)
        return self.stop.requested

    def save(self, position: dict) -> None:
        from packings.io import write_checkpoint

        counters = {}
        if self.sink is not None:
            self.sink.flush()
            counters = self.sink.counters()
        else:
            position = {**position, "preparation": 1}
        if self.totals is not None:
            position = {**position, **self.totals.position()}
        write_checkpoint(self.path, self.sim.frame(-1, "checkpoint"), self.sim.state.d,
                         position, counters, self.digest)
        self.last = time.monotonic()
        if self.log is not None:
            print(f"checkpoint at step {self.sim.state.step} -> {self.path}", file=self.log,
                  flush=True)


class RunTotals:
    """Steps and wall time of a run over all its attempts (an interrupted run continues in a
    later process): the earlier attempts' totals come from the checkpoint it resumes from."""

    def __init__(self, first_step: int, position: dict | None = None):
        position = position or {}
        self.first_step = int(position.get("first_step", first_step))
        self.wall_ms_before = int(position.get("wall_ms", 0))
        self.attempts = int(position.get("attempts", 0)) + 1
        self.t0 = time.perf_counter()

    def wall_s(self) -> float:
        return self.wall_ms_before / 1000.0 + time.perf_counter() - self.t0

    def position(self) -> dict:
        return {"first_step": self.first_step, "wall_ms": int(round(1000 * self.wall_s())),
                "attempts": self.attempts}

    def summary(self, summary: dict, step: int, n: int) -> dict:
        """The run's summary over all attempts (`summary` is this attempt's)."""
        steps, wall = step - self.first_step, self.wall_s()
        return {**summary, "steps": steps, "wall_s": wall, "attempts": self.attempts,
                "particle_steps_per_s": steps * n / max(wall, 1e-9)}


def scene_digest(scene: Scene) -> str:
    from packings import __version__

    text = yaml.safe_dump(scene.raw, sort_keys=True) + __version__
    return hashlib.sha256(text.encode()).hexdigest()


def simulate(scene: Scene | str | Path, output: str | Path | None = None,
             threads: int | None = None, progress: bool = True, log=None, force: bool = False,
             stop_after_s: float | None = None):
    """Run `scene`; write `output` (HDF5) or return a MemorySink when output is None.

    With an output file the run checkpoints itself (every output.checkpoint_every_s seconds of
    wall time, at the end of a random-start preparation, and on SIGTERM/SIGINT, which end the
    run with Interrupted within seconds); running the same scene to the same output again
    continues from the last checkpoint and yields the same data bit for bit.

    Nothing is lost silently: a finished `output`, or the checkpoint of an interrupted run of
    another scene, is refused (ConfigError naming it) unless `force`; a finished output is then
    replaced only when the new run completes. Everything that can be checked before the run
    (the output path, the initial state, the protocol's stop conditions) is checked before the
    output is opened, and a run that fails leaves no partial file (an interrupted one keeps its
    checkpoint and partial file to continue from; one that blows up keeps its frames as
    OUTPUT.failed).

    `stop_after_s` (with an output file): a wall-time budget, e.g. a job's limit less the time to
    save and exit; when it is spent the run checkpoints and stops with Interrupted, as on SIGTERM,
    and the same call again continues it."""
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    check_threading_layer()
    log = log if log is not None else (sys.stderr if progress else None)
    threads = threads or scene.raw.get("threads")
    _check_start(scene)
    if output is None:
        return _simulate_in_memory(scene, threads, log)
    output = Path(output)
    _check_output_path(output)
    with OutputLock(output):
        _check_output(output, scene, force)
        with StopSignals(log=log, stop_after_s=stop_after_s) as stop:
            return _simulate_to_file(scene, output, threads, log, stop, force)


def _check_start(scene: Scene) -> None:
    """What can be checked of a random start before it is prepared: its memory, and the stops
    of the protocol from its volume fraction (a file or restart start is checked once read)."""
    init = scene.raw["initial"]
    if "file" in init:
        return
    if "restart" in init:
        from packings.io import read_meta

        path = scene.resolve_path(init["restart"])
        if path.is_file():
            check_memory(int(read_meta(path).get("n_particles", 0)), f"initial.restart {path}")
        return
    part = scene.raw["particles"]
    check_memory(int(part["count"]), "key 'particles.count'")
    dt, _ = scene.time_step(float(part["diameter_min"]))
    check_stops(scene.protocol, float(init["phi"]), dt)


def _simulate_in_memory(scene: Scene, threads, log) -> MemorySink:
    record = {}
    state = initial_state(scene, threads=threads, log=log, record=record)
    sim = Simulation(scene, state, threads=threads)
    _print_start(sim, log)
    sink = MemorySink()
    sink.start(_meta(scene, sim, record), state.d)
    summary = run_protocol(sim, scene.protocol, scene.output, sink, _progress(scene, log))
    _print_done(summary, log)
    return sink


def _meta(scene: Scene, sim: Simulation, preparation: dict | None = None) -> dict:
    """Run-file attributes; `preparation`: what `prepare_random` did (random starts only)."""
    meta = {
        "scene": yaml.safe_dump(scene.raw, sort_keys=False),
        "effects": dict(sim.effects),
        "dt": sim.dt,
        "tc_min": sim.tc_min,
        "mu": float(scene.contact.get("mu", 0.0)),
        "threads": sim.threads,
        "threading_layer": active_layer(),
    }
    if preparation:
        meta["preparation"] = dict(preparation)
    return meta


def _progress(scene: Scene, log) -> Progress:
    return Progress(every_s=float(scene.output.get("progress_every_s", 10.0)),
                    enabled=log is not None, stream=log, label="run")


def _print_start(sim: Simulation, log) -> None:
    if log is None:
        return
    state = sim.state
    print(f"effects: {describe(sim.effects)}", file=log)
    print(f"N = {state.n}, dt = {sim.dt:.6g} (t_c,min = {sim.tc_min:.6g}), "
          f"phi = {state.phi():.5f}, {sim.threads} thread{'s' if sim.threads > 1 else ''} "
          f"({active_layer() or 'no'} threading layer)", file=log, flush=True)


def _print_done(summary: dict, log) -> None:
    if log is not None:
        print(f"done: {summary['steps']} steps, {summary['wall_s']:.1f} s, "
              f"{summary['particle_steps_per_s']:.3g} particle-steps/s", file=log, flush=True)


def _read_resume(ckpt: Path, part: Path, digest: str, log, force: bool = False):
    """(state, position, counters) of a checkpoint this scene can continue from, else None."""
    from packings.io import read_checkpoint

    if not ckpt.exists():
        return None
    saved, position, counters, stored = read_checkpoint(ckpt)
    state = state_from_checkpoint(saved)
    if stored != digest:
        if not force:
            raise ConfigError(f"{ckpt} holds an interrupted run of another scene: rerun that "
                              "scene to finish it, or use --force to discard it")
        if log is not None:
            print(f"discarding {ckpt}: it belongs to another scene (--force)", file=log)
        return None
    if not position.get("preparation") and not part.exists():
        return None
    if log is not None:
        what = "preparation" if position.get("preparation") else "run"
        print(f"resuming the {what} from {ckpt} at step {state.step}", file=log)
    return state, position, counters


def _check_output_path(output: Path) -> None:
    """Refuse an output path that cannot be written; create its folder (as the rules' outputs
    are) before anything is computed."""
    if output.is_dir():
        raise ConfigError(f"output {output} is a folder; name a run file, e.g. {output / 'run.h5'}")
    for parent in (output.parent, *output.parent.parents):
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"output {output}: {parent} is a file, not a folder")
            if not os.access(parent, os.W_OK | os.X_OK):
                raise ConfigError(f"output {output}: folder {parent} is not writable")
            break
    output.parent.mkdir(parents=True, exist_ok=True)


def _check_output(output: Path, scene: Scene, force: bool) -> None:
    """Refuse an output that holds a finished run (unless `force`), before anything is
    computed (under the output's lock: no other run is writing it)."""
    from packings.io import RunFileError, read_meta

    if not output.exists() or force:
        return
    try:
        stored = yaml.safe_load(read_meta(output).get("scene", "")) or {}
    except (RunFileError, OSError, yaml.YAMLError):
        raise ConfigError(f"output {output} exists and is not a packings run file; remove it "
                          "or use --force to replace it") from None
    if stored == scene.raw:
        raise ConfigError(f"output {output} already holds a finished run of this scene; use "
                          "--force to run it again (replaced only when the new run completes)")
    keys = sorted(k for k in set(stored) | set(scene.raw) if stored.get(k) != scene.raw.get(k))
    raise ConfigError(f"output {output} holds a run of another scene (it differs in "
                      f"{', '.join(keys)}); choose another output or use --force to replace it")


def _simulate_to_file(scene: Scene, output: Path, threads, log, stop: StopSignals,
                      force: bool = False) -> dict:
    from packings.io import HDF5Sink, OutputWriteError

    digest = scene_digest(scene)
    ckpt = output.with_name(output.name + ".ckpt")
    part = output.with_name(output.name + ".part")
    every = float(scene.output.get("checkpoint_every_s", 300.0))
    found = _read_resume(ckpt, part, digest, log, force)
    resume = None
    record = {}
    if found is not None and not found[1].get("preparation"):
        state, position, counters = found
        resume = (position, counters)
    else:
        prep = Checkpointer(None, None, ckpt, every, digest, stop, log)
        stop.armed = True
        state = initial_state(scene, threads=threads, log=log, stop=stop, checkpoint=prep,
                              resume=found[:2] if found is not None else None, record=record)
        # until the run's first checkpoint a stop only loses the set-up of the run (the
        # prepared packing, if any, is on disk)
        stop.armed = False
    sim = Simulation(scene, state, threads=threads)
    if resume is None:  # checked before the output is opened (a resumed run passed them)
        try:
            sim.check_initial_overlaps()
            check_protocol(sim, scene.protocol)
        except ConfigError:
            if found is None:  # a refusal leaves nothing behind, the preparation's checkpoint too
                _remove_checkpoints(ckpt)
            raise
    totals = RunTotals(sim.state.step, resume[0] if resume else None)
    _print_start(sim, log)
    sink = HDF5Sink(output, SERIES_COLUMNS)
    try:
        if resume is not None:
            sink.resume(resume[1])
        else:
            sink.start(_meta(scene, sim, record), state.d)
        saver = Checkpointer(sim, sink, ckpt, every, digest, stop, log, totals)
        stop.armed = True
        # a signal while setting up stops here (the checkpoint on disk still holds); a spent
        # budget lets the run make one call and checkpoint it, so that every job progresses
        if stop.signalled:
            raise Interrupted(f"stopped at step {sim.state.step} before the run; rerun to "
                              "continue")
        summary = run_protocol(sim, scene.protocol, scene.output, sink, _progress(scene, log),
                               resume=resume[0] if resume else None, checkpoint=saver)
    except (Interrupted, KeyboardInterrupt, SystemExit, OutputWriteError):
        # kept to continue from: the partial file (readable up to its last good flush) and
        # the last good checkpoint; after a write error the same command continues once the
        # cause (a full disk) is gone
        sink.close(complete=False)
        raise
    except (NumericalError, UnreachableStop) as exc:
        # the frames up to a blow-up or an abandoned stop are its evidence: kept, but not as a
        # .part, which a rerun would take for a run to continue
        sink.close(complete=False)
        failed = output.with_name(output.name + ".failed")
        if part.exists():
            os.replace(part, failed)
        _remove_checkpoints(ckpt)
        raise type(exc)(f"{exc} (its frames up to the failure: {failed})") from None
    except BaseException:
        sink.close(complete=False)
        if resume is None:
            part.unlink(missing_ok=True)  # a failed run is no result, partial or not
        raise
    summary = totals.summary(summary, sim.state.step, sim.state.n)
    sink.close({k: v for k, v in summary.items() if k != "effects"})
    _remove_checkpoints(ckpt)
    _print_done(summary, log)
    return summary


def _remove_checkpoints(ckpt: Path) -> None:
    for leftover in (ckpt, ckpt.with_name(ckpt.name + ".prev")):
        leftover.unlink(missing_ok=True)
