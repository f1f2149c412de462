"""Table 1 of the paper from the loading branches, side by side with the paper's values."""

from __future__ import annotations

import functools
import math
from importlib import resources
from io import StringIO

import numpy as np
import pandas as pd

from packings.analysis.jamming import jamming_fraction, threshold_crossing

PAPER_LOADING_RATE = 1e-7
P_LOWS = (3e-4, 1e-3, 3e-3)  # lower ends of the phi_j fit, for the sensitivity columns


def reference_table1() -> pd.DataFrame:
    """The paper's Table 1 (shipped as package data)."""
    text = resources.files("packings").joinpath("data/table1_reference.csv").read_text()
    return pd.read_csv(StringIO(text))


@functools.cache
def reference_column(name: str) -> np.ndarray:
    """One column of the paper's Table 1 as a read-only float array, read once per process
    (the cost model asks for it for every rule's runtime request)."""
    values = reference_table1()[name].to_numpy(float)
    values.flags.writeable = False
    return values


def pz_row(series: pd.DataFrame) -> pd.Series:
    """The series row at the first crossing of p_z (the end of the loading's first stage)."""
    first = series[series["stage"] == 0]
    return first.iloc[-1]


def coordination_of_touching(i, j, n_particles: int) -> float:
    """C = 2M/N_c with N_c the particles that touch at least one other (contact-free
    particles left out): the reading of the paper's C that its Table 1 values follow."""
    i, j = np.asarray(i), np.asarray(j)
    touching = np.count_nonzero(np.bincount(np.r_[i, j].astype(np.int64),
                                            minlength=n_particles))
    return 2.0 * i.size / touching if touching else math.nan


def table1(load_series: dict[float, pd.DataFrame], loading_rate: float,
           p_low: float = 1e-3, c_touching: dict[float, float] | None = None) -> pd.DataFrame:
    """Table 1 per mu from its loading series; `c_touching`: C at p_z over the particles with
    contacts (`coordination_of_touching` of the p_z frame), a column beside C = 2M/N."""
    ref = reference_table1()
    rows = []
    for mu, s in sorted(load_series.items()):
        at = pz_row(s)
        ek_ep = float(at["ek"] / at["ep"]) if at["ep"] > 0 else float("nan")
        row = {"mu": mu, "phi_j": jamming_fraction(s["phi"], s["p_contact"], p_low,
                                                    p_stop=float(at["p"])),
               "phi_pz": float(at["phi"]), "ek_ep_pz": ek_ep, "c_pz": float(at["c"]),
               "c_pz_touching": (c_touching or {}).get(mu, math.nan)}
        for lo in P_LOWS:
            row[f"phi_j_plow{lo:g}"] = jamming_fraction(s["phi"], s["p_contact"], lo,
                                                        p_stop=float(at["p"]))
        row["phi_j_threshold1e-4"] = threshold_crossing(s["phi"], s["p_contact"], 1e-4,
                                                        p_stop=float(at["p"]))
        match = ref[np.isclose(ref["mu"].astype(float), mu)]
        if len(match):
            r = match.iloc[0]
            row.update({"ref_phi_j": r["phi_j"], "ref_phi_pz": r["phi_pz"],
                        "ref_ek_ep_pz": r["ek_ep_pz"], "ref_c_pz": r["c_pz"]})
        else:
            row.update({"ref_phi_j": math.nan, "ref_phi_pz": math.nan, "ref_ek_ep_pz": math.nan,
                        "ref_c_pz": math.nan})
        rows.append(row)
    df = pd.DataFrame(rows)
    df["d_phi_j"] = df["phi_j"] - df["ref_phi_j"]
    df["d_phi_pz"] = df["phi_pz"] - df["ref_phi_pz"]
    df["d_c_pz"] = df["c_pz"] - df["ref_c_pz"]
    df["d_c_pz_touching"] = df["c_pz_touching"] - df["ref_c_pz"]
    df["phi_pz_minus_phi_j"] = df["phi_pz"] - df["phi_j"]
    df["ref_phi_pz_minus_phi_j"] = df["ref_phi_pz"] - df["ref_phi_j"]
    # the base-line E_k/E_p scales as rate^2 (paper Sec. 4.2): compare at the paper's rate
    df["ek_ep_pz_rate_scaled"] = df["ek_ep_pz"] * (PAPER_LOADING_RATE / loading_rate) ** 2
    spread = df[[f"phi_j_plow{lo:g}" for lo in P_LOWS]]
    df["phi_j_fit_spread"] = spread.max(axis=1) - spread.min(axis=1)
    return df
