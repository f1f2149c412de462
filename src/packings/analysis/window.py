"""Pressure-window averages per mu (paper Sec. 5, Figs 10-18)."""

from __future__ import annotations

import numpy as np
import pandas as pd

C1 = 6.0  # the paper's reference coordination number


def window_averages(frames: pd.DataFrame, measures: pd.DataFrame, distances: pd.DataFrame,
                    mu: float, c_z: float, n_particles: int) -> pd.DataFrame:
    """Tidy rows (mu, quantity, mean, std, scaled_mean, scaled_std) for one zoom run.

    `frames`: per-frame table with fn_mean, ft_mean; `measures`/`distances`: topology tables
    computed on the normalised networks (f/<f_n>, |f_t|/(mu <f_n>)), so they are already
    "normalised by F_n"; the second normalisation divides by C/C1 (force per particle).
    """
    scale = c_z / C1
    rows = []

    def add(name, values, per_particle_scale=True):
        v = np.asarray(values, dtype=float)
        v = v[np.isfinite(v)]
        if v.size == 0:
            return
        m, s = float(v.mean()), float(v.std())
        sc = scale if per_particle_scale else 1.0
        rows.append({"mu": mu, "quantity": name, "mean": m, "std": s, "n": int(v.size),
                     "scaled_mean": m / sc, "scaled_std": s / sc})

    # forces: F_n and F_t/mu; scaled versions multiply by C/C1 (force per particle)
    fn = frames["fn_mean"].to_numpy(float)
    rows.append({"mu": mu, "quantity": "F_n", "mean": fn.mean(), "std": fn.std(),
                 "n": fn.size, "scaled_mean": fn.mean() * scale, "scaled_std": fn.std() * scale})
    if mu > 0:
        ft = frames["ft_mean"].to_numpy(float) / mu
        rows.append({"mu": mu, "quantity": "F_t/mu", "mean": ft.mean(), "std": ft.std(),
                     "n": ft.size, "scaled_mean": ft.mean() * scale,
                     "scaled_std": ft.std() * scale})
    for (net, dim), g in distances.groupby(["network", "dim"]):
        tag = f"{'n' if net == 'normal' else 't'}"
        add(f"W2b{int(dim)}_{tag}", g["w2"])
    for (net, dim), g in measures.groupby(["network", "dim"]):
        tag = f"{'n' if net == 'normal' else 't'}"
        add(f"TP{int(dim)}_{tag}", g["total_persistence"] / n_particles)
        add(f"NG{int(dim)}_{tag}", g["n_generators"] / n_particles, per_particle_scale=False)
        add(f"L{int(dim)}_{tag}", g["mean_lifespan"])
    return pd.DataFrame(rows)
