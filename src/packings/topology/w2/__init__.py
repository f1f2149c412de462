"""W_2 (order 2, Euclidean ground metric) between persistence diagrams with rows
``(birth, death)``, ``birth >= death``: exact, with a dual optimality certificate.

A point may be matched to its orthogonal projection onto the diagonal at cost
``((b - d) / sqrt 2)^2``; never-dying classes are ordinary finite points ``(B, 0)`` (paper
convention). The modules, in the order a reader meets them:

* `strategy`: which solver for which pair, and why (`solve`, top to bottom);
* `tuning`: the tuning constants in one frozen record (`Tuning`), and `W2Info`;
* `points`: diagrams as the solvers take them; POT (the dense reference) and its matching;
* `candidates`: the sparse candidate graph and its growth;
* `certificate`: the proof of optimality over the complete graph;
* `ssp`, `auction`: the two sparse exact solvers (local and non-local matchings);
* `_ssp`, `_auction`, `_graph`, `_kdtree`: their compiled kernels.

Design and measurements: docs/topology.md.
"""

from __future__ import annotations

from dataclasses import replace

from .points import optimal_matching, order_pair
from .strategy import solve
from .tuning import TUNING, Tuning, W2Info

__all__ = ["wasserstein", "optimal_matching", "W2Info", "Tuning", "TUNING"]


def wasserstein(a, b, *, method: str = "auto", k: int | None = None, rtol: float | None = None,
                small: int | None = None, return_info: bool = False,
                tuning: Tuning | None = None):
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
        certificate from closing.  'auto': 'pot' when ``len(a) + len(b) <= small``, else
        'sparse'.
    k : int
        Nearest neighbours per point (both directions) in the candidate graph (default 32,
        and 16 in pairs of fewer than ``Tuning.race_nodes`` points, whose first SSP attempt
        takes the nearest ``Tuning.k_ssp`` = 8 of them; given, k is used throughout).
    rtol : float
        Accept the sparse solution when the proven optimality gap on W2^2 is at most
        ``rtol * W2^2``; the returned value is then within a relative ``rtol / 2``
        (above) of the exact W2 (or within the round-off of the dual sum, 8 ulp of its
        largest term per point, if that is larger).  The default 1e-11 is exact for all
        practical purposes; larger values are an approximate mode with that error bound.
    small : int
        Pairs of at most this many points in all go to POT (default 0: none; the sparse
        solvers are as fast on the small pairs, and a process that never calls POT does not
        pay its import, ~0.7 s).
    return_info : bool
        Also return a :class:`W2Info`.
    tuning : Tuning
        All tuning constants at once (`k`, `rtol`, `small` override theirs).
    """
    t = tuning or TUNING
    overrides = {key: v for key, v in (("k", k), ("k_small", k), ("k_ssp", k),
                                        ("rtol", rtol), ("small", small)) if v is not None}
    if overrides:
        t = replace(t, **overrides)
    val, info = solve(*order_pair(a, b), method, t)
    return (val, info) if return_info else val
