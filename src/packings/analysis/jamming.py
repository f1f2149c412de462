"""The jamming volume fraction phi_j of a loading branch."""

from __future__ import annotations

import numpy as np


def jamming_fraction(phi, p_contact, p_threshold: float = 1e-4, p_stop: float | None = None):
    """phi_j: the volume fraction where the contact pressure rises through `p_threshold` for
    the last time before reaching `p_stop` (default: the end of the data), interpolated
    linearly in phi. Taking the last upward crossing ignores collisional pressure spikes below
    jamming. Returns NaN if p never crosses the threshold."""
    phi = np.asarray(phi, dtype=float)
    p = np.asarray(p_contact, dtype=float)
    if p_stop is not None:
        reach = np.nonzero(p >= p_stop)[0]
        if reach.size:
            phi, p = phi[: reach[0] + 1], p[: reach[0] + 1]
    below = p < p_threshold
    ups = np.nonzero(below[:-1] & ~below[1:])[0]
    if ups.size == 0:
        return float("nan")
    k = ups[-1]
    p0, p1 = p[k], p[k + 1]
    w = (p_threshold - p0) / (p1 - p0) if p1 != p0 else 0.0
    return float(phi[k] + w * (phi[k + 1] - phi[k]))
