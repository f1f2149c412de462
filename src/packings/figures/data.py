"""Reading the analysis tables for the figures: tolerant of empty or missing files, mu and
rate parsed from file names (``mu([^_]+)``, ``rate([^_]+)``)."""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterable, Mapping
from pathlib import Path

import numpy as np
import pandas as pd

_MU = re.compile(r"mu([^_]+)")
_RATE = re.compile(r"rate([^_]+)")
_SEED = re.compile(r"(?:^|/)seed(\d+)/")


def as_list(paths) -> list[str]:
    """A path, a list of paths, or None -> list of str."""
    if paths is None:
        return []
    if isinstance(paths, str | Path):
        return [str(paths)]
    return [str(p) for p in paths]


def _stem(path: str | Path) -> str:
    name = Path(path).name
    for suf in (".csv.gz", ".csv", ".md", ".txt"):
        if name.endswith(suf):
            return name[: -len(suf)]
    return Path(name).stem


def parse_mu(path: str | Path) -> float | None:
    m = _MU.search(_stem(path))
    if not m:
        return None
    try:
        return float(m.group(1))
    except ValueError:
        return None


def parse_rate(path: str | Path) -> float | None:
    m = _RATE.search(_stem(path))
    if not m:
        return None
    try:
        return float(m.group(1))
    except ValueError:
        return None


def parse_seed(path: str | Path) -> int | None:
    """The realisation of a per-run table: the seed of its results/<preset>/seed<S>/ folder."""
    m = _SEED.search(Path(path).as_posix())
    return int(m.group(1)) if m else None


def _with_seed(df: pd.DataFrame, path) -> pd.DataFrame:
    seed = parse_seed(path)
    return df.assign(seed=seed) if seed is not None and len(df) else df


def gaps(df: pd.DataFrame | None) -> pd.DataFrame | None:
    """The rows of every realisation (`seed` column) in turn, with an all-NaN row between
    two, so that one plotted line per mu breaks into one thin line per realisation; unchanged
    for one realisation."""
    if df is None or "seed" not in df or df["seed"].nunique() <= 1:
        return df
    parts = []
    for _, g in df.groupby("seed", sort=False):
        if parts:
            parts.append(pd.DataFrame({c: [np.nan] for c in df.columns}))
        parts.append(g)
    return pd.concat(parts, ignore_index=True)


def n_realisations(tables: Mapping) -> int:
    """How many realisations (seeds) the tables of a figure come from (1 without seeds)."""
    seeds = set()
    for df in tables.values():
        if df is not None and "seed" in df:
            seeds.update(int(s) for s in df["seed"].dropna().unique())
    return max(1, len(seeds))


def read_csv(path: str | Path | None, **kw) -> pd.DataFrame:
    """A CSV as a DataFrame; an empty DataFrame for a missing or empty file ('#' lines are
    comments)."""
    if path is None:
        return pd.DataFrame()
    p = Path(path)
    if not p.exists():
        warnings.warn(f"figures: input {p} does not exist; drawing without it", stacklevel=2)
        return pd.DataFrame()
    if p.stat().st_size == 0:
        return pd.DataFrame()
    try:
        return pd.read_csv(p, comment="#", **kw)
    except pd.errors.EmptyDataError:
        return pd.DataFrame()


def header_comment(path: str | Path | None) -> str:
    """The first '#' line of a file (without the '#'), or ''."""
    if path is None or not Path(path).exists():
        return ""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            s = line.strip()
            if s.startswith("#"):
                return s.lstrip("#").strip()
            if s:
                return ""
    return ""


def by_mu(paths) -> dict[float, pd.DataFrame]:
    """{mu: table} from files named ..._mu{mu}_...; sorted by mu. Files whose mu cannot be
    parsed use a 'mu' column if they have one. The tables of several realisations of one mu
    are concatenated, with their `seed` (see :func:`gaps`)."""
    out: dict[float, pd.DataFrame] = {}
    for p in as_list(paths):
        df = _with_seed(read_csv(p), p)
        mu = parse_mu(p)
        if mu is None and "mu" in df and len(df):
            for m, g in df.groupby("mu"):
                out[float(m)] = g.reset_index(drop=True)
            continue
        if mu is None:
            continue
        out[mu] = pd.concat([out[mu], df], ignore_index=True) if mu in out else df
    return dict(sorted(out.items()))


def by_mu_rate(paths) -> dict[tuple[float, float | None], pd.DataFrame]:
    """{(mu, rate): table} from files named ..._mu{mu}_rate{rate}_...; the tables of several
    realisations concatenated, with their `seed`."""
    out = {}
    for p in as_list(paths):
        mu = parse_mu(p)
        if mu is None:
            continue
        key, df = (mu, parse_rate(p)), _with_seed(read_csv(p), p)
        out[key] = pd.concat([out[key], df], ignore_index=True) if key in out else df
    return dict(sorted(out.items(), key=lambda kv: (kv[0][0], kv[0][1] or 0.0)))


def same(a: float | None, b: float | None) -> bool:
    if a is None or b is None:
        return a is b
    return math.isclose(float(a), float(b), rel_tol=1e-6, abs_tol=0.0)


def base_rate(keys: Iterable[tuple[float, float | None]], config: Mapping | None) -> float | None:
    """The base zoom rate: config["zoom"]["strain_rate"] when files with it exist, else the
    rate present for the most mu (ties: the slowest)."""
    keys = list(keys)
    rates = [r for _, r in keys]
    want = cfg(config, "zoom", "strain_rate")
    if want is not None and any(same(want, r) for r in rates):
        return float(want)
    counts: dict = {}
    for r in rates:
        counts[r] = counts.get(r, 0) + 1
    if not counts:
        return None
    best = max(counts.items(), key=lambda kv: (kv[1], -(kv[0] or 0.0)))
    return best[0]


def at_rate(tables: Mapping, rate: float | None) -> dict[float, pd.DataFrame]:
    """{mu: table} of the (mu, rate) tables with the given rate."""
    return {mu: df for (mu, r), df in tables.items() if same(r, rate) or rate is None}


def pick_mu(tables: Mapping[float, pd.DataFrame], want: float) -> float | None:
    """The key equal to `want`, else None."""
    for mu in tables:
        if math.isclose(mu, want, rel_tol=1e-6, abs_tol=1e-15):
            return mu
    return None


def cfg(config: Mapping | None, *keys, default=None):
    """config[k1][k2]... or default."""
    cur = config
    for k in keys:
        if not isinstance(cur, Mapping) or k not in cur:
            return default
        cur = cur[k]
    return cur


def col(df: pd.DataFrame, name: str) -> np.ndarray | None:
    """A numeric column as float array, or None when absent."""
    if df is None or name not in df:
        return None
    return pd.to_numeric(df[name], errors="coerce").to_numpy(dtype=float)


def ratio(df: pd.DataFrame, num: str, den: str, direct: str | None = None) -> np.ndarray | None:
    """df[direct] if present, else df[num]/df[den] (NaN where den <= 0)."""
    if direct is not None and direct in df:
        return col(df, direct)
    a, b = col(df, num), col(df, den)
    if a is None or b is None:
        return None
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(b > 0, a / np.where(b > 0, b, 1.0), np.nan)


def positive(y: np.ndarray | None) -> np.ndarray | None:
    """y with non-positive entries as NaN (for log axes)."""
    if y is None:
        return None
    y = np.asarray(y, dtype=float).copy()
    y[~(y > 0)] = np.nan
    return y


def window_rows(df: pd.DataFrame, config: Mapping | None, column: str = "p",
                margin: float = 0.5) -> tuple[pd.DataFrame, int]:
    """Rows of a zoom table whose `column` lies in the zoom window
    [p_z - margin dp, p_z + (1 + margin) dp], and how many were dropped.  Nothing is dropped
    when the window is unknown, the column is missing, or fewer than half the rows are inside
    (then the window does not describe these data)."""
    p_z, dp = cfg(config, "loading", "p_z"), cfg(config, "zoom", "dp")
    if df is None or len(df) == 0 or column not in df or p_z is None or dp is None:
        return df, 0
    p = col(df, column)
    keep = np.isfinite(p) & (p >= p_z - margin * dp) & (p <= p_z + (1 + margin) * dp)
    if keep.sum() < 0.5 * len(df):
        return df, 0
    return df[keep].reset_index(drop=True), int((~keep).sum())


def windowed(tables: Mapping, config: Mapping | None) -> tuple[dict, int]:
    """:func:`window_rows` applied to every table of a dict; total rows dropped."""
    out, dropped = {}, 0
    for k, df in tables.items():
        out[k], n = window_rows(df, config)
        dropped += n
    return out, dropped


def dropped_text(n: int) -> str:
    return f"{n} point{'s' if n != 1 else ''} outside the window not shown"


def loglog_fit(x, y) -> tuple[float, float]:
    """Least-squares line through (log10 x, log10 y) over the pairs with both positive and
    finite: (slope, prefactor), y ~ prefactor * x ** slope; (NaN, NaN) with fewer than two
    distinct x."""
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    lx, ly = np.log10(x[ok]), np.log10(y[ok])
    if np.unique(lx).size < 2:
        return math.nan, math.nan
    slope, icpt = np.polyfit(lx, ly, 1)
    return float(slope), float(10.0 ** icpt)


def split_events(df: pd.DataFrame | None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(events, start transients) of an events table: rows whose `kind` is 'event' and rows
    whose `kind` is 'transient'; without a `kind` column every row is an event."""
    if df is None or len(df) == 0:
        empty = pd.DataFrame() if df is None else df.iloc[0:0]
        return empty, empty
    if "kind" not in df:
        return df.reset_index(drop=True), df.iloc[0:0]
    kind = df["kind"].astype(str).str.strip().str.lower()
    return (df[kind == "event"].reset_index(drop=True),
            df[kind == "transient"].reset_index(drop=True))
