"""Shared look of every figure: seaborn "ticks", one fixed colour per mu, the paper's symbols,
panel letters, notes for missing data, and saving to PDF + PNG."""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg", force=False)

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import seaborn as sns  # noqa: E402
from matplotlib import colors as mcolors  # noqa: E402

PNG_DPI = 150
SINGLE = (6.0, 4.0)  # inches, one panel
PANEL = (4.3, 3.3)  # inches per panel in multi-panel figures

MU0_COLOUR = "#d62728"  # mu = 0 in red, as in the paper
RAW_COLOUR = "#2ca02c"  # window averages: raw (green dots)
SCALED_COLOUR = "#1f4fb4"  # window averages: scaled by C/C1 (blue diamonds)
GAINED_COLOUR = "#d62728"
LOST_COLOUR = "#1f77b4"
RATIO_COLOUR = "#7b2d8e"  # E_k/E_p on twin axes (purple, Fig. 5)

# one colour per rung of the paper's mu ladder (mu > 0), ordered dark purple -> blue -> teal ->
# green -> gold -> orange -> brown so that neighbouring mu differ in hue and lightness; a mu
# between two rungs takes the colour between theirs (linear in log10 mu), a mu beyond the ends
# the end colour, so a given mu has the same colour in every preset however many mu it has
MU_LADDER = (1e-4, 1e-3, 1e-2, 0.1, 0.3, 0.5, 1.0)
MU_COLOURS = ("#440154", "#3b528b", "#21918c", "#5ec962", "#c8a600", "#ff7f0e", "#7f3b08")
_MU_CMAP = mcolors.LinearSegmentedColormap.from_list(
    "packings_mu", list(zip(np.linspace(0.0, 1.0, len(MU_COLOURS)), MU_COLOURS, strict=True)))
_RATE_CMAP = "rocket"
_RATE_RANGE = (0.12, 0.78)  # dark to light, clear of the near-black and near-white ends

# the paper's symbols (mathtext)
SYM = {
    "p": r"$p$",
    "phi": r"$\phi$",
    "ek_ep": r"$E_k/E_p$",
    "ea_ep": r"$E_a/E_p$",
    "c": r"$C$",
    "p_slide": r"$P_{slide}$",
    "mu": r"$\mu$",
    "gained": "GC",
    "lost": "LC",
}


def quantity_symbol(q: str) -> str:
    """Mathtext symbol of a window-average / measure quantity name (W2b0_n, TP1_t, ...)."""
    if q == "F_n":
        return r"$F_n$"
    if q == "F_t/mu":
        return r"$F_t/\mu$"
    head, _, net = q.partition("_")
    dim = head[-1]
    kind = head[:-1]
    if kind == "W2b":
        return rf"$W_2\beta_{dim}^{{{net}}}$"
    if kind == "TP":
        return rf"$TP{dim}_{{{net}}}$"
    if kind == "NG":
        return rf"$N_G{dim}_{{{net}}}$"
    if kind == "L":
        return rf"$\mathcal{{L}}{dim}_{{{net}}}$"
    return q


def setup() -> None:
    """Apply the shared seaborn/matplotlib style (idempotent)."""
    sns.set_theme(context="paper", style="ticks", font_scale=1.15)
    matplotlib.rcParams.update(
        {
            "axes.formatter.use_mathtext": True,
            "legend.frameon": False,
            "legend.fontsize": 8.5,
            "lines.linewidth": 1.2,
            "savefig.dpi": PNG_DPI,
            "figure.dpi": 100,
        }
    )


def fmt_num(x: float) -> str:
    """Mathtext of a number: 0, 10^{-4}, 0.1, 1, 2x10^{-5}."""
    x = float(x)
    if x == 0:
        return "0"
    e = math.floor(math.log10(abs(x)) + 1e-12)
    m = x / 10**e
    if abs(m - 1) < 1e-9 and (e < -2 or e > 3):
        return f"10^{{{e}}}"
    if e < -2 or e > 3:
        return f"{m:g}\\times10^{{{e}}}"
    return f"{x:g}"


def mu_label(mu: float) -> str:
    return rf"$\mu = {fmt_num(mu)}$"


def rate_label(rate: float) -> str:
    return rf"$\dot\epsilon_v = {fmt_num(rate)}$"


def mu_colour(mu: float):
    """Fixed colour of a friction coefficient: red for mu = 0, else the colour of its place on
    :data:`MU_LADDER` (see :data:`MU_COLOURS`)."""
    mu = float(mu)
    if mu <= 0:
        return mcolors.to_rgba(MU0_COLOUR)
    rungs = np.log10(MU_LADDER)
    t = float(np.interp(math.log10(mu), rungs, np.linspace(0.0, 1.0, rungs.size)))
    return tuple(float(v) for v in _MU_CMAP(t))


def rate_colours(rates: Iterable[float]) -> dict[float, tuple]:
    """Colours for strain rates (Fig. 6), ordered by rate: slowest darkest, evenly spaced over
    the 'rocket' map whatever the number of rates."""
    rates = sorted(set(float(r) for r in rates))
    cmap = sns.color_palette(_RATE_CMAP, as_cmap=True)
    lo, hi = _RATE_RANGE
    pos = np.linspace(lo, hi, len(rates)) if len(rates) != 1 else [0.5 * (lo + hi)]
    return {r: tuple(float(v) for v in cmap(t)) for r, t in zip(rates, pos, strict=True)}


def subplots(nrows: int = 1, ncols: int = 1, *, size=None, **kw):
    """A figure with the shared size rules: 6x4 in for one panel, PANEL per panel otherwise."""
    setup()
    if size is None:
        size = SINGLE if nrows * ncols == 1 else (PANEL[0] * ncols, PANEL[1] * nrows)
    fig, axes = plt.subplots(nrows, ncols, figsize=size, squeeze=False, **kw)
    return fig, axes


def panel_letters(axes: Sequence, x: float = 0.0, y: float = 1.015) -> None:
    """(a), (b), ... just above the upper left corner of each axes (no titles)."""
    for k, ax in enumerate(np.ravel(axes)):
        ax.text(x, y, f"({chr(ord('a') + k)})", transform=ax.transAxes, ha="left",
                va="bottom", fontsize=10, fontweight="bold")


def p_axis(ax, nbins: int = 5) -> None:
    """x axis = pressure p of the zoom window (few ticks: the values have many digits)."""
    from matplotlib.ticker import MaxNLocator

    ax.set_xlabel(SYM["p"])
    ax.xaxis.set_major_locator(MaxNLocator(nbins))


def note(ax, text: str, *, loc: str = "center", fontsize: float = 9) -> None:
    """A short grey note on the axes for missing data ("no events in this window", ...)."""
    pos = {
        "center": (0.5, 0.5, "center", "center"),
        "lower": (0.5, 0.06, "center", "bottom"),
        "upper": (0.5, 0.94, "center", "top"),
        "lower right": (0.97, 0.06, "right", "bottom"),
        "upper right": (0.97, 0.94, "right", "top"),
    }[loc]
    ax.text(pos[0], pos[1], text, transform=ax.transAxes, ha=pos[2], va=pos[3],
            fontsize=fontsize, color="0.35", style="italic",
            bbox={"boxstyle": "round,pad=0.3", "fc": "white", "ec": "0.8", "alpha": 0.9})


def has_data(ax) -> bool:
    return bool(ax.lines or ax.collections or ax.patches or ax.containers)


def safe_log(ax, axis: str = "y") -> None:
    """Log scale only where positive data exist (else matplotlib warns and looks odd)."""
    vals = []
    for ln in ax.lines:
        d = ln.get_ydata() if axis == "y" else ln.get_xdata()
        d = np.asarray(d, dtype=float)
        vals.append(d[np.isfinite(d) & (d > 0)])
    for c in ax.collections:
        off = np.asarray(c.get_offsets(), dtype=float)
        if off.ndim == 2 and off.shape[0]:
            d = off[:, 1] if axis == "y" else off[:, 0]
            vals.append(d[np.isfinite(d) & (d > 0)])
    if any(v.size for v in vals):
        (ax.set_yscale if axis == "y" else ax.set_xscale)("log")
        allv = np.concatenate([v for v in vals if v.size])
        span = allv.max() / allv.min()
        if span < 20:  # under ~1 decade: ticks inside the decade, plain tick labels
            from matplotlib.ticker import LogLocator, MaxNLocator, NullFormatter, ScalarFormatter

            target = ax.yaxis if axis == "y" else ax.xaxis
            target.set_major_locator(MaxNLocator(5) if span < 4 else
                                     LogLocator(subs=(1.0, 2.0, 5.0)))
            fmt = ScalarFormatter()
            fmt.set_scientific(True)
            fmt.set_powerlimits((-3, 4))
            target.set_major_formatter(fmt)
            target.set_minor_formatter(NullFormatter())


OUTSIDE = {
    # beside the axes, top aligned
    "right": {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0},
    # above the axes, clear of the panel letter
    "top": {"loc": "lower left", "bbox_to_anchor": (0.07, 1.01), "borderaxespad": 0.0},
}


def legend(ax, *, outside: str | None = None, extra: Sequence = (), **kw) -> None:
    """Legend of the labelled artists, then `extra` (handle, label) pairs and any soft notes (see
    :func:`soft_note`).  `outside` = "right" or "top" puts it outside the axes (no data
    hidden; :func:`save` makes room for it); else `loc` (default "best") inside."""
    if outside is not None:
        kw = {**OUTSIDE[outside], **kw}
    ax._pk_legend_kw = {**getattr(ax, "_pk_legend_kw", {}), **kw}
    ax._pk_extra = [*getattr(ax, "_pk_extra", []), *extra]
    ax._pk_legend = True
    _refresh_legend(ax)


def soft_note(ax, text: str) -> None:
    """A note shown as a text-only legend entry (in the legend, wherever that is placed)."""
    ax._pk_notes = [*getattr(ax, "_pk_notes", []), text]
    _refresh_legend(ax)


def _refresh_legend(ax) -> None:
    from matplotlib.lines import Line2D

    h, lab = [], []
    if getattr(ax, "_pk_legend", False):
        h, lab = (list(v) for v in ax.get_legend_handles_labels())
        for hd, lb in getattr(ax, "_pk_extra", []):
            h.append(hd)
            lab.append(lb)
    notes = getattr(ax, "_pk_notes", [])
    h = list(h) + [Line2D([], [], ls="none")] * len(notes)
    lab = list(lab) + [rf"{t}" for t in notes]
    if not h:
        return
    kw = {"loc": "best", **getattr(ax, "_pk_legend_kw", {})}
    leg = ax.legend(h, lab, **kw)
    for txt in leg.get_texts()[len(lab) - len(notes):]:
        txt.set_color("0.35")
        txt.set_style("italic")


def save(fig, outputs: Sequence[str | Path]) -> None:
    """Tight layout, then write every output path in the format its suffix names (.pdf/.png);
    PNG at PNG_DPI."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fig.tight_layout()
    for out in outputs:
        out = Path(out)
        out.parent.mkdir(parents=True, exist_ok=True)
        fmt = out.suffix.lstrip(".").lower() or "png"
        kw = {"dpi": PNG_DPI} if fmt == "png" else {}
        fig.savefig(out, format=fmt, **kw)
    plt.close(fig)


def realisations_note(ax, tables) -> None:
    """'k realisations, one line each' in the legend when the tables hold several seeds."""
    from . import data as D

    k = D.n_realisations(tables)
    if k > 1:
        soft_note(ax, f"{k} realisations, one line each")
