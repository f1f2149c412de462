"""The bottleneck distance: ours (`packings.topology.bottleneck`, an exact threshold search)
against GUDHI's fast bottleneck (``gudhi.bottleneck_distance`` with its default ``e``), on
bench_topology's pairs and, given a results folder, on every consecutive-frame pair of its
zoom windows (every mu, the base rate, both networks, both dims).

    python benchmarks/bench_bottleneck.py [RESULTS] [--seed 2024] [--sizes 500 2000 5000]

Both run back to back on the same pairs in the same run. Prints seconds, the ratio, and how
many values differ from GUDHI's fast value (by at most a few units of the last bit: GUDHI's
fast algorithm is not exact; ours is checked against GUDHI's exact one, ``e = 0``, on the
benchmark pairs up to 2000 points). Asserts nothing.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import gudhi
import numpy as np

from packings.topology import bottleneck

sys.path.insert(0, str(Path(__file__).parent))


def _gudhi(a, b, e=None):
    a, b = np.asarray(a, float).reshape(-1, 2), np.asarray(b, float).reshape(-1, 2)
    return float(gudhi.bottleneck_distance(np.ascontiguousarray(a[:, ::-1]),
                                           np.ascontiguousarray(b[:, ::-1]), e))


def _timed(f, pairs):
    t0 = time.perf_counter()
    values = [f(a, b) for a, b in pairs]
    return time.perf_counter() - t0, np.array(values)


def compare(label, pairs, exact_check=False):
    ours_t, ours = _timed(bottleneck, pairs)
    theirs_t, theirs = _timed(_gudhi, pairs)
    differ = int(np.sum(ours != theirs))
    rel = float(np.max(np.abs(ours - theirs) / np.maximum(np.abs(theirs), 1e-300)))
    line = (f"{label:24} {len(pairs):5} pairs  ours {ours_t:8.3f} s  GUDHI {theirs_t:8.3f} s  "
            f"ratio {ours_t / theirs_t:5.2f}  differ from GUDHI's fast value: {differ} "
            f"(max rel {rel:.1e})")
    if exact_check:
        exact = np.array([_gudhi(a, b, 0) for a, b in pairs])
        line += f"  equal to GUDHI exact: {int(np.sum(ours == exact))}/{len(pairs)}"
    print(line, flush=True)
    return ours_t, theirs_t


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("results", type=Path, nargs="?")
    ap.add_argument("--seed", default=None)
    ap.add_argument("--sizes", type=int, nargs="*", default=[500, 2000, 5000])
    args = ap.parse_args()
    from bench_topology import cases
    from zoom_pairs import zoom_window_pairs

    bottleneck(*list(cases(500))[0][1:])  # compile
    for size in args.sizes:
        for kind, a, b in cases(size):
            compare(f"{kind} {size}", [(a, b)] * 3, exact_check=size <= 2000)
    if args.results is None:
        return
    by_mu: dict[str, list] = {}
    for mu, a, b in zoom_window_pairs(args.results, args.seed):
        if len(a) and len(b):
            by_mu.setdefault(mu, []).append((a, b))
    total = np.zeros(2)
    for mu, pairs in sorted(by_mu.items(), key=lambda kv: float(kv[0])):
        total += compare(f"zoom window mu={mu}", pairs)
    print(f"all zoom windows: ours {total[0]:.2f} s, GUDHI {total[1]:.2f} s, "
          f"ratio {total[0] / total[1]:.2f}")


if __name__ == "__main__":
    main()
