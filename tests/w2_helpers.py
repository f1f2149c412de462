"""Reference W2 (POT through GUDHI) and random diagrams, shared by the topology tests."""

from __future__ import annotations

import numpy as np


def pot_w2(a, b) -> float:
    """W2 by POT's dense network simplex (the reference), rows (birth, death)."""
    from gudhi.wasserstein import wasserstein_distance

    a = np.asarray(a, float).reshape(-1, 2)
    b = np.asarray(b, float).reshape(-1, 2)
    return float(wasserstein_distance(a[:, ::-1], b[:, ::-1], order=2, internal_p=2))


def random_diagram(rng, k, scale=1.0) -> np.ndarray:
    """k points, birth exponential, death below it; a fifth essential-like (death 0)."""
    b = rng.exponential(scale, k)
    d = b * rng.random(k)
    d[rng.random(k) < 0.2] = 0.0
    return np.column_stack([b, d])
