"""Independent realisations (seeds) of one preset combined: the mean over realisations and the
seed-to-seed standard deviation of every per-run number, and event counts per realisation and
summed over them.

The spread between realisations is the uncertainty a reader of one realisation cannot see:
frames of one window are correlated, and two packings of the same N differ by more than the
frames of one do.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

SD_SUFFIX = "_sd"
COUNT_COLUMNS = ["seed", "mu", "rate", "n_events", "n_undershoots", "transient_rows",
                 "transient_end_strain", "transient_fraction", "quiet_fraction",
                 "baseline_ek_ep", "baseline_ek_ea", "n_realisations", "events_mean",
                 "events_sd", "undershoots_mean", "undershoots_sd"]


def _sd(values: pd.Series) -> float:
    v = pd.to_numeric(values, errors="coerce").to_numpy(float)
    v = v[np.isfinite(v)]
    return float(v.std(ddof=1)) if v.size >= 2 else np.nan


def _mean(values: pd.Series) -> float:
    v = pd.to_numeric(values, errors="coerce").to_numpy(float)
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else np.nan


def table1_ensemble(per_seed: Mapping[int, pd.DataFrame]) -> pd.DataFrame:
    """Table 1 over realisations: per mu, the mean of every numeric column of the per-seed
    tables, `<column>_sd` (seed-to-seed standard deviation, ddof = 1; NaN for one
    realisation) and `n_realisations`."""
    tables = [df.assign(seed=int(s)) for s, df in per_seed.items() if len(df)]
    if not tables:
        return pd.DataFrame(columns=["mu", "n_realisations"])
    df = pd.concat(tables, ignore_index=True)
    numeric = [c for c in df.columns if c not in ("mu", "seed")
               and pd.api.types.is_numeric_dtype(df[c])]
    rows = []
    for mu, g in df.groupby("mu", sort=True):
        row = {"mu": float(mu), "n_realisations": int(g["seed"].nunique())}
        for c in numeric:
            row[c] = _mean(g[c])
        for c in numeric:
            if not c.startswith("ref_"):
                row[c + SD_SUFFIX] = _sd(g[c])
        rows.append(row)
    return pd.DataFrame(rows)


def _pooled_se(g: pd.DataFrame, column: str) -> float:
    """Standard error of the mean over realisations from each realisation's own error."""
    if column not in g:
        return np.nan
    v = pd.to_numeric(g[column], errors="coerce").to_numpy(float)
    return float(np.sqrt(np.sum(v ** 2)) / v.size) if v.size and np.isfinite(v).all() \
        else np.nan


WINDOW_COLUMNS = ["mu", "quantity", "mean", "std", "n", "scaled_mean", "scaled_std", "se",
                  "scaled_se", "se_dof", "sd_seeds", "scaled_sd_seeds", "n_realisations"]


def window_ensemble(per_seed: Mapping[int, pd.DataFrame]) -> pd.DataFrame:
    """Window averages over realisations, one row per (mu, quantity): `mean`, `scaled_mean`:
    mean over realisations of each window's mean; `std`, `scaled_std`: mean over realisations
    of the frame-to-frame standard deviation inside a window (the paper's sigma); `se`,
    `scaled_se`, `se_dof`: standard error of that mean from each window's batch means (pooled
    over realisations); `sd_seeds`, `scaled_sd_seeds`: seed-to-seed standard deviation of the
    window means (NaN for one realisation); `n`: frames in all; `n_realisations`."""
    tables = [df.assign(seed=int(s)) for s, df in per_seed.items() if len(df)]
    if not tables:
        return pd.DataFrame(columns=WINDOW_COLUMNS)
    df = pd.concat(tables, ignore_index=True)
    rows = []
    for (mu, quantity), g in df.groupby(["mu", "quantity"], sort=False):
        dof = pd.to_numeric(g["se_dof"], errors="coerce").sum() if "se_dof" in g else 0
        rows.append({"mu": float(mu), "quantity": quantity, "mean": _mean(g["mean"]),
                     "std": _mean(g["std"]), "n": int(pd.to_numeric(g["n"]).sum()),
                     "scaled_mean": _mean(g["scaled_mean"]),
                     "scaled_std": _mean(g["scaled_std"]), "se": _pooled_se(g, "se"),
                     "scaled_se": _pooled_se(g, "scaled_se"), "se_dof": int(dof),
                     "sd_seeds": _sd(g["mean"]), "scaled_sd_seeds": _sd(g["scaled_mean"]),
                     "n_realisations": int(g["seed"].nunique())})
    out = pd.DataFrame(rows, columns=WINDOW_COLUMNS)
    return out.sort_values(["mu", "quantity"], kind="stable").reset_index(drop=True)


def event_counts(summaries: Mapping[tuple[int, float, float], pd.DataFrame],
                 window_rows: Mapping[tuple[int, float, float], int] | None = None
                 ) -> pd.DataFrame:
    """Events and undershoots of every zoom window of every realisation, from the per-run
    event summaries keyed (seed, mu, rate); `window_rows`: series rows of each window (for the
    transient's share of it). Then one row per (mu, rate) with seed 'all': counts summed over
    the realisations, their mean and seed-to-seed sd per realisation."""
    rows = []
    for (seed, mu, rate), summ in sorted(summaries.items()):
        if summ is None or not len(summ):
            continue
        r = summ.iloc[0]
        total = (window_rows or {}).get((seed, mu, rate))
        rows.append({"seed": str(int(seed)), "mu": float(mu), "rate": float(rate),
                     "n_events": int(r["n_events"]), "n_undershoots": int(r["n_undershoots"]),
                     "transient_rows": int(r["transient_rows"]),
                     "transient_end_strain": float(r["transient_end_strain"]),
                     "transient_fraction": float(r["transient_rows"]) / total
                     if total else np.nan,
                     "quiet_fraction": float(r["quiet_fraction"]),
                     "baseline_ek_ep": float(r["baseline_ek_ep"]),
                     "baseline_ek_ea": float(r["baseline_ek_ea"]), "n_realisations": 1})
    per = pd.DataFrame(rows, columns=COUNT_COLUMNS)
    totals = []
    for (mu, rate), g in per.groupby(["mu", "rate"], sort=True):
        totals.append({"seed": "all", "mu": mu, "rate": rate,
                       "n_events": int(g["n_events"].sum()),
                       "n_undershoots": int(g["n_undershoots"].sum()),
                       "transient_rows": int(g["transient_rows"].sum()),
                       "transient_end_strain": _mean(g["transient_end_strain"]),
                       "transient_fraction": _mean(g["transient_fraction"]),
                       "quiet_fraction": _mean(g["quiet_fraction"]),
                       "baseline_ek_ep": _mean(g["baseline_ek_ep"]),
                       "baseline_ek_ea": _mean(g["baseline_ek_ea"]),
                       "n_realisations": len(g), "events_mean": _mean(g["n_events"]),
                       "events_sd": _sd(g["n_events"]),
                       "undershoots_mean": _mean(g["n_undershoots"]),
                       "undershoots_sd": _sd(g["n_undershoots"])})
    out = pd.concat([per, pd.DataFrame(totals, columns=COUNT_COLUMNS)], ignore_index=True)
    return out[COUNT_COLUMNS]
