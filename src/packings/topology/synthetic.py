"""Synthetic packing-like force networks for tests and benchmarks (no physics)."""

from __future__ import annotations

import numpy as np

__all__ = ["random_contact_network", "perturb_network"]


def random_contact_network(n_particles: int = 4096, z: float = 7.0, seed=None):
    """Random 3D contact graph: uniform points in a periodic unit box, edges between
    pairs closer than the cutoff giving mean coordination ``z``; forces drawn from an
    exponential-like distribution with mean 1 (Gamma(1.5) rescaled).

    Returns ``(i, j, fn, ft)`` with ``ft`` a tangential magnitude below ``fn``."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    x = rng.random((n_particles, 3))
    rc = (3.0 * z / (4.0 * np.pi * n_particles)) ** (1.0 / 3.0)
    pairs = cKDTree(x, boxsize=1.0).query_pairs(rc, output_type="ndarray")
    i, j = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
    fn = rng.gamma(1.5, 1.0, size=i.size)
    fn /= fn.mean()
    ft = fn * rng.random(i.size) ** 2
    return i, j, fn, ft


def perturb_network(i, j, w, rel: float = 0.01, n_change: int = 10, seed=None):
    """'Next frame': multiply every force by ``1 + rel * N(0, 1)``, remove ``n_change``
    random contacts and add ``n_change`` new ones between random existing nodes."""
    rng = np.random.default_rng(seed)
    w2 = np.abs(w * (1.0 + rel * rng.standard_normal(w.size)))
    keep = np.ones(w.size, dtype=bool)
    if n_change:
        keep[rng.choice(w.size, size=min(n_change, w.size), replace=False)] = False
    nodes = np.unique(np.concatenate([i, j]))
    ni = rng.choice(nodes, size=n_change)
    nj = rng.choice(nodes, size=n_change)
    nw = rng.gamma(1.5, 1.0, size=n_change) / 1.5
    return (
        np.concatenate([i[keep], ni]),
        np.concatenate([j[keep], nj]),
        np.concatenate([w2[keep], nw]),
    )
