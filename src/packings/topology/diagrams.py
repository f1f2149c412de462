"""Persistence diagrams of force networks (filtration from above).

The network is a weighted graph (edges = contacts, weights = forces).  We threshold
from above: at level ``t`` the complex contains every edge with force >= t, every vertex
with at least one such edge, and (flag complex, the default) every triangle whose three
edges are present.  GUDHI computes sublevel persistence, so we feed it ``-force`` and
negate back.  Rows are ``(birth, death)`` with ``birth >= death``; classes that never die
are stored with ``death = 0`` (the paper's convention, Fig. 1: the oldest component sits
at ``(1, 0)``).  Zero-length pairs are dropped.  Rows are sorted (birth descending, then
death descending), so the output does not depend on how ties were broken.
"""

from __future__ import annotations

import numpy as np

__all__ = ["diagrams", "relabel_edges", "EMPTY"]

EMPTY = np.zeros((0, 2), dtype=np.float64)


def relabel_edges(i, j, w):
    """Clean an edge list: drop self-loops, merge duplicates (largest force kept), map
    arbitrary node ids onto ``0..n_nodes-1``.

    Returns ``(u, v, w, node_ids)`` with ``u < v`` contiguous int32 ids and ``node_ids`` the
    original id of each contiguous node (only nodes with at least one edge appear)."""
    i = np.asarray(i).ravel()
    j = np.asarray(j).ravel()
    w = np.asarray(w, dtype=np.float64).ravel()
    if not (i.shape == j.shape == w.shape):
        raise ValueError(f"i, j, w must have the same length, got {i.shape}, {j.shape}, {w.shape}")
    if w.size and not np.all(np.isfinite(w)):
        raise ValueError("edge weights must be finite")
    if w.size and np.any(w < 0):
        raise ValueError("edge weights (forces) must be >= 0")
    keep = i != j
    i, j, w = i[keep], j[keep], w[keep]
    if i.size == 0:
        e = np.zeros(0, dtype=np.int32)
        return e, e.copy(), np.zeros(0), np.zeros(0, dtype=i.dtype)
    node_ids, inv = np.unique(np.concatenate([i, j]), return_inverse=True)
    a = inv[: i.size].astype(np.int64)
    b = inv[i.size :].astype(np.int64)
    u = np.minimum(a, b)
    v = np.maximum(a, b)
    # duplicates: keep the largest force (sort by key, then -w)
    n = node_ids.size
    key = u * n + v
    order = np.lexsort((-w, key))
    key_s = key[order]
    first = np.ones(key_s.size, dtype=bool)
    first[1:] = key_s[1:] != key_s[:-1]
    sel = order[first]
    return u[sel].astype(np.int32), v[sel].astype(np.int32), w[sel], node_ids


def _sorted_rows(d):
    if d.shape[0] == 0:
        return EMPTY.copy()
    order = np.lexsort((-d[:, 1], -d[:, 0]))
    return np.ascontiguousarray(d[order], dtype=np.float64)


def _intervals_to_rows(iv):
    """GUDHI sublevel intervals of -force -> (birth, death) rows in force units."""
    iv = np.asarray(iv, dtype=np.float64).reshape(-1, 2)
    birth = -iv[:, 0]
    death = -iv[:, 1]
    death[~np.isfinite(death)] = 0.0  # essential classes: death at force 0
    rows = np.column_stack([birth, death])
    rows = rows[rows[:, 0] > rows[:, 1]]  # drop zero-length pairs
    return _sorted_rows(rows)


def diagrams(i, j, w, *, flag: bool = True) -> dict[int, np.ndarray]:
    """beta0 and beta1 persistence diagrams of a weighted graph, filtration from above.

    Parameters
    ----------
    i, j : array_like of int
        Edge end points (any integer node ids, need not be contiguous).
    w : array_like of float
        Edge weights (forces, >= 0).
    flag : bool, default True
        True: flag (clique) complex, every 3-particle loop is filled by a triangle that
        enters at the smallest of its three edge forces.  False: graph only, no
        triangles (every independent cycle is an essential loop).

    Returns
    -------
    dict
        ``{0: array(k0, 2), 1: array(k1, 2)}``, float64 rows ``(birth, death)`` with
        ``birth > death`` (zero-length pairs dropped); never-dying classes have death 0.
    """
    import gudhi

    u, v, w, _ = relabel_edges(i, j, w)
    if u.size == 0:
        return {0: EMPTY.copy(), 1: EMPTY.copy()}
    n = int(max(u.max(), v.max())) + 1
    # vertex value: the largest force of its contacts -> smallest sublevel value
    fv = np.full(n, np.inf)
    np.minimum.at(fv, u, -w)
    np.minimum.at(fv, v, -w)
    st = gudhi.SimplexTree()
    st.insert_batch(np.arange(n, dtype=np.int32).reshape(1, -1), fv)
    st.insert_batch(np.vstack([u, v]), -w)
    if flag:
        st.expansion(2)  # triangles get the max of their edges' values (= min force)
    # GUDHI skips the top dimension unless asked; we need H1 even if no triangle exists
    st.compute_persistence(
        homology_coeff_field=2, min_persistence=-1.0, persistence_dim_max=st.dimension() <= 1
    )
    return {
        0: _intervals_to_rows(st.persistence_intervals_in_dimension(0)),
        1: _intervals_to_rows(st.persistence_intervals_in_dimension(1)),
    }
