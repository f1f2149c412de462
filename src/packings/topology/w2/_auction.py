"""Numba kernel: forward-reverse auction with epsilon-scaling for the diagram matching
problem on a sparse candidate graph (Bertsekas' auction for asymmetric assignment).

Matching LP.  min sum c_ij x_ij + sum dA_i y_i + sum dB_j z_j with every A_i taking one B_j
or its diagonal projection (y_i) and every B_j taken by at most one A_i or left to its own
projection (z_j).  Its dual, written with B prices p_j >= 0 above the "reservation" dB_j:

    max  sum_i u_i + sum_j (dB_j - p_j)   s.t.  u_i <= c_ij - dB_j + p_j,  u_i <= dA_i.

The persons are the A points, the objects the B points; the diagonal is an object of
unlimited room at price 0 (no competition).  A person's cost of B_j is c_ij - dB_j + p_j.
Forward bids raise prices (person i takes its cheapest object and raises its price by
the margin to the second cheapest plus eps); a B point left without a person at a price
above 0 breaks complementary slackness, so each phase ends with reverse bids: such a B
point lowers its price just enough to take the person that gains most from it, whose old
B point then does the same, until every free B point is at price 0.  Then

    cost - dual = sum_i slack_i <= 2 n eps

(slack_i = what i pays minus its cheapest option).  The caller computes that dual exactly
over the complete graph (the certificate) and adds the arcs it finds violated.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ._graph import arc_cost

INF = np.inf
FLOOR_ULPS = 8.0  # least eps, in units of round-off of the largest price: bids always move it


@njit(cache=True, nogil=True)
def _forward(i, m, rs, re, indices, a, b, dA, q, asg, own, pay, eps):
    """Bid of person i; returns the person it evicts (-1 none)."""
    w1 = dA[i]
    o1 = m
    w2 = INF
    # branch-free best two (selects instead of jumps: about 2x faster, same result)
    for e in range(rs[i], re[i]):
        j = indices[e]
        w = arc_cost(a, b, i, j) - q[j]
        o1 = j if w < w1 else o1
        w2 = min(w2, max(w1, w))
        w1 = min(w1, w)
    asg[i] = o1
    if o1 == m:
        pay[i] = w1
        return -1
    if w2 == INF:
        w2 = w1
    q[o1] -= (w2 - w1) + eps
    pay[i] = w2 + eps
    old = own[o1]
    own[o1] = i
    return old


@njit(cache=True, nogil=True)
def _reverse(j, m, cs, ce, crow, a, b, dB, q, asg, own, pay, eps):
    """Reverse bid of the free B point j (q_j < dB_j: price > 0); returns the B point its
    new person leaves (-1 none: that person came from the diagonal, or j stays free at
    price 0)."""
    s1 = INF
    s2 = INF
    i1 = -1
    c1 = 0.0
    for e in range(cs[j], ce[j]):
        i = crow[e]
        c = arc_cost(a, b, i, j)
        s = c - pay[i]  # least potential q_j at which i gains nothing by moving
        better = s < s1
        i1 = i if better else i1
        c1 = c if better else c1
        s2 = min(s2, max(s1, s))
        s1 = min(s1, s)
    new = s2 + eps
    if new < q[j]:
        new = q[j]
    if new > dB[j]:
        new = dB[j]
    q[j] = new
    if i1 < 0 or s1 > new:
        return -1  # nobody gains from j even at price 0: free at price 0
    old = asg[i1]
    own[j] = i1
    asg[i1] = j
    pay[i1] = c1 - new
    if old < m:
        own[old] = -1
        return old
    return -1


@njit(cache=True, nogil=True)
def _phase(n, m, rs, re, indices, cs, ce, crow, a, b, dA, dB, q, asg, own, pay, eps,
           stack, free_rows, nfree, budget):
    """Forward bids of the ``nfree`` persons in ``free_rows`` until all are placed, then
    reverse bids of the free B points with a positive price.  Returns the bids made."""
    bids = 0
    ns = nfree
    for t in range(nfree):
        stack[t] = free_rows[t]
    while ns > 0 and bids < budget:
        ns -= 1
        old = _forward(stack[ns], m, rs, re, indices, a, b, dA, q, asg, own, pay, eps)
        bids += 1
        if old >= 0:
            stack[ns] = old
            ns += 1
    for j in range(m):
        if own[j] < 0 and q[j] < dB[j]:
            jj = j
            while jj >= 0 and bids < budget:
                jj = _reverse(jj, m, cs, ce, crow, a, b, dB, q, asg, own, pay, eps)
                bids += 1
    return bids


@njit(cache=True, nogil=True)
def auction(n, m, rs, re, indices, cs, ce, crow, a, b, dA, dB, state, eps0, theta,
            rel_gap, warm, rows, max_bids, stop=None, pause=0.0, resume=False):
    """Run the auction in place on ``state = (q, asg, own, pay)``: ``q[j] = dB_j - p_j``
    the B potentials, ``asg[i]`` the B point of A_i (m: the diagonal), ``own[j]`` the person
    of B_j (-1: its diagonal), ``pay[i]`` what A_i pays (``c_ij - q_j`` or ``dA_i``).
    Potentials rather than prices keep the numbers small (p_j ~ dB_j far from the
    diagonal): round-off stays at the level of the costs.  Cold: prices start at 0 and eps
    falls from ``eps0`` by ``theta`` per phase until ``2 n eps <= rel_gap * cost`` (eps
    stays above round-off of the prices).  Warm: from the current prices, the persons in
    ``rows`` rebid at ``eps0``; each later phase (eps falling as above) rebids only the
    persons whose slack exceeds the new eps.  A run pauses once the next eps would be at
    most ``pause`` (above the final one): it returns that eps, and a call with ``resume``
    (the same mode, state kept, that eps as ``eps0``, no ``rows``) goes on exactly as if it
    had not paused; a warm resume with ``rows`` also rebids those (the caller gave them new
    arcs).  The graph: row i's arcs are ``indices[rs[i]:re[i]]``, column j's
    ``crow[cs[j]:ce[j]]``; their costs |a_i - b_j|^2 come from the points ``a``, ``b``.
    Returns (bids, eps, phases, paused); bids = -1 when ``max_bids`` ran out, -2 when
    ``stop[0]`` was set (checked before every phase: another thread no longer needs the
    result)."""
    q, asg, own, pay = state
    stack = np.empty(max(n, 1), np.int64)
    free_rows = np.empty(max(n, 1), np.int64)
    eps = eps0
    bids = 0
    phases = 0
    at_target = False
    if not warm and not resume:
        q[:] = dB
    else:
        for t in range(rows.size):
            i = rows[t]
            if 0 <= asg[i] < m:
                own[asg[i]] = -1
            asg[i] = -1
    while True:
        if stop is not None and stop[0] != 0:
            return -2, eps, phases, False
        nfree = 0
        if warm:
            for i in range(n):
                if asg[i] < 0:
                    out = True
                elif phases == 0 and not resume:
                    out = False
                else:  # later phases: rebid where eps-complementary slackness fails
                    best = dA[i]
                    for e in range(rs[i], re[i]):
                        best = min(best, arc_cost(a, b, i, indices[e]) - q[indices[e]])
                    out = pay[i] - best > eps
                if out:
                    o = asg[i]
                    if 0 <= o < m:
                        own[o] = -1
                    asg[i] = -1
                    free_rows[nfree] = i
                    nfree += 1
        else:
            own[:] = -1
            for i in range(n - 1, -1, -1):
                asg[i] = -1
                free_rows[nfree] = i
                nfree += 1
        bids += _phase(n, m, rs, re, indices, cs, ce, crow, a, b, dA, dB, q, asg, own,
                       pay, eps, stack, free_rows, nfree, max_bids - bids)
        phases += 1
        if bids >= max_bids:
            return -1, eps, phases, False
        total = 0.0  # the cost of the assignment
        big = 0.0
        for i in range(n):
            if asg[i] == m:
                total += dA[i]
            else:
                total += pay[i] + q[asg[i]]
        for j in range(m):
            if own[j] < 0:
                total += dB[j]
            big = max(big, abs(q[j]))
        target = max(rel_gap * total / (2 * max(n, 1)), FLOOR_ULPS * 2.220446049250313e-16 * big)
        # the target moves with the cost: a phase at the target of the previous one ends
        # the scaling (else a falling cost keeps asking for one more phase)
        if eps <= target or at_target:
            break
        at_target = eps / theta <= target
        eps = max(eps / theta, target)
        if not at_target and eps <= pause:
            return bids, eps, phases, True
    return bids, eps, phases, False


@njit(cache=True, nogil=True)
def cheapest(n, rs, re, indices, a, b, q, dA):
    """The cheapest option of every person: min(dA_i, min over its arcs of c_ij - q_j)."""
    u = dA[:n].copy()
    for i in range(n):
        best = u[i]
        for e in range(rs[i], re[i]):
            best = min(best, arc_cost(a, b, i, indices[e]) - q[indices[e]])
        u[i] = best
    return u
