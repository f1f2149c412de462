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


def _far_off(a, b, dA, state, graph, eps, t: Tuning, tree):
    """The locality check part-way through the first auction (at eps = ``decide`` x the
    largest cost, where the share of rows far off has settled): the violating arcs and
    their largest violation if more than ``nonlocal_share`` of the rows can gain over eps
    from an arc outside the graph (not local), else None."""
    from ._auction import cheapest

    n = a.shape[0]
    u = cheapest(n, *graph.arrays[:3], a, b, state[0], dA)
    row_viol, bi, bj = certify(a, b, -u, state[0], tree, per_row=t.per_row)
    far = int(np.count_nonzero(row_viol > eps))
    if far <= t.nonlocal_share * n:
        return None
    return bi, bj, float(row_viol.max()), far


class AuctionRun:
    """Exact W2 of one pair by the forward-reverse auction with column generation, in two
    steps so that the strategy can act on the locality check between them.

    `to_check()` builds the auction graph (so that in a race the auction's own thread
    builds it) and solves on it until the check, and returns its verdict:
    True (not local), False (local) or None (it finished first: there is no check when the
    graph cannot be widened).  `finish()` solves to the exact value: if not local, the graph
    is first widened to ``widen`` x k neighbours (both ways) plus the violating arcs and
    every row rebids; then rounds of certificate (over the complete graph), added arcs and
    warm solves (`_warm_solve`, which also certifies on the way down); in the first
    ``widen_rounds`` rounds a certificate with more than ``nonlocal_share`` of the rows
    violating widens the graph again.  Returns the value, or None when the bid budget runs
    out (price wars of tied points), no violating arc is left, or ``stop`` was set (a
    one-element flag another thread may set at any time)."""

    def __init__(self, a, b, rows, cols, info: W2Info, t: Tuning, trees=None):
        self.a, self.b, self.info, self.t = a, b, info, t
        self.trees = (build_tree(a), build_tree(b)) if trees is None else trees
        self.dA, self.dB = diagonal_cost(a), diagonal_cost(b)
        n, m = a.shape[0], b.shape[0]
        self.state = (self.dB.copy(), np.full(n, -1, np.int64), np.full(m, -1, np.int64),
                      np.zeros(n))
        self.budget = t.auction_bids * (n + m)
        self.arcs = (rows, cols)
        self.graph = self.top = None  # built by to_check: on the auction's thread in a race
        self.k = t.k
        self.stop = np.zeros(1, np.int8)
        self.verdict = self._far = None

    def _auction(self, eps, bids_left, decide, resume):
        from ._auction import auction

        n, m = self.a.shape[0], self.b.shape[0]
        return auction(n, m, *self.graph.arrays, self.a, self.b, self.dA, self.dB,
                       self.state, eps, self.t.auction_theta, 0.25 * self.t.rtol, False,
                       np.zeros(0, np.int64), bids_left, self.stop, decide, resume)

    def to_check(self) -> bool | None:
        t, n, m = self.t, self.a.shape[0], self.b.shape[0]
        self.graph = AuctionGraph(self.a, self.b, *self.arcs, t.graph_pad)
        self.top = max(self.graph.max_cost(), float(self.dA.max()), float(self.dB.max()))
        can_widen = t.widen > 1 and self.k < max(n, m)
        self.bids, self.eps, _, paused = self._auction(
            t.auction_eps0 * self.top, self.budget, t.decide * self.top if can_widen else 0.0,
            False)
        if paused:
            self._far = _far_off(self.a, self.b, self.dA, self.state, self.graph, self.eps,
                                 t, self.trees[1])
            self.verdict = self._far is not None
        return self.verdict

    def finish(self) -> float | None:
        t, info, n, m = self.t, self.info, self.a.shape[0], self.b.shape[0]
        bids, eps, redo = self.bids, self.eps, None  # redo None: round 1 is the cold solve
        if self.verdict:
            bi, bj, viol, far = self._far
            self.k = wider(self.k, t.widen, n, m)
            self.graph.widen(bi, bj, self.k, self.trees)
            info.n_augmentations += int(bids)
            info.notes.append(f"auction round 1: not local at eps {eps:.3g} ({far} rows far "
                              f"off), k -> {self.k}")
            redo, eps = np.arange(n), max(eps, viol / t.auction_theta)
        elif self.verdict is False:  # local: the first solve goes on from its pause
            more, eps, _, _ = self._auction(eps, self.budget - bids, 0.0, True)
            bids = more if more < 0 else bids + more
        return self._rounds(bids, eps, redo)

    def _rounds(self, bids, eps, redo):
        a, b, t, info, graph = self.a, self.b, self.t, self.info, self.graph
        n, m = a.shape[0], b.shape[0]
        for rnd in range(1, t.max_rounds + 1):
            if redo is not None:
                bids, eps, checks = _warm_solve(a, b, self.dA, self.dB, self.state, graph,
                                                eps, redo, t, self.budget, self.stop,
                                                self.trees[1], self.top)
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
            primal, lower, bi, bj, viol, res = auction_bound(a, b, self.dA, self.dB,
                                                             self.state, graph, t.per_row,
                                                             self.trees[1])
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
                    and self.k < max(n, m)):
                self.k = wider(self.k, t.widen, n, m)
                graph.widen(bi, bj, self.k, self.trees)
                redo = np.arange(n)
                info.notes.append(f"auction round {rnd}: not local, k -> {self.k}")
            else:
                graph.add(bi, bj)
            eps = max(eps, viol / t.auction_theta)
        return None


def solve_auction(a, b, rows, cols, info: W2Info, t: Tuning, trees=None) -> float | None:
    """Exact W2 by the auction alone (`AuctionRun` without acting on its check)."""
    run = AuctionRun(a, b, rows, cols, info, t, trees)
    run.to_check()
    return run.finish()
