"""Threads and processes: where a second thread starts to pay, and what a busy machine costs.

    python benchmarks/bench_threads.py --crossover    # ns per particle-step, 1 against 2 threads,
                                                      # N = 250 ... 8192, gas and jammed states
    python benchmarks/bench_threads.py --side-by-side # two default runs at once on the machine
                                                      # against one alone (wall-time ratio)
    python benchmarks/bench_threads.py --signal       # SIGTERM latency of `packings simulate`

Prints numbers and ratios measured in the same run; asserts nothing. Backs
`packings.dem.runtime.TWO_THREADS_MIN_PARTICLES` and the runtime section of the README.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_dem import jammed_state, make_scene  # noqa: E402

from packings.dem.engine import Simulation, State, run_protocol  # noqa: E402
from packings.dem.prepare import random_placement  # noqa: E402
from packings.dem.runtime import active_layer  # noqa: E402


def gas_state(n: int, phi: float = 0.45, seed: int = 1) -> State:
    """A frictionless packing compressed from random placement to `phi` (below jamming: few
    contacts, the preparation's regime)."""
    st = random_placement(n, 0.5, 1.5, 0.3, seed)
    numba.set_num_threads(1)
    run_protocol(Simulation(make_scene(0.0), st, threads=1),
                 [{"strain_rate": 3e-3, "until": {"phi": phi}}], {}, None)
    return State(x=st.x.copy(), v=st.v.copy(), d=st.d.copy(), box=st.box, box0=st.box)


def crossover(sizes, steps_per_particle: float, repeats: int, mu: float = 0.1) -> list[dict]:
    """Best-of-`repeats` ns per particle-step with 1 and 2 threads, in interleaved rounds."""
    rows = []
    for n in sizes:
        for kind, state in (("gas", gas_state(n)), ("jammed", jammed_state(n))):
            steps = max(200, int(steps_per_particle / n))
            sims = {}
            for threads in (1, 2):
                st = State(x=state.x.copy(), v=state.v.copy(), d=state.d, box=state.box,
                           box0=state.box0)
                sims[threads] = Simulation(make_scene(mu), st, threads=threads)
                sims[threads].advance(20, 1e-5)
            walls: dict[int, list[float]] = {1: [], 2: []}
            for _ in range(repeats):
                for threads, sim in sims.items():
                    numba.set_num_threads(threads)
                    t0 = time.perf_counter()
                    sim.advance(steps, 1e-5)
                    walls[threads].append(time.perf_counter() - t0)
            ns = {t: 1e9 * min(w) / (n * steps) for t, w in walls.items()}
            row = {"n": n, "state": kind, "phi": state.phi(), "steps": steps, "mu": mu,
                   "ns_1": ns[1], "ns_2": ns[2], "speedup": ns[1] / ns[2]}
            rows.append(row)
            print(f"N={n:>6d} {kind:<6s} phi={row['phi']:.3f} mu={mu}: 1 thread {ns[1]:7.1f} ns, "
                  f"2 threads {ns[2]:7.1f} ns: x{row['speedup']:.2f}", flush=True)
    return rows


SCENE = """particles: {{count: {n}, diameter_min: 0.5, diameter_max: 1.5, seed: 3}}
initial: {{phi: 0.5}}
contact: {{mu: 0.1}}
protocol:
  - {{strain_rate: 1.0e-4, until: {{steps: {steps}}}}}
output: {{series_every: {{steps: 1000}}, frames_every: {{steps: {frames}}}}}
"""


def _simulate_cmd(scene: Path, out: Path) -> list[str]:
    return [sys.executable, "-m", "packings.cli", "simulate", str(scene), "-o", str(out), "-q"]


def side_by_side(n: int, steps: int, repeats: int) -> dict:
    """Wall time of two `packings simulate` runs started together (default threads) over that
    of one run alone, best of `repeats` (whole processes: start-up, preparation, run)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scene = tmp / "scene.yaml"
        scene.write_text(SCENE.format(n=n, steps=steps, frames=steps))

        def run(count: int) -> float:
            for k in range(count):
                (tmp / f"r{k}.h5").unlink(missing_ok=True)
            t0 = time.perf_counter()
            procs = [subprocess.Popen(_simulate_cmd(scene, tmp / f"r{k}.h5"),
                                      stdout=subprocess.DEVNULL) for k in range(count)]
            walls = []
            for p in procs:
                p.wait()
                walls.append(time.perf_counter() - t0)
                if p.returncode != 0:
                    raise RuntimeError(f"packings simulate exited {p.returncode}")
            return max(walls)

        run(1)  # compile (cached on disk) and warm the file cache
        alone = min(run(1) for _ in range(repeats))
        pair = min(run(2) for _ in range(repeats))
    row = {"n": n, "steps": steps, "alone_s": alone, "side_by_side_s": pair,
           "ratio": pair / alone}
    print(f"N={n:>6d}, {steps} steps: one run alone {alone:.2f} s, two side by side "
          f"{pair:.2f} s: x{row['ratio']:.2f}", flush=True)
    return row


def signal_latency(n: int, after_s: float, where: str) -> dict:
    """Seconds from SIGTERM to the exit of `packings simulate`, its exit code and whether the
    checkpoint is on disk. `where`: 'run' (a scene started from a prepared state) or
    'preparation' (the random start)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scene = tmp / "scene.yaml"
        scene.write_text(SCENE.format(n=n, steps=10**9, frames=10**8))
        out = tmp / "run.h5"
        log = open(tmp / "log", "w")  # noqa: SIM115
        p = subprocess.Popen(_simulate_cmd(scene, out)[:-1], stderr=log, stdout=log)
        marker = "effects:" if where == "run" else "preparing"
        t_start = time.perf_counter()
        while marker not in (tmp / "log").read_text():
            if p.poll() is not None:
                raise RuntimeError((tmp / "log").read_text())
            time.sleep(0.05)
        time.sleep(after_s)
        t0 = time.perf_counter()
        p.send_signal(signal.SIGTERM)
        rc = p.wait()
        latency = time.perf_counter() - t0
        ckpt = any(q.name.endswith(".ckpt") for q in tmp.iterdir())
        log.close()
    row = {"n": n, "where": where, "after_s": after_s, "latency_s": latency, "rc": rc,
           "checkpoint": ckpt, "since_start_s": t0 - t_start}
    print(f"N={n:>8d} SIGTERM {after_s:.0f} s into the {where}: exit {rc} after {latency:.2f} s, "
          f"checkpoint {'on disk' if ckpt else 'missing'}", flush=True)
    return row


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--crossover", action="store_true")
    ap.add_argument("--side-by-side", action="store_true")
    ap.add_argument("--signal", action="store_true")
    ap.add_argument("--sizes", type=int, nargs="*", default=[250, 500, 1000, 2048, 4096, 8192])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args()
    print(f"# threading layer: {os.environ.get('NUMBA_THREADING_LAYER')}, "
          f"{numba.config.NUMBA_NUM_THREADS} threads available", flush=True)
    out: dict = {}
    if args.crossover:
        out["crossover"] = crossover(args.sizes, 2e7, args.repeats)
        print(f"# layer loaded: {active_layer()}")
    if args.side_by_side:
        out["side_by_side"] = [side_by_side(200, 20000, args.repeats),
                               side_by_side(4096, 30000, args.repeats)]
    if args.signal:
        out["signal"] = [signal_latency(4096, 25.0, "run"),
                         signal_latency(1_000_000, 5.0, "preparation"),
                         signal_latency(1_000_000, 40.0, "preparation")]
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    if not out:
        ap.print_help()


if __name__ == "__main__":
    main()
