"""Distances between persistence diagrams with rows ``(birth, death)``, ``birth >= death``.

* ``wasserstein(a, b)``: W_2 (order q = 2) with the Euclidean ground metric; a point
  may be matched to its orthogonal projection onto the diagonal at cost
  ``((b - d) / sqrt 2)^2``.  Exact.  For large diagrams a sparse exact solver with a
  dual optimality certificate is used (see ``docs/topology.md``); POT
  (``gudhi.wasserstein``, dense network simplex) is the fallback and the reference.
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
    n_augmentations: int = 0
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


def _certify(a, b, piS, piT, indptr, indices, kq0):
    """Certified lower bound on the reduced costs of all non-candidate A->B arcs.

    min_j (|a_i - b_j|^2 - piT_j) is an exact nearest-neighbour query in 3D after
    lifting b_j -> (b_j, sqrt(P - piT_j)) with P = max piT_j.  For each row we take the
    ``kq`` lifted nearest neighbours (sorted by reduced cost), skip the candidate arcs,
    recompute the reduced cost of the others exactly, and bound every arc not returned
    by the last returned lifted value (minus a round-off allowance); rows where that bound
    is not conclusive are queried again with a larger ``kq``.

    Returns (row_viol, bad_i, bad_j): row_viol[i] = max(0, -min reduced cost) over the
    arcs A_i -> B_j outside the candidate graph, and the violating arcs found."""
    from scipy.spatial import cKDTree

    n, m = a.shape[0], b.shape[0]
    piT_b = piT[:m]
    piS_a = piS[:n]
    P = float(piT_b.max())
    z = np.sqrt(np.maximum(P - piT_b, 0.0))
    tree = cKDTree(np.column_stack([b, z]))
    q = np.column_stack([a, np.zeros(n)])
    scale = 1.0 + abs(P) + float(np.abs(piT_b).max()) + float(np.abs(piS_a).max())
    scale += (float(np.max(np.abs(a))) + float(np.max(np.abs(b)))) ** 2
    noise = 1e-12 * scale
    rows = np.arange(n)
    kq = min(kq0, m)
    row_viol = np.zeros(n)
    bad_i, bad_j = [], []
    while rows.size:
        dist, idx = tree.query(q[rows], k=kq)
        dist = np.asarray(dist).reshape(rows.size, kq)
        idx = np.asarray(idx).reshape(rows.size, kq)
        r2 = rows[:, None]
        is_cand = _is_candidate(rows, idx, indptr, indices)
        c = (a[r2, 0] - b[idx, 0]) ** 2 + (a[r2, 1] - b[idx, 1]) ** 2
        rc = c + piS_a[r2] - piT_b[idx]
        rc_nc = np.where(is_cand, np.inf, rc)
        row_viol[rows] = np.maximum(row_viol[rows], -rc_nc.min(axis=1))
        neg = rc_nc < 0.0
        if neg.any():
            ii, jj = np.nonzero(neg)
            bad_i.append(rows[ii])
            bad_j.append(idx[ii, jj])
        if kq >= m:
            break
        # every arc not returned has reduced cost >= last lifted value - noise
        tail = dist[:, -1] ** 2 - P + piS_a[rows] - noise
        rows = rows[tail < 0.0]
        kq = min(2 * kq, m)
    if bad_i:
        return row_viol, np.concatenate(bad_i), np.concatenate(bad_j)
    e = np.zeros(0, np.int64)
    return row_viol, e, e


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


def _w2_sparse(a, b, k=32, rtol=1e-11, max_rounds=6, k_max=256, pot_max=12000):
    """Sparse exact W2 with dual certificate.  Returns (value, W2Info) or (None, info)."""
    from ._ssp import solve_sparse_transport

    n, m = a.shape[0], b.shape[0]
    dA, dB = _diag_cost(a), _diag_cost(b)
    rows, cols = _candidates(a, b, k)
    info = W2Info(method="sparse", value=float("nan"), lower_bound=0.0)
    state = (
        np.full(n, -1, np.int64),
        np.full(m, -1, np.int64),
        np.zeros(m),
        np.zeros(n + 1),
        np.zeros(m + 1),
        np.zeros(1, np.int64),
    )
    mateA, mateB, costB, piS, piT, _ = state
    warm = False
    for rnd in range(1, max_rounds + 1):
        indptr, indices, cost, rows = _csr(n, m, rows, cols, a, b)
        cols = indices
        if warm:
            # new arcs may have negative reduced cost: free their rows (unmatch) and raise
            # the row potential; this restores the reduced-cost conditions exactly.
            rc = cost + piS[rows] - piT[cols]
            neg = (rc < 0.0) & (mateA[rows] != cols)
            n_free = np.unique(rows[neg]).size
            if n_free > 0.05 * n:
                warm = False  # many changes: a cold start (column reduction) is faster
            elif n_free:
                lift = np.zeros(n)
                np.maximum.at(lift, rows[neg], -rc[neg])
                fr = np.flatnonzero(lift > 0.0)
                old = mateA[fr]
                mateB[old[old < m]] = -1
                mateA[fr] = -1
                piS[fr] += lift[fr]
        n_aug, f = solve_sparse_transport(n, m, indptr, indices, cost, dA, dB, state, warm)
        state[5][0] = f
        warm = True
        info.rounds = rnd
        info.n_candidates = int(indices.size)
        info.n_augmentations += int(n_aug)
        total = _primal_cost(a, b, mateA, mateB, dA, dB)
        row_viol, bi, bj = _certify(a, b, piS, piT, indptr, indices, KQ0)
        lower = _dual_bound(n, m, rows, cols, cost, dA, dB, piS, piT, row_viol)
        gap = max(total - lower, 0.0)
        if gap <= rtol * total:
            info.value = math.sqrt(total)
            info.gap_bound = float(gap)
            info.lower_bound = math.sqrt(max(total - gap, 0.0))
            return info.value, info
        bad_rows = np.unique(bi)
        n_bad = bad_rows.size
        info.notes.append(f"round {rnd} (k={k}): gap {gap:.3g}, {n_bad} rows violate")
        if n_bad > 0.02 * n and n + m <= pot_max:
            # the matching is not local (unrelated diagrams): POT is faster here
            info.notes.append("non-local matching: falling back to POT")
            break
        if n_bad > 0.02 * n and 2 * k <= k_max:
            k *= 2
            r2, c2 = _candidates(a, b, k)
            rows = np.concatenate([rows, r2])
            cols = np.concatenate([cols, c2])
        elif bi.size == 0:
            break
        else:
            # violating rows: widen their own neighbourhood (4k) as well
            kk = min(4 * k, m)
            _, nb = _kdtree(b).query(a[bad_rows], k=kk)
            nb = np.asarray(nb).reshape(bad_rows.size, kk)
            rows = np.concatenate([rows, np.repeat(bad_rows, kk)])
            cols = np.concatenate([cols, nb.ravel()])
        rows = np.concatenate([rows, bi])
        cols = np.concatenate([cols, bj])
    info.method = "failed"
    return None, info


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
        'sparse': k-NN candidate graph + exact min-cost flow + dual certificate; falls
        back to POT when the certificate cannot be established.  'auto': 'pot' when
        ``len(a) + len(b) <= small``, else 'sparse'.
    k : int
        Nearest neighbours per point (both directions) in the candidate graph.
    rtol : float
        Accept the sparse solution when the proven optimality gap on W2^2 is at most
        ``rtol * W2^2``; the returned value is then within a relative ``rtol / 2``
        (above) of the exact W2.  The default 1e-11 is exact for all practical purposes;
        larger values are an approximate mode with that error bound.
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
