"""Benchmark of packings.topology: diagram construction and W2 (sparse exact vs POT).

    python benchmarks/bench_topology.py            # 500, 2000, 5000, 20000 points
    python benchmarks/bench_topology.py --sizes 500 2000 --no-pot-above 2500

Synthetic packing-like frames: random 3D contact graph (periodic box, ~7 contacts per
node, Gamma(1.5) forces of mean 1); its beta1 diagram is "frame A".  "Consecutive": the
same network with every force perturbed by 1 % and 10 contacts removed + 10 added.
"Independent": a second network with another seed.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from packings.topology import diagrams, wasserstein
from packings.topology.distances import _w2_pot
from packings.topology.synthetic import perturb_network, random_contact_network

BETA1_PER_PARTICLE = 0.72  # beta1 points per particle for these networks


def _best(f, reps):
    best, out = np.inf, None
    for _ in range(reps):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def bench_construction(n=4096, reps=5):
    i, j, fn, _ = random_contact_network(n, seed=1)
    for flag in (True, False):
        t, d = _best(lambda fl=flag: diagrams(i, j, fn, flag=fl), reps)
        print(
            f"diagrams N={n} contacts={i.size} flag={flag!s:5}: {1e3 * t:7.1f} ms  "
            f"(beta0 {len(d[0])} pts, beta1 {len(d[1])} pts)"
        )


def bench_w2(size, pot_max, reps=2):
    n_part = int(round(size / BETA1_PER_PARTICLE))
    i, j, fn, _ = random_contact_network(n_part, seed=10 + size)
    a = diagrams(i, j, fn)[1]
    i2, j2, w2 = perturb_network(i, j, fn, rel=0.01, n_change=10, seed=20 + size)
    b_next = diagrams(i2, j2, w2)[1]
    k, l, fk, _ = random_contact_network(n_part, seed=30 + size)
    b_ind = diagrams(k, l, fk)[1]
    exact = {}
    for kind, b in (("consecutive", b_next), ("independent", b_ind)):
        if kind == "independent" and len(a) + len(b) > 2 * pot_max:
            print(
                f"W2 independent n={len(a):6d}: skipped - unrelated diagrams this large have a "
                "non-local matching: the sparse solver needs several widening rounds (about "
                "270 s measured once here) and POT's dense matrix is too large"
            )
            continue
        ts, (vs, info) = _best(
            lambda b=b: wasserstein(a, b, method="sparse", return_info=True), reps
        )
        line = (
            f"W2 {kind:11} n={len(a):6d} m={len(b):6d}: sparse {ts:8.3f} s "
            f"[{info.method}, rounds={info.rounds}, cert. gap on W2^2 {info.gap_bound:.1e}]"
        )
        if len(a) + len(b) <= 2 * pot_max:
            tp, vp = _best(lambda b=b: _w2_pot(a, b), 1)
            err = abs(vs - vp) / vp
            line += f" | POT {tp:8.3f} s | speed-up {tp / ts:6.1f}x | rel.err {err:.1e}"
        else:
            line += (
                " | POT skipped: dense (n+1)x(m+1) cost matrix "
                f"{8 * (len(a) + 1) * (len(b) + 1) / 1e9:.1f} GB per array and "
                "super-quadratic time (minutes); the sparse value is certified exact"
                f" (proven lower bound {info.lower_bound:.12g} vs value {vs:.12g})"
            )
        exact[kind] = vs
        print(line, flush=True)
    # approximate mode: rtol = 1e-3 on W2^2 (W2 within 0.05 %)
    ta, (va, ia) = _best(
        lambda: wasserstein(a, b_next, method="sparse", rtol=1e-3, return_info=True), reps
    )
    print(
        f"W2 approx rtol=1e-3  n={len(a):6d}: {ta:8.3f} s  value {va:.10g}  "
        f"proven rel. error <= {(va - ia.lower_bound) / va:.1e}  "
        f"actual vs exact {abs(va - exact['consecutive']) / exact['consecutive']:.1e}",
        flush=True,
    )


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[500, 2000, 5000, 20000])
    ap.add_argument("--no-pot-above", type=int, default=6000, dest="pot_max")
    args = ap.parse_args()
    # warm up the Numba kernels (cached on disk after the first run)
    wasserstein(np.array([[1.0, 0.0], [0.5, 0.2]]), np.array([[0.9, 0.0]]), method="sparse")
    bench_construction()
    for size in args.sizes:
        bench_w2(size, args.pot_max)


if __name__ == "__main__":
    main()
