"""Load and CPU of the zoom rules of a finished preset run, per mu: the topology rule against
the zoom DEM rule of the same window.

    python benchmarks/workflow_load.py results/default [--seed 2024]
    python benchmarks/workflow_load.py RUN1 RUN2 RUN3     # several runs: median [min-max]

A run is a preset's results folder (its first realisation, or ``--seed``) or one
realisation's folder, or a copy of its ``benchmarks/`` and ``logs/`` (rerun the rules with
``--forcerun zoom`` and copy both after each run to compare runs of the same code).

Per rule: wall time, Snakemake's `mean_load` and `cpu_time` (benchmark file; sampled, see
`packings.workflow.usage`), and the process's own CPU and load over its whole life (the
"usage:" line of the rule's log). Prints a Markdown table; asserts nothing.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pandas as pd

from packings.workflow.usage import read_usage

_NAME = re.compile(r"topology_zoom_mu([^_]+)_rate([^.]+(?:\.[0-9]+)?(?:e-?[0-9]+)?)\.tsv")


def _bench(path: Path) -> dict:
    row = pd.read_csv(path, sep="\t").iloc[-1]
    return {"wall_s": float(row["s"]), "mean_load": float(row["mean_load"]),
            "cpu_time": float(row["cpu_time"])}


def _realisation(run: Path, seed: int | None) -> Path:
    if (run / "benchmarks").is_dir():
        return run
    if seed is not None:
        return run / f"seed{seed}"
    seeds = sorted(run.glob("seed*"))
    if not seeds:
        raise SystemExit(f"{run}: neither benchmarks/ nor seed*/ (run the preset first)")
    return seeds[0]


def run_table(real: Path) -> pd.DataFrame:
    """One row per zoom window of the realisation folder `real`."""
    rows = []
    for bench in sorted((real / "benchmarks").glob("topology_zoom_mu*_rate*.tsv")):
        mu, rate = _NAME.match(bench.name).groups()
        topo, dem = _bench(bench), _bench(real / "benchmarks" / f"zoom_mu{mu}_rate{rate}.tsv")
        own_topo = read_usage(real / "logs" / f"topology_zoom_mu{mu}_rate{rate}.log") or {}
        own_dem = read_usage(real / "logs" / f"zoom_mu{mu}_rate{rate}.log") or {}
        rows.append({
            "mu": mu, "rate": rate,
            "topology wall s": topo["wall_s"], "topology mean_load %": topo["mean_load"],
            "topology cpu_time s": topo["cpu_time"],
            "topology own CPU s": own_topo.get("cpu_s"),
            "topology own load %": own_topo.get("load_percent"),
            "zoom DEM wall s": dem["wall_s"], "zoom DEM mean_load %": dem["mean_load"],
            "zoom DEM own CPU s": own_dem.get("cpu_s"),
            "topology / DEM CPU": (own_topo["cpu_s"] / own_dem["cpu_s"]
                                   if own_topo and own_dem else None),
        })
    if not rows:
        raise SystemExit(f"{real / 'benchmarks'}: no topology_zoom benchmark files")
    table = pd.DataFrame(rows)
    table["mu_value"] = table["mu"].astype(float)
    return table.sort_values(["mu_value", "rate"]).drop(columns="mu_value")


def summary(tables: list[pd.DataFrame]) -> pd.DataFrame:
    """Per window, each column's median over the runs with its range: 'median [min-max]'."""
    both = pd.concat(tables, ignore_index=True)
    both["mu_value"] = both["mu"].astype(float)
    out = []
    for (_, mu, rate), group in both.groupby(["mu_value", "mu", "rate"], sort=True):
        row = {"mu": mu, "rate": rate, "runs": len(group)}
        for col in group.columns.drop(["mu", "rate", "mu_value"]):
            x = group[col].astype(float)
            row[col] = f"{x.median():.3g} [{x.min():.3g}-{x.max():.3g}]"
        out.append(row)
    return pd.DataFrame(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", type=Path, nargs="+")
    ap.add_argument("--seed", type=int, default=None, help="realisation (default: the first)")
    args = ap.parse_args()
    reals = [_realisation(run, args.seed) for run in args.runs]
    tables = [run_table(real) for real in reals]
    if len(tables) == 1:
        print(f"# {reals[0]}")
        print(tables[0].to_markdown(index=False, floatfmt=".3g"))
        return
    print(f"# {len(tables)} runs: {', '.join(str(r) for r in reals)}; median [min-max]")
    print(summary(tables).to_markdown(index=False))


if __name__ == "__main__":
    main()
