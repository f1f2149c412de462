"""Numba kernel: exact min-cost flow for the diagram-matching (transport) problem on a
sparse candidate graph, by successive shortest paths (Dijkstra with node potentials).

Nodes.  Source side: A_0..A_{n-1} (supply 1 each) and the diagonal DS = index n
(supply m).  Sink side: B_0..B_{m-1} (demand 1 each) and the diagonal DT = index m
(demand n).  Arcs (all source -> sink): candidate A_i -> B_j (cost c_ij, cap 1),
A_i -> DT (cost dA_i, cap 1), DS -> B_j (cost dB_j, cap 1), DS -> DT (cost 0, cap inf).
This is the (n+1) x (m+1) transport form of the usual (n+m) x (n+m) augmented
assignment problem (all diagonal copies merged into one node on each side), so the
diagonal needs two dual variables instead of n + m.

Reduced cost of an arc u -> v:  c(u, v) + pi(u) - pi(v) >= 0 is maintained for EVERY
forward arc, including those carrying flow (unit supplies/demands make capacities
redundant, so we treat forward arcs as uncapacitated; a second unit could never be
routed through them on a simple path, but relaxing them keeps flowed arcs tight).  This
makes (piS, piT) a feasible dual of the uncapacitated LP, not just of the residual
graph,
(up to round-off; negative values are clipped to 0 inside Dijkstra).  On return the flow
is optimal on the candidate graph and (piS, piT) is a dual certificate for it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

INF = np.inf


@njit(cache=True, inline="always")
def _hpush(hk, hv, size, key, val):
    pos = size
    hk[pos] = key
    hv[pos] = val
    while pos > 0:
        par = (pos - 1) >> 1
        if hk[par] <= key:
            break
        hk[pos] = hk[par]
        hv[pos] = hv[par]
        pos = par
    hk[pos] = key
    hv[pos] = val
    return size + 1


@njit(cache=True, inline="always")
def _hpop(hk, hv, size):
    key = hk[0]
    val = hv[0]
    size -= 1
    if size > 0:
        lk = hk[size]
        lv = hv[size]
        pos = 0
        while True:
            c = 2 * pos + 1
            if c >= size:
                break
            if c + 1 < size and hk[c + 1] < hk[c]:
                c += 1
            if hk[c] >= lk:
                break
            hk[pos] = hk[c]
            hv[pos] = hv[c]
            pos = c
        hk[pos] = lk
        hv[pos] = lv
    return key, val, size


@njit(cache=True)
def _column_reduction(n, m, indptr, indices, cost, dB, mateA, mateB, costB, piS, piT, fbox):
    """Initial flow and duals: piT[v] = the cheapest incoming arc, assigned if its source is
    free."""
    mateA[:] = -1
    mateB[:] = -1
    piS[:] = 0.0
    # column reduction: piT[v] = cheapest incoming arc, assign if source free
    argB = np.full(m, n, np.int64)
    for j in range(m):
        piT[j] = dB[j]
    for i in range(n):
        for e in range(indptr[i], indptr[i + 1]):
            j = indices[e]
            if cost[e] < piT[j]:
                piT[j] = cost[e]
                argB[j] = i
    piT[m] = 0.0  # DS -> DT costs 0 and every A_i -> DT costs >= 0
    K = 0
    for j in range(m):
        s = argB[j]
        if s == n:
            mateB[j] = n
            costB[j] = dB[j]
            K += 1
        elif mateA[s] == -1:
            mateA[s] = j
            mateB[j] = s
            costB[j] = piT[j]
    fbox[0] = min(m - K, n)


@njit(cache=True)
def _shortest_path(s, n, m, nS, indptr, indices, cost, dA, dB, mateA, mateB, costB, piS, piT,
                   f, defT, dS, dT, finS, finT, predS, predT, predC, touched, hk, hv):
    """Dijkstra on reduced costs from source node s to the nearest free sink node. Returns
    (target, its distance D, number of touched nodes); labels stay set for the caller."""
    nt = 0
    size = 0
    dS[s] = 0.0
    touched[nt] = s
    nt += 1
    size = _hpush(hk, hv, size, 0.0, s)
    target = -1
    D = 0.0
    while size > 0:
        key, code, size = _hpop(hk, hv, size)
        if code < nS:
            u = code
            if finS[u] or key > dS[u]:
                continue
            finS[u] = True
            du = key
            if u < n:
                pu = piS[u]
                for e in range(indptr[u], indptr[u + 1]):
                    j = indices[e]
                    if finT[j]:
                        continue
                    rc = cost[e] + pu - piT[j]
                    if rc < 0.0:
                        rc = 0.0
                    nd = du + rc
                    if nd < dT[j]:
                        if dT[j] == INF:
                            touched[nt] = nS + j
                            nt += 1
                        dT[j] = nd
                        predT[j] = u
                        predC[j] = cost[e]
                        size = _hpush(hk, hv, size, nd, nS + j)
                if not finT[m]:
                    rc = dA[u] + pu - piT[m]
                    if rc < 0.0:
                        rc = 0.0
                    nd = du + rc
                    if nd < dT[m]:
                        if dT[m] == INF:
                            touched[nt] = nS + m
                            nt += 1
                        dT[m] = nd
                        predT[m] = u
                        predC[m] = dA[u]
                        size = _hpush(hk, hv, size, nd, nS + m)
            else:  # DS
                pu = piS[n]
                for j in range(m):
                    if finT[j]:
                        continue
                    rc = dB[j] + pu - piT[j]
                    if rc < 0.0:
                        rc = 0.0
                    nd = du + rc
                    if nd < dT[j]:
                        if dT[j] == INF:
                            touched[nt] = nS + j
                            nt += 1
                        dT[j] = nd
                        predT[j] = n
                        predC[j] = dB[j]
                        size = _hpush(hk, hv, size, nd, nS + j)
                if not finT[m]:
                    rc = pu - piT[m]
                    if rc < 0.0:
                        rc = 0.0
                    nd = du + rc
                    if nd < dT[m]:
                        if dT[m] == INF:
                            touched[nt] = nS + m
                            nt += 1
                        dT[m] = nd
                        predT[m] = n
                        predC[m] = 0.0
                        size = _hpush(hk, hv, size, nd, nS + m)
        else:
            v = code - nS
            if finT[v] or key > dT[v]:
                continue
            finT[v] = True
            dv = key
            if v < m:
                if mateB[v] == -1:
                    target = v
                    D = dv
                    break
                u = mateB[v]
                if finS[u]:
                    continue
                rc = -costB[v] + piT[v] - piS[u]
                if rc < 0.0:
                    rc = 0.0
                nd = dv + rc
                if nd < dS[u]:
                    if dS[u] == INF:
                        touched[nt] = u
                        nt += 1
                    dS[u] = nd
                    predS[u] = v
                    size = _hpush(hk, hv, size, nd, u)
            else:  # DT
                if defT > 0:
                    target = m
                    D = dv
                    break
                pv = piT[m]
                for i in range(n):
                    if mateA[i] != m or finS[i]:
                        continue
                    rc = -dA[i] + pv - piS[i]
                    if rc < 0.0:
                        rc = 0.0
                    nd = dv + rc
                    if nd < dS[i]:
                        if dS[i] == INF:
                            touched[nt] = i
                            nt += 1
                        dS[i] = nd
                        predS[i] = m
                        size = _hpush(hk, hv, size, nd, i)
                if f > 0 and not finS[n]:
                    rc = pv - piS[n]
                    if rc < 0.0:
                        rc = 0.0
                    nd = dv + rc
                    if nd < dS[n]:
                        if dS[n] == INF:
                            touched[nt] = n
                            nt += 1
                        dS[n] = nd
                        predS[n] = m
                        size = _hpush(hk, hv, size, nd, n)
    return target, D, nt


@njit(cache=True)
def solve_sparse_transport(n, m, indptr, indices, cost, dA, dB, state, warm):
    """Solve on the candidate graph.  ``state = (mateA, mateB, costB, piS, piT, fbox)``
    is updated in place; with ``warm`` it must hold a flow that satisfies the reduced-cost
    conditions (free rows allowed), otherwise it is initialised by column reduction.

    mateA[i] in 0..m-1 (matched B), m (diagonal) or -1; mateB[j] in 0..n-1, n (diagonal)
    or -1; costB[j] the cost of the arc carrying flow into B_j; fbox[0] = flow DS -> DT.
    Returns (number of augmentations, f); fbox is not reliably written back by Numba
    when it arrives inside a tuple, so the caller stores f itself."""
    mateA, mateB, costB, piS, piT, fbox = state
    if not warm:
        _column_reduction(n, m, indptr, indices, cost, dB, mateA, mateB, costB, piS, piT, fbox)
    f = fbox[0]
    K = 0
    for j in range(m):
        if mateB[j] == n:
            K += 1
    nDT = 0
    for i in range(n):
        if mateA[i] == m:
            nDT += 1
    exS = m - K - f
    defT = n - nDT - f

    nS = n + 1
    nT = m + 1
    dS = np.full(nS, INF)
    dT = np.full(nT, INF)
    finS = np.zeros(nS, np.bool_)
    finT = np.zeros(nT, np.bool_)
    predS = np.full(nS, -1, np.int64)
    predT = np.full(nT, -1, np.int64)
    predC = np.zeros(nT)  # cost of the forward arc that reached a sink node
    touched = np.empty(nS + nT, np.int64)
    cap = 4 * (indices.size + 2 * (n + m) + 8)
    hk = np.empty(cap)
    hv = np.empty(cap, np.int64)
    n_aug = 0

    free = [i for i in range(n) if mateA[i] == -1]
    qi = 0
    while True:
        if qi < len(free):
            s = free[qi]
            qi += 1
        elif exS > 0:
            s = n
        else:
            break
        target, D, nt = _shortest_path(s, n, m, nS, indptr, indices, cost, dA, dB, mateA,
                                       mateB, costB, piS, piT, f, defT, dS, dT, finS, finT,
                                       predS, predT, predC, touched, hk, hv)
        if target < 0:
            # cannot happen: the graph always contains the diagonal arcs
            raise RuntimeError("no augmenting path")
        # ---------------- potentials: pi += min(d, D) - D ----------------
        for t in range(nt):
            c = touched[t]
            if c < nS:
                if dS[c] < D:
                    piS[c] += dS[c] - D
                dS[c] = INF
                finS[c] = False
            else:
                v = c - nS
                if dT[v] < D:
                    piT[v] += dT[v] - D
                dT[v] = INF
                finT[v] = False
        # ---------------- augment one unit along the path ----------------
        v = target
        while True:
            u = predT[v]
            cuv = predC[v]
            vprev = predS[u] if u != s else -1
            if u < n:
                mateA[u] = v
                if v < m:
                    mateB[v] = u
                    costB[v] = cuv
            else:
                if v < m:
                    mateB[v] = n
                    costB[v] = cuv
                else:
                    f += 1
            if u == s:
                break
            if u == n and vprev == m:
                f -= 1
            v = vprev
        if s == n:
            exS -= 1
        if target == m:
            defT -= 1
        n_aug += 1
        for t in range(nt):
            c = touched[t]
            if c < nS:
                predS[c] = -1
            else:
                predT[c - nS] = -1
    fbox[0] = f
    return n_aug, f


@njit(cache=True)
def is_candidate(rows, idx, indptr, indices):
    """out[r, t] = (rows[r], idx[r, t]) is an arc of the CSR graph (sorted columns)."""
    R, Kq = idx.shape
    out = np.zeros((R, Kq), np.bool_)
    for r in range(R):
        lo0 = indptr[rows[r]]
        hi0 = indptr[rows[r] + 1]
        for t in range(Kq):
            j = idx[r, t]
            lo = lo0
            hi = hi0
            while lo < hi:
                mid = (lo + hi) >> 1
                if indices[mid] < j:
                    lo = mid + 1
                else:
                    hi = mid
            out[r, t] = lo < hi0 and indices[lo] == j
    return out

