"""The jamming volume fraction phi_j of a loading branch.

The paper does not say how phi_j is determined. Two estimators are offered:
- `jamming_fraction` (default in Table 1): fit p = A (phi - phi_j)^alpha to the contact pressure
  of the last contiguous stretch of the loading branch with p >= p_low up to p_z, and take phi_j
  from the fit. Using only p >= p_low keeps out the rate-dependent (collisional, fragile) pressure
  just below jamming that a finite loading rate produces; Table 1 reports its spread over p_low.
- `threshold_crossing`: the last upward crossing of p through a small threshold.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import curve_fit


def _upto(phi, p, p_stop):
    phi = np.asarray(phi, dtype=float)
    p = np.asarray(p, dtype=float)
    if p_stop is not None:
        reach = np.nonzero(p >= p_stop)[0]
        if reach.size:
            phi, p = phi[: reach[0] + 1], p[: reach[0] + 1]
    return phi, p


def threshold_crossing(phi, p_contact, p_threshold: float = 1e-4, p_stop: float | None = None):
    """phi where p rises through `p_threshold` for the last time before `p_stop`, linearly
    interpolated; NaN if it never does."""
    phi, p = _upto(phi, p_contact, p_stop)
    below = p < p_threshold
    ups = np.nonzero(below[:-1] & ~below[1:])[0]
    if ups.size == 0:
        return float("nan")
    k = ups[-1]
    p0, p1 = p[k], p[k + 1]
    w = (p_threshold - p0) / (p1 - p0) if p1 != p0 else 0.0
    return float(phi[k] + w * (phi[k + 1] - phi[k]))


def jamming_fraction(phi, p_contact, p_low: float = 1e-3, p_stop: float | None = None):
    """phi_j from a power-law fit p = A (phi - phi_j)^alpha over p_low <= p <= p_stop.
    Returns NaN when fewer than 5 points are available or the fit fails."""
    phi, p = _upto(phi, p_contact, p_stop)
    low = np.nonzero(p < p_low)[0]
    start = low[-1] + 1 if low.size else 0
    phi, p = phi[start:], p[start:]
    if phi.size < 5:
        return float("nan")

    def model(x, a, phi_j, alpha):
        return a * np.clip(x - phi_j, 1e-12, None) ** alpha

    slope = (p[-1] - p[0]) / max(phi[-1] - phi[0], 1e-12)
    guess = [max(slope, 1e-6), phi[0] - p[0] / max(slope, 1e-12), 1.0]
    try:
        popt, _ = curve_fit(model, phi, p, p0=guess, maxfev=20000,
                            bounds=([0.0, 0.0, 0.5], [np.inf, phi[0], 3.0]))
    except (RuntimeError, ValueError):
        return float("nan")
    return float(popt[1])
