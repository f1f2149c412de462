"""Exact bottleneck distance between persistence diagrams, by a search over thresholds.

Diagrams have rows ``(birth, death)``; the ground metric is L-infinity and a point's
distance to the diagonal is ``(birth - death) / 2``.

Why this works:

* The distance is at most ``t`` exactly when some partial matching of A to B uses only
  pairs at L-infinity distance ``<= t`` and leaves unmatched only points within ``t`` of
  the diagonal, i.e. it *covers* the points farther than ``t`` from it (the "far" points).
* By the Mendelsohn-Dulmage theorem such a matching exists as soon as one matching covers
  A's far points and another covers B's: two bipartite matchings (Hopcroft-Karp) decide
  a threshold.
* The distance is one of the candidate values (a pair's distance or a point's distance to
  the diagonal) and feasibility only changes at candidates, so the smallest feasible
  candidate is the distance, exactly: no tolerance, and each value is computed as GUDHI
  computes it, so the two agree to the bit.
* Every point pays at least the smaller of its distance to the diagonal and its distance
  to the nearest point of the other diagram: the largest of these is a lower bound, often
  the answer between consecutive frames.  From it the threshold doubles until feasible,
  then a binary search over the candidates finds the distance.
* The pairs searched are those within the current threshold (a k-d tree lists them),
  so the graphs stay as sparse as the answer allows.  A dense pair (more than
  ``MAX_PAIRS_PER_POINT`` pairs per point within the threshold: a non-local matching
  far from the diagonal) goes to GUDHI's bottleneck, whose geometric matching needs no
  list of pairs.  Its fast algorithm may be off in the last bits, so its value is snapped
  to the one candidate within ``BAND`` of it (its exact algorithm answers if there is
  not exactly one).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["bottleneck_exact", "to_diagonal", "MAX_PAIRS_PER_POINT", "BAND"]

MAX_PAIRS_PER_POINT = 64  # beyond this the pair is dense and non-local: GUDHI's turn
BAND = 1e-12  # relative: GUDHI's fast bottleneck is off by a few units of the last bit


def to_diagonal(x):
    """L-infinity distance of each point to its projection on the diagonal: ``(birth -
    death) / 2`` computed as GUDHI computes it (the distance to the midpoint), so that the
    values agree with GUDHI's to the bit."""
    mid = (x[:, 0] + x[:, 1]) / 2.0
    return np.maximum(np.abs(x[:, 0] - mid), np.abs(x[:, 1] - mid))


@njit(cache=True)
def _covers_far_rows(indptr, indices, weights, far, threshold, n_cols):
    """Can every row with ``far`` True be matched to a column along the edges of weight
    <= threshold?  The CSR graph (indptr, indices, weights) has each row's edges sorted by
    weight, so a threshold keeps a prefix of each row.  Hopcroft-Karp, stopping with False
    as soon as a phase finds no augmenting path while a far row is unmatched.  Rows whose
    search failed are marked dead for the rest of the phase (without it the search is
    exponential on layered graphs, as scipy's ``maximum_bipartite_matching`` is: scipy
    issue 26147)."""
    n_rows = indptr.size - 1
    dead = np.iinfo(np.int64).max
    col_of = np.full(n_rows, -1, dtype=np.int64)
    row_of = np.full(n_cols, -1, dtype=np.int64)
    stop = np.empty(n_rows, dtype=np.int64)
    unmatched = 0
    for u in range(n_rows):
        stop[u] = indptr[u]
        if far[u]:
            stop[u] += np.searchsorted(weights[indptr[u]:indptr[u + 1]], threshold,
                                       side="right")
            unmatched += 1
            if stop[u] == indptr[u]:
                return False  # a far point with no partner within the threshold
    for u in range(n_rows):  # greedy start: most rows find a free partner at once
        if not far[u]:
            continue
        for k in range(indptr[u], stop[u]):
            if row_of[indices[k]] < 0:
                row_of[indices[k]] = u
                col_of[u] = indices[k]
                unmatched -= 1
                break
    level = np.empty(n_rows, dtype=np.int64)
    queue = np.empty(n_rows, dtype=np.int64)
    stack = np.empty(n_rows, dtype=np.int64)
    edge = np.empty(n_rows, dtype=np.int64)
    while unmatched > 0:
        tail = 0
        for u in range(n_rows):
            if far[u] and col_of[u] < 0:
                level[u] = 0
                queue[tail] = u
                tail += 1
            else:
                level[u] = dead
        found, head = False, 0
        while head < tail:
            u = queue[head]
            head += 1
            for k in range(indptr[u], stop[u]):
                w = row_of[indices[k]]
                if w < 0:
                    found = True
                elif level[w] == dead:
                    level[w] = level[u] + 1
                    queue[tail] = w
                    tail += 1
        if not found:
            return False
        edge[:] = indptr[:-1]
        for start in range(n_rows):
            if not far[start] or col_of[start] >= 0 or level[start] != 0:
                continue
            top = 0
            stack[0] = start
            while top >= 0:
                u = stack[top]
                if edge[u] == stop[u]:
                    level[u] = dead  # a dead end: never searched again in this phase
                    top -= 1
                    continue
                v = indices[edge[u]]
                edge[u] += 1
                w = row_of[v]
                if w < 0:  # a free column: flip the path on the stack
                    for t in range(top, -1, -1):
                        x = stack[t]
                        y = indices[edge[x] - 1]
                        row_of[y] = x
                        col_of[x] = y
                        level[x] = dead
                    unmatched -= 1
                    break
                if level[w] == level[u] + 1:
                    top += 1
                    stack[top] = w
    return True


@njit(cache=True)
def _rows_sorted_by_distance(rows, cols, dist, n_rows):
    """CSR graph (indptr, cols, dist) of the pairs (rows, cols, dist), each row's pairs
    sorted by distance."""
    indptr = np.zeros(n_rows + 1, dtype=np.int64)
    for r in rows:
        indptr[r + 1] += 1
    for r in range(n_rows):
        indptr[r + 1] += indptr[r]
    fill = indptr[:-1].copy()
    out_cols = np.empty(rows.size, dtype=np.int64)
    out_dist = np.empty(rows.size)
    for e in range(rows.size):
        out_cols[fill[rows[e]]] = cols[e]
        out_dist[fill[rows[e]]] = dist[e]
        fill[rows[e]] += 1
    for r in range(n_rows):
        lo, hi = indptr[r], indptr[r + 1]
        if hi - lo > 1:
            order = np.argsort(out_dist[lo:hi], kind="mergesort")
            out_cols[lo:hi] = out_cols[lo:hi][order]
            out_dist[lo:hi] = out_dist[lo:hi][order]
    return indptr, out_cols, out_dist


class _Pairs:
    """The pairs of points of A and B within ``radius`` (L-infinity), as CSR graphs in both
    directions with each row sorted by distance; None when there are too many."""

    def __init__(self, tree_a, tree_b, pa, pb, radius):
        self.pa, self.pb, self.radius = pa, pb, radius
        found = tree_a.sparse_distance_matrix(tree_b, radius, p=np.inf, output_type="ndarray")
        i, j, d = (np.ascontiguousarray(found[f]) for f in ("i", "j", "v"))
        # the tree's L-infinity distance is max |difference|, the double GUDHI computes
        self.values = d
        self.a_to_b = _rows_sorted_by_distance(i, j, d, pa.size)
        self.b_to_a = _rows_sorted_by_distance(j, i, d, pb.size)

    def feasible(self, t):
        """Is there a matching along these pairs of cost <= t (t <= radius)?"""
        return (_covers_far_rows(*self.a_to_b, self.pa > t, t, self.pb.size)
                and _covers_far_rows(*self.b_to_a, self.pb > t, t, self.pa.size))

    def smallest_feasible(self, below):
        """The smallest candidate value in (below, radius], given that the radius is."""
        values = np.concatenate([self.values, self.pa, self.pb])
        candidates = np.unique(values[(values > below) & (values <= self.radius)])
        lo, hi = 0, candidates.size - 1  # candidates[hi] is feasible: nothing changes above
        while lo < hi:
            mid = (lo + hi) // 2
            if self.feasible(candidates[mid]):
                hi = mid
            else:
                lo = mid + 1
        return float(candidates[lo])


def _pairs_in_band(a, b, lo, hi):
    """L-infinity distances in [lo, hi] of the pairs of A and B (a thin band: few pairs),
    a pair twice where both |dx| and |dy| are in the band.  Such a pair has |dx| or |dy|
    in the band, so sorted coordinates find it."""
    found = []
    for axis in (0, 1):
        order = np.argsort(b[:, axis], kind="stable")
        coord = b[order, axis]
        slack = 1e-9 * hi  # the window is a filter only: distances are computed below
        for sign in (1.0, -1.0):
            edge_lo = a[:, axis] + sign * (lo if sign > 0 else hi) - slack
            edge_hi = a[:, axis] + sign * (hi if sign > 0 else lo) + slack
            start = np.searchsorted(coord, edge_lo, side="left")
            stop = np.searchsorted(coord, edge_hi, side="right")
            count = stop - start
            rows = np.repeat(np.arange(a.shape[0]), count)
            cols = order[np.repeat(start - np.cumsum(count) + count, count)
                         + np.arange(int(count.sum()))]
            found.append(np.maximum(np.abs(a[rows, 0] - b[cols, 0]),
                                    np.abs(a[rows, 1] - b[cols, 1])))
    d = np.concatenate(found)
    return d[(d >= lo) & (d <= hi)]


def _gudhi(a, b, pa, pb):
    """GUDHI's bottleneck, snapped to the one candidate value within its rounding (it may
    be wrong in the last bits of the mantissa: its documentation); GUDHI's slow exact
    algorithm if the band holds no candidate or more than one."""
    import gudhi

    x, y = np.ascontiguousarray(a[:, ::-1]), np.ascontiguousarray(b[:, ::-1])
    near = float(gudhi.bottleneck_distance(x, y))
    lo, hi = near * (1.0 - BAND), near * (1.0 + BAND)
    values = np.concatenate([pa, pb])
    candidates = np.unique(np.concatenate([values[(values >= lo) & (values <= hi)],
                                           _pairs_in_band(a, b, lo, hi)]))
    if candidates.size == 1:
        return float(candidates[0])
    return float(gudhi.bottleneck_distance(x, y, 0))


def bottleneck_exact(a: np.ndarray, b: np.ndarray, *,
                     max_pairs_per_point: float = MAX_PAIRS_PER_POINT) -> float:
    """Exact bottleneck distance of two non-empty diagrams (rows ``(birth, death)``)."""
    from scipy.spatial import cKDTree

    a = np.ascontiguousarray(a, dtype=np.float64)
    b = np.ascontiguousarray(b, dtype=np.float64)
    pa, pb = to_diagonal(a), to_diagonal(b)
    tree_a, tree_b = cKDTree(a), cKDTree(b)
    nearest_a, _ = tree_b.query(a, k=1, p=np.inf)
    nearest_b, _ = tree_a.query(b, k=1, p=np.inf)
    lower = max(float(np.max(np.minimum(pa, nearest_a))),
                float(np.max(np.minimum(pb, nearest_b))))
    top = max(float(pa.max()), float(pb.max()))  # every point to the diagonal: feasible
    max_pairs = max_pairs_per_point * (pa.size + pb.size)
    below, radius = -np.inf, lower
    while True:
        if tree_a.count_neighbors(tree_b, radius, p=np.inf) > max_pairs:
            return _gudhi(a, b, pa, pb)
        pairs = _Pairs(tree_a, tree_b, pa, pb, radius)
        if pairs.feasible(radius):
            break
        below = radius
        radius = min(2.0 * radius, top) if radius > 0 else top * 2.0 ** -30
    if radius == lower:
        return lower  # a candidate value, and a lower bound
    return pairs.smallest_feasible(below)
