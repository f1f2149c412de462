"""Numba kernels: the candidate graph of the sparse W2 solvers in CSR (by A row, columns
ascending, no duplicate arcs; SSP), and the padded graph with its column view (the
auction), built by counting sorts in O(arcs)."""

from __future__ import annotations

import numpy as np
from numba import njit

SORT_IN_PLACE = 128  # rows up to this many arcs: insertion sort in place, no allocation


@njit(cache=True, nogil=True, inline="always")
def _sort_segment(x, s, e):
    """Sort x[s:e] in place: insertion sort for the rows of candidate graphs (~2k arcs: csr
    of the zoom windows' graphs 0.52x / 0.65x / 0.88x the time of np.sort's copy per row for
    k = 8 / 16 / 32), np.sort for longer rows."""
    if e - s > SORT_IN_PLACE:
        x[s:e] = np.sort(x[s:e])
        return
    for p in range(s + 1, e):
        v = x[p]
        q = p - 1
        while q >= s and x[q] > v:
            x[q + 1] = x[q]
            q -= 1
        x[q + 1] = v


@njit(cache=True, nogil=True)
def csr(n, rows, cols, a, b):
    """CSR of the arcs (rows[e], cols[e]) without duplicates, with their costs
    |a_i - b_j|^2.  Returns (indptr, indices, cost, row of every arc)."""
    cnt = np.zeros(n + 1, np.int64)
    for e in range(rows.size):
        cnt[rows[e] + 1] += 1
    for i in range(n):
        cnt[i + 1] += cnt[i]
    fill = cnt[:n].copy()
    tmp = np.empty(rows.size, np.int64)
    for e in range(rows.size):
        r = rows[e]
        tmp[fill[r]] = cols[e]
        fill[r] += 1
    indptr = np.zeros(n + 1, np.int64)
    out = 0
    for i in range(n):
        s, e = cnt[i], cnt[i + 1]
        _sort_segment(tmp, s, e)
        last = -1
        for t in range(s, e):
            if tmp[t] != last:
                tmp[out] = tmp[t]
                out += 1
                last = tmp[t]
        indptr[i + 1] = out
    indices = tmp[:out].copy()
    cost = np.empty(out)
    arc_row = np.empty(out, np.int64)
    for i in range(n):
        for e in range(indptr[i], indptr[i + 1]):
            j = indices[e]
            dx = a[i, 0] - b[j, 0]
            dy = a[i, 1] - b[j, 1]
            cost[e] = dx * dx + dy * dy
            arc_row[e] = i
    return indptr, indices, cost, arc_row


@njit(cache=True, nogil=True)
def csr_add(indptr, indices, cost, rows, cols, a, b):
    """The CSR graph with the arcs (rows[e], cols[e]) added (duplicates dropped): a merge of
    every row's sorted columns with its sorted new ones, O(arcs + new log new).  Returns
    (indptr, indices, cost, row of every arc)."""
    n = indptr.size - 1
    cnt = np.zeros(n + 1, np.int64)
    for e in range(rows.size):
        cnt[rows[e] + 1] += 1
    for i in range(n):
        cnt[i + 1] += cnt[i]
    fill = cnt[:n].copy()
    new = np.empty(rows.size, np.int64)
    for e in range(rows.size):
        new[fill[rows[e]]] = cols[e]
        fill[rows[e]] += 1
    cap = indices.size + rows.size
    out_ptr = np.zeros(n + 1, np.int64)
    out_idx = np.empty(cap, np.int64)
    out_cost = np.empty(cap)
    out_row = np.empty(cap, np.int64)
    o = 0
    for i in range(n):
        seg = np.sort(new[cnt[i]:cnt[i + 1]])
        p = indptr[i]
        pe = indptr[i + 1]
        t = 0
        last = -1
        while p < pe or t < seg.size:
            if t >= seg.size or (p < pe and indices[p] <= seg[t]):
                j = indices[p]
                c = cost[p]
                p += 1
            else:
                j = seg[t]
                t += 1
                dx = a[i, 0] - b[j, 0]
                dy = a[i, 1] - b[j, 1]
                c = dx * dx + dy * dy
            if j == last:
                continue
            out_idx[o] = j
            out_cost[o] = c
            out_row[o] = i
            o += 1
            last = j
        out_ptr[i + 1] = o
    return out_ptr, out_idx[:o].copy(), out_cost[:o].copy(), out_row[:o].copy()


# Padded graphs of the auction: row i's arcs are ``indices[rs[i]:re[i]]``, with free slots up
# to ``rs[i + 1]``; the column view likewise (``cs``, ``ce``; rows of a column in insertion
# order).  Column generation then writes the few new arcs of a round in place instead of
# rebuilding ~3 million arcs (and touching that much fresh memory) every round.  The graph
# holds no costs: the kernels compute them from the points (`arc_cost`), which reads 4
# bytes per arc instead of 12 and halves the memory of the graph.


@njit(cache=True, nogil=True, inline="always")
def arc_cost(a, b, i, j):
    """|a_i - b_j|^2, the same floating-point operations wherever an arc's cost is needed."""
    dx = a[i, 0] - b[j, 0]
    dy = a[i, 1] - b[j, 1]
    return dx * dx + dy * dy


@njit(cache=True, nogil=True)
def max_arc_cost(rs, re, idx, a, b):
    top = 0.0
    for i in range(re.size):
        for e in range(rs[i], re[i]):
            top = max(top, arc_cost(a, b, i, idx[e]))
    return top


@njit(cache=True, nogil=True)
def _layout(counts, pad):
    start = np.zeros(counts.size + 1, np.int64)
    for i in range(counts.size):
        start[i + 1] = start[i] + counts[i] + pad
    return start


@njit(cache=True, nogil=True)
def padded(m, indptr, indices, pad):
    """Padded copy of a CSR graph with its column view, ``pad`` free slots per row and per
    column: (rs, re, indices, cs, ce, crow)."""
    n = indptr.size - 1
    counts = indptr[1:] - indptr[:-1]
    rs = _layout(counts, pad)
    re = rs[:n] + counts
    idx = np.zeros(rs[n], np.int32)
    for i in range(n):
        o = rs[i]
        for e in range(indptr[i], indptr[i + 1]):
            idx[o] = indices[e]
            o += 1
    cs, ce, crow = column_view(m, rs, re, idx, pad)
    return rs, re, idx, cs, ce, crow


@njit(cache=True, nogil=True)
def _has(idx, lo, hi, j):
    for e in range(lo, hi):
        if idx[e] == j:
            return True
    return False


@njit(cache=True, nogil=True)
def add_in_place(rs, re, idx, cs, ce, crow, bi, bj, columns=True):
    """Write the arcs (bi[e], bj[e]) not yet in the padded graph into its free slots (with
    ``columns`` False, into the rows only: the caller rebuilds the column view).  Returns
    how many were added, or (graph unchanged) -1 when a row, -2 when a column has too few
    free slots."""
    n, m = re.size, ce.size
    need_r = np.zeros(n, np.int64)
    need_c = np.zeros(m, np.int64)
    for e in range(bi.size):
        need_r[bi[e]] += 1
        need_c[bj[e]] += 1
    for i in range(n):
        if re[i] + need_r[i] > rs[i + 1]:
            return -1
    if columns:
        for j in range(m):
            if ce[j] + need_c[j] > cs[j + 1]:
                return -2
    added = 0
    for e in range(bi.size):
        i, j = bi[e], bj[e]
        if _has(idx, rs[i], re[i], j):
            continue
        idx[re[i]] = j
        re[i] += 1
        if columns:
            crow[ce[j]] = i
            ce[j] += 1
        added += 1
    return added


@njit(cache=True, nogil=True)
def column_view(m, rs, re, idx, pad):
    """The padded column view of a padded graph's rows: (cs, ce, crow), ``pad`` free slots
    per column."""
    n = re.size
    ccount = np.zeros(m, np.int64)
    for i in range(n):
        for e in range(rs[i], re[i]):
            ccount[idx[e]] += 1
    cs = _layout(ccount, pad)
    ce = cs[:m].copy()
    crow = np.zeros(cs[m], np.int32)
    for i in range(n):
        for e in range(rs[i], re[i]):
            j = idx[e]
            crow[ce[j]] = i
            ce[j] += 1
    return cs, ce, crow


@njit(cache=True, nogil=True)
def union(n, m, near_ab, near_ba, rs, re, idx, rows, cols):
    """CSR (no duplicates; a row's arcs in the order: its nearest B points, the B points it
    is among the nearest of, its arcs in the graph (rs, re, idx), the extra arcs (rows,
    cols)) of the union of those arc sets: (indptr, indices).  ``near_ab`` (n, ka) and
    ``near_ba`` (m, kb) may have no columns."""
    ka, kb = near_ab.shape[1], near_ba.shape[1]
    cnt = np.zeros(n + 1, np.int64)
    for j in range(m):
        for t in range(kb):
            cnt[near_ba[j, t] + 1] += 1
    for e in range(rows.size):
        cnt[rows[e] + 1] += 1
    for i in range(n):
        cnt[i + 1] += ka + (re[i] - rs[i])
    for i in range(n):
        cnt[i + 1] += cnt[i]
    fill = cnt[:n].copy()
    tmp = np.empty(cnt[n], np.int32)
    for i in range(n):
        for t in range(ka):
            tmp[fill[i]] = near_ab[i, t]
            fill[i] += 1
    for j in range(m):
        for t in range(kb):
            i = near_ba[j, t]
            tmp[fill[i]] = j
            fill[i] += 1
    for i in range(n):
        for e in range(rs[i], re[i]):
            tmp[fill[i]] = idx[e]
            fill[i] += 1
    for e in range(rows.size):
        tmp[fill[rows[e]]] = cols[e]
        fill[rows[e]] += 1
    stamp = np.full(m, -1, np.int64)
    indptr = np.zeros(n + 1, np.int64)
    out = 0
    for i in range(n):
        for e in range(cnt[i], cnt[i + 1]):
            j = tmp[e]
            if stamp[j] != i:
                stamp[j] = i
                tmp[out] = j
                out += 1
        indptr[i + 1] = out
    return indptr, tmp[:out]
