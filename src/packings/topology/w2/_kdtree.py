"""Numba kernel: the certificate of the sparse W2 solvers, as a branch-and-bound query on
a 2-D k-d tree over the B points with the largest potential of each subtree.

For every A point i we need the B points j with ``|a_i - b_j|^2 - q_j < u_i`` over the
complete graph (u_i: what i pays now, q_j: the B potential).  For a subtree with bounding
box R and largest potential Q, ``dist(a_i, R)^2 - Q`` is a lower bound on that value for
all its points, so a subtree whose bound is not below the cut-off is skipped.  The
cut-off is u_i until ``per_row`` violating points are held; then the largest value held.
The smallest value of the row is therefore always found (the row's violation is exact)
and so are its ``per_row`` most violating points.

The tree depends on the B positions only; the subtree maxima are refreshed from q at every
call (O(m)).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

LEAF = 8
_EPS = 2.220446049250313e-16


@njit(cache=True, nogil=True)
def build_tree(x, leaf):
    """k-d tree over the rows of ``x`` (m, 2): median splits along the wider side.

    Returns (perm, start, end, left, box): node t holds the points ``perm[start[t]:end[t]]``;
    ``left[t]`` is its first child (the second is ``left[t] + 1``; -1 for a leaf);
    ``box[t]`` = (xmin, xmax, ymin, ymax).  Children have larger indices than parents."""
    m = x.shape[0]
    cap = 4 * (m // max(leaf, 1) + 1) + 4
    perm = np.arange(m)
    start = np.empty(cap, np.int64)
    end = np.empty(cap, np.int64)
    left = np.full(cap, -1, np.int64)
    box = np.empty((cap, 4))
    stack = np.empty(cap, np.int64)
    start[0] = 0
    end[0] = m
    count = 1
    ns = 1
    stack[0] = 0
    while ns > 0:
        ns -= 1
        t = stack[ns]
        s, e = start[t], end[t]
        x0 = np.inf
        x1 = -np.inf
        y0 = np.inf
        y1 = -np.inf
        for p in range(s, e):
            j = perm[p]
            x0 = min(x0, x[j, 0])
            x1 = max(x1, x[j, 0])
            y0 = min(y0, x[j, 1])
            y1 = max(y1, x[j, 1])
        box[t, 0] = x0
        box[t, 1] = x1
        box[t, 2] = y0
        box[t, 3] = y1
        if e - s <= leaf:
            continue
        d = 0 if x1 - x0 >= y1 - y0 else 1
        seg = perm[s:e].copy()
        order = np.argsort(x[seg, d], kind="mergesort")
        for p in range(e - s):
            perm[s + p] = seg[order[p]]
        mid = (s + e) // 2
        c = count
        count += 2
        left[t] = c
        start[c] = s
        end[c] = mid
        start[c + 1] = mid
        end[c + 1] = e
        stack[ns] = c + 1
        stack[ns + 1] = c
        ns += 2
    return perm, start[:count], end[:count], left[:count], box[:count]


@njit(cache=True, nogil=True)
def _subtree_max(perm, start, end, left, q):
    nn = start.size
    qmax = np.empty(nn)
    for t in range(nn - 1, -1, -1):
        if left[t] < 0:
            v = -np.inf
            for p in range(start[t], end[t]):
                v = max(v, q[perm[p]])
            qmax[t] = v
        else:
            qmax[t] = max(qmax[left[t]], qmax[left[t] + 1])
    return qmax


@njit(cache=True, nogil=True)
def _bound(ax, ay, box, t, qmax):
    dx = max(box[t, 0] - ax, 0.0, ax - box[t, 1])
    dy = max(box[t, 2] - ay, 0.0, ay - box[t, 3])
    return dx * dx + dy * dy - qmax[t]


@njit(cache=True, nogil=True)
def _worse(v1, j1, v2, j2):
    """(v1, j1) comes after (v2, j2) in the order (value, column)."""
    return v1 > v2 or (v1 == v2 and j1 > j2)


@njit(cache=True, nogil=True)
def _sift_down(hv, hj, size, k, v, j):
    """Put (v, j) at position k of the max-heap hv[:size] (order: value, then column) and
    sift it down."""
    while True:
        ch = 2 * k + 1
        if ch >= size:
            break
        if ch + 1 < size and _worse(hv[ch + 1], hj[ch + 1], hv[ch], hj[ch]):
            ch += 1
        if not _worse(hv[ch], hj[ch], v, j):
            break
        hv[k] = hv[ch]
        hj[k] = hj[ch]
        k = ch
    hv[k] = v
    hj[k] = j


@njit(cache=True, nogil=True)
def _row(i, a, b, u, q, box, perm, start, end, left, qmax, per_row, noise, tol, row_viol,
         count, cols, hv, hj, stack, slb):
    """The branch-and-bound query of row i (see ``certify``)."""
    ax = a[i, 0]
    ay = a[i, 1]
    ui = u[i]
    report = ui - noise
    cut = ui
    best = np.inf
    size = 0
    ns = 1
    stack[0] = 0
    slb[0] = _bound(ax, ay, box, 0, qmax)
    while ns > 0:
        ns -= 1
        t = stack[ns]
        if slb[ns] >= cut + tol:
            continue
        c = left[t]
        if c >= 0:
            l0 = _bound(ax, ay, box, c, qmax)
            l1 = _bound(ax, ay, box, c + 1, qmax)
            near, far = (c, c + 1) if l0 <= l1 else (c + 1, c)
            stack[ns] = far
            slb[ns] = max(l0, l1)
            stack[ns + 1] = near
            slb[ns + 1] = min(l0, l1)
            ns += 2
            continue
        for p in range(start[t], end[t]):
            j = perm[p]
            dx = ax - b[j, 0]
            dy = ay - b[j, 1]
            v = dx * dx + dy * dy - q[j]
            best = min(best, v)
            if v >= report or per_row == 0:
                continue
            if size < per_row:
                k = size  # sift up
                size += 1
                while k > 0:
                    par = (k - 1) // 2
                    if not _worse(v, j, hv[par], hj[par]):
                        break
                    hv[k] = hv[par]
                    hj[k] = hj[par]
                    k = par
                hv[k] = v
                hj[k] = j
            elif _worse(hv[0], hj[0], v, j):
                _sift_down(hv, hj, size, 0, v, j)  # replace the root
            if size == per_row:
                cut = min(cut, hv[0])
    if best < ui:
        row_viol[i] = ui - best  # inf for u_i = inf: nearest-neighbour use
    count[i] = size
    # heap sort in place: most violating first (ties by column)
    for last in range(size - 1, 0, -1):
        v, j = hv[last], hj[last]
        hv[last], hj[last] = hv[0], hj[0]
        _sift_down(hv, hj, last, 0, v, j)
    for r in range(size):
        cols[i, r] = hj[r]


ROWS_PER_TASK = 256


@njit(cache=True, parallel=True, nogil=True)
def certify(a, b, u, q, tree, per_row, noise, order):
    """Violations of ``|a_i - b_j|^2 - q_j >= u_i`` over all (i, j).

    Returns (row_viol, count, cols): ``row_viol[i] = max(0, u_i - min_j(...))`` (exact up
    to round-off of the bounds), and for row i its ``count[i] <= per_row`` most violating
    columns ``cols[i, :count[i]]`` (violation above ``noise``), most violating first (ties
    by column).  Rows are independent: blocks of them, taken in the order ``order`` (a
    permutation of the rows), run on Numba's threads, with the same result for any thread
    count and any order."""
    perm, start, end, left, box = tree
    n = a.shape[0]
    qmax = _subtree_max(perm, start, end, left, q)
    scale = 0.0
    for j in range(q.size):
        scale = max(scale, abs(q[j]))
    for i in range(n):
        if abs(u[i]) < np.inf:
            scale = max(scale, abs(u[i]))
    tol = 8.0 * _EPS * (scale + (np.abs(a).max() + np.abs(b).max()) ** 2)
    row_viol = np.zeros(n)
    count = np.zeros(n, np.int64)
    cols = np.empty((n, max(per_row, 1)), np.int64)
    tasks = (n + ROWS_PER_TASK - 1) // ROWS_PER_TASK
    for task in prange(tasks):
        hv = np.empty(max(per_row, 1))  # binary max-heap of the held (value, column)
        hj = np.empty(max(per_row, 1), np.int64)
        stack = np.empty(start.size, np.int64)
        slb = np.empty(start.size)
        for t in range(task * ROWS_PER_TASK, min(n, (task + 1) * ROWS_PER_TASK)):
            i = order[t]
            _row(i, a, b, u, q, box, perm, start, end, left, qmax, per_row, noise, tol,
                 row_viol, count, cols, hv, hj, stack, slb)
    return row_viol, count, cols
