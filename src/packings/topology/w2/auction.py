"""Exact W2 by the forward-reverse auction with eps-scaling (``_auction.py``) on a growing
candidate graph, certified over the complete graph: the solver of non-local matchings (a
change of force scale moves every optimal partner far along the diagram)."""

from __future__ import annotations

import math

import numpy as np

from .candidates import AuctionGraph, build_tree, wider
from .certificate import auction_bound, certify
from .points import diagonal_cost
from .tuning import Tuning, W2Info


def _warm_solve(a, b, dA, dB, state, graph, eps, redo, t: Tuning, budget, stop, tree, top):
    """Warm auction from ``eps`` (the rows ``redo`` rebid) down to the final eps, with
    column generation on the way: below ``cg_from`` x ``top`` (the largest cost; above it
    the prices are too coarse for the arcs to last), every ``cg_every`` x lower eps it
    pauses, certifies and writes the violating arcs into the graph; their rows rebid in
    the next phase, at an eps raised to the largest violation / ``auction_theta`` when
    that is more than ``auction_theta`` x eps (a small eps against a large violation
    starts price wars).
    Returns (bids, or -1 / -2 as the kernel, final eps, certificates made)."""
    from ._auction import auction, cheapest

    n, m = a.shape[0], b.shape[0]
    none = np.zeros(0, np.int64)
    bids, checks = 0, 0
    while True:
        more, eps, _, paused = auction(n, m, *graph.arrays, a, b, dA, dB, state, eps,
                                       t.auction_theta, 0.25 * t.rtol, True, redo,
                                       budget - bids, stop,
                                       min(eps / t.cg_every, t.cg_from * top), True)
        if more < 0:
            return more, eps, checks
        bids += more
        if not paused:
            return bids, eps, checks
        u = cheapest(n, *graph.arrays[:3], a, b, state[0], dA)
        row_viol, bi, bj = certify(a, b, -u, state[0], tree, per_row=t.per_row)
        checks += 1
        redo = none
        if bi.size:
            graph.add(bi, bj)
            redo = np.unique(bi)
            eps = max(eps, float(row_viol.max()) / t.auction_theta)


def _early_widening(a, b, dA, state, graph, eps, k, t: Tuning, trees, on_verdict=None):
    """Widening decided part-way through the first auction (at eps = ``decide`` x the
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
    row_viol, bi, bj = certify(a, b, -u, q, trees[1], per_row=t.per_row)
    far = int(np.count_nonzero(row_viol > eps))
    if far <= t.nonlocal_share * n:
        return None
    if on_verdict is not None:
        on_verdict(True)
    k = wider(k, t.widen, n, m)
    graph.widen(bi, bj, k, trees)
    return k, float(row_viol.max()), f"not local at eps {eps:.3g} ({far} rows far off), k -> {k}"


def solve_auction(a, b, rows, cols, info: W2Info, t: Tuning, trees=None, stop=None,
                  on_verdict=None) -> float | None:
    """Exact W2 by the forward-reverse auction with column generation: solve on the
    candidate graph to eps-optimality, certify over the complete graph, add the violating
    arcs, rebid the rows that have them (:func:`_warm_solve`, which also certifies on the
    way down).  In the first ``widen_rounds`` rounds, when more than ``nonlocal_share`` of
    the rows violate, the graph is widened to ``widen`` x k neighbours (both ways) at once
    and every row rebids.  ``on_verdict(far)`` is called with the outcome of the locality
    check of the first solve (True: not local); the auction stops (None) if it returns
    False.  Returns the value, or None when the bid budget runs out (price wars of tied
    points), no violating arc is left, or ``stop`` was set."""
    from ._auction import auction

    n, m = a.shape[0], b.shape[0]
    k = t.k
    trees = (build_tree(a), build_tree(b)) if trees is None else trees
    tree = trees[1]
    dA, dB = diagonal_cost(a), diagonal_cost(b)
    state = (dB.copy(), np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(n))
    budget = t.auction_bids * (n + m)
    graph = AuctionGraph(a, b, rows, cols, t.graph_pad)
    none = rows[:0]
    c_top = max(graph.max_cost(), float(dA.max()), float(dB.max()))
    can_widen = t.widen > 1 and k < max(n, m)
    bids, eps, _, paused = auction(n, m, *graph.arrays, a, b, dA, dB, state,
                                   t.auction_eps0 * c_top, t.auction_theta, 0.25 * t.rtol,
                                   False, none, budget, stop,
                                   t.decide * c_top if can_widen else 0.0)
    redo = None  # None: round 1 is the cold solve (not widened)
    if paused:
        wide = _early_widening(a, b, dA, state, graph, eps, k, t, trees, on_verdict)
        if wide is None and on_verdict is not None and not on_verdict(False):
            return None  # local: SSP settled it
        if wide is not None:
            k, viol, note = wide
            info.n_augmentations += int(bids)
            info.notes.append(f"auction round 1: {note}")
            redo, eps = np.arange(n), max(eps, viol / t.auction_theta)
        else:
            more, eps, _, _ = auction(n, m, *graph.arrays, a, b, dA, dB, state, eps,
                                      t.auction_theta, 0.25 * t.rtol, False, none,
                                      budget - bids, stop, 0.0, True)
            bids = more if more < 0 else bids + more
    for rnd in range(1, t.max_rounds + 1):
        if redo is not None:
            bids, eps, checks = _warm_solve(a, b, dA, dB, state, graph, eps, redo, t, budget,
                                            stop, tree, c_top)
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
        primal, lower, bi, bj, viol, res = auction_bound(a, b, dA, dB, state, graph,
                                                         t.per_row, tree)
        gap = max(primal - lower, 0.0)
        if gap <= max(t.rtol * primal, res):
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
        if (rnd <= t.widen_rounds and t.widen > 1 and n_bad > t.nonlocal_share * n
                and k < max(n, m)):
            k = wider(k, t.widen, n, m)
            graph.widen(bi, bj, k, trees)
            redo = np.arange(n)
            info.notes.append(f"auction round {rnd}: not local, k -> {k}")
        else:
            graph.add(bi, bj)
        eps = max(eps, viol / t.auction_theta)
    return None
