"""Distances between persistence diagrams with rows ``(birth, death)``, ``birth >= death``.

* ``wasserstein(a, b)``: W_2 (order q = 2) with the Euclidean ground metric; a point
  may be matched to its orthogonal projection onto the diagonal at cost
  ``((b - d) / sqrt 2)^2``.  Exact.  For large diagrams a sparse exact solver with a
  dual optimality certificate and column generation is used, whatever the locality of
  the matching (see ``docs/topology.md``); POT (``gudhi.wasserstein``, dense network
  simplex) is the reference and is used for small diagrams.
* ``bottleneck(a, b)``: GUDHI's bottleneck distance (L-infinity ground metric,
  distance of a point to the diagonal ``(b - d) / 2``).

Never-dying classes are stored as ordinary finite points ``(B, 0)`` (paper
convention) and are treated as ordinary points here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["wasserstein", "bottleneck", "W2Info"]

_EPS = np.finfo(np.float64).eps
KQ0 = 32
CR_BUDGET = 40  # column-reduction SSP work budget, in touched nodes per node
WIDEN = 4  # factor on k once the first certificate shows a non-local matching
NONLOCAL_SHARE = 0.25  # share of violating rows that marks a matching as non-local
AUCTION_EPS0 = 0.25  # first eps of the auction, times the largest arc cost
AUCTION_THETA = 8.0  # eps falls by this factor per phase
AUCTION_BIDS = 400  # bid budget of one auction call, per node (80-140 used by non-local pairs)


def _kdtree(x):
    from scipy.spatial import cKDTree

    return cKDTree(x)


def _as_diagram(a) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.size == 0:
        return np.zeros((0, 2))
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"a diagram must have shape (k, 2), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("diagram coordinates must be finite (essential classes use death 0)")
    return a


def _canonical(a: np.ndarray) -> np.ndarray:
    if a.shape[0] <= 1:
        return np.ascontiguousarray(a)
    return np.ascontiguousarray(a[np.lexsort((a[:, 1], a[:, 0]))])


def _order_pair(a, b):
    """Canonical (sorted) diagrams in a canonical order -> symmetry holds bit for bit."""
    a = _canonical(_as_diagram(a))
    b = _canonical(_as_diagram(b))
    ka = (a.shape[0], a.tobytes())
    kb = (b.shape[0], b.tobytes())
    if kb < ka:
        a, b = b, a
    return a, b


def _diag_cost(a: np.ndarray) -> np.ndarray:
    """Squared Euclidean distance of each point to its orthogonal diagonal projection."""
    return 0.5 * (a[:, 0] - a[:, 1]) ** 2


@dataclass
class W2Info:
    """How a W2 value was obtained (returned with ``return_info=True``)."""

    method: str  # 'trivial', 'pot', 'sparse'
    value: float
    lower_bound: float  # proven lower bound on W2 (== value when exact)
    rounds: int = 0
    n_candidates: int = 0
    n_augmentations: int = 0  # SSP augmentations plus auction bids
    gap_bound: float = 0.0  # proven bound on (cost - optimal cost), cost = W2^2
    notes: list = field(default_factory=list)


def _w2_pot(a: np.ndarray, b: np.ndarray) -> float:
    from gudhi.wasserstein import wasserstein_distance

    # GUDHI expects (birth, death) with death >= birth: swap the columns (isometry).
    return float(
        wasserstein_distance(
            np.ascontiguousarray(a[:, ::-1]),
            np.ascontiguousarray(b[:, ::-1]),
            order=2.0,
            internal_p=2.0,
        )
    )


def optimal_matching(a, b) -> tuple[float, list[tuple[int, int]]]:
    """W2 of two small diagrams and one optimal matching (GUDHI's dense solver): pairs (i, j) of
    row indices of `a` and `b`, -1 where a point is matched to the diagonal. For drawing a
    matching; `wasserstein` is the fast way to the value."""
    from gudhi.wasserstein import wasserstein_distance

    a, b = _as_diagram(a), _as_diagram(b)
    value, matching = wasserstein_distance(
        np.ascontiguousarray(a[:, ::-1]), np.ascontiguousarray(b[:, ::-1]), matching=True,
        order=2.0, internal_p=2.0)
    return float(value), [(int(i), int(j)) for i, j in np.asarray(matching).reshape(-1, 2)]


def _candidates(a, b, k):
    """Union of k-nearest-neighbour pairs A->B and B->A; CSR by A row."""
    from scipy.spatial import cKDTree

    n, m = a.shape[0], b.shape[0]
    ka, kb = min(k, m), min(k, n)
    _, ib = cKDTree(b).query(a, k=ka)
    _, ia = cKDTree(a).query(b, k=kb)
    ib = np.asarray(ib).reshape(n, ka)
    ia = np.asarray(ia).reshape(m, kb)
    rows = np.concatenate([np.repeat(np.arange(n), ka), ia.ravel()])
    cols = np.concatenate([ib.ravel(), np.repeat(np.arange(m), kb)])
    return rows.astype(np.int64), cols.astype(np.int64)


def _csr(n, m, rows, cols, a, b):
    key = np.sort(rows * m + cols)
    if key.size > 1:
        key = key[np.concatenate([[True], key[1:] != key[:-1]])]
    rows, cols = key // m, key % m
    indptr = np.zeros(n + 1, np.int64)
    np.add.at(indptr, rows + 1, 1)
    np.cumsum(indptr, out=indptr)
    cost = (a[rows, 0] - b[cols, 0]) ** 2 + (a[rows, 1] - b[cols, 1]) ** 2
    return indptr, cols, cost, rows


def _is_candidate(rows, idx, indptr, indices):
    from ._ssp import is_candidate

    idx = np.ascontiguousarray(idx, dtype=np.int64)
    return is_candidate(rows.astype(np.int64), idx, indptr, indices)


def _primal_cost(a, b, mateA, mateB, dA, dB):
    n, m = a.shape[0], b.shape[0]
    ia = np.flatnonzero(mateA < m)
    jb = mateA[ia]
    c = (a[ia, 0] - b[jb, 0]) ** 2 + (a[ia, 1] - b[jb, 1]) ** 2
    parts = np.concatenate([c, dA[mateA == m], dB[mateB == n]])
    return math.fsum(parts.tolist())


def _certify_part(a, b, piS_a, piT_b, indptr, indices, kq0, per_row, noise, gcol):
    """One bucket of B columns (global indices ``gcol``) of :func:`_certify`."""
    from scipy.spatial import cKDTree

    n, m = a.shape[0], b.shape[0]
    P = float(piT_b.max())
    z = np.sqrt(np.maximum(P - piT_b, 0.0))
    tree = cKDTree(np.column_stack([b, z]))
    q = np.column_stack([a, np.zeros(n)])
    rows = np.arange(n)
    kq = min(kq0, m)
    row_viol = np.zeros(n)
    bad_i, bad_j, bad_r = [], [], []
    # arcs with rc_ij < 0 lie in the lifted ball of radius sqrt(P - piS_i) around the
    # query: search only there (rows grouped by radius; cKDTree takes a scalar bound)
    rad2 = np.maximum(P - piS_a + 2.0 * noise, 0.0)
    while rows.size:
        dist = np.empty((rows.size, kq))
        idx = np.empty((rows.size, kq), np.int64)
        order = np.argsort(rad2[rows], kind="stable")
        for g in np.array_split(order, min(16, rows.size)):
            if g.size == 0:
                continue
            ub = math.sqrt(float(rad2[rows[g]].max())) * (1.0 + 1e-9)
            if ub <= 0.0:
                dist[g], idx[g] = np.inf, m
                continue
            dg, ig = tree.query(q[rows[g]], k=kq, distance_upper_bound=ub)
            dist[g] = np.asarray(dg).reshape(g.size, kq)
            idx[g] = np.asarray(ig).reshape(g.size, kq)
        missing = idx >= m  # beyond the bound: reduced cost >= -noise
        idx = np.where(missing, 0, idx)
        r2 = rows[:, None]
        gidx = gcol[idx]
        is_cand = _is_candidate(rows, gidx, indptr, indices) | missing
        c = (a[r2, 0] - b[idx, 0]) ** 2 + (a[r2, 1] - b[idx, 1]) ** 2
        rc = c + piS_a[r2] - piT_b[idx]
        rc_nc = np.where(is_cand, np.inf, rc)
        row_viol[rows] = np.maximum(row_viol[rows], -rc_nc.min(axis=1))
        neg = rc_nc < 0.0
        if neg.any():
            ii, jj = np.nonzero(neg)
            bad_i.append(rows[ii])
            bad_j.append(gidx[ii, jj])
            bad_r.append(rc_nc[ii, jj])
        if kq >= m:
            break
        # every arc not returned has reduced cost >= last lifted value - noise
        tail = dist[:, -1] ** 2 - P + piS_a[rows] - noise
        more = tail < 0.0
        if per_row is not None:
            # enough violating arcs found and the worst one is known: row_viol is exact
            more &= (neg.sum(axis=1) < per_row) | (tail < -row_viol[rows])
        rows = rows[more]
        kq = min(2 * kq, m)
    if not bad_i:
        return row_viol, np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
    return row_viol, np.concatenate(bad_i), np.concatenate(bad_j), np.concatenate(bad_r)


def _certify(a, b, piS, piT, indptr, indices, kq0, per_row=None, n_buckets=None):
    """Certified lower bound on the reduced costs of all non-candidate A->B arcs.

    min_j (|a_i - b_j|^2 - piT_j) is an exact nearest-neighbour query in 3D after
    lifting b_j -> (b_j, sqrt(P - piT_j)) with P = max piT_j.  For each row we take the
    ``kq`` lifted nearest neighbours (sorted by reduced cost), skip the candidate arcs,
    recompute the reduced cost of the others exactly, and bound every arc not returned
    by the last returned lifted value (minus a round-off allowance); rows where that bound
    is not conclusive are queried again with a larger ``kq``.

    Returns (row_viol, bad_i, bad_j): row_viol[i] = max(0, -min reduced cost) over the
    arcs A_i -> B_j outside the candidate graph, and the violating arcs found (with
    ``per_row``: only the ``per_row`` most violating ones of each row).

    The columns are split into buckets of similar piT_j, each with its own lift: one
    lift over a wide range of piT_j makes the 3-D tree badly shaped (slow queries)."""
    n, m = a.shape[0], b.shape[0]
    piT_b = piT[:m]
    piS_a = piS[:n]
    scale = 1.0 + 2.0 * float(np.abs(piT_b).max()) + float(np.abs(piS_a).max())
    scale += (float(np.max(np.abs(a))) + float(np.max(np.abs(b)))) ** 2
    noise = 1e-12 * scale
    if n_buckets is None:
        n_buckets = max(1, min(8, m // 2000))
    order = np.argsort(piT_b, kind="stable")
    row_viol = np.zeros(n)
    parts = []
    for g in np.array_split(order, n_buckets):
        if g.size == 0:
            continue
        g = np.sort(g)
        rv, bi, bj, br = _certify_part(a, b[g], piS_a, piT_b[g], indptr, indices, kq0,
                                       per_row, noise, g)
        np.maximum(row_viol, rv, out=row_viol)
        parts.append((bi, bj, br))
    bi = np.concatenate([p[0] for p in parts])
    bj = np.concatenate([p[1] for p in parts])
    br = np.concatenate([p[2] for p in parts])
    if bi.size == 0:
        return row_viol, bi, bj
    if per_row is not None:
        # the most violating arcs of each row first (ties by column: deterministic)
        o = np.lexsort((bj, br, bi))
        bi, bj = bi[o], bj[o]
        keep = np.ones(bi.size, bool)
        keep[1:] = (bi[1:] != bi[:-1]) | (bj[1:] != bj[:-1])  # re-queried duplicates
        bi, bj = bi[keep], bj[keep]
        start = np.searchsorted(bi, bi, side="left")
        rank = np.arange(bi.size) - start
        sel = rank < per_row
        bi, bj = bi[sel], bj[sel]
    return row_viol, bi, bj


def _dual_bound(n, m, rows, cols, cost, dA, dB, piS, piT, row_viol):
    """LP lower bound on the optimal cost (W2^2) from the potentials.

    Dual of the transport problem: maximise sum_v demand(v) piT(v) - sum_u supply(u)
    piS(u) subject to piT(v) - piS(u) <= c(u, v) on every arc.  Raising piS(u) by the
    largest violation of u's arcs (candidate, diagonal and non-candidate ones, the latter
    from the certificate) makes the potentials feasible for the dense problem; the dual
    objective of that feasible point is a proven lower bound."""
    viol = row_viol.copy()
    rc = cost + piS[rows] - piT[cols]
    np.maximum.at(viol, rows, -rc)
    viol = np.maximum(viol, -(dA + piS[:n] - piT[m]))
    v_ds = max(0.0, float(np.max(-(dB + piS[n] - piT[:m]))), -(piS[n] - piT[m]))
    dual = math.fsum(piT[:m].tolist()) + n * piT[m] - math.fsum(piS[:n].tolist()) - m * piS[n]
    return dual - math.fsum(np.maximum(viol, 0.0).tolist()) - m * v_ds


def _csc(m, indices, cost, rows):
    """Column view of the CSR candidate graph: (column pointers, rows, costs)."""
    order = np.argsort(indices, kind="stable")
    cptr = np.zeros(m + 1, np.int64)
    np.add.at(cptr, indices + 1, 1)
    np.cumsum(cptr, out=cptr)
    return cptr, np.ascontiguousarray(rows[order]), np.ascontiguousarray(cost[order])


def _auction_bound(a, b, dA, dB, state, indptr, indices, cost, rows, per_row):
    """Primal cost, proven lower bound and violating non-candidate arcs of an auction state.

    Dual (see ``_auction.py``): B potentials dB_j - p_j, A potentials u_i = the cheapest
    option of A_i, over the candidate arcs and the diagonal, lowered by the certificate's
    violation over every other arc (exact 3-D nearest-neighbour queries, :func:`_certify`)."""
    q, asg, own, pay = state
    n, m = a.shape[0], b.shape[0]
    u = dA.copy()
    if rows.size:
        np.minimum.at(u, rows, cost - q[indices])
    row_viol, bi, bj = _certify(a, b, -u, q, indptr, indices, KQ0, per_row=per_row)
    lower = math.fsum((u - row_viol).tolist()) + math.fsum(q.tolist())
    ia = np.flatnonzero(asg < m)
    jb = asg[ia]
    c = (a[ia, 0] - b[jb, 0]) ** 2 + (a[ia, 1] - b[jb, 1]) ** 2
    primal = math.fsum(np.concatenate([c, dA[asg == m], dB[own < 0]]).tolist())
    # round-off of the dual sum: its terms are computed from numbers up to `big`
    big = max(float(np.abs(u[u < dA]).max(initial=0.0)), float(np.abs(q).max()))
    resolution = 8.0 * _EPS * big * (n + m)
    return primal, lower, bi, bj, float(row_viol.max()) if row_viol.size else 0.0, resolution


def _w2_auction(a, b, rows, cols, info, k, rtol, max_rounds, per_row, widen, nonlocal_share):
    """Exact W2 by the forward-reverse auction (``_auction.py``) with column generation:
    solve on the candidate graph to eps-optimality, certify over the complete graph, add
    the violating arcs, rebid the rows that have them.  Returns the value, or None when
    the certificate does not close (round-off of the prices)."""
    from ._auction import auction

    n, m = a.shape[0], b.shape[0]
    dA, dB = _diag_cost(a), _diag_cost(b)
    state = (dB.copy(), np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(n))
    eps = 0.0
    redo = np.zeros(0, np.int64)
    budget = AUCTION_BIDS * (n + m)
    viol = 0.0  # largest violation found by the last certificate
    for rnd in range(1, max_rounds + 1):
        indptr, indices, cost, rows = _csr(n, m, rows, cols, a, b)
        cols = indices
        cptr, crow, ccost = _csc(m, indices, cost, rows)
        if rnd == 1:
            c_top = max(float(np.max(cost)) if cost.size else 0.0, float(dA.max()),
                        float(dB.max()))
            bids, eps, phases = auction(n, m, indptr, indices, cost, cptr, crow, ccost, dA,
                                        dB, state, AUCTION_EPS0 * c_top, AUCTION_THETA,
                                        0.25 * rtol, False, redo, budget)
        else:
            bids, eps, phases = auction(n, m, indptr, indices, cost, cptr, crow, ccost, dA,
                                        dB, state, max(eps, viol / AUCTION_THETA),
                                        AUCTION_THETA, 0.25 * rtol, True, redo, budget)
        if bids < 0:
            # price wars between (nearly) tied points: eps steps too small to settle them
            info.notes.append(f"auction round {rnd}: bid budget exceeded")
            return None
        info.rounds += 1
        info.n_candidates = int(indices.size)
        info.n_augmentations += int(bids)
        primal, lower, bi, bj, viol, res = _auction_bound(a, b, dA, dB, state, indptr,
                                                          indices, cost, rows, per_row)
        gap = max(primal - lower, 0.0)
        if gap <= max(rtol * primal, res):
            info.value = math.sqrt(primal)
            info.gap_bound = float(gap)
            info.lower_bound = math.sqrt(max(primal - gap, 0.0))
            return info.value
        n_bad = np.unique(bi).size
        info.notes.append(f"auction round {rnd}: eps {eps:.3g}, gap {gap:.3g}, "
                          f"{n_bad} rows violate")
        if bi.size == 0:
            return None
        redo = np.unique(bi)
        rows = np.concatenate([rows, bi])
        cols = np.concatenate([cols, bj])
        if rnd == 1 and widen > 1 and n_bad > nonlocal_share * n and k < max(n, m):
            k = min(widen * k, max(n, m))
            r2, c2 = _candidates(a, b, k)
            rows = np.concatenate([rows, r2])
            cols = np.concatenate([cols, c2])
            redo = np.arange(n)
            info.notes.append(f"auction round {rnd}: not local, k -> {k}")
    return None


def _w2_ssp(a, b, rows, cols, info, rtol, max_rounds, per_row, budget):
    """Exact W2 by successive shortest paths (``_ssp.py``) on the candidate graph, with the
    certificate and column generation (warm rounds: rows with a new arc of negative reduced
    cost are freed, SSP re-routes them).  With ``budget`` only one round, under a work
    budget that suits local matchings (consecutive frames) in the first round.  Returns
    (value or None, whether the budget ran out)."""
    from ._ssp import auction_init, solve_sparse_transport

    n, m = a.shape[0], b.shape[0]
    dA, dB = _diag_cost(a), _diag_cost(b)
    state = (np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(m),
             np.zeros(n + 1), np.zeros(m + 1), np.zeros(1, np.int64))
    mateA, mateB, costB, piS, piT, _ = state
    # the work per node of local matchings grows slowly with n: ~33 touched nodes at 10^4
    # nodes, ~68 at 4 x 10^4, hence the sqrt growth of the budget
    limit = int(CR_BUDGET * (n + m) * max(1.0, math.sqrt((n + m) / 1e4))) if budget else -1
    for rnd in range(1, max_rounds + 1):
        indptr, indices, cost, rows = _csr(n, m, rows, cols, a, b)
        cols = indices
        if rnd > 1:
            # new arcs may have negative reduced cost: free their rows (unmatch) and raise
            # the row potential; this restores the reduced-cost conditions exactly.  Old
            # arcs are >= 0 up to round-off (Dijkstra clips those), hence the tolerance.
            rc = cost + piS[rows] - piT[cols]
            tol = 1e-13 * (1.0 + float(np.abs(piT).max()) + float(np.abs(piS).max()))
            neg = (rc < -tol) & (mateA[rows] != cols)
            if neg.any():
                lift = np.zeros(n)
                np.maximum.at(lift, rows[neg], -rc[neg])
                fr = np.flatnonzero(lift > 0.0)
                old = mateA[fr]
                mateB[old[old < m]] = -1
                mateA[fr] = -1
                piS[fr] += lift[fr]
        if rnd > 1:
            # the freed rows re-bid at a small eps from the current prices (a forward
            # auction on the graph): their augmenting paths then stay short
            mc = float(np.mean(cost))
            auction_init(n, m, indptr, indices, cost, dA, dB, state, 0.003 * mc, 0.003 * mc,
                         10.0, 100 * (n + m) + 10 * indices.size, True)
        n_aug, f, _ = solve_sparse_transport(n, m, indptr, indices, cost, dA, dB, state,
                                             rnd > 1, limit if rnd == 1 else -1)
        state[5][0] = f
        if n_aug < 0:
            info.notes.append("ssp: work budget of a local matching exceeded")
            return None, True
        info.rounds += 1
        info.n_candidates = int(indices.size)
        info.n_augmentations += int(n_aug)
        total = _primal_cost(a, b, mateA, mateB, dA, dB)
        row_viol, bi, bj = _certify(a, b, piS, piT, indptr, indices, KQ0, per_row=per_row)
        lower = _dual_bound(n, m, rows, cols, cost, dA, dB, piS, piT, row_viol)
        gap = max(total - lower, 0.0)
        if gap <= rtol * total:
            info.value = math.sqrt(total)
            info.gap_bound = float(gap)
            info.lower_bound = math.sqrt(max(total - gap, 0.0))
            return info.value, False
        info.notes.append(f"ssp round {rnd}: gap {gap:.3g}, {np.unique(bi).size} rows violate")
        if bi.size == 0:
            break
        rows = np.concatenate([rows, bi])
        cols = np.concatenate([cols, bj])
    return None, False


def _w2_sparse(a, b, k=32, rtol=1e-11, max_rounds=60, per_row=16, init="auction",
               widen=WIDEN, nonlocal_share=NONLOCAL_SHARE):
    """Sparse exact W2 with dual certificate (column generation).  Returns (value, W2Info)
    or (None, info) when the certificate cannot be closed (round-off only).

    ``init="auction"`` (default): successive shortest paths under the work budget of a
    local matching (then column generation with SSP); if the budget runs out, the
    forward-reverse auction with column generation (``widen`` x k neighbours at once when
    more than ``nonlocal_share`` of the rows violate its first certificate); exact SSP
    without a budget only if the auction's certificate does not close (price wars of tied
    points).  ``init="column"``: exact SSP from column reduction only."""
    rows, cols = _candidates(a, b, k)
    info = W2Info(method="sparse", value=float("nan"), lower_bound=0.0)
    if init == "auction":
        val, exceeded = _w2_ssp(a, b, rows, cols, info, rtol, max_rounds, per_row, True)
        if val is None and exceeded:
            val = _w2_auction(a, b, rows, cols, info, k, rtol, max_rounds, per_row, widen,
                              nonlocal_share)
            if val is None:
                info.notes.append("auction: certificate not closed, exact SSP")
        if val is not None or not exceeded:
            if val is None:
                info.method = "failed"
            return val, info
    val, _ = _w2_ssp(a, b, rows, cols, info, rtol, max_rounds, per_row, False)
    if val is None:
        info.method = "failed"
    return val, info


def wasserstein(
    a,
    b,
    *,
    method: str = "auto",
    k: int = 32,
    rtol: float = 1e-11,
    small: int = 300,
    return_info: bool = False,
):
    """Wasserstein distance W_2 (q = 2, Euclidean ground metric) between two diagrams.

    Parameters
    ----------
    a, b : array_like (k, 2)
        Rows ``(birth, death)``; may be empty.
    method : {'auto', 'sparse', 'pot'}
        'pot': dense exact solver of POT via ``gudhi.wasserstein`` (reference).
        'sparse': k-NN candidate graph + successive shortest paths (local matchings) or
        a forward-reverse auction with eps-scaling (non-local ones) + dual certificate,
        growing the candidate graph with the most violating arcs until the certificate
        holds (memory O((n + m) k)); POT is called only if round-off keeps the
        certificate from closing.  'auto': 'pot'
        when ``len(a) + len(b) <= small``, else 'sparse'.
    k : int
        Nearest neighbours per point (both directions) in the candidate graph.
    rtol : float
        Accept the sparse solution when the proven optimality gap on W2^2 is at most
        ``rtol * W2^2``; the returned value is then within a relative ``rtol / 2``
        (above) of the exact W2 (or within the round-off of the dual sum, 8 ulp of its
        largest term per point, if that is larger).  The default 1e-11 is exact for all
        practical purposes; larger values are an approximate mode with that error bound.
    return_info : bool
        Also return a :class:`W2Info`.
    """
    a, b = _order_pair(a, b)
    n, m = a.shape[0], b.shape[0]
    if n == 0 or m == 0:
        d = _diag_cost(b if n == 0 else a)
        val = math.sqrt(math.fsum(d.tolist()))
        info = W2Info("trivial", val, val)
    elif n == m and np.array_equal(a, b):
        val = 0.0
        info = W2Info("trivial", 0.0, 0.0)
    elif method == "pot" or (method == "auto" and n + m <= small):
        val = _w2_pot(a, b)
        info = W2Info("pot", val, val)
    elif method in ("sparse", "auto"):
        val, info = _w2_sparse(a, b, k=k, rtol=rtol)
        if val is None:
            val = _w2_pot(a, b)
            info.method = "pot-fallback"
            info.value = info.lower_bound = val
    else:
        raise ValueError(f"unknown method {method!r}")
    return (val, info) if return_info else val


def bottleneck(a, b, e: float | None = None) -> float:
    """Bottleneck distance (GUDHI, L-infinity ground metric); ``e`` > 0 allows GUDHI's
    (1 + e)-approximation, None is exact."""
    import gudhi

    a, b = _order_pair(a, b)
    n, m = a.shape[0], b.shape[0]
    if n == 0 and m == 0:
        return 0.0
    if n == 0 or m == 0:
        x = b if n == 0 else a
        return float(np.max(x[:, 0] - x[:, 1]) / 2.0)
    if n == m and np.array_equal(a, b):
        return 0.0
    return float(
        gudhi.bottleneck_distance(
            np.ascontiguousarray(a[:, ::-1]), np.ascontiguousarray(b[:, ::-1]), e
        )
    )
