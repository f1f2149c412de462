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
import threading
from dataclasses import dataclass, field

import numpy as np

__all__ = ["wasserstein", "bottleneck", "W2Info"]

_EPS = np.finfo(np.float64).eps
CR_BUDGET = 40  # column-reduction SSP work budget, in touched nodes per node
WIDEN = 4  # factor on k once the first certificate shows a non-local matching
NONLOCAL_SHARE = 0.1  # share of violating rows that marks a matching as non-local
AUCTION_EPS0 = 0.25  # first eps of the auction, times the largest arc cost
AUCTION_THETA = 8.0  # eps falls by this factor per phase
WIDEN_ROUNDS = 3  # rounds in which a non-local matching widens the graph
LINE_RANKS = 4  # never-dying points joined to those within 4 ranks of their quantile
AUCTION_BIDS = 400  # bid budget of one auction call, per node
DECIDE = 1e-6  # eps (x the largest cost) at which the first auction checks its locality
RACE_NODES = 4000  # from this many points on, the auction starts beside SSP (2+ threads)
CG_EVERY = 64.0  # a warm auction certifies (column generation) each time eps falls by this
CG_FROM = 1e-4  # ... once eps is below this x the largest cost
GRAPH_PAD = 16  # free slots per row and column of the auction's graph for new arcs

# Numba's default (workqueue) threading layer must not enter parallel kernels from two
# threads at once; the solvers' race (`_ssp_or_auction`) would otherwise do so.
_PARALLEL = threading.Lock()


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
    checks: int = 0  # certificates part-way through warm auctions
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


def _nearest(x, y, tree_y, k, order=None):
    """The k nearest rows of ``y`` (its k-d tree ``tree_y``) to every row of ``x``, nearest
    first (ties by index): an (len(x), k) array.  ``order``: the order in which the rows
    are queried (any permutation; the result does not depend on it)."""
    from ._kdtree import certify

    with _PARALLEL:
        _, _, near = certify(x, y, np.full(x.shape[0], np.inf), np.zeros(y.shape[0]), tree_y,
                             k, 0.0, np.arange(x.shape[0]) if order is None else order)
    return near


def _near_lists(a, b, k, trees):
    """The k nearest B points of every A point and the k nearest A points of every B point,
    nearest first (ties by index): (ib, ia).  ``trees``: the k-d trees of (a, b)."""
    n, m = a.shape[0], b.shape[0]
    tree_a, tree_b = trees[:2]
    ka, kb = min(k, m), min(k, n)
    # queries in the order of their own tree (perm): neighbouring queries visit the same
    # nodes, about 10 % faster
    return _nearest(a, b, tree_b, ka, tree_a[0]), _nearest(b, a, tree_a, kb, tree_b[0])


def _candidates(a, b, k, trees=None):
    """Union of k-nearest-neighbour pairs A->B and B->A (see `_near_lists`): (rows, cols)."""
    n, m = a.shape[0], b.shape[0]
    if k >= max(n, m):  # the complete graph
        return np.repeat(np.arange(n), m).astype(np.int64), np.tile(np.arange(m), n).astype(np.int64)
    trees = trees if trees is not None else (_btree(a), _btree(b))
    ib, ia = _near_lists(a, b, k, trees)
    ka, kb = ib.shape[1], ia.shape[1]
    rows = np.concatenate([np.repeat(np.arange(n), ka), ia.ravel()])
    cols = np.concatenate([ib.ravel(), np.repeat(np.arange(m), kb)])
    return rows.astype(np.int64), cols.astype(np.int64)


def _line_arcs(a, b, h):
    """Arcs between the never-dying points (death 0) of the two diagrams whose ranks on that
    line (by birth) are within ``h`` of the same quantile, both ways.  On the line a change
    of scale (every force x 1.2 after an event) moves every optimal partner by many ranks,
    out of reach of the nearest neighbours."""
    ia = np.flatnonzero(a[:, 1] == 0.0)
    jb = np.flatnonzero(b[:, 1] == 0.0)
    if ia.size < 2 or jb.size < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    ia = ia[np.argsort(a[ia, 0], kind="stable")]
    jb = jb[np.argsort(b[jb, 0], kind="stable")]
    out_r, out_c = [], []
    for x, y, flip in ((ia, jb, False), (jb, ia, True)):
        centre = np.rint(np.arange(x.size) * (y.size - 1) / (x.size - 1)).astype(np.int64)
        off = np.arange(-h, h + 1)
        rk = np.clip(centre[:, None] + off[None, :], 0, y.size - 1)
        src = np.repeat(x, off.size)
        dst = y[rk.ravel()]
        out_r.append(dst if flip else src)
        out_c.append(src if flip else dst)
    return np.concatenate(out_r).astype(np.int64), np.concatenate(out_c).astype(np.int64)


def _csr(n, m, rows, cols, a, b):
    """CSR candidate graph (columns ascending, no duplicates): (indptr, indices, cost, rows)."""
    from ._graph import csr

    return csr(n, np.ascontiguousarray(rows, dtype=np.int64),
               np.ascontiguousarray(cols, dtype=np.int64), a, b)


def _primal_cost(a, b, mateA, mateB, dA, dB):
    n, m = a.shape[0], b.shape[0]
    ia = np.flatnonzero(mateA < m)
    jb = mateA[ia]
    c = (a[ia, 0] - b[jb, 0]) ** 2 + (a[ia, 1] - b[jb, 1]) ** 2
    parts = np.concatenate([c, dA[mateA == m], dB[mateB == n]])
    return math.fsum(parts.tolist())


def _certify(a, b, piS, piT, tree, per_row=None):
    """Certified bound on the reduced costs ``c_ij + piS_i - piT_j`` of all A->B arcs.

    An exact branch-and-bound query per row on the k-d tree of the B points (``_kdtree``):
    ``row_viol[i] = max(0, -min_j rc_ij)`` over the complete graph, and the ``per_row``
    most violating arcs of each row (violation above a round-off allowance; all of them
    when ``per_row`` is None), most violating first.  Candidate arcs of the auction have
    rc >= 0 exactly; those of SSP up to round-off, below the allowance.

    Returns (row_viol, bad_i, bad_j)."""
    from ._kdtree import certify

    n, m = a.shape[0], b.shape[0]
    u = np.ascontiguousarray(-piS[:n])
    q = np.ascontiguousarray(piT[:m])
    scale = 1.0 + 2.0 * float(np.abs(q).max()) + float(np.abs(u).max())
    scale += (float(np.max(np.abs(a))) + float(np.max(np.abs(b)))) ** 2
    with _PARALLEL:
        row_viol, count, cols = certify(a, b, u, q, tree, m if per_row is None else per_row,
                                        1e-12 * scale, np.arange(n))
    held = np.arange(cols.shape[1])[None, :] < count[:, None]
    bi = np.nonzero(held)[0].astype(np.int64)
    return row_viol, bi, cols[held]


def _btree(b):
    from ._kdtree import LEAF, build_tree

    return build_tree(np.ascontiguousarray(b), LEAF)


def _dual_bound(n, m, indptr, cols, cost, dA, dB, piS, piT, row_viol):
    """LP lower bound on the optimal cost (W2^2) from the potentials.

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


def _csr_add(indptr, indices, cost, rows, cols, a, b):
    """The CSR graph with the arcs (rows, cols) added: (indptr, indices, cost, rows)."""
    from ._graph import csr_add

    return csr_add(indptr, indices, cost, np.ascontiguousarray(rows, dtype=np.int64),
                   np.ascontiguousarray(cols, dtype=np.int64), a, b)


class _AuctionGraph:
    """Candidate graph of the auction, padded (``_graph.py``): ``GRAPH_PAD`` free slots per
    row and column take the arcs of column generation in place; ``arrays`` is what the
    auction kernel takes with the points, (rs, re, indices, cs, ce, crow): no costs, the
    kernels compute them."""

    def __init__(self, a, b, rows, cols):
        from ._graph import padded

        self.a, self.b = a, b
        self.pad = GRAPH_PAD
        indptr, indices, _, _ = _csr(a.shape[0], b.shape[0], rows, cols, a, b)
        self.arrays = padded(b.shape[0], indptr, indices, self.pad)

    @property
    def n_arcs(self) -> int:
        rs, re = self.arrays[:2]
        return int(np.sum(re - rs[:-1]))

    def max_cost(self) -> float:
        from ._graph import max_arc_cost

        return float(max_arc_cost(*self.arrays[:3], self.a, self.b))

    def add(self, bi, bj, near=None):
        """Add the arcs (bi, bj), and with ``near`` = (ib, ia) the nearest-neighbour arcs of
        those lists; in place while the free slots suffice, else rebuilt (padded again, with
        twice the free slots when they did not suffice; only the column view when the rows
        had room)."""
        from ._graph import add_in_place, column_view, padded, union

        if near is None:
            done = add_in_place(*self.arrays, bi, bj)
            if done >= 0:
                return
            self.pad = min(2 * self.pad, 4 * GRAPH_PAD)
            if done == -2:  # the rows have room: only the column view is rebuilt
                add_in_place(*self.arrays, bi, bj, False)
                rs, re, idx = self.arrays[:3]
                self.arrays = self.arrays[:3] + column_view(self.b.shape[0], rs, re, idx,
                                                            self.pad)
                return
        n, m = self.a.shape[0], self.b.shape[0]
        none = np.zeros((n, 0), np.int64), np.zeros((m, 0), np.int64)
        ib, ia = none if near is None else near
        rs, re, idx = self.arrays[:3]
        indptr, indices = union(n, m, np.ascontiguousarray(ib), np.ascontiguousarray(ia),
                                rs, re, idx, np.ascontiguousarray(bi, dtype=np.int64),
                                np.ascontiguousarray(bj, dtype=np.int64))
        self.arrays = padded(m, indptr, indices, self.pad)


def _auction_bound(a, b, dA, dB, state, graph, per_row, tree):
    """Primal cost, proven lower bound and violating non-candidate arcs of an auction state.

    Dual (see ``_auction.py``): B potentials dB_j - p_j, A potentials u_i = the cheapest
    option of A_i, over the candidate arcs and the diagonal, lowered by the certificate's
    violation over every other arc (:func:`_certify`)."""
    from ._auction import cheapest

    q, asg, own, pay = state
    n, m = a.shape[0], b.shape[0]
    u = cheapest(n, *graph.arrays[:3], a, b, q, dA)
    row_viol, bi, bj = _certify(a, b, -u, q, tree, per_row=per_row)
    lower = math.fsum((u - row_viol).tolist()) + math.fsum(q.tolist())
    ia = np.flatnonzero(asg < m)
    jb = asg[ia]
    c = (a[ia, 0] - b[jb, 0]) ** 2 + (a[ia, 1] - b[jb, 1]) ** 2
    primal = math.fsum(np.concatenate([c, dA[asg == m], dB[own < 0]]).tolist())
    # round-off of the dual sum: its terms are computed from numbers up to `big`
    big = max(float(np.abs(u[u < dA]).max(initial=0.0)), float(np.abs(q).max()))
    resolution = 8.0 * _EPS * big * (n + m)
    return primal, lower, bi, bj, float(row_viol.max()) if row_viol.size else 0.0, resolution


def _warm_solve(a, b, dA, dB, state, graph, eps, redo, rtol, budget, stop, tree, per_row,
                top):
    """Warm auction from ``eps`` (the rows ``redo`` rebid) down to the final eps, with
    column generation on the way: below ``CG_FROM`` x ``top`` (the largest cost; above it
    the prices are too coarse for the arcs to last), every ``CG_EVERY`` x lower eps it
    pauses, certifies and writes the violating arcs into the graph; their rows rebid in
    the next phase, at an eps raised to the largest violation / ``AUCTION_THETA`` when
    that is more than ``AUCTION_THETA`` x eps (a small eps against a large violation
    starts price wars).
    Returns (bids, or -1 / -2 as the kernel, final eps, certificates made)."""
    from ._auction import auction, cheapest

    n, m = a.shape[0], b.shape[0]
    none = np.zeros(0, np.int64)
    bids, checks = 0, 0
    while True:
        more, eps, _, paused = auction(n, m, *graph.arrays, a, b, dA, dB, state, eps,
                                       AUCTION_THETA, 0.25 * rtol, True, redo, budget - bids,
                                       stop, min(eps / CG_EVERY, CG_FROM * top), True)
        if more < 0:
            return more, eps, checks
        bids += more
        if not paused:
            return bids, eps, checks
        u = cheapest(n, *graph.arrays[:3], a, b, state[0], dA)
        row_viol, bi, bj = _certify(a, b, -u, state[0], tree, per_row=per_row)
        checks += 1
        redo = none
        if bi.size:
            graph.add(bi, bj)
            redo = np.unique(bi)
            eps = max(eps, float(row_viol.max()) / AUCTION_THETA)


def _w2_auction(a, b, rows, cols, info, k, rtol, max_rounds, per_row, widen, nonlocal_share,
                trees=None, stop=None, on_verdict=None):
    """Exact W2 by the forward-reverse auction (``_auction.py``) with column generation:
    solve on the candidate graph to eps-optimality, certify over the complete graph, add
    the violating arcs, rebid the rows that have them (:func:`_warm_solve`, which also
    certifies on the way down).  In the first ``WIDEN_ROUNDS`` rounds, when more than
    ``nonlocal_share`` of the rows violate, the graph is widened to ``widen`` x k
    neighbours (both ways) at once and every row rebids.  ``on_verdict(far)`` is called
    with the outcome of the locality check of the first solve (True: not local); the
    auction stops (None) if it returns False.  Returns the value, or None when the bid
    budget runs out (price wars of tied points) or no violating arc is left."""
    from ._auction import auction

    n, m = a.shape[0], b.shape[0]
    trees = (_btree(a), _btree(b)) if trees is None else trees
    tree = trees[1]
    dA, dB = _diag_cost(a), _diag_cost(b)
    state = (dB.copy(), np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(n))
    budget = AUCTION_BIDS * (n + m)
    graph = _AuctionGraph(a, b, rows, cols)
    none = rows[:0]
    c_top = max(graph.max_cost(), float(dA.max()), float(dB.max()))
    can_widen = widen > 1 and k < max(n, m)
    bids, eps, _, paused = auction(n, m, *graph.arrays, a, b, dA, dB, state,
                                   AUCTION_EPS0 * c_top, AUCTION_THETA, 0.25 * rtol, False,
                                   none, budget, stop, DECIDE * c_top if can_widen else 0.0)
    redo = None  # None: round 1 is the cold solve (not widened)
    if paused:
        wide = _early_widening(a, b, dA, state, graph, eps, k, widen, nonlocal_share, trees,
                               on_verdict)
        if wide is None and on_verdict is not None and not on_verdict(False):
            return None  # local: SSP settled it
        if wide is not None:
            k, viol, note = wide
            info.n_augmentations += int(bids)
            info.notes.append(f"auction round 1: {note}")
            redo, eps = np.arange(n), max(eps, viol / AUCTION_THETA)
        else:
            more, eps, _, _ = auction(n, m, *graph.arrays, a, b, dA, dB, state, eps,
                                      AUCTION_THETA, 0.25 * rtol, False, none, budget - bids,
                                      stop, 0.0, True)
            bids = more if more < 0 else bids + more
    for rnd in range(1, max_rounds + 1):
        if redo is not None:
            bids, eps, checks = _warm_solve(a, b, dA, dB, state, graph, eps, redo, rtol,
                                            budget, stop, tree, per_row, c_top)
            info.checks += checks
        if bids == -2:
            return None  # stopped: SSP solved it
        if bids < 0:
            # price wars between (nearly) tied points: eps steps too small to settle them
            info.notes.append(f"auction round {rnd}: bid budget exceeded")
            return None
        info.n_augmentations += int(bids)
        info.rounds += 1
        info.n_candidates = graph.n_arcs
        primal, lower, bi, bj, viol, res = _auction_bound(a, b, dA, dB, state, graph, per_row,
                                                          tree)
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
        if rnd <= WIDEN_ROUNDS and widen > 1 and n_bad > nonlocal_share * n and k < max(n, m):
            k = _wider(k, widen, n, m)
            _widen(a, b, graph, bi, bj, k, trees)
            redo = np.arange(n)
            info.notes.append(f"auction round {rnd}: not local, k -> {k}")
        else:
            graph.add(bi, bj)
        eps = max(eps, viol / AUCTION_THETA)
    return None


def _widen(a, b, graph, bi, bj, k, trees):
    """Widen the graph to the k nearest neighbours both ways, plus the arcs (bi, bj)."""
    n, m = a.shape[0], b.shape[0]
    if k >= max(n, m):
        r2, c2 = _candidates(a, b, k)
        graph.add(np.concatenate([bi, r2]), np.concatenate([bj, c2]), near=(
            np.zeros((n, 0), np.int64), np.zeros((m, 0), np.int64)))
    else:
        graph.add(bi, bj, near=_near_lists(a, b, k, trees))


def _early_widening(a, b, dA, state, graph, eps, k, widen, nonlocal_share, trees,
                    on_verdict=None):
    """Widening decided part-way through the first auction (at eps = ``DECIDE`` x the
    largest cost, where the share of rows far off has settled): if more than
    ``nonlocal_share`` of the rows can gain over eps from an arc outside the graph, the
    graph is widened (in place) to ``widen`` x k neighbours plus those arcs, and this
    returns (k, largest violation, note); else None (the auction goes on as if it had not
    paused).  ``on_verdict(True)`` is called before the graph is widened: SSP, if it runs
    beside, stops and leaves both cores to the nearest lists."""
    from ._auction import cheapest

    n, m = a.shape[0], b.shape[0]
    q = state[0]
    u = cheapest(n, *graph.arrays[:3], a, b, q, dA)
    row_viol, bi, bj = _certify(a, b, -u, q, trees[1], per_row=16)
    far = int(np.count_nonzero(row_viol > eps))
    if far <= nonlocal_share * n:
        return None
    if on_verdict is not None:
        on_verdict(True)
    k = _wider(k, widen, n, m)
    _widen(a, b, graph, bi, bj, k, trees)
    return k, float(row_viol.max()), f"not local at eps {eps:.3g} ({far} rows far off), k -> {k}"


def _wider(k, widen, n, m):
    k = min(widen * k, max(n, m))
    return max(n, m) if 2 * k >= max(n, m) else k  # the complete graph: nothing to add


def _w2_ssp(a, b, rows, cols, info, rtol, max_rounds, per_row, budget, tree=None, stop=None):
    """Exact W2 by successive shortest paths (``_ssp.py``) on the candidate graph, with the
    certificate and column generation (warm rounds: rows with a new arc of negative reduced
    cost are freed, SSP re-routes them).  With ``budget`` only one round, under a work
    budget that suits local matchings (consecutive frames) in the first round.  Returns
    (value or None, whether the budget ran out)."""
    from ._ssp import auction_init, solve_sparse_transport

    n, m = a.shape[0], b.shape[0]
    tree = _btree(b) if tree is None else tree
    dA, dB = _diag_cost(a), _diag_cost(b)
    state = (np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(m),
             np.zeros(n + 1), np.zeros(m + 1), np.zeros(1, np.int64))
    mateA, mateB, costB, piS, piT, _ = state
    # the work per node of local matchings grows slowly with n: ~33 touched nodes at 10^4
    # nodes, ~68 at 4 x 10^4, hence the sqrt growth of the budget; below 10^4 nodes the
    # auction costs little more than SSP even for a local matching (5000 consecutive points:
    # 0.18 s both), so the budget shrinks in proportion and SSP keeps only clear cases
    size = (n + m) / 1e4
    limit = int(CR_BUDGET * (n + m) * (math.sqrt(size) if size > 1 else size)) if budget else -1
    indptr, indices, cost, rows = _csr(n, m, rows, cols, a, b)
    for rnd in range(1, max_rounds + 1):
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
                                             rnd > 1, limit if rnd == 1 else -1, stop)
        state[5][0] = f
        if n_aug < 0:
            info.notes.append("ssp: work budget of a local matching exceeded")
            return None, True
        info.rounds += 1
        info.n_candidates = int(indices.size)
        info.n_augmentations += int(n_aug)
        total = _primal_cost(a, b, mateA, mateB, dA, dB)
        row_viol, bi, bj = _certify(a, b, piS, piT, tree, per_row=per_row)
        lower = _dual_bound(n, m, indptr, cols, cost, dA, dB, piS, piT, row_viol)
        gap = max(total - lower, 0.0)
        if gap <= rtol * total:
            info.value = math.sqrt(total)
            info.gap_bound = float(gap)
            info.lower_bound = math.sqrt(max(total - gap, 0.0))
            return info.value, False
        info.notes.append(f"ssp round {rnd}: gap {gap:.3g}, {np.unique(bi).size} rows violate")
        if bi.size == 0:
            break
        indptr, indices, cost, rows = _csr_add(indptr, indices, cost, bi, bj, a, b)
    return None, False


def _racing(nodes):
    """Whether SSP and the auction run side by side (see `_ssp_or_auction`)."""
    import numba

    return numba.get_num_threads() >= 2 and nodes >= RACE_NODES


def _merge(info, part):
    info.rounds += part.rounds
    info.n_augmentations += part.n_augmentations
    info.n_candidates = part.n_candidates or info.n_candidates
    info.checks += part.checks
    info.notes.extend(part.notes)
    if part.value == part.value:  # not NaN: the part gave the value
        info.value, info.gap_bound, info.lower_bound = part.value, part.gap_bound, part.lower_bound


def _ssp_or_auction(a, b, rows, cols, info, k, rtol, max_rounds, per_row, widen,
                    nonlocal_share, trees):
    """SSP under the work budget of a local matching, or the auction.  Returns (value or
    None, whether SSP's budget ran out or SSP was not used).

    Below ``RACE_NODES`` points: SSP, and where its budget runs out, the auction.  From
    ``RACE_NODES`` on the auction's locality check decides (part-way through its first
    solve, `_w2_auction`): not local, the auction alone; local, SSP under its budget, then
    the auction if that runs out (or SSP alone if the auction stopped before its check).
    With two or more Numba threads the two run side by side from the start and the loser
    is stopped: the same value and record as with one thread, without the wait for a
    failing SSP attempt or for the check."""
    n, m = a.shape[0], b.shape[0]

    def ssp(inf, stop=None):
        return _w2_ssp(a, b, rows, cols, inf, rtol, max_rounds, per_row, True, trees[1], stop)

    def auction(inf, stop=None, on_verdict=None):
        return _w2_auction(a, b, rows, cols, inf, k, rtol, max_rounds, per_row, widen,
                           nonlocal_share, trees, stop, on_verdict)

    if n + m < RACE_NODES or not (widen > 1 and k < max(n, m)):
        val, exceeded = ssp(info)
        if val is None and exceeded:
            val = auction(info)
        return val, exceeded
    parts = {"ssp": W2Info(method="sparse", value=float("nan"), lower_bound=0.0),
             "auction": W2Info(method="sparse", value=float("nan"), lower_bound=0.0)}
    out = _race(ssp, auction, parts) if _racing(n + m) else _in_turn(ssp, auction, parts)
    far, (sval, exceeded), aval = out
    if far:
        _merge(info, parts["auction"])
        return aval, True
    _merge(info, parts["ssp"])
    if not (sval is None and exceeded):
        return sval, exceeded
    _merge(info, parts["auction"])
    return aval, exceeded


def _in_turn(ssp, auction, parts):
    """One thread: the auction to its locality check, then SSP if local (see
    `_ssp_or_auction`).  Returns (not local, (SSP value, its budget ran out), auction
    value)."""
    box = {}

    def on_verdict(far):
        box["far"] = far
        if far:
            return True
        box["ssp"] = ssp(parts["ssp"])
        sval, exceeded = box["ssp"]
        return sval is None and exceeded  # the auction goes on only if SSP gave up

    aval = auction(parts["auction"], None, on_verdict)
    if "ssp" not in box and not box.get("far", False):
        box["ssp"] = ssp(parts["ssp"])  # the auction stopped before its check
    return box.get("far", False), box.get("ssp", (None, True)), aval


def _race(ssp, auction, parts):
    """Two threads: the auction on a second thread beside SSP (see `_ssp_or_auction`); SSP
    is stopped when the auction's check finds the matching not local, the auction when
    SSP settled a local one.  Returns as `_in_turn`."""
    import numba

    stop_ssp, stop_auction = np.zeros(1, np.int8), np.zeros(1, np.int8)
    decided = threading.Event()
    box = {"far": False}
    threads = numba.get_num_threads()

    def on_verdict(far):
        box["far"] = far
        if far:
            stop_ssp[0] = 1
        decided.set()
        return True

    def run():
        try:
            numba.set_num_threads(threads)  # the caller's share (the setting is per thread)
            box["auction"] = auction(parts["auction"], stop_auction, on_verdict)
        except BaseException as exc:  # re-raised in the calling thread
            box["error"] = exc
        finally:
            decided.set()

    worker = threading.Thread(target=run, name="w2-auction", daemon=True)
    worker.start()
    try:
        sres = ssp(parts["ssp"], stop_ssp)
        decided.wait()
    except BaseException:
        stop_auction[0] = 1
        worker.join()
        raise
    if not box["far"] and not (sres[0] is None and sres[1]):
        stop_auction[0] = 1  # SSP settled a local matching
    worker.join()
    if "error" in box:
        raise box["error"]
    if box["far"]:
        sres = (None, True)
        parts["ssp"] = W2Info(method="sparse", value=float("nan"), lower_bound=0.0)
    return box["far"], sres, box.get("auction")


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
    trees = (_btree(a), _btree(b))
    tree = trees[1]
    rows, cols = _candidates(a, b, k, trees)
    r2, c2 = _line_arcs(a, b, LINE_RANKS)
    rows, cols = np.concatenate([rows, r2]), np.concatenate([cols, c2])
    info = W2Info(method="sparse", value=float("nan"), lower_bound=0.0)
    if init == "auction":
        val, exceeded = _ssp_or_auction(a, b, rows, cols, info, k, rtol, max_rounds, per_row,
                                        widen, nonlocal_share, trees)
        if val is None and exceeded:
            info.notes.append("auction: certificate not closed, exact SSP")
        if val is not None or not exceeded:
            if val is None:
                info.method = "failed"
            return val, info
    val, _ = _w2_ssp(a, b, rows, cols, info, rtol, max_rounds, per_row, False, tree)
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
