"""DEM throughput: particle-steps per second on a jammed packing (phi ~ 0.70).

    python benchmarks/bench_dem.py                 # N = 4096, mu = 0 and 0.1, 1 and 2 threads
                                                   # (--repeats=5 interleaved rounds, best kept)
    python benchmarks/bench_dem.py --scaling       # cost per particle-step, N = 1000 ... 884736
                                                   # (sizes swept --rounds=2 times, best kept)
    python benchmarks/bench_dem.py --rows          # plain against two-part list rows,
                                                   # N = 1000, 2048, 4096 (the size rule)
    python benchmarks/bench_dem.py --quick         # smaller, for a smoke check

Prints numbers (and ratios against the mu = 0.1 single-thread baseline measured in the same run);
it asserts nothing. Jammed states are prepared once and cached under benchmarks/.cache/.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

import numba
import numpy as np

from packings.dem.engine import Simulation, State, run_protocol, use_split_rows
from packings.dem.prepare import numbering_curve, random_placement
from packings.dem.scene import load_scene

CACHE = Path(__file__).resolve().parent / ".cache"


def make_scene(mu: float):
    return load_scene({
        "box": {"length": 10.0},
        "initial": {"file": "unused.csv"},
        "contact": {"kn": 1.0, "gamma_n": 0.025, "kt": 0.2, "gamma_t": 0.005, "mu": mu},
        "background": {"gamma_b": 0.0025, "gamma_br": 0.0005},
        "time_step": {"fraction_of_tc": 0.02},
        "protocol": [{"strain_rate": 0.0, "until": {"steps": 1}}],
    })


def jammed_state(n: int, phi: float = 0.70, seed: int = 1) -> State:
    CACHE.mkdir(exist_ok=True)
    path = CACHE / f"jammed_n{n}_phi{phi}_s{seed}_{numbering_curve(n)}.npz"
    if path.exists():
        z = np.load(path)
        return State(x=z["x"], v=z["v"], d=z["d"], box=float(z["box"]), box0=float(z["box"]))
    t0 = time.perf_counter()
    st = random_placement(n, 0.5, 1.5, 0.3, seed)
    sim = Simulation(make_scene(0.0), st)
    run_protocol(sim, [{"strain_rate": 3e-3, "until": {"phi": 0.6}},
                       {"strain_rate": 1e-3, "until": {"phi": phi}},
                       {"strain_rate": 0.0, "until": {"duration": 50.0}}], {}, None)
    np.savez(path, x=st.x, v=st.v, d=st.d, box=st.box)
    print(f"# prepared N={n} phi={st.phi():.4f} in {time.perf_counter() - t0:.1f} s",
          file=sys.stderr)
    return State(x=st.x.copy(), v=st.v.copy(), d=st.d.copy(), box=st.box, box0=st.box)


def tiled_state(base: State, reps: int) -> State:
    """reps^3 periodic copies of a jammed box: an equally jammed box of reps^3 N particles
    (preparing 1e6 particles by compression would take hours here), renumbered as
    `random_placement` numbers a fresh packing of that size (`spatial_order`: Morton below
    65 536 particles, cell-lexicographic from there on)."""
    from packings.dem.prepare import spatial_order

    shifts = np.array([(a, b, c) for a in range(reps) for b in range(reps) for c in range(reps)],
                      dtype=np.float64) * base.box
    x = (base.x[None, :, :] + shifts[:, None, :]).reshape(-1, 3)
    v = np.tile(base.v, (reps**3, 1))
    d = np.tile(base.d, reps**3)
    box = base.box * reps
    perm = spatial_order(x, box)
    return State(x=np.ascontiguousarray(x[perm]), v=v[perm].copy(), d=d[perm].copy(), box=box,
                 box0=box)


def throughput(state: State, mu: float, threads: int, steps: int, rate: float = 1e-6,
               repeats: int = 3):
    """Best of `repeats` timed runs of `steps` steps (the VM's timings scatter by ~5 %)."""
    numba.set_num_threads(threads)
    st = State(x=state.x.copy(), v=state.v.copy(), d=state.d, box=state.box, box0=state.box0)
    t0 = time.perf_counter()
    sim = Simulation(make_scene(mu), st)
    sim.advance(20, rate)  # warm-up (and compile, cached on disk after the first run)
    setup = time.perf_counter() - t0
    best = None
    for _ in range(repeats):
        rebuilds0 = sim.rebuilds
        c0 = time.process_time()
        t0 = time.perf_counter()
        sim.advance(steps, rate)  # the production path: many steps in compiled code
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0
        if best is None or wall < best[0]:
            best = (wall, cpu, sim.rebuilds - rebuilds0)
    wall, cpu, rebuilds = best
    return {"n": st.n, "mu": mu, "threads": threads, "steps": steps,
            "wall_s": wall, "cpu_s": cpu, "setup_s": setup,
            "particle_steps_per_s": st.n * steps / wall,
            "ns_per_particle_step": 1e9 * wall / (st.n * steps),
            "pairs_per_particle": sim.nj.shape[0] / st.n, "rebuilds": rebuilds}


@numba.njit(parallel=True, cache=True)
def _compute_units(units, iters):
    """`units` independent register-only work units (8 multiply-add chains each): what two
    cores give when nothing is shared, the machine's own ceiling for the thread ratio."""
    out = np.zeros(units)
    for u in numba.prange(units):
        a0 = 1.0 + u; a1 = 2.0; a2 = 3.0; a3 = 4.0; a4 = 5.0; a5 = 6.0; a6 = 7.0; a7 = 8.0  # noqa: E702
        for _ in range(iters):
            a0 = a0 * 0.9999999 + 1e-9; a1 = a1 * 0.9999999 + 1e-9  # noqa: E702
            a2 = a2 * 0.9999999 + 1e-9; a3 = a3 * 0.9999999 + 1e-9  # noqa: E702
            a4 = a4 * 0.9999999 + 1e-9; a5 = a5 * 0.9999999 + 1e-9  # noqa: E702
            a6 = a6 * 0.9999999 + 1e-9; a7 = a7 * 0.9999999 + 1e-9  # noqa: E702
        out[u] = a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7
    return out


def machine_thread_ratio(threads: int, seconds: float = 0.2) -> float:
    """Wall time of `threads` compute units on 1 thread over that on `threads` threads."""
    iters = max(1, int(seconds * 1.5e8))
    walls = []
    for t in (1, threads):
        numba.set_num_threads(t)
        _compute_units(threads, 1000)
        t0 = time.perf_counter()
        _compute_units(threads, iters)
        walls.append(time.perf_counter() - t0)
    return walls[0] / walls[1]


def interleaved_throughput(state: State, configs, steps: int, repeats: int, rate: float = 1e-6):
    """Throughput of each (mu, threads) configuration, one simulation per configuration (all from
    the same state), timed in `repeats` interleaved rounds of `steps` steps: every round runs each
    configuration once, so a burst of load on the machine spoils one round of one configuration,
    not the comparison, and the simulations age in step. The best round is reported (and the
    median)."""
    sims = []
    for mu, threads in configs:
        numba.set_num_threads(threads)
        st = State(x=state.x.copy(), v=state.v.copy(), d=state.d, box=state.box, box0=state.box0)
        t0 = time.perf_counter()
        sim = Simulation(make_scene(mu), st)
        sim.advance(20, rate)  # warm-up (and compile, cached on disk after the first run)
        sims.append((sim, time.perf_counter() - t0))
    runs: list[list[tuple[float, float, int]]] = [[] for _ in configs]
    threads_max = max(t for _, t in configs)
    machine = []
    for _ in range(repeats):
        if threads_max > 1:
            machine.append(machine_thread_ratio(threads_max))
        for c, (_mu, threads) in enumerate(configs):
            numba.set_num_threads(threads)
            sim = sims[c][0]
            rebuilds0 = sim.rebuilds
            c0 = time.process_time()
            t0 = time.perf_counter()
            sim.advance(steps, rate)  # the production path: many steps in compiled code
            wall = time.perf_counter() - t0
            runs[c].append((wall, time.process_time() - c0, sim.rebuilds - rebuilds0))
    rows = []
    for c, (mu, threads) in enumerate(configs):
        sim, setup = sims[c]
        wall, cpu, rebuilds = min(runs[c])
        median = float(np.median([r[0] for r in runs[c]]))
        n = sim.state.n
        rows.append({"n": n, "mu": mu, "threads": threads, "steps": steps, "repeats": repeats,
                     "wall_s": wall, "cpu_s": cpu, "setup_s": setup,
                     "particle_steps_per_s": n * steps / wall,
                     "ns_per_particle_step": 1e9 * wall / (n * steps),
                     "median_ns_per_particle_step": 1e9 * median / (n * steps),
                     "pairs_per_particle": sim.nj.shape[0] / n, "rebuilds": rebuilds,
                     "fused_sweep": bool(sim.fused), "round_walls_s": [r[0] for r in runs[c]],
                     "round_rebuilds": [r[2] for r in runs[c]], "machine_thread_ratio": machine})
    return rows


def row_layouts(sizes, steps: int, repeats: int, rate: float = 1e-6) -> list[dict]:
    """Plain rows (one sorted part, plain kernel) against two-part rows at each size, mu = 0.1,
    one thread: two simulations from the same jammed state, timed in `repeats` alternating
    rounds. Backs `plan.SPLIT_ROWS_MIN_PARTICLES` (the same bits either way)."""
    numba.set_num_threads(1)
    rows = []
    for n in sizes:
        state = jammed_state(n)
        sims = {}
        for split in (False, True):
            st = State(x=state.x.copy(), v=state.v.copy(), d=state.d, box=state.box,
                       box0=state.box0)
            sims[split] = Simulation(make_scene(0.1), st, split_rows=split)
            sims[split].advance(20, rate)  # warm-up (and compile)
        walls: dict[bool, list[float]] = {False: [], True: []}
        for _ in range(repeats):
            for split, sim in sims.items():
                t0 = time.perf_counter()
                sim.advance(steps, rate)
                walls[split].append(time.perf_counter() - t0)
        ns = {split: [1e9 * w / (n * steps) for w in ws] for split, ws in walls.items()}
        row = {"n": n, "steps": steps, "repeats": repeats,
               "plain_ns": min(ns[False]), "split_ns": min(ns[True]),
               "plain_median_ns": float(np.median(ns[False])),
               "split_median_ns": float(np.median(ns[True])),
               "size_rule_splits": use_split_rows(n)}
        rows.append(row)
        print(f"N={n:>5d} mu=0.1 1 thread: plain rows {row['plain_ns']:.1f} ns (median "
              f"{row['plain_median_ns']:.1f}), two-part rows {row['split_ns']:.1f} ns (median "
              f"{row['split_median_ns']:.1f}): x{row['plain_ns'] / row['split_ns']:.3f} "
              f"(size rule: {'two-part' if row['size_rule_splits'] else 'plain'})", flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=4096)
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--scaling", action="store_true")
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--rows", action="store_true",
                    help="plain against two-part list rows at N = 1000, 2048, 4096")
    ap.add_argument("--rounds", type=int, default=2, help="--scaling: sweeps over N (best kept)")
    ap.add_argument("--repeats", type=int, default=5,
                    help="N = 4096: interleaved timed rounds per configuration (best reported)")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = ap.parse_args()
    rows = []
    max_threads = min(2, numba.config.NUMBA_NUM_THREADS)
    t0 = time.perf_counter()
    from packings.dem.kernels import compile_kernels

    for mu in (0.0, 0.1):
        compile_kernels(make_scene(mu).effects)
    print(f"# kernel import/compile: {time.perf_counter() - t0:.2f} s (cached on disk after "
          "the first run)")
    if args.rows:
        sizes = (1000,) if args.quick else (1000, 2048, 4096)
        rows = row_layouts(sizes, 200 if args.quick else args.steps, args.repeats)
    elif args.scaling:
        # N = 1000, then 4096 * reps^3: 4096 ... 884736 (about 1e6). The sizes are swept
        # `--rounds` times in turn and each size keeps its best round: a burst of load on the
        # machine then spoils one round of one size, not the comparison.
        reps_list = [0, 1, 2, 4, 6] if not args.quick else [1, 2]
        base = jammed_state(4096)
        best: dict[int, dict] = {}
        peak_rss: dict[int, float] = {}  # after each size of the first round (sizes ascend)
        for rnd in range(args.rounds):
            for reps in reps_list:
                st = jammed_state(1000) if reps == 0 else base if reps == 1 else tiled_state(base, reps)
                n = st.n
                # at least 100 steps per compiled call: production calls `advance` once per
                # output interval (~900 steps in the default preset), and each call packs and
                # unpacks the sweep records (~57 ns per particle at N = 262144)
                steps = max(100, int(2e7 / n)) if not args.quick else 200
                row = throughput(st, 0.1, 1, steps)
                row["max_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
                row["round"] = rnd
                rows.append(row)
                print(f"round {rnd + 1}/{args.rounds} N={n:>8d} mu=0.1 1 thread: "
                      f"{row['ns_per_particle_step']:.1f} ns/particle-step"
                      f"  {row['particle_steps_per_s']:.3g} particle-steps/s"
                      f"  max RSS {row['max_rss_mb']:.0f} MB", flush=True)
                if rnd == 0:
                    peak_rss[n] = row["max_rss_mb"]
                if n not in best or row["ns_per_particle_step"] < best[n]["ns_per_particle_step"]:
                    best[n] = row
                del st
        ref = best[4096]["ns_per_particle_step"] if 4096 in best else None
        low = min(r["ns_per_particle_step"] for r in best.values())
        print(f"best of {args.rounds} round(s) per N:")
        for n, r in sorted(best.items()):
            vs = f"cost ratio vs N=4096: {r['ns_per_particle_step'] / ref:.2f}, " if ref else ""
            print(f"  N={n:>8d}: {r['ns_per_particle_step']:.1f} ns, {vs}"
                  f"vs the cheapest N: {r['ns_per_particle_step'] / low:.2f}")
        print(f"  spread over N (max/min cost per particle-step): "
              f"{max(r['ns_per_particle_step'] for r in best.values()) / low:.2f}")
        # memory: the process's peak after each size grows with the largest state so far
        print("  max RSS after each size of the first round (MB): " + ", ".join(
            f"N={n}: {mb:.0f}" for n, mb in sorted(peak_rss.items())))
    else:
        n = 1000 if args.quick else args.n
        st = jammed_state(n)
        steps = 300 if args.quick else args.steps
        configs = [(mu, threads) for mu in (0.1, 0.0) for threads in sorted({1, max_threads})]
        rows = interleaved_throughput(st, configs, steps, args.repeats)
        for row in rows:
            print(f"N={n} phi={st.phi():.3f} mu={row['mu']:<4} threads={row['threads']}: "
                  f"{row['particle_steps_per_s']:.3g} particle-steps/s "
                  f"({row['ns_per_particle_step']:.0f} ns; median of {args.repeats} "
                  f"{row['median_ns_per_particle_step']:.0f} ns), cpu/wall "
                  f"{row['cpu_s'] / row['wall_s']:.2f}, pairs/particle "
                  f"{row['pairs_per_particle']:.1f}, rebuilds {row['rebuilds']}", flush=True)
        base = rows[0]
        for r in rows:
            print(f"  mu={r['mu']:<4} threads={r['threads']}: "
                  f"x{r['particle_steps_per_s'] / base['particle_steps_per_s']:.2f} vs mu=0.1, "
                  f"1 thread (best runs; medians: "
                  f"x{base['median_ns_per_particle_step'] / r['median_ns_per_particle_step']:.2f})")
        # 1 and 2 threads run the same trajectory bit for bit (same rebuilds in the same
        # rounds): the round-by-round ratio is a paired comparison, robust to the state ageing
        for mu in (0.1, 0.0):
            one = [r for r in rows if r["mu"] == mu and r["threads"] == 1]
            two = [r for r in rows if r["mu"] == mu and r["threads"] > 1]
            if one and two:
                ratios = [a / b for a, b in zip(one[0]["round_walls_s"], two[0]["round_walls_s"],
                                                strict=True)]
                print(f"  mu={mu:<4} {two[0]['threads']} threads vs 1, round by round: median "
                      f"x{float(np.median(ratios)):.2f} (x{min(ratios):.2f} ... x{max(ratios):.2f};"
                      f" rebuilds per round {one[0]['round_rebuilds']})")
                print("    per round: " + ", ".join(
                    f"x{r:.2f}" for r in ratios))
        machine = rows[0]["machine_thread_ratio"]
        if machine:
            print("  the machine itself, register-only work units on 2 threads vs 1, per round: "
                  + ", ".join(f"x{r:.2f}" for r in machine)
                  + " (below x2: the other core was busy with something else)")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))
    print(f"# machine: {os.cpu_count()} cpus; numba {numba.__version__}")


if __name__ == "__main__":
    main()
