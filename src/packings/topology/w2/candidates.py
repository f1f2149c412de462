"""The sparse candidate graph the exact solvers start from (k nearest neighbours both ways,
plus the never-dying points' quantile arcs) and its growth by column generation: CSR arrays
for successive shortest paths, a padded graph for the auction."""

from __future__ import annotations

import threading

import numpy as np

# Numba's default (workqueue) threading layer must not enter parallel kernels from two
# threads at once; the solvers' race (`strategy`) would otherwise do so.
PARALLEL = threading.Lock()


def build_tree(b):
    """The k-d tree of the points `b` (``_kdtree``)."""
    from ._kdtree import LEAF
    from ._kdtree import build_tree as build

    return build(np.ascontiguousarray(b), LEAF)


def nearest(x, y, tree_y, k, order=None):
    """The k nearest rows of ``y`` (its k-d tree ``tree_y``) to every row of ``x``, nearest
    first (ties by index): an (len(x), k) array.  ``order``: the order in which the rows
    are queried (any permutation; the result does not depend on it)."""
    from ._kdtree import certify

    with PARALLEL:
        _, _, near = certify(x, y, np.full(x.shape[0], np.inf), np.zeros(y.shape[0]), tree_y,
                             k, 0.0, np.arange(x.shape[0]) if order is None else order)
    return near


def near_lists(a, b, k, trees):
    """The k nearest B points of every A point and the k nearest A points of every B point,
    nearest first (ties by index): (ib, ia).  ``trees``: the k-d trees of (a, b)."""
    n, m = a.shape[0], b.shape[0]
    tree_a, tree_b = trees[:2]
    ka, kb = min(k, m), min(k, n)
    # queries in the order of their own tree (perm): neighbouring queries visit the same
    # nodes, about 10 % faster
    return nearest(a, b, tree_b, ka, tree_a[0]), nearest(b, a, tree_a, kb, tree_b[0])


def candidates(a, b, k, trees=None):
    """Union of k-nearest-neighbour pairs A->B and B->A (see `near_lists`): (rows, cols)."""
    return Candidates(a, b, k, -1, trees).arcs()


def complete_graph(n, m):
    """Every arc of the n x m graph: (rows, cols)."""
    return np.repeat(np.arange(n), m).astype(np.int64), np.tile(np.arange(m), n).astype(np.int64)


def list_arcs(ib, ia):
    """The arcs (rows, cols) of nearest lists (ib, ia) as `near_lists` gives them."""
    n, m = ib.shape[0], ia.shape[0]
    ka, kb = ib.shape[1], ia.shape[1]
    rows = np.concatenate([np.repeat(np.arange(n), ka), ia.ravel()])
    cols = np.concatenate([ib.ravel(), np.repeat(np.arange(m), kb)])
    return rows.astype(np.int64), cols.astype(np.int64)


class Candidates:
    """The candidate graph of a pair: the k nearest neighbours both ways, queried once, plus
    the line arcs (``line_ranks`` >= 0, `line_arcs`). ``arcs(k2)`` gives the graph with only
    the k2 <= k nearest of those lists, without a second query (SSP's first attempt takes
    fewer than the auction, `strategy.local_or_not`)."""

    def __init__(self, a, b, k, line_ranks, trees=None):
        n, m = a.shape[0], b.shape[0]
        self.k = k
        self.lists = None
        if k < max(n, m):  # else the complete graph
            trees = trees if trees is not None else (build_tree(a), build_tree(b))
            self.lists = near_lists(a, b, k, trees)
        self.n, self.m = n, m
        self.line = line_arcs(a, b, line_ranks) if line_ranks >= 0 else None

    def arcs(self, k: int | None = None):
        """(rows, cols) of the graph with the k nearest both ways (default: all queried)."""
        if self.lists is None:
            rows, cols = complete_graph(self.n, self.m)
        else:
            k = self.k if k is None else min(k, self.k)
            rows, cols = list_arcs(*(x[:, :k] for x in self.lists))
        if self.line is not None:
            rows, cols = np.concatenate([rows, self.line[0]]), np.concatenate([cols, self.line[1]])
        return rows, cols


def line_arcs(a, b, h):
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


def csr(n, m, rows, cols, a, b):
    """CSR candidate graph (columns ascending, no duplicates): (indptr, indices, cost, rows)."""
    from ._graph import csr as build

    return build(n, np.ascontiguousarray(rows, dtype=np.int64),
                 np.ascontiguousarray(cols, dtype=np.int64), a, b)


def csr_add(indptr, indices, cost, rows, cols, a, b):
    """The CSR graph with the arcs (rows, cols) added: (indptr, indices, cost, rows)."""
    from ._graph import csr_add as add

    return add(indptr, indices, cost, np.ascontiguousarray(rows, dtype=np.int64),
               np.ascontiguousarray(cols, dtype=np.int64), a, b)


class AuctionGraph:
    """Candidate graph of the auction, padded (``_graph.py``): ``pad`` free slots per row and
    column take the arcs of column generation in place; ``arrays`` is what the auction
    kernel takes with the points, (rs, re, indices, cs, ce, crow): no costs, the kernels
    compute them."""

    def __init__(self, a, b, rows, cols, pad=16):
        from ._graph import padded

        self.a, self.b = a, b
        self.pad = self.pad0 = pad
        indptr, indices, _, _ = csr(a.shape[0], b.shape[0], rows, cols, a, b)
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
            self.pad = min(2 * self.pad, 4 * self.pad0)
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

    def widen(self, bi, bj, k, trees):
        """Widen the graph to the k nearest neighbours both ways, plus the arcs (bi, bj)."""
        n, m = self.a.shape[0], self.b.shape[0]
        if k >= max(n, m):
            r2, c2 = candidates(self.a, self.b, k)
            self.add(np.concatenate([bi, r2]), np.concatenate([bj, c2]), near=(
                np.zeros((n, 0), np.int64), np.zeros((m, 0), np.int64)))
        else:
            self.add(bi, bj, near=near_lists(self.a, self.b, k, trees))


def wider(k, widen, n, m):
    """The next k of a widening graph (the complete graph once it is half of it)."""
    k = min(widen * k, max(n, m))
    return max(n, m) if 2 * k >= max(n, m) else k  # the complete graph: nothing to add
