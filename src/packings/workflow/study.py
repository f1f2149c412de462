"""The accuracy-cost study of the workflow: run one knob, compare the cost model with measured
times, combine everything into `accuracy.csv` and its error-versus-cost figure."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

import packings.workflow as wf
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
                                      p_z=p_z, prep=config.get("preparation"))
    elif knob == "system_size":
        df, _ = acc.system_size_knob(sizes=tuple(a["sizes"]), seeds=tuple(a["seeds"]),
                                     rate=float(a["size_rate"]), p_z=p_z,
                                     prep=config.get("preparation"))
    elif knob == "preparation":
        rate = a.get("preparation_rate")
        rate = float(config["loading"]["strain_rate"] if rate is None else rate)
        df, info = acc.preparation_knob(
            n=int(a["preparation_n"]), seeds=tuple(a["preparation_seeds"]),
            mus=tuple(float(m) for m in a["preparation_mu"]),
            preparations=tuple(a["preparations"]), rate=rate, p_z=p_z,
            prep=config.get("preparation"))
        if log is not None:
            print(f"preparation knob at N = {a['preparation_n']}, loading rate {rate:g}:\n"
                  f"{info['table'].to_string(float_format=lambda v: f'{v:.4g}')}", file=log)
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
    for c in cost.rule_costs(wf.realisation(config, config.get("seed", 0))):  # one seed's rules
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
        "preparation": {"this preset": "{placement}+{kinetic}".format(
            **{"placement": "compress", "kinetic": "as_compressed",
               **config.get("preparation", {})})},
    }


KNOB_PANELS = ("time_step", "loading_rate", "system_size", "output_interval",
               "distance_tolerance", "preparation")


def _knob_panel(ax, sub: pd.DataFrame, knob: str, marks: dict) -> None:
    """Error against wall time, one line per observable, settings annotated."""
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


def _preparation_panel(ax, sub: pd.DataFrame, marks: dict) -> None:
    """phi(p_z) (solid) and phi_j (dashed) minus Table 1 against mu, one colour per
    preparation (bars: spread over seeds; legend: wall time of its cases)."""
    starts = sub[sub["observable"] == "start_ek"].set_index("setting")["wall_s"]
    sub = sub[sub["setting"].str.contains(" mu=")]
    parts = sub["setting"].str.rsplit(" mu=", n=1, expand=True)
    sub = sub.assign(prep=parts[0], mu=parts[1].astype(float))
    mus = sorted(sub["mu"].unique())
    mine = marks.get("preparation", {}).get("this preset")
    for k, (prep, g) in enumerate(sub.groupby("prep", sort=False)):
        color = f"C{k}"
        prep_s = float(starts.get(prep, 0.0))  # in every case's cost: counted once here
        cost = prep_s + (g[g["observable"] == "phi_pz"]["wall_s"] - prep_s).sum()
        for obs, style in (("phi_pz", "o-"), ("phi_j", "s--")):
            m = g[g["observable"] == obs].set_index("mu").reindex(mus)
            e = g[g["observable"] == f"{obs}_seed_std"].set_index("mu").reindex(mus)
            label = f"{prep}{' (this preset)' if prep == mine else ''}, {cost:.0f} s" \
                if obs == "phi_pz" else None
            ax.errorbar(np.arange(len(mus)) + 0.04 * k, m["value"] - m["reference"],
                        yerr=e["value"], fmt=style, color=color, ms=4, lw=1, capsize=2,
                        label=label)
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xticks(range(len(mus)), [f"{m:g}" for m in mus])
    ax.set_xlabel("mu")
    ax.set_ylabel("minus Table 1: phi(p_z) (o), phi_j (s, dashed)")
    ax.set_title("preparation (vs the paper)", fontsize=10)
    ax.legend(fontsize=6)


def _cost_panel(ax, cm: pd.DataFrame) -> None:
    if not len(cm):
        ax.axis("off")
        return
    ax.bar(range(len(cm)), cm["predicted_over_cpu"], color="tab:blue")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.axhspan(0.7, 1.3, color="tab:green", alpha=0.15, label="within 30 %")
    ax.set_xticks(range(len(cm)), cm["rule"], rotation=90, fontsize=5)
    ax.set_ylabel("predicted / measured CPU time")
    ax.set_title("cost model", fontsize=10)
    ax.legend(fontsize=6)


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
    knobs = [k for k in KNOB_PANELS if k in set(df["knob"])]
    marks = _preset_marks(config)
    fig, axes = plt.subplots(2, 4, figsize=(17, 7.5))
    panels = list(axes.flat)
    for ax, knob in zip(panels, knobs, strict=False):
        sub = df[df["knob"] == knob]
        if knob == "preparation":
            _preparation_panel(ax, sub, marks)
        else:
            _knob_panel(ax, sub, knob, marks)
    _cost_panel(panels[len(knobs)], cm)
    for ax in panels[len(knobs) + 1:]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(pdf)
    fig.savefig(png, dpi=120)
    plt.close(fig)
    return df
