"""Scalar measures of persistence diagrams (paper section 2.2, appendices B/C)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Measures", "measures"]


@dataclass(frozen=True)
class Measures:
    """N_G, TP = sum(B - D), mean lifespan; ``*_per_particle`` divide by N (Figs 14-18:
    N_G and TP per particle).  The mean lifespan is a per-generator average and is not
    divided by N.  Per-particle values are NaN when N is not given; the mean lifespan is
    NaN for an empty diagram (N_G = 0)."""

    n_generators: int
    total_persistence: float
    mean_lifespan: float
    n_generators_per_particle: float
    total_persistence_per_particle: float

    def as_dict(self) -> dict:
        return asdict(self)


def measures(diagram, n_particles: int | None = None) -> Measures:
    d = np.asarray(diagram, dtype=np.float64).reshape(-1, 2)
    life = d[:, 0] - d[:, 1]
    ng = int(life.size)
    tp = math.fsum(life.tolist())
    ml = tp / ng if ng else math.nan  # 0/0: no generators
    if n_particles:
        return Measures(ng, tp, ml, ng / n_particles, tp / n_particles)
    return Measures(ng, tp, ml, math.nan, math.nan)
