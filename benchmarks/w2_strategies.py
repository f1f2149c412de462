"""What each strategy of the W2 solver saves: the W2 time of every consecutive-frame pair of a
preset's zoom windows (every mu, the base zoom rate) and of bench_topology's pairs, with the
solver as it is and with one strategy switched off at a time (`packings.topology.w2.Tuning`).

    python benchmarks/w2_strategies.py results/default [--seed 2024] [--threads 1]
        [--bench-sizes 5000 20000] [--every K] [--rounds R] [--set NAME=V1,V2 ...]

Every variant is exact (the values are checked against the solver as it is, 1e-9); only the
time differs. Prints one row per variant: total seconds over the windows and over the benchmark
pairs, and the share of the as-is time the strategy saves. With ``--set``, the variants are
instead the tuning constant NAME at each value (``--set k=8,16 --set small=200,500``; with
``small`` swept, the window pairs include those POT takes). Asserts nothing.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numba

from packings.topology import wasserstein
from packings.topology.w2 import TUNING

sys.path.insert(0, str(Path(__file__).parent))  # bench_topology, zoom_pairs

VARIANTS = {
    "as is": {},
    "no line arcs": {"line_ranks": -1},
    "no auction (SSP alone, no budget)": {"ssp_budget": 1e12, "race_nodes": 10**12},
    "no SSP first (auction first)": {"ssp_budget": 0.0, "race_nodes": 10**12},
    "no locality check (SSP under budget, then auction)": {"race_nodes": 10**12},
    "no widening": {"widen": 1},
    "no column generation inside the warm auction": {"cg_every": 1e300},
}


def window_pairs(results: Path, seed: str | None, smallest: int = TUNING.small, every: int = 1):
    """The zoom windows' pairs of more than `smallest` points in all, of every `every`-th pair
    of frames: (mu, a, b)."""
    from zoom_pairs import zoom_window_pairs

    return [(mu, a, b) for mu, a, b in zoom_window_pairs(results, seed, every)
            if len(a) + len(b) > smallest]


def bench_pairs(sizes):
    from bench_topology import cases

    for size in sizes:
        for kind, a, b in cases(size):
            yield f"{kind} {size}", a, b


def timed(pairs, tuning):
    total, values = 0.0, []
    for _, a, b in pairs:
        t0 = time.perf_counter()
        values.append(wasserstein(a, b, tuning=tuning))
        total += time.perf_counter() - t0
    return total, values


def sweep(settings: list[str]) -> dict[str, dict]:
    """``["k=8,16"]`` -> {"as is": {}, "k=8": {"k": 8}, "k=16": {"k": 16}}."""
    out: dict[str, dict] = {"as is": {}}
    for item in settings:
        name, _, values = item.partition("=")
        if not hasattr(TUNING, name):
            raise SystemExit(f"--set {item}: no tuning constant {name!r}")
        kind = type(getattr(TUNING, name))
        for v in values.split(","):
            out[f"{name}={v}"] = {name: kind(float(v)) if kind is int else kind(v)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("results", type=Path)
    ap.add_argument("--seed", default=None)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--bench-sizes", type=int, nargs="*", default=[5000, 20000])
    ap.add_argument("--every", type=int, default=1, help="every K-th pair of frames only")
    ap.add_argument("--rounds", type=int, default=1, help="rounds of all variants in turn")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=V1,V2",
                    help="time the tuning constant NAME at each value instead of the strategies")
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    variants = sweep(args.set) if args.set else VARIANTS
    smallest = 0 if any(s.split("=")[0] == "small" for s in args.set) else TUNING.small
    windows = window_pairs(args.results, args.seed, smallest, args.every)
    bench = list(bench_pairs(args.bench_sizes))
    for change in variants.values():  # compile every path, warm the caches
        timed(windows[:20] + bench[:3], replace(TUNING, **change))
    # the first full pass over the pairs runs 5-15 % slower whatever the variant: not timed
    timed(windows, TUNING)
    timed(bench, TUNING)
    print(f"# {len(windows)} window pairs (sparse solvers), {len(bench)} benchmark pairs, "
          f"{args.threads} thread(s), {args.rounds} round(s) of all variants in turn, "
          "best of the rounds", flush=True)
    best, values = {}, {}
    for _ in range(args.rounds):  # interleaved: the VM's drift spreads over every variant
        for name, change in variants.items():
            t = replace(TUNING, **change)
            tw, vw = timed(windows, t)
            tb, vb = timed(bench, t)
            old = best.get(name, (math.inf, math.inf))
            best[name] = (min(old[0], tw), min(old[1], tb))
            values[name] = vw + vb
    base, ref = best["as is"], values["as is"]
    for name in variants:
        tw, tb = best[name]
        ok = all(math.isclose(x, y, rel_tol=1e-9) for x, y in zip(values[name], ref,
                 strict=True))
        print(f"{name:52} windows {tw:7.2f} s ({tw / base[0] - 1:+6.1%})  "
              f"benchmark {tb:7.2f} s ({tb / max(base[1], 1e-300) - 1:+6.1%})  "
              f"{'values equal' if ok else 'VALUES DIFFER'}", flush=True)


if __name__ == "__main__":
    main()
