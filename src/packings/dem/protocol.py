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
from packings.dem.state import Interrupted, Sink  # noqa: F401  (Interrupted: raised here)


class UnreachableStop(ConfigError):
    """A stage's stop condition cannot be reached (found before the run, or while it runs)."""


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
        raise UnreachableStop(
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
    """Raise UnreachableStop, naming the stage, if a stop condition cannot be reached from the
    state (checked before any output is opened)."""
    check_stops(protocol, sim.state.phi(), sim.dt, sum(sim.pressure()), stage_offset)


def check_stops(protocol: list[dict], phi: float | None, dt: float,
                pressure: float | None = None, stage_offset: int = 0) -> None:
    """Raise UnreachableStop, naming the stage, for a stop that the stage's strain rate moves
    away from: phi behind the start (phi follows the affine strain exactly, through stages of
    fixed length; after a pressure stop it is known only once run), and a pressure stop at a
    strain rate <= 0 (a pressure stop ends at the first step with p >= its value, and only
    compression raises the pressure). `phi` and `pressure` are the start's, None if unknown."""
    for k, stage in enumerate(protocol):
        idx = stage_offset + k
        erate = float(stage["strain_rate"])
        (kind, target), = stage["until"].items()
        n_steps = _fixed_steps(kind, float(target), erate, dt)
        if kind == "pressure" and erate <= 0.0:
            now = "" if pressure is None or k else f" from p = {pressure:.4g}"
            raise UnreachableStop(
                f"protocol.{idx}: 'until: pressure = {target}' cannot be reached at strain_rate "
                f"{erate}{now}: a pressure stop ends at the first step with p >= {target}, and "
                "only compression (strain_rate > 0) raises the pressure; stop this stage on "
                "phi, strain, steps or duration instead")
        if kind == "phi" and phi is not None:
            _steps_to_phi(idx, float(target), phi, erate, dt)
            phi = float(target)
        elif n_steps is not None and phi is not None:
            phi *= math.exp(3.0 * erate * dt * n_steps)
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


# Random packings of these spheres jam well below the densest packing of equal spheres; below it,
# a pressure stop's remaining strain is at most the strain to reach it (Progress's ETA)
PHI_JAMMING_BOUND = 0.74


class Progress:
    """Progress of each stage on `stream` (default stderr). On a terminal a tqdm bar per stage;
    otherwise one timestamped line every `every_s` seconds and one at the end of each stage
    (never two for the same step).

    Progress of a fixed-length stage (steps, duration, strain, and phi, which the affine strain
    makes a fixed number of steps) is counted in steps; its ETA is the rest at the speed of the
    last `window_s` seconds, not the average since the start (which the compile and the early,
    cheaper steps would bias). A pressure stop has no step count: its remaining strain is taken
    from the run's own p(strain) over the last `window_s` s — the secant slope of p, extrapolated
    to the target (p grows about linearly with phi above jamming, and a secant overestimates the
    rest while p still curves upwards), at most the strain to phi = PHI_JAMMING_BOUND while below
    it (the jump at jamming is not foreseeable from the gas) — and its ETA is that strain at the
    strain per second of the same window. The closing line of a stage gives the steps, the time
    and the speed of the whole stage, from its own start."""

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
        strain = float(getattr(sim.state, "strain", 0.0))
        self._stage = {"name": f"{self.label} {index + 1}/{count}", "text": stop_text(stage),
                       "kind": kind, "target": float(target), "n_steps": n_steps, "p0": p0,
                       "t0": now, "step0": sim.state.step, "strain0": strain,
                       "samples": [(now, sim.state.step, strain, p0)], "last_line": now}
        if self.bar_mode:
            from tqdm import tqdm

            self._bar = tqdm(total=self.RESOLUTION, desc=self._stage["name"], file=self.stream,
                             bar_format="{desc} {percentage:5.1f}%|{bar}| {postfix}",
                             dynamic_ncols=True, mininterval=0.5, leave=True)
            self._bar.set_postfix_str(self._stage["text"], refresh=True)

    def _remaining_strain(self, sim: Simulation, p: float) -> float | None:
        """Strain still needed to reach a pressure stop (see the class docstring)."""
        s = self._stage
        _, _, strain_old, p_old = s["samples"][0]
        strain = float(getattr(sim.state, "strain", 0.0))
        if p >= s["target"]:
            return 0.0
        estimates = []
        if strain > strain_old and p > p_old:
            estimates.append((s["target"] - p) * (strain - strain_old) / (p - p_old))
        phi = sim.state.phi()
        if phi < PHI_JAMMING_BOUND:
            estimates.append(math.log(PHI_JAMMING_BOUND / phi) / 3.0)
        return min(estimates) if estimates else None

    def _advance(self, sim: Simulation, done: int, now: float) -> tuple[float, str]:
        """(fraction of the stage done, ETA text) from the window's samples."""
        s = self._stage
        p = sum(sim.pressure()) if s["kind"] == "pressure" else 0.0
        strain = float(getattr(sim.state, "strain", 0.0))
        samples = s["samples"]
        samples.append((now, sim.state.step, strain, p))
        while len(samples) > 2 and now - samples[1][0] >= self.window_s:
            samples.pop(0)  # keep one sample at least window_s old
        t_old, step_old, strain_old, _ = samples[0]
        elapsed = max(now - t_old, 1e-9)
        if s["n_steps"]:
            frac = min(done / s["n_steps"], 1.0)
            steps_per_s = (sim.state.step - step_old) / elapsed
            left = s["n_steps"] - done
            eta = _clock(left / steps_per_s) if steps_per_s > 0 else "?"
            return frac, eta
        if s["kind"] != "pressure":
            return 0.0, "?"
        rest = self._remaining_strain(sim, p)
        strain_per_s = (strain - strain_old) / elapsed
        if rest is None or strain_per_s <= 0:
            span = s["target"] - s["p0"]
            frac = 1.0 if span <= 0 else min(max((p - s["p0"]) / span, 0.0), 1.0)
            return frac, "?"
        covered = strain - s["strain0"]
        frac = covered / (covered + rest) if covered + rest > 0 else 1.0
        return frac, _clock(rest / strain_per_s)

    def _status(self, sim: Simulation, done: int, now: float) -> tuple[float, str]:
        s = self._stage
        frac, eta = self._advance(sim, done, now)
        t_old, step_old = s["samples"][0][:2]
        speed = (sim.state.step - step_old) * sim.state.n / max(now - t_old, 1e-9)
        p = sum(sim.pressure())
        where = {"phi": f"phi {sim.state.phi():.5f} -> {s['target']:g}",
                 "pressure": f"p {p:.4g} -> {s['target']:g}"}.get(
            s["kind"], f"step {sim.state.step}, phi {sim.state.phi():.5f}")
        if s["kind"] == "phi":
            where += f", p {p:.4g}"
        return frac, f"{where}, {speed:.3g} particle-steps/s, ETA {eta}"

    def update(self, sim: Simulation, done: int) -> None:
        if not self.enabled or self._stage is None:
            return
        now = time.perf_counter()
        if not self.bar_mode and (now - self._stage["last_line"] < self.every_s
                                  or done == self._stage["n_steps"]):
            return  # a finished stage gets its closing line instead
        frac, status = self._status(sim, done, now)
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
        elapsed = now - self._stage["t0"]
        # the steps this process ran (a resumed stage has done some before the resume)
        speed = (sim.state.step - self._stage["step0"]) * sim.state.n / max(elapsed, 1e-9)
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


# A pressure stop whose pressure has stayed below its highest value for this much strain (the
# volume shrunk by a quarter) is being moved away from: the run ends instead of running on. A
# gas compressed at any rate, and a packing on its way to jamming, raise their pressure within a
# small fraction of it.
STALL_STRAIN = 0.1


class _PressureWatch:
    """Ends a pressure stage (UnreachableStop) that has made no progress for STALL_STRAIN."""

    def __init__(self, sim: Simulation, idx: int, target: float):
        self.idx, self.target = idx, target
        self.best, self.at, self.phi = sum(sim.pressure()), sim.state.strain, sim.state.phi()

    def check(self, sim: Simulation) -> None:
        p = sum(sim.pressure())
        if p > self.best:
            self.best, self.at, self.phi = p, sim.state.strain, sim.state.phi()
        elif sim.state.strain - self.at >= STALL_STRAIN:
            raise UnreachableStop(
                f"protocol.{self.idx}: 'until: pressure = {self.target:g}' is not being "
                f"approached: p has stayed below {self.best:.4g} (its highest, at phi "
                f"{self.phi:.5f}) for a strain of {STALL_STRAIN:g}, to phi "
                f"{sim.state.phi():.5f} and p {p:.4g}; the run ends here")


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
            # a stage that records nothing (a run-in): the next recorded stage starts with a
            # series row and a frame of the state it starts from
            recorded = bool(stage.get("record", True))
            after_unrecorded = k > 0 and not bool(protocol[k - 1].get("record", True))
            grid_frame = every_frame
            if not recorded:
                every_series = every_frame = None
            n_steps = _fixed_steps(kind, target, erate, sim.dt)
            p_target = float(target) if kind == "pressure" else 0.0
            # after the stop, on to the next frame of the grid: the last interval is a full one
            to_grid = bool(stage.get("end_on_frame")) and sink is not None and grid_frame
            if resuming and to_grid and int(resume["n_steps"]) > 0:
                n_steps, p_target = int(resume["n_steps"]), 0.0
            elif kind == "phi" and resuming:
                n_steps = int(resume["n_steps"])
            elif kind == "phi":
                n_steps = _steps_to_phi(idx, float(target), st.phi(), erate, sim.dt)
            if sink is not None and not resuming and recorded:
                if k == 0 or every_series or after_unrecorded:
                    sink.series(sim.observe(erate, idx))
                if (k == 0 and first_frame) or after_unrecorded:
                    sink.frame(sim.frame(idx, "start"))
            if kind == "pressure":
                check_stops([stage], None, sim.dt, None, idx)
            watch = _PressureWatch(sim, idx, p_target) if p_target > 0.0 else None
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
                    n_steps, p_target = done_in_stage + (-done_in_stage) % grid_frame, 0.0
                    status, watch = 0, None
                elif status == 2:
                    break
                if watch is not None:
                    watch.check(sim)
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
            if sink is not None and recorded:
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
