"""Pressure-window averages against mu: Figs 10-12 and 14-18.

Raw means in green dots, C/C1-scaled means in blue diamonds, mu = 0 in red at a nominal
position left of the smallest mu > 0 on the log mu axis (marked by a break "//" and a "0"
tick)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib import transforms

from . import data as D
from . import style as S

ZERO_DECADES = 1.0  # mu = 0 is drawn this many decades left of the smallest mu > 0


def read_window(window: Sequence[str] | str) -> pd.DataFrame:
    frames = [D.read_csv(p) for p in D.as_list(window)]
    frames = [f for f in frames if len(f)]
    if not frames:
        return pd.DataFrame(columns=["mu", "quantity", "mean", "std", "n", "scaled_mean",
                                     "scaled_std"])
    df = pd.concat(frames, ignore_index=True)
    df["mu"] = pd.to_numeric(df["mu"], errors="coerce")
    return df


def _positions(mus: np.ndarray, all_mus: np.ndarray) -> tuple[np.ndarray, float | None]:
    pos = np.asarray(all_mus, float)
    pos = pos[pos > 0]
    mmin = float(pos.min()) if pos.size else 1e-4
    x0 = mmin / 10**ZERO_DECADES
    x = np.where(mus > 0, mus, x0)
    return x, (x0 if np.any(np.asarray(all_mus) == 0) else None)


def _decade(t: float) -> str:
    k = int(round(np.log10(t)))
    return "1" if k == 0 else rf"$10^{{{k}}}$"


def _zero_axis(ax, x0: float | None, all_mus: np.ndarray) -> None:
    """Log x axis; if mu = 0 is drawn, a '0' tick at x0 and a break mark on the x axis."""
    ax.set_xscale("log")
    pos = np.asarray(all_mus, float)
    pos = pos[pos > 0]
    if x0 is None:
        if pos.size:
            ax.set_xlim(pos.min() / 2.5, pos.max() * 2.5)
        return
    hi = pos.max() * 2.5 if pos.size else x0 * 100
    ax.set_xlim(x0 / 2.5, hi)
    ticks = [x0] + [10.0**k for k in range(-8, 3) if x0 * 1.5 < 10.0**k <= hi]
    ax.set_xticks(ticks)
    ax.set_xticklabels(["0"] + [_decade(t) for t in ticks[1:]])
    ax.minorticks_off()
    xb = x0 * 10 ** (ZERO_DECADES / 2.0)
    tr = transforms.blended_transform_factory(ax.transData, ax.transAxes)
    ax.text(xb, 0.0, "//", transform=tr, ha="center", va="center", fontsize=10,
            bbox={"fc": "white", "ec": "none", "pad": 0.5}, clip_on=False, zorder=5)
    ax.axvline(xb, color="0.85", lw=0.6, zorder=0)


def _panel(ax, df: pd.DataFrame, quantity: str, *, scaled: bool, sigma: bool,
           all_mus: np.ndarray) -> bool:
    """Draw one quantity; returns False (and leaves a note) if no rows exist."""
    q = df[df["quantity"] == quantity].sort_values("mu") if len(df) else df
    ax.set_ylabel(S.quantity_symbol(quantity))
    ax.set_xlabel(S.SYM["mu"])
    if len(q) == 0:
        _zero_axis(ax, _positions(np.array([]), all_mus)[1], all_mus)
        S.note(ax, f"no data for {S.quantity_symbol(quantity)}")
        return False
    mu = q["mu"].to_numpy(float)
    x, x0 = _positions(mu, all_mus)
    nz = mu > 0
    series = [("mean", "std", S.RAW_COLOUR, "o", "raw")]
    if scaled and "scaled_mean" in q:
        series.append(("scaled_mean", "scaled_std", S.SCALED_COLOUR, "D",
                       r"scaled, $C/C_1$"))
    for mcol, scol, colour, marker, lab in series:
        m = D.col(q, mcol)
        s = D.col(q, scol) if scol in q else np.full_like(m, np.nan)
        # several realisations: bars = seed-to-seed standard deviation of the window means
        spread = D.col(q, f"{mcol[:-4]}sd_seeds") if f"{mcol[:-4]}sd_seeds" in q else None
        if spread is not None and np.isfinite(spread).any():
            s = spread if not sigma else s
            if sigma:
                ax.errorbar(x, m, yerr=np.where(np.isfinite(spread), spread, 0.0), ls="none",
                            color=colour, capsize=2.5, lw=0.8)
        if sigma:
            ax.plot(x[nz], m[nz], color=colour, marker=marker, ms=5, lw=1.0, label=lab)
            ax.plot(x[nz], s[nz], color=colour, marker=">", ms=5, ls="none", mfc="none",
                    label=rf"$\sigma$ ({lab})")
            ax.plot(x[~nz], m[~nz], color=S.MU0_COLOUR, marker=marker, ms=5, ls="none")
            ax.plot(x[~nz], s[~nz], color=S.MU0_COLOUR, marker=">", ms=5, ls="none",
                    mfc="none")
        else:
            err = np.where(np.isfinite(s), s, 0.0)
            ax.errorbar(x[nz], m[nz], yerr=err[nz], color=colour, marker=marker, ms=5, lw=0.8,
                        capsize=2.5, label=lab)
            if (~nz).any():
                ax.errorbar(x[~nz], m[~nz], yerr=err[~nz], color=S.MU0_COLOUR, marker=marker,
                            ms=5, ls="none", capsize=2.5)
    _zero_axis(ax, x0, all_mus)
    k = int(pd.to_numeric(q["n_realisations"], errors="coerce").max()) \
        if "n_realisations" in q and q["n_realisations"].notna().any() else 1
    if k > 1:
        S.soft_note(ax, f"bars: sd over {k} realisations")
    missing_zero = np.any(all_mus == 0) and not np.any(mu == 0)
    if missing_zero and (quantity.endswith("_t") or quantity == "F_t/mu"):
        S.soft_note(ax, r"$\mu = 0$: no tangential network" if quantity != "F_t/mu"
                    else r"$\mu = 0$: $F_t/\mu$ undefined")
    return True


def averages_figure(window, outputs: Sequence[str], quantities: Sequence[str], *,
                    scaled: bool = True, sigma: bool = False, ncols: int | None = None,
                    logy: Sequence[str] = ()) -> None:
    """Panels of window averages against mu, one per quantity."""
    df = read_window(window)
    all_mus = np.unique(df["mu"].dropna().to_numpy(float)) if len(df) else np.array([])
    n = len(quantities)
    ncols = ncols or min(n, 2)
    nrows = int(np.ceil(n / ncols))
    fig, axes = S.subplots(nrows, ncols)
    flat = axes.ravel()
    for ax, qn in zip(flat, quantities, strict=False):
        drew = _panel(ax, df, qn, scaled=scaled, sigma=sigma, all_mus=all_mus)
        if drew and qn in logy:
            S.safe_log(ax)
    for ax in flat[n:]:
        ax.set_axis_off()
    S.legend(flat[0], loc="best", fontsize=8)
    S.panel_letters(flat[:n])
    S.save(fig, outputs)


def fig10(window, outputs, config: Mapping | None = None):
    """(a) F_n and (b) F_t/mu against mu: raw (green), x C/C1 (blue), mu = 0 red."""
    averages_figure(window, outputs, ["F_n", "F_t/mu"], logy=["F_t/mu"])


def fig11(window, outputs, config: Mapping | None = None):
    """(a) W2 beta0_n, (b) W2 beta1_n averages; sigma as open right-pointing symbols."""
    averages_figure(window, outputs, ["W2b0_n", "W2b1_n"], sigma=True)


def fig12(window, outputs, config: Mapping | None = None):
    """(a) W2 beta0_t, (b) W2 beta1_t averages; sigma as open right-pointing symbols."""
    averages_figure(window, outputs, ["W2b0_t", "W2b1_t"], sigma=True)


def fig14(window, outputs, config: Mapping | None = None):
    """(a) TP0_n, (b) TP1_n window averages (per particle)."""
    averages_figure(window, outputs, ["TP0_n", "TP1_n"])


def fig15(window, outputs, config: Mapping | None = None):
    """(a) TP0_t, (b) TP1_t window averages (per particle)."""
    averages_figure(window, outputs, ["TP0_t", "TP1_t"])


def fig16(window, outputs, config: Mapping | None = None):
    """(a) N_G0_n, (b) N_G1_n, (c) N_G0_t, (d) N_G1_t (per particle, not scaled)."""
    averages_figure(window, outputs, ["NG0_n", "NG1_n", "NG0_t", "NG1_t"], scaled=False)


def fig17(window, outputs, config: Mapping | None = None):
    """(a) L0_n, (b) L1_n mean lifespans."""
    averages_figure(window, outputs, ["L0_n", "L1_n"])


def fig18(window, outputs, config: Mapping | None = None):
    """(a) L0_t, (b) L1_t mean lifespans."""
    averages_figure(window, outputs, ["L0_t", "L1_t"])
