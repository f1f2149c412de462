"""Verlet neighbour lists built with a cell grid, in canonical (sorted) order.

The list holds each pair once (i < j) whose minimal-image distance is below
`r_i + r_j + skin`; `build_list` sorts row i by j. The engine then stores each row as two
j-sorted parts, the pairs not touching when the list was built first, the contacts after
(`partition_rows`), with `canon` listing the row's slots in increasing j. The pair loop then
meets a run of misses and a run of hits instead of a random pattern of both: its contact test is
predicted. The reverse index lists, for each particle j, the pairs (i, j) with i < j sorted by i.
Tangential springs are carried from an old list to a new one by merging rows in canonical order,
so a rebuild never changes the physics.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from packings.dem.geometry import separation


@nb.njit(cache=True)
def _insertion_sort(a, lo, hi):
    for p in range(lo + 1, hi):
        key = a[p]
        q = p - 1
        while q >= lo and a[q] > key:
            a[q + 1] = a[q]
            q -= 1
        a[q + 1] = key


@nb.njit(cache=True)
def _bin_particles(x, box, ncell):
    n = x.shape[0]
    size = box / ncell
    cell_of = np.empty(n, dtype=np.int64)
    counts = np.zeros(ncell * ncell * ncell + 1, dtype=np.int64)
    for i in range(n):
        cx = int(x[i, 0] / size)
        cy = int(x[i, 1] / size)
        cz = int(x[i, 2] / size)
        cx = min(max(cx, 0), ncell - 1)
        cy = min(max(cy, 0), ncell - 1)
        cz = min(max(cz, 0), ncell - 1)
        c = (cx * ncell + cy) * ncell + cz
        cell_of[i] = c
        counts[c + 1] += 1
    for c in range(ncell * ncell * ncell):
        counts[c + 1] += counts[c]
    order = np.empty(n, dtype=np.int64)
    fill = counts[:-1].copy()
    for i in range(n):
        c = cell_of[i]
        order[fill[c]] = i
        fill[c] += 1
    return cell_of, counts, order


@nb.njit(cache=True, parallel=True)
def _cell_pass(x, rad, box, skin, ncell, cstart, order, nstart, nj, count_only):
    """Rows of the half list (or only their lengths, `count_only`), cell by cell: the candidates
    of a cell's 27-cell stencil are gathered once into contiguous buffers, with the periodic
    shift of their cell, and every particle of the cell scans them in one branch-free loop.
    The shift is the minimal image's for every pair within the cutoff (cells are at least the
    cutoff wide and ncell >= 3), so the separations are those of `separation`, bit for bit."""
    n = x.shape[0]
    ncells = ncell * ncell * ncell
    counts = np.zeros(n, dtype=np.int64)
    occupancy = 0
    for c in range(ncells):
        occupancy = max(occupancy, cstart[c + 1] - cstart[c])
    cap = 27 * occupancy
    nblocks = min(ncells, 64)
    for blk in nb.prange(nblocks):
        bx = np.empty(cap)
        by = np.empty(cap)
        bz = np.empty(cap)
        sx = np.empty(cap)
        sy = np.empty(cap)
        sz = np.empty(cap)
        br = np.empty(cap)
        bj = np.empty(cap, dtype=np.int64)
        for c in range(blk * ncells // nblocks, (blk + 1) * ncells // nblocks):
            if cstart[c] == cstart[c + 1]:
                continue
            cz = c % ncell
            cy = (c // ncell) % ncell
            cx = c // (ncell * ncell)
            nb_count = 0
            for ox in range(-1, 2):
                ax = cx + ox
                shx = box if ax == ncell else (-box if ax < 0 else 0.0)
                ax = ncell - 1 if ax < 0 else (0 if ax == ncell else ax)
                for oy in range(-1, 2):
                    ay = cy + oy
                    shy = box if ay == ncell else (-box if ay < 0 else 0.0)
                    ay = ncell - 1 if ay < 0 else (0 if ay == ncell else ay)
                    for oz in range(-1, 2):
                        az = cz + oz
                        shz = box if az == ncell else (-box if az < 0 else 0.0)
                        az = ncell - 1 if az < 0 else (0 if az == ncell else az)
                        nc = (ax * ncell + ay) * ncell + az
                        for q in range(cstart[nc], cstart[nc + 1]):
                            j = order[q]
                            bx[nb_count] = x[j, 0]
                            by[nb_count] = x[j, 1]
                            bz[nb_count] = x[j, 2]
                            sx[nb_count] = shx
                            sy[nb_count] = shy
                            sz[nb_count] = shz
                            br[nb_count] = rad[j]
                            bj[nb_count] = j
                            nb_count += 1
            for p in range(cstart[c], cstart[c + 1]):
                i = order[p]
                xi0 = x[i, 0]
                xi1 = x[i, 1]
                xi2 = x[i, 2]
                ri = rad[i]
                if count_only:
                    m = 0
                    for q in range(nb_count):
                        dx = (xi0 - bx[q]) - sx[q]
                        dy = (xi1 - by[q]) - sy[q]
                        dz = (xi2 - bz[q]) - sz[q]
                        cut = ri + br[q] + skin
                        take = (bj[q] > i) & (dx * dx + dy * dy + dz * dz < cut * cut)
                        m += 1 if take else 0
                    counts[i] = m
                else:
                    base = nstart[i]
                    m = 0
                    for q in range(nb_count):
                        dx = (xi0 - bx[q]) - sx[q]
                        dy = (xi1 - by[q]) - sy[q]
                        dz = (xi2 - bz[q]) - sz[q]
                        cut = ri + br[q] + skin
                        if bj[q] > i and dx * dx + dy * dy + dz * dz < cut * cut:
                            nj[base + m] = bj[q]
                            m += 1
                    counts[i] = m
                    _insertion_sort(nj, base, base + m)
    return counts


@nb.njit(cache=True, parallel=True)
def _brute_pass(x, rad, box, skin, nstart, nj, count_only):
    n = x.shape[0]
    inv_box = 1.0 / box
    counts = np.zeros(n, dtype=np.int64)
    for i in nb.prange(n):
        m = 0
        base = 0 if count_only else nstart[i]
        for j in range(i + 1, n):
            dx, dy, dz = separation(x, i, j, box, inv_box)
            cut = rad[i] + rad[j] + skin
            if dx * dx + dy * dy + dz * dz < cut * cut:
                if not count_only:
                    nj[base + m] = j
                m += 1
        counts[i] = m
    return counts


def index_dtype(count: int):
    """Narrowest of int32/int64 holding indices below `count`: the pair loop streams the
    partner indices every step, and 4 bytes per entry instead of 8 is less to stream."""
    return np.int32 if count < 2**31 else np.int64


def reverse_index(nstart, nj, n):
    """For each particle j, the pair slots k with nj[k] == j, ordered by the owner i."""
    m = nj.shape[0]
    rstart = np.zeros(n + 1, dtype=np.int64)
    rk = np.empty(m, dtype=index_dtype(m))
    _reverse_fill(nstart, nj, n, rstart, rk)
    return rstart, rk


@nb.njit(cache=True)
def _reverse_fill(nstart, nj, n, rstart, rk):
    m = nj.shape[0]
    for k in range(m):
        rstart[nj[k] + 1] += 1
    for i in range(n):
        rstart[i + 1] += rstart[i]
    fill = rstart[:-1].copy()
    for i in range(n):
        for k in range(nstart[i], nstart[i + 1]):
            j = nj[k]
            rk[fill[j]] = k
            fill[j] += 1


@nb.njit(cache=True)
def first_reverse_partner(nstart, nj, n):
    """For each particle j, the smallest i < j listed with it (j itself when there is none)."""
    first = np.arange(n)
    for i in range(n):
        for k in range(nstart[i], nstart[i + 1]):
            j = nj[k]
            if first[j] > i:
                first[j] = i
    return first


@nb.njit(cache=True, parallel=True)
def transfer_history(old_start, old_j, old_canon, old_hist, old_slide, new_start, new_j, new_canon,
                     new_hist, new_slide):
    """Copy springs of pairs present in both lists (rows merged in canonical order, `canon`);
    others start at zero."""
    n = new_start.shape[0] - 1
    for i in nb.prange(n):
        p = old_start[i]
        pe = old_start[i + 1]
        for kk in range(new_start[i], new_start[i + 1]):
            k = new_canon[kk]
            j = new_j[k]
            while p < pe and old_j[old_canon[p]] < j:
                p += 1
            if p < pe and old_j[old_canon[p]] == j:
                q = old_canon[p]
                new_hist[k, 0] = old_hist[q, 0]
                new_hist[k, 1] = old_hist[q, 1]
                new_hist[k, 2] = old_hist[q, 2]
                new_slide[k] = old_slide[q]
            else:
                new_hist[k, 0] = 0.0
                new_hist[k, 1] = 0.0
                new_hist[k, 2] = 0.0
                new_slide[k] = False


@nb.njit(cache=True, parallel=True)
def _partition_pass(x, rad, box, nstart, nj, out_j, csplit, canon):
    n = nstart.shape[0] - 1
    inv_box = 1.0 / box
    for i in nb.prange(n):
        q = nstart[i]
        for touching in (False, True):
            if touching:
                csplit[i] = q
            for k in range(nstart[i], nstart[i + 1]):
                j = nj[k]
                dx, dy, dz = separation(x, i, j, box, inv_box)
                rs = rad[i] + rad[j]
                if (dx * dx + dy * dy + dz * dz < rs * rs) == touching:
                    out_j[q] = j
                    canon[k] = q
                    q += 1


def partition_rows(x: np.ndarray, rad: np.ndarray, box: float, nstart: np.ndarray,
                   nj: np.ndarray):
    """Rows of a sorted list (from `build_list`) stored as [non-touching | touching] pairs at
    the positions x, each part sorted by j. Returns (nj, csplit, canon): row i's contacts start
    at csplit[i], and canon[nstart[i]:nstart[i + 1]] are its slots in increasing j.

    Only a performance layout: which part a pair is in never changes a result (the pair loop
    sums every row in increasing j, see `packings.dem.kernels`)."""
    n = x.shape[0]
    out_j = np.empty_like(nj)
    csplit = np.empty(n, dtype=np.int64)
    canon = np.empty(nj.shape[0], dtype=index_dtype(nj.shape[0]))
    _partition_pass(x, rad, box, nstart, nj, out_j, csplit, canon)
    return out_j, csplit, canon


def build_list(x: np.ndarray, rad: np.ndarray, box: float, skin: float):
    """Half Verlet list (nstart, nj): pairs i < j closer than r_i + r_j + skin, rows sorted."""
    n = x.shape[0]
    cutoff = 2.0 * float(rad.max()) + skin
    ncell = int(box / cutoff)
    if ncell >= 3:
        _, cstart, order = _bin_particles(x, box, ncell)
        dummy = np.zeros(1, dtype=np.int64)
        counts = _cell_pass(x, rad, box, skin, ncell, cstart, order, dummy, dummy, True)
        nstart = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(counts, out=nstart[1:])
        nj = np.empty(nstart[-1], dtype=index_dtype(n))
        _cell_pass(x, rad, box, skin, ncell, cstart, order, nstart, nj, False)
    else:
        dummy = np.zeros(1, dtype=np.int64)
        counts = _brute_pass(x, rad, box, skin, dummy, dummy, True)
        nstart = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(counts, out=nstart[1:])
        nj = np.empty(nstart[-1], dtype=index_dtype(n))
        _brute_pass(x, rad, box, skin, nstart, nj, False)
    return nstart, nj


def brute_force_contacts(x: np.ndarray, rad: np.ndarray, box: float) -> set[tuple[int, int]]:
    """Reference contact set by direct minimal-image distances (tests only; O(N^2))."""
    d = x[:, None, :] - x[None, :, :]
    d -= box * np.floor(d / box + 0.5)
    r2 = (d**2).sum(-1)
    rs = rad[:, None] + rad[None, :]
    i, j = np.nonzero(np.triu(r2 < rs**2, k=1))
    return set(zip(i.tolist(), j.tolist(), strict=True))
