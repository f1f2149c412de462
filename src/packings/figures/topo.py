"""Persistence figures: Fig. 1 (toy example), Figs 3, 13 (TP on the loading branch), Fig. 8
(W2 in the zoom window), Fig. 9 (W2 beta0_t with E_k/E_p)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D

from . import data as D
from . import style as S

# ------------------------------------------------------------------------ Fig. 1: toy example
TOY_EDGES = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]
TOY_FORCES = {"a": [1.0, 0.3, 0.5, 0.1, 0.2], "b": [1.0, 0.3, 0.6, 0.5, 0.4]}


def _projection(pt: np.ndarray) -> np.ndarray:
    s = 0.5 * (pt[0] + pt[1])
    return np.array([s, s])


def toy_example() -> dict:
    """The paper's Fig. 1 toy networks: beta0 diagrams of (a) and (b), an optimal W2
    matching (point pairs; a diagonal match pairs a point with its projection), W2 (0.1225)
    and the bottleneck distance (0.1)."""
    from packings.topology import bottleneck, diagrams, wasserstein
    from packings.topology.w2 import optimal_matching

    i = [e[0] for e in TOY_EDGES]
    j = [e[1] for e in TOY_EDGES]
    dg = {k: np.asarray(diagrams(i, j, w)[0], float) for k, w in TOY_FORCES.items()}
    w2_matched, matching = optimal_matching(dg["a"], dg["b"])
    pairs = []
    for ia, ib in matching:
        if ia >= 0 and ib >= 0:
            pairs.append((dg["a"][ia], dg["b"][ib]))
        elif ia >= 0:
            pairs.append((dg["a"][ia], _projection(dg["a"][ia])))
        elif ib >= 0:
            pairs.append((_projection(dg["b"][ib]), dg["b"][ib]))
    return {"a": dg["a"], "b": dg["b"], "pairs": pairs,
            "w2": float(wasserstein(dg["a"], dg["b"])),
            "bottleneck": float(bottleneck(dg["a"], dg["b"])), "w2_matching": w2_matched}


def toy_annotation(toy: dict | None = None) -> str:
    """The text printed in Fig. 1(c)."""
    toy = toy or toy_example()
    return rf"$W_2\beta_0 = {toy['w2']:.4f}$, $B\beta_0 = {toy['bottleneck']:.4f}$"


def _draw_toy_network(ax, forces, cmap) -> None:
    xs = np.arange(6, dtype=float)
    ys = np.array([0.0, 0.5, 0.0, 0.5, 0.0, 0.5])
    for (u, v), f in zip(TOY_EDGES, forces, strict=True):
        ax.plot([xs[u], xs[v]], [ys[u], ys[v]], color=cmap(0.15 + 0.85 * f), lw=1.5 + 4.5 * f,
                solid_capstyle="round", zorder=1)
        ax.text((xs[u] + xs[v]) / 2, (ys[u] + ys[v]) / 2 + 0.12, f"{f:.1f}", ha="center",
                va="bottom", fontsize=9)
    ax.scatter(xs, ys, s=160, c="white", edgecolors="0.2", linewidths=1.2, zorder=2)
    for k in range(6):
        ax.text(xs[k], ys[k], str(k), ha="center", va="center", fontsize=8, zorder=3)
    ax.set_xlim(-0.5, 5.5)
    ax.set_ylim(-0.4, 1.0)
    ax.set_aspect("equal")
    ax.set_axis_off()


def fig01(outputs: Sequence[str], config: Mapping | None = None):
    """The toy example: networks (a), (b) with force-coloured edges, (c) their beta0 diagrams
    (blue: a, red: b) and the optimal W2 matching (bottleneck pair thick)."""
    import matplotlib
    import matplotlib.pyplot as plt

    toy = toy_example()
    S.setup()
    fig = plt.figure(figsize=(9.0, 4.0))
    gs = fig.add_gridspec(2, 2, width_ratios=[1.25, 1.0])
    ax_a, ax_b = fig.add_subplot(gs[0, 0]), fig.add_subplot(gs[1, 0])
    ax_c = fig.add_subplot(gs[:, 1])
    _draw_toy_network(ax_a, TOY_FORCES["a"], matplotlib.colormaps["Blues"])
    _draw_toy_network(ax_b, TOY_FORCES["b"], matplotlib.colormaps["Reds"])
    for ax, lab in ((ax_a, "(a)"), (ax_b, "(b)")):
        ax.text(-0.45, 0.95, lab, fontsize=10, fontweight="bold", va="top", ha="left")

    # (c) persistence diagrams; the two (1, 0) generators are drawn side by side
    off = 0.012
    a, b = toy["a"].copy(), toy["b"].copy()

    def shift(pts, sgn):
        out = pts.copy()
        ess = np.isclose(out[:, 1], 0.0) & np.isclose(out[:, 0], 1.0)
        out[ess, 0] += sgn * off
        return out

    a_s, b_s = shift(a, -1), shift(b, +1)
    ax_c.plot([0, 1.1], [0, 1.1], color="0.5", lw=0.8)
    best = max(toy["pairs"], key=lambda pq: float(np.max(np.abs(pq[0] - pq[1]))))
    for pa, pb in toy["pairs"]:
        if np.allclose(pa, pb):
            continue
        thick = pa is best[0] and pb is best[1]
        ax_c.plot([pa[0], pb[0]], [pa[1], pb[1]], color="0.15", lw=2.6 if thick else 1.0,
                  zorder=1)
    ax_c.scatter(a_s[:, 0], a_s[:, 1], s=45, c="#1f77b4", zorder=3, label="network (a)")
    ax_c.scatter(b_s[:, 0], b_s[:, 1], s=45, c="#d62728", marker="s", zorder=3,
                 label="network (b)")
    ax_c.set_xlim(-0.02, 1.1)
    ax_c.set_ylim(-0.05, 1.1)
    ax_c.set_aspect("equal")
    ax_c.set_xlabel("birth")
    ax_c.set_ylabel("death")
    ax_c.legend(loc="upper left", fontsize=8.5)
    ax_c.text(0.97, 0.55, toy_annotation(toy), transform=ax_c.transAxes, ha="right",
              fontsize=9)
    ax_c.text(0.97, 0.47, r"$\beta_0$ diagrams", transform=ax_c.transAxes, ha="right",
              fontsize=9, color="0.3")
    ax_c.text(0.0, 1.015, "(c)", transform=ax_c.transAxes, ha="left", va="bottom",
              fontsize=10, fontweight="bold")
    S.save(fig, outputs)


# ---------------------------------------------------------------- Figs 3, 13: TP on loading
TP_FORCE = "total_persistence_force"  # TP of the forces: total_persistence * force_scale
FORCE_SCALE_MISSING = "force scale missing:\nTP of the normalised forces"
LEGEND_W = 1.4  # inches added to the figure's width for the legend beside panel (b)


def _particle_count(df: pd.DataFrame) -> np.ndarray | None:
    """Particles per row: an `n_particles` (or `n`) column, else total_persistence /
    total_persistence_per_particle."""
    for c in ("n_particles", "n"):
        if c in df:
            return D.col(df, c)
    return D.ratio(df, "total_persistence", "total_persistence_per_particle")


def tp_values(df: pd.DataFrame, forces: bool) -> tuple[np.ndarray | None, bool]:
    """Total persistence of the rows of a measures table and whether it is per particle.
    `forces`: TP of the forces themselves (`total_persistence_force`), else TP of the
    normalised forces (`total_persistence(_per_particle)`).  Per particle wherever the particle
    count is known."""
    if forces:
        tp, n = D.col(df, TP_FORCE), _particle_count(df)
        if tp is None:
            return None, False
        if n is None:
            return tp, False
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(n > 0, tp / np.where(n > 0, n, 1.0), np.nan), True
    if "total_persistence_per_particle" in df:
        return D.col(df, "total_persistence_per_particle"), True
    return D.col(df, "total_persistence"), False


def _tp_rows(df: pd.DataFrame, net: str, dim: int) -> pd.DataFrame:
    if len(df) == 0 or not {"network", "dim", "phi"} <= set(df.columns):
        return df.iloc[0:0]
    g = df[(df["network"] == net) & (df["dim"].astype(int) == dim)]
    if "frame" not in g:
        return g
    return g.sort_values(["seed", "frame"] if "seed" in g else "frame", kind="stable")


def _tp_figure(load_measures, outputs, dim: int):
    """(a) normal, (b) tangential TP{dim} against phi for all mu, log y; TP of the forces
    when every table carries `total_persistence_force`, else of the normalised forces with a
    note; one legend for both panels, beside (b)."""
    tables = D.by_mu(load_measures)
    filled = [df for df in tables.values() if len(df)]
    forces = all(TP_FORCE in df for df in filled)
    fig, axes = S.subplots(1, 2, size=(2 * S.PANEL[0] + LEGEND_W, S.PANEL[1] + 0.3))
    zero_present = any(mu == 0 for mu in tables)
    labelled: set[float] = set()
    for ax, net, tag in zip(axes[0], ("normal", "tangential"), ("n", "t"), strict=True):
        per_particle = True
        for mu, df in tables.items():
            g = D.gaps(_tp_rows(df, net, dim))
            y, pp = tp_values(g, forces)
            if y is None or len(g) == 0:
                continue
            per_particle &= pp
            ax.plot(D.col(g, "phi"), D.positive(y), color=S.mu_colour(mu), lw=1.0,
                    label="_nolegend_" if mu in labelled else S.mu_label(mu))
            labelled.add(mu)
        S.safe_log(ax)
        ax.set_xlabel(S.SYM["phi"])
        per = "/N" if per_particle else ""
        ax.set_ylabel(rf"$TP{dim}_{tag}{per}$ ({'forces' if forces else 'normalised forces'})")
        if not ax.lines:
            S.note(ax, (r"$\mu = 0$: no tangential network" if tag == "t" and zero_present
                        and len(tables) == 1 else f"no {net} measures"))
        elif tag == "t" and zero_present:
            S.soft_note(ax, r"$\mu = 0$: no tangential network")
    if filled and not forces:
        S.soft_note(axes[0, 1], FORCE_SCALE_MISSING)
    S.realisations_note(axes[0, 1], tables)
    # the mu of (a) after any seen only in (b)
    S.legend(axes[0, 1], outside="right",
             extra=list(zip(*axes[0, 0].get_legend_handles_labels(), strict=True)))
    S.panel_letters(axes)
    S.save(fig, outputs)


def fig03(load_measures: Sequence[str], outputs: Sequence[str], config: Mapping | None = None):
    """(a) TP0_n and (b) TP0_t of the forces (per particle) against phi for all mu (loading
    branch), log y."""
    _tp_figure(load_measures, outputs, dim=0)


def fig13(load_measures: Sequence[str], outputs: Sequence[str], config: Mapping | None = None):
    """(a) TP1_n and (b) TP1_t of the forces (per particle) against phi for all mu (loading
    branch), log y."""
    _tp_figure(load_measures, outputs, dim=1)


# ------------------------------------------------------------------------- Fig. 8: W2 zoom
def _w2_rows(df: pd.DataFrame, net: str, dim: int) -> pd.DataFrame:
    if len(df) == 0 or not {"network", "dim", "w2", "p"} <= set(df.columns):
        return df.iloc[0:0]
    g = df[(df["network"] == net) & (df["dim"].astype(int) == dim)]
    if "frame_b" in g:
        g = g.sort_values(["seed", "frame_b"] if "seed" in g else "frame_b", kind="stable")
    return D.gaps(g)


def fig08(zoom_distances: Sequence[str], outputs: Sequence[str],
          config: Mapping | None = None):
    """W2 between consecutive frames against p for all mu: (a) beta0_n, (b) beta1_n,
    (c) beta0_t, (d) beta1_t (log y)."""
    allt = D.by_mu_rate(zoom_distances)
    tables, dropped = D.windowed(D.at_rate(allt, D.base_rate(allt, config)), config)
    fig, axes = S.subplots(2, 2)
    zero_present = any(mu == 0 for mu in tables)
    for r, (net, tag) in enumerate((("normal", "n"), ("tangential", "t"))):
        for c, dim in enumerate((0, 1)):
            ax = axes[r, c]
            for mu, df in tables.items():
                g = _w2_rows(df, net, dim)
                if len(g) == 0:
                    continue
                ax.plot(D.col(g, "p"), D.positive(D.col(g, "w2")), color=S.mu_colour(mu),
                        lw=0.9, label=S.mu_label(mu))
            S.safe_log(ax)
            S.p_axis(ax)
            ax.set_ylabel(rf"$W_2\beta_{dim}^{tag}$")
            if not ax.lines:
                S.note(ax, r"$\mu = 0$: no tangential network" if tag == "t" and zero_present
                       and len(tables) == 1 else "no distances in this window")
            elif tag == "t" and zero_present:
                S.soft_note(ax, r"$\mu = 0$: no tangential network")
    if dropped:
        S.soft_note(axes[0, 0], D.dropped_text(dropped))
    S.realisations_note(axes[0, 0], tables)
    S.legend(axes[0, 0], loc="best", fontsize=7.5, ncol=2)
    S.panel_letters(axes)
    S.save(fig, outputs)


# -------------------------------------------------------------- Fig. 9: W2 b0_t and E_k/E_p
FIG9_MU = ((1e-4, "-"), (0.1, "--"))
W2_COLOUR = "#1f4fb4"
EK_COLOUR = "#d62728"


def fig09(zoom_distances: Sequence[str], zoom_series: Sequence[str], outputs: Sequence[str],
          config: Mapping | None = None):
    """W2 beta0_t (blue, left axis) and E_k/E_p (red, right log axis) against p for
    mu = 1e-4 (solid) and mu = 0.1 (dashed)."""
    alld = D.by_mu_rate(zoom_distances)
    rate = D.base_rate(alld, config)
    dist, dropped = D.windowed(D.at_rate(alld, rate), config)
    alls = D.by_mu_rate(zoom_series)
    series, dropped_s = D.windowed(
        D.at_rate(alls, D.base_rate(alls, config) if rate is None else rate), config)
    fig, axes = S.subplots(1, 1)
    ax = axes[0, 0]
    ax2 = ax.twinx()
    ax.set_zorder(ax2.get_zorder() + 1)  # W2 drawn over the energy ratio
    ax.patch.set_visible(False)
    handles, labels = [], []
    for want, ls in FIG9_MU:
        mu = D.pick_mu(dist, want)
        if mu is not None:
            g = _w2_rows(dist[mu], "tangential", 0)
            if len(g):
                ax.plot(D.col(g, "p"), D.col(g, "w2"), color=W2_COLOUR, ls=ls, lw=1.0)
        ms = D.pick_mu(series, want)
        if ms is not None and len(series[ms]):
            sm = D.gaps(series[ms])
            e = D.ratio(sm, "ek", "ep", direct="ek_ep")
            if e is not None and D.col(sm, "p") is not None:
                ax2.plot(D.col(sm, "p"), D.positive(e), color=EK_COLOUR, ls=ls,
                         lw=0.9, alpha=0.85)
        if mu is not None or ms is not None:
            handles.append(Line2D([], [], color="0.2", ls=ls))
            labels.append(S.mu_label(want))
    S.safe_log(ax2)
    S.p_axis(ax)
    ax.set_ylabel(r"$W_2\beta_0^t$", color=W2_COLOUR)
    ax.tick_params(axis="y", colors=W2_COLOUR)
    ax2.set_ylabel(S.SYM["ek_ep"], color=EK_COLOUR)
    ax2.tick_params(axis="y", colors=EK_COLOUR)
    if dropped + dropped_s:
        handles.append(Line2D([], [], ls="none"))
        labels.append(D.dropped_text(dropped + dropped_s))
    if D.n_realisations(series) > 1:
        handles.append(Line2D([], [], ls="none"))
        labels.append(f"{D.n_realisations(series)} realisations, one line each")
    if handles:
        ax.legend(handles, labels, loc="upper left")
    if not ax.lines and not ax2.lines:
        S.note(ax, r"no zoom data for $\mu = 10^{-4}$ or $0.1$")
    elif not ax.lines:
        S.note(ax, r"no tangential distances", loc="lower")
    S.save(fig, outputs)
