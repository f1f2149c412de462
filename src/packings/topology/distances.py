"""Distances between persistence diagrams with rows ``(birth, death)``, ``birth >= death``.

* ``wasserstein(a, b)``: W_2 with the Euclidean ground metric, exact with a dual
  certificate: the subpackage `packings.topology.w2` (its `strategy` says which solver
  runs for which pair).
* ``bottleneck(a, b)``: the exact bottleneck distance (L-infinity ground metric, distance
  of a point to the diagonal ``(b - d) / 2``) by a threshold search over the pairs within
  reach (`packings.topology.bottleneck_search`); equal to GUDHI's to the bit.

Never-dying classes are stored as ordinary finite points ``(B, 0)`` (paper convention) and
are treated as ordinary points here.
"""

from __future__ import annotations

import numpy as np

from .bottleneck_search import bottleneck_exact, to_diagonal
from .w2 import W2Info, optimal_matching, wasserstein
from .w2.points import order_pair

__all__ = ["wasserstein", "bottleneck", "optimal_matching", "W2Info"]


def bottleneck(a, b, e: float | None = None) -> float:
    """Bottleneck distance (L-infinity ground metric); None (or 0) is exact, ``e`` > 0 asks GUDHI
    for its (1 + e)-approximation."""
    a, b = order_pair(a, b)
    n, m = a.shape[0], b.shape[0]
    if n == 0 and m == 0:
        return 0.0
    if n == 0 or m == 0:
        x = b if n == 0 else a
        return float(np.max(to_diagonal(x)))
    if n == m and np.array_equal(a, b):
        return 0.0
    if not e:  # None or 0: exact
        return bottleneck_exact(a, b)
    import gudhi

    return float(
        gudhi.bottleneck_distance(
            np.ascontiguousarray(a[:, ::-1]), np.ascontiguousarray(b[:, ::-1]), e
        )
    )
