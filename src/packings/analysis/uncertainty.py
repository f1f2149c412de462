"""The uncertainty of a mean, for the claims' 2-sigma decisions.

A pressure window's frames are correlated (consecutive frames share most contacts), so the
standard deviation of the frames over sqrt(n) understates how well the window's mean is known,
and independent realisations differ by more than the frames of one do. Two estimates:

- :func:`batch_means`: one realisation. The series is cut into `blocks` consecutive blocks;
  the standard error is the spread of the block means over sqrt(blocks), with blocks - 1
  degrees of freedom. It is not detrended: a trend with p inside the window widens the error
  rather than being taken for signal. Block means of blocks much longer than the
  correlation time are nearly independent (tested on AR(1) series: the 95 % interval covers
  the truth in 90-98 % of trials for n = 200 frames and lag-1 correlation up to 0.8).
- :func:`seed_error`: k >= 3 realisations: the seed-to-seed standard deviation over sqrt(k),
  with k - 1 degrees of freedom.

:func:`decision_sigma` turns (standard error, degrees of freedom) into the sigma whose +-2 sigma
is the two-sided 95 % Student interval, so that every criterion's "2 sigma" keeps its meaning
with few blocks or few realisations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

BLOCKS = 8
MIN_SEEDS = 3


@dataclass(frozen=True)
class MeanError:
    """A mean, its standard error and the degrees of freedom of that error."""

    mean: float
    se: float
    dof: int

    @property
    def sigma(self) -> float:
        return decision_sigma(self.se, self.dof)


def decision_sigma(se: float, dof: float) -> float:
    """The sigma whose +-2 sigma is the 95 % two-sided Student-t interval of `dof` degrees of
    freedom (NaN where the error or the degrees of freedom are missing)."""
    if not (math.isfinite(se) and math.isfinite(dof)) or dof < 1:
        return math.nan
    return float(se * stats.t.ppf(0.975, dof) / 2.0)


def batch_means(values, blocks: int = BLOCKS) -> MeanError:
    """Mean of a correlated series and its batch-means standard error (module docstring);
    NaN error with fewer than 2 values per block."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return MeanError(math.nan, math.nan, 0)
    mean = float(v.mean())
    if v.size < 2 * blocks:
        return MeanError(mean, math.nan, 0)
    means = np.array([b.mean() for b in np.array_split(v, blocks)])
    return MeanError(mean, float(means.std(ddof=1) / math.sqrt(blocks)), blocks - 1)


def seed_error(means) -> MeanError:
    """Mean over realisations of their window means and the seed-to-seed standard error; NaN
    error with fewer than :data:`MIN_SEEDS` realisations."""
    v = np.asarray(means, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return MeanError(math.nan, math.nan, 0)
    if v.size < MIN_SEEDS:
        return MeanError(float(v.mean()), math.nan, 0)
    return MeanError(float(v.mean()), float(v.std(ddof=1) / math.sqrt(v.size)), v.size - 1)
