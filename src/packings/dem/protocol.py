"""The protocol: stages of a run (strain rate and stop condition), output intervals, progress
lines, checkpoint requests between compiled calls."""

from __future__ import annotations

import math
import sys
import time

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



def _steps_to_phi(idx: int, target: float, phi_now: float, erate: float, dt: float) -> int:
    """Steps of an 'until: phi' stage (the strain is affine: phi grows as exp(3 strain))."""
    if (erate > 0) != (target > phi_now):
        raise ConfigError(
            f"protocol.{idx}: 'until: phi = {target}' cannot be reached from phi = "
            f"{phi_now:.5f} at strain_rate {erate} (volume fractions out of order)")
    strain_needed = math.log(target / phi_now) / 3.0
    return max(1, int(math.ceil(strain_needed / (erate * dt) - 1e-9)))


def _fixed_steps(kind: str, target: float, erate: float, dt: float) -> int | None:
    """Steps of a stage that stops after a fixed amount (steps, duration, strain)."""
    if kind == "steps":
        return int(target)
    if kind == "duration":
        return max(1, int(round(target / dt)))
    if kind == "strain":
        return max(1, int(math.ceil(target / (abs(erate) * dt) - 1e-9)))
    return None


def check_protocol(sim: Simulation, protocol: list[dict], stage_offset: int = 0) -> None:
    """Raise ConfigError, naming the stage, if a stop condition cannot be reached from the
    state (checked before any output is opened). phi after a stage of fixed length follows
    from the affine strain exactly; after a stop on pressure it is unknown until run."""
    phi: float | None = sim.state.phi()
    for k, stage in enumerate(protocol):
        erate = float(stage["strain_rate"])
        (kind, target), = stage["until"].items()
        n_steps = _fixed_steps(kind, float(target), erate, sim.dt)
        if kind == "phi" and phi is not None:
            _steps_to_phi(stage_offset + k, float(target), phi, erate, sim.dt)
            phi = float(target)
        elif n_steps is not None and phi is not None:
            phi *= math.exp(3.0 * erate * sim.dt * n_steps)
        elif kind == "pressure":
            phi = None


def stop_text(stage: dict) -> str:
    """A stage in words: 'to phi = 0.64 at strain rate 0.001', '5000 steps at rate 0' ..."""
    erate = float(stage["strain_rate"])
    (kind, target), = stage["until"].items()
    what = {"phi": f"to phi = {target:g}", "pressure": f"to p = {target:g}",
            "steps": f"{int(target)} steps", "duration": f"for t = {target:g}",
            "strain": f"for strain {target:g}"}[kind]
    return f"{what} at strain rate {erate:g}"


def _clock(seconds: float) -> str:
    seconds = int(round(max(seconds, 0.0)))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """Progress of each stage on `stream` (default stderr). On a terminal a tqdm bar per stage;
    otherwise one timestamped line every `every_s` seconds and one at the end of each stage
    (never two for the same step). Progress is measured in the quantity the stage stops on:
    steps for a fixed length (steps, duration, strain, and phi, which the affine strain makes
    a fixed number of steps), the pressure for 'until: pressure'. The ETA is the rest of the
    stage at the rate of the last `window_s` seconds, not the average since the start (which
    the compile and the early, cheaper steps would bias)."""

    RESOLUTION = 1000  # bar positions per stage

    def __init__(self, every_s: float = 10.0, stream=None, enabled: bool = True,
                 label: str = "run", bar: bool | None = None, window_s: float = 30.0):
        self.every_s, self.enabled, self.label, self.window_s = every_s, enabled, label, window_s
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.bar_mode = bool(isatty and isatty()) if bar is None else bar
        self._bar = None
        self._stage = None

    # ---- one stage -------------------------------------------------------------------------
    def start_stage(self, sim: Simulation, index: int, count: int, stage: dict,
                    n_steps: int | None) -> None:
        if not self.enabled:
            return
        (kind, target), = stage["until"].items()
        p0 = sum(sim.pressure()) if kind == "pressure" else 0.0
        now = time.perf_counter()
        self._stage = {"name": f"{self.label} {index + 1}/{count}", "text": stop_text(stage),
                       "kind": kind, "target": float(target), "n_steps": n_steps, "p0": p0,
                       "samples": [(now, 0.0, sim.state.step)], "last_line": now}
        if self.bar_mode:
            from tqdm import tqdm

            self._bar = tqdm(total=self.RESOLUTION, desc=self._stage["name"], file=self.stream,
                             bar_format="{desc} {percentage:5.1f}%|{bar}| {postfix}",
                             dynamic_ncols=True, mininterval=0.5, leave=True)
            self._bar.set_postfix_str(self._stage["text"], refresh=True)

    def _fraction(self, sim: Simulation, done: int) -> float:
        s = self._stage
        if s["n_steps"]:
            return min(done / s["n_steps"], 1.0)
        if s["kind"] == "pressure":
            span = s["target"] - s["p0"]
            p = sum(sim.pressure())
            return 1.0 if span <= 0 else min(max((p - s["p0"]) / span, 0.0), 1.0)
        return 0.0

    def _status(self, sim: Simulation, frac: float, now: float) -> str:
        s = self._stage
        samples = s["samples"]
        samples.append((now, frac, sim.state.step))
        while len(samples) > 2 and now - samples[1][0] >= self.window_s:
            samples.pop(0)  # keep one sample at least window_s old
        t_old, f_old, step_old = samples[0]
        dt = max(now - t_old, 1e-9)
        speed = (sim.state.step - step_old) * sim.state.n / dt
        eta = "?"
        if frac > f_old:
            eta = _clock((1.0 - frac) * dt / (frac - f_old))
        p = sum(sim.pressure())
        where = {"phi": f"phi {sim.state.phi():.5f} -> {s['target']:g}",
                 "pressure": f"p {p:.4g} -> {s['target']:g}"}.get(
            s["kind"], f"step {sim.state.step}, phi {sim.state.phi():.5f}")
        if s["kind"] == "phi":
            where += f", p {p:.4g}"
        return f"{where}, {speed:.3g} particle-steps/s, ETA {eta}"

    def update(self, sim: Simulation, done: int) -> None:
        if not self.enabled or self._stage is None:
            return
        now = time.perf_counter()
        if not self.bar_mode and (now - self._stage["last_line"] < self.every_s
                                  or done == self._stage["n_steps"]):
            return  # a finished stage gets its closing line instead
        frac = self._fraction(sim, done)
        status = self._status(sim, frac, now)
        if self.bar_mode:
            self._bar.n = int(frac * self.RESOLUTION)
            self._bar.set_postfix_str(status, refresh=False)
            self._bar.refresh()
        else:
            self._line(sim, frac, status, now)

    def _line(self, sim: Simulation, frac: float, status: str, now: float) -> None:
        stamp = time.strftime("%Y-%m-%d %H:%M:%S")
        print(f"{stamp} {self._stage['name']} ({self._stage['text']}): {100 * frac:5.1f} %, "
              f"{status}", file=self.stream, flush=True)
        self._stage["last_line"] = now

    def end_stage(self, sim: Simulation, done: int) -> None:
        if not self.enabled or self._stage is None:
            return
        now = time.perf_counter()
        elapsed = now - self._stage["samples"][0][0]
        speed = done * sim.state.n / max(elapsed, 1e-9)
        status = (f"done: {done} steps in {_clock(elapsed)}, phi {sim.state.phi():.5f}, "
                  f"p {sum(sim.pressure()):.4g}, {speed:.3g} particle-steps/s")
        if self.bar_mode:
            self._bar.n = self.RESOLUTION
            self._bar.set_postfix_str(status, refresh=False)
            self._bar.close()
            self._bar = None
        else:
            self._line(sim, 1.0, status, now)
        self._stage = None

    def close(self) -> None:
        """Close an open bar (a stage ended by an exception)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
        self._stage = None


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
    try:
        for k, stage in enumerate(protocol):
            if resume is not None and k < int(resume["stage"]):
                continue
            resuming = resume is not None and k == int(resume["stage"])
            idx = stage_offset + k
            erate = float(stage["strain_rate"])
            (kind, target), = stage["until"].items()
            every_series = _interval_steps(output.get("series_every"), sim.dt, erate, "series_every")
            every_frame = _interval_steps(output.get("frames_every"), sim.dt, erate, "frames_every")
            n_steps = _fixed_steps(kind, target, erate, sim.dt)
            p_target = float(target) if kind == "pressure" else 0.0
            # after the stop, on to the next frame of the grid: the last interval is a full one
            to_grid = bool(stage.get("end_on_frame")) and sink is not None and every_frame
            if resuming and to_grid and int(resume["n_steps"]) > 0:
                n_steps, p_target = int(resume["n_steps"]), 0.0
            elif kind == "phi" and resuming:
                n_steps = int(resume["n_steps"])
            elif kind == "phi":
                n_steps = _steps_to_phi(idx, float(target), st.phi(), erate, sim.dt)
            if sink is not None and not resuming:
                if k == 0 or every_series:
                    sink.series(sim.observe(erate, idx))
                if k == 0 and first_frame:
                    sink.frame(sim.frame(idx, "start"))
            progress.start_stage(sim, k, len(protocol), stage, n_steps)
            done_in_stage = int(resume["done"]) if resuming else 0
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
                if status == 2 and to_grid:
                    n_steps, p_target = done_in_stage + (-done_in_stage) % every_frame, 0.0
                    status = 0
                elif status == 2:
                    break
                if sink is not None:
                    if every_series and done_in_stage % every_series == 0:
                        sink.series(sim.observe(erate, idx))
                    if every_frame and done_in_stage % every_frame == 0:
                        sink.frame(sim.frame(idx, "interval"))
                if checkpoint is not None and checkpoint(
                        {"stage": k, "done": done_in_stage, "n_steps": n_steps or 0}):
                    raise Interrupted(f"stopped at step {st.step} (stage {idx}); rerun to continue")
                progress.update(sim, done_in_stage)
            sim.check_finite()
            if sink is not None:
                if not (every_series and done_in_stage % every_series == 0):
                    sink.series(sim.observe(erate, idx))
                if not (every_frame and done_in_stage % every_frame == 0):
                    sink.frame(sim.frame(idx, f"end of stage ({kind})"))
            progress.end_stage(sim, done_in_stage)
    finally:
        progress.close()  # a bar left open by an exception
    wall = time.perf_counter() - wall0
    steps = st.step - steps0
    return {"steps": steps, "wall_s": wall, "particle_steps_per_s": steps * st.n / max(wall, 1e-9),
            "rebuilds": sim.rebuilds, "thread_switches": governor.switches,
            "effects": describe(sim.effects)}
