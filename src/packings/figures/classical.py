"""Classical DEM measures: Fig. 2 (loading branch), Figs 4-7 (zoom window)."""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from . import data as D
from . import style as S

PAPER_MU_FIG7 = (1e-4, 0.1, 1.0)
MU_FIG5 = 0.1


def _series_xy(df: pd.DataFrame, x: str, y: np.ndarray | None):
    xv = D.col(df, x)
    if xv is None or y is None or len(df) == 0:
        return None, None
    return xv, y


def _zoom_lines(ax, config: Mapping | None) -> None:
    p_z = D.cfg(config, "loading", "p_z")
    dp = D.cfg(config, "zoom", "dp")
    if p_z is None:
        return
    ax.axhline(p_z, ls=":", color="0.3", lw=1.0)
    if dp is not None:
        ax.axhline(p_z + dp, ls=":", color="0.3", lw=1.0)


# --------------------------------------------------------------------------------- Fig. 2
def fig02(load_series: Sequence[str], outputs: Sequence[str], config: Mapping | None = None):
    """(a) p, (b) p (log), (c) E_k/E_p (log), (d) C against phi for all mu (loading branch);
    dotted lines at p_z and p_z + dp in (a), (b)."""
    tables = D.by_mu(load_series)
    fig, axes = S.subplots(2, 2)
    ax_p, ax_lp, ax_e, ax_c = axes.ravel()
    for mu, df in tables.items():
        kw = {"color": S.mu_colour(mu), "label": S.mu_label(mu), "lw": 1.0}
        phi = D.col(df, "phi")
        if phi is None or len(df) == 0:
            continue
        p = D.col(df, "p")
        if p is not None:
            ax_p.plot(phi, p, **kw)
            ax_lp.plot(phi, D.positive(p), **kw)
        e = D.ratio(df, "ek", "ep", direct="ek_ep")
        if e is not None:
            ax_e.plot(phi, D.positive(e), **kw)
        c = D.col(df, "c")
        if c is not None:
            ax_c.plot(phi, c, **kw)
    for ax in (ax_p, ax_lp):
        _zoom_lines(ax, config)
    S.safe_log(ax_lp)
    S.safe_log(ax_e)
    for ax, sym, what in ((ax_p, "p", "p"), (ax_lp, "p", "p"), (ax_e, "ek_ep", "E_k/E_p"),
                          (ax_c, "c", "C")):
        ax.set_xlabel(S.SYM["phi"])
        ax.set_ylabel(S.SYM[sym])
        if not any(ln.get_label().startswith("$\\mu") for ln in ax.lines):
            S.note(ax, f"no loading data for ${what}$")
    S.legend(ax_c, loc="lower right", ncol=1)
    S.panel_letters(axes)
    S.save(fig, outputs)


# --------------------------------------------------------------------------------- Fig. 4
def _event_peaks(events_tables, mu, rate):
    df = events_tables.get((mu, rate))
    if df is None or len(df) == 0 or "p_peak" not in df:
        return None
    return D.col(df, "p_peak"), D.col(df, "ratio_peak")


def fig04(zoom_series: Sequence[str], outputs: Sequence[str], config: Mapping | None = None,
          zoom_events: Sequence[str] | None = None):
    """E_k/E_p against p in the zoom window at the base zoom rate for all mu; E_a/E_p dashed;
    event peaks (if the events tables are given) as open triangles."""
    allt = D.by_mu_rate(zoom_series)
    rate = D.base_rate(allt, config)
    tables, dropped = D.windowed(D.at_rate(allt, rate), config)
    events = D.by_mu_rate(zoom_events)
    fig, axes = S.subplots(1, 1)
    ax = axes[0, 0]
    n_events = 0
    drew = False
    for mu, df in tables.items():
        colour = S.mu_colour(mu)
        p = D.col(df, "p")
        if p is None or len(df) == 0:
            continue
        e = D.ratio(df, "ek", "ep", direct="ek_ep")
        if e is not None:
            ax.plot(p, D.positive(e), color=colour, label=S.mu_label(mu), lw=1.0)
            drew = True
        a = D.ratio(df, "ea", "ep", direct="ea_ep")
        if a is not None:
            ax.plot(p, D.positive(a), color=colour, ls="--", lw=1.0, alpha=0.8)
        pk = _event_peaks(events, mu, rate)
        if pk is not None:
            n_events += len(pk[0])
            ax.plot(pk[0], D.positive(pk[1]), ls="none", marker="v", mfc="none", ms=5,
                    color=colour)
    S.safe_log(ax)
    S.p_axis(ax)
    ax.set_ylabel(rf"{S.SYM['ek_ep']}, {S.SYM['ea_ep']} (dashed)")
    handles, labels = ax.get_legend_handles_labels()
    if drew:
        handles.append(Line2D([], [], color="0.3", ls="--"))
        labels.append(S.SYM["ea_ep"])
        ax.legend(handles, labels, loc="upper right", ncol=2, fontsize=8)
        if dropped:
            S.note(ax, D.dropped_text(dropped), loc="lower right", fontsize=7.5)
    else:
        S.note(ax, "no zoom-window data")
    if zoom_events is not None and drew and n_events == 0:
        S.note(ax, "no events in this window", loc="upper")
    if rate is not None:
        ax.text(0.02, 0.03, S.rate_label(rate), transform=ax.transAxes, fontsize=8,
                color="0.3")
    S.save(fig, outputs)


# --------------------------------------------------------------------------------- Fig. 5
def _event_frames(path, particles: pd.DataFrame) -> tuple[int, int] | None:
    for a, b in (("frame_a", "frame_b"),):
        if a in particles and b in particles and len(particles):
            try:
                return int(particles[a].iloc[0]), int(particles[b].iloc[0])
            except (TypeError, ValueError):
                pass
    nums = re.findall(r"-?\d+", D.header_comment(path))
    if len(nums) >= 2:
        return int(nums[-2]), int(nums[-1])
    return None


def _as_bool(s: pd.Series | None, n: int) -> np.ndarray:
    if s is None:
        return np.zeros(n, dtype=bool)
    if s.dtype == bool:
        return s.to_numpy()
    return s.astype(str).str.strip().str.lower().isin(["true", "1", "yes"]).to_numpy()


def fig05(zoom_frames: Sequence[str], event_particles: Sequence[str] | str,
          outputs: Sequence[str], config: Mapping | None = None,
          zoom_series: Sequence[str] | None = None):
    """(a) gained (red) and lost (blue) contacts of mu = 0.1 against p, E_k/E_p (purple) on a
    twin log axis, frames A, B of the largest event marked; (b) 3D view of the particles that
    gain (red) / lose (blue) contacts across that event, others small light grey."""
    import matplotlib.pyplot as plt

    S.setup()
    fig = plt.figure(figsize=(10.8, 4.4))
    ax = fig.add_subplot(1, 2, 1)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")

    allf = D.by_mu_rate(zoom_frames)
    rate = D.base_rate(allf, config)
    frames_by_mu = D.at_rate(allf, rate)
    mu = D.pick_mu(frames_by_mu, MU_FIG5)
    frames = frames_by_mu.get(mu, pd.DataFrame()) if mu is not None else pd.DataFrame()
    frames, dropped = D.window_rows(frames, config)
    ppaths = D.as_list(event_particles)
    ppath = ppaths[0] if ppaths else None
    particles = D.read_csv(ppath)
    pair = _event_frames(ppath, particles)

    # (a)
    p = D.col(frames, "p")
    if p is not None and len(frames):
        for name, colour in (("gained", S.GAINED_COLOUR), ("lost", S.LOST_COLOUR)):
            y = D.col(frames, name)
            if y is not None:
                ax.plot(p, y, color=colour, marker="o", ms=2.5, lw=0.8,
                        label=S.SYM[name] + (" (gained)" if name == "gained" else " (lost)"))
        ax2 = ax.twinx()
        ax.set_zorder(ax2.get_zorder() + 1)  # contacts drawn over the energy ratio
        ax.patch.set_visible(False)
        series = D.at_rate(D.by_mu_rate(zoom_series), rate) if zoom_series else {}
        series, _ = D.windowed(series, config)
        smu = D.pick_mu(series, MU_FIG5)
        src = series[smu] if smu is not None and len(series[smu]) else frames
        e = D.ratio(src, "ek", "ep", direct="ek_ep")
        if e is not None and D.col(src, "p") is not None:
            ax2.plot(D.col(src, "p"), D.positive(e), color=S.RATIO_COLOUR, lw=0.8, alpha=0.85,
                     label=S.SYM["ek_ep"])
            S.safe_log(ax2)
        ax2.set_ylabel(S.SYM["ek_ep"], color=S.RATIO_COLOUR)
        ax2.tick_params(axis="y", colors=S.RATIO_COLOUR)
        if pair is not None and "frame" in frames:
            fr = D.col(frames, "frame")
            for lab, f, ha in zip("AB", pair, ("right", "left"), strict=True):
                hit = np.flatnonzero(fr == f)
                if hit.size:
                    x = p[hit[0]]
                    ax.axvline(x, color="0.4", ls=":", lw=0.9)
                    ax.text(x, 0.99, f" {lab} ", transform=ax.get_xaxis_transform(), ha=ha,
                            va="top", fontsize=9, fontweight="bold", color="0.3")
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        if dropped:
            h1.append(Line2D([], [], ls="none"))
            l1.append(D.dropped_text(dropped))
        ax.legend(h1 + h2, l1 + l2, loc="lower left", bbox_to_anchor=(0.07, 1.0), ncol=2,
                  fontsize=7.5, borderaxespad=0.2)
        gl = np.nansum([D.col(frames, n) if D.col(frames, n) is not None else 0.0
                        for n in ("gained", "lost")])
        if gl == 0:
            S.note(ax, "no contact changes in this window", loc="lower")
    else:
        S.note(ax, rf"no zoom frames for $\mu = {S.fmt_num(MU_FIG5)}$")
    S.p_axis(ax)
    ax.set_ylabel("gained / lost contacts")

    # (b)
    n = len(particles)
    if n and all(c in particles for c in ("x", "y", "z")):
        x, y, z = (D.col(particles, c) for c in ("x", "y", "z"))
        g = _as_bool(particles.get("gained"), n)
        lo = _as_bool(particles.get("lost"), n)
        other = ~(g | lo)
        ax3.scatter(x[other], y[other], z[other], s=2, c="0.75", alpha=0.3, depthshade=False,
                    linewidths=0)
        ax3.scatter(x[lo & ~g], y[lo & ~g], z[lo & ~g], s=9, c=S.LOST_COLOUR,
                    label=f"lost ({int(lo.sum())})", depthshade=False)
        ax3.scatter(x[g], y[g], z[g], s=12, c=S.GAINED_COLOUR,
                    label=f"gained ({int(g.sum())})", depthshade=False)
        ax3.legend(loc="upper left", bbox_to_anchor=(0.0, 0.93), fontsize=8)
        ax3.set_xlabel("$x$")
        ax3.set_ylabel("$y$")
        ax3.set_zlabel("$z$")
        if not (g.any() or lo.any()):
            ax3.text2D(0.5, 0.05, "no contact changes", transform=ax3.transAxes, ha="center",
                       fontsize=9, color="0.35", style="italic")
    else:
        ax3.set_axis_off()
        ax3.text2D(0.5, 0.5, "no event in this window", transform=ax3.transAxes,
                   ha="center", va="center", fontsize=9, color="0.35", style="italic")
    if pair is not None:
        ax3.text2D(0.98, 0.98, f"A = frame {pair[0]}, B = frame {pair[1]}",
                   transform=ax3.transAxes, ha="right", va="top", fontsize=8)
    S.panel_letters([ax])
    ax3.text2D(0.0, 0.98, "(b)", transform=ax3.transAxes, ha="left", va="top", fontsize=10,
               fontweight="bold")
    S.save(fig, outputs)


# --------------------------------------------------------------------------------- Fig. 6
def fig06(zoom_series: Sequence[str], outputs: Sequence[str], config: Mapping | None = None):
    """E_k/E_p against p for mu = 0.1 at every zoom rate present."""
    allt = D.by_mu_rate(zoom_series)
    runs = {r: df for (mu, r), df in allt.items()
            if np.isclose(mu, MU_FIG5, rtol=1e-6) and r is not None}
    runs, dropped = D.windowed(runs, config)
    fig, axes = S.subplots(1, 1)
    ax = axes[0, 0]
    colours = S.rate_colours(runs)
    for r in sorted(runs):
        df = runs[r]
        p = D.col(df, "p")
        e = D.ratio(df, "ek", "ep", direct="ek_ep")
        if p is None or e is None or len(df) == 0:
            continue
        ax.plot(p, D.positive(e), color=colours[r], lw=1.0, label=S.rate_label(r))
    S.safe_log(ax)
    S.p_axis(ax)
    ax.set_ylabel(S.SYM["ek_ep"])
    if ax.lines:
        S.legend(ax, loc="upper right", title=rf"$\mu = {S.fmt_num(MU_FIG5)}$",
                 title_fontsize=8.5)
        if dropped:
            S.soft_note(ax, D.dropped_text(dropped))
    else:
        S.note(ax, rf"no zoom data for $\mu = {S.fmt_num(MU_FIG5)}$")
    wanted = [D.cfg(config, "zoom", "strain_rate")] + list(
        D.cfg(config, "zoom", "extra_rates", default=[]) or [])
    missing = [w for w in wanted if w is not None and not any(D.same(w, r) for r in runs)]
    if missing and ax.lines:
        S.soft_note(ax, "not run: " + ", ".join(S.rate_label(w) for w in missing))
    S.save(fig, outputs)


# --------------------------------------------------------------------------------- Fig. 7
def fig07(zoom_series: Sequence[str], outputs: Sequence[str], config: Mapping | None = None):
    """P_slide against p for mu = 1e-4, 0.1 and 1 (those present) at the base zoom rate."""
    allt = D.by_mu_rate(zoom_series)
    rate = D.base_rate(allt, config)
    tables, dropped = D.windowed(D.at_rate(allt, rate), config)
    fig, axes = S.subplots(1, 1)
    ax = axes[0, 0]
    for want in PAPER_MU_FIG7:
        mu = D.pick_mu(tables, want)
        if mu is None:
            continue
        df = tables[mu]
        p, ps = D.col(df, "p"), D.col(df, "p_slide")
        if p is None or ps is None or len(df) == 0:
            continue
        ax.plot(p, ps, color=S.mu_colour(mu), lw=1.0, label=S.mu_label(mu))
    S.p_axis(ax)
    ax.set_ylabel(S.SYM["p_slide"])
    if ax.lines:
        S.legend(ax, loc="best")
        if dropped:
            S.soft_note(ax, D.dropped_text(dropped))
    else:
        S.note(ax, r"no sliding data for $\mu = 10^{-4}, 0.1, 1$")
    if rate is not None:
        ax.text(0.02, 0.03, S.rate_label(rate), transform=ax.transAxes, fontsize=8,
                color="0.3")
    S.save(fig, outputs)
