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
LEGEND_W = 1.4  # inches added to a figure's width for a legend beside its axes


def fig02(load_series: Sequence[str], outputs: Sequence[str], config: Mapping | None = None):
    """(a) p, (b) p (log), (c) E_k/E_p (log), (d) C against phi for all mu (loading branch);
    dotted lines at p_z and p_z + dp in (a), (b); legend beside (b)."""
    tables = D.by_mu(load_series)
    fig, axes = S.subplots(2, 2, size=(2 * S.PANEL[0] + LEGEND_W, 2 * S.PANEL[1]))
    ax_p, ax_lp, ax_e, ax_c = axes.ravel()
    for mu, df in tables.items():
        df = D.gaps(df)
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
    S.realisations_note(ax_lp, tables)
    S.safe_log(ax_lp)
    S.safe_log(ax_e)
    for ax, sym, what in ((ax_p, "p", "p"), (ax_lp, "p", "p"), (ax_e, "ek_ep", "E_k/E_p"),
                          (ax_c, "c", "C")):
        ax.set_xlabel(S.SYM["phi"])
        ax.set_ylabel(S.SYM[sym])
        if not any(ln.get_label().startswith("$\\mu") for ln in ax.lines):
            S.note(ax, f"no loading data for ${what}$")
    S.legend(ax_lp, outside="right", ncol=1)
    S.panel_letters(axes)
    S.save(fig, outputs)


# --------------------------------------------------------------------------------- Fig. 4
EVENT_MARKER = {"ls": "none", "marker": "v", "mfc": "none", "ms": 5.5, "mew": 1.1}
TRANSIENT_ALPHA = 0.15
TRANSIENT_LABEL = "start transient (excluded)"


def _transient_span(transients: pd.DataFrame, p: np.ndarray) -> tuple[float, float] | None:
    """p range of a start-of-window transient: from the window start (the first p of the
    series, or the transient's p_start if lower) to the transient's p_end; None without one."""
    ends = D.col(transients, "p_end")
    if ends is None or not np.isfinite(ends).any():
        return None
    starts = [float(np.nanmin(p))] if np.isfinite(p).any() else []
    ps = D.col(transients, "p_start")
    if ps is not None:
        starts += [float(v) for v in ps[np.isfinite(ps)]]
    if not starts:
        return None
    lo, hi = min(starts), float(np.nanmax(ends))
    return (lo, hi) if hi > lo else None


def _shade_transients(ax, spans: Sequence[tuple[float, float]]) -> None:
    """Light grey bands over the transients of all mu, so light that their union stays light
    (darker where several mu overlap)."""
    alpha = min(TRANSIENT_ALPHA, 2.5 * TRANSIENT_ALPHA / max(len(spans), 1))
    for lo, hi in spans:
        ax.axvspan(lo, hi, color="0.45", alpha=alpha, lw=0, zorder=0)


def _fig04_legend(ax, rate, *, n_events: int, transients: bool, events_given: bool,
                  dropped: int) -> None:
    from matplotlib.patches import Patch

    extra = [(Line2D([], [], color="0.3", ls="--"), S.SYM["ea_ep"])]
    if n_events:
        extra.append((Line2D([], [], color="0.3", **EVENT_MARKER), "event peak"))
    if transients:
        extra.append((Patch(color="0.45", alpha=2 * TRANSIENT_ALPHA, lw=0), TRANSIENT_LABEL))
    if dropped:
        S.soft_note(ax, D.dropped_text(dropped))
    if events_given and n_events == 0:
        S.soft_note(ax, "no events in this window")
    title = S.rate_label(rate) if rate is not None else None
    S.legend(ax, outside="right", extra=extra, title=title, title_fontsize=8.5, fontsize=8)


def fig04(zoom_series: Sequence[str], outputs: Sequence[str], config: Mapping | None = None,
          zoom_events: Sequence[str] | None = None):
    """E_k/E_p against p in the zoom window at the base zoom rate for all mu; E_a/E_p dashed;
    peaks of the events (events-table rows of kind 'event') as open triangles; start-of-window
    transients (kind 'transient') shaded lightly, not marked; legend beside the axes."""
    allt = D.by_mu_rate(zoom_series)
    rate = D.base_rate(allt, config)
    tables, dropped = D.windowed(D.at_rate(allt, rate), config)
    events = D.by_mu_rate(zoom_events)
    fig, axes = S.subplots(1, 1)
    ax = axes[0, 0]
    n_events = 0
    drew = False
    spans = []
    for mu, df in tables.items():
        df = D.gaps(df)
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
        ev, tr = D.split_events(events.get((mu, rate)))
        span = _transient_span(tr, p)
        if span is not None:
            spans.append(span)
        if len(ev) and "p_peak" in ev and "ratio_peak" in ev:
            n_events += len(ev)
            ax.plot(D.col(ev, "p_peak"), D.positive(D.col(ev, "ratio_peak")), color=colour,
                    **EVENT_MARKER)
    _shade_transients(ax, spans)
    S.realisations_note(ax, tables)
    S.safe_log(ax)
    S.p_axis(ax)
    ax.set_ylabel(rf"{S.SYM['ek_ep']}, {S.SYM['ea_ep']} (dashed)")
    if drew:
        _fig04_legend(ax, rate, n_events=n_events, transients=bool(spans),
                      events_given=zoom_events is not None, dropped=dropped)
    else:
        S.note(ax, "no zoom-window data")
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


def contact_counts(particles: pd.DataFrame) -> tuple[int, int] | None:
    """(contacts gained, contacts lost) across the event: the `contacts_gained` and
    `contacts_lost` columns of the event-particles table (one value repeated in every row), or
    None when they are absent or empty."""
    if len(particles) == 0 or not {"contacts_gained", "contacts_lost"} <= set(particles):
        return None
    g, lo = D.col(particles, "contacts_gained"), D.col(particles, "contacts_lost")
    if not (np.isfinite(g[0]) and np.isfinite(lo[0])):
        return None
    return int(g[0]), int(lo[0])


def _mark_frames(ax, span_ax, frames: pd.DataFrame, p: np.ndarray, pair) -> None:
    """Dotted lines and letters A, B at the p of the frames of `pair`; the event between them
    lightly shaded on `span_ax` (drawn below the contact curves)."""
    if pair is None or "frame" not in frames:
        return
    fr = D.col(frames, "frame")
    xs = []
    for lab, f, ha in zip("AB", pair, ("right", "left"), strict=True):
        hit = np.flatnonzero(fr == f)
        if hit.size:
            x = p[hit[0]]
            xs.append(x)
            ax.axvline(x, color="0.4", ls=":", lw=0.9)
            ax.text(x, 0.99, f" {lab} ", transform=ax.get_xaxis_transform(), ha=ha, va="top",
                    fontsize=9, fontweight="bold", color="0.3")
    if len(xs) == 2 and xs[1] > xs[0]:
        span_ax.axvspan(xs[0], xs[1], color="0.85", alpha=0.6, lw=0, zorder=0)


def _fig05_contacts(ax, frames, dropped, pair, series, rate) -> None:
    """Panel (a): gained/lost contacts against p, E_k/E_p on a twin log axis, A and B."""
    p = D.col(frames, "p")
    if p is None or len(frames) == 0:
        S.note(ax, rf"no zoom frames for $\mu = {S.fmt_num(MU_FIG5)}$")
        return
    for name, colour in (("gained", S.GAINED_COLOUR), ("lost", S.LOST_COLOUR)):
        y = D.col(frames, name)
        if y is not None:
            ax.plot(p, y, color=colour, marker="o", ms=2.5, lw=0.8,
                    label=S.SYM[name] + (" (gained)" if name == "gained" else " (lost)"))
    ax2 = ax.twinx()
    ax.set_zorder(ax2.get_zorder() + 1)  # contacts drawn over the energy ratio
    ax.patch.set_visible(False)
    smu = D.pick_mu(series, MU_FIG5)
    src = D.gaps(series[smu]) if smu is not None and len(series[smu]) else frames
    e = D.ratio(src, "ek", "ep", direct="ek_ep")
    if e is not None and D.col(src, "p") is not None:
        ax2.plot(D.col(src, "p"), D.positive(e), color=S.RATIO_COLOUR, lw=0.8, alpha=0.85,
                 label=S.SYM["ek_ep"])
        S.safe_log(ax2)
    ax2.set_ylabel(S.SYM["ek_ep"], color=S.RATIO_COLOUR)
    ax2.tick_params(axis="y", colors=S.RATIO_COLOUR)
    _mark_frames(ax, ax2, frames, p, pair)
    h2, l2 = ax2.get_legend_handles_labels()
    if rate is not None:
        S.soft_note(ax, S.rate_label(rate))
    if dropped:
        S.soft_note(ax, D.dropped_text(dropped))
    S.legend(ax, outside="top", extra=list(zip(h2, l2, strict=True)), ncol=2, fontsize=7.5)
    gl = np.nansum([D.col(frames, n) if D.col(frames, n) is not None else 0.0
                    for n in ("gained", "lost")])
    if gl == 0:
        S.note(ax, "no contact changes in this window", loc="lower")


def _fig05_particles(ax3, particles: pd.DataFrame, pair) -> None:
    """Panel (b): 3D view of the particles gaining (red) / losing (blue) contacts between A
    and B, others small light grey; the numbers of contacts gained and lost."""
    n = len(particles)
    if n and all(c in particles for c in ("x", "y", "z")):
        x, y, z = (D.col(particles, c) for c in ("x", "y", "z"))
        g = _as_bool(particles.get("gained"), n)
        lo = _as_bool(particles.get("lost"), n)
        other = ~(g | lo)
        ax3.scatter(x[other], y[other], z[other], s=2, c="0.75", alpha=0.3, depthshade=False,
                    linewidths=0)
        ax3.scatter(x[lo & ~g], y[lo & ~g], z[lo & ~g], s=9, c=S.LOST_COLOUR,
                    label="particles losing contacts", depthshade=False)
        ax3.scatter(x[g], y[g], z[g], s=12, c=S.GAINED_COLOUR,
                    label="particles gaining contacts", depthshade=False)
        counts = contact_counts(particles)
        title = (f"{counts[0]} contacts gained, {counts[1]} lost" if counts is not None else
                 f"{int(g.sum())} particles gain, {int(lo.sum())} lose contacts\n"
                 "(contact counts not in the table)")
        if pair is not None:
            title = f"A = frame {pair[0]}, B = frame {pair[1]}\n" + title
        ax3.legend(loc="lower left", bbox_to_anchor=(0.02, 0.97), ncol=2, fontsize=8,
                   title=title, title_fontsize=8.5, alignment="left", borderaxespad=0.0,
                   handletextpad=0.2)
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
            ax3.text2D(0.5, 0.4, f"A = frame {pair[0]}, B = frame {pair[1]}",
                       transform=ax3.transAxes, ha="center", va="center", fontsize=8)


def fig05(zoom_frames: Sequence[str], event_particles: Sequence[str] | str,
          outputs: Sequence[str], config: Mapping | None = None,
          zoom_series: Sequence[str] | None = None):
    """(a) gained (red) and lost (blue) contacts of mu = 0.1 against p, E_k/E_p (purple) on a
    twin log axis, frames A (last before) and B (first after) of the largest event marked;
    (b) 3D view of the particles that gain (red) / lose (blue) contacts between A and B, others
    small light grey, with the numbers of contacts gained and lost."""
    import matplotlib.pyplot as plt

    S.setup()
    fig = plt.figure(figsize=(10.8, 4.6))
    ax = fig.add_subplot(1, 2, 1)
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")

    allf = D.by_mu_rate(zoom_frames)
    rate = D.base_rate(allf, config)
    frames_by_mu = D.at_rate(allf, rate)
    mu = D.pick_mu(frames_by_mu, MU_FIG5)
    frames = frames_by_mu.get(mu, pd.DataFrame()) if mu is not None else pd.DataFrame()
    frames, dropped = D.window_rows(frames, config)
    frames = D.gaps(frames)  # A and B: frames of the first realisation (the first rows)
    ppaths = D.as_list(event_particles)
    ppath = ppaths[0] if ppaths else None
    particles = D.read_csv(ppath)
    pair = _event_frames(ppath, particles)
    series = D.at_rate(D.by_mu_rate(zoom_series), rate) if zoom_series else {}
    series, _ = D.windowed(series, config)

    _fig05_contacts(ax, frames, dropped, pair, series, rate)
    S.realisations_note(ax, {0: frames})
    S.p_axis(ax)
    ax.set_ylabel("gained / lost contacts")
    _fig05_particles(ax3, particles, pair)
    S.panel_letters([ax])
    ax3.text2D(-0.06, 1.15, "(b)", transform=ax3.transAxes, ha="left", va="top",
               fontsize=10, fontweight="bold")
    S.save(fig, outputs)


# --------------------------------------------------------------------------------- Fig. 6
PAPER_BASELINE_SLOPE = 2.0  # base-line E_k/E_p ~ rate**2 (paper Sec. 4.2)


def baseline_scaling(runs: Mapping[float, pd.DataFrame]) -> tuple[dict[float, float], float]:
    """Base-line E_k/E_p of each rate (the event detector's: median over the rows outside
    events and the start transient) and the slope of log10(base-line) against log10(rate)
    (NaN with fewer than two rates)."""
    from packings.analysis.events import event_summary, events_of_series

    base = {}
    for r, table in sorted(runs.items()):
        # one base-line per realisation, their geometric mean
        parts = [g for _, g in table.groupby("seed", sort=False)] if "seed" in table \
            else [table]
        logs = []
        for df in parts:
            e = D.ratio(df, "ek", "ep", direct="ek_ep") if len(df) else None
            if e is None:
                continue
            s = pd.DataFrame({"p": df["p"].to_numpy(float), "ek_ep": np.asarray(e, dtype=float),
                              "strain": df["strain"].to_numpy(float) if "strain" in df
                              else np.arange(len(df), dtype=float)})
            b = float(event_summary(s, events_of_series(s))["baseline_ek_ep"].iloc[0])
            if np.isfinite(b) and b > 0:
                logs.append(np.log10(b))
        if logs:
            base[r] = float(10.0 ** np.mean(logs))
        elif parts:
            base[r] = np.nan
    slope, _ = D.loglog_fit(list(base), list(base.values()))
    return base, slope


def _log_limits(ax, axis: str, values) -> None:
    """Log scale on `axis` with limits padded around the positive `values` to at least one
    decade (so that the log tick labels show)."""
    lg = np.log10(np.asarray(values, dtype=float))
    lo, hi = float(lg.min()), float(lg.max())
    pad = max(0.12 * (hi - lo), 0.5 - 0.5 * (hi - lo), 0.1)
    (ax.set_xscale if axis == "x" else ax.set_yscale)("log")
    (ax.set_xlim if axis == "x" else ax.set_ylim)(10 ** (lo - pad), 10 ** (hi + pad))


def _baseline_panel(ax, base: Mapping[float, float], colours) -> tuple | None:
    """Base-line E_k/E_p against rate on log-log axes with the fitted power law (dashed); the
    fit's legend entry, or None without a fit."""
    rates = [r for r, v in base.items() if np.isfinite(v) and v > 0]
    for r in rates:
        ax.plot([r], [base[r]], ls="none", marker="o", ms=6, color=colours[r], zorder=3)
    ax.set_xlabel(r"$\dot\epsilon_v$")
    ax.set_ylabel(rf"base-line {S.SYM['ek_ep']}")
    if not rates:
        S.note(ax, "no base-line")
        return None
    for axis, vals in (("x", rates), ("y", [base[r] for r in rates])):
        _log_limits(ax, axis, vals)
    slope, pref = D.loglog_fit(rates, [base[r] for r in rates])
    if not np.isfinite(slope):
        S.note(ax, "one rate: no fit", loc="lower")
        return None
    xs = np.array([min(rates), max(rates)])
    (ln,) = ax.plot(xs, pref * xs**slope, color="0.3", ls="--", lw=1.0)
    return ln, rf"fit: slope ${slope:.2f}$ (paper: ${PAPER_BASELINE_SLOPE:g}$)"


def fig06(zoom_series: Sequence[str], outputs: Sequence[str], config: Mapping | None = None):
    """(a) E_k/E_p against p for mu = 0.1 at every zoom rate present (colours ordered by rate);
    (b) the base-line E_k/E_p (median of the lower half of log10 E_k/E_p) of each rate against
    the rate, log-log, with the fitted slope; legend beside (b)."""
    allt = D.by_mu_rate(zoom_series)
    runs = {r: df for (mu, r), df in allt.items()
            if np.isclose(mu, MU_FIG5, rtol=1e-6) and r is not None}
    runs, dropped = D.windowed(runs, config)
    fig, axes = S.subplots(1, 2, size=(10.0 + LEGEND_W, 4.0),
                           gridspec_kw={"width_ratios": [2.0, 1.0]})
    ax, axb = axes[0]
    colours = S.rate_colours(runs)
    for r in sorted(runs):
        df = D.gaps(runs[r])
        p = D.col(df, "p")
        e = D.ratio(df, "ek", "ep", direct="ek_ep")
        if p is None or e is None or len(df) == 0:
            continue
        ax.plot(p, D.positive(e), color=colours[r], lw=1.0, label=S.rate_label(r))
    S.safe_log(ax)
    S.p_axis(ax)
    ax.set_ylabel(S.SYM["ek_ep"])
    S.realisations_note(ax, runs)
    base, _ = baseline_scaling(runs)
    fit = _baseline_panel(axb, base, colours)
    S.panel_letters(axes)
    if not ax.lines:
        S.note(ax, rf"no zoom data for $\mu = {S.fmt_num(MU_FIG5)}$")
        S.save(fig, outputs)
        return
    extra = list(zip(*ax.get_legend_handles_labels(), strict=True))
    if fit is not None:
        extra.append(fit)
    if dropped:
        S.soft_note(axb, D.dropped_text(dropped))
    wanted = [D.cfg(config, "zoom", "strain_rate")] + list(
        D.cfg(config, "zoom", "extra_rates", default=[]) or [])
    missing = [w for w in wanted if w is not None and not any(D.same(w, r) for r in runs)]
    if missing:
        S.soft_note(axb, "not run: " + ", ".join(S.rate_label(w) for w in missing))
    S.legend(axb, outside="right", extra=extra, title=rf"$\mu = {S.fmt_num(MU_FIG5)}$",
             title_fontsize=8.5)
    S.save(fig, outputs)


# --------------------------------------------------------------------------------- Fig. 7
def fig07(zoom_series: Sequence[str], outputs: Sequence[str], config: Mapping | None = None):
    """P_slide against p (log y) for mu = 1e-4, 0.1 and 1 (those present) at the base zoom
    rate; legend beside the axes."""
    allt = D.by_mu_rate(zoom_series)
    rate = D.base_rate(allt, config)
    tables, dropped = D.windowed(D.at_rate(allt, rate), config)
    fig, axes = S.subplots(1, 1)
    ax = axes[0, 0]
    for want in PAPER_MU_FIG7:
        mu = D.pick_mu(tables, want)
        if mu is None:
            continue
        df = D.gaps(tables[mu])
        p, ps = D.col(df, "p"), D.col(df, "p_slide")
        if p is None or ps is None or len(df) == 0:
            continue
        ax.plot(p, D.positive(ps), color=S.mu_colour(mu), lw=1.0, label=S.mu_label(mu))
    S.realisations_note(ax, tables)
    S.safe_log(ax)
    S.p_axis(ax)
    ax.set_ylabel(S.SYM["p_slide"])
    if ax.lines:
        if dropped:
            S.soft_note(ax, D.dropped_text(dropped))
        if not any(np.isfinite(ln.get_ydata()).any() for ln in ax.lines):
            S.soft_note(ax, "no sliding contacts")
        S.legend(ax, outside="right", title=S.rate_label(rate) if rate is not None else None,
                 title_fontsize=8.5)
    else:
        S.note(ax, r"no sliding data for $\mu = 10^{-4}, 0.1, 1$")
    S.save(fig, outputs)
