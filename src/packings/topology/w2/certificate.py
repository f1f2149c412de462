"""The proof that a matching is optimal over the complete graph: the violation of the dual
constraints on every arc (a k-d tree query per row, ``_kdtree``), the violating arcs that
column generation adds, and the proven lower bound on W2^2 from the potentials."""

from __future__ import annotations

import math

import numpy as np

from .candidates import PARALLEL

_EPS = np.finfo(np.float64).eps


def primal_cost(a, b, mateA, mateB, dA, dB):
    """W2^2 of SSP's matching (mateA, mateB), summed exactly (fsum)."""
    n, m = a.shape[0], b.shape[0]
    ia = np.flatnonzero(mateA < m)
    jb = mateA[ia]
    c = (a[ia, 0] - b[jb, 0]) ** 2 + (a[ia, 1] - b[jb, 1]) ** 2
    parts = np.concatenate([c, dA[mateA == m], dB[mateB == n]])
    return math.fsum(parts.tolist())


def certify(a, b, piS, piT, tree, per_row=None):
    """Certified bound on the reduced costs ``c_ij + piS_i - piT_j`` of all A->B arcs.

    An exact branch-and-bound query per row on the k-d tree of the B points (``_kdtree``):
    ``row_viol[i] = max(0, -min_j rc_ij)`` over the complete graph, and the ``per_row``
    most violating arcs of each row (violation above a round-off allowance; all of them
    when ``per_row`` is None), most violating first.  Candidate arcs of the auction have
    rc >= 0 exactly; those of SSP up to round-off, below the allowance.

    Returns (row_viol, bad_i, bad_j)."""
    from ._kdtree import certify as query

    n, m = a.shape[0], b.shape[0]
    u = np.ascontiguousarray(-piS[:n])
    q = np.ascontiguousarray(piT[:m])
    scale = 1.0 + 2.0 * float(np.abs(q).max()) + float(np.abs(u).max())
    scale += (float(np.max(np.abs(a))) + float(np.max(np.abs(b)))) ** 2
    with PARALLEL:
        row_viol, count, cols = query(a, b, u, q, tree, m if per_row is None else per_row,
                                      1e-12 * scale, np.arange(n))
    held = np.arange(cols.shape[1])[None, :] < count[:, None]
    bi = np.nonzero(held)[0].astype(np.int64)
    return row_viol, bi, cols[held]


def dual_bound(n, m, indptr, cols, cost, dA, dB, piS, piT, row_viol):
    """LP lower bound on the optimal cost (W2^2) from SSP's potentials.

    Dual of the transport problem: maximise sum_v demand(v) piT(v) - sum_u supply(u)
    piS(u) subject to piT(v) - piS(u) <= c(u, v) on every arc.  Raising piS(u) by the
    largest violation of u's arcs (candidate, diagonal and non-candidate ones, the latter
    from the certificate) makes the potentials feasible for the dense problem; the dual
    objective of that feasible point is a proven lower bound."""
    from ._ssp import row_violation

    viol = np.maximum(row_viol, row_violation(n, indptr, cols, cost, piS, piT))
    viol = np.maximum(viol, -(dA + piS[:n] - piT[m]))
    v_ds = max(0.0, float(np.max(-(dB + piS[n] - piT[:m]))), -(piS[n] - piT[m]))
    dual = math.fsum(piT[:m].tolist()) + n * piT[m] - math.fsum(piS[:n].tolist()) - m * piS[n]
    return dual - math.fsum(np.maximum(viol, 0.0).tolist()) - m * v_ds


def auction_bound(a, b, dA, dB, state, graph, per_row, tree):
    """Primal cost, proven lower bound and violating non-candidate arcs of an auction state.

    Dual (see ``_auction.py``): B potentials dB_j - p_j, A potentials u_i = the cheapest
    option of A_i, over the candidate arcs and the diagonal, lowered by the certificate's
    violation over every other arc (:func:`certify`)."""
    from ._auction import cheapest

    q, asg, own, pay = state
    n, m = a.shape[0], b.shape[0]
    u = cheapest(n, *graph.arrays[:3], a, b, q, dA)
    row_viol, bi, bj = certify(a, b, -u, q, tree, per_row=per_row)
    lower = math.fsum((u - row_viol).tolist()) + math.fsum(q.tolist())
    ia = np.flatnonzero(asg < m)
    jb = asg[ia]
    c = (a[ia, 0] - b[jb, 0]) ** 2 + (a[ia, 1] - b[jb, 1]) ** 2
    primal = math.fsum(np.concatenate([c, dA[asg == m], dB[own < 0]]).tolist())
    # round-off of the dual sum: its terms are computed from numbers up to `big`
    big = max(float(np.abs(u[u < dA]).max(initial=0.0)), float(np.abs(q).max()))
    resolution = 8.0 * _EPS * big * (n + m)
    return primal, lower, bi, bj, float(row_viol.max()) if row_viol.size else 0.0, resolution
