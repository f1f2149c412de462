"""Which findings of the paper a run reproduces: one row per checkable statement of the paper's
Sections 3-5 and appendices, the quantity this run gives for it, a criterion written from the
paper's words, and a verdict (`holds`, `fails`, `not resolved here`, `paper inconsistent`)
with its reason.

(a) Criterion functions (`falls_with_mu`, `power_law_slope`, `peaks_coincide`, ...): small and
    pure, each returns a :class:`Verdict` with the value it measured.
(b) Quantity functions (:data:`QUANTITIES`): what a claim measures in the run's tables
    (:class:`RunData`, read by :func:`load_inputs`), handed to its criterion.
    The registry :data:`CLAIMS` is data: `claims.yaml` beside this module declares every claim
    (statement, paper value, quantity kind and parameters, criterion and parameters, needs);
    criterion texts are written from their parameters (:data:`CRITERION_TEXT`).
(c) :func:`claims_table`, :func:`claims_markdown` and :func:`caption_rst` (the verdicts of one
    figure, included by its report caption).

Spread. Every decision is taken on +-2 sigma, where +-2 sigma is a 95 % interval: a slope, a
level or a ratio holds when its interval lies on the side the paper states, fails when it lies
on the other side, and is not resolved here when it straddles the bound. For window averages
sigma is the standard error of the window mean (seed to seed with >= 3 realisations, else batch
means of the frames, :mod:`packings.analysis.uncertainty`); for values at fixed phi or at p_z
the scatter of a loading branch about a local linear fit; for base-lines and levels the spread
of block medians of the quiet rows; sqrt(n) for counts; the event-to-event spread for decay
times. Slopes over mu are unweighted fits (:func:`_fit`). A fourth verdict, `paper
inconsistent`, says that the paper's statement contradicts its own definitions or numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from packings.analysis.uncertainty import MIN_SEEDS, decision_sigma
from packings.layout import mu_labels, realisation, realisation_dir, seeds, zoom_runs

HOLDS, FAILS, UNRESOLVED = "holds", "fails", "not resolved here"
PAPER_INCONSISTENT = "paper inconsistent"  # the paper's statement contradicts its definitions
VERDICTS = (HOLDS, FAILS, UNRESOLVED, PAPER_INCONSISTENT)
COLUMNS = ["id", "section", "figure", "statement", "quantity", "criterion", "paper", "run",
           "verdict", "why", "command", "cost", "n_realisations"]
PAPER_N = 4096
PAPER_LOADING_RATE = 1e-7
PAPER_ZOOM_RATE = 1e-8
PAPER_SLOW_RATES = (1e-8, 1e-9)
LN10 = math.log(10.0)


# ---------------------------------------------------------------------------------------------
# (a) criterion functions
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Verdict:
    """Outcome of a criterion: the verdict, the value measured (text) and, unless it holds,
    why."""

    verdict: str
    value: str
    why: str = ""


def _g(x) -> str:
    try:
        x = float(x)
    except (TypeError, ValueError):
        return "nan"
    if not math.isfinite(x):
        return "inf" if x == math.inf else "nan"
    return f"{x:.3g}"


def _mu_text(mu: float) -> str:
    return "0" if mu == 0 else f"{mu:g}"


def _sig(sigma, n: int) -> np.ndarray:
    if sigma is None:
        return np.full(n, np.nan)
    s = np.asarray(sigma, dtype=float).ravel()
    return np.full(n, float(s[0])) if s.size == 1 else s.astype(float)


def _to_log(y: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """log10 of y (NaN where y <= 0) and the propagated sigma."""
    ok = np.isfinite(y) & (y > 0)
    ly = np.log10(np.where(ok, y, 1.0))
    ly[~ok] = np.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        ls = np.where(ok, s / (np.where(ok, y, 1.0) * LN10), np.nan)
    return ly, ls


def _prepare(x, y, sigma=None, log=False):
    """Finite (x, y, sigma) sorted by x; y and sigma in log10 when `log`."""
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    s = _sig(sigma, y.size)
    if log:
        y, s = _to_log(y, s)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y, s = x[ok], y[ok], s[ok]
    order = np.argsort(x, kind="stable")
    return x[order], y[order], s[order]


def _fit(x: np.ndarray, y: np.ndarray, s: np.ndarray) -> tuple[float, float, float]:
    """Straight line y(x), unweighted so that no single precise point decides the slope:
    slope, its error and the residual standard deviation. The error is the larger of the
    residuals' standard error (as a decision sigma with n - 2 degrees of freedom, so that
    +-2 of it is a 95 % interval with few points) and the points' own sigma propagated
    through the fit (where every sigma is known)."""
    n = x.size
    if n < 2 or np.unique(x).size < 2:
        return math.nan, math.nan, math.nan
    xm, ym = float(x.mean()), float(y.mean())
    sxx = float(np.sum((x - xm) ** 2))
    slope = float(np.sum((x - xm) * (y - ym)) / sxx)
    res = y - ym - slope * (x - xm)
    sd = math.sqrt(float(np.sum(res ** 2)) / (n - 2)) if n > 2 else math.nan
    from_residuals = decision_sigma(sd / math.sqrt(sxx), n - 2) if n > 2 else math.nan
    known = bool(np.all(np.isfinite(s) & (s > 0)))
    from_points = math.sqrt(float(np.sum((x - xm) ** 2 * s ** 2))) / sxx if known else math.nan
    errors = [e for e in (from_residuals, from_points) if math.isfinite(e)]
    return slope, (max(errors) if errors else math.nan), sd


def _interval(lo: float, hi: float, a: float, b: float) -> str:
    """[lo, hi] against the band [a, b]: inside holds, disjoint fails, else not resolved."""
    if lo >= a and hi <= b:
        return HOLDS
    if hi < a or lo > b:
        return FAILS
    return UNRESOLVED


def combine(parts: Sequence[Verdict], labels: Sequence[str] | None = None) -> Verdict:
    """All parts must hold; one failing part fails the whole; otherwise not resolved."""
    labels = list(labels) if labels is not None else [""] * len(parts)
    value = "; ".join(f"{lab}{p.value}" for lab, p in zip(labels, parts, strict=True))
    if any(p.verdict == FAILS for p in parts):
        why = "; ".join(f"{lab}{p.why}" for lab, p in zip(labels, parts, strict=True)
                        if p.verdict == FAILS)
        return Verdict(FAILS, value, why)
    if parts and all(p.verdict == HOLDS for p in parts):
        return Verdict(HOLDS, value)
    why = "; ".join(f"{lab}{p.why}" for lab, p in zip(labels, parts, strict=True)
                    if p.verdict == UNRESOLVED)
    return Verdict(UNRESOLVED, value, why or "no data")


def mu_axis(mu) -> np.ndarray:
    """log10 mu, with mu = 0 placed one decade below the smallest positive mu."""
    mu = np.asarray(mu, dtype=float)
    pos = mu[mu > 0]
    zero_at = float(np.log10(pos.min())) - 1.0 if pos.size else 0.0
    return np.where(mu > 0, np.log10(np.where(mu > 0, mu, 1.0)), zero_at)


def _trend(mu, values, sigma, sign: int, log: bool) -> Verdict:
    mu = np.asarray(mu, dtype=float).ravel()
    y = np.asarray(values, dtype=float).ravel()
    s = _sig(sigma, y.size)
    if log:
        y, s = _to_log(y, s)
    ok = np.isfinite(mu) & np.isfinite(y)
    order = np.argsort(mu[ok], kind="stable")
    m, y, s = mu[ok][order], y[ok][order], s[ok][order]
    x = mu_axis(m)
    if y.size < 3:
        return Verdict(UNRESOLVED, f"{y.size} finite value(s)",
                       f"a trend with mu needs at least 3 values of mu, this run gives {y.size}")
    slope, se, sd = _fit(x, y, s)
    unit = "log10 units" if log else "units"
    value = f"slope {slope:+.3g} +- {2 * se:.2g} ({unit} per decade of mu, 2 sigma)"
    if not math.isfinite(se):
        return Verdict(UNRESOLVED, value, "no spread to judge the slope")
    ss = s if bool(np.all(np.isfinite(s) & (s > 0))) else np.full(s.shape, sd)
    against = []
    for i in range(y.size - 1):
        tol = 2.0 * math.hypot(ss[i], ss[i + 1])
        if math.isfinite(tol) and sign * (y[i + 1] - y[i]) < -tol:
            against.append(f"{_mu_text(m[i])} -> {_mu_text(m[i + 1])}")
    word = "rise" if sign < 0 else "fall"
    if against:
        return Verdict(FAILS, value, f"the step(s) mu = {', '.join(against)} {word} by more "
                       "than 2 sigma")
    if sign * slope - 2 * se > 0:
        return Verdict(HOLDS, value)
    if sign * slope + 2 * se < 0:
        return Verdict(FAILS, value, "the fitted slope has the opposite sign beyond 2 sigma")
    return Verdict(UNRESOLVED, value, f"the fitted slope is within 2 sigma ({2 * se:.2g}) of "
                   "zero: the change across mu is inside this run's spread")


def falls_with_mu(mu, values, sigma=None, log: bool = False) -> Verdict:
    """Falls with mu: the slope of an unweighted fit against log10 mu (:func:`_fit`; mu = 0 a
    decade below the smallest mu) below zero by more than 2 sigma, and no step between
    neighbouring mu rising by more than 2 sigma of the two points."""
    return _trend(mu, values, sigma, -1, log)


def rises_with_mu(mu, values, sigma=None, log: bool = False) -> Verdict:
    """Rises with mu: as :func:`falls_with_mu` with the signs exchanged."""
    return _trend(mu, values, sigma, +1, log)


CONSTANT_P = 0.01  # chi-square p-value below which the values differ beyond their sigma
CONSTANT_RESOLUTION = 0.25  # relative 2-sigma above which "constant" cannot be told apart


def constant_with_mu(mu, values, sigma, log: bool = False) -> Verdict:
    """Constant within the errors: the chi-square of the values about their weighted mean
    (n - 1 degrees of freedom) has p >= :data:`CONSTANT_P`; fails below. Not resolved where
    the median 2 sigma exceeds :data:`CONSTANT_RESOLUTION` of the values (log10 units with
    `log`): errors that wide would call a change of that size constant. One test for all the
    values, so that more values of mu do not make a constant quantity fail by chance."""
    mu = np.asarray(mu, dtype=float).ravel()
    v = np.asarray(values, dtype=float).ravel()
    s = _sig(sigma, v.size)
    ok = np.isfinite(v) & np.isfinite(s) & (s > 0)
    if log:
        ok &= v > 0
    if ok.sum() < 2:
        return Verdict(UNRESOLVED, f"{int(ok.sum())} value(s) with a spread",
                       "constancy needs at least 2 values of mu with a spread")
    y, ys = (_to_log(v[ok], s[ok]) if log else (v[ok], s[ok]))
    w = 1.0 / ys ** 2
    mean = float(np.sum(w * y) / np.sum(w))
    dev = np.abs(y - mean) / ys
    chi2 = float(np.sum(dev ** 2))
    p = float(stats.chi2.sf(chi2, y.size - 1))
    k = int(np.argmax(dev))
    centre = 10 ** mean if log else mean
    rel = float(np.median(2 * ys)) if log else float(np.median(2 * ys / np.abs(y)))
    value = (f"{_g(v[ok].min())} to {_g(v[ok].max())}, mean {_g(centre)}, chi2 {chi2:.3g} for "
             f"{y.size - 1} dof (p = {p:.2g}), largest deviation {dev[k]:.2g} sigma "
             f"(mu = {_mu_text(mu[ok][k])})")
    if p < CONSTANT_P:
        return Verdict(FAILS, value, f"the values differ beyond their errors (p = {p:.2g} < "
                       f"{CONSTANT_P:g}); mu = {_mu_text(mu[ok][k])} lies {dev[k]:.2g} sigma "
                       "from the mean")
    if rel > CONSTANT_RESOLUTION:
        return Verdict(UNRESOLVED, value, f"the 2-sigma errors ({rel:.2g} of the values) are too "
                       f"wide to tell constancy from a change of {CONSTANT_RESOLUTION:.0%}")
    return Verdict(HOLDS, value)


def _split(mu, values, sigma, knee: float):
    mu = np.asarray(mu, dtype=float).ravel()
    v = np.asarray(values, dtype=float).ravel()
    s = _sig(sigma, v.size)
    low = (mu > 0) & (mu <= knee * (1 + 1e-9))
    high = mu >= knee * (1 - 1e-9)
    return (mu[low], v[low], s[low]), (mu[high], v[high], s[high])


def rises_then_flat(mu, values, sigma, knee: float = 0.3, log: bool = False) -> Verdict:
    """Rises with mu up to `knee` (:func:`rises_with_mu` on 0 < mu <= knee), then constant
    (:func:`constant_with_mu` on mu >= knee)."""
    low, high = _split(mu, values, sigma, knee)
    return combine([rises_with_mu(*low, log=log), constant_with_mu(*high, log=log)],
                   [f"mu <= {knee:g}: ", f"mu >= {knee:g}: "])


def falls_then_flat(mu, values, sigma, knee: float = 0.3, log: bool = False) -> Verdict:
    """Falls with mu up to `knee`, then constant (as :func:`rises_then_flat`)."""
    low, high = _split(mu, values, sigma, knee)
    return combine([falls_with_mu(*low, log=log), constant_with_mu(*high, log=log)],
                   [f"mu <= {knee:g}: ", f"mu >= {knee:g}: "])


def constant_within(values, target: float, tol: float, sigma=None,
                    labels: Sequence[str] | None = None) -> Verdict:
    """Every value +- 2 sigma inside target +- tol (one straddling the band: not resolved)."""
    v = np.asarray(values, dtype=float).ravel()
    s = np.nan_to_num(_sig(sigma, v.size), nan=0.0)
    labels = list(labels) if labels is not None else [str(i) for i in range(v.size)]
    ok = np.isfinite(v)
    if not ok.any():
        return Verdict(UNRESOLVED, "no finite value", "no finite value")
    out = {k: [] for k in VERDICTS}
    for x, e, lab in zip(v[ok], s[ok], np.asarray(labels, dtype=object)[ok], strict=True):
        out[_interval(x - 2 * e, x + 2 * e, target - tol, target + tol)].append(str(lab))
    value = (f"{_g(v[ok].min())} to {_g(v[ok].max())} (2 sigma up to {_g(2 * s[ok].max())})"
             if ok.sum() > 1 else f"{_g(v[ok][0])} +- {_g(2 * s[ok][0])}")
    if out[FAILS]:
        return Verdict(FAILS, value, f"outside {target:g} +- {tol:g} beyond 2 sigma: "
                       + ", ".join(out[FAILS]))
    if out[UNRESOLVED]:
        return Verdict(UNRESOLVED, value, f"the 2-sigma interval straddles the band "
                       f"{target:g} +- {tol:g}: " + ", ".join(out[UNRESOLVED]))
    return Verdict(HOLDS, value)


def within_factor(value: float, target: float, factor: float, sigma: float | None = None
                  ) -> Verdict:
    """value +- 2 sigma inside [target / factor, target x factor]."""
    v = float(value)
    s = 0.0 if sigma is None or not math.isfinite(float(sigma)) else float(sigma)
    if not math.isfinite(v):
        return Verdict(UNRESOLVED, "nan", "no finite value")
    text = f"{_g(v)} +- {_g(2 * s)}"
    verdict = _interval(v - 2 * s, v + 2 * s, target / factor, target * factor)
    why = {HOLDS: "", FAILS: f"outside {target:g} within a factor {factor:g}",
           UNRESOLVED: f"the 2-sigma interval straddles a bound of {target:g} x/ {factor:g}"}
    return Verdict(verdict, text, why[verdict])


def slope_between(x, y, lo: float, hi: float, sigma=None) -> Verdict:
    """Log-log slope of y(x) with its 2-sigma interval inside [lo, hi] (sigma of y; the
    unweighted fit of :func:`_fit`; two points need a sigma)."""
    x = np.asarray(x, dtype=float).ravel()
    lx = np.log10(np.where(x > 0, x, np.nan))
    lx, ly, ls = _prepare(lx, y, sigma, log=True)
    if ly.size < 2:
        return Verdict(UNRESOLVED, f"{ly.size} point(s)",
                       f"a slope needs at least 2 points, this run gives {ly.size}")
    slope, se, _ = _fit(lx, ly, ls)
    if not math.isfinite(se):
        return Verdict(UNRESOLVED, f"slope {slope:.3g} from {ly.size} points",
                       "two points without a spread: no error on the slope")
    value = f"slope {slope:.3g} +- {2 * se:.2g} (2 sigma, {ly.size} points)"
    verdict = _interval(slope - 2 * se, slope + 2 * se, lo, hi)
    why = {HOLDS: "", FAILS: f"outside [{lo:g}, {hi:g}] beyond 2 sigma",
           UNRESOLVED: f"the 2-sigma interval straddles a bound of [{lo:g}, {hi:g}]"}
    return Verdict(verdict, value, why[verdict])


def power_law_slope(x, y, expect: float, tol: float, sigma=None) -> Verdict:
    """y ~ x^expect: the log-log slope inside expect +- tol (:func:`slope_between`)."""
    return slope_between(x, y, expect - tol, expect + tol, sigma)


def ratio_at_least(a: float, b: float, factor: float) -> Verdict:
    """a / b >= factor (a > 0 = b counts as an infinite ratio)."""
    a, b = float(a), float(b)
    if not (math.isfinite(a) and math.isfinite(b)) or a < 0 or b < 0 or (a == 0 and b == 0):
        return Verdict(UNRESOLVED, f"{_g(a)} / {_g(b)}", "no finite positive pair to compare")
    r = math.inf if b == 0 else a / b
    value = f"{_g(a)} / {_g(b)} = {_g(r)}"
    if r >= factor:
        return Verdict(HOLDS, value)
    return Verdict(FAILS, value, f"the ratio is below {factor:g}")


def count_between(n: float, lo: int, hi: int) -> Verdict:
    """lo <= n <= hi."""
    n = float(n)
    if not math.isfinite(n):
        return Verdict(UNRESOLVED, "nan", "no count")
    if lo <= n <= hi:
        return Verdict(HOLDS, f"{n:g}")
    return Verdict(FAILS, f"{n:g}", f"outside {lo} to {hi}")


def positive_mean(values) -> Verdict:
    """Mean above zero by more than 2 standard errors (at least 5 values)."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v)]
    if v.size < 5:
        return Verdict(UNRESOLVED, f"{v.size} value(s)", "fewer than 5 values")
    m, se = float(v.mean()), float(v.std(ddof=1)) / math.sqrt(v.size)
    value = f"mean {_g(m)} +- {_g(2 * se)} (2 sigma, {v.size} values)"
    if m - 2 * se > 0:
        return Verdict(HOLDS, value)
    if m + 2 * se < 0:
        return Verdict(FAILS, value, "the mean is negative beyond 2 sigma")
    return Verdict(UNRESOLVED, value, "the mean is within 2 sigma of zero")


def collapses(values, factor: float) -> Verdict:
    """The curves collapse: largest over smallest positive value at most `factor`."""
    v = np.asarray(values, dtype=float).ravel()
    v = v[np.isfinite(v) & (v > 0)]
    if v.size < 2:
        return Verdict(UNRESOLVED, f"{v.size} value(s)", "fewer than 2 values")
    r = float(v.max() / v.min())
    if r <= factor:
        return Verdict(HOLDS, f"max/min = {_g(r)}")
    return Verdict(FAILS, f"max/min = {_g(r)}", f"spread larger than a factor {factor:g}")


def peaks_coincide(runs: Iterable[Sequence], quantile: float = 0.9,
                   min_fraction: float = 2 / 3) -> Verdict:
    """Events are captured by a distance series: for each event, the largest distance among the
    frame pairs overlapping it exceeds the `quantile` of the pairs outside every event; holds
    when at least `min_fraction` of the events do.

    `runs`: (pair_start, pair_end, distance, event_start, event_end) per run, in one
    coordinate (strain); runs with fewer than 5 pairs outside events are skipped."""
    hits = []
    for a, b, w, es, ee in runs:
        a, b, w = (np.asarray(z, dtype=float).ravel() for z in (a, b, w))
        es, ee = np.asarray(es, dtype=float).ravel(), np.asarray(ee, dtype=float).ravel()
        if es.size == 0 or w.size < 5:
            continue
        inside = (b[:, None] >= es[None, :]) & (a[:, None] <= ee[None, :])
        quiet = ~inside.any(axis=1) & np.isfinite(w)
        if quiet.sum() < 5:
            continue
        threshold = float(np.quantile(w[quiet], quantile))
        for k in range(es.size):
            sel = inside[:, k] & np.isfinite(w)
            if sel.any():
                hits.append(bool(w[sel].max() > threshold))
    if not hits:
        return Verdict(UNRESOLVED, "no event", "no event with frame pairs in it (and 5 outside)")
    frac = float(np.mean(hits))
    value = f"{sum(hits)} of {len(hits)} events above the {quantile:.0%} quantile of quiet pairs"
    if frac >= min_fraction:
        return Verdict(HOLDS, value)
    return Verdict(FAILS, value, f"fewer than {min_fraction:.0%} of the events")


def drops_during_events(runs: Iterable[Sequence], pre_rows: int = 20, sigmas: float = 2.0,
                        min_relative: float = 0.1, min_fraction: float = 2 / 3) -> Verdict:
    """A level drops considerably during events: the minimum within the event lies below the
    mean of the quiet rows just before it by more than `sigmas` x the row-to-row noise of the
    quiet rows and by at least `min_relative` of that mean; holds when at least
    `min_fraction` of the events do.

    `runs`: (values, event_start_rows, event_end_rows, quiet_mask) per run."""
    hits = []
    for v, starts, ends, quiet in runs:
        v = np.asarray(v, dtype=float).ravel()
        idx = np.flatnonzero(np.asarray(quiet, dtype=bool) & np.isfinite(v))
        if idx.size < 6:
            continue
        dv = np.diff(v[idx])[np.diff(idx) == 1]
        if dv.size < 5:
            continue
        noise = 1.4826 * float(np.median(np.abs(dv - np.median(dv)))) / math.sqrt(2.0)
        for s, e in zip(np.asarray(starts, int), np.asarray(ends, int), strict=True):
            pre = idx[(idx >= s - pre_rows) & (idx < s)]
            seg = v[s:max(int(e), int(s) + 1)]
            if pre.size == 0 or not np.isfinite(seg).any():
                continue
            level = float(v[pre].mean())
            drop = level - float(np.nanmin(seg))
            hits.append(bool(drop > sigmas * noise and drop >= min_relative * abs(level)))
    if not hits:
        return Verdict(UNRESOLVED, "no event", "no event with quiet rows before it")
    value = f"{sum(hits)} of {len(hits)} events with a drop"
    if np.mean(hits) >= min_fraction:
        return Verdict(HOLDS, value)
    return Verdict(FAILS, value, f"fewer than {min_fraction:.0%} of the events drop")


UNDERSHOOT_SHARE = 0.5  # "after each event": at least half the events of 0 < mu < knee


def undershoots_by_mu(mu, n_undershoots, n_events, knee: float = 0.3,
                      share: float = UNDERSHOOT_SHARE) -> Verdict:
    """Undershoots follow the events of 0 < mu < knee, none those of mu = 0 and mu > knee
    (knee itself is neither): holds when at least `share` of the events of 0 < mu < knee
    (summed) have one and no other event has; fails on an undershoot outside, or on a share
    below `share` by more than 2 binomial sigma; otherwise not resolved."""
    mu = np.asarray(mu, dtype=float).ravel()
    nu = np.nan_to_num(np.asarray(n_undershoots, dtype=float).ravel())
    ne = np.nan_to_num(np.asarray(n_events, dtype=float).ravel())
    value = ", ".join(f"mu {_mu_text(m)}: {u:g}/{e:g}" for m, u, e in
                      zip(mu, nu, ne, strict=True)) + " (undershoots/events)"
    if ne.sum() == 0:
        return Verdict(UNRESOLVED, value, "no event at any mu")
    outer = (mu == 0) | (mu > knee * (1 + 1e-9))
    mid = (mu > 0) & (mu < knee * (1 - 1e-9))
    if (nu[outer] > 0).any():
        bad = ", ".join(_mu_text(m) for m in mu[outer & (nu > 0)])
        return Verdict(FAILS, value, f"undershoots at mu = {bad}")
    events = float(ne[mid].sum())
    if events == 0:
        return Verdict(UNRESOLVED, value, f"no event for 0 < mu < {knee:g}")
    got = float(nu[mid].sum()) / events
    sigma = math.sqrt(share * (1 - share) / events)
    value += f"; share for 0 < mu < {knee:g}: {got:.2g} of {events:g} events"
    if got >= share:
        return Verdict(HOLDS, value)
    if got + 2 * sigma < share:
        return Verdict(FAILS, value, f"fewer than {share:.0%} of the events of 0 < mu < "
                       f"{knee:g} are followed by an undershoot (beyond 2 sigma)")
    return Verdict(UNRESOLVED, value, f"the share is below {share:.0%} within 2 binomial sigma "
                   f"of {events:g} events")


def undershoots_at_slow_rates(rates, n_undershoots, n_events) -> Verdict:
    """Undershoots appear for slow compression: the share of events followed by one is larger
    at the slowest rate than at the fastest."""
    r = np.asarray(rates, dtype=float).ravel()
    nu = np.nan_to_num(np.asarray(n_undershoots, dtype=float).ravel())
    ne = np.nan_to_num(np.asarray(n_events, dtype=float).ravel())
    value = ", ".join(f"rate {x:g}: {u:g}/{e:g}" for x, u, e in zip(r, nu, ne, strict=True))
    ok = ne > 0
    if ok.sum() < 2:
        return Verdict(UNRESOLVED, value or "no rate", "fewer than 2 rates with events")
    if nu[ok].sum() == 0:
        return Verdict(UNRESOLVED, value, "no undershoot at any rate")
    frac = nu[ok] / ne[ok]
    slow, fast = frac[np.argmin(r[ok])], frac[np.argmax(r[ok])]
    if slow > fast:
        return Verdict(HOLDS, value)
    return Verdict(FAILS, value, "undershoots at the fastest rate at least as often as at the "
                   "slowest")


def at_or_above_baseline(values, baselines, depth: float, labels: Sequence[str] | None = None
                         ) -> Verdict:
    """Two statements of the paper agree: each value at or above its base-line up to a factor
    `depth` (value / base-line >= 1 / depth); below it the paper is inconsistent."""
    v = np.asarray(values, dtype=float).ravel()
    b = np.asarray(baselines, dtype=float).ravel()
    labels = list(labels) if labels is not None else [str(i) for i in range(v.size)]
    ok = np.isfinite(v) & np.isfinite(b) & (b > 0)
    if not ok.any():
        return Verdict(UNRESOLVED, "no finite pair", "no value with a base-line")
    r = v[ok] / b[ok]
    lab = np.asarray(labels, dtype=object)[ok]
    value = "; ".join(f"{x}: {_g(a)} / {_g(c)} = {_g(q)}" for x, a, c, q in
                      zip(lab, v[ok], b[ok], r, strict=True))
    low = r < 1.0 / depth
    if low.any():
        return Verdict(PAPER_INCONSISTENT, value, "; ".join(
            f"{x}: {_g(1 / q)}x below its base-line" for x, q in zip(lab[low], r[low],
                                                                      strict=True)))
    return Verdict(HOLDS, value)


CRITERIA: dict[str, Callable[..., Verdict]] = {f.__name__: f for f in (
    falls_with_mu, rises_with_mu, constant_with_mu, rises_then_flat, falls_then_flat,
    constant_within, within_factor, slope_between, power_law_slope, ratio_at_least,
    count_between, positive_mean, collapses, peaks_coincide, drops_during_events,
    undershoots_by_mu, undershoots_at_slow_rates, at_or_above_baseline)}


# ---------------------------------------------------------------------------------------------
# the run's tables
# ---------------------------------------------------------------------------------------------

class Unresolved(Exception):
    """A claim cannot be decided from this run's tables (message: why)."""

    data = True  # too few data (the rate, size or frame spacing of the run is the reason)


class Missing(Unresolved):
    """An input table or column is absent."""

    data = False


ZOOM_KINDS = ("series", "frames", "events", "summary", "measures", "distances")
_SUFFIX = {"series": "series", "frames": "frames", "events": "events",
           "summary": "event_summary", "measures": "measures", "distances": "distances"}


# tables of one realisation: a claim that reads them rests on that realisation only
PER_RUN_TABLES = frozenset({"load_series", "load_measures", "zoom", "event_particles"})


@dataclass
class RunData:
    """The analysis tables of a run (None / absent keys where a file is missing): the per-run
    tables of its first realisation, the tables over all realisations (`table1`, `window`,
    `event_counts`), and every realisation's own tables in `per_seed`.

    Reading a per-run table is recorded in `touched`, so that a claim's verdict can say how
    many realisations it rests on."""

    config: dict
    table1: pd.DataFrame | None = None
    load_series: dict = field(default_factory=dict)  # mu -> DataFrame
    load_measures: dict = field(default_factory=dict)  # mu -> DataFrame
    zoom: dict = field(default_factory=dict)  # (mu, rate) -> {kind: DataFrame}
    window: pd.DataFrame | None = None
    event_particles: pd.DataFrame | None = None
    notes: dict = field(default_factory=dict)  # cost-model sentences, see cost_notes
    event_counts: pd.DataFrame | None = None  # analysis/event_counts.csv
    per_seed: dict = field(default_factory=dict)  # seed -> RunData of that realisation
    touched: set = field(default_factory=set)

    def __getattribute__(self, name):
        if name in PER_RUN_TABLES:
            object.__getattribute__(self, "touched").add(name)
        return object.__getattribute__(self, name)

    @property
    def n_realisations(self) -> int:
        return max(1, len(self.per_seed))

    @property
    def n(self) -> int:
        return int(self.config.get("particles", {}).get("count", 0))

    @property
    def zoom_rate(self) -> float:
        return float(self.config["zoom"]["strain_rate"])

    @property
    def p_z(self) -> float:
        return float(self.config.get("loading", {}).get("p_z", 0.022))

    def run(self, mu: float, rate: float | None = None) -> dict:
        """Tables of the zoom run (mu, rate); rate defaults to the zoom rate; {} if absent."""
        rate = self.zoom_rate if rate is None else rate
        for (m, r), tables in self.zoom.items():
            if math.isclose(m, mu, rel_tol=1e-9, abs_tol=1e-15) and math.isclose(r, rate):
                return tables
        return {}

    def runs_at(self, rate: float | None = None) -> list[tuple[float, dict]]:
        rate = self.zoom_rate if rate is None else rate
        return sorted((m, t) for (m, r), t in self.zoom.items() if math.isclose(r, rate))

    def rates(self, mu: float) -> list[float]:
        return sorted(r for (m, r) in self.zoom if math.isclose(m, mu))


def _seed_paths(config: Mapping, folder: str) -> dict[str, list[str]]:
    a = f"{folder}/analysis"
    mus = mu_labels(config)
    zr = f"{float(config['zoom']['strain_rate']):g}"
    out = {"load_series": [f"{a}/load_mu{m}_series.csv" for m in mus],
           "load_measures": [f"{a}/load_mu{m}_measures.csv" for m in mus]}
    for kind in ZOOM_KINDS:
        out[f"zoom_{kind}"] = [f"{a}/zoom_mu{m}_rate{r}_{_SUFFIX[kind]}.csv"
                               for m, r in zoom_runs(config)
                               if kind not in ("measures", "distances") or r == zr]
    has01 = any(math.isclose(float(m), 0.1) for m in config["mu"])
    out["event_particles"] = [f"{a}/event_particles.csv"] if has01 else []
    return out


def input_paths(config: Mapping, results: str | Path) -> dict[str, list[str]]:
    """The analysis tables the claims read, by kind (the claims rule's inputs): the tables
    over the realisations in results/<preset>/analysis/, and every realisation's own in
    results/<preset>/seed<S>/analysis/."""
    a = f"{results}/analysis"
    out = {"table1": [f"{a}/table1.csv"], "window": [f"{a}/window_averages.csv"],
           "event_counts": [f"{a}/event_counts.csv"]}
    for seed in seeds(config):
        for kind, paths in _seed_paths(realisation(config, seed),
                                       realisation_dir(results, seed)).items():
            out.setdefault(kind, []).extend(paths)
    return out


def _read(path: str | Path) -> pd.DataFrame | None:
    try:
        df = pd.read_csv(path, comment="#")
    except (OSError, ValueError, pd.errors.ParserError):
        return None
    return df


def _load_realisation(config: Mapping, folder: str, data: RunData) -> RunData:
    a = f"{folder}/analysis"
    for m in mu_labels(config):
        for kind, store in (("series", data.load_series), ("measures", data.load_measures)):
            df = _read(f"{a}/load_mu{m}_{kind}.csv")
            if df is not None:
                store[float(m)] = df
    for m, r in zoom_runs(config):
        tables = {}
        for kind in ZOOM_KINDS:
            df = _read(f"{a}/zoom_mu{m}_rate{r}_{_SUFFIX[kind]}.csv")
            if df is not None:
                tables[kind] = df
        if tables:
            data.zoom[(float(m), float(r))] = tables
    if any(math.isclose(float(m), 0.1) for m in config["mu"]):
        data.event_particles = _read(f"{a}/event_particles.csv")
    data.touched.clear()
    return data


def load_inputs(config: Mapping, results: str | Path, notes: Mapping | None = None) -> RunData:
    """Every table of :func:`input_paths` that exists and parses: the first realisation's
    per-run tables at the top, each realisation's in `per_seed`."""
    listed = seeds(config)
    data = RunData(config=dict(config), notes=dict(notes or {}))
    _load_realisation(realisation(config, listed[0]), realisation_dir(results, listed[0]), data)
    data.table1 = _read(f"{results}/analysis/table1.csv")
    data.window = _read(f"{results}/analysis/window_averages.csv")
    data.event_counts = _read(f"{results}/analysis/event_counts.csv")
    # the first realisation's tables also as a realisation of its own, whose reads (summed
    # over every realisation) do not count as reading the first alone
    per_seed = {listed[0]: replace(data, per_seed={}, touched=set())}
    for seed in listed[1:]:
        per_seed[seed] = _load_realisation(realisation(config, seed),
                                           realisation_dir(results, seed),
                                           RunData(config=dict(config)))
    data.per_seed = per_seed
    data.touched.clear()
    return data


# ---------------------------------------------------------------------------------------------
# quantities computed from the tables
# ---------------------------------------------------------------------------------------------

def _col(df: pd.DataFrame | None, name: str, what: str) -> np.ndarray:
    if df is None:
        raise Missing(f"{what} is missing")
    if name not in df:
        raise Missing(f"{what} has no column {name}")
    return pd.to_numeric(df[name], errors="coerce").to_numpy(float)


def _events(tables: Mapping, kind: str = "event") -> pd.DataFrame:
    ev = tables.get("events")
    if ev is None or not len(ev):
        return pd.DataFrame(columns=["kind", "start", "end"])
    if "kind" not in ev:
        return ev if kind == "event" else ev.iloc[0:0]
    return ev[ev["kind"].astype(str).str.strip().str.lower() == kind].reset_index(drop=True)


def _quiet(n: int, events: pd.DataFrame | None) -> np.ndarray:
    """Rows outside every episode (events and the start transient)."""
    quiet = np.ones(n, dtype=bool)
    if events is not None and len(events) and {"start", "end"} <= set(events.columns):
        for a, b in zip(events["start"], events["end"], strict=True):
            if np.isfinite(a) and np.isfinite(b):
                quiet[max(int(a), 0):max(int(b), int(a) + 1)] = False
    return quiet


def _baseline(tables: Mapping, column: str, log: bool = True, blocks: int = 8,
              min_rows: int = 20) -> tuple[float, float]:
    """Median of `column` over the quiet rows of a zoom series and its sigma (spread of the
    medians of `blocks` consecutive blocks / sqrt(blocks)); NaN with fewer than `min_rows`."""
    s = tables.get("series")
    if s is None:
        return math.nan, math.nan
    if column == "ek_ea":
        ek, ea = _col(s, "ek", "series"), _col(s, "ea", "series")
        with np.errstate(divide="ignore", invalid="ignore"):
            v = np.where(ea > 0, ek / ea, np.nan)
    elif column in s:
        v = pd.to_numeric(s[column], errors="coerce").to_numpy(float)
    else:
        return math.nan, math.nan
    ok = _quiet(len(s), tables.get("events")) & np.isfinite(v)
    if log:
        ok &= v > 0
    if ok.sum() < min_rows:
        return math.nan, math.nan
    y = np.log10(v[ok]) if log else v[ok]
    meds = np.array([np.median(p) for p in np.array_split(y, blocks)])
    centre, spread = float(np.median(y)), float(meds.std(ddof=1) / math.sqrt(blocks))
    if log:
        return 10 ** centre, 10 ** centre * LN10 * spread
    return centre, spread


def _counts(tables: Mapping) -> tuple[float, float]:
    """(events, undershoots) of a zoom run, from its summary or else its events table."""
    summ = tables.get("summary")
    if summ is not None and len(summ) and "n_events" in summ:
        nu = summ["n_undershoots"].iloc[0] if "n_undershoots" in summ else math.nan
        return float(summ["n_events"].iloc[0]), float(nu)
    if tables.get("events") is None:
        return math.nan, math.nan
    ev = _events(tables)
    nu = ev["undershoot"].astype(str).str.lower().isin(["true", "1"]).sum() \
        if "undershoot" in ev else math.nan
    return float(len(ev)), float(nu)


DECAY_DECADES = 1.0  # t_r is fitted over the first decade of every decay, whatever the rate


def _decay_times(tables: Mapping, factor: float = 2.0, min_rows: int = 3) -> list[float]:
    """Exponential decay times t_r of E_k/E_p after each complete event: a fit of ln E_k/E_p
    against t from the peak over the first :data:`DECAY_DECADES` of the decay, stopping
    earlier where the ratio comes within `factor` of the base-line (so that the fit window is
    the same share of every decay and never reaches the base-line's flattening)."""
    s = tables.get("series")
    ev = _events(tables)
    if s is None or not len(ev) or "t" not in s or "ek_ep" not in s:
        return []
    t, r = _col(s, "t", "series"), _col(s, "ek_ep", "series")
    out = []
    for _, e in ev.iterrows():
        if "complete" in e and str(e["complete"]).lower() not in ("true", "1", "1.0"):
            continue
        a, b = int(e["peak"]), min(int(e["end"]), len(s))
        base = float(e.get("base", math.nan))
        rr, tt = r[a:b], t[a:b]
        if not rr.size or not np.isfinite(rr[0]):
            continue
        floor = rr[0] / 10 ** DECAY_DECADES
        if math.isfinite(base) and base > 0:
            floor = max(floor, factor * base)
        below = np.flatnonzero(~(rr > floor))
        stop = below[0] if below.size else rr.size
        rr, tt = rr[:stop], tt[:stop]
        ok = np.isfinite(rr) & (rr > 0)
        if ok.sum() < min_rows:
            continue
        slope = np.polyfit(tt[ok], np.log(rr[ok]), 1)[0]
        if slope < 0:
            out.append(-1.0 / float(slope))
    return out


PLATEAU_DRIFT = 0.3  # decades between a window's halves beyond which it has no base-line


def _drift(tables: Mapping) -> float:
    """Decades from the median log10 E_k/E_p of the quiet rows of the window's first half to
    that of its second half (:func:`packings.analysis.events.settling`)."""
    from packings.analysis.events import settling

    s, ev = tables.get("series"), tables.get("events")
    if s is None or not {"strain", "ek_ep"} <= set(s.columns):
        return math.nan
    return float(settling(s, ev if ev is not None else pd.DataFrame(
        columns=["kind", "start", "end"]))["drift"])


def _local(x, y, x0: float, half: float, log: bool = True, min_rows: int = 4
           ) -> tuple[float, float]:
    """Value of y at x0 from a straight line through the rows with |x - x0| <= half (in log10
    y when `log`) and its sigma: the residual scatter of those rows (linear units)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y) & (np.abs(x - x0) <= half)
    if log:
        ok &= y > 0
    if ok.sum() < min_rows:
        return math.nan, math.nan
    yy = np.log10(y[ok]) if log else y[ok]
    coef = np.polyfit(x[ok] - x0, yy, 1)
    res = yy - np.polyval(coef, x[ok] - x0)
    sd = float(np.sqrt(np.sum(res ** 2) / (ok.sum() - 2)))
    if log:
        return 10 ** coef[1], 10 ** coef[1] * LN10 * sd
    return float(coef[1]), sd


def _table1(d: RunData) -> pd.DataFrame:
    t = d.table1
    if t is None or "mu" not in t or not len(t):
        raise Missing("analysis/table1.csv is missing")
    return t.sort_values("mu").reset_index(drop=True)


def _pick(tables: Mapping, mu: float):
    for m, v in tables.items():
        if math.isclose(m, mu, rel_tol=1e-9, abs_tol=1e-15):
            return v
    return None


def _pz_sigma(d: RunData, mus, column: str) -> np.ndarray:
    """Scatter of a loading branch's `column` about a straight line in p over p_z +- 20 %."""
    out = []
    for mu in mus:
        s = _pick(d.load_series, mu)
        if s is None or "p" not in s or column not in s:
            out.append(math.nan)
            continue
        out.append(_local(_col(s, "p", "series"), _col(s, column, "series"), d.p_z,
                          0.2 * d.p_z, log=False)[1])
    return np.asarray(out, dtype=float)


def _phi_marks(d: RunData) -> tuple[float, float]:
    """phi above jamming for every mu (largest phi_j + 0.03) and below it (smallest - 0.03)."""
    pj = _col(_table1(d), "phi_j", "table1.csv")
    pj = pj[np.isfinite(pj)]
    if not pj.size:
        raise Missing("table1.csv has no finite phi_j")
    return float(pj.max() + 0.03), float(pj.min() - 0.03)


def _load_at_phi(d: RunData, column: str, phi0: float, half: float = 0.005,
                 source: str = "series", network: str | None = None, dim: int | None = None
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mu, value, sigma) of a loading-branch quantity at phi0 (:func:`_local`, log10)."""
    tables = d.load_series if source == "series" else d.load_measures
    if not tables:
        raise Missing(f"no loading {source} table")
    mus, vals, sigs = [], [], []
    for mu, df in sorted(tables.items()):
        if network is not None:
            if not {"network", "dim"} <= set(df.columns):
                raise Missing("loading measures have no network/dim columns")
            df = df[(df["network"] == network) & (df["dim"] == dim)]
        col = column if column in df else "total_persistence"
        v, s = _local(_col(df, "phi", source), _col(df, col, source), phi0, half)
        mus.append(mu)
        vals.append(v)
        sigs.append(s)
    vals = np.asarray(vals, dtype=float)
    if np.isfinite(vals).sum() < len(vals) and np.isfinite(vals).sum() < 3:
        raise Unresolved(f"fewer than 4 loading rows within phi = {phi0:.3f} +- {half:g} for "
                         f"{int((~np.isfinite(vals)).sum())} of {len(vals)} mu")
    return np.asarray(mus), vals, np.asarray(sigs, dtype=float)


def window_sigma(rows: pd.DataFrame, scaled: bool = False) -> np.ndarray:
    """Decision sigma of window means (rows of window_averages.csv): the seed-to-seed
    standard error where at least :data:`MIN_SEEDS` realisations give the row, else the
    batch-means error of the frames (:mod:`packings.analysis.uncertainty`)."""
    pre = "scaled_" if scaled else ""
    if f"{pre}se" not in rows:
        raise Missing("window_averages.csv has no standard errors (rerun the analysis)")
    k = _col(rows, "n_realisations", "window_averages.csv") if "n_realisations" in rows \
        else np.ones(len(rows))
    sd = _col(rows, f"{pre}sd_seeds", "window_averages.csv") if f"{pre}sd_seeds" in rows \
        else np.full(len(rows), np.nan)
    se, dof = _col(rows, f"{pre}se", "window_averages.csv"), _col(rows, "se_dof",
                                                                  "window_averages.csv")
    out = []
    for ki, sdi, sei, di in zip(k, sd, se, dof, strict=True):
        if ki >= MIN_SEEDS and math.isfinite(sdi):
            out.append(decision_sigma(sdi / math.sqrt(ki), ki - 1))
        else:
            out.append(decision_sigma(sei, di))
    return np.asarray(out, dtype=float)


def _window(d: RunData, quantity: str, scaled: bool = False, mu_min: float = 0.0,
            mu_max: float = math.inf) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mu, mean, sigma) of a window average for mu_min <= mu <= mu_max and mu > 0, sigma
    from :func:`window_sigma`."""
    w = d.window
    if w is None or not {"mu", "quantity"} <= set(w.columns):
        raise Missing("analysis/window_averages.csv is missing")
    g = w[(w["quantity"] == quantity) & (w["mu"] > 0)]
    g = g[(g["mu"] >= mu_min * (1 - 1e-9)) & (g["mu"] <= mu_max * (1 + 1e-9))]
    m = "scaled_mean" if scaled else "mean"
    if not len(g) or m not in g:
        raise Missing(f"window_averages.csv has no {quantity} rows")
    g = g.sort_values("mu")
    return (g["mu"].to_numpy(float), _col(g, m, "window_averages.csv"),
            window_sigma(g, scaled))


def _distances(d: RunData, mu: float) -> pd.DataFrame:
    dist = d.run(mu).get("distances")
    if dist is None or not {"network", "dim", "w2"} <= set(dist.columns):
        raise Missing(f"distances of mu = {_mu_text(mu)} at the zoom rate are missing")
    return dist


def _w2_by_mu(d: RunData, network: str, dim: int, stat=np.mean
              ) -> tuple[np.ndarray, np.ndarray]:
    mus, vals = [], []
    for mu, tables in d.runs_at():
        dist = tables.get("distances")
        if mu <= 0 or dist is None or "w2" not in dist:
            continue
        g = dist[(dist["network"] == network) & (dist["dim"] == dim)]["w2"].to_numpy(float)
        g = g[np.isfinite(g)]
        if g.size:
            mus.append(mu)
            vals.append(float(stat(g)))
    if not mus:
        raise Missing("no zoom distances at the zoom rate")
    return np.asarray(mus), np.asarray(vals)


# ---------------------------------------------------------------------------------------------
# (b) what each claim computes: one quantity function per kind of claims.yaml, applying the
#     claim's criterion (with the claim's parameters) to what it measured
# ---------------------------------------------------------------------------------------------

def _at(prefix: str, v: Verdict) -> Verdict:
    return Verdict(v.verdict, f"{prefix}{v.value}", v.why)


def _sigma_phi_j(t: pd.DataFrame) -> np.ndarray:
    if "phi_j_fit_spread" in t:
        return 0.5 * pd.to_numeric(t["phi_j_fit_spread"], errors="coerce").to_numpy(float)
    return np.full(len(t), np.nan)


def _pz_log_sigma(d: RunData, mus, column: str, values: np.ndarray) -> np.ndarray:
    """Linear sigma of `values` from the scatter of log10 `column` near p_z."""
    sd = []
    for mu in mus:
        s = _pick(d.load_series, mu)
        if s is None or column not in s or "p" not in s:
            sd.append(math.nan)
            continue
        v, sig = _local(_col(s, "p", "series"), _col(s, column, "series"), d.p_z, 0.2 * d.p_z)
        sd.append(sig / (v * LN10) if v > 0 else math.nan)
    return np.asarray(values, dtype=float) * LN10 * np.asarray(sd, dtype=float)


def table1_column(d: RunData, crit, column: str, sigma: str) -> Verdict:
    """A Table 1 column per mu; sigma: the phi_j fits' spread (`phi_j_fit`), the scatter of a
    loading column near p_z (`c`, `phi`) or of log10 E_k/E_p (`log_ek_ep`)."""
    t = _table1(d)
    v = _col(t, column, "table1.csv")
    if sigma == "phi_j_fit":
        s = _sigma_phi_j(t)
    elif sigma == "log_ek_ep":
        s = _pz_log_sigma(d, t["mu"], "ek_ep", v)
    else:
        s = _pz_sigma(d, t["mu"], sigma)
    return crit(t["mu"], v, sigma=s)


def table1_gap(d: RunData, crit) -> Verdict:
    t = _table1(d)
    gap = _col(t, "phi_pz", "table1.csv") - _col(t, "phi_j", "table1.csv")
    sig = np.hypot(np.nan_to_num(_sigma_phi_j(t)), np.nan_to_num(_pz_sigma(d, t["mu"], "phi")))
    return crit(gap, sigma=sig, labels=[f"mu {_mu_text(m)}" for m in t["mu"]])


def table1_c_high(d: RunData, crit, mu_min: float) -> Verdict:
    t = _table1(d)
    sel = t["mu"].to_numpy(float) >= mu_min - 1e-9
    if not sel.any():
        raise Missing(f"no mu >= {mu_min:g} in this preset")
    mus = t["mu"][sel]
    return crit(_col(t, "c_pz", "table1.csv")[sel], sigma=_pz_sigma(d, mus, "c"),
                labels=[f"mu {_mu_text(m)}" for m in mus])


def table1_against_fig4(d: RunData, crit, ek_ea) -> Verdict:
    """Table 1's E_k/E_p(p_z) against the base-line Fig. 4 implies at the paper's scale:
    (E_k/E_a)_Fig4 x E_a/E_p, with E_a/E_p at p_z from this run's loading scaled by
    (rate_paper / rate)^2 (N_paper / N)^(2/3) (E_a ~ M rate^2 L^2, E_p ~ N at fixed p)."""
    t = _table1(d)
    rate = float(d.config.get("loading", {}).get("strain_rate", math.nan))
    scale = (PAPER_LOADING_RATE / rate) ** 2 * (PAPER_N / d.n) ** (2.0 / 3.0) if d.n \
        else math.nan
    paper, base, labels = [], [], []
    for mu, ratio in ek_ea:
        s = _pick(d.load_series, mu)
        row = t[np.isclose(t["mu"].to_numpy(float), mu)]
        if s is None or not len(row) or "ref_ek_ep_pz" not in row or "ea_ep" not in s:
            continue
        ea_ep = _local(_col(s, "p", "series"), _col(s, "ea_ep", "series"), d.p_z,
                       0.2 * d.p_z)[0]
        paper.append(float(row["ref_ek_ep_pz"].iloc[0]))
        base.append(ratio * ea_ep * scale)
        labels.append(f"mu {_mu_text(mu)}")
    if not paper:
        raise Missing("table1.csv (with the paper's values) or the mu = 0 / 1 loading series")
    return _at("Table 1 / implied base-line, ", crit(paper, base, labels=labels))


PHI_A = "φ = largest φ_j + 0.03 (every μ jammed)"
PHI_B = "φ = smallest φ_j − 0.03 (every μ unjammed)"


def load_at_phi(d: RunData, crit, column: str, where: str) -> Verdict:
    above, below = _phi_marks(d)
    phi0 = above if where == "above" else below
    mu, v, s = _load_at_phi(d, column, phi0)
    return _at(f"at phi = {phi0:.3f}: ", crit(mu, v, sigma=s))


load_at_phi.text = lambda column, where: (  # type: ignore[attr-defined]
    f"{'E_k/E_p' if column == 'ek_ep' else column} per μ at "
    f"{PHI_A if where == 'above' else PHI_B}; value and σ from a straight line through log10 "
    "of the branch within ±0.005 of φ")


def _tp_at(d: RunData, network: str, dim: int, phi0: float):
    return _load_at_phi(d, "total_persistence_force", phi0, 0.01, "measures", network, dim)


def tp_at_phi(d: RunData, crit, network: str, dim: int, positive: bool = False) -> Verdict:
    phi0 = _phi_marks(d)[0]
    mu, v, s = _tp_at(d, network, dim, phi0)
    if positive:
        mu, v, s = mu[mu > 0], v[mu > 0], s[mu > 0]
    return _at(f"at phi = {phi0:.3f}: ", crit(mu, v, sigma=s))


tp_at_phi.text = lambda network, dim, positive=False: (  # type: ignore[attr-defined]
    f"TP{dim}_{network[0]} (force units) per μ{' > 0' if positive else ''} at {PHI_A}; value "
    "and σ from a line through log10 TP within ±0.01 of φ (loading frames)")


def tp_convergence(d: RunData, crit) -> Verdict:
    phi0 = _phi_marks(d)[0]
    tops = [float(np.nanmax(_col(m, "phi", "measures"))) for m in d.load_measures.values()]
    if not tops:
        raise Missing("no loading measures")
    phi_hi = min(tops) - 0.01

    def spread(v):
        v = v[np.isfinite(v) & (v > 0)]
        if v.size < 2:
            raise Unresolved("fewer than 2 mu with TP0_n at both phi")
        return float(np.log10(v.max() / v.min()))

    a = spread(_tp_at(d, "normal", 0, phi0)[1])
    b = spread(_tp_at(d, "normal", 0, phi_hi)[1])
    return _at(f"log10 max/min over mu at phi = {phi0:.3f} / at {phi_hi:.3f}: ", crit(a, b))


def _realisations(d: RunData) -> list[RunData]:
    return list(d.per_seed.values()) or [d]


def _summed_counts(d: RunData, mu: float, rate: float | None = None) -> tuple[float, float]:
    """(events, undershoots) of the zoom run (mu, rate) summed over every realisation that
    has it; NaN where none has."""
    counts = [_counts(run.run(mu, rate)) for run in _realisations(d)]
    counts = [c for c in counts if math.isfinite(c[0])]
    if not counts:
        return math.nan, math.nan
    return float(sum(c[0] for c in counts)), float(np.nansum([c[1] for c in counts]))


def _counts_by_mu(d: RunData, rate: float | None = None):
    """(mu, events, undershoots) at a rate, summed over the realisations."""
    mus = sorted({mu for run in _realisations(d) for mu, _ in run.runs_at(rate)})
    rows = [(mu, *_summed_counts(d, mu, rate)) for mu in mus]
    rows = [r for r in rows if math.isfinite(r[1])]
    if not rows:
        raise Missing("no event tables of the zoom runs")
    mu, ne, nu = (np.asarray(c, dtype=float) for c in zip(*rows, strict=True))
    return mu, ne, nu


def events_by_mu(d: RunData, crit) -> Verdict:
    mu, ne, _ = _counts_by_mu(d)
    v = crit(mu, ne, sigma=np.sqrt(np.maximum(ne, 1.0)))
    counts = ", ".join(f"{_mu_text(m)}: {n:g}" for m, n in zip(mu, ne, strict=True))
    k = d.n_realisations
    return _at(f"events{f' summed over {k} realisations' if k > 1 else ''} ({counts}); ", v)


def events_per_window(d: RunData, crit, mu: float) -> Verdict:
    n = _summed_counts(d, mu)[0]
    if not math.isfinite(n):
        raise Missing(f"no event table for mu = {_mu_text(mu)}")
    k = d.n_realisations
    v = crit(n / k)
    return _at(f"{n:g} events in {k} realisations, per window: ", v) if k > 1 else v


def _baselines(d: RunData, column: str, log: bool = True, positive: bool = False
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rows = [(mu, *_baseline(t, column, log)) for mu, t in d.runs_at()
            if (mu > 0 or not positive) and t.get("series") is not None]
    if not rows:
        raise Missing("no zoom series at the zoom rate")
    mu, v, s = (np.asarray(c, dtype=float) for c in zip(*rows, strict=True))
    if not np.isfinite(v).any():
        raise Unresolved("no zoom run has 20 quiet rows for a base-line")
    return mu, v, s


def baselines_by_mu(d: RunData, crit, column: str, plateau: bool = False, linear: bool = False,
                    positive: bool = False) -> Verdict:
    """Base-lines (medians of the quiet rows) per mu at the zoom rate; `plateau`: only the
    windows whose quiet E_k/E_p drifts at most PLATEAU_DRIFT decades; `linear`: medians of
    the values, not of their log10."""
    mu, v, s = _baselines(d, column, log=not linear, positive=positive)
    if not plateau:
        return crit(mu, v, sigma=s)
    drift = np.array([_drift(d.run(m)) for m in mu])
    flat = ~(np.abs(drift) > PLATEAU_DRIFT)
    left = [f"{_mu_text(m)} (drift {x:+.2g} decades)" for m, x in zip(mu[~flat], drift[~flat],
                                                                      strict=True)]
    v = crit(mu[flat], v[flat], sigma=s[flat])
    return _at(f"without a plateau: mu = {', '.join(left)}; ", v) if left else v


def ek_ea_baselines(d: RunData, crit, targets) -> Verdict:
    scale = (d.n / PAPER_N) ** (2.0 / 3.0) if d.n else math.nan
    parts, labels = [], []
    for mu, target in targets:
        t = d.run(mu)
        if t.get("series") is not None:
            b, s = _baseline(t, "ek_ea")
            parts.append(crit(b * scale, target=target, sigma=s * scale))
            labels.append(f"mu {_mu_text(mu)}: ")
    if not parts:
        raise Missing("no zoom run for mu = 0 or mu = 1")
    return _at(f"x (N/{PAPER_N})^(2/3) = x{scale:.3g}: ", combine(parts, labels))


def undershoots_by_mu_counts(d: RunData, crit) -> Verdict:
    mu, ne, nu = _counts_by_mu(d)
    return crit(mu, nu, ne)


def event_jumps(d: RunData, crit) -> Verdict:
    jumps = [_events(t)["jump"].to_numpy(float) for _, t in d.runs_at()
             if "jump" in _events(t)]
    jumps = np.concatenate(jumps) if jumps else np.array([])
    jumps = jumps[np.isfinite(jumps)]
    if not jumps.size:
        raise Unresolved("no event at the zoom rate")
    return _at(f"median over {jumps.size} events: ", crit(float(np.median(jumps)), 1.0))


def event_contacts(d: RunData, crit) -> Verdict:
    ep = d.event_particles
    cols = ["contacts_gained_rearrangement", "contacts_lost_rearrangement"]
    if ep is not None and len(ep) and set(cols) <= set(ep.columns):
        gained, lost = (float(ep[c].iloc[0]) for c in cols)
        return _at(f"lost / gained from frame {int(ep['frame_a'].iloc[0])} before the largest "
                   f"event to frame {int(ep['frame_peak'].iloc[0])} after its peak: ",
                   crit(lost, gained))
    if ep is not None and len(ep) and {"contacts_gained", "contacts_lost"} <= set(ep.columns):
        gained, lost = float(ep["contacts_gained"].iloc[0]), float(ep["contacts_lost"].iloc[0])
        return _at("lost / gained across the largest event: ", crit(lost, gained))
    frames = d.run(0.1).get("frames")
    if frames is None or not {"gained", "lost"} <= set(frames.columns):
        raise Missing("event_particles.csv and the mu = 0.1 frames are missing")
    if ep is not None and not len(ep) or not len(frames) or frames["lost"].max() <= 0:
        raise Unresolved("no event in the mu = 0.1 window")
    k = int(frames["lost"].to_numpy(float).argmax())
    return _at("lost / gained at the frame pair losing most: ",
               crit(float(frames["lost"].iloc[k]), float(frames["gained"].iloc[k])))


def quiet_net_gain(d: RunData, crit) -> Verdict:
    t = d.run(0.1)
    frames = t.get("frames")
    if frames is None or not {"gained", "lost", "strain"} <= set(frames.columns):
        raise Missing("frames of mu = 0.1 at the zoom rate are missing")
    strain = _col(frames, "strain", "frames")
    quiet = np.ones(len(frames), dtype=bool)
    quiet[0] = False  # the first frame has no predecessor
    ev = t.get("events")
    if ev is not None and len(ev) and {"strain_start", "strain_end"} <= set(ev.columns):
        for a, b in zip(ev["strain_start"], ev["strain_end"], strict=True):
            quiet &= ~((strain >= a) & (strain <= b))
    net = _col(frames, "gained", "frames") - _col(frames, "lost", "frames")
    return _at("net contacts gained per quiet frame: ", crit(net[quiet]))


def _rates01(d: RunData) -> list[float]:
    rates = d.rates(0.1)
    if len(rates) < 2:
        raise Unresolved(f"mu = 0.1 is compressed at {len(rates)} rate(s); a rate dependence "
                         "needs 2")
    return rates


def rate_baselines(d: RunData, crit) -> Verdict:
    rates = _rates01(d)
    b = np.array([_baseline(d.run(0.1, r), "ek_ep") for r in rates])
    drift = np.array([_drift(d.run(0.1, r)) for r in rates])
    flat = np.abs(drift) <= PLATEAU_DRIFT
    text = ", ".join(f"{r:g}: {_g(v)}" + ("" if f else f" (no plateau: drift {x:+.2g} decades)")
                     for r, v, f, x in zip(rates, b[:, 0], flat, drift, strict=True))
    rates = np.asarray(rates, dtype=float)
    return _at(f"base-lines ({text}); ", crit(rates[flat], b[flat, 0], sigma=b[flat, 1]))


def rate_decay_times(d: RunData, crit) -> Verdict:
    rates = _rates01(d)
    rows = []
    for r in rates:
        tr = np.asarray(_decay_times(d.run(0.1, r)), dtype=float)
        if tr.size:
            sd = float(np.std(np.log10(tr), ddof=1) / math.sqrt(tr.size)) if tr.size > 1 \
                else math.nan
            rows.append((r, float(np.median(tr)), sd))
    if len(rows) < 2:
        raise Unresolved(f"decay times (>= 3 rows above 2x the base-line after an event) at "
                         f"{len(rows)} of {len(rates)} rates")
    r, tr, sd = (np.asarray(c, dtype=float) for c in zip(*rows, strict=True))
    if np.isfinite(sd).any():
        sd = np.where(np.isfinite(sd), sd, np.nanmedian(sd))
    text = ", ".join(f"{x:g}: {_g(y)}" for x, y in zip(r, tr, strict=True))
    return _at(f"t_r ({text}); ", crit(r, tr, sigma=tr * LN10 * sd))


def rate_undershoots(d: RunData, crit) -> Verdict:
    rates = _rates01(d)
    counts = np.array([_summed_counts(d, 0.1, r) for r in rates], dtype=float)
    return crit(rates, counts[:, 1], counts[:, 0])


def slide_smallest_mu(d: RunData, crit) -> Verdict:
    mu, v, s = _baselines(d, "p_slide", log=False, positive=True)
    k = int(np.argmin(mu))
    return _at(f"mu = {_mu_text(mu[k])}: ", crit([v[k]], sigma=[s[k]]))


def slide_at(d: RunData, crit, mu: float) -> Verdict:
    t = d.run(mu)
    if t.get("series") is None:
        raise Missing(f"no zoom series for mu = {_mu_text(mu)}")
    v, s = _baseline(t, "p_slide", log=False)
    return crit(v, sigma=s)


def slide_drops(d: RunData, crit, mus) -> Verdict:
    runs = []
    for mu in mus:
        t = d.run(mu)
        s = t.get("series")
        if s is None or "p_slide" not in s:
            continue
        ev = _events(t)
        runs.append((_col(s, "p_slide", "series"), ev["start"].to_numpy(float).astype(int),
                     ev["end"].to_numpy(float).astype(int), _quiet(len(s), t.get("events"))))
    if not runs:
        raise Missing("no zoom series with p_slide for mu = "
                      + ", ".join(_mu_text(m) for m in mus))
    return crit(runs)


def w2_collapse(d: RunData, crit, network: str) -> Verdict:
    return combine([crit(_w2_by_mu(d, network, k)[1]) for k in (0, 1)], ["beta0: ", "beta1: "])


def w2_small_over_large(d: RunData, crit, network: str) -> Verdict:
    parts = []
    for k in (0, 1):
        mu, v = _w2_by_mu(d, network, k)
        if mu.size < 2:
            raise Unresolved("fewer than 2 mu > 0 with distances")
        parts.append(_at(f"mu {_mu_text(mu[0])} / {_mu_text(mu[-1])}: ", crit(v[0], v[-1])))
    return combine(parts, ["beta0 ", "beta1 "])


def w2_normal_over_tangential(d: RunData, crit, mu_min: float) -> Verdict:
    parts = []
    for k in (0, 1):
        mn, vn = _w2_by_mu(d, "normal", k)
        mt, vt = _w2_by_mu(d, "tangential", k)
        top = min(mn.max(), mt.max())
        if top < mu_min:
            raise Missing(f"no zoom distances for a large mu (>= {mu_min:g}; largest: {top:g})")
        parts.append(_at(f"mu {_mu_text(top)} normal / tangential: ",
                         crit(vn[np.isclose(mn, top)][0], vt[np.isclose(mt, top)][0])))
    return combine(parts, ["beta0 ", "beta1 "])


def _diagram_sizes(tables: Mapping) -> pd.DataFrame:
    """Frame pairs of a zoom run's distances with the points of both diagrams (n_a, n_b)."""
    dist, meas = tables.get("distances"), tables.get("measures")
    need = {"frame_a", "frame_b", "network", "dim", "w2", "bottleneck"}
    if dist is None or meas is None or not need <= set(dist.columns) \
            or not {"frame", "network", "dim", "n_generators"} <= set(meas.columns):
        return pd.DataFrame(columns=[*need, "n_a", "n_b"])
    n = meas[["frame", "network", "dim", "n_generators"]]
    out = dist.merge(n.rename(columns={"frame": "frame_a", "n_generators": "n_a"}),
                     on=["frame_a", "network", "dim"])
    return out.merge(n.rename(columns={"frame": "frame_b", "n_generators": "n_b"}),
                     on=["frame_b", "network", "dim"])


def w2_over_bottleneck(d: RunData, crit) -> Verdict:
    """W2 <= sqrt(2 (n_A + n_B)) x bottleneck for any two diagrams of n_A and n_B points: the
    bottleneck's optimal matching has at most n_A + n_B pairs, each of L-infinity cost at most
    the bottleneck and so of Euclidean cost at most sqrt(2) times it (to the diagonal too), and
    W2 is at most that matching's L2 cost. The paper's ratio (the criterion's factor) needs
    diagrams large enough; where even the bound at the paper's N is below it, the paper is
    inconsistent."""
    ratio_needed = float(crit.params["factor"])
    pairs = [_diagram_sizes(t) for _, t in d.runs_at()]
    pairs = pd.concat(pairs, ignore_index=True) if pairs else pd.DataFrame()
    if not len(pairs):
        raise Missing("no zoom distances with bottleneck and diagram sizes (measures)")
    w, b = pairs["w2"].to_numpy(float), pairs["bottleneck"].to_numpy(float)
    ok = np.isfinite(w) & np.isfinite(b) & (b > 0)
    pairs, ratio = pairs[ok], w[ok] / b[ok]
    bound = np.sqrt(2.0 * (pairs["n_a"].to_numpy(float) + pairs["n_b"].to_numpy(float)))
    if np.any(ratio > bound * (1 + 1e-9)):
        return Verdict(FAILS, f"{int((ratio > bound).sum())} pairs above the bound",
                       "W2/bottleneck exceeds sqrt(2 (n_A + n_B)): a distance is wrong")
    run = f"median W2/bottleneck over {ratio.size} frame pairs {_g(np.median(ratio))}"
    scale = PAPER_N / d.n if d.n else math.nan
    limits = []
    for (net, dim), g in pairs.groupby(["network", "dim"]):
        paper_bound = float(np.sqrt(2.0 * (g["n_a"] + g["n_b"]).max() * scale))
        limits.append((paper_bound, f"{net} beta{int(dim)}",
                       int(max(g["n_a"].max(), g["n_b"].max()))))
    low = [x for x in limits if x[0] < ratio_needed]
    if low:
        text = "; ".join(f"{name}: diagrams of up to {n} points here, W2/bottleneck <= "
                         f"{_g(bnd)} at N = {PAPER_N}" for bnd, name, n in low)
        return Verdict(PAPER_INCONSISTENT, f"{run}; bound at N = {PAPER_N}: {text}",
                       f"W2 <= sqrt(2 (n_A + n_B)) x bottleneck for any two diagrams (W2 with "
                       f"the Euclidean ground metric, the bottleneck with L-infinity); with the "
                       f"diagram sizes of this run scaled to N = {PAPER_N} ({text}) a ratio of "
                       f"{ratio_needed:g} or more cannot occur")
    return _at(f"{run}: ", crit(float(np.median(ratio)), 1.0))


def _pairs(d: RunData, mu: float):
    t = d.run(mu)
    dist, frames = _distances(d, mu), t.get("frames")
    if frames is None or not {"frame", "strain"} <= set(frames.columns):
        raise Missing(f"frames of mu = {_mu_text(mu)} at the zoom rate are missing")
    g = dist[(dist["network"] == "tangential") & (dist["dim"] == 0)]
    strain = dict(zip(frames["frame"].astype(int), frames["strain"].astype(float), strict=True))
    a = np.array([strain.get(int(f), np.nan) for f in g["frame_a"]])
    b = np.array([strain.get(int(f), np.nan) for f in g["frame_b"]])
    ev = _events(t)
    es = ev["strain_start"].to_numpy(float) if "strain_start" in ev else np.array([])
    ee = ev["strain_end"].to_numpy(float) if "strain_end" in ev else np.array([])
    return a, b, g["w2"].to_numpy(float), es, ee


def w2_peaks(d: RunData, crit, mus) -> Verdict:
    runs = [_pairs(d, mu) for mu in mus if d.run(mu)]
    if not runs:
        raise Missing("no zoom runs for mu = " + " or ".join(_mu_text(m) for m in mus))
    return crit(runs)


def w2_ratio(d: RunData, crit, mus) -> Verdict:
    med = []
    for mu in mus:
        g = _distances(d, mu)
        w = g[(g["network"] == "tangential") & (g["dim"] == 0)]["w2"].to_numpy(float)
        med.append(float(np.nanmedian(w)) if np.isfinite(w).any() else math.nan)
    return _at(f"median W2b0_t mu {_mu_text(mus[0])} / mu {_mu_text(mus[1])}: ",
               crit(med[0], med[1]))


WIN_SIGMA = ("σ = standard error of the window mean (seed to seed with ≥ 3 realisations, else "
             "batch means of the frames), Student-t 95 %")
_WINDOW_NAMES = {"F_n": "F_n", "F_t/mu": "F_t/μ", "W2b0_n": "W2β0_n", "W2b1_n": "W2β1_n",
                 "W2b0_t": "W2β0_t", "W2b1_t": "W2β1_t", "NG0_n": "N_G0_n", "NG1_n": "N_G1_n",
                 "NG0_t": "N_G0_t", "NG1_t": "N_G1_t"}


def window(d: RunData, crit, name: str, scaled: bool = False, mu_min: float = 0.0,
           mu_max: float = math.inf) -> Verdict:
    mu, mean, sigma = _window(d, name, scaled, mu_min, mu_max)
    return crit(mu, mean, sigma=sigma)


def _window_text(name: str, scaled: bool = False, mu_min: float = 0.0,
                 mu_max: float = math.inf) -> str:
    per = " per particle" if name[:2] in ("TP", "NG") else ""
    what = ("window average divided by C/C1 (force per particle)" if scaled
            else "window average (window_averages.csv)")
    span = (f", μ ≥ {mu_min:g}" if mu_min > 0 else "") + \
        (f", μ ≤ {mu_max:g}" if math.isfinite(mu_max) else "")
    return f"{_WINDOW_NAMES.get(name, name)}{per}, {what} per μ > 0{span}; {WIN_SIGMA}"


window.text = _window_text  # type: ignore[attr-defined]

QUANTITIES: dict[str, Callable[..., Verdict]] = {f.__name__: f for f in (
    table1_column, table1_gap, table1_c_high, table1_against_fig4, load_at_phi, tp_at_phi,
    tp_convergence, events_by_mu, events_per_window, baselines_by_mu, ek_ea_baselines,
    event_jumps, event_contacts, quiet_net_gain, rate_baselines, rate_decay_times,
    rate_undershoots, slide_smallest_mu, slide_at, slide_drops, w2_collapse,
    w2_small_over_large, w2_normal_over_tangential, w2_over_bottleneck, w2_peaks, w2_ratio,
    window)}
QUANTITIES["undershoots_by_mu"] = undershoots_by_mu_counts


# ---------------------------------------------------------------------------------------------
# the registry, read from claims.yaml
# ---------------------------------------------------------------------------------------------

FALL = ("slope of an unweighted fit against log10 μ below 0 beyond 2σ (μ = 0 a decade below "
        "the smallest μ), and no step between neighbouring μ rising beyond 2σ")
RISE = FALL.replace("below 0", "above 0").replace("rising", "falling")
CONST = (f"χ² of the values about their weighted mean with p ≥ {CONSTANT_P:g} (one test for "
         f"all μ), and 2σ narrower than {CONSTANT_RESOLUTION:.0%} of the values")


def _log(log: bool = False) -> str:
    return " (log10)" if log else ""


CRITERION_TEXT: dict[str, Callable[..., str]] = {
    "falls_with_mu": lambda log=False: FALL + _log(log),
    "rises_with_mu": lambda log=False: RISE + _log(log),
    "constant_with_mu": lambda log=False: CONST + _log(log),
    "rises_then_flat": lambda knee, log=False: f"μ ≤ {knee:g}: {RISE}; μ ≥ {knee:g}: {CONST}"
    + _log(log),
    "falls_then_flat": lambda knee, log=False: f"μ ≤ {knee:g}: {FALL}; μ ≥ {knee:g}: {CONST}"
    + _log(log),
    "constant_within": lambda target, tol: f"every value ± 2σ inside {target:g} ± {tol:g} "
    "(one straddling the band: not resolved)",
    "within_factor": lambda factor, target=None: "value ± 2σ within a factor "
    f"{factor:g} of {'the paper' if target is None else f'{target:g}'}",
    "slope_between": lambda lo, hi: f"log-log slope with its 2σ interval inside [{lo:g}, {hi:g}]",
    "power_law_slope": lambda expect, tol: "log-log slope with its 2σ interval inside "
    f"{expect:g} ± {tol:g}",
    "ratio_at_least": lambda factor: f"ratio ≥ {factor:g}",
    "count_between": lambda lo, hi: f"{lo} to {hi} events",
    "positive_mean": lambda: "mean above 0 beyond 2 standard errors",
    "collapses": lambda factor: f"largest/smallest over μ ≤ {factor:g}",
    "peaks_coincide": lambda quantile=0.9, min_fraction=2 / 3: f"at least {min_fraction:.0%} "
    f"of the events above the {quantile:.0%} quantile of the quiet pairs",
    "drops_during_events": lambda pre_rows=20, sigmas=2.0, min_relative=0.1,
    min_fraction=2 / 3: f"drop > {sigmas:g}× the row-to-row noise of the {pre_rows} quiet rows "
    f"before and ≥ {min_relative:.0%} of the level, for at least {min_fraction:.0%} of the events",
    "undershoots_by_mu": lambda knee=0.3, share=UNDERSHOOT_SHARE: f"at least {share:.0%} of the "
    f"events of 0 < μ < {knee:g} followed by an undershoot (fails below that beyond 2 binomial "
    f"σ) and none for μ = 0 or μ > {knee:g}",
    "undershoots_at_slow_rates": lambda: "a larger share at the slowest rate than at the fastest "
    "(none at any rate: not resolved)",
    "at_or_above_baseline": lambda depth: f"each ratio ≥ 1/{depth:g} (a packing lies at or above "
    "its base-line, an undershoot dips at most a few times below it); paper inconsistent below",
}


@dataclass(frozen=True)
class Criterion:
    """A criterion function of :data:`CRITERIA` with a claim's parameters; calling it applies
    them, `text` is written from them."""

    name: str
    params: Mapping = field(default_factory=dict, hash=False)
    note: str = ""

    def __call__(self, *args, **kw) -> Verdict:
        return CRITERIA[self.name](*args, **{**self.params, **kw})

    @property
    def text(self) -> str:
        return CRITERION_TEXT[self.name](**self.params) + (f"; {self.note}" if self.note else "")


@dataclass(frozen=True)
class Claim:
    """One checkable statement of the paper (an entry of claims.yaml). `figures`: the
    artefacts showing it (fig02 ..., table1); `kind` and `params`: its quantity function of
    :data:`QUANTITIES` and that function's parameters; `needs`: keys of the cost notes naming
    what the paper had that a run may lack (quoted in `why` unless the claim holds)."""

    id: str
    section: str
    figures: tuple[str, ...]
    statement: str
    quantity: str
    criterion: Criterion
    paper: str
    kind: str
    params: Mapping = field(default_factory=dict, hash=False)
    needs: tuple[str, ...] = ("zoom_rate", "size")

    @property
    def function(self) -> str:
        return self.criterion.name

    def compute(self, data: RunData) -> Verdict:
        return QUANTITIES[self.kind](data, self.criterion, **self.params)


# numbers the texts of claims.yaml may name
TEXT_CONSTANTS = {"paper_n": PAPER_N, "plateau_drift": PLATEAU_DRIFT,
                  "decay_decades": DECAY_DECADES}


def _claim(entry: Mapping) -> Claim:
    q = dict(entry["quantity"])
    kind, text = q.pop("kind"), q.pop("text", None)
    c = dict(entry["criterion"])
    name, note = c.pop("name"), c.pop("note", "")
    if kind not in QUANTITIES:
        raise ValueError(f"claims.yaml: claim {entry['id']}: quantity kind {kind!r} is not one "
                         f"of {', '.join(sorted(QUANTITIES))}")
    if name not in CRITERIA:
        raise ValueError(f"claims.yaml: claim {entry['id']}: criterion {name!r} is not one of "
                         f"{', '.join(sorted(CRITERIA))}")
    names = {**TEXT_CONSTANTS, **q, **c}
    if text is None:
        text = QUANTITIES[kind].text(**q)
    return Claim(id=str(entry["id"]), section=str(entry["section"]),
                 figures=tuple(entry["figures"]),
                 statement=str(entry["statement"]).format(**names),
                 quantity=str(text).format(**names),
                 criterion=Criterion(name, c, str(note).format(**names)),
                 paper=str(entry.get("paper", "")).format(**names), kind=kind, params=q,
                 needs=tuple(entry.get("needs", ("zoom_rate", "size"))))


def load_claims(path: str | Path | None = None) -> list[Claim]:
    """The registry: every claim of claims.yaml (beside this module unless `path`)."""
    import yaml

    path = Path(__file__).with_name("claims.yaml") if path is None else Path(path)
    return [_claim(e) for e in yaml.safe_load(Path(path).read_text())["claims"]]


CLAIMS: list[Claim] = load_claims()


# ---------------------------------------------------------------------------------------------
# (c) the table, its Markdown and the report captions
# ---------------------------------------------------------------------------------------------

def figure_text(figures: Sequence[str]) -> str:
    """('fig03', 'fig13') -> 'Figs 3, 13'; ('table1', 'fig02') -> 'Table 1, Fig. 2'."""
    tables = [f"Table {f[5:]}" for f in figures if f.startswith("table")]
    figs = [str(int(f[3:])) for f in figures if f.startswith("fig")]
    parts = tables + ([f"Fig{'s' if len(figs) > 1 else '.'} {', '.join(figs)}"] if figs else [])
    return ", ".join(parts)


def evaluate(claim: Claim, data: RunData) -> tuple[Verdict, bool]:
    """The claim's verdict on `data`, never raising; the flag says whether the run's rate and
    size notes explain a verdict other than `holds` (not for an absent input)."""
    try:
        return claim.compute(data), True
    except Missing as err:
        return Verdict(UNRESOLVED, "no data", f"{err} (written by the analysis rules)"), False
    except Unresolved as err:
        return Verdict(UNRESOLVED, "too few data", str(err)), True
    except (KeyError, ValueError, IndexError, TypeError, ZeroDivisionError, AttributeError,
            np.linalg.LinAlgError) as err:
        return Verdict(UNRESOLVED, "not computed", f"{type(err).__name__}: {err}"), False


def claims_table(inputs: RunData, claims: Sequence[Claim] | None = None,
                 commands: Mapping[str, tuple[str, str]] | None = None) -> pd.DataFrame:
    """One row per claim (:data:`COLUMNS`); `commands`: per artefact (fig07, table1), the
    command that recomputes its inputs and its predicted cost (workflow side:
    `packings.workflow.notes.claim_commands`)."""
    commands = commands or {}
    rows = []
    for c in CLAIMS if claims is None else claims:
        inputs.touched.clear()
        v, explain = evaluate(c, inputs)
        # a verdict that read one realisation's own tables rests on that one alone
        used = 1 if inputs.touched & PER_RUN_TABLES else inputs.n_realisations
        why = v.why.strip().rstrip(".")
        if v.verdict != HOLDS:
            notes = " ".join(inputs.notes[k] for k in c.needs if inputs.notes.get(k)) \
                if explain and v.verdict != PAPER_INCONSISTENT else ""
            lead = "Possible cause: " if v.verdict == FAILS else ""
            why = ". ".join(x for x in (why or "no reason recorded", lead + notes if notes
                                        else "") if x).rstrip(".") + "."
        else:
            why = ""
        rows.append({"id": c.id, "section": c.section, "figure": figure_text(c.figures),
                     "statement": c.statement, "quantity": c.quantity,
                     "criterion": f"{c.function}: {c.criterion.text}", "paper": c.paper,
                     "run": v.value, "verdict": v.verdict, "why": why,
                     "command": next((commands[f][0] for f in c.figures if f in commands), ""),
                     "cost": next((commands[f][1] for f in c.figures if f in commands), ""),
                     "n_realisations": used})
    return pd.DataFrame(rows, columns=COLUMNS)


def _md_cell(x) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def claims_markdown(df: pd.DataFrame, config: Mapping | None = None) -> str:
    """The table as Markdown, with the run's preset and the verdict counts."""
    counts = df["verdict"].value_counts()
    lines = ["# Claims of the paper checked on this run", ""]
    if config:
        lines += [f"Preset `{config.get('preset', '?')}`: N = "
                  f"{config.get('particles', {}).get('count', '?')}, loading rate "
                  f"{config.get('loading', {}).get('strain_rate', '?')}, zoom rate "
                  f"{config.get('zoom', {}).get('strain_rate', '?')} (the paper: N = "
                  f"{PAPER_N}, {PAPER_LOADING_RATE:g}, {PAPER_ZOOM_RATE:g}).", ""]
    lines += [f"{len(df)} claims: {int(counts.get(HOLDS, 0))} hold, "
              f"{int(counts.get(FAILS, 0))} fail, {int(counts.get(UNRESOLVED, 0))} not "
              f"resolved here, {int(counts.get(PAPER_INCONSISTENT, 0))} paper inconsistent.", "",
              "Each criterion was written from the paper's words before it was run on a result "
              "and decides on ±2σ, where ±2σ is a 95 % interval: for window averages the "
              "standard error of the mean, seed to seed with ≥ 3 realisations, else from batch "
              "means of the frames; the scatter of a loading branch about a local line for "
              "values at fixed φ or at p_z; block medians of the quiet rows for base-lines and "
              "levels; √n for counts (summed over the realisations). Slopes over μ are "
              "unweighted fits. `n_realisations`: the realisations a verdict rests on (1 where "
              "it reads one realisation's own series). A slope or level holds when its 2σ "
              "interval lies on the paper's side, fails when it lies on the other side, and is "
              "not resolved here when it straddles the bound; `paper inconsistent`: the "
              "paper's statement contradicts its own definitions or numbers (`why` gives the "
              "evidence). `why` also gives, from the cost model (`packings estimate`), what the "
              "paper's rate or size would cost; `command` recomputes the claim's inputs and "
              "`cost` is its predicted time on this preset.", ""]
    lines.append("| " + " | ".join(COLUMNS) + " |")
    lines.append("|" + "---|" * len(COLUMNS))
    for _, r in df.iterrows():
        lines.append("| " + " | ".join(_md_cell(r[c]) for c in COLUMNS) + " |")
    return "\n".join(lines) + "\n"


def _rst(text) -> str:
    out = str(text)
    for ch in ("\\", "*", "`", "|", "_"):
        out = out.replace(ch, "\\" + ch)
    return out


def claim_ids(figure: str) -> list[str]:
    """Ids of the claims shown by one artefact (fig04, table1, ...)."""
    return [c.id for c in CLAIMS if figure in c.figures]


def caption_rst(df: pd.DataFrame, figure: str) -> str:
    """The verdicts of one figure's claims as reStructuredText (included by its caption)."""
    rows = df[df["id"].isin(claim_ids(figure))]
    if not len(rows):
        return "No claim of the paper is checked on this figure.\n"
    lines = ["Verdicts on this run (Claims: claims.md):", ""]
    for _, r in rows.iterrows():
        lines.append(f"- **{_rst(r['id'])}** ({_rst(r['verdict'])}): {_rst(r['statement'])} "
                     f"Run: {_rst(r['run'])}.")
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------------
# what the paper's rate and size would cost (packings estimate)
# ---------------------------------------------------------------------------------------------
