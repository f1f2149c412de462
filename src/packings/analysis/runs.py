"""Per-run tables built from run files: frames with their classical measures, topology of every
frame, and distances between consecutive frames. Orchestration only: the physics and the
topology live in packings.dem and packings.topology."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pandas as pd

from packings.analysis.contacts import contact_changes
from packings.io import (
    create_diagrams_file,
    iter_contact_frames,
    iter_frames,
    n_frames,
    read_meta,
    read_series,
)
from packings.topology import FrameTopology, distances_table, measures_table, write_diagrams


def frame_table(run: str | Path) -> pd.DataFrame:
    """One row per frame: time, strain, phi, p and energies (from the nearest series row),
    mean normal and tangential force, contact count, gained/lost contacts since the previous
    frame."""
    series = read_series(run).sort_values("step")
    rows = []
    prev = None
    n = None
    for k, fr in enumerate(iter_frames(run)):
        con = fr["contacts"]
        n = fr["x"].shape[0]
        row = {"frame": k, "step": int(fr["step"]), "t": fr["t"], "strain": fr["strain"],
               "phi_frame": fr["phi"], "n_contacts_frame": len(con),
               "fn_mean": float(con["fn"].mean()) if len(con) else 0.0,
               "ft_mean": float(con["ft"].mean()) if len(con) else 0.0}
        if prev is not None:
            row["gained"], row["lost"] = contact_changes(prev["i"], prev["j"], con["i"],
                                                         con["j"], n)
        else:
            row["gained"], row["lost"] = 0, 0
        prev = con
        rows.append(row)
    frames = pd.DataFrame(rows)
    if len(frames) and len(series):
        merged = pd.merge_asof(frames.sort_values("step"), series.drop(columns=["t", "strain"]),
                               on="step", direction="nearest")
        merged = with_energy_ratios(merged)
        return merged
    return frames


def topology_of_run(run: str | Path, diagrams_out: str | Path | None = None,
                    flag: bool = True, distances: bool = True, log=None,
                    distance: str = "exact", **metadata) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Persistence diagrams of every frame (optionally stored in `diagrams_out`), the measures
    table and (if `distances`) the consecutive-frame distance table, W2 by `distance`
    ('exact' or 'pot', see `topology.storage.distances_table`)."""
    meta = read_meta(run)
    mu = float(meta.get("mu", 0.0))
    count = n_frames(run)
    topo = []
    extra: dict[str, dict] = {"p": {}, "phi": {}, "step": {}, "fn_mean": {}}
    series = read_series(run).sort_values("step")
    h5 = create_diagrams_file(diagrams_out) if diagrams_out else None
    t0 = time.perf_counter()
    try:
        for k, fr in enumerate(iter_contact_frames(run)):
            ft = FrameTopology(fr["contacts"], mu, n_particles=fr["n_particles"],
                               flag=flag).compute()
            topo.append((k, ft))
            near = series.iloc[int(np.argmin(np.abs(series["step"].to_numpy() - fr["step"])))] \
                if len(series) else None
            extra["p"][k] = float(near["p"]) if near is not None else float("nan")
            extra["phi"][k] = fr["phi"]
            extra["step"][k] = int(fr["step"])
            # <f_n> over the loaded contacts: the force scale of the normalised networks
            extra["fn_mean"][k] = ft.networks["normal"].scale
            if h5 is not None:
                write_diagrams(h5.create_group(f"frame{k:06d}"), ft, step=int(fr["step"]),
                               phi=fr["phi"], p=extra["p"][k])
            if log is not None and (k % 50 == 0 or k == count - 1):
                print(f"topology: frame {k + 1}/{count} ({time.perf_counter() - t0:.1f} s)",
                      file=log, flush=True)
    finally:
        if h5 is not None:
            h5.close()
    measures = measures_table(topo, mu=mu, **extra, **metadata)
    dists = pd.DataFrame()
    if distances:
        t1 = time.perf_counter()
        clock: dict[str, float] = {}
        dists = distances_table(topo, distance=distance, timings=clock, mu=mu, **extra,
                                **metadata)
        if log is not None:
            print(f"distances: {len(dists)} in {time.perf_counter() - t1:.1f} s (W2 "
                  f"{clock.get('w2', 0.0):.1f} s, bottleneck {clock.get('bottleneck', 0.0):.1f} s)",
                  file=log)
    return measures, dists


def series_table(run: str | Path) -> pd.DataFrame:
    """The run's series with E_k/E_p and E_a/E_p (0 where E_p = 0)."""
    return with_energy_ratios(read_series(run))


def with_energy_ratios(df: pd.DataFrame) -> pd.DataFrame:
    """`df` with E_k/E_p and E_a/E_p added (0 where E_p = 0: no contacts, no ratio)."""
    ep = df["ep"].where(df["ep"] > 0, np.nan)
    df["ek_ep"] = (df["ek"] / ep).fillna(0.0)
    df["ea_ep"] = (df["ea"] / ep).fillna(0.0)
    return df
