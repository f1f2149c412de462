"""Diagrams as the W2 solvers take them: validated, canonically ordered, with their diagonal
costs; the dense reference solver (POT through GUDHI) and its matching for drawing."""

from __future__ import annotations

import numpy as np


def as_diagram(a) -> np.ndarray:
    """A (k, 2) float array of finite (birth, death) rows; empty input gives (0, 2)."""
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


def order_pair(a, b):
    """Canonical (sorted) diagrams in a canonical order -> symmetry holds bit for bit."""
    a = _canonical(as_diagram(a))
    b = _canonical(as_diagram(b))
    ka = (a.shape[0], a.tobytes())
    kb = (b.shape[0], b.tobytes())
    if kb < ka:
        a, b = b, a
    return a, b


def diagonal_cost(a: np.ndarray) -> np.ndarray:
    """Squared Euclidean distance of each point to its orthogonal diagonal projection."""
    return 0.5 * (a[:, 0] - a[:, 1]) ** 2


def w2_pot(a: np.ndarray, b: np.ndarray) -> float:
    """W2 by POT's dense network simplex (through GUDHI): the reference."""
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

    a, b = as_diagram(a), as_diagram(b)
    value, matching = wasserstein_distance(
        np.ascontiguousarray(a[:, ::-1]), np.ascontiguousarray(b[:, ::-1]), matching=True,
        order=2.0, internal_p=2.0)
    return float(value), [(int(i), int(j)) for i, j in np.asarray(matching).reshape(-1, 2)]
