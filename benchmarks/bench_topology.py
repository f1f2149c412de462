"""Benchmark of packings.topology: diagram construction and W2 (sparse exact vs POT vs hera).

    python benchmarks/bench_topology.py                      # 500, 2000, 5000, 20000 points
    python benchmarks/bench_topology.py --sizes 2000 5000 --no-pot-above 6000

Synthetic packing-like frames (``packings.topology.synthetic``), three pairs per size:

* "consecutive": beta1 diagram of a random 3D contact network (periodic box, ~7 contacts
  per node, Gamma(1.5) forces of mean 1) against the same network with every force
  perturbed by 1 % and 10 contacts removed + 10 added (a local matching);
* "perturbed": beta0 diagrams of one network and of the same network with every force
  multiplied by a log-normal factor of 10 % spread (exp(0.1 N(0, 1))); the matching is
  not local;
* "independent": beta1 diagrams of two networks with different seeds.

Every line gives ours (``wasserstein``, exact with a dual certificate), POT (dense exact,
the reference; skipped above ``--no-pot-above`` points per diagram) and GUDHI's hera
(``gudhi.hera.wasserstein_distance``, auction, relative error ``delta`` = 0.01) measured
back to back in the same run, with ratios and relative errors against POT.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from packings.topology import diagrams, wasserstein
from packings.topology.synthetic import perturb_network, random_contact_network
from packings.topology.w2.points import w2_pot as _w2_pot

BETA1_PER_PARTICLE = 0.72  # beta1 points per particle for these networks
BETA0_PER_PARTICLE = 0.256  # beta0 points per particle (flag complex)


def _best(f, reps):
    best, out = np.inf, None
    for _ in range(reps):
        t = time.perf_counter()
        out = f()
        best = min(best, time.perf_counter() - t)
    return best, out


def _hera(a, b, delta=0.01):
    from gudhi.hera import wasserstein_distance

    return float(wasserstein_distance(np.ascontiguousarray(a[:, ::-1]),
                                      np.ascontiguousarray(b[:, ::-1]), order=2.0,
                                      internal_p=2.0, delta=delta))


def _path(info):
    """Which solver gave the value: SSP (local matching), auction (non-local) or POT."""
    if info.method != "sparse":
        return info.method
    if any(n.startswith("auction: certificate not closed") for n in info.notes):
        return "ssp after auction"
    # the auction: SSP's budget ran out, or the auction's locality check found the pair
    # not local (then SSP's attempt is left out of the record)
    return "auction" if any("work budget" in n or "not local" in n for n in info.notes) else "ssp"


def bench_construction(n=4096, reps=5):
    i, j, fn, _ = random_contact_network(n, seed=1)
    for flag in (True, False):
        t, d = _best(lambda fl=flag: diagrams(i, j, fn, flag=fl), reps)
        print(
            f"diagrams N={n} contacts={i.size} flag={flag!s:5}: {1e3 * t:7.1f} ms  "
            f"(beta0 {len(d[0])} pts, beta1 {len(d[1])} pts)"
        )


def cases(size):
    """The three diagram pairs of one size."""
    n1 = int(round(size / BETA1_PER_PARTICLE))
    i, j, fn, _ = random_contact_network(n1, seed=10 + size)
    a = diagrams(i, j, fn)[1]
    i2, j2, w2 = perturb_network(i, j, fn, rel=0.01, n_change=10, seed=20 + size)
    yield "consecutive", a, diagrams(i2, j2, w2)[1]
    n0 = int(round(size / BETA0_PER_PARTICLE))
    i, j, fn, _ = random_contact_network(n0, seed=40 + size)
    rng = np.random.default_rng(50 + size)
    fn2 = fn * np.exp(0.1 * rng.standard_normal(fn.size))
    yield "perturbed", diagrams(i, j, fn)[0], diagrams(i, j, fn2)[0]
    k, l, fk, _ = random_contact_network(n1, seed=30 + size)
    yield "independent", a, diagrams(k, l, fk)[1]


def bench_w2(size, pot_max, reps=2):
    for kind, a, b in cases(size):
        ts, (vs, info) = _best(lambda a=a, b=b: wasserstein(a, b, return_info=True), reps)
        th, vh = _best(lambda a=a, b=b: _hera(a, b), 1)
        line = (
            f"W2 {kind:11} n={len(a):6d} m={len(b):6d}: ours {ts:7.3f} s "
            f"[{_path(info)}, rounds={info.rounds}, cert. gap on W2^2 {info.gap_bound:.1e}]"
            f" | hera {th:7.3f} s (rel.dev. {abs(vh - vs) / vs:.1e})"
        )
        if max(len(a), len(b)) <= pot_max:
            tp, vp = _best(lambda a=a, b=b: _w2_pot(a, b), 1)
            err = abs(vs - vp) / vp
            line += (f" | POT {tp:7.3f} s | ours/POT speed-up {tp / ts:6.1f}x "
                     f"hera/POT {tp / th:5.1f}x | ours rel.err vs POT {err:.1e}")
        else:
            line += (
                " | POT skipped: dense (n+1)x(m+1) cost matrix "
                f"{8 * (len(a) + 1) * (len(b) + 1) / 1e9:.1f} GB; ours certified "
                f"(proven lower bound {info.lower_bound:.12g} vs value {vs:.12g})"
            )
        print(line, flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[500, 2000, 5000, 20000])
    ap.add_argument("--no-pot-above", type=int, default=6000, dest="pot_max")
    ap.add_argument("--reps", type=int, default=2)
    ap.add_argument("--no-construction", action="store_true")
    args = ap.parse_args()
    # warm up the Numba kernels (cached on disk after the first run)
    wasserstein(np.array([[1.0, 0.0], [0.5, 0.2]]), np.array([[0.9, 0.0]]), method="sparse")
    if not args.no_construction:
        bench_construction()
    for size in args.sizes:
        bench_w2(size, args.pot_max, args.reps)


if __name__ == "__main__":
    main()
