"""The protocol: stages of a run (strain rate and stop condition), output intervals, progress
lines, checkpoint requests between compiled calls."""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass

import numba as nb

from packings.config import ConfigError
from packings.dem.kernels import describe
from packings.dem.runtime import ThreadGovernor
from packings.dem.simulation import Simulation
from packings.dem.state import Sink


def _interval_steps(spec: dict | None, dt: float, rate: float, what: str) -> int | None:
    if not spec:
        return None
    (kind, value), = spec.items()
    if kind == "steps":
        return int(value)
    if kind == "duration":
        return max(1, int(round(value / dt)))
    if kind == "strain":
        if rate == 0.0:
            return max(1, int(round(value / dt)))  # no strain accrues: fall back to time
        return max(1, int(round(value / (abs(rate) * dt))))
    raise ConfigError(f"output: unknown interval '{kind}' in {what}")



@dataclass
class Progress:
    """Progress lines on stderr every `every_s` seconds: phi, p, steps/s, ETA."""

    every_s: float = 10.0
    stream: object = None
    enabled: bool = True

    def __post_init__(self):
        self.stream = self.stream or sys.stderr
        self.t0 = time.perf_counter()
        self.last = self.t0
        self.step0 = 0

    def begin(self, step: int):
        self.t0 = self.last = time.perf_counter()
        self.step0 = step

    def maybe(self, sim: Simulation, stage: int, frac: float | None, force: bool = False):
        now = time.perf_counter()
        if not self.enabled or (not force and now - self.last < self.every_s):
            return
        self.last = now
        st = sim.state
        done = st.step - self.step0
        rate = done / max(now - self.t0, 1e-9)
        p_c, p_k = sim.pressure()
        eta = ""
        if frac is not None and 0 < frac <= 1 and rate > 0:
            eta = f" ETA {((now - self.t0) / frac - (now - self.t0)):.0f}s"
        print(f"[stage {stage}] step {st.step} t={st.t:.6g} phi={st.phi():.5f} "
              f"p={p_c + p_k:.4e} {rate:.0f} steps/s {rate * st.n:.3g} particle-steps/s{eta}",
              file=self.stream, flush=True)


class Interrupted(Exception):
    """The run stopped at a checkpoint on request (SIGTERM/SIGINT); rerun to continue."""


def run_protocol(sim: Simulation, protocol: list[dict], output: dict, sink: Sink | None,
                 progress: Progress | None = None, stage_offset: int = 0,
                 first_frame: bool = True, resume: dict | None = None,
                 checkpoint=None, governor: ThreadGovernor | None = None) -> dict:
    """Run the stages of `protocol`; series and frames go to `sink`. Returns a summary.

    `resume` ({stage, done, n_steps}) continues inside a stage from a checkpointed state;
    `checkpoint(position)` is called between chunks with the current position and returns
    True to stop the run there (raises Interrupted after the hook has saved the state)."""
    st = sim.state
    progress = progress or Progress(enabled=False)
    # steps per compiled call from the measured cost of a step: a call lasts about
    # runtime.CALL_WALL_S, so a stop request is answered in about that time at any size
    governor = governor or ThreadGovernor(sim.threads, st.n, adapt=not sim.threads_requested)
    wall0 = time.perf_counter()
    steps0 = st.step
    for k, stage in enumerate(protocol):
        if resume is not None and k < int(resume["stage"]):
            continue
        resuming = resume is not None and k == int(resume["stage"])
        idx = stage_offset + k
        erate = float(stage["strain_rate"])
        (kind, target), = stage["until"].items()
        every_series = _interval_steps(output.get("series_every"), sim.dt, erate, "series_every")
        every_frame = _interval_steps(output.get("frames_every"), sim.dt, erate, "frames_every")
        n_steps = None
        if kind == "steps":
            n_steps = int(target)
        elif kind == "duration":
            n_steps = max(1, int(round(target / sim.dt)))
        elif kind == "strain":
            n_steps = max(1, int(math.ceil(target / (abs(erate) * sim.dt) - 1e-9)))
        elif kind == "phi" and resuming:
            n_steps = int(resume["n_steps"])
        elif kind == "phi":
            phi_now = st.phi()
            if (erate > 0) != (target > phi_now):
                raise ConfigError(
                    f"protocol.{idx}: 'until: phi = {target}' cannot be reached from phi = "
                    f"{phi_now:.5f} at strain_rate {erate} (volume fractions out of order)")
            strain_needed = math.log(target / phi_now) / 3.0
            n_steps = max(1, int(math.ceil(strain_needed / (erate * sim.dt) - 1e-9)))
        if sink is not None and not resuming:
            if k == 0 or every_series:
                sink.series(sim.observe(erate, idx))
            if k == 0 and first_frame:
                sink.frame(sim.frame(idx, "start"))
        progress.begin(st.step)
        done_in_stage = int(resume["done"]) if resuming else 0
        p_target = float(target) if kind == "pressure" else 0.0
        while True:
            if n_steps is not None and done_in_stage >= n_steps:
                break
            threads = governor.threads()
            nb.set_num_threads(threads)
            chunk = governor.steps(threads)
            if n_steps is not None:
                chunk = min(chunk, n_steps - done_in_stage)
            for every in (every_series, every_frame):
                if sink is not None and every:
                    chunk = min(chunk, every - done_in_stage % every)
            t_chunk = time.perf_counter()
            done, status = sim.advance(chunk, erate, p_target)
            governor.record(threads, done, time.perf_counter() - t_chunk)
            done_in_stage += done
            if status == 2:
                break
            if sink is not None:
                if every_series and done_in_stage % every_series == 0:
                    sink.series(sim.observe(erate, idx))
                if every_frame and done_in_stage % every_frame == 0:
                    sink.frame(sim.frame(idx, "interval"))
            if checkpoint is not None and checkpoint(
                    {"stage": k, "done": done_in_stage, "n_steps": n_steps or 0}):
                raise Interrupted(f"stopped at step {st.step} (stage {idx}); rerun to continue")
            if progress.enabled:
                frac = done_in_stage / n_steps if n_steps else None
                progress.maybe(sim, idx, frac)
        sim.check_finite()
        if sink is not None:
            if not (every_series and done_in_stage % every_series == 0):
                sink.series(sim.observe(erate, idx))
            if not (every_frame and done_in_stage % every_frame == 0):
                sink.frame(sim.frame(idx, f"end of stage ({kind})"))
        progress.maybe(sim, idx, 1.0, force=True)
    wall = time.perf_counter() - wall0
    steps = st.step - steps0
    return {"steps": steps, "wall_s": wall, "particle_steps_per_s": steps * st.n / max(wall, 1e-9),
            "rebuilds": sim.rebuilds, "thread_switches": governor.switches,
            "effects": describe(sim.effects)}
