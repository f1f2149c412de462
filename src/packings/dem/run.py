"""Run a scene end to end: initial state, protocol, output file. The one place where the DEM
meets I/O (reading initial files, writing the run file)."""

from __future__ import annotations

import hashlib
import signal
import sys
import time
from pathlib import Path

import yaml

from packings.dem import effects as fx
from packings.dem.engine import (
    SERIES_COLUMNS,
    MemorySink,
    Progress,
    Simulation,
    State,
    run_protocol,
)
from packings.dem.kernels import describe
from packings.dem.prepare import random_placement, state_from_csv
from packings.dem.scene import Scene, load_scene


def prepare_random(scene: Scene, threads: int | None = None, log=None) -> State:
    """Random placement at low density, then frictionless compression to initial.phi."""
    init = scene.raw["initial"]
    part = scene.raw["particles"]
    state = random_placement(int(part["count"]), float(part["diameter_min"]),
                             float(part["diameter_max"]), float(init["phi_start"]),
                             int(part["seed"]))
    frictionless = fx.choose_effects({**scene.contact, "mu": 0.0}, scene.background)
    sim = Simulation(scene, state, threads=threads, effects=frictionless)
    protocol = [{"strain_rate": float(init["strain_rate"]), "until": {"phi": float(init["phi"])}}]
    if float(init.get("relax", 0.0)) > 0:
        protocol.append({"strain_rate": 0.0, "until": {"duration": float(init["relax"])}})
    summary = run_protocol(sim, protocol, {}, None, Progress(enabled=log is not None,
                                                             stream=log))
    if log is not None:
        print(f"prepared phi = {state.phi():.5f} in {summary['steps']} steps", file=log)
    # the frictional stages start from this configuration with fresh forces and springs
    return State(x=state.x, v=state.v, d=state.d, box=state.box, box0=state.box0,
                 strain=state.strain, t=state.t, step=state.step)


def initial_state(scene: Scene, threads: int | None = None, log=None) -> State:
    from packings.io import state_from_frame

    init = scene.raw["initial"]
    if "file" in init:
        return state_from_csv(scene.resolve_path(init["file"]), float(scene.raw["box"]["length"]))
    if "restart" in init:
        state, stored_effects = state_from_frame(scene.resolve_path(init["restart"]),
                                                 int(init.get("frame", -1)))
        if dict(stored_effects) != dict(scene.effects):
            # forces were those of another model: let the new kernel recompute them
            state.force = None
            state.torque = None
            state.virial = None
        return state
    return prepare_random(scene, threads=threads, log=log)


class Checkpointer:
    """Saves the full state every `every_s` seconds of wall time and when SIGTERM/SIGINT
    arrives (SLURM sends SIGTERM before its kill); asks the protocol to stop after a signal."""

    def __init__(self, sim: Simulation, sink, path: Path, every_s: float, digest: str,
                 log=None):
        self.sim, self.sink, self.path = sim, sink, path
        self.every_s, self.digest, self.log = every_s, digest, log
        self.last = time.monotonic()
        self.stop = False
        self.previous = {}

    def _handler(self, signum, frame):
        self.stop = True

    def __enter__(self):
        for sig in (signal.SIGTERM, signal.SIGINT):
            try:
                self.previous[sig] = signal.signal(sig, self._handler)
            except ValueError:  # not the main thread: no signal handling
                pass
        return self

    def __exit__(self, *exc):
        for sig, handler in self.previous.items():
            signal.signal(sig, handler)
        return False

    def __call__(self, position: dict) -> bool:
        if self.stop or time.monotonic() - self.last >= self.every_s:
            self.save(position)
        return self.stop

    def save(self, position: dict) -> None:
        from packings.io import write_checkpoint

        self.sink.flush()
        write_checkpoint(self.path, self.sim.frame(-1, "checkpoint"), self.sim.state.d,
                         position, self.sink.counters(), self.digest)
        self.last = time.monotonic()
        if self.log is not None:
            print(f"checkpoint at step {self.sim.state.step} -> {self.path}", file=self.log,
                  flush=True)


def scene_digest(scene: Scene) -> str:
    from packings import __version__

    text = yaml.safe_dump(scene.raw, sort_keys=True) + __version__
    return hashlib.sha256(text.encode()).hexdigest()


def simulate(scene: Scene | str | Path, output: str | Path | None = None,
             threads: int | None = None, progress: bool = True, log=None):
    """Run `scene`; write `output` (HDF5) or return a MemorySink when output is None.

    With an output file the run checkpoints itself (every output.checkpoint_every_s seconds of
    wall time and on SIGTERM/SIGINT); running the same scene to the same output again continues
    from the last checkpoint and yields the same data bit for bit."""
    from packings.io import HDF5Sink, read_checkpoint

    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    log = log if log is not None else (sys.stderr if progress else None)
    threads = threads or scene.raw.get("threads")
    resume = None
    ckpt = None
    digest = scene_digest(scene)
    if output is not None:
        output = Path(output)
        ckpt = output.with_name(output.name + ".ckpt")
        part = output.with_name(output.name + ".part")
        if ckpt.exists() and part.exists():
            state, position, counters, stored = read_checkpoint(ckpt)
            if stored == digest:
                resume = (position, counters)
                if log is not None:
                    print(f"resuming from {ckpt} at step {state.step}", file=log)
            elif log is not None:
                print(f"ignoring {ckpt}: it belongs to another scene", file=log)
    if resume is None:
        state = initial_state(scene, threads=threads, log=log)
    sim = Simulation(scene, state, threads=threads)
    if log is not None:
        print(f"effects: {describe(sim.effects)}", file=log)
        print(f"N = {state.n}, dt = {sim.dt:.6g} (t_c,min = {sim.tc_min:.6g}), "
              f"phi = {state.phi():.5f}", file=log)
    sink = HDF5Sink(output, SERIES_COLUMNS) if output is not None else MemorySink()
    meta = {
        "scene": yaml.safe_dump(scene.raw, sort_keys=False),
        "effects": dict(sim.effects),
        "dt": sim.dt,
        "tc_min": sim.tc_min,
        "mu": float(scene.contact.get("mu", 0.0)),
    }
    if resume is not None:
        sink.resume(resume[1])
    else:
        sink.start(meta, state.d)
    progress_lines = Progress(every_s=float(scene.output.get("progress_every_s", 10.0)),
                              enabled=log is not None, stream=log)
    try:
        if isinstance(sink, HDF5Sink):
            every = float(scene.output.get("checkpoint_every_s", 300.0))
            with Checkpointer(sim, sink, ckpt, every, digest, log) as saver:
                summary = run_protocol(sim, scene.protocol, scene.output, sink, progress_lines,
                                       resume=resume[0] if resume else None, checkpoint=saver)
        else:
            summary = run_protocol(sim, scene.protocol, scene.output, sink, progress_lines)
    except BaseException:
        if isinstance(sink, HDF5Sink):
            sink.close(complete=False)  # keeps RUN.h5.part, readable up to its last frame
        raise
    if isinstance(sink, HDF5Sink):
        sink.close({k: v for k, v in summary.items() if k != "effects"})
        for leftover in (ckpt, ckpt.with_name(ckpt.name + ".prev")):
            leftover.unlink(missing_ok=True)
    if log is not None:
        print(f"done: {summary['steps']} steps, {summary['wall_s']:.1f} s, "
              f"{summary['particle_steps_per_s']:.3g} particle-steps/s", file=log)
    return sink if output is None else summary
