"""Work plan of the compiled step: blocks of the pair loop, chunks of the fused sweep, particle
blocks of the per-particle passes, and the size rules that choose between equivalent layouts.
Performance only: every plan gives the same bits (see docs/dem-performance.md)."""

from __future__ import annotations

import numpy as np

# Work units of the pair kernel: rows of the half list grouped into this many blocks of about
# equal pair counts. Rows are not equally long (a particle owns its partners of higher index), so
# splitting by particles would give the first thread most of the pairs.
PAIR_BLOCKS = 64
# rows per block of the fused sweep: a block's pair and particle data (~0.5 kB per particle)
# stay in a core's L2 cache between its pair pass and its finish
SWEEP_BLOCK = 2048
# The fused sweep pays off once the data outgrow the caches. With one thread it is ahead from a
# few thousand particles on: every particle is finished inside the sweep, with no stored pair
# forces to gather (mu = 0.1, best of 8 runs, ns per particle-step, separate against
# fused: N = 1000 128-131 / 145-147, 2048 150-152 / 158-159, 4096 164-165 / 158-163,
# 8192 165-166 / 163-164; mu = 0, N = 4096: 94 / 83). With two threads it is slower below
# SWEEP_MIN_PARTICLES (N = 4096: 97-101 against 86-90 ns): the particles near the other thread's
# half (28 % at N = 4096) are finished late, by a gather. Same bits either way.
SWEEP_MIN_PARTICLES = 16384
SWEEP_MIN_PARTICLES_ONE_THREAD = 4096


def use_sweep(n: int, threads: int) -> bool:
    """Whether `advance` runs the fused sweep (performance only: the same bits either way)."""
    return n >= (SWEEP_MIN_PARTICLES_ONE_THREAD if threads == 1 else SWEEP_MIN_PARTICLES)


# Two-part list rows make the pair loop's contact test predictable. Up to ~5000 list entries
# the branch predictor learns the plain rows' pattern anyway, and the two-part kernel's two
# extra arguments cost ~5 % of the default loading (one thread, mu = 0.1, plain
# against two-part rows; jammed: `bench_dem.py --rows`, loading: the default load scene cut at
# phi = 0.70): N = 1000 jammed the same, loading 73.0-73.2 s against 76.2-77.5 s;
# N = 2048 jammed 141-143 against 135-136 ns, loading 179.3-180.4 s against 175.8-177.1 s;
# N = 4096 jammed 152-156 against 140-146 ns. Sizes between 1000 and 2048 are not measured.
SPLIT_ROWS_MIN_PARTICLES = 2048


def use_split_rows(n: int) -> bool:
    """Whether the list rows are stored in two parts (performance only: the same bits)."""
    return n >= SPLIT_ROWS_MIN_PARTICLES


def balanced_blocks(nstart: np.ndarray, nblocks: int = PAIR_BLOCKS) -> np.ndarray:
    """Row boundaries [0, ..., n] splitting the half list into blocks of about equal pairs."""
    n = nstart.shape[0] - 1
    m = int(nstart[-1])
    if n == 0:
        return np.zeros(1, dtype=np.int64)
    targets = np.linspace(0.0, m, min(nblocks, n) + 1)[1:-1]
    inner = np.searchsorted(nstart, targets, side="left")
    return np.unique(np.concatenate(([0], inner, [n]))).astype(np.int64)


def sweep_plan(nstart: np.ndarray, first_partner: np.ndarray, nchunks: int,
               block: int = SWEEP_BLOCK):
    """Plan of the fused force sweep: `nchunks` chunks of about equal pair counts, each cut into
    row blocks of at most `block` particles (chunks[c]..chunks[c+1] index `sblocks`). A particle
    is `ready` when its first reverse partner lies in its own chunk; the others are `late`."""
    n = nstart.shape[0] - 1
    bounds = balanced_blocks(nstart, max(1, nchunks))
    sblocks = [0]
    chunks = [0]
    chunk_lo = np.zeros(n, dtype=np.int64)
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        chunk_lo[lo:hi] = lo
        cuts = np.linspace(lo, hi, max(1, -(-(hi - lo) // block)) + 1).round().astype(np.int64)
        sblocks.extend(int(c) for c in cuts[1:])
        chunks.append(len(sblocks) - 1)
    ready = first_partner >= chunk_lo
    late = np.flatnonzero(~ready).astype(np.int64)
    return (np.array(chunks, dtype=np.int64), np.array(sblocks, dtype=np.int64), ready, late)


# Relative cost of finishing a particle whose reverse partners were computed by another thread
# (its stored pair forces are fetched from that core): measured at N = 4096 with 2 threads,
# 14.1 against 10.3 ns per particle-step for the two halves with 1133 such particles
# in the second (alpha = 0.67); balancing with it took the finish from 14.5 to 12.8-13.1 ns.
LATE_FINISH_WEIGHT = 1.67


def particle_blocks(ready: np.ndarray, nblocks: int, late_weight: float = LATE_FINISH_WEIGHT):
    """Particle boundaries [0, ..., n] of `nblocks` blocks of about equal finishing cost (one per
    thread, for the per-particle passes): a particle not `ready` (see `sweep_plan`) weighs
    `late_weight`, the others 1. Performance only: any split gives the same bits."""
    n = ready.shape[0]
    if n == 0 or nblocks <= 1:
        return np.array([0, n], dtype=np.int64)
    cost = np.cumsum(np.where(ready, 1.0, late_weight))
    targets = cost[-1] * np.arange(1, nblocks) / nblocks
    inner = np.searchsorted(cost, targets, side="left") + 1
    return np.unique(np.concatenate(([0], np.minimum(inner, n), [n]))).astype(np.int64)
