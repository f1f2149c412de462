"""Table 1: our DEM response at jamming and at p_z side by side with the paper's."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from . import data as D

# (output column, our column, paper column, difference column or None, kind)
COLUMNS = [
    ("phi_j", "phi_j", "ref_phi_j", "d_phi_j", "phi"),
    ("phi(p_z)", "phi_pz", "ref_phi_pz", "d_phi_pz", "phi"),
    ("E_k/E_p(p_z)", "ek_ep_pz", None, None, "ratio"),
    ("E_k/E_p(p_z) rate-scaled", "ek_ep_pz_rate_scaled", "ref_ek_ep_pz", None, "ratio"),
    ("C(p_z)", "c_pz", "ref_c_pz", "d_c_pz", "c"),
    ("C(p_z) of touching particles", "c_pz_touching", "ref_c_pz", "d_c_pz_touching", "c"),
    ("phi(p_z)-phi_j", "phi_pz_minus_phi_j", "ref_phi_pz_minus_phi_j", None, "phi"),
]


def _num(row: Mapping, key: str | None) -> float:
    if key is None or key not in row:
        return math.nan
    try:
        v = float(row[key])
    except (TypeError, ValueError):
        return math.nan
    return v


def _fmt(v: float, kind: str, diff: bool = False) -> str:
    if not np.isfinite(v):
        return "–"
    if kind == "ratio":
        if v == 0:
            return "0"
        e = math.floor(math.log10(abs(v)))
        return f"{v / 10**e:.2g}e{e}"
    nd = 3 if kind == "phi" else 2
    return f"{v:+.{nd}f}" if diff else f"{v:.{nd}f}"


def _mu_text(mu: float) -> str:
    if mu == 0:
        return "0"
    e = math.log10(mu)
    return f"1e{int(round(e))}" if mu < 0.01 and abs(e - round(e)) < 1e-9 else f"{mu:g}"


def side_by_side(df: pd.DataFrame) -> pd.DataFrame:
    """One row per mu: ours, paper's and difference for each Table 1 quantity."""
    rows = []
    for _, r in df.sort_values("mu").iterrows():
        rec = {"mu": float(r["mu"]),
               "n_realisations": int(_num(r, "n_realisations"))
               if np.isfinite(_num(r, "n_realisations")) else 1}
        for name, ours, ref, dcol, kind in COLUMNS:
            o, p = _num(r, ours), _num(r, ref)
            rec[f"{name} ours"] = o
            # seed-to-seed standard deviation (NaN for one realisation)
            rec[f"{name} sd"] = _num(r, f"{ours}_sd")
            if ref is None:
                continue
            rec[f"{name} paper"] = p
            if kind == "ratio":  # energy ratios: compare by their quotient
                ok = np.isfinite(o) and np.isfinite(p) and p != 0
                rec[f"{name} ratio"] = o / p if ok else math.nan
            else:
                d = _num(r, dcol)
                rec[f"{name} diff"] = d if np.isfinite(d) else o - p
        rows.append(rec)
    return pd.DataFrame(rows)


def markdown(tab: pd.DataFrame, config: Mapping | None = None) -> str:
    preset = D.cfg(config, "preset", default="?")
    rate = D.cfg(config, "loading", "strain_rate")
    p_z = D.cfg(config, "loading", "p_z", default=0.022)
    k = int(tab["n_realisations"].max()) if "n_realisations" in tab and len(tab) else 1
    lines = [
        f"# Table 1: DEM response at jamming and at p_z = {p_z:g} (preset: {preset})",
        "",
        *([f"Ours: mean ± seed-to-seed standard deviation over {k} realisations.", ""]
          if k > 1 else []),
        "Ours vs Taghizadeh et al. (2024), Table 1. 'diff' = ours - paper; for E_k/E_p the "
        "paper column is compared with ours rescaled to the paper's loading rate, "
        "x (1e-7 / rate)^2"
        + (f" (our loading rate {rate:g})" if rate is not None else "")
        + ", and (xq) gives rescaled ours / paper. Full columns: the CSV copy.",
        "",
    ]
    if len(tab) == 0:
        lines.append("_No Table 1 data (table1.csv empty)._")
        return "\n".join(lines) + "\n"
    header = ["μ"]
    for name, _o, ref, _d, kind in COLUMNS:
        tail = " ours" if ref is None else (" ours / paper (x ratio)" if kind == "ratio"
                                             else " ours / paper (diff)")
        header.append(name + tail)
    lines.append("| " + " | ".join(header) + " |")
    lines.append("|" + "|".join(["---:"] * len(header)) + "|")
    for _, r in tab.iterrows():
        cells = [_mu_text(float(r["mu"]))]
        for name, _o, ref, _d, kind in COLUMNS:
            ours = _fmt(float(r.get(f"{name} ours", math.nan)), kind)
            sd = float(r.get(f"{name} sd", math.nan))
            if np.isfinite(sd):
                ours += f" ± {_fmt(sd, kind)}"
            if ref is None:
                cells.append(ours)
                continue
            paper = _fmt(float(r.get(f"{name} paper", math.nan)), kind)
            if kind == "ratio":
                q = float(r.get(f"{name} ratio", math.nan))
                extra = f"(x{q:.2g})" if np.isfinite(q) else ""
            else:
                extra = f"({_fmt(float(r.get(f'{name} diff', math.nan)), kind, diff=True)})"
            cells.append(f"{ours} / {paper} {extra}".strip())
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def table1(table1: Sequence[str] | str, outputs: Sequence[str], config: Mapping | None = None):
    """Write the Markdown table (outputs[0]) and its CSV copy (outputs[1])."""
    paths = D.as_list(table1)
    df = pd.concat([D.read_csv(p) for p in paths], ignore_index=True) if paths else \
        pd.DataFrame()
    tab = side_by_side(df) if len(df) and "mu" in df else pd.DataFrame(columns=["mu"])
    md = markdown(tab, config)
    outs = [Path(o) for o in outputs]
    md_out = next((o for o in outs if o.suffix == ".md"), outs[0])
    csv_out = next((o for o in outs if o.suffix == ".csv"), outs[1] if len(outs) > 1 else None)
    md_out.parent.mkdir(parents=True, exist_ok=True)
    md_out.write_text(md, encoding="utf-8")
    if csv_out is not None:
        csv_out.parent.mkdir(parents=True, exist_ok=True)
        tab.to_csv(csv_out, index=False, float_format="%.6g")
