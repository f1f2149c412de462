"""How the compiled kernels run: Numba's threading layer, the thread count, the wall time of one
compiled call. Performance only: none of these choices changes a bit of the results.

Threading layer. Numba picks TBB first when a TBB runtime is installed. With Debian's libtbb12
(2021.8) every parallel call of the engine then spins in TBB's scheduler start-up (a 200-particle,
20 000-step run took more than 300 s instead of 0.4 s) and the interpreter spins again at exit in
TBB's finalisation, so the package never lets Numba choose: it asks for OpenMP, and falls back
to Numba's own `workqueue` where no OpenMP runtime loads. `PACKINGS_THREADING_LAYER` (or Numba's
own `NUMBA_THREADING_LAYER`) picks one of `ALLOWED_LAYERS` instead; anything else is refused.
The layer is fixed by the first parallel call of a process, so it is configured when
`packings.dem` is imported.
"""

from __future__ import annotations

import os

import numba

from packings.config import ConfigError

ALLOWED_LAYERS = ("omp", "workqueue")
# tried in this order when nothing is asked for; Numba wants all three named, and since
# `workqueue` always loads, TBB is never reached
DEFAULT_PRIORITY = ("omp", "workqueue", "tbb")
LAYER_VARIABLES = ("PACKINGS_THREADING_LAYER", "NUMBA_THREADING_LAYER")

_requested: tuple[str, str] | None = None  # (variable, value) of a refused request


def requested_layer() -> tuple[str | None, str | None]:
    """(variable, layer) the user asked for through the environment, or (None, None)."""
    for var in LAYER_VARIABLES:
        value = os.environ.get(var, "").strip().lower()
        if value and value != "default":
            return var, value
    return None, None


def configure_threading_layer() -> None:
    """Point Numba at an allowed layer before its first parallel call (idempotent). A request
    for a layer that is not allowed is remembered and refused by `check_threading_layer`."""
    global _requested
    var, value = requested_layer()
    if value in ALLOWED_LAYERS:
        layer = value
    else:
        if value is not None:
            _requested = (var, value)
        layer = "default"
    # both: Numba re-reads its configuration from the environment at times
    os.environ["NUMBA_THREADING_LAYER"] = layer
    os.environ["NUMBA_THREADING_LAYER_PRIORITY"] = " ".join(DEFAULT_PRIORITY)
    numba.config.THREADING_LAYER = layer
    numba.config.THREADING_LAYER_PRIORITY = list(DEFAULT_PRIORITY)


def check_threading_layer() -> None:
    """Refuse, by name, a threading layer the package does not allow."""
    if _requested is not None:
        var, value = _requested
        raise ConfigError(
            f"{var}={value}: threading layer not allowed (allowed: {', '.join(ALLOWED_LAYERS)};"
            " unset it for OpenMP). Numba's TBB layer stalled the engine for minutes per call"
            " and at exit with a system TBB")


def active_layer() -> str:
    """The layer Numba loaded ('' before the first parallel call of the process)."""
    try:
        return str(numba.threading_layer())
    except ValueError:
        return ""


_ceiling: int | None = None


def limit_threads(threads: int | None) -> None:
    """Cap the threads of every later run of this process (a workflow rule given `threads`
    cores); None lifts the cap."""
    global _ceiling
    _ceiling = None if threads is None else max(1, int(threads))


def available_threads() -> int:
    """Threads a run of this process may use: the CPUs it may run on (affinity, SLURM's
    allocation; or NUMBA_NUM_THREADS), under the cap of `limit_threads`."""
    n = int(numba.config.NUMBA_NUM_THREADS)
    return n if _ceiling is None else min(n, _ceiling)


# Below this many particles a second thread does not pay: the fork-join of each parallel region
# costs more than the work it shares (benchmarks/bench_threads.py --crossover; docs/).
TWO_THREADS_MIN_PARTICLES = 2048


def choose_threads(n_particles: int, requested: int | None = None) -> int:
    """Threads for a run of `n_particles`: `requested` (scene `threads:` or `--threads`, capped
    at what is available) when given, else one below `TWO_THREADS_MIN_PARTICLES` and all
    available from there on."""
    available = available_threads()
    if requested is not None:
        requested = int(requested)
        if requested < 1:
            raise ConfigError(f"threads = {requested}: must be >= 1")
        return min(requested, available)
    return 1 if n_particles < TWO_THREADS_MIN_PARTICLES else available


# Wall time one compiled multi-step call aims at: short enough that a signal is answered within
# a second or two at any size (the protocol checks for it between calls), long enough that the
# Python overhead of a call (~0.1 ms) is lost in it.
CALL_WALL_S = 0.5
# assumed cost of a particle-step before one has been measured: several times the measured one
# (~150 ns on one core), so that the first call of a large run is short on a slow machine too
FIRST_CALL_NS_PER_PARTICLE_STEP = 1000.0
MAX_STEPS_PER_CALL = 1 << 20


class CallPlanner:
    """Steps per compiled call from the measured cost of a step, so that one call lasts about
    `wall_s` seconds (performance and responsiveness only: the same bits for any split)."""

    def __init__(self, n_particles: int, wall_s: float = CALL_WALL_S):
        self.wall_s = float(wall_s)
        self.step_s = max(1, n_particles) * FIRST_CALL_NS_PER_PARTICLE_STEP * 1e-9

    def steps(self) -> int:
        return int(min(MAX_STEPS_PER_CALL, max(1, self.wall_s / self.step_s)))

    def record(self, steps: int, seconds: float) -> None:
        """Learn from a call of `steps` steps that took `seconds` (the newest call weighs most:
        the cost changes as the packing densifies and with the machine's load)."""
        if steps <= 0 or seconds <= 0:
            return
        measured = seconds / steps
        # grow at most 4x per call, so that a fast tiny call cannot promise too much
        self.step_s = max(measured, self.step_s / 4.0) if measured < self.step_s else measured


# A second thread pays on a quiet machine, but when other processes want the cores each
# parallel region waits for a time slice of the scheduler (two runs of 4096 particles side by
# side took 4.4x as long as one alone with two threads each). So a run whose thread count was
# not asked for compares, now and then, one call with the other choice (one thread, or all)
# against the current one and keeps the faster.
FIRST_PROBE_S = 0.2
PROBE_EVERY_S = (2.0, 64.0)  # first interval after a switch, longest after confirmations
SWITCH_MARGIN = 0.15  # the other choice must be this much cheaper per step to be taken


_last_choice: dict[int, int] = {}


class ThreadGovernor:
    """Threads for each compiled call: `most` or one, whichever the latest measurements say is
    faster (performance only: the same bits for any thread count); always `most` when not
    `adapt` (a count the user asked for) or when `most` is 1. Also plans the steps of each call
    (a CallPlanner per thread count)."""

    def __init__(self, most: int, n_particles: int, adapt: bool = True, clock=None):
        import time

        self.most = max(1, int(most))
        self.adapt = bool(adapt) and self.most > 1
        self.clock = clock or time.monotonic
        # a run after another in the same process (the preparation, then the run) starts from
        # the choice the last one ended with: the machine's load is what it learnt
        self.current = self.most if _last_choice.get(self.most) is None else _last_choice[self.most]
        self.planners = {t: CallPlanner(n_particles) for t in {1, self.most}}
        self.cost: dict[int, float] = {}
        self.interval = PROBE_EVERY_S[0]
        self.next_probe = self.clock() + FIRST_PROBE_S
        self.probing = False
        self.switches = 0

    def threads(self) -> int:
        """Threads for the next call (the other choice when a probe is due)."""
        if self.adapt and self.current in self.cost and self.clock() >= self.next_probe:
            self.probing = True
            return 1 if self.current == self.most else self.most
        self.probing = False
        return self.current

    def steps(self, threads: int) -> int:
        return self.planners[threads].steps()

    def record(self, threads: int, steps: int, seconds: float) -> None:
        """Learn from a call of `steps` steps with `threads` threads that took `seconds`."""
        self.planners[threads].record(steps, seconds)
        if steps <= 0 or seconds <= 0:
            return
        cost = seconds / steps
        if self.probing and threads != self.current:
            if cost < (1.0 - SWITCH_MARGIN) * self.cost[self.current]:
                self.current = threads
                _last_choice[self.most] = threads
                self.switches += 1
                self.interval = PROBE_EVERY_S[0]
            else:
                self.interval = min(2.0 * self.interval, PROBE_EVERY_S[1])
            self.next_probe = self.clock() + self.interval
            self.probing = False
        self.cost[threads] = cost


# ---- memory ---------------------------------------------------------------------------------
# Resident memory of a run: the interpreter with Numba and the kernels, then per particle its
# state, neighbour rows, pair arrays and one frame's buffers. Fitted above the maximum RSS
# measured by `benchmarks/bench_dem.py --scaling` (478 MB at N = 262 144, 1120 MB at 884 736:
# 1.03 kB per particle over ~210 MB), with a margin for the placement's work arrays.
MEMORY_BASE_BYTES = 300e6
MEMORY_PER_PARTICLE_BYTES = 1200.0


def predicted_memory_bytes(n_particles: int) -> float:
    return MEMORY_BASE_BYTES + MEMORY_PER_PARTICLE_BYTES * n_particles


def _cgroup_room() -> float | None:
    """Memory left under this process's cgroup (v2) limit, if it has one."""
    try:
        with open("/proc/self/cgroup") as fh:
            rel = next((ln.split(":", 2)[2].strip() for ln in fh if ln.startswith("0::")), None)
        if rel is None:
            return None
        base = os.path.join("/sys/fs/cgroup", rel.lstrip("/"))
        with open(os.path.join(base, "memory.max")) as fh:
            limit = fh.read().strip()
        if limit == "max":
            return None
        with open(os.path.join(base, "memory.current")) as fh:
            used = float(fh.read().strip())
        return float(limit) - used
    except (OSError, ValueError, StopIteration):
        return None


def available_memory_bytes() -> float | None:
    """What this process may still allocate: MemAvailable, or less under a cgroup limit (a
    SLURM job's --mem); None where neither can be read."""
    room = []
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    room.append(float(line.split()[1]) * 1024.0)
    except (OSError, ValueError):
        pass
    cgroup = _cgroup_room()
    if cgroup is not None:
        room.append(cgroup)
    return min(room) if room else None


def check_memory(n_particles: int, what: str = "the scene") -> None:
    """Refuse, before anything is allocated, a run whose predicted memory exceeds what the
    machine (or the job's cgroup) has free."""
    need = predicted_memory_bytes(n_particles)
    have = available_memory_bytes()
    if have is not None and need > have:
        raise ConfigError(
            f"{what}: {n_particles} particles need about {need / 2**30:.1f} GiB of memory, "
            f"but {have / 2**30:.1f} GiB is available here; use fewer particles or a machine "
            "(or job request) with more memory")
