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
  to the nearest point of the other diagram (a sweep over the other diagram sorted by
  birth finds it): the largest of these is a lower bound, often the answer between
  consecutive frames.  From it the threshold grows by ``GROWTH``
  until feasible, then a binary search over the candidates finds the distance.
* The pairs searched are those within the current threshold, listed by a sweep over B
  sorted by birth, so the graphs stay as sparse as the answer allows; rows are not
  sorted (the matching tests each pair's distance against the threshold: sorting the
  rows cost more than it saved).  A dense pair (more than ``MAX_PAIRS_PER_POINT`` pairs
  per point within the threshold: a non-local matching far from the diagonal, e.g.
  independent diagrams) goes to GUDHI's bottleneck, whose geometric matching needs no
  list of pairs.  Its fast algorithm may be off in the last bits, so its value is snapped
  to the one candidate within ``BAND`` of it (its exact algorithm answers if there is
  not exactly one).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["bottleneck_exact", "to_diagonal", "MAX_PAIRS_PER_POINT", "BAND"]

MAX_PAIRS_PER_POINT = 256  # beyond this the pair is dense and non-local: GUDHI's turn
GROWTH = 1.5  # the threshold grows by this factor until feasible
BAND = 1e-12  # relative: GUDHI's fast bottleneck is off by a few units of the last bit


def to_diagonal(x):
    """L-infinity distance of each point to its projection on the diagonal: ``(birth -
    death) / 2`` computed as GUDHI computes it (the distance to the midpoint), so that the
    values agree with GUDHI's to the bit."""
    mid = (x[:, 0] + x[:, 1]) / 2.0
    return np.maximum(np.abs(x[:, 0] - mid), np.abs(x[:, 1] - mid))


@njit(cache=True)
def _covers_far_rows(indptr, indices, weights, far, threshold, edge_of, row_of):
    """Can every row with ``far`` True be matched to a column along the edges of weight
    <= threshold (CSR graph indptr, indices, weights)?  Hopcroft-Karp, stopping with False
    as soon as a phase finds no augmenting path while a far row is unmatched.  Rows whose
    search failed are marked dead for the rest of the phase (without it the search is
    exponential on layered graphs, as scipy's ``maximum_bipartite_matching`` is: scipy
    issue 26147).  The matching starts from ``edge_of`` (each row's matched edge, -1: none)
    and ``row_of`` (each column's row), pruned to the far rows and the edges within the
    threshold, and is left there (a maximum matching of the far rows when False)."""
    n_rows = indptr.size - 1
    dead = np.iinfo(np.int64).max
    stop = indptr[1:]
    unmatched = 0
    for u in range(n_rows):  # what of the given matching is allowed here
        e = edge_of[u]
        if e >= 0 and (not far[u] or weights[e] > threshold):
            row_of[indices[e]] = -1
            edge_of[u] = -1
    for u in range(n_rows):  # greedy start, the nearest free partner: most rows find one
        if not far[u] or edge_of[u] >= 0:
            continue
        unmatched += 1
        reach, best, nearest = False, -1, np.inf
        for k in range(indptr[u], stop[u]):
            if weights[k] > threshold:
                continue
            reach = True
            if row_of[indices[k]] < 0 and weights[k] < nearest:
                best, nearest = k, weights[k]
        if not reach:
            return False  # a far point with no partner within the threshold
        if best >= 0:
            row_of[indices[best]] = u
            edge_of[u] = best
            unmatched -= 1
    level = np.empty(n_rows, dtype=np.int64)
    queue = np.empty(n_rows, dtype=np.int64)
    stack = np.empty(n_rows, dtype=np.int64)
    edge = np.empty(n_rows, dtype=np.int64)
    while unmatched > 0:
        tail = 0
        for u in range(n_rows):
            if far[u] and edge_of[u] < 0:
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
                if weights[k] > threshold:
                    continue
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
            if not far[start] or edge_of[start] >= 0 or level[start] != 0:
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
                if weights[edge[u] - 1] > threshold:
                    continue
                w = row_of[v]
                if w < 0:  # a free column: flip the path on the stack
                    for t in range(top, -1, -1):
                        x = stack[t]
                        edge_of[x] = edge[x] - 1
                        row_of[indices[edge_of[x]]] = x
                        level[x] = dead
                    unmatched -= 1
                    break
                if level[w] == level[u] + 1:
                    top += 1
                    stack[top] = w
    return True


@njit(cache=True)
def _transpose(indptr, cols, dist, n_cols):
    """The CSR graph (indptr, cols, dist) seen from its columns."""
    t_indptr = np.zeros(n_cols + 1, dtype=np.int64)
    for c in cols:
        t_indptr[c + 1] += 1
    for c in range(n_cols):
        t_indptr[c + 1] += t_indptr[c]
    fill = t_indptr[:-1].copy()
    t_cols = np.empty(cols.size, dtype=np.int64)
    t_dist = np.empty(cols.size)
    for r in range(indptr.size - 1):
        for e in range(indptr[r], indptr[r + 1]):
            c = cols[e]
            t_cols[fill[c]] = r
            t_dist[fill[c]] = dist[e]
            fill[c] += 1
    return t_indptr, t_cols, t_dist


@njit(cache=True)
def _pairs_within(a, bx, by, b_index, radius, limit):
    """The pairs of A and B at L-infinity distance <= radius, as a CSR graph (indptr, cols,
    distances) over A's rows, and their count; empty arrays when there are more than
    ``limit``.  B is given sorted by its first coordinate (``bx``, ``by``, original
    ``b_index``): each row scans the B points whose first coordinate is within the radius."""
    n = a.shape[0]
    slack = 1e-9 * radius  # the window is a filter only: the distance decides below
    lo = np.searchsorted(bx, a[:, 0] - radius - slack, side="left")
    hi = np.searchsorted(bx, a[:, 0] + radius + slack, side="right")
    indptr = np.zeros(n + 1, np.int64)
    for i in range(n):
        for k in range(lo[i], hi[i]):
            if max(abs(a[i, 0] - bx[k]), abs(a[i, 1] - by[k])) <= radius:
                indptr[i + 1] += 1
        indptr[i + 1] += indptr[i]
        if indptr[i + 1] > limit:
            return indptr[:1], np.empty(0, np.int64), np.empty(0), indptr[i + 1]
    cols = np.empty(indptr[n], np.int64)
    dist = np.empty(indptr[n])
    e = 0
    for i in range(n):
        for k in range(lo[i], hi[i]):
            d = max(abs(a[i, 0] - bx[k]), abs(a[i, 1] - by[k]))
            if d <= radius:
                cols[e], dist[e] = b_index[k], d
                e += 1
    return indptr, cols, dist, indptr[n]


@njit(cache=True)
def _pays_at_least(a, pa, bx, by):
    """For every point of A the smaller of its distance to the diagonal (``pa``) and its
    L-infinity distance to the nearest point of B (given sorted by its first coordinate,
    ``bx``, ``by``): what a matching makes it pay at least.  A sweep outwards from its
    place in ``bx``, stopping where the first coordinate alone is farther."""
    out = pa.copy()
    nb = bx.size
    pos = np.searchsorted(bx, a[:, 0])
    for i in range(a.shape[0]):
        x, y, best = a[i, 0], a[i, 1], out[i]
        lo, hi = pos[i] - 1, pos[i]
        while True:
            d_lo = x - bx[lo] if lo >= 0 else np.inf
            d_hi = bx[hi] - x if hi < nb else np.inf
            if min(d_lo, d_hi) >= best:
                break
            if d_lo <= d_hi:
                d = max(d_lo, abs(y - by[lo]))
                lo -= 1
            else:
                d = max(d_hi, abs(y - by[hi]))
                hi += 1
            best = min(best, d)
        out[i] = best
    return out


class _Pairs:
    """The pairs of points of A and B within ``radius`` (L-infinity), as CSR graphs in both
    directions (``found``: `_pairs_within`'s graph over A's rows)."""

    def __init__(self, found, pa, pb, radius):
        self.pa, self.pb, self.radius = pa, pb, radius
        self.a_to_b = tuple(found)
        self.values = self.a_to_b[2]  # max |difference|: the double GUDHI computes
        self.b_to_a = _transpose(*self.a_to_b, pb.size)
        self.matchings = [(np.full(n, -1, np.int64), np.full(m, -1, np.int64))
                          for n, m in ((pa.size, pb.size), (pb.size, pa.size))]

    def feasible(self, t):
        """Is there a matching along these pairs of cost <= t (t <= radius)?  Each test
        starts from the matchings of the last feasible one (pruned to what t allows): in
        the bisection they need only a few augmenting paths more."""
        trial = [tuple(x.copy() for x in match) for match in self.matchings]
        if not (_covers_far_rows(*self.a_to_b, self.pa > t, t, *trial[0])
                and _covers_far_rows(*self.b_to_a, self.pb > t, t, *trial[1])):
            return False
        self.matchings = trial
        return True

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
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    # farthest from the diagonal first: the greedy start and the searches take the points
    # that must be matched first (1.6x faster than in birth order on the zoom windows)
    a = np.ascontiguousarray(a[np.argsort(-to_diagonal(a), kind="stable")])
    b = np.ascontiguousarray(b[np.argsort(-to_diagonal(b), kind="stable")])
    pa, pb = to_diagonal(a), to_diagonal(b)
    b_by_x, a_by_x = np.argsort(b[:, 0], kind="stable"), np.argsort(a[:, 0], kind="stable")
    bx, by = np.ascontiguousarray(b[b_by_x, 0]), np.ascontiguousarray(b[b_by_x, 1])
    ax, ay = np.ascontiguousarray(a[a_by_x, 0]), np.ascontiguousarray(a[a_by_x, 1])
    lower = max(float(np.max(_pays_at_least(a, pa, bx, by))),
                float(np.max(_pays_at_least(b, pb, ax, ay))))
    top = max(float(pa.max()), float(pb.max()))  # every point to the diagonal: feasible
    max_pairs = max_pairs_per_point * (pa.size + pb.size)
    limit = np.iinfo(np.int64).max if max_pairs > 2.0**62 else int(max_pairs)
    below, radius = -np.inf, lower
    while True:
        *found, count = _pairs_within(a, bx, by, b_by_x, radius, limit)
        if count > limit:
            return _gudhi(a, b, pa, pb)
        pairs = _Pairs(found, pa, pb, radius)
        if pairs.feasible(radius):
            break
        below = radius
        radius = min(GROWTH * radius, top) if radius > 0 else top * 2.0 ** -30
    if radius == lower:
        return lower  # a candidate value, and a lower bound
    return pairs.smallest_feasible(below)
