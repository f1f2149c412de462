"""Numba kernels: the candidate graph of the sparse W2 solvers in CSR (by A row, columns
ascending, no duplicate arcs) and its column view, built by counting sorts in O(arcs)."""

from __future__ import annotations

import numpy as np
from numba import njit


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
        seg = np.sort(tmp[cnt[i]:cnt[i + 1]])
        last = -1
        for t in range(seg.size):
            if seg[t] != last:
                tmp[out] = seg[t]
                out += 1
                last = seg[t]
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
def csc(m, indptr, indices, cost):
    """Column view of a CSR graph: (column pointers, rows ascending, costs)."""
    cptr = np.zeros(m + 1, np.int64)
    for e in range(indices.size):
        cptr[indices[e] + 1] += 1
    for j in range(m):
        cptr[j + 1] += cptr[j]
    fill = cptr[:m].copy()
    crow = np.empty(indices.size, np.int64)
    ccost = np.empty(indices.size)
    for i in range(indptr.size - 1):
        for e in range(indptr[i], indptr[i + 1]):
            j = indices[e]
            crow[fill[j]] = i
            ccost[fill[j]] = cost[e]
            fill[j] += 1
    return cptr, crow, ccost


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
