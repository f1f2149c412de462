"""Periodic-box geometry shared by the neighbour lists and the contact tables."""

from __future__ import annotations

import math

import numba as nb


@nb.njit(inline="always")
def separation(x, i, j, box, inv_box):
    """Minimal-image separation x_i - x_j in a cubic periodic box of side `box`."""
    dx = x[i, 0] - x[j, 0]
    dy = x[i, 1] - x[j, 1]
    dz = x[i, 2] - x[j, 2]
    dx -= box * math.floor(dx * inv_box + 0.5)
    dy -= box * math.floor(dy * inv_box + 0.5)
    dz -= box * math.floor(dz * inv_box + 0.5)
    return dx, dy, dz
