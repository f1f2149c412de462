"""CPU time of the topology of every zoom window of a finished run (diagrams of every frame,
W2 and bottleneck of every consecutive pair), the same work as the workflow's zoom topology
rule, with the W2 part alone, the W2 pairs that ended in exact SSP (the auction's bid
budget ran out) and the ratio to the window of mu = 0.1.

    python benchmarks/bench_zoom_topology.py results/default            # every zoom window
    python benchmarks/bench_zoom_topology.py results/default --rate 1e-06 [--seed 2024]

RESULTS is a preset's folder (its first realisation, or ``--seed``) or one realisation's.
Prints a Markdown table; asserts nothing.
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

import numba
import numpy as np

from packings.analysis.runs import topology_of_run
from packings.topology import distances as dist


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results", type=Path)
    ap.add_argument("--rate", default="1e-06")
    ap.add_argument("--seed", type=int, default=None, help="realisation (default: the first)")
    args = ap.parse_args()
    numba.set_num_threads(1)  # as the workflow's topology rule (threads: 1)
    real = args.results
    if not (real / "sim").is_dir():
        seeds = sorted(real.glob("seed*"))
        if args.seed is None and not seeds:
            raise SystemExit(f"{real}: no sim/ folder and no seed*/ realisation in it")
        real = real / f"seed{args.seed}" if args.seed is not None else seeds[0]
    runs = sorted((real / "sim").glob(f"zoom_mu*_rate{args.rate}.h5"),
                  key=lambda p: float(re.search(r"mu([0-9.e+-]+)_rate", p.name).group(1)))
    dist.wasserstein(np.array([[1.0, 0.0], [0.5, 0.2]]), np.array([[0.9, 0.0]]),
                     method="sparse")  # compile outside the timings
    w2_time = {"t": 0.0, "exact_ssp": 0}
    inner = dist.wasserstein

    def timed(*a, **k):
        t = time.process_time()
        out, info = inner(*a, **k, return_info=True)
        w2_time["t"] += time.process_time() - t
        # the auction's price wars (tied points) hand a pair over to exact SSP
        w2_time["exact_ssp"] += any(n.startswith("auction: certificate not closed")
                                    for n in info.notes)
        return out

    import packings.topology.analysis as analysis
    analysis.wasserstein = timed
    rows = []
    for run in runs:
        mu = float(re.search(r"mu([0-9.e+-]+)_rate", run.name).group(1))
        w2_time["t"], w2_time["exact_ssp"] = 0.0, 0
        t = time.process_time()
        _, d = topology_of_run(run, None, distances=True)
        rows.append((mu, time.process_time() - t, w2_time["t"], len(d), w2_time["exact_ssp"]))
    ref = next((r[1] for r in rows if r[0] == 0.1), float("nan"))
    print("| mu | topology CPU | of it W2 | distance rows | pairs to exact SSP | / mu = 0.1 |")
    print("|---|---|---|---|---|---|")
    for mu, tot, w2, nd, ssp in rows:
        print(f"| {mu:g} | {tot:.1f} s | {w2:.1f} s | {nd} | {ssp} | {tot / ref:.2f} |")


if __name__ == "__main__":
    main()
