"""Initial states: random non-overlapping placement, particle files, restarts."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pandas as pd

from packings.config import ConfigError
from packings.dem.engine import State

CSV_COLUMNS = ("x", "y", "z", "d", "vx", "vy", "vz", "wx", "wy", "wz")


@nb.njit(cache=True)
def _rsa(d, box, seed_positions, max_tries):
    """Random sequential addition of spheres (largest first) without overlap."""
    n = d.shape[0]
    dmax = d.max()
    ncell = max(1, int(box / dmax))
    size = box / ncell
    cap = 64
    cells = -np.ones((ncell, ncell, ncell, cap), dtype=np.int64)
    fill = np.zeros((ncell, ncell, ncell), dtype=np.int64)
    x = np.empty((n, 3))
    order = np.argsort(-d)
    u = 0
    for q in range(n):
        i = order[q]
        placed = False
        for _ in range(max_tries):
            if u + 3 > seed_positions.shape[0]:
                return x, -1
            p0 = seed_positions[u] * box
            p1 = seed_positions[u + 1] * box
            p2 = seed_positions[u + 2] * box
            u += 3
            c0 = min(int(p0 / size), ncell - 1)
            c1 = min(int(p1 / size), ncell - 1)
            c2 = min(int(p2 / size), ncell - 1)
            ok = True
            for o0 in range(-1, 2):
                if not ok:
                    break
                for o1 in range(-1, 2):
                    if not ok:
                        break
                    for o2 in range(-1, 2):
                        a = (c0 + o0) % ncell
                        b = (c1 + o1) % ncell
                        c = (c2 + o2) % ncell
                        for s in range(fill[a, b, c]):
                            j = cells[a, b, c, s]
                            dx = p0 - x[j, 0]
                            dy = p1 - x[j, 1]
                            dz = p2 - x[j, 2]
                            dx -= box * math.floor(dx / box + 0.5)
                            dy -= box * math.floor(dy / box + 0.5)
                            dz -= box * math.floor(dz / box + 0.5)
                            rs = 0.5 * (d[i] + d[j])
                            if dx * dx + dy * dy + dz * dz < rs * rs:
                                ok = False
                                break
                        if not ok:
                            break
            if ok:
                if fill[c0, c1, c2] >= cap:
                    return x, -2
                x[i, 0] = p0
                x[i, 1] = p1
                x[i, 2] = p2
                cells[c0, c1, c2, fill[c0, c1, c2]] = i
                fill[c0, c1, c2] += 1
                placed = True
                break
        if not placed:
            return x, -(3 + i)
    return x, 0


def _spread_bits(v: np.ndarray) -> np.ndarray:
    """Bits of v (< 2**21) moved to every third position: the 3D Morton interleave."""
    v = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


# How a fresh packing is numbered. Both orders put neighbours at nearby indices; they differ in
# where the rest of a particle's partners lie. Along the Morton curve some partners sit across
# the boundary of a large Z-block, up to N/2 indices away (4.4 % of the list entries beyond
# 32 768 at N = 262 144), and their records come from memory twice a step. In cell-lexicographic
# order (x-slab, then y-pencil, then z cell) a particle's partners of higher index lie in its own
# pencil, the next pencils of its slab, or the next slab: a few fronts that advance with the
# sweep, each read in order (0.9 % beyond 32 768). Session 8, one thread, mu = 0.1, jammed
# tiled boxes, ns per particle-step, Morton against lexicographic (alternating, best of 5):
# N = 4096 146.8 / 147.7, 32 768 154.5 / 155.8, 262 144 160.3 / 149.9, 884 736 163.2 / 148.1;
# N = 1000 125.3 / 124.9. Smaller systems keep the Morton numbering (and their bits).
LEXICOGRAPHIC_MIN_PARTICLES = 65536
CURVES = ("morton", "lexicographic")


def numbering_curve(n: int) -> str:
    """The order `random_placement` numbers n particles in (performance only)."""
    return "lexicographic" if n >= LEXICOGRAPHIC_MIN_PARTICLES else "morton"


def spatial_order(x: np.ndarray, box: float, cell: float = 1.0,
                  curve: str | None = None) -> np.ndarray:
    """Permutation numbering particles by their cell of side ~`cell`, the cells taken along
    `curve`: "morton" (Z-curve) or "lexicographic" (x, then y, then z); None: by size
    (`numbering_curve`). Ties within a cell keep their input order.

    Neighbours then have nearby indices, so the pair loop reads positions and velocities from
    a few cache lines instead of all over memory (the cost per particle-step stays flat up to
    large N), and the half list's rows are of similar length."""
    curve = numbering_curve(x.shape[0]) if curve is None else curve
    if curve not in CURVES:
        raise ValueError(f"curve = {curve!r}: expected one of {', '.join(CURVES)}")
    ncell = max(1, min(int(box / cell), 2**21))
    c = np.minimum((x / (box / ncell)).astype(np.int64), ncell - 1)
    if curve == "lexicographic":
        key = (c[:, 0] * ncell + c[:, 1]) * ncell + c[:, 2]
    else:
        key = _spread_bits(c[:, 0]) << np.uint64(2) | _spread_bits(c[:, 1]) << np.uint64(1) \
            | _spread_bits(c[:, 2])
    return np.argsort(key, kind="stable")


def random_diameters(count: int, d_min: float, d_max: float, seed: int) -> np.ndarray:
    """Diameters uniform on [d_min, d_max] (the paper: homogeneous distribution, width 3)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(d_min, d_max, size=count)


def random_placement(count: int, d_min: float, d_max: float, phi: float, seed: int) -> State:
    """Non-overlapping random placement at volume fraction `phi` (<= 0.35) in a cubic box,
    particles numbered along a space-filling order of their cells: Morton below
    `LEXICOGRAPHIC_MIN_PARTICLES`, cell-lexicographic from there on (see `spatial_order`)."""
    if phi > 0.35:
        raise ConfigError(f"initial.phi_start = {phi}: random placement needs <= 0.35")
    d = random_diameters(count, d_min, d_max, seed)
    box = float((np.sum(np.pi * d**3 / 6.0) / phi) ** (1.0 / 3.0))
    if box <= 2.0 * d.max():
        raise ConfigError(
            f"particles.count = {count} at phi = {phi} gives a box of {box:.3g}, below twice "
            f"the largest diameter {d.max():.3g}; use more particles or set box.length")
    rng = np.random.default_rng([seed, 1])
    tries = 20000
    pool = rng.random(3 * tries * 4 + 3 * count * 200)
    x, status = _rsa(d, box, pool, tries)
    if status != 0:
        raise ConfigError(f"random placement at phi = {phi} failed (code {status}); lower phi_start")
    # particle ids are labels of a random packing: number them along a space-filling curve
    perm = spatial_order(x, box)
    return State(x=np.ascontiguousarray(x[perm]), v=np.zeros((count, 3)), d=d[perm].copy(),
                 box=box, box0=box)


def state_from_csv(path, box: float) -> State:
    """Particles from a CSV with header x,y,z,d[,vx,vy,vz,wx,wy,wz]."""
    df = pd.read_csv(path)
    missing = [c for c in ("x", "y", "z", "d") if c not in df.columns]
    if missing:
        raise ConfigError(f"{path}: missing column(s) {', '.join(missing)} "
                          f"(expected header {','.join(CSV_COLUMNS)})")
    unknown = [c for c in df.columns if c not in CSV_COLUMNS]
    if unknown:
        raise ConfigError(f"{path}: unknown column(s) {', '.join(unknown)} "
                          f"(allowed: {','.join(CSV_COLUMNS)})")
    for c in CSV_COLUMNS[4:]:
        if c not in df.columns:
            df[c] = 0.0
    arr = df[list(CSV_COLUMNS)].to_numpy(dtype=np.float64)
    if not np.isfinite(arr).all():
        row = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ConfigError(f"{path}: non-finite value in row {row + 2}")
    if (arr[:, 3] <= 0).any():
        row = int(np.argmax(arr[:, 3] <= 0))
        raise ConfigError(f"{path}: diameter d must be > 0 (row {row + 2})")
    x = np.mod(arr[:, 0:3], box)
    x[x >= box] = 0.0
    return State(x=np.ascontiguousarray(x), v=arr[:, 4:7].copy(), w=arr[:, 7:10].copy(),
                 d=arr[:, 3].copy(), box=float(box), box0=float(box))
