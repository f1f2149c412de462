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


@njit(cache=True, nogil=True)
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


# ------------------------------------------------------------------------------------------
# Indexed binary min-heaps over the diagonal arcs.  DS -> B_j has reduced cost
# dB_j + piS[DS] - piT_j, so the order of the m arcs out of DS is the order of the keys
# kB_j = dB_j - piT_j; likewise the backward arcs DT -> A_i (A_i matched to the diagonal)
# are ordered by kA_i = -dA_i - piS_i.  Dijkstra does not scan these arcs: it walks the
# heap lazily (a "stream": popping heap position p relaxes its node and exposes its two
# children), so a search that settles DS or DT only pays for the arcs it actually uses.
# ------------------------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _ih_swap(hk, hn, hpos, p, q):
    tk = hk[p]
    hk[p] = hk[q]
    hk[q] = tk
    tn = hn[p]
    hn[p] = hn[q]
    hn[q] = tn
    hpos[hn[p]] = p
    hpos[hn[q]] = q


@njit(cache=True, nogil=True)
def _ih_fix(hk, hn, hpos, size, p):
    """Restore the heap order around position p (key changed either way)."""
    while p > 0:
        par = (p - 1) >> 1
        if hk[par] < hk[p] or (hk[par] == hk[p] and hn[par] < hn[p]):
            break
        _ih_swap(hk, hn, hpos, p, par)
        p = par
    while True:
        c = 2 * p + 1
        if c >= size:
            break
        if c + 1 < size and (hk[c + 1] < hk[c] or (hk[c + 1] == hk[c] and hn[c + 1] < hn[c])):
            c += 1
        if hk[p] < hk[c] or (hk[p] == hk[c] and hn[p] < hn[c]):
            break
        _ih_swap(hk, hn, hpos, p, c)
        p = c


@njit(cache=True, nogil=True)
def _ih_set(hk, hn, hpos, sizebox, node, key):
    """Insert node with key, or change its key."""
    p = hpos[node]
    if p < 0:
        p = sizebox[0]
        sizebox[0] += 1
        hn[p] = node
        hpos[node] = p
    hk[p] = key
    _ih_fix(hk, hn, hpos, sizebox[0], p)


@njit(cache=True, nogil=True)
def _ih_remove(hk, hn, hpos, sizebox, node):
    p = hpos[node]
    if p < 0:
        return
    last = sizebox[0] - 1
    sizebox[0] = last
    hpos[node] = -1
    if p != last:
        hk[p] = hk[last]
        hn[p] = hn[last]
        hpos[hn[p]] = p
        _ih_fix(hk, hn, hpos, last, p)


@njit(cache=True, nogil=True)
def _shortest_path(s, n, m, nS, indptr, indices, cost, dA, dB, mateA, mateB, costB, piS, piT,
                   f, defT, dS, dT, finS, finT, predS, predT, predC, touched, hk, hv,
                   bk, bn, bsize, ak, an, asize):
    """Dijkstra on reduced costs from source s to the nearest free sink; returns (target, its
    distance D, touched count), labels left set. Heap codes: source nodes, sink nodes, then
    stream positions of the B-heap (DS -> B_j arcs) and of the A-heap (DT -> A_i arcs)."""
    cB = nS + m + 1
    cA = cB + m
    dS[s] = 0.0
    touched[0] = s
    nt = 1
    size = _hpush(hk, hv, 0, 0.0, s)
    target = -1
    D = 0.0
    while size > 0:
        key, code, size = _hpop(hk, hv, size)
        if code >= cA:  # stream of DT -> A_i (backward diagonal arcs)
            p = code - cA
            i = an[p]
            if not finS[i] and key < dS[i]:
                if dS[i] == INF:
                    touched[nt] = i
                    nt += 1
                dS[i] = key
                predS[i] = m
                size = _hpush(hk, hv, size, key, i)
            base = dT[m] + piT[m]
            for c in (2 * p + 1, 2 * p + 2):
                if c < asize:
                    rc = ak[c] + base
                    nd = rc if rc > dT[m] else dT[m]
                    size = _hpush(hk, hv, size, nd, cA + c)
            continue
        if code >= cB:  # stream of DS -> B_j
            p = code - cB
            j = bn[p]
            if not finT[j] and key < dT[j]:
                if dT[j] == INF:
                    touched[nt] = nS + j
                    nt += 1
                dT[j] = key
                predT[j] = n
                predC[j] = dB[j]
                size = _hpush(hk, hv, size, key, nS + j)
            base = dS[n] + piS[n]
            for c in (2 * p + 1, 2 * p + 2):
                if c < m:
                    rc = bk[c] + base
                    nd = rc if rc > dS[n] else dS[n]
                    size = _hpush(hk, hv, size, nd, cB + c)
            continue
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
                    rc = rc if rc > 0.0 else 0.0  # round-off below 0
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
                    rc = rc if rc > 0.0 else 0.0  # round-off below 0
                    nd = du + rc
                    if nd < dT[m]:
                        if dT[m] == INF:
                            touched[nt] = nS + m
                            nt += 1
                        dT[m] = nd
                        predT[m] = u
                        predC[m] = dA[u]
                        size = _hpush(hk, hv, size, nd, nS + m)
            else:  # DS: start the lazy stream over its m arcs
                pu = piS[n]
                if m > 0:
                    rc = bk[0] + du + pu
                    nd = rc if rc > du else du
                    size = _hpush(hk, hv, size, nd, cB)
                if not finT[m]:
                    rc = pu - piT[m]
                    rc = rc if rc > 0.0 else 0.0  # round-off below 0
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
                rc = rc if rc > 0.0 else 0.0  # round-off below 0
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
                if asize > 0:
                    rc = ak[0] + dv + pv
                    nd = rc if rc > dv else dv
                    size = _hpush(hk, hv, size, nd, cA)
                if f > 0 and not finS[n]:
                    rc = pv - piS[n]
                    rc = rc if rc > 0.0 else 0.0  # round-off below 0
                    nd = dv + rc
                    if nd < dS[n]:
                        if dS[n] == INF:
                            touched[nt] = n
                            nt += 1
                        dS[n] = nd
                        predS[n] = m
                        size = _hpush(hk, hv, size, nd, n)
    return target, D, nt


@njit(cache=True, nogil=True)
def _diagonal_heaps(n, m, dA, dB, mateA, piS, piT):
    """The indexed heaps of the diagonal arcs: DS -> B_j keyed by dB_j - piT_j, and DT -> A_i
    for the A_i matched to the diagonal, keyed by -dA_i - piS_i (keys, nodes, positions,
    sizes)."""
    bk = np.empty(max(m, 1))
    bn = np.empty(max(m, 1), np.int64)
    bpos = np.full(max(m, 1), -1, np.int64)
    bsz = np.zeros(1, np.int64)
    for j in range(m):
        _ih_set(bk, bn, bpos, bsz, j, dB[j] - piT[j])
    ak = np.empty(max(n, 1))
    an = np.empty(max(n, 1), np.int64)
    apos = np.full(max(n, 1), -1, np.int64)
    asz = np.zeros(1, np.int64)
    for i in range(n):
        if mateA[i] == m:
            _ih_set(ak, an, apos, asz, i, -dA[i] - piS[i])
    return bk, bn, bpos, bsz, ak, an, apos, asz


@njit(cache=True, inline="always")
def _update_potentials(nt, touched, n, m, nS, D, dA, dB, dS, dT, finS, finT, piS, piT,
                       ak, an, apos, asz, bk, bn, bpos, bsz):
    """After a search that ended at distance D: pi += min(d, D) - D on the touched nodes
    (keeping the diagonal heaps' keys), and their labels reset."""
    for t in range(nt):
        c = touched[t]
        if c < nS:
            if dS[c] < D:
                piS[c] += dS[c] - D
                if c < n and apos[c] >= 0:
                    _ih_set(ak, an, apos, asz, c, -dA[c] - piS[c])
            dS[c] = INF
            finS[c] = False
        else:
            v = c - nS
            if dT[v] < D:
                piT[v] += dT[v] - D
                if v < m:
                    _ih_set(bk, bn, bpos, bsz, v, dB[v] - piT[v])
            dT[v] = INF
            finT[v] = False


@njit(cache=True, inline="always")
def _augment(target, s, n, m, f, predS, predT, predC, mateA, mateB, costB, dA, piS,
             ak, an, apos, asz):
    """Send one unit from s to `target` along the predecessor labels (the DT -> A_i heap
    kept); returns the new flow DS -> DT."""
    v = target
    while True:
        u = predT[v]
        cuv = predC[v]
        vprev = predS[u] if u != s else -1
        if u < n:
            if v == m:
                _ih_set(ak, an, apos, asz, u, -dA[u] - piS[u])
            elif mateA[u] == m:
                _ih_remove(ak, an, apos, asz, u)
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
    return f


@njit(cache=True, nogil=True)
def solve_sparse_transport(n, m, indptr, indices, cost, dA, dB, state, warm, budget=-1,
                           stop=None):
    """Solve on the candidate graph.  ``state = (mateA, mateB, costB, piS, piT, fbox)``
    is updated in place; with ``warm`` it must hold a flow that satisfies the reduced-cost
    conditions (free rows allowed), otherwise it is initialised by column reduction.

    mateA[i] in 0..m-1 (matched B), m (diagonal) or -1; mateB[j] in 0..n-1, n (diagonal)
    or -1; costB[j] the cost of the arc carrying flow into B_j; fbox[0] = flow DS -> DT.
    Returns (number of augmentations, f, work) with work = number of nodes touched by all
    searches; with ``budget`` >= 0 the solve stops (n_aug = -1, state consistent but not
    optimal) once work exceeds it, or once ``stop[0]`` is set (another thread found the
    matching not local).  fbox is not reliably written back by Numba when it
    arrives inside a tuple, so the caller stores f itself."""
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
    cap = 4 * (indices.size + 4 * (n + m) + 8)
    hk = np.empty(cap)
    hv = np.empty(cap, np.int64)
    bk, bn, bpos, bsz, ak, an, apos, asz = _diagonal_heaps(n, m, dA, dB, mateA, piS, piT)
    n_aug = 0
    work = 0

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
                                       predS, predT, predC, touched, hk, hv,
                                       bk, bn, bsz[0], ak, an, asz[0])
        work += nt
        if target < 0:
            # cannot happen: the graph always contains the diagonal arcs
            raise RuntimeError("no augmenting path")
        _update_potentials(nt, touched, n, m, nS, D, dA, dB, dS, dT, finS, finT, piS, piT,
                           ak, an, apos, asz, bk, bn, bpos, bsz)
        f = _augment(target, s, n, m, f, predS, predT, predC, mateA, mateB, costB, dA, piS,
                     ak, an, apos, asz)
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
        if budget >= 0 and (work > budget or (stop is not None and stop[0] != 0)):
            fbox[0] = f
            return -1, f, work
    fbox[0] = f
    return n_aug, f, work


@njit(cache=True, nogil=True)
def row_violation(n, indptr, indices, cost, piS, piT):
    """max(0, -min reduced cost c_ij + piS_i - piT_j) over the arcs of every row."""
    viol = np.zeros(n)
    for i in range(n):
        for e in range(indptr[i], indptr[i + 1]):
            v = piT[indices[e]] - piS[i] - cost[e]
            if v > viol[i]:
                viol[i] = v
    return viol
