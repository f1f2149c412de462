"""The accuracy-cost study of the workflow: run one knob, compare the cost model with measured
times, combine everything into `accuracy.csv` and its error-versus-cost figure."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from packings.workflow import accuracy as acc
from packings.workflow import cost


def run_knob(knob: str, config: dict, zoom_runs: list[str], out: str, log=None) -> pd.DataFrame:
    from packings.dem.runtime import limit_threads

    # as many threads as the rule was given (one): threads waiting for a core of a busy
    # machine would dominate the timings of these small systems
    limit_threads(int(config.get("threads", 1)))
    a = config["accuracy"]
    p_z = float(config["loading"]["p_z"])
    if knob == "time_step":
        df, info = acc.time_step_knob(n=a["n"], seed=a["seed"],
                                      fractions=tuple(a["time_step_fractions"]),
                                      duration=float(a["time_step_duration"]))
        if log is not None:
            print(f"measured energy-error convergence orders: {info['energy_error_orders']}",
                  file=log)
    elif knob == "loading_rate":
        df, _ = acc.loading_rate_knob(n=a["n"], seed=a["seed"], rates=tuple(a["loading_rates"]),
                                      p_z=p_z)
    elif knob == "system_size":
        df, _ = acc.system_size_knob(sizes=tuple(a["sizes"]), seeds=tuple(a["seeds"]),
                                     rate=float(a["size_rate"]), p_z=p_z)
    elif knob in ("output_interval", "distance_tolerance"):
        df = _zoom_knob(knob, config, zoom_runs[0])
    else:
        raise ValueError(f"unknown knob {knob!r}")
    df.to_csv(out, index=False)
    return df


def _zoom_knob(knob: str, config: dict, run: str) -> pd.DataFrame:
    from packings.analysis.runs import series_table
    from packings.io import iter_frames, n_frames, read_meta
    from packings.topology import FrameTopology

    a = config["accuracy"]
    mu = float(read_meta(run).get("mu", 0.0))
    count = n_frames(run)
    frames = []
    for fr in iter_frames(run):
        frames.append(FrameTopology(fr["contacts"], mu, fr["x"].shape[0]).compute())
    if knob == "output_interval":
        series = series_table(run)
        return acc.output_interval_knob(frames, series, mu, tuple(a["output_strides"]))[0]
    pairs = []
    step = max(1, (count - 1) // int(a["tolerance_pairs"]))
    for k in range(0, count - 1, step)[: int(a["tolerance_pairs"])]:
        da, db = frames[k].diagrams, frames[k + 1].diagrams
        if "normal" in da and "normal" in db:
            pairs.append((da["normal"][1], db["normal"][1]))
    return acc.distance_tolerance_knob(pairs, tuple(a["tolerance_rtols"]))[0]


def cost_model_table(config: dict, benchmarks: str | Path) -> pd.DataFrame:
    """Predicted CPU seconds of each DEM rule next to the measured wall and CPU seconds
    (Snakemake benchmark files), with their ratio."""
    rows = []
    for c in cost.rule_costs(config):
        if c.rule not in ("initial", "load", "zoom"):
            continue
        name = c.rule
        if c.wildcards:
            parts = dict(p.split("=") for p in c.wildcards.replace(" ", "").split(","))
            name += f"_mu{parts['mu']}" + (f"_rate{parts['rate']}" if "rate" in parts else "")
        path = Path(benchmarks) / f"{name}.tsv"
        if not path.exists():
            continue
        b = pd.read_csv(path, sep="\t")
        wall, cpu = float(b["s"].iloc[-1]), float(b["cpu_time"].iloc[-1])
        rows.append({"rule": name, "predicted_s": c.seconds, "measured_wall_s": wall,
                     "measured_cpu_s": cpu, "predicted_over_cpu": c.seconds / cpu if cpu else
                     math.nan, "predicted_over_wall": c.seconds / wall if wall else math.nan})
    return pd.DataFrame(rows, columns=["rule", "predicted_s", "measured_wall_s", "measured_cpu_s",
                                       "predicted_over_cpu", "predicted_over_wall"])


def _preset_marks(config: dict) -> dict[str, dict[str, str]]:
    """Which setting of each knob the default and the paper presets use."""
    frac = float(config["time_step"]["fraction_of_tc"])
    return {
        "time_step": {"this preset": f"1/{round(1 / frac)}", "paper": "1/50"},
        "loading_rate": {"this preset": f"{float(config['loading']['strain_rate']):g}",
                         "paper": "1e-07"},
        "system_size": {"this preset": str(config["particles"]["count"]), "paper": "4096"},
        "output_interval": {"this preset": "x1"},
        "distance_tolerance": {"this preset": config["topology"]["distance"]
                               .replace("exact", "exact").replace("pot", "pot")},
    }


def combine(knob_files: list[str], cost_file: str, table: str, pdf: str, png: str,
            config: dict) -> pd.DataFrame:
    import matplotlib.pyplot as plt

    df = pd.concat([pd.read_csv(f) for f in knob_files], ignore_index=True)
    cm = pd.read_csv(cost_file)
    if len(cm):
        extra = pd.DataFrame({
            "knob": "cost_model", "setting": cm["rule"], "observable": "predicted_over_cpu",
            "value": cm["predicted_over_cpu"], "reference": 1.0,
            "error": (cm["predicted_over_cpu"] - 1.0).abs(), "error_kind": "relative",
            "wall_s": cm["measured_wall_s"], "cpu_s": cm["measured_cpu_s"],
            "particle_steps": np.nan})
        df = pd.concat([df, extra], ignore_index=True)
    df.to_csv(table, index=False)
    knobs = [k for k in ("time_step", "loading_rate", "system_size", "output_interval",
                         "distance_tolerance") if k in set(df["knob"])]
    marks = _preset_marks(config)
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5))
    for ax, knob in zip(axes.flat, knobs, strict=False):
        sub = df[df["knob"] == knob]
        for obs, g in sub.groupby("observable"):
            g = g[np.isfinite(g["error"]) & (g["error"] > 0)]
            if g.empty:
                continue
            ax.plot(g["wall_s"], g["error"], "o-", label=obs, ms=4)
            for _, r in g.iterrows():
                tag = [name for name, s in marks.get(knob, {}).items() if s == str(r["setting"])]
                ax.annotate(str(r["setting"]) + (f" ({', '.join(tag)})" if tag else ""),
                            (r["wall_s"], r["error"]), fontsize=6, xytext=(3, 3),
                            textcoords="offset points")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(knob.replace("_", " "), fontsize=10)
        ax.set_xlabel("cost: wall time [s]")
        ax.set_ylabel("error vs finest setting")
        ax.legend(fontsize=6)
    last = axes.flat[len(knobs)] if len(knobs) < 6 else None
    if last is not None:
        if len(cm):
            last.bar(range(len(cm)), cm["predicted_over_cpu"], color="tab:blue")
            last.axhline(1.0, color="k", lw=0.8)
            last.axhspan(0.7, 1.3, color="tab:green", alpha=0.15, label="within 30 %")
            last.set_xticks(range(len(cm)), cm["rule"], rotation=90, fontsize=5)
            last.set_ylabel("predicted / measured CPU time")
            last.set_title("cost model", fontsize=10)
            last.legend(fontsize=6)
        else:
            last.axis("off")
        for ax in list(axes.flat)[len(knobs) + 1:]:
            ax.axis("off")
    fig.tight_layout()
    fig.savefig(pdf)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return df
