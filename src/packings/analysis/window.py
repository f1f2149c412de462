"""Pressure-window averages per mu (paper Sec. 5, Figs 10-18)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from packings.analysis.uncertainty import batch_means

C1 = 6.0  # the paper's reference coordination number


def window_averages(frames: pd.DataFrame, measures: pd.DataFrame, distances: pd.DataFrame,
                    mu: float, c_z: float, n_particles: int) -> pd.DataFrame:
    """Tidy rows (mu, quantity, mean, std, n, scaled_mean, scaled_std, se, scaled_se, se_dof)
    for one zoom run: `std` is the frame-to-frame standard deviation (the paper's error bars),
    `se` the batch-means standard error of the window mean with `se_dof` degrees of freedom
    (:func:`packings.analysis.uncertainty.batch_means`).

    `frames`: per-frame table with fn_mean, ft_mean; `measures`/`distances`: topology tables
    computed on the normalised networks (f/<f_n>, |f_t|/(mu <f_n>)), so they are already
    "normalised by F_n"; the second normalisation divides by C/C1 (force per particle).
    """
    scale = c_z / C1
    rows = []

    def add(name, values, sc=scale):
        v = np.asarray(values, dtype=float)
        v = v[np.isfinite(v)]
        if v.size == 0:
            return
        err = batch_means(v)
        m, s = err.mean, float(v.std())
        rows.append({"mu": mu, "quantity": name, "mean": m, "std": s, "n": int(v.size),
                     "scaled_mean": m / sc, "scaled_std": s / sc, "se": err.se,
                     "scaled_se": err.se / sc, "se_dof": err.dof})

    # forces: F_n and F_t/mu; scaled versions multiply by C/C1 (force per particle)
    add("F_n", frames["fn_mean"], 1.0 / scale)
    if mu > 0:
        add("F_t/mu", frames["ft_mean"].to_numpy(float) / mu, 1.0 / scale)
    for (net, dim), g in distances.groupby(["network", "dim"]):
        tag = f"{'n' if net == 'normal' else 't'}"
        add(f"W2b{int(dim)}_{tag}", g["w2"])
    for (net, dim), g in measures.groupby(["network", "dim"]):
        tag = f"{'n' if net == 'normal' else 't'}"
        add(f"TP{int(dim)}_{tag}", g["total_persistence"] / n_particles)
        add(f"NG{int(dim)}_{tag}", g["n_generators"] / n_particles, 1.0)
        add(f"L{int(dim)}_{tag}", g["mean_lifespan"])
    return pd.DataFrame(rows)
