"""Exact W2 by successive shortest paths (``_ssp.py``) on the candidate graph, certified over
the complete graph, with column generation: the solver of local matchings (consecutive
frames, where nearly every point keeps its nearest partner)."""

from __future__ import annotations

import math

import numpy as np

from .candidates import build_tree, csr, csr_add
from .certificate import certify, dual_bound, primal_cost
from .points import diagonal_cost
from .tuning import Tuning, W2Info


def work_budget(n: int, m: int, t: Tuning) -> int:
    """SSP's work budget (touched nodes) of a local matching of n + m points.

    The work per node of local matchings grows slowly with n: ~33 touched nodes at 10^4
    nodes, ~68 at 4 x 10^4, hence the sqrt growth of the budget; below 10^4 nodes the
    auction costs little more than SSP even for a local matching (5000 consecutive points:
    0.18 s both), so the budget shrinks in proportion and SSP keeps only clear cases."""
    size = (n + m) / 1e4
    return int(t.ssp_budget * (n + m) * (math.sqrt(size) if size > 1 else size))


def _free_violated_rows(n, m, rows, cols, cost, state):
    """New arcs may have negative reduced cost: free their rows (unmatch) and raise the row
    potential; this restores the reduced-cost conditions exactly.  Old arcs are >= 0 up to
    round-off (Dijkstra clips those), hence the tolerance."""
    mateA, mateB, _, piS, piT, _ = state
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


def solve_ssp(a, b, rows, cols, info: W2Info, t: Tuning, budget: bool, tree=None,
              stop=None) -> tuple[float | None, bool]:
    """Exact W2 by SSP on the candidate graph (rows, cols), with the certificate and column
    generation (warm rounds: rows with a new arc of negative reduced cost are freed, SSP
    re-routes them).  With ``budget`` the first round runs under the work budget of a local
    matching (`work_budget`).  ``stop``: a one-element flag another thread sets to stop it.
    Returns (value or None, whether the budget ran out)."""
    from ._ssp import solve_sparse_transport

    n, m = a.shape[0], b.shape[0]
    tree = build_tree(b) if tree is None else tree
    dA, dB = diagonal_cost(a), diagonal_cost(b)
    state = (np.full(n, -1, np.int64), np.full(m, -1, np.int64), np.zeros(m),
             np.zeros(n + 1), np.zeros(m + 1), np.zeros(1, np.int64))
    mateA, mateB, costB, piS, piT, _ = state
    limit = work_budget(n, m, t) if budget else -1
    indptr, indices, cost, rows = csr(n, m, rows, cols, a, b)
    for rnd in range(1, t.max_rounds + 1):
        cols = indices
        if rnd > 1:
            _free_violated_rows(n, m, rows, cols, cost, state)
        n_aug, f, _ = solve_sparse_transport(n, m, indptr, indices, cost, dA, dB, state,
                                             rnd > 1, limit if rnd == 1 else -1, stop)
        state[5][0] = f
        if n_aug < 0:
            info.notes.append("ssp: work budget of a local matching exceeded")
            return None, True
        info.rounds += 1
        info.n_candidates = int(indices.size)
        info.n_augmentations += int(n_aug)
        total = primal_cost(a, b, mateA, mateB, dA, dB)
        row_viol, bi, bj = certify(a, b, piS, piT, tree, per_row=t.per_row)
        lower = dual_bound(n, m, indptr, cols, cost, dA, dB, piS, piT, row_viol)
        gap = max(total - lower, 0.0)
        if gap <= t.rtol * total:
            info.value = math.sqrt(total)
            info.gap_bound = float(gap)
            info.lower_bound = math.sqrt(max(total - gap, 0.0))
            return info.value, False
        info.notes.append(f"ssp round {rnd}: gap {gap:.3g}, {np.unique(bi).size} rows violate")
        if bi.size == 0:
            break
        indptr, indices, cost, rows = csr_add(indptr, indices, cost, bi, bj, a, b)
    return None, False
