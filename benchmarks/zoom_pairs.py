"""The consecutive-frame diagram pairs of a finished preset run's zoom windows, the pairs the
distance benchmarks time (`w2_strategies.py`, `bench_bottleneck.py`)."""

from __future__ import annotations

from pathlib import Path

import h5py

from packings.topology import read_diagrams


def zoom_window_pairs(results: Path, seed: str | None = None, every: int = 1):
    """(mu, a, b) for every consecutive pair of frames of every mu's zoom window at the base
    (fastest) zoom rate, every network present in both frames and both dims, in the order
    of the diagram files; `seed`: the realisation (default: the first); `every`: every K-th
    pair of frames only (all its networks and dims: slicing the pairs themselves would take
    one dim only where a frame gives an even number of them)."""
    real = sorted(results.glob("seed*"))[0] if seed is None else results / f"seed{seed}"
    files = sorted((real / "topology").glob("zoom_mu*_rate*_diagrams.h5"))
    if not files:
        raise SystemExit(f"{real / 'topology'}: no zoom diagrams (run the preset first)")
    rate = max({p.name.split("_rate")[1].split("_")[0] for p in files}, key=float)
    for path in sorted((real / "topology").glob(f"zoom_mu*_rate{rate}_diagrams.h5")):
        mu = path.name.split("_mu")[1].split("_rate")[0]
        with h5py.File(path, "r") as h5:
            frames = [read_diagrams(h5[k])[0] for k in sorted(h5)]
        for fa, fb in list(zip(frames[:-1], frames[1:], strict=True))[::every]:
            for net in fa:
                if net in fb:
                    for d in (0, 1):
                        yield mu, fa[net][d], fb[net][d]
